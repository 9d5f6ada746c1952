"""Coverage benchmark: biasedmin's planner (policies "smooth" and "paper") against classic baselines.

Baselines (independent pure-Python implementations, not the product API):

- ``greedy``: plain nearest-uncovered greedy: BFS from the robot to the nearest uncovered cell, the first one
  found with neighbour order N, E, S, W, and the BFS tree path to it (what BMC converges to).
- ``boustrophedon``: a grid sweep in vertical (or horizontal) lanes: keep the lane direction while the cell
  ahead is uncovered, else step sideways onto an uncovered neighbour and reverse, else take a BFS shortest
  path to the nearest uncovered cell (ties: smallest lane, then position along it).
- ``spiral-stc``: Spiral-STC on 2 x 2 blocks (as in PythonRobotics), reached from the start by a shortest
  path, then plain greedy over the cells it leaves (partly blocked blocks, rooms behind 1-cell doors), so it
  covers every reachable cell and counts as a baseline on every map.

All methods are 4-connected here, tool = 1, and measured with ``bm.coverage_metrics`` (overlap = revisit
moves per reachable cell; a 180 degree reversal counts as one turn). On the corridor trees the table also
gives the exact fewest turns of any complete coverage walk (``_turn_bounds.min_turns_tree``). On every map a
lower bound on the T of ANY complete walk (:func:`time_lower_bound`: |R| - 1 moves and one quarter turn per
straight lane of a minimum lane cover, minus one) is checked against every plan and set against greedy's T, so
a target like "T <= 0.80 x greedy" can be judged reachable or not. The big maps include generated open halls
(:func:`open_hall`, rooms with few obstacles) at 5k, 25k and 200k cells. Run::

    PYTHONPATH=src python benchmarks/bench_coverage.py [--quick] [--markdown]
    PYTHONPATH=src python benchmarks/bench_coverage.py --big 200000   # the 25k-212k maps and the scaling fit
    PYTHONPATH=src python benchmarks/bench_coverage.py --pricing [--big 200000]   # turn_pricing angle vs flat
    PYTHONPATH=src python benchmarks/bench_coverage.py --regions-big   # region tours on 15k-36k open plans
    PYTHONPATH=src python benchmarks/bench_coverage.py --revisits   # where the open maps' revisits are
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from collections import deque
from pathlib import Path

import numpy as np

import biasedmin as bm

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _turn_bounds import min_turns_tree  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
TB3 = ROOT.parent / "shared" / "data" / "rosmaps" / "turtlebot3_navigation2" / "map.yaml"
DIRS4 = ((-1, 0), (0, 1), (1, 0), (0, -1))  # N, E, S, W


# ---------------------------------------------------------------------------------------------- maps
def read_ros_trinary(yaml_path: Path) -> bm.GridMap:
    """The ROS map through ``bm.io.read_ros`` (Nav2 trinary rule: free where (255 - v) / 255 < free_thresh;
    unknown counts as blocked), 4-connected."""
    return bm.io.read_ros(yaml_path, connectivity=4)


def crop(grid: bm.GridMap, margin: int = 1) -> bm.GridMap:
    r, c = np.nonzero(grid.free)
    f = grid.free[max(0, r.min() - margin) : r.max() + margin + 1, max(0, c.min() - margin) : c.max() + margin + 1]
    return bm.GridMap(f, connectivity=grid.connectivity, resolution=grid.resolution)


def first_free(grid: bm.GridMap) -> tuple[int, int]:
    """Top-left free cell of the largest 4-connected component."""
    from scipy import ndimage

    lab, _ = ndimage.label(grid.free)
    big = np.argmax(np.bincount(lab.ravel())[1:]) + 1
    r, c = np.argwhere(lab == big)[0]
    return int(r), int(c)


def tree_lower_bound(grid: bm.GridMap, start: tuple[int, int]) -> int:
    """2 (|R| - 1) - (longest branch from the start): exact for a tree of 1-wide corridors."""
    dist = bm.solve(grid, [start]).distances
    fin = np.isfinite(dist)
    return int(2 * (fin.sum() - 1) - dist[fin].max())


# the LP bound (coverage.lp_bound) is solved on maps up to LP_CELLS reachable cells, each solve within LP_LIMIT s
# (HiGHS's dual simplex: 0.5 s at 4k cells, 15 s at 24k, measured in benchmarks/README "Session 15: an LP bound")
LP_CELLS, LP_LIMIT = 60_000, 300.0
_LP_CACHE: dict = {}


def lp_bounds(grid: bm.GridMap, start, speed: float = 0.3, turn_rate: float = 0.52, max_overlap=None,
              limit: float = LP_LIMIT, cells: int = LP_CELLS):
    """``coverage.lp_bound.lp_time_bound`` of the map (None above ``cells`` reachable cells), kept per map,
    start, figures and cap, so the tables that ask for it again do not solve it twice."""
    from biasedmin.coverage.lp_bound import lp_time_bound

    key = (grid.shape, hash(grid.free.tobytes()), tuple(int(v) for v in start), grid.resolution, speed, turn_rate,
           max_overlap)
    if key not in _LP_CACHE:
        n = int(reachable(grid.free, start).sum())
        _LP_CACHE[key] = None if n > cells else lp_time_bound(grid, start, speed, turn_rate,
                                                               max_overlap=max_overlap, time_limit=limit)
    return _LP_CACHE[key]


def time_lower_bound(grid: bm.GridMap, start, speed: float = 0.3, turn_rate: float = 0.52,
                     lp: bool = True) -> tuple[float, int, object]:
    """A lower bound on the estimated time T of ANY complete 4-connected coverage walk from ``start``, the lane
    count it rests on and the LP bound: the best of (|R| - 1) moves (each new cell needs one) plus (tau - 1)
    quarter turns, where tau is the fewest maximal straight runs (rows and columns of free cells) that cover R,
    and, with ``lp``, :func:`lp_bounds` (the LP relaxation of the cycle cover with turn costs, when solved to
    optimality; None where not solved). The lanes' argument: a walk is a chain of straight segments joined by
    turns (each at least 90 degrees); each segment lies in one maximal run, so the runs of its segments cover R
    and there are at least tau segments. tau is a minimum vertex cover of the bipartite graph cell = edge (its
    row run, its column run), so by Konig's theorem a maximum matching."""
    from biasedmin.coverage.metrics import PlanTime
    from biasedmin.coverage.sweeps import fewest_lanes, time_floor

    f = reachable(grid.free, start)
    tau = fewest_lanes(f)  # the planner's own skip uses the same bound (sweeps.time_floor)
    t_lb = time_floor(PlanTime(f.shape[1], grid.resolution, speed, turn_rate), int(f.sum()), tau)
    b = lp_bounds(grid, start, speed, turn_rate) if lp else None
    return (max(t_lb, b.t_lb) if b is not None and b.optimal else t_lb), tau, b


