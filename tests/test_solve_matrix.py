"""``bm.solve`` over method x backend x model, each against scipy's Dijkstra (scipy's test_shortest_path pattern:
one parametrised fixture of models, every method and backend run on every one).

The models: the paper's graph, a random directed graph, 4- and 8-connected grids with obstacles, a graph and a
grid with a part that reaches no destination, a labelled (networkx) graph, and a maze (numba only, the one
large case). The references are built here from the edges and cells, not from biasedmin's own CSR. The Dask
backend runs on one in-process LocalCluster per module; it computes the exact equilibrium only, so the other
methods must be refused there with an error that names them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import networkx as nx
import numpy as np
import pytest
import scipy.sparse as sp
from _exact import grid_csr
from scipy.sparse.csgraph import dijkstra

import biasedmin as bm
from biasedmin.datasets import PAPER_GRAPH_EDGES
from biasedmin.engines import get_engine

METHODS = ["auto", "event", "synchronous", "asynchronous", "continuous"]
BACKENDS = ["numba", "dask"]
DASK_METHODS = {"auto", "event"}  # the Dask engine relaxes to the exact equilibrium only


@dataclass(frozen=True)
class Case:
    model: Any
    destinations: Any
    reference: np.ndarray  # scipy's distances, in the shape of field.distances


def _edges_case(n: int, edges, directed: bool, dest: list[int]) -> Case:
    u, v, w = (np.asarray(a) for a in zip(*edges, strict=True))
    A = sp.csr_array((w.astype(float), (u.astype(int), v.astype(int))), shape=(n, n))
    # BMC's x_i is the length of a path i -> destination: Dijkstra from the destinations, arcs reversed
    ref = dijkstra(A.T if directed else A, directed=directed, indices=dest, min_only=True)
    model = bm.Graph.from_edges(u.tolist(), v.tolist(), w.astype(float).tolist(), n_nodes=n, directed=directed)
    return Case(model, dest, ref)


def _random_edges(seed: int, n: int, m: int, directed: bool):
    rng = np.random.default_rng(seed)
    seen: dict = {}
    for a, b in rng.integers(0, n, (m, 2)).tolist():
        if a != b and (a, b) not in seen and (directed or (b, a) not in seen):
            seen[a, b] = float(rng.uniform(0.1, 4.0))
    return [(a, b, w) for (a, b), w in seen.items()]


def _grid_case(free: np.ndarray, connectivity: int, goals: list, resolution: float = 1.0) -> Case:
    cols = free.shape[1]
    A = grid_csr(free, connectivity, False, resolution)  # every move is symmetric on a grid
    ref = dijkstra(A, directed=True, indices=[r * cols + c for r, c in goals], min_only=True)
    grid = bm.GridMap(free, connectivity=connectivity, resolution=resolution)
    return Case(grid, goals, ref.reshape(free.shape))


def _obstacles(seed: int, shape) -> np.ndarray:
    rng = np.random.default_rng(seed)
    free = rng.random(shape) < 0.75
    free[0, 0] = free[-1, -1] = True
    return free


def paper() -> Case:
    return _edges_case(10, [(a - 1, b - 1, w) for a, b, w in PAPER_GRAPH_EDGES], False, [0])


def directed() -> Case:
    return _edges_case(30, _random_edges(1, 30, 90, True), True, [0, 17])


def grid4() -> Case:
    return _grid_case(_obstacles(2, (12, 14)), 4, [(0, 0), (11, 13)])


def grid8() -> Case:
    return _grid_case(_obstacles(3, (12, 14)), 8, [(0, 0)], resolution=0.5)


def unreachable_graph() -> Case:
    edges = _random_edges(4, 20, 40, False) + [(20, 21, 1.0), (21, 22, 2.5)]  # 20-22 and 23: no destination
    case = _edges_case(24, edges, False, [0])
    assert np.isinf(case.reference).sum() >= 4
    return case


def unreachable_grid() -> Case:
    free = np.ones((9, 10), bool)
    free[5, :] = False  # a wall: the lower rows are cut off from the goal
    free[1:4, 4] = False
    case = _grid_case(free, 8, [(0, 0)])
    assert np.isinf(case.reference[6:]).all()
    return case


def labels() -> Case:
    G = nx.Graph()
    rng = np.random.default_rng(5)
    names = [f"n{k}" for k in range(25)]
    for a, b, _ in _random_edges(5, 25, 60, False):
        G.add_edge(names[a], names[b], weight=float(rng.integers(1, 6)))
    G.add_node("alone")
    g = bm.Graph.from_networkx(G)
    A = nx.to_scipy_sparse_array(G, nodelist=list(g.labels), weight="weight", format="csr")
    ref = dijkstra(A, directed=False, indices=[g.labels.index("n3")], min_only=True)
    return Case(g, ["n3"], ref)


def maze() -> Case:
    free = np.asarray(bm.datasets.maze(41, 41, seed=2).free)
    return _grid_case(free, 8, [(1, 1)])


MODELS = [paper, directed, grid4, grid8, unreachable_graph, unreachable_grid, labels]  # small: every backend


@pytest.fixture(params=MODELS, ids=[f.__name__ for f in MODELS])
def case(request) -> Case:
    return request.param()


@pytest.fixture(scope="module")
def dask_client():
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None)
    client = distributed.Client(cluster)
    yield client
    client.close()
    cluster.close()


def run_solve(case: Case, method: str, backend: str, request) -> Any:
    """``bm.solve`` on ``backend``; Dask gets the module's client and small tiles (several parts per case)."""
    if backend == "numba":
        return bm.solve(case.model, case.destinations, method=method, backend="numba", seed=1)
    engine = get_engine("dask", client=request.getfixturevalue("dask_client"), chunks=5, partitions=3)
    return bm.solve(case.model, case.destinations, method=method, backend=engine)


