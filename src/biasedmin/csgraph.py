"""scipy.sparse.csgraph-compatible shortest paths, answered by biased min-consensus.

Drop-in replacements for :func:`scipy.sparse.csgraph.dijkstra` and :func:`scipy.sparse.csgraph.shortest_path`
with scipy's signatures, input rules, output shapes and dtypes:

- dense arrays: 0, inf and NaN entries are "no edge" (``csgraph_from_dense``); masked arrays: masked
  entries are "no edge"; sparse input: every stored entry is an edge, explicit zeros included (zero-weight
  edges), duplicates summed; the diagonal is ignored;
- ``directed=False`` uses, for each pair, the smaller of ``A[i, j]`` and ``A[j, i]``;
- distances are float64 of shape ``(len(indices), N)`` (``(N,)`` for a scalar index, ``indices.shape + (N,)``
  for an array), predecessors int32 with -9999 for "none", ``min_only=True`` gives 1-D outputs (and the
  nearest source of each node with ``return_sources``);
- predecessors come from the search itself (the node each was reached from: exact, ``d[p] + w == d[v]``
  in floating point, and never a cycle, zero-weight cycles included); directed input is searched along its
  own rows, without a transpose;
- negative weights are refused with :class:`NegativeWeightError` (a ``ValueError``), which names scipy's
  ``bellman_ford`` and ``johnson``: BMC's equilibrium is a shortest-path distance only for ``w_ij >= 0``.

Every method name scipy accepts (``"auto"``, ``"D"``, ``"FW"``, ``"BF"``, ``"J"``) is answered by the exact
event-triggered BMC (Dijkstra's order), which is exact for non-negative weights. The input is never modified.

Examples
--------
>>> import numpy as np
>>> from biasedmin.csgraph import dijkstra
>>> A = np.array([[0, 1, 4], [0, 0, 2], [0, 0, 0]], dtype=float)
>>> dijkstra(A, indices=0)
array([0., 1., 3.])
>>> d, pred = dijkstra(A, indices=0, return_predecessors=True)
>>> pred
array([-9999,     0,     1], dtype=int32)
"""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import csgraph_from_dense, csgraph_from_masked

from ._trees import NO_PREDECESSOR, FromSources
from .errors import DestinationError, GraphError, ParameterError
from .graph import csr_scan

__all__ = ["dijkstra", "shortest_path", "NegativeWeightError", "NO_PREDECESSOR"]

METHODS = ("auto", "D", "FW", "BF", "J")


class NegativeWeightError(GraphError):
    """A negative edge weight: biased min-consensus needs ``w_ij >= 0``.

    Examples
    --------
    >>> import numpy as np
    >>> from biasedmin.csgraph import dijkstra, NegativeWeightError
    >>> try:
    ...     dijkstra(np.array([[0.0, -1.0], [0.0, 0.0]]))
    ... except NegativeWeightError as exc:
    ...     print("bellman_ford" in str(exc))
    True
    """


def _as_csr(csgraph: Any, unweighted: bool) -> sp.csr_array:
    """scipy's ``validate_graph`` rules: any accepted input as a float64 CSR without the diagonal.

    A float64 CSR is read where it lies (its arrays are shared, never written to) and checked in one compiled
    pass (:func:`~biasedmin.graph.csr_scan`); a copy is made only where something must change (duplicates
    to sum, unsorted rows, the diagonal, unit weights)."""
    if sp.issparse(csgraph):
        A = sp.csr_array(csgraph, dtype=np.float64)  # a new object; a float64 CSR's arrays are shared
    else:
        if isinstance(csgraph, np.ma.MaskedArray):
            _square(csgraph.shape)
            full = np.ma.masked_array(np.asarray(csgraph.data, dtype=np.float64), mask=np.ma.getmaskarray(csgraph))
            A = sp.csr_array(csgraph_from_masked(full))  # a full mask: scipy's reader needs one
        else:
            dense = np.asarray(csgraph, dtype=np.float64)
            _square(dense.shape)
            A = sp.csr_array(csgraph_from_dense(dense, null_value=0, infinity_null=True, nan_null=True))
    _square(A.shape)
    bad, canonical, diagonal = csr_scan(A.indptr, A.indices, A.data)
    if not canonical:
        A = A.copy()  # sum_duplicates works in place
        A.sum_duplicates()  # scipy's rule: duplicates add up (and the rows come out sorted)
        bad, canonical, diagonal = csr_scan(A.indptr, A.indices, A.data)
    if unweighted:
        A = sp.csr_array((np.ones(A.nnz), A.indices, A.indptr), shape=A.shape)
        bad = -1
    if bad >= 0:  # before the diagonal goes: a negative self loop is a negative cycle
        _weight_error(A, int(bad))
    if diagonal:
        A = _without_diagonal(A)
    if A.indices.dtype != np.int32:
        A = sp.csr_array((A.data, A.indices.astype(np.int32), A.indptr), shape=A.shape)
    return A