def open_bounds(grid: bm.GridMap, start, speed: float = 0.3, turn_rate: float = 0.52,
                time_limit: float = 10.0) -> dict:
    """The bounds that judge the open-plan target (T <= 0.90 x greedy and overlap <= 5 %) on a map, for ANY
    complete 4-connected walk from ``start``: ``forced`` revisit moves (coverage.forced: the pockets behind a
    single cell that must be left again; overlap >= forced / |R|), ``mu`` (sweeps.balanced_lanes: at least
    2 mu - 2 quarter turns, HiGHS's proven bound within ``time_limit`` s), ``t_floor``, the time floor with
    both (sweeps.time_floor), beside the lanes' ``t_lb0``; ``lp`` (:func:`lp_bounds`) and ``lp5``, the LP bound
    on walks of overlap <= 5 % (None where not solved); ``t_lb``, the best of the floor and the LP;
    ``t_lb5``, a bound on T of every walk that meets the overlap target (the LP's with the cap, or ``t_lb``)."""
    from biasedmin.coverage.forced import forced_revisits
    from biasedmin.coverage.metrics import PlanTime
    from biasedmin.coverage.sweeps import balanced_lanes, time_floor

    f = reachable(grid.free, start)
    n = int(f.sum())
    _, tau, lp = time_lower_bound(grid, start, speed, turn_rate)
    t_lb0 = time_lower_bound(grid, start, speed, turn_rate, lp=False)[0]
    forced, mu = forced_revisits(f, start), balanced_lanes(f, time_limit)
    obj = PlanTime(f.shape[1], grid.resolution, speed, turn_rate)
    t_floor = time_floor(obj, n, tau, forced, mu)
    lp5 = lp_bounds(grid, start, speed, turn_rate, max_overlap=0.05) if lp is not None else None
    t_lb = max(t_floor, lp.t_lb) if lp is not None and lp.optimal else t_floor
    t_lb5 = max(t_lb, lp5.t_lb) if lp5 is not None and lp5.optimal else t_lb
    return {"n": n, "tau": tau, "mu": mu, "forced": forced, "overlap_lb": forced / n, "t_lb0": t_lb0,
            "t_floor": t_floor, "lp": lp, "lp5": lp5, "t_lb": t_lb, "t_lb5": t_lb5}


def _lp_cell(b, tg: float) -> str:
    """An LP bound / greedy's T, with the solve's seconds; why not, where it gave none."""
    if b is None:
        return "- (not solved)"
    return f"{b.t_lb / tg:.3f} ({b.seconds:.1f} s)" if b.optimal else f"- ({b.status}, {b.seconds:.0f} s)"


