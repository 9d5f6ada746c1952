"""Re-ordering a finished coverage plan's pieces: the kept path cut into *coverage pieces* (maximal runs of
positions that enter new cells) and the transits between them; the pieces re-ordered and re-oriented (each may
be walked reversed: the same cells, the same turns inside) to cut the transits' time.

That is an asymmetric travelling-salesman path over the oriented pieces, open at its end, the first piece (it
holds the start) fixed: a join costs the turn-priced shortest transit from one piece's end state (cell,
heading) to the next one's first state in the (cell, heading) graph of the rank tours (a move 1, a quarter
or half turn by its angle: :func:`.sweeps.transit_turns`), which may pass any reachable cell. The costs are the
rank tours' matrices: on small maps the dense one (:func:`._tour_kernels._cost_matrix`, one field per oriented
piece), else the local one (:func:`._tour_kernels._near_entries`: each piece end's ``K_NEAR`` nearest piece
starts by one bounded search); the order is the rank tours' iterated local search (2-opt with orientation
flips, or-opt; double-bridge kicks on the dense matrix only; :func:`._tour_kernels.order_ranks`), started from
the plan's own order. A round re-cuts the path it walked, so pieces that transits joined or trimmed are
ordered again. The new order is walked as the rank tours walk theirs (:func:`._tour_kernels._follow`: shortest
transits that prefer uncovered cells), a piece whose ends a transit already covered trimmed to its uncovered
span, or skipped. Every cell of every piece is then visited and every move is a unit move between reachable
cells, so the plan stays complete and legal by construction; the caller keeps it only where its T is less.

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

import numpy as np

from . import _tour_kernels as RT
from .metrics import PlanTime

__all__ = ["cut_pieces", "reorder_pieces", "PieceOrder", "allowance"]

# successors per piece end in the local matrix: 32 gave T 0.2-0.5 % below 16 on the 25k office and the 32k
# furnished plan, for 10-40 % more time per round; once a round with 32 gains nothing, rounds with 64 go on
# (the 25k office: 0.808 -> 0.802 x greedy's T in 12 more rounds; the 32k furnished plan 0.786 -> 0.786)
K_NEAR, K_WIDE = 32, 64
# no kicks on the local matrix: they are accepted on its estimates, and walked they came out dearer (the 25k
# office: 40 kicks per piece 0.842 -> 0.842 x greedy's T in 5.7 s, local search alone 0.842 -> 0.833 in 0.4 s);
# a re-cut and a new local search per round gains more (8 rounds: 0.808). On the dense matrix (small maps) the
# costs are exact and kicks pay: 10 per piece took the dense floor plan's rank tour 0.809 -> 0.798 in 4 rounds
# (local search alone: 0.800), the small-room plan 0.828 -> 0.818 (0.824); 20-200 per piece gained no more
KICKS_DENSE = 10
# the dense matrix up to this many reachable cells (one field per oriented piece over the whole map), where the
# allowance holds DENSE_ROUNDS of its rounds: on the dense floor plan 1 / 2 / 3 dense rounds gave 0.803 / 0.801 /
# 0.799 x greedy's T (0.07 s each), the local rounds 0.800 in 0.05 s in all; on the small-room plan 0.826 /
# 0.824 / 0.823 against 0.824
DENSE_MAX, DENSE_ROUNDS = 15_000, 3
# counted work [us]: a round's cutting, walk and local matrix of K successors 3 + 0.09 K us per reachable cell
# (K = 32: 4.7-4.8 measured on the 25k office and the 32k furnished plan, K = 64: 7.1-8.9, process time at
# load 1.5); the dense matrix and the kicks as the rank tours count theirs (rank_tour._US_FIELD_CELL, _US_KICK,
# _US_KICK_RANK; a dense round measured 0.07 s against 0.10 s counted on the dense floor plan). The rounds may
# take half of what the planning budget leaves after the plans made before them (70 % was tried: the 25k-203k
# offices gained 0.000-0.001 x greedy's T and the 203k office planned in 18.0 s of its 21.3 s budget instead of
# 11.6 s), and at least 15 % of the budget: the rank tours count work up to the whole budget on the small
# cluttered maps, where their counted work is about 1.5-2x the clock (the dense floor plan: planned in 0.84-1.08 s
# of its 1.26 s budget at load 0.7-1.9 with nothing left counted; 30 % bought it 3 dense rounds and 1.31 s)
US_ROUND_CELL, US_ROUND_CELL_K = 3.0, 0.09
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
    from .sweeps import US_BUDGET, US_PER_CELL

    budget = US_BUDGET + US_PER_CELL * n_reach
    return max(_BUDGET_SHARE * (budget - spent), _BUDGET_FLOOR * budget)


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
    new[np.unique(p, return_index=True)[1]] = True
    idx = np.flatnonzero(new)
    starts = np.flatnonzero(np.diff(idx, prepend=-2) != 1)
    ptr = np.append(starts, idx.size).astype(np.int64)
    return ptr, p[idx]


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

    def __init__(self, reach2: np.ndarray, path_f: np.ndarray, turn: tuple[int, int]) -> None:
        self.reach2 = reach2
        self.flat = np.ascontiguousarray(reach2.reshape(-1))
        self.cols = reach2.shape[1]
        self.turn = RT.turns_of(turn)
        self.path = np.asarray(path_f, dtype=np.int64)
        self.ptr, self.cells = cut_pieces(self.path)
        p, cols = self.path, self.cols
        # the heading each piece is entered with on the path (the transit's last move): a one-cell piece keeps it
        first = self.ptr[:-1]
        pos = np.unique(p, return_index=True)
        at = np.searchsorted(pos[0], self.cells[first])
        i0 = pos[1][at]
        self.h_in = _dirs(np.where(i0 > 0, p[i0] - p[np.maximum(i0 - 1, 0)], 1), cols)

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

    def order(self, K: int, kicks: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """The pieces after the first re-ordered: their ids (1..) and orientations, by iterated local search
        with ``kicks`` double-bridge kicks from the path's own order, on the rank tours' local matrix (``K``
        successors each) or, ``K = 0``, on the dense one (one field per oriented piece over the whole map)."""
        P = self.n_pieces - 1
        if P < 2:
            return np.arange(1, P + 1, dtype=np.int64), np.zeros(P, dtype=np.int64)
        entries, exits = self.ends()
        c0 = self.cells[self.ptr[0]: self.ptr[1]]
        start = int(c0[-1])  # the first piece's end (any heading: the search's start row)
        if K > 0:
            sp = RT.local_matrix(self.flat, self.cols, entries, exits, start, self.turn, K)
            C = np.zeros((1, 0), np.int64)
        else:
            sp, C = RT.no_local(), RT._cost_matrix(self.flat, self.cols, entries, exits, start, self.turn)
        kk = RT._kicks(P, kicks if P >= 8 else 0, seed, RT._LOCAL_SPAN if K > 0 else 0)
        t0, o0 = np.arange(P, dtype=np.int64), np.zeros(P, dtype=np.int64)
        tour, ori, _, _ = RT.order_ranks(C, sp, 10, kk, 1, t0, o0)
        return tour + 1, ori

    def work(self, K: int, kicks: int) -> float:
        """The counted work [us] of one round (:meth:`order` with ``K`` and ``kicks``, :meth:`walk`), as the rank
        tours count theirs."""
        n, P = int(self.flat.sum()), self.n_pieces - 1
        w = (US_ROUND_CELL + US_ROUND_CELL_K * K) * n
        if K == 0:  # the dense matrix
            w += 2 * P * n * _US_FIELD_CELL + kicks * (_US_KICK + _US_KICK_PIECE * P)
        return w

    def walk(self, tour: np.ndarray, ori: np.ndarray, field_to: Callable[[int], np.ndarray] | None = None
             ) -> np.ndarray:
        """The path of an order: the first piece, then each piece's uncovered span (skipped when none is left)
        reached by a shortest transit (preferring uncovered cells) and walked. ``field_to(state)``: the
        transit field to ``state`` (default: Dial's buckets, stopped where the walk starts; ``field="global"``
        passes full BMC solves on the same state graph, which walk the same path)."""
        flat, cols, turn = self.flat, self.cols, self.turn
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
            d = RT._field(flat, cols, target, turn, dist, head, nxt, qv, state) if field_to is None else \
                field_to(target)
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


def reorder_pieces(reach2: np.ndarray, path_f: np.ndarray, turn: tuple[int, int], objective: PlanTime,
                   rounds: int = 12, allowance: float = float("inf"), dense: bool = False, seed: int = 0,
                   field_to: Callable[[int], np.ndarray] | None = None) -> tuple[np.ndarray, dict]:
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
        (:meth:`PieceOrder.work`) stays within ``allowance``; on the local matrix a round that does not cut T
        hands over from ``K_NEAR`` successors to ``K_WIDE`` or back, and two in a row end them (on the dense
        matrix one does).
    dense : bool
        The dense matrix with ``KICKS_DENSE`` kicks per piece (small maps) where ``allowance`` holds
        ``DENSE_ROUNDS`` of its rounds, else the local one (``K_NEAR`` successors) and local search alone.
    seed : int
        Seed of the kicks.
    field_to : callable, optional
        The transits' fields (:meth:`PieceOrder.walk`).

    Returns
    -------
    path, info
        The path and ``{"pieces": ..., "rounds": rounds kept, "work": counted us, "dense": the dense matrix
        used, "before": T, "after": T}``.

    Examples
    --------
    >>> import numpy as np
    >>> from biasedmin.coverage.metrics import PlanTime
    >>> from biasedmin.coverage.reorder import reorder_pieces
    >>> reach = np.ones((3, 4), bool)
    >>> path = np.array([0, 1, 2, 3, 7, 6, 5, 4, 8, 9, 10, 11])
    >>> out, info = reorder_pieces(reach, path, (3, 6), PlanTime(4, 0.3, 0.3, 0.52))
    >>> out.tolist() == path.tolist(), info["pieces"]  # one piece: nothing to reorder
    (True, 1)
    """
    best = np.asarray(path_f, dtype=np.int64)
    key = objective.key(best)
    info = {"before": key[0], "pieces": 0, "rounds": 0, "work": 0.0}
    # on the local matrix the lists take turns: a round that gains nothing hands over to the other list, two in a
    # row end the rounds (on the dense matrix one does)
    po = PieceOrder(reach2, best, turn)
    if dense and DENSE_ROUNDS * po.work(0, KICKS_DENSE * (po.n_pieces - 1)) > allowance:
        dense = False  # a round or two on the dense matrix gain less than the local rounds the same work buys
    info["dense"] = bool(dense)
    ks = [0] if dense else [K_NEAR, K_WIDE]
    fails = 0
    for r in range(rounds):
        po = PieceOrder(reach2, best, turn) if po is None else po  # the same pieces after a round that failed
        if r == 0:
            info["pieces"] = po.n_pieces
        kicks = KICKS_DENSE * (po.n_pieces - 1) if dense else 0
        w = po.work(ks[0], kicks)
        if po.n_pieces < 3 or info["work"] + w > allowance:
            break
        info["work"] += w
        tour, ori = po.order(ks[0], kicks, seed + r)
        cand = po.walk(tour, ori, field_to)
        ck = objective.key(cand)
        if not objective.less(ck, key):
            fails += 1
            if fails == len(ks):
                break
            ks = ks[1:] + ks[:1]
            continue
        best, key, fails, po = cand, ck, 0, None
        info["rounds"] += 1
    info["after"] = key[0]
    return best, info
