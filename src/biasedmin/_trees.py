"""Distances from sources along the edges, and shortest-path trees, over :func:`biasedmin.solve`.

The drop-ins (:mod:`biasedmin.csgraph`, :mod:`biasedmin.nx_backend`) answer questions asked from the sources'
side ("how far is every node from s, along the edges"); BMC answers them from the destinations' side ("how
far is every node to the nearest leader"). :class:`FromSources` bridges the two on a scipy CSR adjacency
(row ``u`` holds the edges ``u -> v``) with weights >= 0, and grows trees from the exact distances.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import breadth_first_order

from .engines import get_engine
from .graph import Graph, csr_symmetric

__all__ = ["FromSources", "NO_PREDECESSOR"]

NO_PREDECESSOR = -9999  # scipy's marker for "no predecessor" / "no source"


class FromSources:
    """A weighted adjacency prepared for distances from sources (``A[u, v]`` is the edge u -> v, >= 0).

    Parameters
    ----------
    A : scipy.sparse.csr_array
        float64 weights, int32 indices, no diagonal; every stored entry is an edge (zeros too).
    directed : bool
        False: an edge can be walked both ways (the smaller weight of a pair counts).
    symmetric : bool
        The caller knows ``A`` equals its transpose (a networkx Graph's adjacency): used as it is.
    """

    def __init__(self, A: sp.csr_array, directed: bool, symmetric: bool = False) -> None:
        self.n = A.shape[0]
        # the engine's forward search expands A's own rows (u -> v), so directed input is used as it is (no
        # transpose); undirected input needs both directions in the rows, which a symmetric A already has
        self.A = A if symmetric or directed else _undirected(A)
        self.graph = Graph(self.A.indptr, self.A.indices, self.A.data, directed=directed and not symmetric)
        self._rows: np.ndarray | None = None

    @property
    def rows(self) -> np.ndarray:
        """The tail of every stored edge of :attr:`A` (cached)."""
        if self._rows is None:
            self._rows = np.repeat(np.arange(self.n), np.diff(self.A.indptr))
        return self._rows

    def search(self, sources: np.ndarray, limit: float = np.inf,
               predecessors: bool = True) -> tuple[np.ndarray, np.ndarray | None, np.ndarray]:
        """(distances from the nearest of ``sources``, predecessors, reached nodes nearest first) by one exact
        forward search that stops at ``limit`` (inf beyond it). Predecessors are int32, -9999 at the sources
        and unreached nodes: the node each was reached from, with ``d[v] == d[pred[v]] + w`` exactly and no
        cycle (see :meth:`Engine.expand`); None with ``predecessors=False``."""
        if sources.size == 0:
            none = np.full(self.n, NO_PREDECESSOR, dtype=np.int32) if predecessors else None
            return np.full(self.n, np.inf), none, np.empty(0, dtype=np.int64)
        engine = get_engine("numba")
        engine.check("expand", self.graph)
        d, pred, order = engine.expand(self.graph, sources, limit=limit, predecessors=predecessors)
        if pred is not None:
            pred[pred < 0] = NO_PREDECESSOR
        return d, pred, order

    def distances(self, sources: np.ndarray, limit: float = np.inf) -> np.ndarray:
        """Distances from the nearest of ``sources`` (ids), inf past ``limit``, by the exact forward search."""
        return self.search(sources, limit, predecessors=False)[0]

    def tight(self, d: np.ndarray) -> np.ndarray:
        """Mask of the stored edges on a shortest path: ``d[u] + w == d[v]`` with ``d[u]`` finite. Exact in
        floating point: the solve added the same two numbers for the parent it kept."""
        du = d[self.rows]
        return np.isfinite(du) & (du + self.A.data == d[self.A.indices])

    def bfs(self, d: np.ndarray, sources: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(order, predecessors): a breadth-first tree of the tight edges grown from every source at once
        (``order`` lists the reached nodes, parents first; predecessors are int32, -9999 for none), so
        zero-weight cycles can never make a predecessor cycle."""
        n, A = self.n, self.A
        tight = self.tight(d)
        r = np.concatenate([self.rows[tight], np.full(sources.size, n)])
        c = np.concatenate([A.indices[tight], sources])
        T = sp.csr_array((np.ones(r.size), (r, c)), shape=(n + 1, n + 1))
        order, pred = breadth_first_order(T, n, directed=True, return_predecessors=True)
        pred = pred[:n].astype(np.int32)
        pred[pred == n] = NO_PREDECESSOR
        return order[1:], pred

    @staticmethod
    def nearest_source(d: np.ndarray, pred: np.ndarray) -> np.ndarray:
        """The root (source) of every node's tree of ``pred`` (int32, -9999 where ``d`` is inf)."""
        n = pred.shape[0]
        root = np.where(pred < 0, np.arange(n), pred).astype(np.int64)
        while True:  # pointer jumping to the trees' roots: O(n log depth)
            nxt = root[root]
            if np.array_equal(nxt, root):
                break
            root = nxt
        return np.where(np.isfinite(d), root, NO_PREDECESSOR).astype(np.int32)


def _undirected(A: sp.csr_array) -> sp.csr_array:
    """Every edge both ways (``A`` canonical: sorted rows, no duplicates, no diagonal): A itself when it is
    already symmetric (no doubled edges to relax), else the
    rows of A and of its transpose side by side (the solve takes the smaller weight of a pair)."""
    n = A.shape[0]
    if csr_symmetric(A.indptr, A.indices, A.data):  # one pass, no transpose built
        return A
    AT = A.T.tocsr()
    both = sp.hstack([A, AT], format="csr")
    idx = both.indices
    return sp.csr_array((both.data, np.where(idx >= n, idx - n, idx).astype(np.int32), both.indptr),
                        shape=(n, n))
