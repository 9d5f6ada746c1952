"""The Dask backend against the numba engine (and scipy Dijkstra) on a LocalCluster of 2 worker processes."""

from __future__ import annotations

import math
import os
import signal
import warnings

import numpy as np
import pytest

import biasedmin as bm

distributed = pytest.importorskip("distributed")
zarr = pytest.importorskip("zarr")

from biasedmin.engines.dask.engine import DaskDistanceField, partition_graph, solve_grid  # noqa: E402


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
    cl = distributed.Client(cluster)
    yield cl
    cl.close()
    cluster.close()


# ----------------------------------------------------------------------------- inputs
def perfect_maze(cells: int, seed: int) -> np.ndarray:
    """A perfect maze (random spanning tree of cells x cells rooms), shape (2 cells + 1, 2 cells + 1)."""
    import scipy.sparse as sp
    from scipy.sparse.csgraph import minimum_spanning_tree

    rng = np.random.default_rng(seed)
    n = cells * cells
    ids = np.arange(n).reshape(cells, cells)
    u = np.concatenate([ids[:, :-1].ravel(), ids[:-1, :].ravel()])
    v = np.concatenate([ids[:, 1:].ravel(), ids[1:, :].ravel()])
    tree = minimum_spanning_tree(sp.csr_matrix((rng.random(u.size) + 1e-3, (u, v)), shape=(n, n))).tocoo()
    free = np.zeros((2 * cells + 1, 2 * cells + 1), dtype=bool)
    free[1::2, 1::2] = True
    ra, ca = np.divmod(tree.row, cells)
    rb, cb = np.divmod(tree.col, cells)
    free[ra + rb + 1, ca + cb + 1] = True
    return free


def read_map(path) -> np.ndarray:
    """Minimal MovingAI .map reader (passable: . G S)."""
    lines = path.read_text().splitlines()
    h = int(lines[1].split()[1])
    rows = [ln.rstrip("\r") for ln in lines[4:4 + h]]
    return np.array([[ch in ".GS" for ch in row] for row in rows], dtype=bool)


def check_equal(field, ref: np.ndarray, unit: bool) -> None:
    d = field.gather() if isinstance(field, DaskDistanceField) else field
    assert d.shape == ref.shape
    assert np.array_equal(np.isfinite(d), np.isfinite(ref))
    fin = np.isfinite(ref)
    if unit:
        assert np.array_equal(d[fin], ref[fin])
    else:
        np.testing.assert_allclose(d[fin], ref[fin], rtol=1e-12, atol=0)


def check_paths(field, ref_field, grid: bm.GridMap, sources) -> None:
    for s in sources:
        p = field.path(s)
        assert ref_field.leaders[p[-1]]
        assert p[0] == tuple(s)
        for a, b in zip(p[:-1], p[1:], strict=True):
            assert b in grid.neighbors(a)[0], f"{a} -> {b} is not a legal move"
        assert math.isclose(field.path_length(p), ref_field.distance(s), rel_tol=1e-12)
        assert math.isclose(field.path_length(p), ref_field.path_length(ref_field.path(s)), rel_tol=1e-12)


def far_cells(ref: np.ndarray, k: int, seed: int = 0) -> list:
    fin = np.argwhere(np.isfinite(ref))
    order = np.argsort(ref[np.isfinite(ref)])
    rng = np.random.default_rng(seed)
    pick = np.concatenate([order[-2:], rng.choice(order, size=k, replace=False)])
    return [tuple(int(v) for v in fin[i]) for i in pick]


# ----------------------------------------------------------------------------- grids
@pytest.mark.parametrize("connectivity", [4, 8])
def test_maze_matches_numba(client, connectivity):
    grid = bm.GridMap(perfect_maze(40, seed=connectivity), connectivity=connectivity)
    dest = [(1, 1), (79, 41)]
    ref = bm.solve(grid, dest)
    field = bm.solve(grid, dest, backend="dask", backend_options={"client": client, "chunks": (27, 31)})  # uneven
    assert isinstance(field, DaskDistanceField)
    check_equal(field, ref.distances, unit=connectivity == 4)
    check_paths(field, ref, grid, far_cells(ref.distances, 3))
    info = field.info
    assert info["rounds"] == field.rounds == len(info["boundary_changed_per_round"]) > 5
    assert info["boundary_changed_per_round"][-1] == 0 and sum(info["boundary_changed_per_round"]) > 0
    assert info["bytes_moved"] > 0 and info["n_tiles"] == (3, 3)


