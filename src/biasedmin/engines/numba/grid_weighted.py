"""Exact event-triggered BMC on grids with per-cell costs (cost maps), in any number of dimensions.

A move from cell ``a`` to cell ``b`` costs ``step * (cost[a] + cost[b]) / 2`` (``GridMap.move_weights``,
scikit-image's ``MCP_Geometric`` rule). The kernel knows nothing of rows or columns: it works on a *flat
padded* array (a border of one inf cell on every side of every axis, so no move leaves the array and no
bounds test is needed), a list of flat neighbour offsets with their step lengths, and for each move the
offsets of the cells that must be passable for it to be legal (the corner rule: a 2-D diagonal without
corner cutting needs both orthogonal cells beside it). A 3-D voxel grid passes its 6 / 18 / 26 offsets and
its own corner rule; nothing here changes.

The queue is the indexed 4-ary heap of :mod:`._common` (decrease-key, one slot per cell, no stale entries),
sized to the wave front (the caller retries with a larger one on overflow), or a ring of buckets as wide as
the cheapest move (:func:`weighted_buckets`, twice as fast as the heap on 1024^2 random costs 1-10, loaded
machine: 0.15 s against 0.30 s; ``benchmarks/bench_costs.py`` runs both). The buckets are used when the cost
range needs at most ``MAX_BUCKETS`` of them; zero costs (and very wide ranges) take the heap. Weights are
computed as the graph's are (:meth:`GridMap.move_weights`), so the states equal the CSR kernel's on
:meth:`GridMap.state_graph` bit for bit (Dijkstra's states do not depend on the order of ties).

2-D cost maps (``GridMap(costs=...)``) whose cost range suits the buckets are solved by the unrolled kernel of
:mod:`.grid_weighted2d` (:func:`solve_2d`: same ring, same states, branch-free relaxation); the kernels here
serve the heap case, n-D arrays and the tests that hold the two to the same bits.
"""

from __future__ import annotations

import math
import weakref

import numpy as np

from ..._compile import njit
from ._common import NEVER, SETTLED, heap_down, heap_up
from .grid_event import _prefetch

INF = np.inf
AHEAD = 16  # weighted_buckets prefetches for the cell this many places ahead in its bucket


@njit(cache=True, nogil=True)
def weighted_heap(x, cost, seeds, offs, steps, guards, n_guards, hk, hv, pos):
    """Exact multi-source distances on a flat padded cost grid, in place in ``x``.

    ``x``: float64 states (0 on the seeds, inf elsewhere); ``cost``: float64 per-cell costs, inf on obstacles
    and on the padding; ``seeds``: flat indices; ``offs`` (uint64, two's complement) and ``steps`` (float64):
    the moves; ``guards[k, :n_guards[k]]`` (uint64 offsets): the cells that must have a finite cost for move
    ``k`` to be legal; ``hk``, ``hv``: the heap (cap slots); ``pos``: uint32, all NEVER. Returns the number
    of updates, or -1 if the heap overflowed (retry with a larger one).
    """
    cap = np.uint64(hk.shape[0])
    one = np.uint64(1)
    size = np.uint64(0)
    for s in seeds:
        if pos[s] == NEVER:
            if size >= cap:
                return -1
            heap_up(hk, hv, pos, size, x[s], np.uint32(s))
            size += one
    nk = offs.shape[0]
    updates = 0
    while size > 0:
        j = np.uint64(hv[0])
        d = hk[0]
        pos[j] = SETTLED
        size -= one
        if size > 0:
            heap_down(hk, hv, pos, size)
        cj = cost[j]
        for k in range(nk):
            i = j + offs[k]
            ci = cost[i]
            if not ci < INF:
                continue
            legal = True
            for g in range(n_guards[k]):
                if not cost[j + guards[k, g]] < INF:
                    legal = False
                    break
            if not legal:
                continue
            v = d + steps[k] * (0.5 * (cj + ci))
            if v < x[i]:
                p = pos[i]
                if p == SETTLED:
                    continue
                x[i] = v
                updates += 1
                if p == NEVER:
                    if size >= cap:
                        return -1
                    heap_up(hk, hv, pos, size, v, np.uint32(i))
                    size += one
                else:
                    heap_up(hk, hv, pos, np.uint64(p), v, np.uint32(i))
    return updates


