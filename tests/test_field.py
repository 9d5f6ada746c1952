"""DistanceField (what ``bm.solve`` returns): distances, parents, path, all_paths, destination and path_length
against networkx's shortest paths on graphs, grids (4- and 8-connected, exact a + b sqrt 2 ties) and labelled
graphs; unreachable sources and bad paths."""

from __future__ import annotations

import math
from fractions import Fraction

import networkx as nx
import numpy as np
import pytest
from _exact import grid_nx, shortest_paths_to_nearest
from _gridcheck import path_problems

import biasedmin as bm


def random_digraph(seed: int, n: int, m: int, directed: bool, weights) -> nx.DiGraph:
    """Arcs i -> j (both ways when undirected) with weights drawn from ``weights``; ``edges`` kept on G."""
    rng = np.random.default_rng(seed)
    G = nx.DiGraph()
    G.add_nodes_from(range(n))
    edges = {}
    for a, b in rng.integers(0, n, (m, 2)).tolist():
        if a != b and (a, b) not in edges and (directed or (b, a) not in edges):
            edges[a, b] = weights[int(rng.integers(0, len(weights)))]
    for (a, b), w in edges.items():
        G.add_edge(a, b, w=w)
        if not directed:
            G.add_edge(b, a, w=w)
    G.graph["edges"] = edges
    return G


def to_graph(G: nx.DiGraph, n: int, directed: bool) -> bm.Graph:
    (u, v), w = zip(*G.graph["edges"], strict=True), list(G.graph["edges"].values())
    return bm.Graph.from_edges(list(u), list(v), [float(x) for x in w], n_nodes=n, directed=directed)


def check_field(field, dist, paths, nodes, leaders, float_dist=None):
    """Every field method from every node against the exact reference (``dist``, ``paths``)."""
    for node in nodes:
        if node not in dist:
            assert math.isinf(field.distance(node))
            with pytest.raises(bm.UnreachableError):
                field.path(node)
            with pytest.raises(bm.UnreachableError):
                next(field.all_paths(node))
            continue
        want = paths(node)
        ref = float(dist[node]) if float_dist is None else float_dist[node]
        assert field.distance(node) == pytest.approx(ref, rel=1e-12)
        if node in leaders:
            assert field.parents(node) == [] and field.path(node) == [node] and want == {(node,)}
            continue
        assert sorted(field.parents(node)) == sorted({p[1] for p in want}), node
        got = [tuple(p) for p in field.all_paths(node)]
        assert len(got) == len(set(got)) and set(got) == want, node
        p = field.path(node)
        assert tuple(p) in want and field.destination(node) == p[-1] in leaders
        # the field's exact fixed point and its path: the length is the distance, bit for bit
        assert field.path_length(p) == field.distance(node)


@pytest.mark.parametrize("directed", [False, True])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_graph_field_against_networkx(seed, directed):
    n = 40
    G = random_digraph(seed, n, 70, directed, weights=[1, 2, 3])
    apart = {37, 38, 39}  # a part without a leader: cut off, then joined within itself
    G.remove_edges_from([e for e in G.edges if apart & set(e)])
    G.graph["edges"] = {e: w for e, w in G.graph["edges"].items() if not apart & set(e)}
    for a, b in ((37, 38), (38, 39)):
        G.graph["edges"][a, b] = 2
        G.add_edge(a, b, w=2)
        if not directed:
            G.add_edge(b, a, w=2)
    leaders = [0, 7]
    field = bm.solve(to_graph(G, n, directed), leaders)
    dist, paths = shortest_paths_to_nearest(G, leaders)
    assert len(dist) < n  # an unreachable part
    ref = np.array([dist.get(i, np.inf) for i in range(n)], dtype=float)
    np.testing.assert_array_equal(field.distances, ref)
    np.testing.assert_array_equal(field.leaders, np.isin(np.arange(n), leaders))
    check_field(field, dist, paths, range(n), set(leaders))


@pytest.mark.parametrize("directed", [False, True])
def test_float_ties_are_the_ties_of_real_arithmetic(directed):
    """Weights 0.1, 0.2, 0.3: the field's ties are those of exact Fractions, not of float equality."""
    seen_ties = 0
    for seed in range(4):
        G = random_digraph(seed, 30, 90, directed, weights=["0.1", "0.2", "0.3"])
        exact = nx.DiGraph()
        exact.add_nodes_from(G)
        exact.add_edges_from((a, b, {"w": Fraction(d["w"])}) for a, b, d in G.edges(data=True))
        field = bm.solve(to_graph(G, 30, directed), [0])
        dist, paths = shortest_paths_to_nearest(exact, [0])
        check_field(field, dist, paths, range(30), {0})
        seen_ties += sum(len(paths(i)) > 1 for i in dist)
    assert seen_ties > 0


def grid_case(seed: int, shape, density: float):
    rng = np.random.default_rng(seed)
    free = rng.random(shape) < density
    free[0, 0] = free[-1, -1] = True
    return free


