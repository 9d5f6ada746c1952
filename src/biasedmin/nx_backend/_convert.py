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
from typing import Any

import numpy as np
import scipy.sparse as sp

from .._trees import FromSources

__all__ = ["BiasedMinGraph", "Prepared", "prepared", "convert_from_nx", "convert_to_nx"]


class Prepared:
    """One weighting of a graph: node order, the forward adjacency and its solver (and the reversed one)."""

    def __init__(self, nodes: list, index: dict, A: sp.csr_array) -> None:
        self.nodes, self.index, self.A = nodes, index, A
        self.node_array = np.fromiter(nodes, dtype=object, count=len(nodes))  # fancy-indexed into dict keys
        self.forward = FromSources(A, directed=True)
        self._backward: FromSources | None = None

    @property
    def backward(self) -> FromSources:
        """Distances to targets along the edges are distances from them along the reversed edges."""
        if self._backward is None:
            t = self.A.T.tocsr()
            t.sort_indices()
            self._backward = FromSources(t, directed=True)
        return self._backward

    def ids(self, nodes: list) -> np.ndarray:
        return np.fromiter((self.index[v] for v in nodes), dtype=np.int64, count=len(nodes))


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
    key = weight if (weight is None or isinstance(weight, str)) else None
    cached = bg._prepared.get(key) if key is not None or weight is None else None
    if cached is not None:
        return cached
    G = bg.G
    nodes = list(G)
    index = {v: k for k, v in enumerate(nodes)}
    u, v, w = _edges(G, index, weight)
    bad = ~np.isfinite(w) | (w < 0)
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise NotImplementedError(f"edge ({nodes[u[k]]!r}, {nodes[v[k]]!r}) has weight {w[k]}; the biasedmin "
                                  "backend needs finite weights >= 0")
    order = np.lexsort((w, v, u))  # per pair the smallest weight first: parallel edges keep the minimum
    u, v, w = u[order], v[order], w[order]
    first = np.ones(u.size, dtype=bool)
    first[1:] = (u[1:] != u[:-1]) | (v[1:] != v[:-1])
    u, v, w = u[first], v[first], w[first]
    n = len(nodes)
    indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(u, minlength=n), out=indptr[1:])
    A = sp.csr_array((w, v.astype(np.int32), indptr), shape=(n, n))
    prep = Prepared(nodes, index, A)
    if weight is None or isinstance(weight, str):
        bg._prepared[key] = prep
    return prep


def _edges(G: Any, index: dict, weight: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every direction of every edge as (tail ids, head ids, weights); hidden edges left out."""
    if callable(weight):
        return _edges_asked(G, index, weight)
    # a name (or None): networkx's edge view reads the attribute in C-speed loops; parallel edges come one
    # by one (the caller keeps the smallest) and an undirected edge once (mirrored here)
    data = G.edges(data=weight, default=1) if weight is not None else ((a, b, 1) for a, b in G.edges())
    a, b, w = zip(*data, strict=True) if G.number_of_edges() else ((), (), ())
    u = np.fromiter(map(index.__getitem__, a), dtype=np.int64, count=len(a))
    v = np.fromiter(map(index.__getitem__, b), dtype=np.int64, count=len(b))
    w = _floats(w)
    if not G.is_directed():
        u, v, w = np.concatenate([u, v]), np.concatenate([v, u]), np.concatenate([w, w])
    return u, v, w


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


