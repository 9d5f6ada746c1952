"""Discrete-round and fixed-step BMC kernels on any kernel topology (graphs or grids, see :mod:`._common`).

* :func:`sync_rounds`: synchronous rounds ``x(k+1)_i = min_j (x_j(k) + w_ij)``;
* :func:`async_rounds`: asynchronous (Gauss-Seidel) rounds in a seeded random or sweeping order;
* :func:`residual_max`: the residual ``T(x) - x`` of the protocol (Lemmas 1-2 of the paper);
* :func:`fixed_advance`: forward Euler or classical RK4 steps of ``dx/ds = T(x) - x``.

All of them evaluate the min term through :func:`._common.tmin`.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from ..._compile import njit
from ._common import tmin


@njit(cache=True, parallel=True)
def sync_rounds(x, act, max_rounds, tol, is_grid, indptr, indices, weights, moves, offs, costs):
    """Synchronous BMC rounds x(k+1)_i = min_j (x_j(k) + w_ij) until no state moves by more than tol.

    Returns (rounds, converged, n_changed_last).
    """
    y = x.copy()
    m = act.shape[0]
    for r in range(max_rounds):
        for k in nb.prange(m):
            i = act[k]
            y[i] = tmin(i, x, is_grid, indptr, indices, weights, moves, offs, costs)
        changed = 0
        for k in nb.prange(m):
            i = act[k]
            a = y[i]
            b = x[i]
            if a != b and not (abs(a - b) <= tol):
                changed += 1
            x[i] = a
        if changed == 0:
            return r + 1, True, 0
    return max_rounds, False, changed


@njit(cache=True)
def _xorshift(state):
    state ^= (state << np.uint64(13)) & np.uint64(0xFFFFFFFFFFFFFFFF)
    state ^= state >> np.uint64(7)
    state ^= (state << np.uint64(17)) & np.uint64(0xFFFFFFFFFFFFFFFF)
    return state


@njit(cache=True)
def async_rounds(x, act, max_rounds, tol, seed, sweep, is_grid, indptr, indices, weights, moves, offs, costs):
    """Asynchronous (Gauss-Seidel) BMC: nodes update one at a time, in place.

    Each round visits every node of ``act`` once, in a fresh seeded random order (``sweep`` False) or in
    alternating forward/backward order (``sweep`` True). Returns (rounds, converged, n_changed_last).
    """
    m = act.shape[0]
    order = act.copy()
    state = np.uint64(seed) * np.uint64(0x9E3779B97F4A7C15) + np.uint64(1)
    changed = 0
    for r in range(max_rounds):
        if sweep:
            order = order[::-1].copy()
        else:
            for k in range(m - 1, 0, -1):
                state = _xorshift(state)
                j = np.int64(state % np.uint64(k + 1))
                order[k], order[j] = order[j], order[k]
        changed = 0
        for k in range(m):
            i = order[k]
            v = tmin(i, x, is_grid, indptr, indices, weights, moves, offs, costs)
            if v != x[i] and not (abs(v - x[i]) <= tol):
                changed += 1
            x[i] = v
        if changed == 0:
            return r + 1, True, 0
    return max_rounds, False, changed


@njit(cache=True, parallel=True)
def residual_max(x, act, is_grid, indptr, indices, weights, moves, offs, costs):
    """(e_max, e_min, max |e|) with e_i = T(x)_i - x_i on evolving nodes and 0 on leaders.

    Leaders count (their residual is 0), so e_max >= 0 >= e_min as in Lemmas 1-2 of the paper.
    """
    m = act.shape[0]
    e = np.empty(m)
    for k in nb.prange(m):
        i = act[k]
        e[k] = tmin(i, x, is_grid, indptr, indices, weights, moves, offs, costs) - x[i]
    if m == 0:
        return 0.0, 0.0, 0.0
    emax = max(e.max(), 0.0)
    emin = min(e.min(), 0.0)
    return emax, emin, max(abs(emax), abs(emin))


# ----------------------------------------------------------------------------- continuous time

# ----------------------------------------------------------------------------- fixed steps (continuous time)
@njit(cache=True, parallel=True)
def _eval(xin, act, is_grid, indptr, indices, weights, moves, offs, costs, kout):
    for q in nb.prange(act.shape[0]):
        i = act[q]
        kout[q] = tmin(i, xin, is_grid, indptr, indices, weights, moves, offs, costs) - xin[i]


@njit(cache=True, nogil=True)
def fixed_advance(x, act, n_steps, h, order, is_grid, indptr, indices, weights, moves, offs, costs):
    """``n_steps`` fixed steps of size h (scaled time) with forward Euler (order 1) or classical RK4 (4)."""
    m = act.shape[0]
    k1 = np.empty(m)
    k2 = np.empty(m)
    k3 = np.empty(m)
    k4 = np.empty(m)
    tmp = x.copy()
    for _ in range(n_steps):
        _eval(x, act, is_grid, indptr, indices, weights, moves, offs, costs, k1)
        if order == 1:
            for q in range(m):
                x[act[q]] += h * k1[q]
            continue
        for q in range(m):
            i = act[q]
            tmp[i] = x[i] + 0.5 * h * k1[q]
        _eval(tmp, act, is_grid, indptr, indices, weights, moves, offs, costs, k2)
        for q in range(m):
            i = act[q]
            tmp[i] = x[i] + 0.5 * h * k2[q]
        _eval(tmp, act, is_grid, indptr, indices, weights, moves, offs, costs, k3)
        for q in range(m):
            i = act[q]
            tmp[i] = x[i] + h * k3[q]
        _eval(tmp, act, is_grid, indptr, indices, weights, moves, offs, costs, k4)
        for q in range(m):
            i = act[q]
            x[i] += h / 6.0 * (k1[q] + 2.0 * k2[q] + 2.0 * k3[q] + k4[q])
    return n_steps
