"""Dormand-Prince 5(4) for the continuous-time BMC on CSR graphs, ``dx/ds = T(x) - x`` (s = t / eps).

Against the generic kernel in :mod:`._common` (two parallel regions per stage, a branch per edge): each stage
is one parallel pass that evaluates ``k_s`` for a node and builds that node's next stage input into a second
buffer (ping-pong; a node's stage input depends only on its own slopes), the min over the out-edges is a
select rather than a branch, and edge indices are unsigned. The error norm is the max norm or the RMS norm
that ``scipy.integrate.solve_ivp`` uses. So :func:`_cmin` is the min term of :func:`._common.tmin` in that
specialised form (a select per edge, unsigned indices), kept here because it is what makes the kernel fast.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from ..._compile import njit
from ._common import _A, _E, step_factor

INF = np.inf
_FM = {"nnan", "nsz"}  # no NaN reaches a min; no reassociation, so states do not depend on the thread count


@njit(cache=True, nogil=True, inline="always", fastmath=_FM)
def _cmin(x, i, indptr, indices, weights):
    m = INF
    for e in range(np.uint64(indptr[i]), np.uint64(indptr[i + 1])):
        m = min(m, x[np.uint64(indices[e])] + weights[e])
    return m


@njit(cache=True, parallel=True, fastmath=_FM)
def _stage(src, dst, x, k, s, a_next, h, act, indptr, indices, weights):
    """k[s] = T(src) - src on act; dst = x + h * sum_{r<=s} a_next[r] k[r] (the next stage input)."""
    for q in nb.prange(act.shape[0]):
        i = act[q]
        ks = _cmin(src, i, indptr, indices, weights) - src[i]
        k[s, q] = ks
        acc = a_next[s] * ks
        for r in range(s):
            acc += a_next[r] * k[r, q]
        dst[i] = x[i] + h * acc


@njit(cache=True, parallel=True, fastmath=_FM)
def _build(dst, x, k, a_row, h, act):
    # stage-2 input from the stored k1 (FSAL)
    for q in nb.prange(act.shape[0]):
        i = act[q]
        dst[i] = x[i] + h * a_row[0] * k[0, q]


@njit(cache=True, parallel=True, fastmath=_FM)
def _last(y, x, k, h, rtol, atol, rms, act, indptr, indices, weights):
    """Stage 7 (FSAL slope at the 5th-order solution ``y``) and the embedded error norm."""
    m = act.shape[0]
    es = np.empty(m)
    for q in nb.prange(m):
        i = act[q]
        k6 = _cmin(y, i, indptr, indices, weights) - y[i]
        k[6, q] = k6
        d = _E[6] * k6
        for r in range(6):
            d += _E[r] * k[r, q]
        es[q] = abs(h * d) / (atol + rtol * max(abs(x[i]), abs(y[i])))
    if m == 0:
        return 0.0
    # summed in one thread, in node order: a parallel reduction's partial sums may combine in another order from
    # run to run, and the step-size controller then drifts (same seed, different trajectories)
    err = 0.0
    for q in range(m):
        err = err + es[q] * es[q] if rms else max(err, es[q])
    return np.sqrt(err / m) if rms else err


@njit(cache=True, parallel=True)
def _accept(x, y, k, act):
    for q in nb.prange(act.shape[0]):
        i = act[q]
        x[i] = y[i]
        k[0, q] = k[6, q]


@njit(cache=True, nogil=True)  # nogil: the progress display runs meanwhile
def csr_dp45(x, act, indptr, indices, weights, s0, s1, h, rtol, atol, hmax, max_steps, rms):
    """Integrate from s0 to exactly s1 in place (``act``: the evolving nodes).

    Same controller as :func:`._common.step_factor`. Returns (s, h_next, accepted, rejected).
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
            _stage(x, b1, x, k, 0, _A[1], h, act, indptr, indices, weights)
            have_k1 = True
        else:
            _build(b1, x, k, _A[1], h, act)
        _stage(b1, b2, x, k, 1, _A[2], h, act, indptr, indices, weights)
        _stage(b2, b1, x, k, 2, _A[3], h, act, indptr, indices, weights)
        _stage(b1, b2, x, k, 3, _A[4], h, act, indptr, indices, weights)
        _stage(b2, b1, x, k, 4, _A[5], h, act, indptr, indices, weights)
        _stage(b1, b2, x, k, 5, _A[6], h, act, indptr, indices, weights)
        err = _last(b2, x, k, h, rtol, atol, rms, act, indptr, indices, weights)
        if err <= 1.0:
            _accept(x, b2, k, act)
            s = s1 if last else s + h
            acc += 1
        else:
            rej += 1
        h = min(h * step_factor(err, last), hmax)
    return s, h, acc, rej
