"""LP lanes in the planner (issue 18): the default planner with the LP's lane axes (``CoverageConfig.lp_lanes``,
:mod:`biasedmin.coverage.lp_axes`) against the same planner with them off (``lp_lanes=0``), in one run, on the
small maps where the dense rank tours run: T / greedy's T of each (every path checked: bench_coverage.check),
the plan kept, the planning process time against the budget (1 s + 1 s per 10k cells) and the counted work
(metrics' budget_skips). ``--plain K`` sets how many plain labellings follow the two forced ones
(rank_tour._LP_PLAIN). Run::

    PYTHONPATH=src python benchmarks/bench_lp_lanes.py [--quick] [--plain 2] [--seeds 2 3 4]
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_coverage as B  # noqa: E402

import biasedmin as bm  # noqa: E402
from biasedmin.coverage import CoverageConfig, CoveragePlanner, lp_axes, rank_tour, sweeps  # noqa: E402
from biasedmin.coverage import _tour_kernels as RT  # noqa: E402
from biasedmin.coverage.metrics import PlanTime  # noqa: E402


def _maps(quick: bool, seeds: list[int]) -> list[tuple[str, bm.GridMap, tuple]]:
    """The quick set's maps of at most 6000 cells (open ones too: the LP must not cost them their budget), and
    unless ``quick`` the 5k office / furnished plan, the arena, held-out small-room seeds."""
    out = [(n, g, s) for n, _, g, s, _ in B.maps(quick=True) if B.reachable(g.free, s).sum() <= 6000]
    if quick:
        return out
    out += [(n, g, s) for n, _, g, s in B.big_maps(5000) if n.startswith(("office of small", "furnished floor",
                                                                          "MovingAI arena", "open hall"))]
    for seed in seeds:
        g = B._at(bm.datasets.floor_plan(60, 80, seed=seed, min_room=10, door=3))
        out.append((f"small-room floor plan 60x80 seed {seed} (held out)", g, B.first_free(g)))
    return out


def _plan(grid: bm.GridMap, start, reach, **cfg) -> tuple[float, dict, float]:
    """T [s] of the plan (checked), its metrics (with ``counted``: the counted work [s] of the plans before
    the passes and of every start's passes) and its process time [s]."""
    p0 = time.process_time()
    planner = CoveragePlanner(grid, CoverageConfig(**cfg))
    plan = planner.plan(start)
    dt = time.process_time() - p0
    B.check(grid, start, plan.path)
    counted = planner._spent + sum(w for _, w, _, _ in planner._runner_work)
    t = bm.coverage_metrics(grid, plan.path, reachable=reach)["time_s"]
    return t, {**plan.metrics, "counted": counted / 1e6}, dt


@contextlib.contextmanager
def _forced(lanes):
    """Measuring only (``--big``): the big maps' rank tours (local matrix) and region tour labelled with the lane
    axes ``lanes`` forced (``rank_labels(force=lanes)``), as the small maps' forced labellings are; on the small
    maps (the dense rank tours') the planner's LP lanes are ``lanes`` whatever the budget."""
    plan_tour, labels, axes, share = RT.plan_tour, sweeps.RegionTour.labels, lp_axes.lp_axes, lp_axes.LP_SHARE

    def forced_plan(*a, **k):
        if k.get("local", 0) > 0 and k.get("force") is None:
            k["force"] = lanes
        return plan_tour(*a, **k)

    def forced_labels(self):
        lab, n_min = RT.rank_labels(self.reach2, force=lanes)
        return (*RT.ranks_of(lab), n_min)
    RT.plan_tour, sweeps.RegionTour.labels = forced_plan, forced_labels
    lp_axes.lp_axes, lp_axes.LP_SHARE = (lambda *a, **k: lanes), math.inf
    try:
        yield
    finally:
        RT.plan_tour, sweeps.RegionTour.labels = plan_tour, labels
        lp_axes.lp_axes, lp_axes.LP_SHARE = axes, share


def _big_axes(reach, s_flat, window, solver):
    """Lane axes of the whole-map LP (``window`` None) or of windows (side, margin); the process time [s]."""
    obj = PlanTime(reach.shape[1], 0.3, 0.3, 0.52)
    move, quarter = obj.resolution / obj.speed, (math.pi / 2) / obj.turn_rate
    p0 = time.process_time()
    if window is None:
        share = lp_axes._ew_share(reach, s_flat, move, quarter, *solver)
    else:
        share = lp_axes._window_share(reach, s_flat, move, quarter, window, solver)
    return lp_axes._axes(share, 0.75), time.process_time() - p0


def big(largest: int, smallest: int, windows: list[tuple[int, int]], whole: bool, solver: tuple) -> None:
    """The big offices (``B.big_maps(largest)``): the default plan against the same planner with LP lanes forced
    in its local rank tours and region tour regardless of budget, from the whole-map LP and from windowed LPs;
    T / greedy's T of each (paths checked), the axes' agreement with the whole map's, LP process time."""
    print("| map | \\|R\\| | axes | LP s | forced cells | agree w/ whole | T / greedy | on / off | kept | plan s "
          "| counted s |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for name, grid, start in [(n, g, s) for n, _, g, s in B.big_maps(largest) if n.startswith("office")]:
        reach = B.reachable(grid.free, start)
        n, s_flat = int(reach.sum()), start[0] * reach.shape[1] + start[1]
        if n < smallest:
            continue
        tg = B.run_one(grid, start, "greedy")["time_s"]
        t_off, m_off, s_off = _plan(grid, start, reach)
        print(f"| {name} | {n} | off | - | - | - | {t_off / tg:.4f} | 1 | {m_off['planner']} | {s_off:.2f} "
              f"| {m_off['counted']:.2f} |",
              flush=True)
        ref = None
        for window in ([None] if whole else []) + windows:
            ax, dt = _big_axes(reach, s_flat, window, solver)
            ref = ax if window is None else ref
            agree = f"{(ax[reach] == ref[reach]).mean():.4f}" if ref is not None else "-"
            with _forced(ax):
                t_on, m_on, s_on = _plan(grid, start, reach, lp_lanes=10**9)  # the small maps' lp_lanes
            label = "whole" if window is None else f"window {window[0]}+{window[1]}"
            print(f"| {name} | {n} | {label} | {dt:.2f} | {(ax[reach] >= 0).mean():.3f} | {agree} | {t_on / tg:.4f} "
                  f"| {t_on / t_off:.4f} | {m_on['planner']} | {s_on:.2f} | {m_on['counted']:.2f} |", flush=True)
        # the planner's own LP lanes (lp_window, lp_margin: the defaults), the size limits and the budget's gate lifted
        share, lp_axes.LP_SHARE = lp_axes.LP_SHARE, math.inf
        try:
            t_cf, m_cf, s_cf = _plan(grid, start, reach, lp_lanes=10**9, lp_big=10**9)
        finally:
            lp_axes.LP_SHARE = share
        print(f"| {name} | {n} | planner (lp_big=10**9, no gate) | - | - | - | {t_cf / tg:.4f} | {t_cf / t_off:.4f} "
              f"| {m_cf['planner']} | {s_cf:.2f} | {m_cf['counted']:.2f} |", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="only the quick set's small maps")
    ap.add_argument("--plain", type=int, default=rank_tour._LP_PLAIN, help="plain labellings after the forced")
    ap.add_argument("--iters", type=int, default=rank_tour._LP_ITERS, help="kicks per forced labelling")
    ap.add_argument("--share", type=float, default=lp_axes.LP_SHARE, help="lp_axes.LP_SHARE")
    ap.add_argument("--seeds", type=int, nargs="*", default=[2, 3, 4, 5, 6, 7, 8, 9, 10, 11])
    ap.add_argument("--big", type=int, default=0, help="the offices of up to this many cells instead (forced lanes)")
    ap.add_argument("--smallest", type=int, default=0, help="with --big: skip the offices of fewer cells")
    ap.add_argument("--windows", nargs="*", default=[], help="with --big: windowed LPs, side+margin each (60+6)")
    ap.add_argument("--no-whole", action="store_true", help="with --big: no whole-map LP")
    ap.add_argument("--method", default="highs", help="with --big: linprog's method for the axes, or highspy")
    ap.add_argument("--concurrent", action="store_true",
                    help="with --big: count the LP as run beside the portfolio (lp_axes.CONCURRENT)")
    ap.add_argument("--free", action="store_true",
                    help="with --big: the planner's row with the LP's work not counted (lp_axes.lp_work 0)")
    ap.add_argument("--no-presolve", action="store_true", help="with --big: linprog's presolve off")
    args = ap.parse_args()
    if args.big:
        lp_axes.CONCURRENT = args.concurrent
        if args.free:
            lp_axes.lp_work = lambda *a, **k: 0.0
        print(f"load average at start: {' '.join(f'{v:.2f}' for v in os.getloadavg())}; LP concurrent: "
              f"{args.concurrent}, free: {args.free}")
        bm.cover(bm.datasets.open_rectangle(3, 3), (0, 0))
        windows = [tuple(int(v) for v in w.split("+")) for w in args.windows]
        solver = (args.method, {"presolve": False} if args.no_presolve else None)
        big(args.big, args.smallest, windows, not args.no_whole, solver)
        print(f"load average at end: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
        return
    rank_tour._LP_PLAIN, rank_tour._LP_ITERS, lp_axes.LP_SHARE = args.plain, args.iters, args.share
    print(f"load average at start: {' '.join(f'{v:.2f}' for v in os.getloadavg())}; plain labellings {args.plain}, "
          f"kicks {args.iters}, LP_SHARE {args.share}")
    bm.cover(bm.datasets.open_rectangle(3, 3), (0, 0))  # compile outside the timings
    print("| map | \\|R\\| | off: T / greedy | on: T / greedy | on / off | kept (on) | process s off / on / budget |"
          " on / budget | counted s off / on | budget skips off / on | overlap off / on |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    ratios, worst = [], 0.0
    for name, grid, start in _maps(args.quick, args.seeds):
        reach = B.reachable(grid.free, start)
        n = int(reach.sum())
        tg = B.run_one(grid, start, "greedy")["time_s"]
        t_off, m_off, s_off = _plan(grid, start, reach, lp_lanes=0)
        t_on, m_on, s_on = _plan(grid, start, reach)
        budget = 1.0 + n / 10_000
        ratios.append(t_on / t_off)
        worst = max(worst, s_on / budget)
        print(f"| {name} | {n} | {t_off / tg:.4f} | {t_on / tg:.4f} | {t_on / t_off:.4f} | {m_on['planner']} | "
              f"{s_off:.2f} / {s_on:.2f} / {budget:.2f} | {s_on / budget:.2f} | {m_off['counted']:.2f} / "
              f"{m_on['counted']:.2f} | {m_off['budget_skips']} / "
              f"{m_on['budget_skips']} | {m_off['overlap']:.3f} / {m_on['overlap']:.3f} |", flush=True)
    print(f"\non / off T: lower on {sum(r < 1 - 1e-9 for r in ratios)}, higher on {sum(r > 1 + 1e-9 for r in ratios)} "
          f"of {len(ratios)}; mean {sum(ratios) / len(ratios):.4f}; most of the budget (on): {worst:.2f}")
    print(f"load average at end: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")


if __name__ == "__main__":
    main()
