"""Exact turn lower bounds on corridor trees (benchmarks/_turn_bounds.py): the tree DP against a brute-force
search over all walks on small trees, and the default planner against the bound."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

import biasedmin as bm

_spec = importlib.util.spec_from_file_location(
    "_turn_bounds", Path(__file__).resolve().parents[1] / "benchmarks" / "_turn_bounds.py")
tb = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(tb)


@pytest.mark.parametrize("move_optimal", [False, True])
def test_tree_dp_equals_brute_force_over_all_walks(move_optimal):
    rng = np.random.default_rng(7)
    n_deg3 = 0
    for _ in range(80):
        free = tb.random_tree(int(rng.integers(2, 13)), 6, rng)
        cells = np.argwhere(free)
        start = tuple(int(v) for v in cells[int(rng.integers(len(cells)))])
        deg = sum(np.roll(free, s, axis=a) for s in (1, -1) for a in (0, 1))[free]
        n_deg3 += int((deg >= 3).any())
        assert tb.min_turns_tree(free, start, move_optimal) == tb.brute_force_min_turns(free, start, move_optimal)
    assert n_deg3 > 20  # the trees branch (junctions are where the order matters)


def test_tree_bound_by_hand():
    free = np.zeros((3, 5), bool)
    free[1, :] = True  # a straight corridor
    assert tb.min_turns_tree(free, (1, 0)) == 0
    assert tb.min_turns_tree(free, (1, 2)) == 1  # go one way, reverse, go the other way
    free[0, 2] = True  # a T: from the west end: east, then the stub or the far end first
    assert tb.min_turns_tree(free, (1, 0)) == 2  # (1,0)..(1,4), back, up the stub: reversal + turn
    free[2, 2] = True  # a cross from its west end: north stub, south stub (straight through), east end
    assert tb.min_turns_tree(free, (1, 0)) == 3
    assert tb.brute_force_min_turns(free, (1, 0)) == 3


def test_not_a_tree_rejected():
    with pytest.raises(ValueError, match="not a tree"):
        tb.min_turns_tree(np.ones((2, 2), bool), (0, 0))


@pytest.mark.parametrize("seed,spacing", [(0, 2), (1, 3), (2, 4)])
def test_default_policy_reaches_the_turn_bound_on_corridor_trees(seed, spacing):
    grid = bm.datasets.corridor_tree(7, 7, spacing=spacing, seed=seed)
    start = tuple(int(v) for v in np.argwhere(grid.free)[0])
    plan = bm.cover(grid, start)
    assert plan.metrics["coverage_ratio"] == 1.0
    bound = tb.min_turns_tree(grid.free, start)
    assert plan.metrics["turns"] >= bound
    assert plan.metrics["turns"] == tb.min_turns_tree(grid.free, start, move_optimal=True)
