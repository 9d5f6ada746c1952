"""Exact grid distances on several cores: the two-queue kernel of :mod:`.grid_event` on row stripes.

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
Dijkstra's algorithm (bucket width = smallest step, as :func:`.grid_event.grid_buckets`).

Where rounding makes a post arrive a little late, the cell is simply queued and relaxed again: inside a
worker the kernel is label-correcting, so it stays exact whatever the order. Every lowering queues its
cell, a queued cell is relaxed with its current state, and the run ends only when every queue and every
outbox is empty, i.e. at the fixed point x_i = min_j(x_j + w_ij) of the rounded sums, the same as the
serial kernel's (a state is the minimum over paths of its rounded path sum, whatever order finds it), so
the states are bit-identical. (A wider bucket was tried: posts then arrive late by up to a bucket and the
corrections cascade; on a 4096^2 open grid, 8 steps per round already doubled the updates.)

A round costs about 1.3 us of synchronisation (numba's OpenMP layer), so the front must be wide, and
every core must be free: a parallel region waits at its end for a descheduled thread, a few ms per round
when another process holds a core. So the kernels run a chunk of rounds per call, and the caller
measures: on a thin front (mazes: a few cells) or slow rounds it hands over to the serial kernel, which
finishes from the queued cells (:func:`pending`).

Reading another worker's state to filter a post races with its writes; that is harmless because states
only decrease (an out-of-date read is larger, so at worst a useless post is sent) and aligned 8-byte loads
do not tear.

The relax steps are this kernel's own (per-worker counters on their own cache lines, posts across stripe
edges, late cells); only the branch-free bucket step is the shared :func:`._common.relax4`.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from ..._compile import njit
from ._common import relax4 as _relax4
from .grid_event import N_BUCKETS as _NB
from .grid_event import _prefetch_cell

STRIPE_SHIFT = 7  # stripes of 128 rows: 2 / 128 of the pops take the slow path across a stripe edge
PARALLEL_MIN_CELLS = 1 << 21  # below this the rounds cost more than a second core gains
CHECK_ROUNDS = 1024  # the front is measured over this many rounds ...
MIN_FRONT = 256  # ... and below this many pops per round the serial kernel takes over
POP_NS = 40.0  # the serial kernel also takes over when a chunk of rounds runs over 3x this per pop ...
ROUND_US = 3.0  # ... plus 3x this per round plus SLACK_S (another process holds a core: barriers wait)
SLACK_S = 5e-4
CHUNK_S = 2e-3  # the length of a chunk of rounds (one kernel call) when the rounds run at full speed
OUTBOX_MIN = 1 << 14  # outbox slots per worker and round, and at least ...
OUTBOX_PER_COL = 8  # ... this many per grid column (a front along a stripe edge posts up to 3 per cell)
_H0, _N0, _H1, _N1, _UPD, _OVER, _POPS = range(7)


@njit(cache=True, nogil=True)
def _owner(i, w, shift, n_workers):
    return np.int64((i // w) >> shift) % n_workers


@njit(cache=True, nogil=True, inline="always")
def _move(j, k, w):
    """The neighbour of cell ``j`` by move ``k`` (N, E, S, W, NE, SE, SW, NW) and its row step (-1, 0, 1)."""
    one = np.uint64(1)
    if k == 0:
        return j - w, -1
    if k == 1:
        return j + one, 0
    if k == 2:
        return j + w, 1
    if k == 3:
        return j - one, 0
    if k == 4:
        return j - w + one, -1
    if k == 5:
        return j + w + one, 1
    if k == 6:
        return j + w - one, 1
    return j - w - one, -1


@njit(cache=True, nogil=True)
def _push(x, q, stp, qi, i, v, mask):
    # queue qi (0: orthogonal, 1: diagonal) of the worker whose row of st is stp
    if v < x[i]:
        x[i] = v
        h = stp[2 * qi]
        n = stp[2 * qi + 1]
        q[(h + n) & mask] = i
        stp[2 * qi + 1] = n + 1
        stp[_UPD] += 1


@njit(cache=True, nogil=True)
def _edge_relax(x, moves, j, d, c1, c2, w, q0p, q1p, stp, mask, top, bottom, obi, obv, obk, nob):
    # a cell in the first (top) or last (bottom) row of its stripe: the moves into the next stripe are posted;
    # returns the new outbox count
    b = moves[j]
    for k in range(8):
        if not (b >> k) & 1:
            continue
        diag = k >= 4
        v = d + (c2 if diag else c1)
        i, dt = _move(j, k, w)
        if (dt < 0 and top) or (dt > 0 and bottom):
            if v < x[i]:
                obi[nob] = i
                obv[nob] = v
                obk[nob] = diag
                nob += 1
        elif diag:
            _push(x, q1p, stp, 1, i, v, mask)
        else:
            _push(x, q0p, stp, 0, i, v, mask)
    return nob


@njit(cache=True, nogil=True)
def _round(p, n_workers, x, moves, w, c1, c2, q0, q1, st, shift, bound, ob_i, ob_v, ob_k, ob_n, s, ahead):
    """One worker's round: apply the posts of the last round addressed to it, then settle its cells below
    ``bound`` (stops early when its outbox is nearly full; the rest waits for the next round)."""
    mask = q0.shape[1] - 1
    ocap = ob_i.shape[2]
    last = 1 - s
    q0p = q0[p]
    q1p = q1[p]
    stp = st[p]
    obi = ob_i[s, p]
    obv = ob_v[s, p]
    obk = ob_k[s, p]
    for src in range(n_workers):
        if src == p:
            continue
        for e in range(ob_n[last, src]):
            i = ob_i[last, src, e]
            if n_workers > 2 and _owner(i, w, shift, n_workers) != p:
                continue
            if ob_k[last, src, e]:
                _push(x, q1p, stp, 1, i, ob_v[last, src, e], mask)
            else:
                _push(x, q0p, stp, 0, i, ob_v[last, src, e], mask)
    h0 = stp[_H0]
    n0 = stp[_N0]
    h1 = stp[_H1]
    n1 = stp[_N1]
    one = np.uint64(1)
    wp = w + one
    wm = w - one
    smask = (1 << shift) - 1
    updates = 0
    pops = 0
    nob = 0
    while n0 + n1 > 0 and nob + 8 <= ocap:
        if n0 > 0:
            j = np.uint64(q0p[h0])
            d = x[j]
            take1 = False
            if n1 > 0:
                j1 = np.uint64(q1p[h1])
                d1 = x[j1]
                if d1 < d:
                    j = j1
                    d = d1
                    take1 = True
        else:
            j = np.uint64(q1p[h1])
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
                _prefetch_cell(x, moves, np.uint64(q0p[(h0 + ahead) & mask]), w)
            if n1 > ahead:
                _prefetch_cell(x, moves, np.uint64(q1p[(h1 + ahead) & mask]), w)
        pos = np.int64(j // w) & smask
        if pos == 0 or pos == smask:
            stp[_H0] = h0
            stp[_N0] = n0
            stp[_H1] = h1
            stp[_N1] = n1
            nob = _edge_relax(x, moves, j, d, c1, c2, w, q0p, q1p, stp, mask, pos == 0, pos == smask, obi, obv, obk,
                              nob)
            h0 = stp[_H0]
            n0 = stp[_N0]
            h1 = stp[_H1]
            n1 = stp[_N1]
        else:
            b = moves[j]
            m = n0 + n1
            if b & 15:
                v = d + c1
                if b & 1:
                    i = j - w
                    if v < x[i]:
                        x[i] = v
                        q0p[(h0 + n0) & mask] = i
                        n0 += 1
                if b & 2:
                    i = j + one
                    if v < x[i]:
                        x[i] = v
                        q0p[(h0 + n0) & mask] = i
                        n0 += 1
                if b & 4:
                    i = j + w
                    if v < x[i]:
                        x[i] = v
                        q0p[(h0 + n0) & mask] = i
                        n0 += 1
                if b & 8:
                    i = j - one
                    if v < x[i]:
                        x[i] = v
                        q0p[(h0 + n0) & mask] = i
                        n0 += 1
            if b & 240:
                v = d + c2
                if b & 16:
                    i = j - wm
                    if v < x[i]:
                        x[i] = v
                        q1p[(h1 + n1) & mask] = i
                        n1 += 1
                if b & 32:
                    i = j + wp
                    if v < x[i]:
                        x[i] = v
                        q1p[(h1 + n1) & mask] = i
                        n1 += 1
                if b & 64:
                    i = j + wm
                    if v < x[i]:
                        x[i] = v
                        q1p[(h1 + n1) & mask] = i
                        n1 += 1
                if b & 128:
                    i = j - wp
                    if v < x[i]:
                        x[i] = v
                        q1p[(h1 + n1) & mask] = i
                        n1 += 1
            updates += n0 + n1 - m
        if n0 + 8 > mask or n1 + 8 > mask:
            stp[_OVER] = 1
            break
    stp[_H0] = h0
    stp[_N0] = n0
    stp[_H1] = h1
    stp[_N1] = n1
    stp[_UPD] += updates
    stp[_POPS] += pops
    ob_n[s, p] = nob


@njit(cache=True, nogil=True)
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


@njit(cache=True, parallel=True)
def grid_event_parallel(x, leaders_idx, moves, width, c1, c2, q0, q1, st, gs, ob_i, ob_v, ob_k, ob_n, shift, delta,
                        ahead, max_rounds):
    """Exact multi-source distances on a grid, in place in ``x`` (0 on leaders, inf elsewhere on entry), by
    ``P = q0.shape[0]`` workers on stripes of ``2**shift`` rows (module docstring), at most ``max_rounds``
    rounds per call.

    Same move bits and costs as :func:`.grid_event.grid_event`. ``q0``, ``q1``: ``(P, cap)`` ring buffers
    (power-of-two ``cap``); ``st``: ``(P, 8)`` int64 zeros (queue heads and counts, updates, pops); ``gs``:
    4 float64 zeros (bound, outbox slot, -, rounds); ``ob_*``: the outboxes, ``(2, P, ocap)`` cells, states
    and kinds, and ``ob_n`` ``(2, P)``. Pass ``leaders_idx`` on the first call only (empty later).
    Returns the number of updates (about the serial kernel's: a rounding-late post may re-lower a cell), -1
    if a queue overflowed (retry with longer buffers), or -3 after ``max_rounds`` rounds: call again to go
    on, or let :func:`pending` list the cells from which the serial kernel finishes.
    """
    n_workers = q0.shape[0]
    w = np.uint64(width)
    mask = q0.shape[1] - 1
    for s0 in leaders_idx:
        p = _owner(np.uint64(s0), w, shift, n_workers)
        q0[p, st[p, _N0]] = s0
        st[p, _N0] += 1
        if st[p, _N0] >= mask:
            return -1
    if leaders_idx.shape[0]:
        gs[0] = delta
    bound = gs[0]
    s = np.int64(gs[1])
    for _ in range(max_rounds):
        for p in nb.prange(n_workers):
            _round(p, n_workers, x, moves, w, c1, c2, q0, q1, st, shift, bound, ob_i, ob_v, ob_k, ob_n, s, ahead)
        gs[3] += 1
        busy = False
        for p in range(n_workers):
            if st[p, _OVER]:
                return -1
            if st[p, _N0] + st[p, _N1] + ob_n[s, p] > 0:
                busy = True
        if not busy:
            return np.int64(st[:, _UPD].sum())
        bound = _next_bound(x, q0, q1, st, ob_v, ob_n, s, bound, delta)
        s = 1 - s
        gs[0] = bound
        gs[1] = s
    return -3


@njit(cache=True, nogil=True)
def _take_posts(x, cells, k, ob_i, ob_v, ob_n, s, p):
    # worker p's undelivered posts, applied; the cells they lower join the seeds from position k
    upd = 0
    for e in range(ob_n[s, p]):
        i = ob_i[s, p, e]
        if ob_v[s, p, e] < x[i]:
            x[i] = ob_v[s, p, e]
            upd += 1
            cells[k] = i
            k += 1
    return k, upd


@njit(cache=True, nogil=True)
def _by_state(x, cells):
    return cells[np.argsort(x[cells.astype(np.int64)], kind="mergesort")]


@njit(cache=True, nogil=True)
def pending(x, q0, q1, st, gs, ob_i, ob_v, ob_n):
    """After a ``-3`` return: apply the undelivered posts and list every queued cell, sorted by state (the
    seeds from which the serial kernel finishes exactly: every other reached cell is relaxed already).
    Returns ``(cells, updates so far)``."""
    s = 1 - np.int64(gs[1])  # the slot written by the last round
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
        k, u = _take_posts(x, cells, k, ob_i, ob_v, ob_n, s, p)
        upd += u
    return _by_state(x, cells[:k]), upd


@njit(cache=True, parallel=True)
def _touch(a):
    for p in nb.prange(a.shape[0]):
        a[p] += 1.0


def warm_up() -> None:
    """Start numba's threading layer (``numba.threading_layer()`` names it only after a parallel region)."""
    _touch(np.zeros(2))


# ----------------------------------------------------------------------------- buckets (irregular maps)
_WB, _WT, _WM, _NL = 0, 1, 2, 3  # st columns of the bucket kernel: work list base, position, length; late count


@njit(cache=True, nogil=True)
def _bucket_push(x, bufp, offp, cntp, latep, stp, i, v, k, inv, cap):
    # a relaxation (or an applied post) of cell i to v while bucket k is settled; the arrays are the worker's
    if v < x[i]:
        x[i] = v
        kb = np.int64(np.float64(v) * inv)
        if kb < k:  # late (a post, or a rounding one): settle it before the bucket goes on
            latep[stp[_NL]] = i
            stp[_NL] += 1
            if stp[_NL] >= cap:
                stp[_OVER] = 1
        else:
            b = kb & (_NB - 1)
            n = cntp[b]
            bufp[offp[b] + n] = i
            cntp[b] = n + 1
            if n + 8 > cap:
                stp[_OVER] = 1
        stp[_UPD] += 1


@njit(cache=True, nogil=True)
def _bucket_relax(x, moves, j, d, w, c1, c2, bufp, offp, cntp, latep, stp, k, inv, cap, top, bottom, obi, obv,
                  nob):
    # all eight moves of cell j, branchy: stripe-edge and late cells (the fast path is inline); returns the
    # worker's new outbox count
    b = moves[j]
    for m in range(8):
        if not (b >> m) & 1:
            continue
        v = d + (c2 if m >= 4 else c1)
        i, dt = _move(j, m, w)
        if (dt < 0 and top) or (dt > 0 and bottom):
            if v < x[i]:
                obi[nob] = i
                obv[nob] = v
                nob += 1
        else:
            _bucket_push(x, bufp, offp, cntp, latep, stp, i, v, k, inv, cap)
    return nob


@njit(cache=True, nogil=True)
def _bucket_round(p, n_workers, x, moves, w, c1, c2, buf, off, cnt, late, st, shift, k, ob_i, ob_v, ob_n, s,
                  ahead):
    """One worker's round of bucket ``k``: apply the posts addressed to it, settle late cells, then the cells
    of bucket ``k`` (repeated while relaxations land in it again; stops early when the outbox is nearly
    full, and the driver repeats bucket ``k``)."""
    cap = late.shape[1]
    ocap = ob_i.shape[2]
    inv = 1.0 / np.float64(c1)
    last = 1 - s
    bufp = buf[p]
    offp = off[p]
    cntp = cnt[p]
    latep = late[p]
    stp = st[p]
    obi = ob_i[s, p]
    obv = ob_v[s, p]
    for src in range(n_workers):
        if src == p:
            continue
        for e in range(ob_n[last, src]):
            i = ob_i[last, src, e]
            if n_workers > 2 and _owner(i, w, shift, n_workers) != p:
                continue
            _bucket_push(x, bufp, offp, cntp, latep, stp, i, ob_v[last, src, e], k, inv, cap)
    smask = (1 << shift) - 1
    one = np.uint64(1)
    wp = w + one
    wm = w - one
    pops = 0
    nob = 0
    upd = 0
    # late cells first: label-correcting, each relaxed with its current state
    while stp[_NL] > 0 and nob + 8 <= ocap and not stp[_OVER]:
        stp[_NL] -= 1
        j = np.uint64(latep[stp[_NL]])
        pos = np.int64(j // w) & smask
        nob = _bucket_relax(x, moves, j, x[j], w, c1, c2, bufp, offp, cntp, latep, stp, k, inv, cap, pos == 0,
                            pos == smask, obi, obv, nob)
        pops += 1
    b = k & (_NB - 1)
    over = stp[_OVER] != 0
    while nob + 8 <= ocap and not over and stp[_NL] == 0:
        if stp[_WT] >= stp[_WM]:
            m = cntp[b]
            if m == 0:
                break
            # bucket k becomes the work list; pushes into bucket k (rounding) go to a fresh segment
            base = offp[b]
            offp[b] = offp[_NB]
            offp[_NB] = base
            cntp[b] = 0
            stp[_WB] = base
            stp[_WT] = 0
            stp[_WM] = m
        base = stp[_WB]
        m = stp[_WM]
        t = stp[_WT]
        while t < m and nob + 8 <= ocap:
            j = np.uint64(bufp[base + t])
            if ahead > 0 and t + ahead < m:
                _prefetch_cell(x, moves, np.uint64(bufp[base + t + ahead]), w)
            t += 1
            d = x[j]
            if np.int64(np.float64(d) * inv) != k:
                continue  # stale: settled in an earlier bucket
            pops += 1
            pos = np.int64(j // w) & smask
            if pos == 0 or pos == smask:
                nob = _bucket_relax(x, moves, j, d, w, c1, c2, bufp, offp, cntp, latep, stp, k, inv, cap, pos == 0,
                                    pos == smask, obi, obv, nob)
                if stp[_OVER]:
                    over = True
                    break
                continue
            bb = moves[j]
            v = d + c1
            kb = np.int64(np.float64(v) * inv) & (_NB - 1)
            n0 = cntp[kb]
            n = _relax4(x, bufp, offp[kb], n0, j - w if bb & 1 else j, j + one if bb & 2 else j,
                        j + w if bb & 4 else j, j - one if bb & 8 else j, v)
            cntp[kb] = n
            upd += n - n0
            if n + 8 > cap:
                over = True
                break
            if bb & 240:
                v = d + c2
                kb = np.int64(np.float64(v) * inv) & (_NB - 1)
                n0 = cntp[kb]
                n = _relax4(x, bufp, offp[kb], n0, j - wm if bb & 16 else j, j + wp if bb & 32 else j,
                            j + wm if bb & 64 else j, j - wp if bb & 128 else j, v)
                cntp[kb] = n
                upd += n - n0
                if n + 8 > cap:
                    over = True
                    break
        stp[_WT] = t
        if over or t < m:
            break
    if over:
        stp[_OVER] = 1
    ob_n[s, p] = nob
    stp[_UPD] += upd
    stp[_POPS] += pops


@njit(cache=True, parallel=True)
def grid_buckets_parallel(x, leaders_idx, moves, width, c1, c2, buf, off, cnt, late, st, gs, ob_i, ob_v, ob_n, shift,
                          ahead, max_rounds):
    """:func:`grid_event_parallel` with the bucket kernel's branch-free relaxation (irregular maps).

    ``buf``: ``(P, 5 * cap)`` bucket slots (four buckets of ``cap`` and a work list, as
    :func:`.grid_event.grid_buckets`), ``off``: ``(P, 5)`` int64 segment starts ``b * cap``, ``cnt``:
    ``(P, 4)`` int64 zeros, ``late``: ``(P, cap)``; ``st``: ``(P, 8)`` int64 zeros; ``gs``: 4 float64
    zeros (-, outbox slot, bucket, rounds); outboxes as :func:`grid_event_parallel` (no kinds: the receiver
    files a post by its state). One round settles bucket ``k`` (states in ``[k c1, (k + 1) c1)``) on every
    worker; a relaxation adds at least ``c1``, so a post lands in a later bucket, except by rounding: such a
    late cell is settled first in the next round (label-correcting, exact as in the module docstring).
    Returns as :func:`grid_event_parallel` (``-3``: :func:`pending_buckets` lists the seeds).
    """
    n_workers = buf.shape[0]
    cap = late.shape[1]
    w = np.uint64(width)
    for s0 in leaders_idx:
        p = _owner(np.uint64(s0), w, shift, n_workers)
        buf[p, cnt[p, 0]] = s0
        cnt[p, 0] += 1
        if cnt[p, 0] + 8 > cap:
            return -1
    s = np.int64(gs[1])
    k = np.int64(gs[2])
    inv = 1.0 / np.float64(c1)
    for _ in range(max_rounds):
        for p in nb.prange(n_workers):
            _bucket_round(p, n_workers, x, moves, w, c1, c2, buf, off, cnt, late, st, shift, k, ob_i, ob_v, ob_n,
                          s, ahead)
        gs[3] += 1
        # bucket k is done when no worker has cells of it left and no post lands in it or before it
        repeat = False
        lo = np.int64(1) << 62
        for p in range(n_workers):
            if st[p, _OVER]:
                return -1
            if st[p, _NL] > 0 or st[p, _WT] < st[p, _WM] or cnt[p, k & (_NB - 1)] > 0:
                repeat = True
            for b in range(1, _NB):
                if cnt[p, (k + b) & (_NB - 1)] > 0:
                    lo = min(lo, k + b)
            for e in range(ob_n[s, p]):
                kb = np.int64(np.float64(ob_v[s, p, e]) * inv)
                if kb <= k:
                    repeat = True
                lo = min(lo, kb)
        if not repeat:
            if lo == np.int64(1) << 62:
                return np.int64(st[:, _UPD].sum())
            k = lo
        s = 1 - s
        gs[1] = s
        gs[2] = k
    return -3


@njit(cache=True, nogil=True)
def pending_buckets(x, buf, off, cnt, late, st, gs, ob_i, ob_v, ob_n):
    """:func:`pending` for :func:`grid_buckets_parallel`: the rest of each work list, the buckets, the late
    cells and the undelivered posts (applied), sorted by state."""
    s = 1 - np.int64(gs[1])
    upd = st[:, _UPD].sum()
    n = 0
    for p in range(buf.shape[0]):
        n += st[p, _WM] - st[p, _WT] + cnt[p].sum() + st[p, _NL] + ob_n[s, p]
    cells = np.empty(n, buf.dtype)
    k = 0
    for p in range(buf.shape[0]):
        for t in range(st[p, _WT], st[p, _WM]):
            cells[k] = buf[p, st[p, _WB] + t]
            k += 1
        for b in range(_NB):
            for t in range(cnt[p, b]):
                cells[k] = buf[p, off[p, b] + t]
                k += 1
        for t in range(st[p, _NL]):
            cells[k] = late[p, t]
            k += 1
        k, u = _take_posts(x, cells, k, ob_i, ob_v, ob_n, s, p)
        upd += u
    return _by_state(x, cells[:k]), upd
