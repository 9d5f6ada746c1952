"""The tuning of the coverage planner and the robot's figures, in one validated dataclass.

Examples
--------
>>> from biasedmin.coverage import CoverageConfig
>>> cfg = CoverageConfig(speed=0.5, turn_rate=1.0)
>>> cfg.speed, cfg.rank_tours
(0.5, 4)
>>> cfg.replace(window=0.0).window
0.0
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..errors import ParameterError

__all__ = ["CoverageConfig", "WEIGHT_NAMES"]

# the weights an ``alt_weights`` entry may override
WEIGHT_NAMES = ("hug_weight", "turn_weight", "rotation_weight", "cross_weight", "home_weight", "room_width")


def _is_int(value: Any, low: int) -> bool:
    """An integer (not a bool) of at least ``low``: the check of every count-like field."""
    return not isinstance(value, bool) and isinstance(value, (int, np.integer)) and value >= low


def _is_real(value: Any) -> bool:
    """A finite real number (not a bool)."""
    return (not isinstance(value, bool) and isinstance(value, (int, float, np.number))
            and math.isfinite(value))


@dataclass(frozen=True)
class CoverageConfig:
    """Tuning weights of :func:`biasedmin.cover` and the robot's figures; every value checked once, here.

    The defaults were chosen on the maps of ``benchmarks/bench_coverage.py`` and checked on held-out seeds
    (table in benchmarks/README.md). Change one with :meth:`replace` (validated again).

    All plans are compared by the estimated execution time T = length / ``speed`` + rotation / ``turn_rate``
    (the cell size is the map's resolution); complete coverage is a constraint and revisits only break ties
    between plans of equal T. The weights below steer the searches that propose plans.

    Parameters
    ----------
    sink : {"far", "line", "start"}
        Leaders of the ``home`` field. ``"far"`` (default): the reachable cell farthest from the start.
        ``"line"``: the far end of every line across the lanes (many leaders, so the sublevel sets are not
        connected: more pockets; the default before ``home_along``). ``"start"``: the start itself (the
        robot ends near its dock).
    home_along : float
        Cost of a move along the lanes in the ``home`` field (a move across costs 1); 1 gives the plain
        distance. Used with ``sink="far"`` or ``"start"`` when lanes are on (``sweep`` not None).
    window : float
        How far (in moves) beyond the nearest uncovered cell the ``"smooth"`` target may lie (0: always a
        nearest one). The search grows by that much, so its cost grows with it.
    split_weight : float
        Penalty on targets whose covering splits the uncovered cells around them into several pieces (the
        3 x 3 connectivity test of digital topology). Off by default: on the benchmark maps it did not help.
    tool_lanes : bool
        ``"smooth"`` with ``tool > 1``: while some footprint position is still entirely uncovered, only those
        are leaders, so the tool sweeps lanes ``tool`` cells apart and cleans up the remaining strips after
        (without it the nearest partly uncovered position is always one cell aside and lanes overlap).
        Ignored when ``regions`` is set.
    sweep : {"auto", "vertical", "horizontal", None}
        Lane axis of ``"smooth"`` (``"auto"``: the axis with fewer, i.e. longer, runs of reachable cells;
        None: no lane preference).
    regions : {None, "bcd", "rooms"}
        Restrict the leaders to the uncovered cells of the current region while it has any (finish a region
        before leaving it). ``"bcd"``: boustrophedon cells (lanes of neighbouring columns joined while
        one-to-one); ``"rooms"``: components of a morphological opening, narrow cells joined to the nearest
        room. Off by default: on the benchmark maps neither lowered the overlap. Setting it turns the room
        plans (``room_plan``) off.
    room_plan : int
        Room sweep plans of ``"smooth"`` (tool 1; 0 turns them off): rooms of at most this many cells are
        planned as a whole. The rooms are the components of a ``room_width`` square opening of the reachable
        cells with the narrow cells joined to the nearest one, except door cells (joined cells next to
        another room), which belong to no room and are covered on the way through; only rooms filling at
        least ``room_fill`` of their bounding box are planned (with furniture the room is not swept in
        lanes anyway and finishing it first only adds transits). When the robot first targets such a room,
        each sweep plan of the room is simulated from where the robot is (and undone): the global wavefront
        field, or a wavefront towards one of the room's doors (the middle cell on the room's side
        of each door, up to 8) with vertical or horizontal lanes, so the room is swept in lanes and left by that door.
        A simulation runs until the room is covered plus the transit to the next target after it; the plan
        with the fewest ``turns + move_cost * moves - exit_weight * home(next target)`` is kept and the room
        is then covered with it before the robot leaves (its cells are the only leaders meanwhile). So the
        lane direction and the end of each room are chosen for its doors; the ``home`` term keeps the rooms
        in wavefront order (a plan that leaves the room towards cells the wavefront reaches late would
        strand the rest and pay for it in transits). Cost: 1 + 2 x doors simulations of the room per planned
        room, so only small rooms are planned; big open rooms are covered by the wavefront alone.
    room_exact : int
        Exact room walks (4-connected maps; 0 turns them off): for a planned room of at most this many cells
        the candidates of ``room_plan`` also include the exact fewest-cost walks covering the room from where
        the robot enters it (the target of its unrestricted search), cost = turns + ``move_cost`` x moves,
        one per end cell and heading, found by a branch-and-bound depth-first search with iterative
        deepening on the cost (cuts: more pieces of uncovered room cells or more dead ends than the revisits
        left can join; a matching of the uncovered cells' rows to columns, which bounds the straight runs
        still needed). Walks may step onto a covered cell (at most 2 times, each followed by a new cell and
        only from a cell with no uncovered neighbour), so every new cell is still a nearest uncovered cell of
        the one before, reached along a shortest path. Each end state is simulated with the transit to the
        next target like the sweep plans and compared with the same cost; the chosen walk is followed as is
        (and replayed by ``field="global"``). The search has a node budget (per room, and for all rooms
        together, linear in the map size); a room searched after it is spent keeps its sweep plans.
    sink_search : int
        Building-level order of the room plans (``room_plan`` on, ``sink="far"``; 0 turns it off): the
        wavefront field ends the coverage at its sink, so the branch of the room graph that holds the sink is
        covered last and every other branch is left the way it was entered (dead-end subtrees are finished on
        the way). Which branch comes last is chosen by planning the whole map again with the sink in other
        rooms with one or two doors (dead ends and rooms along a chain of rooms; in each the cell farthest
        from the start, farthest rooms first) and keeping the plan of least estimated time T. Budget in cells:
        ``sink_search // |R| - 1`` extra plans,
        so only small maps get them (with the default 10,000: up to 11 on a 782-cell room grid, none above
        5,000 cells) and the time stays linear in the map size. ``metrics["sinks_tried"]`` counts the plans made.
    alt_weights : sequence of dict
        The portfolio of weightings (``"smooth"``): on maps small enough for the sink search (at most
        ``sink_search // 2`` reachable cells) the whole map is also planned with each of these overrides of
        the weights below (keys ``turn_weight``, ``home_weight``, ``hug_weight``, ``cross_weight``,
        ``rotation_weight``, and ``room_width``, the opening that finds the rooms of the room plans), and the
        plan with the least estimated time T (revisits break ties) is kept; the sink search
        then runs with its settings, and ``metrics["weights"]`` reports them. No single setting suits every
        map: on grids of small rooms ``turn_weight=1.5`` (the rooms are swept as lanes even at the price of a
        transit) has 3-9 % fewer turns, where on floor plans with furnished rooms it strands cells;
        ``home_weight=2.0`` (a weaker wavefront order) suits some furnished plans; ``room_width=3`` keeps a
        furnished room whole where the 5-cell opening cuts it into strips that are each finished first (on
        plans of small furnished rooms it halves the overlap). Empty: off. Each entry costs one more plan of
        the whole map.
    rank_tours : int
        Rank tours (``"smooth"``, tool 1, 4-connected, maps of at most ``sink_search // 2`` reachable cells;
        0 turns them off): the reachable cells are cut into the fewest straight lanes ("ranks": each cell gets
        a lane axis, and the number of lanes is minimised exactly by a minimum s-t cut), the ranks are
        ordered and oriented by iterated local search on the cost ``turns + move_cost x moves`` of the
        transits between them, and every transit follows the parents of a BMC field on the graph of
        (cell, heading) states (heading changes priced by ``turn_pricing``; its leader is the next
        rank's first cell, heading along the rank). Walking the order, a rank already partly covered by a
        transit is trimmed to its uncovered span. Up to this many labellings are tried (the two extreme
        minimum cuts, then randomly tie-broken ones); the tour of least estimated time T is kept if its T is
        below that of both the incremental plan and the paper's procedure (``policy="paper"``). When none is
        kept, more is tried, in this order, until a plan is kept: if a tour's T misses by at most 5 % and has
        fewer turns than the incremental plan, the nearest is searched on (10000 more kicks; the last 16
        orders kept are all walked, since orders of equal cost walk differently); if a tour has at most 0.9 x the
        incremental plan's turns, **splices**: the nearest tours of 3 labellings cut after the sweep that covers 30,
        40, ..., 90 % of the cells, the rest planned by the incremental planner (each weighting of the portfolio,
        the kept sink) or by the paper's procedure, which spend moves where the rank tour spends turns; for a near
        miss again, up to 4 more labellings (3000 kicks each); with the splices' condition again, the other way
        round: the paper's plan cut after the target that covers 15, 20, 25 or 30 % of the cells, the rest by rank
        tours of the cells left. ``metrics["planner"]`` says which plan was kept: ``"rank tour"``,
        ``"rank tour + incremental"``, ``"rank tour + paper"`` or ``"paper + rank tour"`` (splices), or
        ``"incremental"`` or ``"paper"``; ``metrics["ranks"]`` its number of ranks. A rank tour's targets are the first
        cells of the swept spans, not nearest uncovered cells. Measured in benchmarks/README.md: on every
        small-room floor plan there a rank tour or a splice is kept and makes 26-49 % fewer turns than greedy,
        where the incremental plan makes 15-28 %. Module ``_rank_tour``.
    local_ranks : int
        Rank tours on bigger maps (more than ``sink_search // 2`` reachable cells; same conditions as
        ``rank_tours``; the two extreme minimum cuts, above 50,000 cells only the source-side one; 0 turns them
        off): the cost
        matrix is local, each oriented rank's ``local_ranks`` nearest successors found by one forward search
        that stops when it has them (O(``local_ranks`` x N) work in all instead of the dense matrix's
        O(ranks x N)); transits it does not list are estimated (no cheaper than that search's reach nor than
        the Manhattan distance, plus one turn). The order starts from the incremental plan's (ranks in the
        order it first enters them), then local search (no kicks, no splices); the tour is kept if its T is
        the least. ``metrics["planner"]`` is then ``"rank tour (local)"``.
    lp_lanes, lp_threshold : int, float
        LP lanes for the rank tours (:mod:`.lp_axes`; where the dense rank tours run, on maps of at most
        ``lp_lanes`` reachable cells; 0 turns them off): the LP relaxation of :func:`.lp_bound.lp_time_bound` is
        solved, and where its optimum passes a cell with an E-W share of at least ``lp_threshold`` (at most
        1 - ``lp_threshold``) the cell's lane axis is forced horizontal (vertical). The two extreme minimum cuts
        with those axes forced are the first labellings tried, then the plain ones as the budget allows;
        ``metrics["planner"]`` then names the tour ``"rank tour (LP lanes)"`` (``"rank tour (LP lanes) +
        incremental"`` and so on). The LP's work (about 0.1-0.2 ms per cell, growing faster than linearly) is
        counted in the planning budget; where it would not fit it is skipped (``metrics["budget_skips"]``).
        Measured in benchmarks/README.md ("Session 15: LP lanes in the planner"). The default, 4000 cells, keeps
        them off the 4.5k-5k maps, which meet their targets without them and where the LP and the forced
        labellings' bigger matrices took planning past the budget (5k office 2.44 s of 1.49 s, session 15's
        quiet run); the small-room plan (3938 cells) gains 0.8083 -> 0.7982 x greedy's T.
    lp_big, lp_window, lp_margin : int
        LP lanes on the maps beyond the dense rank tours (more than ``sink_search // 2`` reachable cells), of at
        most ``lp_big`` cells (0 turns them off): the LP solved per square tile of ``lp_window`` cells a side, each
        grown by ``lp_margin`` cells (:func:`.lp_axes.lp_axes`'s ``window``; ``lp_window=0``: one LP of the whole
        map), in child processes on the second core from the start of the plan (:class:`.lp_axes.TiledLP`: one
        child while the portfolio plans, then two on the tiles left); the local rank tours' labellings and the
        region tour's lanes get its axes forced (``"rank tour (local, LP lanes)"``). Admitted where the LP's
        estimated work, counted as run beside the portfolio, ends within ``planner.BIG_LP_SHARE`` of the planning
        budget; the parent then always waits for it. Measured in benchmarks/README.md ("Session 17: LP lanes on
        the big offices"; T / greedy, off -> on): 0.8063 -> 0.7935 (50k office), 0.7990 -> 0.7888 (101k), 0.8015 ->
        0.7979 (203k), 0.7723 -> 0.7425 (32k furnished plan), planned within the budget by the counted work; the
        default, 250,000 cells, covers the benchmark's offices and furnished plans (the open halls, arena2 and
        Berlin are over the gate: their LP costs 2-4x more per cell).
    lp_round : int
        LP rounding (:func:`.lp_round.lp_round_walk`: the cycle-cover LP made integral by HiGHS, its walk ends
        paired, its pieces merged into one walk, polished by its own reorder and shortcut passes) on maps of at
        most ``lp_round`` reachable cells (``"smooth"``, tool 1, 4-connected, ``field="incremental"``,
        ``regions=None``; 0 turns it off), open enough (``planner.ROUND_OPEN``), unless a cheap bound
        (:func:`.sweeps.time_floor`) shows it cannot beat the plan; on the dense rank tours' maps (at most
        ``sink_search // 2`` cells) only where the LP lanes' gate admitted their LP, whose optimum it takes, its
        integer step then in a child process beside the rank tours and the passes. It comes last: its walk
        replaces the plan only where its (T, revisits) is less (``metrics["planner"]`` is then ``"LP rounding"``),
        and nothing before it sees it, so where it loses the plan is the one made without it. The default, 2,500
        cells, covers the MovingAI arena (2,054 cells): 0.7363 x greedy's T at 3.26 % overlap, against 0.7486 and
        6.57 % without it (benchmarks/README.md, "Session 20: the arena's overlap").
    region_cells, region_max : int
        Region tours (:mod:`.sweeps`; ``"smooth"``, tool 1, 4-connected, ``regions=None``, maps of more than
        ``max(region_cells, sink_search // 2)`` and at most ``region_max`` reachable cells; ``region_cells=0``
        turns them off): the map cut into regions of ``region_cells`` cells in the order a guide plan first
        covers them (the incremental plan, then the local rank tour), each region's lanes (the minimum
        partition's, as the rank tours') ordered on a dense cost matrix over the region alone (nearest
        neighbour, local search, 1000 kicks), the regions swept in that order. It gives the dense search's
        quality on maps where the rank tours fall back to a local matrix. Measured in benchmarks/README.md: it
        wins on open plans of 7k-13k cells (kept on 28 of 30 floor plans, T down by up to 2.4 %). Above
        15,000 cells the regions are twice ``region_cells`` (:func:`.sweeps.region_size`): with 3000-cell
        regions the maps of 16k-107k cells were at best 0.6 % better, mostly worse (more regions, more
        transits between them); with 6000-cell ones T fell on 15 of 20 open plans of 15k-36k (by up to
        2.5 %, none higher), hence ``region_max`` = 40,000. A guide is skipped when the counted work (a
        field per oriented rank over its region, a kick per rank) would take the region tours past 1 s +
        100 us per reachable cell, and all are when the lower bound on T of any walk (a move per cell, a
        quarter turn per lane of the fewest covering runs) cannot beat the best plan. Kept only where its T
        is the least (``metrics["planner"]`` ``"region tour"``).
    compare_paper : bool
        ``"smooth"``: also plan the map with the paper's procedure (plain nearest-uncovered greedy, one cheap
        compiled run) and keep it where its T is the least; it is also the bar a rank tour must beat. False
        (for studying the other planners alone): it is not planned, unless the rank tours need it.
    move_cost, exit_weight, room_fill : float
        See ``room_plan``. ``move_cost`` is a weight of the planners' own scores (room plans; with
        ``turn_pricing="flat"`` the rank tours' transit fields, where a heading change costs ``round(1 / move_cost)``
        moves), tuned with the others on
        the benchmark maps, not derived from ``speed`` and ``turn_rate``: the plan kept is chosen by the time
        T itself, a turn cost of 2, 3 or 4 moves changed the local rank tours' T by under 0.5 % on the 25k-cell
        office and furnished plans, and the ratio T implies (3 moves at 0.3 m cells, 18 at 0.05 m) would move
        every room plan away from its tuning.
    turn_pricing : str
        How the rank tours' and region tours' transit fields (and their lane-order cost matrices) price a heading
        change. ``"angle"`` (default): as T does, by its angle, from the robot's figures: a quarter turn
        ``round(q)`` moves, a half turn ``round(2 q)``, ``q = (pi / 2 / turn_rate) / (resolution / speed)``
        (at least 1; 3 and 6 moves with the defaults at 0.3 m cells). ``"flat"``: any heading change, a half turn
        included, ``round(1 / move_cost)`` moves (4 with the defaults; sessions 9-11), for comparison.
    hug_weight, turn_weight, rotation_weight, cross_weight, home_weight : float
        Weights of the ``"smooth"`` tie-breaking score.
    room_width : int
        Square size of the morphological opening that finds the rooms (``regions="rooms"``, ``room_plan``).
    speed : float
        Linear speed of the robot [m/s] (IPA's 0.3), for the estimated time T.
    turn_rate : float
        Turn rate of the robot [rad/s] (IPA's 0.52), for the estimated time T.
    cost_transits : bool
        On a grid with costs (``GridMap(costs=...)``, ``from_costmap``, ``inflate``): once the plan is kept, each
        of its transit legs (moves over covered cells between two positions that cover something new) is
        replaced by the cost-optimal path between the same two positions on the cost field, where that is
        strictly cheaper (:mod:`biasedmin.coverage.transits`), so the robot keeps its clearance between lanes.
        The metrics are those of the final path, plus ``transit_cost`` and ``transit_cost_before`` (the legs'
        summed move weights after and before), ``transit_legs`` and ``transits_rerouted``. Plans are still
        chosen by their T as planned. Ignored on unit-cost grids (True by default; False keeps the transits
        as planned; the transit cost is still reported).
    reorder_rounds : int
        The kept plan's coverage pieces re-ordered (:mod:`.reorder`; ``"smooth"``, tool 1, 4-connected; 0 turns
        it off): the path cut into its maximal runs of moves that enter new cells (every other round also at
        the U-turns inside them), those runs re-ordered and re-oriented by local search (2-opt with orientation
        flips, or-opt) on the turn-priced transits between them (up to 15,000 reachable cells on the dense
        matrix with kicks, else on local ones of 16 or 32 successors per run, each searched under a cheap and a
        dear estimate of the transits they do not list) and walked again, then cut again; at most this many
        rounds, fewer where the planning budget (1 s + 100 us per reachable cell) allows fewer, stopping when
        rounds stop cutting T. ``field="global"`` walks the same
        orders on full BMC fields. Kept only where its T is less (``metrics["planner"]`` is then the plan's
        name plus ``" + reorder"``, e.g. ``"rank tour (local) + reorder"``). Measured in benchmarks/README.md.
    shortcuts : bool
        After the reorder pass, the kept plan's redundant stretches dropped (:mod:`.shortcut`; ``"smooth"``, tool
        1, 4-connected; False turns it off): a stretch of the path whose every cell is visited elsewhere too is
        replaced by the shortest turn-priced transit between its ends where that lowers T (or keeps T with fewer
        moves), repeated while the planning budget allows. ``field="global"`` walks the same transits on full BMC
        fields. Kept only where its T is less (``metrics["planner"]`` is then the plan's name plus
        ``" + shortcuts"``). Measured in benchmarks/README.md ("Session 14: shortcuts"). The two passes share
        one allowance of counted work (:func:`.planner.passes_allowance`); shortcuts first, a second reorder
        after them, or the two in turn measured no lower T ("Session 14: the passes together"). Where both passes
        are on, once they stop they run again with a quarter turn priced at half its time (the cheap-turn pass,
        ``planner.CHEAP_K``), kept only where the true T is less, then again at the true price ("Session 19: a
        cheaper-turn pass").

    Examples
    --------
    >>> import biasedmin as bm
    >>> config = bm.CoverageConfig(speed=0.5, turn_rate=1.0)
    >>> plan = bm.cover(bm.datasets.open_rectangle(6, 8), (1, 1), config=config)
    >>> plan.metrics["coverage_ratio"], config.replace(speed=0.2).speed
    (1.0, 0.2)
    """

    sink: str = "far"
    home_along: float = 0.15
    window: float = 4.0
    split_weight: float = 0.0
    tool_lanes: bool = True
    sweep: str | None = "auto"
    regions: str | None = None
    room_plan: int = 400
    room_exact: int = 36
    sink_search: int = 10_000
    alt_weights: Sequence[dict] = ({"turn_weight": 1.5}, {"home_weight": 2.0}, {"room_width": 3})
    rank_tours: int = 4
    local_ranks: int = 16
    lp_lanes: int = 4000
    lp_threshold: float = 0.75
    lp_big: int = 250_000
    lp_window: int = 60
    lp_margin: int = 6
    lp_round: int = 2500
    region_cells: int = 3000
    region_max: int = 40_000
    compare_paper: bool = True
    move_cost: float = 0.25
    turn_pricing: str = "angle"
    exit_weight: float = 1.0
    room_fill: float = 0.9
    hug_weight: float = 1.5
    turn_weight: float = 0.5
    rotation_weight: float = 0.5
    cross_weight: float = 3.0
    home_weight: float = 4.0
    room_width: int = 5
    speed: float = 0.3
    turn_rate: float = 0.52
    cost_transits: bool = True
    reorder_rounds: int = 12
    shortcuts: bool = True

    def __post_init__(self) -> None:
        for name in ("speed", "turn_rate"):
            val = getattr(self, name)
            if not (_is_real(val) and val > 0):
                raise ParameterError(f"{name} must be a finite number > 0, got {val!r}")
        for name in ("hug_weight", "turn_weight", "rotation_weight", "cross_weight", "home_weight",
                     "split_weight", "move_cost", "exit_weight", "room_fill"):
            val = getattr(self, name)
            if not (_is_real(val) and val >= 0):
                raise ParameterError(f"{name} must be a finite number >= 0, got {val!r}")
        if not (_is_real(self.home_along) and self.home_along > 0):
            raise ParameterError(f"home_along must be a finite number > 0, got {self.home_along!r}")
        if not (_is_real(self.window) and self.window >= 0):
            raise ParameterError(f"window must be a finite number >= 0, got {self.window!r}")
        if not (_is_real(self.lp_threshold) and 0.5 < self.lp_threshold <= 1):
            raise ParameterError(f"lp_threshold must be a number in (0.5, 1], got {self.lp_threshold!r}")
        if self.room_fill > 1:
            raise ParameterError(f"room_fill must be a fraction in [0, 1], got {self.room_fill!r}")
        counts = {"room_width": (1, "an integer >= 1"),
                  "room_plan": (0, "an integer >= 0 (largest planned room, cells)"),
                  "room_exact": (0, "an integer >= 0 (largest room walked exactly, cells)"),
                  "rank_tours": (0, "an integer >= 0 (labellings tried; 0 = off)"),
                  "local_ranks": (0, "an integer >= 0 (successors per rank of the local cost matrix; 0 = off)"),
                  "lp_lanes": (0, "an integer >= 0 (largest map of the LP's lane axes, reachable cells; 0 = off)"),
                  "lp_big": (0, "an integer >= 0 (largest big map of the LP's lane axes, reachable cells; 0 = off)"),
                  "lp_window": (0, "an integer >= 0 (cells a side of the LP's windows on big maps; 0 = one LP)"),
                  "lp_margin": (0, "an integer >= 0 (cells each LP window is grown by)"),
                  "lp_round": (0, "an integer >= 0 (largest map of the LP rounding, reachable cells; 0 = off)"),
                  "region_cells": (0, "an integer >= 0 (cells per region of the region tour; 0 = off)"),
                  "region_max": (0, "an integer >= 0 (largest map of the region tour, reachable cells)"),
                  "sink_search": (0, "an integer >= 0 (cells)"),
                  "reorder_rounds": (0, "an integer >= 0 (rounds re-ordering the kept plan's pieces; 0 = off)")}
        for name, (low, what) in counts.items():
            if not _is_int(getattr(self, name), low):
                raise ParameterError(f"{name} must be {what}, got {getattr(self, name)!r}")
        for name in ("tool_lanes", "compare_paper", "cost_transits", "shortcuts"):
            if not isinstance(getattr(self, name), (bool, np.bool_)):
                raise ParameterError(f"{name} must be True or False, got {getattr(self, name)!r}")
        if self.sink not in ("far", "start", "line"):
            raise ParameterError(f"sink must be 'far', 'line' or 'start', got {self.sink!r}")
        if self.sweep not in (None, "auto", "vertical", "horizontal"):
            raise ParameterError(f"sweep must be 'auto', 'vertical', 'horizontal' or None, got {self.sweep!r}")
        if self.turn_pricing not in ("angle", "flat"):
            raise ParameterError(f"turn_pricing must be 'angle' or 'flat', got {self.turn_pricing!r}")
        if self.regions not in (None, "bcd", "rooms"):
            raise ParameterError(f"regions must be None, 'rooms' or 'bcd', got {self.regions!r}")
        object.__setattr__(self, "alt_weights", _check_alt_weights(self.alt_weights))

    def replace(self, **changes: Any) -> CoverageConfig:
        """A copy with ``changes`` applied and checked; an unknown name is a :class:`ParameterError`.

        Examples
        --------
        >>> from biasedmin.coverage import CoverageConfig
        >>> CoverageConfig().replace(rank_tours=0).rank_tours
        0
        """
        known = {f.name for f in dataclasses.fields(self)}
        for name in changes:
            if name not in known:
                raise ParameterError(f"unknown coverage option {name!r}; the options are {sorted(known)}")
        return dataclasses.replace(self, **changes)

    @property
    def weights(self) -> dict:
        """The weights an ``alt_weights`` entry may override, as a dict (the base of the portfolio)."""
        return {"hug_weight": float(self.hug_weight), "turn_weight": float(self.turn_weight),
                "rotation_weight": float(self.rotation_weight), "cross_weight": float(self.cross_weight),
                "home_weight": float(self.home_weight), "room_width": int(self.room_width)}


def _check_alt_weights(alts: Any) -> tuple:
    """``alt_weights`` checked: a sequence of dicts mapping weight names to finite numbers >= 0."""
    out = []
    if isinstance(alts, (str, bytes, dict)):
        raise ParameterError(f"alt_weights must be a sequence of dicts, got {alts!r}")
    try:
        items = list(alts)
    except TypeError:
        raise ParameterError(f"alt_weights must be a sequence of dicts, got {alts!r}") from None
    for alt in items:
        if not isinstance(alt, dict):
            raise ParameterError(f"alt_weights entries must be dicts of weights, got {alt!r}")
        for k, v in alt.items():
            if k not in WEIGHT_NAMES:
                raise ParameterError(f"alt_weights: unknown weight {k!r}; choose from {sorted(WEIGHT_NAMES)}")
            if k == "room_width":
                if not _is_int(v, 1):
                    raise ParameterError(f"alt_weights: room_width must be an integer >= 1, got {v!r}")
                continue
            if not (_is_real(v) and v >= 0):
                raise ParameterError(f"alt_weights: {k} must be a finite number >= 0, got {v!r}")
        out.append({k: int(v) if k == "room_width" else float(v) for k, v in alt.items()})
    return tuple(out)
