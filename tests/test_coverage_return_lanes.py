"""Return lanes (issue 18, session 14): lane axes fixed beforehand in the minimum cut of the rank tours
(``_tour_kernels.rank_labels(force=...)``), checked against brute force over all labellings; the benchmark
that measured them is benchmarks/bench_coverage_lanes.py (they did not win, so the planner does not use them)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from test_coverage_ranks import _n_ranks

from biasedmin.coverage import _tour_kernels as RT


@pytest.mark.parametrize("seed", range(10))
def test_forced_labels_are_the_minimum_under_the_constraint(seed):
    """With 1-3 cells' axes fixed, the cut has as few ranks as the best of the 2^n labellings that give those
    cells those axes (brute force, n <= 12), and it gives them those axes."""
    rng = np.random.default_rng(100 + seed)
    free = rng.random((3, 5)) >= 0.25
    while free.sum() > 12:
        free[tuple(rng.integers(0, [3, 5]))] = False
    cells = np.argwhere(free)
    force = np.full(free.shape, -1, np.int8)
    for i in rng.choice(len(cells), size=int(rng.integers(1, 4)), replace=False):
        force[tuple(cells[i])] = rng.integers(0, 2)
    best = None
    for bits in itertools.product((0, 1), repeat=len(cells)):
        lab = np.full(free.shape, -1)
        lab[tuple(cells.T)] = bits
        if np.any((force >= 0) & (lab != force)):
            continue
        k = _n_ranks(free, lab)
        best = k if best is None else min(best, k)
    for side in ("source", "sink"):
        for noise in (0, 8):
            lab, n = RT.rank_labels(free, noise=noise, seed=seed, side=side, force=force)
            assert n == best == _n_ranks(free, lab), (side, noise)
            assert np.all(lab[force >= 0] == force[force >= 0])


def test_no_forced_cell_is_the_plain_cut():
    """``force`` all -1 (or None) gives the plain minimum cut's labelling, cell for cell."""
    rng = np.random.default_rng(7)
    free = rng.random((12, 17)) >= 0.2
    for side in ("source", "sink"):
        plain = RT.rank_labels(free, side=side)
        forced = RT.rank_labels(free, side=side, force=np.full(free.shape, -1, np.int8))
        assert plain[1] == forced[1] and np.array_equal(plain[0], forced[0])


def test_forced_lane_costs_ranks_where_it_crosses_the_others():
    """A 4 x 6 room: the fewest lanes are 4 horizontal ones; a vertical return lane along the
    west wall (column 0) leaves 4 shorter horizontal ones and adds 1; one down the middle (column 3) would cut
    every row in two (9), so the six columns are lanes instead (6)."""
    free = np.ones((4, 6), bool)
    assert RT.rank_labels(free)[1] == 4
    for col, ranks in ((0, 5), (3, 6)):
        force = np.full(free.shape, -1, np.int8)
        force[:, col] = 0
        lab, n = RT.rank_labels(free, force=force)
        assert n == ranks == _n_ranks(free, lab)
        assert np.all(lab[:, col] == 0)


def test_bad_forced_axis_is_refused():
    force = np.full((2, 3), -1, np.int8)
    force[0, 1] = 2
    with pytest.raises(ValueError, match="force holds an axis"):
        RT.rank_labels(np.ones((2, 3), bool), force=force)


def test_plan_tour_walks_a_forced_labelling_completely():
    """A rank tour of a forced labelling covers every reachable cell with unit moves."""
    free = np.ones((6, 9), bool)
    free[2:4, 3:6] = False
    force = np.full(free.shape, -1, np.int8)
    force[:, 0] = 0
    plan = RT.plan_tour(free, 0, (3, 6), (0, 0, "source"), 200, force=force)
    path, _, _ = RT.walk(free, 0, plan, (3, 6))
    assert set(path.tolist()) == set(np.flatnonzero(free).tolist())
    r, c = np.divmod(path, free.shape[1])
    assert np.all(np.abs(np.diff(r)) + np.abs(np.diff(c)) == 1)
    assert np.all(RT.rank_labels(free, force=force)[0][:, 0] == 0)
