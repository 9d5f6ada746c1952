"""Exact event-triggered BMC (label setting) on grids, without per-edge arrays.

The kernels here are unrolled on purpose: the eight moves are written out with unsigned constant offsets
(about 3x faster than a loop over ``offs``), in a branchy and a branch-free form per map type. Each move
calls a shared relax step of :mod:`._common` (``inline="always"``) directly from the kernel: wrapping those
calls in a helper of their own (an inline function inside an inline function) leaves reference counting of
the arrays in the inner loop and made the branchy kernel 2-4x slower (measured).

Grids have only two step costs (``c1`` orthogonal, ``c2`` diagonal).  With one FIFO queue per cost the
queues stay sorted by key on their own: the node popped next is the smaller of the two heads, and
everything pushed onto queue ``q`` has key ``popped + c_q``, which never decreases because first
settlements never decrease (floating-point addition is monotone).  So this is Dijkstra's algorithm with
O(1) queue operations: every reachable cell is settled at its exact equilibrium value.

A cell enters each queue at most once (a later push onto the same queue has a key no smaller than the
first one, so it cannot improve the cell). An entry is stale when the cell was lowered later through the
other queue; it is popped by its current state, which is exact (see :func:`grid_event`), and popping an
already settled cell again only repeats relaxations that fail. Stale entries are 0.1-3 % of the pops on
the benchmark maps, so this costs less than a tag array would (one byte per cell, read at every pop).
The queues are ring buffers that hold only the wave front (the caller retries with longer ones on
overflow), so the memory is the state vector plus the front.

Irregular obstacle fields use :func:`grid_buckets` instead: buckets of width ``c1`` (the smallest step)
settle each bucket's cells in any order, so no comparison of two queue heads chooses the next cell and the
branch-free relaxation keeps its speed beyond the caches.
"""

from __future__ import annotations

import numpy as np
from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

from ..._compile import njit
from ._common import grid_steps, relax4, relax4_ring, relax_ring

MODE_BRANCHY = 0
MODE_BRANCH_FREE = 1
MODE_CORRIDOR = 2
MODE_BUCKETS = 3  # not a grid_event mode: the caller runs grid_buckets
N_BUCKETS = 4  # c2 < 2 c1, so a relaxation lands at most 2 buckets ahead (+1 for rounding)
BUCKET_AHEAD = 16  # grid_buckets prefetches for the cell this many places ahead in its bucket
QUEUE_AHEAD = 4  # grid_event prefetches for the cells this many places behind each queue head ...
PREFETCH_MIN_CELLS = 1 << 19  # ... in corridor mode, and in branchy mode on grids of more cells than this


@intrinsic
def _prefetch(typingctx, arr, idx):
    """``llvm.prefetch`` (read, keep in all cache levels) of ``arr[idx]``: a hint that never faults, so an
    index past the grid (a border cell's missing neighbour row) is harmless."""
    sig = types.void(arr, idx)

    def codegen(context, builder, signature, args):
        ary = context.make_array(signature.args[0])(context, builder, args[0])
        i = args[1]
        if i.type.width < 64:
            i = builder.zext(i, ir.IntType(64))
        i8p = ir.IntType(8).as_pointer()
        i32 = ir.IntType(32)
        fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(ir.VoidType(), [i8p, i32, i32, i32]),
                                            "llvm.prefetch.p0")
        builder.call(fn, [builder.bitcast(builder.gep(ary.data, [i]), i8p), i32(0), i32(3), i32(1)])
        return context.get_dummy_value()

    return sig, codegen


@njit(cache=True, nogil=True, inline="always")
def _prefetch_cell(x, moves, j, w):
    # the lines a cell's relaxation first touches: its move bits and the rows above and below it in x
    # (its own row was touched when it was queued)
    _prefetch(moves, j)
    _prefetch(x, j - w)
    _prefetch(x, j + w)


