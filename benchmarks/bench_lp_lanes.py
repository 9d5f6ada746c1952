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
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_coverage as B  # noqa: E402

import biasedmin as bm  # noqa: E402
from biasedmin.coverage import CoverageConfig, CoveragePlanner, lp_axes, rank_tour  # noqa: E402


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


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="only the quick set's small maps")
    ap.add_argument("--plain", type=int, default=rank_tour._LP_PLAIN, help="plain labellings after the forced")
    ap.add_argument("--iters", type=int, default=rank_tour._LP_ITERS, help="kicks per forced labelling")
    ap.add_argument("--share", type=float, default=lp_axes.LP_SHARE, help="lp_axes.LP_SHARE")
    ap.add_argument("--seeds", type=int, nargs="*", default=[2, 3, 4, 5, 6, 7, 8, 9, 10, 11])
    args = ap.parse_args()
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
