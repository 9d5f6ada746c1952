"""The coverage planner: :class:`CoveragePlanner` (``CoveragePlanner(grid, config).plan(start)``, the shape of
skimage's ``MCP``) and :func:`cover`, its shortcut. The planner prepares a :class:`~.incremental.Workspace`
and runs the strategies in turn: the incremental planner (with its portfolio of weightings and sinks,
:mod:`.portfolio`), rank tours and their splices (:mod:`.rank_tour`), region tours (:mod:`.sweeps`), and the
full-field replay (:mod:`.paper`) for ``field="global"``.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from dataclasses import field as dc_field
from typing import Any

import numpy as np

from .._sigint import guard
from ..errors import ConvergenceError, DestinationError, MapFormatError, ParameterError
from ..grid import GridMap, check_connectivity
from . import _kernels as K
from . import _lp_solve, lp_axes, portfolio, reorder, shortcut, sweeps, transits
from . import _tour_kernels as RT
from .config import CoverageConfig
from .incremental import KernelPlan, Workspace
from .metrics import PlanTime, configuration_space, coverage_metrics, turns_moves
from .paper import Steering, plan_global
from .rank_tour import PlainAhead, TourSearch, local_work
from .tour_plan import Tour

__all__ = ["cover", "CoveragePlan", "CoveragePlanner", "POLICIES", "FIELDS"]

POLICIES = ("smooth", "paper")
FIELDS = ("incremental", "global")
# keyword arguments cover() took before CoverageConfig and that no longer exist: refused, never ignored
REMOVED = {"omega": "it is now called turn_rate (rad/s)",
           "overlap_guard": "the planner now minimises the estimated time T (overlap only breaks ties), so no plan "
                            "is refused for its overlap; metrics['overlap'] still reports it"}


# the passes over the kept plan in turn (:meth:`CoveragePlanner._passes`), the order repeated up to PASS_CYCLES
# times while a pass keeps a plan, the cycles after the first on what the first left of the allowance. Measured
# (benchmarks/README.md, "Session 14: the passes together"; T / greedy's T): shortcuts first lose on 14 of 18
# maps (small-room 0.8083 -> 0.8095, 25k office 0.7950 -> 0.7979), gain on the dense plan (0.7877 -> 0.7873);
# the turns after the first gain on the furnished plans (5k 0.7837 -> 0.7834, 32k 0.7729 -> 0.7727) and on 7 of
# the 42 held-out seeds (up to 0.0031: room grid seed 12 0.8223 -> 0.8192); elsewhere the same T (the first turn
# is the same plan whatever the cycles)
PASS_ORDER, PASS_CYCLES = ("reorder", "shortcuts"), 4
# the cheap-turn pass (:meth:`CoveragePlanner._cheap_turns`), run where the PASS_ORDER cycles stop: the reorder and
# shortcut passes with a quarter turn priced CHEAP_K x its true time (their objective and their transits' turns),
# the reorder part within CHEAP_REORDER of its allowance, the shortcut part what is left; kept where the TRUE key is
# less, then the cycles again; its allowance :func:`cheap_allowance` (on the small maps at least CHEAP_FLOOR x the
# other passes'; a floor on the big maps took the 50k-203k offices' counted work about 4 % over their budget).
# Measured (benchmarks/README.md, "Session 19: a cheaper-turn pass"; T / greedy's T, overlap): arena2 0.7147 / 5.94 %
# -> 0.7102 / 4.96 %, turtlebot3 0.2698 / 7.20 % -> 0.2697 / 6.64 %, small-room 0.7982 -> 0.7949, the 25k office
# 0.7858 -> 0.7824, the 203k office 0.7979 -> 0.7920; T lower on 8 of the 15 quick and mid maps, 17 of the 52
# held-out small maps and the 4 big maps, higher on none. With an allowance of 2x the other passes' on arena2:
# k = 0.4 kept nothing (there and on turtlebot3), k = 0.6 0.7137 / 5.71 %, CHEAP_REORDER 0.75 0.7107 / 5.13 %;
# the pass before the cycles raised T (arena2 0.7155, turtlebot3 0.2702)
CHEAP_K, CHEAP_FLOOR, CHEAP_REORDER = 0.5, 0.5, 0.9
# the passes start from the RUNNERS plans of least T before them (:meth:`CoveragePlanner._starts`), a runner-up only
# where its T is within RUNNER_GAP of the best's: the best within the passes' whole allowance, as before, each
# runner-up within RUNNER_SHARE of it; the least T they end at is kept (a runner-up's only where strictly less).
# Measured (benchmarks/README.md, "Session 15: runner-up tours"; T / greedy's T, 15 small cluttered maps): the
# second start wins on room grid seed 0 (0.7815 -> 0.7780) and small-room seeds 63 and 64 (0.8073 -> 0.8057,
# 0.8108 -> 0.8097), 0-0.5 % slower than the best before the passes; with its whole allowance (share 1.0) also on
# the dense plan (0.7877 -> 0.7856), at ~12 % more planning time; a third or fourth start only on dense seed 8; the
# small-room plan seed 0 stays at 0.8083 (its runner-ups end at 0.813-0.839). Of 57 small maps (the quick ones,
# bench_coverage's 42 held-out, 10 new seeds) T is lower on 13 (mean -0.0034, room grid seed 9 0.7467 -> 0.7358),
# higher on none; RUNNER_SHARE 0.34: lower on 11 (mean -0.0029). The small maps only (see _starts)
RUNNERS, RUNNER_SHARE, RUNNER_GAP = 2, 0.5, 1.01
# the LP lanes' solve runs in a child process beside the planning (:meth:`CoveragePlanner._lp_start`) where its
# estimated work (:func:`.lp_axes.lp_work`) is at least this [us]; below it in-process, where it is collected: a
# child costs ~17 ms of process time and 20-60 ms wall on this host (benchmarks/README.md, "Session 16: LP in a
# child process"); on the 397-cell corridor tree (32 ms estimated) it took planning from 0.61 to 0.73 s wall
LP_FORK_US = 50_000.0
# the plain labellings' matrices and orders (:class:`.rank_tour.PlainAhead`, the same with any lanes) are made ahead
# on the small maps by the parent while it waits for its LP child (:meth:`CoveragePlanner._lp_lanes`); the plans
# are the same, only the wall time changes. Measured (benchmarks/README.md, "Session 19: the parent's wait for the
# LP child"; benchmarks/bench_lp_ahead.py): the MovingAI arena's plan 1.24 -> 1.03 s, the small-room plan's 1.61 ->
# 1.42 s, the 20x20 corridor tree's 1.25 -> 1.04 s (quiet host). The LP child making them after its LP too (session
# 19's LP_CHILD_AHEAD, streamed back on the pipe) was measured not to pay (the room grid 1.04 -> 0.99 s, elsewhere
# no gain or a loss: 1-3 MB pieces cross a 64 KiB pipe) and removed in session 20
LP_WAIT_AHEAD = True
# LP rounding runs only where at least this share of the cells have their 5 x 5 block free (the open share of
# :func:`.lp_axes.lp_work`): it was kept on the maps of 0.29-0.82 (office 5k, small-room, MovingAI arenas,
# turtlebot3) and lost, its work counted, on those of 0.04 (room grid) and 0.26 (dense floor plan)
ROUND_OPEN = 0.28
# the big maps' LP lanes (beyond sink_search // 2 cells, CoverageConfig.lp_big): the LP, per lp_window tile, runs
# in a child process on the second core from the start of plan() (:meth:`CoveragePlanner._lp_big_start`,
# :class:`.lp_axes.TiledLP`), and after the portfolio a second child takes the tiles still queued while the parent
# waits; counted as concurrent: the LP's estimated work W (:func:`.lp_axes.lp_work` + 2 x BIG_LP_CHILD) ends at
# max(P, (W + P) / 2), P the parent's work counted by then, and it is admitted where that estimate, with P the
# portfolio's one plan (portfolio.US_PLAN_CELL per cell), is within BIG_LP_SHARE of the budget: decided from the
# estimates only (never the clock), and where admitted the parent always waits for it. The local rank tours'
# labellings and the region tour's lanes then get the LP's axes (the plain ones are not made). Measured against the
# LP-lanes tour as a late candidate after the whole plain planning (benchmarks/README.md, "Session 17: LP lanes on
# the big offices"; T / greedy's T, the same constants, load 6-8): 50k office 0.7941 here against 0.7978 late, 101k
# 0.7895 against 0.7918, the late design at 2.9-3.8x the parent's process time (over the budget); so this one
BIG_LP_SHARE = 0.7
# a child's own work [us] beside its LPs (scipy.optimize's import, HiGHS's first solve, the answer's pickle): the
# first 50k-office tile took 154 us per grown-tile cell in a fresh process, the others 60-83 (load 5)
BIG_LP_CHILD = 0.5e6
# the passes' counted work on the big maps (beyond sink_search // 2 cells): their own estimates (reorder.US_*,
# shortcut._US_*, calibrated on the small maps) times these. Measured process time over their own estimate
# (50k / 101k / 203k offices, LP lanes off and on): load 7, reorder 0.63 / 0.56 / 0.53 and 0.63 / 0.76 / 0.48,
# shortcuts 0.37 / 0.31 / 0.26 and 0.33 / 0.46 / 0.28; load 5.5-6, reorder 0.42-0.48, shortcuts 0.23-0.26. The
# factors are about the median, above it at the lower load, which leaves the work that is not counted (the
# paper's plan, the workspace, the metrics) some room
BIG_REORDER, BIG_SHORTCUTS = 0.6, 0.35
# the share of the region tours' counted work (:mod:`.sweeps`' estimate, about 2x the clock by design so that they
# take about half the budget) that the cheap-turn pass's allowance counts as spent (:func:`cheap_allowance`): their
# process time was 0.17-0.24 of it on arena2, the 24k hall, the 100x140 floor plan and turtlebot3 at load 1.1
# (benchmarks/README.md, "Session 19: a cheaper-turn pass"); the other passes' allowance counts it whole
REGION_CLOCK = 0.25


@dataclass
class CoveragePlan:
    """A complete coverage plan.

    Attributes
    ----------
    path : list of (row, col)
        Every configuration the robot occupies, in order (the top-left cell of its ``tool x tool``
        footprint); consecutive entries are one legal move apart (no jumps).
    covered : numpy.ndarray of bool
        Map-shaped mask of the cells the footprint passed over.
    reachable : numpy.ndarray of bool
        Free cells the footprint can reach from the start (the set R the coverage ratio refers to).
    unreachable : numpy.ndarray of bool
        Free cells the footprint cannot reach from the start (reported, not silently dropped).
    targets : list of (row, col)
        The leader (nearest uncovered configuration) reached after each search, in order.
    metrics : dict
        See :func:`coverage_metrics`; adds ``compute_time_s``, ``policy``, ``field``, ``tool`` and
        ``rooms_planned`` (rooms covered with a sweep plan chosen by simulation, see ``room_plan``) and
        ``rooms_exact`` (of those, rooms covered by an exact walk, see ``room_exact``) and ``sinks_tried``
        (whole plans made for the building-level order, see ``sink_search``), ``planner`` (the name of the
        plan kept: ``"incremental"``, ``"paper"``, ``"rank tour"``, ``"rank tour + incremental"``,
        ``"rank tour + paper"``, ``"paper + rank tour"``, ``"rank tour (local)"`` or ``"region tour"``, big maps;
        ``"rank tour (LP lanes)"``, ``"rank tour (LP lanes) + incremental"`` and so on where the tour's labelling
        had the LP bound's lane axes forced, see ``CoverageConfig.lp_lanes``, and ``"rank tour (local, LP lanes)"`` on
        the big maps, see ``CoverageConfig.lp_big``; ``"LP rounding"``, the
        LP rounded to a walk, see ``CoverageConfig.lp_round``;
        a runner-up rank tour, ``"rank tour #2"``, ``"rank tour #2 + incremental"`` and so on, where the passes
        started from it (see ``RUNNERS``);
        any of them plus ``" + reorder"`` where its pieces were re-ordered, see ``CoverageConfig.reorder_rounds``,
        and plus ``" + shortcuts"`` where redundant stretches were dropped, see ``CoverageConfig.shortcuts``, and
        plus ``" + cheap turns"`` where those two passes with a quarter turn priced at ``CHEAP_K`` of its time,
        run after them, gave a faster plan) and
        ``candidates`` (the estimated time T [s] of every plan computed, by name: the plan kept has the least,
        revisits breaking ties) and ``bound_skips`` (rank-tour searches and splice completions not run because
        a cheap lower bound on their T showed they could not win) and ``budget_skips`` (rank-tour labellings after the
        first two, later rank-tour searches and region tours not run because their counted work, added to that of
        the plans made before them, would exceed the planning budget, 1 s + 100 us per cell). On a grid
        with costs also ``transit_cost``, ``transit_cost_before``, ``transit_legs`` and ``transits_rerouted``
        (see ``CoverageConfig.cost_transits``).

    Examples
    --------
    >>> import biasedmin as bm
    >>> plan = bm.cover(bm.datasets.open_rectangle(6, 8), (1, 1))
    >>> plan.path[0], plan.metrics["coverage_ratio"], bool(plan.covered[plan.reachable].all())
    ((1, 1), 1.0, True)
    """

    path: list
    covered: np.ndarray
    reachable: np.ndarray
    unreachable: np.ndarray
    targets: list
    metrics: dict = dc_field(default_factory=dict)
    grid: GridMap | None = None
    tool: int = 1

    @property
    def path_array(self) -> np.ndarray:
        """The path as an ``(n, 2)`` int array."""
        return np.asarray(self.path, dtype=np.int64).reshape(-1, 2)

    @property
    def centers(self) -> np.ndarray:
        """Footprint centres along the path, ``(n, 2)`` float (row, col) in cell units."""
        return self.path_array + (self.tool - 1) / 2.0


class CoveragePlanner:
    """Complete coverage planning with biased min-consensus on one map.

    The uncovered cells are the leaders of BMC (state 0); its equilibrium is the distance to the nearest
    uncovered cell and the robot follows parents to it; passed cells leave the leader set; repeat until
    every reachable cell is covered. Build once per map and policy, then :meth:`plan` from a start.

    Parameters
    ----------
    grid : GridMap
        The map (True = free). Not modified.
    config : CoverageConfig, optional
        Tuning weights and the robot's figures (default: ``CoverageConfig()``).
    policy : {"smooth", "paper"}
        ``"paper"``: exactly the paper's rule: the next cell is the *first* argmin parent (neighbour order
        N, E, S, W, NE, SE, SW, NW) of the BMC field. ``"smooth"`` (default): the same search from the
        robot (the part of the BMC equilibrium it needs), but the target may lie up to ``window`` moves
        beyond the nearest uncovered cell; among those cells and the shortest paths to them it takes the
        one minimising

            moves + turn_weight * turns + rotation_weight * rotation / 90deg + cross_weight * cross moves
            - hug_weight * hug(target) - home_weight * home(target)

        (turn-cost biased edge weights on the shortest-path graph; with ``window=0`` the target is always a
        nearest uncovered cell and only ties are broken this way). ``home`` is a second BMC field, computed
        once, with a single leader, the *sink* (see ``sink``; default: the reachable cell farthest from the
        start); the robot prefers cells far from the sink, so it covers the map in wavefront order
        (Zelinsky et al.'s distance transform, here itself a BMC equilibrium). With one leader every
        sublevel set of that field is connected (each cell's shortest path to the sink runs through lower
        values), so the uncovered area stays in one piece instead of leaving pockets behind; pockets and
        the transits back to them are most of plain greedy's overlap. ``home_along`` biases that field's
        edge weights: a move along the sweep lanes costs ``home_along``, one across them 1, so in open
        rooms its contours run along the lanes and wavefront order becomes a boustrophedon that bends
        around obstacles. The ``window`` lets the robot finish the lane it is in (or the row of a wedge-
        shaped room) instead of stepping to a nearer cell of the next one, which is where a strictly
        nearest rule adds turns and strands cells. ``cross moves`` are moves across the lanes (E/W for
        vertical lanes); ``hug`` counts the target's 4 neighbours that are walls, map edge or already
        covered (Warnsdorff-like: fill the corners first). On an open rectangle started in a corner it gives
        the Hamiltonian boustrophedon (|R| - 1 moves, no overlap); on a tree of corridors it explores side
        branches first and the longest branch last, which is optimal in moves and, on the benchmark's
        trees, also in turns (equal to the exact tree DP of ``benchmarks/_turn_bounds.py``). On top of
        this, small rooms get a sweep plan chosen for their doors (``room_plan``: lane direction and the
        door the room is left by, chosen by simulating each plan), and rooms of up to ``room_exact`` cells
        may instead be covered by an exact fewest-turn walk from their entry; on small maps the whole plan
        is also made with a few other weightings (``alt_weights``), and it is compared with rank tours
        (``rank_tours``: the fewest straight lanes, ordered by local search), on maps of 5k-15k cells with
        region tours (``region_cells``: those lanes ordered region by region) and with the paper's procedure
        (``compare_paper``). Of all plans made, the one of least estimated time T = length / speed + rotation
        / turn rate is kept (the config's ``speed`` and ``turn_rate``, the map's resolution as the cell size);
        revisits only break ties. The weights were chosen on the maps of ``benchmarks/bench_coverage.py`` and
        checked on held-out seeds (table in benchmarks/README.md).
    tool : int
        Footprint size k: a k x k square covers all cells under it; it only moves where it fits entirely.
    connectivity : {4, 8}, optional
        Moves allowed (default: the grid's). Diagonals obey the grid's corner rule.
    field : {"incremental", "global"}
        ``"incremental"`` (default): compute only the part of the BMC equilibrium the robot needs, a search
        from the robot up to the nearest uncovered cell (near the robot it equals the global field; exact).
        ``"global"``: run the full BMC (:func:`biasedmin.solve`) over the whole map each step (per move for
        ``"paper"``, per target for ``"smooth"``), as the paper describes. O(N) per step: small maps and
        checking only. The room sweep plans (``room_plan``), the portfolio's weighting (``alt_weights``) and
        the sink (``sink_search``) are chosen by the incremental planner's simulations and replayed here, every
        move following the full field.

    Raises
    ------
    MapFormatError
        A map with no free cell, or a tool larger than any free region.
    ParameterError
        Unknown policy/field, bad tool size or connectivity, a config that is not a CoverageConfig.

    Examples
    --------
    >>> import numpy as np, biasedmin as bm
    >>> from biasedmin.coverage import CoverageConfig, CoveragePlanner
    >>> free = np.ones((5, 7), bool); free[2, 2:5] = False
    >>> planner = CoveragePlanner(bm.GridMap(free, connectivity=4), CoverageConfig(speed=0.5))
    >>> plan = planner.plan((0, 0))
    >>> plan.metrics["coverage_ratio"], int(plan.covered.sum()), plan.metrics["speed"]
    (1.0, 32, 0.5)
    """

    def __init__(self, grid: GridMap, config: CoverageConfig | None = None, *, policy: str = "smooth",
                 tool: int = 1, connectivity: int | None = None, field: str = "incremental") -> None:
        if not isinstance(grid, GridMap):
            raise ParameterError(f"cover() needs a GridMap, got {type(grid).__name__}")
        if config is None:
            config = CoverageConfig()
        if not isinstance(config, CoverageConfig):
            raise ParameterError(f"config must be a CoverageConfig, got {type(config).__name__}")
        if policy not in POLICIES:
            raise ParameterError(f"unknown policy {policy!r}; choose one of {POLICIES}")
        if field not in FIELDS:
            raise ParameterError(f"unknown field {field!r}; choose one of {FIELDS}")
        if isinstance(tool, bool) or not isinstance(tool, (int, np.integer)) or tool < 1:
            raise ParameterError(f"tool must be an integer >= 1 (footprint size in cells), got {tool!r}")
        conn = grid.connectivity if connectivity is None else check_connectivity(connectivity)
        if grid.n_free == 0:
            raise MapFormatError(f"the map has no free cell (shape {grid.shape})")
        self.grid, self.config, self.policy, self.tool, self.conn, self.field = grid, config, policy, int(tool), \
            conn, field
        self._conf = configuration_space(grid, self.tool)
        if not self._conf.any():
            raise MapFormatError(f"a {tool}x{tool} tool fits nowhere on this map: it is larger than every free "
                                 f"region")
        self._cgrid = GridMap(self._conf, connectivity=conn, corner_cutting=grid.corner_cutting,
                              resolution=grid.resolution, origin=grid.origin)
        self._lp_job: _lp_solve.Job | lp_axes.TiledLP | None = None  # the LP lanes' solve while plan() runs
        self._round_lp: np.ndarray | None = None  # the LP lanes' optimum, for LP rounding (_lanes_call)
        self._round_job = None  # LP rounding's integer step while the tours and passes plan (_round_start)
        self._lp_big_work = 0.0  # the big maps' LP lanes' estimated work [us] (0: not started)
        self._lp_tiled = False  # the big maps' LP lanes: tiles shared by two children (_lp_big_start) or one LP

    @guard  # Ctrl-C: a clean KeyboardInterrupt, never inside numba's callbacks
    def plan(self, start: Any) -> CoveragePlan:
        """A complete coverage plan from ``start`` (the top-left cell of the footprint).

        Parameters
        ----------
        start : (row, col)

        Returns
        -------
        CoveragePlan

        Raises
        ------
        DestinationError
            Start outside the map, on an obstacle, or where the footprint does not fit.

        Examples
        --------
        >>> import numpy as np, biasedmin as bm
        >>> from biasedmin.coverage import CoveragePlanner
        >>> planner = CoveragePlanner(bm.GridMap(np.ones((3, 4), bool), connectivity=4), policy="paper")
        >>> planner.plan((0, 0)).path[:5]
        [(0, 0), (0, 1), (0, 2), (0, 3), (1, 3)]
        """
        t0 = time.perf_counter()
        start = _check_start(self.grid, start, self._conf, self.tool)
        ws = Workspace(self.grid, self._cgrid, start, self.policy, self.tool, self.conn, self.field, self.config)
        objective = PlanTime(ws.cols, self.grid.resolution, self.config.speed, self.config.turn_rate)
        # the LP lanes' solve starts now in a child process, beside the portfolio's work, and is collected (or
        # killed) where the rank tours' gate decides (_lp_lanes); never left running, whatever happens meanwhile
        self._round_lp = self._round_job = None
        self._lp_job = self._lp_start(ws, objective)
        try:
            return self._plan(ws, objective, start, t0)
        finally:
            for job in (self._lp_job, self._round_job):
                if job is not None:
                    job.cancel()
            self._lp_job = self._round_job = None

    def _plan(self, ws: Workspace, objective: PlanTime, start: tuple[int, int], t0: float) -> CoveragePlan:
        """The strategies in turn on workspace ``ws`` (:meth:`plan`'s body)."""
        cfg = self.config
        # the paper's procedure is a candidate of the default policy: cheap (one compiled greedy run) and the
        # plan the others must beat
        paper = self._paper(start) if ws.pol_code == 1 and cfg.compare_paper else None
        inc = portfolio.incremental_plans(ws, objective)
        cands: dict[str, tuple] = {}
        own = "paper" if ws.pol_code == 0 else "incremental"
        # the policy's own plan; its full-field replay (global) only when kept, or when it is the only plan made
        made = self._incremental_kept(ws, inc) if inc.plan is None or self.field != "global" else None
        cands[own] = objective.key(inc.plan.path if inc.plan is not None else made[0])
        if paper is not None:
            cands["paper"] = objective.key(_flat(paper.path, ws.cols))
        tour, n_tours, self._skipped, self._budget_skips, self._runner_tours = None, 0, 0, 0, []
        lanes, self._lp_work = None, 0.0  # the LP lanes of the big maps (local rank tours, region tour)
        self._tour_work = self._region_work = 0.0  # counted work [us] of tours
        tours = self._tours_apply(ws)
        bar = min((c[0] for c in cands.values()), default=float("inf"))
        if tours and 2 * ws.n_reach <= cfg.sink_search:
            if paper is None:  # the rank tours' last resort starts from it (not a candidate itself)
                paper = self._paper(start, tool=1, connectivity=4)
            tour, n_tours = self._rank_tour(ws, inc, paper, objective, bar)
        elif tours and cfg.local_ranks > 0 and inc.plan is not None:  # big maps: the local cost matrix
            if self._lp_job is not None:  # the LP's axes forced in the local rank tours
                lanes = self._lp_collect(inc.work)
                self._lp_work = self._tour_work - inc.work  # the region tour's budget counts the LP's end so
            tour, n_tours = self._local_tour(ws, inc, objective, bar, lanes)
        named = {}  # the tours among the candidates, by name
        if tour is not None:
            cands[_tour_name(tour)] = objective.key(tour.path)
            named[_tour_name(tour)] = tour
        region = self._region_tour(ws, inc, objective, cands, tour.path if tour is not None else None, lanes)
        if region is not None:
            cands["region tour"] = objective.key(region.path)
            named["region tour"] = region
        starts = self._starts(ws, objective, cands, named)
        if cfg.reorder_rounds == 0 and not cfg.shortcuts:  # no pass: a runner-up cannot end lower (a candidate still)
            starts = starts[:1]
        plans = [(name, *self._start_plan(ws, inc, name, named.get(name), paper, made, start)) for name in starts]
        path_f, targets_f, covered, kept, tour = self._passes(ws, inc, objective, cands, plans)
        # LP rounding last, its integer step's child having run beside the tours and the passes: its walk (polished
        # by its own passes) replaces the plan only where its (T, revisits) is less, and nothing before it saw it
        # (no start, no counted work), so where it loses the plan is the one made without it, and T never rises
        rounded = self._lp_round(ws, objective, {**cands, kept: objective.key(path_f)})
        if rounded is not None:
            cands["LP rounding"] = objective.key(rounded)
            if objective.less(cands["LP rounding"], objective.key(path_f)):
                (path_f, targets_f, covered), kept, tour = _pieced(ws, rounded), "LP rounding", None
        return self._finish(ws, inc, kept, tour, n_tours, cands, path_f, targets_f, covered, t0)

    def _local_tour(self, ws: Workspace, inc: portfolio.IncrementalPlans, objective: PlanTime, bar: float,
                    lanes: np.ndarray | None) -> tuple:
        """Big maps: the local rank tours (:meth:`.rank_tour.TourSearch.run_local`, the incremental plan their
        guide), their labellings with the LP's ``lanes`` forced (None: plain): the tour kept (None: none below
        ``bar``) and the orders searched; their counted work (:func:`.rank_tour.local_work`) added to
        ``_tour_work`` (which counts the portfolio's too, as the dense rank tours' search does)."""
        cfg = self.config
        turn = sweeps.transit_turns(cfg, self.grid.resolution)
        search = TourSearch(ws.reach2, ws.s_flat, int(cfg.rank_tours), turn, objective, bar, None, lanes=lanes)
        tour, n_tours = search.run_local(inc.plan.path, int(cfg.local_ranks))
        self._skipped += search.skipped
        self._tour_work = max(self._tour_work, inc.work) + local_work(ws.n_reach, n_tours)
        return tour, n_tours

    def _lp_collect(self, spent: float) -> np.ndarray:
        """The big maps' LP axes (:meth:`_lp_big_start`), collected when the parent's work counted so far is
        ``spent``: the parent's second child takes the tiles still queued (:meth:`.lp_axes.TiledLP.help`) and the
        parent waits for both. Counted concurrent (``_tour_work``, where the plans after it start): the child
        alone until ``spent``, then the two children on the rest, ``max(spent, (W + spent) / 2)`` for the LP's
        estimated work W; decided from the estimates only, never the clock."""
        job, self._lp_job = self._lp_job, None
        tiled = self._lp_tiled  # a TiledLP (two children), as counted where it started
        with job:
            if self._lp_big_work > spent and tiled:
                job.help()
            lanes = job.result()
        # one child (one LP: lp_window 0 or a map in one tile) ends at its own estimate
        self._tour_work = max(spent, (self._lp_big_work + spent) / 2 if tiled else self._lp_big_work)
        return lanes

    def _starts(self, ws: Workspace, objective: PlanTime, cands: dict, named: dict) -> list[str]:
        """The names of the plans the passes start from: the ``RUNNERS`` distinct plans of least T before the
        passes, the candidates' and the rank searches' runner-up tours (:meth:`.rank_tour.TourSearch.runner_ups`)
        together, least T first (revisits breaking ties, the candidates' order then), those after the first only
        within ``RUNNER_GAP`` of its T; each runner-up tour among them becomes a candidate, ``"rank tour #2"`` and
        so on (``named`` gets its tour). The small maps only (the dense rank tours'): elsewhere the best alone."""
        # one start where the passes never run, and on the big maps (beyond the dense rank tours' sink_search // 2
        # cells): their passes' allowance is half the budget left, not the floors, and a second start gained nothing
        # there (25k / 50k offices, 32k furnished plan, 24k hall) at up to 1.2 s more counted work
        if ws.pol_code != 1 or self.tool != 1 or self.conn != 4 or 2 * ws.n_reach > self.config.sink_search:
            return [min(cands, key=lambda n: _Key(cands[n]))]
        pool = list(cands.items())
        extra = {}
        for i, t in enumerate(self._runner_tours):  # the first is the tour kept, where the search kept one
            name = _tour_name(t).replace("rank tour", f"rank tour #{i + 1}", 1)  # "rank tour #2 + incremental"
            extra[name] = t
            pool.append((name, objective.key(t.path)))
        pool.sort(key=lambda x: _Key(x[1]))  # stable: of equal keys the candidates' order
        chosen: list[tuple[str, np.ndarray | None]] = []
        for name, key in pool:
            if chosen and key[0] > RUNNER_GAP * pool[0][1][0]:
                break  # too slow before the passes (the winners were within 0.5 %: README)
            t = named.get(name, extra.get(name))
            path = None if t is None else t.path
            if path is not None and any(p is not None and np.array_equal(path, p) for _, p in chosen):
                continue  # the same walk again: the tour kept, or a region tour's
            chosen.append((name, path))
            if len(chosen) >= max(1, RUNNERS):
                break
        for name, _ in chosen:
            if name in extra:
                cands[name], named[name] = objective.key(extra[name].path), extra[name]
        return [name for name, _ in chosen]

    def _start_plan(self, ws: Workspace, inc: portfolio.IncrementalPlans, name: str, tour: Tour | None,
                    paper: CoveragePlan | None, made: tuple | None, start: tuple[int, int]) -> tuple:
        """Candidate ``name``'s plan as the passes take it (``field="global"``: replayed with the full field):
        its tour (None for the incremental plan and the paper's) and (flat path, targets, covered mask)."""
        if name == "paper" and ws.pol_code == 1:
            if self.field == "global":
                paper = self._paper(start, field="global")
            return None, (_flat(paper.path, ws.cols), _flat(paper.targets, ws.cols), paper.covered)
        if name not in ("incremental", "paper"):
            if self.field == "global":
                tour = self._replay_tour(ws, inc, tour)
            covered = np.zeros(ws.rows * ws.cols, dtype=bool)
            covered[tour.path] = True
            return tour, (tour.path, tour.targets, covered.reshape(ws.rows, ws.cols))
        return None, made if made is not None else self._incremental_kept(ws, inc)

    def _passes(self, ws: Workspace, inc: portfolio.IncrementalPlans, objective: PlanTime, cands: dict,
                plans: list) -> tuple:
        """The passes (:meth:`_passes_from`) on each start of ``plans`` (name, tour, (flat path, targets, covered
        mask)), least T first: the first within the whole allowance (:func:`passes_allowance`), each runner-up
        within ``RUNNER_SHARE`` of it; the plan of least T they end at (a runner-up's only where strictly less).
        The plan, the name kept (the start's, then its passes') and the start's tour. ``_pass_work``,
        ``_pass_allowance`` and ``_cheap_allowance`` are the kept start's; ``_runner_work`` holds every start's
        (name, counted work, allowance, T [s] its passes end at), in turn."""
        best, self._runner_work = None, []
        for j, (name, tour, plan) in enumerate(plans):
            *out, kept = self._passes_from(ws, inc, objective, cands, name, plan, 1.0 if j == 0 else RUNNER_SHARE)
            self._runner_work.append((name, sum(w for _, w, _ in self._pass_work), self._pass_allowance,
                                      objective.key(out[0])[0]))
            if best is None or objective.less(objective.key(out[0]), objective.key(best[0][0])):
                best = (out, kept, tour, self._pass_work, self._pass_allowance, self._cheap_allowance)
        out, kept, tour, self._pass_work, self._pass_allowance, self._cheap_allowance = best
        return (*out, kept, tour)

    def _passes_from(self, ws: Workspace, inc: portfolio.IncrementalPlans, objective: PlanTime, cands: dict,
                     kept: str, plan: tuple, scale: float = 1.0) -> tuple:
        """The passes over plan ``plan`` (flat path, targets, covered mask), named ``kept``: ``PASS_ORDER`` in
        cycles (:meth:`_cycles`), each a candidate kept where its T is less (:meth:`_reorder`, :meth:`_shortcuts`),
        within ``scale`` times one allowance of counted work (:func:`passes_allowance`); then, where they stop,
        the cheap-turn pass (:meth:`_cheap_turns`) within its own allowance (:func:`cheap_allowance`), and where it kept
        a plan the cycles again on what is left. The plan and the name kept."""
        cfg = self.config
        # (pass, counted work, kept a plan) in turn; their allowance, the cheap-turn pass's part of it
        self._pass_work, self._pass_allowance, self._cheap_allowance = [], 0.0, 0.0
        self._spent = 0.0  # the counted work [us] of the plans made before the passes
        if ws.pol_code != 1 or self.tool != 1 or self.conn != 4:
            return (*plan, kept)
        order = [p for p in PASS_ORDER if (p == "reorder" and cfg.reorder_rounds > 0) or (p == "shortcuts" and
                                                                                        cfg.shortcuts)]
        # the plans made before counted: the portfolio's, the rank tours' (which count the portfolio's too), the
        # region tours' (a runner-up's share is of the same allowance: the passes' floors, measured in README), the
        # big maps' LP lanes (the dense rank tours' count theirs)
        spent = self._spent = max(lp_axes.before_tours(inc.work, self._lp_work), self._tour_work) + self._region_work
        shares = {p: scale * a for p, a in passes_allowance(ws.n_reach, spent, tuple(order)).items()}
        left = sum(shares.values())
        # the cheap-turn pass after the others stop, from the plan they end at: where it keeps nothing the plan is
        # theirs, so its T is never above theirs
        # the floor on the small maps only: the big maps' estimates were set from their process time (BIG_*,
        # local_work), so there the pass takes what their budget has left, and nothing where none is
        floor = CHEAP_FLOOR if 2 * ws.n_reach <= cfg.sink_search else 0.0
        cheap = scale * cheap_allowance(ws.n_reach, spent, self._region_work, left / scale, floor) \
            if len(order) == 2 else 0.0
        self._pass_allowance, self._cheap_allowance = left + cheap, cheap
        plan, kept, left = self._cycles(ws, objective, cands, kept, plan, order, shares, left)
        if cheap > 0:
            before = kept
            *plan, kept, work = self._cheap_turns(ws, objective, cands, kept, tuple(plan), cheap)
            self._pass_work.append(("cheap turns", work, kept != before))
            if kept != before:
                plan, kept, _ = self._cycles(ws, objective, cands, kept, plan, order, None, left + cheap - work)
        return (*plan, kept)

    def _cycles(self, ws: Workspace, objective: PlanTime, cands: dict, kept: str, plan: tuple, order: list,
                shares: dict | None, left: float) -> tuple:
        """The passes ``order`` over ``plan`` in turn, repeated up to ``PASS_CYCLES`` times while a pass keeps a
        plan, within ``left`` counted work [us], the first cycle's passes each within its ``shares`` (None: the
        whole of ``left``); the plan, the name kept and the allowance left."""
        idle = 0  # passes in a row that kept nothing
        # a pass alone is not repeated: its own loop ends where it stops paying
        for i in range(len(order) * (PASS_CYCLES if len(set(order)) > 1 else 1)):
            name = order[i % len(order)]
            # the allowance spent, or (after the first cycle) a pass kept nothing: the next one would see the plan
            # it made itself
            if left <= 0 or (i >= len(order) and idle >= len(order) - 1):
                break
            # the first cycle: each pass within its own share (a pass that ends early leaves its rest to the
            # cycles after it); then what is left
            allow = min(left, shares[name]) if i < len(order) and shares is not None else left
            run = self._reorder if name == "reorder" else self._shortcuts
            before = kept
            *plan, kept, work = run(ws, objective, cands, kept, tuple(plan), allow)
            self._pass_work.append((name, work, kept != before))
            idle = 0 if kept != before else idle + 1
            left -= work
        return tuple(plan), kept, left

    def _reorder(self, ws: Workspace, objective: PlanTime, cands: dict, kept: str, plan: tuple,
                 left: float) -> tuple:
        """The kept plan ``plan`` (flat path, targets, covered mask) with its coverage pieces re-ordered
        (:mod:`.reorder`) within ``left`` counted work [us]: a candidate, ``kept + " + reorder"``, kept where its
        T is less (the pieces' first cells its targets); the plan, the name kept and the work counted."""
        cfg = self.config
        turn = sweeps.transit_turns(cfg, self.grid.resolution)
        field_to = None
        if self.field == "global":  # every transit from a full BMC equilibrium on the state graph: the same walk
            from ..solve import solve

            sg = RT.state_graph(ws.reach2, turn)

            def field_to(state: int) -> np.ndarray:
                d = np.asarray(solve(sg, [state], method="event").distances)
                return np.where(np.isfinite(d), d, float(RT.INF)).astype(np.int64)
        scale = BIG_REORDER if 2 * ws.n_reach > cfg.sink_search else 1.0  # its estimates, measured on big maps
        out, info = reorder.reorder_pieces(ws.reach2, np.asarray(plan[0], dtype=np.int64), turn, objective,
                                           int(cfg.reorder_rounds), left / scale, ws.n_reach <= reorder.DENSE_MAX,
                                           field_to=field_to)
        if info.rounds == 0:
            return (*plan, kept, info.work * scale)
        return (*_pieced(ws, out), _add_name(cands, kept, " + reorder", objective.key(out)), info.work * scale)

    def _shortcuts(self, ws: Workspace, objective: PlanTime, cands: dict, kept: str, plan: tuple,
                   left: float) -> tuple:
        """The kept plan ``plan`` (flat path, targets, covered mask) with its redundant stretches replaced by
        shorter transits (:mod:`.shortcut`) within ``left`` counted work [us]: a candidate, ``kept + " +
        shortcuts"``, kept where its T is less (the targets those of its pieces, as the reorder pass's); the plan,
        the name kept and the work counted."""
        turn = sweeps.transit_turns(self.config, self.grid.resolution)
        scale = BIG_SHORTCUTS if 2 * ws.n_reach > self.config.sink_search else 1.0  # as the reorder pass's
        out, info = shortcut.shortcut_path(ws.reach2, np.asarray(plan[0], dtype=np.int64), turn, objective,
                                           left / scale,
                                           field_to=_full_fields(ws.reach2, turn) if self.field == "global" else None)
        if info.splices == 0:
            return (*plan, kept, info.work * scale)
        return (*_pieced(ws, out), _add_name(cands, kept, " + shortcuts", objective.key(out)), info.work * scale)

    def _cheap_turns(self, ws: Workspace, objective: PlanTime, cands: dict, kept: str, plan: tuple,
                     left: float) -> tuple:
        """The kept plan ``plan`` (flat path, targets, covered mask) re-ordered (:mod:`.reorder`, within
        ``CHEAP_REORDER`` of ``left`` counted work [us]) and shortcut (:mod:`.shortcut`, the rest) with a quarter
        turn priced ``CHEAP_K`` x its true time, in their objective and their transits' turns: where the lesser of
        the two by the TRUE key (``objective``) is less than the plan's, a candidate, ``kept + " + cheap turns"``,
        kept (the targets those of its pieces); the plan, the name kept and the work counted."""
        cfg = self.config
        cheap = cfg.replace(turn_rate=cfg.turn_rate / CHEAP_K)
        price = PlanTime(ws.cols, self.grid.resolution, cfg.speed, cheap.turn_rate)
        turn = sweeps.transit_turns(cheap, self.grid.resolution)
        big = 2 * ws.n_reach > cfg.sink_search
        s_r, s_s = (BIG_REORDER, BIG_SHORTCUTS) if big else (1.0, 1.0)  # their estimates, as the passes' own
        field_to = _full_fields(ws.reach2, turn) if self.field == "global" else None
        path = np.asarray(plan[0], dtype=np.int64)
        mid, info = reorder.reorder_pieces(ws.reach2, path, turn, price, int(cfg.reorder_rounds),
                                           CHEAP_REORDER * left / s_r, ws.n_reach <= reorder.DENSE_MAX,
                                           field_to=field_to)
        work, out = info.work * s_r, mid
        if work < left:  # the shortcut part on what the reorder part left (a pass runs once even on nothing)
            out, info = shortcut.shortcut_path(ws.reach2, mid, turn, price, (left - work) / s_s, field_to=field_to)
            work += info.work * s_s
        best, key = path, objective.key(path)
        for p in (mid, out):  # the true key decides, never the cheap price's
            k = objective.key(p)
            if objective.less(k, key):
                best, key = p, k
        if best is path:
            return (*plan, kept, work)
        return (*_pieced(ws, best), _add_name(cands, kept, " + cheap turns", key), work)

    def _incremental_kept(self, ws: Workspace, inc: portfolio.IncrementalPlans) -> tuple:
        """The incremental plan kept (replayed with the full field for ``field="global"``): flat path and
        targets, covered mask."""
        if self.field != "global":
            return inc.plan.path, inc.plan.targets, inc.plan.covered.reshape(ws.rows, ws.cols)
        rm = ws.rooms_of(inc.weights["room_width"])
        w = inc.weights
        return plan_global(self._cgrid, ws.s_flat, self.tool, ws.coverable, ws.reach2, _steering(ws, w, inc.home),
                           rm.region.reshape(ws.rows, ws.cols),
                           ws.replay_rooms(rm, inc.plan) if inc.plan is not None else None)

    def _paper(self, start: tuple[int, int], tool: int | None = None, connectivity: int | None = None,
               field: str = "incremental") -> CoveragePlan:
        """The paper's procedure from ``start`` (its rule takes no weights; the robot's figures are kept)."""
        # its transits stay as planned: a candidate is compared as planned, the kept plan's are rerouted once
        cfg = CoverageConfig(speed=self.config.speed, turn_rate=self.config.turn_rate, cost_transits=False)
        return CoveragePlanner(self.grid, cfg, policy="paper", tool=self.tool if tool is None else tool,
                               connectivity=self.conn if connectivity is None else connectivity,
                               field=field).plan(start)

    def _rank_tour(self, ws: Workspace, inc: portfolio.IncrementalPlans, paper: CoveragePlan,
                   objective: PlanTime, bar: float) -> tuple:
        """The rank tour kept (a :class:`.tour_plan.Tour`, or None: none has a T below ``bar``) and the number of
        orders searched."""
        cols = ws.cols
        paper_flat = (_flat(paper.path, cols), _flat(paper.targets, cols))
        finish, weightings = None, ()
        if inc.plan is not None:
            def finish(prefix: np.ndarray, w: dict | None) -> KernelPlan:
                """The plan on from the end of a rank tour's ``prefix`` (covered): the incremental planner with
                weighting ``w`` (and the kept sink), or the paper's procedure for ``None``."""
                unc = ws.uncov0.copy()
                unc[prefix] = 0
                if w is not None:
                    return ws.run(inc.home, w, int(prefix[-1]), unc)
                return ws.run_paper(int(prefix[-1]), unc)
            # the kept weighting first, then the portfolio's others
            base = ws.cfg.weights
            weightings = [inc.weights] + [w for w in [base, *({**base, **a} for a in ws.cfg.alt_weights)]
                                          if w != inc.weights]
        turn = sweeps.transit_turns(ws.cfg, self.grid.resolution)
        # the plain labellings' matrices and orders, the same with any lanes: made here while the LP child solves
        ahead = PlainAhead(ws.reach2, ws.s_flat, int(ws.cfg.rank_tours), turn)
        lanes, lp_work, lp_skip = self._lp_lanes(ws, objective, inc.work, ahead.step if LP_WAIT_AHEAD else None)
        search = TourSearch(ws.reach2, ws.s_flat, int(ws.cfg.rank_tours), turn, objective, bar,
                            turns_moves(inc.plan.path)[0] if inc.plan is not None else None,
                            (finish, weightings), paper_flat,
                            spent=lp_axes.before_tours(inc.work, lp_work),  # the budget counts the portfolio, the LP
                            runners=RUNNERS, lanes=lanes)
        tour, tried = search.run(ahead)
        self._skipped, self._budget_skips, self._tour_work = search.skipped, search.budget_skips + lp_skip, \
            search.spent
        self._runner_tours = search.runner_ups()
        return tour, tried

    def _lp_lanes(self, ws: Workspace, objective: PlanTime, spent: float,
                  idle: Callable[[float], Any] | None = None) -> tuple:
        """The dense rank tours' forced lane axes (:func:`.lp_axes.lp_axes`, ``lp_threshold``) on maps of at most
        ``lp_lanes`` cells (the big maps': :meth:`_lp_big_start`, :meth:`_lp_collect`), where the work
        counted before (``spent``) and the LP's estimated work (:func:`.lp_axes.lp_work`) stay within
        ``lp_axes.LP_SHARE`` of the planning budget: the axes (None: not made), the LP's counted work [us] and the
        budget skips (1 where it did not fit). While the LP's child has not answered, ``idle`` (work that does not
        depend on the LP, given the work counted before the rank tours; None where it has nothing left) runs step
        by step: only the wall time changes, as nothing decided depends on how many steps it made."""
        cfg, n = self.config, ws.n_reach
        # started by plan() (None: not started); left in _lp_job, which plan() kills at its end, whatever happens
        # here or later
        job = self._lp_job
        if cfg.lp_lanes == 0 or n > cfg.lp_lanes or cfg.rank_tours == 0:
            if job is not None:
                job.cancel()
            return None, 0.0, 0
        work = lp_axes.lp_work(ws.reach2)  # the dense rank tours' maps: the whole map's LP
        if not _lp_fits(n, spent, work):
            if job is not None:
                job.cancel()
            return None, 0.0, 1
        if job is None:  # not started early (a direct call): solved here
            job = self._lp_job = _lp_solve.Job.here(*self._lanes_call(ws, objective))
        while idle is not None and not job.ready() and idle(lp_axes.before_tours(spent, work)) is not None:
            pass
        lanes, self._round_lp = job.result()  # the LP's optimum for LP rounding (_lanes_call), or None
        if self._round_lp is not None:  # its integer step starts now, beside the rank and region tours
            self._round_job = self._round_start(ws)
        return lanes, work, 0

    def _tours_apply(self, ws: Workspace) -> bool:
        """Whether the rank and region tours run on workspace ``ws``: the default policy, tool 1, 4-connected moves,
        no regions given, ``rank_tours`` > 0 (:meth:`_plan` and :meth:`_lp_start` ask alike)."""
        cfg = self.config
        return cfg.rank_tours > 0 and ws.pol_code == 1 and self.tool == 1 and self.conn == 4 and cfg.regions is None

    def _lp_start(self, ws: Workspace, objective: PlanTime) -> _lp_solve.Job | None:
        """The LP lanes' :func:`.lp_axes.lp_axes` started in a child process (:class:`._lp_solve.Job`) where
        :meth:`_lp_lanes` will be asked for them (the rank tours run, see :meth:`_plan`, on a map of at most
        ``lp_lanes`` cells) and its gate can admit them (the LP's estimated work alone within its share); a
        job run in-process at collection where the LP's estimated work is below ``LP_FORK_US``; else None.
        The gate and the work counted are :meth:`_lp_lanes`' as before, so the plans are the same."""
        cfg, n = self.config, ws.n_reach
        self._lp_big_work, self._lp_tiled = 0.0, False
        if not self._tours_apply(ws):
            return None
        if 2 * n > cfg.sink_search:  # the big maps: the LP per window, on both cores
            return self._lp_big_start(ws, objective)
        if cfg.lp_lanes == 0 or n > cfg.lp_lanes:
            return None
        work = lp_axes.lp_work(ws.reach2)
        if not _lp_fits(n, 0.0, work):  # the gate will say no
            return None
        if work < LP_FORK_US:
            return _lp_solve.Job.here(*self._lanes_call(ws, objective))
        return _lp_solve.Job(*self._lanes_call(ws, objective))

    def _lanes_call(self, ws: Workspace, objective: PlanTime) -> tuple:
        """The small maps' LP lanes solve, (function, arguments...), whose value is (axes, the LP's optimum or
        None): where LP rounding will run (:meth:`_round_admits`) :func:`.lp_round.lanes_and_lp`, the axes and the
        optimum, which LP rounding then takes instead of solving the same LP again; else :func:`.lp_axes.lp_axes`'
        axes alone (:func:`_axes_only`)."""
        args = (ws.reach2, ws.s_flat, objective, float(self.config.lp_threshold))
        if self._round_admits(ws):
            from . import lp_round  # here, not at the top: only where it runs

            return (lp_round.lanes_and_lp, *args)
        return (_axes_only, *args)

    def _lp_big_start(self, ws: Workspace, objective: PlanTime) -> _lp_solve.Job | lp_axes.TiledLP | None:
        """The big maps' LP lanes (beyond ``sink_search // 2`` cells, at most ``lp_big``, the local rank tours
        on): :func:`.lp_axes.lp_axes` per ``lp_window`` tile grown by ``lp_margin``, started now in a child process
        (:class:`.lp_axes.TiledLP`; one LP, ``lp_window=0`` or a map in one tile: a :class:`._lp_solve.Job`),
        where its estimated work (:func:`.lp_axes.lp_work` + ``BIG_LP_CHILD`` per child, ``_lp_big_work``), counted
        as concurrent (see ``BIG_LP_SHARE``), ends within ``BIG_LP_SHARE`` of the planning budget: decided from the
        estimates only; where it is admitted the parent always waits for it (:meth:`_lp_collect`). Else None."""
        cfg, n = self.config, ws.n_reach
        if cfg.lp_big == 0 or n > cfg.lp_big or cfg.local_ranks == 0:
            return None
        window = (int(cfg.lp_window), int(cfg.lp_margin)) if cfg.lp_window > 0 else None
        tiled = window is not None and len(lp_axes.window_tiles(ws.reach2, window)) >= 2
        work = lp_axes.lp_work(ws.reach2, window) + (2 if tiled else 1) * BIG_LP_CHILD  # each child imports HiGHS
        # tiled: the LP alone in its child while the portfolio plans, then shared by two children; else one child
        end = (work + portfolio.US_PLAN_CELL * n) / 2 if tiled else work
        if end > BIG_LP_SHARE * sweeps.planning_budget(n):
            return None
        self._lp_big_work, self._lp_tiled = work, tiled
        if not tiled:
            return _lp_solve.Job(lp_axes.lp_axes, ws.reach2, ws.s_flat, objective, float(cfg.lp_threshold), window)
        return lp_axes.TiledLP(ws.reach2, ws.s_flat, objective, float(cfg.lp_threshold), window)

    def _region_tour(self, ws: Workspace, inc: portfolio.IncrementalPlans, objective: PlanTime, cands: dict,
                     tour_path: np.ndarray | None, lanes: np.ndarray | None = None) -> Tour | None:
        """The best region tour (:mod:`.sweeps`) on maps of ``region_cells`` to ``region_max`` cells, its regions
        cut along the incremental plan, then along the rank tour ``tour_path`` where its counted work still
        fits, each then polished across its regions (:meth:`.sweeps.RegionTour.polish`) where the budget has room
        left; its lanes with the LP's axes ``lanes`` forced (None: none); None where it is off, over its work
        allowance, or cannot win (bound)."""
        cfg = self.config
        if (cfg.region_cells == 0 or ws.pol_code != 1 or self.tool != 1 or self.conn != 4 or cfg.regions is not None
                or inc.plan is None or not max(cfg.region_cells, cfg.sink_search // 2) < ws.n_reach <= cfg.region_max):
            return None
        size = sweeps.region_size(ws.n_reach, int(cfg.region_cells))
        search = sweeps.RegionTour(ws.reach2, ws.s_flat, sweeps.transit_turns(cfg, self.grid.resolution), size,
                                   sweeps.KICKS, lanes)
        bar = min(c[0] for c in cands.values())
        if sweeps.time_floor(objective, ws.n_reach, sweeps.fewest_lanes(ws.reach2)) >= bar:  # no walk can win
            self._skipped += 1
            return None
        ranks = search.labels()
        work = sweeps.region_work(ws.reach2, ranks[2].size, size, sweeps.KICKS)
        # the incremental plan first: the better guide on 27 of 30 open floor plans (the local rank tour: 22)
        guides = [inc.plan.path] + ([tour_path] if tour_path is not None else [])
        # the same planning budget as the rank tours', less what the portfolio's plans already counted
        best, left = None, sweeps.planning_budget(ws.n_reach) - lp_axes.before_tours(inc.work, self._lp_work)
        outs = []
        for guide in guides:
            if work > left:
                self._budget_skips += 1
                continue
            left -= work
            self._region_work += work
            outs.append(search.plan(guide, ranks))
        # then each tour polished across its regions where the budget still has room (after the guides, so
        # that it never takes a guide's place), on local matrices of local_ranks and 4 x local_ranks successors;
        # the best of them all is the candidate
        tours = list(outs)
        for k in sweeps.polish_ranks(int(cfg.local_ranks)):
            sp = None
            for out in tours:
                if sweeps.polish_work(ws.n_reach, k) > left:
                    break
                left -= sweeps.polish_work(ws.n_reach, k)
                self._region_work += sweeps.polish_work(ws.n_reach, k)
                sp = search.local_matrix(ranks, k) if sp is None else sp
                outs.append(search.polish(out, sp))
        for out in outs:
            if best is None or objective.less(objective.key(out.path), objective.key(best.path)):
                best = out
        return best

    def _lp_round(self, ws: Workspace, objective: PlanTime, cands: dict) -> np.ndarray | None:
        """LP rounding's walk (:func:`.lp_round.lp_round_walk`, polished by its own reorder and shortcut passes
        without a limit: its merged pieces are far from what those make of them, the small-room plan 0.867 ->
        0.789 x greedy's T with 372k us of counted reorder work, 0.818 within the planner's passes' allowance),
        flat cells, on maps of 2 to ``lp_round`` cells (the default policy, tool 1, 4-connected moves, the
        incremental field, no regions), open enough (``ROUND_OPEN``), where the time floor
        (:func:`.sweeps.time_floor`) is below the least T of the candidates ``cands``; on the dense rank tours'
        maps only from the LP lanes' optimum (:meth:`_lanes_call`), its integer step started in a child process
        when they were collected (:meth:`_round_start`) and collected here, after the passes (:meth:`_plan`:
        nothing before it sees its walk, so its work is counted nowhere; arena's merge and polish: 0.05-0.1 s of
        process time). None where it is off, cannot win, or HiGHS found no integer cover within its nodes."""
        from . import lp_round  # here, not at the top: only where it runs

        cfg = self.config
        lp, self._round_lp = self._round_lp, None  # the LP lanes' optimum where they solved it (_lanes_call)
        job, self._round_job = self._round_job, None  # its integer step, started with it (_round_start)
        # on the dense rank tours' maps only with the LP lanes' optimum: where their gate refused the LP (its
        # estimated work over its share of the budget), LP rounding's own solve of the same LP would not fit either
        admitted = self._round_admits(ws) and (lp is not None or 2 * ws.n_reach > cfg.sink_search)
        floor = sweeps.time_floor(objective, ws.n_reach, sweeps.fewest_lanes(ws.reach2)) if admitted else 0.0
        if not admitted or floor >= min(c[0] for c in cands.values()):
            if job is not None:
                job.cancel()
            self._skipped += int(admitted)  # admitted: no walk can win
            return None
        grid = GridMap(ws.reach2, connectivity=4, resolution=self.grid.resolution)
        try:
            walk = lp_round.lp_round_walk(grid, divmod(int(ws.s_flat), ws.cols), cfg.speed, cfg.turn_rate,
                                          polish=True, config=cfg, lp=lp, cover=job)
        except ConvergenceError:  # a solver's budget: no candidate, the plans before it stand
            return None
        return walk.path[:, 0] * ws.cols + walk.path[:, 1]

    def _round_start(self, ws: Workspace) -> Any:
        """LP rounding's integer step (:class:`.lp_round.CoverJob`) started from the LP lanes' optimum, in a child
        process beside the rank and region tours and the passes; :meth:`_lp_round` collects it or kills it. The
        walk is the same as that of one started there (counts, not the clock, end its solves)."""
        from . import lp_round  # here, not at the top: only where it runs

        grid = GridMap(ws.reach2, connectivity=4, resolution=self.grid.resolution)
        return lp_round.CoverJob(grid, divmod(int(ws.s_flat), ws.cols), self.config.speed, self.config.turn_rate,
                                 lp=self._round_lp)

    def _round_admits(self, ws: Workspace) -> bool:
        """Whether LP rounding may run on workspace ``ws`` (:meth:`_lp_round`): ``lp_round`` on, a map of 2 to
        ``lp_round`` cells, the default policy, tool 1, 4-connected moves, the incremental field, no regions, and
        open enough (``ROUND_OPEN``; a map of small rooms is where it lost). Cheap: one erosion of the map."""
        cfg = self.config
        if (cfg.lp_round == 0 or not 2 <= ws.n_reach <= cfg.lp_round or ws.pol_code != 1 or self.tool != 1
                or self.conn != 4 or self.field != "incremental" or cfg.regions is not None):
            return False
        from scipy import ndimage  # here, not at the top: scipy.ndimage adds ~0.3 s to every CLI start

        return float(ndimage.binary_erosion(ws.reach2, np.ones((5, 5), bool)).sum()) >= ROUND_OPEN * ws.n_reach

    def _replay_tour(self, ws: Workspace, inc: portfolio.IncrementalPlans, tour: Tour) -> Tour:
        """``field="global"``: the same rank order, every transit following a full BMC equilibrium; the
        planner after a splice's cut replayed with the full field. The tour with that path and targets."""
        from ..solve import solve

        rows, cols = ws.rows, ws.cols
        sg = RT.state_graph(ws.reach2, tour.turn_cost)

        def full_field(state: int) -> np.ndarray:
            d = np.asarray(solve(sg, [state], method="event").distances)
            return np.where(np.isfinite(d), d, float(RT.INF)).astype(np.int64)

        done = None
        sp = tour.splice
        if sp is not None and not sp.rank_tour_first:  # the paper's procedure with the full field, then the tour
            pg = self._paper(ws.start, tool=1, connectivity=4, field="global")
            pre = _flat(pg.path[: sp.cut], cols)
            pre_t = _flat(pg.targets[: sp.n_targets], cols)
            done = np.zeros(rows * cols, dtype=bool)
            done[pre] = True
            suf, suf_t, _ = RT.walk(ws.reach2, int(pre[-1]), tour.order, tour.turn_cost, full_field, covered0=done)
            path_g, targets_g = np.concatenate([pre, suf[1:]]), np.concatenate([pre_t, suf_t])
        else:
            path_g, targets_g, _ = RT.walk(ws.reach2, ws.s_flat, tour.order, tour.turn_cost, full_field)
        if sp is not None and sp.rank_tour_first:  # the planner after the cut replayed with the full field
            cut, n_pre, suffix = sp.cut, sp.n_targets, sp.suffix
            end = int(path_g[cut - 1])
            if sp.weights is None:
                rest, rest_t, _ = plan_global(self._cgrid, end, 1, ws.coverable, ws.reach2,
                                              Steering(home=np.zeros(rows * cols)), np.full((rows, cols), -1),
                                              done=path_g[:cut])
            else:
                w_s = sp.weights
                rm = ws.rooms_of(w_s["room_width"])
                rest, rest_t, _ = plan_global(self._cgrid, end, self.tool, ws.coverable, ws.reach2,
                                              _steering(ws, w_s, inc.home), rm.region.reshape(rows, cols),
                                              ws.replay_rooms(rm, suffix), done=path_g[:cut])
            path_g = np.concatenate([path_g[:cut], np.asarray(rest[1:], dtype=np.int64)])
            targets_g = np.concatenate([targets_g[:n_pre], np.asarray(rest_t, dtype=np.int64)])
        return dataclasses.replace(tour, path=path_g, targets=targets_g)

    def _finish(self, ws: Workspace, inc: portfolio.IncrementalPlans, kept: str, tour: Tour | None, n_tours: int,
                cands: dict, path_f: Any, targets_f: Any, covered: np.ndarray, t0: float) -> CoveragePlan:
        """The plan kept, measured."""
        grid, cfg = self.grid, self.config
        transit = None
        if grid.costs is not None:  # the transits follow the cost field (issue 21), measured before and after
            path_f, covered, transit = transits.reroute(self._cgrid, grid, path_f, covered, self.tool,
                                                        cfg.cost_transits)
        path, targets = grid.cell_of(np.asarray(path_f)), grid.cell_of(np.asarray(targets_f))
        metrics = coverage_metrics(grid, path, tool=self.tool, reachable=ws.coverable, speed=cfg.speed,
                                   turn_rate=cfg.turn_rate, connectivity=self.conn)
        # a reordered incremental plan sweeps the same rooms' planned pieces, in another order
        rooms_kept = ws.plan_max > 0 and kept.split(" + ")[0] == "incremental" and set(kept.split(" + ")[1:]) <= {
            "reorder", "shortcuts"}
        choice = inc.plan.choice if rooms_kept else None
        metrics.update(compute_time_s=time.perf_counter() - t0, policy=self.policy, field=self.field,
                       tool=self.tool, connectivity=self.conn, n_targets=len(targets),
                       rooms_planned=int((choice >= 0).sum()) if rooms_kept else 0,
                       rooms_exact=int((choice == K.EXACT).sum()) if rooms_kept else 0,
                       sinks_tried=inc.n_sinks, weightings_tried=inc.n_weights, weights=dict(inc.weights),
                       planner=kept, candidates={n: c[0] for n, c in cands.items()}, bound_skips=self._skipped,
                       budget_skips=self._budget_skips,
                       ranks=tour.ranks if tour is not None else 0, rank_tours_tried=n_tours)
        if transit is not None:
            metrics.update(transit)
        return CoveragePlan(path=path, covered=covered, reachable=ws.coverable,
                            unreachable=grid.free & ~ws.coverable, targets=targets, metrics=metrics, grid=grid,
                            tool=self.tool)


def cover(grid: GridMap, start: Any, policy: str = "smooth", tool: int = 1, connectivity: int | None = None,
          field: str = "incremental", *, config: CoverageConfig | None = None, **options: Any) -> CoveragePlan:
    """Plan a complete coverage path with biased min-consensus: ``CoveragePlanner(grid, config, ...).plan(start)``.

    Parameters
    ----------
    grid : GridMap
        The map (True = free). Not modified.
    start : (row, col)
        Start cell: the top-left cell of the robot's ``tool x tool`` footprint.
    policy, tool, connectivity, field
        See :class:`CoveragePlanner`.
    config : CoverageConfig, optional
        Tuning weights and the robot's figures (default: ``CoverageConfig()``).
    **options
        Fields of :class:`CoverageConfig` overriding ``config`` (``speed=0.5``, ``rank_tours=0``, ...); checked
        like the config. A name that is no field is a TypeError, as for any function; one that no longer
        exists (``omega``, ``overlap_guard``) is a :class:`~biasedmin.errors.ParameterError` saying what replaced it.

    Returns
    -------
    CoveragePlan

    Raises
    ------
    DestinationError
        Start outside the map, on an obstacle, or where the footprint does not fit.
    MapFormatError
        A map with no free cell, or a tool larger than any free region.
    ParameterError
        Unknown policy/field, bad tool size or connectivity, a bad or unknown option.

    Examples
    --------
    >>> import numpy as np, biasedmin as bm
    >>> free = np.ones((5, 7), bool); free[2, 2:5] = False
    >>> plan = bm.cover(bm.GridMap(free, connectivity=4), (0, 0))
    >>> plan.metrics["coverage_ratio"], int(plan.covered.sum())
    (1.0, 32)
    >>> paper = bm.cover(bm.GridMap(free, connectivity=4), (0, 0), policy="paper")
    >>> paper.path[:4]
    [(0, 0), (0, 1), (0, 2), (0, 3)]
    """
    for name, why in REMOVED.items():
        if name in options:
            raise ParameterError(f"cover() no longer takes {name}=: {why}")
    fields = {f.name for f in dataclasses.fields(CoverageConfig)}
    for name in options:
        if name not in fields:  # as Python says it for any function: not a coverage option at all
            raise TypeError(f"cover() got an unexpected keyword argument {name!r} (not a field of CoverageConfig: "
                            f"{sorted(fields)})")
    if config is not None and not isinstance(config, CoverageConfig):
        raise ParameterError(f"config must be a CoverageConfig, got {type(config).__name__}")
    cfg = (config or CoverageConfig()).replace(**options) if options else config
    return CoveragePlanner(grid, cfg, policy=policy, tool=tool, connectivity=connectivity, field=field).plan(start)


class _Key(tuple):
    """A plan's (T, revisits), ordered as :meth:`PlanTime.less` (times within 1e-9 relative are equal)."""

    def __lt__(self, other: tuple) -> bool:
        return PlanTime.less(self, other)


def _lp_fits(n_reach: int, spent: float, work: float) -> bool:
    """The LP lanes' gate: the work counted before (``spent``, 0 when asked before the planning) and the LP's
    estimated ``work`` [us] within ``lp_axes.LP_SHARE`` of the planning budget of ``n_reach`` cells."""
    return lp_axes.before_tours(spent, work) <= lp_axes.LP_SHARE * sweeps.planning_budget(n_reach)


def passes_allowance(n_reach: int, spent: float = 0.0, passes: tuple = ("reorder", "shortcuts")) -> dict:
    """The counted work [us] each pass over the kept plan (``passes``) may take in its first turn on a map of
    ``n_reach`` cells, ``spent`` counted already: the reorder pass's allowance (:func:`.reorder.allowance`), the
    shortcut pass's after the reorder pass's whole allowance (:func:`.shortcut.allowance`). The passes together
    take at most the sum.

    Examples
    --------
    >>> from biasedmin.coverage.planner import passes_allowance
    >>> passes_allowance(10_000, spent=3e6)
    {'reorder': 300000.0, 'shortcuts': 100000.0}
    """
    first = reorder.allowance(n_reach, spent) if "reorder" in passes else 0.0
    shares = {"reorder": first, "shortcuts": shortcut.allowance(n_reach, spent + first)}
    return {p: shares[p] for p in dict.fromkeys(passes)}


def cheap_allowance(n_reach: int, spent: float, region: float, passes: float, floor: float = CHEAP_FLOOR) -> float:
    """The counted work [us] the cheap-turn pass may take on a map of ``n_reach`` cells, after the other passes'
    allowance ``passes``: what is left of the planning budget (1 s + 100 us per cell) where the plans before the
    passes count ``spent``, the region tours' ``region`` of it at ``REGION_CLOCK``, and at least ``floor`` x
    ``passes`` (the planner: ``CHEAP_FLOOR`` on the small maps, 0 on the big ones).

    Examples
    --------
    >>> from biasedmin.coverage.planner import cheap_allowance
    >>> cheap_allowance(20_000, spent=3.6e6, region=3.0e6, passes=0.6e6)  # 3 s - 1.35 s - 0.6 s
    1050000.0
    >>> cheap_allowance(20_000, spent=3.6e6, region=0.0, passes=0.6e6)  # no region tours: the floor
    300000.0
    """
    budget = sweeps.planning_budget(n_reach)
    return max(floor * passes, budget - (spent - (1.0 - REGION_CLOCK) * region) - passes)


def _pieced(ws: Workspace, out: np.ndarray) -> tuple:
    """A pass's path ``out`` with its targets (its coverage pieces' first cells) and covered mask."""
    ptr, cells = reorder.cut_pieces(out)
    covered = np.zeros(ws.rows * ws.cols, dtype=bool)
    covered[out] = True
    return out, cells[ptr[1:-1]], covered.reshape(ws.rows, ws.cols)


def _add_name(cands: dict, kept: str, suffix: str, key: tuple) -> str:
    """A pass's plan as a candidate named ``kept + suffix``; its name."""
    cands[kept + suffix] = key
    return kept + suffix


def _full_fields(reach2: np.ndarray, turn: tuple[int, int]) -> Any:
    """``field="global"``'s transit fields: ``state -> `` a full BMC equilibrium on the transits' state graph."""
    from ..solve import solve

    sg = RT.state_graph(reach2, turn)

    def field_to(state: int) -> np.ndarray:
        d = np.asarray(solve(sg, [state], method="event").distances)
        return np.where(np.isfinite(d), d, float(RT.INF)).astype(np.int64)
    return field_to


def _steering(ws: Workspace, w: dict, home: np.ndarray) -> Steering:
    """The full-field planner's steering for weighting ``w`` and ``home`` field (the policy's own rule)."""
    return Steering(ws.pol_code, w["hug_weight"], w["turn_weight"], w["rotation_weight"], w["cross_weight"],
                    ws.cross_mask, home, w["home_weight"], ws.full_first, float(ws.cfg.split_weight), ws.win)


def _tour_name(tour: Tour) -> str:
    """The planner name of a rank tour: ``"rank tour"``, ``"rank tour (local)"``, ``"rank tour + incremental"``,
    ``"rank tour + paper"`` or ``"paper + rank tour"``; ``"rank tour (LP lanes)"`` and so on where its labelling
    had the LP's lane axes forced."""
    if tour.splice is not None and not tour.splice.rank_tour_first:
        return "paper + rank tour"
    if tour.local:
        return "rank tour (local, LP lanes)" if tour.lanes else "rank tour (local)"
    return "rank tour" + (" (LP lanes)" if tour.lanes else "") + (f" + {tour.splice.kind}" if tour.splice is not None
                                                                  else "")


def _axes_only(*args: Any) -> tuple[np.ndarray, None]:
    """:func:`.lp_axes.lp_axes` of ``args``, with no LP optimum: the value :func:`.lp_round.lanes_and_lp` gives,
    less the optimum (:meth:`CoveragePlanner._lanes_call`)."""
    return lp_axes.lp_axes(*args), None


def _check_start(grid: GridMap, start: Any, conf: np.ndarray, tool: int) -> tuple[int, int]:
    """The model's cell check (a pair of integers, inside the map, free), then the footprint's."""
    r, c = grid.check_cell(start, "start")
    if not conf[r, c]:
        raise DestinationError(
            f"a {tool}x{tool} tool anchored (top-left) at start {(r, c)} overlaps an obstacle or the map edge; "
            f"choose a start where the whole footprint is free"
        )
    return r, c


def _flat(cells: Sequence, cols: int) -> np.ndarray:
    """(row, col) cells as flat cell ids (the inverse of ``GridMap.cell_of``)."""
    rc = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
    return rc[:, 0] * cols + rc[:, 1]
