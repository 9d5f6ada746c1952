"""The incremental planner (policies "smooth" and "paper", ``field="incremental"``): the part of the BMC
equilibrium the robot needs, computed by a local search from the robot in the compiled kernel
(``_kernels.plan``), with the rooms, room sweep plans and the ``home`` (wavefront) field it is steered by.

:class:`Workspace` holds what one plan from one start needs: the configuration grid, the reachable set, the
rooms of each opening width and the ``home`` field; :meth:`Workspace.run` makes one whole plan.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import _progress
from ..errors import ParameterError
from ..graph import Graph
from ..grid import DIRECTIONS, GridMap
from ..solve import solve
from . import _kernels as K
from .config import CoverageConfig

__all__ = ["Workspace", "KernelPlan", "Rooms", "home_field", "walk_memo"]


@dataclass
class KernelPlan:
    """One plan of the compiled planner: flat ``path`` and ``targets``, the flat ``covered`` mask, and per room
    the sweep plan chosen (``choice``; ``_kernels.EXACT`` for an exact walk, whose cells are
    ``walk_cells[walk_ptr[room, 0]:walk_ptr[room, 1]]``)."""

    path: np.ndarray
    targets: np.ndarray
    covered: np.ndarray
    choice: np.ndarray
    walk_ptr: np.ndarray
    walk_cells: np.ndarray

    @classmethod
    def of(cls, res: tuple) -> KernelPlan:
        """From the kernel's result tuple (its third entry, the path length, is the path's own)."""
        path, targets, _, covered, choice, walk_ptr, walk_cells = res
        return cls(path, targets, covered, choice, walk_ptr, walk_cells)


@dataclass
class Rooms:
    """The rooms of the room plans (or the ``regions`` labels): a label per flat cell (-1: none), CSR tables of
    each room's cells and door sinks, and which rooms are planned as a whole."""

    region: np.ndarray
    n_regions: int
    room_ptr: np.ndarray
    room_cells: np.ndarray
    sink_ptr: np.ndarray
    sinks: np.ndarray
    plannable: np.ndarray
    walk_memo: np.ndarray  # the exact room walks searched so far in this workspace's plans (see walk_memo)


