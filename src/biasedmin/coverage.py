"""Complete coverage for cleaning robots with biased min-consensus (Zhang & Li 2017, Sec. V).

The paper's procedure: on the grid of free cells the *uncovered* cells are the leaders (state 0, set S1)
and the covered ones followers; BMC settles to the distance to the nearest uncovered cell; the robot follows
parents (argmin neighbours) to that cell, every cell it passes leaves S1, and this repeats until S1 is
empty. :func:`cover` runs it as a planner and measures the result with the metrics of the coverage
literature (:func:`coverage_metrics`).

Examples
--------
>>> import numpy as np, biasedmin as bm
>>> grid = bm.GridMap(np.ones((4, 6), bool), connectivity=4)
>>> plan = bm.cover(grid, (0, 0))
>>> plan.metrics["coverage_ratio"], plan.metrics["moves"], plan.metrics["moves_lower_bound"]
(1.0, 23, 23)
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from dataclasses import field as dc_field
from typing import Any

import numpy as np

from . import _progress
from .errors import DestinationError, MapFormatError, ParameterError
from .grid import DIRECTIONS, GridMap

__all__ = ["cover", "CoveragePlan", "coverage_metrics", "turn_profile", "configuration_space", "POLICIES"]

POLICIES = ("smooth", "paper")
# exact room walks: search nodes for all rooms (a fixed part + per reachable cell, so the time stays linear),
# at most _EXACT_ROOM per room (an open 5 x 5 room needs 5-20 thousand); every end state of the fewest cost is
# kept (with _EXACT_SLACK > 0 also those within it of the fewest)
_EXACT_BUDGET, _EXACT_PER_CELL, _EXACT_ROOM, _EXACT_SLACK = 400_000, 15, 50_000, 0.0
FIELDS = ("incremental", "global")
_ANGLE8 = np.array([2, 0, 6, 4, 1, 7, 5, 3])  # heading of DIRECTIONS[k] in 45 degree units, CCW from east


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
        (whole plans made for the building-level order, see ``sink_search``).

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


def configuration_space(grid: GridMap, tool: int = 1) -> np.ndarray:
    """Cells where a ``tool x tool`` footprint anchored at its top-left cell lies entirely on free cells.

    Examples
    --------
    >>> import numpy as np, biasedmin as bm
    >>> from biasedmin.coverage import configuration_space
    >>> configuration_space(bm.GridMap(np.ones((3, 3), bool)), tool=2).astype(int).tolist()
    [[1, 1, 0], [1, 1, 0], [0, 0, 0]]
    """
    k = int(tool)
    free = grid.free
    if k == 1:
        return free.copy()
    rows, cols = free.shape
    conf = np.zeros_like(free)
    if k > rows or k > cols:
        return conf
    s = np.zeros((rows + 1, cols + 1), dtype=np.int64)
    s[1:, 1:] = np.cumsum(np.cumsum(free, axis=0), axis=1)
    win = s[k:, k:] - s[:-k, k:] - s[k:, :-k] + s[:-k, :-k]
    conf[: rows - k + 1, : cols - k + 1] = win == k * k
    return conf


def _dilate(mask: np.ndarray, k: int) -> np.ndarray:
    """Cells covered by some footprint anchored in ``mask`` (anchors up to k-1 above/left of the cell)."""
    if k == 1:
        return mask.copy()
    rows, cols = mask.shape
    s = np.zeros((rows + 1, cols + 1), dtype=np.int64)
    s[1:, 1:] = np.cumsum(np.cumsum(mask, axis=0), axis=1)
    r = np.arange(rows)
    c = np.arange(cols)
    r0, c0 = np.maximum(r - k + 1, 0), np.maximum(c - k + 1, 0)
    win = s[r + 1][:, c + 1] - s[r0][:, c + 1] - s[r + 1][:, c0] + s[r0][:, c0]
    return win > 0


def _check_start(grid: GridMap, start: Any, conf: np.ndarray, tool: int) -> tuple[int, int]:
    try:
        r, c = (int(v) for v in start)
    except (TypeError, ValueError):
        raise DestinationError(f"start must be a (row, col) pair of integers, got {start!r}") from None
    rows, cols = grid.shape
    if not (0 <= r < rows and 0 <= c < cols):
        raise DestinationError(f"start {(r, c)} is outside the map (rows 0..{rows - 1}, cols 0..{cols - 1})")
    if not grid.free[r, c]:
        raise DestinationError(f"start {(r, c)} is on an obstacle")
    if not conf[r, c]:
        raise DestinationError(
            f"a {tool}x{tool} tool anchored (top-left) at start {(r, c)} overlaps an obstacle or the map edge; "
            f"choose a start where the whole footprint is free"
        )
    return r, c


def cover(
    grid: GridMap,
    start: Any,
    policy: str = "smooth",
    tool: int = 1,
    connectivity: int | None = None,
    field: str = "incremental",
    *,
    sweep: str | None = "auto",
    regions: str | None = None,
    room_width: int = 5,
    room_plan: int = 400,
    room_exact: int = 36,
    move_cost: float = 0.25,
    exit_weight: float = 1.0,
    room_fill: float = 0.9,
    hug_weight: float = 1.5,
    turn_weight: float = 0.5,
    rotation_weight: float = 0.5,
    cross_weight: float = 3.0,
    home_weight: float = 4.0,
    split_weight: float = 0.0,
    home_along: float = 0.15,
    window: float = 4.0,
    sink: str = "far",
    tool_lanes: bool = True,
    sink_search: int = 10_000,
    alt_weights: Sequence[dict] = ({"turn_weight": 1.5}, {"home_weight": 2.0}, {"room_width": 3}),
    rank_tours: int = 4,
    overlap_guard: bool = True,
    speed: float = 0.3,
    omega: float = 0.52,
) -> CoveragePlan:
    """Plan a complete coverage path with biased min-consensus.

    The uncovered cells are the leaders of BMC (state 0); its equilibrium is the distance to the nearest
    uncovered cell and the robot follows parents to it; passed cells leave the leader set; repeat until
    every reachable cell is covered.

    Parameters
    ----------
    grid : GridMap
        The map (True = free). Not modified.
    start : (row, col)
        Start cell: the top-left cell of the robot's ``tool x tool`` footprint.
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
        is also made with a few other weightings (``alt_weights``) and the cheapest kept, and is compared
        with rank tours (``rank_tours``: the fewest straight lanes, ordered by local search). The weights were
        chosen on the maps of ``benchmarks/bench_coverage.py`` and checked on held-out seeds (table in
        benchmarks/README.md).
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
        from the start, farthest rooms first) and keeping, among the plans with no more turns and no more moves
        than the default sink's, the one with the fewest ``turns + move_cost x moves`` (so it is never worse
        than the default in turns or in overlap). Budget in cells: ``sink_search // |R| - 1`` extra plans,
        so only small maps get them (with the default 10,000: up to 11 on a 782-cell room grid, none above
        5,000 cells) and the time stays linear in the map size. ``metrics["sinks_tried"]`` counts the plans made.
    alt_weights : sequence of dict
        The portfolio of weightings (``"smooth"``): on maps small enough for the sink search (at most
        ``sink_search // 2`` reachable cells) the whole map is also planned with each of these overrides of
        the weights below (keys ``turn_weight``, ``home_weight``, ``hug_weight``, ``cross_weight``,
        ``rotation_weight``, and ``room_width``, the opening that finds the rooms of the room plans), and the
        plan with the fewest ``turns + move_cost x moves`` (the room plans' own cost) is kept; the sink search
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
        (cell, heading) states (a heading change costs ``1 / move_cost`` moves; its leader is the next
        rank's first cell, heading along the rank). Walking the order, a rank already partly covered by a
        transit is trimmed to its uncovered span. Up to this many labellings are tried (the two extreme
        minimum cuts, then randomly tie-broken ones); the cheapest tour replaces the incremental plan if it
        costs less and does no more moves than the paper's procedure (``policy="paper"``), so it never has
        more overlap than plain nearest-uncovered greedy. When none is kept, more is tried, in this order, until a
        plan is kept: if a tour misses by at most 5 % (moves over the paper's, or cost over the incremental plan's)
        and has fewer turns than the incremental plan, the nearest is searched on (10000 more kicks; the last 16
        orders kept are all walked, since orders of equal cost walk differently); if a tour has at most 0.9 x the
        incremental plan's turns, **splices**: the nearest tours of 3 labellings cut after the sweep that covers 30,
        40, ..., 90 % of the cells, the rest planned by the incremental planner (each weighting of the portfolio,
        the kept sink) or by the paper's procedure, which spend moves where the rank tour spends turns; for a near
        miss again, up to 4 more labellings (3000 kicks each); with the splices' condition again, the other way
        round: the paper's plan cut after the target that covers 15, 20, 25 or 30 % of the cells, the rest by rank
        tours of the cells left. ``metrics["planner"]`` says which plan was kept: ``"rank tour"``,
        ``"rank tour + incremental"``, ``"rank tour + paper"`` or ``"paper + rank tour"`` (splices), or
        ``"incremental"``; ``metrics["ranks"]`` its number of ranks. A rank tour's targets are the first
        cells of the swept spans, not nearest uncovered cells. Measured in benchmarks/README.md: on every
        small-room floor plan there a rank tour or a splice is kept and makes 26-49 % fewer turns than greedy,
        where the incremental plan makes 15-28 %. Module ``_rank_tour``.
    overlap_guard : bool
        ``"smooth"``: also plan the map with the paper's procedure and never return a plan with more overlap
        than it (plain nearest-uncovered greedy): the portfolio prefers plans with no more moves than it, and
        if the kept plan still has more overlap, the paper's plan is returned (``metrics["planner"]`` says
        ``"paper (overlap guard)"``). The smooth policy trades moves for turns, and on cluttered random maps it
        did more moves than greedy on 74 of 400 maps without the guard. Costs one paper plan (0.05 s on 45k
        cells).
    move_cost, exit_weight, room_fill : float
        See ``room_plan``.
    hug_weight, turn_weight, rotation_weight, cross_weight, home_weight : float
        Weights of the ``"smooth"`` tie-breaking score.
    room_width : int
        Square size of the morphological opening that finds the rooms (``regions="rooms"``, ``room_plan``).
    speed, omega : float
        Linear speed [m/s] and turn rate [rad/s] of the time estimate (IPA's 0.3 and 0.52).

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
        Unknown policy/field, bad tool size or connectivity.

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
    from . import _coverage_kernels as K

    t0 = time.perf_counter()
    if not isinstance(grid, GridMap):
        raise ParameterError(f"cover() needs a GridMap, got {type(grid).__name__}")
    if policy not in POLICIES:
        raise ParameterError(f"unknown policy {policy!r}; choose one of {POLICIES}")
    if field not in FIELDS:
        raise ParameterError(f"unknown field {field!r}; choose one of {FIELDS}")
    if not _is_int(tool, 1):
        raise ParameterError(f"tool must be an integer >= 1 (footprint size in cells), got {tool!r}")
    tool = int(tool)
    conn = grid.connectivity if connectivity is None else connectivity
    if conn not in (4, 8):
        raise ParameterError(f"connectivity must be 4 or 8, got {connectivity!r}")
    for name, val in (("speed", speed), ("omega", omega)):
        if not (isinstance(val, (int, float)) and math.isfinite(val) and val > 0):
            raise ParameterError(f"{name} must be a finite number > 0, got {val!r}")
    for name, val in (("hug_weight", hug_weight), ("turn_weight", turn_weight), ("rotation_weight", rotation_weight),
                      ("cross_weight", cross_weight), ("home_weight", home_weight),
                      ("split_weight", split_weight)):
        if isinstance(val, bool) or not (isinstance(val, (int, float, np.number)) and math.isfinite(val) and val >= 0):
            raise ParameterError(f"{name} must be a finite number >= 0, got {val!r}")
    for name, val, low in (("home_along", home_along, 0.0), ("window", window, 0.0)):
        ok = isinstance(val, (int, float, np.number)) and not isinstance(val, bool) and math.isfinite(val)
        if not ok or val < low or (name == "home_along" and val <= 0):
            raise ParameterError(f"{name} must be a finite number {'> 0' if name == 'home_along' else '>= 0'}, "
                                 f"got {val!r}")
    if not _is_int(room_width, 1):
        raise ParameterError(f"room_width must be an integer >= 1, got {room_width!r}")
    if not _is_int(room_plan, 0):
        raise ParameterError(f"room_plan must be an integer >= 0 (largest planned room, cells), got {room_plan!r}")
    for name, val in (("move_cost", move_cost), ("exit_weight", exit_weight), ("room_fill", room_fill)):
        if isinstance(val, bool) or not (isinstance(val, (int, float, np.number)) and math.isfinite(val) and val >= 0):
            raise ParameterError(f"{name} must be a finite number >= 0, got {val!r}")
    if not _is_int(room_exact, 0):
        raise ParameterError(f"room_exact must be an integer >= 0 (largest room walked exactly, cells), "
                             f"got {room_exact!r}")
    if not isinstance(overlap_guard, (bool, np.bool_)):
        raise ParameterError(f"overlap_guard must be True or False, got {overlap_guard!r}")
    if not _is_int(rank_tours, 0):
        raise ParameterError(f"rank_tours must be an integer >= 0 (labellings tried; 0 = off), got {rank_tours!r}")
    if not _is_int(sink_search, 0):
        raise ParameterError(f"sink_search must be an integer >= 0 (cells), got {sink_search!r}")
    if room_fill > 1:
        raise ParameterError(f"room_fill must be a fraction in [0, 1], got {room_fill!r}")
    if grid.n_free == 0:
        raise MapFormatError(f"the map has no free cell (shape {grid.shape})")
    conf = configuration_space(grid, tool)
    if not conf.any():
        raise MapFormatError(f"a {tool}x{tool} tool fits nowhere on this map: it is larger than every free region")
    start = _check_start(grid, start, conf, tool)
    cgrid = GridMap(conf, connectivity=conn, corner_cutting=grid.corner_cutting, resolution=grid.resolution,
                    origin=grid.origin)
    rows, cols = grid.shape
    moves = np.ascontiguousarray(cgrid.moves.reshape(-1))
    offs = (DIRECTIONS[:, 0] * cols + DIRECTIONS[:, 1]).astype(np.int64)
    costs = np.asarray(cgrid.step_costs / grid.resolution, dtype=np.float64)  # search in cell units
    n_dirs = 4 if conn == 4 else 8
    s_flat = start[0] * cols + start[1]
    reach = K.reach(moves, s_flat, n_dirs, offs)
    reach2 = reach.reshape(rows, cols)
    coverable = _dilate(reach2, tool) & grid.free
    uncov0 = np.where(reach, tool * tool, 0).astype(np.int64)
    pol_code = 0 if policy == "paper" else 1
    full_first = pol_code == 1 and tool > 1 and tool_lanes and regions is None
    axis = _sweep_axis(reach2, sweep)
    # moves with a component across the sweep lanes: E/W (+ diagonals) for vertical lanes, N/S for horizontal
    cross_mask = 0 if axis is None else (0b11111010 if axis == "vertical" else 0b11110101)
    if regions not in (None, "bcd", "rooms"):
        raise ParameterError(f"regions must be None, 'rooms' or 'bcd', got {regions!r}")
    if pol_code == 1 and regions == "bcd":
        region, n_regions = _bcd_regions(reach2, axis or "vertical")
    elif pol_code == 1 and regions == "rooms":
        region, n_regions = _rooms(reach2, room_width, moves, n_dirs, offs)
    else:
        region, n_regions = np.full(reach.size, -1, dtype=np.int64), 0
    plan_max = int(room_plan) if (pol_code == 1 and regions is None and tool == 1) else 0
    room_sets: dict[int, tuple] = {}

    def rooms_of(width: int) -> tuple:
        """The rooms of the room plans for an opening of ``width`` (or the ``regions`` labels): region,
        n_regions, room_ptr, room_cells, sink_ptr, sinks, plannable."""
        if width not in room_sets:
            reg, n_reg = region, n_regions
            if plan_max > 0:
                reg, n_reg = _rooms(reach2, width, moves, n_dirs, offs, doors=False)
            tabs = _room_tables(reg, n_reg, moves, offs, n_dirs, cols)
            plan_ok = np.zeros(max(n_reg, 1), dtype=bool)
            if plan_max > 0:
                for r in range(n_reg):
                    cs = tabs[1][tabs[0][r] : tabs[0][r + 1]]
                    rr, cc = np.divmod(cs, cols)
                    area = (rr.max() - rr.min() + 1) * (cc.max() - cc.min() + 1)
                    plan_ok[r] = cs.size <= plan_max and cs.size >= room_fill * area
            room_sets[width] = (reg, n_reg, *tabs, plan_ok)
        return room_sets[width]

    region, n_regions, room_ptr, room_cells, sink_ptr, sinks, plannable = rooms_of(int(room_width))
    if sink not in ("far", "start", "line"):
        raise ParameterError(f"sink must be 'far', 'line' or 'start', got {sink!r}")
    d_start, far = None, -1
    if pol_code == 1 and home_weight != 0.0:
        # BMC field with the start as the only leader: the distance home (the wavefront of Zelinsky et al.)
        from .solve import solve

        home = np.asarray(solve(cgrid, [start]).distances, dtype=np.float64).reshape(-1) / grid.resolution
        home = np.where(np.isfinite(home), home, 0.0)
        d_start = home
        if sink == "start" and home_along != 1.0:
            home = _home_field(cgrid, start, axis, float(home_along))
        if sink == "line":
            # leaders: the far end of every line across the lanes, so the contours of the field run along
            # the lanes (4-connected distance to a point has diamond contours: a staircase of turns)
            m = reach2 if (axis or "vertical") == "vertical" else reach2.T
            idx = np.arange(m.shape[1])
            has = m.any(axis=1)
            lo = np.where(m, idx, m.shape[1]).min(axis=1)
            hi = np.where(m, idx, -1).max(axis=1)
            sc = start[1] if (axis or "vertical") == "vertical" else start[0]
            ends = hi if (hi[has].max() - sc) >= (sc - lo[has].min()) else lo
            mask = np.zeros_like(m)
            mask[np.flatnonzero(has), ends[has]] = True
            if (axis or "vertical") != "vertical":
                mask = mask.T
            home = np.asarray(solve(cgrid, mask).distances, dtype=np.float64).reshape(-1)
            home = np.where(np.isfinite(home), home / grid.resolution, 0.0)
        if sink == "far":
            far = int(np.argmax(np.where(reach, home, -1.0)))  # a reachable cell, even if only the start
            home = _home_field(cgrid, divmod(far, cols), axis, float(home_along))
    else:
        home = np.zeros(rows * cols)
    win = float(window) if pol_code == 1 else 0.0  # the paper's rule: always the nearest leader
    w_axis = _axis_weights(float(home_along))
    cm_axis = np.array([0b11111010, 0b11110101], dtype=np.int64)
    n_sinks, n_weights = 1, 1
    weights = {"hug_weight": float(hug_weight), "turn_weight": float(turn_weight),
               "rotation_weight": float(rotation_weight), "cross_weight": float(cross_weight),
               "home_weight": float(home_weight), "room_width": int(room_width)}
    w_used = weights
    alt_w = _alt_weights(alt_weights, weights)
    n_reach = int(reach.sum())
    n_extra = int(sink_search) // max(n_reach, 1) - 1
    paper = None
    if pol_code == 1 and overlap_guard:
        paper = cover(grid, start, policy="paper", tool=tool, connectivity=conn)
    paper_moves = paper.metrics["moves"] if paper is not None else None

    def key(path_f: np.ndarray) -> tuple:
        """Plans with no more moves than the paper's first, then the fewest turns + move_cost x moves."""
        t, m = _turns_moves(path_f)
        return (paper_moves is not None and m > paper_moves, t + float(move_cost) * m)

    portfolio = n_extra > 0 and pol_code == 1 and len(alt_w) > 0
    # the global field replays the plan the incremental planner chose (room plans, weighting, sink)
    if field == "incremental" or plan_max > 0 or portfolio:
        def run(home_f: np.ndarray, w: dict, start_f: int = s_flat, uncov_f: np.ndarray = uncov0) -> tuple:
            region, n_regions, room_ptr, room_cells, sink_ptr, sinks, plannable = rooms_of(w["room_width"])
            with _progress.task(f"coverage plan ({policy})", total=n_reach) as bar:
                return K.plan(
                    moves, offs, costs, n_dirs, cols, rows, start_f, tool, coverable.reshape(-1), uncov_f, reach,
                    pol_code, w["hug_weight"], w["turn_weight"], w["rotation_weight"], w["cross_weight"],
                    cross_mask, region, n_regions, home_f, w["home_weight"], full_first, True, float(split_weight),
                    win, room_ptr, room_cells, sink_ptr, sinks, plan_max, float(move_cost), w_axis, cm_axis,
                    float(exit_weight), plannable, int(room_exact) if conn == 4 else 0,
                    _EXACT_BUDGET + _EXACT_PER_CELL * n_reach, _EXACT_ROOM, _EXACT_SLACK,
                    bar.counter)

        res = run(home, w_used)
        if portfolio:
            # the portfolio: the whole plan again with each alternative weighting; the cheapest plan wins
            best = key(res[0])
            for alt in alt_w:
                w_alt = {**weights, **alt}
                if plan_max == 0:  # the opening only shapes the room plans' rooms
                    w_alt["room_width"] = weights["room_width"]
                if w_alt == weights:
                    continue
                res_w = run(home, w_alt)
                n_weights += 1
                k_w = key(res_w[0])
                if k_w[0] < best[0] or (k_w[0] == best[0] and k_w[1] < best[1] - 1e-9):
                    best, res, w_used = k_w, res_w, w_alt
            region, n_regions, room_ptr, room_cells, sink_ptr, sinks, plannable = rooms_of(w_used["room_width"])
        if n_extra > 0 and plan_max > 0 and sink == "far" and d_start is not None:
            # the building-level order: the wavefront field finishes the map at its sink, so the branch of the
            # room graph holding the sink is covered last and every other one is left by the way it was
            # entered. Rooms with one or two doors are candidates for the sink: the whole plan is made with the
            # sink there; kept if it has no more turns and no more moves than the default sink's plan (so no
            # metric gets worse) and the fewest turns + move_cost x moves of those
            t0_, m0_ = _turns_moves(res[0])
            best = t0_ + float(move_cost) * m0_
            for cell in _leaf_sinks(room_ptr, room_cells, sink_ptr, d_start, far)[:n_extra]:
                home_c = _home_field(cgrid, divmod(int(cell), cols), axis, float(home_along))
                res_c = run(home_c, w_used)
                n_sinks += 1
                t_c, m_c = _turns_moves(res_c[0])
                c = t_c + float(move_cost) * m_c
                if t_c <= t0_ and m_c <= m0_ and c < best - 1e-9:
                    best, res, home = c, res_c, home_c
        path_f, targets_f, _, covered, choice, walk_ptr, walk_cells = res
        covered = covered.reshape(rows, cols)
    tour, n_tours = None, 0
    if rank_tours > 0 and pol_code == 1 and tool == 1 and conn == 4 and regions is None and 2 * n_reach <= sink_search:
        ran = field == "incremental" or plan_max > 0 or portfolio
        if paper is None:
            paper = cover(grid, start, policy="paper", tool=1, connectivity=4)
            paper_moves = paper.metrics["moves"]
        paper_flat = (_flat(paper.path, cols), _flat(paper.targets, cols))
        finish = None
        if ran:
            no_rooms = np.full(reach.size, -1, dtype=np.int64)
            no_room_tabs = _room_tables(no_rooms, 0, moves, offs, n_dirs, cols)

            def finish(prefix: np.ndarray, w: dict | None) -> tuple:
                """The plan on from the end of a rank tour's ``prefix`` (covered): the incremental planner with
                weighting ``w`` (and the kept sink), or the paper's procedure for ``None``."""
                unc = uncov0.copy()
                unc[prefix] = 0
                if w is not None:
                    return run(home, w, int(prefix[-1]), unc)
                # policy 0 (first-argmin parents): no weights, no rooms, no room plans, no exact walks
                with _progress.task("coverage plan (paper, after a rank tour)", total=n_reach) as bar:
                    return K.plan(moves, offs, costs, n_dirs, cols, rows, int(prefix[-1]), 1,
                                  coverable.reshape(-1), unc, reach, 0, 0.0, 0.0, 0.0, 0.0, 0, no_rooms, 0,
                                  np.zeros(reach.size), 0.0, False, True, 0.0, 0.0, *no_room_tabs, 0,
                                  float(move_cost), w_axis, cm_axis, 0.0, np.zeros(1, dtype=bool), 0, 0, 0,
                                  0.0, bar.counter)  # 0.0: the types of the call above (one compile)
            # the kept weighting first, then the portfolio's others
            finish.weightings = [w_used] + [w for w in [weights, *({**weights, **a} for a in alt_w)]
                                            if w != w_used]
        tour, n_tours = _best_rank_tour(reach2, s_flat, int(rank_tours), float(move_cost), paper_moves,
                                        _turns_moves(path_f) if ran else None, finish, paper_flat)
    if tour is not None:
        from . import _rank_tour as RT

        if field == "global":  # the same rank order; every transit follows a full BMC equilibrium
            from .solve import solve

            sg = RT.state_graph(reach2, tour["turn_cost"])

            def full_field(state: int) -> np.ndarray:
                d = np.asarray(solve(sg, [state], method="event").distances)
                return np.where(np.isfinite(d), d, float(RT.INF)).astype(np.int64)

            if "prefix" in tour:  # the paper's procedure with the full field, then the rank tour
                pg = cover(grid, start, policy="paper", tool=1, connectivity=4, field="global")
                pre = _flat(pg.path[: tour["prefix"]], cols)
                pre_t = _flat(pg.targets[: tour["prefix_targets"]], cols)
                done = np.zeros(rows * cols, dtype=bool)
                done[pre] = True
                suf, suf_t, _ = RT.walk(reach2, int(pre[-1]), tour, tour["turn_cost"], full_field, covered0=done)
                path_g, targets_g = np.concatenate([pre, suf[1:]]), np.concatenate([pre_t, suf_t])
            else:
                path_g, targets_g, _ = RT.walk(reach2, s_flat, tour, tour["turn_cost"], full_field)
            if "splice" in tour:  # the planner after the cut replayed with the full field
                cut, n_pre, suffix = tour["splice"], tour["splice_targets"], tour["suffix"]
                end = int(path_g[cut - 1])
                if tour["splice_weights"] is None:
                    rest, rest_t, _ = _plan_global(cgrid, end, 1, coverable, reach2, 0, 0.0, 0.0, 0.0, 0.0, 0,
                                                   np.full((rows, cols), -1), np.zeros(rows * cols), 0.0, False,
                                                   done=path_g[:cut])
                else:
                    w_s = tour["splice_weights"]
                    reg_s, _, ptr_s, cells_s, sptr_s, sinks_s, plannable_s = rooms_of(w_s["room_width"])
                    rooms = {"plannable": plannable_s, "choice": suffix[4], "room_ptr": ptr_s,
                             "room_cells": cells_s, "sink_ptr": sptr_s, "sinks": sinks_s, "w_axis": w_axis,
                             "cm_axis": cm_axis, "walk_ptr": suffix[5], "walk_cells": suffix[6]}
                    rest, rest_t, _ = _plan_global(cgrid, end, tool, coverable, reach2, pol_code,
                                                   w_s["hug_weight"], w_s["turn_weight"],
                                                   w_s["rotation_weight"], w_s["cross_weight"], cross_mask,
                                                   reg_s.reshape(rows, cols), home, w_s["home_weight"],
                                                   full_first, float(split_weight), win, rooms, done=path_g[:cut])
                path_g = np.concatenate([path_g[:cut], np.asarray(rest[1:], dtype=np.int64)])
                targets_g = np.concatenate([targets_g[:n_pre], np.asarray(rest_t, dtype=np.int64)])
            tour["path"], tour["targets"] = path_g, targets_g
        path_f, targets_f = tour["path"], tour["targets"]
        covered = np.zeros(rows * cols, dtype=bool)
        covered[path_f] = True
        covered = covered.reshape(rows, cols)
    elif field == "global":
        rooms = None
        if plan_max > 0:  # the room plans chosen by simulation, replayed with the full field
            rooms = {"plannable": plannable, "choice": choice, "room_ptr": room_ptr, "room_cells": room_cells,
                     "sink_ptr": sink_ptr, "sinks": sinks, "w_axis": w_axis, "cm_axis": cm_axis,
                     "walk_ptr": walk_ptr, "walk_cells": walk_cells}
        path_f, targets_f, covered = _plan_global(cgrid, s_flat, tool, coverable, reach2, pol_code,
                                                  w_used["hug_weight"], w_used["turn_weight"],
                                                  w_used["rotation_weight"], w_used["cross_weight"], cross_mask,
                                                  region.reshape(rows, cols), home, w_used["home_weight"],
                                                  full_first, float(split_weight),
                                                  win, rooms)
    path = _cells(path_f, cols)
    targets = _cells(targets_f, cols)
    metrics = coverage_metrics(grid, path, tool=tool, reachable=coverable, speed=speed, omega=omega,
                               connectivity=conn)
    planner = "incremental" if tour is None else "rank tour"
    if tour is not None and "splice" in tour:
        planner += f" + {tour['splice_kind']}"
    if tour is not None and "prefix" in tour:
        planner = "paper + rank tour"
    if overlap_guard and paper is not None and metrics["overlap"] > paper.metrics["overlap"] + 1e-12:
        # the overlap guard: never more overlap than the paper's procedure
        if field == "global":
            paper = cover(grid, start, policy="paper", tool=tool, connectivity=conn, field="global")
        path, targets, covered, planner, tour = paper.path, paper.targets, paper.covered, "paper (overlap guard)", None
        metrics = coverage_metrics(grid, path, tool=tool, reachable=coverable, speed=speed, omega=omega,
                                   connectivity=conn)
        plan_max = 0  # no room plans in this plan
    compute = time.perf_counter() - t0
    metrics.update(compute_time_s=compute, policy=policy, field=field, tool=tool, connectivity=conn,
                   n_targets=len(targets),
                   rooms_planned=int((choice >= 0).sum()) if plan_max > 0 and tour is None else 0,
                   rooms_exact=int((choice == K.EXACT).sum()) if plan_max > 0 and tour is None else 0,
                   sinks_tried=n_sinks, weightings_tried=n_weights, weights=dict(w_used),
                   planner=planner,
                   ranks=tour["ranks"] if tour is not None else 0, rank_tours_tried=n_tours)
    return CoveragePlan(path=path, covered=covered, reachable=coverable, unreachable=grid.free & ~coverable,
                        targets=targets, metrics=metrics, grid=grid, tool=tool)


def _flat(cells: Sequence, cols: int) -> np.ndarray:
    """(row, col) cells as flat cell ids (the inverse of :func:`_cells`)."""
    rc = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
    return rc[:, 0] * cols + rc[:, 1]


def _cut_points(path: np.ndarray, ends: np.ndarray, fractions: Sequence[float], n: int) -> list[int]:
    """Where to cut ``path`` for splices: of the candidate cuts ``path[:ends[j]]``, the first j by which each
    fraction of the ``n`` cells is covered (sorted, without repeats)."""
    first = np.sort(np.unique(path, return_index=True)[1])
    counts = np.searchsorted(first, ends)  # distinct cells in path[:ends[j]]
    return sorted({int(np.searchsorted(counts, f * n)) for f in fractions})


def _cells(flat: np.ndarray, cols: int) -> list:
    """Flat cell ids as a list of (row, col) tuples of Python ints."""
    r, c = np.divmod(np.asarray(flat, dtype=np.int64), cols)
    return list(zip(r.tolist(), c.tolist(), strict=True))


def _is_int(value: Any, low: int) -> bool:
    """An integer (not a bool) of at least ``low``: the check of every count-like parameter of cover()."""
    return not isinstance(value, bool) and isinstance(value, (int, np.integer)) and value >= low


def _alt_weights(alts: Any, weights: dict) -> list[dict]:
    """``alt_weights`` checked: a sequence of dicts mapping weight names to finite numbers >= 0."""
    out = []
    try:
        items = list(alts)
    except TypeError:
        raise ParameterError(f"alt_weights must be a sequence of dicts, got {alts!r}") from None
    for alt in items:
        if not isinstance(alt, dict):
            raise ParameterError(f"alt_weights entries must be dicts of weights, got {alt!r}")
        for k, v in alt.items():
            if k not in weights:
                raise ParameterError(f"alt_weights: unknown weight {k!r}; choose from {sorted(weights)}")
            if k == "room_width":
                if not _is_int(v, 1):
                    raise ParameterError(f"alt_weights: room_width must be an integer >= 1, got {v!r}")
                continue
            ok = isinstance(v, (int, float, np.number)) and not isinstance(v, bool) and math.isfinite(v) and v >= 0
            if not ok:
                raise ParameterError(f"alt_weights: {k} must be a finite number >= 0, got {v!r}")
        out.append({k: int(v) if k == "room_width" else float(v) for k, v in alt.items()})
    return out


_RANK_ITERS = 3000  # local-search kicks per rank order (25 us each on 300 ranks)
# when no tour is kept but one misses by at most 5 % (moves over the paper's, or cost over the incremental
# plan's): the nearest is searched on from where it stopped (10000 kicks) and the last 16 orders kept are all
# walked (small-room seed 23: 4 tours at 4110-4216 moves against 4094); then splices (below); then up to 4
# more labellings, 3000 kicks each, pools walked (room grid seed 16: tours at 516.5 against 516)
_RANK_NEAR, _RANK_POOL = 1.05, 16
_RANK_DEEP, _RANK_EXTRA, _RANK_ITERS_EXTRA = 10_000, 4, 3000
# splices, when a tour has at most 0.9 x the incremental plan's turns: the nearest tours of 3 labellings cut
# after the sweep that covers 30, 40, ..., 90 % of the cells, the rest planned incrementally (each weighting of
# the portfolio) or by the paper's procedure (small-room seed 8: every tour 4108-4242 moves against 4105)
_SPLICE_TOURS, _SPLICE_AT, _SPLICE_GAIN = 3, (0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9), 0.9
# last, the other way round: the paper's plan cut after the target that covers 15, 20, 25 or 30 % of the
# cells, the rest by rank tours of 2 labellings, 10000 kicks each, pools walked (small-room seed 25, where
# the incremental plan does more moves than the paper's and every rank tour or splice more too: 746 turns,
# 4093 moves against 1067 / 4095)
_PAPER_FIRST_AT, _PAPER_FIRST_LABELLINGS, _PAPER_FIRST_ITERS = (0.15, 0.2, 0.25, 0.3), 2, 10_000


def _rank_variant(i: int) -> tuple[int, int, str]:
    """(noise, seed, side) of the i-th labelling: the two extreme minimum cuts, then tie-broken ones."""
    return (0, 0, "source") if i == 0 else (0, 0, "sink") if i == 1 else (8, i - 1, "source" if i % 2 else "sink")


def _best_rank_tour(reach2: np.ndarray, s_flat: int, n_variants: int, move_cost: float, paper_moves: int,
                    incremental: tuple[int, int] | None,
                    finish: Callable[[np.ndarray, dict | None], tuple] | None = None,
                    paper_plan: tuple[np.ndarray, np.ndarray] | None = None) -> tuple[dict | None, int]:
    """The cheapest rank tour (``rank_tours`` labellings) that does no more moves than the paper's procedure
    (``paper_moves``), if it is cheaper (turns + move_cost x moves) than the incremental plan (``incremental``
    = its turns and moves) or that plan does more moves than the paper's; else None. Also returns the number
    of rank orders searched.

    When none is kept, near misses get more search, and tours are spliced: cut after a sweep, the rest planned by
    ``finish(prefix, w)`` from the prefix's end, the prefix covered: the incremental planner with each weighting of
    ``finish.weightings``, or the paper's procedure (``w`` None). A rank tour spends few turns but more moves in its
    transits, the other two the other way round; a splice can be inside both bounds where neither is. Last, the
    other way round: the paper's plan (``paper_plan``: flat path and targets) cut after a target, the rest by a rank
    tour."""
    from . import _rank_tour as RT

    turn_cost = int(min(1000, max(1, round(1.0 / move_cost)))) if move_cost > 0 else 1000
    bar = math.inf  # the cost a tour must beat
    if incremental is not None and incremental[1] <= paper_moves:
        bar = incremental[0] + move_cost * incremental[1]
    best, best_c, tried, near, walked = None, bar, 0, [], []

    def keep(t: int, m: int, plan: dict) -> float:
        """Keep ``plan`` if it is the best so far; return how far it misses (<= 1: it passes)."""
        nonlocal best, best_c
        c = t + move_cost * m
        if m <= paper_moves and c < best_c - 1e-9:
            best_c, best = c, {**plan, "turn_cost": turn_cost}
        over_cost = 0.0 if not math.isfinite(bar) else c / bar if bar > 0 else math.inf
        return max(m / max(paper_moves, 1), over_cost)

    def consider(plan: dict, tour: np.ndarray, ori: np.ndarray, source: int) -> float:
        order = {**plan, "tour": tour.copy(), "ori": ori.copy()}
        order["path"], order["targets"], stops = RT.walk(reach2, s_flat, order, turn_cost)
        t, m = _turns_moves(order["path"])
        order["turns"] = t
        miss = keep(t, m, order)
        walked.append((miss, len(walked), source, order, stops))
        return miss

    def deep() -> None:
        nonlocal tried
        _, i, plan = min(near, key=lambda x: x[:2])
        RT.reorder(plan, _RANK_DEEP, _RANK_POOL, seed=1000 + i)
        tried += 1
        for tour, ori in zip(*plan["pool"], strict=True):
            consider(plan, tour, ori, i)

    def splices() -> None:
        n = int(reach2.sum())
        nearest = {}  # the nearest tour of each labelling
        for w in sorted(walked, key=lambda x: x[:2]):
            nearest.setdefault(w[2], w)
        for _, _, _, order, stops in sorted(nearest.values(), key=lambda x: x[:2])[:_SPLICE_TOURS]:
            path = order["path"]
            for j in _cut_points(path, stops, _SPLICE_AT, n):
                if j >= stops.size - 1:
                    continue
                cut = int(stops[j])
                for w in [*finish.weightings, None]:
                    rest = finish(path[:cut], w)
                    full = np.concatenate([path[:cut], rest[0][1:]])
                    keep(*_turns_moves(full), {**order, "path": full,
                                               "targets": np.concatenate([order["targets"][: j + 1], rest[1]]),
                                               "splice": cut, "splice_targets": j + 1, "suffix": rest,
                                               "splice_weights": w,
                                               "splice_kind": "paper" if w is None else "incremental"})

    def paper_first() -> None:
        nonlocal tried
        path_p, targets_p = paper_plan
        n = int(reach2.sum())
        first_at = np.full(reach2.size, -1, dtype=np.int64)
        cells, idx = np.unique(path_p, return_index=True)
        first_at[cells] = idx
        ends = first_at[targets_p] + 1  # a target is first entered when it is reached
        for j in _cut_points(path_p, ends, _PAPER_FIRST_AT, n):
            if j >= ends.size - 1:
                continue
            cut = int(ends[j])
            done = np.zeros(reach2.size, dtype=bool)
            done[path_p[:cut]] = True
            end = int(path_p[cut - 1])
            for i in range(_PAPER_FIRST_LABELLINGS):
                plan = RT.plan_tour(reach2, end, turn_cost, *_rank_variant(i), _PAPER_FIRST_ITERS, _RANK_POOL,
                                    todo=reach2 & ~done.reshape(reach2.shape))
                tried += 1
                for tour, ori in zip(*plan["pool"], strict=True):
                    order = {**plan, "tour": tour.copy(), "ori": ori.copy()}
                    rest, rest_t, _ = RT.walk(reach2, end, order, turn_cost, covered0=done)
                    full = np.concatenate([path_p[:cut], rest[1:]])
                    keep(*_turns_moves(full), {**order, "path": full,
                                               "targets": np.concatenate([targets_p[: j + 1], rest_t]),
                                               "prefix": cut, "prefix_targets": j + 1})

    def extra(i: int) -> Callable[[], None]:
        def search() -> None:
            nonlocal tried
            plan = RT.plan_tour(reach2, s_flat, turn_cost, *_rank_variant(i), _RANK_ITERS_EXTRA, _RANK_POOL)
            tried += 1
            for tour, ori in zip(*plan["pool"], strict=True):
                consider(plan, tour, ori, i)
        return search

    for i in range(n_variants):
        plan = RT.plan_tour(reach2, s_flat, turn_cost, *_rank_variant(i), _RANK_ITERS)
        tried += 1
        miss = consider(plan, plan["tour"], plan["ori"], i)
        # a near miss that saves turns: a tour with no fewer turns than the incremental plan can only win on
        # moves, which rank tours spend (the corridor trees, where the incremental plan is turn-optimal)
        if miss <= _RANK_NEAR and (incremental is None or walked[-1][3]["turns"] < incremental[0]):
            near.append((miss, i, plan))
    # more work only where it can pay: more search for near misses (elsewhere rank tours lose by far, as on
    # the corridor trees), splices where a tour saves turns that the other planners can pay moves for
    steps = [deep] if near else []
    few_turns = incremental is not None and any(w[3]["turns"] <= _SPLICE_GAIN * incremental[0] for w in walked)
    if finish is not None and few_turns:
        steps.append(splices)
    if near:
        steps += [extra(i) for i in range(n_variants, n_variants + _RANK_EXTRA)]
    if paper_plan is not None and few_turns:
        steps.append(paper_first)
    for step in steps:
        if best is not None:
            break
        step()
    if best is not None:
        for k in ("C", "pool"):
            best.pop(k, None)
    return best, tried


def _turns_moves(path_f: np.ndarray) -> tuple[int, int]:
    """Turns (heading changes) and moves of a path of flat cells (a move's flat offset gives its heading)."""
    d = np.diff(np.asarray(path_f, dtype=np.int64))
    return int(np.count_nonzero(d[1:] != d[:-1])), int(d.size)


def _leaf_sinks(room_ptr: np.ndarray, room_cells: np.ndarray, sink_ptr: np.ndarray, d_start: np.ndarray,
                far: int) -> list:
    """Sink candidates of the building-level order: in every room with one or two doors (dead ends, rooms along
    a chain) the cell farthest from the start, farthest rooms first; not the default sink ``far``."""
    out = []
    for r in range(len(room_ptr) - 1):
        if sink_ptr[r + 1] - sink_ptr[r] > 2:
            continue
        cs = room_cells[room_ptr[r] : room_ptr[r + 1]]
        cell = int(cs[np.argmax(d_start[cs])])
        if cell != far and d_start[cell] > 0:
            out.append((-float(d_start[cell]), cell))
    return [c for _, c in sorted(out)]


def _axis_weights(along: float) -> np.ndarray:
    """Edge weights of a room's wavefront field per move k: row 0 vertical lanes, row 1 horizontal."""
    out = np.empty((2, 8))
    for k in range(8):
        dr, dc = abs(int(DIRECTIONS[k, 0])), abs(int(DIRECTIONS[k, 1]))
        out[0, k] = math.hypot(dr * along, dc)
        out[1, k] = math.hypot(dc * along, dr)
    return out


def _room_tables(region: np.ndarray, n_regions: int, moves: np.ndarray, offs: np.ndarray, n_dirs: int,
                 cols: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """CSR tables of the rooms' cells and sinks: per door of the room (a run of its cells with a move into
    another room or a door cell) its middle cell, at most 8 per room."""
    n_r = max(n_regions, 0)
    lab = region
    cells = np.flatnonzero(lab >= 0)
    order = np.argsort(lab[cells], kind="stable")
    room_cells = cells[order].astype(np.int64)
    room_ptr = np.zeros(n_r + 1, dtype=np.int64)
    if n_r:
        room_ptr[1:] = np.cumsum(np.bincount(lab[cells], minlength=n_r))
    door = np.zeros(lab.size, bool)
    for k in range(n_dirs):
        has = ((moves >> k) & 1).astype(bool) & (lab >= 0)
        u = np.flatnonzero(has)
        door[u[lab[u + offs[k]] != lab[u]]] = True
    # one sink per door: the middle cell of each run of door-side cells (8-connected components)
    from scipy import ndimage

    dlab, _ = ndimage.label(door.reshape(-1, cols), structure=np.ones((3, 3), bool))
    dlab = dlab.reshape(-1)
    sink_lists = []
    for r in range(n_r):
        cs = room_cells[room_ptr[r] : room_ptr[r + 1]]
        dc = cs[door[cs]]
        d = []
        for lab_d in np.unique(dlab[dc]):
            run = np.sort(dc[dlab[dc] == lab_d])
            d.append(run[len(run) // 2])
        if len(d) > 8:
            d = [d[i] for i in np.linspace(0, len(d) - 1, 8).round().astype(int)]
        sink_lists.append(list(dict.fromkeys(int(v) for v in d)))
    sink_ptr = np.zeros(n_r + 1, dtype=np.int64)
    if n_r:
        sink_ptr[1:] = np.cumsum([len(x) for x in sink_lists])
    sinks = np.array([v for x in sink_lists for v in x], dtype=np.int64)
    return room_ptr, room_cells, sink_ptr, sinks


def _home_field(cgrid: GridMap, leader: tuple[int, int], axis: str | None, along: float) -> np.ndarray:
    """BMC equilibrium with one leader on the configuration grid, in cell units, flat (0 where unreachable).

    ``along`` < 1 biases the edge weights: a move along the lanes (N/S for vertical lanes) costs ``along``,
    one across them 1 (a diagonal sqrt(1 + along^2)), so in open space the contours run along the lanes.
    With a single leader every sublevel set of the field stays connected (each cell's shortest path to the
    leader runs through lower values), whatever the positive weights.
    """
    from .graph import Graph
    from .solve import solve

    if along == 1.0 or axis is None:
        x = np.asarray(solve(cgrid, [leader]).distances, dtype=np.float64) / cgrid.resolution
        return np.where(np.isfinite(x), x, 0.0).reshape(-1)
    ids = cgrid.node_ids
    us, vs, ws = [], [], []
    for k in range(8):
        r, c = np.nonzero((cgrid.moves >> k) & 1)
        if r.size == 0:
            continue
        dr, dc = int(DIRECTIONS[k, 0]), int(DIRECTIONS[k, 1])
        a, b = (abs(dr), abs(dc)) if axis == "vertical" else (abs(dc), abs(dr))  # (along, across) components
        w = math.hypot(a * along, b)
        us.append(ids[r, c])
        vs.append(ids[r + dr, c + dc])
        ws.append(np.full(r.size, w))
    if not us:  # a single configuration, no move
        return np.zeros(cgrid.free.size)
    g = Graph.from_edges(np.concatenate(us), np.concatenate(vs), np.concatenate(ws), n_nodes=cgrid.n_free)
    d = np.asarray(solve(g, int(ids[leader])).distances, dtype=np.float64)
    out = np.zeros(cgrid.shape, dtype=np.float64)
    out[cgrid.free] = np.where(np.isfinite(d), d, 0.0)
    return out.reshape(-1)


def _footprint_cover(u: int, cols: int, k: int, covered: np.ndarray, coverable: np.ndarray,
                     uncov: np.ndarray, reach: np.ndarray) -> None:
    r0, c0 = divmod(u, cols)
    for r in range(r0, r0 + k):
        for c in range(c0, c0 + k):
            if covered[r, c] or not coverable[r, c]:
                continue
            covered[r, c] = True
            q0, q1 = max(0, r - k + 1), max(0, c - k + 1)
            blk = uncov[q0 : r + 1, q1 : c + 1]
            blk[reach[q0 : r + 1, q1 : c + 1] & (blk > 0)] -= 1


def _rooms(reach: np.ndarray, width: int, moves: np.ndarray, n_dirs: int, offs: np.ndarray,
           doors: bool = True) -> tuple[np.ndarray, int]:
    """Rooms: components of the cells a ``width x width`` square covers (morphological opening), then every
    other reachable cell (doors, narrow gaps) joins the nearest room (geodesic BFS)."""
    from scipy import ndimage

    from . import _coverage_kernels as K

    wide = ndimage.binary_opening(reach, structure=np.ones((width, width), bool))
    lab, n = ndimage.label(wide)
    if n == 0:
        return np.full(reach.size, -1, dtype=np.int64), 0
    lab = lab.reshape(-1).astype(np.int64) - 1
    out = K.propagate_labels(moves, lab, n_dirs, offs)
    if not doors:
        # doors: joined cells next to a cell of another room belong to no room (covered on the way through)
        door = np.zeros(out.size, bool)
        for k in range(n_dirs):
            u = np.flatnonzero(((moves >> k) & 1).astype(bool) & (lab < 0) & (out >= 0))
            door[u[out[u + offs[k]] != out[u]]] = True
        out[door] = -1
    return out, int(n)


def _bcd_regions(reach: np.ndarray, axis: str | None) -> tuple[np.ndarray, int]:
    """Boustrophedon cells on the grid: lanes (maximal runs along the sweep axis) of neighbouring columns join
    one region while the join is one-to-one; a region is then swept lane by lane without revisits."""
    if axis is None:
        return np.full(reach.size, -1, dtype=np.int64), 0
    m = reach if axis == "vertical" else reach.T
    rows, cols = m.shape
    pad = np.zeros((rows + 2, cols), bool)
    pad[1:-1] = m
    d = np.diff(pad.astype(np.int8), axis=0)
    segs = []  # per column: (starts, ends) with ends exclusive
    for c in range(cols):
        segs.append((np.flatnonzero(d[:, c] == 1), np.flatnonzero(d[:, c] == -1)))
    offset = np.zeros(cols + 1, dtype=np.int64)
    offset[1:] = np.cumsum([len(a) for a, _ in segs])
    parent = np.arange(offset[-1])

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    for c in range(cols - 1):
        a0, a1 = segs[c]
        b0, b1 = segs[c + 1]
        if len(a0) == 0 or len(b0) == 0:
            continue
        # overlap of [a0, a1) with [b0, b1): a0 < b1 and b0 < a1
        ov = (a0[:, None] < b1[None, :]) & (b0[None, :] < a1[:, None])
        one_a = ov.sum(axis=1) == 1
        one_b = ov.sum(axis=0) == 1
        for i, j in zip(*np.nonzero(ov & one_a[:, None] & one_b[None, :]), strict=True):
            ri, rj = find(offset[c] + i), find(offset[c + 1] + j)
            if ri != rj:
                parent[rj] = ri
    roots = np.array([find(i) for i in range(offset[-1])], dtype=np.int64)
    _, lab = np.unique(roots, return_inverse=True)
    out = np.full(m.shape, -1, dtype=np.int64)
    for c in range(cols):
        a0, a1 = segs[c]
        for i in range(len(a0)):
            out[a0[i] : a1[i], c] = lab[offset[c] + i]
    if axis != "vertical":
        out = out.T
    return np.ascontiguousarray(out).reshape(-1), int(lab.max() + 1) if lab.size else 0


def _sweep_axis(reach: np.ndarray, sweep: str | None) -> str | None:
    """Lane direction: ``"auto"`` takes the axis along which the reachable runs are longer on average."""
    if sweep is None or sweep in ("vertical", "horizontal"):
        return sweep
    if sweep != "auto":
        raise ParameterError(f"sweep must be 'auto', 'vertical', 'horizontal' or None, got {sweep!r}")
    n = int(reach.sum())
    if n == 0:
        return "vertical"
    # number of runs = cells whose predecessor along the axis is not reachable
    runs_v = int((reach & ~np.vstack([np.zeros((1, reach.shape[1]), bool), reach[:-1]])).sum())
    runs_h = int((reach & ~np.hstack([np.zeros((reach.shape[0], 1), bool), reach[:, :-1]])).sum())
    return "vertical" if runs_v <= runs_h else "horizontal"


def _plan_global(cgrid: GridMap, s_flat: int, k: int, coverable: np.ndarray, reach: np.ndarray, pol_code: int,
                 hug_w: float, turn_w: float, rot_w: float, cross_w: float,
                 cross_mask: int, region: np.ndarray, home: np.ndarray, home_w: float,
                 full_first: bool, split_w: float = 0.0, window: float = 0.0,
                 rooms: dict | None = None, done: np.ndarray | None = None) -> tuple[list, list, np.ndarray]:
    """The paper's loop with a full BMC equilibrium (``bm.solve``) each step; O(N) per step.

    ``done``: flat cells covered before the start (the rank-tour part of a spliced plan).

    ``rooms`` (room plans of the default policy): the sweep plan the incremental planner chose for each room
    by simulation (``choice``) is applied when the robot first targets the room, exactly as there, and the
    room's leaders are then the only leaders until it is covered; every move still follows the full BMC field.
    """
    from . import _coverage_kernels as K
    from . import protocol
    from .solve import solve

    rows, cols = cgrid.shape
    covered = np.zeros((rows, cols), dtype=bool)
    uncov = np.where(reach, k * k, 0).astype(np.int64)
    for u in ([] if done is None else done.tolist()) + [s_flat]:
        _footprint_cover(u, cols, k, covered, coverable, uncov, reach)
    path, targets = [s_flat], []
    p = s_flat
    heading = -1
    cur = -1
    n_dirs = 4 if cgrid.connectivity == 4 else 8
    homew = home.copy()
    room_cross: dict[int, int] = {}
    planned: set[int] = set()
    if rooms is not None:
        flat_moves = np.ascontiguousarray(cgrid.moves.reshape(-1))
        offs = (DIRECTIONS[:, 0] * cols + DIRECTIONS[:, 1]).astype(np.int64)
        hd = np.full(rows * cols, math.inf)
        hk = np.empty(rows * cols * n_dirs + 16)
        hv = np.empty(rows * cols * n_dirs + 16, dtype=np.int64)
        flat_region = np.ascontiguousarray(region.reshape(-1))
    while True:
        leaders = reach & (uncov > 0)
        if not leaders.any():
            break
        if full_first and (reach & (uncov == k * k)).any():
            leaders = reach & (uncov == k * k)
        if cur >= 0 and (leaders & (region == cur)).any():
            leaders &= region == cur
        else:
            cur = -1
        cm = room_cross.get(cur, cross_mask)
        fld = solve(cgrid, leaders, method="event")
        x = fld.distances / cgrid.resolution
        if pol_code == 0:
            while True:  # one move per full BMC solve, as in the paper
                nxt = fld.path(divmod(p, cols))[1]
                p = nxt[0] * cols + nxt[1]
                path.append(p)
                _footprint_cover(p, cols, k, covered, coverable, uncov, reach)
                if leaders[nxt]:
                    targets.append(p)
                    break
                fld = solve(cgrid, reach & (uncov > 0), method="event")
            continue
        # smooth: DP over (node, heading) on the parent DAG of the global field from p
        pr = divmod(p, cols)
        dag: dict[int, list[tuple[int, int]]] = {}
        todo, seen = [pr], {pr}
        dfrom = None
        if window > 0.0:
            # the BMC field with the robot as the only leader: distances from p; every cell within the window
            # beyond the nearest leader, and the shortest-path DAG from p over them
            dfrom = np.asarray(solve(cgrid, [pr], method="event").distances, dtype=np.float64) / cgrid.resolution
            dbest = float(x[pr])
            lim = dbest + window + 1e-9 * (1.0 + dbest)
            inside = np.isfinite(dfrom) & (dfrom <= lim)
            steps = cgrid.step_costs / cgrid.resolution
            for cell in map(tuple, np.argwhere(inside)):
                kids = []
                b = int(cgrid.moves[cell])
                for kk in range(n_dirs):
                    if (b >> kk) & 1:
                        q = (cell[0] + int(DIRECTIONS[kk, 0]), cell[1] + int(DIRECTIONS[kk, 1]))
                        if inside[q] and abs(dfrom[q] - dfrom[cell] - steps[kk]) <= 1e-9 * (1.0 + dbest):
                            kids.append((q[0] * cols + q[1], kk))
                dag[cell[0] * cols + cell[1]] = kids
                seen.add(cell)
            todo = []
        while todo:
            u = todo.pop()
            if leaders[u] and u != pr:
                continue
            kids = []
            for q in protocol.parents(cgrid, fld.distances, u):
                kk = _dir_index(q[0] - u[0], q[1] - u[1])
                kids.append((q[0] * cols + q[1], kk))
                if q not in seen:
                    seen.add(q)
                    todo.append(q)
            dag[u[0] * cols + u[1]] = kids
        nodes = sorted(seen, key=lambda c: -x[c]) if dfrom is None else sorted(seen, key=lambda c: dfrom[c])
        rot: dict[tuple[int, int], float] = {}
        pred: dict[tuple[int, int], int] = {}
        for cell in nodes:
            u = cell[0] * cols + cell[1]
            if u not in dag:
                continue
            starts = [(-1, 0.0)] if u == p else [(h, rot[(u, h)]) for h in range(n_dirs) if (u, h) in rot]
            for h, base in starts:
                for v, kk in dag[u]:
                    hprev = heading if u == p else h
                    cst = base + (cross_w if (cm >> kk) & 1 else 0.0)
                    if hprev >= 0:
                        st = _steps(hprev, kk)
                        if st > 0:
                            cst += turn_w + rot_w * st / 2.0
                    ps = -1 if u == p else u * n_dirs + h
                    key = (v, kk)
                    if key not in rot or cst < rot[key] - 1e-12 or (cst <= rot[key] + 1e-12 and ps < pred[key]):
                        rot[key] = cst
                        pred[key] = ps
        best, best_s = math.inf, -1
        for (v, h), cst in rot.items():
            vc = divmod(v, cols)
            if not leaders[vc]:
                continue
            hug = 0
            for kk in range(4):
                r, c = vc[0] + int(DIRECTIONS[kk, 0]), vc[1] + int(DIRECTIONS[kk, 1])
                if not (0 <= r < rows and 0 <= c < cols) or not (reach[r, c] and uncov[r, c] > 0):
                    hug += 1
            sc = cst - hug_w * hug - home_w * homew[v]
            if dfrom is not None:
                sc += dfrom[vc]
            if split_w > 0.0:
                sc += split_w * max(K.split_count(v, cols, rows, uncov.reshape(-1), reach.reshape(-1), n_dirs) - 1, 0)
            s = v * n_dirs + h
            if sc < best - 1e-12 or (sc <= best + 1e-12 and s < best_s):
                best, best_s = sc, s
        room = int(region.flat[best_s // n_dirs])
        walk: list[int] = []
        if rooms is not None and cur < 0 and room >= 0 and room not in planned:
            planned.add(room)
            if rooms["plannable"][room] and int(rooms["choice"][room]) == K.EXACT:
                # the exact room walk the incremental planner chose, after the segment to the room's entry
                a, b = rooms["walk_ptr"][room]
                walk = [int(v) for v in rooms["walk_cells"][a:b]]
            elif rooms["plannable"][room]:
                room_cross[room] = int(K._set_variant(
                    int(rooms["choice"][room]), room, rooms["room_ptr"], rooms["room_cells"], rooms["sink_ptr"],
                    rooms["sinks"], home, homew, hd, flat_moves, offs, n_dirs, flat_region, rooms["w_axis"],
                    rooms["cm_axis"], cross_mask, hk, hv))
                cur = room
                continue  # search again, inside the room with its plan
        seg = []
        s = best_s
        heading = s % n_dirs
        while s >= 0:
            seg.append(s // n_dirs)
            s = pred[(s // n_dirs, s % n_dirs)]
        for u in reversed(seg):
            path.append(u)
            _footprint_cover(u, cols, k, covered, coverable, uncov, reach)
        p = seg[0]
        targets.append(p)
        if walk:
            for u in walk:
                if uncov.flat[u] > 0:
                    targets.append(u)
                path.append(u)
                _footprint_cover(u, cols, k, covered, coverable, uncov, reach)
            heading = _dir_index(*(np.subtract(divmod(walk[-1], cols), divmod(path[-2], cols))))
            p = walk[-1]
        if region.flat[p] >= 0 and (rooms is None or rooms["plannable"][region.flat[p]]):
            cur = int(region.flat[p])
    return path, targets, covered


def _dir_index(dr: int, dc: int) -> int:
    for k in range(8):
        if DIRECTIONS[k, 0] == dr and DIRECTIONS[k, 1] == dc:
            return k
    raise AssertionError((dr, dc))


def _steps(h: int, k: int) -> int:
    a = abs(int(_ANGLE8[h]) - int(_ANGLE8[k]))
    return min(a, 8 - a)


def turn_profile(path: Any) -> tuple[np.ndarray, np.ndarray]:
    """Move vectors' headings [rad] and the heading change at every move after the first.

    A change is wrapped into (-pi, pi]; a 180 degree reversal counts as one turn of pi.

    Examples
    --------
    >>> from biasedmin.coverage import turn_profile
    >>> h, d = turn_profile([(0, 0), (0, 1), (1, 1), (1, 0)])
    >>> [round(float(v), 3) for v in d]
    [-1.571, -1.571]
    """
    p = np.asarray(path, dtype=np.float64).reshape(-1, 2)
    if len(p) < 2:
        return np.zeros(0), np.zeros(0)
    dv = np.diff(p, axis=0)
    head = np.arctan2(-dv[:, 0], dv[:, 1])  # rows grow downwards: north is -row
    dth = np.diff(head)
    dth = (dth + np.pi) % (2 * np.pi) - np.pi
    dth[np.isclose(dth, -np.pi)] = np.pi
    return head, dth


def coverage_metrics(grid: GridMap, path: Any, tool: int = 1, reachable: np.ndarray | None = None,
                     speed: float = 0.3, omega: float = 0.52, connectivity: int | None = None) -> dict:
    """The standard coverage metrics of a path (coverage_anchors.md section 4).

    Definitions (R = reachable free cells, C = covered cells, counted on the map's cells):

    - ``coverage_ratio`` = |C ∩ R| / |R|; ``n_reachable``, ``n_covered``, ``n_unreachable`` (free cells not in R).
    - ``moves`` = number of steps; ``length_cells`` = Euclidean length in cells (diagonal sqrt 2);
      ``length_m`` = that times the resolution.
    - ``overlap`` = (swept - |C|) / |C| where ``swept`` counts the cells entering the footprint at every move
      (k^2 at the start, k per straight move, 2k - 1 per diagonal move). For ``tool=1`` and full coverage this
      is (moves - (|R| - 1)) / |R|, the revisit moves per free cell.
    - ``revisits`` = path positions already occupied earlier.
    - ``turns`` = heading changes (a 180 degree reversal counts 1); ``turns_per_cell`` = turns / |C|;
      ``rotation_rad`` = sum |dtheta|.
    - ``time_s`` = length_m / speed + rotation_rad / omega (IPA's estimate, v = 0.3 m/s, omega = 0.52 rad/s).
    - ``moves_lower_bound`` = a lower bound on moves: |R| - 1 for tool 1, else ceil((|R| - k^2) / s) with s =
      k (4-connected) or 2k - 1 (diagonals).

    Parameters
    ----------
    grid : GridMap
    path : sequence of (row, col)
        Footprint anchors (top-left cells) in order.
    tool : int
    reachable : bool array, optional
        R; default: the free cells (all of them count as reachable).

    Examples
    --------
    >>> import numpy as np, biasedmin as bm
    >>> grid = bm.GridMap(np.ones((2, 3), bool), connectivity=4)
    >>> m = bm.coverage_metrics(grid, [(0, 0), (0, 1), (0, 2), (1, 2), (1, 1), (1, 0)])
    >>> m["coverage_ratio"], m["moves"], m["overlap"], m["turns"]
    (1.0, 5, 0.0, 2)
    """
    k = int(tool)
    p = np.asarray(path, dtype=np.int64).reshape(-1, 2)
    rows, cols = grid.shape
    reach = grid.free if reachable is None else np.asarray(reachable, dtype=bool)
    covered = np.zeros((rows, cols), dtype=bool)
    anchors = np.zeros((rows, cols), dtype=bool)
    anchors[p[:, 0], p[:, 1]] = True
    covered = _dilate(anchors, k) & grid.free
    n_r = int(reach.sum())
    n_c = int((covered & reach).sum())
    dv = np.abs(np.diff(p, axis=0))
    diag = (dv[:, 0] == 1) & (dv[:, 1] == 1) if len(p) > 1 else np.zeros(0, bool)
    moves = len(p) - 1
    n_diag = int(diag.sum())
    length_cells = (moves - n_diag) + n_diag * math.sqrt(2)
    length_m = length_cells * grid.resolution
    _, dth = turn_profile(p)
    turns = int(np.count_nonzero(np.abs(dth) > 1e-9))
    rotation = float(np.abs(dth).sum())
    swept = k * k + (moves - n_diag) * k + n_diag * (2 * k - 1)
    n_cov_all = int(covered.sum())
    conn = grid.connectivity if connectivity is None else connectivity
    step = k if conn == 4 else 2 * k - 1
    lb = n_r - 1 if k == 1 else max(0, math.ceil((n_r - k * k) / step))
    uniq = int(np.unique(p[:, 0] * (int(p[:, 1].max()) + 1 if len(p) else 1) + p[:, 1]).size)
    return {
        "coverage_ratio": n_c / n_r if n_r else 1.0,
        "n_reachable": n_r,
        "n_covered": n_c,
        "n_unreachable": int((grid.free & ~reach).sum()),
        "moves": moves,
        "moves_lower_bound": lb,
        "length_cells": length_cells,
        "length_m": length_m,
        "overlap": (swept - n_cov_all) / n_cov_all if n_cov_all else 0.0,
        "revisits": len(p) - uniq,
        "turns": turns,
        "turns_per_cell": turns / n_c if n_c else 0.0,
        "rotation_rad": rotation,
        "time_s": length_m / speed + rotation / omega,
        "speed": speed,
        "omega": omega,
        "resolution": grid.resolution,
    }