@njit(cache=True, nogil=True)
def weighted_buckets(x, cost, seeds, offs, steps, guards, n_guards, width, n_buckets, buf, ahead):
    """:func:`weighted_heap` with a ring of ``n_buckets`` buckets of ``width`` (at most the cheapest legal
    move) instead of the heap; ``buf`` holds ``n_buckets + 1`` segments of ``cap`` slots (the buckets and a
    work list). Returns the number of updates, or -1 if a bucket overflowed. ``ahead`` (uint64 offsets, may
    be empty): for the cell ``AHEAD`` places further in the bucket, the states and costs at these offsets
    are prefetched (its rows above and below: the lines its relaxation touches first).

    A cell with state ``d`` lies in bucket ``floor(d / width)``. When bucket ``k`` is reached every state
    below ``k width`` is final, and a move adds at least ``width``, so no cell of bucket ``k`` can lower
    another one of it: its cells are final and are settled in push order, no comparisons. A move costs at
    most ``(n_buckets - 2) width``, so the ring never wraps onto a live bucket. A relaxation that rounding
    puts back into bucket ``k`` queues the cell again and bucket ``k`` is repeated (label-correcting, the
    same fixpoint bit for bit, as in :func:`.grid_event.grid_buckets`); an entry whose cell was lowered into
    an earlier bucket since is stale and skipped.
    """
    cap = buf.shape[0] // (n_buckets + 1)
    off = np.arange(n_buckets + 1) * cap
    cnt = np.zeros(n_buckets, np.int64)
    ring = n_buckets - 1
    inv = 1.0 / width
    pending = 0
    for s in seeds:
        kb = np.int64(x[s] * inv) & ring
        if cnt[kb] >= cap:
            return -1
        buf[off[kb] + cnt[kb]] = s
        cnt[kb] += 1
        pending += 1
    nk = offs.shape[0]
    updates = 0
    k = 0
    while pending > 0:
        b = k & ring
        m = cnt[b]
        if m == 0:
            k += 1
            continue
        base = off[b]  # bucket k becomes the work list; pushes into bucket k (rounding) go to a fresh one
        off[b] = off[n_buckets]
        off[n_buckets] = base
        cnt[b] = 0
        pending -= m
        for t in range(m):
            j = np.uint64(buf[base + t])
            if t + AHEAD < m:
                jn = np.uint64(buf[base + t + AHEAD])
                for p in ahead:
                    _prefetch(x, jn + p)
                    _prefetch(cost, jn + p)
            d = x[j]
            if np.int64(d * inv) != k:
                continue  # stale: settled in an earlier bucket
            cj = cost[j]
            for kk in range(nk):
                i = j + offs[kk]
                ci = cost[i]
                if not ci < INF:
                    continue
                legal = True
                for g in range(n_guards[kk]):
                    if not cost[j + guards[kk, g]] < INF:
                        legal = False
                        break
                if not legal:
                    continue
                v = d + steps[kk] * (0.5 * (cj + ci))
                if v < x[i]:
                    x[i] = v
                    kb = np.int64(v * inv) & ring
                    n0 = cnt[kb]
                    if n0 >= cap:
                        return -1
                    buf[off[kb] + n0] = i
                    cnt[kb] = n0 + 1
                    pending += 1
                    updates += 1
    return updates


def padded_layout(shape: tuple[int, ...], moves: np.ndarray, guards: list[list[tuple[int, ...]]]):
    """Flat offsets of ``moves`` (k, ndim) and of each move's guard cells on the padded array of ``shape``.

    Returns ``(offs, guard_offs, n_guards)`` as the kernels take them (uint64 two's complement offsets).

    Examples
    --------
    >>> import numpy as np
    >>> o, g, n = padded_layout((3, 4), np.array([(0, 1), (1, 1)]), [[], [(1, 0), (0, 1)]])
    >>> o.astype(np.int64).tolist(), n.tolist()
    ([1, 7], [0, 2])
    """
    padded = tuple(int(s) + 2 for s in shape)
    strides = np.array([int(np.prod(padded[a + 1:])) for a in range(len(padded))], dtype=np.int64)
    offs = (np.asarray(moves, dtype=np.int64) @ strides).astype(np.int64)
    width = max(1, max((len(g) for g in guards), default=0))
    goffs = np.zeros((len(guards), width), dtype=np.int64)
    n_guards = np.zeros(len(guards), dtype=np.int64)
    for k, g in enumerate(guards):
        n_guards[k] = len(g)
        for t, m in enumerate(g):
            goffs[k, t] = int(np.asarray(m, dtype=np.int64) @ strides)
    return offs.view(np.uint64), goffs.view(np.uint64), n_guards