def test_open_grid_corner_rule_and_leaders(client):
    rng = np.random.default_rng(3)
    free = rng.random((90, 70)) > 0.25
    free[:, 30] = False                       # a wall on a tile border ...
    free[::9, 30] = True                      # ... with doors, so diagonals across the border need the rule
    for cc in (False, True):
        grid = bm.GridMap(free, corner_cutting=cc)
        dest = np.zeros(free.shape, bool)
        dest[tuple(np.argwhere(free)[[0, 500, -1]].T)] = True   # a boolean destination mask
        ref = bm.solve(grid, dest)
        field = bm.solve(grid, dest, backend="dask", backend_options={"client": client, "chunks": (30, 15)})
        check_equal(field, ref.distances, unit=False)
        check_paths(field, ref, grid, far_cells(ref.distances, 2, seed=1))
    # the open grid without obstacles: rounds about the tile crossings of the longest shortest path
    grid = bm.GridMap(np.ones((64, 64), bool))
    field = bm.solve(grid, (0, 0), backend="dask", backend_options={"client": client, "chunks": 16})
    assert field.distance((63, 63)) == pytest.approx(63 * math.sqrt(2), rel=1e-12)
    assert 4 <= field.rounds <= 3 * 4


def test_movingai_map(client, shared_data):
    path = shared_data / "movingai" / "Berlin_0_256.map"
    grid = bm.GridMap(read_map(path))
    last = path.with_suffix(".map.scen").read_text().splitlines()[-1].split("\t")
    sx, sy, gx, gy, optimal = int(last[4]), int(last[5]), int(last[6]), int(last[7]), float(last[8])
    ref = bm.solve(grid, (gy, gx))
    field = bm.solve(grid, (gy, gx), backend="dask", backend_options={"client": client, "chunks": 64})
    check_equal(field, ref.distances, unit=False)
    assert field.distance((sy, sx)) == pytest.approx(optimal, abs=1e-6)   # the benchmark's own answer
    check_paths(field, ref, grid, [(sy, sx)] + far_cells(ref.distances, 2))


def test_zarr_grid_not_loaded_whole(client, tmp_path):
    free = perfect_maze(60, seed=7)[:112, :120]
    store = tmp_path / "map.zarr"
    z = zarr.create_array(store=str(store), shape=free.shape, chunks=(32, 40), dtype=bool)
    z[:] = free
    out = zarr.create_array(store=str(tmp_path / "dist.zarr"), shape=free.shape, chunks=(32, 40), dtype="f8")
    field = solve_grid(z, [(1, 1)], client=client, out=out)
    ref = bm.solve(bm.GridMap(free), (1, 1)).distances
    check_equal(field, ref, unit=False)
    np.testing.assert_allclose(np.asarray(out[:]), ref, rtol=1e-12)     # written tile by tile
    # each task saw only its tile, the overlap (default: 1/16 of the tile side) and a one-cell halo
    o = field.info["overlap"]
    assert o == 16 // 16   # the smallest tile side across a border: 112 = 3 * 32 + 16 rows
    assert field.info["max_task_input_bytes"] <= (34 + 2 * o) * (42 + 2 * o) < free.size // 4
    assert field.info["tile_shape"] == (32, 40)
    # a Dask array input gives the same field; so does a far cell's path (traced tile by tile, on workers)
    import dask.array as da

    f2 = solve_grid(da.from_zarr(z), [(1, 1)], client=client, chunks=50)
    check_equal(f2, ref, unit=False)
    far = far_cells(ref, 0)[0]
    assert f2.path_length(f2.path(far)) == pytest.approx(ref[far], rel=1e-12)
    with pytest.raises(bm.DestinationError, match="obstacle"):
        solve_grid(z, [(0, 0)], client=client)


