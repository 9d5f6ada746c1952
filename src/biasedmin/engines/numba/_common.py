"""Compiled numba kernels shared by every topology.

A *topology* is passed as plain arrays so that one compiled kernel serves both CSR graphs and grids:

    is_grid, indptr, indices, weights, moves, offs, costs

* CSR (``is_grid`` False): row ``i`` lists ``indices[indptr[i]:indptr[i+1]]`` with ``weights``.
* grid (``is_grid`` True): states are the row-major flat cells; bit ``k`` of ``moves[p]`` says whether cell
  ``p + offs[k]`` is a legal neighbour, at cost ``costs[k]``.

Unused arrays are empty. ``act`` is the int64 list of nodes that evolve (reachable followers); every other
entry of ``x`` (leaders at 0, unreachable nodes and obstacles at inf) is left untouched.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from ..._compile import njit

INF = np.inf


@njit(cache=True, inline="always")
def tmin(i, x, is_grid, indptr, indices, weights, moves, offs, costs):
    """min_j (x_j + w_ij) over the neighbours of i."""
    m = INF
    if is_grid:
        b = moves[i]
        for k in range(8):
            if (b >> k) & 1:
                v = x[i + offs[k]] + costs[k]
                if v < m:
                    m = v
    else:
        for e in range(indptr[i], indptr[i + 1]):
            v = x[indices[e]] + weights[e]
            if v < m:
                m = v
    return m


# ----------------------------------------------------------------------------- event (work-list) BMC
@njit(cache=True)
def _heap_push(hk, hv, size, key, val):
    i = size
    hk[i] = key
    hv[i] = val
    while i > 0:
        p = (i - 1) >> 1
        if hk[p] <= hk[i]:
            break
        hk[p], hk[i] = hk[i], hk[p]
        hv[p], hv[i] = hv[i], hv[p]
        i = p
    return size + 1


@njit(cache=True)
def _heap_pop(hk, hv, size):
    key = hk[0]
    val = hv[0]
    size -= 1
    hk[0] = hk[size]
    hv[0] = hv[size]
    i = 0
    while True:
        left = 2 * i + 1
        if left >= size:
            break
        c = left
        if left + 1 < size and hk[left + 1] < hk[left]:
            c = left + 1
        if hk[i] <= hk[c]:
            break
        hk[c], hk[i] = hk[i], hk[c]
        hv[c], hv[i] = hv[i], hv[c]
        i = c
    return key, val, size


@njit(cache=True)
def event_relax(x, leaders_idx, is_grid, indptr, indices, weights, moves, offs, costs):
    """Event-triggered BMC: a node re-evaluates its min only when a neighbour's state changed.

    Processing the pending events smallest state first makes every node settle once (label setting),
    so the result is the exact equilibrium. ``x`` must hold 0 on leaders and inf elsewhere on entry;
    the topology given must be the *reverse* one (who reads node j). Returns the number of updates.

    Each source ``s`` is pushed with its own state ``x[s]``, so the same kernel solves a multi-source
    problem with different start values (the Dask engine's tiles: halo cells are sources holding their
    neighbour's state) and restarts from a previous fixed point (entries already finite are valid upper
    bounds; only the sources given are re-propagated).
    """
    n_edges = indices.shape[0] if not is_grid else 8 * x.shape[0]
    cap = max(16, min(n_edges + leaders_idx.shape[0] + 1, 4 * x.shape[0] + 16))
    hk = np.empty(cap, dtype=np.float64)
    hv = np.empty(cap, dtype=np.int64)
    size = 0
    done = np.zeros(x.shape[0], dtype=np.bool_)
    for s in leaders_idx:
        size = _heap_push(hk, hv, size, x[s], s)
    updates = 0
    while size > 0:
        d, j, size = _heap_pop(hk, hv, size)
        if done[j] or d > x[j]:
            continue
        done[j] = True
        if is_grid:
            b = moves[j]
            for k in range(8):
                if (b >> k) & 1:
                    i = j + offs[k]
                    # the opposite move (i -> j) has the same cost on a grid
                    v = d + costs[k]
                    if v < x[i]:
                        x[i] = v
                        updates += 1
                        if size >= hk.shape[0]:
                            hk = np.concatenate((hk, np.empty(hk.shape[0], np.float64)))
                            hv = np.concatenate((hv, np.empty(hv.shape[0], np.int64)))
                        size = _heap_push(hk, hv, size, v, i)
        else:
            for e in range(indptr[j], indptr[j + 1]):
                i = indices[e]
                v = d + weights[e]
                if v < x[i]:
                    x[i] = v
                    updates += 1
                    if size >= hk.shape[0]:
                        hk = np.concatenate((hk, np.empty(hk.shape[0], np.float64)))
                        hv = np.concatenate((hv, np.empty(hv.shape[0], np.int64)))
                    size = _heap_push(hk, hv, size, v, i)
    return updates


# ----------------------------------------------------------------------------- discrete rounds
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
# Dormand-Prince 5(4) coefficients
_A = np.array(
    [
        [0, 0, 0, 0, 0, 0],
        [1 / 5, 0, 0, 0, 0, 0],
        [3 / 40, 9 / 40, 0, 0, 0, 0],
        [44 / 45, -56 / 15, 32 / 9, 0, 0, 0],
        [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0, 0],
        [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656, 0],
        [35 / 384, 0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84],
    ]
)
_E = np.array([71 / 57600, 0.0, -71 / 16695, 71 / 1920, -17253 / 339200, 22 / 525, -1 / 40])


@njit(cache=True, inline="always")
def step_factor(err, last):
    """Dormand-Prince step-size factor after a step with scaled error ``err`` (accepted when err <= 1)."""
    if err <= 1.0:
        fac = 5.0 if err == 0.0 else min(5.0, max(0.2, 0.9 * err**-0.2))
        # after a step clipped to hit a sample time, keep the step size the controller wanted
        return max(fac, 1.0) if last else fac
    return max(0.2, 0.9 * err**-0.2)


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


@njit(cache=True)
def trace_path(x, start, is_leader, max_len, is_grid, indptr, indices, weights, moves, offs, costs):
    """Follow exact argmins from ``start`` until a leader; returns the node sequence.

    Each step goes to the first neighbour (neighbour order) whose term ``x_j + w_ij`` equals the minimum
    exactly and that is not on the path yet (weights below the resolution of the distances can make two
    neighbours argmins of each other). Returns an empty array when every exact argmin is on the path
    already or the walk exceeds ``max_len`` steps (a field that is not an equilibrium).
    """
    out = np.empty(max_len + 1, dtype=np.int64)
    seen = np.zeros(x.shape[0], dtype=np.bool_)
    out[0] = start
    seen[start] = True
    i = start
    n = 1
    while not is_leader[i]:
        if n > max_len:
            return out[:0]
        m = INF
        if is_grid:
            b = moves[i]
            for k in range(8):
                if (b >> k) & 1:
                    v = x[i + offs[k]] + costs[k]
                    if v < m:
                        m = v
        else:
            for e in range(indptr[i], indptr[i + 1]):
                v = x[indices[e]] + weights[e]
                if v < m:
                    m = v
        if m == INF:
            return out[:0]
        best = -1
        if is_grid:
            b = moves[i]
            for k in range(8):
                if (b >> k) & 1:
                    j = i + offs[k]
                    if x[j] + costs[k] == m and not seen[j]:
                        best = j
                        break
        else:
            for e in range(indptr[i], indptr[i + 1]):
                j = indices[e]
                if x[j] + weights[e] == m and not seen[j]:
                    best = j
                    break
        if best < 0:
            return out[:0]
        seen[best] = True
        out[n] = best
        n += 1
        i = best
    return out[:n]