def pad(values: np.ndarray, fill: float) -> np.ndarray:
    """``values`` (n-D) inside a border of one ``fill`` cell on every side, flattened (C order), float64,
    read-only (the kernels are compiled for read-only costs only)."""
    out = np.full(tuple(s + 2 for s in values.shape), fill, dtype=np.float64)
    out[tuple(slice(1, -1) for _ in values.shape)] = values
    flat = out.ravel()
    flat.flags.writeable = False
    return flat


def interior(shape: tuple[int, ...]) -> tuple[slice, ...]:
    """The index of the unpadded cells in the padded array of ``shape`` (reshaped to ``shape + 2``)."""
    return tuple(slice(1, -1) for _ in shape)


def n_buckets(width: float, top: float) -> int:
    """Ring size for :func:`weighted_buckets` with buckets of ``width`` and moves of at most ``top``: a power of
    two above ``top / width + 2``, or 0 when buckets do not suit (zero weights, or a ring beyond
    ``MAX_BUCKETS``: a wide cost range, where most buckets would be empty and the heap wins)."""
    if not (width > 0 and math.isfinite(top)):
        return 0
    need = top / width + 3
    if need > MAX_BUCKETS:
        return 0
    return 1 << max(2, math.ceil(math.log2(need)))


MAX_BUCKETS = 1024
_NO_AHEAD = np.zeros(0, np.uint64)


def row_offsets(shape: tuple[int, ...]) -> np.ndarray:
    """Prefetch offsets for :func:`weighted_buckets` on the padded array of ``shape``: the cell and its
    neighbours one step along the first axis (the rows above and below in 2-D), as uint64."""
    padded = tuple(int(s) + 2 for s in shape)
    stride = int(np.prod(padded[1:]))
    return np.array([-stride, 0, stride], dtype=np.int64).view(np.uint64)


def solve_padded(cost_p: np.ndarray, shape: tuple[int, ...], seeds: np.ndarray, offs: np.ndarray,
                 steps: np.ndarray, guards: np.ndarray, n_guards: np.ndarray,
                 width: float = 0.0, ahead: np.ndarray | None = None,
                 max_cost: float | None = None, unpad: bool = True) -> tuple[np.ndarray, int]:
    """Exact states from the flat unpadded ``seeds`` (state 0): the unpadded states (shape ``shape``) and the
    update count. ``width`` > 0 (the cheapest legal move) picks :func:`weighted_buckets` when the cost range
    suits it (:func:`n_buckets`), else :func:`weighted_heap`; queues start at a few perimeters (a surface in
    3-D: the wave front) and grow on overflow. ``max_cost``: the largest finite cost, if known (else a pass
    over ``cost_p`` finds it). ``unpad=False``: the flat padded states instead."""
    padded = tuple(s + 2 for s in shape)
    seeds_p = padded_seeds(shape, seeds)
    n = cost_p.shape[0]
    if max_cost is None:
        max_cost = float(np.max(cost_p, where=np.isfinite(cost_p), initial=0.0))
    nb = n_buckets(width, float(np.max(steps)) * max_cost if steps.size else 0.0)
    idt = np.uint32 if n < 2**32 else np.uint64
    pos = np.empty(n, dtype=np.uint32) if nb == 0 else None
    cap = _front_cap(n, padded, seeds_p.shape[0])
    while True:
        xp = np.full(n, np.inf)
        xp[seeds_p] = 0.0
        if nb:
            upd = weighted_buckets(xp, cost_p, seeds_p, offs, steps, guards, n_guards, float(width), nb,
                                   np.empty((nb + 1) * cap, idt), _NO_AHEAD if ahead is None else ahead)
        else:
            pos.fill(NEVER)
            upd = weighted_heap(xp, cost_p, seeds_p, offs, steps, guards, n_guards, np.empty(cap),
                                np.empty(cap, np.uint32), pos)
        if upd >= 0:
            return (xp.reshape(padded)[interior(shape)] if unpad else xp), int(upd)
        cap = cap * 4 if nb else min(n + 1, cap * 4)


def padded_seeds(shape: tuple[int, ...], seeds: np.ndarray) -> np.ndarray:
    """The flat unpadded ``seeds`` as flat indices of the padded array of ``shape`` (uint64)."""
    idx = np.unravel_index(np.asarray(seeds, dtype=np.int64), shape)
    return np.ravel_multi_index(tuple(i + 1 for i in idx), tuple(s + 2 for s in shape)).astype(np.uint64)