@njit(cache=True, nogil=True)
def grid_mode(moves):
    """Which kernel and relaxation code suit a map (see :func:`grid_event`), from its move bits.

    Maps with diagonal moves where under 60 % of the free cells have all eight moves legal (irregular
    obstacle fields, mazes with wide corridors) get ``MODE_BUCKETS``: :func:`grid_buckets` with branch-free
    relaxation, at every size. Their move bits are unpredictable, and without the comparison of two queue
    heads the branch-free code keeps its speed beyond the caches. Against the best two-queue mode, both
    with prefetching (benchmarks/bench_kernels.py, minima of 25 interleaved rounds, loaded machine): 20-35 %
    faster on random512-40-0, random512-10-0, maze512-4-0 and random1024-20; 17-83 % slower on mostly open
    maps (Berlin_0_256, arena2, maze512-32-0, open1024), which keep the branchy code: its bit tests are
    predicted and it does fewer stores.

    Corridor maps (diagonal moves legal from under 30 % of the free cells: mazes) get branch-free
    orthogonal moves and a skipped diagonal group (1.8x faster on maze512-1-0), at every size: with the
    prefetching of :func:`queue_ahead` it is as fast as the branchy code on mazes of 8M cells and faster
    below (without it, the first touches of ``x`` beyond the caches serialised there, because the queue
    slot of the next push depends on them: mazes of 2048^2 cells ran 15-20 % slower than branchy).
    ``MODE_BRANCH_FREE`` (all moves branch-free in the two-queue kernel) is kept for the benchmarks; the
    bucket kernel replaced it.
    """
    free = 0
    full = 0
    diag = 0
    for b in moves:
        free += b != 0
        full += b == 255
        diag += (b & 240) != 0
    if free == 0:
        return MODE_BRANCHY
    if diag >= 0.3 * free and full < 0.6 * free:
        return MODE_BUCKETS
    if diag < 0.3 * free:
        return MODE_CORRIDOR
    return MODE_BRANCHY


def queue_ahead(mode: int, cells: int) -> int:
    """The prefetch distance ``ahead`` for :func:`grid_event` in ``mode`` on a grid of ``cells`` cells.

    Corridor code always prefetches (its next queue slot waits on the neighbour loads, so a miss stalls it:
    9-13 % faster on maze512-1-0 and maze1024, 20-30 % on perfect mazes of 2-8M cells); branchy code
    only beyond the L2 cache, where it gained up to 8 % on open grids of 16M cells and 10-15 % on
    mazes of 2-8M, and lost 3-10 % on maps that fit it.
    """
    return QUEUE_AHEAD if mode == MODE_CORRIDOR or cells > PREFETCH_MIN_CELLS else 0


