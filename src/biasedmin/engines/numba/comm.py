"""Compiled kernels for discrete BMC over imperfect communication (numba, ``cache=True``).

One round ``k`` maps the states ``x(k)`` to ``x(k+1)``. A follower ``i`` that is *active* in round ``k``
computes

    x_i(k+1) = min_j ( v_ij(k) + w_ij ),     v_ij(k) = the value of x_j that reaches i in round k,

and an inactive follower keeps ``x_i(k+1) = x_i(k)`` (leaders hold 0). The communication models decide
the activation and ``v_ij(k)``:

* **bounded activation gap** ``B``: a follower is active with probability ``p_active`` and always when it
  has not been active in the last ``B - 1`` rounds, so every node updates at least once in any ``B``
  consecutive rounds (``B = 1``: synchronous).
* **delays** ``tau_max``: ``v_ij(k) = x_j(k - tau_ij(k))`` with ``0 <= tau_ij(k) <= tau_max`` drawn per
  link and round (uniform, or always ``tau_max``). Past states live in a ring buffer of ``tau_max + 1``
  rows; times before 0 read the initial states.
* **loss** ``p``: each message is lost with probability ``p``; the receiver keeps the last value it
  received on that link (``recv``, one entry per link slot).
* **noise** ``delta``: each received value gets an additive ``U(-delta, delta)`` error.

Random draws come from a counter-based hash of ``(seed, round, link or node, stream)``: no sequential
generator state, so rounds run in parallel and the same seed gives the same run bit for bit whatever the
number of threads.

Link slots: on a CSR graph slot ``e`` is the edge index; on a grid slot ``8 * i + k`` is move ``k`` of
cell ``i``. ``alive[j] == 0`` hides node ``j`` from its readers (a failed node sends nothing). The
kernels walk the links through :func:`._common.link`; :func:`comm_rounds` writes its min out per topology
(the min is over *received* values, one :func:`_receive` per link, so it is not :func:`._common.tmin`).
"""

from __future__ import annotations

import numba as nb
import numpy as np

from ..._compile import njit
from ._common import link, n_links

INF = np.inf

_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_G1 = np.uint64(0x9E3779B97F4A7C15)
_G2 = np.uint64(0xD1B54A32D192ED03)
_G3 = np.uint64(0x8CB92BA72F3D8DD7)


@njit(cache=True, inline="always")
def _mix(z):
    z = (z ^ (z >> np.uint64(30))) * _M1
    z = (z ^ (z >> np.uint64(27))) * _M2
    return z ^ (z >> np.uint64(31))


@njit(cache=True, inline="always")
def _u64(key, r, s, stream):
    z = key + np.uint64(r) * _G1 + _mix(np.uint64(s) * _G2 + np.uint64(stream) * _G3)
    return _mix(_mix(z))


