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
