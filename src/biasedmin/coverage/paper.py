"""The paper's procedure with the full BMC equilibrium (``field="global"``): every step solves the whole map
(:func:`biasedmin.solve`) with the uncovered cells as leaders and the robot follows parents; O(N) per step.

The incremental kernels (``_kernels.plan`` with policy 0) compute the same moves from a local search; this
module is their reference and the replay of plans chosen by the incremental planner (room plans, splices),
every move following the full field.
"""

from __future__ import annotations

import math

import numpy as np

from .. import protocol
from ..grid import DIRECTIONS, GridMap
from ..solve import solve
from . import _kernels as K

__all__ = ["plan_global", "footprint_cover"]

_ANGLE8 = np.array([2, 0, 6, 4, 1, 7, 5, 3])  # heading of DIRECTIONS[k] in 45 degree units, CCW from east


def plan_global(cgrid: GridMap, s_flat: int, k: int, coverable: np.ndarray, reach: np.ndarray, pol_code: int,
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
    rows, cols = cgrid.shape
    covered = np.zeros((rows, cols), dtype=bool)
    uncov = np.where(reach, k * k, 0).astype(np.int64)
    for u in ([] if done is None else done.tolist()) + [s_flat]:
        footprint_cover(u, cols, k, covered, coverable, uncov, reach)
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
                footprint_cover(p, cols, k, covered, coverable, uncov, reach)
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
            footprint_cover(u, cols, k, covered, coverable, uncov, reach)
        p = seg[0]
        targets.append(p)
        if walk:
            for u in walk:
                if uncov.flat[u] > 0:
                    targets.append(u)
                path.append(u)
                footprint_cover(u, cols, k, covered, coverable, uncov, reach)
            heading = _dir_index(*(np.subtract(divmod(walk[-1], cols), divmod(path[-2], cols))))
            p = walk[-1]
        if region.flat[p] >= 0 and (rooms is None or rooms["plannable"][region.flat[p]]):
            cur = int(region.flat[p])
    return path, targets, covered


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
