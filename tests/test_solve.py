"""Equilibria of every method against scipy's Dijkstra, paths, ties and bad destinations."""

import math

import networkx as nx
import numpy as np
import pytest
from helpers import reference_distances
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import biasedmin as bm

METHODS = ["event", "synchronous", "asynchronous", "continuous"]


@st.composite
def random_graphs(draw):
    n = draw(st.integers(1, 200))
    directed = draw(st.booleans())
    integer = draw(st.booleans())
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    density = draw(st.sampled_from([0.5, 1.0, 2.0, 4.0]))  # edges per node; low -> disconnected
    m = int(density * n)
    u = rng.integers(0, n, m)
    v = rng.integers(0, n, m)
    keep = u != v
    u, v = u[keep], v[keep]
    # one weight per pair so undirected graphs stay symmetric
    a, b = (np.minimum(u, v), np.maximum(u, v)) if not directed else (u, v)
    pairs = np.unique(np.stack([a, b], 1), axis=0) if a.size else np.zeros((0, 2), int)
    w = rng.integers(1, 10, len(pairs)).astype(float) if integer else rng.uniform(0.05, 10.0, len(pairs))
    k = draw(st.integers(1, min(5, n)))
    leaders = sorted(set(rng.choice(n, size=k, replace=False).tolist()))
    return n, pairs[:, 0], pairs[:, 1], w, leaders, directed


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_graphs())
def test_every_method_equals_dijkstra(case):
    n, u, v, w, leaders, directed = case
    g = bm.Graph.from_edges(u, v, w, n_nodes=n, directed=directed)
    ref = reference_distances(n, u, v, w, leaders, directed)
    for method in METHODS:
        if method == "continuous" and n > 60:
            # the ODE costs ~85 % of this test (process time, 40 examples) and grows with n; its code paths
            # (argmin switches, settling, unreachable nodes, several leaders, both weight kinds) all occur on
            # graphs of up to 60 nodes, which hypothesis draws in ~30 % of the 300 examples
            continue
        field = bm.solve(g, leaders, method=method, seed=3)
        d = field.distances
        assert np.array_equal(np.isinf(d), np.isinf(ref)), method
        fin = np.isfinite(ref)
        np.testing.assert_allclose(d[fin], ref[fin], rtol=1e-9, atol=1e-12, err_msg=method)
    # paths from a few nodes: real edges, length equals the distance, ends at a leader
    field = bm.solve(g, leaders)
    for s in range(0, n, max(1, n // 7)):
        if not np.isfinite(ref[s]):
            with pytest.raises(bm.UnreachableError, match=f"source {s}"):
                field.path(s)
            continue
        p = field.path(s)
        assert p[0] == s and p[-1] in leaders
        assert math.isclose(field.path_length(p), ref[s], rel_tol=1e-9, abs_tol=1e-12)


def _nx_all_paths(n, u, v, w, leaders, directed, source):
    G = nx.DiGraph()
    G.add_nodes_from(range(n))
    for a, b, c in zip(u, v, w, strict=True):
        G.add_edge(int(a), int(b), weight=float(c))
        if not directed:
            G.add_edge(int(b), int(a), weight=float(c))
    sink = n
    for leader in leaders:
        G.add_edge(leader, sink, weight=0.0)
    return {tuple(p[:-1]) for p in nx.all_shortest_paths(G, source, sink, weight="weight")}


@settings(max_examples=60, deadline=None)
@given(st.integers(2, 25), st.integers(0, 10**6), st.booleans())
def test_all_paths_equals_networkx(n, seed, directed):
    rng = np.random.default_rng(seed)
    m = 3 * n
    u, v = rng.integers(0, n, m), rng.integers(0, n, m)
    keep = u != v
    a, b = u[keep], v[keep]
    if not directed:
        a, b = np.minimum(a, b), np.maximum(a, b)
    pairs = np.unique(np.stack([a, b], 1), axis=0)
    w = rng.integers(1, 4, len(pairs)).astype(float)  # small integers: many ties
    leaders = sorted(set(rng.choice(n, size=min(2, n), replace=False).tolist()))
    g = bm.Graph.from_edges(pairs[:, 0], pairs[:, 1], w, n_nodes=n, directed=directed)
    field = bm.solve(g, leaders)
    for s in range(n):
        if not np.isfinite(field.distances[s]):
            continue
        ours = {tuple(p) for p in field.all_paths(s)}
        assert ours == _nx_all_paths(n, pairs[:, 0], pairs[:, 1], w, leaders, directed, s)


def test_all_paths_limit():
    grid = bm.GridMap(np.ones((6, 6), bool), connectivity=4)
    field = bm.solve(grid, [(0, 0)])
    assert len(list(field.all_paths((5, 5)))) == math.comb(10, 5)
    assert len(list(field.all_paths((5, 5), limit=7))) == 7


def test_paper_graph():
    g, dest = bm.datasets.paper_graph()
    assert dest == [0]
    field = bm.solve(g, dest)
    paths = sorted([i + 1 for i in p] for p in field.all_paths(9))
    assert paths == [[10, 8, 3, 6, 5, 1], [10, 8, 9, 4, 6, 5, 1]]
    u = [a - 1 for a, _, _ in bm.datasets.PAPER_GRAPH_EDGES]
    v = [b - 1 for _, b, _ in bm.datasets.PAPER_GRAPH_EDGES]
    w = [c for _, _, c in bm.datasets.PAPER_GRAPH_EDGES]
    ref = reference_distances(10, u, v, w, [0], False)
    for method in METHODS:
        np.testing.assert_allclose(bm.solve(g, dest, method=method).distances, ref, rtol=1e-12)
    assert sorted(field.parents(7)) == [2, 8]  # node 8's two parents: 3 and 9
    assert field.destination(9) == 0


def test_destinations_forms_and_errors():
    g = bm.Graph.from_edges([0, 1, 2], [1, 2, 3])
    mask = np.array([True, False, False, True])
    np.testing.assert_array_equal(bm.solve(g, mask).distances, [0, 1, 1, 0])
    np.testing.assert_array_equal(bm.solve(g, np.int64(3)).distances, [3, 2, 1, 0])
    with pytest.raises(bm.DestinationError, match="destination 9 is out of range"):
        bm.solve(g, [0, 9])
    with pytest.raises(bm.DestinationError, match="no destinations"):
        bm.solve(g, [])
    with pytest.raises(bm.DestinationError, match="no destinations"):
        bm.solve(g, np.zeros(4, bool))
    with pytest.raises(bm.DestinationError, match="mask has shape"):
        bm.solve(g, np.zeros(3, bool))
    with pytest.raises(bm.ParameterError, match="unknown method"):
        bm.solve(g, 0, method="magic")
    with pytest.raises(bm.ParameterError, match="unknown backend"):
        bm.solve(g, 0, backend="nope")
    with pytest.raises(bm.ParameterError, match="eps must be a finite number > 0"):
        bm.solve(g, 0, eps=0)
    with pytest.raises(bm.BiasedMinError, match="Graph or GridMap"):
        bm.solve([[0, 1]], 0)


def test_unreachable_component_is_inf_for_every_method():
    g = bm.Graph.from_edges([0, 2], [1, 3], [1.0, 1.0], n_nodes=5)
    for method in METHODS:
        d = bm.solve(g, 0, method=method).distances
        assert d[1] == pytest.approx(1.0, rel=1e-12) and np.isinf(d[2:]).all()


def test_grid_solve_matches_graph():
    rng = np.random.default_rng(5)
    free = rng.random((40, 50)) > 0.25
    free[0, 0] = True
    grid = bm.GridMap(free)
    g = grid.graph()
    ref = reference_distances(g.n_nodes, *_coo(g), [int(grid.node_ids[0, 0])], False)
    for method in METHODS:
        d = bm.solve(grid, (0, 0), method=method).distances
        assert d.shape == free.shape and np.isinf(d[~free]).all()
        got = d[free]
        assert np.array_equal(np.isinf(got), np.isinf(ref))
        np.testing.assert_allclose(got[np.isfinite(ref)], ref[np.isfinite(ref)], rtol=1e-9)


def _coo(g):
    A = g.to_scipy().tocoo()
    return A.row, A.col, A.data


def test_continuous_finishes_with_tiny_weights():
    # tol * w_min would be below rounding noise of the largest state; the solve must still stop, exactly
    u = np.arange(30)
    w = np.where(u % 2 == 0, 1e-9, 50.0)
    g = bm.Graph.from_edges(u, u + 1, w)
    ref = reference_distances(31, u, u + 1, w, [0], False)
    field = bm.solve(g, 0, method="continuous")
    np.testing.assert_allclose(field.distances, ref, rtol=1e-9, atol=1e-12)


def test_engine_interface_and_registry():
    # every engine is an Engine; can_run answers True or the reason, and the api raises that reason
    from biasedmin.engines import OPERATIONS, Engine, get_engine, register_engine
    from biasedmin.engines.numba.engine import NumbaEngine

    g = bm.Graph.from_edges([0, 1, 2], [1, 2, 3], [1.0, 2.0, 0.5])
    eng = get_engine("numba")
    assert isinstance(eng, Engine) and eng.name == "numba"
    for op in OPERATIONS:
        ok = eng.can_run(op, g, None)
        assert ok is True or (op == "solve_field" and "not a distributed field" in ok), op
    assert "unknown method" in eng.can_run("equilibrium", g, "magic")
    assert "Graph or GridMap" in eng.can_run("trace", [[0, 1]])

    class NoODE(NumbaEngine):
        name = "no-ode"

        def can_run(self, op, model, method=None):
            return "this engine runs no ODE" if op == "integrate" else super().can_run(op, model, method)

    register_engine("no-ode", NoODE())
    try:
        assert bm.solve(g, 0, backend="no-ode").backend == "no-ode"
        with pytest.raises(bm.ParameterError, match="this engine runs no ODE"):
            bm.simulate(g, 0, eps=1e-3, t_end=1e-2, backend="no-ode")
        with pytest.raises(bm.ParameterError, match="takes no options"):
            bm.solve(g, 0, backend="no-ode", backend_options={"threads": 1})
        register_engine("no-ode", lambda **kw: NoODE(**kw))   # a factory: built with the options
        assert bm.solve(g, 0, backend="no-ode", backend_options={"threads": 1}).distances.tolist() == [0, 1, 3, 3.5]
    finally:
        from biasedmin import engines

        engines._FACTORIES.pop("no-ode", None)
        engines._INSTANCES.pop("no-ode", None)
    with pytest.raises(bm.ParameterError, match="expected an Engine"):
        register_engine("bad", 3)
    with pytest.raises(bm.ParameterError, match="backend must be a name"):
        bm.solve(g, 0, backend=3.5)


def test_backend_options_and_moved_keywords():
    g = bm.Graph.from_edges([0, 1, 2], [1, 2, 3], [1.0, 2.0, 0.5])
    assert bm.solve(g, 0, backend_options={"threads": 1}).distances.tolist() == [0.0, 1.0, 3.0, 3.5]
    with pytest.raises(bm.ParameterError, match="threads must be a positive integer"):
        bm.solve(g, 0, backend_options={"threads": 0})
    with pytest.raises(TypeError, match="unexpected keyword"):
        bm.solve(g, 0, backend_options={"threds": 1})
    with pytest.raises(bm.ParameterError, match="backend_options must be a mapping"):
        bm.solve(g, 0, backend_options=[("threads", 1)])
    for name in ("client", "chunks", "partitions", "threads", "engine_options"):
        with pytest.raises(bm.ParameterError, match=rf"solve\(\): {name}= moved: pass backend_options="):
            bm.solve(g, 0, **{name: 1})
    with pytest.raises(TypeError, match="unexpected keyword argument 'chunk'"):
        bm.solve(g, 0, chunk=3)
    with pytest.raises(bm.ParameterError, match="order must be"):   # the rounds' checks run for solve too
        bm.solve(g, 0, method="asynchronous", order="zigzag")


def test_paths_follow_the_engine_that_solved():
    # the field traces through its own engine's trace operation (no import of a fixed engine)
    from biasedmin.engines.numba.engine import NumbaEngine

    calls = []

    class Counting(NumbaEngine):
        def trace(self, *args):
            calls.append(1)
            return super().trace(*args)

    g, dest = bm.datasets.paper_graph()
    field = bm.solve(g, dest, backend=Counting())
    assert [i + 1 for i in field.path(9)] == [10, 8, 3, 6, 5, 1] and calls == [1]
    net = bm.Consensus(g, dest, backend=Counting())
    net.run_until_converged()
    assert net.field().path(9) == field.path(9) and len(calls) == 3
