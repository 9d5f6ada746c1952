"""Region tours: the map cut into regions of about ``region_cells`` cells along the incremental plan (the
order in which it first covers them), each region's lanes ordered by the rank tours' dense local search
(a cost matrix over the region only, ``KICKS`` kicks), and the regions swept in that order. Above 5,000 cells
the rank tours order all lanes on a *local* cost matrix without kicks (the dense one is quadratic); the
regions' dense matrices cost regions x region area, linear in the map, and give its lanes the small maps'
search quality. Measured (benchmarks/README.md): on 7k-13k-cell open maps it is kept on 28 of 30 floor
plans (T 1.2 % lower on average, at most 2.4 %) and on the TurtleBot3 map (3.4 %); floor plan 100x140 seed 0
goes from 0.905 to 0.890 x greedy, overlap 6.28 -> 4.85 %. On 16k-107k cells (offices, furnished plans,
halls, arena2, Berlin, floor plans) it was at most 0.6 % better and up to 2.5 % worse than the local rank
tour: more regions, more transits between them, each region's order ending with no regard to the next.
Hence ``CoverageConfig.region_max``. With regions of twice ``region_cells`` above 15,000 cells
(:func:`region_size`) they win there too: on 20 open floor plans of 15k-36k cells (``region_max=40_000``) kept
on 15, T 1.2 % lower on average, at most 2.5 %, within 0.68 of the planning budget (session 13). Each region
tour is then polished (:meth:`RegionTour.polish`): the local rank tours' local search over the whole map (16 and
64 successors per rank), from the region order, joins each region's end to the next region's start; on 16 of
the 30 held-out open plans of 7k-13k cells that lowered T (by up to 1.3 %), on none raised it, and the overlap
fell with it on 15 of the 16 (by 0.2-1.5 points).

Also here: the lower bounds that judge a map's targets, :func:`fewest_lanes` (a quarter turn per lane but one)
and :func:`balanced_lanes` (``2 mu - 2`` quarter turns), combined with the forced revisits of
:mod:`.forced` by :func:`time_floor`.

Why not a boustrophedon cellular decomposition (Choset's BCD with a tour over its cells, measured first, at
0.3 m cells, T / greedy's T): its monotone cells are many (50-70 on the 4k-cell small-room plan and the 2.6k
dense plan) and each fixes its exit corner by its lane parity; its lanes are the maximal runs of one axis
(311 and 308-315 lanes against the rank tours' minimum partition's 265 and 276, each lane change at least pi
of rotation). Nearest neighbour over (cell, corner): 0.948-0.959 (small-room) and 0.895-0.925 (dense)
against the kept plans' 0.827 and 0.806; the same lanes ordered lane by lane by the rank tours' search:
0.887-0.890 and 0.835-0.848 (a tour over cells is one of the orders that search ranges over); per BCD cell
the axis with fewer lanes: 0.871-0.893 and 0.816-0.856; the minimum partition's lanes in the same search:
0.841 and 0.805. The fewest lanes with a good order is the better frame.

Kernels: the rank tours' (``_tour_kernels``: cost matrix, ordering, walk); the cutting into regions is numpy.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from . import _tour_kernels as RT
from .metrics import PlanTime
from .tour_plan import RankOrder, Tour

__all__ = ["guide_regions", "RegionTour", "region_work", "region_size", "polish_work", "polish_ranks",
           "fewest_lanes", "balanced_lanes", "time_floor", "turn_cost", "transit_turns"]

# counted work [us] of one region on this 2-core machine (as rank_tour's _US_*): a field of the region's
# matrix per oriented rank over its mask, a kick per rank
_US_MATRIX, _US_KICK_RANK = 0.19, 0.27
# a polish (the local matrix, its local search, the walk): 15 + 3 + 9 ms on the 12k floor plan at load 1.4, counted
# about 2x the clock as the estimates above
_US_POLISH_CELL = 5.0
KICKS = 1000  # local-search kicks per region's order (at most 100 per rank, as the rank tours')
# region tours run while their counted work in all stays within 1 s + 100 us per reachable cell, the issue's
# planning budget: the estimate is about 2x the clock (0.8 s counted, 0.36 s run per guide on the 12k floor plan
# at load 2), so they take about half of it
US_BUDGET, US_PER_CELL = 1.0e6, 100.0
# cells around a region its transits may use: margins 2, 4, 8 and the whole box gave T within 0.3 % on the
# 12k floor plans, -1.5 .. +0.4 % on arena2, the whole box at 2-5x the time
_MARGIN = 4


def planning_budget(n_reach: int) -> float:
    """The issue's planning budget [us of counted work] on a map of ``n_reach`` cells: 1 s + 100 us per cell.

    Examples
    --------
    >>> from biasedmin.coverage.sweeps import planning_budget
    >>> planning_budget(10_000)
    2000000.0
    """
    return US_BUDGET + US_PER_CELL * n_reach


def budget_share(n_reach: int, spent: float, share: float, floor: float) -> float:
    """The counted work [us] a later pass may take on a map of ``n_reach`` cells, ``spent`` counted already:
    ``share`` of what is left of the planning budget (1 s + 100 us per cell), at least ``floor`` of the budget.

    Examples
    --------
    >>> from biasedmin.coverage.sweeps import budget_share
    >>> budget_share(10_000, 3e6, 0.5, 0.15)
    300000.0
    """
    budget = planning_budget(n_reach)
    return max(share * (budget - spent), floor * budget)


def turn_cost(move_cost: float) -> int:
    """The transits' heading-change cost in moves for the config's ``move_cost`` (as the rank tours').

    Examples
    --------
    >>> from biasedmin.coverage.sweeps import turn_cost
    >>> turn_cost(0.25), turn_cost(0.0)
    (4, 1000)
    """
    return int(min(1000, max(1, round(1.0 / move_cost)))) if move_cost > 0 else 1000


def transit_turns(config, resolution: float) -> tuple[int, int]:
    """The transits' heading-change costs ``(quarter, half)`` in moves for ``config.turn_pricing``.

    ``"angle"``: priced as T prices them, from the robot's figures: a quarter turn ``round(q)``, a half turn
    ``round(2 q)`` with ``q = (pi / 2 / turn_rate) / (resolution / speed)`` (at least 1, at most 1000 each).
    ``"flat"``: any heading change ``turn_cost(move_cost)``, a half turn included (sessions 9-11).

    Examples
    --------
    >>> from biasedmin.coverage import CoverageConfig
    >>> from biasedmin.coverage.sweeps import transit_turns
    >>> cfg = CoverageConfig(turn_pricing="angle")
    >>> transit_turns(cfg, 0.3), transit_turns(cfg.replace(turn_pricing="flat"), 0.3)
    ((3, 6), (4, 4))
    """
    if config.turn_pricing == "flat":
        t = turn_cost(config.move_cost)
        return t, t
    q = (math.pi / 2 / config.turn_rate) / (resolution / config.speed)
    return int(min(1000, max(1, round(q)))), int(min(1000, max(1, round(2 * q))))


def guide_regions(guide: np.ndarray, n: int, size: int) -> np.ndarray:
    """Region of every flat cell: the ``size`` cells the walk ``guide`` covers first are region 0, the next
    ``size`` region 1, ...; -1 for cells it never enters.

    Examples
    --------
    >>> import numpy as np
    >>> from biasedmin.coverage.sweeps import guide_regions
    >>> guide_regions(np.array([0, 1, 2, 1, 5, 4]), 6, 2).tolist()
    [0, 0, 1, -1, 2, 1]
    """
    if size < 1:
        raise ValueError(f"size must be >= 1, got {size}")
    cells, first = np.unique(np.asarray(guide, dtype=np.int64), return_index=True)
    by_time = cells[np.argsort(first, kind="stable")]
    region = np.full(n, -1, dtype=np.int64)
    region[by_time] = np.arange(by_time.size) // size
    return region


def _rank_regions(ptr: np.ndarray, cells: np.ndarray, region: np.ndarray) -> np.ndarray:
    """Each rank's region: the region of its cell covered first (the earliest region it touches)."""
    reg = region[cells]
    reg = np.where(reg < 0, np.iinfo(np.int64).max, reg)
    return np.minimum.reduceat(reg, ptr[:-1]) if cells.size else np.zeros(0, dtype=np.int64)


def _sub_map(reach2: np.ndarray, cs: np.ndarray, cur: int) -> tuple[np.ndarray, int, int]:
    """The mask a region's matrix is computed on: reachable cells within ``_MARGIN`` of its cells ``cs`` or of
    the start ``cur``, cropped to their bounding box; the whole box when the start is not connected to the
    region within that mask. Returns the mask and the box's top-left (row, col)."""
    from scipy import ndimage

    rows, cols = reach2.shape
    rr, cc = np.divmod(np.append(cs, cur), cols)
    r0, c0 = max(int(rr.min()) - _MARGIN, 0), max(int(cc.min()) - _MARGIN, 0)
    r1, c1 = min(int(rr.max()) + _MARGIN + 1, rows), min(int(cc.max()) + _MARGIN + 1, cols)
    box = reach2[r0:r1, c0:c1]
    near = np.zeros(box.shape, dtype=bool)
    near[rr - r0, cc - c0] = True
    near = ndimage.binary_dilation(near, np.ones((3, 3), bool), iterations=_MARGIN) & box
    lab, _ = ndimage.label(near)
    if lab[rr[-1] - r0, cc[-1] - c0] not in set(lab[rr[:-1] - r0, cc[:-1] - c0].tolist()):
        near = box.copy()
    return np.ascontiguousarray(near), r0, c0


# maps above this many reachable cells get regions of twice ``region_cells``: on 20 open floor plans of 15k-36k
# cells (benchmarks/README.md, session 13) 6000-cell regions lowered the kept T on 15 (0.1-2.5 %, mean 1.1 % over
# all 20), 3000-cell ones less (mean 0.8 % against 1.3 % on the 15k-22k plans), 9000-cell ones ran past the budget
_BIG_REGIONS = 15_000


def region_size(n_reach: int, region_cells: int) -> int:
    """Cells per region of the region tour on a map of ``n_reach`` reachable cells: ``region_cells``, twice
    that above 15,000 cells (fewer, bigger regions: fewer transits between them, each region's order ending
    at fewer borders; the dense matrix's cost per region grows with its size, the number of regions falls).

    Examples
    --------
    >>> from biasedmin.coverage.sweeps import region_size
    >>> region_size(12_000, 3000), region_size(24_000, 3000)
    (3000, 6000)
    """
    return int(region_cells) * (2 if n_reach > _BIG_REGIONS else 1)


def region_work(reach2: np.ndarray, n_ranks: int, size: int, kicks: int) -> float:
    """The counted work [us] of a region tour (before it is run, no clock read): per region a dense matrix
    (2 fields per rank over about 1.5 ``size`` cells: the region and its margin) and ``kicks`` kicks of its
    ranks.

    Examples
    --------
    >>> import numpy as np
    >>> from biasedmin.coverage.sweeps import region_work
    >>> round(region_work(np.ones((10, 10), bool), 10, 50, 100))
    555
    """
    n = int(reach2.sum())
    regions = max(1, math.ceil(n / size))
    per = n_ranks / regions
    # masks measured 1.1-9 x their region's cells (a start far off takes the whole box); the estimate takes 1.5 x
    area = min(n, 1.5 * size)
    return regions * (_US_MATRIX * 2 * per * area + min(kicks, RT.KICKS_PER_RANK * per) * per * _US_KICK_RANK)


def polish_work(n_reach: int, k: int = 16) -> float:
    """The counted work [us] of one :meth:`RegionTour.polish` on a map of ``n_reach`` reachable cells with a
    local matrix of ``k`` successors per rank (its searches grow with ``k``: 27 ms for 16, 80 ms for 64 on the
    12k floor plan).

    Examples
    --------
    >>> from biasedmin.coverage.sweeps import polish_work
    >>> polish_work(10_000), polish_work(10_000, 64)
    (50000.0, 200000.0)
    """
    return _US_POLISH_CELL * n_reach * max(k, 1) / 16


def polish_ranks(local_ranks: int) -> tuple[int, ...]:
    """The local matrices' successors per rank a region tour is polished with: ``local_ranks`` and four times
    that (on 12 open plans of 7k-13k cells 64 beat 16 on 6 and lost on 4; the best of both beat either), none
    for 0.

    Examples
    --------
    >>> from biasedmin.coverage.sweeps import polish_ranks
    >>> polish_ranks(16), polish_ranks(0)
    ((16, 64), ())
    """
    return (local_ranks, 4 * local_ranks) if local_ranks > 0 else ()


@dataclass
class RegionTour:
    """The region tour of a map: ``reach2`` (bool, rows x cols, 4-connected reachable cells), start
    ``s_flat``, transits' heading-change costs ``turn_cost`` (moves: an int for any heading change, or
    ``(quarter, half)``, :func:`transit_turns`), regions of ``size`` cells, ``kicks``
    kicks per region's order, ``lanes`` lane axes forced in its labelling (:mod:`.lp_axes`; None: none).
    :meth:`plan` returns the tour as a :class:`.tour_plan.Tour` (its ``regions`` set).

    Examples
    --------
    >>> import numpy as np
    >>> from biasedmin.coverage.sweeps import RegionTour
    >>> reach = np.ones((6, 8), bool); reach[2:4, 3] = False
    >>> guide = np.flatnonzero(reach.ravel())  # a row-by-row order of the cells (not a walk)
    >>> tour = RegionTour(reach, 0, 4, 12, 50).plan(guide)
    >>> sorted(set(tour.path.tolist())) == guide.tolist(), tour.regions
    (True, 4)
    """

    reach2: np.ndarray
    s_flat: int
    turn_cost: int | tuple[int, int]
    size: int
    kicks: int
    lanes: np.ndarray | None = None

    def labels(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
        """The ranks of the minimum lane cover (the rank tours' first labelling; with ``lanes``, the LP's lane
        axes, forced: :func:`._tour_kernels.rank_labels`'s ``force``): ptr, cells, axes, count."""
        lab, n_min = RT.rank_labels(self.reach2, force=self.lanes)
        ptr, cells, axes = RT.ranks_of(lab)
        return ptr, cells, axes, n_min

    def plan(self, guide: np.ndarray, ranks: tuple | None = None) -> Tour:
        """The tour with regions cut along ``guide`` (flat cells; it must cover every reachable cell);
        ``ranks``: :meth:`labels` when made already."""
        ptr, cells, axes, n_min = self.labels() if ranks is None else ranks
        region = guide_regions(guide, self.reach2.size, self.size)
        if (region[cells] < 0).any():
            raise ValueError("the guide does not cover every reachable cell")
        rreg = _rank_regions(ptr, cells, region)
        tour, ori = [], []
        cur = int(self.s_flat)
        n_reg = 0
        for k in np.unique(rreg):
            rk = np.flatnonzero(rreg == k)
            t, o = self._order(ptr, cells, axes, rk, cur, int(k))
            tour.append(rk[t])
            ori.append(o)
            last = cells[ptr[rk[t[-1]]] : ptr[rk[t[-1]] + 1]]
            cur = int(last[-1] if o[-1] == 0 else last[0])
            n_reg += 1
        order = RankOrder(ptr, cells, axes, np.concatenate(tour) if tour else np.zeros(0, np.int64),
                          np.concatenate(ori) if ori else np.zeros(0, np.int64), n_min)
        turn = RT.turns_of(self.turn_cost)
        path, targets, _ = RT.walk(self.reach2, int(self.s_flat), order, turn)
        return Tour(order, path, targets, turn, regions=n_reg)

    def local_matrix(self, ranks: tuple, k: int) -> tuple:
        """The local cost matrix of the ranks ``ranks`` (:meth:`labels`) over the whole map: each oriented
        rank's ``k`` nearest successors (the local rank tours' :attr:`.tour_plan.RankOrder.sp`)."""
        ptr, cells, axes, _ = ranks
        en, ex = RT._rank_ends(ptr, cells, axes)
        turn = RT.turns_of(self.turn_cost)
        flat = np.ascontiguousarray(self.reach2.reshape(-1))
        cols = self.reach2.shape[1]
        return RT.local_matrix(flat, cols, en, ex, int(self.s_flat), turn, k)

    def polish(self, out: Tour, sp: tuple) -> Tour:
        """The tour ``out`` (:meth:`plan`) with its order straightened across the regions: the local search
        (2-opt and moves of rank segments, no kicks) on the whole map's local matrix ``sp``
        (:meth:`local_matrix`), started from the region order, which it leaves only where its estimate falls
        (each region's order ends with no regard to the next region; the search joins them). A new tour
        (``polished`` True), walked again; ``out`` is left as it was."""
        o = out.order
        plan = RT.reorder(RankOrder(o.ptr, o.cells, o.axes, o.tour.copy(), o.ori.copy(), sp=sp), 0)
        order = replace(o, tour=plan.tour, ori=plan.ori)
        path, targets, _ = RT.walk(self.reach2, int(self.s_flat), order, out.turn_cost)
        return replace(out, order=order, path=path, targets=targets, polished=True)

    def _order(self, ptr: np.ndarray, cells: np.ndarray, axes: np.ndarray, rk: np.ndarray, cur: int,
               seed: int) -> tuple[np.ndarray, np.ndarray]:
        """The order (positions in ``rk``) and orientations of the ranks ``rk`` of one region from ``cur``:
        their dense cost matrix on the region's mask (:func:`_sub_map`), nearest neighbour and kicks."""
        cols = self.reach2.shape[1]
        lens = ptr[rk + 1] - ptr[rk]
        cs = np.concatenate([cells[ptr[r] : ptr[r + 1]] for r in rk])
        sub, r0, c0 = _sub_map(self.reach2, cs, cur)
        scols = sub.shape[1]
        rr, cc = np.divmod(cs, cols)
        sptr = np.zeros(rk.size + 1, dtype=np.int64)
        sptr[1:] = np.cumsum(lens)
        scells = ((rr - r0) * scols + (cc - c0)).astype(np.int64)
        saxes = axes[rk].astype(np.int64)
        en, ex = RT._rank_ends(sptr, scells, saxes)
        cr, cc0 = divmod(cur, cols)
        start = (cr - r0) * scols + (cc0 - c0)
        C = RT._cost_matrix(sub.reshape(-1), scols, en, ex, int(start), RT.turns_of(self.turn_cost))
        plan = RT.reorder(RankOrder(sptr, scells, saxes, np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64),
                                    C=C), int(self.kicks), 1, seed)
        return plan.tour, plan.ori


def _run_ids(f: np.ndarray) -> tuple[np.ndarray, np.ndarray, int, int]:
    """Every cell's row run and column run (maximal straight runs of ``f``), in the order of ``f``'s cells,
    and the numbers of row runs and column runs."""
    h_start = f & ~np.hstack([np.zeros((f.shape[0], 1), bool), f[:, :-1]])
    v_start = f & ~np.vstack([np.zeros((1, f.shape[1]), bool), f[:-1]])
    h_id = np.cumsum(h_start.ravel()).reshape(f.shape) - 1
    v_id = (np.cumsum(v_start.T.ravel()).reshape(f.T.shape) - 1).T
    return h_id[f], v_id[f], int(h_start.sum()), int(v_start.sum())


def fewest_lanes(reach2: np.ndarray) -> int:
    """tau, the fewest maximal straight runs (rows and columns of ``reach2``) that cover every cell, overlaps
    allowed: a minimum vertex cover of the bipartite graph with an edge (row run, column run) per cell, by
    Konig's theorem a maximum matching (scipy). A partition into lanes, as the rank tours' labelling, may need
    more (a cell in two chosen runs belongs to one lane only, splitting the other).

    Examples
    --------
    >>> import numpy as np
    >>> from biasedmin.coverage.sweeps import fewest_lanes
    >>> plus = np.zeros((3, 3), bool); plus[1] = True; plus[:, 1] = True
    >>> fewest_lanes(plus), fewest_lanes(np.ones((4, 6), bool))
    (2, 4)
    """
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import maximum_bipartite_matching

    f = np.asarray(reach2, dtype=bool)
    n = int(f.sum())
    if n == 0:
        return 0
    h, v, n_h, n_v = _run_ids(f)
    graph = csr_matrix((np.ones(n, np.int8), (h, v)), shape=(n_h, n_v))
    return int((maximum_bipartite_matching(graph, perm_type="column") >= 0).sum())


def balanced_lanes(reach2: np.ndarray, time_limit: float = 30.0) -> int:
    """A lower bound on mu, the least ``max(|A|, |B|)`` over covers of every cell of ``reach2`` by a set A of
    column runs and a set B of row runs (maximal straight runs, overlaps allowed).

    Why it bounds turns: a walk is a chain of straight segments; of two consecutive ones, perpendicular ones
    meet in a quarter turn and collinear ones (a reversal) in a half turn. With v vertical and h horizontal
    segments at least ``|v - h| - 1`` neighbours share an axis, so the walk turns at least
    ``(v + h - 1) + (|v - h| - 1) = 2 max(v, h) - 2`` quarter turns; its vertical segments' column runs and its
    horizontal segments' row runs cover the cells, so ``max(v, h) >= mu`` (:func:`time_floor`). On an open
    rectangle every cover takes all rows or all columns: mu is the shorter side and the boustrophedon's
    ``2 mu - 2`` quarter turns are the least; ``fewest_lanes`` gives only ``mu - 1`` there.

    Solved as an integer program by HiGHS (scipy's ``milp``; a vertex cover of the run graph with both sides
    capped): the value returned is its proven dual bound, rounded up, so it stays a bound if ``time_limit``
    [s] stops the search early (then it may be below mu).

    Examples
    --------
    >>> import numpy as np
    >>> from biasedmin.coverage.sweeps import balanced_lanes
    >>> balanced_lanes(np.ones((4, 6), bool))
    4
    >>> plus = np.zeros((3, 3), bool); plus[1] = True; plus[:, 1] = True
    >>> balanced_lanes(plus)  # the middle row and the middle column
    1
    """
    from scipy.optimize import Bounds, LinearConstraint, milp
    from scipy.sparse import csr_matrix

    f = np.asarray(reach2, dtype=bool)
    n = int(f.sum())
    if n == 0:
        return 0
    h, v, n_h, n_v = _run_ids(f)
    n_var = n_h + n_v + 1  # x (row runs, column runs), z = max(|A|, |B|)
    cover = csr_matrix((np.ones(2 * n), (np.repeat(np.arange(n), 2), np.stack([h, n_h + v], 1).ravel())),
                       shape=(n, n_var))
    sides = np.zeros((2, n_var))
    sides[0, :n_h] = sides[1, n_h : n_h + n_v] = 1
    sides[:, -1] = -1
    cost = np.zeros(n_var)
    cost[-1] = 1
    res = milp(cost, constraints=[LinearConstraint(cover, 1, np.inf), LinearConstraint(sides, -np.inf, 0)],
               integrality=np.r_[np.ones(n_h + n_v), 0], bounds=Bounds(0, np.r_[np.ones(n_h + n_v), np.inf]),
               options={"time_limit": float(time_limit)})
    dual = getattr(res, "mip_dual_bound", None)
    if dual is None or not np.isfinite(dual):  # no bound proven: half of tau (max(|A|, |B|) >= (|A| + |B|) / 2)
        return math.ceil(fewest_lanes(f) / 2)
    return max(math.ceil(float(dual) - 1e-6), math.ceil(fewest_lanes(f) / 2))


def time_floor(objective: PlanTime, n_cells: int, n_ranks: int, revisits: int = 0, balanced: int = 0) -> float:
    """A lower bound on T of any complete walk of ``n_cells`` cells whose fewest covering runs are ``n_ranks``
    (:func:`fewest_lanes`): a move per new cell and a quarter turn per straight segment after the first (each
    segment lies in one run, so there are at least ``n_ranks``; ``bench_coverage.time_lower_bound``'s
    argument). ``revisits``: moves into visited cells every such walk makes
    (:func:`biasedmin.coverage.forced.forced_revisits`), added to the moves; ``balanced``: mu
    (:func:`balanced_lanes`), at least ``2 balanced - 2`` quarter turns. The defaults add nothing.

    Examples
    --------
    >>> from biasedmin.coverage.metrics import PlanTime
    >>> from biasedmin.coverage.sweeps import time_floor
    >>> obj = PlanTime(10, 0.3, 0.3, 0.52)
    >>> round(time_floor(obj, 100, 10), 2), round(time_floor(obj, 100, 10, revisits=2, balanced=10), 2)
    (126.19, 155.37)
    """
    move = objective.resolution / objective.speed
    quarters = max(n_ranks - 1, 2 * balanced - 2, 0)
    return (n_cells - 1 + revisits) * move + quarters * (math.pi / 2) / objective.turn_rate
