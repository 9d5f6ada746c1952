"""Exact grid distances on several cores: the two-queue kernel of :mod:`._grid_fast` on row stripes.

The rows are cut into stripes of ``2**shift`` rows, dealt round-robin to ``P`` workers, so every wave front
is shared by all workers whatever the leaders (one band per worker would leave a worker idle until the
wave reaches its band). Each worker owns the states of its stripes: it is the only one that writes them.

The workers advance in rounds, one bucket of width ``delta = c1`` (the smallest step) per round: in a
round each worker settles its own cells whose state is below a common bound ``B`` (two sorted FIFO queues,
as the serial kernel), then ``B`` grows by ``c1`` (or jumps to ``c1`` above the smallest queued state). A
relaxation into another worker's stripe is not written there but posted to the worker's outbox; at the
start of the next round every worker applies the posts addressed to it (a post lowers the state and queues
the cell, like a local relaxation). A cell settled in a round has a state in ``[B - c1, B)``, so what it
posts is at least ``B``: no post arrives after its cell was due, and every cell is settled once, as in
Dijkstra's algorithm (bucket width = smallest step, as :func:`._grid_fast.grid_buckets`).

Where rounding makes a post arrive a little late, the cell is simply queued and relaxed again: inside a
worker the kernel is label-correcting, so it stays exact whatever the order. Every lowering queues its
cell, a queued cell is relaxed with its current state, and the run ends only when every queue and every
outbox is empty, i.e. at the fixed point x_i = min_j(x_j + w_ij) of the rounded sums, the same as the
serial kernel's (a state is the minimum over paths of its rounded path sum, whatever order finds it), so
the states are bit-identical. (A wider bucket was tried: posts then arrive late by up to a bucket and the
corrections cascade; on a 4096^2 open grid, 8 steps per round already doubled the updates.)

A round costs about 1.3 us of synchronisation (numba's OpenMP layer), so the front must be wide: on
mazes (fronts of a few cells) the kernel hands over to the serial one (``-2``, :func:`pending`).

Reading another worker's state to filter a post races with its writes; that is harmless because states
only decrease (an out-of-date read is larger, so at worst a useless post is sent) and aligned 8-byte loads
do not tear.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from ._grid_fast import _prefetch_cell

STRIPE_SHIFT = 7  # stripes of 128 rows: 2 / 128 of the pops take the slow path across a stripe edge
PARALLEL_MIN_CELLS = 1 << 21  # below this the rounds cost more than a second core gains
CHECK_ROUNDS = 1024  # every this many rounds the front is measured ...
MIN_FRONT = 256  # ... and below this many pops per round the serial kernel takes over
OUTBOX_MIN = 1 << 14  # outbox slots per worker and round, and at least ...
OUTBOX_PER_COL = 8  # ... this many per grid column (a front along a stripe edge posts up to 3 per cell)
_H0, _N0, _H1, _N1, _UPD, _OVER, _POPS = range(7)


@nb.njit(cache=True, nogil=True)
def _owner(i, w, shift, n_workers):
    return np.int64((i // w) >> shift) % n_workers


@nb.njit(cache=True, nogil=True)
def _post(ob_i, ob_v, ob_k, ob_n, s, p, i, v, kind):
    k = ob_n[s, p]
    ob_i[s, p, k] = i
    ob_v[s, p, k] = v
    ob_k[s, p, k] = kind
    ob_n[s, p] = k + 1


@nb.njit(cache=True, nogil=True)
def _push(x, q, st, p, qi, i, v, mask):
    # qi = 0 or 1: which queue; st row holds (h0, n0, h1, n1, ...)
    if v < x[i]:
        x[i] = v
        h = st[p, 2 * qi]
        n = st[p, 2 * qi + 1]
        q[p, (h + n) & mask] = i
        st[p, 2 * qi + 1] = n + 1
        st[p, _UPD] += 1


@nb.njit(cache=True, nogil=True)
def _edge_relax(p, x, moves, j, d, w, c1, c2, q0, q1, st, mask, top, bottom, ob_i, ob_v, ob_k, ob_n, s):
    # a cell in the first (top) or last (bottom) row of its stripe: the moves into the next stripe are posted
    b = moves[j]
    one = np.uint64(1)
    for k in range(8):
        if not (b >> k) & 1:
            continue
        diag = k >= 4
        v = d + (c2 if diag else c1)
        if k == 0:
            i, up, down = j - w, True, False
        elif k == 1:
            i, up, down = j + one, False, False
        elif k == 2:
            i, up, down = j + w, False, True
        elif k == 3:
            i, up, down = j - one, False, False
        elif k == 4:
            i, up, down = j - w + one, True, False
        elif k == 5:
            i, up, down = j + w + one, False, True
        elif k == 6:
            i, up, down = j + w - one, False, True
        else:
            i, up, down = j - w - one, True, False
        if (up and top) or (down and bottom):
            if v < x[i]:
                _post(ob_i, ob_v, ob_k, ob_n, s, p, i, v, np.uint8(diag))
        elif diag:
            _push(x, q1, st, p, 1, i, v, mask)
        else:
            _push(x, q0, st, p, 0, i, v, mask)


@nb.njit(cache=True, nogil=True)
def _round(p, n_workers, x, moves, w, c1, c2, q0, q1, st, shift, bound, ob_i, ob_v, ob_k, ob_n, s, ahead):
    """One worker's round: apply the posts of the last round addressed to it, then settle its cells below
    ``bound`` (stops early when its outbox is nearly full; the rest waits for the next round)."""
    mask = q0.shape[1] - 1
    ocap = ob_i.shape[2]
    last = 1 - s
    ob_n[s, p] = 0
    for src in range(n_workers):
        if src == p:
            continue
        for e in range(ob_n[last, src]):
            i = ob_i[last, src, e]
            if n_workers > 2 and _owner(i, w, shift, n_workers) != p:
                continue
            if ob_k[last, src, e]:
                _push(x, q1, st, p, 1, i, ob_v[last, src, e], mask)
            else:
                _push(x, q0, st, p, 0, i, ob_v[last, src, e], mask)
    h0 = st[p, _H0]
    n0 = st[p, _N0]
    h1 = st[p, _H1]
    n1 = st[p, _N1]
    one = np.uint64(1)
    wp = w + one
    wm = w - one
    smask = (1 << shift) - 1
    updates = 0
    pops = 0
    while n0 + n1 > 0 and ob_n[s, p] + 8 <= ocap:
        if n0 > 0:
            j = np.uint64(q0[p, h0])
            d = x[j]
            take1 = False
            if n1 > 0:
                j1 = np.uint64(q1[p, h1])
                d1 = x[j1]
                if d1 < d:
                    j = j1
                    d = d1
                    take1 = True
        else:
            j = np.uint64(q1[p, h1])
            d = x[j]
            take1 = True
        if d >= bound:
            break
        if take1:
            h1 = (h1 + 1) & mask
            n1 -= 1
        else:
            h0 = (h0 + 1) & mask
            n0 -= 1
        pops += 1
        if ahead > 0:
            if n0 > ahead:
                _prefetch_cell(x, moves, np.uint64(q0[p, (h0 + ahead) & mask]), w)
            if n1 > ahead:
                _prefetch_cell(x, moves, np.uint64(q1[p, (h1 + ahead) & mask]), w)
        pos = np.int64(j // w) & smask
        if pos == 0 or pos == smask:
            st[p, _H0] = h0
            st[p, _N0] = n0
            st[p, _H1] = h1
            st[p, _N1] = n1
            _edge_relax(p, x, moves, j, d, w, c1, c2, q0, q1, st, mask, pos == 0, pos == smask,
                        ob_i, ob_v, ob_k, ob_n, s)
            h0 = st[p, _H0]
            n0 = st[p, _N0]
            h1 = st[p, _H1]
            n1 = st[p, _N1]
        else:
            b = moves[j]
            m = n0 + n1
            if b & 15:
                v = d + c1
                if b & 1:
                    i = j - w
                    if v < x[i]:
                        x[i] = v
                        q0[p, (h0 + n0) & mask] = i
                        n0 += 1
                if b & 2:
                    i = j + one
                    if v < x[i]:
                        x[i] = v
                        q0[p, (h0 + n0) & mask] = i
                        n0 += 1
                if b & 4:
                    i = j + w
                    if v < x[i]:
                        x[i] = v
                        q0[p, (h0 + n0) & mask] = i
                        n0 += 1
                if b & 8:
                    i = j - one
                    if v < x[i]:
                        x[i] = v
                        q0[p, (h0 + n0) & mask] = i
                        n0 += 1
            if b & 240:
                v = d + c2
                if b & 16:
                    i = j - wm
                    if v < x[i]:
                        x[i] = v
                        q1[p, (h1 + n1) & mask] = i
                        n1 += 1
                if b & 32:
                    i = j + wp
                    if v < x[i]:
                        x[i] = v
                        q1[p, (h1 + n1) & mask] = i
                        n1 += 1
                if b & 64:
                    i = j + wm
                    if v < x[i]:
                        x[i] = v
                        q1[p, (h1 + n1) & mask] = i
                        n1 += 1
                if b & 128:
                    i = j - wp
                    if v < x[i]:
                        x[i] = v
                        q1[p, (h1 + n1) & mask] = i
                        n1 += 1
            updates += n0 + n1 - m
        if n0 + 8 > mask or n1 + 8 > mask:
            st[p, _OVER] = 1
            break
    st[p, _H0] = h0
    st[p, _N0] = n0
    st[p, _H1] = h1
    st[p, _N1] = n1
    st[p, _UPD] += updates
    st[p, _POPS] += pops


@nb.njit(cache=True, nogil=True)
def _next_bound(x, q0, q1, st, ob_v, ob_n, s, bound, delta):
    # the bound jumps over empty ranges: at least delta above the smallest queued or posted state
    lo = np.inf
    for p in range(st.shape[0]):
        if st[p, _N0] > 0:
            lo = min(lo, x[np.uint64(q0[p, st[p, _H0]])])
        if st[p, _N1] > 0:
            lo = min(lo, x[np.uint64(q1[p, st[p, _H1]])])
        for e in range(ob_n[s, p]):
            lo = min(lo, ob_v[s, p, e])
    return max(bound + delta, lo + delta)


@nb.njit(cache=True, parallel=True)
def grid_event_parallel(x, leaders_idx, moves, width, c1, c2, q0, q1, st, ob_i, ob_v, ob_k, ob_n, shift, delta,
                        ahead=0, check_rounds=1024, min_front=256):
    """Exact multi-source distances on a grid, in place in ``x`` (0 on leaders, inf elsewhere on entry), by
    ``P = q0.shape[0]`` workers on stripes of ``2**shift`` rows (module docstring).

    Same move bits and costs as :func:`._grid_fast.grid_event`. ``q0``, ``q1``: ``(P, cap)`` ring buffers
    (power-of-two ``cap``); ``st``: ``(P, 8)`` int64 zeros (queue heads and counts, updates, pops);
    ``ob_*``: the outboxes, ``(2, P, ocap)`` cells, states and kinds, and ``ob_n`` ``(2, P)``.
    Returns the number of updates (about the serial kernel's: a rounding-late post may re-lower a cell), -1
    if a queue overflowed (retry with longer buffers), or -2 when the wave front is too thin to share:
    fewer than ``min_front`` pops per round over the last ``check_rounds`` rounds (a maze's front is a few
    cells, and a round costs about a microsecond of synchronisation). Then :func:`pending` lists the cells
    to finish from with the serial kernel.
    """
    n_workers = q0.shape[0]
    w = np.uint64(width)
    mask = q0.shape[1] - 1
    for s in leaders_idx:
        p = _owner(np.uint64(s), w, shift, n_workers)
        q0[p, st[p, _N0]] = s
        st[p, _N0] += 1
        if st[p, _N0] >= mask:
            return -1
    bound = delta
    s = 0
    rounds = 0
    pops_mark = 0
    while True:
        for p in nb.prange(n_workers):
            _round(p, n_workers, x, moves, w, c1, c2, q0, q1, st, shift, bound, ob_i, ob_v, ob_k, ob_n, s, ahead)
        busy = False
        for p in range(n_workers):
            if st[p, _OVER]:
                return -1
            if st[p, _N0] + st[p, _N1] + ob_n[s, p] > 0:
                busy = True
        if not busy:
            break
        rounds += 1
        if rounds % check_rounds == 0:
            pops = st[:, _POPS].sum()
            if pops - pops_mark < min_front * check_rounds:
                st[0, 7] = s
                return -2
            pops_mark = pops
        bound = _next_bound(x, q0, q1, st, ob_v, ob_n, s, bound, delta)
        s = 1 - s
    return np.int64(st[:, _UPD].sum())


@nb.njit(cache=True, nogil=True)
def pending(x, q0, q1, st, ob_i, ob_v, ob_n):
    """After a ``-2`` return: apply the undelivered posts and list every queued cell, sorted by state (the
    seeds from which the serial kernel finishes exactly: every other reached cell is relaxed already).
    Returns ``(cells, updates so far)``."""
    s = st[0, 7]
    upd = st[:, _UPD].sum()
    n = 0
    for p in range(q0.shape[0]):
        n += st[p, _N0] + st[p, _N1] + ob_n[s, p]
    cells = np.empty(n, q0.dtype)
    k = 0
    mask = q0.shape[1] - 1
    for p in range(q0.shape[0]):
        for e in range(st[p, _N0]):
            cells[k] = q0[p, (st[p, _H0] + e) & mask]
            k += 1
        for e in range(st[p, _N1]):
            cells[k] = q1[p, (st[p, _H1] + e) & mask]
            k += 1
        for e in range(ob_n[s, p]):
            i = ob_i[s, p, e]
            if ob_v[s, p, e] < x[i]:
                x[i] = ob_v[s, p, e]
                upd += 1
                cells[k] = i
                k += 1
    cells = cells[:k]
    return cells[np.argsort(x[cells.astype(np.int64)], kind="mergesort")], upd


@nb.njit(cache=True, parallel=True)
def _touch(a):
    for p in nb.prange(a.shape[0]):
        a[p] += 1.0


def warm_up() -> None:
    """Start numba's threading layer (``numba.threading_layer()`` names it only after a parallel region)."""
    _touch(np.zeros(2))
