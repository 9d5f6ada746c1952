"""The paper's procedure with the full BMC equilibrium (``field="global"``): every step solves the whole map
(:func:`biasedmin.solve`) with the uncovered cells as leaders and the robot follows parents; O(N) per step.

The incremental kernels (``_kernels.plan`` with policy 0) compute the same moves from a local search; this
module is their reference and the replay of plans chosen by the incremental planner (room plans, splices),
every move following the full field.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import protocol
from ..grid import DIRECTIONS, GridMap
from ..solve import solve
from . import _kernels as K

__all__ = ["plan_global", "Steering", "footprint_cover"]

_ANGLE8 = np.array([2, 0, 6, 4, 1, 7, 5, 3])  # heading of DIRECTIONS[k] in 45 degree units, CCW from east


@dataclass
class Steering:
    """How the full-field planner picks its targets: ``pol_code`` 0 is the paper's rule (first-argmin parents,
    no weights), 1 the smooth policy's DP over (cell, heading) with these weights, the ``home`` field and its
    weight, the lane mask ``cross_mask``, ``full_first`` (tool lanes), the split penalty and the ``window``."""

    pol_code: int = 0
    hug_w: float = 0.0
    turn_w: float = 0.0
    rot_w: float = 0.0
    cross_w: float = 0.0
    cross_mask: int = 0
    home: np.ndarray | None = None
    home_w: float = 0.0
    full_first: bool = False
    split_w: float = 0.0
    window: float = 0.0


def plan_global(cgrid: GridMap, s_flat: int, k: int, coverable: np.ndarray, reach: np.ndarray, steer: Steering,
                region: np.ndarray, rooms: dict | None = None,
                done: np.ndarray | None = None) -> tuple[list, list, np.ndarray]:
    """The paper's loop with a full BMC equilibrium (``bm.solve``) each step; O(N) per step.

    ``done``: flat cells covered before the start (the rank-tour part of a spliced plan). ``region``: room
    labels (-1: none), map-shaped. Returns the flat path, the flat targets and the covered mask.

    ``rooms`` (room plans of the default policy): the sweep plan the incremental planner chose for each room
    by simulation (``choice``) is applied when the robot first targets the room, exactly as there, and the
    room's leaders are then the only leaders until it is covered; every move still follows the full BMC field.

    Examples
    --------
    >>> import numpy as np, biasedmin as bm
    >>> from biasedmin.coverage.paper import Steering, plan_global
    >>> g = bm.GridMap(np.ones((2, 3), bool), connectivity=4)
    >>> path, targets, covered = plan_global(g, 0, 1, g.free, g.free, Steering(home=np.zeros(6)),
    ...                                      np.full((2, 3), -1))
    >>> path, bool(covered.all())
    ([0, 1, 2, 5, 4, 3], True)
    """
    return _GlobalRun(cgrid, s_flat, k, coverable, reach, steer, region, rooms, done).run()


class _GlobalRun:
    """The state of one full-field plan (see :func:`plan_global`)."""

    def __init__(self, cgrid: GridMap, s_flat: int, k: int, coverable: np.ndarray, reach: np.ndarray,
                 steer: Steering, region: np.ndarray, rooms: dict | None, done: np.ndarray | None) -> None:
        self.cgrid, self.k, self.coverable, self.reach, self.st = cgrid, k, coverable, reach, steer
        self.region, self.rooms = region, rooms
        rows, cols = self.rows, self.cols = cgrid.shape
        self.covered = np.zeros((rows, cols), dtype=bool)
        self.uncov = np.where(reach, k * k, 0).astype(np.int64)
        for u in ([] if done is None else done.tolist()) + [s_flat]:
            self.cover(u)
        self.path, self.targets = [s_flat], []
        self.p, self.heading, self.cur = s_flat, -1, -1
        self.n_dirs = 4 if cgrid.connectivity == 4 else 8
        home = steer.home if steer.home is not None else np.zeros(rows * cols)
        self.home, self.homew = home, home.copy()
        self.room_cross: dict[int, int] = {}
        self.planned: set[int] = set()
        if rooms is not None:
            self.flat_moves = np.ascontiguousarray(cgrid.moves.reshape(-1))
            self.offs = (DIRECTIONS[:, 0] * cols + DIRECTIONS[:, 1]).astype(np.int64)
            self.hd = np.full(rows * cols, math.inf)
            self.hk = np.empty(rows * cols * self.n_dirs + 16)
            self.hv = np.empty(rows * cols * self.n_dirs + 16, dtype=np.int64)
            self.flat_region = np.ascontiguousarray(region.reshape(-1))

    def cover(self, u: int) -> None:
        footprint_cover(u, self.cols, self.k, self.covered, self.coverable, self.uncov, self.reach)

    def run(self) -> tuple[list, list, np.ndarray]:
        reach, uncov, k, region, st = self.reach, self.uncov, self.k, self.region, self.st
        while True:
            leaders = reach & (uncov > 0)
            if not leaders.any():
                break
            if st.full_first and (reach & (uncov == k * k)).any():
                leaders = reach & (uncov == k * k)
            if self.cur >= 0 and (leaders & (region == self.cur)).any():
                leaders &= region == self.cur
            else:
                self.cur = -1
            fld = solve(self.cgrid, leaders, method="event")
            if st.pol_code == 0:
                self._paper_steps(fld, leaders)
                continue
            best_s, pred = self._best_target(fld, leaders)
            if self._enter_room(best_s):
                continue  # search again, inside the room with its plan
            self._follow(best_s, pred)
        return self.path, self.targets, self.covered

    def _paper_steps(self, fld: Any, leaders: np.ndarray) -> None:
        """The paper's rule: one move per full BMC solve, along the first-argmin parent, up to a leader."""
        cols = self.cols
        while True:
            nxt = fld.path(divmod(self.p, cols))[1]
            self.p = nxt[0] * cols + nxt[1]
            self.path.append(self.p)
            self.cover(self.p)
            if leaders[nxt]:
                self.targets.append(self.p)
                return
            fld = solve(self.cgrid, self.reach & (self.uncov > 0), method="event")

    def _dag(self, fld: Any, leaders: np.ndarray, x: np.ndarray) -> tuple[dict, set, np.ndarray | None]:
        """The parent DAG of the global field from the robot (or, with a window, the shortest-path DAG from
        the robot over every cell within the window beyond the nearest leader), its cells, and the distances
        from the robot (None without a window)."""
        cgrid, cols, n_dirs, p = self.cgrid, self.cols, self.n_dirs, self.p
        pr = divmod(p, cols)
        dag: dict[int, list[tuple[int, int]]] = {}
        todo, seen = [pr], {pr}
        dfrom = None
        if self.st.window > 0.0:
            # the BMC field with the robot as the only leader: distances from p
            dfrom = np.asarray(solve(cgrid, [pr], method="event").distances, dtype=np.float64) / cgrid.resolution
            dbest = float(x[pr])
            lim = dbest + self.st.window + 1e-9 * (1.0 + dbest)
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
        return dag, seen, dfrom

    def _costs(self, dag: dict, nodes: list) -> tuple[dict, dict]:
        """DP over (cell, heading) on the DAG: the least turn, rotation and cross-lane cost to each state and
        its predecessor state (-1: the robot)."""
        st, cols, n_dirs, p = self.st, self.cols, self.n_dirs, self.p
        cm = self.room_cross.get(self.cur, st.cross_mask)
        rot: dict[tuple[int, int], float] = {}
        pred: dict[tuple[int, int], int] = {}
        for cell in nodes:
            u = cell[0] * cols + cell[1]
            if u not in dag:
                continue
            starts = [(-1, 0.0)] if u == p else [(h, rot[(u, h)]) for h in range(n_dirs) if (u, h) in rot]
            for h, base in starts:
                for v, kk in dag[u]:
                    hprev = self.heading if u == p else h
                    cst = base + (st.cross_w if (cm >> kk) & 1 else 0.0)
                    if hprev >= 0:
                        s = _steps(hprev, kk)
                        if s > 0:
                            cst += st.turn_w + st.rot_w * s / 2.0
                    ps = -1 if u == p else u * n_dirs + h
                    key = (v, kk)
                    if key not in rot or cst < rot[key] - 1e-12 or (cst <= rot[key] + 1e-12 and ps < pred[key]):
                        rot[key] = cst
                        pred[key] = ps
        return rot, pred

    def _best_target(self, fld: Any, leaders: np.ndarray) -> tuple[int, dict]:
        """The smooth policy's target state (cell * n_dirs + heading) of least score, and the DP predecessors."""
        st, rows, cols, n_dirs, reach, uncov = self.st, self.rows, self.cols, self.n_dirs, self.reach, self.uncov
        x = fld.distances / self.cgrid.resolution
        dag, seen, dfrom = self._dag(fld, leaders, x)
        nodes = sorted(seen, key=lambda c: -x[c]) if dfrom is None else sorted(seen, key=lambda c: dfrom[c])
        rot, pred = self._costs(dag, nodes)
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
            sc = cst - st.hug_w * hug - st.home_w * self.homew[v]
            if dfrom is not None:
                sc += dfrom[vc]
            if st.split_w > 0.0:
                sc += st.split_w * max(K.split_count(v, cols, rows, uncov.reshape(-1), reach.reshape(-1),
                                                     n_dirs) - 1, 0)
            s = v * n_dirs + h
            if sc < best - 1e-12 or (sc <= best + 1e-12 and s < best_s):
                best, best_s = sc, s
        return best_s, pred

    def _enter_room(self, best_s: int) -> bool:
        """Apply the room plan chosen for the target's room when the robot first targets it: an exact walk
        (kept for :meth:`_follow`, False) or a sweep plan (True: search again inside the room)."""
        rooms, room = self.rooms, int(self.region.flat[best_s // self.n_dirs])
        self.walk: list[int] = []
        if rooms is None or self.cur >= 0 or room < 0 or room in self.planned:
            return False
        self.planned.add(room)
        if rooms["plannable"][room] and int(rooms["choice"][room]) == K.EXACT:
            # the exact room walk the incremental planner chose, after the segment to the room's entry
            a, b = rooms["walk_ptr"][room]
            self.walk = [int(v) for v in rooms["walk_cells"][a:b]]
        elif rooms["plannable"][room]:
            self.room_cross[room] = int(K._set_variant(
                int(rooms["choice"][room]), room, rooms["room_ptr"], rooms["room_cells"], rooms["sink_ptr"],
                rooms["sinks"], self.home, self.homew, self.hd, self.flat_moves, self.offs, self.n_dirs,
                self.flat_region, rooms["w_axis"], rooms["cm_axis"], self.st.cross_mask, self.hk, self.hv))
            self.cur = room
            return True
        return False

    def _follow(self, best_s: int, pred: dict) -> None:
        """Move along the DP's path to the target (then the room's exact walk, if any); update the room."""
        n_dirs, cols, path = self.n_dirs, self.cols, self.path
        seg = []
        s = best_s
        self.heading = s % n_dirs
        while s >= 0:
            seg.append(s // n_dirs)
            s = pred[(s // n_dirs, s % n_dirs)]
        for u in reversed(seg):
            path.append(u)
            self.cover(u)
        self.p = seg[0]
        self.targets.append(self.p)
        if self.walk:
            for u in self.walk:
                if self.uncov.flat[u] > 0:
                    self.targets.append(u)
                path.append(u)
                self.cover(u)
            self.heading = _dir_index(*(np.subtract(divmod(self.walk[-1], cols), divmod(path[-2], cols))))
            self.p = self.walk[-1]
        r = self.region.flat[self.p]
        if r >= 0 and (self.rooms is None or self.rooms["plannable"][r]):
            self.cur = int(r)


def footprint_cover(u: int, cols: int, k: int, covered: np.ndarray, coverable: np.ndarray,
                     uncov: np.ndarray, reach: np.ndarray) -> None:
    """Mark the footprint at configuration ``u`` covered; every configuration overlapping a newly covered
    cell has one uncovered cell fewer (``uncov``)."""
    r0, c0 = divmod(u, cols)
    for r in range(r0, r0 + k):
        for c in range(c0, c0 + k):
            if covered[r, c] or not coverable[r, c]:
                continue
            covered[r, c] = True
            q0, q1 = max(0, r - k + 1), max(0, c - k + 1)
            blk = uncov[q0 : r + 1, q1 : c + 1]
            blk[reach[q0 : r + 1, q1 : c + 1] & (blk > 0)] -= 1


def _dir_index(dr: int, dc: int) -> int:
    for k in range(8):
        if DIRECTIONS[k, 0] == dr and DIRECTIONS[k, 1] == dc:
            return k
    raise AssertionError((dr, dc))


def _steps(h: int, k: int) -> int:
    a = abs(int(_ANGLE8[h]) - int(_ANGLE8[k]))
    return min(a, 8 - a)
