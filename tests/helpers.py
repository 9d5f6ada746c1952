"""Independent references for the tests (scipy / networkx), never biasedmin's own code."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra


def reference_distances(n, u, v, w, leaders, directed):
    """Distance from every node to the nearest leader along edges u -> v (both ways if undirected)."""
    A = sp.coo_array((np.asarray(w, float), (np.asarray(u), np.asarray(v))), shape=(n, n)).tocsr()
    # from node i to leaders == from leaders on the transposed graph
    B = A.T.tocsr() if directed else A
    return dijkstra(B, directed=directed, indices=list(leaders), min_only=True)


def random_pairs(rng, n, m):
    """Distinct undirected pairs (a < b) drawn from m random end points on n nodes."""
    u, v = rng.integers(0, n, m), rng.integers(0, n, m)
    keep = u != v
    a, b = np.minimum(u[keep], v[keep]), np.maximum(u[keep], v[keep])
    return np.unique(np.stack([a, b], 1), axis=0)
