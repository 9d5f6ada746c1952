"""The shortcut pass (biasedmin.coverage.shortcut): redundant stretches of a coverage path replaced by shorter
transits. Checked independently: every splice's transit walked again on scipy's Dijkstra fields over a (cell,
heading) graph built with loops gives the same path and T falls at every splice (PlanTime on the whole path);
on tiny maps the pass does at least as well as the best single splice found by brute force (every stretch,
exact-priced Dijkstra); on random maps it never drops a cell (covered set == flood fill of the reachable set),
every move is legal and T never rises; the planner's candidate and its switch."""

from __future__ import annotations

import math

import numpy as np
import pytest
from _gridcheck import heading_graph
from scipy import ndimage
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

import biasedmin as bm
from biasedmin.coverage import _shortcut_kernels as SK
from biasedmin.coverage import _tour_kernels as RT
from biasedmin.coverage.metrics import PlanTime
from biasedmin.coverage.shortcut import allowance, shortcut_path

TURN = (3, 6)
STEPS = ((-1, 0), (0, 1), (1, 0), (0, -1))  # headings N, E, S, W


def _flood(free, start):
    lab, _ = ndimage.label(free)  # 4-connected by default
    return lab == lab[start]


def _check_walk(free, start, path_f):
    """Unit 4-moves on free cells from the start, every cell of the start's component visited."""
    r, c = np.divmod(np.asarray(path_f), free.shape[1])
    assert (r[0], c[0]) == start
    assert np.all(np.abs(np.diff(r)) + np.abs(np.diff(c)) == 1), "a jump or a diagonal"
    assert free[r, c].all(), "a move onto an obstacle"
    seen = np.zeros(free.shape, bool)
    seen[r, c] = True
    assert (seen == _flood(free, start)).all(), "a cell dropped"


def _states(reach, move, quarter, half):
    """The (cell, heading) graph built with loops (node 4 x cell + heading), as a sparse matrix."""
    return heading_graph(reach, move, quarter, half)


def _heading(a, b, cols):
    return {-cols: 0, 1: 1, cols: 2, -1: 3}[int(b - a)]


def _tiny_maps():
    """(free, start, path): complete walks with redundant stretches."""
    out = []
    # 4 x 4 room and a cell below (3, 0): a boustrophedon of the columns with U-turns through row 3, then row 3
    # walked back to reach (4, 0), so both row-3 U-turns are redundant
    free = np.zeros((5, 4), bool)
    free[:4] = True
    free[4, 0] = True
    cells = [(r, 0) for r in range(4)] + [(r, 1) for r in range(3, -1, -1)] + [(r, 2) for r in range(4)] + \
            [(r, 3) for r in range(3, -1, -1)] + [(r, 3) for r in range(1, 4)] + [(3, 2), (3, 1), (3, 0), (4, 0)]
    out.append((free, (0, 0), cells))
    # a 3 x 5 room walked row by row, then the middle row again back to (0, 2): a redundant tail
    free = np.ones((3, 5), bool)
    cells = [(0, c) for c in range(5)] + [(1, c) for c in range(4, -1, -1)] + [(2, c) for c in range(5)] + \
            [(1, 4), (1, 3), (1, 2), (0, 2)]
    out.append((free, (0, 0), cells))
    return out


def _flat(cells, cols):
    return np.array([r * cols + c for r, c in cells], dtype=np.int64)


def test_docstring_examples_and_allowance():
    assert allowance(10_000) == pytest.approx(1.0e6)  # half of the 2 s budget
    assert allowance(10_000, spent=1.9e6) == pytest.approx(0.05 * 2.0e6)  # the floor
    free, start, cells = _tiny_maps()[0]
    cols = free.shape[1]
    out, info = shortcut_path(free, _flat(cells, cols), TURN, PlanTime(cols, 0.3, 0.3, 0.52), allowance=0.0)
    assert info.splices == 0 and out.tolist() == _flat(cells, cols).tolist()  # no work allowed: unchanged


