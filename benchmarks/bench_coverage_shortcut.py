"""The kept plan's redundant stretches dropped (``CoverageConfig.shortcuts``, biasedmin.coverage.shortcut): T /
greedy's T and overlap with it and without it (``shortcuts=False``) in the same run, on the coverage benchmark's
maps, with planning time against the budget (1 s + 1 s per 10k reachable cells).

Every path is checked first (unit moves on free cells, every reachable cell visited: ``bench_coverage.check``),
the two runs' other candidates must be the same plans (the pass only adds one) and the pass must never raise T.

    PYTHONPATH=src python benchmarks/bench_coverage_shortcut.py --quick          # the small maps (quick set)
    PYTHONPATH=src python benchmarks/bench_coverage_shortcut.py --big 200000     # also the 25k-200k maps
    PYTHONPATH=src python benchmarks/bench_coverage_shortcut.py --regions        # 30 held-out open plans
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_coverage import _at, big_maps, check, first_free, greedy_bfs, maps, reachable  # noqa: E402

import biasedmin as bm  # noqa: E402

HEADER = ("| map | \\|R\\| | kept with | T / greedy without | with | T saved | overlap without -> with | moves | "
          "splices | planning without [s] | with [s] | budget [s] |\n|---|---|---|---|---|---|---|---|---|---|---|---|")


def _plan(grid, start, **kw):
    t0 = time.perf_counter()
    plan = bm.cover(grid, start, **kw)
    dt = time.perf_counter() - t0
    check(grid, start, plan.path)
    return plan.metrics, dt


def row(name: str, grid: bm.GridMap, start) -> tuple[str, dict, dict]:
    """One map: greedy's T, then the default planner without and with the shortcut pass."""
    g = greedy_bfs(grid, start)
    check(grid, start, g)
    tg = bm.coverage_metrics(grid, g, reachable=reachable(grid.free, start))["time_s"]
    off, dt_off = _plan(grid, start, shortcuts=False)
    on, dt_on = _plan(grid, start)
    # the candidates of the passes after a shortcut pass (planner.PASS_CYCLES) left out too, and the cheap-turn
    # pass's (it runs only with both other passes on)
    same = {n: t for n, t in on["candidates"].items() if " + shortcuts" not in n and " + cheap turns" not in n}
    assert same == off["candidates"], (name, same, off["candidates"])
    assert on["time_s"] <= off["time_s"] * (1 + 1e-12), name
    n = on["n_reachable"]
    line = (f"| {name} | {n} | {on['planner']} | {off['time_s'] / tg:.4f} | {on['time_s'] / tg:.4f} | "
            f"{100 * (1 - on['time_s'] / off['time_s']):.2f} % | {100 * off['overlap']:.2f} -> "
            f"{100 * on['overlap']:.2f} % | {off['moves']} -> {on['moves']} | "
            f"{'yes' if ' + shortcuts' in on['planner'] else '-'} | {dt_off:.2f} | {dt_on:.2f} | "
            f"{1 + n / 10_000:.2f} |")
    return line, off, on


def heldout_open(seeds: range = range(10), shapes: tuple = ((100, 140), (80, 110), (110, 130))) -> list:
    """bench_coverage --regions' held-out open floor plans of 5k-15k cells (name, grid, start)."""
    out = []
    for seed in seeds:
        for shape in shapes:
            g = _at(bm.datasets.floor_plan(*shape, seed=seed))
            if g.n_free > 5000:
                out.append((f"floor plan {shape[0]}x{shape[1]} seed {seed}", g, first_free(g)))
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="the quick set of the small maps")
    ap.add_argument("--big", type=int, default=0, metavar="N", help="also the big maps of up to N reachable cells")
    ap.add_argument("--only-big", action="store_true", help="the big maps only")
    ap.add_argument("--regions", action="store_true", help="the 30 held-out open floor plans of --regions")
    args = ap.parse_args()
    print(f"load average at start: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    bm.cover(bm.datasets.open_rectangle(3, 3), (0, 0))  # compile outside the timings
    bm.cover(bm.datasets.room_grid(2, 2, room=4, seed=0), (1, 1))
    print(HEADER)
    if args.regions:
        todo = heldout_open()
    else:
        todo = [] if args.only_big else [(n, g, s) for n, _, g, s, _ in maps(args.quick)]
        todo += [(n, g, s) for n, _, g, s in big_maps(args.big)] if args.big else []
    lower = same = 0
    for name, grid, start in todo:
        line, off, on = row(name, grid, start)
        lower += on["time_s"] < off["time_s"] * (1 - 1e-12)
        same += on["time_s"] >= off["time_s"] * (1 - 1e-12)
        print(line, flush=True)
    print(f"\n{len(todo)} maps: T lower on {lower}, equal on {same}, higher on none (asserted); load average at end: "
          f"{' '.join(f'{v:.2f}' for v in os.getloadavg())}")


if __name__ == "__main__":
    main()