def _without_diagonal(A: sp.csr_array) -> sp.csr_array:
    """Self loops never shorten a path; dropped from the structure (explicit zeros elsewhere stay edges)."""
    rows = np.repeat(np.arange(A.shape[0]), np.diff(A.indptr))
    keep = rows != A.indices
    if keep.all():
        return A
    indptr = np.zeros(A.shape[0] + 1, dtype=np.int64)
    np.cumsum(np.bincount(rows[keep], minlength=A.shape[0]), out=indptr[1:])
    return sp.csr_array((A.data[keep], A.indices[keep], indptr), shape=A.shape)


def _square(shape: tuple) -> None:
    if len(shape) != 2 or shape[0] != shape[1]:
        raise GraphError(f"csgraph must be a square (N, N) array or matrix, got shape {tuple(shape)}")


def _weight_error(A: sp.csr_array, k: int) -> None:
    """Raise the error for stored entry ``k`` of ``A``, negative or NaN."""
    data = A.data
    row = int(np.searchsorted(A.indptr, k, side="right") - 1)
    if np.isnan(data[k]):
        raise GraphError(f"csgraph entry ({row}, {int(A.indices[k])}) is NaN; a sparse entry is an edge and "
                         "needs a weight >= 0")
    raise NegativeWeightError(
        f"csgraph entry ({row}, {int(A.indices[k])}) has the negative weight {data[k]}; biased "
        "min-consensus (Dijkstra's order) needs weights >= 0: use scipy.sparse.csgraph.bellman_ford or "
        "scipy.sparse.csgraph.johnson for negative weights")


def _indices(indices: Any, n: int) -> tuple[np.ndarray, tuple[int, ...]]:
    """Source ids (negative ones count from the end, as in scipy) and the leading shape of the output."""
    if indices is None:
        return np.arange(n), (n,)
    arr = np.array(indices, copy=True)
    if arr.dtype.kind not in "iu":
        raise DestinationError(f"indices must be integers, got dtype {arr.dtype}")
    arr = arr.astype(np.int64)
    arr[arr < 0] += n
    if arr.size and (arr.min() < 0 or arr.max() >= n):
        bad = arr.ravel()[(arr.ravel() < 0) | (arr.ravel() >= n)][0]
        raise DestinationError(f"indices out of range 0...{n - 1}: {int(bad)}")
    return arr.ravel(), arr.shape


def _limit(limit: Any) -> float:
    try:
        value = float(limit)
    except (TypeError, ValueError):
        raise ParameterError(f"limit must be a number >= 0, got {limit!r}") from None
    if not value >= 0:
        raise ParameterError(f"limit must be >= 0, got {limit!r}")
    return value