@njit(cache=True, nogil=True)
def grid_event(x, leaders_idx, moves, width, c1, c2, q0, q1, mode=0, ahead=0):
    """Exact multi-source distances on a grid, in place in ``x`` (0 on leaders, inf elsewhere on entry).

    ``moves[p]`` bit k says the move ``DIRECTIONS[k]`` (N, E, S, W, NE, SE, SW, NW) from cell p is legal;
    orthogonal moves cost ``c1`` and diagonal ones ``c2`` (the reverse move has the same cost, so the grid
    is its own reverse). ``q0``, ``q1`` are the two ring buffers (same power-of-two length, uint32 indices
    below 2**32 cells). Returns the number of updates, or -1 if a queue overflowed (the caller retries with
    longer buffers).

    The next cell is the head with the smaller state. A head may be stale (the cell was lowered later
    through the other queue): its state is then still <= its queue's key, so it is the smallest unsettled
    state or an already settled cell, whose relaxations all fail. So no tag array is needed.

    ``mode`` (:func:`grid_mode`) picks the relaxation code; all give the same bits. ``MODE_BRANCHY`` tests
    each move bit and ``v < x[i]`` with branches. ``MODE_BRANCH_FREE`` turns an illegal move into a
    relaxation of the cell itself (``x[j] <= v``, so it never lowers) and writes ``min(v, x[i])`` and the
    queue slot unconditionally, advancing the tail by the comparison: no branch on the move bits, which
    are unpredictable on random obstacle maps. ``MODE_CORRIDOR`` does that for the orthogonal moves only.

    Indices are unsigned and the eight neighbour offsets are unrolled constants: this removes numba's
    negative-index wrap-around checks from the inner loop (about 3x faster than a loop over ``offs``).

    ``ahead > 0`` prefetches, at every pop, the move bits and the rows above and below of the cells
    ``ahead`` places behind both heads: the queues say which cells come next, and their first touches
    miss beyond the caches (:func:`queue_ahead` says when it pays).
    """
    mask = q0.shape[0] - 1
    h0 = 0
    n0 = 0
    h1 = 0
    n1 = 0
    for s in leaders_idx:
        q0[n0] = s
        n0 += 1
        if n0 >= mask:
            return -1
    w, one, wp, wm = grid_steps(width)
    updates = 0
    while True:
        if n0 > 0:
            j = np.uint64(q0[h0])
            d = x[j]
            if n1 > 0:
                j1 = np.uint64(q1[h1])
                d1 = x[j1]
                if d1 < d:
                    j = j1
                    d = d1
                    h1 = (h1 + 1) & mask
                    n1 -= 1
                else:
                    h0 = (h0 + 1) & mask
                    n0 -= 1
            else:
                h0 = (h0 + 1) & mask
                n0 -= 1
        elif n1 > 0:
            j = np.uint64(q1[h1])
            d = x[j]
            h1 = (h1 + 1) & mask
            n1 -= 1
        else:
            break
        if ahead > 0:
            if n0 > ahead:
                _prefetch_cell(x, moves, np.uint64(q0[(h0 + ahead) & mask]), w)
            if n1 > ahead:
                _prefetch_cell(x, moves, np.uint64(q1[(h1 + ahead) & mask]), w)
        b = moves[j]
        m = n0 + n1
        if mode == 0:
            if b & 15:
                v = d + c1
                if b & 1:
                    n0 = relax_ring(x, q0, h0, n0, mask, j - w, v)
                if b & 2:
                    n0 = relax_ring(x, q0, h0, n0, mask, j + one, v)
                if b & 4:
                    n0 = relax_ring(x, q0, h0, n0, mask, j + w, v)
                if b & 8:
                    n0 = relax_ring(x, q0, h0, n0, mask, j - one, v)
            if b & 240:
                v = d + c2
                if b & 16:
                    n1 = relax_ring(x, q1, h1, n1, mask, j - wm, v)
                if b & 32:
                    n1 = relax_ring(x, q1, h1, n1, mask, j + wp, v)
                if b & 64:
                    n1 = relax_ring(x, q1, h1, n1, mask, j + wm, v)
                if b & 128:
                    n1 = relax_ring(x, q1, h1, n1, mask, j - wp, v)
        else:
            n0 = relax4_ring(x, q0, h0, n0, mask, j - w if b & 1 else j, j + one if b & 2 else j,
                             j + w if b & 4 else j, j - one if b & 8 else j, d + c1)
            if mode == 1:
                n1 = relax4_ring(x, q1, h1, n1, mask, j - wm if b & 16 else j, j + wp if b & 32 else j,
                                 j + wm if b & 64 else j, j - wp if b & 128 else j, d + c2)
            else:
                if b & 240:
                    v = d + c2
                    if b & 16:
                        n1 = relax_ring(x, q1, h1, n1, mask, j - wm, v)
                    if b & 32:
                        n1 = relax_ring(x, q1, h1, n1, mask, j + wp, v)
                    if b & 64:
                        n1 = relax_ring(x, q1, h1, n1, mask, j + wm, v)
                    if b & 128:
                        n1 = relax_ring(x, q1, h1, n1, mask, j - wp, v)
        updates += n0 + n1 - m
        if n0 + 4 > mask or n1 + 4 > mask:
            return -1
    return updates