# ----------------------------------------------------------------------------- graphs
def random_graph(n: int, m: int, seed: int, directed: bool, unit: bool) -> bm.Graph:
    rng = np.random.default_rng(seed)
    u = rng.integers(0, n, m)
    v = (u + rng.integers(1, n, m)) % n
    w = np.ones(m) if unit else rng.uniform(0.1, 5.0, m)
    # a ring keeps most nodes reachable
    u = np.concatenate([u, np.arange(n)])
    v = np.concatenate([v, (np.arange(n) + 1) % n])
    w = np.concatenate([w, np.ones(n) if unit else rng.uniform(0.1, 5.0, n)])
    if not directed:
        u, v = np.minimum(u, v), np.maximum(u, v)
    first = np.unique(u * n + v, return_index=True)[1]      # one weight per pair
    u, v, w = u[first], v[first], w[first]
    return bm.Graph.from_edges(u, v, w, n_nodes=n, directed=directed)


@pytest.mark.parametrize(("directed", "unit"), [(True, False), (False, True)])
def test_random_graphs(client, directed, unit):
    from scipy.sparse.csgraph import dijkstra

    g = random_graph(3000, 6000, seed=int(directed), directed=directed, unit=unit)
    dest = [0, 1234]
    ref = bm.solve(g, dest)
    scipy_ref = dijkstra(g.to_scipy().T.tocsr(), directed=True, indices=dest, min_only=True)
    np.testing.assert_allclose(ref.distances, scipy_ref, rtol=1e-12)
    labels = np.random.default_rng(5).integers(0, 4, g.n_nodes)            # a user partition vector
    for parts in (5, labels):
        field = bm.solve(g, dest, backend="dask", backend_options={"client": client, "partitions": parts})
        check_equal(field, ref.distances, unit=unit)
        assert field.rounds >= 2 and field.info["parts"] == (5 if isinstance(parts, int) else 4)
        for s in np.argsort(ref.distances)[-300::100].tolist():
            p = field.path(s)
            assert p[0] == s and p[-1] in dest
            assert field.path_length(p) == pytest.approx(ref.distance(s), rel=1e-12)
            assert len(p) == len(ref.path(s))
    rng_field = bm.solve(g, dest, backend="dask", backend_options={"client": client, "partitions": 3,
                                                                   "partitioner": "range"})
    check_equal(rng_field, ref.distances, unit=unit)


def test_partition_graph_is_balanced_and_local():
    grid = bm.GridMap(np.ones((40, 40), bool), connectivity=4)
    g = grid.graph()
    labels = partition_graph(g, 4)
    assert np.bincount(labels).tolist() == [400] * 4
    cut_bfs = np.count_nonzero(labels[np.repeat(np.arange(g.n_nodes), np.diff(g.indptr))] != labels[g.indices])
    rand = np.random.default_rng(0).permutation(labels)
    cut_rand = np.count_nonzero(rand[np.repeat(np.arange(g.n_nodes), np.diff(g.indptr))] != rand[g.indices])
    assert cut_bfs < cut_rand / 5


# ----------------------------------------------------------------------------- errors and small paths
def test_bad_options(client):
    grid = bm.GridMap(np.ones((10, 10), bool))
    with pytest.raises(bm.ParameterError, match="method"):
        bm.solve(grid, (0, 0), method="synchronous", backend="dask", backend_options={"client": client})
    with pytest.raises(bm.ParameterError, match="chunks"):
        bm.solve(grid, (0, 0), backend="dask", backend_options={"client": client, "chunks": (3, 4, 5)})
    with pytest.raises(bm.ParameterError, match="partitions"):
        bm.solve(grid.graph(), 0, backend="dask",
                 backend_options={"client": client, "partitions": np.zeros(3, int)})
    # the Engine interface (gathered flat states) gives the same equilibrium
    eng = bm.engines.get_engine("dask", client=client, chunks=4)
    leaders = np.zeros(100, bool)
    leaders[[0, 55]] = True
    res = eng.equilibrium(grid, leaders, "event")
    assert res.rounds >= 2
    np.testing.assert_allclose(res.x, bm.solve(grid, leaders.reshape(10, 10)).distances.ravel(), rtol=1e-12)
    free = np.ones((10, 10), bool)
    free[5] = False
    field = bm.solve(bm.GridMap(free), (0, 0), backend="dask", backend_options={"client": client, "chunks": 4})
    assert field.distance((9, 9)) == math.inf
    with pytest.raises(bm.UnreachableError):
        field.path((9, 9))
    with pytest.raises(bm.DestinationError):
        field.path((5, 5))


