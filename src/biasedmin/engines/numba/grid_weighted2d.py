"""The cost-map kernel of :mod:`.grid_weighted` unrolled for 2-D grids: eight fixed moves, no offset loop.

Same arrays (a flat padded cost grid with one inf cell of border, states in place), same bucket ring as
:func:`.grid_weighted.weighted_buckets`, same weights (``step * (0.5 * (c_a + c_b))``, bit for bit), so the
same states. What differs:

* the four orthogonal and four diagonal neighbours are written out, and each is relaxed without a branch on
  its outcome: the state is stored as ``min(v, x[i])`` and the cell is written at the end of a small staging
  list whose length moves only if the state dropped (on random cost maps ``v < x[i]`` is a coin toss: the
  branchy loop mispredicts about once per neighbour). An obstacle needs no test: its cost is inf, so ``v``
  is inf and never lower; a diagonal without corner cutting is made inf when a cell beside it is an obstacle;
* the staged cells (those whose state dropped, about 1.3 per settled cell on random costs against 8
  neighbours) are then dealt into their buckets in one loop. Dealing each neighbour straight into its bucket
  chains every write through the bucket's count in memory; staging keeps the count in a register;
* the three rows of the cell ``AHEAD`` places further in the bucket are prefetched;
* every index in the hot loops is unsigned (uint64 cells, offsets and staging slots): numba wraps a negative
  signed index around (a test and an add per access), which an unsigned one cannot need (about 20 % of the
  kernel's time at 1024^2).

On 1024^2 random costs 1-10 (20 % obstacles, 8-connected) the kernel takes 0.4-0.5 of the generic one's
time (``benchmarks/bench_costs.py`` prints both).
"""

from __future__ import annotations

import numpy as np

from ..._compile import njit
from .grid_event import _prefetch

AHEAD = 16  # the cell this many places ahead in a bucket has its three rows prefetched
STAGE = 2048  # staging slots (cells and states: 24 kB, in L1 with the rows being relaxed)


@njit(cache=True, nogil=True, inline="always")
def _stage(x, si, sv, n, i, v):
    """Lower ``x[i]`` to ``v`` if lower; ``(i, v)`` is written at slot ``n`` whatever the outcome and the new
    length (``n + 1`` if it was lowered, else ``n``) is returned."""
    xi = x[i]
    lower = v < xi
    x[i] = min(v, xi)
    si[n] = i
    sv[n] = v
    return n + np.uint64(lower)


@njit(cache=True, nogil=True)
def _deal(si, sv, n, buf, off, cnt, inv, ring, cap):
    """Queue the ``n`` staged cells in the buckets of their states. A full bucket (``cap``) keeps writing its
    spare last slot and its count stops at ``cap + 1``: the overflow mark, checked after each bucket."""
    ur = np.uint64(ring)
    for t in range(n):
        kb = np.uint64(sv[t] * inv) & ur
        n0 = min(cnt[kb], cap)
        buf[np.uint64(off[kb] + n0)] = si[t]
        cnt[kb] = n0 + 1


@njit(cache=True, nogil=True)
def weighted2d(x, cost, seeds, w, s1, s2, eight, guarded, width, n_buckets, buf, cap):
    """Exact multi-source distances on a flat padded 2-D cost grid (``w`` padded columns), in place in ``x``.

    ``x``: float64 states (0 on the seeds, inf elsewhere); ``cost``: float64 costs, inf on obstacles and on the
    padding; ``seeds``: flat padded indices; ``s1``, ``s2``: the orthogonal and diagonal step lengths;
    ``eight``: diagonal moves too; ``guarded``: no corner cutting; ``width``: the bucket width (at most the
    cheapest legal move, > 0); ``n_buckets``: a power of two above the dearest move / ``width`` + 2; ``buf``:
    ``n_buckets + 1`` segments of ``cap + 1`` slots. Returns the number of updates, or -1 if a bucket
    overflowed (retry with a larger ``cap``).

    A cell with state ``d`` lies in bucket ``floor(d / width)``; when bucket ``k`` is reached its cells are
    final (a move adds at least ``width``) and are settled in push order. A relaxation that rounding puts
    back into bucket ``k`` queues the cell again and bucket ``k`` is repeated; an entry whose cell was
    lowered into an earlier bucket since is stale and skipped (see :func:`.grid_weighted.weighted_buckets`).
    """
    off = np.arange(n_buckets + 1) * (cap + 1)
    cnt = np.zeros(n_buckets, np.int64)
    ring = n_buckets - 1
    inv = 1.0 / width
    w = np.uint64(w)
    one = np.uint64(1)
    si = np.empty(STAGE + 8, buf.dtype)
    sv = np.empty(STAGE + 8)
    pending = 0
    for s in seeds:
        kb = np.int64(x[s] * inv) & ring
        if cnt[kb] >= cap:
            return -1
        buf[off[kb] + cnt[kb]] = s
        cnt[kb] += 1
        pending += 1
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
        n = np.uint64(0)
        for t in range(m):
            j = np.uint64(buf[base + t])
            if t + AHEAD < m:
                jn = np.uint64(buf[base + t + AHEAD])
                _prefetch(x, jn - w)
                _prefetch(x, jn)
                _prefetch(x, jn + w)
                _prefetch(cost, jn - w)
                _prefetch(cost, jn)
                _prefetch(cost, jn + w)
            d = x[j]
            if np.int64(d * inv) != k:
                continue  # stale: settled in an earlier bucket
            cj = cost[j]
            cu = cost[j - w]
            cr = cost[j + one]
            cd = cost[j + w]
            cl = cost[j - one]
            n = _stage(x, si, sv, n, j - w, d + s1 * (0.5 * (cj + cu)))
            n = _stage(x, si, sv, n, j + one, d + s1 * (0.5 * (cj + cr)))
            n = _stage(x, si, sv, n, j + w, d + s1 * (0.5 * (cj + cd)))
            n = _stage(x, si, sv, n, j - one, d + s1 * (0.5 * (cj + cl)))
            if eight:
                vur = d + s2 * (0.5 * (cj + cost[j - w + one]))
                vdr = d + s2 * (0.5 * (cj + cost[j + w + one]))
                vdl = d + s2 * (0.5 * (cj + cost[j + w - one]))
                vul = d + s2 * (0.5 * (cj + cost[j - w - one]))
                if guarded:  # the corner rule: both orthogonal cells beside a diagonal passable
                    vur = vur if max(cu, cr) < np.inf else np.inf
                    vdr = vdr if max(cd, cr) < np.inf else np.inf
                    vdl = vdl if max(cd, cl) < np.inf else np.inf
                    vul = vul if max(cu, cl) < np.inf else np.inf
                n = _stage(x, si, sv, n, j - w + one, vur)
                n = _stage(x, si, sv, n, j + w + one, vdr)
                n = _stage(x, si, sv, n, j + w - one, vdl)
                n = _stage(x, si, sv, n, j - w - one, vul)
            if n > np.uint64(STAGE - 8):  # room for one more cell's eight
                _deal(si, sv, n, buf, off, cnt, inv, ring, cap)
                pending += np.int64(n)
                updates += np.int64(n)
                n = np.uint64(0)
        _deal(si, sv, n, buf, off, cnt, inv, ring, cap)
        pending += np.int64(n)
        updates += np.int64(n)
        for q in range(n_buckets):
            if cnt[q] > cap:
                return -1
    return updates