@njit(cache=True, inline="always")
def _unit(key, r, s, stream):
    """Uniform float in [0, 1) from 53 hash bits."""
    return np.float64(_u64(key, r, s, stream) >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@njit(cache=True, inline="always")
def _receive(i, j, slot, r, L, xj, ring, recv, key, tau_max, delay_fixed, loss, noise):
    """Value of x_j that reaches i in round r through link ``slot``."""
    if loss > 0.0 and _unit(key, r, slot, 1) < loss:
        return recv[slot]
    if tau_max > 0:
        if delay_fixed:
            tau = tau_max
        else:
            tau = np.int64(_u64(key, r, slot, 2) % np.uint64(tau_max + 1))
        v = xj if tau == 0 else ring[(r - tau) % L, j]
    else:
        v = xj
    if noise > 0.0:
        v = v + noise * (2.0 * _unit(key, r, slot, 3) - 1.0)
    if loss > 0.0:
        recv[slot] = v
    return v


@njit(cache=True, parallel=True)
def comm_rounds(x, ring, recv, last, act, chk, watch, alive, r0, n_rounds, stop, tol, lo, hi, seed, max_gap, p_active,
                tau_max, delay_fixed, loss, noise, classical, is_grid, indptr, indices, weights, moves, offs, costs):
    """Run up to ``n_rounds`` rounds starting at global round ``r0``; ``x``, ``ring``, ``recv``, ``last``
    are updated in place.

    ``stop``: 0 run all rounds; 1 stop when the nodes of ``chk`` (``watch`` is their mask: the followers that
    can reach a destination) are at rest (see :func:`at_rest`); 2 stop when every
    checked node lies in ``[lo_i, hi_i]`` (the ultimate band under noise). ``classical`` uses the
    Bellman-Ford rule ``x_i <- min(x_i, ...)`` instead of BMC. Returns (rounds run, stopped early).
    """
    L = ring.shape[0]
    m = act.shape[0]
    key = np.uint64(seed) * _G3 + np.uint64(0x632BE59BD9B4E019)
    y = x.copy()
    for q in range(n_rounds):
        r = r0 + q
        if tau_max > 0:
            ring[r % L, :] = x
        changed = 0
        for t in nb.prange(m):
            i = act[t]
            active = True
            if max_gap > 1:
                active = (r - last[i] >= max_gap) or (_unit(key, r, i, 4) < p_active)
            if not active:
                y[i] = x[i]
                continue
            last[i] = r
            best = INF
            if is_grid:
                b = moves[i]
                for k in range(8):
                    if (b >> k) & 1:
                        j = i + offs[k]
                        if alive[j]:
                            v = _receive(i, j, 8 * i + k, r, L, x[j], ring, recv, key, tau_max, delay_fixed,
                                         loss, noise) + costs[k]
                            if v < best:
                                best = v
            else:
                for e in range(indptr[i], indptr[i + 1]):
                    j = indices[e]
                    if alive[j]:
                        v = _receive(i, j, e, r, L, x[j], ring, recv, key, tau_max, delay_fixed, loss,
                                     noise) + weights[e]
                        if v < best:
                            best = v
            if classical and x[i] < best:
                best = x[i]
            y[i] = best
            if watch[i] and best != x[i]:
                changed += 1
        for t in nb.prange(m):
            i = act[t]
            x[i] = y[i]
        if stop == 1 and changed == 0:
            if at_rest(x, ring, recv, act, chk, watch, alive, r + 1, tau_max, loss, tol, classical, is_grid, indptr,
                       indices, weights, moves, offs, costs):
                return q + 1, True
        elif stop == 2:
            bad = 0
            for t in nb.prange(chk.shape[0]):
                i = chk[t]
                if not (x[i] >= lo[i] and x[i] <= hi[i]):
                    bad += 1
            if bad == 0:
                return q + 1, True
    return n_rounds, False


@njit(cache=True, inline="always")
def _close(a, b, tol):
    return a == b or abs(a - b) <= tol


@njit(cache=True)
def _cut_floor(x, ring, recv, act, watch, alive, r_next, tau_max, loss, is_grid, indptr, indices, weights, moves, offs,
               costs):
    """(mask of the cut-off followers, the least value they hold or may still deliver): their states, the ring
    rows of the next ``tau_max`` rounds and the kept ``recv`` values of their links. The cut-off followers read
    only one another (a reader of a node that reaches a destination reaches it too) and each new state is at
    least that least value plus ``w_min``, so the floor never falls."""
    L = ring.shape[0]
    cut = np.zeros(x.shape[0], np.bool_)
    floor = INF
    for t in range(act.shape[0]):
        j = act[t]
        if watch[j] or not alive[j]:
            continue
        cut[j] = True
        floor = min(floor, x[j])
        for d in range(1, tau_max + 1):
            floor = min(floor, ring[(r_next - d) % L, j])
        if loss > 0.0:
            for kk in range(n_links(j, is_grid, indptr)):
                legal, _, _, slot = link(j, kk, is_grid, indptr, indices, weights, moves, offs, costs)
                if legal:
                    floor = min(floor, recv[slot])
    return cut, floor


@njit(cache=True, parallel=True)
def at_rest(x, ring, recv, act, chk, watch, alive, r_next, tau_max, loss, tol, classical, is_grid, indptr, indices,
            weights, moves, offs, costs):
    """Whether no future round can change a checked state (with exact arithmetic: ``tol = 0``).

    True iff every checked node ``i`` is a fixed point, ``x_i = min_j (x_j + w_ij)``, every value that a
    later round may still deliver on a link from a checked node or a leader (the ring rows of the next
    ``tau_max`` rounds, the kept ``recv`` value) is no lower than ``x_i - w_ij`` and equals ``x_j`` on the
    links attaining the min, and no link from a cut-off follower can ever attain it: the least value the cut-off
    followers hold or may deliver (:func:`_cut_floor`, which never falls) plus ``w_ij`` is above ``x_i``. A
    cut-off follower has no equilibrium (its state changes, rises or leaves for inf), so a checked state it
    attains is not at rest even when it is a fixed point of the current states. Then every future min is again
    ``x_i``; the kept values only get replaced by current ones. Under the ``classical`` rule (``x_i <- min(x_i,
    ...)``) no state rises, so a cut-off follower's link is checked as any other.
    """
    L = ring.shape[0]
    cut, floor = _cut_floor(x, ring, recv, act, watch, alive, r_next, tau_max, loss, is_grid, indptr, indices,
                            weights, moves, offs, costs)
    bad = 0
    for t in nb.prange(chk.shape[0]):
        i = chk[t]
        xi = x[i]
        f = INF
        ok = True
        nk = n_links(i, is_grid, indptr)
        for kk in range(nk):
            legal, j, w, slot = link(i, kk, is_grid, indptr, indices, weights, moves, offs, costs)
            if not legal or not alive[j]:
                continue
            fj = x[j] + w
            if fj < f:
                f = fj
            if cut[j] and not classical:
                if not floor + w > xi + tol or (loss > 0.0 and not recv[slot] + w > xi + tol):
                    ok = False
                continue
            tight = _close(fj, xi, tol)
            for d in range(1, tau_max + 1):
                v = ring[(r_next - d) % L, j]
                if v + w < xi - tol or (tight and not _close(v, x[j], tol)):
                    ok = False
            if loss > 0.0:
                v = recv[slot]
                if v + w < xi - tol or (tight and not _close(v, x[j], tol)):
                    ok = False
        if not _close(f, xi, tol):
            ok = False
        if not ok:
            bad += 1
    return bad == 0


@njit(cache=True)
def tight_hops(d, order, leaders, rtol, is_grid, indptr, indices, weights, moves, offs, costs):
    """Fewest hops ``h_i`` over the shortest paths from each node to a leader (-1 where unreachable).

    ``d`` are the exact distances and ``order`` the nodes by increasing ``d``; an edge ``i -> j`` is on a
    shortest path when ``d_i = d_j + w_ij`` (relative tolerance ``rtol``). ``max h`` is the depth D of the
    shortest-path tree that bounds the rounds of synchronous BMC.
    """
    n = d.shape[0]
    h = np.full(n, -1, dtype=np.int64)
    for t in range(order.shape[0]):
        i = order[t]
        if not np.isfinite(d[i]):
            continue
        if leaders[i]:
            h[i] = 0
            continue
        best = -1
        nk = n_links(i, is_grid, indptr)
        for kk in range(nk):
            legal, j, w, _ = link(i, kk, is_grid, indptr, indices, weights, moves, offs, costs)
            if legal and h[j] >= 0 and abs(d[j] + w - d[i]) <= rtol * d[i]:
                if best < 0 or h[j] + 1 < best:
                    best = h[j] + 1
        h[i] = best
    return h


# ----------------------------------------------------------------------------- the poisoning remedy
@njit(cache=True)
def poison_rounds(x, phase, par, act, watch, alive, n_rounds, stop, is_grid, indptr, indices, weights, moves, offs,
                  costs):
    """Synchronous BMC with a distributed reset of the part of the field that must rise.

    Each follower keeps a parent (its argmin neighbour) and a phase: 0 normal, 1 poisoned (state inf,
    waiting for its children), 2 poisoned with its whole subtree (waiting for the release). In a round,
    every node acts on the previous round's values and phases (a diffusing computation, local messages):

    * phase 0: if ``min_j (x_j + w_ij) > x_i`` (the value would have to *rise*: its support is gone, the
      start of the rising-value problem) the node is poisoned, state inf; otherwise it takes the min and
      its argmin as parent. So in phase 0 states never rise; a node whose parent is poisoned is poisoned
      too unless another neighbour supports its value: the poison flows down the shortest-path tree.
    * phase 1 -> 2 when no node that names it as parent is outside phase 2 (the acknowledgement flows up).
    * phase 2 -> 0 when its parent is normal again, gone, or absent (the release flows down from the roots)
      and the node resumes BMC from its over-estimate inf.

    When a root is released its whole subtree is poisoned, so nobody holds a stale under-estimate and the
    refill is the finite-time convergence from over-estimates, instead of ~(shortfall / w_min) rounds.
    Returns (rounds run, stopped early); ``stop`` 1 stops after a round that changed no state, parent or
    phase of any follower, with all of ``watch`` (the followers that can reach a destination) back in
    phase 0 (then they hold the BMC fixed point, the exact distances). Nodes cut off from every destination
    are poisoned and settle at inf (their true equilibrium) instead of counting to infinity.
    """
    n = x.shape[0]
    m = act.shape[0]
    y = x.copy()
    nphase = phase.copy()
    npar = par.copy()
    pending = np.zeros(n, dtype=np.int64)
    for q in range(n_rounds):
        pending[:] = 0
        for t in range(m):
            j = act[t]
            p = par[j]
            if p >= 0 and phase[j] != 2:
                pending[p] += 1
        changed = 0
        poisoned = 0
        for t in range(m):
            i = act[t]
            ph = phase[i]
            best = INF
            arg = -1
            nk = n_links(i, is_grid, indptr)
            for kk in range(nk):
                legal, j, w, _ = link(i, kk, is_grid, indptr, indices, weights, moves, offs, costs)
                if legal and alive[j]:
                    v = x[j] + w
                    if v < best:
                        best = v
                        arg = j
            newph = ph
            if ph == 0:
                if best > x[i]:
                    newph = 1
                    y[i] = INF
                else:
                    y[i] = best
                    npar[i] = arg
            elif ph == 1:
                if pending[i] == 0:
                    newph = 2
                y[i] = INF
            else:
                p = par[i]
                if p < 0 or not alive[p] or phase[p] == 0:
                    newph = 0
                    y[i] = best
                    npar[i] = arg
                else:
                    y[i] = INF
            nphase[i] = newph
            if watch[i] and newph != 0:
                poisoned += 1
            # any change counts, also of a node cut off from the destinations: its poison (its state going
            # to inf) reaches the nodes that named it as parent only in the next round
            if newph != ph or y[i] != x[i] or npar[i] != par[i]:
                changed += 1
        for t in range(m):
            i = act[t]
            x[i] = y[i]
            phase[i] = nphase[i]
            par[i] = npar[i]
        if stop == 1 and changed == 0 and poisoned == 0:
            return q + 1, True
    return n_rounds, False
