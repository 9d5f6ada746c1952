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
* :func:`csr_buckets`: the same forward search with Dinitz's buckets instead of the heap, where every weight is
  > 0 and the weight ratio fits a ring (:func:`bucket_plan`): buckets ``w_min`` wide need no heap, and knowing
  the nodes due a few buckets ahead lets the kernel prefetch their rows (big graphs are memory bound). On
  random geometric and road-like graphs of 10^6 nodes the search is 2-2.5x faster than the heap's (measured
  under load, CPU time); it hands over to the heap when buckets run empty.
"""

from __future__ import annotations

import numpy as np
from llvmlite import ir
from llvmlite.binding import llvm_version_info
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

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
def heap_of_sources(x, sources):
    """A float64-keyed indexed heap (pos, keys, nodes, size) over ``x.shape[0]`` nodes holding each source at
    its state ``x[s]`` (a source given twice is queued once): the start of :func:`event_relax` and
    :func:`csr_expand`."""
    n = x.shape[0]
    pos = np.full(n, NEVER, dtype=np.uint32)
    hk = np.empty(max(n, 1), dtype=np.float64)
    hv = np.empty(max(n, 1), dtype=np.uint32)
    size = np.uint64(0)
    for s in sources:
        if pos[s] == NEVER:
            heap_up(hk, hv, pos, size, np.float64(x[s]), np.uint32(s))
            size += np.uint64(1)
    return pos, hk, hv, size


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
    pos, hk, hv, size = heap_of_sources(x, leaders_idx)
    one = np.uint64(1)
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
    pos, hk, hv, size = heap_of_sources(x, sources)
    return heap_expand(x, pred, order, 0, (pos, hk, hv), size, indptr, indices, weights, limit, want_pred)


@njit(cache=True, nogil=True)
def heap_expand(x, pred, order, settled, heap, size, indptr, indices, weights, limit, want_pred):
    """The heap loop of :func:`csr_expand` from a given state: ``size`` entries queued in the indexed heap
    ``heap = (pos, hk, hv)``, ``settled`` nodes already in ``order`` (their ``pos`` SETTLED). Returns the
    number settled. (A kernel of its own, not an inline helper, so that :func:`csr_buckets` can hand over.)"""
    pos, hk, hv = heap
    one = np.uint64(1)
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


# the intrinsic's name carries its pointer type: "p0" where LLVM has only opaque pointers (17 on), "p0i8" before
_PREFETCH = "llvm.prefetch.p0" if llvm_version_info[0] >= 17 else "llvm.prefetch.p0i8"


@intrinsic
def prefetch(typingctx, arr, idx):
    """Hint the CPU to load ``arr[idx]`` into cache (LLVM's prefetch: read, keep; no fault if out of range)."""
    def codegen(context, builder, sig, args):
        aryty = sig.args[0]
        ary = context.make_array(aryty)(context, builder, args[0])
        ptr = cgutils.get_item_pointer(context, builder, aryty, ary, [args[1]], wraparound=False, boundscheck=False)
        i8p = ir.IntType(8).as_pointer()
        i32 = ir.IntType(32)
        fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(ir.VoidType(), [i8p, i32, i32, i32]),
                                            _PREFETCH)
        builder.call(fn, [builder.bitcast(ptr, i8p), i32(0), i32(3), i32(1)])
        return context.get_dummy_value()
    return types.none(arr, idx), codegen


# Dinitz's bucket rule in floating point. Buckets are ``delta = w_min (1 - BUCKET_MARGIN)`` wide, so two states
# in one bucket differ by less than any edge weight even after the roundings of ``x * (1 / delta)`` and of
# ``x + w``: those errors are below 2^-52 * MAX_BUCKETS = 2^-24 of w_min, far under the 2^-16 margin.
BUCKET_MARGIN = 2.0**-16
MAX_BUCKETS = 1 << 28  # beyond this many buckets the search hands over to the heap
SMALL_BUCKET = 16  # insertion sort up to this many nodes, argsort above
AHEAD_PTR = 32  # buckets ahead whose row bounds are prefetched
AHEAD_ROW = 12  # buckets ahead whose rows (indices, weights) are prefetched
AHEAD_IN = 6  # nodes ahead within one bucket