class Workspace:
    """Everything one coverage plan from one start needs, computed once and shared by every strategy.

    Parameters
    ----------
    grid : GridMap
        The map.
    cgrid : GridMap
        Its configuration grid (where the ``tool x tool`` footprint fits), same shape.
    start : (int, int)
        The start configuration (checked).
    policy : {"smooth", "paper"}
    tool, connectivity : int
    field : {"incremental", "global"}
    config : CoverageConfig

    Examples
    --------
    >>> import numpy as np, biasedmin as bm
    >>> from biasedmin.coverage import CoverageConfig
    >>> from biasedmin.coverage.incremental import Workspace
    >>> g = bm.GridMap(np.ones((3, 4), bool), connectivity=4)
    >>> ws = Workspace(g, g, (0, 0), "paper", 1, 4, "incremental", CoverageConfig())
    >>> ws.n_reach
    12
    """

    def __init__(self, grid: GridMap, cgrid: GridMap, start: tuple[int, int], policy: str, tool: int,
                 connectivity: int, field: str, config: CoverageConfig) -> None:
        from .metrics import _dilate

        cfg = config
        self.grid, self.cgrid, self.cfg, self.policy, self.field = grid, cgrid, cfg, policy, field
        self.tool, self.conn, self.start = tool, connectivity, start
        rows, cols = self.rows, self.cols = grid.shape
        self.moves = np.ascontiguousarray(cgrid.moves.reshape(-1))
        self.offs = np.array(cgrid.offsets)  # the model's flat step of each move (a writable copy)
        self.costs = np.asarray(cgrid.step_costs / grid.resolution, dtype=np.float64)  # search in cell units
        self.n_dirs = 4 if connectivity == 4 else 8
        self.s_flat = grid.state_index(start)
        self.reach = K.reach(self.moves, self.s_flat, self.n_dirs, self.offs)
        self.reach2 = self.reach.reshape(rows, cols)
        self.coverable = _dilate(self.reach2, tool) & grid.free
        self.uncov0 = np.where(self.reach, tool * tool, 0).astype(np.int64)
        self.n_reach = int(self.reach.sum())
        self.pol_code = pol = 0 if policy == "paper" else 1
        self.full_first = pol == 1 and tool > 1 and cfg.tool_lanes and cfg.regions is None
        self.axis = axis = sweep_axis(self.reach2, cfg.sweep)
        # moves with a component across the sweep lanes: E/W (+ diagonals) for vertical lanes, N/S for horizontal
        self.cross_mask = 0 if axis is None else (0b11111010 if axis == "vertical" else 0b11110101)
        if pol == 1 and cfg.regions == "bcd":
            self.region0, self.n_regions0 = bcd_regions(self.reach2, axis or "vertical")
        elif pol == 1 and cfg.regions == "rooms":
            self.region0, self.n_regions0 = rooms(self.reach2, cfg.room_width, self.moves, self.n_dirs, self.offs)
        else:
            self.region0, self.n_regions0 = np.full(self.reach.size, -1, dtype=np.int64), 0
        self.plan_max = int(cfg.room_plan) if (pol == 1 and cfg.regions is None and tool == 1) else 0
        self._room_sets: dict[int, Rooms] = {}
        self.win = float(cfg.window) if pol == 1 else 0.0  # the paper's rule: always the nearest leader
        self.w_axis = axis_weights(float(cfg.home_along))
        self.cm_axis = np.array([0b11111010, 0b11110101], dtype=np.int64)
        self.home, self.d_start, self.far = self._home()

    def rooms_of(self, width: int) -> Rooms:
        """The rooms of the room plans for an opening of ``width`` (or the ``regions`` labels), cached."""
        if width not in self._room_sets:
            reg, n_reg = self.region0, self.n_regions0
            if self.plan_max > 0:
                reg, n_reg = rooms(self.reach2, width, self.moves, self.n_dirs, self.offs, doors=False)
            tabs = room_tables(reg, n_reg, self.moves, self.offs, self.n_dirs, self.cols)
            plan_ok = np.zeros(max(n_reg, 1), dtype=bool)
            if self.plan_max > 0:
                for r in range(n_reg):
                    cs = tabs[1][tabs[0][r] : tabs[0][r + 1]]
                    rr, cc = np.divmod(cs, self.cols)
                    area = (rr.max() - rr.min() + 1) * (cc.max() - cc.min() + 1)
                    plan_ok[r] = cs.size <= self.plan_max and cs.size >= self.cfg.room_fill * area
            # small maps get many whole plans (portfolio, sinks, splices), which enter the same rooms again
            many = self.plan_max > 0 and self.conn == 4 and 2 * self.n_reach <= self.cfg.sink_search
            self._room_sets[width] = Rooms(reg, n_reg, *tabs, plan_ok,
                                           walk_memo(MEMO_WORDS_PER_CELL * self.n_reach if many else 0))
        return self._room_sets[width]

    def walk_nodes(self) -> int:
        """The nodes of the exact room walks searched so far in this workspace's plans (those the walk memo
        answered not counted; 0 where no memo is kept)."""
        return int(sum(int(m[4 + m[1]]) for m in (r.walk_memo for r in self._room_sets.values()) if m[1] > 0))

    def _home(self) -> tuple[np.ndarray, np.ndarray | None, int]:
        """The ``home`` field (flat, cell units), the distance from the start (None if not computed) and the
        default sink ``far`` (-1 unless ``sink="far"``)."""
        cfg, cgrid, grid = self.cfg, self.cgrid, self.grid
        if not (self.pol_code == 1 and cfg.home_weight != 0.0):
            return np.zeros(self.rows * self.cols), None, -1
        # BMC field with the start as the only leader: the distance home (the wavefront of Zelinsky et al.)
        home = np.asarray(solve(cgrid, [self.start]).distances, dtype=np.float64).reshape(-1) / grid.resolution
        home = np.where(np.isfinite(home), home, 0.0)
        d_start, far, axis = home, -1, self.axis
        if cfg.sink == "start" and cfg.home_along != 1.0:
            home = home_field(cgrid, self.start, axis, float(cfg.home_along))
        if cfg.sink == "line":
            # leaders: the far end of every line across the lanes, so the contours of the field run along
            # the lanes (4-connected distance to a point has diamond contours: a staircase of turns)
            vertical = (axis or "vertical") == "vertical"
            m = self.reach2 if vertical else self.reach2.T
            idx = np.arange(m.shape[1])
            has = m.any(axis=1)
            lo = np.where(m, idx, m.shape[1]).min(axis=1)
            hi = np.where(m, idx, -1).max(axis=1)
            sc = self.start[1] if vertical else self.start[0]
            ends = hi if (hi[has].max() - sc) >= (sc - lo[has].min()) else lo
            mask = np.zeros_like(m)
            mask[np.flatnonzero(has), ends[has]] = True
            if not vertical:
                mask = mask.T
            home = np.asarray(solve(cgrid, mask).distances, dtype=np.float64).reshape(-1)
            home = np.where(np.isfinite(home), home / grid.resolution, 0.0)
        if cfg.sink == "far":
            far = int(np.argmax(np.where(self.reach, home, -1.0)))  # a reachable cell, even if only the start
            home = home_field(cgrid, divmod(far, self.cols), axis, float(cfg.home_along))
        return home, d_start, far

    def run(self, home_f: np.ndarray, w: dict, start_f: int | None = None,
            uncov_f: np.ndarray | None = None) -> KernelPlan:
        """One whole plan of the compiled planner with ``home`` field ``home_f`` and weighting ``w``, from
        ``start_f`` (default: the start) with uncovered counts ``uncov_f`` (default: nothing covered)."""
        cfg = self.cfg
        start_f = self.s_flat if start_f is None else start_f
        uncov_f = self.uncov0 if uncov_f is None else uncov_f
        rm = self.rooms_of(w["room_width"])
        with _progress.task(f"coverage plan ({self.policy})", total=self.n_reach) as bar:
            return KernelPlan.of(K.plan(
                self.moves, self.offs, self.costs, self.n_dirs, self.cols, self.rows, start_f, self.tool,
                self.coverable.reshape(-1), uncov_f, self.reach, self.pol_code, w["hug_weight"], w["turn_weight"],
                w["rotation_weight"], w["cross_weight"], self.cross_mask, rm.region, rm.n_regions, home_f,
                w["home_weight"], self.full_first, True, float(cfg.split_weight), self.win, rm.room_ptr,
                rm.room_cells, rm.sink_ptr, rm.sinks, self.plan_max, float(cfg.move_cost), self.w_axis,
                self.cm_axis, float(cfg.exit_weight), rm.plannable, int(cfg.room_exact) if self.conn == 4 else 0,
                EXACT_BUDGET + EXACT_PER_CELL * self.n_reach, EXACT_ROOM, EXACT_SLACK, rm.walk_memo, bar.counter))

    def run_paper(self, start_f: int, uncov_f: np.ndarray) -> KernelPlan:
        """The paper's procedure (policy 0: first-argmin parents; no weights, rooms or room plans) from
        ``start_f`` with uncovered counts ``uncov_f``, tool 1 (the rest of a spliced rank tour)."""
        no_rooms = np.full(self.reach.size, -1, dtype=np.int64)
        tabs = room_tables(no_rooms, 0, self.moves, self.offs, self.n_dirs, self.cols)
        with _progress.task("coverage plan (paper, after a rank tour)", total=self.n_reach) as bar:
            return KernelPlan.of(K.plan(
                self.moves, self.offs, self.costs, self.n_dirs, self.cols, self.rows, start_f, 1,
                self.coverable.reshape(-1), uncov_f, self.reach, 0, 0.0, 0.0, 0.0, 0.0, 0, no_rooms, 0,
                np.zeros(self.reach.size), 0.0, False, True, 0.0, 0.0, *tabs, 0, float(self.cfg.move_cost),
                self.w_axis, self.cm_axis, 0.0, np.zeros(1, dtype=bool), 0, 0, 0,
                0.0, walk_memo(0), bar.counter))  # 0.0: the types of the call in run (one compile)

    def replay_rooms(self, rm: Rooms, plan: KernelPlan) -> dict | None:
        """The room plans ``plan`` chose, as ``paper.plan_global`` replays them with the full field."""
        if self.plan_max <= 0:
            return None
        return {"plannable": rm.plannable, "choice": plan.choice, "room_ptr": rm.room_ptr,
                "room_cells": rm.room_cells, "sink_ptr": rm.sink_ptr, "sinks": rm.sinks, "w_axis": self.w_axis,
                "cm_axis": self.cm_axis, "walk_ptr": plan.walk_ptr, "walk_cells": plan.walk_cells}


