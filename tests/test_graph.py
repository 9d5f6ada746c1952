import networkx as nx
import numpy as np
import pytest
import scipy.sparse as sp

import biasedmin as bm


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
