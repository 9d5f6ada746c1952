"""biasedmin.protocol, the paper's equations: the min term, residual and right-hand side against loops over
the edges written here, the equilibrium against scipy's Dijkstra, the ODE against solve_ivp with the Lemma 1-2
bounds along it, parents and argmin hop depths against networkx's shortest paths in exact arithmetic."""

from __future__ import annotations

import itertools
import math
from fractions import Fraction

import networkx as nx
import numpy as np
import pytest
import scipy.sparse as sp
from _exact import Root2, grid_csr, grid_moves, grid_nx, shortest_paths_to_nearest
from scipy.integrate import solve_ivp
from scipy.sparse.csgraph import dijkstra

import biasedmin as bm
from biasedmin import protocol
from biasedmin.datasets import PAPER_GRAPH_EDGES


# ----------------------------------------------------------------------------- inputs and references
def random_edges(seed: int, n: int, m: int, directed: bool, weights=None):
    """Distinct pairs (one direction per undirected pair) with weights drawn from ``weights`` or (0.1, 5)."""
    rng = np.random.default_rng(seed)
    pairs = set()
    for a, b in rng.integers(0, n, (m, 2)).tolist():
        if a != b and (a, b) not in pairs and (directed or (b, a) not in pairs):
            pairs.add((a, b))
    pairs = sorted(pairs)
    if weights is None:
        w = rng.uniform(0.1, 5.0, len(pairs)).tolist()
    else:
        w = [weights[k] for k in rng.integers(0, len(weights), len(pairs))]
    return [(a, b, c) for (a, b), c in zip(pairs, w, strict=True)]


def build(n: int, edges, directed: bool) -> bm.Graph:
    u, v, w = zip(*edges, strict=True)
    return bm.Graph.from_edges(list(u), list(v), [float(x) for x in w], n_nodes=n, directed=directed)


def out_lists(n: int, edges, directed: bool) -> list[list[tuple[int, float]]]:
    """For every node i, its neighbours j and w_ij (x_i = min_j x_j + w_ij follows edges i -> j)."""
    out = [[] for _ in range(n)]
    for a, b, w in edges:
        out[a].append((b, float(w)))
        if not directed:
            out[b].append((a, float(w)))
    return out


def min_term_loop(out, x) -> np.ndarray:
    t = np.full(len(out), np.inf)
    for i, nbrs in enumerate(out):
        for j, w in nbrs:
            t[i] = min(t[i], x[j] + w)
    return t


def residual_loop(t, x, leaders) -> np.ndarray:
    """The definition: e_i = T(x)_i - x_i for followers, -x_i for leaders, 0 where both are infinite."""
    e = np.empty(len(x))
    for i in range(len(x)):
        ti = 0.0 if leaders[i] else t[i]
        e[i] = 0.0 if math.isinf(ti) and math.isinf(x[i]) else ti - x[i]
    return e


def dijkstra_to(n: int, edges, directed: bool, leaders) -> np.ndarray:
    """scipy's distance from every node to the nearest leader (Dijkstra from the leaders, edges reversed)."""
    u, v, w = (np.asarray(a) for a in zip(*edges, strict=True))
    A = sp.csr_array((w.astype(float), (u.astype(int), v.astype(int))), shape=(n, n))
    return dijkstra(A.T if directed else A, directed=directed, indices=list(leaders), min_only=True)


def nx_graph(n: int, edges, directed: bool) -> nx.DiGraph:
    """A DiGraph with an arc i -> j for every neighbour j of i (both arcs for an undirected edge)."""
    G = nx.DiGraph()
    G.add_nodes_from(range(n))
    for a, b, w in edges:
        G.add_edge(a, b, w=w)
        if not directed:
            G.add_edge(b, a, w=w)
    return G


GRAPH_CASES = [(seed, n, m, directed) for seed, (n, m) in enumerate([(3, 6), (12, 30), (40, 60), (60, 240)])
               for directed in (False, True)]


