"""Rank tours for coverage: the map cut into as few straight lanes ("ranks") as it allows, visited in a cheap
order, every transit between two ranks following a BMC field.

A robot sweeping a straight run of cells turns only where the run ends, so a coverage walk made of R runs
needs about 2R turns. Each free cell gets one lane axis (horizontal or vertical); a rank is a maximal run of
cells of one axis along that axis. The number of ranks is the number of cells that start one (a horizontal
cell whose west neighbour is not a horizontal cell of the same run, likewise north for vertical), a sum of
unary and pairwise terms over binary labels that are all submodular, so its minimum over all labellings is a
minimum s-t cut (the graph-cut construction of Kolmogorov & Zabih; turn-minimising coverage by ranks is
Bochkarev & Smith 2016 and Vandermeulen et al. 2019, who order the ranks with a GTSP solver).

The ranks are then ordered and oriented (a generalised travelling-salesman path over the 2R oriented
ranks, open at its end) by nearest neighbour plus iterated local search (2-opt with orientation flips,
or-opt, double-bridge kicks, candidate lists). The cost of going from the end of one oriented rank to the
start of another is the equilibrium of BMC on the graph of (cell, heading) states: a move costs 1, a
heading change ``turn = (quarter, half)`` moves by its angle (a quarter or a half turn; see
:func:`turns_of`), the leader is the state "at the next rank's first cell, heading along it"
(integer costs, so every field is exact). The walk follows first-argmin parents of that field (successor
order: straight on, then headings N, E, S, W), so ``field="global"`` can rebuild it move for move from
full :func:`biasedmin.solve` equilibria on the same state graph. While walking, a rank whose cells a
transit already covered is trimmed to its uncovered span, or skipped.
"""

from __future__ import annotations

import os
import threading
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from .._compile import njit
from .tour_plan import RankOrder

INF = 1 << 40
_EST = [4, 1]
_LOCAL_SPAN = 30  # kicks on a local cost matrix cut the order within this many places
KICKS_PER_RANK = 100  # the most local-search kicks per rank in one ordering (see reorder)
_BIG = 1 << 16  # weight of one rank in the cut; tie-breaking noise stays below it in total
# rank_labels' hard constraint: one cell's axis changes the ranks by at most 4, so no cut pays it; within int32
_FORCED = 1 << 30
# _near_entries: rows shared by this many threads from this many rows on (a thread's start and its buffers cost
# about a search of a few hundred states: the windows' small sub-map matrices stay on one). Two: on an idle 2-core
# host (load 1.4-1.6) the big offices' work after the LP took 1.08-1.20x less wall with 2 than with 1 (25k-203k
# offices, plans 1.01-1.08x faster, the same paths); under other jobs' load 0.75-1.3x (benchmarks/README.md,
# "Session 18: the big maps' work after the LP"; benchmarks/bench_post_lp.py compares 1 and 2)
_NEAR_THREADS, _NEAR_ROWS = 2, 256