@pytest.mark.parametrize("connectivity, corner_cutting", [(4, False), (8, False), (8, True)])
@pytest.mark.parametrize("seed", [0, 1])
def test_grid_field_against_networkx_in_exact_arithmetic(seed, connectivity, corner_cutting):
    free = grid_case(seed, (7, 9), 0.8)
    free[3, :] = False  # a wall with one door: ties on both sides, an unreachable pocket below row 5
    free[3, 4] = True
    free[5:, 6] = False
    free[6, 7:] = True
    free[5, 7:] = False
    free[2, 8] = True
    grid = bm.GridMap(free, connectivity=connectivity, corner_cutting=corner_cutting)
    leaders = [(0, 0), (2, 8)]
    field = bm.solve(grid, leaders)
    dist, paths = shortest_paths_to_nearest(grid_nx(free, connectivity, corner_cutting, exact=True), leaders)
    fdist = {c: d for c, d in nx.multi_source_dijkstra_path_length(
        grid_nx(free, connectivity, corner_cutting).reverse(), leaders, weight="w").items()}
    assert field.distances.shape == free.shape
    assert np.isinf(field.distances[~free]).all()
    cells = [tuple(c) for c in np.argwhere(free).tolist()]
    assert any(c not in dist for c in cells)
    check_field(field, dist, paths, cells, set(leaders), fdist)
    for c in cells:
        if c in dist:
            for p in field.all_paths(c, limit=50):
                assert path_problems(free, p, corner_cutting, connectivity) == []


def test_grid_paths_scale_with_resolution():
    free = np.ones((6, 7), bool)
    free[2, 1:6] = False
    unit, quarter = (bm.solve(bm.GridMap(free, resolution=r), (0, 0)) for r in (1.0, 0.25))
    ref = nx.single_source_dijkstra_path_length(grid_nx(free, resolution=0.25).reverse(), (0, 0), weight="w")
    for c, d in ref.items():
        assert quarter.distance(c) == pytest.approx(d, rel=1e-12)
        assert quarter.path(c) == unit.path(c)  # scaling by a power of two changes no comparison
        assert quarter.path_length(quarter.path(c)) == quarter.distance(c)


def test_labelled_graph_takes_and_returns_labels():
    G = nx.Graph()
    G.add_weighted_edges_from([("a", "b", 1.0), ("b", "c", 2.0), ("a", "d", 2.0), ("d", "c", 1.0),
                               ("c", "e", 1.0), ("x", "y", 1.0)])
    g = bm.Graph.from_networkx(G)
    field = bm.solve(g, ["a"])
    assert g.labels == tuple(G)
    ref = nx.single_source_dijkstra_path_length(G, "a")
    for k, label in enumerate(g.labels):
        assert field.distances[k] == ref.get(label, np.inf)
    assert sorted(field.all_paths("e")) == sorted(p[::-1] for p in nx.all_shortest_paths(G, "a", "e", "weight"))
    assert sorted(field.parents("c")) == ["b", "d"] and field.parents("a") == []
    assert field.path("e")[0] == "e" and field.destination("e") == "a"
    assert field.path_length(["e", "c", "d", "a"]) == 4.0
    with pytest.raises(bm.UnreachableError, match="'x'"):
        field.path("x")
    with pytest.raises(bm.BiasedMinError, match="'nope'"):
        field.distance("nope")


def test_tuple_labels_of_a_networkx_grid_are_labels():
    G = nx.grid_2d_graph(4, 5)
    G.remove_nodes_from([(1, 1), (1, 2), (1, 3), (2, 3)])
    g = bm.Graph.from_networkx(G)
    leaders = [(0, 0), (3, 4)]
    field = bm.solve(g, leaders)
    H = G.to_directed()
    nx.set_edge_attributes(H, 1, "w")
    dist, paths = shortest_paths_to_nearest(H, leaders)
    check_field(field, dist, paths, list(G), set(leaders))


def test_path_length_sums_weights_and_refuses_non_edges():
    G = random_digraph(3, 15, 40, False, weights=[0.5, 1.25, 3.0])
    g = to_graph(G, 15, False)
    field = bm.solve(g, 0)
    walk = [0]
    rng = np.random.default_rng(0)
    for _ in range(8):  # any walk, not only shortest paths
        nbrs = list(G.successors(walk[-1]))
        if not nbrs:
            break
        walk.append(int(rng.choice(nbrs)))
    want = math.fsum(G[a][b]["w"] for a, b in zip(walk[:-1], walk[1:], strict=True))
    assert field.path_length(walk) == pytest.approx(want, rel=1e-15)
    a, b = next((a, b) for a in range(15) for b in range(15) if a != b and not G.has_edge(a, b))
    with pytest.raises(ValueError, match="not an edge"):
        field.path_length([a, b])
    grid_field = bm.solve(bm.GridMap(np.ones((3, 3), bool), connectivity=4), (0, 0))
    with pytest.raises(ValueError, match="not an edge"):
        grid_field.path_length([(0, 0), (1, 1)])  # a diagonal on a 4-connected grid


def test_all_paths_limit_and_simple_paths():
    free = np.ones((5, 5), bool)  # 4-connected open square: C(8, 4) = 70 shortest paths corner to corner
    field = bm.solve(bm.GridMap(free, connectivity=4), (0, 0))
    assert sum(1 for _ in field.all_paths((4, 4))) == math.comb(8, 4)
    assert len(list(field.all_paths((4, 4), limit=10))) == 10
    for p in field.all_paths((4, 4)):
        assert len(set(p)) == len(p) == 9
