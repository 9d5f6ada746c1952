"""Exact event-triggered BMC (label setting) on CSR graphs and on any kernel topology.

Processing the pending events smallest state first makes every node settle once: this is Dijkstra's
algorithm, and its states are the exact equilibrium bit for bit whatever the order of ties (``fl(a + w)``
is monotone in ``a``, so the min over paths commutes with each addition). Both kernels use the indexed
4-ary heap of :mod:`._common` (one slot per node, decrease-key, no stale entries) and its relax step.

* :func:`csr_event`: the engine's graph kernel, on the reverse CSR (row j lists the nodes that read j);
  indices are unsigned throughout, which removes numba's negative-index checks (2x faster than the signed
  version and about 3x faster than scipy's dijkstra on random geometric graphs).
* :func:`event_relax`: the same on the generic topology arrays (graphs or grids), from any start values
  (the Dask engine's parts: halo cells are sources holding their neighbour's state).
* :func:`csr_expand`: the same search run *forward* from sources along the rows of a forward CSR (row u
  lists the edges u -> v: scipy's and networkx's orientation, so directed input needs no transpose), with
  an early stop and the shortest-path tree recorded in the same pass.
"""

from __future__ import annotations

import numpy as np

from ..._compile import njit
from ._common import NEVER, SETTLED, heap_down, heap_relax, heap_up


@njit(cache=True, nogil=True)
def csr_event(x, leaders_idx, indptr, indices, weights):
    """Exact multi-source distances on a CSR graph (row j lists the nodes that read j), in place in ``x``.

    ``x`` holds 0 on the leaders ``leaders_idx`` and inf elsewhere on entry. Returns the number of updates.
    """
    n = x.shape[0]
    pos = np.full(n, NEVER, dtype=np.uint32)
    hk = np.empty(max(n, 1), dtype=x.dtype)
    hv = np.empty(max(n, 1), dtype=np.uint32)
    one = np.uint64(1)
    size = np.uint64(0)
    for s in leaders_idx:
        heap_up(hk, hv, pos, size, x[s], np.uint32(s))
        size += one
    updates = 0
    while size > 0:
        j = np.uint64(hv[0])
        d = hk[0]
        pos[j] = SETTLED
        size -= one
        if size > 0:
            heap_down(hk, hv, pos, size)
        e = np.uint64(indptr[j])
        end = np.uint64(indptr[j + one])
        while e < end:
            size, u = heap_relax(x, hk, hv, pos, size, np.uint64(indices[e]), d + weights[e])
            updates += u
            e += one
    return updates


@njit(cache=True, nogil=True)
def event_relax(x, leaders_idx, is_grid, indptr, indices, weights, moves, offs, costs, limit=np.inf):
    """Event-triggered BMC on a kernel topology: a node re-evaluates its min only when a neighbour's state
    changed, smallest first, so the result is the exact equilibrium. Returns the number of updates.

    The topology given must be the *reverse* one (who reads node j). Each source ``s`` of ``leaders_idx``
    starts from its own state ``x[s]``, so the kernel solves a multi-source problem with different start
    values and restarts from a previous fixed point (entries already finite are valid upper bounds; only the
    sources given are re-propagated). Keys are float64 whatever the dtype of ``x``.

    ``limit``: the search stops at the first state popped above it (scipy's ``limit``, networkx's ``cutoff``):
    every state <= ``limit`` is then exact; the caller turns the others (still tentative) into inf.
    """
    n = x.shape[0]
    pos = np.full(n, NEVER, dtype=np.uint32)
    hk = np.empty(max(n, 1), dtype=np.float64)
    hv = np.empty(max(n, 1), dtype=np.uint32)
    one = np.uint64(1)
    size = np.uint64(0)
    for s in leaders_idx:
        if pos[s] == NEVER:  # a source given twice is queued once
            heap_up(hk, hv, pos, size, np.float64(x[s]), np.uint32(s))
            size += one
    updates = 0
    while size > 0:
        j = np.uint64(hv[0])
        d = hk[0]
        if d > limit:  # every state left in the heap is larger: nothing below the limit can change
            break
        pos[j] = SETTLED
        size -= one
        if size > 0:
            heap_down(hk, hv, pos, size)
        if is_grid:
            jj = np.int64(j)
            b = moves[jj]
            for k in range(8):
                if (b >> k) & 1:
                    # the opposite move (i -> j) has the same cost on a grid
                    size, u = heap_relax(x, hk, hv, pos, size, jj + offs[k], d + costs[k])
                    updates += u
        else:
            e = np.uint64(indptr[j])
            end = np.uint64(indptr[j + one])
            while e < end:
                size, u = heap_relax(x, hk, hv, pos, size, np.uint64(indices[e]), d + weights[e])
                updates += u
                e += one
    return updates


@njit(cache=True, nogil=True)
def csr_expand(x, pred, order, sources, indptr, indices, weights, limit, want_pred):
    """Exact distances from ``sources`` along the edges of a forward CSR (row u lists u -> v), in place.

    ``x`` holds the sources' start values (0) and inf elsewhere on entry, ``pred`` -1 everywhere. On return
    ``pred[v]`` is the node whose relaxation last lowered ``x[v]``: ``x[v] == fl(x[pred[v]] + w)`` exactly,
    and ``pred[v]`` was settled before ``v`` was, so the predecessors form a forest (no cycle, zero-weight
    cycles included) rooted at the sources. The search stops at the first state popped above ``limit``:
    every state <= ``limit`` (and its predecessor) is then final; the caller turns the others into inf.
    ``order`` receives the settled nodes in the order they settled (nondecreasing distance: networkx's
    "nearest first" without a sort). ``want_pred`` False leaves ``pred`` alone (it may then be a 1-entry
    dummy): on a big graph its random writes cost a cache miss per update. Returns the number settled.
    """
    n = x.shape[0]
    pos = np.full(n, NEVER, dtype=np.uint32)
    hk = np.empty(max(n, 1), dtype=np.float64)
    hv = np.empty(max(n, 1), dtype=np.uint32)
    one = np.uint64(1)
    size = np.uint64(0)
    for s in sources:
        if pos[s] == NEVER:  # a source given twice is queued once
            heap_up(hk, hv, pos, size, x[s], np.uint32(s))
            size += one
    settled = 0
    while size > 0:
        j = np.uint64(hv[0])
        d = hk[0]
        if d > limit:  # every key left is larger: nothing at or below the limit can change
            break
        pos[j] = SETTLED
        order[settled] = j
        settled += 1
        size -= one
        if size > 0:
            heap_down(hk, hv, pos, size)
        pj = np.int32(j)
        e = np.uint64(indptr[j])
        end = np.uint64(indptr[j + one])
        while e < end:
            i = np.uint64(indices[e])
            size, u = heap_relax(x, hk, hv, pos, size, i, d + weights[e])
            if want_pred and u:
                pred[i] = pj
            e += one
    return settled