def test_engine_interface_answers_with_reasons(client):
    # can_run: True or the reason; the api raises the reason as a ParameterError (never an AttributeError)
    from biasedmin.engines import Engine

    g = bm.Graph.from_edges([0, 1, 2], [1, 2, 3])
    eng = bm.engines.get_engine("dask", client=client)
    assert isinstance(eng, Engine)
    assert eng.can_run("solve_field", g, "event") is True and eng.can_run("equilibrium", g, None) is True
    for op in ("integrate", "rounds", "advance", "trace", "residual", "hops", "reachable_states"):
        why = eng.can_run(op, g)
        assert isinstance(why, str) and "backend 'dask'" in why and "backend='numba'" in why, op
    assert "method 'continuous'" in eng.can_run("solve_field", g, "continuous")
    with pytest.raises(bm.ParameterError, match="the ODE"):
        bm.simulate(g, 0, eps=1e-3, t_end=1e-2, backend=eng)
    with pytest.raises(bm.ParameterError, match="discrete rounds of a running network"):
        bm.Consensus(g, 0, backend="dask")
    with pytest.raises(bm.ParameterError, match="continuous time of a running network"):
        bm.Consensus(g, 0, mode="continuous", backend="dask")
    with pytest.raises(bm.ParameterError, match="backend 'dask'"):
        bm.iterate(g, 0, backend="dask")
    # the Dask engine imports no api module: the result interface lives in engines.base
    import ast
    import pathlib

    import biasedmin.engines.dask as pkg

    for path in pathlib.Path(pkg.__file__).parent.glob("*.py"):
        tree = ast.parse(path.read_text())
        used = {("biasedmin." if n.level == 3 else "") + (n.module or "")
                for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
        assert not used & {"biasedmin.field", "biasedmin._validation", "biasedmin.solve"}, (path.name, used)


def test_dask_options_moved_into_backend_options(client):
    grid = bm.GridMap(np.ones((8, 8), bool))
    for name, value in (("client", client), ("chunks", 4), ("partitions", 2), ("engine_options", {})):
        with pytest.raises(bm.ParameterError, match=rf"{name}= moved: pass backend_options="):
            bm.solve(grid, (0, 0), backend="dask", **{name: value})
    field = bm.solve(grid, (0, 0), backend="dask", backend_options={"client": client, "chunks": 4})
    assert field.local().distances.tolist() == bm.solve(grid, (0, 0)).distances.tolist()
    assert isinstance(field, bm.engines.FieldResult) and isinstance(field.local(), bm.DistanceField)


def test_own_local_cluster_when_no_client():
    g = bm.Graph.from_edges([0, 1, 2, 3], [1, 2, 3, 4], [1.0, 2.0, 0.5, 1.5])
    field = bm.solve(g, 0, backend="dask", backend_options={"partitions": 2})  # starts, closes a LocalCluster
    assert field.client is None                                # gathered before the cluster closed
    assert field.gather().tolist() == [0.0, 1.0, 3.0, 3.5, 5.0]
    assert field.path(4) == [4, 3, 2, 1, 0]
    assert field.to_field().path(4) == [4, 3, 2, 1, 0]
    assert field.destination(3) == 0 and field.leader_nodes == [0]


# ----------------------------------------------------------------------------- command line
def test_cli_solve_on_dask(client, tmp_path):
    import json

    from typer.testing import CliRunner

    from biasedmin.cli import _optional_values, app

    assert _optional_values(["solve", "g.txt", "--dask", "--json"]) == ["solve", "g.txt", "--dask", "local", "--json"]
    assert _optional_values(["solve", "--dask"]) == ["solve", "--dask", "local"]
    assert _optional_values(["solve", "--dask", "tcp://h:1"]) == ["solve", "--dask", "tcp://h:1"]
    edges = tmp_path / "g.txt"
    edges.write_text("0 1 1.0\n1 2 2.0\n2 3 0.5\n3 4 1.5\n")
    address = client.scheduler.address
    res = CliRunner().invoke(app, ["solve", str(edges), "--start", "4", "--goal", "0", "--json", "--dask", address])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout.strip().splitlines()[-1])
    assert out["length"] == 5.0 and out["path"] == [4, 3, 2, 1, 0] and out["rounds"] >= 1
    assert "dask dashboard:" in res.stderr and "round    1:" in res.stderr


