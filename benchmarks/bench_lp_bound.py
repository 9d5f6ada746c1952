"""The LP lower bound on T (coverage.lp_bound, issue 18: judge the targets) against greedy's T and the default
plan's T, beside the older bounds (bench_coverage.time_lower_bound's lanes, open_bounds' floor with forced
revisits and balanced lanes), on the quick maps, the 5k-50k big maps and the MovingAI arenas; with --huge also
the 100k office and the 195k hall under a time limit. Every plan is checked complete and legal and its T
asserted >= every bound first. Run::

    PYTHONPATH=src python benchmarks/bench_lp_bound.py [--quick] [--huge] [--limit 300]
"""

from __future__ import annotations

import argparse
import os
import resource
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_coverage as B  # noqa: E402

import biasedmin as bm  # noqa: E402

QUICK = ("open rectangle 40x60", "floor plan 100x140 seed 0", "small-room floor plan 60x80 seed 0",
         "dense floor plan (6-cell rooms, 1-cell doors)", "room grid 5x6 of 5x5, seed 0", "turtlebot3 ROS map 0.05 m")


def _maps(quick: bool, huge: bool) -> list[tuple[str, str, bm.GridMap, tuple[int, int]]]:
    """Six quick maps of bench_coverage, with the big maps up to 50k cells (24k hall, arenas, offices,
    furnished plans) unless ``quick``; with ``huge`` only the 100k+ offices and the 195k hall."""
    if huge:
        return [m for m in B.big_maps(200_000) if m[2].n_free > 50_000 and "furnished" not in m[0]]
    out = [(n, k, g, s) for n, k, g, s, _ in B.maps(quick=True) if n in QUICK]
    if quick:
        return out
    return out + [m for m in B.big_maps(50_000) if "Berlin" not in m[0]]


def _ratio(b, tg: float) -> str:
    return "-" if b is None else (f"{b.t_lb / tg:.3f}" if b.optimal else f"- ({b.status})")


def measure(name: str, kind: str, grid: bm.GridMap, start, limit: float) -> str:
    """One row: the plans (greedy, default), then the bounds, every plan's T asserted >= each bound."""
    plans = {m: B.run_one(grid, start, m) for m in ("greedy", "smooth")}
    tg, ts = plans["greedy"]["time_s"], plans["smooth"]["time_s"]
    t_lanes, tau, _ = B.time_lower_bound(grid, start, lp=False)
    t0 = time.perf_counter()
    lp = B.lp_bounds(grid, start, limit=limit, cells=10**9)
    lp5 = B.lp_bounds(grid, start, max_overlap=0.05, limit=limit, cells=10**9) if kind == "open" else None
    floor = B.open_bounds(grid, start)["t_floor"] if kind == "open" and lp.optimal else None
    for b in (t_lanes, floor, lp.t_lb if lp.optimal else None):
        assert b is None or all(p["time_s"] >= b * (1 - 1e-12) for p in plans.values()), (name, b)
    if lp5 is not None and lp5.optimal:  # a bound on the plans within the cap only
        assert all(p["time_s"] >= lp5.t_lb * (1 - 1e-12) for p in plans.values() if p["overlap"] <= 0.05)
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6
    qt = f"{lp.quarter_turns:.0f} ({lp.quarter_turns / tau:.2f})" if lp.optimal else "-"
    mv = f"{lp.moves - (lp.n_cells - 1):.1f}" if lp.optimal else "-"
    best = max(t_lanes, floor or 0.0, lp.t_lb if lp.optimal else 0.0)
    fl = "-" if floor is None else f"{floor / tg:.3f}"
    return (f"| {name} | {kind} | {lp.n_cells} | {tg:.0f} | {ts / tg:.3f} | {100 * plans['smooth']['overlap']:.2f} % "
            f"| {t_lanes / tg:.3f} | {fl} | {_ratio(lp, tg)} | {qt} | {mv} | "
            f"{_ratio(lp5, tg)} | {ts / best:.3f} | {lp.seconds:.1f}"
            f"{'' if lp5 is None else f' + {lp5.seconds:.1f}'} | {rss:.2f} | {time.perf_counter() - t0:.0f} |")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="only six small maps (under a minute)")
    ap.add_argument("--huge", action="store_true", help="only the 100k+ office and the 195k hall")
    ap.add_argument("--limit", type=float, default=B.LP_LIMIT, help="HiGHS's time limit per solve [s]")
    args = ap.parse_args()
    print(f"load average at start: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    bm.cover(bm.datasets.open_rectangle(3, 3), (0, 0))  # compile outside the timings
    print("| map | kind | \\|R\\| | greedy T [s] | kept T / greedy | overlap | lanes bound / greedy | open floor / "
          "greedy | LP bound / greedy | LP quarter turns (per lane) | LP revisit moves | LP bound, overlap <= 5 % / "
          "greedy | kept / best bound | LP solve [s] (+ capped) | max RSS [GB] | bounds [s] |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for name, kind, grid, start in _maps(args.quick, args.huge):
        print(measure(name, kind, grid, start, args.limit), flush=True)
    print(f"load average at end: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")


if __name__ == "__main__":
    main()
