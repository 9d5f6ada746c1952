"""networkx graphs as the backend sees them: the nx graph kept, its adjacency prepared once per weight.

networkx caches the converted object on ``G.__networkx_cache__`` (and drops it when ``G`` changes), so a second
call on the same graph costs only the solve. The conversion follows networkx's own edge rules
(``_weight_function``): a string weight is the attribute with default 1, a MultiGraph takes the minimum over
parallel edges, a callable ``weight(u, v, data)`` is asked for every direction of every edge and ``None`` from
it hides the edge; ``weight=None`` means every edge counts 1. Self loops stay (a zero-weight one is a
predecessor of its node, as in networkx).
"""

from __future__ import annotations

from collections.abc import Callable, Hashable
from itertools import chain, compress
from operator import itemgetter, methodcaller
from typing import Any

import numpy as np
import scipy.sparse as sp

from .._trees import FromSources
from ..graph import nx_mirrors, nx_tails

__all__ = ["BiasedMinGraph", "Prepared", "prepared", "convert_from_nx", "convert_to_nx"]


class Prepared:
    """One weighting of a graph: node order, the forward adjacency and its solver (and the reversed one).

    ``ranged``: the nodes are the ints ``0 .. n-1`` in order (a graph from ``from_scipy_sparse_array``,
    ``convert_node_labels_to_integers``, ...), so a node is its own id and no label dict is needed.
    """

    def __init__(self, nodes: list, A: sp.csr_array, symmetric: bool, ranged: bool = False) -> None:
        self.nodes, self.A, self.ranged = nodes, A, ranged
        self._index: dict | None = None
        self._scans = 2  # the first lookups (a source, a target) scan the node list; later ones build the index
        self._node_array: np.ndarray | None = None
        self.forward = FromSources(A, directed=True, symmetric=symmetric)
        self._backward: FromSources | None = self.forward if symmetric else None

    @property
    def index(self) -> dict:
        """{node: id}, built on first use."""
        if self._index is None:
            self._index = dict(zip(self.nodes, range(len(self.nodes)), strict=True))
        return self._index

    @property
    def node_array(self) -> np.ndarray:
        """The nodes as an object array (fancy-indexed into dict keys), built on first use."""
        if self._node_array is None:
            self._node_array = np.fromiter(self.nodes, dtype=object, count=len(self.nodes))
        return self._node_array

    def labels(self, ids: np.ndarray) -> list:
        """The nodes of ``ids`` as a list (the ids themselves on a ranged graph: they are its nodes)."""
        return ids.tolist() if self.ranged else self.node_array[ids].tolist()

    @property
    def backward(self) -> FromSources:
        """Distances to targets along the edges are distances from them along the reversed edges."""
        if self._backward is None:
            t = self.A.T.tocsr()
            t.sort_indices()
            self._backward = FromSources(t, directed=True)
        return self._backward

    def id_of(self, node: Any) -> int | None:
        """The id of ``node``, None when it is not a node."""
        if self.ranged:
            try:
                k = int(node)
            except (TypeError, ValueError, OverflowError):
                return None
            return k if 0 <= k < len(self.nodes) and self.nodes[k] == node else None
        try:
            k = self._scan(node)
            return k if k is not None else self.index.get(node)
        except TypeError:  # unhashable: not a node
            return None

    def ids(self, nodes: list) -> np.ndarray:
        if self.ranged:  # a node equal to k (an int, a numpy int, 3.0 for 3) is node k
            ks = [self.id_of(v) for v in nodes]
            if None not in ks:
                return np.array(ks, dtype=np.int64)
        elif len(nodes) <= self._scans:
            ks = [self._scan(v) for v in nodes]
            if None not in ks:
                return np.array(ks, dtype=np.int64)
        return np.fromiter((self.index[v] for v in nodes), dtype=np.int64, count=len(nodes))

    def _scan(self, node: Any) -> int | None:
        """The id of ``node`` by a scan of the node list while no index is built and scans are left, else (or
        when it is not sure) None. A first call asks for one or two nodes: a C-level scan of 250k tuples costs
        about a tenth of building {node: id} (7 ms, not 70)."""
        if self._index is not None or self._scans <= 0:
            return None
        self._scans -= 1
        try:
            k = self.nodes.index(node)
        except ValueError:
            return None
        return k if hash(self.nodes[k]) == hash(node) else None  # the node a dict lookup would find


