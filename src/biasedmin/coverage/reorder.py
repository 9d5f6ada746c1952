"""Re-ordering a finished coverage plan's pieces: the kept path cut into *coverage pieces* (maximal runs of
positions that enter new cells) and the transits between them; the pieces re-ordered and re-oriented (each may
be walked reversed: the same cells, the same turns inside) to cut the transits' time.

That is an asymmetric travelling-salesman path over the oriented pieces, open at its end, the first piece (it
holds the start) fixed: a join costs the turn-priced shortest transit from one piece's end state (cell,
heading) to the next one's first state in the (cell, heading) graph of the rank tours (a move 1, a quarter
or half turn by its angle: :func:`.sweeps.transit_turns`), which may pass any reachable cell. The costs are the
rank tours' matrices: on small maps the dense one (:func:`._tour_kernels._cost_matrix`, one field per oriented
piece), else the local one (:func:`._tour_kernels._near_entries`: each piece end's 16 or 32 nearest piece starts by
one bounded search, the joins it misses estimated cheap or dear: ``K_VIEWS``, ``ESTIMATES``); the order is the rank
tours' iterated local search (2-opt with orientation flips, or-opt; double-bridge kicks on the dense matrix only;
:func:`._tour_kernels.order_ranks`), started from the plan's own order; without the dense matrix, windowed dense
rounds follow with what the local rounds leave (runs of consecutive pieces, each re-ordered with kicks on its own
matrix over a sub-map, both ends fixed: :meth:`PieceOrder.window_order`). A round re-cuts the path it walked, so
pieces that transits joined or trimmed are ordered again. The new order is walked as the rank tours walk theirs (in
one compiled call, :func:`._reorder_kernels.walk_order`, with :func:`._tour_kernels._follow`: shortest transits
that prefer uncovered cells), a piece whose ends a transit already covered trimmed to its uncovered span, or
skipped. Every cell of every piece is then visited and every move is a unit move between reachable cells, so
the plan stays complete and legal by construction; the caller keeps it only where its T is less.

Examples
--------
>>> import numpy as np
>>> from biasedmin.coverage.reorder import cut_pieces
>>> ptr, cells = cut_pieces(np.array([0, 1, 2, 1, 0, 5, 6, 5, 10]))
>>> [cells[a:b].tolist() for a, b in zip(ptr[:-1], ptr[1:])]
[[0, 1, 2], [5, 6], [10]]
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from . import _reorder_kernels as RK
from . import _tour_kernels as RT
from .metrics import PlanTime
from .tour_plan import PassInfo

__all__ = ["cut_pieces", "reorder_pieces", "PieceOrder", "ReorderInfo", "allowance"]

# the local rounds' views (session 14): a round orders the pieces on one view, (successors listed, pieces split
# at their U-turns or not, estimate of the joins the lists miss), and the views take turns round by round
# (:func:`_views`: 16 plain, 16 split, 32 plain, 32 split, each with either estimate: 8 views). A matrix of K or
# fewer successors for the same pieces as the last one is sliced from it (a search settles its first K entries in
# the same order whatever its K). An estimate (mul, add) prices a join the lists miss as the larger of the two
# searches' radii and the Manhattan distance, times mul / 4, plus add quarter turns: the rank tours' cheap (4, 1)
# and a dear (16, 4) under which the local search keeps to the joins it knows (listed costs are exact; the walk is
# the truth). Measured on the planner's kept plans within the planner's allowance (T / greedy's T, 25k / 50k /
# 101k offices, dense plan, 12k floor plan seed 0): session 13's views (32 / 64, cheap) 0.808 / 0.823 / 0.813 /
# 0.800 / 0.8875; 16 / 32 with both estimates per round 0.799 / 0.817 / 0.812 / 0.797 / 0.887; with the U-turn
# splits taking turns 0.798 / 0.811 / 0.805 / 0.792 / 0.887, one estimate per round (more rounds) 0.796 / 0.812 /
# see benchmarks/README.md "Session 14". Splitting every round instead of every other: 0.801 / 0.812 / 0.810.
K_VIEWS = (16, 32)
ESTIMATES = ((16, 4), (4, 1))
# session 13's views (lists of 32 and 64, the cheap estimate, pieces as cut); VIEWS_13: everywhere (the benchmark's
# --ablation)
K_VIEWS_13, VIEWS_13 = (32, 64), False
# where a quarter turn costs more than FINE_TURN moves (cells finer than ~0.2 m at the default figures) the views
# are session 13's: on the 0.05 m turtlebot3 map (a quarter turn: 18 moves) 16 / 32 gave 0.2723 x greedy's T,
# 16 / 32 / 64 0.2717, 32 / 64 0.2698 (session 13: 0.2698); with U-turn splits 0.2706-0.2708
FINE_TURN = 4
# the dense matrix (K = 0, small maps): its costs are exact and kicks pay: 10 per piece took the dense floor
# plan's rank tour 0.809 -> 0.798 in 4 rounds (local search alone: 0.800), the small-room plan 0.828 -> 0.818
# (0.824); 20-200 per piece gained no more. No kicks on the local matrix: they are accepted on its estimates, and
# walked they came out dearer (the 25k office: 40 kicks per piece 0.842 -> 0.842 in 5.7 s)
KICKS_DENSE = 10
# the dense matrix up to this many reachable cells (one field per oriented piece over the whole map), where the
# allowance holds DENSE_ROUNDS of its rounds: on the dense floor plan 1 / 2 / 3 dense rounds gave 0.803 / 0.801 /
# 0.799 x greedy's T (0.07 s each); on the small-room plan 0.826 / 0.824 / 0.823 against 0.824
DENSE_MAX, DENSE_ROUNDS = 15_000, 3
# counted work [us]: per reachable cell a round's cutting US_ROUND_CELL, its local matrix US_MATRIX_CELL_K per
# successor listed (none where it slices the last one), each walk and its T US_WALK_CELL; each order
# US_ORDER_PIECE per piece (process time, least of 3, on the 25k / 101k / 203k offices at load 2.5: cutting
# 0.15-0.19, matrix 0.10 (0.11-0.14 on split pieces) per successor and cell, walk 0.40-0.65 and T 0.25-1.13 (a sort:
# N log N), order 9.6-11.7 us per piece; the counts are set above the means). The dense matrix and the kicks as
# the rank tours count theirs (rank_tour._US_FIELD_CELL, _US_KICK, _US_KICK_RANK; a dense round measured 0.07 s
# against 0.10 s counted on the dense floor plan). The rounds may take half of what the planning budget leaves
# after the plans made before them (70 % was tried in session 13: the 25k-203k offices gained 0.000-0.001 x
# greedy's T and the 203k office planned in 18.0 s of its 21.3 s budget instead of 11.6 s), and at least 15 % of
# the budget: the rank tours count work up to the whole budget on the small cluttered maps, where their counted
# work is about 1.5-2x the clock
US_ROUND_CELL, US_WALK_CELL, US_ORDER_PIECE = 0.3, 1.5, 13.0
# windowed dense rounds (session 15; maps above DENSE_MAX, after the local rounds, :func:`_window_rounds`): the
# current order cut into windows of WINDOW_PIECES consecutive pieces, each re-ordered by the rank tours' iterated
# local search with WINDOW_KICKS double-bridge kicks per piece on its own matrix over a sub-map (the path's bounding
# box from the piece before the window to the piece after it, widened by WINDOW_MARGIN cells), both ends fixed: the
# last state of the piece before is the start row, the piece after is a one-cell piece that the least order has
# last (_FAR). The matrix: each piece end's WINDOW_K nearest piece starts in the sub-map, exact, the rest the dear
# estimate (K = 0: one field per oriented piece, exact everywhere: 4-5x the work, the same walks on the 50k
# office). A round orders the windows of the most transit moves per unit of work first, WINDOW_COVER of the
# round's work (on the 50k / 101k offices 30 % of the work held 54-71 % of the gain), then walks the spliced order
# once; the windows start half a window later every other pair of rounds and the pieces are split at their U-turns
# every other round. The windows take what the local rounds leave of the allowance, and the local rounds may take
# (1 - WINDOW_SHARE) of it. Measured (first reorder pass, T / greedy's T, 25k / 50k / 101k / 203k offices; today
# 0.7967 / 0.8119 / 0.8040 / 0.8087): WINDOW_SHARE 0 0.7958 / 0.8119 / 0.8040 / 0.8085 (never higher on 8 maps
# above DENSE_MAX), 0.2 0.7962 / 0.8108 / 0.8044 / 0.8088, 0.3 0.7973 / 0.8103 / 0.8050 / 0.8098; at twice the
# allowance the local rounds alone 0.8102 / 0.8015 (50k, 101k; 101k with 40 rounds), with windows at 0.3 0.8077 /
# 0.8000. See benchmarks/README.md "Session 15: windowed dense rounds"
WINDOW_PIECES, WINDOW_MARGIN, WINDOW_K, WINDOW_KICKS = 60, 2, 32, 5
WINDOW_SHARE, WINDOW_COVER = 0.0, 0.3
# the fixed end's price: out of the forced-last piece forward and into it reversed (so a join and its reversal
# still cost the same, as the local search assumes); more than any order of a window costs without it
_FAR = 1 << 52
# counted work [us] of a window's matrix per successor listed and reachable cell of its sub-map (process time on
# the 50k office at load 1.9: 0.045)
US_WINDOW_CELL_K = 0.06
US_MATRIX_CELL_K = {False: 0.11, True: 0.14}  # pieces as cut, split at their U-turns
_US_FIELD_CELL, _US_KICK, _US_KICK_PIECE = 0.1, 8.0, 0.15
_BUDGET_SHARE, _BUDGET_FLOOR = 0.5, 0.15


def allowance(n_reach: int, spent: float = 0.0) -> float:
    """The counted work [us] the rounds may take on a map of ``n_reach`` cells, ``spent`` counted already:
    half of what is left of the planning budget (1 s + 100 us per cell), at least 15 % of the budget.

    Examples
    --------
    >>> from biasedmin.coverage.reorder import allowance
    >>> allowance(10_000), allowance(10_000, spent=3e6)
    (1000000.0, 300000.0)
    """
    from .sweeps import budget_share

    return budget_share(n_reach, spent, _BUDGET_SHARE, _BUDGET_FLOOR)


def cut_pieces(path_f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The coverage pieces of a path of flat cells: ``ptr`` and ``cells`` (piece ``k`` is
    ``cells[ptr[k]:ptr[k + 1]]``, in path order), each a maximal run of consecutive positions that enter a cell
    no earlier position entered (the start is one). Every cell of the path lies in exactly one piece.

    Examples
    --------
    >>> import numpy as np
    >>> from biasedmin.coverage.reorder import cut_pieces
    >>> cut_pieces(np.array([3, 4, 3, 2]))[0].tolist()
    [0, 2, 3]
    """
    p = np.asarray(path_f, dtype=np.int64)
    new = np.zeros(p.size, dtype=bool)
    new[_first_visits(p)[1]] = True
    idx = np.flatnonzero(new)
    starts = np.flatnonzero(np.diff(idx, prepend=-2) != 1)
    ptr = np.append(starts, idx.size).astype(np.int64)
    return ptr, p[idx]