def open_table(rows: list, bounds: dict) -> str:
    """The open-plan target per map (T <= 0.90 x greedy's T and overlap <= 5 %): the kept plan's figures beside
    the bounds of :func:`open_bounds`; "impossible" where a bound alone rules a half of the target out, and in
    the column "both" "impossible" where no walk of overlap <= 5 % has T <= 0.90 (the LP with the cap)."""
    lines = ["| map | \\|R\\| | T / greedy | overlap | forced revisits (overlap >=) | tau / mu | T floor / greedy "
             "(lanes) | LP bound / greedy | LP bound, overlap <= 5 % / greedy | T <= 0.90 | overlap <= 5 % | both |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    by = {(name, meth): m for name, _, meth, m in rows}
    for name, kind, meth, m in rows:
        if meth != "smooth" or kind != "open":
            continue
        b, tg = bounds[name], by[(name, "greedy")]["time_s"]
        t_ok = "met" if m["time_s"] <= 0.9 * tg else ("impossible" if b["t_lb"] > 0.9 * tg else "missed")
        o_ok = "met" if m["overlap"] <= 0.05 else ("impossible" if b["overlap_lb"] > 0.05 else "missed")
        both = "met" if t_ok == o_ok == "met" else ("impossible" if b["t_lb5"] > 0.9 * tg else "open")
        lines.append(f"| {name} | {b['n']} | {m['time_s'] / tg:.3f} | {100 * m['overlap']:.2f} % | {b['forced']} "
                     f"({100 * b['overlap_lb']:.2f} %) | {b['tau']} / {b['mu']} | {b['t_floor'] / tg:.3f} "
                     f"({b['t_lb0'] / tg:.3f}) | {_lp_cell(b['lp'], tg)} | {_lp_cell(b['lp5'], tg)} | {t_ok} | "
                     f"{o_ok} | {both} |")
    return "\n".join(lines)


def maps(quick: bool = False) -> list[tuple[str, str, bm.GridMap, tuple[int, int], int | None]]:
    """(name, kind, grid, start, lower bound or None); kind is "open" or "cluttered"."""
    d = bm.datasets
    out = []
    rect = d.open_rectangle(40, 60)
    out.append(("open rectangle 40x60", "open", rect, (0, 0), rect.n_free - 1))
    for seed in (0, 1, 2):
        g = d.floor_plan(100, 140, seed=seed)
        out.append((f"floor plan 100x140 seed {seed}", "open", g, first_free(g), None))
    if TB3.exists():
        g = crop(read_ros_trinary(TB3))
        out.append(("turtlebot3 ROS map 0.05 m", "open", g, first_free(g), None))
    for seed in (0, 1):
        g = d.floor_plan(60, 80, seed=seed, min_room=10, door=3)
        out.append((f"small-room floor plan 60x80 seed {seed}", "cluttered", g, first_free(g), None))
    for seed in (0, 1):
        g = d.room_grid(5, 6, room=5, seed=seed)
        out.append((f"room grid 5x6 of 5x5, seed {seed}", "cluttered", g, first_free(g), None))
    for spacing, seed in ((2, 0), (4, 1)):
        n = 20 if spacing == 2 else 10
        g = d.corridor_tree(n, n, spacing=spacing, seed=seed)
        s = first_free(g)
        out.append((f"corridor tree {n}x{n} spacing {spacing}", "cluttered", g, s, tree_lower_bound(g, s)))
    g = d.floor_plan(60, 80, seed=3, min_room=6, door=1, furniture=1.0)
    out.append(("dense floor plan (6-cell rooms, 1-cell doors)", "cluttered", g, first_free(g), None))
    if quick:
        out = [m for m in out if "seed 2" not in m[0] and "seed 1" not in m[0]]
    # generated maps at 0.3 m cells (a cleaning robot's footprint), so T weighs moves and turns as on a robot
    return [(n, k, g if n.startswith("turtlebot3") else _at(g), s, lb) for n, k, g, s, lb in out]


# ---------------------------------------------------------------------------------------------- baselines
def _bfs_to_uncovered(free, covered, start, order_key=None):
    """BFS from start to the first uncovered free cell (neighbour order N, E, S, W); returns the path."""
    rows, cols = free.shape
    parent = {start: None}
    q = deque([start])
    found = []
    best_d = None
    dist = {start: 0}
    while q:
        u = q.popleft()
        if best_d is not None and dist[u] > best_d:
            break
        if u != start and not covered[u]:
            if order_key is None:
                found = [u]
                break
            found.append(u)
            best_d = dist[u]
            continue
        for dr, dc in DIRS4:
            v = (u[0] + dr, u[1] + dc)
            if 0 <= v[0] < rows and 0 <= v[1] < cols and free[v] and v not in parent:
                parent[v] = u
                dist[v] = dist[u] + 1
                q.append(v)
    if not found:
        return None
    tgt = min(found, key=order_key) if order_key else found[0]
    seg = []
    while tgt != start:
        seg.append(tgt)
        tgt = parent[tgt]
    return seg[::-1]


def reachable(free: np.ndarray, start) -> np.ndarray:
    from scipy import ndimage

    lab, _ = ndimage.label(free)
    return lab == lab[start]


def greedy_bfs(grid: bm.GridMap, start, path: list | None = None) -> list:
    """Plain greedy from ``start``; with ``path`` (a walk from ``start``), greedy from its end, the cells it
    passed covered (the leftovers of another plan)."""
    free = reachable(grid.free, start)
    covered = np.zeros_like(free)
    path = [start] if path is None else list(path)
    for c in path:
        covered[c] = True
    left = int((free & ~covered).sum())
    p = path[-1]
    while left > 0:
        seg = _bfs_to_uncovered(free, covered, p)
        for c in seg:
            if not covered[c]:
                covered[c] = True
                left -= 1
        path += seg
        p = seg[-1]
    return path


def boustrophedon(grid: bm.GridMap, start, vertical: bool = True) -> list:
    free = reachable(grid.free, start)
    covered = np.zeros_like(free)
    covered[start] = True
    left = int(free.sum()) - 1
    rows, cols = free.shape
    along = ((1, 0), (-1, 0)) if vertical else ((0, 1), (0, -1))
    side = ((0, 1), (0, -1)) if vertical else ((1, 0), (-1, 0))
    lane_dir = 0
    path = [start]
    p = start

    def unc(c):
        return 0 <= c[0] < rows and 0 <= c[1] < cols and free[c] and not covered[c]

    def key(c):
        return (c[1], c[0]) if vertical else (c[0], c[1])

    while left > 0:
        ahead = (p[0] + along[lane_dir][0], p[1] + along[lane_dir][1])
        back = (p[0] + along[1 - lane_dir][0], p[1] + along[1 - lane_dir][1])
        if unc(ahead):
            seg = [ahead]
        elif unc(back):
            lane_dir = 1 - lane_dir
            seg = [back]
        else:
            sides = [(p[0] + s[0], p[1] + s[1]) for s in side]
            nxt = [c for c in sides if unc(c)]
            if nxt:
                seg = [nxt[0]]
                lane_dir = 1 - lane_dir
            else:
                seg = _bfs_to_uncovered(free, covered, p, order_key=key)
        for c in seg:
            if not covered[c]:
                covered[c] = True
                left -= 1
        path += seg
        p = seg[-1]
    return path


def spiral_stc(grid: bm.GridMap, start) -> list:
    """Spiral-STC with a fallback, so that it covers every reachable cell: a shortest path from the start to
    the STC cycle's first cell, the cycle (:func:`spiral_stc_cycle`), then plain greedy over the cells it left
    (partly blocked blocks, rooms behind 1-cell doors)."""
    cyc = spiral_stc_cycle(grid, start)
    if tuple(cyc[0]) != tuple(start):
        lead = _bfs_path(reachable(grid.free, start), start, tuple(cyc[0]))
        cyc = [tuple(start), *lead, *cyc[1:]] if lead is not None else [tuple(start)]
    return greedy_bfs(grid, tuple(start), [tuple(c) for c in cyc])


def _bfs_path(free, a, b) -> list | None:
    """A BFS shortest path from ``a`` to ``b`` (cells after ``a``, ``b`` included), None if unreachable."""
    rows, cols = free.shape
    parent = {a: None}
    q = deque([a])
    while q:
        u = q.popleft()
        if u == b:
            seg = []
            while u != a:
                seg.append(u)
                u = parent[u]
            return seg[::-1]
        for dr, dc in DIRS4:
            v = (u[0] + dr, u[1] + dc)
            if 0 <= v[0] < rows and 0 <= v[1] < cols and free[v] and v not in parent:
                parent[v] = u
                q.append(v)
    return None


def spiral_stc_cycle(grid: bm.GridMap, start) -> list:
    """Spiral-STC (Gabriely & Rimon 2002) as in PythonRobotics: 2x2 blocks kept only when all 4 cells are
    free; a DFS spanning tree of the blocks (neighbour order N, E, S, W) from the start's block; the path is
    the Hamiltonian cycle of sub-cells around the tree. Cells of partly blocked blocks are dropped (coverage
    below 100 %), as in the original. The start is moved to the nearest sub-cell of a complete block."""
    f = grid.free
    rows, cols = f.shape[0] // 2, f.shape[1] // 2
    blk = f[: 2 * rows : 2, : 2 * cols : 2] & f[1 : 2 * rows : 2, : 2 * cols : 2]
    blk &= f[: 2 * rows : 2, 1 : 2 * cols : 2] & f[1 : 2 * rows : 2, 1 : 2 * cols : 2]
    free_blocks = np.argwhere(blk)
    if len(free_blocks) == 0:
        return [tuple(start)]  # no complete 2x2 block: STC covers nothing but the start
    sb = tuple(free_blocks[np.argmin(np.abs(free_blocks - np.array(start) // 2).sum(axis=1))])
    seen = {sb}
    stack = [sb]
    tree = []
    while stack:  # iterative DFS
        u = stack[-1]
        for dr, dc in DIRS4:
            v = (u[0] + dr, u[1] + dc)
            if 0 <= v[0] < rows and 0 <= v[1] < cols and blk[v] and v not in seen:
                seen.add(v)
                tree.append((u, v))
                stack.append(v)
                break
        else:
            stack.pop()
    adj: dict = {}

    def link(a, b, on=True):
        adj.setdefault(a, set())
        adj.setdefault(b, set())
        (adj[a].add if on else adj[a].discard)(b)
        (adj[b].add if on else adj[b].discard)(a)

    for br, bc in seen:
        tl, tr, bl_, brr = (2 * br, 2 * bc), (2 * br, 2 * bc + 1), (2 * br + 1, 2 * bc), (2 * br + 1, 2 * bc + 1)
        link(tl, tr)
        link(tr, brr)
        link(brr, bl_)
        link(bl_, tl)
    for a, b in tree:
        a, b = min(a, b), max(a, b)
        r, c = 2 * a[0], 2 * a[1]
        if b[0] == a[0]:  # b east of a: open the shared vertical wall
            link((r, c + 1), (r + 1, c + 1), False)
            link((r, c + 2), (r + 1, c + 2), False)
            link((r, c + 1), (r, c + 2))
            link((r + 1, c + 1), (r + 1, c + 2))
        else:  # b south of a
            link((r + 1, c), (r + 1, c + 1), False)
            link((r + 2, c), (r + 2, c + 1), False)
            link((r + 1, c), (r + 2, c))
            link((r + 1, c + 1), (r + 2, c + 1))
    s0 = min(adj, key=lambda x: abs(x[0] - start[0]) + abs(x[1] - start[1]))
    path = [s0]
    prev, cur = None, s0
    while True:
        nxt = [v for v in sorted(adj[cur]) if v != prev]
        if not nxt or nxt[0] == s0 or len(path) > len(adj):
            break
        prev, cur = cur, nxt[0]
        path.append(cur)
    return path


# ---------------------------------------------------------------------------------------------- run
def check(grid: bm.GridMap, start, path) -> None:
    """Independent validity check: unit 4-moves on free cells, every reachable cell visited."""
    p = np.asarray(path)
    assert tuple(p[0]) == tuple(start)
    assert np.all(np.abs(np.diff(p, axis=0)).sum(axis=1) == 1), "jump or diagonal in a 4-connected path"
    assert grid.free[p[:, 0], p[:, 1]].all(), "path on an obstacle"
    seen = np.zeros(grid.shape, bool)
    seen[p[:, 0], p[:, 1]] = True
    assert (seen == reachable(grid.free, tuple(start))).all(), "coverage incomplete"


METHODS = ("smooth", "paper", "greedy", "boustrophedon", "spiral-stc")


def run_one(grid, start, method):
    t0 = time.perf_counter()
    kept = "-"
    cands = None
    if method in ("smooth", "paper"):
        plan = bm.cover(grid, start, policy=method)
        path, kept, cands = plan.path, plan.metrics["planner"], plan.metrics["candidates"]
    elif method == "greedy":
        path = greedy_bfs(grid, start)
    elif method == "spiral-stc":
        path = spiral_stc(grid, start)
    else:
        f = reachable(grid.free, start)
        runs_v = int((f & ~np.vstack([np.zeros((1, f.shape[1]), bool), f[:-1]])).sum())
        runs_h = int((f & ~np.hstack([np.zeros((f.shape[0], 1), bool), f[:, :-1]])).sum())
        path = boustrophedon(grid, start, vertical=runs_v <= runs_h)
    dt = time.perf_counter() - t0
    check(grid, start, path)
    m = bm.coverage_metrics(grid, path, reachable=reachable(grid.free, start))
    m["compute_time_s"], m["planner"], m["candidates"] = dt, kept, cands
    return m


def turn_bound(name: str, grid: bm.GridMap, start) -> int | None:
    """Exact fewest turns of any complete coverage walk, where computable (corridor trees: tree DP)."""
    return min_turns_tree(grid.free, start) if name.startswith("corridor tree") else None


def table(quick: bool = False, markdown: bool = False) -> str:
    bm.cover(bm.datasets.open_rectangle(3, 3), (0, 0))  # compile outside the timings
    lines = []
    if markdown:
        lines.append("| map | \\|R\\| | lower bound | min turns | method | moves | overlap | turns | turns/cell "
                     "| rotation [rad] | time est. [s] | compute [s] |")
        lines.append("|---|---|---|---|---|---|---|---|---|---|---|---|")
    summary, rows, used, obounds = [], [], [], {}
    for name, kind, grid, start, lb in maps(quick):
        tb = turn_bound(name, grid, start)
        res = {m: run_one(grid, start, m) for m in METHODS}
        rows += [(name, kind, meth, m) for meth, m in res.items()]
        used.append((name, kind, grid, start))
        for meth, m in res.items():
            lbs = str(lb if lb is not None else m["moves_lower_bound"])
            if m["coverage_ratio"] < 1:
                meth = f"{meth} (covers {100 * m['coverage_ratio']:.1f} %)"
            row = (name, str(m["n_reachable"]), lbs, "-" if tb is None else str(tb), meth, str(m["moves"]),
                   f"{100 * m['overlap']:.2f} %", str(m["turns"]), f"{m['turns_per_cell']:.3f}",
                   f"{m['rotation_rad']:.0f}", f"{m['time_s']:.0f}", f"{m['compute_time_s']:.3f}")
            lines.append("| " + " | ".join(row) + " |" if markdown else "  ".join(f"{v:>10}" for v in row))
        s, g = res["smooth"], res["greedy"]
        base = min(m["time_s"] for k, m in res.items() if k != "smooth" and m["coverage_ratio"] >= 1)
        t_lb = time_lower_bound(grid, start)[0]
        assert all(m["time_s"] >= t_lb - 1e-6 for m in res.values()), "a plan below the lower bound"
        if kind == "open":
            obounds[name] = b = open_bounds(grid, start)
            assert all(m["time_s"] >= b["t_lb"] * (1 - 1e-12) for m in res.values() if m["coverage_ratio"] >= 1)
            assert all(m["moves"] - (b["n"] - 1) >= b["forced"] for m in res.values() if m["coverage_ratio"] >= 1)
        summary.append((name, kind, s["overlap"], g["overlap"], s["turns"], g["turns"], s["turns_per_cell"], tb,
                        s["time_s"] / g["time_s"], s["time_s"] / base, s["planner"], t_lb / g["time_s"],
                        s["compute_time_s"], 1 + s["n_reachable"] / 10_000))
        sys.stdout.flush()
    lines.append("")
    lines.append("smooth vs greedy (same run): map, kind, overlap smooth / greedy, turns smooth / greedy (reduction), "
                 "turns per cell")
    for name, kind, so, go, st, gt, tpc, tb, tg, tbest, kept, lbg, dt, budget in summary:
        extra = "" if tb is None else (f"; exact min turns {tb} (at most {100 * (1 - tb / gt):.1f} % fewer than greedy "
                                       f"is possible)")
        lines.append(f"- {name} ({kind}): T / greedy's T {tg:.3f} (lower bound of any walk {lbg:.3f}), T / best "
                     f"baseline's T {tbest:.3f} (plan {kept}); planning {dt:.2f} s (budget {budget:.2f} s); "
                     f"overlap {100 * so:.2f} % / {100 * go:.2f} %, turns {st} / {gt} "
                     f"({100 * (1 - st / gt):.1f} % fewer), {tpc:.3f} turns/cell{extra}")
    return "\n".join(lines) + "\n\n" + open_table(rows, obounds) + "\n\n" + region_table(rows, used)


def heldout_maps() -> list[tuple[str, str, bm.GridMap, tuple[int, int]]]:
    """Seeds the default's weights were NOT chosen on (the check against over-fitting)."""
    d = bm.datasets
    out = []
    for seed in (3, 4, 5):
        g = d.floor_plan(100, 140, seed=seed)
        out.append((f"floor plan 100x140 seed {seed}", "open", g, first_free(g)))
    for seed in (2, 3):
        g = d.floor_plan(60, 80, seed=seed, min_room=10, door=3)
        out.append((f"small-room floor plan 60x80 seed {seed}", "cluttered", g, first_free(g)))
    g = d.room_grid(5, 6, room=5, seed=2)
    out.append(("room grid 5x6 of 5x5, seed 2", "cluttered", g, first_free(g)))
    # session 5: first measured after the portfolio's weightings were chosen (turn_weight 1.5 on room grid
    # seeds 0-3, home_weight 2.0 on small-room seeds 0-3)
    for seed in range(6, 12):
        g = d.room_grid(5, 6, room=5, seed=seed)
        out.append((f"room grid 5x6 of 5x5, seed {seed}", "cluttered", g, first_free(g)))
    for seed in range(4, 8):
        g = d.floor_plan(60, 80, seed=seed, min_room=10, door=3)
        out.append((f"small-room floor plan 60x80 seed {seed}", "cluttered", g, first_free(g)))
    # session 5, later: first measured after the room_width 3 weighting was chosen on small-room seeds 0-7
    for seed in range(8, 12):
        g = d.floor_plan(60, 80, seed=seed, min_room=10, door=3)
        out.append((f"small-room floor plan 60x80 seed {seed}", "cluttered", g, first_free(g)))
    g = d.corridor_tree(16, 16, spacing=3, seed=2)
    out.append(("corridor tree 16x16 spacing 3", "cluttered", g, first_free(g)))
    g = d.floor_plan(60, 80, seed=4, min_room=6, door=1, furniture=1.0)
    out.append(("dense floor plan seed 4", "cluttered", g, first_free(g)))
    # session 6: first measured after the rank tours were built (developed on small-room seeds 0 and 8 and
    # room grid seed 0, then checked on every seed above)
    for seed in range(12, 18):
        g = d.floor_plan(60, 80, seed=seed, min_room=10, door=3)
        out.append((f"small-room floor plan 60x80 seed {seed}", "cluttered", g, first_free(g)))
    for seed in range(12, 18):
        g = d.room_grid(5, 6, room=5, seed=seed)
        out.append((f"room grid 5x6 of 5x5, seed {seed}", "cluttered", g, first_free(g)))
    for seed in (5, 6):
        g = d.floor_plan(60, 80, seed=seed, min_room=6, door=1, furniture=1.0)
        out.append((f"dense floor plan seed {seed}", "cluttered", g, first_free(g)))
    # session 6, later: first measured after the extra restarts (_RANK_EXTRA), which came from seed 12
    for seed in range(18, 24):
        g = d.floor_plan(60, 80, seed=seed, min_room=10, door=3)
        out.append((f"small-room floor plan 60x80 seed {seed}", "cluttered", g, first_free(g)))
    return out


def heldout() -> str:
    """Default policy against plain greedy on the held-out maps (same run)."""
    bm.cover(bm.datasets.open_rectangle(3, 3), (0, 0))
    lines = ["held-out maps, smooth vs greedy: overlap smooth / greedy, turns smooth / greedy (reduction), "
             "turns per cell"]
    for name, kind, grid, start in heldout_maps():
        s, g = run_one(grid, start, "smooth"), run_one(grid, start, "greedy")
        tb = turn_bound(name, grid, start)
        extra = "" if tb is None else f"; exact min turns {tb} (at most {100 * (1 - tb / g['turns']):.1f} % fewer)"
        lines.append(f"- {name} ({kind}): overlap {100 * s['overlap']:.2f} % / {100 * g['overlap']:.2f} %, turns "
                     f"{s['turns']} / {g['turns']} ({100 * (1 - s['turns'] / g['turns']):.1f} % fewer), "
                     f"{s['turns_per_cell']:.3f} turns/cell, compute {s['compute_time_s']:.3f} s{extra}")
    return "\n".join(lines)


def timing_fit(sizes=(60, 90, 120, 196, 300), seed: int = 0, small_rooms: bool = False) -> str:
    """Compute time of bm.cover (default policy) on floor plans of growing size; least-squares slopes.

    Default family: rooms and doors grow with the map (only the 60 x 80 plan has rooms small enough for room
    plans); ``small_rooms``: rooms of 12+ cells and 3-cell doors at every size (room plans everywhere). The
    60 x 80 plan (under 5,000 cells) also gets the small-map extras (portfolio, sink search, rank tours),
    whose work is bounded because they stop at 5,000 cells, so the slope is fitted over all sizes and over
    the four above that gate."""
    bm.cover(bm.datasets.open_rectangle(3, 3), (0, 0))
    ns, ts = [], []
    lines = ["| map | N (free cells) | moves | compute [s] |", "|---|---|---|---|"]
    for s in sizes:
        mr, dr = (12, 3) if small_rooms else (max(10, s // 5), max(3, s // 20))
        g = bm.datasets.floor_plan(s, int(s * 4 / 3), seed=seed, min_room=mr, door=dr)
        st = first_free(g)
        best = math.inf
        for _ in range(3):
            t0 = time.perf_counter()
            plan = bm.cover(g, st)
            best = min(best, time.perf_counter() - t0)
        ns.append(g.n_free)
        ts.append(best)
        tag = " small rooms" if small_rooms else ""
        lines.append(f"| floor plan {s}x{int(s * 4 / 3)}{tag} | {g.n_free} | {plan.metrics['moves']} | {best:.3f} |")
    slope = np.polyfit(np.log(ns), np.log(ts), 1)[0]
    big = [i for i, n in enumerate(ns) if n > 5000]
    lines.append("")
    lines.append(f"log-log slope of time vs N: {slope:.2f} over all sizes (1 = linear, N log N ~ 1.05-1.1 over "
                 f"this range)")
    if len(big) >= 2:
        sb = np.polyfit(np.log(np.asarray(ns)[big]), np.log(np.asarray(ts)[big]), 1)[0]
        lines.append(f"log-log slope over the {len(big)} sizes above 5,000 cells (no small-map extras): {sb:.2f}")
    return "\n".join(lines)


# session 7: clean seeds, first measured after the near-miss search and the splices were built (the first
# 12 / 8 / 4 of each family were then looked at once more, after which the last resort came, from small-room
# seed 25); run with --sweep
SWEEP = {"small-room floor plan": (range(24, 60), lambda s: bm.datasets.floor_plan(60, 80, seed=s, min_room=10,
                                                                                     door=3)),
         "room grid 5x6 of 5x5": (range(18, 38), lambda s: bm.datasets.room_grid(5, 6, room=5, seed=s)),
         "dense floor plan": (range(7, 17), lambda s: bm.datasets.floor_plan(60, 80, seed=s, min_room=6, door=1,
                                                                               furniture=1.0))}


def sweep() -> str:
    """Default policy against plain greedy on many clean seeds: one summary line per family, the misses named
    (target: >= 25 % fewer turns, overlap no more than greedy's)."""
    bm.cover(bm.datasets.open_rectangle(3, 3), (0, 0))
    lines = []
    for family, (seeds, make) in SWEEP.items():
        reds, ovs, times, planners, misses = [], [], [], {}, []
        for seed in seeds:
            g = make(seed)
            st = first_free(g)
            mg = bm.coverage_metrics(g, greedy_bfs(g, st))
            t0 = time.perf_counter()
            m = bm.cover(g, st).metrics
            times.append(time.perf_counter() - t0)
            red = 1 - m["turns"] / mg["turns"]
            reds.append(red)
            ovs.append((m["overlap"], mg["overlap"]))
            planners[m["planner"]] = planners.get(m["planner"], 0) + 1
            if red < 0.25 or m["overlap"] > mg["overlap"] + 1e-12:
                misses.append(f"seed {seed}: {100 * red:.1f} % fewer turns, overlap {100 * m['overlap']:.2f} % "
                              f"against {100 * mg['overlap']:.2f} %")
        n = len(reds)
        worse = sum(o > og + 1e-12 for o, og in ovs)
        lines.append(f"- {family}, seeds {seeds.start}-{seeds.stop - 1}: met on {n - len(misses)} of {n}; "
                     f"turns {100 * min(reds):.1f}-{100 * max(reds):.1f} % fewer than greedy; overlap "
                     f"{100 * min(o for o, _ in ovs):.2f}-{100 * max(o for o, _ in ovs):.2f} % (greedy "
                     f"{100 * min(og for _, og in ovs):.2f}-{100 * max(og for _, og in ovs):.2f} %), more than "
                     f"greedy's on {worse}; compute {min(times):.2f}-{max(times):.2f} s (median "
                     f"{float(np.median(times)):.2f}); plans kept: "
                     + ", ".join(f"{k} {v}" for k, v in sorted(planners.items(), key=lambda kv: -kv[1]))
                     + "".join(f"\n  - miss, {x}" for x in misses))
    return "\n".join(lines)


def timing_room_grid(n_rows: int = 33, n_cols: int = 55) -> str:
    """Compute time of bm.cover (default policy, best of 3) on a large grid of 5 x 5 rooms with 1-cell doors
    (47,633 cells for 33 x 55 rooms: every room is planned), with and without the exact room walks."""
    g = bm.datasets.room_grid(n_rows, n_cols, room=5, seed=0)
    st = first_free(g)
    bm.cover(g, st)
    out = []
    for label, kw in (("default", {}), ("room_exact=0", {"room_exact": 0})):
        best = math.inf
        for _ in range(3):
            t0 = time.perf_counter()
            plan = bm.cover(g, st, **kw)
            best = min(best, time.perf_counter() - t0)
        m = plan.metrics
        out.append(f"room grid {n_rows}x{n_cols} of 5x5 ({g.n_free} cells), {label}: {best:.3f} s, "
                   f"{m['turns']} turns, {m['moves']} moves, rooms planned {m['rooms_planned']}, "
                   f"exact {m['rooms_exact']}")
    return "\n".join(out)


def tool_table() -> str:
    """Footprint sizes: moves, overlap (swept cells per covered cell - 1) and turns for tool = 2, 3, 4."""
    from biasedmin.coverage import configuration_space

    lines = ["| map | tool | lower bound | paper | smooth, tool_lanes=False | smooth (default) |",
             "|---|---|---|---|---|---|"]
    cases = [("open rectangle 30x45", bm.datasets.open_rectangle(30, 45)), ("floor plan 100x140 seed 0",
             bm.datasets.floor_plan(seed=0))]
    if TB3.exists():
        cases.append(("turtlebot3 ROS map", crop(read_ros_trinary(TB3))))
    for name, g in cases:
        for k in (2, 3, 4):
            st = tuple(int(v) for v in np.argwhere(configuration_space(g, k))[0])
            cells = []
            for kw in ({"policy": "paper"}, {"tool_lanes": False}, {}):
                m = bm.cover(g, st, tool=k, **kw).metrics
                cells.append(f"{m['moves']} moves, {100 * m['overlap']:.0f} %, {m['turns']} turns")
            lines.append(f"| {name} | {k} | {m['moves_lower_bound']} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


MOVINGAI = ROOT.parent / "shared" / "data" / "movingai"
CELL = 0.3  # metres per cell of the generated and MovingAI maps: a cleaning robot's footprint (IPA's 0.3 m cells)


def _at(grid: bm.GridMap, resolution: float = CELL) -> bm.GridMap:
    """The same free cells, 4-connected, at ``resolution`` metres per cell (the time T depends on it)."""
    return bm.GridMap(grid.free, connectivity=4, resolution=resolution)


def big_maps(largest: int = 200_000) -> list[tuple[str, str, bm.GridMap, tuple[int, int]]]:
    """Maps of 5k-200k reachable cells (offices of many small rooms and furnished floor plans at the issue's
    5k, 30k and 200k and between, open halls) and the MovingAI street and arena maps of ../shared/data, at
    0.3 m cells; (name, kind, grid, start)."""
    d = bm.datasets
    out = []
    for n in (5_000, 25_000, 50_000, 100_000, 200_000):
        if n > largest:
            continue
        rows = int(round(math.sqrt(n / 1.4 / 0.8)))
        g = _at(d.floor_plan(rows, int(rows * 1.4), seed=1, min_room=10, door=3))
        out.append((f"office of small rooms {g.shape[0]}x{g.shape[1]}", "cluttered", g, first_free(g)))
    for n in (5_000, 30_000, 200_000):
        if n > largest:
            continue
        rows = int(round(math.sqrt(n / 1.4 / 0.7)))
        g = _at(d.floor_plan(rows, int(rows * 1.4), seed=2, min_room=8, door=2, furniture=1.0))
        out.append((f"furnished floor plan {g.shape[0]}x{g.shape[1]}", "cluttered", g, first_free(g)))
    for n in (5_000, 25_000, 200_000):
        if n > largest:
            continue
        g = open_hall(n)
        out.append((f"open hall {g.shape[0]}x{g.shape[1]}", "open", g, first_free(g)))
    for name in ("arena.map", "arena2.map", "Berlin_0_256.map"):
        f = MOVINGAI / name
        if f.exists():
            g = _at(bm.io.read_map(f))
            out.append((f"MovingAI {name}", "open" if "arena" in name else "cluttered", g, first_free(g)))
    return out


def open_hall(n: int, seed: int = 0) -> bm.GridMap:
    """An open plan of about ``n`` free cells at 0.3 m: a few big rooms (at least a third of the map's height
    each), wide doors (an eighth of it), one to three furniture blocks in every room: rooms with few obstacles,
    the issue's "open plans", generated at any size (the MovingAI arenas are one open 2k-cell room with 5
    pillars and a 24k-cell pillared hall with side rooms)."""
    rows = int(round(math.sqrt(n / 1.4 / 0.9)))
    return _at(bm.datasets.floor_plan(rows, int(rows * 1.4), seed=seed, min_room=max(12, rows // 3),
                                      door=max(4, rows // 8), furniture=1.0))


def bound_table(rows: list, bounds: dict) -> str:
    """Per map: the lower bounds on T of any complete walk (:func:`time_lower_bound`: the lanes' and the LP's)
    against greedy's and the default policy's T, so a target such as T <= 0.80 x greedy can be judged reachable
    or not; "T lower bound", "bound / greedy" and "smooth / bound" are over the better of the two."""
    lines = ["| map | kind | \\|R\\| | lanes (tau) | T lower bound [s] | bound / greedy | LP bound / greedy (solve) | "
             "smooth / greedy | smooth / bound |", "|---|---|---|---|---|---|---|---|---|"]
    by = {(name, meth): m for name, _, meth, m in rows}
    for name, kind, _, m in rows:
        if _ != "smooth":
            continue
        t_lb, tau, lp = bounds[name]
        tg = by[(name, "greedy")]["time_s"]
        lines.append(f"| {name} | {kind} | {m['n_reachable']} | {tau} | {t_lb:.0f} | {t_lb / tg:.3f} | "
                     f"{_lp_cell(lp, tg)} | {m['time_s'] / tg:.3f} | {m['time_s'] / t_lb:.3f} |")
    return "\n".join(lines)


def big_table(largest: int = 200_000, methods: tuple = ("smooth", "paper", "greedy", "boustrophedon",
                                                       "spiral-stc")) -> tuple[str, list]:
    """The benchmark table on the big maps: T, moves, turns, overlap and planning time of each method, all
    measured from the path by ``bm.coverage_metrics`` in the same run; returns the markdown and the rows."""
    lines = ["| map | kind | \\|R\\| | method | plan kept | T [s] | T / greedy | moves | turns | overlap | "
             "planning [s] |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    rows = []
    bounds, obounds = {}, {}
    for name, kind, grid, start in big_maps(largest):
        res = {m: run_one(grid, start, m) for m in methods}
        bounds[name] = time_lower_bound(grid, start)
        assert all(m["time_s"] >= bounds[name][0] - 1e-6 for m in res.values()), "a plan below the lower bound"
        if kind == "open":
            obounds[name] = b = open_bounds(grid, start)
            assert all(m["time_s"] >= b["t_lb"] * (1 - 1e-12) for m in res.values() if m["coverage_ratio"] >= 1)
            assert all(m["moves"] - (b["n"] - 1) >= b["forced"] for m in res.values() if m["coverage_ratio"] >= 1)
        tg = res["greedy"]["time_s"]
        for meth, m in res.items():
            label = meth if m["coverage_ratio"] >= 1 else f"{meth} (covers {100 * m['coverage_ratio']:.1f} %)"
            lines.append(f"| {name} | {kind} | {m['n_reachable']} | {label} | {m.get('planner', '-')} | "
                         f"{m['time_s']:.0f} | {m['time_s'] / tg:.3f} | {m['moves']} | {m['turns']} | "
                         f"{100 * m['overlap']:.2f} % | {m['compute_time_s']:.2f} |")
            rows.append((name, kind, meth, m))
        print(lines[-len(res)], flush=True)
    return "\n".join(lines) + "\n\n" + bound_table(rows, bounds) + "\n\n" + open_table(rows, obounds), rows


def _post_pass(name: str) -> bool:
    """Whether a candidate's name is that of a pass over the kept plan (" + reorder", " + shortcuts",
    " + cheap turns")."""
    return name.endswith((" + reorder", " + shortcuts", " + cheap turns"))


def region_table(rows: list, maps: list) -> str:
    """The region tour (``CoverageConfig.region_cells``, :mod:`biasedmin.coverage.sweeps`) on the maps where it
    can run (more than 5,000 reachable cells): its T and the local rank tour's against greedy's, from the
    default run's candidates, and planning with it and without it (``region_cells=0``, a second run here,
    whose other candidates must be the same)."""
    lines = ["| map | \\|R\\| | rank tour (local) / greedy | region tour / greedy | plan kept | T kept / greedy | "
             "planning [s] | without region tours [s] |", "|---|---|---|---|---|---|---|---|"]
    by = {(name, meth): m for name, _, meth, m in rows}
    for name, _, grid, start in maps:
        m = by.get((name, "smooth"))
        if m is None or m["n_reachable"] <= 5000:
            continue
        tg = by[(name, "greedy")]["time_s"]
        t0 = time.perf_counter()
        off = bm.cover(grid, start, region_cells=0)
        dt_off = time.perf_counter() - t0
        # the plans before the passes over the kept plan (coverage.reorder and coverage.shortcut work on the plan
        # kept only, so their candidates follow the kept plan and are left out of both sides)
        others = {k: v for k, v in m["candidates"].items() if k != "region tour" and not _post_pass(k)}
        off_c = {k: v for k, v in off.metrics["candidates"].items() if not _post_pass(k)}
        assert others == off_c, "region tours changed another candidate"
        best = min(v for k, v in m["candidates"].items() if not _post_pass(k))
        assert best <= min(off_c.values()) * (1 + 1e-12), "region tours made the kept plan slower"
        loc = m["candidates"].get("rank tour (local)")
        reg = m["candidates"].get("region tour")
        why = "not run (> region_max)" if m["n_reachable"] > bm.CoverageConfig().region_max else "skipped (work, bound)"
        lines.append(f"| {name} | {m['n_reachable']} | {'-' if loc is None else f'{loc / tg:.3f}'} | "
                     f"{why if reg is None else f'{reg / tg:.3f}'} | {m['planner']} | "
                     f"{m['time_s'] / tg:.3f} | {m['compute_time_s']:.2f} | {dt_off:.2f} |")
    return "\n".join(lines)


def region_seeds(seeds: range = range(10), shapes: tuple = ((100, 140), (80, 110), (110, 130))) -> str:
    """The region tour on open floor plans of 5k-15k cells (``bm.datasets.floor_plan``, seeds the benchmark's
    maps do not use beside 100x140 seed 0): T / greedy's T and overlap without region tours
    (``region_cells=0``) and with them (default), both runs complete and legal, the default never slower."""
    lines = ["| map | \\|R\\| | without: T / greedy (plan kept) | region tour / greedy | with: T / greedy | "
             "overlap without -> with | planning with / without [s] |", "|---|---|---|---|---|---|---|"]
    n90, n5, n_both, kept, ratios = [0, 0], [0, 0], [0, 0], 0, []
    for seed in seeds:
        for shape in shapes:
            g = _at(bm.datasets.floor_plan(*shape, seed=seed))
            st = first_free(g)
            if g.n_free <= 5000:
                continue
            tg = bm.coverage_metrics(g, greedy_bfs(g, st))["time_s"]
            t0 = time.perf_counter()
            on = bm.cover(g, st)
            t1 = time.perf_counter()
            off = bm.cover(g, st, region_cells=0)
            t2 = time.perf_counter()
            check(g, st, on.path)
            check(g, st, off.path)
            m, mo = on.metrics, off.metrics
            assert m["time_s"] <= mo["time_s"] * (1 + 1e-12), "region tours made the kept plan slower"
            reg = m["candidates"].get("region tour")
            kept += m["planner"] == "region tour"
            ratios.append(m["time_s"] / mo["time_s"])
            for i, mm in enumerate((mo, m)):
                n90[i] += mm["time_s"] <= 0.9 * tg
                n5[i] += mm["overlap"] <= 0.05
                n_both[i] += mm["time_s"] <= 0.9 * tg and mm["overlap"] <= 0.05
            lines.append(f"| floor plan {shape[0]}x{shape[1]} seed {seed} | {m['n_reachable']} | "
                         f"{mo['time_s'] / tg:.3f} ({mo['planner']}) | {'-' if reg is None else f'{reg / tg:.3f}'} | "
                         f"{m['time_s'] / tg:.3f} | {100 * mo['overlap']:.2f} -> {100 * m['overlap']:.2f} % | "
                         f"{t1 - t0:.2f} / {t2 - t1:.2f} |")
    lines.append("")
    lines.append(f"{len(ratios)} maps: region tour kept on {kept}; T with / without: mean {np.mean(ratios):.3f}, least "
                 f"{min(ratios):.3f}; T <= 0.90 x greedy on {n90[0]} -> {n90[1]}, overlap <= 5 % on {n5[0]} -> "
                 f"{n5[1]}, both on {n_both[0]} -> {n_both[1]}; load average "
                 f"{' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    return "\n".join(lines)


def region_big(seeds: range = range(20, 25), shapes: tuple = ((120, 160), (140, 180), (160, 210), (175, 235)),
               region_max: int = 40_000) -> str:
    """Region tours on open floor plans of 15k-36k cells (above today's ``region_max``, where
    ``sweeps.region_size`` gives them regions of twice ``region_cells``): the default plan against the plan with
    ``region_max`` raised, both complete and legal, the raised one never slower (its candidates include the
    default's), planning against the budget 1 s + 1 s per 10k cells."""
    lines = [f"| map | \\|R\\| | default: T / greedy (plan kept) | region_max={region_max}: T / greedy (plan kept) | "
             "overlap default -> raised | planning default / raised [s] (budget) |", "|---|---|---|---|---|---|"]
    ratios, n5 = [], [0, 0]
    for seed in seeds:
        for shape in shapes:
            g = _at(bm.datasets.floor_plan(*shape, seed=seed))
            st = first_free(g)
            tg = bm.coverage_metrics(g, greedy_bfs(g, st))["time_s"]
            t0 = time.perf_counter()
            off = bm.cover(g, st)
            t1 = time.perf_counter()
            on = bm.cover(g, st, region_max=region_max)
            t2 = time.perf_counter()
            check(g, st, on.path)
            check(g, st, off.path)
            m, mo = on.metrics, off.metrics
            assert m["time_s"] <= mo["time_s"] * (1 + 1e-12), "region tours made the kept plan slower"
            ratios.append(m["time_s"] / mo["time_s"])
            n5[0] += mo["overlap"] <= 0.05
            n5[1] += m["overlap"] <= 0.05
            lines.append(f"| floor plan {shape[0]}x{shape[1]} seed {seed} | {m['n_reachable']} | "
                         f"{mo['time_s'] / tg:.3f} ({mo['planner']}) | {m['time_s'] / tg:.3f} ({m['planner']}) | "
                         f"{100 * mo['overlap']:.2f} -> {100 * m['overlap']:.2f} % | {t1 - t0:.2f} / {t2 - t1:.2f} "
                         f"({1 + m['n_reachable'] / 10_000:.2f}) |")
            print(lines[-1], flush=True)
    lines.append("")
    lines.append(f"{len(ratios)} maps: T raised / default: mean {np.mean(ratios):.4f}, least {min(ratios):.4f}, "
                 f"lower on {sum(r < 1 - 1e-12 for r in ratios)}; overlap <= 5 % on {n5[0]} -> {n5[1]}; load average "
                 f"{' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    return "\n".join(lines)


def revisit_runs(path: list, cols: int) -> np.ndarray:
    """Lengths of the maximal runs of consecutive moves into cells the path visited before."""
    f = np.asarray(path, dtype=np.int64).reshape(-1, 2) @ np.array([cols, 1])
    seen = np.zeros(int(f.max()) + 1, dtype=bool)
    seen[f[0]] = True
    runs, cur = [], 0
    for u in f[1:]:
        if seen[u]:
            cur += 1
        elif cur:
            runs.append(cur)
            cur = 0
        seen[u] = True
    return np.asarray(runs + ([cur] if cur else []), dtype=np.int64)


def revisit_table() -> str:
    """Where the default plan's revisits are on the open maps of ``maps(quick=True)`` and the open maps of up to
    25k cells of :func:`big_maps`: revisit moves, their maximal runs by length, the moves in runs of more than
    10 (transits along swept lanes) and the plan kept."""
    lines = ["| map (plan kept) | revisit moves | runs | runs of 1 / 2 / 3-5 / 6-10 / > 10 moves | moves in runs "
             "> 10 |", "|---|---|---|---|---|"]
    todo = [(n, g, s) for n, k, g, s, _ in maps(True) if k == "open"]
    todo += [(n, g, s) for n, k, g, s in big_maps(25_000) if k == "open" and g.n_free < 25_000]
    for name, grid, start in todo:
        plan = bm.cover(grid, start)
        L = revisit_runs(plan.path, grid.shape[1])
        n_rev = int(L.sum())
        assert n_rev == plan.metrics["moves"] - (plan.metrics["n_reachable"] - 1)  # tool 1: every revisit counted
        bins = [(L == 1).sum(), (L == 2).sum(), ((L >= 3) & (L <= 5)).sum(), ((L >= 6) & (L <= 10)).sum(),
                (L > 10).sum()]
        long = int(L[L > 10].sum())
        lines.append(f"| {name} ({plan.metrics['planner']}) | {n_rev} | {L.size} | "
                     f"{' / '.join(str(int(b)) for b in bins)} | {long} ({100 * long / max(n_rev, 1):.0f} %) |")
    return "\n".join(lines)


def scaling_fit(sizes=(25_000, 50_000, 100_000, 200_000)) -> str:
    """Planning time of bm.cover on offices of small rooms of 4 sizes; log-log slope and the budget
    1 s + 1 s per 10k reachable cells."""
    lines = ["| map | reachable cells | planning [s] | budget [s] | plan kept |", "|---|---|---|---|---|"]
    ns, ts = [], []
    for n in sizes:
        rows = int(round(math.sqrt(n / 1.4 / 0.8)))
        g = _at(bm.datasets.floor_plan(rows, int(rows * 1.4), seed=1, min_room=10, door=3))
        st = first_free(g)
        t0 = time.perf_counter()
        plan = bm.cover(g, st)
        dt = time.perf_counter() - t0
        nr = plan.metrics["n_reachable"]
        ns.append(nr)
        ts.append(dt)
        lines.append(f"| office {g.shape[0]}x{g.shape[1]} | {nr} | {dt:.2f} | {1 + nr / 10_000:.1f} | "
                     f"{plan.metrics['planner']} |")
    slope = np.polyfit(np.log(ns), np.log(ts), 1)[0]
    nlogn = np.polyfit(np.log(ns), np.log(np.asarray(ns) * np.log(ns)), 1)[0]
    lines.append("")
    lines.append(f"log-log slope of planning time vs N: {slope:.2f} (N log N over this range: {nlogn:.2f}); "
                 f"load average {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    return "\n".join(lines)


def pricing_table(largest: int = 0) -> str:
    """The default policy with the transits' heading changes priced by angle (``turn_pricing="angle"``, the
    default) and flat (``"flat"``, any heading change ``round(1 / move_cost)`` moves) on the quick maps and,
    with ``largest`` > 0, the big maps up to that size: T / greedy's T of each, its change, planning times (same
    run; both plans complete)."""
    lines = ["| map | kind | \\|R\\| | T / greedy, flat | T / greedy, angle | T change | planning flat / angle [s] | "
             "budget [s] |", "|---|---|---|---|---|---|---|---|"]
    rows = [(n, k, g, s) for n, k, g, s, _ in maps(True)] + (big_maps(largest) if largest else [])
    for name, kind, grid, start in rows:
        tg = bm.coverage_metrics(grid, greedy_bfs(grid, start))["time_s"]
        got = {}
        for pricing in ("flat", "angle"):
            t0 = time.perf_counter()
            m = bm.cover(grid, start, turn_pricing=pricing).metrics
            got[pricing] = (m["time_s"], time.perf_counter() - t0)
            assert m["coverage_ratio"] == 1.0, (name, pricing)
        (tf, pf), (ta, pa) = got["flat"], got["angle"]
        n = m["n_reachable"]
        lines.append(f"| {name} | {kind} | {n} | {tf / tg:.3f} | {ta / tg:.3f} | {100 * (ta / tf - 1):+.2f} % | "
                     f"{pf:.2f} / {pa:.2f} | {1 + n / 1e4:.2f} |")
        print(lines[-1], flush=True)
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--markdown", action="store_true")
    ap.add_argument("--sweep", action="store_true", help="only the summary over many clean seeds")
    ap.add_argument("--big", type=int, default=0, metavar="N",
                    help="only the big maps (up to N reachable cells) and the scaling fit")
    ap.add_argument("--regions", action="store_true",
                    help="only the region tours on 30 open floor plans of 5k-15k cells, with and without")
    ap.add_argument("--revisits", action="store_true",
                    help="only where the default plan's revisits are on the open maps (runs by length)")
    ap.add_argument("--regions-big", action="store_true",
                    help="only the region tours on 20 open floor plans of 15k-36k cells, region_max raised to 40,000")
    ap.add_argument("--pricing", action="store_true",
                    help="only the transits' turn pricing, angle against flat (quick maps; with --big N also those)")
    args = ap.parse_args()
    print(f"load average at start: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    # the options that print one table each (and whether their timings need the kernels compiled first)
    single = [(args.pricing, True, lambda: pricing_table(args.big)), (args.revisits, False, revisit_table),
              (args.regions_big, True, region_big), (args.regions, True, region_seeds), (args.sweep, False, sweep)]
    for wanted, warm, table_of in single:
        if wanted:
            if warm:
                bm.cover(bm.datasets.open_rectangle(3, 3), (0, 0))  # compile outside the timings
            print(table_of())
            print(f"load average at end: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
            return
    if args.big:
        bm.cover(bm.datasets.open_rectangle(3, 3), (0, 0))  # compile outside the timings
        text, rows = big_table(args.big)
        print(text)
        print()
        print(region_table(rows, big_maps(args.big)))
        print()
        print(scaling_fit(tuple(n for n in (25_000, 50_000, 100_000, 200_000) if n <= args.big)))
        print(f"load average at end: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
        return
    print(table(args.quick, args.markdown))
    print()
    if not args.quick:
        print(heldout())
        print()
    print(tool_table())
    print()
    print(timing_fit())
    print()
    print(timing_fit(small_rooms=True))
    print()
    print(timing_room_grid())
    print(f"load average at end: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")


if __name__ == "__main__":
    main()
