"""The kept plan's coverage pieces re-ordered (``CoverageConfig.reorder_rounds``, biasedmin.coverage.reorder):
T / greedy's T with it and without it (``reorder_rounds=0``) in the same run, on the coverage benchmark's maps,
with planning time against the budget (1 s + 1 s per 10k reachable cells).

Every path is checked first (unit moves on free cells, every reachable cell visited: ``bench_coverage.check``),
and the two runs' other candidates must be the same plans (the pass only adds one).

    PYTHONPATH=src python benchmarks/bench_coverage_reorder.py --quick          # the small maps (quick set)
    PYTHONPATH=src python benchmarks/bench_coverage_reorder.py --big 200000     # also the 25k-200k maps
    PYTHONPATH=src python benchmarks/bench_coverage_reorder.py --quick --ablation  # also without the U-turn
                                                                                # splits and the dear estimate

    PYTHONPATH=src python benchmarks/bench_coverage_reorder.py --quick --orders   # the passes in other orders
    PYTHONPATH=src python benchmarks/bench_coverage_reorder.py --only-big --big 60000 --orders

``--orders`` plans each map with the passes over the kept plan in each order of ``ORDERS``
(``planner.PASS_ORDER``, ``planner.PASS_CYCLES``: reorder then shortcuts once; shortcuts then reorder;
reorder, shortcuts, reorder; the two in turn while each keeps a plan, up to 4 cycles: the default), within the
same one allowance (``planner.passes_allowance``).

``--windows`` plans the maps above ``reorder.DENSE_MAX`` with the windowed dense rounds (session 15,
``reorder.WINDOW_PIECES``) off and on (the default: the windows take what the local rounds leave), and both again
with the reorder pass's first allowance doubled (``planner.passes_allowance``), T / greedy's T and planning time
against the budget:

    PYTHONPATH=src python benchmarks/bench_coverage_reorder.py --windows --only-big --big 110000  # 25k-101k
    PYTHONPATH=src python benchmarks/bench_coverage_reorder.py --windows --only-big --big 210000  # and 203k

``--ablation`` adds a third run per map with the pass as it was before session 14's neighbourhoods (pieces never
split at their U-turns, the cheap estimate only, lists of 32 and 64: ``reorder.VIEWS_13``),
with session 14's compiled walk and work counts.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from contextlib import contextmanager
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_coverage import big_maps, check, first_free, greedy_bfs, maps, reachable  # noqa: E402

import biasedmin as bm  # noqa: E402
from biasedmin.coverage import planner as PL  # noqa: E402
from biasedmin.coverage import reorder as RO  # noqa: E402
from biasedmin.coverage.metrics import PlanTime  # noqa: E402

ORDERS = {"R S": (("reorder", "shortcuts"), 1), "S R": (("shortcuts", "reorder"), 1),
          "R S R": (("reorder", "shortcuts", "reorder"), 1), "(R S) x4": (("reorder", "shortcuts"), 4)}


def _plan(grid, start, **kw):
    t0 = time.perf_counter()
    plan = bm.cover(grid, start, **kw)
    dt = time.perf_counter() - t0
    check(grid, start, plan.path)
    return plan.metrics, dt


@contextmanager
def _session13_views():
    """The pass's neighbourhoods as in session 13: no U-turn splits, the cheap estimate, lists of 32 and 64."""
    RO.VIEWS_13 = True
    try:
        yield
    finally:
        RO.VIEWS_13 = False


def row(name: str, grid: bm.GridMap, start, ablation: bool = False) -> str:
    """One map: greedy's T, then the default planner without and with the reorder pass (and, ``ablation``, with
    session 13's neighbourhoods)."""
    g = greedy_bfs(grid, start)
    check(grid, start, g)
    tg = bm.coverage_metrics(grid, g, reachable=reachable(grid.free, start))["time_s"]
    off, dt_off = _plan(grid, start, reorder_rounds=0, shortcuts=False)  # the reorder pass alone (shortcuts off)
    on, dt_on = _plan(grid, start, shortcuts=False)
    same = {n: t for n, t in on["candidates"].items() if not n.endswith(" + reorder")}
    assert same == off["candidates"], (name, same, off["candidates"])
    assert on["time_s"] <= off["time_s"] * (1 + 1e-12), name
    n = on["n_reachable"]
    abl = ""
    if ablation:
        with _session13_views():
            old, _ = _plan(grid, start)
        abl = f" {old['time_s'] / tg:.4f} |"
    return (f"| {name} | {n} | {off['planner']} | {off['time_s'] / tg:.4f} | {on['planner']} | "
            f"{on['time_s'] / tg:.4f} |{abl} {100 * (1 - on['time_s'] / off['time_s']):.1f} % | "
            f"{off['moves']} -> {on['moves']} | {dt_off:.2f} | {dt_on:.2f} | {1 + n / 10_000:.2f} |")