# ----------------------------------------------------------------------------- issue 23: kernel, overlap, plans
def test_seeded_grid_kernel_is_incremental_and_exact():
    """grid_event_seeded from a previous fixed point plus a new seed = a full solve with both leaders
    (scipy Dijkstra on the grid's graph as the reference), touching only the cells the new seed improves."""
    import scipy.sparse as sp
    from scipy.sparse.csgraph import dijkstra

    from biasedmin.engines.numba import grid_event as K

    rng = np.random.default_rng(3)
    free = rng.random((90, 70)) > 0.25
    free[[2, 80], [3, 60]] = True
    grid = bm.GridMap(free)
    g = grid.graph()
    A = sp.csr_matrix((g.weights, g.indices, g.indptr), shape=(g.n_nodes, g.n_nodes))
    ids = grid.node_ids
    want = dijkstra(A.T, indices=[ids[2, 3], ids[80, 60]], min_only=True)
    ref = np.full(free.shape, np.inf)
    ref[free] = want[ids[free]]
    moves, c = np.array(grid.moves.ravel()), grid.step_costs  # writable, as a worker's tile holds them
    q = (np.empty(1 << 14, np.uint32), np.empty(1 << 14, np.uint32))
    x = np.full(free.size, np.inf)
    x[2 * 70 + 3] = 0.0
    assert K.grid_event_seeded(x, np.array([2 * 70 + 3], np.uint32), moves, 70, c[0], c[4], *q, 0, 0) > 0
    first = x.copy()
    x[80 * 70 + 60] = 0.0
    upd = K.grid_event_seeded(x, np.array([80 * 70 + 60], np.uint32), moves, 70, c[0], c[4], *q, 0, 0)
    np.testing.assert_allclose(x.reshape(free.shape), ref, rtol=1e-12)
    improved = np.count_nonzero(x < first) - 1   # the seed was set by hand
    # only the improvements propagate: about one update per improved cell (a few twice, first by a diagonal
    # then by an orthogonal move), far fewer than a solve from scratch
    assert improved <= upd < 1.2 * improved
    y = np.full(free.size, np.inf)
    y[[2 * 70 + 3, 80 * 70 + 60]] = 0.0
    assert upd < 0.7 * K.grid_event_seeded(y, np.array([2 * 70 + 3, 80 * 70 + 60], np.uint32), moves, 70, c[0],
                                           c[4], *q, 0, 0)
    for mode in (1, 2):   # the other relaxation codes reach the same bits
        y = np.full(free.size, np.inf)
        y[[2 * 70 + 3, 80 * 70 + 60]] = 0.0
        K.grid_event_seeded(y, np.array([80 * 70 + 60, 2 * 70 + 3], np.uint32), moves, 70, c[0], c[4], *q, mode, 0)
        assert np.array_equal(y, x)


