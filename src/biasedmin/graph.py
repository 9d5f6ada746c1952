"""The graph model: an immutable weighted graph in CSR form, validated once on construction.

Row ``i`` of the CSR lists the out-neighbours ``j`` of node ``i`` with weight ``w_ij``; a follower reads
exactly those neighbours, so its equilibrium state is the length of the shortest path *from* ``i`` to the
nearest destination along edges ``i -> j``. Undirected graphs store both directions.
"""

from __future__ import annotations

import ctypes
from collections.abc import Callable, Hashable, Sequence
from itertools import chain, compress
from operator import itemgetter, methodcaller
from typing import Any

import numpy as np
import scipy.sparse as sp

from ._compile import njit
from .errors import GraphError

__all__ = ["Graph"]


def _frozen(a: np.ndarray) -> np.ndarray:
    # a read-only view: the caller's own array (a scipy matrix's, when nothing needed converting) stays writable
    a = np.ascontiguousarray(a).view()
    a.flags.writeable = False
    return a


class Graph:
    """A weighted graph for biased min-consensus, stored as CSR arrays.

    Build it with :meth:`from_edges`, :meth:`from_scipy` or :meth:`from_networkx`; every constructor checks
    the input once (finite weights >= 0; ids in range; symmetric weights when undirected; no self loops) and
    raises :class:`~biasedmin.GraphError` naming the offending edge.

    Attributes
    ----------
    indptr, indices, weights : numpy.ndarray
        CSR arrays (int64, int32, float64), read-only. Row ``i`` holds the edges ``i -> j``.
    n_nodes, n_edges : int
        Number of nodes and of stored directed edges (an undirected edge counts once).
    directed : bool
    labels : tuple or None
        The node labels in node order when the graph was built by :meth:`from_networkx` (node ``k`` is
        ``labels[k]``), else None. On a labelled graph :func:`biasedmin.solve` (and ``iterate``,
        ``simulate``, ``Consensus``) take destinations as labels, and the field's ``path``, ``all_paths``,
        ``parents``, ``distance`` and ``destination`` take and return labels; ``distances`` stays an array
        in node order.

    Examples
    --------
    >>> import biasedmin as bm
    >>> g = bm.Graph.from_edges([0, 1], [1, 2], [1.0, 2.5])
    >>> g.n_nodes, g.n_edges, g.directed
    (3, 2, False)
    """

    __slots__ = ("indptr", "indices", "weights", "n_nodes", "directed", "labels", "_label_ids", "_reverse",
                 "_engine_cache", "_min_weight", "__weakref__")

    def __init__(self, indptr: np.ndarray, indices: np.ndarray, weights: np.ndarray, directed: bool,
                 labels: Sequence[Hashable] | None = None) -> None:
        # Trusted constructor: callers have validated; use the from_* class methods.
        self.indptr = _frozen(np.asarray(indptr, dtype=np.int64))
        self.indices = _frozen(np.asarray(indices, dtype=np.int32))
        self.weights = _frozen(np.asarray(weights, dtype=np.float64))
        self.n_nodes = int(self.indptr.shape[0] - 1)
        self.directed = bool(directed)
        self.labels: tuple | None = None if labels is None else tuple(labels)
        self._label_ids: dict | None = None
        self._reverse: Graph | None = None
        self._engine_cache: dict = {}  # derived structures engines keep (the arrays are read-only)
        self._min_weight: float | None = None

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
                raise GraphError(_bad_weight(weights, u, v, exc)) from None
            if w.shape != u.shape:
                raise GraphError(f"weights has {w.size} entries but there are {u.size} edges; they must match")
        if n_nodes is None:
            if u.size == 0:
                raise GraphError("empty graph: no edges and no n_nodes given")
            n_nodes = int(max(u.max(), v.max())) + 1
        n_nodes = int(n_nodes)
        if n_nodes <= 0:
            raise GraphError(f"empty graph: n_nodes={n_nodes}; a graph needs at least one node")
        _require_nodes(n_nodes)
        _check_edges(u, v, w, n_nodes)
        return cls._build(u, v, w, n_nodes, directed)

    @classmethod
    def from_scipy(cls, A: Any, directed: bool = False, *, null_value: float | None = 0.0, nan_null: bool = True,
                   infinity_null: bool = True) -> Graph:
        """Build a graph from a square adjacency matrix (``A[i, j] = w_ij``, edge i -> j).

        The input follows scipy.sparse.csgraph's conventions:

        - **sparse** (any scipy sparse matrix or array): every stored entry is an edge. Duplicate entries of
          a non-canonical matrix (a COO matrix listing ``(i, j)`` twice) are summed, as ``A.tocsr()`` does.
          An explicit stored zero is a zero-weight edge (solved exactly by ``method="event"``, the default;
          the methods that need ``w_ij > 0`` refuse it); drop such entries with ``A.eliminate_zeros()`` if
          they mean "no edge".
        - **masked** (``numpy.ma.MaskedArray``): a masked entry is "no edge", every unmasked entry an edge.
        - **dense** (any other 2-D array_like): an entry equal to ``null_value`` (default 0), NaN (unless
          ``nan_null=False``) or +-inf (unless ``infinity_null=False``) is "no edge"; every other entry is
          an edge. ``null_value=None`` makes no value null.

        Diagonal entries (self loops) are ignored in every form: in BMC a node is not its own neighbour.
        Every edge must have a finite weight >= 0 (:class:`~biasedmin.GraphError` names the entry).

        Parameters
        ----------
        A : scipy sparse matrix or array, numpy masked array, or 2-D array_like
        directed : bool
            If False, ``A`` must be symmetric (``A[i, j] == A[j, i]`` wherever either is an edge).
        null_value, nan_null, infinity_null
            The "no edge" values of dense input (as ``scipy.sparse.csgraph.csgraph_from_dense``); they do
            not apply to sparse or masked input.

        Examples
        --------
        >>> import numpy as np, scipy.sparse as sp, biasedmin as bm
        >>> A = sp.csr_array(np.array([[0, 2.0], [2.0, 0]]))
        >>> bm.Graph.from_scipy(A).n_edges
        1
        >>> bm.Graph.from_scipy(np.array([[0, 2.0, np.inf], [2.0, 0, 1.0], [np.inf, 1.0, 0]])).n_edges
        2
        """
        fast = _canonical_csr(A, directed)
        if fast is not None:
            return cls(fast.indptr, fast.indices, fast.data, directed)
        u, v, w, n, _explicit = _matrix_edges(A, null_value, nan_null, infinity_null)
        _check_edges(u, v, w, n)
        return cls._build(u, v, w, n, directed)

    @classmethod
    def from_networkx(cls, G: Any, weight: str | Callable[[Any, Any, dict], Any] | None = "weight",
                      default: float = 1.0) -> Graph:
        """Build a graph from a networkx graph; node ``k`` is the ``k``-th node of ``list(G)``.

        The labels are kept in :attr:`labels`; ``solve`` and the field's path methods then take and return
        labels. Weights follow networkx's shortest-path functions (``networkx``'s ``_weight_function``):

        - ``weight`` a string: the edge attribute of that name, ``default`` (1) where it is missing; on a
          MultiGraph the smallest over the parallel edges.
        - ``weight`` a callable: ``weight(u, v, d)`` is the weight of the step ``u -> v``, where ``d`` is the
          edge's attribute dict (on a MultiGraph, the dict of the parallel edges' dicts, keyed by edge key);
          ``None`` means there is no such edge. On an undirected graph both ``weight(u, v, d)`` and
          ``weight(v, u, d)`` are asked and must agree (use ``G.to_directed()`` for direction-dependent
          weights).
        - ``weight=None``: every edge weighs ``default``.

        Self loops are ignored; every weight must be a finite number >= 0 (:class:`~biasedmin.GraphError`
        names the edge by its labels and gives the value).

        Examples
        --------
        >>> import networkx as nx, biasedmin as bm
        >>> g = bm.Graph.from_networkx(nx.path_graph(["a", "b", "c"]))
        >>> g.n_edges, g.labels
        (2, ('a', 'b', 'c'))
        >>> bm.solve(g, "a").path("c")
        ['c', 'b', 'a']
        """
        nodes = list(G)
        if not nodes:
            raise GraphError("empty graph: the networkx graph has no nodes")
        _require_nodes(len(nodes))
        directed = bool(G.is_directed())
        fn = _nx_weight_function(G, weight, default)
        # networkx's own inner dicts, as its shortest-path functions hand them to a weight function
        adj = G._adj if isinstance(getattr(G, "_adj", None), dict) else G.adj
        fast = _nx_arrays(G, adj, None, weight, default, nodes) if isinstance(adj, dict) else None
        if fast is not None:
            _check_edges(*fast, len(nodes), labels=nodes)
            return cls._build(*fast, len(nodes), directed, labels=nodes, unique=True)  # one dict entry per pair
        index = dict(zip(nodes, range(len(nodes)), strict=True))
        us: list[int] = []
        vs: list[int] = []
        ws: list[float] = []
        done: set = set()
        for a, nbrs in adj.items():
            for b, d in nbrs.items():
                if a == b or (not directed and b in done):
                    continue  # self loops ignored (as in from_scipy); an undirected pair once
                wab = _nx_number(fn(a, b, d), a, b)
                if not directed and callable(weight):
                    wba = _nx_number(fn(b, a, d), b, a)
                    if not _same(wab, wba):
                        raise GraphError(f"edge ({a!r}, {b!r}): the weight function gives {wab} for {a!r} -> "
                                         f"{b!r} but {wba} for {b!r} -> {a!r} on an undirected graph; give "
                                         "both directions one weight or pass G.to_directed()")
                if wab is None:
                    continue
                us.append(index[a])
                vs.append(index[b])
                ws.append(wab)
            done.add(a)
        u = np.array(us, dtype=np.int64)
        v = np.array(vs, dtype=np.int64)
        w = np.array(ws, dtype=np.float64)
        _check_edges(u, v, w, len(nodes), labels=nodes)
        return cls._build(u, v, w, len(nodes), directed, labels=nodes)

    @classmethod
    def _build(cls, u: np.ndarray, v: np.ndarray, w: np.ndarray, n: int, directed: bool,
               labels: Sequence[Hashable] | None = None, unique: bool = False) -> Graph:
        """The CSR of the edges ``u -> v`` (both ways when undirected). ``unique``: the caller knows no pair is
        listed twice (a networkx graph's dicts), so the duplicate check and its sort are skipped."""
        if not directed:
            # Both directions; a pair listed twice must agree, which _dedupe checks.
            u, v = np.concatenate([u, v]), np.concatenate([v, u])
            w = np.concatenate([w, w])
        if not unique:
            u, v, w = _dedupe(u, v, w, directed, labels)
        order = np.lexsort((v, u))
        u, v, w = u[order], v[order], w[order]
        indptr = np.zeros(n + 1, dtype=np.int64)
        np.cumsum(np.bincount(u, minlength=n), out=indptr[1:])
        return cls(indptr, v, w, directed, labels)

    # ------------------------------------------------------------------ queries
    @property
    def n_edges(self) -> int:
        """Number of edges (undirected edges counted once)."""
        m = int(self.indices.shape[0])
        return m if self.directed else m // 2

    @property
    def n_states(self) -> int:
        """Length of a state vector: one state per node (state ``i`` is node ``i``), as :attr:`n_nodes`."""
        return self.n_nodes

    @property
    def state_shape(self) -> tuple[int]:
        """Shape of the states and distances the api returns: ``(n_nodes,)``."""
        return (self.n_nodes,)

    @property
    def min_weight(self) -> float:
        """The smallest edge weight (1.0 on a graph without edges): the unit of residual tolerances.

        0 when the graph has zero-weight edges: the event method (Dijkstra's order) and discrete rounds from
        +inf are exact then; the continuous dynamics and rounds from other states are refused (a cycle of
        zero-weight edges that reaches no leader has a continuum of equilibria below the true distances).

        Examples
        --------
        >>> import biasedmin as bm
        >>> bm.Graph.from_edges([0, 1], [1, 2], [0.5, 2.0]).min_weight
        0.5
        """
        if self._min_weight is None:
            self._min_weight = float(self.weights.min()) if self.weights.size else 1.0
        return self._min_weight

    def neighbors(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """Out-neighbours of node ``i`` (a node id, not a label) and the weights ``w_ij``."""
        a, b = self.indptr[i], self.indptr[i + 1]
        return self.indices[a:b], self.weights[a:b]

    def node_id(self, label: Any) -> int | None:
        """Node id of a label of a labelled graph (None if ``label`` is not one of :attr:`labels`)."""
        if self.labels is None:
            return None
        if self._label_ids is None:
            self._label_ids = {lab: k for k, lab in enumerate(self.labels)}
        try:
            return self._label_ids.get(label)
        except TypeError:  # unhashable: not a label
            return None

    def to_scipy(self) -> sp.csr_array:
        """The CSR adjacency as a scipy sparse array (``A[i, j] = w_ij``)."""
        return sp.csr_array((self.weights, self.indices, self.indptr), shape=(self.n_nodes, self.n_nodes))

    def __getstate__(self) -> tuple:
        # the arrays only: caches (reverse graph, engine structures) are rebuilt where they are needed
        return self.indptr, self.indices, self.weights, self.directed, self.labels

    def __setstate__(self, state: tuple) -> None:
        self.__init__(*state)

    def reverse(self) -> Graph:
        """The graph with every edge reversed (itself when undirected), cached."""
        if not self.directed:
            return self
        if self._reverse is None:
            t = self.to_scipy().T.tocsr()
            t.sort_indices()
            self._reverse = Graph(t.indptr, t.indices, t.data, True, self.labels)
            self._reverse._reverse = self  # reversing twice costs nothing
        return self._reverse

    def __repr__(self) -> str:
        kind = "directed" if self.directed else "undirected"
        lab = ", labelled" if self.labels is not None else ""
        return f"Graph({kind}, n_nodes={self.n_nodes}, n_edges={self.n_edges}{lab})"


def _require_nodes(n_nodes: int) -> None:
    from ._memory import require

    # indptr (int64) + states, parents and work arrays of a solve: ~32 bytes per node
    require(32.0 * n_nodes, f"a graph of {n_nodes:,} nodes (largest node id {n_nodes - 1})", GraphError)


def _canonical_csr(A: Any, directed: bool) -> sp.csr_array | None:
    """A sparse adjacency that is already what :meth:`Graph._build` would make of it (duplicates summed, no
    diagonal, finite weights >= 0, symmetric when undirected): its CSR, checked in compiled passes instead of
    the edge-list sort. None sends anything else (and every error) down the general path."""
    if not sp.issparse(A) or len(A.shape) != 2 or A.shape[0] != A.shape[1] or A.shape[0] == 0:
        return None
    try:
        B = sp.csr_array(A, dtype=np.float64, copy=True)
    except (TypeError, ValueError):
        return None
    B.sum_duplicates()  # scipy's rule; the rows come out sorted
    bad, canonical, diagonal = csr_scan(B.indptr, B.indices, B.data)
    if bad >= 0 or not canonical or diagonal or not np.isfinite(B.data).all():
        return None
    if B.indices.dtype != np.int32:
        B.indices = B.indices.astype(np.int32)
    if not directed and not csr_symmetric(B.indptr, B.indices, B.data):
        return None  # mirrored (or refused) by the general path
    return B


def _matrix_edges(A: Any, null_value: float | None, nan_null: bool, infinity_null: bool) -> tuple:
    """(u, v, w, n, kind of explicit zeros) of an adjacency in scipy.sparse.csgraph's conventions."""
    explicit = ""
    if sp.issparse(A):
        try:
            B = sp.csr_array(A, dtype=np.float64, copy=True)  # a copy: sum_duplicates works in place
        except (TypeError, ValueError) as exc:
            raise GraphError(f"the sparse adjacency's entries must be real numbers: {exc}") from None
        _square(B.shape)
        B.sum_duplicates()  # scipy's rule: duplicate entries of a non-canonical matrix add up
        C = B.tocoo()
        u, v, w, explicit = C.row, C.col, C.data, "a stored zero of a sparse matrix"
    elif np.ma.isMaskedArray(A):
        data, mask = _dense(np.ma.getdata(A)), np.ma.getmaskarray(A)
        u, v = np.nonzero(~mask)
        w, explicit = data[u, v], "an unmasked zero of a masked array"
    elif isinstance(A, (np.ndarray, list, tuple)):
        data = _dense(A)
        null = np.zeros(data.shape, dtype=bool)
        if null_value is not None:
            null |= data == float(null_value)
        if nan_null:
            null |= np.isnan(data)
        if infinity_null:
            null |= np.isinf(data)
        u, v = np.nonzero(~null)
        w = data[u, v]
    else:
        raise GraphError(f"from_scipy expects a scipy sparse matrix, a masked array or a 2-D array, got "
                         f"{type(A).__name__}")
    off = u != v  # the diagonal is ignored: a node is not its own neighbour
    n = int(A.shape[0]) if hasattr(A, "shape") else len(A)
    return u[off].astype(np.int64), v[off].astype(np.int64), np.asarray(w[off], dtype=np.float64), n, explicit


def _dense(A: Any) -> np.ndarray:
    try:
        arr = np.asarray(A)
    except (TypeError, ValueError) as exc:
        raise GraphError(f"a dense adjacency must be a 2-D array of numbers: {exc}") from None
    if arr.ndim != 2:
        raise GraphError(f"a dense adjacency must be 2-D, got shape {arr.shape}")
    if arr.dtype.kind not in "biuf":
        raise GraphError(f"a dense adjacency must hold real numbers, got dtype {arr.dtype}")
    _square(arr.shape)
    return arr.astype(np.float64, copy=False)


def _square(shape: tuple) -> None:
    if shape[0] != shape[1]:
        raise GraphError(f"adjacency must be square, got shape {shape}")
    if shape[0] == 0:
        raise GraphError("empty graph: the adjacency has no rows")


def _nx_weight_function(G: Any, weight: Any, default: float) -> Callable[[Any, Any, Any], Any]:
    """networkx's ``_weight_function`` (weighted.py), with ``default`` for a missing attribute."""
    if callable(weight):
        return weight
    if weight is None:
        return lambda u, v, d: default
    if not isinstance(weight, str):
        raise GraphError(f"weight must be an edge attribute name, a function weight(u, v, d) or None, got "
                         f"{weight!r}")
    if G.is_multigraph():
        # the smallest over the parallel edges (each converted first, so a bad value names its edge)
        return lambda u, v, d: min(_nx_number(attr.get(weight, default), u, v, hide=False) for attr in d.values())
    return lambda u, v, d: d.get(weight, default)


def _nx_arrays(G: Any, adj: dict, index: dict | None, weight: Any, default: float,
               nodes: list | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """:meth:`Graph.from_networkx`'s edges read by C-level iteration over the adjacency dicts (no Python step
    per edge): (tails, heads, weights) without self loops, an undirected pair once; None where the per-edge
    loop must decide (a callable or a MultiGraph, or a weight that is not a Python int or float: None hides
    an edge, text is an error). ``index`` None: the heads by :func:`nx_mirrors` where it pairs the entries,
    else by ``{node: id}`` built from ``nodes``."""
    if callable(weight) or G.is_multigraph() or not (weight is None or isinstance(weight, str)):
        return None
    u = nx_tails(adj)
    mirror = nx_mirrors(G, nodes, u) if index is None else None
    if mirror is not None:
        v = u[mirror[0]]
    else:
        index = dict(zip(nodes, range(len(nodes)), strict=True)) if index is None else index
        v = np.fromiter(map(index.__getitem__, chain.from_iterable(adj.values())), dtype=np.int64, count=u.size)
    keep = u != v if G.is_directed() else u < v  # self loops ignored; an undirected pair once

    def datas() -> Any:  # the data dicts of the kept entries
        return compress(mirror[1] if mirror is not None else chain.from_iterable(map(dict.values, adj.values())),
                        keep)

    if weight is None:
        return u[keep], v[keep], np.full(int(np.count_nonzero(keep)), float(default))
    try:
        ws = list(map(itemgetter(weight), datas()))
    except KeyError:  # some edge lacks the attribute: networkx's default there
        ws = list(map(methodcaller("get", weight, default), datas()))
    if not set(map(type, ws)) <= {float, int, np.float64, np.int64}:
        return None
    return u[keep], v[keep], np.array(ws, dtype=np.float64)


def nx_tails(adj: Any) -> np.ndarray:
    """The tail id of every entry of a networkx adjacency, rows in order."""
    degrees = np.fromiter(map(len, adj.values()), dtype=np.int64, count=len(adj))
    return np.repeat(np.arange(len(adj), dtype=np.int64), degrees)


def nx_mirrors(G: Any, nodes: list, tails: np.ndarray) -> tuple[np.ndarray, np.ndarray] | None:
    """(mirror, datas): for each entry of ``G._adj`` (rows in order, each row in its dict's order) the
    position of its mirror, the same edge seen from its other end (itself for a self loop), and the entries'
    data dicts as an object array; None where the pairing is not known exactly.

    networkx's ``Graph.add_edge`` and ``add_edges_from`` (the only writers of a Graph's adjacency) store one
    new data dict per edge under ``G._adj[u][v]`` and ``G._adj[v][u]``, so the two entries that hold one
    dict are an edge's two ends, and the identity of the dict pairs them without hashing a single label.
    Only an exact ``nx.Graph`` with plain dicts is paired (a subclass may share one dict among all edges, as
    networkx's own ``ThinGraph`` example does; a view's adjacency is no dict), and only if every dict is held
    by two entries in two rows, or by one entry that is its row's self loop."""
    import networkx as nx  # the caller holds a networkx graph: already imported

    adj = getattr(G, "_adj", None)
    if type(G) is not nx.Graph or type(adj) is not dict or len(adj) != len(nodes):
        return None
    m = tails.size
    try:
        datas = np.fromiter(chain.from_iterable(map(dict.values, adj.values())), dtype=object, count=m)
    except TypeError:  # an inner mapping that is no dict
        return None
    if m == 0:
        return np.empty(0, dtype=np.int64), datas
    address = _addresses(datas)
    order = np.argsort(address, kind="stable")  # timsort: dicts made one after another lie in runs
    held = address[order]
    first = np.ones(m, dtype=bool)
    first[1:] = held[1:] != held[:-1]
    starts = np.flatnonzero(first)
    counts = np.diff(np.append(starts, m))
    if counts.max() > 2:
        return None
    p, q = order[starts[counts == 2]], order[starts[counts == 2] + 1]
    if np.any(tails[p] == tails[q]):
        return None
    mirror = np.empty(m, dtype=np.int64)
    mirror[p], mirror[q] = q, p
    alone = order[starts[counts == 1]]
    for k in alone.tolist():  # a self loop is held once; any other lone dict is not networkx's
        a = nodes[tails[k]]
        if adj[a].get(a) is not datas[k]:
            return None
    mirror[alone] = alone
    return mirror, datas


def _addresses(objs: np.ndarray) -> np.ndarray:
    """The object pointers an object array holds, as integers (equal exactly where the objects are one):
    C-level, where ``map(id, ...)`` makes a Python int per entry. ``objs`` must stay alive while they are used."""
    return np.ctypeslib.as_array((ctypes.c_size_t * objs.size).from_address(objs.ctypes.data))


def _same(a: float | None, b: float | None) -> bool:
    return a == b or (a is not None and b is not None and a != a and b != b)  # equal, both None or both NaN


def _nx_number(value: Any, a: Any, b: Any, hide: bool = True) -> float | None:
    """A weight as a float; None (a hidden edge, networkx's rule) only where ``hide``."""
    if value is None and hide:
        return None
    if isinstance(value, (str, bytes)):  # float("2.5") would accept text that is not a number
        raise GraphError(f"edge ({a!r}, {b!r}): weight {value!r} is not a number")
    try:
        return float(value)
    except (TypeError, ValueError, OverflowError):
        raise GraphError(f"edge ({a!r}, {b!r}): weight {value!r} is not a number") from None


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


def _bad_weight(weights: Any, u: np.ndarray, v: np.ndarray, exc: Exception) -> str:
    """The message for weights that are not numbers: the first bad entry and its edge."""
    try:
        items = np.asarray(weights, dtype=object).ravel().tolist()
    except (TypeError, ValueError):
        return f"weights must be numbers: {exc}"
    for k, value in enumerate(items):
        try:
            float(value)
        except (TypeError, ValueError):
            edge = f" (edge {int(u[k])} -> {int(v[k])})" if k < u.size else ""
            return f"weights entry {k}{edge} is {value!r}, not a number"
    return f"weights must be numbers: {exc}"


def _edge_name(u: np.ndarray, v: np.ndarray, k: int, labels: Sequence | None) -> str:
    a, b = (labels[u[k]], labels[v[k]]) if labels is not None else (int(u[k]), int(v[k]))
    return f"edge {k} ({a} -> {b})"


def _check_edges(u: np.ndarray, v: np.ndarray, w: np.ndarray, n: int, labels: Sequence | None = None) -> None:
    for arr in (u, v):
        bad = np.flatnonzero((arr < 0) | (arr >= n))
        if bad.size:
            k = int(bad[0])
            raise GraphError(f"edge {k} ({int(u[k])} -> {int(v[k])}): node id out of range 0..{n - 1}")
    bad = np.flatnonzero(~np.isfinite(w))
    if bad.size:
        k = int(bad[0])
        raise GraphError(f"{_edge_name(u, v, k, labels)}: weight {w[k]} is not finite; weights must be finite and "
                         ">= 0")
    bad = np.flatnonzero(w < 0)
    if bad.size:
        k = int(bad[0])
        raise GraphError(f"{_edge_name(u, v, k, labels)}: weight {w[k]} is negative; biased min-consensus needs "
                         "w_ij >= 0 (zero-weight edges are solved exactly by method='event')")
    bad = np.flatnonzero(u == v)
    if bad.size:
        k = int(bad[0])
        raise GraphError(f"{_edge_name(u, v, k, labels)}: self loop; a node is not its own neighbour in BMC")


def _dedupe(u: np.ndarray, v: np.ndarray, w: np.ndarray, directed: bool, labels: Sequence | None = None):
    if u.size == 0:
        return u, v, w
    order = np.lexsort((w, v, u))
    u, v, w = u[order], v[order], w[order]
    same = (u[1:] == u[:-1]) & (v[1:] == v[:-1])
    clash = same & (w[1:] != w[:-1])
    if np.any(clash):
        k = int(np.flatnonzero(clash)[0])
        a, b = (labels[u[k]], labels[v[k]]) if labels is not None else (int(u[k]), int(v[k]))
        pair = f"({a!r}, {b!r})" if labels is not None else f"({a}, {b})"
        what = "parallel edges" if directed else "asymmetric weights on an undirected graph"
        raise GraphError(
            f"{what}: pair {pair} has weights {w[k]} and {w[k + 1]}; "
            + ("use directed=True or give each pair one weight" if not directed else "give each edge one weight")
        )
    keep = np.concatenate([[True], ~same])
    return u[keep], v[keep], w[keep]


# ----------------------------------------------------------------------------- one-pass checks of a CSR
@njit(cache=True, nogil=True)
def csr_scan(indptr, indices, data):
    """One pass over a CSR: (first entry that is negative or NaN, or -1; rows strictly sorted, i.e. canonical
    with no duplicates; number of diagonal entries). Replaces several whole-array numpy passes; the loops
    count without branching (they vectorise)."""
    n = indptr.shape[0] - 1
    unsorted = 0
    diagonal = 0
    for u in range(n):
        a = indptr[u]
        b = indptr[u + 1]
        for e in range(a, b):
            diagonal += indices[e] == u
        for e in range(a + 1, b):
            unsorted += indices[e] <= indices[e - 1]
    bad = 0
    for e in range(data.shape[0]):
        bad += not data[e] >= 0.0  # NaN too
    first = -1
    if bad:
        for e in range(data.shape[0]):
            if not data[e] >= 0.0:
                first = e
                break
    return first, unsorted == 0, diagonal


@njit(cache=True, nogil=True)
def csr_symmetric(indptr, indices, data):
    """Whether a canonical CSR (sorted rows, no duplicates, no diagonal) equals its transpose, without
    building it. Rows are read in order, so the mirrors ``(v, u)`` of the entries above the diagonal are
    asked for in increasing ``u`` within each row ``v``: a cursor per row must meet them one after the other
    (a merge, no search), with equal values; and each row's entries below the diagonal must all be met."""
    n = indptr.shape[0] - 1
    cur = indptr[:-1].copy()
    for u in range(n):
        for e in range(indptr[u], indptr[u + 1]):
            v = indices[e]
            if v < u:
                if cur[u] <= e:  # an entry below the diagonal that no mirror met
                    return False
                continue
            c = cur[v]
            if c == indptr[v + 1] or indices[c] != u or data[c] != data[e]:
                return False
            cur[v] = c + 1
    return True
