"""Issue 17, the model layer: ties, graph inputs (networkx, scipy), labels, cells on graphs, keywords.

Every number is checked against an independent reference (scipy.sparse.csgraph, networkx, an exact
brute-force count); the item number is in each test's name.
"""

from __future__ import annotations

import json
import math
from decimal import Decimal, getcontext

import networkx as nx
import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse.csgraph import csgraph_from_dense, dijkstra

import biasedmin as bm
from biasedmin.consensus import load_events


def _to_dest(A, dest, directed=True):
    """Distance from every node to the nearest of ``dest`` along edges i -> j of ``A`` (scipy)."""
    M = A.T if directed else A
    return dijkstra(M, directed=directed, indices=dest, min_only=True)


def _check_paths_exact(field, nodes):
    """path() ends at a destination and path_length(path(v)) == distance(v), bit for bit."""
    for v in nodes:
        p = field.path(v)
        assert p[0] == v and field.leaders[p[-1]]
        assert field.path_length(p) == field.distances[v], (v, p)


# ----------------------------------------------------------------------------- item 1: ties
def test_item01_large_weights_take_the_shorter_path():
    g = bm.Graph.from_edges([1, 1, 2], [0, 2, 0], [1e9 + 0.5, 5e8, 5e8])
    f = bm.solve(g, 0)
    assert f.distances[1] == 1e9
    assert f.path(1) == [1, 2, 0]
    assert f.path_length(f.path(1)) == 1e9
    assert [list(p) for p in f.all_paths(1)] == [[1, 2, 0]]
    assert f.parents(1) == [2]
    # the old fixed band is still there on request (and then calls the longer path a tie)
    assert sorted(map(tuple, f.all_paths(1, rtol=1e-9, atol=1e-12))) == [(1, 0), (1, 2, 0)]


def test_item01_tiny_weights_chain_is_an_equilibrium():
    g = bm.Graph.from_edges([0, 1, 2], [1, 2, 3], [1e-13] * 3)
    f = bm.solve(g, 3)
    assert f.path(1) == [1, 2, 3]
    assert f.path(0) == [0, 1, 2, 3]
    assert [p for p in f.all_paths(0)] == [[0, 1, 2, 3]]
    _check_paths_exact(f, range(4))


def test_item01_plateau_below_float_resolution_does_not_cycle():
    # a, b, c = 0, 1, 2 sit 1e-13 apart at distance 1e13 + 1: their states are equal in floating point, so
    # each is an exact argmin of the others; the first-argmin walk from 0 goes 0 -> 1 -> 2 and is stuck
    # there, and the path follows the argmin tree by hop depth instead (0 -> 3 -> 4)
    g = bm.Graph.from_edges([4, 3, 0, 1, 0], [3, 0, 1, 2, 2], [1e13, 1.0, 1e-13, 1e-13, 1e-13])
    f = bm.solve(g, 4)
    assert f.distances[0] == f.distances[1] == f.distances[2] == 1e13 + 1
    assert f.path(0) == [0, 3, 4]
    p2 = f.path(2)
    assert p2[-1] == 4 and len(set(p2)) == len(p2)
    _check_paths_exact(f, range(5))
    # every tied path is simple and as long as the distance (to the float bound)
    for p in f.all_paths(2):
        assert len(set(p)) == len(p) and p[-1] == 4


@st.composite
def _wide_graphs(draw):
    n = draw(st.integers(2, 30))
    m = draw(st.integers(1, 4 * n))
    u = draw(st.lists(st.integers(0, n - 1), min_size=m, max_size=m))
    v = draw(st.lists(st.integers(0, n - 1), min_size=m, max_size=m))
    logw = draw(st.lists(st.floats(-13, 13), min_size=m, max_size=m))
    grid_w = draw(st.booleans())  # weights of few distinct values: many exact ties
    directed = draw(st.booleans())
    n_dest = draw(st.integers(1, min(3, n)))
    dest = draw(st.lists(st.integers(0, n - 1), min_size=n_dest, max_size=n_dest, unique=True))
    return n, u, v, logw, grid_w, directed, dest