@pytest.mark.parametrize("overlap", [0, 3, 40])
def test_overlap_same_answers_fewer_rounds(client, overlap):
    free = perfect_maze(40, seed=5)            # 81 x 81, winding corridors
    ref = bm.solve(bm.GridMap(free), (1, 1)).distances
    field = bm.solve(bm.GridMap(free), (1, 1), backend="dask",
                     backend_options={"client": client, "chunks": (20, 27), "overlap": overlap})
    assert np.array_equal(field.gather(), ref)
    assert field.info["overlap"] == overlap
    far = far_cells(ref, 0)[0]
    assert field.path_length(field.path(far)) == pytest.approx(ref[far], rel=1e-12)
    if overlap == 40:   # an overlap beyond a whole tile: the halo comes from tiles two away
        base = bm.solve(bm.GridMap(free), (1, 1), backend="dask",
                        backend_options={"client": client, "chunks": (20, 27), "overlap": 0})
        assert field.rounds < base.rounds


def test_progress_and_overhead_reported(client):
    seen = []
    free = perfect_maze(30, seed=2)
    field = bm.solve(bm.GridMap(free), (1, 1), backend="dask",
                     backend_options={"client": client, "chunks": 20, "progress": seen.append})
    info = field.info
    assert len(seen) == field.rounds == len(info["overhead_seconds_per_round"])
    assert {"round", "active_parts", "parts", "boundary_changed", "bytes_moved", "overhead_seconds",
            "estimate"} <= set(seen[0])
    assert seen[0]["estimate"]["rounds"] >= 1 and seen[0]["parts"] == info["parts"] == 16
    assert info["overhead_seconds"] == pytest.approx(sum(info["overhead_seconds_per_round"]))
    assert all(v >= 0 for v in info["overhead_seconds_per_round"])
    # default tiles: one strip per worker
    strips = bm.solve(bm.GridMap(free), (1, 1), backend="dask", backend_options={"client": client})
    assert strips.info["n_tiles"] == (2, 1)
    assert np.array_equal(strips.gather(), field.gather())


def test_plans_refused_or_warned_up_front(client):
    from biasedmin.engines.dask.layout import _GridLayout
    from biasedmin.engines.dask.plan import check_plan, estimate
    from biasedmin.errors import ScaleOutWarning

    grid = bm.GridMap(np.ones((512, 512), bool))
    calls = []
    with pytest.raises(bm.ParameterError, match=r"chunks: 262144 parts.*use chunks of about 1024"):
        bm.solve(grid, (0, 0), backend="dask",
                 backend_options={"client": client, "chunks": 1, "progress": calls.append})
    assert calls == []   # refused before the first round
    g = bm.GridMap(np.ones((20, 20), bool)).graph()
    with pytest.raises(bm.ParameterError, match=r"partitions=1000 exceeds the graph's 400 nodes; use partitions=4"):
        bm.solve(g, 0, backend="dask", backend_options={"client": client, "partitions": 1000})
    # 1024 tiles of 64^2 on 2048^2: slower than one process by far, not absurd -> a warning, not a refusal
    lay = _GridLayout((2048, 2048), 64, None, np.array([[0, 0]]), 8, False, 1.0)
    with pytest.warns(ScaleOutWarning, match="backend='numba' is likely faster"):
        est = check_plan(lay, 2, "chunks", "bigger chunks", fits_here=True)
    assert est["rounds"] == 63 and est["seconds"] > 10 * est["one_process_seconds"]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_plan(lay, 2, "chunks", "bigger chunks", fits_here=False)   # a map one process cannot hold
        check_plan(_GridLayout((2048, 2048), (1024, 2048), None, np.array([[0, 0]]), 8, False, 1.0), 2,
                   "chunks", "-", fits_here=True)
    assert estimate(lay, 8)["overhead_seconds"] < estimate(lay, 2)["overhead_seconds"]


def test_bad_scheduler_address_fails_fast():
    import time

    t = time.perf_counter()
    with pytest.raises(bm.ParameterError, match=r"cannot reach a Dask scheduler at 'tcp://127.0.0.1:9'") as exc:
        bm.solve(bm.GridMap(np.ones((8, 8), bool)), (0, 0), backend="dask",
                 backend_options={"client": "tcp://127.0.0.1:9"})
    assert time.perf_counter() - t < 10 and "\n" not in str(exc.value)