def check_against_reference(field: Any, case: Case, method: str) -> None:
    d = np.asarray(field.distances)
    ref = case.reference
    assert d.shape == ref.shape
    assert np.array_equal(np.isinf(d), np.isinf(ref)), "reachable nodes differ"
    fin = np.isfinite(ref)
    # discrete methods reach the fixed point itself; continuous stops at residual 1e-12 * w_min per hop
    rtol = 1e-9 if method == "continuous" else 1e-12
    np.testing.assert_allclose(d[fin], ref[fin], rtol=rtol, atol=rtol)
    # one path, from the node farthest from the destinations: ends at one, as long as the distance
    far = np.unravel_index(int(np.argmax(np.where(fin, ref, -1.0))), ref.shape)
    source = far if isinstance(case.model, bm.GridMap) else int(far[0])
    if isinstance(case.model, bm.Graph) and case.model.labels is not None:
        source = case.model.labels[source]
    p = field.path(source)
    assert p[0] == source and p[-1] in case.destinations
    assert math.isclose(field.path_length(p), float(ref[far]), rel_tol=rtol, abs_tol=rtol)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("method", METHODS)
def test_solve_equals_dijkstra(case, method, backend, request):
    if backend == "dask" and method not in DASK_METHODS:
        with pytest.raises(bm.BiasedMinError, match=method):
            run_solve(case, method, backend, request)
        return
    field = run_solve(case, method, backend, request)
    assert field.backend == backend
    if method == "auto":
        assert field.method in METHODS[1:]  # the method auto picked, by name
    else:
        assert field.method == method
    check_against_reference(field, case, method)


@pytest.mark.parametrize("method", METHODS)
def test_solve_on_a_maze_equals_dijkstra(method, request):
    """The one large case (a 41 x 41 perfect maze, hop depth in the hundreds), numba only."""
    case = maze()
    field = run_solve(case, method, "numba", request)
    check_against_reference(field, case, method)