def _first_visits(p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``np.unique(p, return_index=True)`` of a path of flat cells (:func:`._reorder_kernels.first_visits`:
    one pass, no sort; numpy's where a cell is negative, which no path has)."""
    if p.size == 0 or p.min() < 0:
        return np.unique(p, return_index=True)
    return RK.first_visits(np.ascontiguousarray(p, dtype=np.int64), int(p.max()) + 1)  # one compiled layout


def _dirs(d: np.ndarray, cols: int) -> np.ndarray:
    """Headings (N, E, S, W = 0..3) of unit moves by their flat offsets ``d``."""
    return np.where(d == -cols, 0, np.where(d == 1, 1, np.where(d == cols, 2, 3))).astype(np.int64)


def _heads(cs: np.ndarray, cols: int, h_in: int) -> tuple[np.ndarray, np.ndarray]:
    """Per cell of a piece walked as ``cs``: the heading it is left with (``lv``) and arrived with (``ar``)
    inside the piece (N, E, S, W = 0..3); the first cell's arrival and a one-cell piece's headings are
    ``h_in``."""
    h = _dirs(np.diff(cs), cols)
    lv = np.append(h, h[-1] if h.size else h_in)
    ar = np.insert(h, 0, h[0] if h.size else h_in)
    return lv, ar


def _near_dense(sub: np.ndarray, cols: int, en: np.ndarray, ex: np.ndarray, s: np.ndarray, start: int,
                turn: tuple[int, int], K: int) -> np.ndarray:
    """The window's matrix as :meth:`PieceOrder.window_matrix` makes it, from the local searches
    (:func:`._tour_kernels._near_entries`: each piece end's ``K`` nearest piece starts, exact) instead of one
    field per piece: a join no search lists costs the dear estimate (``ESTIMATES[0]``), the join and its
    reversal the least of the two (a transit reversed is a transit). ``s``: the start state (none: ``start``,
    any heading), searched from as the exit of one more piece, dropped after."""
    k = en.size
    if s.size:
        en, ex = np.concatenate([en, s ^ 2, s ^ 2]), np.concatenate([ex, s, s])
    succ, scost, rad = RT._near_entries(sub, cols, en, ex, start, turn, K)
    succ, scost, rad = succ[: k + 1], scost[: k + 1], np.minimum(rad[: k + 1], RT.INF // 64)
    r1, c1 = np.divmod(np.concatenate([ex[:k] // 4, s // 4 if s.size else [start]]), cols)
    r2, c2 = np.divmod(en[:k] // 4, cols)
    man = np.abs(r1[:, None] - r2[None, :]) + np.abs(c1[:, None] - c2[None, :])
    mul, add = ESTIMATES[0]
    C = (np.maximum(rad[:, None], man) * mul) // 4 + add * turn[0]
    ok = (succ >= 0) & (succ < k)
    C[np.nonzero(ok)[0], succ[ok]] = scost[ok]
    o = np.arange(k) ^ 1
    C[:k] = np.minimum(C[:k], C[:k][o][:, o].T)  # a -> b and rev(b) -> rev(a)
    for r in range(k // 2):
        C[2 * r: 2 * r + 2, 2 * r: 2 * r + 2] = RT.INF
    return C.astype(np.int64)


class PieceOrder:
    """The pieces of a coverage path and their re-ordering (see the module's docstring).

    Parameters
    ----------
    reach2 : numpy.ndarray of bool
        The reachable cells (the transits may use any of them).
    path_f : numpy.ndarray of int
        The plan: flat cells from the start, unit moves.
    turn : (int, int)
        The transits' quarter and half turn costs in moves (:func:`.sweeps.transit_turns`).
    """

    def __init__(self, reach2: np.ndarray, path_f: np.ndarray, turn: tuple[int, int], split: bool = False) -> None:
        self.reach2 = reach2
        self.flat = np.ascontiguousarray(reach2.reshape(-1))
        self.cols = reach2.shape[1]
        self.turn = RT.turns_of(turn)
        self.path = np.asarray(path_f, dtype=np.int64)
        self.ptr, self.cells = cut_pieces(self.path)
        p, cols = self.path, self.cols
        # the heading each piece is entered with on the path (the transit's last move): a one-cell piece keeps it
        first = self.ptr[:-1]
        pos = _first_visits(p)
        at = np.searchsorted(pos[0], self.cells[first])
        i0 = pos[1][at]
        self._first = pos  # each cell's first place on the path (the windows' sub-maps)
        self.h_in = _dirs(np.where(i0 > 0, p[i0] - p[np.maximum(i0 - 1, 0)], 1), cols)
        self.split = bool(split)
        if split:
            self._split_u_turns()
        self._ends: tuple[np.ndarray, np.ndarray] | None = None  # :meth:`ends`, for the windows

    def _split_u_turns(self) -> None:
        """Each piece cut after the middle move of every U-turn inside it (a move between two opposite ones, as
        where a sweep's lane ends and the next begins): the lanes can then be joined in another order (the
        next round's cut joins those walked one after the other again). The new piece is entered with that
        middle move's heading."""
        cs, ptr = self.cells, self.ptr
        if cs.size < 4:
            return
        h = _dirs(np.diff(cs), self.cols)  # move j: cells j -> j + 1
        inside = np.ones(h.size, dtype=bool)
        inside[ptr[1:-1] - 1] = False  # no move between two pieces
        j = np.arange(1, h.size - 1)
        u = inside[j - 1] & inside[j] & inside[j + 1] & ((h[j - 1] ^ 2) == h[j + 1]) & (h[j] != h[j - 1])
        new = j[u] + 1  # the cell after the middle move starts a piece
        if new.size == 0:
            return
        starts = np.concatenate([ptr[:-1], new])
        hin = np.concatenate([self.h_in, h[new - 1]])
        order = np.argsort(starts, kind="stable")
        self.ptr = np.append(starts[order], cs.size).astype(np.int64)
        self.h_in = hin[order].astype(np.int64)

    @property
    def n_pieces(self) -> int:
        """The number of pieces (the first holds the start)."""
        return self.ptr.size - 1

    def oriented(self, k: int, o: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Piece ``k`` walked forward (``o = 0``) or reversed: cells, leaving and arrival headings."""
        cs = self.cells[self.ptr[k]: self.ptr[k + 1]]
        h = int(self.h_in[k])
        if o == 1:
            cs, h = cs[::-1], h ^ 2
        lv, ar = _heads(cs, self.cols, h)
        return cs, lv, ar

    def ends(self) -> tuple[np.ndarray, np.ndarray]:
        """First and last state (4 x cell + heading) of each oriented piece 2 (k - 1) + o, k >= 1 (as
        :meth:`oriented` gives them, for all pieces at once)."""
        a, b = self.ptr[1:-1], self.ptr[2:] - 1  # first and last cell of pieces 1..
        cs, cols = self.cells, self.cols
        one = a == b
        nxt, prv = cs[np.minimum(a + 1, b)], cs[np.maximum(b - 1, a)]
        h_first = np.where(one, self.h_in[1:], _dirs(nxt - cs[a], cols))  # forward: left with / arrived with
        h_last = np.where(one, self.h_in[1:], _dirs(cs[b] - prv, cols))
        entries = np.empty(2 * a.size, dtype=np.int64)
        exits = np.empty(2 * a.size, dtype=np.int64)
        entries[0::2], exits[0::2] = 4 * cs[a] + h_first, 4 * cs[b] + h_last
        entries[1::2], exits[1::2] = 4 * cs[b] + (h_last ^ 2), 4 * cs[a] + (h_first ^ 2)
        return entries, exits

    def matrix(self, K: int) -> tuple[np.ndarray, tuple]:
        """The cost matrix of the oriented pieces after the first: ``(C, sp)`` as the rank tours' kernels take it,
        the local one of ``K`` successors per piece end (``C`` without columns) or, ``K = 0``, the dense one (one
        field per oriented piece over the whole map). A local matrix of at most as many successors as the last
        one made is sliced from it (a search settles its first ``K`` entries in the same order whatever its
        ``K``), and :attr:`made` says whether this call searched."""
        last = getattr(self, "_matrix", None)
        if last is not None and (last[0] == K or 0 < K < last[0]):
            self.made = False
            if last[0] == K:
                return last[1], last[2]
            sp = last[2]
            succ, scost = np.ascontiguousarray(sp[0][:, :K]), np.ascontiguousarray(sp[1][:, :K])
            # the radius: the cost of the K-th entry settled, as the search of K would have stopped there
            rad = np.where(succ[:, K - 1] >= 0, scost[:, K - 1], RT.INF // 4)
            return last[1], (succ, scost, rad.astype(np.int64), *sp[3:])
        entries, exits = self.ends()
        start = int(self.cells[self.ptr[1] - 1])  # the first piece's end (any heading: the search's start row)
        if K > 0:
            C, sp = np.zeros((1, 0), np.int64), RT.local_matrix(self.flat, self.cols, entries, exits, start,
                                                                self.turn, K)
        else:
            C, sp = RT._cost_matrix(self.flat, self.cols, entries, exits, start, self.turn), RT.no_local()
        self._matrix, self.made = (K, C, sp), True
        return C, sp

    def order(self, K: int, kicks: int, seed: int = 0, estimate: tuple[int, int] = ESTIMATES[0]
              ) -> tuple[np.ndarray, np.ndarray]:
        """The pieces after the first re-ordered: their ids (1..) and orientations, by iterated local search
        with ``kicks`` double-bridge kicks from the path's own order, on :meth:`matrix` ``(K)``; ``estimate``:
        the ``(mul, add)`` of the local matrix's price of a join it does not list (see ``ESTIMATES``)."""
        P = self.n_pieces - 1
        if P < 2:
            return np.arange(1, P + 1, dtype=np.int64), np.zeros(P, dtype=np.int64)
        C, sp = self.matrix(K)
        if K > 0:
            sp = (*sp[:7], int(estimate[0]), int(estimate[1]))
        kk = RT._kicks(P, kicks if P >= 8 else 0, seed, RT._LOCAL_SPAN if K > 0 else 0)
        t0, o0 = np.arange(P, dtype=np.int64), np.zeros(P, dtype=np.int64)
        tour, ori, _, _ = RT.order_ranks(C, sp, 10, kk, 1, t0, o0)
        return tour + 1, ori

    def work(self, K: int, kicks: int, orders: int = 1, matrix: bool = True) -> float:
        """The counted work [us] of one round: :meth:`matrix` ``(K)`` (where ``matrix``: not sliced), ``orders``
        times :meth:`order` with ``kicks`` and :meth:`walk`, as the rank tours count theirs."""
        n, P = int(self.flat.sum()), self.n_pieces - 1
        w = (US_ROUND_CELL + orders * US_WALK_CELL + (US_MATRIX_CELL_K[self.split] * K if matrix else 0.0)) * n
        w += orders * US_ORDER_PIECE * P
        if K == 0:  # the dense matrix
            w += (2 * P * n * _US_FIELD_CELL if matrix else 0.0) + orders * kicks * (_US_KICK + _US_KICK_PIECE * P)
        return w

    def slices(self, K: int) -> bool:
        """Whether :meth:`matrix` ``(K)`` would reuse the last matrix made (no search)."""
        last = getattr(self, "_matrix", None)
        return last is not None and (last[0] == K or 0 < K < last[0])

    def windows(self, W: int, offset: int = 0) -> list[tuple[int, int]]:
        """The windows of a round: runs ``(lo, hi)`` of the pieces ``lo..hi-1`` (ids from 1, in path order) of
        ``W`` pieces, the first one ``offset`` pieces long (none where ``offset`` is 0), the last what is left."""
        P = self.n_pieces
        cuts = [1, *range(1 + offset % W if offset % W else 1 + W, P, W), P]
        return [(a, b) for a, b in zip(cuts[:-1], cuts[1:], strict=True) if b > a]

    def ranked_windows(self, W: int, offset: int, kicks: int) -> list[tuple[int, int, float]]:
        """The windows of a round (:meth:`windows`, three pieces or more) with their counted work
        (:meth:`window_work`, ``kicks`` per piece), the most promising first: by the path's positions in them that
        enter no new cell (their transits' moves) per unit of work."""
        out = []
        for lo, hi in self.windows(W, offset):
            if hi - lo < 3:
                continue
            a, b = self._span(lo, hi)
            w = self.window_work(lo, hi, kicks * (hi - lo))
            out.append((-(b - a - int(self.ptr[hi] - self.ptr[lo])) / w, lo, hi, w))
        return [(lo, hi, w) for _, lo, hi, w in sorted(out)]

    def _span(self, lo: int, hi: int) -> tuple[int, int]:
        """The places on the path of the last cell of the piece before window ``(lo, hi)`` and of the first cell
        of the piece after it (the path's end where none follows)."""
        cells, idx = self._first
        a = int(idx[np.searchsorted(cells, self.cells[self.ptr[lo] - 1])])
        if hi >= self.n_pieces:
            return a, self.path.size - 1
        return a, int(idx[np.searchsorted(cells, self.cells[self.ptr[hi]])])

    def _box(self, lo: int, hi: int, margin: int) -> tuple[slice, slice]:
        """The sub-map of window ``(lo, hi)``: the bounding box, widened by ``margin`` cells, of the path from
        the last cell of the piece before the window to the first cell of the piece after it (so the path's own
        transits lie inside and every join of the window's own order has a finite cost there)."""
        a, b = self._span(lo, hi)
        r, c = np.divmod(self.path[a: b + 1], self.cols)
        rows = self.reach2.shape[0]
        return (slice(max(int(r.min()) - margin, 0), min(int(r.max()) + margin + 1, rows)),
                slice(max(int(c.min()) - margin, 0), min(int(c.max()) + margin + 1, self.cols)))

    def window_matrix(self, lo: int, hi: int, K: int | None = None, margin: int = WINDOW_MARGIN
                      ) -> tuple[np.ndarray, int]:
        """The cost matrix of window ``(lo, hi)`` on its sub-map (:meth:`_box`), as :meth:`matrix` ``(0)`` gives
        it for the whole map (``K = 0``: one field per oriented piece; else each piece end's ``K`` nearest piece
        starts exact, the other joins estimated: :func:`_near_dense`; default ``WINDOW_K``). Rows and columns:
        the oriented pieces ``2 i + o`` (piece ``lo + i``); then, where a piece follows the window, that piece's
        first state as a one-cell piece whose joins out of it forward and into it reversed cost ``_FAR`` more (so
        the least order has it last, forward); the last row is the start: the last state of the piece before the
        window (piece 0 of one cell: its cell, any heading). Returns the matrix and the number of reachable cells
        of the sub-map."""
        rs, cs = self._box(lo, hi, margin)
        sub = np.ascontiguousarray(self.reach2[rs, cs]).reshape(-1)
        sc = cs.stop - cs.start

        def local(st: np.ndarray) -> np.ndarray:  # a state of the map -> the same state of the sub-map
            r, c = np.divmod(st // 4, self.cols)
            return 4 * ((r - rs.start) * sc + (c - cs.start)) + st % 4

        if self._ends is None:
            self._ends = self.ends()
        entries, exits = self._ends
        ix = np.arange(2 * (lo - 1), 2 * (hi - 1))
        en, ex = local(entries[ix]), local(exits[ix])
        end = hi < self.n_pieces
        if end:  # the piece after the window: its first state and that state turned round
            t = local(entries[2 * (hi - 1): 2 * hi - 1])
            en = np.concatenate([en, t, t ^ 2])
            ex = np.concatenate([ex, t, t ^ 2])
        k = en.size
        c0 = self.cells[self.ptr[lo] - 1]  # the last cell of the piece before the window
        if lo > 1:
            s = exits[2 * (lo - 2): 2 * lo - 3]
        elif self.ptr[1] > 1:
            s = 4 * c0 + _dirs(c0 - self.cells[self.ptr[1] - 2: self.ptr[1] - 1], self.cols)
        else:
            s = np.zeros(0, dtype=np.int64)  # a one-cell start: any heading (the matrix's own start row)
        start = int(local(np.array([4 * c0]))[0] // 4)
        K = WINDOW_K if K is None else K
        if K > 0:
            C = _near_dense(sub, sc, en, ex, local(s), start, self.turn, K)
        else:
            C = RT._cost_matrix(sub, sc, en, np.concatenate([ex, local(s)]), start, self.turn)
            C = C[: k + 1]  # row k: the last state of the piece before (or the any-heading start row)
        if end:
            C[k - 2, :] += _FAR
            C[:, k - 1] += _FAR
        return np.ascontiguousarray(C), int(sub.sum())

    def window_order(self, lo: int, hi: int, kicks: int, seed: int = 0, K: int | None = None
                     ) -> tuple[np.ndarray, np.ndarray, int]:
        """Window ``(lo, hi)`` re-ordered on :meth:`window_matrix` ``(K)`` by iterated local search with ``kicks``
        kicks from its own order: the pieces' ids and orientations, and the cost the matrix saved (0: the
        window's own order, kept)."""
        W = hi - lo
        C, _ = self.window_matrix(lo, hi, K)
        R = C.shape[1] // 2
        t0, o0 = np.arange(R, dtype=np.int64), np.zeros(R, dtype=np.int64)
        own = RT.tour_cost(C, t0, o0)
        kk = RT._kicks(R, kicks if R >= 8 else 0, seed, 0)
        tour, ori, _, _ = RT.order_ranks(C, RT.no_local(), 10, kk, 1, t0, o0)
        new = RT.tour_cost(C, tour, ori)
        if R > W and (tour[-1] != W or ori[-1] != 0):  # not the least order: the forced-last piece elsewhere
            new = own
        if new >= own:
            return np.arange(lo, hi, dtype=np.int64), np.zeros(W, dtype=np.int64), 0
        return tour[:W] + lo, ori[:W], int(own - new)

    def window_work(self, lo: int, hi: int, kicks: int, K: int | None = None, margin: int = WINDOW_MARGIN) -> float:
        """The counted work [us] of :meth:`window_order`: its matrix (the local searches, ``US_WINDOW_CELL_K`` per
        successor and reachable cell of the sub-map; ``K = 0``: one field per oriented piece over them), the kicks
        and the local search as the dense rounds count theirs."""
        K = WINDOW_K if K is None else K
        rs, cs = self._box(lo, hi, margin)
        P = hi - lo + 1
        n = int(self.reach2[rs, cs].sum())
        w = US_WINDOW_CELL_K * K * n if K > 0 else (2 * P + 1) * n * _US_FIELD_CELL
        return w + kicks * (_US_KICK + _US_KICK_PIECE * P) + US_ORDER_PIECE * P

    def walk(self, tour: np.ndarray, ori: np.ndarray, field_to: Callable[[int], np.ndarray] | None = None
             ) -> np.ndarray:
        """The path of an order: the first piece, then each piece's uncovered span (skipped when none is left)
        reached by a shortest transit (preferring uncovered cells) and walked. ``field_to(state)``: the
        transit field to ``state`` (default: Dial's buckets, stopped where the walk starts; ``field="global"``
        passes full BMC solves on the same state graph, which walk the same path)."""
        flat, cols, turn = self.flat, self.cols, self.turn
        if field_to is None:  # the same walk in one compiled call
            path, ok = RK.walk_order(flat, cols, self.ptr, self.cells, self.h_in, np.asarray(tour, dtype=np.int64),
                                     np.asarray(ori, dtype=np.int64), turn)
            if not ok:
                raise RuntimeError("piece reorder: a transit found no parent (field and map disagree)")
            return path
        n = flat.size
        dist, head, nxt, qv = RT._buffers(n, turn)
        covered = np.zeros(n, dtype=bool)
        c0 = self.cells[self.ptr[0]: self.ptr[1]]
        covered[c0] = True
        out = [c0]
        _, _, ar0 = self.oriented(0, 0)
        state = 4 * int(c0[-1]) + int(ar0[-1]) if c0.size > 1 else -1
        buf = np.empty(4 * n + 4, dtype=np.int64)
        for k, o in zip(tour.tolist(), ori.tolist(), strict=True):
            cs, lv, ar = self.oriented(k, o)
            un = np.flatnonzero(~covered[cs])
            if un.size == 0:
                continue
            j, e = int(un[0]), int(un[-1])
            target = 4 * int(cs[j]) + int(lv[j])
            d = field_to(target)
            if state < 0:  # a one-cell first piece: the start, left with the cheapest heading
                state = 4 * int(c0[0]) + int(np.argmin(d[4 * c0[0]: 4 * c0[0] + 4]))
            m, state = RT._follow(flat, cols, d, state, turn, covered, buf)
            if m < 0:
                raise RuntimeError("piece reorder: a transit found no parent (field and map disagree)")
            out.append(buf[:m].copy())
            out.append(cs[j + 1: e + 1])
            covered[cs[j: e + 1]] = True
            state = 4 * int(cs[e]) + (int(ar[e]) if e > j else int(lv[j]))
        return np.concatenate(out)


@dataclass
class ReorderInfo(PassInfo):
    """What :func:`reorder_pieces` did: a :class:`.tour_plan.PassInfo` (T before and after, counted work)
    with the attributes below.

    Attributes
    ----------
    pieces : int
        Coverage pieces of the path given.
    rounds, tried : int
        Rounds kept (each cut T) and rounds made.
    dense : bool
        The dense rounds alone, or a dense round kept after the local ones.
    windows : int
        Windowed dense rounds kept (maps above ``DENSE_MAX``; counted in ``rounds`` too).

    Examples
    --------
    >>> from biasedmin.coverage.reorder import ReorderInfo
    >>> ReorderInfo(before=10.0, after=9.5).rounds
    0
    """

    pieces: int = 0
    rounds: int = 0
    tried: int = 0
    dense: bool = False
    windows: int = 0


def reorder_pieces(reach2: np.ndarray, path_f: np.ndarray, turn: tuple[int, int], objective: PlanTime,
                   rounds: int = 12, allowance: float = float("inf"), dense: bool = False, seed: int = 0,
                   field_to: Callable[[int], np.ndarray] | None = None) -> tuple[np.ndarray, ReorderInfo]:
    """``path_f`` with its coverage pieces re-ordered where that cuts its T (else ``path_f`` itself).

    Parameters
    ----------
    reach2 : numpy.ndarray of bool
        Reachable cells.
    path_f : numpy.ndarray of int
        A complete coverage path (flat cells).
    turn : (int, int)
        Quarter and half turn costs of the transits in moves.
    objective : PlanTime
        T of a path; the result's key is never worse than ``path_f``'s.
    rounds, allowance
        At most this many re-cut-and-reorder rounds, and only while their counted work [us]
        (:meth:`PieceOrder.work`) stays within ``allowance``. On the local matrix the rounds take turns between
        views (:func:`_views`: the ``K_VIEWS`` successor lists, pieces as cut or split at their U-turns, the
        ``ESTIMATES``); as many rounds in a row that do not cut T as there are views end them (on the dense
        matrix one does).
    dense : bool
        The dense matrix with ``KICKS_DENSE`` kicks per piece (small maps) where ``allowance`` holds
        ``DENSE_ROUNDS`` of its rounds, else the local one and local search alone. Without it (big maps) the
        local rounds take at most ``1 - WINDOW_SHARE`` of ``allowance`` and windowed dense rounds
        (:func:`_window_rounds`, at most ``rounds`` of them) what is left.
    seed : int
        Seed of the kicks.
    field_to : callable, optional
        The transits' fields (:meth:`PieceOrder.walk`).

    Returns
    -------
    path, info : numpy.ndarray, ReorderInfo
        The path and what the rounds did.

    Examples
    --------
    >>> import numpy as np
    >>> from biasedmin.coverage.metrics import PlanTime
    >>> from biasedmin.coverage.reorder import reorder_pieces
    >>> reach = np.ones((3, 4), bool)
    >>> path = np.array([0, 1, 2, 3, 7, 6, 5, 4, 8, 9, 10, 11])
    >>> out, info = reorder_pieces(reach, path, (3, 6), PlanTime(4, 0.3, 0.3, 0.52))
    >>> out.tolist() == path.tolist(), info.pieces  # one piece: nothing to reorder
    (True, 1)
    """
    best = np.asarray(path_f, dtype=np.int64)
    key = objective.key(best)
    info = ReorderInfo(before=key[0], after=key[0])
    po = PieceOrder(reach2, best, turn)
    info.pieces = po.n_pieces
    # the dense rounds alone where the allowance holds DENSE_ROUNDS of them; else the local rounds, then dense
    # ones with what they leave (small maps: the local rounds end on a local optimum within a fraction of it)
    whole = dense and DENSE_ROUNDS * po.work(0, KICKS_DENSE * (po.n_pieces - 1)) <= allowance
    info.dense = bool(whole)
    phases = [True] if whole else [False, True] if dense else [False]
    state = [best, key, po, 0]  # path, key, its pieces (None: cut them again), rounds made
    # above DENSE_MAX: the local rounds within their share, then the windows with the rest
    local = allowance if dense else (1.0 - WINDOW_SHARE) * allowance
    for on_dense in phases:
        _rounds(state, reach2, turn, objective, on_dense, rounds, local, seed, field_to, info)
    if not dense:
        _window_rounds(state, reach2, turn, objective, rounds, allowance, seed, field_to, info)
    best, key, info.tried = state[0], state[1], state[3]
    info.after = key[0]
    return best, info


def _views(dense: bool, fine: bool) -> list[tuple[int, bool, tuple[int, int]]]:
    """The rounds' views in turn: (successors listed, 0 for the dense matrix; pieces split at their U-turns;
    the estimate of the joins a local matrix does not list). ``fine``: a quarter turn costs more than
    ``FINE_TURN`` moves.

    Examples
    --------
    >>> from biasedmin.coverage.reorder import _views
    >>> [(k, s) for k, s, _ in _views(False, False)][:4], len(_views(False, False)), _views(False, True)
    ([(16, False), (16, True), (32, False), (32, True)], 8, [(32, False, (4, 1)), (64, False, (4, 1))])
    """
    if dense:
        return [(0, False, ESTIMATES[0])]
    if fine or VIEWS_13:  # session 13's search: lists of 32 and 64, the cheap estimate, pieces as they are
        return [(k, False, ESTIMATES[-1]) for k in K_VIEWS_13]
    base = [(k, sp) for k in K_VIEWS for sp in (False, True)]
    m = len(base)  # every (list, split) with every estimate, the estimate changing round by round
    return [(*base[i % m], ESTIMATES[(i + i // m) % len(ESTIMATES)]) for i in range(m * len(ESTIMATES))]


def _rounds(state: list, reach2: np.ndarray, turn: tuple[int, int], objective: PlanTime, dense: bool, rounds: int,
            allowance: float, seed: int, field_to: Callable[[int], np.ndarray] | None, info: ReorderInfo) -> None:
    """Rounds on the dense matrix or on the local one's views (see :func:`reorder_pieces`) from ``state`` =
    [path, key, pieces or None, rounds made], updated in place with ``info``'s counts."""
    best, key, po, r0 = state
    views = _views(dense, turn[0] > FINE_TURN)
    fails = 0
    for r in range(r0, rounds):
        K, split, est = views[0]
        if po is None or po.split != split:  # else the same pieces as the round that failed
            po = PieceOrder(reach2, best, turn, split=split)
        kicks = KICKS_DENSE * (po.n_pieces - 1) if dense else 0
        w = po.work(K, kicks, 1, not po.slices(K))
        if po.n_pieces < 3 or info.work + w > allowance:
            break
        info.work += w
        state[3] = r + 1
        cand = po.walk(*po.order(K, kicks, seed + r, est), field_to)
        ck = objective.key(cand)
        views = views[1:] + views[:1]
        if not objective.less(ck, key):
            fails += 1
            if fails == len(views):
                break
            continue
        best, key, fails, po = cand, ck, 0, None
        info.rounds += 1
        if dense:
            info.dense = True
    state[:3] = best, key, po


def _window_rounds(state: list, reach2: np.ndarray, turn: tuple[int, int], objective: PlanTime, rounds: int,
                   allowance: float, seed: int, field_to: Callable[[int], np.ndarray] | None,
                   info: ReorderInfo) -> None:
    """Windowed dense rounds (see ``WINDOW_PIECES``) from ``state`` = [path, key, pieces or None, rounds made],
    updated in place with ``info``'s counts: each round re-cuts the path (split at its U-turns every other
    round), re-orders its windows the most promising first (:meth:`PieceOrder.ranked_windows`,
    :meth:`PieceOrder.window_order`) up to ``WINDOW_COVER`` of their work and while the allowance holds one more,
    walks the spliced order once and keeps it where T falls; two rounds in a row that do not end them."""
    best, key = state[0], state[1]
    fails = 0
    W = WINDOW_PIECES
    for r in range(rounds):
        po = PieceOrder(reach2, best, turn, split=r % 2 == 1)
        P = po.n_pieces - 1
        spent = (US_ROUND_CELL + US_WALK_CELL) * float(po.flat.sum())
        wins = po.ranked_windows(W, (r // 2) % 2 * (W // 2), WINDOW_KICKS) if P >= 3 else []
        if not wins or info.work + spent + wins[0][2] > allowance:  # not even one window: no round
            break
        tour, ori = np.arange(1, P + 1, dtype=np.int64), np.zeros(P, dtype=np.int64)
        moved = False
        total = sum(w for _, _, w in wins)
        done = 0.0
        for lo, hi, w in wins:
            if done >= WINDOW_COVER * total or info.work + spent + w > allowance:
                break
            spent += w
            done += w
            t, o, gain = po.window_order(lo, hi, WINDOW_KICKS * (hi - lo), seed + r * P + lo)
            if gain > 0:
                tour[lo - 1: hi - 1], ori[lo - 1: hi - 1] = t, o
                moved = True
        info.work += spent
        state[3] += 1
        ck = key
        if moved:
            cand = po.walk(tour, ori, field_to)
            ck = objective.key(cand)
        if not objective.less(ck, key):
            fails += 1
            if fails == 2:
                break
            continue
        best, key, fails = cand, ck, 0
        info.rounds += 1
        info.windows += 1
    state[:3] = best, key, None