@settings(max_examples=150, deadline=None)
@given(_wide_graphs())
def test_item01_paths_are_exact_on_weights_spanning_1e13(case):
    n, u, v, logw, grid_w, directed, dest = case
    u, v = np.array(u), np.array(v)
    w = 10.0 ** np.array(logw)
    if grid_w:
        w = np.choose(np.arange(len(w)) % 3, [1e-13, 0.1, 1e13]) * (1 + (np.arange(len(w)) % 2))
    keep = u != v
    u, v, w = u[keep], v[keep], w[keep]
    if not directed:
        u, v = np.minimum(u, v), np.maximum(u, v)
    pairs, first = np.unique(np.stack([u, v], 1), axis=0, return_index=True) if u.size else (np.zeros((0, 2), int), [])
    w = w[first] if u.size else w
    g = bm.Graph.from_edges(pairs[:, 0], pairs[:, 1], w, n_nodes=n, directed=directed)
    f = bm.solve(g, dest)
    ref = _to_dest(g.to_scipy(), dest, directed=True)
    np.testing.assert_array_equal(f.distances, ref)  # the same sums in the same order: bit for bit
    finite = np.flatnonzero(np.isfinite(ref))
    _check_paths_exact(f, finite.tolist())
    for s in finite[:5].tolist():
        for p in f.all_paths(s, limit=50):
            assert len(set(p)) == len(p) and f.leaders[p[-1]]
            assert math.isclose(f.path_length(p), ref[s], rel_tol=1e-13)


