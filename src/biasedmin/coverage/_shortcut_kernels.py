"""Compiled kernels of the shortcut pass (:mod:`.shortcut`): a coverage path's redundant stretches (every cell
visited again outside them) replaced by shortest turn-priced transits where T falls.

The transits are the rank tours' (:func:`._tour_kernels._field`, Dial's buckets on the (cell, heading) graph,
stopped where the transit starts, and :func:`._tour_kernels._follow`), called here, not copied. The path lives
in a buffer of ``cap`` entries and is spliced in place; the visit count of every cell is kept up to date, so a
cell whose other visit a splice removed is needed from then on.
"""

from __future__ import annotations

import numpy as np

from .._compile import njit
from . import _tour_kernels as RT
from ._reorder_kernels import _dir


@njit(cache=True)
def _heading(a, b, cols):
    """Heading (N, E, S, W = 0..3) of the unit move from flat cell ``a`` to ``b``."""
    return _dir(b - a, cols)


@njit(cache=True)
def _manhattan(a, b, cols):
    """Moves between flat cells ``a`` and ``b`` on an open grid (a lower bound on any walk's)."""
    return abs(a // cols - b // cols) + abs(a % cols - b % cols)


@njit(cache=True)
def _turn_s(h0, h1, price):
    """Seconds of the heading change ``h0 -> h1`` (``price``: move, quarter, half turn [s])."""
    if h0 == h1:
        return 0.0
    return price[2] if (h0 - h1) % 2 == 0 else price[1]


@njit(cache=True)
def _window_s(p, lo, hi, price, cols):
    """T [s] of ``p[lo..hi]`` (moves and the heading changes at ``p[lo + 1 .. hi - 1]``)."""
    t = 0.0
    for k in range(lo, hi):
        t += price[0]
        if k > lo:
            t += _turn_s(_heading(p[k - 1], p[k], cols), _heading(p[k], p[k + 1], cols), price)
    return t


@njit(cache=True)
def _joined_s(p, lo, i, tr, m, j2, hi, price, cols, tmp):
    """T [s] of ``p[lo..i-1] + tr[:m] + p[j2..hi]`` (the window after a splice); ``tmp`` is scratch."""
    k = 0
    for q in range(lo, i):
        tmp[k] = p[q]
        k += 1
    for q in range(m):
        tmp[k] = tr[q]
        k += 1
    for q in range(j2, hi + 1):
        tmp[k] = p[q]
        k += 1
    return _window_s(tmp, 0, k - 1, price, cols), k - 1


@njit(cache=True)
def _reach_right(p, a, b, cnt, loc, jmax):
    """For each ``i`` in ``a..b`` the last ``j`` (``i - 1``: none) such that every cell of ``p[i..j]`` is also
    visited outside ``i..j``: two pointers (a sub-stretch of such a stretch is one too); ``loc`` zeros, left so."""
    j = a - 1
    for i in range(a, b + 1):
        if j < i - 1:
            j = i - 1
        while j + 1 <= b and cnt[p[j + 1]] - loc[p[j + 1]] >= 2:
            loc[p[j + 1]] += 1
            j += 1
        jmax[i - a] = j
        if j >= i:
            loc[p[i]] -= 1
    # the window p[i + 1 .. j] is empty after i = b: loc is zeros again


@njit(cache=True)
def _ends(p, a, b, n_path, cols, ks):
    """The candidate ends inside the run ``p[a..b]``: its ends, its turn positions and their neighbours, in
    order; returns their number (written to ``ks``)."""
    nk = 0
    for k in range(a, b + 1):
        near = k == a or k == b
        for t in range(max(k - 1, a), min(k + 1, b) + 1):
            if 1 <= t <= n_path - 2 and _heading(p[t - 1], p[t], cols) != _heading(p[t], p[t + 1], cols):
                near = True
        if near:
            ks[nk] = k
            nk += 1
    return nk


@njit(cache=True)
def _try(flat, cols, p, n_path, i, j, turn, price, bufs, tmp):
    """The splice of ``p[i..j]`` (1 <= i <= j): ``(dT, dmoves, m, src, tgt, pushes)``, ``dT`` the change of T
    [s] (``inf`` where no transit fits), ``dmoves`` that of the moves, ``m`` the transit's cells in ``bufs[4]``
    (-1: the stretch is the path's tail, cut), ``src``/``tgt`` the transit's states, ``pushes`` the search's
    work (states pushed)."""
    dist, head, nxt, qv, out, cov = bufs[0], bufs[1], bufs[2], bufs[3], bufs[4], bufs[5]
    lo, hi = max(i - 2, 0), min(j + 2, n_path - 1)
    old = _window_s(p, lo, hi, price, cols)
    if j == n_path - 1:  # the tail: cut it
        new, moves = _joined_s(p, lo, i, out, 0, n_path, n_path - 1, price, cols, tmp)
        return new - old, moves - (hi - lo), -1, -1, -1, 0
    # the transit leaves p[i-1] as the path arrived there and reaches p[j+1] heading on as the path leaves it
    # (the path's last cell: as it arrived)
    h_out = _heading(p[j + 1], p[j + 2], cols) if j + 2 < n_path else _heading(p[j], p[j + 1], cols)
    tgt = 4 * p[j + 1] + h_out
    src = 4 * p[i - 1] + _heading(p[i - 2], p[i - 1], cols) if i >= 2 else -1
    d = RT._field(flat, cols, tgt, turn, dist, head, nxt, qv, src)
    pushes = head[max(turn[0], turn[1]) + 2]
    if src < 0:  # the start: any heading (T counts no rotation before the first move)
        c0 = p[0]
        best = 0
        for h in range(1, 4):
            if d[4 * c0 + h] < d[4 * c0 + best]:
                best = h
        src = 4 * c0 + best
    if d[src] >= RT.INF:
        return np.inf, 0, 0, src, tgt, pushes
    m, _ = RT._follow(flat, cols, d, src, turn, cov, out)
    if m < 0 or n_path - (j - i + 1) + (m - 1) + 1 > p.size:
        return np.inf, 0, 0, src, tgt, pushes
    new, moves = _joined_s(p, lo, i, out, m, j + 2, hi, price, cols, tmp)
    return new - old, moves - (hi - lo), m, src, tgt, pushes


@njit(cache=True)
def _transit(flat, cols, src, tgt, turn, bufs, out):
    """The shortest transit from state ``src`` to state ``tgt``, its cells entered written to ``out``:
    ``(m, pushes)``, ``m = -1`` where there is none."""
    dist, head, nxt, qv, cov = bufs[0], bufs[1], bufs[2], bufs[3], bufs[5]
    d = RT._field(flat, cols, tgt, turn, dist, head, nxt, qv, src)
    pushes = head[max(turn[0], turn[1]) + 2]
    if d[src] >= RT.INF:
        return -1, pushes
    m, _ = RT._follow(flat, cols, d, src, turn, cov, out)
    return m, pushes


@njit(cache=True)
def _try_flip(flat, cols, p, n_path, i, j, k, turn, price, bufs, tmp):
    """``p[i..j]`` dropped and ``p[j+1..k]`` walked reversed (2 <= i, j + 2 <= k <= n_path - 3):
    ``p[:i] + T1 + p[k-1..j+1] + T2 + p[k+2:]``, ``T1`` from ``p[i-1]`` (as the path arrived) to ``p[k]`` (heading
    to ``p[k-1]``), ``T2`` from ``p[j+1]`` (as the reversed walk arrives) to ``p[k+1]`` (heading on to ``p[k+2]``).
    Returns ``(dT, dmoves, lm, m1, m2, s1, t1, s2, t2, pushes)``: ``mid[:lm]`` (``bufs[7]``) replaces
    ``p[i..k+1]``; the transits are in ``bufs[4]`` and ``bufs[6]``."""
    s1 = 4 * p[i - 1] + _heading(p[i - 2], p[i - 1], cols)
    t1 = 4 * p[k] + _heading(p[k], p[k - 1], cols)
    s2 = 4 * p[j + 1] + _heading(p[j + 2], p[j + 1], cols)
    t2 = 4 * p[k + 1] + _heading(p[k + 1], p[k + 2], cols)
    lo, hi = i - 2, min(k + 3, n_path - 1)
    old = _window_s(p, lo, hi, price, cols)
    # a lower bound first (the transits at least their Manhattan lengths, the reversed walk its own time, no turn
    # at the junctions): most reversals are ruled out without a search; after T1, with its length
    fixed = price[0] * ((i - 1 - lo) + (hi - k - 1)) + _window_s(p, j + 1, k, price, cols)
    man2 = _manhattan(p[j + 1], p[k + 1], cols)
    if fixed + price[0] * (_manhattan(p[i - 1], p[k], cols) + man2) >= old:
        return np.inf, 0, 0, 0, 0, s1, t1, s2, t2, 0
    out, out2, mid = bufs[4], bufs[6], bufs[7]
    m1, w1 = _transit(flat, cols, s1, t1, turn, bufs, out)
    if m1 < 1 or fixed + price[0] * (m1 + man2) >= old:
        return np.inf, 0, 0, 0, 0, s1, t1, s2, t2, w1
    m2, w2 = _transit(flat, cols, s2, t2, turn, bufs, out2)
    lm = m1 + (k - 1 - j) + m2
    if m2 < 1 or n_path - (k + 2 - i) + lm > p.size:
        return np.inf, 0, 0, 0, 0, s1, t1, s2, t2, w1 + w2
    q = 0
    for x in range(m1):
        mid[q] = out[x]
        q += 1
    for x in range(k - 1, j, -1):
        mid[q] = p[x]
        q += 1
    for x in range(m2):
        mid[q] = out2[x]
        q += 1
    new, moves = _joined_s(p, lo, i, mid, lm, k + 2, hi, price, cols, tmp)
    return new - old, moves - (hi - lo), lm, m1, m2, s1, t1, s2, t2, w1 + w2


@njit(cache=True)
def _replace(p, n_path, i, e, mid, lm):
    """``p[i..e]`` replaced by ``mid[:lm]`` in place; returns the new length."""
    tail = n_path - (e + 1)
    if lm < e + 1 - i:  # shrinking: move the tail left, front to back
        for k in range(tail):
            p[i + lm + k] = p[e + 1 + k]
    else:  # growing (or equal): back to front
        for k in range(tail - 1, -1, -1):
            p[i + lm + k] = p[e + 1 + k]
    for k in range(lm):
        p[i + k] = mid[k]
    return i + lm + tail


@njit(cache=True)
def _recount(p, i, j, cnt, t1, m1, t2, m2):
    """Visit counts after ``p[i..j]`` is dropped and the transits ``t1[:m1]``, ``t2[:m2]`` are added, each but
    its last cell (a cell of the path, counted already)."""
    for k in range(i, j + 1):
        cnt[p[k]] -= 1
    for k in range(m1 - 1):
        cnt[t1[k]] += 1
    for k in range(m2 - 1):
        cnt[t2[k]] += 1


@njit(cache=True)
def _splice(p, n_path, i, j, out, m, cnt):
    """``p[i..j]`` replaced by the transit ``out[:m]`` (ending at ``p[j + 1]``, which it replaces; ``m = 0``: the
    transit is turns only and ``p[j + 1] == p[i - 1]`` goes too; ``m = -1``: the tail cut); visit counts kept.
    Returns the new length."""
    if m < 0:
        for k in range(i, j + 1):
            cnt[p[k]] -= 1
        return i
    _recount(p, i, j, cnt, out, m, out, 0)
    if m == 0:
        cnt[p[j + 1]] -= 1
    return _replace(p, n_path, i, j + 1, out, m)


@njit(cache=True)
def _flip_ends(p, j, n_path, cols, flip_k, kk):
    """The first ``flip_k`` turn positions ``k`` after ``j + 1`` (``k <= n_path - 3``, within 4096 positions): the
    ends of the reversed walks tried with a dropped stretch ending at ``j``."""
    nk = 0
    for k in range(j + 2, min(n_path - 2, j + 4096)):
        if nk >= flip_k:
            break
        if _heading(p[k - 1], p[k], cols) != _heading(p[k], p[k + 1], cols):
            kk[nk] = k
            nk += 1
    return nk


@njit(cache=True)
def _pairs(ks, nk, jmax, a, per_end, pi, pj):
    """Candidate stretches of a run: for each end ``x`` the ``per_end`` farthest ends ``y >= x`` with
    ``p[x..y]`` redundant (``jmax``), longest first; returns their number (in ``pi``, ``pj``)."""
    n = 0
    for x in range(nk):
        lim = jmax[ks[x] - a]
        taken = 0
        for y in range(nk - 1, x - 1, -1):
            if taken >= per_end or n >= pi.size:
                break
            if ks[y] <= lim:
                pi[n], pj[n] = ks[x], ks[y]
                n += 1
                taken += 1
    order = np.argsort(-(pj[:n] - pi[:n]), kind="mergesort")
    pi[:n], pj[:n] = pi[:n][order], pj[:n][order]
    return n


@njit(cache=True)
def _log(log, n_log, i, j, k, s1, t1, s2, t2, m):
    """Row ``n_log`` of the splice log (where it has room); returns ``n_log + 1``."""
    if n_log < log.shape[0]:
        row = (i, j, k, s1, t1, s2, t2, m)
        for c in range(8):
            log[n_log, c] = row[c]
    return n_log + 1


@njit(cache=True)
def shortcut_pass(flat, cols, p, n_path, cnt, turn, price, limits, work_left, rates, log, n_log):
    """One pass over the path from its end: for each maximal run of positions whose cells are visited twice or
    more, its candidate stretches (ends at the run's ends, turns and their neighbours; every cell visited
    outside the stretch too), longest first, searched (at most ``limits[0]`` per run) until one whose splice
    lowers T, or keeps T and saves moves; with ``limits[1] > 0`` a stretch that does not pay alone is also tried
    with the walk after it reversed up to each of the next ``flip_k`` turns (:func:`_try_flip`). The first that
    pays is made and the pass goes on before it. Stops when the counted work [us] (``rates``: per state pushed,
    per position) would pass ``work_left``.
    Returns ``(n_path, splices, n_log, work)``; splice ``k`` is logged in ``log[k]`` (where it has room) as
    ``(i, j, -1, src, tgt, 0, 0, m)`` or, with a reversed walk, ``(i, j, k, s1, t1, s2, t2, lm)``."""
    n = flat.size
    max_tries, flip_k = limits
    us_push, us_pos = rates
    dist, head, nxt, qv = RT._buffers(n, turn)
    out = np.empty(4 * n + 4, dtype=np.int64)
    out2 = np.empty(4 * n + 4, dtype=np.int64)
    mid = np.empty(p.size, dtype=np.int64)
    kk = np.empty(max(flip_k, 1), dtype=np.int64)
    cov = np.ones(n, dtype=np.bool_)  # every cell counts as covered: _follow takes the first shortest transit
    bufs = (dist, head, nxt, qv, out, cov, out2, mid)
    tmp = np.empty(4 * n + 16, dtype=np.int64)
    loc = np.zeros(n, dtype=np.int64)
    ks = np.empty(n_path + 1, dtype=np.int64)
    jmax = np.empty(n_path + 1, dtype=np.int64)
    pi = np.empty(4096, dtype=np.int64)
    pj = np.empty(4096, dtype=np.int64)
    work = us_pos * n_path
    splices = 0
    tie = 1e-9 * (1.0 + price[0] * n_path)
    b = n_path - 1
    while b >= 1 and work < work_left:
        if cnt[p[b]] < 2:
            b -= 1
            continue
        a = b
        while a - 1 >= 1 and cnt[p[a - 1]] >= 2:
            a -= 1
        _reach_right(p, a, b, cnt, loc, jmax)
        nk = _ends(p, a, b, n_path, cols, ks)
        npair = _pairs(ks, nk, jmax, a, 8, pi, pj)
        work += us_pos * 3 * (b - a + 1)
        tries = 0
        for c in range(npair):
            if tries >= max_tries or work >= work_left:
                break
            i, j = pi[c], pj[c]
            tries += 1
            dt, dm, m, src, tgt, pushes = _try(flat, cols, p, n_path, i, j, turn, price, bufs, tmp)
            work += us_push * pushes + us_pos * (j - i + 5)
            if dt < -tie or (dt <= tie and dm < 0):
                n_log = _log(log, n_log, i, j, -1, src, tgt, 0, 0, m)
                n_path = _splice(p, n_path, i, j, out, m, cnt)
                splices += 1
                break
            made = False
            nf = _flip_ends(p, j, n_path, cols, flip_k, kk) if i >= 2 else 0
            for f in range(nf):
                k = kk[f]
                dt, dm, lm, m1, m2, s1, t1, s2, t2, pushes = _try_flip(flat, cols, p, n_path, i, j, k, turn, price,
                                                                       bufs, tmp)
                work += us_push * pushes + us_pos * (k - i + 8)
                if dt < -tie or (dt <= tie and dm < 0):
                    n_log = _log(log, n_log, i, j, k, s1, t1, s2, t2, lm)
                    _recount(p, i, j, cnt, out, m1, out2, m2)
                    n_path = _replace(p, n_path, i, k + 1, mid, lm)
                    splices += 1
                    made = True
                    break
                if work >= work_left:
                    break
            if made:
                break
        b = a - 1
    return n_path, splices, n_log, work