@njit(cache=True, nogil=True)
def grid_buckets(x, leaders_idx, moves, width, c1, c2, buf):
    """:func:`grid_event` with buckets of width ``c1`` instead of two sorted queues (same arguments except
    ``buf``: ``5 * cap`` uint32 or uint64 slots, four buckets and one work list of ``cap`` slots each).
    Returns the number of updates, or -1 if a bucket overflowed (the caller retries with a longer ``buf``).

    A cell with state ``d`` lies in bucket ``floor(d / c1)``. When bucket ``k`` is reached, every state
    below ``k c1`` is final and relaxed, and a relaxation adds at least ``c1``, so no cell of bucket ``k``
    can be lowered by a cell of bucket ``k`` or later: its cells are final and are settled in push order,
    with no comparison of queue heads (a branch the CPU cannot predict, which caps how far it runs ahead
    into the next cells' cache misses). Diagonal steps (``c2 < 2 c1``) land at most two buckets ahead, so
    four buckets in a ring suffice. Should rounding of ``d / c1`` ever put a relaxed cell back into bucket
    ``k``, it is queued again and bucket ``k`` is repeated: the kernel is label-correcting and stops at the
    same unique fixpoint as Dijkstra, bit for bit. An entry is stale when its cell was lowered into an
    earlier bucket since (it was settled there); it is skipped by its current bucket.

    The relaxation is branch-free (``MODE_BRANCH_FREE`` of :func:`grid_event`), for irregular obstacle
    fields; the buckets live in ``buf``, so the memory is the state vector plus the wave front. The move
    bits and the rows above and below of the cell ``BUCKET_AHEAD`` places ahead in the bucket are
    prefetched: this removes most of the growth of the time per cell with the grid size (random 20 % maps
    of 4096^2 cells: 37 -> 26 ns per cell; 512^2: 20 -> 18).
    """
    cap = buf.shape[0] // (N_BUCKETS + 1)
    off = np.arange(N_BUCKETS + 1) * cap  # off[b]: segment of bucket slot b; off[N_BUCKETS]: the work list
    cnt = np.zeros(N_BUCKETS, np.int64)
    inv = 1.0 / np.float64(c1)
    n = 0
    for s in leaders_idx:
        buf[n] = s
        n += 1
        if n + 4 > cap:
            return -1
    cnt[0] = n
    pending = n
    w, one, wp, wm = grid_steps(width)
    updates = 0
    k = 0
    while pending > 0:
        b = k & (N_BUCKETS - 1)
        m = cnt[b]
        if m == 0:
            k += 1
            continue
        base = off[b]  # bucket k becomes the work list; pushes into bucket k (rounding) go to a fresh one
        off[b] = off[N_BUCKETS]
        off[N_BUCKETS] = base
        cnt[b] = 0
        pending -= m
        for t in range(m):
            j = np.uint64(buf[base + t])
            if t + BUCKET_AHEAD < m:
                _prefetch_cell(x, moves, np.uint64(buf[base + t + BUCKET_AHEAD]), w)
            d = x[j]
            if np.int64(np.float64(d) * inv) != k:
                continue  # stale: settled in an earlier bucket
            bb = moves[j]
            v = d + c1
            kb = np.int64(np.float64(v) * inv) & (N_BUCKETS - 1)
            n0 = cnt[kb]
            n = relax4(x, buf, off[kb], n0, j - w if bb & 1 else j, j + one if bb & 2 else j,
                        j + w if bb & 4 else j, j - one if bb & 8 else j, v)
            cnt[kb] = n
            if n + 4 > cap:
                return -1
            u = n - n0
            if bb & 240:
                v = d + c2
                kb = np.int64(np.float64(v) * inv) & (N_BUCKETS - 1)
                n0 = cnt[kb]
                n = relax4(x, buf, off[kb], n0, j - wm if bb & 16 else j, j + wp if bb & 32 else j,
                            j + wm if bb & 64 else j, j - wp if bb & 128 else j, v)
                cnt[kb] = n
                if n + 4 > cap:
                    return -1
                u += n - n0
            pending += u
            updates += u
    return updates


@njit(cache=True, nogil=True)
def grid_bfs(x, leaders_idx, moves, width, c1, q):
    """:func:`grid_event` for grids with orthogonal moves only (one cost): one FIFO queue is already
    sorted, each cell is queued once, and no tag is needed. Returns updates, or -1 on queue overflow."""
    mask = q.shape[0] - 1
    h = 0
    cnt = 0
    for s in leaders_idx:
        q[cnt] = s
        cnt += 1
        if cnt >= mask:
            return -1
    w, one, wp, wm = grid_steps(width)
    updates = 0
    while cnt > 0:
        j = np.uint64(q[h])
        h = (h + 1) & mask
        cnt -= 1
        b = moves[j]
        v = x[j] + c1
        m = cnt
        if b & 1:
            cnt = relax_ring(x, q, h, cnt, mask, j - w, v)
        if b & 2:
            cnt = relax_ring(x, q, h, cnt, mask, j + one, v)
        if b & 4:
            cnt = relax_ring(x, q, h, cnt, mask, j + w, v)
        if b & 8:
            cnt = relax_ring(x, q, h, cnt, mask, j - one, v)
        updates += cnt - m
        if cnt + 4 > mask:
            return -1
    return updates