class BiasedMinGraph:
    """A networkx graph handed to the ``biasedmin`` backend (networkx's ``__networkx_backend__`` protocol)."""

    __networkx_backend__ = "biasedmin"

    def __init__(self, G: Any) -> None:
        self.G = G
        self._prepared: dict[Hashable, Prepared] = {}

    def is_directed(self) -> bool:
        return self.G.is_directed()

    def is_multigraph(self) -> bool:
        return self.G.is_multigraph()

    def __contains__(self, node: Any) -> bool:
        return node in self.G

    def __len__(self) -> int:
        return len(self.G)


def convert_from_nx(graph: Any, *, edge_attrs: Any = None, node_attrs: Any = None, preserve_edge_attrs: bool = False,
                    preserve_node_attrs: bool = False, preserve_graph_attrs: bool = False, name: str | None = None,
                    graph_name: str | None = None) -> BiasedMinGraph:
    """networkx's conversion hook: the graph is wrapped; its weights are read when a function asks for them."""
    return graph if isinstance(graph, BiasedMinGraph) else BiasedMinGraph(graph)


def convert_to_nx(obj: Any, *, name: str | None = None) -> Any:
    """networkx's hook back: the wrapped graph (results are plain dicts, lists and numbers already)."""
    return obj.G if isinstance(obj, BiasedMinGraph) else obj


def prepared(bg: BiasedMinGraph, weight: Any) -> Prepared:
    """The adjacency of ``bg`` under ``weight`` (cached per weight name; callables are asked each call).

    Raises NotImplementedError (networkx then runs its own code) for negative, NaN or infinite weights:
    BMC's equilibrium is a shortest-path distance only for finite weights >= 0.
    """
    cacheable = weight is None or isinstance(weight, str)
    if cacheable and weight in bg._prepared:
        return bg._prepared[weight]
    G = bg.G
    nodes = list(G)
    n = len(nodes)
    # nodes 0 .. n-1 in order: a neighbour key is its own id (no label dict to build or probe)
    ranged = set(map(type, nodes)) == {int} and nodes == list(range(n))
    # a networkx Graph's entries pair up by their shared data dict: no label hashed (nor, on ranged nodes,
    # any key object read: 0.8 s of a 1e6-node road graph's 2.5 s) and the rows stay in order (no COO sort)
    tails = None if callable(weight) else nx_tails(G._adj)
    mirror = None if tails is None else nx_mirrors(G, nodes, tails)
    index = None if ranged or mirror is not None else dict(zip(nodes, range(n), strict=True))  # C-level zip
    u, v, w = _edges(G, index, weight, tails, mirror)
    bad = ~np.isfinite(w) | (w < 0)
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise NotImplementedError(f"edge ({nodes[u[k]]!r}, {nodes[v[k]]!r}) has weight {w[k]}; the biasedmin "
                                  "backend needs finite weights >= 0")
    # one entry per (tail, head): networkx keeps a node's neighbours in one dict (a MultiGraph's parallel
    # edges in one keyed dict, reduced in _edges)
    if u.size and np.any(u[1:] < u[:-1]):  # the undirected halves (see _edges): a counting sort by tail
        A = sp.csr_array((w, (u, v)), shape=(n, n))
        A.indices = A.indices.astype(np.int32, copy=False)
    else:
        indptr = np.zeros(n + 1, dtype=np.int64)
        np.cumsum(np.bincount(u, minlength=n), out=indptr[1:])
        A = sp.csr_array((w, v.astype(np.int32), indptr), shape=(n, n))
    # an undirected graph read by attribute name is symmetric (both directions share one data dict)
    symmetric = not G.is_directed() and not callable(weight)
    prep = Prepared(nodes, A, symmetric, ranged)
    prep._index = index
    if cacheable:
        bg._prepared[weight] = prep
    return prep


