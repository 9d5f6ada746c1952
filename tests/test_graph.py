import networkx as nx
import numpy as np
import pytest
import scipy.sparse as sp
from numpy.testing import assert_array_equal

import biasedmin as bm
from biasedmin.graph import _nx_arrays, nx_mirrors, nx_tails


def test_from_edges_undirected_stores_both_directions():
    g = bm.Graph.from_edges([0, 1], [1, 2], [2.0, 3.0])
    A = g.to_scipy().toarray()
    assert np.array_equal(A, A.T)
    assert A[0, 1] == 2.0 and A[2, 1] == 3.0
    assert g.n_nodes == 3 and g.n_edges == 2 and not g.directed


def test_from_edges_directed_and_reverse():
    g = bm.Graph.from_edges([0, 1], [1, 2], [2.0, 3.0], directed=True)
    assert g.n_edges == 2
    assert g.to_scipy()[0, 1] == 2.0 and g.to_scipy()[1, 0] == 0.0
    r = g.reverse()
    assert r.to_scipy()[1, 0] == 2.0 and r.to_scipy()[2, 1] == 3.0


def test_graph_is_immutable():
    g = bm.Graph.from_edges([0], [1], [1.0])
    with pytest.raises(ValueError):
        g.weights[0] = 5.0


@pytest.mark.parametrize(
    "kwargs, fragment",
    [
        (dict(sources=[0, 1], targets=[1, 2], weights=[1.0, np.nan]), "edge 1 (1 -> 2): weight nan is not finite"),
        (dict(sources=[0, 1], targets=[1, 2], weights=[1.0, np.inf]), "edge 1 (1 -> 2): weight inf is not finite"),
        (dict(sources=[0, 1], targets=[1, 2], weights=[1.0, -2.0]), "edge 1 (1 -> 2): weight -2.0 is negative"),
        (dict(sources=[0, 5], targets=[1, 2], weights=[1.0, 1.0], n_nodes=3), "edge 1 (5 -> 2): node id out of range"),
        (dict(sources=[0, -1], targets=[1, 2], weights=[1.0, 1.0]), "edge 1 (-1 -> 2): node id out of range"),
        (dict(sources=[0, 1], targets=[1], weights=[1.0]), "sources has 2 entries but targets has 1"),
        (dict(sources=[0, 1], targets=[1, 2], weights=[1.0]), "weights has 1 entries but there are 2 edges"),
        (dict(sources=[0, 1], targets=[1, 0], weights=[1.0, 2.0]), "asymmetric weights on an undirected graph"),
        (dict(sources=[], targets=[], weights=[]), "empty graph"),
        (dict(sources=[], targets=[], weights=[], n_nodes=0), "empty graph"),
        (dict(sources=[0, 2], targets=[1, 2], weights=[1.0, 1.0]), "edge 1 (2 -> 2): self loop"),
        (dict(sources=[0.5], targets=[1], weights=[1.0]), "sources must be integer node ids"),
    ],
)
def test_from_edges_errors_name_the_culprit(kwargs, fragment):
    with pytest.raises(bm.GraphError) as info:
        bm.Graph.from_edges(**kwargs)
    assert fragment in str(info.value)


def test_directed_parallel_edges_with_different_weights_rejected():
    with pytest.raises(bm.GraphError, match=r"parallel edges: pair \(0, 1\)"):
        bm.Graph.from_edges([0, 0], [1, 1], [1.0, 2.0], directed=True)


def test_duplicate_undirected_edge_same_weight_is_one_edge():
    g = bm.Graph.from_edges([0, 1], [1, 0], [2.0, 2.0])
    assert g.n_edges == 1


def test_input_arrays_not_modified():
    u, v, w = np.array([2, 0]), np.array([1, 1]), np.array([3.0, 1.0])
    bm.Graph.from_edges(u, v, w)
    assert u.tolist() == [2, 0] and v.tolist() == [1, 1] and w.tolist() == [3.0, 1.0]


