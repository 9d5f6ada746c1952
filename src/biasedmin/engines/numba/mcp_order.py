"""A compiled replay of the order in which scikit-image's ``MCP.find_costs`` settles cells (for exact ties).

scikit-image's Dijkstra keeps, for each cell, the move of the first predecessor its heap pops among those of
least cumulative cost; among *equal* values its heap (``heap.pyx``'s ``FastUpdateBinaryHeap``) pops the
leftmost slot. The slots behave as a list: a push appends, a pop (or removal) moves the last slot's entry into
the popped slot, and a lower value for a queued cell is written into its own slot. :func:`replay` reproduces
that queue (a min-tree over the slots, leftmost minimum on descent) and the search around it, written from
that behaviour: starts pushed in the order given, neighbours in ``offsets`` order, an update only on a
strictly lower cost, ``max_coverage`` as a cap on the pops, and the stop at the first / last end.
"""

from __future__ import annotations

import numpy as np

from ..._compile import njit

MCP_SUM, MCP_GEOMETRIC, MCP_ABSDIFF = 0, 1, 2  # the travel costs of MCP, MCP_Geometric, MCP_Diff


@njit(cache=True)
def _step(mode, length, old, new):  # pragma: no cover - compiled
    if mode == MCP_SUM:
        return new
    if mode == MCP_GEOMETRIC:
        return length * 0.5 * (old + new)
    return abs(old - new)


@njit(cache=True)
def _sift(tree, i):  # pragma: no cover - compiled
    """Refresh the minima above leaf ``i`` of the slot tree."""
    i //= 2
    while i >= 1:
        a, b = tree[2 * i], tree[2 * i + 1]
        tree[i] = a if a <= b else b
        i //= 2


@njit(cache=True)
def _grow(tree, leaves, count):  # pragma: no cover - compiled
    """The slot tree with twice the leaves (the slots, hence the pop order, unchanged)."""
    bigger = np.full(4 * leaves, np.inf)
    bigger[2 * leaves:2 * leaves + count] = tree[leaves:leaves + count]
    for i in range(2 * leaves - 1, 0, -1):
        a, b = bigger[2 * i], bigger[2 * i + 1]
        bigger[i] = a if a <= b else b
    return bigger


