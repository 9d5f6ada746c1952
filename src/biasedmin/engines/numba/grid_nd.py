"""Exact event-triggered BMC on n-D grids (3-D voxel maps), dimension-agnostic, without per-edge arrays.

Conventions (shared with any other flat-array grid kernel):

* **States** ``x`` are the grid's flat state vector, unpadded: cell ``c`` is state
  ``ravel_multi_index(c, shape)`` (C order); move ``k`` adds ``off[k] = directions[k] @ strides`` to a state.
* **The free mask is padded**: ``fp`` is the uint8 free mask with one blocked layer around every axis
  (shape ``shape + 2``, C order, flattened), so a neighbour never needs a bounds check; move ``k`` adds
  ``off_pad[k] = directions[k] @ padded_strides`` to a padded index. A cell's padded index ``q`` and its state
  ``p`` travel together through the queues (both are advanced by their own offsets), so nothing is divided.
* **Moves** are the grid's :attr:`~biasedmin.GridMap.directions` (at most 64); ``need[k]`` is the bit set
  of the moves whose target cells must be free for move ``k``: bit ``k`` itself, and without corner cutting
  the bits of every non-zero proper part of the move (its unit box, see :mod:`biasedmin.grid`). A popped
  cell reads its neighbours' free bits once into one mask; move ``k`` is legal iff ``mask & need[k] ==
  need[k]``.
* **Step costs** ``cost[g]`` per group ``g`` of moves of one length (``group[k]``: along ``g + 1`` axes, cost
  ``sqrt(g + 1) * resolution``).

The search is Dijkstra's with one FIFO queue per step cost (the two-queue idea of :mod:`.grid_event`, with as
many queues as move lengths: 3 in 3-D): everything pushed onto queue ``g`` has key ``popped + cost[g]`` and the
popped keys never decrease (the smallest head is popped; floating-point addition is monotone), so every queue
stays sorted by itself and every reachable cell settles at its exact equilibrium ``x_i = min_j (x_j + w_ij)``,
the fixed point of the event-triggered protocol. Queue entries carry their key; an entry whose key is above
the cell's state is stale (the cell was lowered through another queue) and skipped. The queues are ring
buffers holding the wave front only (grown inside the kernel when full), so the memory is the state vector,
one byte a cell of padded mask, and the front.
"""

from __future__ import annotations

import numpy as np

from ..._compile import njit

__all__ = ["nd_event", "nd_arrays", "MAX_MOVES"]

#: Moves a cell's neighbour mask can hold (a uint64): every 3-D connectivity, 4-D up to 64-connected.
MAX_MOVES = 64