# exact room walks: search nodes for all rooms (a fixed part + per reachable cell, so the time stays linear),
# at most EXACT_ROOM per room (an open 5 x 5 room needs 5-20 thousand); every end state of the fewest cost is
# kept (with EXACT_SLACK > 0 also those within it of the fewest)
EXACT_BUDGET, EXACT_PER_CELL, EXACT_ROOM, EXACT_SLACK = 400_000, 15, 50_000, 0.0
# the memo of those walks across the plans of one small map: int64 words per reachable cell and hash slots (the
# room grids used 6-19 words per cell and at most 77 slots, the floor plans under 1 word per cell; when it is
# full, walks are searched as without it)
MEMO_WORDS_PER_CELL, MEMO_SLOTS = 64, 1 << 13


def walk_memo(n_words: int, n_slots: int = MEMO_SLOTS) -> np.ndarray:
    """An empty memo of exact room walks for ``_kernels.room_walks_memo``, of ``n_words`` words and
    ``n_slots`` hash slots (``n_words`` 0: no memo, nothing is kept).

    Examples
    --------
    >>> from biasedmin.coverage.incremental import walk_memo
    >>> m = walk_memo(100, 8)
    >>> int(m[0]), int(m[1]), m.size, int(walk_memo(0)[1])
    (13, 8, 113, 0)
    """
    if n_words <= 0:
        return np.zeros(4, dtype=np.int64)
    memo = np.zeros(5 + n_slots + n_words, dtype=np.int64)
    # memo[2 + n_slots]: the slots in use, [3 + n_slots]: the hits, [4 + n_slots]: the nodes searched
    memo[0], memo[1] = 5 + n_slots, n_slots
    return memo