@njit(cache=True, nogil=True)
def csr_buckets(x, pred, order, sources, indptr, indices, weights, limit, want_pred, delta, ring_bits, max_empty):
    """:func:`csr_expand` with Dinitz's buckets instead of a heap: the same distances bit for bit, the same
    predecessor rule (the last strict improvement), ``order`` nondecreasing too.

    With every weight >= ``w_min`` > 0 and buckets ``delta`` < ``w_min`` wide, the nodes of the lowest
    non-empty bucket are final (a relaxation from one adds at least ``w_min``), so a bucket is settled without a
    heap; it is sorted (small: insertion sort) only so that ``order`` stays nearest first. The buckets are a
    ring of ``2**ring_bits`` lists (longer than the widest edge in buckets) of pushes; a node lowered within
    its bucket is not pushed again, and an entry whose node has since moved to a lower bucket is stale. After
    ``max_empty`` empty buckets (or :data:`MAX_BUCKETS`) the search hands its state to the heap
    (:func:`heap_expand`): buckets pay O(n + m + D / delta), the heap O(m log n). Returns the number settled.
    """
    n = x.shape[0]
    inv = 1.0 / delta
    mask = np.int64((1 << ring_bits) - 1)
    head = np.full(1 << ring_bits, -1, dtype=np.int32)
    src = np.unique(sources)  # a source given twice is queued once
    cap = src.shape[0] + indices.shape[0]  # every push is a strict improvement: one per edge at most
    ent = np.empty(cap, dtype=np.uint32)
    nxt = np.empty(cap, dtype=np.int32)
    top = 0
    cur = np.int64(MAX_BUCKETS)
    for s in src:
        b = np.int64(x[s] * inv)
        cur = min(cur, b)
        ent[top] = np.uint32(s)
        nxt[top] = head[b & mask]
        head[b & mask] = top
        top += 1
    live = top  # entries in the ring, stale ones included
    buf = np.empty(max(n, 1), dtype=np.uint32)
    key = np.empty(max(n, 1), dtype=np.float64)
    settled = 0
    empty = 0
    ahead = mask > 2 * AHEAD_PTR  # a short ring (weights within a factor ~64) would look at itself
    while live > 0:
        if ahead:
            # software pipeline: the rows of the nodes due in AHEAD_ROW buckets, the row bounds of those due in
            # AHEAD_PTR (the list of a bucket that far ahead is mostly complete: edges are many buckets long)
            h = head[(cur + AHEAD_PTR) & mask]
            while h >= 0:
                prefetch(indptr, ent[h])
                h = nxt[h]
            h = head[(cur + AHEAD_ROW) & mask]
            while h >= 0:
                a = indptr[ent[h]]
                prefetch(indices, a)
                prefetch(weights, a)
                h = nxt[h]
        h = head[cur & mask]
        if h < 0:
            cur += 1
            empty += 1
            if empty > max_empty or cur >= MAX_BUCKETS:
                return _to_heap(x, pred, order, settled, inv, cur, indptr, indices, weights, limit, want_pred)
            continue
        head[cur & mask] = -1
        k = 0
        while h >= 0:  # the bucket's live entries
            v = ent[h]
            h = nxt[h]
            live -= 1
            xv = x[v]
            if np.int64(xv * inv) == cur:  # else stale: v was lowered into a bucket already settled
                key[k] = xv
                buf[k] = v
                k += 1
        if k > SMALL_BUCKET:  # sorted by state, only for the nearest-first order
            by = np.argsort(key[:k])
            buf[:k] = buf[:k][by]
            key[:k] = key[:k][by]
        else:
            for q in range(1, k):
                kv = key[q]
                bv = buf[q]
                r = q
                while r > 0 and key[r - 1] > kv:
                    key[r] = key[r - 1]
                    buf[r] = buf[r - 1]
                    r -= 1
                key[r] = kv
                buf[r] = bv
        for q in range(k):
            if q + 2 * AHEAD_IN < k:  # a big bucket (a narrow weight range): the same pipeline within it
                prefetch(indptr, buf[q + 2 * AHEAD_IN])
            if q + AHEAD_IN < k:
                a = indptr[buf[q + AHEAD_IN]]
                prefetch(indices, a)
                prefetch(weights, a)
            d = key[q]
            if d > limit:
                return settled  # every state in a later bucket is larger still
            j = buf[q]
            order[settled] = j
            settled += 1
            pj = np.int32(j)
            for e in range(indptr[j], indptr[j + 1]):
                i = indices[e]
                v = d + weights[e]
                old = x[i]
                if v < old:  # never a settled node, nor one of this bucket: those are below d + w_min
                    x[i] = v
                    if want_pred:
                        pred[i] = pj
                    b = np.int64(v * inv)
                    if old == np.inf or np.int64(old * inv) != b:
                        ent[top] = np.uint32(i)
                        nxt[top] = head[b & mask]
                        head[b & mask] = top
                        top += 1
                        live += 1
        cur += 1
    return settled


@njit(cache=True, nogil=True)
def _to_heap(x, pred, order, settled, inv, cur, indptr, indices, weights, limit, want_pred):
    """Hand a bucket search over to the heap between buckets: the nodes below bucket ``cur`` are settled,
    every other finite state is queued."""
    n = x.shape[0]
    pos = np.full(n, NEVER, dtype=np.uint32)
    hk = np.empty(max(n, 1), dtype=np.float64)
    hv = np.empty(max(n, 1), dtype=np.uint32)
    size = np.uint64(0)
    for v in range(n):
        if x[v] < np.inf:
            if np.int64(x[v] * inv) < cur:
                pos[v] = SETTLED
            else:
                heap_up(hk, hv, pos, size, x[v], np.uint32(v))
                size += np.uint64(1)
    return heap_expand(x, pred, order, settled, (pos, hk, hv), size, indptr, indices, weights, limit, want_pred)


@njit(cache=True, nogil=True)
def weight_range(weights):
    """(smallest, largest) weight in one pass ((inf, -inf) without edges)."""
    lo = np.inf
    hi = -np.inf
    for e in range(weights.shape[0]):
        w = weights[e]
        lo = min(lo, w)
        hi = max(hi, w)
    return lo, hi


def bucket_plan(n: int, m: int, w_min: float, w_max: float) -> tuple[float, int] | None:
    """(bucket width, ring bits) for :func:`csr_buckets` on a graph of ``n`` nodes, ``m`` edges and weights in
    ``[w_min, w_max]``, or None where the heap must run: a zero weight (no bucket is final), a ring longer than
    the graph (``w_max / w_min`` above about ``4 n``: its memory and its scan would cost more than the heap
    saves), more pushes than int32 entry numbers hold."""
    if not (0.0 < w_min <= w_max < np.inf) or n + m >= 2**31 - 1:  # no edges: (inf, -inf)
        return None
    delta = w_min * (1.0 - BUCKET_MARGIN)
    span = w_max / delta + 2.0
    if span > 4.0 * n + 65536.0:
        return None
    return delta, max(1, int(np.ceil(np.log2(span))))
