"""The bucket grid kernel (``grid_buckets``): exact against scipy dijkstra, bit-identical to the two-queue kernel."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import draw_free_mask, scipy_grid_distances
from hypothesis import given, settings
from hypothesis import strategies as st

import biasedmin as bm
from biasedmin.engines.numba import grid_event as F
from biasedmin.engines.numba.engine import event_states


def _start(grid: bm.GridMap, leaders: np.ndarray, dtype) -> np.ndarray:
    x = np.full(grid.shape[0] * grid.shape[1], np.inf, dtype=dtype)
    x[leaders] = 0.0
    return x


def _buckets(grid: bm.GridMap, leaders: np.ndarray, dtype=np.float64, cap: int = 1 << 12) -> tuple[np.ndarray, int]:
    x = _start(grid, leaders, dtype)
    c = grid.step_costs.astype(dtype)
    upd = F.grid_buckets(x, leaders.astype(np.uint32), grid.moves.ravel(), grid.shape[1], c[0], c[4],
                         np.empty((F.N_BUCKETS + 1) * cap, np.uint32))
    return x, upd


def _two_queue(grid: bm.GridMap, leaders: np.ndarray, dtype=np.float64) -> tuple[np.ndarray, int]:
    x = _start(grid, leaders, dtype)
    c = grid.step_costs.astype(dtype)
    q = np.empty(1 << 14, np.uint32)
    upd = F.grid_event(x, leaders.astype(np.uint32), grid.moves.ravel(), grid.shape[1], c[0], c[4], q, q.copy(),
                       F.MODE_BRANCHY, 0)  # ``ahead`` given, as the engine gives it: the types compiled ahead
    return x, upd


def _check(grid: bm.GridMap, leaders: np.ndarray) -> None:
    got, upd = _buckets(grid, leaders)
    assert upd >= 0
    ref = scipy_grid_distances(grid, leaders)
    assert np.array_equal(np.isinf(got), np.isinf(ref))  # obstacles and cut-off pockets stay inf
    fin = np.isfinite(ref)
    np.testing.assert_allclose(got[fin], ref[fin], rtol=1e-12, atol=0)
    base, _ = _two_queue(grid, leaders)
    assert np.array_equal(got, base)  # the same float sums: bit for bit
    for dt in (np.float32,):
        assert np.array_equal(_buckets(grid, leaders, dt)[0], _two_queue(grid, leaders, dt)[0])


@pytest.mark.parametrize("connectivity", [4, 8])
@pytest.mark.parametrize("corner_cutting", [False, True])
@pytest.mark.parametrize("resolution", [1.0, 0.3, 0.05, 2.5, 1 / 3])
@pytest.mark.parametrize("density", [0.0, 0.2, 0.45])
def test_buckets_exact_and_bit_identical(connectivity, corner_cutting, resolution, density):
    rng = np.random.default_rng(int(density * 100) + 7 * corner_cutting + connectivity)
    free = rng.random((43, 57)) >= density
    grid = bm.GridMap(free, connectivity=connectivity, corner_cutting=corner_cutting, resolution=resolution)
    leaders = rng.choice(np.flatnonzero(free.ravel()), size=3, replace=False)
    _check(grid, leaders)


def test_buckets_long_distances_non_dyadic_resolution():
    # a serpentine corridor: distances reach thousands of steps, so d / c1 is rounded in every bucket
    free = np.ones((81, 61), bool)
    free[2:-2:4, :-2] = False
    free[4:-2:4, 2:] = False
    for res in (0.1, 0.7, 1 / 3, 3.3):
        grid = bm.GridMap(free, resolution=res)
        _check(grid, np.array([0]))


def test_buckets_degenerate_maps():
    one = bm.GridMap(np.ones((1, 1), bool))
    x, upd = _buckets(one, np.array([0]))
    assert upd == 0 and x.tolist() == [0.0]
    for shape in [(1, 40), (40, 1), (2, 2)]:
        _check(bm.GridMap(np.ones(shape, bool)), np.array([0]))
    # the leader walled in: nothing else is reached
    free = np.ones((9, 9), bool)
    free[3:6, 3:6] = False
    free[4, 4] = True
    grid = bm.GridMap(free)
    x, upd = _buckets(grid, np.array([4 * 9 + 4]))
    assert upd == 0 and np.isinf(np.delete(x, 4 * 9 + 4)).all()
    # leaders on every border cell and corner (branch-free relaxation must not read past the grid)
    free = np.ones((33, 29), bool)
    free[5:28:3, 4:25] = False
    _check(bm.GridMap(free), np.array([0, 28, 32 * 29, 33 * 29 - 1, 16 * 29, 14]))
    # no leader: nothing changes
    x, upd = _buckets(grid, np.array([], np.int64))
    assert upd == 0 and np.isinf(x).all()


def test_bucket_overflow_is_reported():
    rng = np.random.default_rng(5)
    free = rng.random((100, 100)) >= 0.3
    grid = bm.GridMap(free)
    assert F.grid_mode(grid.moves.ravel()) == F.MODE_BUCKETS
    lead = np.zeros(free.size, bool)
    lead.reshape(free.shape)[::3, ::3] = True
    lead &= free.ravel()
    idx = np.flatnonzero(lead)
    assert _buckets(grid, idx, cap=64)[1] == -1
    assert _buckets(grid, idx, cap=16)[1] == -1  # fewer slots than leaders
    got, _ = event_states(grid, lead)
    np.testing.assert_array_equal(got, _two_queue(grid, idx)[0])
    np.testing.assert_allclose(got, scipy_grid_distances(grid, idx), rtol=1e-12)


@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_solve_dispatches_to_buckets(dtype):
    # an irregular obstacle field: the engine picks the bucket kernel, with the same answer as the two queues
    rng = np.random.default_rng(11)
    free = rng.random((120, 90)) >= 0.25
    grid = bm.GridMap(free, resolution=0.25)
    assert F.grid_mode(grid.moves.ravel()) == F.MODE_BUCKETS
    cells = np.argwhere(free)[[0, 500, 4000]]
    lead = np.zeros(free.size, bool)
    lead[cells[:, 0] * 90 + cells[:, 1]] = True
    got, upd = event_states(grid, lead, dtype)
    base, upd2 = _two_queue(grid, np.flatnonzero(lead), dtype)
    assert got.dtype == dtype and np.array_equal(got, base)
    assert upd > 0
    field = bm.solve(grid, [tuple(c) for c in cells])
    np.testing.assert_allclose(field.distances.ravel(), scipy_grid_distances(grid, np.flatnonzero(lead)), rtol=1e-12)


@st.composite
def _cases(draw):
    free = draw_free_mask(draw, 1, 12)
    cells = np.flatnonzero(free.ravel())
    k = draw(st.integers(1, min(3, len(cells))))
    leaders = np.array(draw(st.lists(st.sampled_from(list(cells)), min_size=k, max_size=k, unique=True)))
    conn = draw(st.sampled_from([4, 8]))
    cut = draw(st.booleans())
    res = draw(st.sampled_from([1.0, 0.1, 0.35, 2.0]))
    return bm.GridMap(free, connectivity=conn, corner_cutting=cut, resolution=res), leaders


@settings(max_examples=80, deadline=None)
@given(_cases())
def test_buckets_random_small_maps(case):
    grid, leaders = case
    _check(grid, leaders)


@pytest.mark.parametrize("mode", [F.MODE_BRANCHY, F.MODE_BRANCH_FREE, F.MODE_CORRIDOR])
@pytest.mark.parametrize("ahead", [1, 4, 9])
def test_two_queue_prefetch_changes_nothing(mode, ahead):
    # prefetching is a hint: same bits and update count with and without it, rows past the border included
    rng = np.random.default_rng(ahead)
    free = rng.random((47, 39)) >= 0.25
    grid = bm.GridMap(free, resolution=0.7)
    leaders = rng.choice(np.flatnonzero(free.ravel()), size=2, replace=False).astype(np.uint32)
    c = grid.step_costs
    out = []
    for a in (0, ahead):
        x = _start(grid, leaders, np.float64)
        q = np.empty(1 << 12, np.uint32)
        out.append((x, F.grid_event(x, leaders, grid.moves.ravel(), 39, c[0], c[4], q, q.copy(), mode, a)))
    assert out[0][1] > 0 and out[0][1] == out[1][1]
    assert np.array_equal(out[0][0], out[1][0])


def test_engine_prefetches_on_large_grids_with_the_same_bits():
    # a corridor map above PREFETCH_MIN_CELLS: the engine runs the two-queue kernel with prefetching
    free = np.ones((769, 700), bool)
    free[2:-2:4, :-2] = False
    free[4:-2:4, 2:] = False
    grid = bm.GridMap(free)
    assert free.size > F.PREFETCH_MIN_CELLS and F.grid_mode(grid.moves.ravel()) == F.MODE_CORRIDOR
    lead = np.zeros(free.size, bool)
    lead[[0, free.size - 1]] = True
    got, _ = event_states(grid, lead)
    x = _start(grid, np.flatnonzero(lead), np.float64)
    q = np.empty(1 << 14, np.uint32)
    c = grid.step_costs
    assert F.grid_event(x, np.flatnonzero(lead).astype(np.uint32), grid.moves.ravel(), 700, c[0], c[4], q, q.copy(),
                        F.MODE_CORRIDOR, 0) > 0
    assert np.array_equal(got, x)
    assert np.isfinite(got[free.ravel()]).all()