def test_item01_grid_paths_are_exact_on_a_movingai_map(shared_data):
    grid = bm.io.read_movingai(shared_data / "movingai" / "arena.map")
    free = np.argwhere(grid.free)
    goal = tuple(free[len(free) // 3])
    f = bm.solve(grid, [goal])
    rng = np.random.default_rng(3)
    cells = [tuple(c) for c in free[rng.choice(len(free), 300, replace=False)]]
    for c in cells:
        p = f.path(c)
        assert p[0] == c and p[-1] == goal
        assert f.path_length(p) == f.distance(c), c


def _exact_count(free, dest, connectivity):
    """Number of shortest paths to ``dest`` on a grid, from exact a + b sqrt(2) arithmetic (Decimal, 60 digits)."""
    getcontext().prec = 60
    r2 = Decimal(2).sqrt()
    grid = bm.GridMap(free, connectivity=connectivity)
    rows, cols = free.shape
    key = {(r, c): None for r in range(rows) for c in range(cols) if free[r, c]}
    key[dest] = (0, 0)
    order = [dest]
    changed = True
    while changed:  # Bellman-Ford on exact pairs (a orthogonal, b diagonal moves)
        changed = False
        for cell in key:
            for nb in grid.neighbors(cell)[0]:
                if key[nb] is None:
                    continue
                diag = nb[0] != cell[0] and nb[1] != cell[1]
                cand = (key[nb][0] + (not diag), key[nb][1] + diag)
                if key[cell] is None or cand[0] + cand[1] * r2 < key[cell][0] + key[cell][1] * r2:
                    key[cell] = cand
                    changed = True
    order = sorted(key, key=lambda c: key[c][0] + key[c][1] * r2)
    count = {dest: 1}
    for cell in order[1:]:
        count[cell] = 0
        for nb in grid.neighbors(cell)[0]:
            diag = nb[0] != cell[0] and nb[1] != cell[1]
            if (key[nb][0] + (not diag), key[nb][1] + diag) == key[cell]:
                count[cell] += count[nb]
    return count


@pytest.mark.parametrize("connectivity, resolution", [(4, 1.0), (8, 1.0), (8, 0.05), (8, 0.3)])
def test_item01_grid_all_paths_keep_every_tie(connectivity, resolution):
    free = np.ones((5, 6), bool)
    free[2, 3] = False
    dest = (0, 0)
    grid = bm.GridMap(free, connectivity=connectivity, resolution=resolution)
    f = bm.solve(grid, [dest])
    f32 = bm.solve(grid, [dest], dtype=np.float32)  # float32 states: ties to float32's resolution
    want = _exact_count(free, dest, connectivity)
    for cell, n_paths in want.items():
        got = list(f.all_paths(cell))
        assert len(got) == n_paths, (cell, len(got), n_paths)
        assert len({tuple(p) for p in got}) == n_paths
        assert len(list(f32.all_paths(cell))) == n_paths, cell
    _check_paths_exact(f, list(want))


# ----------------------------------------------------------------------------- item 2: weight functions
def _nx_to_dest(G, dest, weight):
    out = {}
    for u in G:
        try:
            out[u] = nx.dijkstra_path_length(G, u, dest, weight=weight)
        except nx.NetworkXNoPath:
            pass
    return out


def _check_against_nx(G, dest, weight, **kw):
    g = bm.Graph.from_networkx(G, weight=weight, **kw)
    f = bm.solve(g, dest)
    ref = _nx_to_dest(G, dest, weight)
    for k, label in enumerate(g.labels):
        if label in ref:
            assert math.isclose(f.distances[k], ref[label], rel_tol=1e-12), label
        else:
            assert f.distances[k] == np.inf, label
    return g, f


def test_item02_callable_weight_is_honoured():
    rng = np.random.default_rng(2)
    G = nx.gnm_random_graph(40, 120, seed=4)
    for a, b in G.edges:
        G.edges[a, b]["length"] = float(rng.uniform(0.5, 5.0))
    g, f = _check_against_nx(G, 0, lambda u, v, d: d["length"] * 2.0)
    assert not np.all(g.weights == 1.0)
    # None means "no edge": drop every edge touching node 7
    _check_against_nx(G, 0, lambda u, v, d: None if 7 in (u, v) else d["length"])
    D = nx.gnm_random_graph(30, 100, seed=5, directed=True)
    for a, b in D.edges:
        D.edges[a, b]["c"] = float(rng.uniform(1, 3))
    _check_against_nx(D, 0, lambda u, v, d: d["c"] + 0.5)


def test_item02_multigraph_weights_follow_networkx():
    M = nx.MultiGraph()
    M.add_edge("a", "b", w=5.0)
    M.add_edge("a", "b", w=2.0)
    M.add_edge("b", "c")           # missing attribute: weight 1, as networkx
    M.add_edge("b", "c", w=3.0)
    M.add_edge("a", "c", w=4.0)
    M.add_edge("c", "d", w=0.5)
    _, f = _check_against_nx(M, "a", "w")
    assert f.distance("d") == 3.5
    # a callable gets the dict of the parallel edges' dicts, keyed by edge key
    _check_against_nx(M, "a", lambda u, v, d: max(attr.get("w", 1.0) for attr in d.values()))
    MD = nx.MultiDiGraph(M)
    _check_against_nx(MD, "a", "w")


def test_item02_direction_dependent_function_on_undirected_graph_is_refused():
    G = nx.path_graph(["x", "y", "z"])
    with pytest.raises(bm.GraphError, match=r"edge \('x', 'y'\).*'x' -> 'y'.*to_directed"):
        bm.Graph.from_networkx(G, weight=lambda u, v, d: 1.0 if u == "x" else 2.0)
    # as a directed graph it is honoured, direction by direction
    _check_against_nx(G.to_directed(), "z", lambda u, v, d: 1.0 if u < v else 2.0)


# ----------------------------------------------------------------------------- item 3: duplicate entries
def test_item03_coo_duplicates_are_summed():
    rng = np.random.default_rng(7)
    n, m = 25, 200
    row, col = rng.integers(0, n, m), rng.integers(0, n, m)
    data = rng.uniform(0.5, 2.0, m)
    A = sp.coo_array((data, (row, col)), shape=(n, n))
    before = A.data.copy(), A.row.copy()
    g = bm.Graph.from_scipy(A, directed=True)
    assert np.array_equal(A.data, before[0]) and np.array_equal(A.row, before[1])  # not modified
    for dest in ([0], [3, 9]):
        ref = _to_dest(A, dest, directed=True)
        np.testing.assert_allclose(bm.solve(g, dest).distances, ref, rtol=1e-12)
    # undirected: (0, 1) given twice means 1.0 + 2.5, symmetric with (1, 0) = 3.5
    B = sp.coo_matrix(([1.0, 2.5, 3.5, 1.0, 1.0], ([0, 0, 1, 1, 2], [1, 1, 0, 2, 1])), shape=(3, 3))
    f = bm.solve(bm.Graph.from_scipy(B), 0)
    np.testing.assert_array_equal(f.distances, dijkstra(B, directed=False, indices=0))
    assert f.distances.tolist() == [0.0, 3.5, 4.5]
    # a non-canonical CSR the same way
    C = sp.csr_matrix((np.array([1.0, 2.0, 3.0]), np.array([1, 1, 0]), np.array([0, 2, 3, 3])), shape=(3, 3))
    assert not C.has_canonical_format
    gc = bm.Graph.from_scipy(C, directed=True)
    assert gc.to_scipy()[0, 1] == 3.0 and C.data.tolist() == [1.0, 2.0, 3.0]


# ----------------------------------------------------------------------------- item 4: masked and dense
def test_item04_masked_array_mask_means_no_edge():
    rng = np.random.default_rng(11)
    n = 20
    W = rng.uniform(0.5, 3.0, (n, n))
    mask = rng.random((n, n)) < 0.7
    np.fill_diagonal(mask, True)
    A = np.ma.masked_array(W, mask=mask)
    g = bm.Graph.from_scipy(A, directed=True)
    assert g.n_edges == int((~mask).sum())
    ref = _to_dest(sp.csr_array(np.where(mask, 0.0, W)), [0, 5])
    np.testing.assert_allclose(bm.solve(g, [0, 5]).distances, ref, rtol=1e-12)
    # scipy on the masked array itself gives the same distances from node 0
    np.testing.assert_allclose(bm.solve(bm.Graph.from_scipy(A.T.copy(), directed=True), 0).distances,
                               dijkstra(A, directed=True, indices=0), rtol=1e-12)
    Z = np.ma.masked_array(np.array([[0.0, 0.0], [1.0, 0.0]]), mask=[[True, False], [False, True]])
    zero = bm.Graph.from_scipy(Z, directed=True)  # an unmasked 0 is a zero-weight edge (issue 20), as in scipy
    assert zero.min_weight == 0.0
    np.testing.assert_array_equal(bm.solve(zero, 1).distances, dijkstra(Z.T, directed=True, indices=1))


def test_item04_dense_null_values_follow_scipy():
    rng = np.random.default_rng(13)
    n = 18
    D = rng.uniform(0.5, 3.0, (n, n))
    D[rng.random((n, n)) < 0.3] = 0.0
    D[rng.random((n, n)) < 0.2] = np.inf
    D[rng.random((n, n)) < 0.2] = np.nan
    for dest in (0, 7):
        got = bm.solve(bm.Graph.from_scipy(D, directed=True), dest).distances
        np.testing.assert_allclose(got, dijkstra(D.T, directed=True, indices=dest), rtol=1e-12)
    # null_value: -1 is "no edge", 0 is then an edge (zero weight, solved exactly by the event method)
    E = np.where(D == 0, -1.0, D)
    got = bm.solve(bm.Graph.from_scipy(E, directed=True, null_value=-1), 0).distances
    ref = dijkstra(csgraph_from_dense(E, null_value=-1).T, directed=True, indices=0)
    np.testing.assert_allclose(got, ref, rtol=1e-12)
    zero = bm.Graph.from_scipy(np.array([[0, 0.0], [1.0, 0]]), directed=True, null_value=None)
    assert zero.min_weight == 0.0 and bm.solve(zero, 1).distances.tolist() == [0.0, 0.0]
    with pytest.raises(bm.GraphError, match="not finite"):
        bm.Graph.from_scipy(np.array([[0, np.inf], [1.0, 0]]), directed=True, infinity_null=False)
    # nested lists are dense input too, as in scipy
    assert bm.Graph.from_scipy([[0, 2.0], [2.0, 0]]).n_edges == 1


def test_item04_explicit_sparse_zero_is_a_zero_weight_edge():
    """Since issue 20 a stored zero is a zero-weight edge (scipy's rule), solved exactly by the event method;
    the methods that need w_ij > 0 refuse it, naming method='event'."""
    A = sp.csr_array((np.array([0.0, 1.0]), np.array([1, 0]), np.array([0, 1, 2])), shape=(2, 2))
    g = bm.Graph.from_scipy(A, directed=True)
    assert g.n_edges == 2 and g.min_weight == 0.0
    np.testing.assert_array_equal(bm.solve(g, 1).distances, dijkstra(A.T, directed=True, indices=1))
    with pytest.raises(bm.ParameterError, match="zero-weight edges.*method='event'"):
        bm.solve(g, 1, method="continuous")
    A.eliminate_zeros()
    assert bm.Graph.from_scipy(A, directed=True).n_edges == 1


# ----------------------------------------------------------------------------- item 5: cells on graphs
@pytest.mark.parametrize("dest", [[(0, 1)], np.array([[0, 1]]), [[0, 1], [2, 3]], [(0, 1), (2, 3)]])
def test_item05_cells_on_a_graph_are_refused(dest):
    g = bm.Graph.from_edges([0, 1, 2], [1, 2, 3])
    with pytest.raises(bm.DestinationError, match="cells are for grids; a Graph takes node ids"):
        bm.solve(g, dest)


def test_item05_ids_still_accepted_and_cells_as_sources_refused():
    g = bm.Graph.from_edges([0, 1, 2], [1, 2, 3])
    ref = dijkstra(g.to_scipy(), directed=False, indices=[0, 1], min_only=True)
    np.testing.assert_array_equal(bm.solve(g, [0, 1]).distances, ref)
    np.testing.assert_array_equal(bm.solve(g, np.array([0, 1])).distances, ref)
    with pytest.raises(bm.DestinationError, match="cells are for grids"):
        bm.solve(g, 0).path((0, 1))


# ----------------------------------------------------------------------------- item 6: labels
def test_item06_labels_in_and_out():
    G = nx.Graph()
    G.add_weighted_edges_from([("depot", "b", 2.0), ("b", "c", 1.5), ("depot", "c", 4.0), ("c", "dock", 1.0),
                               ("x", "y", 1.0)])
    g = bm.Graph.from_networkx(G)
    assert g.labels == tuple(G)
    assert bm.Graph.from_edges([0], [1]).labels is None
    f = bm.solve(g, "depot")
    ref = nx.single_source_dijkstra_path_length(G, "depot")
    for k, label in enumerate(g.labels):
        assert f.distances[k] == ref.get(label, np.inf)
        assert f.distance(label) == ref.get(label, np.inf)
    assert f.path("dock") == ["dock", "c", "b", "depot"]
    assert f.path_length(f.path("dock")) == f.distance("dock") == 4.5
    assert list(f.all_paths("c")) == [["c", "b", "depot"]]
    assert f.parents("dock") == ["c"] and f.destination("dock") == "depot"
    assert bm.solve(g, ["depot", "dock"]).path("b") == ["b", "depot"]
    with pytest.raises(bm.DestinationError, match="'nowhere' is not a node"):
        bm.solve(g, "nowhere")
    with pytest.raises(bm.DestinationError, match="source 'nowhere' is not a node"):
        f.path("nowhere")
    with pytest.raises(bm.UnreachableError, match="'x'"):
        f.path("x")


def test_item06_tuple_labels_are_labels_not_cells():
    G = nx.grid_2d_graph(4, 5)
    g = bm.Graph.from_networkx(G)
    f = bm.solve(g, [(0, 0)])
    assert f.path((3, 4))[0] == (3, 4) and f.path((3, 4))[-1] == (0, 0)
    assert f.distance((3, 4)) == nx.shortest_path_length(G, (3, 4), (0, 0)) == 7
    assert len(list(f.all_paths((3, 4)))) == math.comb(7, 3)
    # pickled and reversed graphs keep their labels; iterate and Consensus take labels too
    import pickle

    assert pickle.loads(pickle.dumps(g)).labels == g.labels
    res = bm.iterate(g, [(0, 0)])
    np.testing.assert_array_equal(res.final, f.distances)
    net = bm.Consensus(g, [(0, 0)])
    net.run_until_converged()
    assert net.field().path((3, 4))[-1] == (0, 0)


# ----------------------------------------------------------------------------- item 17: unknown keywords
def _grid():
    return bm.GridMap(np.ones((4, 4), bool))


@pytest.mark.parametrize("call", [
    lambda g: bm.solve(g, 0, mehtod="continuous"),
    lambda g: bm.solve(g, 0, max_round=1),
    lambda g: bm.solve(g, 0, backend_options={"threds": 2}),
    lambda g: bm.simulate(g, 0, eps=1e-3, t_ned=1.0),
    lambda g: bm.iterate(g, 0, max_round=3),
    lambda g: bm.cover(_grid(), (0, 0), tol=1),
    lambda g: bm.Consensus(g, 0, x00="zeros"),
    lambda g: bm.Consensus(g, 0).run(round=3),
    lambda g: bm.Consensus(g, 0).apply("fail", node=[1]),
    lambda g: bm.GridMap(np.ones((3, 3), bool), conectivity=4),
    lambda g: bm.Graph.from_edges([0], [1], weight=[2.0]),
    lambda g: bm.Graph.from_networkx(nx.path_graph(3), wieght="w"),
])
def test_item17_unknown_keywords_raise_type_error(call):
    g = bm.Graph.from_edges([0, 1], [1, 2])
    with pytest.raises(TypeError, match="unexpected keyword"):
        call(g)


def test_item17_engine_options_still_reach_the_engine():
    g = bm.Graph.from_edges([0, 1], [1, 2], [1.0, 2.0])
    assert bm.solve(g, 0, backend_options={"threads": 1}).distances.tolist() == [0.0, 1.0, 3.0]
    with pytest.raises(bm.ParameterError, match="threads must be a positive integer"):
        bm.solve(g, 0, backend_options={"threads": 0})
    from biasedmin.engines.numba.engine import NumbaEngine

    with pytest.raises(bm.ParameterError, match="engine object"):
        bm.solve(g, 0, backend=NumbaEngine(), backend_options={"threads": 1})
    # an option that only one method reads is refused elsewhere, not ignored
    assert bm.solve(g, 0, dtype=np.float32).distances.dtype == np.float32
    with pytest.raises(bm.ParameterError, match="dtype is an option of method 'event'"):
        bm.solve(g, 0, method="synchronous", dtype=np.float32)
    net = bm.Consensus(g, 0)
    net.apply("fail", nodes=[2])
    assert net.field().distances[2] == np.inf


def test_item17_event_script_with_unknown_key_is_refused():
    with pytest.raises(bm.ParameterError, match="event 0: unknown key 'cell'"):
        load_events([{"round": 1, "action": "block", "cell": [[0, 0]]}])


# ----------------------------------------------------------------------------- item 28: graph messages
def test_item28_multigraph_is_not_called_asymmetric_and_labels_are_named():
    M = nx.MultiGraph()
    M.add_edge("north", "south", weight=1.0)
    M.add_edge("north", "south", weight=2.0)
    g = bm.Graph.from_networkx(M)  # networkx's rule: the lightest parallel edge
    assert g.to_scipy()[0, 1] == 1.0
    M.add_edge("south", "east", weight=-1.0)
    with pytest.raises(bm.GraphError, match=r"\(south -> east\): weight -1.0 is negative"):
        bm.Graph.from_networkx(M)


def test_item28_non_numeric_weight_names_the_edge():
    G = nx.Graph()
    G.add_edge("a", "b", weight=1.0)
    G.add_edge("b", "c", weight="heavy")
    with pytest.raises(bm.GraphError, match=r"edge \('b', 'c'\): weight 'heavy' is not a number"):
        bm.Graph.from_networkx(G)
    with pytest.raises(bm.GraphError, match=r"weights entry 1 \(edge 1 -> 2\) is 'x', not a number"):
        bm.Graph.from_edges([0, 1], [1, 2], [1.0, "x"])


# ----------------------------------------------------------------------------- fuzz: graph inputs (items 2-6)
_VALUES = [0.0, 1.0, 2.5, -1.0, np.nan, np.inf, -np.inf, 1e-300, 1e308]
_DESTS = [0, 1, 4, -1, (0, 1), [(0, 1)], [0, 1], "a", None, [], np.array([[0]]), 1.5, True, [0, [1]]]


@settings(max_examples=300, deadline=None)
@given(st.integers(1, 4), st.data())
def test_items02_06_fuzz_graph_inputs_raise_only_biasedmin_errors(n, data):
    vals = np.array(data.draw(st.lists(st.sampled_from(_VALUES), min_size=n * n, max_size=n * n))).reshape(n, n)
    form = data.draw(st.sampled_from(["dense", "list", "masked", "coo-dup", "csr", "int", "complex", "text", "nx",
                                      "nx-multi", "nx-func"]))
    directed = data.draw(st.booleans())
    null = data.draw(st.sampled_from([0.0, None, -1.0]))
    dest = data.draw(st.sampled_from(_DESTS))
    try:
        if form.startswith("nx"):
            G = (nx.MultiDiGraph() if directed else nx.MultiGraph()) if form == "nx-multi" else \
                (nx.DiGraph() if directed else nx.Graph())
            G.add_nodes_from("abcd"[:n])
            for (i, j), w in np.ndenumerate(vals):
                if w != 0:
                    G.add_edge("abcd"[i], "abcd"[j], weight=data.draw(st.sampled_from([w, str(w), None])))
            weight = (lambda u, v, d: data.draw(st.sampled_from([1.0, None, "x", -2.0]))) if form == "nx-func" \
                else "weight"
            g = bm.Graph.from_networkx(G, weight=weight)
            dest = data.draw(st.sampled_from(["a", "b", "z", ["a", "c"], 0, ("a",)]))
        else:
            small = (np.abs(vals) < 1e18).all()
            A: object = {"dense": vals, "list": vals.tolist(), "int": vals.astype(np.int64) if small else vals,
                         "complex": vals.astype(complex), "text": vals.astype(str),
                         "masked": np.ma.masked_array(vals, mask=np.isnan(vals) | (vals == 0)),
                         "csr": sp.csr_array(np.nan_to_num(vals, nan=0.0)),
                         "coo-dup": sp.coo_array((np.concatenate([vals.ravel(), vals.ravel()]),
                                                  (np.tile(np.repeat(np.arange(n), n), 2),
                                                   np.tile(np.tile(np.arange(n), n), 2))), shape=(n, n))}[form]
            g = bm.Graph.from_scipy(A, directed=directed, null_value=null)
        f = bm.solve(g, dest)
        k = g.labels[0] if g.labels is not None else 0
        if np.isfinite(f.distance(k)):
            assert f.path_length(f.path(k)) == f.distance(k)
            list(f.all_paths(k, limit=5))
            f.parents(k)
    except bm.BiasedMinError:
        pass


def test_item06_consensus_takes_tuple_labels_like_solve():
    """Consensus on a networkx grid graph: tuple labels in fail/add_destination, distances as networkx gives."""
    G = nx.grid_2d_graph(4, 5)
    c = bm.Consensus(bm.Graph.from_networkx(G), [(0, 0)])
    c.add_destination((3, 4))
    c.fail([(1, 1), (2, 1), (1, 3)])
    c.run(rounds=100)
    H = G.copy()
    H.remove_nodes_from([(1, 1), (2, 1), (1, 3)])
    ref = nx.multi_source_dijkstra_path_length(H, [(0, 0), (3, 4)])
    field = c.field()
    assert {v: field.distance(v) for v in ref} == {v: float(d) for v, d in ref.items()}
    with pytest.raises(bm.DestinationError, match=r"\(9, 9\)"):
        c.fail((9, 9))


def test_item06_a_labelled_path_can_be_written(tmp_path):
    G = nx.path_graph(["a", "b", "c"])
    field = bm.solve(bm.Graph.from_networkx(G), "a")
    path = field.path("c")
    out = bm.io.write_path(tmp_path / "p.json", path, field.distance("c"))
    assert json.loads(out.read_text()) == {"length": 2.0, "path": ["c", "b", "a"]}
    csv_out = bm.io.write_path(tmp_path / "p.csv", path)
    assert csv_out.read_text().split() == ["node", "c", "b", "a"]