def dijkstra(csgraph: Any, directed: bool = True, indices: Any = None, return_predecessors: bool = False,
             unweighted: bool = False, limit: float = np.inf, min_only: bool = False) -> Any:
    """Shortest-path distances from ``indices``, as :func:`scipy.sparse.csgraph.dijkstra` computes them.

    Parameters
    ----------
    csgraph : array_like or sparse array, shape (N, N)
        The weighted adjacency (``csgraph[i, j]`` is the edge i -> j), with scipy's rules for what is an
        edge (see the module docstring). Never modified.
    directed : bool
        If False, an edge can be walked both ways (the smaller weight of the two directions counts).
    indices : int or array_like of int, optional
        Sources (default: every node). Negative ids count from the end.
    return_predecessors : bool
        Also return the predecessor matrix (int32, -9999 for a source or an unreachable node).
    unweighted : bool
        Every edge weighs 1 (hop counts).
    limit : float
        Distances above ``limit`` are returned as inf (the solve stops there).
    min_only : bool
        Distances from the nearest of the sources (one multi-source solve); with ``return_predecessors``
        also the source each node is nearest to (-9999 if none).

    Returns
    -------
    dist_matrix : ndarray of float64, shape ``indices.shape + (N,)`` (``(N,)`` with ``min_only``)
    predecessors : ndarray of int32, same shape (only with ``return_predecessors``)
    sources : ndarray of int32, shape (N,) (only with ``min_only`` and ``return_predecessors``)

    Raises
    ------
    NegativeWeightError
        A weight below 0 (use scipy's ``bellman_ford`` or ``johnson``).
    DestinationError
        An index outside ``0 ... N-1``.

    Examples
    --------
    >>> import numpy as np
    >>> from biasedmin.csgraph import dijkstra
    >>> A = np.array([[0, 1, 4], [0, 0, 2], [0, 0, 0]], dtype=float)
    >>> dijkstra(A, directed=False, indices=[0, 2])
    array([[0., 1., 3.],
           [3., 2., 0.]])
    >>> dijkstra(A, indices=[0, 2], min_only=True, return_predecessors=True)
    (array([0., 1., 0.]), array([-9999,     0, -9999], dtype=int32), array([0, 0, 2], dtype=int32))
    """
    g = FromSources(_as_csr(csgraph, bool(unweighted)), bool(directed))
    idx, lead = _indices(indices, g.n)
    lim = _limit(limit)
    want = bool(return_predecessors)
    if min_only:
        d, pred, _order = g.search(idx, lim, want)
        if not want:
            return d
        return d, pred, g.nearest_source(d, pred)
    dist = np.empty((idx.size, g.n))
    pred = np.empty((idx.size, g.n) if want else (0, 0), dtype=np.int32)
    for k in range(idx.size):
        dist[k], p, _order = g.search(idx[k : k + 1], lim, want)  # the tree comes from the same search
        if want:
            pred[k] = p
    shape = lead + (g.n,)
    if return_predecessors:
        return dist.reshape(shape), pred.reshape(shape)
    return dist.reshape(shape)


def shortest_path(csgraph: Any, method: str = "auto", directed: bool = True, return_predecessors: bool = False,
                  unweighted: bool = False, overwrite: bool = False, indices: Any = None) -> Any:
    """Shortest-path distances, as :func:`scipy.sparse.csgraph.shortest_path` computes them.

    Every ``method`` scipy names (``"auto"``, ``"D"`` Dijkstra, ``"FW"`` Floyd-Warshall, ``"BF"``
    Bellman-Ford, ``"J"`` Johnson) gives the same distances for non-negative weights, and is answered by the
    exact event-triggered BMC; as in scipy, ``"FW"`` takes no ``indices``. ``overwrite`` is accepted for
    compatibility: the input is never modified. Negative weights raise :class:`NegativeWeightError`.

    Parameters
    ----------
    csgraph, directed, return_predecessors, unweighted, indices
        As in :func:`dijkstra`.
    method : {"auto", "D", "FW", "BF", "J"}
    overwrite : bool
        Ignored by design (scipy may overwrite a dense input with "FW"; this never does).

    Returns
    -------
    dist_matrix, predecessors
        As in :func:`dijkstra`.

    Examples
    --------
    >>> import numpy as np
    >>> from biasedmin.csgraph import shortest_path
    >>> A = np.array([[0, 1, 4], [0, 0, 2], [0, 0, 0]], dtype=float)
    >>> shortest_path(A, method="FW")
    array([[ 0.,  1.,  3.],
           [inf,  0.,  2.],
           [inf, inf,  0.]])
    """
    if method not in METHODS:
        raise ParameterError(f"unrecognized method {method!r}; scipy's methods are {list(METHODS)}")
    if method == "FW" and indices is not None:
        raise ParameterError("method='FW' computes every pair and takes no indices (as in scipy); use "
                             "method='D' or 'auto' with indices")
    return dijkstra(csgraph, directed=directed, indices=indices, return_predecessors=return_predecessors,
                    unweighted=unweighted)
