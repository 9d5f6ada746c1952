"""The event kernels (grid two-queue, buckets and BFS, CSR and generic indexed heap) against scipy dijkstra."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse.csgraph import dijkstra

import biasedmin as bm
from biasedmin.engines.numba import grid_event as F
from biasedmin.engines.numba.csr_event import csr_event, event_relax
from biasedmin.engines.numba.engine import PrecisionWarning, event_states
from biasedmin.engines.numba.topology import topology


def _scipy_grid(grid: bm.GridMap, leaders: np.ndarray) -> np.ndarray:
    """Reference: scipy dijkstra on the grid's explicit graph, back on the full cell layout."""
    g = grid.graph()
    ids = grid.node_ids.ravel()
    d = dijkstra(g.to_scipy(), directed=True, indices=ids[leaders], min_only=True)
    out = np.full(grid.shape[0] * grid.shape[1], np.inf)
    out[grid.free.ravel()] = d
    return out


def _random_grid(seed: int, rows: int, cols: int, density: float) -> np.ndarray:
    return np.random.default_rng(seed).random((rows, cols)) >= density


@pytest.mark.parametrize("connectivity", [4, 8])
@pytest.mark.parametrize("corner_cutting", [False, True])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_grid_event_matches_scipy(connectivity, corner_cutting, seed):
    free = _random_grid(seed, 37 + seed, 53, 0.3)
    grid = bm.GridMap(free, connectivity=connectivity, corner_cutting=corner_cutting, resolution=0.5 + seed)
    cand = np.flatnonzero(free.ravel())
    leaders = np.random.default_rng(seed).choice(cand, size=1 + 3 * seed, replace=False)
    got = bm.solve(grid, free.ravel().reshape(free.shape) & np.isin(np.arange(free.size), leaders).reshape(
        free.shape)).distances.ravel()
    ref = _scipy_grid(grid, leaders)
    assert np.array_equal(np.isinf(got), np.isinf(ref))  # obstacles and cut-off pockets stay inf
    fin = np.isfinite(ref)
    np.testing.assert_allclose(got[fin], ref[fin], rtol=1e-12, atol=0)


@pytest.mark.parametrize("connectivity", [4, 8])
def test_serpentine_maze_every_grid_kernel_matches_scipy(connectivity):
    # long corridors, one leader: the engine's choice (corridor mode; BFS when 4-connected) and every other
    # grid kernel, each exact against scipy
    free = np.ones((41, 41), bool)
    free[2:-2:4, :-2] = False
    free[4:-2:4, 2:] = False
    grid = bm.GridMap(free, connectivity=connectivity)
    leaders = np.zeros(free.size, bool)
    leaders[0] = True
    ref = _scipy_grid(grid, np.flatnonzero(leaders))
    x, upd = event_states(grid, leaders)
    np.testing.assert_allclose(x, ref, rtol=1e-12)
    assert upd >= np.isfinite(ref).sum() - 1  # every reachable follower was lowered at least once
    lead = np.flatnonzero(leaders).astype(np.uint32)
    c = grid.step_costs
    runs = {}
    if connectivity == 4:
        y = np.where(leaders, 0.0, np.inf)
        assert F.grid_bfs(y, lead, grid.moves.ravel(), 41, c[0], np.empty(1 << 12, np.uint32)) > 0
        runs["bfs"] = y
    for mode in (F.MODE_BRANCHY, F.MODE_BRANCH_FREE, F.MODE_CORRIDOR):
        runs[mode] = _modes_run(grid, leaders, mode)
    y = np.where(leaders, 0.0, np.inf)
    assert F.grid_buckets(y, lead, grid.moves.ravel(), 41, c[0], c[4], np.empty(5 << 12, np.uint32)) > 0
    runs["buckets"] = y
    for name, y in runs.items():
        np.testing.assert_allclose(y, ref, rtol=1e-12, err_msg=str(name))
        assert np.array_equal(y, x), name  # the same bits as the engine's kernel


def _modes_run(grid: bm.GridMap, leaders: np.ndarray, mode: int, dtype=np.float64) -> np.ndarray:
    x = np.full(grid.shape[0] * grid.shape[1], np.inf, dtype=dtype)
    x[leaders] = 0.0
    c = grid.step_costs.astype(dtype)
    cap = 1 << 14
    lead = np.flatnonzero(leaders) if leaders.dtype == bool else leaders
    # ``ahead`` given (0: no prefetch), as the engine gives it: the kernel's types `biasedmin compile` built
    assert F.grid_event(x, lead.astype(np.uint32), grid.moves.ravel(), grid.shape[1], c[0], c[4],
                        np.empty(cap, np.uint32), np.empty(cap, np.uint32), mode, 0) > 0
    return x


