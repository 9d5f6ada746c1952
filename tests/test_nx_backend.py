"""The networkx backend ``biasedmin``: networkx's own suite through it, and checks against networkx itself."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import networkx as nx
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from biasedmin.nx_backend import FUNCTIONS, backend, get_info
from biasedmin.nx_backend._convert import BiasedMinGraph

HERE = Path(__file__).resolve().parent


def _registered() -> bool:
    from importlib.metadata import entry_points

    return any(ep.name == "biasedmin" for ep in entry_points(group="networkx.backends"))


needs_entry_point = pytest.mark.skipif(not _registered(), reason="biasedmin is not installed (pip install -e .)")


@needs_entry_point
def test_networkx_own_shortest_path_suite_passes_through_the_backend():
    """networkx's ``algorithms/shortest_paths`` tests in its backend-testing mode: every graph converted to
    ours, every function we implement answered by us (the others fall back to networkx): 0 failures."""
    nx_dir = Path(nx.__file__).resolve().parent
    env = dict(os.environ, NETWORKX_TEST_BACKEND="biasedmin", NETWORKX_FALLBACK_TO_NX="True",
               PYTHONPATH=os.pathsep.join([str(HERE), os.environ.get("PYTHONPATH", "")]))
    proc = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "_nx_count_plugin", "-p", "no:cacheprovider", "-W", "ignore",
         "-n", "0", f"--rootdir={nx_dir}", str(nx_dir / "algorithms" / "shortest_paths")],
        capture_output=True, text=True, env=env, cwd=nx_dir.parent, timeout=600)
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, out[-4000:]
    assert " failed" not in out and " error" not in out, out[-4000:]
    reached = int(out.split("BIASEDMIN_BACKEND_TESTS")[1].split()[0])
    assert reached >= 60, out[-2000:]  # 71 of 137 with networkx 3.6.1


@needs_entry_point
def test_dispatch_and_the_conversion_cache():
    G = nx.grid_2d_graph(6, 6)
    for u, v in G.edges:
        G.edges[u, v]["weight"] = 1 + (u[0] * 7 + v[1]) % 3
    want = nx.single_source_dijkstra_path_length(G, (0, 0))
    got = nx.single_source_dijkstra_path_length(G, (0, 0), backend="biasedmin")
    assert got == pytest.approx(want)
    cached = [v for v in G.__networkx_cache__.get("backends", {}).get("biasedmin", {}).values()]
    assert cached and all(isinstance(c, BiasedMinGraph) for c in cached)
    prepared = cached[0]._prepared["weight"]
    nx.single_source_dijkstra_path_length(G, (5, 5), backend="biasedmin")
    assert cached[0]._prepared["weight"] is prepared  # the second call reuses the converted adjacency
    with nx.config.backend_priority(algos=["biasedmin"]):
        assert nx.dijkstra_path_length(G, (0, 0), (5, 5)) == want[(5, 5)]


def test_every_function_is_networkxs_and_listed():
    info = get_info()
    names = {n for names in FUNCTIONS.values() for n in names}
    assert set(info["functions"]) == names
    for name in names:
        assert callable(getattr(backend, name))
        assert name in nx.utils.backends._registered_algorithms, name


@st.composite
def weighted_graphs(draw):
    n = draw(st.integers(1, 9))
    kind = draw(st.sampled_from([nx.Graph, nx.DiGraph, nx.MultiGraph, nx.MultiDiGraph]))
    G = kind()
    G.add_nodes_from(range(n))
    for _ in range(draw(st.integers(0, 3 * n))):
        u, v = draw(st.integers(0, n - 1)), draw(st.integers(0, n - 1))
        G.add_edge(u, v, weight=draw(st.sampled_from([0, 1, 2, 3, 0.5, 2.25])), cost=draw(st.integers(1, 4)))
    return G


def _path_weight(G, path, weight):
    fn = nx.algorithms.shortest_paths.weighted._weight_function(G, weight)
    return sum(fn(a, b, G[a][b]) for a, b in zip(path, path[1:], strict=False))


@settings(max_examples=150, deadline=None)
@given(weighted_graphs(), st.sampled_from(["weight", "cost", None]), st.sampled_from([None, 0, 1.5, 3]))
def test_single_source_matches_networkx(G, weight, cutoff):
    bg = BiasedMinGraph(G)
    s = 0
    kw = {"weight": weight} if weight is not None else {"weight": lambda a, b, d: 1}
    want_d, want_p = nx.single_source_dijkstra(G, s, cutoff=cutoff, **kw)
    got_d, got_p = backend.single_source_dijkstra(bg, s, cutoff=cutoff, **kw)
    assert got_d == pytest.approx(want_d) and set(got_p) == set(want_p)
    for v, p in got_p.items():
        assert p[0] == s and p[-1] == v
        assert _path_weight(G, p, kw["weight"]) == pytest.approx(want_d[v])
    want_pred, _ = nx.dijkstra_predecessor_and_distance(G, s, cutoff=cutoff, **kw)
    got_pred, _ = backend.dijkstra_predecessor_and_distance(bg, s, cutoff=cutoff, **kw)
    assert {k: sorted(v) for k, v in got_pred.items()} == {k: sorted(v) for k, v in want_pred.items()}


@settings(max_examples=100, deadline=None)
@given(weighted_graphs(), st.data())
def test_all_shortest_paths_and_bfs_match_networkx(G, data):
    bg = BiasedMinGraph(G)
    s, t = data.draw(st.integers(0, len(G) - 1)), data.draw(st.integers(0, len(G) - 1))
    for weight in (None, "weight"):
        try:
            # as a set: networkx yields [s] twice when s has a zero-weight self loop
            want = sorted(set(map(tuple, nx.all_shortest_paths(G, s, t, weight=weight))))
        except nx.NetworkXNoPath:
            with pytest.raises(nx.NetworkXNoPath):
                list(backend.all_shortest_paths(bg, s, t, weight=weight))
            continue
        got = [tuple(p) for p in backend.all_shortest_paths(bg, s, t, weight=weight)]
        assert len(got) == len(set(got)) and sorted(got) == want
    assert backend.single_source_shortest_path_length(bg, s) == nx.single_source_shortest_path_length(G, s)
    assert backend.single_target_shortest_path_length(bg, t) == dict(nx.single_target_shortest_path_length(G, t))
    assert backend.has_path(bg, s, t) == nx.has_path(G, s, t)


def test_weight_callable_hides_edges_and_labels_round_trip():
    G = nx.Graph()
    G.add_edge("a", "b", weight=1, hidden=True)
    G.add_edge("b", "c", weight=1)
    G.add_edge("a", "c", weight=5)
    fn = lambda u, v, d: None if d.get("hidden") else d["weight"]  # noqa: E731
    assert backend.dijkstra_path(BiasedMinGraph(G), "a", "c", weight=fn) == nx.dijkstra_path(G, "a", "c", weight=fn)
    assert backend.dijkstra_path(BiasedMinGraph(G), "a", "c") == ["a", "b", "c"]


def test_errors_are_networkxs():
    bg = BiasedMinGraph(nx.path_graph(3))
    with pytest.raises(nx.NodeNotFound):
        backend.single_source_dijkstra(bg, 7)
    bg2 = BiasedMinGraph(nx.Graph([(0, 1), (2, 3)]))
    with pytest.raises(nx.NetworkXNoPath):
        backend.dijkstra_path(bg2, 0, 3)
    with pytest.raises(ValueError, match="sources must not be empty"):
        backend.multi_source_dijkstra(bg, [])
    neg = nx.DiGraph()
    neg.add_edge(0, 1, weight=-1)
    with pytest.raises(NotImplementedError, match="weights >= 0"):
        backend.single_source_dijkstra(BiasedMinGraph(neg), 0)


@pytest.mark.parametrize("kind", [nx.Graph, nx.DiGraph])
def test_weights_read_by_name_missing_numpy_and_not_numbers(kind):
    """The attribute read (itemgetter, then ``get`` with networkx's default 1 where one is missing): numpy
    scalars and missing attributes as networkx reads them; a weight that is no number is left to networkx."""
    for missing in (False, True):
        G = kind()
        G.add_edge(0, 1, weight=np.float32(2.5))
        G.add_edge(0, 2, weight=np.int64(4))
        G.add_edge(1, 2, **({} if missing else {"weight": 1}))
        assert backend.single_source_dijkstra_path_length(BiasedMinGraph(G), 0) == \
            nx.single_source_dijkstra_path_length(G, 0)
        G.add_edge(2, 3, weight=[1])
        with pytest.raises(NotImplementedError):
            backend.single_source_dijkstra_path_length(BiasedMinGraph(G), 0)


@settings(max_examples=100, deadline=None)
@given(weighted_graphs(), st.sampled_from(["str", "shuffled", "range"]), st.sampled_from([None, 1.5]), st.data())
def test_labels_and_order_of_the_lengths(G, labels, cutoff, data):
    """Nodes that are not 0 .. n-1 in order (labels, ints in another order) go through the label dict, the
    others are their own ids; either way the lengths are networkx's, in the graph's node order."""
    n = len(G)
    if labels == "str":
        G = nx.relabel_nodes(G, {k: f"n{k}" for k in range(n)})
    elif labels == "shuffled":
        perm = data.draw(st.permutations(range(n)))
        H = G.__class__()
        H.add_nodes_from(perm)
        H.add_edges_from(G.edges(data=True))
        G = H
    s = data.draw(st.sampled_from(list(G)))
    got = backend.single_source_dijkstra_path_length(BiasedMinGraph(G), s, cutoff=cutoff)
    assert got == pytest.approx(nx.single_source_dijkstra_path_length(G, s, cutoff=cutoff))
    assert list(got) == [v for v in G if v in got] and set(map(type, got)) == set(map(type, G))
    t = data.draw(st.sampled_from(list(G)))
    try:
        want = nx.dijkstra_path_length(G, s, t)
    except nx.NetworkXNoPath:
        with pytest.raises(nx.NetworkXNoPath):
            backend.dijkstra_path_length(BiasedMinGraph(G), s, t)
    else:
        assert backend.dijkstra_path_length(BiasedMinGraph(G), s, t) == pytest.approx(want)


class _ThinGraph(nx.Graph):
    """networkx's own example of a subclass whose edges all share one data dict."""

    all_edge_dict = {"weight": 2}

    def single_edge_dict(self):
        return self.all_edge_dict

    edge_attr_dict_factory = single_edge_dict


def _triples(u, v, w):
    return sorted(zip(u.tolist(), v.tolist(), w.tolist(), strict=True))


@settings(max_examples=100, deadline=None)
@given(weighted_graphs(), st.sampled_from(["weight", None]), st.booleans())
def test_entries_paired_by_their_data_dict_match_the_label_lookup(G, weight, tuples):
    """An exact nx.Graph's entries are paired by the dict both ends share (no label hashed): the same
    edges and weights as the label lookup gives, self loops and isolated nodes included."""
    from biasedmin.graph import nx_mirrors as _mirrors
    from biasedmin.graph import nx_tails as _tails
    from biasedmin.nx_backend._convert import _edges

    if G.is_directed() or G.is_multigraph():
        G = nx.Graph(G)
    if tuples:
        G = nx.relabel_nodes(G, {k: (k % 3, f"n{k}") for k in G})
    nodes = list(G)
    tails = _tails(G._adj)
    mirror = _mirrors(G, nodes, tails)
    assert mirror is not None
    index = {x: k for k, x in enumerate(nodes)}
    looked_up = _edges(G, index, weight, tails)
    assert _triples(*_edges(G, None, weight, tails, mirror)) == _triples(*looked_up)
    # the mirror of an entry is the same edge from its other end, holding the same dict
    heads = np.array([index[b] for a in G._adj for b in G._adj[a]], dtype=np.int64)
    m = mirror[0]
    assert np.array_equal(tails[m], heads) and np.array_equal(heads[m], tails)
    assert all(a is b for a, b in zip(mirror[1], mirror[1][m], strict=True))


def test_pairing_is_refused_where_networkx_does_not_promise_it():
    from biasedmin.graph import nx_mirrors as _mirrors
    from biasedmin.graph import nx_tails as _tails

    def mirrors(G):
        return _mirrors(G, list(G), _tails(G._adj))

    thin = _ThinGraph([(0, 1), (1, 2), (2, 3)])  # one dict for every edge
    assert mirrors(thin) is None
    assert backend.single_source_dijkstra_path_length(BiasedMinGraph(thin), 0) == \
        nx.single_source_dijkstra_path_length(thin, 0)
    G = nx.Graph()
    G.add_edge("a", "b", weight=1)
    G.add_edge("b", "c", weight=2)
    assert mirrors(G) is not None
    assert mirrors(G.subgraph(["a", "b"])) is None  # a view: its adjacency is no dict
    assert mirrors(nx.DiGraph(G)) is None and mirrors(nx.MultiGraph(G)) is None
    hand = G.copy()
    hand._adj["a"]["c"] = hand._adj["a"]["b"]  # one dict twice in one row (written by hand, not by networkx)
    hand._adj["c"]["a"] = {"weight": 5}
    assert mirrors(hand) is None
    lone = G.copy()
    lone._adj["c"]["b"] = {"weight": 2}  # the two ends of b-c hold two dicts: neither is a self loop
    assert mirrors(lone) is None
    loop = G.copy()
    loop.add_edge("b", "b", weight=0)
    assert mirrors(loop) is not None


class _Alike:
    """Nodes that all compare equal but hash apart: a scan of the node list would find the wrong one."""

    def __init__(self, k):
        self.k = k

    def __eq__(self, other):
        return isinstance(other, _Alike)

    def __hash__(self):
        return hash(self.k)


def test_first_lookups_scan_the_nodes_and_agree_with_the_index():
    G = nx.Graph()
    nodes = [(i, j) for i in range(4) for j in range(4)]
    nx.add_path(G, nodes, weight=1.5)
    bg = BiasedMinGraph(G)
    got = backend.dijkstra_path_length(bg, (3, 3), (0, 2))  # source and target found by the scan
    assert got == nx.dijkstra_path_length(G, (3, 3), (0, 2))
    prep = bg._prepared["weight"]
    assert prep._index is None  # no label dict built for the first call
    assert backend.single_source_dijkstra_path_length(bg, (1, 1)) == nx.single_source_dijkstra_path_length(G, (1, 1))
    assert prep._index is not None
    odd = [_Alike(k) for k in range(5)]
    H = nx.Graph()
    nx.add_path(H, odd, weight=1)
    s = odd[3]
    got = backend.single_source_dijkstra_path_length(BiasedMinGraph(H), s)
    assert {x.k: d for x, d in got.items()} == {x.k: d for x, d in nx.single_source_dijkstra_path_length(H, s).items()}