def nd_arrays(free: np.ndarray, directions: np.ndarray, corner_cutting: bool
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The kernel's arrays for a free mask: ``(fp, off, off_pad, need, group)`` (see the module docstring).

    Examples
    --------
    >>> import numpy as np
    >>> from biasedmin.grid import nd_directions
    >>> fp, off, off_pad, need, group = nd_arrays(np.ones((2, 2, 2), bool), nd_directions(3, 18), False)
    >>> fp.size, off.tolist()[:3], off_pad.tolist()[:3], group.tolist()[-1]
    (64, [-4, -2, -1], [-16, -4, -1], 1)
    """
    d = free.ndim
    dirs = np.asarray(directions, dtype=np.int64)
    if len(dirs) > MAX_MOVES:
        raise ValueError(f"{len(dirs)} moves: the n-D kernel holds at most {MAX_MOVES}")
    fp = np.zeros(tuple(n + 2 for n in free.shape), dtype=np.uint8)
    fp[(slice(1, -1),) * d] = free
    strides = np.array([int(np.prod(free.shape[i + 1:])) for i in range(d)], dtype=np.int64)
    pstrides = np.array([int(np.prod(fp.shape[i + 1:])) for i in range(d)], dtype=np.int64)
    index = {tuple(v): k for k, v in enumerate(dirs.tolist())}
    need = np.zeros(len(dirs), dtype=np.uint64)
    for k, v in enumerate(dirs.tolist()):
        bits = 1 << k
        axes = [i for i in range(d) if v[i]]
        if not corner_cutting:
            for sub in range(1, (1 << len(axes)) - 1):  # the non-zero proper parts of the move
                u = [0] * d
                for j, i in enumerate(axes):
                    if sub >> j & 1:
                        u[i] = v[i]
                bits |= 1 << index[tuple(u)]
        need[k] = bits
    group = (np.abs(dirs).sum(axis=1) - 1).astype(np.int64)
    return fp.ravel(), dirs @ strides, dirs @ pstrides, need, group


@njit
def nd_event(x, lead, lead_q, fp, off, off_pad, need, group, cost, cap):  # pragma: no cover - compiled
    """Settle every cell reachable from the leaders (``x`` inf but 0 on them); return the pushes.

    ``lead``/``lead_q``: the leaders' states and padded indices; ``cost[g]``: the step cost of group ``g``;
    ``cap``: first length of each ring buffer (a power of two; doubled when a queue could overflow).
    """
    n_groups = cost.shape[0]
    while cap < lead.shape[0] + off.shape[0]:
        cap *= 2
    keys = np.empty((n_groups, cap), x.dtype)
    ps = np.empty((n_groups, cap), np.int64)
    qs = np.empty((n_groups, cap), np.int64)
    ends = np.zeros((2, n_groups), np.int64)  # head and tail (counts; slot = count & (cap - 1))
    for i in range(lead.shape[0]):  # the leaders, key 0, on queue 0 (all keys equal: sorted)
        keys[0, i] = 0.0
        ps[0, i] = lead[i]
        qs[0, i] = lead_q[i]
    ends[1, 0] = lead.shape[0]
    pushes = 0
    while True:
        done = _settle(x, fp, off, off_pad, need, group, cost, keys, ps, qs, ends)
        pushes += abs(done) - 1
        if done > 0:
            return pushes
        # a queue has less room than one cell's moves: grow the buffers and go on (nothing was lost)
        keys, ps, qs = _grow(keys, ps, qs, ends, cap)
        cap *= 2


@njit
def _settle(x, fp, off, off_pad, need, group, cost, keys, ps, qs, ends):  # pragma: no cover - compiled
    """Pop and relax until the queues are empty (returns 1 + pushes) or one has less room than a cell's
    moves (returns -(1 + pushes)); the buffers are never rebound here, so the loop keeps them in registers."""
    n_groups = cost.shape[0]
    n_moves = off.shape[0]
    cap = keys.shape[1]
    m = cap - 1
    pushes = 0
    inf = np.inf
    while True:
        g = -1
        best = inf
        for h in range(n_groups):
            if ends[1, h] > ends[0, h]:
                if cap - (ends[1, h] - ends[0, h]) < n_moves:
                    return -(1 + pushes)
                kh = keys[h, ends[0, h] & m]
                if g < 0 or kh < best:
                    g, best = h, kh
        if g < 0:
            return 1 + pushes
        s = ends[0, g] & m
        p = ps[g, s]
        q = qs[g, s]
        ends[0, g] += 1
        xp = x[p]
        if best > xp:
            continue  # stale: lowered since through another queue
        mask = np.uint64(0)
        for k in range(n_moves):
            if fp[q + off_pad[k]]:
                mask |= np.uint64(1) << np.uint64(k)
        for k in range(n_moves):
            nk = need[k]
            if mask & nk != nk:
                continue
            gk = group[k]
            v = xp + cost[gk]
            t = p + off[k]
            if v < x[t]:
                x[t] = v
                s = ends[1, gk] & m
                keys[gk, s] = v
                ps[gk, s] = t
                qs[gk, s] = q + off_pad[k]
                ends[1, gk] += 1
                pushes += 1


@njit
def _grow(keys, ps, qs, ends, cap):  # pragma: no cover - compiled
    """The ring buffers at twice the length, each queue's entries in order from slot 0 (``ends`` updated)."""
    new = 2 * cap
    k2 = np.empty((keys.shape[0], new), keys.dtype)
    p2 = np.empty((keys.shape[0], new), np.int64)
    q2 = np.empty((keys.shape[0], new), np.int64)
    for g in range(keys.shape[0]):
        n = ends[1, g] - ends[0, g]
        for j in range(n):
            s = (ends[0, g] + j) & (cap - 1)
            k2[g, j] = keys[g, s]
            p2[g, j] = ps[g, s]
            q2[g, j] = qs[g, s]
        ends[0, g] = 0
        ends[1, g] = n
    return k2, p2, q2