@pytest.mark.parametrize("density", [0.0, 0.1, 0.4, 0.55])
@pytest.mark.parametrize("corner_cutting", [False, True])
def test_grid_event_modes_bit_identical_and_exact(density, corner_cutting):
    # branchy, branch-free and corridor relaxation settle the same cells in the same float sums
    rng = np.random.default_rng(int(density * 100) + corner_cutting)
    free = rng.random((61, 47)) >= density
    grid = bm.GridMap(free, connectivity=8, corner_cutting=corner_cutting, resolution=0.3)
    leaders = rng.choice(np.flatnonzero(free.ravel()), size=3, replace=False)
    ref = _scipy_grid(grid, leaders)
    base = _modes_run(grid, leaders, F.MODE_BRANCHY)
    fin = np.isfinite(ref)
    assert np.array_equal(np.isfinite(base), fin)
    np.testing.assert_allclose(base[fin], ref[fin], rtol=1e-12, atol=0)
    for mode in (F.MODE_BRANCH_FREE, F.MODE_CORRIDOR):
        assert np.array_equal(_modes_run(grid, leaders, mode), base)
    f32 = [_modes_run(grid, leaders, m, np.float32) for m in (0, 1, 2)]
    assert np.array_equal(f32[0], f32[1]) and np.array_equal(f32[0], f32[2])


def test_grid_event_stale_heads_and_borders():
    # leaders on all four borders and corners: cells reached first diagonally and then lowered
    # orthogonally leave stale heads, and branch-free relaxation must not read past the grid
    free = np.ones((33, 29), bool)
    free[5:28:3, 4:25] = False
    grid = bm.GridMap(free)
    leaders = np.array([0, 28, 32 * 29, 33 * 29 - 1, 16 * 29, 14])
    ref = _scipy_grid(grid, leaders)
    for mode in (0, 1, 2):
        np.testing.assert_allclose(_modes_run(grid, leaders, mode), ref, rtol=1e-12)


def test_grid_mode_choice():
    # the choice only affects speed; check it follows the move statistics it documents
    assert F.grid_mode(bm.GridMap(np.ones((40, 40), bool)).moves.ravel()) == F.MODE_BRANCHY
    rnd = np.random.default_rng(0).random((80, 80)) >= 0.4
    assert F.grid_mode(bm.GridMap(rnd).moves.ravel()) == F.MODE_BUCKETS
    maze = np.ones((41, 41), bool)
    maze[1::2, :] = False
    maze[1::4, 0] = True
    maze[3::4, -1] = True
    assert F.grid_mode(bm.GridMap(maze).moves.ravel()) == F.MODE_CORRIDOR
    assert F.grid_mode(np.zeros(10, np.uint8)) == F.MODE_BRANCHY
    # the choice does not depend on the size; prefetching does
    big = np.random.default_rng(1).integers(0, 255, 1 << 22).astype(np.uint8)
    assert F.grid_mode(big[:1000]) == F.MODE_BUCKETS
    assert F.grid_mode(big) == F.MODE_BUCKETS
    big &= 15
    assert F.grid_mode(big[:1000]) == F.MODE_CORRIDOR
    assert F.grid_mode(big) == F.MODE_CORRIDOR
    assert F.queue_ahead(F.MODE_CORRIDOR, 100) > 0 and F.queue_ahead(F.MODE_BRANCHY, 100) == 0
    assert F.queue_ahead(F.MODE_BRANCHY, F.PREFETCH_MIN_CELLS + 1) > 0


def test_queue_overflow_is_reported_and_retried():
    grid = bm.GridMap(np.ones((64, 64), bool))
    leaders = np.zeros(64 * 64, bool)
    leaders[64 * 32 + 32] = True
    c = grid.step_costs
    tiny = np.empty(16, np.uint32)
    for mode in (0, 1, 2):
        x = np.where(leaders, 0.0, np.inf)
        assert F.grid_event(x, np.flatnonzero(leaders).astype(np.uint32), grid.moves.ravel(), 64, c[0], c[4],
                            tiny, tiny.copy(), mode, 0) == -1
    # the engine retries with longer buffers and gets the exact answer
    ref = _scipy_grid(grid, np.flatnonzero(leaders))
    np.testing.assert_allclose(event_states(grid, leaders)[0], ref, rtol=1e-12)


def test_many_leaders_more_than_initial_buffer():
    free = np.ones((80, 80), bool)
    leaders = np.random.default_rng(3).random(free.shape) < 0.9  # 5760 leaders > the first buffer
    grid = bm.GridMap(free)
    got = bm.solve(grid, leaders).distances.ravel()
    np.testing.assert_allclose(got, _scipy_grid(grid, np.flatnonzero(leaders.ravel())), rtol=1e-12)


def test_float32_option():
    free = _random_grid(5, 60, 70, 0.25)
    grid = bm.GridMap(free)
    dest = tuple(np.argwhere(free)[0])
    f64 = bm.solve(grid, [dest]).distances
    f32 = bm.solve(grid, [dest], dtype=np.float32)
    assert f32.distances.dtype == np.float32
    fin = np.isfinite(f64)
    assert np.array_equal(fin, np.isfinite(f32.distances))
    np.testing.assert_allclose(f32.distances[fin], f64[fin], rtol=1e-6)
    # paths still come out of a float32 field
    far = tuple(np.argwhere(f64 == f64[fin].max())[0])
    assert f32.path(far)[-1] == dest
    with pytest.raises(bm.BiasedMinError):
        bm.solve(grid, [dest], dtype=np.int32)


