"""The graph model: an immutable weighted graph in CSR form, validated once on construction.

Row ``i`` of the CSR lists the out-neighbours ``j`` of node ``i`` with weight ``w_ij``; a follower reads
exactly those neighbours, so its equilibrium state is the length of the shortest path *from* ``i`` to the
nearest destination along edges ``i -> j``. Undirected graphs store both directions.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import scipy.sparse as sp

from .errors import GraphError

__all__ = ["Graph"]


def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.ascontiguousarray(a)
    a.flags.writeable = False
    return a


class Graph:
    """A weighted graph for biased min-consensus, stored as CSR arrays.

    Build it with :meth:`from_edges`, :meth:`from_scipy` or :meth:`from_networkx`; every constructor checks
    the input once (finite, strictly positive weights; ids in range; symmetric weights when undirected; no
    self loops) and raises :class:`~biasedmin.GraphError` naming the offending edge.

    Attributes
    ----------
    indptr, indices, weights : numpy.ndarray
        CSR arrays (int64, int32, float64), read-only. Row ``i`` holds the edges ``i -> j``.
    n_nodes, n_edges : int
        Number of nodes and of stored directed edges (an undirected edge counts once).
    directed : bool

    Examples
    --------
    >>> import biasedmin as bm
    >>> g = bm.Graph.from_edges([0, 1], [1, 2], [1.0, 2.5])
    >>> g.n_nodes, g.n_edges, g.directed
    (3, 2, False)
    """

    __slots__ = ("indptr", "indices", "weights", "n_nodes", "directed", "_reverse", "_engine_cache", "__weakref__")

    def __init__(self, indptr: np.ndarray, indices: np.ndarray, weights: np.ndarray, directed: bool) -> None:
        # Trusted constructor: callers have validated; use the from_* class methods.
        self.indptr = _frozen(np.asarray(indptr, dtype=np.int64))
        self.indices = _frozen(np.asarray(indices, dtype=np.int32))
        self.weights = _frozen(np.asarray(weights, dtype=np.float64))
        self.n_nodes = int(self.indptr.shape[0] - 1)
        self.directed = bool(directed)
        self._reverse: Graph | None = None
        self._engine_cache: dict = {}  # derived structures engines keep (the arrays are read-only)

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_edges(
        cls,
        sources: Sequence[int] | np.ndarray,
        targets: Sequence[int] | np.ndarray,
        weights: Sequence[float] | np.ndarray | None = None,
        n_nodes: int | None = None,
        directed: bool = False,
    ) -> Graph:
        """Build a graph from parallel arrays of edge end points and weights.

        Parameters
        ----------
        sources, targets : array_like of int
            Edge ``k`` goes from ``sources[k]`` to ``targets[k]``.
        weights : array_like of float, optional
            Strictly positive finite weights (default: all 1).
        n_nodes : int, optional
            Number of nodes; default ``max(id) + 1``. Nodes without edges are allowed.
        directed : bool
            If False each edge is usable both ways; an edge listed in both directions (or twice) must carry
            the same weight.

        Examples
        --------
        >>> import biasedmin as bm
        >>> bm.Graph.from_edges([0, 0], [1, 2], [1.0, 4.0], n_nodes=4).n_nodes
        4
        """
        u = _as_ids(sources, "sources")
        v = _as_ids(targets, "targets")
        if u.shape != v.shape:
            raise GraphError(f"sources has {u.size} entries but targets has {v.size}; they must match")
        if weights is None:
            w = np.ones(u.shape, dtype=np.float64)
        else:
            try:
                w = np.asarray(weights, dtype=np.float64).ravel()
            except (TypeError, ValueError) as exc:
                raise GraphError(f"weights must be numbers: {exc}") from None
            if w.shape != u.shape:
                raise GraphError(f"weights has {w.size} entries but there are {u.size} edges; they must match")
        if n_nodes is None:
            if u.size == 0:
                raise GraphError("empty graph: no edges and no n_nodes given")
            n_nodes = int(max(u.max(), v.max())) + 1
        n_nodes = int(n_nodes)
        if n_nodes <= 0:
            raise GraphError(f"empty graph: n_nodes={n_nodes}; a graph needs at least one node")
        from ._memory import require

        # indptr (int64) + states, parents and work arrays of a solve: ~32 bytes per node
        require(32.0 * n_nodes, f"a graph of {n_nodes:,} nodes (largest node id {n_nodes - 1})", GraphError)
        _check_edges(u, v, w, n_nodes)
        return cls._build(u, v, w, n_nodes, directed)

    @classmethod
    def from_scipy(cls, A: Any, directed: bool = False) -> Graph:
        """Build a graph from a square scipy sparse matrix or array (``A[i, j] = w_ij``, edge i -> j).

        Stored entries are edges, so an explicit zero is an (invalid) zero-weight edge and is reported.
        A dense numpy array is accepted too; there 0 means "no edge" (as in scipy.sparse.csgraph).
        Diagonal entries (self loops) are ignored: in BMC a node is not its own neighbour.

        Examples
        --------
        >>> import numpy as np, scipy.sparse as sp, biasedmin as bm
        >>> A = sp.csr_array(np.array([[0, 2.0], [2.0, 0]]))
        >>> bm.Graph.from_scipy(A).n_edges
        1
        """
        if isinstance(A, np.ndarray):
            if A.ndim != 2:
                raise GraphError(f"a dense adjacency must be 2-D, got shape {A.shape}")
            A = sp.coo_array(A)
        elif sp.issparse(A):
            A = sp.coo_array(A)
        else:
            raise GraphError(f"from_scipy expects a scipy sparse matrix or a 2-D array, got {type(A).__name__}")
        if A.shape[0] != A.shape[1]:
            raise GraphError(f"adjacency must be square, got shape {A.shape}")
        if A.shape[0] == 0:
            raise GraphError("empty graph: the adjacency has no rows")
        off = A.row != A.col  # the diagonal is ignored: a node is not its own neighbour
        u = A.row[off].astype(np.int64)
        v = A.col[off].astype(np.int64)
        w = A.data[off].astype(np.float64)
        _check_edges(u, v, w, A.shape[0])
        return cls._build(u, v, w, A.shape[0], directed)

    @classmethod
    def from_networkx(cls, G: Any, weight: str = "weight", default: float = 1.0) -> Graph:
        """Build a graph from a networkx graph; nodes are numbered in ``G``'s node order.

        Returns the graph; the node labels are in :attr:`labels` order of ``list(G)``.

        Examples
        --------
        >>> import networkx as nx, biasedmin as bm
        >>> bm.Graph.from_networkx(nx.path_graph(4)).n_edges
        3
        """
        nodes = list(G)
        if not nodes:
            raise GraphError("empty graph: the networkx graph has no nodes")
        index = {node: k for k, node in enumerate(nodes)}
        edges = [e for e in G.edges(data=True) if e[0] != e[1]]  # self loops ignored, as in from_scipy
        u = np.fromiter((index[a] for a, _, _ in edges), dtype=np.int64, count=len(edges))
        v = np.fromiter((index[b] for _, b, _ in edges), dtype=np.int64, count=len(edges))
        try:
            w = np.array([float(d.get(weight, default)) for _, _, d in edges], dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise GraphError(f"edge attribute {weight!r} must be a number: {exc}") from None
        directed = bool(G.is_directed())
        _check_edges(u, v, w, len(nodes), labels=nodes)
        return cls._build(u, v, w, len(nodes), directed)

    @classmethod
    def _build(cls, u: np.ndarray, v: np.ndarray, w: np.ndarray, n: int, directed: bool) -> Graph:
        if not directed:
            # Both directions; a pair listed twice must agree, which _dedupe checks.
            u, v = np.concatenate([u, v]), np.concatenate([v, u])
            w = np.concatenate([w, w])
        u, v, w = _dedupe(u, v, w, directed)
        order = np.lexsort((v, u))
        u, v, w = u[order], v[order], w[order]
        indptr = np.zeros(n + 1, dtype=np.int64)
        np.cumsum(np.bincount(u, minlength=n), out=indptr[1:])
        return cls(indptr, v, w, directed)

    # ------------------------------------------------------------------ queries
    @property
    def n_edges(self) -> int:
        """Number of edges (undirected edges counted once)."""
        m = int(self.indices.shape[0])
        return m if self.directed else m // 2

    def neighbors(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """Out-neighbours of node ``i`` and the weights ``w_ij``."""
        a, b = self.indptr[i], self.indptr[i + 1]
        return self.indices[a:b], self.weights[a:b]

    def to_scipy(self) -> sp.csr_array:
        """The CSR adjacency as a scipy sparse array (``A[i, j] = w_ij``)."""
        return sp.csr_array((self.weights, self.indices, self.indptr), shape=(self.n_nodes, self.n_nodes))

    def __getstate__(self) -> tuple:
        # the arrays only: caches (reverse graph, engine structures) are rebuilt where they are needed
        return self.indptr, self.indices, self.weights, self.directed

    def __setstate__(self, state: tuple) -> None:
        self.__init__(*state)

    def reverse(self) -> Graph:
        """The graph with every edge reversed (itself when undirected), cached."""
        if not self.directed:
            return self
        if self._reverse is None:
            t = self.to_scipy().T.tocsr()
            t.sort_indices()
            self._reverse = Graph(t.indptr, t.indices, t.data, True)
        return self._reverse

    def __repr__(self) -> str:
        kind = "directed" if self.directed else "undirected"
        return f"Graph({kind}, n_nodes={self.n_nodes}, n_edges={self.n_edges})"


def _as_ids(a: Any, name: str) -> np.ndarray:
    try:
        arr = np.asarray(a)
    except Exception as exc:  # noqa: BLE001 - any conversion failure is the user's input
        raise GraphError(f"{name} must be integer node ids: {exc}") from None
    arr = arr.ravel()
    if arr.size and not np.issubdtype(arr.dtype, np.integer):
        if np.issubdtype(arr.dtype, np.floating) and np.all(np.isfinite(arr)) and np.all(arr == np.round(arr)):
            arr = arr.astype(np.int64)
        else:
            bad = int(np.argmax(~np.isfinite(arr) | (arr != np.round(arr)))) if arr.dtype.kind == "f" else 0
            raise GraphError(f"{name} must be integer node ids; entry {bad} is {arr[bad]!r}")
    return arr.astype(np.int64)


def _check_edges(u: np.ndarray, v: np.ndarray, w: np.ndarray, n: int, labels: list | None = None) -> None:
    def name(k: int) -> str:
        a, b = (labels[u[k]], labels[v[k]]) if labels is not None else (int(u[k]), int(v[k]))
        return f"edge {k} ({a} -> {b})"

    for arr in (u, v):
        bad = np.flatnonzero((arr < 0) | (arr >= n))
        if bad.size:
            k = int(bad[0])
            raise GraphError(f"edge {k} ({int(u[k])} -> {int(v[k])}): node id out of range 0..{n - 1}")
    bad = np.flatnonzero(~np.isfinite(w))
    if bad.size:
        k = int(bad[0])
        raise GraphError(f"{name(k)}: weight {w[k]} is not finite; weights must be finite and > 0")
    bad = np.flatnonzero(w <= 0)
    if bad.size:
        k = int(bad[0])
        raise GraphError(f"{name(k)}: weight {w[k]} is not > 0; biased min-consensus needs w_ij > 0")
    bad = np.flatnonzero(u == v)
    if bad.size:
        k = int(bad[0])
        raise GraphError(f"{name(k)}: self loop; a node is not its own neighbour in BMC")


def _dedupe(u: np.ndarray, v: np.ndarray, w: np.ndarray, directed: bool):
    if u.size == 0:
        return u, v, w
    order = np.lexsort((w, v, u))
    u, v, w = u[order], v[order], w[order]
    same = (u[1:] == u[:-1]) & (v[1:] == v[:-1])
    clash = same & (w[1:] != w[:-1])
    if np.any(clash):
        k = int(np.flatnonzero(clash)[0])
        a, b = int(u[k]), int(v[k])
        what = "parallel edges" if directed else "asymmetric weights on an undirected graph"
        raise GraphError(
            f"{what}: pair ({a}, {b}) has weights {w[k]} and {w[k + 1]}; "
            + ("use directed=True or give each pair one weight" if not directed else "give each edge one weight")
        )
    keep = np.concatenate([[True], ~same])
    return u[keep], v[keep], w[keep]