def _front_cap(n: int, padded: tuple[int, ...], n_seeds: int) -> int:
    """First size of a bucket (or of the heap): a few perimeters (a surface in 3-D: the wave front)."""
    return min(n + 1, max(1 << 12, 8 * sum(n // s for s in padded) + 2 * n_seeds))


def solve_2d(cost_p: np.ndarray, shape: tuple[int, int], seeds: np.ndarray, steps: np.ndarray, eight: bool,
             guarded: bool, width: float, nb: int, unpad: bool = True) -> tuple[np.ndarray, int]:
    """:func:`solve_padded`'s bucket case on a 2-D grid by the unrolled kernel of :mod:`.grid_weighted2d`
    (same states, bit for bit): the unpadded states (``unpad=False``: the flat padded array) and the update
    count. ``nb``: :func:`n_buckets`."""
    from .grid_weighted2d import weighted2d

    padded = (shape[0] + 2, shape[1] + 2)
    seeds_p = padded_seeds(shape, seeds).astype(np.int64)
    n = cost_p.shape[0]
    idt = np.uint32 if n < 2**32 else np.uint64
    cap = _front_cap(n, padded, seeds_p.shape[0])
    while True:
        xp = np.full(n, np.inf)
        xp[seeds_p] = 0.0
        upd = weighted2d(xp, cost_p, seeds_p, padded[1], float(steps[0]), float(steps[4] if eight else steps[0]),
                         eight, guarded, float(width), nb, np.empty((nb + 1) * (cap + 1), idt), cap)
        if upd >= 0:
            return (xp.reshape(padded)[1:-1, 1:-1] if unpad else xp), int(upd)
        cap *= 4


_LAYOUTS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def grid_layout(model):
    """The padded kernel arguments of a 2-D :class:`~biasedmin.GridMap` with costs: (cost_p, offs, steps,
    guards, n_guards). Moves are ``DIRECTIONS`` (4 or 8); a diagonal without corner cutting is guarded by its
    two orthogonal cells. Kept while the grid lives (a GridMap is immutable): a second solve on the same map
    pads nothing."""
    out = _LAYOUTS.get(model)
    if out is None:
        out = _LAYOUTS[model] = _grid_layout(model)
    return out


def _grid_layout(model):
    from ...grid import DIRECTIONS

    k = 4 if model.connectivity == 4 else 8
    dirs = DIRECTIONS[:k]
    guards = [[] if (i < 4 or model.corner_cutting) else [(int(d[0]), 0), (0, int(d[1]))] for i, d in enumerate(dirs)]
    offs, goffs, ng = padded_layout(model.shape, dirs, guards)
    steps = np.ascontiguousarray(model.step_costs[:k], dtype=np.float64)
    return model._costs_p, offs, steps, goffs, ng  # padded when the grid was built


def weighted_states(model, leaders: np.ndarray, dtype: np.dtype) -> tuple[np.ndarray, int]:
    """Exact states of a costed 2-D grid from the boolean flat ``leaders``: the flat states (``dtype``, float64
    or float32) and the number of updates. The float64 states are the kernel's own padded array, unpadded in
    place (:func:`unpad_in_place`): no second state array, no copy."""
    cost_p, offs, steps, goffs, ng = grid_layout(model)
    seeds = np.flatnonzero(leaders)
    width = float(model.min_weight)
    nb = n_buckets(width, float(np.max(steps)) * model._max_cost)
    if nb:  # the unrolled 2-D kernel
        xp, upd = solve_2d(cost_p, model.shape, seeds, steps, model.connectivity == 8, not model.corner_cutting,
                           width, nb, unpad=False)
    else:  # zero costs or a wide cost range: the heap
        xp, upd = solve_padded(cost_p, model.shape, seeds, offs, steps, goffs, ng, 0.0, max_cost=model._max_cost,
                               unpad=False)
    rows, cols = model.shape
    unpad_in_place(xp, rows, cols)
    x = xp[:rows * cols]
    return (x if dtype == np.float64 else x.astype(dtype)), upd


@njit(cache=True, nogil=True)
def unpad_in_place(xp, rows, cols):
    """Move the interior of the flat padded ``(rows + 2, cols + 2)`` array ``xp`` to its first ``rows * cols``
    slots, row after row (each row moves down to a lower address than any row not yet moved reads)."""
    w = cols + 2
    for r in range(rows):
        src = (r + 1) * w + 1
        dst = r * cols
        for c in range(cols):
            xp[dst + c] = xp[src + c]