def rank_labels(reach: np.ndarray, noise: int = 0, seed: int = 0, side: str = "source",
                force: np.ndarray | None = None) -> tuple[np.ndarray, int]:
    """Lane axis per reachable cell (1 horizontal, 0 vertical, -1 elsewhere) with the fewest ranks.

    ``noise`` > 0 adds random tie-breaking costs (0..noise per cell and axis, far below one rank in total),
    which picks another of the many minimum labellings; ``side`` takes the minimum cut nearest to the
    source or to the sink. ``force``: an axis per cell (1, 0, or -1 for free to choose; shaped like
    ``reach``), a hard constraint: the fewest ranks among the labellings that give those cells those axes (a
    "return lane" along a door wall; benchmarks/bench_coverage_lanes.py). Returns the labels and the number
    of ranks.

    Examples
    --------
    >>> import numpy as np
    >>> from biasedmin.coverage._tour_kernels import rank_labels
    >>> rank_labels(np.ones((2, 5), bool))[1]  # two horizontal lanes
    2
    >>> force = np.full((2, 5), -1, np.int8)
    >>> force[0, 0] = 0  # the first cell vertical: a lane of its own, one more in all
    >>> lab, n = rank_labels(np.ones((2, 5), bool), force=force)
    >>> lab.tolist(), n
    ([[0, 1, 1, 1, 1], [1, 1, 1, 1, 1]], 3)
    """
    import scipy.sparse as sp
    from scipy.sparse.csgraph import breadth_first_order, maximum_flow

    free = np.asarray(reach, dtype=bool)
    n = int(free.sum())
    idx = -np.ones(free.shape, dtype=np.int64)
    idx[free] = np.arange(n)
    s, t = n, n + 1
    hl = free[:, 1:] & free[:, :-1]
    vu = free[1:, :] & free[:-1, :]
    west_open = np.zeros(free.shape, bool)
    west_open[:, 1:] = hl
    north_open = np.zeros(free.shape, bool)
    north_open[1:, :] = vu
    # label H (sink side) costs a rank start where the west cell is not free; label V (source side) where
    # the north cell is not free; a pair costs one start where the run changes axis
    ids = np.arange(n)
    rng = np.random.default_rng(seed)
    cost_h = np.where(west_open[free], 0, _BIG) + (rng.integers(0, noise + 1, n) if noise else 0)
    cost_v = np.where(north_open[free], 0, _BIG) + (rng.integers(0, noise + 1, n) if noise else 0)
    if force is not None:  # the other axis of a forced cell costs _FORCED: no minimum cut takes it
        f = np.asarray(force)[free]
        if np.any((f != -1) & (f != 0) & (f != 1)):
            raise ValueError("force holds an axis other than -1 (free), 0 (vertical) or 1 (horizontal)")
        cost_h = cost_h + np.where(f == 0, _FORCED, 0)
        cost_v = cost_v + np.where(f == 1, _FORCED, 0)
    a = np.concatenate([np.full(n, s), ids, idx[:, :-1][hl], idx[1:, :][vu]])
    b = np.concatenate([ids, np.full(n, t), idx[:, 1:][hl], idx[:-1, :][vu]])
    c = np.concatenate([cost_h, cost_v, np.full(int(hl.sum()), _BIG), np.full(int(vu.sum()), _BIG)])
    keep = c > 0
    cap = sp.csr_matrix((c[keep].astype(np.int32), (a[keep], b[keep])), shape=(n + 2, n + 2))
    res = maximum_flow(cap, s, t)
    resid = (cap - res.flow).tocsr()
    resid.data[resid.data < 0] = 0
    resid.eliminate_zeros()
    if side == "source":
        on_s = np.zeros(n + 2, bool)
        on_s[breadth_first_order(resid, s, directed=True, return_predecessors=False)] = True
    else:
        on_s = np.ones(n + 2, bool)
        on_s[breadth_first_order(resid.T.tocsr(), t, directed=True, return_predecessors=False)] = False
    lab = np.full(free.shape, -1, dtype=np.int8)
    lab[free] = np.where(on_s[:n], 0, 1)
    return lab, int(res.flow_value // _BIG)


def ranks_of(lab: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The ranks of a labelling: ``ptr``, ``cells`` (flat, increasing along the rank) and ``axis`` (1 H, 0 V):
    the horizontal runs row by row, then the vertical ones column by column (whole arrays, no loop per rank:
    the big maps' thousands of ranks).

    Examples
    --------
    >>> import numpy as np
    >>> from biasedmin.coverage._tour_kernels import ranks_of
    >>> ptr, cells, axes = ranks_of(np.array([[1, 1, 0], [-1, 0, 0]], np.int8))
    >>> ptr.tolist(), cells.tolist(), axes.tolist()
    ([0, 2, 3, 5], [0, 1, 4, 2, 5], [1, 0, 0])
    """
    rows, cols = lab.shape
    first, lengths, steps, axes = [], [], [], []
    for axis, m in ((1, lab == 1), (0, (lab == 0).T)):
        pad = np.zeros((m.shape[0], m.shape[1] + 2), dtype=np.int8)
        pad[:, 1:-1] = m
        d = np.diff(pad, axis=1)
        r0, c0 = np.nonzero(d == 1)  # row-major: the runs in the order of a loop over rows, then along them
        _, c1 = np.nonzero(d == -1)
        first.append(r0 * cols + c0 if axis == 1 else c0 * cols + r0)
        lengths.append(c1 - c0)
        steps.append(np.full(r0.size, 1 if axis == 1 else cols, dtype=np.int64))
        axes.append(np.full(r0.size, axis, dtype=np.int64))
    length = np.concatenate(lengths).astype(np.int64)
    ptr = np.zeros(length.size + 1, dtype=np.int64)
    ptr[1:] = np.cumsum(length)
    along = np.arange(ptr[-1], dtype=np.int64) - np.repeat(ptr[:-1], length)  # each cell's place in its rank
    cells = np.repeat(np.concatenate(first).astype(np.int64), length) + along * np.repeat(np.concatenate(steps),
                                                                                          length)
    return ptr, cells, np.concatenate(axes)


def turns_of(turn) -> tuple[int, int]:
    """The transits' heading-change costs ``(quarter, half)`` in moves: an int ``t`` is the flat pricing
    ``(t, t)`` (any heading change costs ``t``), a pair is taken as it is; both at least 1."""
    tq, th = (turn, turn) if np.ndim(turn) == 0 else turn
    if int(tq) < 1 or int(th) < 1:
        raise ValueError(f"turn costs must be >= 1 move, got {turn!r}")
    return int(tq), int(th)


def state_graph(reach: np.ndarray, turn):
    """The (cell, heading) graph of the transits as a :class:`biasedmin.Graph` (node ``4 * cell + heading``,
    headings N, E, S, W): a move costs 1, a quarter turn ``turn[0]``, a half turn ``turn[1]`` (an int: both;
    :func:`turns_of`)."""
    from ..graph import Graph

    tq, th = turns_of(turn)
    rows, cols = reach.shape
    flat = reach.reshape(-1)
    cells = np.flatnonzero(flat)
    r, c = np.divmod(cells, cols)
    src, dst, w = [], [], []
    for h, (dr, dc) in enumerate(((-1, 0), (0, 1), (1, 0), (0, -1))):
        rr, cc = r + dr, c + dc
        ok = (rr >= 0) & (rr < rows) & (cc >= 0) & (cc < cols)
        ok[ok] = flat[rr[ok] * cols + cc[ok]]
        src.append(4 * cells[ok] + h)
        dst.append(4 * (rr[ok] * cols + cc[ok]) + h)
        w.append(np.ones(int(ok.sum())))
        for h2 in range(4):
            if h2 != h:
                src.append(4 * cells + h)
                dst.append(4 * cells + h2)
                w.append(np.full(cells.size, float(th if abs(h2 - h) == 2 else tq)))
    return Graph.from_edges(np.concatenate(src), np.concatenate(dst), np.concatenate(w), n_nodes=4 * flat.size,
                            directed=True)


@njit(cache=True)
def _grow(out, m, need):
    """``out`` (its first ``m`` entries kept) with room for ``need`` more: itself, or a copy at least twice its
    size (the walks' paths, whose transits' lengths are known only as they are followed)."""
    if m + need <= out.size:
        return out
    big = np.empty(max(2 * out.size, m + need), dtype=np.int64)
    big[:m] = out[:m]
    return big


@njit(cache=True)
def _buffers(n, turn):
    """Work arrays of :func:`_field` for a map of ``n`` cells: distances, bucket heads, links, states."""
    cap = 16 * n + 8  # every state pushed at most once per incoming edge (1 move + 3 turns)
    # dist starts at INF and each search resets only the states the previous one pushed (their count is kept
    # in the last slot of the bucket heads): a search that stops early costs its ball, not the map
    return (np.full(4 * n, INF, dtype=np.int64), np.zeros(max(turn[0], turn[1]) + 3, dtype=np.int64),
            np.empty(cap, dtype=np.int64), np.empty(cap, dtype=np.int64))


@njit(cache=True)
def _field(reach, cols, target, turn, dist, head, nxt, qv, stop=-1):
    """Distance of every (cell, heading) state to ``target`` (Dial's buckets over the reversed edges); the
    BMC equilibrium with that one leader. ``dist`` is overwritten. With ``stop`` >= 0 the search ends when
    that state is settled: every state nearer than it is then final and every other one is no nearer, which
    is all :func:`_follow` from ``stop`` reads, so it walks the same path as on the full field."""
    n = reach.size
    nb = max(turn[0], turn[1]) + 2
    for e in range(head[nb]):  # the previous search's states (every write to dist pushes the state)
        dist[qv[e]] = INF
    head[:nb] = -1
    m = 0
    dist[target] = 0
    qv[0] = target
    nxt[0] = -1
    head[0] = 0
    m = 1
    pending = 1
    cur = 0
    b = 0  # cur % nb, kept beside cur (no division per state)
    while pending > 0:
        e = head[b]
        if e < 0:
            cur += 1
            b = b + 1 if b + 1 < nb else 0
            continue
        head[b] = nxt[e]
        pending -= 1
        st = qv[e]
        d = cur
        if dist[st] != d:
            continue
        if st == stop:
            break
        c = st // 4
        h = st % 4
        # predecessor by a move: the cell behind c along h, same heading (the column, a division, only for E, W)
        p = -1
        if h == 0:
            if c + cols < n:
                p = c + cols
        elif h == 2:
            if c >= cols:
                p = c - cols
        else:
            col = c % cols
            if h == 1 and col > 0:
                p = c - 1
            elif h == 3 and col < cols - 1:
                p = c + 1
        if p >= 0 and reach[p]:
            s2 = 4 * p + h
            if d + 1 < dist[s2]:
                dist[s2] = d + 1
                bb = b + 1 if b + 1 < nb else 0
                qv[m] = s2
                nxt[m] = head[bb]
                head[bb] = m
                m += 1
                pending += 1
        for h2 in range(4):
            if h2 != h:
                s2 = 4 * c + h2
                tc = turn[1] if abs(h2 - h) == 2 else turn[0]
                if d + tc < dist[s2]:
                    dist[s2] = d + tc
                    bb = b + tc if b + tc < nb else b + tc - nb
                    qv[m] = s2
                    nxt[m] = head[bb]
                    head[bb] = m
                    m += 1
                    pending += 1
    head[nb] = m
    return dist


_LANES = 16  # fields swept side by side (one int32 vector of each cell's state per heading)
_SWEEPS = 32  # sweeps before a batch of fields falls back to Dial's buckets (paths of many turns: mazes)
_INF32 = 1 << 30


@njit(cache=True)
def _sweep_graph(reach, cols):
    """The free cells numbered 0..F-1 in row-major order (``idx``: -1 on blocked cells) and ``ahead[h, q]``:
    the number of the cell one move ahead of cell ``q`` along heading ``h`` (-1: blocked or off the map)."""
    n = reach.size
    idx = np.full(n, -1, dtype=np.int64)
    F = 0
    for c in range(n):
        if reach[c]:
            idx[c] = F
            F += 1
    ahead = np.full((4, F), -1, dtype=np.int64)
    for c in range(n):
        if reach[c]:
            for h in range(4):
                p = _ahead(c, h, cols, n)
                if p >= 0 and reach[p]:
                    ahead[h, idx[c]] = idx[p]
    return idx, ahead


@njit(cache=True)
def _sweep_fields(ahead, D, tq, th, limit):
    """Gauss-Seidel sweeps of the reversed fields in ``D`` (F x 4 x lanes, int32; each lane one field, its
    target at 0, every other state at ``_INF32``) until none changes: per heading h, the cells in the order
    the moves along h are reversed (so a straight run settles in one sweep), each state lowered to the
    cheapest of its move and its three heading changes. The fixed point of these Bellman equations (weights
    >= 1) is the one exact field, whatever the order, so the result is Dial's, entry for entry. Returns the
    rounds it took, -1 if ``limit`` rounds did not settle it (each round settles at least one more straight
    run of every shortest path: a path of many turns needs many rounds; the corridor trees need ~60)."""
    F = D.shape[0]
    # mod[q]: the last sweep that lowered a state of cell q; a state whose inputs (its own cell, the cell
    # ahead) kept their values since its heading's previous sweep is settled and is skipped
    mod = np.zeros(F, dtype=np.int64)
    s = 0
    for rnd in range(limit):
        acc = np.int32(0)  # any bit set: some state was lowered this round
        for h in (0, 2, 1, 3):
            hl, hr, hb = (h + 1) % 4, (h + 3) % 4, (h + 2) % 4
            up = h == 0 or h == 3  # N and W: the cell ahead is numbered lower, so it is swept first
            old = s - 4
            for t in range(F):
                q = t if up else F - 1 - t
                p = ahead[h, q]
                lo = np.int32(0)
                if p >= 0:
                    if mod[q] < old and mod[p] < old:
                        continue
                    for b in range(_LANES):
                        o = D[q, h, b]
                        v = min(min(o, D[p, h, b] + 1), min(min(D[q, hl, b], D[q, hr, b]) + tq, D[q, hb, b] + th))
                        D[q, h, b] = v
                        lo |= o ^ v
                else:
                    if mod[q] < old:
                        continue
                    for b in range(_LANES):
                        o = D[q, h, b]
                        v = min(o, min(min(D[q, hl, b], D[q, hr, b]) + tq, D[q, hb, b] + th))
                        D[q, h, b] = v
                        lo |= o ^ v
                if lo != 0:
                    mod[q] = s
                    acc |= lo
            s += 1
        if acc == 0:
            return rnd + 1
    return -1


@njit(cache=True)
def _cost_table(reach, cols, entries, exits, start, turn):
    """T[i, j]: cost from state ``exits[i]`` (row ``exits.size``: the start, any heading) to state
    ``entries[j]``, one field per entry: ``_LANES`` fields at a time by sweeps (:func:`_sweep_fields`), or
    where their paths turn too often to settle in ``_SWEEPS`` rounds, one by one by Dial's buckets
    (:func:`_field`). Both give the exact fields, so the table is the same either way."""
    n = reach.size
    k = entries.size
    m = exits.size
    C = np.empty((m + 1, k), dtype=np.int64)
    idx, ahead = _sweep_graph(reach, cols)
    L = _LANES
    D = np.empty((ahead.shape[1], 4, L), dtype=np.int32)
    dist, head, nxt, qv = _buffers(n, turn)
    big = np.int32(_INF32)
    # until a batch does not settle in _SWEEPS rounds (this map's paths turn too often); int32 states: turn
    # costs far below _INF32, so no sum overflows
    sweep = max(turn[0], turn[1]) < 1 << 20
    for j0 in range(0, k, L):
        nb = min(L, k - j0)
        if sweep:
            D[:] = big
            for b in range(nb):
                D[idx[entries[j0 + b] // 4], entries[j0 + b] % 4, b] = 0
            sweep = _sweep_fields(ahead, D, np.int32(turn[0]), np.int32(turn[1]), _SWEEPS) > 0
        if sweep:
            for b in range(nb):
                for i in range(m + 1):
                    if i < m:
                        v = D[idx[exits[i] // 4], exits[i] % 4, b]
                    else:
                        v = big
                        for h in range(4):
                            v = min(v, D[idx[start], h, b])
                    C[i, j0 + b] = v if v < big else INF
            continue
        for j in range(j0, j0 + nb):
            _field(reach, cols, entries[j], turn, dist, head, nxt, qv, -1)  # stop given: one compile
            for i in range(m):
                C[i, j] = dist[exits[i]]
            best = INF
            for h in range(4):
                best = min(best, dist[4 * start + h])
            C[m, j] = best
    return C


@njit(cache=True)
def _cost_matrix(reach, cols, entries, exits, start, turn):
    """C[a, b]: cost from the end state of oriented rank a (row 2R: the start, any heading) to the first
    state of oriented rank b; the same rank's two orientations are unreachable from each other."""
    k = entries.size
    C = _cost_table(reach, cols, entries, exits, start, turn)
    for r in range(k // 2):
        for a in range(2):
            for b in range(2):
                C[2 * r + a, 2 * r + b] = INF
    return C


def _near_entries(reach: np.ndarray, cols: int, entries: np.ndarray, exits: np.ndarray, start: int,
                  turn: tuple[int, int], K: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The local cost matrix: for each oriented rank's end state (row 2R: the start, any heading) its ``K``
    nearest first states of other ranks, by a forward search (Dial's buckets) that stops when it has settled
    ``K`` of them. Returns ``succ`` (-1 where fewer were found), their costs (ascending), and ``rad``: the
    cost the search had reached, a lower bound on the cost to every rank it did not list. Work: one ball per
    rank holding about ``K`` ranks, so O(K N) in all instead of the dense matrix's O(R N).

    The rows' searches are independent (each from a clean field): from ``_NEAR_ROWS`` rows on they may be
    shared by ``_NEAR_THREADS`` threads (:func:`_near_rows`, which release the GIL; two by default, see
    there), rows interleaved; every row is the same search whatever the thread, so the matrix is the same as
    one thread's."""
    k = entries.size
    entry_of, border = _near_prep(reach.size, cols, entries)
    succ = np.full((k + 1, K), -1, dtype=np.int64)
    scost = np.full((k + 1, K), INF, dtype=np.int64)
    rad = np.zeros(k + 1, dtype=np.int64)
    args = (reach, cols, entry_of, border, exits, start, turn, K)
    step = _near_threads() if k + 1 >= _NEAR_ROWS else 1
    errors: list[BaseException] = []

    def rows(first: int) -> None:
        try:
            _near_rows(*args, first, step, succ, scost, rad)
        except BaseException as e:  # noqa: BLE001 - handed to the caller's thread below
            errors.append(e)

    workers = [threading.Thread(target=rows, args=(t,), daemon=True) for t in range(1, step)]
    for w in workers:
        w.start()
    _near_rows(*args, 0, step, succ, scost, rad)
    for w in workers:
        w.join()
    if errors:
        raise errors[0]
    return succ, scost, rad


def _near_threads() -> int:
    """The threads :func:`_near_entries` shares its rows among: ``_NEAR_THREADS``, at most the cores this
    process may run on."""
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # no affinity on this platform (macOS, Windows)
        cores = os.cpu_count() or 1
    return max(1, min(_NEAR_THREADS, cores))


@njit(cache=True)
def _near_prep(n, cols, entries):
    """:func:`_near_entries`' tables: the entry of each state (-1: none; the last entry where two share a
    state) and ``border[c]``: bit 1 if cell c is in the last column, bit 2 if in the first (the cell ahead
    without a division)."""
    entry_of = np.full(4 * n, -1, dtype=np.int64)
    for j in range(entries.size):
        entry_of[entries[j]] = j
    border = np.zeros(n, dtype=np.uint8)
    for c in range(cols - 1, n, cols):
        border[c] |= 1
    for c in range(0, n, cols):
        border[c] |= 2
    return entry_of, border


@njit(cache=True, nogil=True)  # nogil: the rows' threads run at once
def _near_rows(reach, cols, entry_of, border, exits, start, turn, K, first, step, succ, scost, rad):
    """Rows ``first``, ``first + step``, ... of :func:`_near_entries`' matrix, written to ``succ``, ``scost``,
    ``rad`` (each row's search on this call's own buffers)."""
    n = reach.size
    k = succ.shape[0] - 1  # the last row: the start's
    dist, head, nxt, qv = _buffers(n, turn)
    nb = max(turn[0], turn[1]) + 2
    for i in range(first, k + 1, step):
        for e in range(head[nb]):
            dist[qv[e]] = INF
        head[:nb] = -1
        m = 0
        for h in range(4 if i == k else 1):
            st0 = 4 * start + h if i == k else exits[i]
            dist[st0] = 0
            qv[m] = st0
            nxt[m] = head[0]
            head[0] = m
            m += 1
        pending = m
        cur = 0
        b = 0  # cur % nb (see _field)
        found = 0
        own = i // 2 if i < k else -1
        while pending > 0 and found < K:
            e = head[b]
            if e < 0:
                cur += 1
                b = b + 1 if b + 1 < nb else 0
                continue
            head[b] = nxt[e]
            pending -= 1
            st = qv[e]
            d = cur
            if dist[st] != d:
                continue
            j = entry_of[st]
            if j >= 0 and j // 2 != own:
                succ[i, found] = j
                scost[i, found] = d
                found += 1
            c = st // 4
            h = st % 4
            if h == 0:  # _ahead(c, h, cols, n)
                q = c - cols
            elif h == 2:
                q = c + cols if c + cols < n else -1
            elif h == 1:
                q = c + 1 if border[c] & 1 == 0 else -1
            else:
                q = c - 1 if border[c] & 2 == 0 else -1
            if q >= 0 and reach[q]:
                s2 = 4 * q + h
                if d + 1 < dist[s2]:
                    dist[s2] = d + 1
                    bb = b + 1 if b + 1 < nb else 0
                    qv[m] = s2
                    nxt[m] = head[bb]
                    head[bb] = m
                    m += 1
                    pending += 1
            for h2 in range(4):
                if h2 != h:
                    s2 = 4 * c + h2
                    tc = turn[1] if abs(h2 - h) == 2 else turn[0]
                    if d + tc < dist[s2]:
                        dist[s2] = d + tc
                        bb = b + tc if b + tc < nb else b + tc - nb
                        qv[m] = s2
                        nxt[m] = head[bb]
                        head[bb] = m
                        m += 1
                        pending += 1
        head[nb] = m
        rad[i] = cur if found == K else INF // 4  # exhausted: every rank it can reach is listed
    return 0


@njit(cache=True)
def _cost(C, sp, a, b):
    """C[a, b] of the dense matrix, or of the local one ``sp`` = (succ, scost, rad, exit cells, entry cells,
    cols, quarter-turn cost): the listed cost of a -> b or of its reversal (rev(b) -> rev(a) costs the same), else an
    estimate that is no cheaper than the cost either search had reached when it stopped, nor than the
    Manhattan distance, plus one turn (unlisted transits are far: the estimate keeps the order away from
    them)."""
    if C.shape[1] > 0:
        return C[a, b]
    succ, scost, rad, ex, en, cols, quarter, mul, add = sp
    K = succ.shape[1]
    for q in range(K):
        v = succ[a, q]
        if v == b:
            return scost[a, q]
        if v < 0:
            break
    S = succ.shape[0] - 1
    r = rad[a]
    if a != S:
        ra = b ^ 1
        rb = a ^ 1
        for q in range(K):
            v = succ[ra, q]
            if v == rb:
                return scost[ra, q]
            if v < 0:
                break
        r = max(r, rad[ra])
    x, y = ex[a], en[b]
    man = abs(x // cols - y // cols) + abs(x % cols - y % cols)
    return (max(r, man) * mul) // 4 + add * quarter


@njit(cache=True)
def _follow(reach, cols, dist, src, turn, covered, out):
    """The walk from state ``src`` down the field ``dist``: of the successors on a shortest path (the move,
    then heading changes N, E, S, W) the first whose next move enters an uncovered cell, else the first;
    writes the cells entered (not ``src``'s) to ``out`` and marks them covered; returns their number and the
    last state."""
    n = reach.size
    m = 0
    st = src
    while dist[st] > 0:
        c = st // 4
        h = st % 4
        pick = -1
        pick_new = False
        for k in range(5):
            h2 = h if k == 0 else k - 1
            if k > 0 and h2 == h:
                continue
            if k == 0:
                q = _ahead(c, h, cols, n)
                if q < 0 or not reach[q] or dist[4 * q + h] + 1 != dist[st]:
                    continue
                s2 = 4 * q + h
                new = not covered[q]
            else:
                if dist[4 * c + h2] + (turn[1] if abs(h2 - h) == 2 else turn[0]) != dist[st]:
                    continue
                s2 = 4 * c + h2
                q = _ahead(c, h2, cols, n)
                new = q >= 0 and reach[q] and not covered[q] and dist[4 * q + h2] + 1 == dist[s2]
            if pick < 0 or (new and not pick_new):
                pick = s2
                pick_new = new
        if pick < 0:
            return -1, st
        if pick // 4 != c:
            out[m] = pick // 4
            covered[pick // 4] = True
            m += 1
        st = pick
    return m, st


@njit(cache=True)
def _ahead(c, h, cols, n):
    r = c // cols
    col = c - r * cols
    if h == 0:
        return c - cols if r > 0 else -1
    if h == 2:
        return c + cols if c + cols < n else -1
    if h == 1:
        return c + 1 if col < cols - 1 else -1
    return c - 1 if col > 0 else -1


def local_matrix(flat: np.ndarray, cols: int, entries: np.ndarray, exits: np.ndarray, start: int, turn: tuple,
                 K: int) -> tuple:
    """The local cost matrix of oriented ranks (or pieces) with first / last states ``entries`` / ``exits``
    (4 x cell + heading) on the flat map ``flat``: each one's ``K`` nearest successors by one bounded search
    (:func:`_near_entries`), with the exit cells (and ``start``, the row before any rank) and entry cells the
    kernels' estimates beyond the list need; ``turn`` = :func:`turns_of`'s pair. Its place in the kernels'
    arguments is the one :func:`no_local` fills for the dense matrix."""
    succ, scost, rad = _near_entries(flat, cols, entries, exits, start, turn, int(K))
    ex = np.concatenate([exits // 4, [start]]).astype(np.int64)
    return succ, scost, rad, ex, entries // 4, int(cols), turn[0], _EST[0], _EST[1]


def no_local() -> tuple:
    """The local cost matrix's place in the kernels' arguments when the dense one is used (same types)."""
    z1, z2 = np.zeros(0, dtype=np.int64), np.zeros((1, 0), dtype=np.int64)
    return z2, z2, z1, z1, z1, 1, 1, 1, 1


def tour_cost(C: np.ndarray, tour: np.ndarray, ori: np.ndarray, sp: tuple | None = None) -> int:
    """The cost of the order ``tour`` / ``ori`` on the dense matrix ``C`` or (``C`` without columns) the local
    one ``sp`` (:func:`_near_entries`)."""
    return int(_tour_cost(C, no_local() if sp is None else sp, tour, ori))


@njit(cache=True)
def _tour_cost(C, sp, tour, ori):
    dense = C.shape[1] > 0  # the dense matrix read in place: a call of _cost passes sp's arrays (16x slower)
    R = tour.size
    S = 2 * R
    tot = (C[S, 2 * tour[0] + ori[0]] if dense else _cost(C, sp, S, 2 * tour[0] + ori[0]))
    for i in range(1, R):
        a, b = 2 * tour[i - 1] + ori[i - 1], 2 * tour[i] + ori[i]
        tot += (C[a, b] if dense else _cost(C, sp, a, b))
    return tot


@njit(cache=True)
def _nd(tour, ori, i, S):
    return S if i < 0 else 2 * tour[i] + ori[i]


@njit(cache=True)
def _push(stack, n, active, r):
    if not active[r]:
        active[r] = True
        stack[n] = r
        n += 1
    return n


@njit(cache=True)
def _reverse(tour, ori, pos, i, j):
    while i < j:
        tour[i], tour[j] = tour[j], tour[i]
        ori[i], ori[j] = 1 - ori[j], 1 - ori[i]
        pos[tour[i]] = i
        pos[tour[j]] = j
        i += 1
        j -= 1
    if i == j:
        ori[i] = 1 - ori[i]


@njit(cache=True)
def _two_opt(tour, ori, pos, stack, n, active, i, j):
    """Reverse the segment [i, j] (orientations flipped) and mark the ranks at its two new edges active."""
    R = tour.size
    for x in (i - 1, i, j, j + 1):
        if 0 <= x < R:
            n = _push(stack, n, active, tour[x])
    _reverse(tour, ori, pos, i, j)
    return n


@njit(cache=True)
def _local_search(C, sp, succ, pred, tour, ori, pos, active, stack, n):
    """Improve the order until no move around an active rank helps (don't-look bits): 2-opt with the rank
    at either end of the reversed segment (a reversed segment has its orientations flipped; C is symmetric
    under reversal) and or-opt of the 1-3 ranks starting there, moved elsewhere either way round; moves are
    looked up in candidate lists (``succ``: cheapest successors, ``pred``: cheapest predecessors; -1: none).
    Costs come from the dense matrix ``C`` or, when it has no columns, from the local one ``sp``. Returns the
    cost saved (the moves are made in place; or-opt shifts only the ranks between a segment's two places)."""
    dense = C.shape[1] > 0  # the dense matrix read in place (see _tour_cost)
    R = tour.size
    S = 2 * R
    K = succ.shape[1]
    seg_t = np.empty(3, tour.dtype)
    seg_o = np.empty(3, ori.dtype)
    gain = 0
    while n > 0:
        n -= 1
        r = stack[n]
        active[r] = False
        i = pos[r]
        done = False
        # 2-opt, segment [i, j]: new edge node(i-1) -> rev(t_j)
        pa = _nd(tour, ori, i - 1, S)
        for q in range(K):
            c = succ[pa, q]
            if c < 0 or c >= 2 * R:
                continue
            j = pos[c // 2]
            if j < i or (c % 2) != 1 - ori[j]:
                continue
            old = (C[pa, 2 * tour[i] + ori[i]] if dense else _cost(C, sp, pa, 2 * tour[i] + ori[i]))
            new = (C[pa, c] if dense else _cost(C, sp, pa, c))
            if j + 1 < R:
                nx = 2 * tour[j + 1] + ori[j + 1]
                old += (C[2 * tour[j] + ori[j], nx] if dense else _cost(C, sp, 2 * tour[j] + ori[j], nx))
                new += (C[2 * tour[i] + 1 - ori[i], nx] if dense else _cost(C, sp, 2 * tour[i] + 1 - ori[i], nx))
            if new < old:
                gain += old - new
                n = _two_opt(tour, ori, pos, stack, n, active, i, j)
                done = True
                break
        if done:
            continue
        # 2-opt, segment [a, i]: new edge rev(t_a) -> node(i+1)
        if i + 1 < R:
            nx = 2 * tour[i + 1] + ori[i + 1]
            for q in range(K):
                p = pred[nx, q]
                if p == S or p < 0:
                    continue
                a = pos[p // 2]
                if a > i or (p % 2) != 1 - ori[a]:
                    continue
                pa = _nd(tour, ori, a - 1, S)
                ta, ti = 2 * tour[a] + ori[a], 2 * tour[i] + ori[i]
                old = (C[pa, ta] if dense else _cost(C, sp, pa, ta)) + (C[ti, nx] if dense else _cost(C, sp, ti, nx))
                new = C[pa, ti ^ 1] if dense else _cost(C, sp, pa, ti ^ 1)
                new += C[p, nx] if dense else _cost(C, sp, p, nx)
                if new < old:
                    gain += old - new
                    n = _two_opt(tour, ori, pos, stack, n, active, a, i)
                    done = True
                    break
        if done:
            continue
        # or-opt: segment [i, i+L) inserted after a node that is a near predecessor of its first node
        for L in range(1, 4):
            if i + L > R:
                break
            pa = _nd(tour, ori, i - 1, S)
            f = 2 * tour[i] + ori[i]
            last = 2 * tour[i + L - 1] + ori[i + L - 1]
            rem = (C[pa, f] if dense else _cost(C, sp, pa, f))
            if i + L < R:
                nx = 2 * tour[i + L] + ori[i + L]
                rem += C[last, nx] if dense else _cost(C, sp, last, nx)
                rem -= C[pa, nx] if dense else _cost(C, sp, pa, nx)
            best = 0
            bj = -2
            brev = False
            for side in range(2):
                g = f if side == 0 else last ^ 1
                e = last if side == 0 else f ^ 1
                for q in range(K):
                    a = pred[g, q]
                    if a < 0:
                        continue
                    if a == S:
                        j = -1
                    else:
                        j = pos[a // 2]
                        if (a % 2) != ori[j]:
                            continue
                    if j >= i - 1 and j < i + L:
                        continue
                    if j + 1 < R:
                        b = 2 * tour[j + 1] + ori[j + 1]
                        add = (C[a, g] if dense else _cost(C, sp, a, g)) + (C[e, b] if dense else _cost(C, sp, e, b))
                        add -= C[a, b] if dense else _cost(C, sp, a, b)
                    else:
                        add = (C[a, g] if dense else _cost(C, sp, a, g))
                    if add - rem < best:
                        best = add - rem
                        bj = j
                        brev = side == 1
            if bj != -2:
                gain -= best
                for x in (i - 1, i, i + L - 1, i + L, bj, bj + 1):
                    if 0 <= x < R:
                        n = _push(stack, n, active, tour[x])
                # the segment moved in place: the ranks between its old and new places shift by L
                for y in range(L):
                    seg_t[y] = tour[i + L - 1 - y] if brev else tour[i + y]
                    seg_o[y] = 1 - ori[i + L - 1 - y] if brev else ori[i + y]
                if bj >= i + L:  # to the right: [i + L, bj] moves left by L, the segment ends at bj
                    lo, hi = i, bj + 1
                    for x in range(i, bj - L + 1):
                        tour[x] = tour[x + L]
                        ori[x] = ori[x + L]
                    for y in range(L):
                        tour[bj - L + 1 + y] = seg_t[y]
                        ori[bj - L + 1 + y] = seg_o[y]
                else:  # to the left (bj < i - 1): [bj + 1, i) moves right by L, the segment starts at bj + 1
                    lo, hi = bj + 1, i + L
                    for x in range(i + L - 1, bj + L, -1):
                        tour[x] = tour[x - L]
                        ori[x] = ori[x - L]
                    for y in range(L):
                        tour[bj + 1 + y] = seg_t[y]
                        ori[bj + 1 + y] = seg_o[y]
                for x in range(lo, hi):
                    pos[tour[x]] = x
                break
    return gain


@njit(cache=True)
def _argsort_head(a, K):
    """``np.argsort(a)[:K]`` exactly as numba computes it (its quicksort: median-of-three partitions, stashed
    pivot, insertion sort below 15 items, the larger side pushed), except that partitions lying wholly at or
    past position ``K`` are left unsorted. A partition is only ever permuted within its own range, so the
    first ``K`` positions, ties included, come out as the full sort leaves them, for O(n + K log K) work
    instead of O(n log n)."""
    n = a.size
    R = np.arange(n)
    if n < 2:
        return R[:K].copy()
    st_lo = np.empty(128, dtype=np.int64)
    st_hi = np.empty(128, dtype=np.int64)
    st_lo[0], st_hi[0] = 0, n - 1
    s = 1
    while s > 0:
        s -= 1
        low, high = st_lo[s], st_hi[s]
        while high - low >= 15 and low < K:
            mid = (low + high) >> 1  # numba's partition, step for step
            if a[R[mid]] < a[R[low]]:
                R[low], R[mid] = R[mid], R[low]
            if a[R[high]] < a[R[mid]]:
                R[high], R[mid] = R[mid], R[high]
            if a[R[mid]] < a[R[low]]:
                R[low], R[mid] = R[mid], R[low]
            pivot = a[R[mid]]
            R[high], R[mid] = R[mid], R[high]
            i, j = low, high - 1
            while True:
                while i < high and a[R[i]] < pivot:
                    i += 1
                while j >= low and pivot < a[R[j]]:
                    j -= 1
                if i >= j:
                    break
                R[i], R[j] = R[j], R[i]
                i += 1
                j -= 1
            R[i], R[high] = R[high], R[i]
            if high - i > i - low:
                if high > i:
                    st_lo[s], st_hi[s] = i + 1, high
                    s += 1
                high = i - 1
            else:
                if i > low:
                    st_lo[s], st_hi[s] = low, i - 1
                    s += 1
                low = i + 1
        if low < K:  # numba's insertion sort of [low, high]
            for i in range(low + 1, high + 1):
                r = R[i]
                v = a[r]
                j = i
                while j > low and v < a[R[j - 1]]:
                    R[j] = R[j - 1]
                    j -= 1
                R[j] = r
    return R[:K].copy()


@njit(cache=True, nogil=True)  # nogil: the progress display runs meanwhile
def order_ranks(C, sp, n_cand, kicks, n_pool, init_t, init_o):
    """Nearest neighbour from the start (or the order ``init_t``, ``init_o`` when they are not empty), then
    iterated local search with double-bridge kicks (``kicks``: one
    row of three sorted cut points in 1..R-1 per kick; a kick is kept when it costs no more). Returns the
    tour (rank ids), orientations, and the pool: the final order (row 0), then the last ``n_pool`` - 1
    orders the search kept (no dearer than the best at the time), newest first (rows of tours and of
    orientations). Orders of about equal cost walk differently (a transit that covers part of a later rank
    trims it), so the caller walks the pool rather than trusting the cost alone. Costs: the dense matrix
    ``C``, or where it has no columns the local one ``sp`` (its lists are the candidate lists; the
    predecessors are the reversed successors of the reversed rank, as a transit reversed costs the same)."""
    dense = C.shape[1] > 0
    k = C.shape[1] if dense else sp[0].shape[0] - 1
    R = k // 2
    S = k
    tour = np.empty(R, dtype=np.int64)
    ori = np.empty(R, dtype=np.int64)
    used = np.zeros(R, dtype=np.bool_)
    cur = S
    for i in range(R if init_t.size == 0 else 0):
        best = INF * 4
        bj = -1
        if dense:
            for j in range(k):
                if not used[j // 2] and C[cur, j] < best:
                    best = C[cur, j]
                    bj = j
        else:
            for q in range(sp[0].shape[1]):  # the nearest listed rank not yet used, else the nearest estimate
                j = sp[0][cur, q]
                if j < 0:
                    break
                if not used[j // 2]:
                    bj = j
                    break
            if bj < 0:
                for j in range(k):
                    if not used[j // 2]:
                        cj = _cost(C, sp, cur, j)
                        if cj < best:
                            best = cj
                            bj = j
        tour[i] = bj // 2
        ori[i] = bj % 2
        used[bj // 2] = True
        cur = bj
    if init_t.size > 0:
        tour[:] = init_t
        ori[:] = init_o
    if dense:
        K = min(n_cand, k)
        succ = np.empty((k + 1, K), dtype=np.int64)
        for u in range(k + 1):
            succ[u] = _argsort_head(C[u], K)  # np.argsort(C[u])[:K], the same lists
        pred = np.empty((k, K), dtype=np.int64)
        CT = C.T.copy()  # contiguous columns: one argsort specialisation (a column view is another compile)
        for v in range(k):
            pred[v] = _argsort_head(CT[v], K)
    else:
        K = min(n_cand, sp[0].shape[1])
        succ = sp[0][:, :K].copy()
        pred = np.full((k, K), -1, dtype=np.int64)
        for v in range(k):
            for q in range(K):
                u = succ[v ^ 1, q]
                if u >= 0:
                    pred[v, q] = u ^ 1
    pos = np.empty(R, dtype=np.int64)
    for x in range(R):
        pos[tour[x]] = x
    active = np.ones(R, dtype=np.bool_)
    stack = np.empty(R + 8, dtype=np.int64)
    for x in range(R):
        stack[x] = tour[R - 1 - x]
    _local_search(C, sp, succ, pred, tour, ori, pos, active, stack, R)
    best = _tour_cost(C, sp, tour, ori)
    bt = tour.copy()
    bo = ori.copy()
    P = max(n_pool - 1, 1)
    pool_t = np.empty((P, R), dtype=np.int64)
    pool_o = np.empty((P, R), dtype=np.int64)
    n_kept = 0
    t = np.empty(R, dtype=np.int64)
    o = np.empty(R, dtype=np.int64)
    for it in range(kicks.shape[0]):
        if R < 8:
            break
        a, b, c = kicks[it, 0], kicks[it, 1], kicks[it, 2]
        # the double bridge bt[:a] + bt[c:] + bt[b:c] + bt[a:b], written into the spare buffers
        t[:a] = bt[:a]
        t[a : a + R - c] = bt[c:]
        t[a + R - c : a + R - b] = bt[b:c]
        t[a + R - b :] = bt[a:b]
        o[:a] = bo[:a]
        o[a : a + R - c] = bo[c:]
        o[a + R - c : a + R - b] = bo[b:c]
        o[a + R - b :] = bo[a:b]
        for x in range(R):
            pos[t[x]] = x
        n = 0
        for x in (a - 1, a, a + R - c - 1, a + R - c, a + R - b - 1, a + R - b):
            if 0 <= x < R:
                n = _push(stack, n, active, t[x])
        gain = _local_search(C, sp, succ, pred, t, o, pos, active, stack, n)
        if dense:  # the kick's three new edges, less the local search's gain (C is symmetric under reversal)
            na, nb, nc = 2 * bt[a] + bo[a], 2 * bt[b] + bo[b], 2 * bt[c] + bo[c]
            pa, pb, pc, pz = (2 * bt[a - 1] + bo[a - 1], 2 * bt[b - 1] + bo[b - 1], 2 * bt[c - 1] + bo[c - 1],
                              2 * bt[R - 1] + bo[R - 1])
            cst = best + C[pa, nc] + C[pz, nb] + C[pc, na] - C[pa, na] - C[pb, nb] - C[pc, nc] - gain
        else:
            cst = _tour_cost(C, sp, t, o)
        if n_pool > 1 and cst <= best:
            pool_t[n_kept % P] = t
            pool_o[n_kept % P] = o
            n_kept += 1
        if cst <= best:  # kept: the buffers change roles
            best = cst
            bt, t = t, bt
            bo, o = o, bo
    m = min(n_kept, P) if n_pool > 1 else 0
    out_t = np.empty((m + 1, R), dtype=np.int64)
    out_o = np.empty((m + 1, R), dtype=np.int64)
    out_t[0] = bt
    out_o[0] = bo
    for x in range(m):
        out_t[x + 1] = pool_t[(n_kept - 1 - x) % P]
        out_o[x + 1] = pool_o[(n_kept - 1 - x) % P]
    return bt, bo, out_t, out_o


_DIR_OF_AXIS = ((2, 0), (1, 3))  # axis 0 (vertical): forward S, reversed N; axis 1: forward E, reversed W


def _oriented(ptr, cells, axes, r, o):
    cs = cells[ptr[r] : ptr[r + 1]]
    return (cs if o == 0 else cs[::-1]), _DIR_OF_AXIS[axes[r]][o]


def plan_tour(reach: np.ndarray, start: int, turn, variant: tuple[int, int, str], iters: int, n_pool: int = 1,
              todo: np.ndarray | None = None, local: int = 0,
              guide: np.ndarray | None = None, pre: tuple | None = None, force: np.ndarray | None = None) -> RankOrder:
    """Labels, ranks, cost matrix ``C`` and the rank order of one variant, ``(noise, seed, side)`` of
    :func:`rank_labels` (``rank_tour.rank_variant``; see :func:`reorder`). ``pre``: the
    variant's (ptr, cells, axes, min ranks, C) from :func:`shared_matrices` (dense, all of ``reach``). ``todo``:
    the cells to cut into ranks (default: all of ``reach``; the transits may use every cell of it).
    ``local`` > 0: instead of the dense matrix (one field per rank over the whole map: quadratic), the local
    one, each rank's ``local`` nearest successors (:func:`_near_entries`; the order's ``C`` is then None
    and its ``sp`` holds it). ``guide``: a coverage path (flat cells) whose order the local search starts
    from instead of nearest neighbour (:func:`guided_order`): on a local matrix, nearest neighbour strands
    ranks and comes back for them along transits the matrix does not list. ``force``: lane axes fixed
    beforehand (:func:`rank_labels`; ignored with ``pre``)."""
    turn = turns_of(turn)
    noise, seed, side = variant
    rows, cols = reach.shape
    if pre is not None:  # labels, ranks and dense matrix made already (:func:`shared_matrices`)
        ptr, cells, axes, n_ranks, C = pre
        R = axes.size
    else:
        lab, n_ranks = rank_labels(reach if todo is None else todo, noise=noise, seed=seed, side=side, force=force)
        ptr, cells, axes = ranks_of(lab)
        R = axes.size
        entries, exits = _rank_ends(ptr, cells, axes)
    flat = np.ascontiguousarray(reach.reshape(-1))
    sp = None
    if pre is None and local > 0 and R:
        sp = local_matrix(flat, cols, entries, exits, start, turn, local)
        C = None
    elif pre is None:
        C = _cost_matrix(flat, cols, entries, exits, start, turn) if R else np.zeros((1, 0), np.int64)
    tour, ori = np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    if guide is not None and R:
        tour, ori = guided_order(ptr, cells, guide, reach.size)
    return reorder(RankOrder(ptr, cells, axes, tour, ori, n_ranks, C, sp), iters, n_pool, seed)


def _rank_ends(ptr: np.ndarray, cells: np.ndarray, axes: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """First and last state (4 x cell + heading) of each oriented rank 2 r + o (as :func:`_oriented` walks it:
    forward from its first cell with ``_DIR_OF_AXIS[axis][0]``, reversed from its last with ``[1]``)."""
    R = axes.size
    head_cell, tail_cell = cells[ptr[:-1]], cells[ptr[1:] - 1]
    fwd = np.where(axes == 0, _DIR_OF_AXIS[0][0], _DIR_OF_AXIS[1][0])
    rev = np.where(axes == 0, _DIR_OF_AXIS[0][1], _DIR_OF_AXIS[1][1])
    entries = np.empty(2 * R, dtype=np.int64)
    exits = np.empty(2 * R, dtype=np.int64)
    entries[0::2], exits[0::2] = 4 * head_cell + fwd, 4 * tail_cell + fwd
    entries[1::2], exits[1::2] = 4 * tail_cell + rev, 4 * head_cell + rev
    return entries, exits


def shared_matrices(reach: np.ndarray, start: int, turn, variants: list) -> list[tuple]:
    """The ranks and dense cost matrices of several labellings (``variants``: (noise, seed, side) each), with
    one field per distinct rank entry state: a field depends only on its target, and labellings share most
    ranks (the first four of the benchmark's small maps need 25-52 % distinct fields). The same matrices as
    :func:`plan_tour` makes one by one; returns its ``pre`` argument per variant. A variant may carry a fourth
    entry, its ``force`` (:func:`rank_labels`; None: none)."""
    flat = np.ascontiguousarray(reach.reshape(-1))
    parts = []
    for noise, seed, side, *force in variants:
        lab, n_ranks = rank_labels(reach, noise=noise, seed=seed, side=side, force=force[0] if force else None)
        ptr, cells, axes = ranks_of(lab)
        parts.append((ptr, cells, axes, n_ranks, *_rank_ends(ptr, cells, axes)))
    u_en = np.unique(np.concatenate([p[4] for p in parts]))
    u_ex = np.unique(np.concatenate([p[5] for p in parts]))
    table = _cost_table(flat, reach.shape[1], u_en, u_ex, start, turns_of(turn)) if u_en.size else None
    out = []
    for ptr, cells, axes, n_ranks, en, ex in parts:
        R = axes.size
        if R == 0:
            out.append((ptr, cells, axes, n_ranks, np.zeros((1, 0), np.int64)))
            continue
        rows = np.append(np.searchsorted(u_ex, ex), u_ex.size)
        C = np.ascontiguousarray(table[np.ix_(rows, np.searchsorted(u_en, en))])
        for r in range(R):  # the same rank's two orientations are unreachable from each other
            C[2 * r : 2 * r + 2, 2 * r : 2 * r + 2] = INF
        out.append((ptr, cells, axes, n_ranks, C))
    return out


def guided_order(ptr: np.ndarray, cells: np.ndarray, guide: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Ranks in the order a coverage path ``guide`` (flat cells; it covers every rank) first enters them, each
    oriented away from the end it is entered nearer to (a global order with the local search left to
    straighten it)."""
    first = np.full(n, np.iinfo(np.int64).max, dtype=np.int64)
    cs_u, idx = np.unique(np.asarray(guide, dtype=np.int64), return_index=True)
    first[cs_u] = idx
    t_cell = first[cells]
    rank_of = np.repeat(np.arange(ptr.size - 1), np.diff(ptr))
    when = np.minimum.reduceat(t_cell, ptr[:-1])  # each rank's first visit
    at = np.flatnonzero(t_cell == np.repeat(when, np.diff(ptr)))  # the cell visited then
    first_pos = np.full(ptr.size - 1, -1, dtype=np.int64)
    first_pos[rank_of[at[::-1]]] = at[::-1] - ptr[:-1][rank_of[at[::-1]]]
    length = np.diff(ptr)
    ori = (2 * first_pos >= length).astype(np.int64)  # entered in its far half: swept the other way
    return np.argsort(when, kind="stable").astype(np.int64), ori[np.argsort(when, kind="stable")]


def _kicks(R: int, n: int, seed: int, span: int = 0) -> np.ndarray:
    """``n`` double-bridge kicks: rows of three distinct sorted cut points in 1..R-1 (with ``span`` > 0, all
    three within ``span`` places: on a local cost matrix a kick that joins far ranks is all estimates)."""
    rng = np.random.default_rng(seed)
    out = np.zeros((0, 3), dtype=np.int64)
    while out.shape[0] < n:
        m = 2 * (n - out.shape[0]) + 8
        if span > 0:
            k = rng.integers(1, max(2, R - span), size=(m, 1)) + rng.integers(0, span, size=(m, 3))
            k = np.minimum(k, R - 1)
        else:
            k = rng.integers(1, R, size=(m, 3))
        k.sort(axis=1)
        k = k[(k[:, 0] < k[:, 1]) & (k[:, 1] < k[:, 2])]
        out = np.concatenate([out, k])
    return out[:n]


def reorder(plan: RankOrder, iters: int, n_pool: int = 1, seed: int = 0) -> RankOrder:
    """``plan`` with its ranks (re)ordered by ``iters`` kicks of iterated local search, from its current order
    (nearest neighbour when it has none), on its dense matrix ``C`` or, where that is None or has no columns,
    its local one ``sp``; the new order's ``pool`` holds the final order and the last ``n_pool`` - 1 orders the
    search kept (:func:`order_ranks`). A new :class:`RankOrder` (``plan`` is left as it was)."""
    R = plan.ranks
    if R == 0:
        return replace(plan, pool=(plan.tour[None], plan.ori[None]))
    sp = no_local() if plan.sp is None else plan.sp
    C = np.zeros((1, 0), np.int64) if plan.C is None else plan.C
    local = C.shape[1] == 0
    # at most KICKS_PER_RANK kicks per rank: the orders of a few ranks are searched out long before 10000 kicks
    # (a 105-cell map spent 4 s in 17 such searches, 1 s + 1 s per 10k cells being its budget)
    iters = min(int(iters), KICKS_PER_RANK * R)
    kicks = _kicks(R, iters if R >= 8 else 0, seed, _LOCAL_SPAN if local else 0)
    tour, ori, pool_t, pool_o = order_ranks(C, sp, 10, kicks, int(n_pool), plan.tour, plan.ori)
    return replace(plan, tour=tour, ori=ori, pool=(pool_t, pool_o))


def walk(reach: np.ndarray, start: int, plan: RankOrder, turn,
         field_to: Callable[[int], np.ndarray] | None = None,
         covered0: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The coverage walk of a rank order: for each oriented rank, its uncovered span (skipped when none is
    left) reached along the field of its first state, then swept. ``field_to(state)`` gives that field
    (default: Dial's buckets here; ``field="global"`` passes full BMC solves). Returns the flat cells of the
    path, the targets (first cell of each swept span) and the path's length after each sweep. ``covered0``:
    flat cells covered before ``start`` (a plan that hands over to this walk)."""
    rows, cols = reach.shape
    flat = np.ascontiguousarray(reach.reshape(-1))
    n = flat.size
    turn = turns_of(turn)
    covered = np.zeros(n, dtype=bool) if covered0 is None else covered0.astype(bool).copy()
    covered[start] = True
    default_field = field_to is None
    if default_field:  # the same walk in one compiled call (:func:`_walk_order`)
        path, targets, stops, ok = _walk_order(flat, cols, plan.ptr, plan.cells, plan.axes,
                                               np.ascontiguousarray(plan.tour, dtype=np.int64),
                                               np.ascontiguousarray(plan.ori, dtype=np.int64), int(start), turn,
                                               covered)
        if not ok:
            raise RuntimeError("rank tour: a transit found no parent (field and map disagree)")
        return path, targets, stops
    path = [np.array([start], dtype=np.int64)]
    targets, stops = [], []
    n_path = 1
    buf = np.empty(4 * n + 4, dtype=np.int64)
    state = -1
    for r, o in zip(plan.tour, plan.ori, strict=True):
        cs, h = _oriented(plan.ptr, plan.cells, plan.axes, int(r), int(o))
        un = np.flatnonzero(~covered[cs])
        if un.size == 0:
            continue
        cs = cs[un[0] : un[-1] + 1]
        d = field_to(4 * int(cs[0]) + h)
        if state < 0:  # the start: the heading it is cheapest to leave with
            state = 4 * start + int(np.argmin(d[4 * start : 4 * start + 4]))
        m, state = _follow(flat, cols, d, state, turn, covered, buf)
        if m < 0:
            raise RuntimeError("rank tour: a transit found no parent (field and map disagree)")
        path.append(buf[:m].copy())
        targets.append(int(cs[0]))
        path.append(cs[1:])
        covered[cs] = True
        state = 4 * int(cs[-1]) + h
        n_path += m + cs.size - 1
        stops.append(n_path)
    return np.concatenate(path), np.asarray(targets, dtype=np.int64), np.asarray(stops, dtype=np.int64)


@njit(cache=True)
def _walk_order(flat, cols, ptr, cells, axes, tour, ori, start, turn, covered):
    """:func:`walk` with the default field (Dial's buckets, stopped where the transit starts), in one call:
    ``covered`` (flat, the start's cell set) is updated in place. Returns the path, the targets, the path's
    length after each sweep and False where a transit found no parent (then the rest is undefined)."""
    n = flat.size
    dist, head, nxt, qv = _buffers(n, turn)
    buf = np.empty(4 * n + 4, dtype=np.int64)
    path = np.empty(2 * n + 16, dtype=np.int64)
    targets = np.empty(tour.size, dtype=np.int64)
    stops = np.empty(tour.size, dtype=np.int64)
    path[0] = start
    n_path, n_t, state = 1, 0, -1
    for x in range(tour.size):
        r, o = tour[x], ori[x]
        lo, L = ptr[r], ptr[r + 1] - ptr[r]
        h = (2 if o == 0 else 0) if axes[r] == 0 else (1 if o == 0 else 3)  # _DIR_OF_AXIS
        first, last = -1, -1  # the uncovered span along the rank as walked
        for q in range(L):
            if not covered[cells[lo + q] if o == 0 else cells[lo + L - 1 - q]]:
                if first < 0:
                    first = q
                last = q
        if first < 0:
            continue
        c0 = cells[lo + first] if o == 0 else cells[lo + L - 1 - first]
        d = _field(flat, cols, 4 * c0 + h, turn, dist, head, nxt, qv, state)
        if state < 0:  # the start: the heading it is cheapest to leave with (the first least)
            state = 4 * start
            for k in range(1, 4):
                if d[4 * start + k] < d[state]:
                    state = 4 * start + k
        m, state = _follow(flat, cols, d, state, turn, covered, buf)
        if m < 0:
            return path[:n_path], targets[:n_t], stops[:n_t], False
        path = _grow(path, n_path, m + last - first)  # room for the transit and the span
        path[n_path : n_path + m] = buf[:m]
        n_path += m
        for q in range(first, last + 1):
            c = cells[lo + q] if o == 0 else cells[lo + L - 1 - q]
            if q > first:
                path[n_path] = c
                n_path += 1
            covered[c] = True
        targets[n_t] = c0
        state = 4 * (cells[lo + last] if o == 0 else cells[lo + L - 1 - last]) + h
        stops[n_t] = n_path
        n_t += 1
    return path[:n_path].copy(), targets[:n_t].copy(), stops[:n_t].copy(), True
