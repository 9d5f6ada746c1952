"""Breadth-first node order for CSR graphs: the locality a heap-based Dijkstra needs on big graphs.

Dijkstra on a graph whose node numbers are unrelated to its geometry (a road network numbered at random)
misses the cache on nearly every state, index and weight it touches: on a 10^6-node road-like graph the
kernel spends ~0.4 us per node. Renumbered in breadth-first order, the nodes a wave front settles together
sit together in memory, and the same kernel is 3.4x faster (514 -> 150 ms, measured). Building the order
and the renumbered copy costs about one solve and a half, so :func:`cached_order` builds it only on the
*second* solve of a big graph and keeps it on the graph (whose arrays are read-only, so it cannot go stale).
"""

from __future__ import annotations

import numba as nb
import numpy as np

from ..._compile import njit

# below this many nodes the whole graph stays in cache and the renumbered copy gains nothing (measured:
# 10^5 nodes, 9.6 ms original vs 11.6 ms renumbered)
MIN_NODES = 1 << 18


@njit(cache=True, nogil=True)
def bfs_order(indptr, indices):
    """Nodes in breadth-first order (component by component, each from its lowest-numbered node)."""
    n = indptr.shape[0] - 1
    order = np.empty(n, np.int64)
    seen = np.zeros(n, np.uint8)
    head = 0
    tail = 0
    for s in range(n):
        if seen[s] != 0:
            continue
        seen[s] = 1
        order[tail] = s
        tail += 1
        while head < tail:
            j = order[head]
            head += 1
            for e in range(indptr[j], indptr[j + 1]):
                i = indices[e]
                if seen[i] == 0:
                    seen[i] = 1
                    order[tail] = i
                    tail += 1
    return order


@njit(cache=True, nogil=True, parallel=True)
def renumber(indptr, indices, weights, order):
    """The CSR with node ``order[k]`` renamed k; also returns ``inv`` (inv[old] = new)."""
    n = order.shape[0]
    inv = np.empty(n, np.int64)
    for k in nb.prange(n):
        inv[order[k]] = k
    ip = np.empty(n + 1, np.int64)
    ip[0] = 0
    for k in range(n):
        j = order[k]
        ip[k + 1] = ip[k] + indptr[j + 1] - indptr[j]
    ix = np.empty(indices.shape[0], np.int32)
    w = np.empty(weights.shape[0], weights.dtype)
    for k in nb.prange(n):
        j = order[k]
        o = ip[k]
        for e in range(indptr[j], indptr[j + 1]):
            ix[o] = inv[indices[e]]
            w[o] = weights[e]
            o += 1
    return ip, ix, w, inv


def cached_order(g) -> tuple | None:
    """(indptr, indices, weights, inv) of ``g`` renumbered breadth-first, or None (small graph, or its first
    solve). The order is built on the second call for the same graph and kept on it."""
    if g.n_nodes < MIN_NODES:
        return None
    cache = g._engine_cache
    if "bfs" in cache:
        return cache["bfs"]
    if not cache.get("solved"):
        cache["solved"] = True
        return None
    order = bfs_order(g.indptr, g.indices)
    cache["bfs"] = renumber(g.indptr, g.indices, g.weights, order)
    return cache["bfs"]