@njit(cache=True, nogil=True)
def grid_event_seeded(x, seeds, moves, width, c1, c2, q0, q1, mode=0, ahead=0):
    """:func:`grid_event` from given states: propagate only the improvements of ``seeds`` (in place in ``x``).

    ``x`` holds valid upper bounds (a previous fixed point, +inf where unknown); ``seeds`` are the cells
    whose states were just lowered (a Dask tile's improved halo cells, and its leaders on its first solve),
    **sorted by state**. They form a third sorted queue beside the two of :func:`grid_event`: every pop
    takes the smallest of the three heads, so the two queues stay sorted and each cell the improvements
    reach is settled once, as in a single-process solve; cells they do not reach are never touched. The
    fixed point is the one :func:`grid_event` reaches (the kernel is label-correcting: an unsorted
    ``seeds`` only costs time). Same arguments and return value as :func:`grid_event` (``seeds`` for
    ``leaders_idx``); ``mode`` 0, 1 or 2.

    It repeats :func:`grid_event`'s relaxations rather than replacing it: the third head costs every pop a
    comparison, and a single-process solve through this kernel (seeds = the leaders) took 1.00-1.30x the
    time of :func:`grid_event` (session 11, 5 maps, same answers; slowest on small open maps).
    """
    mask = q0.shape[0] - 1
    ns = seeds.shape[0]
    hs = 0
    h0 = 0
    n0 = 0
    h1 = 0
    n1 = 0
    w, one, wp, wm = grid_steps(width)
    updates = 0
    inf = np.inf
    while True:
        # the smallest of three heads (seed list, orthogonal queue, diagonal queue)
        d = inf
        k = -1
        j = np.uint64(0)
        if hs < ns:
            j = np.uint64(seeds[hs])
            d = x[j]
            k = 2
        if n0 > 0:
            j0 = np.uint64(q0[h0])
            d0 = x[j0]
            if k < 0 or d0 < d:
                j = j0
                d = d0
                k = 0
        if n1 > 0:
            j1 = np.uint64(q1[h1])
            d1 = x[j1]
            if k < 0 or d1 < d:
                j = j1
                d = d1
                k = 1
        if k < 0:
            break
        if k == 2:
            hs += 1
        elif k == 0:
            h0 = (h0 + 1) & mask
            n0 -= 1
        else:
            h1 = (h1 + 1) & mask
            n1 -= 1
        if ahead > 0:
            if n0 > ahead:
                _prefetch_cell(x, moves, np.uint64(q0[(h0 + ahead) & mask]), w)
            if n1 > ahead:
                _prefetch_cell(x, moves, np.uint64(q1[(h1 + ahead) & mask]), w)
        b = moves[j]
        m = n0 + n1
        if mode == 0:
            if b & 15:
                v = d + c1
                if b & 1:
                    n0 = relax_ring(x, q0, h0, n0, mask, j - w, v)
                if b & 2:
                    n0 = relax_ring(x, q0, h0, n0, mask, j + one, v)
                if b & 4:
                    n0 = relax_ring(x, q0, h0, n0, mask, j + w, v)
                if b & 8:
                    n0 = relax_ring(x, q0, h0, n0, mask, j - one, v)
            if b & 240:
                v = d + c2
                if b & 16:
                    n1 = relax_ring(x, q1, h1, n1, mask, j - wm, v)
                if b & 32:
                    n1 = relax_ring(x, q1, h1, n1, mask, j + wp, v)
                if b & 64:
                    n1 = relax_ring(x, q1, h1, n1, mask, j + wm, v)
                if b & 128:
                    n1 = relax_ring(x, q1, h1, n1, mask, j - wp, v)
        else:
            n0 = relax4_ring(x, q0, h0, n0, mask, j - w if b & 1 else j, j + one if b & 2 else j,
                             j + w if b & 4 else j, j - one if b & 8 else j, d + c1)
            if mode == 1:
                n1 = relax4_ring(x, q1, h1, n1, mask, j - wm if b & 16 else j, j + wp if b & 32 else j,
                                 j + wm if b & 64 else j, j - wp if b & 128 else j, d + c2)
            elif b & 240:
                v = d + c2
                if b & 16:
                    n1 = relax_ring(x, q1, h1, n1, mask, j - wm, v)
                if b & 32:
                    n1 = relax_ring(x, q1, h1, n1, mask, j + wp, v)
                if b & 64:
                    n1 = relax_ring(x, q1, h1, n1, mask, j + wm, v)
                if b & 128:
                    n1 = relax_ring(x, q1, h1, n1, mask, j - wp, v)
        updates += n0 + n1 - m
        if n0 + 4 > mask or n1 + 4 > mask:
            return -1
    return updates
