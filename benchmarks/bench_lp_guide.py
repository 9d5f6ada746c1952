"""Do the LP bound's lanes make better rank tours? (issue 18, small cluttered maps; measured, not wired in.)

The LP relaxation of the cycle cover with turn costs (coverage.lp_bound) is solved on each map; per cell its
optimum says how the walk passes: the share of the cell's edge uses that are E-W (a straight E-W pass 1, a
straight N-S pass 0, an L pass 1/2, a reversal or an end by the axis of its edge). Where the share is
decisive (>= thr: horizontal, <= 1 - thr: vertical; thr 0.9 / 0.75 / 0.6) the lane axis is forced
(``_tour_kernels.rank_labels(force=...)``, a hard constraint of the minimum cut), the rest left to the cut.
Each labelling then goes through the default planner's rank-tour steps: the first four labellings
(``rank_tour.rank_variant``: both sides of the cut, two tie-broken ones), each ordered with the same kicks,
walked, the least T kept; then the planner's own passes (``CoveragePlanner._passes``: reorder and shortcuts
in turn, the same allowance of counted work as the default plan had). ``plain`` is the same pipeline without
forcing (the control: what the labelling alone changes). Every path is checked (bench_coverage.check: every
reachable cell, legal 4-moves) and T / greedy's T is reported beside the default planner's kept plan, in one
run; also the lanes of each labelling against tau (the fewest lanes), the LP's solve time and the planning
budget (1 s + 1 s per 10k cells). Run::

    PYTHONPATH=src python benchmarks/bench_lp_guide.py [--quick] [--seeds 2 3 4 5 6]
    PYTHONPATH=src python benchmarks/bench_lp_guide.py --heldout-only --family "room grid 5x6 of 5x5" --seeds 2 6 7
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np
from scipy.optimize import linprog

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_coverage as B  # noqa: E402

import biasedmin as bm  # noqa: E402
from biasedmin.coverage import _tour_kernels as RT  # noqa: E402
from biasedmin.coverage import lp_bound as L  # noqa: E402
from biasedmin.coverage import rank_tour, sweeps  # noqa: E402
from biasedmin.coverage.planner import CoveragePlanner  # noqa: E402

THRESHOLDS = (0.9, 0.75, 0.6)
# the held-out families of bench_coverage.heldout_maps, by seed (--heldout-only --family ...)
FAMILIES = {"small-room floor plan 60x80": lambda s: bm.datasets.floor_plan(60, 80, seed=s, min_room=10, door=3),
            "room grid 5x6 of 5x5": lambda s: bm.datasets.room_grid(5, 6, room=5, seed=s),
            "dense floor plan": lambda s: bm.datasets.floor_plan(60, 80, seed=s, min_room=6, door=1, furniture=1.0)}
RUNS_THR = 2 / 3  # the control: a cell's axis forced where one of its runs is twice as long as the other
HELDOUT_SEEDS = (2, 3, 4, 5, 6)  # held-out small-room seeds (bench_coverage.heldout_maps)


class _Recorder(CoveragePlanner):
    """The default planner, recording what its passes start from (workspace, portfolio, objective), so that a
    plan made here gets the passes with the same allowance."""

    def _passes(self, ws, inc, objective, cands, kept, plan):  # noqa: D102
        self.rec = (ws, inc, objective)
        return super()._passes(ws, inc, objective, cands, kept, plan)


def lp_axes(grid: bm.GridMap, start: tuple[int, int]) -> tuple[np.ndarray, float, float]:
    """The LP of lp_bound rebuilt with its own program builder and solved (HiGHS); per cell the E-W share of
    its edge uses at the optimum (nan outside R or where the optimum does not use the cell's edges), the LP's
    primal value (its T) and the seconds it took."""
    t0 = time.perf_counter()
    st = grid.check_cell(start, "start")
    comp = L._component(np.asarray(grid.free, bool), st)
    flat, nb = L._neighbours(comp)
    s = int(np.searchsorted(flat, st[0] * grid.shape[1] + st[1]))
    move, quarter = grid.resolution / 0.3, (np.pi / 2) / 0.52
    c, a_ub, b_ub, a_eq, b_eq, q = L._program(nb, s, move, quarter, None)
    res = linprog(c, A_ub=a_ub, b_ub=b_ub, A_eq=a_eq, b_eq=b_eq, bounds=(0, None), method="highs")
    assert res.status == 0, res.message
    cell, d1, d2, _ = L._columns(nb)  # the same columns, in the same order, as _program's
    ew1 = (d1 % 2 == 1).astype(float)
    ew2 = np.where(d2 < 0, ew1, d2 % 2 == 1).astype(float)  # an end: the axis of its one edge
    x = res.x
    n = flat.size
    h = np.bincount(cell, x * (ew1 + ew2) / 2, minlength=n)
    tot = np.bincount(cell, x, minlength=n)
    share = np.full(grid.shape[0] * grid.shape[1], np.nan)
    share[flat] = np.where(tot > 1e-9, h / np.maximum(tot, 1e-300), np.nan)
    return share.reshape(grid.shape), float(res.fun) + move, time.perf_counter() - t0


def run_share(reach: np.ndarray) -> np.ndarray:
    """The control without an LP: per cell the share h / (h + v) of the lengths of its horizontal (h) and
    vertical (v) free runs (the axis a lane through it could be longest along)."""
    def runs(m: np.ndarray) -> np.ndarray:
        start = m & ~np.hstack([np.zeros((m.shape[0], 1), bool), m[:, :-1]])
        rid = np.cumsum(start.reshape(-1)).reshape(m.shape)
        return np.where(m, np.bincount(rid[m], minlength=int(rid.max()) + 1)[rid], 0)
    h, v = runs(reach).astype(float), runs(reach.T).T.astype(float)
    return np.where(reach, h / np.maximum(h + v, 1.0), np.nan)


def force_of(share: np.ndarray, reach: np.ndarray, thr: float) -> np.ndarray:
    """Lane axes forced where the LP is decisive: 1 (horizontal) where the E-W share >= thr, 0 (vertical)
    where <= 1 - thr, -1 (left to the cut) elsewhere."""
    f = np.full(reach.shape, -1, np.int8)
    ok = reach & np.isfinite(share)
    f[ok & (share >= thr)] = 1
    f[ok & (share <= 1 - thr)] = 0
    return f


def guided_plan(planner: _Recorder, force: np.ndarray | None, n_lab: int | None = None) -> dict:
    """The rank tours of the four first labellings with ``force``, the best walked, then the planner's passes
    (the same allowance as the default plan's); the plan, its lanes (per labelling) and T before the passes."""
    ws, inc, objective = planner.rec
    turn = RT.turns_of(sweeps.transit_turns(planner.config, planner.grid.resolution))
    best, lanes, ts = None, [], []
    for i in range(int(planner.config.rank_tours) if n_lab is None else n_lab):
        order = RT.plan_tour(ws.reach2, ws.s_flat, turn, rank_tour.rank_variant(i), rank_tour._RANK_ITERS,
                             force=force)
        lanes.append(int(order.ranks))
        path, targets, _ = RT.walk(ws.reach2, ws.s_flat, order, turn)
        key = objective.key(path)
        ts.append(key[0])
        if best is None or objective.less(key, best[0]):
            best = (key, path, targets)
    _, path, targets = best
    covered = np.zeros(ws.rows * ws.cols, bool)
    covered[path] = True
    t_tour = objective.time(path)
    out = planner._passes(ws, inc, objective, {}, "rank tour", (path, targets, covered.reshape(ws.rows, ws.cols)))
    return {"path": out[0], "kept": out[3], "lanes": lanes, "t_tour": t_tour, "best": int(np.argmin(ts)),
            "spread": (max(ts) - min(ts)) / min(ts)}


def _maps(quick: bool, seeds=HELDOUT_SEEDS, heldout_only: bool = False, family: str = "small-room floor plan 60x80"
          ) -> list[tuple[str, bm.GridMap, tuple]]:
    """The small cluttered maps of the brief; ``quick``: the first three; ``heldout_only``: only the seeds."""
    d = bm.datasets
    if heldout_only:
        return [(f"{family} seed {s} (held out)", g, B.first_free(g)) for s, g in
                ((s, B._at(FAMILIES[family](s))) for s in seeds)]
    q = {n: (g, s) for n, _, g, s, _ in B.maps(quick=True)}
    names = ("small-room floor plan 60x80 seed 0", "dense floor plan (6-cell rooms, 1-cell doors)",
             "room grid 5x6 of 5x5, seed 0")
    out = [(n, *q[n]) for n in names]
    if quick:
        return out
    for n, _, g, s in B.big_maps(5000):
        if n.startswith(("office of small rooms", "furnished floor plan", "MovingAI arena.map")):
            out.append((n, g, s))
    for seed in seeds:
        g = B._at(d.floor_plan(60, 80, seed=seed, min_room=10, door=3))
        out.append((f"small-room floor plan 60x80 seed {seed} (held out)", g, B.first_free(g)))
    return out


def _t(grid: bm.GridMap, start, path_f: np.ndarray, reach: np.ndarray) -> float:
    """T of a flat-cell path, after the independent check (complete, legal)."""
    path = grid.cell_of(np.asarray(path_f))
    B.check(grid, start, path)
    return bm.coverage_metrics(grid, path, reachable=reach)["time_s"]


def measure(name: str, grid: bm.GridMap, start) -> tuple[str, dict]:
    """One row: greedy, the default planner's kept plan, then plain and the three LP-guided labellings."""
    reach = B.reachable(grid.free, start)
    tg = B.run_one(grid, start, "greedy")["time_s"]
    t0 = time.perf_counter()
    planner = _Recorder(grid)
    plan = planner.plan(start)
    t_plan = time.perf_counter() - t0
    kept = plan.metrics["planner"]
    B.check(grid, start, plan.path)
    t_def = bm.coverage_metrics(grid, plan.path, reachable=reach)["time_s"]
    share, lp_t, lp_s = lp_axes(grid, start)
    tau = RT.rank_labels(reach)[1]
    n = int(reach.sum())
    cells = [f"{n}", f"{lp_t / tg:.3f}", f"{t_def / tg:.4f} ({kept})"]
    ratios = {"default": t_def / tg}
    secs = []
    runs = run_share(reach)
    for thr in (None, *THRESHOLDS, "runs", "0.75 x2"):
        force = None if thr is None else force_of(runs, reach, RUNS_THR) if thr == "runs" else \
            force_of(share, reach, 0.75) if thr == "0.75 x2" else force_of(share, reach, thr)
        t1 = time.perf_counter()
        g = guided_plan(planner, force, 2 if thr == "0.75 x2" else None)
        secs.append(time.perf_counter() - t1)
        t = _t(grid, start, g["path"], reach)
        ratios["plain" if thr is None else thr] = t / tg
        nf = "" if force is None else f"{100 * (force >= 0).sum() / n:.0f} % forced, "
        lanes = g["lanes"][0] if len(set(g["lanes"])) == 1 else "/".join(str(x) for x in g["lanes"])
        cells.append(f"{t / tg:.4f} ({g['t_tour'] / tg:.4f}; {nf}lanes {lanes}; #{g['best']}, "
                     f"{100 * g['spread']:.1f} %)")
    budget = 1.0 + n / 10_000
    cells += [f"{tau}", f"{lp_s:.2f} / {budget:.2f}", f"{t_plan:.1f}", "/".join(f"{x:.1f}" for x in secs)]
    return f"| {name} | " + " | ".join(cells) + " |", ratios


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="only the small-room, dense and room-grid maps")
    ap.add_argument("--seeds", type=int, nargs="*", default=list(HELDOUT_SEEDS),
                    help="the held-out small-room seeds (default 2-6)")
    ap.add_argument("--heldout-only", action="store_true", help="only the held-out seeds (of --family)")
    ap.add_argument("--family", choices=sorted(FAMILIES), default="small-room floor plan 60x80")
    args = ap.parse_args()
    print(f"load average at start: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    bm.cover(bm.datasets.open_rectangle(3, 3), (0, 0))  # compile outside the timings
    print("T / greedy's T of each plan (after the passes; in brackets: the best rank tour before them, the cells "
          "forced, the lanes of the four labellings, which of them won and how far the worst was from it)\n")
    print("| map | \\|R\\| | LP / greedy | default kept | plain cut | LP thr 0.9 | LP thr 0.75 | LP thr 0.6 | "
          "runs 2:1 (control) | LP thr 0.75, 2 labellings | tau | LP solve [s] / budget [s] | default planning [s] | "
          "tours + passes [s] (plain/0.9/0.75/0.6/runs/x2) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    wins = {k: 0 for k in ("plain", *THRESHOLDS, "runs", "0.75 x2")}
    for name, grid, start in _maps(args.quick, args.seeds, args.heldout_only, args.family):
        row, r = measure(name, grid, start)
        print(row, flush=True)
        for k in wins:
            wins[k] += r[k] < r["default"] - 1e-9
    print(f"\nmaps where each beats the default kept plan: {wins}")
    print(f"load average at end: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")


if __name__ == "__main__":
    main()