@njit(cache=True)
def replay(costs, shape, offsets, lengths, mode, starts, use_start_cost, step_limit, maxiter, ends,
           all_ends):  # pragma: no cover - compiled
    """scikit-image's search over a C-ordered cost array: cumulative costs (inf: not settled), the traceback
    (index into ``offsets``; -1 start, -2 never queued), in scikit-image's values bit for bit, and each
    settled cell's predecessor (int32 of n + 1 entries: n for a start, -1 where not settled)."""
    n = costs.size
    d, k = shape.size, offsets.shape[0]
    strides = np.ones(d, dtype=np.int64)
    for a in range(d - 2, -1, -1):
        strides[a] = strides[a + 1] * shape[a + 1]
    flat = np.zeros(k, dtype=np.int64)
    for i in range(k):
        for a in range(d):
            flat[i] += offsets[i, a] * strides[a]
    lo = np.zeros(d, dtype=np.int64)  # a cell with lo <= coord < shape - hi has every move inside
    hi = np.zeros(d, dtype=np.int64)
    for i in range(k):
        for a in range(d):
            lo[a] = max(lo[a], -offsets[i, a])
            hi[a] = max(hi[a], offsets[i, a])
    leaves = 64  # the tree grows with the queue (as scikit-image's): its depth follows the front, not n
    tree = np.full(2 * leaves, np.inf)
    ref = np.empty(n, dtype=np.int64)
    slot_of = np.full(n, -1, dtype=np.int64)
    count = 0
    cum = np.full(n, np.inf)
    tb = np.full(n, -2, dtype=np.int64)
    pred = np.full(n + 1, -1, dtype=np.int32)
    for s in starts:
        tb[s] = -1
        pred[s] = n
        v = costs[s] if use_start_cost else 0.0
        r = slot_of[s]
        if r < 0:  # scikit-image's push: an appended slot, or the queued cell's value overwritten
            if count == leaves:
                tree = _grow(tree, leaves, count)
                leaves *= 2
            r = count
            count += 1
            ref[r] = s
            slot_of[s] = r
        tree[leaves + r] = v
        _sift(tree, leaves + r)
    coord = np.empty(d, dtype=np.int64)
    found = 0
    for _ in range(maxiter):
        if count == 0:
            break
        i = 1
        while i < leaves:  # the leftmost slot of the least value
            i = 2 * i if tree[2 * i] <= tree[2 * i + 1] else 2 * i + 1
        r = i - leaves
        value, index = tree[i], ref[r]
        last = count - 1  # the last slot's entry moves into the popped one
        slot_of[ref[last]] = r
        slot_of[index] = -1
        tree[i] = tree[leaves + last]
        ref[r] = ref[last]
        tree[leaves + last] = np.inf
        count -= 1
        _sift(tree, i)
        _sift(tree, leaves + last)
        cum[index] = value
        if ends.size:
            for e in ends:
                if e == index:
                    found += 1
                    break
            if (found > 0 and not all_ends) or found == ends.size:
                break
        rest = index
        interior = True
        for a in range(d):
            coord[a] = rest // strides[a]
            rest -= coord[a] * strides[a]
            interior = interior and lo[a] <= coord[a] < shape[a] - hi[a]
        for j in range(k):
            inside = True
            for a in range(0 if interior else d):
                c = coord[a] + offsets[j, a]
                if c < 0 or c >= shape[a]:
                    inside = False
                    break
            if not inside:
                continue
            new = index + flat[j]
            if cum[new] != np.inf:
                continue  # settled
            new_cost = costs[new]
            if new_cost < 0 or new_cost == np.inf or new_cost > step_limit:
                continue
            new_cum = value + _step(mode, lengths[j], costs[index], new_cost)
            if new_cum == np.inf:
                continue
            r = slot_of[new]
            if r < 0:
                if count == leaves:
                    tree = _grow(tree, leaves, count)
                    leaves *= 2
                r = count
                count += 1
                ref[r] = new
                slot_of[new] = r
            elif not tree[leaves + r] > new_cum:
                continue  # not strictly lower: the first predecessor keeps the cell
            tree[leaves + r] = new_cum
            _sift(tree, leaves + r)
            tb[new] = j
            pred[new] = index
    for v in range(n):
        if cum[v] == np.inf:
            pred[v] = -1  # queued, not settled: no path (scikit-image's traceback refuses it too)
    return cum, tb, pred


def replay_order(costs: np.ndarray, offsets: np.ndarray, lengths: np.ndarray, mode: int, starts: np.ndarray,
                 use_start_cost: bool, step_limit: float | None, maxiter: int, ends: np.ndarray | None,
                 all_ends: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`replay` on an n-d cost array (flat C-order ids for ``starts`` / ``ends``).

    Examples
    --------
    >>> import numpy as np
    >>> from biasedmin.mcp import make_offsets
    >>> off = make_offsets(2, False)
    >>> cum, tb, pred = replay_order(np.ones((2, 2)), off, np.ones(4), MCP_SUM, np.array([0]), True, None, 4, None,
    ...                        True)
    >>> cum.tolist(), tb.tolist(), pred.tolist()
    ([1.0, 2.0, 2.0, 3.0], [-1, 2, 3, 3], [4, 0, 0, 1, -1])
    """
    return replay(np.ascontiguousarray(costs, dtype=np.float64).ravel(), np.array(costs.shape, dtype=np.int64),
                  np.ascontiguousarray(offsets, dtype=np.int64), np.asarray(lengths, dtype=np.float64), int(mode),
                  np.asarray(starts, dtype=np.int64), bool(use_start_cost),
                  np.inf if step_limit is None else float(step_limit), int(maxiter),
                  np.zeros(0, np.int64) if ends is None else np.asarray(ends, dtype=np.int64), bool(all_ends))
