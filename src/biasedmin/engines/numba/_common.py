"""What every numba kernel family shares: the min term, the relax steps, the heap and the Runge-Kutta tableaux.

A *topology* is passed as plain arrays so that one compiled kernel serves both CSR graphs and grids:

    is_grid, indptr, indices, weights, moves, offs, costs

* CSR (``is_grid`` False): row ``i`` lists ``indices[indptr[i]:indptr[i+1]]`` with ``weights``.
* grid (``is_grid`` True): states are the row-major flat cells; bit ``k`` of ``moves[p]`` says whether cell
  ``p + offs[k]`` is a legal neighbour, at cost ``costs[k]`` (``offs``: :func:`.topology.move_offsets`).

Unused arrays are empty. ``act`` is the int64 list of nodes that evolve (reachable followers); every other
entry of ``x`` (leaders at 0, unreachable nodes and obstacles at inf) is left untouched.

The helpers are ``inline="always"``: a kernel that calls one compiles to the code it had with the helper
written out, as long as the helper is called from the kernel itself (not from another inline helper) and,
if it loops, returns no tuple. Otherwise numba leaves reference counting of the array arguments in the
kernel's loop: that made the branchy grid kernel 2-4x and path walks 1.5-2.8x slower and added NRT calls to
the CSR kernel (measured), hence :func:`heap_down` and the written-out min of :func:`trace_path`.

Kernels whose speed comes from a specialised form of the min term (the branch-free padded grid ODE of
:mod:`.grid_ode`, the select-and-unsigned CSR ODE of :mod:`.csr_ode`, the unrolled grid event kernels of
:mod:`.grid_event`) keep it and say so at the top of their module.
"""

from __future__ import annotations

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


@njit(cache=True, inline="always")
def n_links(i, is_grid, indptr):
    """Link slots of node ``i``: the eight moves of a grid cell, the out-edges of a CSR row."""
    return 8 if is_grid else indptr[i + 1] - indptr[i]


@njit(cache=True, inline="always")
def link(i, kk, is_grid, indptr, indices, weights, moves, offs, costs):
    """Link ``kk`` of node ``i``: (legal, neighbour j, weight w_ij, slot). The slot is ``8 i + kk`` on a grid
    (legal when move bit ``kk`` is set) and the edge index on a CSR graph (always legal)."""
    if is_grid:
        return ((moves[i] >> kk) & 1) != 0, i + offs[kk], costs[kk], 8 * i + kk
    e = indptr[i] + kk
    return True, np.int64(indices[e]), weights[e], e


# ----------------------------------------------------------------------------- grid geometry
@njit(cache=True, nogil=True, inline="always")
def grid_steps(width):
    """Unsigned flat-index steps of the grid moves on rows of ``width`` cells: (row, 1, row + 1, row - 1).

    N, E, S, W, NE, SE, SW, NW are ``-row, +1, +row, -1, -(row - 1), +(row + 1), +(row - 1), -(row + 1)``
    (:func:`.topology.move_offsets` as signed offsets). Unsigned indices remove numba's negative-index
    wrap-around checks from the inner loops.
    """
    w = np.uint64(width)
    one = np.uint64(1)
    return w, one, w + one, w - one


# ----------------------------------------------------------------------------- relax steps
@njit(cache=True, nogil=True, inline="always")
def relax_ring(x, q, h, n, mask, i, v):
    """Lower ``x[i]`` to ``v`` if that is lower and queue ``i`` at the tail of ring ``q`` (head ``h``, ``n``
    entries, ``mask`` = length - 1); returns the new count."""
    if v < x[i]:
        x[i] = v
        q[(h + n) & mask] = i
        return n + 1
    return n


@njit(cache=True, nogil=True, inline="always")
def relax4_ring(x, q, h, n, mask, i0, i1, i2, i3, v):
    """:func:`relax4` into ring ``q`` (head ``h``, ``n`` entries, ``mask`` = length - 1)."""
    y0 = x[i0]
    y1 = x[i1]
    y2 = x[i2]
    y3 = x[i3]
    x[i0] = min(v, y0)
    x[i1] = min(v, y1)
    x[i2] = min(v, y2)
    x[i3] = min(v, y3)
    q[(h + n) & mask] = i0
    n += v < y0
    q[(h + n) & mask] = i1
    n += v < y1
    q[(h + n) & mask] = i2
    n += v < y2
    q[(h + n) & mask] = i3
    n += v < y3
    return n