def test_float32_warns_beyond_2_pow_24():
    g = bm.Graph.from_edges([0, 1], [1, 2], [1.0, 2.0**25])
    with pytest.warns(PrecisionWarning):
        bm.solve(g, 0, dtype=np.float32)


@settings(max_examples=40, deadline=None)
@given(st.integers(2, 60), st.integers(1, 4), st.booleans(), st.integers(0, 10**6))
def test_csr_event_matches_scipy(n, deg, directed, seed):
    rng = np.random.default_rng(seed)
    m = n * deg
    u, v = rng.integers(0, n, m), rng.integers(0, n, m)
    pairs = np.stack([u, v], 1)[u != v]
    if not directed:
        pairs = np.sort(pairs, axis=1)
    pairs = np.unique(pairs, axis=0)
    w = rng.random(pairs.shape[0]) * 10 + 0.01
    g = bm.Graph.from_edges(pairs[:, 0], pairs[:, 1], w, n_nodes=n, directed=directed)
    leaders = rng.choice(n, size=min(n, 1 + seed % 3), replace=False)
    got = bm.solve(g, list(leaders)).distances
    # follower i reads j along i -> j: distances to the leaders are scipy's on the transpose
    ref = dijkstra(g.to_scipy().T.tocsr(), directed=True, indices=leaders, min_only=True)
    np.testing.assert_allclose(got, ref, rtol=1e-12)


@settings(max_examples=40, deadline=None)
@given(st.integers(2, 60), st.integers(1, 4), st.booleans(), st.integers(0, 10**6))
def test_event_relax_matches_scipy_and_csr_event(n, deg, directed, seed):
    # the generic kernel (the Dask engine's parts) on the reverse topology: scipy's distances, csr_event's bits
    rng = np.random.default_rng(seed)
    m = n * deg
    u, v = rng.integers(0, n, m), rng.integers(0, n, m)
    pairs = np.stack([u, v], 1)[u != v]
    pairs = np.unique(pairs if directed else np.sort(pairs, axis=1), axis=0)
    w = rng.random(pairs.shape[0]) * 10 + 0.01
    g = bm.Graph.from_edges(pairs[:, 0], pairs[:, 1], w, n_nodes=n, directed=directed)
    leaders = rng.choice(n, size=min(n, 1 + seed % 3), replace=False)
    x = np.full(n, np.inf)
    x[leaders] = 0.0
    upd = event_relax(x, np.r_[leaders, leaders[:1]].astype(np.int64), *topology(g, reverse=True), np.inf)
    ref = dijkstra(g.to_scipy().T.tocsr(), directed=True, indices=leaders, min_only=True)
    np.testing.assert_allclose(x, ref, rtol=1e-12)
    y = np.full(n, np.inf)
    y[leaders] = 0.0
    r = g.reverse()
    assert csr_event(y, leaders.astype(np.int32), r.indptr, r.indices, r.weights) == upd
    assert np.array_equal(x, y)


@pytest.mark.parametrize("seed", [0, 1])
def test_event_relax_grid_sources_with_start_values_and_restart(seed):
    # sources holding different start values (a Dask part's halo) are scipy's distances from a super-source
    # with those weights; a restart from the fixed point with one lowered source re-propagates only that
    rng = np.random.default_rng(seed)
    free = rng.random((23, 31)) >= 0.25
    grid = bm.GridMap(free, connectivity=8, resolution=0.7)
    cells = np.flatnonzero(free.ravel())
    src = rng.choice(cells, size=4, replace=False)
    start = rng.random(4) * 3
    x = np.full(free.size, np.inf)
    x[src] = start
    topo = topology(grid)
    assert event_relax(x, src.astype(np.int64), *topo, np.inf) > 0
    A = grid.graph().to_scipy().tocoo()
    ids = grid.node_ids.ravel()
    k = cells.size
    # node k: a super-source joined to each source by its start value
    rows = np.r_[A.row, np.full(4, k)]
    cols = np.r_[A.col, ids[src]]
    import scipy.sparse as sp

    S = sp.csr_matrix((np.r_[A.data, start], (rows, cols)), shape=(k + 1, k + 1))
    ref = np.full(free.size, np.inf)
    ref[cells] = dijkstra(S, directed=True, indices=k)[:k]
    np.testing.assert_allclose(x, ref, rtol=1e-12)
    assert np.array_equal(np.isinf(x), np.isinf(ref))
    before = x.copy()
    s = src[np.argmax(start)]
    x[s] = 0.0
    event_relax(x, np.array([s], np.int64), *topo, np.inf)
    assert np.all(x <= before) and x[s] == 0.0
    start2 = start.copy()
    start2[np.argmax(start)] = 0.0
    S2 = sp.csr_matrix((np.r_[A.data, np.maximum(start2, 1e-300)], (rows, cols)), shape=(k + 1, k + 1))
    ref2 = np.full(free.size, np.inf)
    ref2[cells] = dijkstra(S2, directed=True, indices=k)[:k]
    np.testing.assert_allclose(x, ref2, rtol=1e-12, atol=1e-12)