# ----------------------------------------------------------------------------- min term, residual, rhs
@pytest.mark.parametrize("seed, n, m, directed", GRAPH_CASES)
def test_min_term_residual_and_rhs_match_a_loop_over_the_edges(seed, n, m, directed):
    edges = random_edges(seed, n, m, directed)
    g = build(n, edges, directed)
    out = out_lists(n, edges, directed)
    rng = np.random.default_rng(100 + seed)
    x = rng.uniform(0.0, 10.0, n)
    x[rng.random(n) < 0.2] = np.inf  # some states not reached yet
    leaders = np.zeros(n, bool)
    leaders[rng.choice(n, max(1, n // 8), replace=False)] = True
    x[leaders] = rng.choice([0.0, 0.5], leaders.sum())  # a leader off 0 has residual -x
    t = min_term_loop(out, x)
    np.testing.assert_array_equal(protocol.min_term(g, x), t)
    e = residual_loop(t, x, leaders)
    np.testing.assert_array_equal(protocol.residual(g, x, leaders), e)
    for eps in (1.0, 1e-4):
        with np.errstate(invalid="ignore"):
            np.testing.assert_array_equal(protocol.rhs(g, x, leaders, eps), e / eps)


@pytest.mark.parametrize("connectivity, corner_cutting, resolution", [(4, False, 1.0), (8, False, 0.5),
                                                                      (8, True, 2.0)])
def test_grid_min_term_and_residual_match_neighbours_built_here(connectivity, corner_cutting, resolution):
    rng = np.random.default_rng(connectivity + 10 * corner_cutting)
    free = rng.random((9, 11)) < 0.7
    grid = bm.GridMap(free, connectivity=connectivity, corner_cutting=corner_cutting, resolution=resolution)
    x = rng.uniform(0.0, 20.0, free.shape)
    x[~free] = np.inf  # states cover every cell; obstacles are never neighbours
    x[rng.random(free.shape) < 0.1] = np.inf
    leaders = np.zeros(free.shape, bool)
    leaders[tuple(np.argwhere(free)[:3].T)] = True
    x[leaders] = 0.0
    t = np.full(free.shape, np.inf)
    for a, b, diag in grid_moves(free, connectivity, corner_cutting):
        t[a] = min(t[a], x[b] + resolution * (math.sqrt(2) if diag else 1.0))
    np.testing.assert_array_equal(protocol.min_term(grid, x)[free], t[free])
    e = protocol.residual(grid, x, leaders)
    ref = residual_loop(t.ravel(), x.ravel(), leaders.ravel()).reshape(free.shape)
    np.testing.assert_array_equal(e[free], ref[free])
    assert (e[~free] == 0).all()  # obstacles carry no dynamics


@pytest.mark.parametrize("seed, n, m, directed", GRAPH_CASES)
def test_dijkstra_distances_are_the_equilibrium(seed, n, m, directed):
    """T(x*) = x* exactly at scipy's distances (inf where no leader is reachable); any other state moves."""
    edges = random_edges(seed, n, m, directed)
    g = build(n, edges, directed)
    rng = np.random.default_rng(seed)
    lead_ids = rng.choice(n, max(1, n // 10), replace=False)
    leaders = np.zeros(n, bool)
    leaders[lead_ids] = True
    x = dijkstra_to(n, edges, directed, lead_ids)
    assert (protocol.residual(g, x, leaders) == 0).all()
    follower = np.flatnonzero(~leaders & np.isfinite(x))
    if follower.size:
        i = int(follower[0])
        y = x.copy()
        y[i] += 0.25  # above the truth: the min term pulls it back down by exactly that much
        assert protocol.residual(g, y, leaders)[i] == pytest.approx(-0.25, abs=1e-12)
        assert protocol.residual_bounds(protocol.residual(g, y, leaders))[1] < 0


def test_grid_dijkstra_distances_are_the_equilibrium():
    rng = np.random.default_rng(5)
    free = rng.random((12, 15)) < 0.75
    for connectivity in (4, 8):
        grid = bm.GridMap(free, connectivity=connectivity)
        src = np.flatnonzero(free.ravel())[[0, -1]]
        x = dijkstra(grid_csr(free, connectivity), directed=True, indices=src, min_only=True).reshape(free.shape)
        leaders = np.zeros(free.shape, bool)
        leaders.flat[src] = True
        # undirected grid: distance from the leaders equals distance to them
        assert (protocol.residual(grid, x, leaders) == 0).all()


# ----------------------------------------------------------------------------- the ODE and Lemmas 1-2
def paper_case():
    n = 10
    edges = [(a - 1, b - 1, w) for a, b, w in PAPER_GRAPH_EDGES]
    g = build(n, edges, directed=False)
    leaders = np.zeros(n, bool)
    leaders[0] = True
    truth = nx.single_source_dijkstra_path_length(nx_graph(n, edges, False), 0, weight="w")
    return g, edges, leaders, np.array([truth[i] for i in range(n)])


def ode_rhs_loop(out, leaders, eps):
    def f(_t, x):
        t = min_term_loop(out, x)
        return np.where(leaders, -x, t - x) / eps
    return f


@pytest.mark.parametrize("x0", ["random", "zeros", "high"])
def test_ode_on_the_paper_graph_settles_to_networkx_distances_with_monotone_lemma_bounds(x0):
    g, edges, leaders, truth = paper_case()
    out = out_lists(10, edges, False)
    eps = 1e-3
    rng = np.random.default_rng(7)
    start = {"random": rng.uniform(0, 20, 10), "zeros": np.zeros(10), "high": np.full(10, 30.0)}[x0]
    start[leaders] = 0.0
    # the protocol's right-hand side is the equation written out here, state by state
    for x in (start, truth + rng.normal(0, 0.5, 10)):
        np.testing.assert_allclose(protocol.rhs(g, x, leaders, eps), ode_rhs_loop(out, leaders, eps)(0, x),
                                   rtol=0, atol=1e-9)
    t_end = 80 * eps  # far beyond the settling time eps * (D + 3.8 sqrt D), D = 6, and the rising transient
    sol = solve_ivp(lambda t, x: protocol.rhs(g, x, leaders, eps), (0, t_end), start, method="DOP853",
                    rtol=1e-11, atol=1e-12, dense_output=True, max_step=eps / 4)
    assert sol.success
    np.testing.assert_allclose(sol.y[:, -1], truth, rtol=0, atol=1e-7)
    ts = np.linspace(0, t_end, 801)
    bounds = np.array([protocol.residual_bounds(protocol.residual(g, sol.sol(t), leaders)) for t in ts])
    e_max, e_min = bounds[:, 0], bounds[:, 1]
    slack = 1e-7  # the integrator's local error on states of size ~10
    assert (np.diff(e_max) <= slack).all(), "Lemma 1: e_max never increases"
    assert (np.diff(e_min) >= -slack).all(), "Lemma 2: e_min never decreases"
    assert abs(e_max[-1]) < 1e-6 and abs(e_min[-1]) < 1e-6
    if x0 == "zeros":  # below the truth everywhere: the residual starts positive somewhere (rising values)
        assert e_max[0] > 0 and e_min[0] >= 0


def test_lemma_bounds_along_solve_ivp_on_a_grid():
    rng = np.random.default_rng(3)
    free = np.ones((5, 6), bool)
    free[1:4, 2] = False
    grid = bm.GridMap(free, connectivity=8)
    leaders = np.zeros(free.shape, bool)
    leaders[0, 0] = True
    x0 = np.where(free, rng.uniform(0, 15, free.shape), 0.0)  # obstacles: held (their residual is 0)
    x0[leaders] = 0.0
    eps = 1.0
    sol = solve_ivp(lambda t, x: protocol.rhs(grid, x.reshape(free.shape), leaders, eps).ravel(), (0, 40.0),
                    x0.ravel(), method="RK45", rtol=1e-9, atol=1e-11, dense_output=True)
    truth = dijkstra(grid_csr(free, 8), directed=True, indices=[0], min_only=True)
    np.testing.assert_allclose(sol.y[free.ravel(), -1], truth[free.ravel()], rtol=0, atol=1e-6)
    b = np.array([protocol.residual_bounds(protocol.residual(grid, sol.sol(t).reshape(free.shape), leaders))
                  for t in np.linspace(0, 40.0, 401)])
    assert (np.diff(b[:, 0]) <= 1e-7).all() and (np.diff(b[:, 1]) >= -1e-7).all()


def test_residual_bounds_are_max_and_min_of_the_finite_entries():
    e = np.array([0.5, -np.inf, 2.0, np.nan, -1.25, np.inf, 0.0])
    assert protocol.residual_bounds(e) == (2.0, -1.25)
    assert protocol.residual_bounds(np.array([np.inf, np.nan])) == (0.0, 0.0)
    assert protocol.residual_bounds(np.zeros(0)) == (0.0, 0.0)


# ----------------------------------------------------------------------------- parents and hop depths
@pytest.mark.parametrize("seed, n, m, directed", GRAPH_CASES[2:])
def test_parents_are_the_next_nodes_of_every_shortest_path(seed, n, m, directed):
    """Integer weights (exact sums): P(i) is the set of second nodes of networkx's shortest paths."""
    edges = random_edges(seed, n, m, directed, weights=[1, 2, 3])
    g = build(n, edges, directed)
    leaders = np.zeros(n, bool)
    leaders[[0, n // 2]] = True
    x = dijkstra_to(n, edges, directed, np.flatnonzero(leaders))
    dist, paths = shortest_paths_to_nearest(nx_graph(n, edges, directed), np.flatnonzero(leaders).tolist())
    for i in range(n):
        if leaders[i]:
            continue
        got = protocol.parents(g, x, i)
        if i not in dist:
            assert got == [] and math.isinf(x[i])
            continue
        assert x[i] == dist[i]
        assert sorted(got) == sorted({p[1] for p in paths(i)})


@pytest.mark.parametrize("directed", [False, True])
def test_parents_find_the_ties_of_real_arithmetic_in_float_states(directed):
    """Weights 0.1, 0.2, 0.3, 0.7: real ties (0.1 + 0.2 = 0.3) differ in floats; exact Fractions decide."""
    decimals = ["0.1", "0.2", "0.3", "0.7"]
    ties = 0
    for seed in range(6):
        edges = random_edges(seed, 30, 90, directed, weights=decimals)
        g = build(30, edges, directed)
        x = dijkstra_to(30, [(a, b, float(w)) for a, b, w in edges], directed, [0])
        exact = [(a, b, Fraction(w)) for a, b, w in edges]
        dist, paths = shortest_paths_to_nearest(nx_graph(30, exact, directed), [0])
        for i in dist:
            if i == 0:
                continue
            want = sorted({p[1] for p in paths(i)})
            ties += len(want) > 1
            assert sorted(protocol.parents(g, x, i)) == want, (seed, i)
    assert ties > 0  # the cases exercise ties


@pytest.mark.parametrize("corner_cutting", [False, True])
def test_grid_parents_are_exact_ties_in_a_plus_b_sqrt2(corner_cutting):
    rng = np.random.default_rng(11)
    free = rng.random((9, 10)) < 0.8
    free[0, 0] = True
    grid = bm.GridMap(free, connectivity=8, corner_cutting=corner_cutting)
    leaders = np.zeros(free.shape, bool)
    leaders[0, 0] = True
    x = dijkstra(grid_csr(free, 8, corner_cutting), directed=True, indices=[0], min_only=True).reshape(free.shape)
    dist, paths = shortest_paths_to_nearest(grid_nx(free, 8, corner_cutting, exact=True), [(0, 0)])
    several = 0
    for cell, d in dist.items():
        assert x[cell] == pytest.approx(float(d), rel=1e-14)
        if cell == (0, 0):
            continue
        want = sorted({p[1] for p in paths(cell)})
        several += len(want) > 1
        assert sorted(protocol.parents(grid, x, cell)) == want, cell
    assert several > 0


@pytest.mark.parametrize("seed, n, m, directed", GRAPH_CASES[2:])
def test_argmin_hops_are_the_fewest_hops_among_shortest_paths(seed, n, m, directed):
    edges = random_edges(seed, n, m, directed, weights=[1, 2, 3])
    g = build(n, edges, directed)
    lead = [0, 1]
    leaders = np.zeros(n, bool)
    leaders[lead] = True
    x = dijkstra_to(n, edges, directed, lead)
    h = protocol.argmin_hops(g, x, leaders)
    dist, paths = shortest_paths_to_nearest(nx_graph(n, edges, directed), lead)
    for i in range(n):
        want = min(len(p) - 1 for p in paths(i)) if i in dist else -1
        assert h[i] == want, i


def test_argmin_hops_with_unit_weights_equal_breadth_first_depth():
    edges = random_edges(4, 50, 80, False, weights=[1])
    g = build(50, edges, False)
    leaders = np.zeros(50, bool)
    leaders[[3, 30]] = True
    x = dijkstra_to(50, edges, False, [3, 30])
    depth = nx.multi_source_dijkstra_path_length(nx_graph(50, edges, False), {3, 30}, weight=None)
    want = np.array([depth.get(i, -1) for i in range(50)])
    np.testing.assert_array_equal(protocol.argmin_hops(g, x, leaders), want)
    assert (want == -1).any()  # some nodes reach no leader


def test_tie_tolerance_covers_every_order_of_summing_the_same_weights():
    """Sums of one multiset of weights in different orders are equal reals: within the tolerance."""
    rng = np.random.default_rng(0)
    for k in (2, 3, 6, 20, 200):
        for _ in range(200):
            w = rng.uniform(1e-3, 1e3, k) * 10.0 ** rng.integers(-6, 7, k)
            a = float(np.cumsum(w)[-1])
            b = float(np.cumsum(rng.permutation(w))[-1])
            # a path of k weights is a term x_j + w_ij with x_j a sum of k - 1 weights
            assert abs(a - b) <= protocol.tie_tolerance(max(a, b), k - 1, k - 1)
    # and a real gap of a few units in the last place of a short path is not a tie
    assert 0.3 * 1e-12 > protocol.tie_tolerance(0.3, 1, 1)


def test_root2_reference_orders_exactly():
    """The exact-arithmetic reference itself: a + b sqrt 2 compares as the reals do."""
    vals = [Root2(a, b) for a, b in itertools.product(range(-4, 5), repeat=2)]
    for p, q in itertools.combinations(vals, 2):
        real = float(p) - float(q)
        assert (p < q) == (real < 0) and (p == q) == (real == 0)