@contextmanager
def _windows(on: bool, scale: float):
    """The windowed rounds on or off, the reorder pass's first allowance times ``scale``."""
    keep_rounds, keep_allow = RO._window_rounds, PL.passes_allowance

    def allow(n_reach, spent=0.0, passes=("reorder", "shortcuts")):
        out = keep_allow(n_reach, spent, passes)
        if "reorder" in out:
            out["reorder"] *= scale
        return out

    if not on:
        RO._window_rounds = lambda *a, **k: None
    PL.passes_allowance = allow
    try:
        yield
    finally:
        RO._window_rounds, PL.passes_allowance = keep_rounds, keep_allow


WINDOW_RUNS = (("off", False, 1.0), ("on", True, 1.0), ("off, 2x", False, 2.0), ("on, 2x", True, 2.0))


def windows_row(name: str, grid: bm.GridMap, start) -> str:
    """One map: greedy's T, then the default planner with the windowed rounds off and on, at the reorder pass's
    allowance and at twice it; (T / greedy, planning [s]) each."""
    g = greedy_bfs(grid, start)
    check(grid, start, g)
    tg = bm.coverage_metrics(grid, g, reachable=reachable(grid.free, start))["time_s"]
    cells = []
    for _, on, scale in WINDOW_RUNS:
        with _windows(on, scale):
            m, dt = _plan(grid, start)
        cells.append(f"{m['time_s'] / tg:.4f} ({dt:.2f})")
    n = m["n_reachable"]
    return f"| {name} | {n} | " + " | ".join(cells) + f" | {1 + n / 10_000:.2f} |"


def orders_row(name: str, grid: bm.GridMap, start) -> str:
    """One map: greedy's T, then the default planner with the passes in each order of ``ORDERS``."""
    g = greedy_bfs(grid, start)
    check(grid, start, g)
    tg = bm.coverage_metrics(grid, g, reachable=reachable(grid.free, start))["time_s"]
    cells = []
    default = PL.PASS_ORDER, PL.PASS_CYCLES
    try:
        for order in ORDERS.values():
            PL.PASS_ORDER, PL.PASS_CYCLES = order
            m, dt = _plan(grid, start)
            cells.append(f"{m['time_s'] / tg:.4f} ({dt:.2f} s)")
    finally:
        PL.PASS_ORDER, PL.PASS_CYCLES = default
    return f"| {name} | {m['n_reachable']} | " + " | ".join(cells) + f" | {1 + m['n_reachable'] / 10_000:.2f} |"


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="the quick set of the small maps")
    ap.add_argument("--big", type=int, default=0, metavar="N", help="also the big maps of up to N reachable cells")
    ap.add_argument("--only-big", action="store_true", help="the big maps only")
    ap.add_argument("--ablation", action="store_true", help="also the pass with session 13's neighbourhoods")
    ap.add_argument("--orders", action="store_true", help="the passes over the kept plan in other orders")
    ap.add_argument("--windows", action="store_true", help="the windowed dense rounds off and on (big maps)")
    args = ap.parse_args()
    print(f"load average at start: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    bm.cover(bm.datasets.open_rectangle(3, 3), (0, 0))  # compile outside the timings
    bm.cover(bm.datasets.room_grid(2, 2, room=4, seed=0), (1, 1))
    if args.windows:  # the windows' kernels loaded outside the timings too (the dense path never opens them)
        g = bm.datasets.floor_plan(36, 50, seed=3, min_room=5, door=1)
        plan = bm.cover(g, first_free(g), policy="paper")
        path = plan.path_array[:, 0] * g.shape[1] + plan.path_array[:, 1]
        RO.reorder_pieces(reachable(g.free, first_free(g)), path, (3, 6), PlanTime(g.shape[1], 0.3, 0.3, 0.52))
    todo = [] if args.only_big else [(n, g, s) for n, _, g, s, _ in maps(args.quick)]
    todo += [(n, g, s) for n, _, g, s in big_maps(args.big)] if args.big else []
    if args.windows:
        todo = [(n, g, s) for n, g, s in todo if reachable(g.free, s).sum() > RO.DENSE_MAX]
        print("| map | \\|R\\| | " + " | ".join(f"windows {k}: T / greedy (planning [s])" for k, _, _ in WINDOW_RUNS)
              + " | budget [s] |")
        print("|---|---|" + "---|" * len(WINDOW_RUNS) + "---|")
        for name, grid, start in todo:
            print(windows_row(name, grid, start), flush=True)
        print(f"load average at end: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
        return
    if args.orders:
        print("| map | \\|R\\| | " + " | ".join(f"{k}: T / greedy (planning)" for k in ORDERS) + " | budget [s] |")
        print("|---|---|" + "---|" * len(ORDERS) + "---|")
        for name, grid, start in todo:
            print(orders_row(name, grid, start), flush=True)
        print(f"load average at end: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
        return
    abl = " session 13's views |" if args.ablation else ""
    print(f"| map | \\|R\\| | kept without | T / greedy | kept with | T / greedy |{abl} T saved | moves | planning "
          "without [s] | with [s] | budget [s] |")
    print("|---|---|---|---|---|---|" + ("---|" if args.ablation else "") + "---|---|---|---|---|")
    for name, grid, start in todo:
        print(row(name, grid, start, args.ablation), flush=True)
    print(f"load average at end: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")


if __name__ == "__main__":
    main()
