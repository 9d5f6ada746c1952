"""Per-cell cost maps on grids (issue 21 items 1, 3, 4, 6): every method against independent references."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse.csgraph import dijkstra

import biasedmin as bm
from biasedmin.engines.numba import grid_weighted as W

DIRS = [(-1, 0), (0, 1), (1, 0), (0, -1), (-1, 1), (1, 1), (1, -1), (-1, -1)]


def reference_matrix(costs, connectivity, corner_cutting, resolution):
    """The cost map as a scipy matrix on the flat cells, built cell by cell from the documented rule."""
    rows, cols = costs.shape
    u, v, w = [], [], []
    ok = np.isfinite(costs)
    for r in range(rows):
        for c in range(cols):
            if not ok[r, c]:
                continue
            for k, (dr, dc) in enumerate(DIRS[:connectivity]):
                rr, cc = r + dr, c + dc
                if not (0 <= rr < rows and 0 <= cc < cols) or not ok[rr, cc]:
                    continue
                if k >= 4 and not corner_cutting and not (ok[r + dr, c] and ok[r, c + dc]):
                    continue
                u.append(r * cols + c)
                v.append(rr * cols + cc)
                w.append(math.hypot(dr, dc) * resolution * (costs[r, c] + costs[rr, cc]) / 2)
    n = rows * cols
    return sp.csr_array((np.array(w, float), (np.array(u, int), np.array(v, int))), shape=(n, n))


@st.composite
def cost_maps(draw, zero=True):
    rows, cols = draw(st.integers(1, 9)), draw(st.integers(1, 9))
    values = [0.0, 0.5, 1.0, 2.0, 7.25, math.inf] if zero else [0.5, 1.0, 2.0, 7.25, math.inf]
    flat = draw(st.lists(st.sampled_from(values), min_size=rows * cols, max_size=rows * cols))
    costs = np.array(flat).reshape(rows, cols)
    free = np.argwhere(np.isfinite(costs))
    if free.size == 0:
        costs[0, 0] = 1.0
        free = np.array([[0, 0]])
    picks = draw(st.lists(st.integers(0, len(free) - 1), min_size=1, max_size=3))
    return costs, [tuple(int(v) for v in free[i]) for i in picks]


@settings(max_examples=150, deadline=None)
@given(cost_maps(), st.sampled_from([4, 8]), st.booleans(), st.sampled_from([1.0, 0.05]))
def test_event_matches_scipy_dijkstra(case, connectivity, corner_cutting, resolution):
    costs, dests = case
    grid = bm.GridMap(np.ones(costs.shape, bool), connectivity, corner_cutting, resolution, costs=costs)
    A = reference_matrix(costs, connectivity, corner_cutting, resolution)
    idx = [r * costs.shape[1] + c for r, c in dests]
    want = dijkstra(A, directed=True, indices=idx, min_only=True).reshape(costs.shape)
    got = bm.solve(grid, dests).distances
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=0)
    assert np.array_equal(np.isinf(got), np.isinf(want))


@settings(max_examples=60, deadline=None)
@given(cost_maps(zero=False), st.sampled_from(["synchronous", "asynchronous", "continuous"]))
def test_every_method_reaches_the_event_states(case, method):
    costs, dests = case
    grid = bm.GridMap(np.ones(costs.shape, bool), costs=costs)
    want = bm.solve(grid, dests).distances
    got = bm.solve(grid, dests, method=method).distances
    fin = np.isfinite(want)
    assert np.array_equal(fin, np.isfinite(got))
    np.testing.assert_allclose(got[fin], want[fin], rtol=1e-9, atol=1e-12)


def test_matches_skimage_mcp_geometric():
    graph = pytest.importorskip("skimage.graph")
    rng = np.random.default_rng(3)
    for fully, conn in ((True, 8), (False, 4)):
        costs = rng.uniform(1, 10, (40, 57))
        costs[rng.random(costs.shape) < 0.2] = np.inf
        costs[5, 7] = costs[30, 40] = 2.0
        grid = bm.GridMap(np.ones(costs.shape, bool), conn, corner_cutting=True, resolution=0.5, costs=costs)
        mcp = graph.MCP_Geometric(np.where(np.isinf(costs), -1.0, costs), fully_connected=fully, sampling=(0.5, 0.5))
        cum, _ = mcp.find_costs([(5, 7), (30, 40)])
        got = bm.solve(grid, [(5, 7), (30, 40)]).distances
        reach = np.isfinite(got)
        np.testing.assert_allclose(got[reach], cum[reach], rtol=1e-12)
        assert np.all(np.isinf(cum[~reach]) | ~np.isfinite(costs[~reach]))


def test_unit_costs_give_the_unit_grid_bits():
    rng = np.random.default_rng(0)
    free = rng.random((50, 61)) > 0.25
    free[0, 0] = True
    for conn, cc in ((8, False), (8, True), (4, False)):
        plain = bm.GridMap(free, conn, cc, resolution=0.1)
        costed = plain.with_costs(np.ones(free.shape))
        np.testing.assert_array_equal(bm.solve(costed, (0, 0)).distances, bm.solve(plain, (0, 0)).distances)
        assert costed.min_weight == plain.min_weight == 0.1


def test_buckets_and_heap_agree_bit_for_bit():
    rng = np.random.default_rng(5)
    costs = rng.uniform(1, 10, (80, 90))
    costs[rng.random(costs.shape) < 0.2] = np.inf
    costs[0, 0] = 1.0
    for cc in (False, True):
        grid = bm.GridMap(np.ones(costs.shape, bool), corner_cutting=cc, costs=costs)
        cost_p, offs, steps, goffs, ng = W.grid_layout(grid)
        assert W.n_buckets(grid.min_weight, float(steps.max()) * 10.0) > 0  # this map takes the buckets
        seeds = np.array([0, 4000])
        heap, _ = W.solve_padded(cost_p, grid.shape, seeds, offs, steps, goffs, ng, width=0.0)
        buckets, _ = W.solve_padded(cost_p, grid.shape, seeds, offs, steps, goffs, ng, width=grid.min_weight)
        np.testing.assert_array_equal(heap, buckets)
        # the CSR kernel on the state graph: the same weights, so the same bits
        lead = np.zeros(grid.n_states, bool)
        lead[seeds] = True
        csr = bm.solve(grid.state_graph(), seeds.tolist()).distances.reshape(grid.shape)
        np.testing.assert_array_equal(heap, csr)


@pytest.mark.parametrize("connectivity, corner_cutting", [(4, False), (8, False), (8, True)])
def test_unrolled_2d_kernel_equals_the_generic_one_bit_for_bit(connectivity, corner_cutting, monkeypatch):
    from biasedmin.engines.numba.grid_weighted2d import weighted2d

    rng = np.random.default_rng(11)
    costs = rng.uniform(1, 10, (70, 83))
    costs[rng.random(costs.shape) < 0.25] = np.inf
    seeds = np.array([0, 82, 69 * 83, 3000, 3001])  # corners and border cells: their moves reach the padding
    costs.ravel()[seeds] = 1.0
    for resolution in (1.0, 0.05):
        grid = bm.GridMap(np.ones(costs.shape, bool), connectivity, corner_cutting, resolution, costs=costs)
        cost_p, offs, steps, goffs, ng = W.grid_layout(grid)
        nb = W.n_buckets(grid.min_weight, float(steps.max()) * 10.0)
        assert nb > 0
        generic, _ = W.solve_padded(cost_p, grid.shape, seeds, offs, steps, goffs, ng, width=grid.min_weight)
        unrolled, _ = W.solve_2d(cost_p, grid.shape, seeds, steps, connectivity == 8, not corner_cutting,
                                 grid.min_weight, nb)
        np.testing.assert_array_equal(unrolled, generic)
        np.testing.assert_array_equal(bm.solve(grid, [divmod(int(s), 83) for s in seeds]).distances, generic)
        # a bucket too small: the kernel says so (-1) instead of writing past it
        xp = np.full(cost_p.shape[0], np.inf)
        sp_ = W.padded_seeds(grid.shape, seeds).astype(np.int64)
        xp[sp_] = 0.0
        tiny = 8
        assert weighted2d(xp, cost_p, sp_, 85, float(steps[0]), float(steps[-1]), connectivity == 8,
                          not corner_cutting, grid.min_weight, nb, np.empty((nb + 1) * (tiny + 1), np.uint32),
                          tiny) == -1
        # and the solve retries with larger buckets until they hold the front: the same states
        with monkeypatch.context() as m:
            m.setattr(W, "_front_cap", lambda n, padded, n_seeds: 8)
            again, _ = W.solve_2d(cost_p, grid.shape, seeds, steps, connectivity == 8, not corner_cutting,
                                  grid.min_weight, nb)
        np.testing.assert_array_equal(again, generic)


def test_cost_scan_matches_numpy_rules():
    # the one compiled pass (validation, padding, min_weight) against the rules written with numpy
    rng = np.random.default_rng(4)
    for trial in range(6):
        rows, cols = rng.integers(1, 40, 2)
        costs = rng.choice([0.25, 1.0, 3.5, 9.0, np.inf], (rows, cols)) * rng.uniform(1, 2, (rows, cols))
        free = rng.random((rows, cols)) > 0.1
        conn = 8 if trial % 2 else 4
        order = "F" if trial % 3 == 0 else "C"  # any layout is read in place
        grid = bm.GridMap(free, conn, costs=np.asarray(costs, order=order), resolution=0.5)
        c = np.where(free & np.isfinite(costs), costs, np.inf)
        np.testing.assert_array_equal(grid.costs, c)
        np.testing.assert_array_equal(grid.free, np.isfinite(c))
        pairs = [(c[:, :-1], c[:, 1:], 1.0), (c[:-1, :], c[1:, :], 1.0)]
        if conn == 8:
            pairs += [(c[:-1, :-1], c[1:, 1:], math.sqrt(2)), (c[:-1, 1:], c[1:, :-1], math.sqrt(2))]
        best = min((0.5 * s * 0.5 * float(np.min(a + b, initial=np.inf)) for a, b, s in pairs), default=np.inf)
        assert grid.min_weight == pytest.approx(best if np.isfinite(best) else 0.5, rel=1e-15)
        assert grid._max_cost == float(np.max(c, where=np.isfinite(c), initial=0.0))
    src = np.ones((3, 3))
    grid = bm.GridMap(np.ones((3, 3), bool), costs=src)
    src[1, 1] = 50.0  # the grid keeps its own copy
    assert grid.costs[1, 1] == 1.0
    with pytest.raises(bm.MapFormatError, match=r"cell \(0, 2\) has cost -1.0"):  # the first bad cell, C order
        bm.GridMap(np.ones((2, 3), bool), costs=[[1, 1, -1.0], [np.nan, 1, 1]])


def test_three_d_offsets_run_the_same_kernel():
    # the kernel is dimension-agnostic: a 3-D cost cube, 26 neighbours, corners cut, against scipy
    rng = np.random.default_rng(2)
    shape = (6, 7, 5)
    costs = rng.uniform(1, 4, shape)
    costs[rng.random(shape) < 0.15] = np.inf
    costs[0, 0, 0] = 1.0
    moves = np.array([m for m in np.ndindex(3, 3, 3) if m != (1, 1, 1)]) - 1
    offs, goffs, ng = W.padded_layout(shape, moves, [[] for _ in moves])
    steps = np.linalg.norm(moves, axis=1)
    x, _ = W.solve_padded(W.pad(costs, np.inf), shape, np.array([0]), offs, steps, goffs, ng, width=0.0)
    n = costs.size
    u, v, w = [], [], []
    for a in np.ndindex(shape):
        for m, s in zip(moves, steps, strict=True):
            b = tuple(np.add(a, m))
            if all(0 <= b[i] < shape[i] for i in range(3)) and np.isfinite(costs[a]) and np.isfinite(costs[b]):
                u.append(np.ravel_multi_index(a, shape))
                v.append(np.ravel_multi_index(b, shape))
                w.append(s * (costs[a] + costs[b]) / 2)
    want = dijkstra(sp.csr_array((w, (u, v)), shape=(n, n)), indices=0).reshape(shape)
    np.testing.assert_allclose(x, want, rtol=1e-12)


def test_zero_costs_event_exact_and_continuous_refused():
    costs = np.array([[0.0, 0.0, 3.0], [1.0, np.inf, 0.0]])
    grid = bm.GridMap(np.ones(costs.shape, bool), connectivity=4, costs=costs)
    assert grid.min_weight == 0.0
    want = dijkstra(reference_matrix(costs, 4, False, 1.0), indices=0).reshape(costs.shape)
    np.testing.assert_array_equal(bm.solve(grid, (0, 0)).distances, want)
    np.testing.assert_array_equal(bm.iterate(grid, (0, 0)).final, want)  # rounds from +inf: exact
    with pytest.raises(bm.ParameterError, match="method='event'"):
        bm.solve(grid, (0, 0), method="continuous")
    with pytest.raises(bm.ParameterError, match="simulate"):
        bm.simulate(grid, (0, 0), eps=1e-3, t_end=1e-3)


def test_costs_validation_names_the_cell():
    free = np.ones((2, 3), bool)
    with pytest.raises(bm.MapFormatError, match=r"cell \(1, 2\) has cost nan"):
        bm.GridMap(free, costs=[[1, 1, 1], [1, 1, np.nan]])
    with pytest.raises(bm.MapFormatError, match=r"cell \(0, 1\) has cost -0.5"):
        bm.GridMap(free, costs=[[1, -0.5, 1], [1, 1, 1]])
    with pytest.raises(bm.MapFormatError, match="shape"):
        bm.GridMap(free, costs=np.ones(3))
    grid = bm.GridMap(free, costs=[[1, np.inf, 1], [1, 1, 1]])
    assert grid.free.tolist() == [[True, False, True], [True, True, True]]
    blocked = free.copy()
    blocked[1, 1] = False  # the free mask wins over a finite cost
    assert np.isinf(bm.GridMap(blocked, costs=np.ones((2, 3))).costs[1, 1])
    with pytest.raises(ValueError):
        grid.costs[0, 0] = 5.0  # read-only


def test_path_cost_is_the_field_distance_and_the_sum_of_the_rule():
    rng = np.random.default_rng(7)
    costs = rng.uniform(0.5, 5, (30, 30))
    costs[rng.random(costs.shape) < 0.2] = np.inf
    costs[0, 0] = costs[29, 29] = 1.0
    grid = bm.GridMap(np.ones(costs.shape, bool), costs=costs, resolution=0.2)
    field = bm.solve(grid, (0, 0))
    if not np.isfinite(field.distances[29, 29]):
        pytest.skip("goal cut off on this draw")
    path = field.path((29, 29))
    total = sum(math.hypot(b[0] - a[0], b[1] - a[1]) * 0.2 * (costs[a] + costs[b]) / 2
                for a, b in zip(path[:-1], path[1:], strict=True))
    assert total == pytest.approx(field.distances[29, 29], rel=1e-12)
    assert field.path_length(path) == pytest.approx(field.distances[29, 29], rel=1e-12)
    assert all(np.isfinite(costs[c]) for c in path)


def test_simulate_iterate_and_consensus_on_a_cost_map():
    rng = np.random.default_rng(11)
    costs = rng.uniform(1, 3, (8, 9))
    costs[3, 2:7] = np.inf
    grid = bm.GridMap(np.ones(costs.shape, bool), costs=costs)
    want = bm.solve(grid, (0, 0)).distances
    fin = np.isfinite(want)
    traj = bm.simulate(grid, (0, 0), eps=1e-2, t_end=5.0)
    np.testing.assert_allclose(traj.final[fin], want[fin], rtol=1e-6)
    it = bm.iterate(grid, (0, 0), schedule="asynchronous")
    np.testing.assert_allclose(it.final[fin], want[fin], rtol=1e-12)
    net = bm.Consensus(grid, (0, 0))
    np.testing.assert_array_equal(net.exact(), want)
    np.testing.assert_array_equal(net.model.costs, grid.costs)
    net.block((0, 8))  # a blocked cell becomes an obstacle of the cost map; its cost infinite there
    assert np.isinf(net.model.costs[0, 8]) and np.isfinite(grid.costs[0, 8])
    with pytest.raises(bm.ParameterError, match=r"\(3, 2\) has infinite cost"):
        net.unblock((3, 2))


def test_dask_refuses_a_cost_map():
    pytest.importorskip("dask")
    grid = bm.GridMap(np.ones((4, 4), bool), costs=np.full((4, 4), 2.0))
    with pytest.raises(bm.BiasedMinError, match="per-cell costs"):
        bm.solve(grid, (0, 0), backend="dask")


# ---------------------------------------------------------------------------------------- Nav2 costmaps
def test_from_costmap_uses_navfn_costs():
    values = np.array([[0, 10, 252, 253], [254, 255, 100, 0]], np.uint8)
    grid = bm.GridMap.from_costmap(values, resolution=0.05)
    assert grid.costs.tolist() == [[50.0, 58.0, 251.0, np.inf], [np.inf, 253.0, 130.0, 50.0]]
    assert grid.free.tolist() == [[True, True, True, False], [False, True, True, True]]
    assert not bm.GridMap.from_costmap(values, allow_unknown=False).free[1, 1]


def test_inflate_matches_nav2s_formula_and_keeps_clearance():
    free = np.ones((40, 60), bool)
    free[:, 28:31] = False
    free[15:25, 28:31] = True  # a door
    free[18:22, 10:12] = False  # a pillar near the straight line
    res, radius, inscribed, scale = 0.05, 0.4, 0.1, 3.0
    raw = bm.GridMap(free, resolution=res)
    inflated = raw.inflate(radius, inscribed_radius=inscribed, cost_scaling_factor=scale)
    # Nav2's computeCost evaluated directly, cell by cell, from brute-force distances to the obstacles
    obst = np.argwhere(~free)
    want = np.empty(free.shape)
    for r, c in np.ndindex(free.shape):
        d = np.sqrt(((obst - (r, c)) ** 2).sum(axis=1)).min()
        if d == 0:
            v = 254
        elif d * res <= inscribed:
            v = 253
        elif d <= math.ceil(radius / res):
            v = int(252 * math.exp(-scale * (d * res - inscribed)))
        else:
            v = 0
        want[r, c] = np.inf if v >= 253 else int(50 + 0.8 * v)
    np.testing.assert_array_equal(inflated.costs, want)
    start, goal = (20, 2), (20, 57)
    p_raw = bm.solve(raw, start).path(goal)
    field = bm.solve(inflated, start)
    p_inf = field.path(goal)
    from scipy import ndimage
    clearance = ndimage.distance_transform_edt(free)
    assert min(clearance[c] for c in p_inf) > min(clearance[c] for c in p_raw)
    total = sum(math.hypot(b[0] - a[0], b[1] - a[1]) * res * (inflated.costs[a] + inflated.costs[b]) / 2
                for a, b in zip(p_inf[:-1], p_inf[1:], strict=True))
    assert total == pytest.approx(field.distances[goal], rel=1e-12)


def test_graph_and_neighbors_carry_the_weights():
    costs = np.array([[1.0, 3.0], [2.0, np.inf]])
    grid = bm.GridMap(np.ones((2, 2), bool), connectivity=8, corner_cutting=True, costs=costs)
    nb, w = grid.neighbors((0, 0))
    assert dict(zip(nb, w, strict=True)) == {(0, 1): 2.0, (1, 0): 1.5}
    g = grid.graph()
    assert g.n_nodes == 3 and sorted(g.weights.tolist()) == [1.5, 1.5, 2.0, 2.0, 2.5 * math.sqrt(2),
                                                             2.5 * math.sqrt(2)]


# ---------------------------------------------------------------------------------------- coverage keep-out
def test_cover_never_enters_infinite_cost_cells():
    costs = np.ones((10, 12))
    costs[4:6, 3:9] = np.inf  # a keep-out zone
    grid = bm.GridMap(np.ones(costs.shape, bool), connectivity=4, costs=costs)
    plan = bm.cover(grid, (0, 0))
    assert all(np.isfinite(costs[tuple(c)]) for c in plan.path)
    assert plan.metrics["coverage_ratio"] == 1.0