def _edges(G: Any, index: dict | None, weight: Any, u: np.ndarray | None,
           mirror: tuple[np.ndarray, np.ndarray] | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every direction of every edge as (tail ids, head ids, weights); hidden edges left out. ``index``:
    {node: id}, None when the nodes are their own ids or ``mirror`` (:func:`biasedmin.graph.nx_mirrors`)
    gives the heads; ``u``: :func:`biasedmin.graph.nx_tails` (None for a weight callable)."""
    if callable(weight):
        return _edges_asked(G, index if index is not None else {k: k for k in range(len(G))}, weight)
    # a name (or None): C-level iteration over the adjacency dicts (itertools.chain, compress, map,
    # operator): no Python step per edge. What dominates is reading networkx's scattered dicts, so each
    # is read once: the neighbour keys, then (undirected) the data dict of one direction of each edge only.
    adj = G._adj
    if mirror is not None:  # rows in adjacency order: the head of an entry is the tail of its mirror
        return u, u[mirror[0]], _mirrored_weights(weight, *mirror)
    keys = chain.from_iterable(adj.values())
    v = np.fromiter(keys if index is None else map(index.__getitem__, keys), dtype=np.int64, count=u.size)
    if weight is None:
        return u, v, np.ones(u.size)
    datas = chain.from_iterable(map(dict.values, adj.values()))
    if G.is_multigraph():
        return u, v, _floats([min(e.get(weight, 1) for e in keyed.values()) for keyed in datas])
    if G.is_directed():
        return u, v, _weights(adj, weight, None, u.size)
    # undirected: G[a][b] is G[b][a] (one dict), so the entries a < b (and self loops) carry every weight
    half = v >= u
    wh = _weights(adj, weight, half, int(np.count_nonzero(half)))
    uh, vh = u[half], v[half]
    pair = uh != vh  # mirrored; a self loop is listed once
    return (np.concatenate([uh, vh[pair]]), np.concatenate([vh, uh[pair]]), np.concatenate([wh, wh[pair]]))


def _mirrored_weights(weight: str | None, mirror: np.ndarray, datas: np.ndarray) -> np.ndarray:
    """The weights of all entries, read from the first of each mirrored pair only (one dict per edge)."""
    if weight is None:
        return np.ones(mirror.size)
    half = mirror >= np.arange(mirror.size)
    w = np.empty(mirror.size)
    w[half] = _read(weight, lambda: compress(datas, half), int(np.count_nonzero(half)))
    rest = ~half
    w[rest] = w[mirror[rest]]
    return w


def _weights(adj: dict, weight: str, half: np.ndarray | None, count: int) -> np.ndarray:
    """The ``weight`` attribute of every data dict of ``adj`` (only where ``half``), 1 where it is missing."""
    def datas() -> Any:
        it = chain.from_iterable(map(dict.values, adj.values()))
        return it if half is None else compress(it, half)

    return _read(weight, datas, count)


def _read(weight: str, datas: Callable[[], Any], count: int) -> np.ndarray:
    """The ``weight`` attribute of the data dicts ``datas()`` yields, 1 where it is missing.

    ``itemgetter`` reads a dict 5x faster than ``methodcaller("get", ...)`` (no method lookup per edge); a
    missing attribute (KeyError) sends the read to ``get`` with networkx's default."""
    try:
        return np.fromiter(map(itemgetter(weight), datas()), dtype=np.float64, count=count)
    except KeyError:
        return _floats(list(map(methodcaller("get", weight, 1), datas())))
    except (TypeError, ValueError):
        raise NotImplementedError("edge weights that are not numbers: left to networkx") from None


def _edges_asked(G: Any, index: dict, fn: Callable[[Any, Any, dict], Any]) -> tuple:
    """A weight callable is asked, as networkx asks it, for each direction ``fn(u, v, G[u][v])``."""
    us, vs, ws = [], [], []
    for a, nbrs in G._adj.items():
        ia = index[a]
        for b, data in nbrs.items():
            c = fn(a, b, data)
            if c is None:
                continue
            us.append(ia)
            vs.append(index[b])
            ws.append(c)
    return np.array(us, dtype=np.int64), np.array(vs, dtype=np.int64), _floats(ws)


def _floats(values: Any) -> np.ndarray:
    try:
        return np.asarray(values, dtype=np.float64).reshape(-1)
    except (TypeError, ValueError):
        raise NotImplementedError("edge weights that are not numbers: left to networkx") from None