@njit(cache=True, nogil=True, inline="always")
def relax4(x, buf, o, n, i0, i1, i2, i3, v):
    """Four moves of one cost, branch-free, into the segment of ``buf`` at ``o`` holding ``n`` entries.

    An illegal move is the cell itself (``x[j] <= v`` never lowers it); every slot is written and the
    count advances by the comparison, so no branch depends on the move bits. Returns the new count."""
    y0 = x[i0]
    y1 = x[i1]
    y2 = x[i2]
    y3 = x[i3]
    x[i0] = min(v, y0)
    x[i1] = min(v, y1)
    x[i2] = min(v, y2)
    x[i3] = min(v, y3)
    buf[o + n] = i0
    n += v < y0
    buf[o + n] = i1
    n += v < y1
    buf[o + n] = i2
    n += v < y2
    buf[o + n] = i3
    n += v < y3
    return n


# ----------------------------------------------------------------------------- the indexed 4-ary heap
# A min-heap of (key, node) with one slot per node and decrease-key: ``pos[node]`` is the node's slot,
# NEVER before it was pushed and SETTLED after it was popped. Keys sit next to the ids for locality;
# indices are unsigned (no negative-index checks).
NEVER = np.uint32(0xFFFFFFFF)
SETTLED = np.uint32(0xFFFFFFFE)


@njit(cache=True, nogil=True, inline="always")
def heap_up(hk, hv, pos, c, key, val):
    """Put ``(key, val)`` at slot ``c`` (the tail, or ``val``'s own slot after its key dropped) and sift up."""
    zero = np.uint64(0)
    one = np.uint64(1)
    while c > zero:
        p = (c - one) >> np.uint64(2)
        if hk[p] <= key:
            break
        hk[c] = hk[p]
        w = hv[p]
        hv[c] = w
        pos[w] = np.uint32(c)
        c = p
    hk[c] = key
    hv[c] = val
    pos[val] = np.uint32(c)


@njit(cache=True, nogil=True, inline="always")
def heap_down(hk, hv, pos, size):
    """The sift-down of a pop: move the entry at slot ``size`` (the old tail; ``size`` is the new size, > 0)
    to the root and sift it down.

    A pop is ``j = hv[0]; d = hk[0]; pos[j] = SETTLED; size -= 1; if size > 0: heap_down(hk, hv, pos, size)``,
    written out by the kernels: an inline helper that loops and returns a tuple leaves reference counting of
    the arrays in the kernel's loop (measured: more NRT calls, a slower CSR kernel)."""
    one = np.uint64(1)
    four = np.uint64(4)
    key = hk[size]
    val = hv[size]
    c = np.uint64(0)
    while True:
        first = four * c + one
        if first >= size:
            break
        best = first
        bk = hk[first]
        last = min(first + four, size)
        q = first + one
        while q < last:
            if hk[q] < bk:
                bk = hk[q]
                best = q
            q += one
        if key <= bk:
            break
        hk[c] = bk
        w = hv[best]
        hv[c] = w
        pos[w] = np.uint32(c)
        c = best
    hk[c] = key
    hv[c] = val
    pos[val] = np.uint32(c)


@njit(cache=True, nogil=True, inline="always")
def heap_relax(x, hk, hv, pos, size, i, v):
    """The event relax step: lower ``x[i]`` to ``v`` if that is lower and ``i`` is not settled, pushing ``i``
    or decreasing its key. Returns (new size, 1 if lowered else 0)."""
    if v < x[i]:
        p = pos[i]
        if p == SETTLED:
            return size, 0
        x[i] = v
        if p == NEVER:
            heap_up(hk, hv, pos, size, v, np.uint32(i))
            return size + np.uint64(1), 1
        heap_up(hk, hv, pos, np.uint64(p), v, np.uint32(i))
        return size, 1
    return size, 0


# ----------------------------------------------------------------------------- Runge-Kutta tableaux
# Dormand-Prince 5(4): the stages and the embedded error weights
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


# the classical RK4 and forward Euler as explicit tableaux (row s: the weights of k_1..k_4 in stage s + 1,
# the last row the update), for the kernels that step through a tableau (:func:`.grid_ode.tiled_fixed`)
RK4 = np.array([[0.5, 0.0, 0.0, 0.0], [0.0, 0.5, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [1 / 6, 1 / 3, 1 / 3, 1 / 6]])
EULER = np.array([[1.0, 0.0, 0.0, 0.0]])
RK4_NODES = np.array([0.0, 0.5, 0.5, 1.0])  # c_s: stage s is evaluated at s + c_s h


# ----------------------------------------------------------------------------- paths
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
        # tmin written out: the inline helper leaves reference counting of the seven topology arrays in this
        # loop (measured: 1.5-2.8x slower walks)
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


@njit(cache=True, nogil=True)
def max_finite(x):
    """Largest finite entry (0 if none), without the temporaries of ``x[np.isfinite(x)].max()``."""
    m = 0.0
    for v in x:
        if v > m and v != np.inf:
            m = v
    return m