def leaf_sinks(room_ptr: np.ndarray, room_cells: np.ndarray, sink_ptr: np.ndarray, d_start: np.ndarray,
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


def axis_weights(along: float) -> np.ndarray:
    """Edge weights of a room's wavefront field per move k: row 0 vertical lanes, row 1 horizontal."""
    out = np.empty((2, 8))
    for k in range(8):
        dr, dc = abs(int(DIRECTIONS[k, 0])), abs(int(DIRECTIONS[k, 1]))
        out[0, k] = math.hypot(dr * along, dc)
        out[1, k] = math.hypot(dc * along, dr)
    return out


def room_tables(region: np.ndarray, n_regions: int, moves: np.ndarray, offs: np.ndarray, n_dirs: int,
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
    from scipy import ndimage  # here, not at the top: scipy.ndimage adds ~0.3 s to every CLI start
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


def home_field(cgrid: GridMap, leader: tuple[int, int], axis: str | None, along: float) -> np.ndarray:
    """BMC equilibrium with one leader on the configuration grid, in cell units, flat (0 where unreachable).

    ``along`` < 1 biases the edge weights: a move along the lanes (N/S for vertical lanes) costs ``along``,
    one across them 1 (a diagonal sqrt(1 + along^2)), so in open space the contours run along the lanes.
    With a single leader every sublevel set of the field stays connected (each cell's shortest path to the
    leader runs through lower values), whatever the positive weights.
    """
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


def rooms(reach: np.ndarray, width: int, moves: np.ndarray, n_dirs: int, offs: np.ndarray,
           doors: bool = True) -> tuple[np.ndarray, int]:
    """Rooms: components of the cells a ``width x width`` square covers (morphological opening), then every
    other reachable cell (doors, narrow gaps) joins the nearest room (geodesic BFS)."""
    from scipy import ndimage  # here, not at the top: scipy.ndimage adds ~0.3 s to every CLI start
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


def bcd_regions(reach: np.ndarray, axis: str | None) -> tuple[np.ndarray, int]:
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


def sweep_axis(reach: np.ndarray, sweep: str | None) -> str | None:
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