@pytest.mark.parametrize("k", range(2))
def test_tiny_maps_at_least_as_good_as_the_best_single_splice_by_brute_force(k):
    free, start, cells = _tiny_maps()[k]
    rows, cols = free.shape
    p = _flat(cells, cols)
    _check_walk(free, start, p)
    obj = PlanTime(cols, 0.3, 0.3, 0.52)
    # exact pricing of T: a move 1 s, a quarter turn (pi / 2) / 0.52 s, a half turn twice that
    q = (math.pi / 2) / 0.52
    dist = dijkstra(_states(free, 1.0, q, 2 * q))
    pred = dijkstra(_states(free, 1.0, q, 2 * q), return_predecessors=True)[1]
    t0 = obj.time(p)
    best = t0
    for i in range(1, p.size):
        for j in range(i, p.size):
            keep = np.concatenate([p[:i], p[j + 1:]])
            if not set(p[i: j + 1].tolist()) <= set(keep.tolist()):
                continue  # a cell only visited inside the stretch
            if j == p.size - 1:
                best = min(best, obj.time(p[:i]))
                continue
            h_in = _heading(p[i - 2], p[i - 1], cols) if i >= 2 else None
            h_out = _heading(p[j + 1], p[j + 2], cols) if j + 2 < p.size else _heading(p[j], p[j + 1], cols)
            srcs = [4 * p[i - 1] + h for h in range(4)] if h_in is None else [4 * p[i - 1] + h_in]
            s = min(srcs, key=lambda u: dist[u, 4 * p[j + 1] + h_out])
            tgt = 4 * p[j + 1] + h_out
            walk, u = [], tgt
            while u != s:  # the exact-priced shortest transit, back from its end
                walk.append(u)
                u = pred[s, u]
            moved = [x // 4 for x in reversed(walk)]
            mid = [moved[t] for t in range(len(moved)) if moved[t] != (moved[t - 1] if t else s // 4)]
            cand = np.concatenate([p[:i], np.array(mid, dtype=np.int64), p[j + 2:]]) if mid else \
                np.concatenate([p[:i], p[j + 2:]])
            best = min(best, obj.time(cand))
    assert best < t0 - 1.0  # each tiny map has a splice worth a move or more
    out, info = shortcut_path(free, p, TURN, obj)
    _check_walk(free, start, out)
    assert info.splices >= 1
    assert obj.time(out) <= best + 1e-9, (obj.time(out), best, t0)
    assert info.after == pytest.approx(obj.time(out)) and info.before == pytest.approx(t0)


def _replayed(free, p, obj, turn, flips=0):
    """The pass run once, its splices walked again on scipy's fields: the path after each splice."""
    cols = free.shape[1]
    flat = np.ascontiguousarray(free.reshape(-1))
    rev = dijkstra(_states(free, 1, *turn).T.tocsr())  # rev[t, u]: cost from u to t
    price = np.array([obj.resolution / obj.speed, (math.pi / 2) / obj.turn_rate, math.pi / obj.turn_rate])
    buf = np.empty(2 * p.size + 64, dtype=np.int64)
    buf[: p.size] = p
    cnt = np.bincount(p, minlength=flat.size).astype(np.int64)
    log = np.zeros((4 * p.size, 8), dtype=np.int64)
    n_path, made, n_log, _ = SK.shortcut_pass(flat, cols, buf, p.size, cnt, tuple(turn), price, (16, flips),
                                              math.inf, (0.02, 0.01), log, 0)
    paths = [p.tolist()]
    cov = np.ones(flat.size, bool)
    out = np.empty(4 * flat.size + 4, dtype=np.int64)

    def leg(src, tgt):
        d = np.where(np.isfinite(rev[tgt]), rev[tgt], float(RT.INF)).astype(np.int64)
        m, _ = RT._follow(flat, cols, d, src, turn, cov, out)
        assert m >= 0
        return out[:m].tolist()

    for i, j, k, s1, t1, s2, t2, m in log[:n_log].tolist():
        cur = paths[-1]
        if k < 0 and m < 0:  # a tail cut
            paths.append(cur[:i])
        elif k < 0:
            paths.append(cur[:i] + leg(s1, t1) + cur[j + 2:])
        else:  # the walk after the stretch reversed
            paths.append(cur[:i] + leg(s1, t1) + cur[j + 1:k][::-1] + leg(s2, t2) + cur[k + 2:])
    assert paths[-1] == buf[:n_path].tolist(), "the kernel's transits are not shortest ones on scipy's fields"
    assert made == n_log
    return paths, int((log[:n_log, 2] >= 0).sum())


def _random_maps():
    d = bm.datasets
    out = [d.room_grid(3, 3, room=4, seed=0), d.floor_plan(30, 40, seed=0, min_room=6, door=1),
           d.floor_plan(36, 44, seed=3, min_room=6, door=1, furniture=1.0)]
    return [bm.GridMap(g.free, connectivity=4, resolution=0.3) for g in out]


@pytest.mark.parametrize("k", range(3))
def test_splices_replayed_on_scipy_fields_complete_legal_and_each_lowers_T(k):
    grid = _random_maps()[k]
    free = grid.free
    start = tuple(int(v) for v in np.argwhere(free)[0])
    cols = free.shape[1]
    plan = bm.cover(grid, start, shortcuts=False)
    p = plan.path_array[:, 0] * cols + plan.path_array[:, 1]
    obj = PlanTime(cols, 0.3, 0.3, 0.52)
    for flips in (0, 4):
        paths, _ = _replayed(_flood(free, start), p, obj, TURN, flips)
        for a, b in zip(paths[:-1], paths[1:], strict=True):
            _check_walk(free, start, b)
            ta, tb = obj.time(a), obj.time(b)
            assert tb < ta - 1e-9 or (tb <= ta + 1e-9 and len(b) < len(a)), (ta, tb)
    out, info = shortcut_path(_flood(free, start), p, TURN, obj)
    _check_walk(free, start, out)
    assert obj.time(out) <= obj.time(p)


def test_random_walks_never_lose_a_cell_or_time():
    rng = np.random.default_rng(5)
    gained = flipped = 0
    for _ in range(12):
        free = rng.random((9, 11)) > 0.2
        start = tuple(int(v) for v in np.argwhere(free)[0])
        reach = _flood(free, start)
        cols = free.shape[1]
        # a greedy random covering walk: a shortest path to a random uncovered cell, repeated
        cells = np.flatnonzero(reach.reshape(-1))
        seen, walk = {start[0] * cols + start[1]}, [start[0] * cols + start[1]]
        g = _grid_graph(reach)
        while len(seen) < cells.size:
            todo = [c for c in cells if c not in seen]
            goal = int(rng.choice(todo))
            _, pred = dijkstra(g, indices=walk[-1], return_predecessors=True)
            leg, u = [], goal
            while u != walk[-1]:
                leg.append(u)
                u = pred[u]
            for u in reversed(leg):
                walk.append(int(u))
                seen.add(int(u))
        p = np.array(walk, dtype=np.int64)
        obj = PlanTime(cols, 0.3, 0.3, 0.52)
        out, info = shortcut_path(reach, p, TURN, obj)
        _check_walk(free, start, out)
        assert obj.key(out)[0] <= obj.key(p)[0] + 1e-9
        gained += info.splices > 0 and obj.time(out) < obj.time(p) - 1e-9
        paths, n_flips = _replayed(reach, p, obj, TURN, flips=4)
        flipped += n_flips
        for a, b in zip(paths[:-1], paths[1:], strict=True):
            _check_walk(free, start, b)
            assert obj.time(b) < obj.time(a) - 1e-9 or (obj.time(b) <= obj.time(a) + 1e-9 and len(b) < len(a))
    assert gained >= 6  # random walks are full of redundant stretches
    assert flipped >= 1  # and some pay only with the walk after them reversed


def _grid_graph(reach):
    rows, cols = reach.shape
    src, dst = [], []
    for r in range(rows):
        for c in range(cols):
            if reach[r, c]:
                for dr, dc in STEPS:
                    rr, cc = r + dr, c + dc
                    if 0 <= rr < rows and 0 <= cc < cols and reach[rr, cc]:
                        src.append(r * cols + c), dst.append(rr * cols + cc)
    n = rows * cols
    return csr_matrix((np.ones(len(src)), (src, dst)), shape=(n, n))


def test_planner_candidate_switch_and_global_replay():
    grid = bm.GridMap(bm.datasets.room_grid(3, 3, room=4, seed=0).free, connectivity=4, resolution=0.3)
    start = tuple(int(v) for v in np.argwhere(grid.free)[0])
    # the plain labellings (with LP lanes a runner-up tour's shortcuts win here, "rank tour #2 (LP lanes) +
    # shortcuts" against "rank tour (LP lanes)" without the pass: tests/test_coverage_lp_axes.py)
    on = bm.cover(grid, start, lp_lanes=0)
    off = bm.cover(grid, start, shortcuts=False, lp_lanes=0)
    m, mo = on.metrics, off.metrics
    assert not any(n.endswith(" + shortcuts") for n in mo["candidates"])
    assert {n: t for n, t in m["candidates"].items() if not n.endswith(" + shortcuts")} == mo["candidates"]
    assert m["planner"] == mo["planner"] + " + shortcuts", (m["planner"], mo["planner"])
    assert m["time_s"] < mo["time_s"] and m["moves"] < mo["moves"]
    assert math.isclose(m["candidates"][m["planner"]], m["time_s"], rel_tol=1e-9)
    cols = grid.shape[1]
    _check_walk(grid.free, start, on.path_array[:, 0] * cols + on.path_array[:, 1])
    glob = bm.cover(grid, start, field="global", lp_lanes=0)  # every transit from a full BMC equilibrium: the same walk
    assert glob.metrics["planner"] == m["planner"] and glob.path == on.path
    paper = bm.cover(grid, start, policy="paper").metrics
    assert paper["planner"] == "paper"
