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


@njit(cache=True)
def _heading(a, b, cols):
    """Heading (N, E, S, W = 0..3) of the unit move from flat cell ``a`` to ``b``."""
    d = b - a
    if d == -cols:
        return 0
    if d == 1:
        return 1
    if d == cols:
        return 2
    return 3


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
    dist, head, nxt, qv, out, cov = bufs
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
def _splice(p, n_path, i, j, out, m, cnt):
    """``p[i..j]`` replaced by the transit ``out[:m]`` (ending at ``p[j + 1]``, which it replaces; ``m = 0``: the
    transit is turns only and ``p[j + 1] == p[i - 1]`` goes too; ``m = -1``: the tail cut); visit counts kept.
    Returns the new length."""
    for k in range(i, j + 1):
        cnt[p[k]] -= 1
    if m < 0:
        return i
    cnt[p[j + 1]] -= 1
    for k in range(m):
        cnt[out[k]] += 1
    tail = n_path - (j + 2)
    new_n = i + m + tail
    if m < j + 2 - i:  # shrinking: move the tail left, front to back
        for k in range(tail):
            p[i + m + k] = p[j + 2 + k]
    else:  # growing (or equal): back to front
        for k in range(tail - 1, -1, -1):
            p[i + m + k] = p[j + 2 + k]
    for k in range(m):
        p[i + k] = out[k]
    return new_n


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
def shortcut_pass(flat, cols, p, n_path, cnt, turn, price, max_tries, work_left, us_push, us_pos, log, n_log):
    """One pass over the path from its end: for each maximal run of positions whose cells are visited twice or
    more, its candidate stretches (ends at the run's ends, turns and their neighbours; every cell visited
    outside the stretch too), longest first, searched (at most ``max_tries`` per run) until one whose splice
    lowers T, or keeps T and saves moves; that splice is made and the pass goes on before it. Stops when the
    counted work [us] would pass ``work_left``. Returns ``(n_path, splices, n_log, work)``; splice ``k`` is
    logged as ``(i, j, src, tgt, m)`` in ``log[k]`` (where it has room)."""
    n = flat.size
    dist, head, nxt, qv = RT._buffers(n, turn)
    out = np.empty(4 * n + 4, dtype=np.int64)
    cov = np.ones(n, dtype=np.bool_)  # every cell counts as covered: _follow takes the first shortest transit
    bufs = (dist, head, nxt, qv, out, cov)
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
                if n_log < log.shape[0]:
                    log[n_log, 0], log[n_log, 1], log[n_log, 2], log[n_log, 3], log[n_log, 4] = i, j, src, tgt, m
                n_log += 1
                n_path = _splice(p, n_path, i, j, out, m, cnt)
                splices += 1
                break
        b = a - 1
    return n_path, splices, n_log, work
