"""Compiled kernels of the reorder pass (:mod:`.reorder`): the walk of an order of pieces in one call.

The walk was a Python loop with one Dial search per piece (:func:`._tour_kernels._field`) and numpy calls around
it; on the 25k office the loop's own overhead was 2/3 of the walk (0.062 s a round, 0.019 s of it in the
searches). The kernel below walks the same path move for move: the same fields (stopped where the walk
starts), the same parents (:func:`._tour_kernels._follow`), the same trimming.
"""

from __future__ import annotations

import numpy as np

from .._compile import njit
from ._tour_kernels import _buffers, _field, _follow, _grow


@njit(cache=True)
def _dir(d, cols):
    """Heading (N, E, S, W = 0..3) of a unit move by its flat offset ``d``."""
    if d == -cols:
        return 0
    if d == 1:
        return 1
    if d == cols:
        return 2
    return 3


@njit(cache=True)
def _cell(cells, a, b, o, i):
    """Cell ``i`` of the piece ``cells[a:b]`` walked forward (``o = 0``) or reversed."""
    return cells[a + i] if o == 0 else cells[b - 1 - i]


@njit(cache=True)
def _leave(cells, a, b, o, i, cols, h):
    """The heading cell ``i`` of the oriented piece is left with inside it (the last cell: its arrival
    heading; a one-cell piece: ``h``)."""
    m = b - a
    if m == 1:
        return h
    if i < m - 1:
        return _dir(_cell(cells, a, b, o, i + 1) - _cell(cells, a, b, o, i), cols)
    return _dir(_cell(cells, a, b, o, i) - _cell(cells, a, b, o, i - 1), cols)


@njit(cache=True)
def _arrive(cells, a, b, o, i, cols, h):
    """The heading cell ``i`` of the oriented piece is arrived at with inside it (the first cell: its leaving
    heading; a one-cell piece: ``h``)."""
    if b - a == 1:
        return h
    if i > 0:
        return _dir(_cell(cells, a, b, o, i) - _cell(cells, a, b, o, i - 1), cols)
    return _dir(_cell(cells, a, b, o, 1) - _cell(cells, a, b, o, 0), cols)


@njit(cache=True)
def walk_order(flat, cols, ptr, cells, h_in, tour, ori, turn):
    """The path of an order of pieces (``tour``, ``ori``: pieces 1.. and orientations; piece 0 first, as it
    is): each piece's uncovered span (skipped when none is left) reached by a shortest transit that prefers
    uncovered cells, then walked; ``h_in``: the heading each piece is entered with (a one-cell piece's
    headings). The path :meth:`.reorder.PieceOrder.walk` makes with its default fields, move for move."""
    n = flat.size
    dist, head, nxt, qv = _buffers(n, turn)
    covered = np.zeros(n, dtype=np.bool_)
    buf = np.empty(4 * n + 4, dtype=np.int64)
    out = np.empty(2 * cells.size + 16, dtype=np.int64)
    a0, b0 = ptr[0], ptr[1]
    m = 0
    for i in range(a0, b0):
        covered[cells[i]] = True
        out[m] = cells[i]
        m += 1
    state = -1
    if b0 - a0 > 1:
        state = 4 * cells[b0 - 1] + _dir(cells[b0 - 1] - cells[b0 - 2], cols)
    for x in range(tour.size):
        k, o = tour[x], ori[x]
        a, b = ptr[k], ptr[k + 1]
        h = h_in[k] if o == 0 else h_in[k] ^ 2
        j, e = -1, -1
        for i in range(b - a):
            if not covered[_cell(cells, a, b, o, i)]:
                if j < 0:
                    j = i
                e = i
        if j < 0:
            continue
        cj = _cell(cells, a, b, o, j)
        target = 4 * cj + _leave(cells, a, b, o, j, cols, h)
        d = _field(flat, cols, target, turn, dist, head, nxt, qv, state)
        if state < 0:  # a one-cell first piece: the start, left with the cheapest heading
            c0 = cells[a0]
            bh = 0
            for hh in range(1, 4):
                if d[4 * c0 + hh] < d[4 * c0 + bh]:
                    bh = hh
            state = 4 * c0 + bh
        t, state = _follow(flat, cols, d, state, turn, covered, buf)
        if t < 0:
            return out[:0], False
        out = _grow(out, m, t + e - j)
        out[m: m + t] = buf[:t]
        m += t
        for i in range(j, e + 1):
            c = _cell(cells, a, b, o, i)
            covered[c] = True
            if i > j:
                out[m] = c
                m += 1
        ce = _cell(cells, a, b, o, e)
        state = 4 * ce + (_arrive(cells, a, b, o, e, cols, h) if e > j else _leave(cells, a, b, o, j, cols, h))
    return out[:m].copy(), True


@njit(cache=True)
def first_visits(p, n):
    """The distinct cells of the path ``p`` (flat cells in ``0..n-1``), increasing, and the place of each one's
    first visit: ``np.unique(p, return_index=True)`` without its sort (the reorder pass cuts the 50k office's
    path of ~93k cells into pieces twice a round)."""
    first = np.full(n, -1, dtype=np.int64)
    m = 0
    for i in range(p.size):
        if first[p[i]] < 0:
            first[p[i]] = i
            m += 1
    cells = np.empty(m, dtype=np.int64)
    idx = np.empty(m, dtype=np.int64)
    k = 0
    for c in range(n):
        if first[c] >= 0:
            cells[k] = c
            idx[k] = first[c]
            k += 1
    return cells, idx
