"""Grid-specialised Dormand-Prince 5(4) for the continuous-time BMC, ``dx/ds = T(x) - x`` (s = t / eps).

The generic kernels in :mod:`._kernels` evaluate ``T`` through a loop over the eight offsets with signed
indices and spend two parallel regions per stage. Here the neighbour offsets are unrolled constants on
unsigned indices (as in :mod:`._grid_fast`), a stage is one parallel pass that evaluates ``k_s`` and
builds the next stage input into a second buffer (ping-pong), and the embedded error and the step
update are fused into the last pass. The error norm is the max norm (default, as the generic kernel) or
the root-mean-square norm that ``scipy.integrate.solve_ivp`` uses.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from ._kernels import _A, _E, step_factor

INF = np.inf


@nb.njit(cache=True, nogil=True, inline="always")
def _gmin(x, j, b, w, wp, wm, one, c1, c2):
    m = INF
    if b & 1:
        m = min(m, x[j - w] + c1)
    if b & 2:
        m = min(m, x[j + one] + c1)
    if b & 4:
        m = min(m, x[j + w] + c1)
    if b & 8:
        m = min(m, x[j - one] + c1)
    if b & 16:
        m = min(m, x[j - wm] + c2)
    if b & 32:
        m = min(m, x[j + wp] + c2)
    if b & 64:
        m = min(m, x[j + wm] + c2)
    if b & 128:
        m = min(m, x[j - wp] + c2)
    return m


@nb.njit(cache=True, parallel=True)
def _stage(src, dst, x, k, s, a_next, h, act, mv, width, c1, c2):
    """k[s] = T(src) - src on act; dst = x + h * sum_{j<=s} a_next[j] k[j] (the next stage input)."""
    w = np.uint64(width)
    one = np.uint64(1)
    wp = w + one
    wm = w - one
    for q in nb.prange(act.shape[0]):
        j = np.uint64(act[q])
        ks = _gmin(src, j, mv[q], w, wp, wm, one, c1, c2) - src[j]
        k[s, q] = ks
        acc = 0.0
        for r in range(s):
            acc += a_next[r] * k[r, q]
        dst[j] = x[j] + h * (acc + a_next[s] * ks)


@nb.njit(cache=True, parallel=True)
def _last(src, x, k, h, rtol, atol, rms, act, mv, width, c1, c2):
    """Stage 7 (FSAL slope at the 5th-order solution ``src``) and the embedded error norm."""
    w = np.uint64(width)
    one = np.uint64(1)
    wp = w + one
    wm = w - one
    m = act.shape[0]
    errs = np.empty(m)
    for q in nb.prange(m):
        j = np.uint64(act[q])
        k6 = _gmin(src, j, mv[q], w, wp, wm, one, c1, c2) - src[j]
        k[6, q] = k6
        d = _E[6] * k6
        for r in range(6):
            d += _E[r] * k[r, q]
        e = abs(h * d) / (atol + rtol * max(abs(x[j]), abs(src[j])))
        errs[q] = e * e if rms else e
    if m == 0:
        return 0.0
    if rms:
        return np.sqrt(errs.sum() / m)
    return errs.max()


@nb.njit(cache=True, parallel=True)
def _accept(x, src, k, act):
    for q in nb.prange(act.shape[0]):
        j = act[q]
        x[j] = src[j]
        k[0, q] = k[6, q]


@nb.njit(cache=True)
def grid_dp45(x, act, mv, width, c1, c2, s0, s1, h, rtol, atol, hmax, max_steps, rms):
    """Integrate from s0 to exactly s1 in place (``act``: evolving cells, ``mv``: their move bits).

    Same controller as :func:`._kernels.dp45_advance`. Returns (s, h_next, accepted, rejected).
    """
    m = act.shape[0]
    k = np.empty((7, m))
    b1 = x.copy()
    b2 = x.copy()
    s = s0
    acc = 0
    rej = 0
    have_k1 = False
    while s < s1 and acc + rej < max_steps:
        last = False
        if s + h >= s1:
            h = s1 - s
            last = True
        if not have_k1:
            # k1 from x; stage-2 input into b1
            _stage(x, b1, x, k, 0, _A[1], h, act, mv, width, c1, c2)
            have_k1 = True
        else:
            _build(b1, x, k, _A[1], h, act)
        _stage(b1, b2, x, k, 1, _A[2], h, act, mv, width, c1, c2)
        _stage(b2, b1, x, k, 2, _A[3], h, act, mv, width, c1, c2)
        _stage(b1, b2, x, k, 3, _A[4], h, act, mv, width, c1, c2)
        _stage(b2, b1, x, k, 4, _A[5], h, act, mv, width, c1, c2)
        _stage(b1, b2, x, k, 5, _A[6], h, act, mv, width, c1, c2)
        err = _last(b2, x, k, h, rtol, atol, rms, act, mv, width, c1, c2)
        if err <= 1.0:
            _accept(x, b2, k, act)
            s = s1 if last else s + h
            acc += 1
        else:
            rej += 1
        h = min(h * step_factor(err, last), hmax)
    return s, h, acc, rej


@nb.njit(cache=True, parallel=True)
def _build(dst, x, k, a_row, h, act):
    # stage-2 input from the stored k1 (FSAL) when k1 was not recomputed
    for q in nb.prange(act.shape[0]):
        j = act[q]
        dst[j] = x[j] + h * a_row[0] * k[0, q]


@nb.njit(cache=True, parallel=True)
def _rk_pass(src, dst, x, k, s, coef, h, act, mv, width, c1, c2):
    """k[s] = T(src) - src; dst = x + h * coef * k[s] (the next RK4 stage input)."""
    w = np.uint64(width)
    one = np.uint64(1)
    wp = w + one
    wm = w - one
    for q in nb.prange(act.shape[0]):
        j = np.uint64(act[q])
        ks = _gmin(src, j, mv[q], w, wp, wm, one, c1, c2) - src[j]
        k[s, q] = ks
        dst[j] = x[j] + h * coef * ks


@nb.njit(cache=True, parallel=True)
def _rk_final(src, x, k, h, act, mv, width, c1, c2):
    w = np.uint64(width)
    one = np.uint64(1)
    wp = w + one
    wm = w - one
    for q in nb.prange(act.shape[0]):
        j = np.uint64(act[q])
        k4 = _gmin(src, j, mv[q], w, wp, wm, one, c1, c2) - src[j]
        x[j] += h / 6.0 * (k[0, q] + 2.0 * k[1, q] + 2.0 * k[2, q] + k4)


@nb.njit(cache=True)
def grid_fixed(x, act, mv, width, c1, c2, n_steps, h, order):
    """``n_steps`` fixed steps of size h: forward Euler (order 1) or classical RK4 (order 4), in place."""
    m = act.shape[0]
    k = np.empty((3, m))
    b1 = x.copy()
    b2 = x.copy()
    for _ in range(n_steps):
        if order == 1:
            _rk_pass(x, b1, x, k, 0, 1.0, h, act, mv, width, c1, c2)
            _copy_act(x, b1, act)
            continue
        _rk_pass(x, b1, x, k, 0, 0.5, h, act, mv, width, c1, c2)
        _rk_pass(b1, b2, x, k, 1, 0.5, h, act, mv, width, c1, c2)
        _rk_pass(b2, b1, x, k, 2, 1.0, h, act, mv, width, c1, c2)
        _rk_final(b1, x, k, h, act, mv, width, c1, c2)
    return n_steps


@nb.njit(cache=True, parallel=True)
def _copy_act(x, src, act):
    for q in nb.prange(act.shape[0]):
        x[act[q]] = src[act[q]]