def test_from_scipy_roundtrip_and_errors():
    A = sp.random(30, 30, density=0.2, random_state=1, format="csr")
    A.data += 0.5
    A = A + A.T
    A.setdiag(0)
    A.eliminate_zeros()
    g = bm.Graph.from_scipy(A)
    assert abs(g.to_scipy() - A).max() == 0
    with pytest.raises(bm.GraphError, match="asymmetric"):
        bm.Graph.from_scipy(sp.csr_array(np.array([[0, 1.0], [2.0, 0]])))
    with pytest.raises(bm.GraphError, match="square"):
        bm.Graph.from_scipy(sp.csr_array(np.ones((2, 3))))
    explicit_zero = sp.csr_array((np.array([0.0, 0.0]), np.array([1, 0]), np.array([0, 1, 2])), shape=(2, 2))
    zero = bm.Graph.from_scipy(explicit_zero)  # a zero-weight edge, as in scipy
    assert zero.n_edges == 1 and zero.min_weight == 0.0 and bm.solve(zero, 0).distances.tolist() == [0.0, 0.0]
    with pytest.raises(bm.GraphError, match="scipy sparse"):
        bm.Graph.from_scipy("not a matrix")
    assert bm.Graph.from_scipy([[0, 1], [1, 0]]).n_edges == 1  # nested lists are dense input, as in scipy
    gd = bm.Graph.from_scipy(sp.csr_array(np.array([[0, 1.0], [2.0, 0]])), directed=True)
    assert gd.directed and gd.n_edges == 2


def test_from_networkx():
    G = nx.Graph()
    G.add_edge("a", "b", weight=2.0)
    G.add_edge("b", "c", weight=0.5)
    g = bm.Graph.from_networkx(G)
    assert g.n_nodes == 3 and g.to_scipy()[1, 2] == 0.5
    D = nx.DiGraph([(0, 1)])
    assert bm.Graph.from_networkx(D).directed
    G.add_edge("c", "d", weight=-1)
    with pytest.raises(bm.GraphError, match="edge 2 \\(c -> d\\): weight -1.0 is negative"):
        bm.Graph.from_networkx(G)


@pytest.mark.parametrize("kind", [nx.Graph, nx.DiGraph])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_from_networkx_fast_read_equals_the_per_edge_loop(kind, seed):
    """Weights read by name go through C-level iteration; a callable with the same rule goes through the
    per-edge loop: the same graph bit for bit (self loops dropped, missing attributes default, labels), and the
    same error naming the same edge."""
    rng = np.random.default_rng(seed)
    G = kind()
    G.add_nodes_from(f"n{k}" for k in rng.permutation(40))
    names = list(G)
    for _ in range(120):
        a, b = names[rng.integers(40)], names[rng.integers(40)]
        attrs = {} if rng.random() < 0.2 else {"w": [1, 2.5, np.float64(0.25), np.int64(3)][rng.integers(4)]}
        G.add_edge(a, b, **attrs)
    for weight, default in (("w", 1.0), ("w", 2.0), (None, 1.5)):
        def same(u, v, d, weight=weight, default=default):
            return default if weight is None else d.get(weight, default)

        index = {x: k for k, x in enumerate(names)}
        looked_up = _nx_arrays(G, G._adj, index, weight, default)
        assert looked_up is not None  # the fast read is the one taken
        # an undirected nx.Graph's heads come from the data dicts both ends share: the same arrays
        assert (nx_mirrors(G, names, nx_tails(G._adj)) is not None) == (kind is nx.Graph)
        for x, y in zip(_nx_arrays(G, G._adj, None, weight, default, names), looked_up, strict=True):
            assert_array_equal(x, y)
        fast = bm.Graph.from_networkx(G, weight=weight, default=default)
        slow = bm.Graph.from_networkx(G, weight=same, default=default)
        for x, y in ((fast.indptr, slow.indptr), (fast.indices, slow.indices), (fast.weights, slow.weights)):
            assert_array_equal(x, y)
        assert fast.labels == slow.labels == tuple(names) and fast.directed == slow.directed
    a, b = names[3], names[7]
    G.add_edge(a, b, w=-2)
    with pytest.raises(bm.GraphError) as fast_err:
        bm.Graph.from_networkx(G, weight="w")
    with pytest.raises(bm.GraphError) as slow_err:
        bm.Graph.from_networkx(G, weight=lambda u, v, d: d.get("w", 1))
    assert str(fast_err.value) == str(slow_err.value) and "negative" in str(fast_err.value)
    G.add_edge(a, b, w="2")  # text: the loop names it
    with pytest.raises(bm.GraphError, match="not a number"):
        bm.Graph.from_networkx(G, weight="w")
    G.add_edge(a, b, w=None)  # None hides the edge, as in networkx
    assert bm.Graph.from_networkx(G, weight="w").n_edges == bm.Graph.from_networkx(
        G, weight=lambda u, v, d: d.get("w", 1)).n_edges