def test_solve_grid_outputs_and_masks(client, tmp_path):
    free = perfect_maze(20, seed=1)
    z = zarr.create_array(store=str(tmp_path / "m.zarr"), shape=free.shape, chunks=(16, 16), dtype=bool)
    z[:] = free
    bad = zarr.create_array(store=str(tmp_path / "i8.zarr"), shape=free.shape, chunks=(16, 16), dtype="i1")
    with pytest.raises(bm.ParameterError, match="out must be a float64 or float32 array.*int8"):
        solve_grid(z, [(1, 1)], client=client, out=bad)
    f4 = zarr.create_array(store=str(tmp_path / "f4.zarr"), shape=free.shape, chunks=(16, 16), dtype="f4")
    with pytest.raises(bm.ParameterError, match="would round"):
        solve_grid(z, [(1, 1)], client=client, out=f4, dtype="float64")
    nan = free.astype(float)
    nan[0, 0] = np.nan
    with pytest.raises(bm.MapFormatError, match="NaN.*bool"):
        solve_grid(nan, [(1, 1)], client=client)
    znan = zarr.create_array(store=str(tmp_path / "nan.zarr"), shape=free.shape, chunks=(16, 16), dtype="f8")
    znan[:] = nan
    with pytest.raises(bm.MapFormatError, match="NaN"):   # read by the tile tasks, never here
        solve_grid(znan, [(1, 1)], client=client)
    # float32 states into a float32 out: written by the workers, equal to numba's float32 solve
    field = solve_grid(z, [(1, 1)], client=client, out=f4)
    ref = bm.solve(bm.GridMap(free), (1, 1), method="event", dtype=np.float32).distances
    assert np.array_equal(np.asarray(f4[:]), ref)
    assert field.info["bytes_written"] == free.size * 4 and not field._run.local
    # what reaches the client: boundary strips only (4 sides of a 16 + 2 overlap + 2 ring cell region),
    # never a tile's states
    side = 16 + 2 * field.info["overlap"] + 2
    assert 0 < field.info["max_boundary_bytes"] <= 4 * 4 * side < 4 * side * side


def test_cli_dask_refuses_method_before_cluster(tmp_path):
    import subprocess
    import sys
    import time

    edges = tmp_path / "g.txt"
    edges.write_text("0 1 1.0\n1 2 2.0\n")
    t = time.perf_counter()
    res = subprocess.run([sys.executable, "-m", "biasedmin", "solve", str(edges), "--start", "2", "--goal", "0",
                          "--dask", "--method", "synchronous"], capture_output=True, text=True, timeout=120)
    assert res.returncode != 0
    assert "--method synchronous is not available" in res.stderr
    assert "dashboard" not in res.stderr and time.perf_counter() - t < 60


# ----------------------------------------------------------------------------- fault tolerance (keep last)
def test_worker_killed_mid_solve(client):
    grid = bm.GridMap(perfect_maze(30, seed=11))
    ref = bm.solve(grid, (1, 1))
    killed = []

    def kill_after_first_round(info):
        if info["round"] == 2 and not killed:
            pids = client.run(os.getpid)                                   # worker address -> process id
            held = client.run(lambda dask_worker: len(dask_worker.data))  # results each worker holds
            addr = max(sorted(held), key=held.get)
            killed.append((addr, held[addr]))
            os.kill(pids[addr], signal.SIGKILL)             # the worker holding most tile states dies mid-solve

    field = bm.solve(grid, (1, 1), backend="dask",
                     backend_options={"client": client, "chunks": 15, "progress": kill_after_first_round})
    assert killed and killed[0][1] > 0 and field.rounds > 3
    assert killed[0][0] not in client.scheduler_info(n_workers=-1)["workers"]   # its states were lost
    check_equal(field, ref.distances, unit=False)
    far = far_cells(ref.distances, 0)[0]
    assert field.path_length(field.path(far)) == pytest.approx(ref.distance(far), rel=1e-12)
