"""Independent references for the dynamics tests (scipy Dijkstra on graphs built here, not by biasedmin)."""

from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra


def reference(n, edges, dest, directed):
    """Distance from every node to the nearest destination along edges u -> v (scipy dijkstra)."""
    u, v, w = (np.array(a) for a in zip(*edges, strict=True)) if edges else ([], [], [])
    A = sp.csr_array((np.asarray(w, float), (np.asarray(u, int), np.asarray(v, int))), shape=(n, n))
    # BMC's x_i is the length of a path i -> S, so search from S on the reversed graph.
    return dijkstra(A.T if directed else A, directed=directed, indices=dest, min_only=True)


def grid_reference(free, dest, conn):
    """Independent grid Dijkstra: 4/8 moves, sqrt(2) diagonals, no corner cutting (built here cell by cell)."""
    rows, cols = free.shape
    ids = -np.ones(free.shape, int)
    ids[free] = np.arange(free.sum())
    u, v, w = [], [], []
    moves = [(-1, 0), (1, 0), (0, -1), (0, 1)] + ([(-1, -1), (-1, 1), (1, -1), (1, 1)] if conn == 8 else [])
    for r in range(rows):
        for c in range(cols):
            if not free[r, c]:
                continue
            for dr, dc in moves:
                rr, cc = r + dr, c + dc
                if not (0 <= rr < rows and 0 <= cc < cols) or not free[rr, cc]:
                    continue
                if dr and dc and not (free[r + dr, c] and free[r, c + dc]):
                    continue
                u.append(ids[r, c])
                v.append(ids[rr, cc])
                w.append(math.sqrt(2) if dr and dc else 1.0)
    nfree = int(free.sum())
    A = sp.csr_array((w, (u, v)), shape=(nfree, nfree))
    src = [ids[r, c] for r, c in dest]
    dist = dijkstra(A, indices=src, min_only=True)
    out = np.full(free.shape, np.inf)
    out[free] = dist
    return out
