"""LP lanes on the big offices (issue 18, session 17): per office (``--maps``: other maps) of
``bench_coverage.big_maps(N)`` the plan with
``lp_big`` off against the default, T / greedy's T (every path checked: bench_coverage.check), the parent's and
the LP child's process times (the child's from ``os.times()``'s children fields, which count a reaped child),
their sum and max, the wall time, the load average, the budget (1 s + 100 us per cell). ``--phases`` also prints
the counted work [s] against the process time [s] of each phase of the plan (the portfolio, the local rank tours,
the reorder and shortcut passes), the figures the counted-work constants are calibrated on; ``--lp`` the LP's
windows timed alone (``lp_axes.lp_axes``, each window's LP in its own child by ``solve_lp``). ``--before`` also
plans each map with session 17's model pass (the LP handed to HiGHS as a ``highspy.HighsLp``, field by field), the
"before" of session 18's array pass, in the same run; the log-log slope of the default rows' wall time over the
cells is printed at the end. Run::

    PYTHONPATH=src python benchmarks/bench_lp_big.py [--big 50000] [--smallest 40000] [--phases] [--off] [--lp]
        [--maps office furnished MovingAI "open hall"] [--lp-share 0.7] [--lp-big N] [--before] [--reps 1]
        [--window 60+6]
"""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_coverage as B  # noqa: E402
import numpy as np  # noqa: E402

import biasedmin as bm  # noqa: E402
from biasedmin.coverage import CoverageConfig, CoveragePlanner, lp_axes  # noqa: E402
from biasedmin.coverage import planner as P  # noqa: E402
from biasedmin.coverage import rank_tour as R  # noqa: E402
from biasedmin.coverage.metrics import PlanTime  # noqa: E402


def _load() -> str:
    return " ".join(f"{v:.2f}" for v in os.getloadavg())


def _child_s() -> float:
    t = os.times()
    return t.children_user + t.children_system


@contextlib.contextmanager
def _phases(out: dict):
    """Process time [s] and counted work [s] of the plan's phases, into ``out`` (name -> [process s, counted s])."""
    saved = []

    def wrap(owner, name, label, work_of=None):
        fn = getattr(owner, name)

        def timed(*a, **k):
            p0 = time.process_time()
            res = fn(*a, **k)
            rec = out.setdefault(label, [0.0, 0.0])
            rec[0] += time.process_time() - p0
            if work_of is not None:
                rec[1] += work_of(res) / 1e6
            return res
        saved.append((owner, name, fn))
        setattr(owner, name, timed)

    wrap(P.portfolio, "incremental_plans", "portfolio", lambda r: r.work)
    wrap(R.TourSearch, "run_local", "local rank tours")
    wrap(P.reorder, "reorder_pieces", "reorder", lambda r: r[1].work)
    wrap(P.shortcut, "shortcut_path", "shortcuts", lambda r: r[1].work)
    wrap(P.Workspace, "__init__", "workspace")
    try:
        yield
    finally:
        for owner, name, fn in reversed(saved):
            setattr(owner, name, fn)


def _pass_model_17(h, c, a_ub, b_ub, a_eq, b_eq) -> None:
    """Session 17's model pass (``--before``): the LP as a ``highspy.HighsLp``, whose ``std::vector`` fields pybind11
    fills one Python float at a time; the same model as ``_lp_solve._pass_model``'s."""
    import highspy
    import scipy.sparse as sp

    a = sp.vstack([a_ub, a_eq], format="csc")
    n, m = int(np.size(c)), int(a.shape[0])
    lp = highspy.HighsLp()
    lp.num_col_, lp.num_row_ = n, m
    lp.col_cost_ = np.asarray(c, dtype=np.float64)
    lp.col_lower_, lp.col_upper_ = np.zeros(n), np.full(n, highspy.kHighsInf)
    lp.row_lower_ = np.concatenate([np.full(np.size(b_ub), -highspy.kHighsInf), b_eq]).astype(np.float64)
    lp.row_upper_ = np.concatenate([b_ub, b_eq]).astype(np.float64)
    lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
    lp.a_matrix_.num_col_, lp.a_matrix_.num_row_ = n, m
    lp.a_matrix_.start_, lp.a_matrix_.index_, lp.a_matrix_.value_ = a.indptr, a.indices, a.data
    h.passModel(lp)


@contextlib.contextmanager
def _model_pass(old: bool):
    """Session 17's model pass in place of the array pass while in the block (the LP children inherit it)."""
    from biasedmin.coverage import _lp_solve

    saved = _lp_solve._pass_model
    if old:
        _lp_solve._pass_model = _pass_model_17
    try:
        yield
    finally:
        _lp_solve._pass_model = saved


def _plan(grid, start, reach, phases: dict | None = None, **cfg) -> dict:
    """The plan (checked): T [s], metrics, parent and child process s, wall s."""
    planner = CoveragePlanner(grid, CoverageConfig(**cfg))
    c0, p0, w0 = _child_s(), time.process_time(), time.perf_counter()
    with _phases(phases) if phases is not None else contextlib.nullcontext():
        plan = planner.plan(start)
    wall, parent, child = time.perf_counter() - w0, time.process_time() - p0, _child_s() - c0
    B.check(grid, start, plan.path)
    t = bm.coverage_metrics(grid, plan.path, reachable=reach)["time_s"]
    return {"T": t, "m": plan.metrics, "parent": parent, "child": child, "wall": wall, "planner": planner}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--big", type=int, default=50_000, help="the offices of up to this many cells")
    ap.add_argument("--smallest", type=int, default=40_000, help="skip the maps of fewer cells")
    ap.add_argument("--maps", nargs="*", default=["office"], help="big_maps' names starting so (office, furnished)")
    ap.add_argument("--phases", action="store_true", help="counted work against process time per phase")
    ap.add_argument("--off", action="store_true", help="also the plan with lp_big=0 (the old default)")
    ap.add_argument("--lp", action="store_true", help="also the LP's windows solved in-process, timed")
    ap.add_argument("--lp-big", type=int, default=None, help="CoverageConfig.lp_big of the default row")
    ap.add_argument("--lp-share", type=float, default=P.BIG_LP_SHARE, help="planner.BIG_LP_SHARE (the gate)")
    ap.add_argument("--before", action="store_true", help="also session 17's model pass (HighsLp), same run")
    ap.add_argument("--reps", type=int, default=1, help="plans per map and row (warm)")
    ap.add_argument("--window", default=None, help="SIDE+MARGIN: CoverageConfig.lp_window / lp_margin of the rows")
    args = ap.parse_args()
    P.BIG_LP_SHARE = args.lp_share
    on = {} if args.lp_big is None else {"lp_big": args.lp_big}
    if args.window is not None:
        on["lp_window"], on["lp_margin"] = (int(v) for v in args.window.split("+"))
    print(f"load average at start: {_load()}; gate {args.lp_share}, "
          f"{on or 'defaults'}")
    bm.cover(bm.datasets.open_rectangle(3, 3), (0, 0))  # compiled kernels loaded outside the timings
    walls: list[tuple[int, float]] = []
    print("| office | cells | plan | T / greedy | kept | parent s | child s | sum | max | wall s | budget s | load |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for name, grid, start in [(n, g, s) for n, _, g, s in B.big_maps(args.big) if n.startswith(tuple(args.maps))]:
        reach = B.reachable(grid.free, start)
        n = int(reach.sum())
        if n < args.smallest:
            continue
        tg = B.run_one(grid, start, "greedy")["time_s"]
        budget = 1.0 + n / 10_000
        rows = ([("lp_big=0", {"lp_big": 0}, False)] if args.off else []) \
            + ([("session 17 pass", on, True)] if args.before else []) + [("default", on, False)]
        for (label, cfg, old), _ in ((row, rep) for rep in range(args.reps) for row in rows):
            ph: dict | None = {} if args.phases else None
            with _model_pass(old):
                r = _plan(grid, start, reach, ph, **cfg)
            if label == "default":
                walls.append((n, r["wall"]))
            print(f"| {name} | {n} | {label} | {r['T'] / tg:.4f} | {r['m']['planner']} | {r['parent']:.2f} | "
                  f"{r['child']:.2f} | {r['parent'] + r['child']:.2f} | {max(r['parent'], r['child']):.2f} | "
                  f"{r['wall']:.2f} | {budget:.2f} | {_load()} |", flush=True)
            if ph is not None:
                pl = r["planner"]
                print(f"  phases ({label}): " + ", ".join(f"{k} {v[0]:.2f} s (counted {v[1]:.2f})"
                                                          for k, v in ph.items())
                      + f"; spent before passes {pl._spent / 1e6:.2f}, passes allowance {pl._pass_allowance / 1e6:.2f}"
                      f"; candidates {', '.join(f'{k} {v / tg:.4f}' for k, v in r['m']['candidates'].items())}",
                      flush=True)
        if args.lp:
            obj = PlanTime(reach.shape[1], 0.3, 0.3, 0.52)
            s_flat = start[0] * reach.shape[1] + start[1]
            window = (int(CoverageConfig().lp_window), int(CoverageConfig().lp_margin))
            c0, p0, w0 = _child_s(), time.process_time(), time.perf_counter()
            lp_axes.lp_axes(reach, s_flat, obj, 0.75, window)  # its windows' LPs each in a child (solve_lp)
            dt, wall = time.process_time() - p0 + _child_s() - c0, time.perf_counter() - w0
            est = lp_axes.lp_work(reach, window) / 1e6
            side, margin = window
            grown = sum(int(reach[max(r0 - margin, 0):r0 + side + margin, max(c0 - margin, 0):c0 + side + margin]
                            .sum()) for r0 in range(0, reach.shape[0], side) for c0 in range(0, reach.shape[1], side))
            print(f"  LP windows {window}: {dt:.2f} s process (parent + children; wall {wall:.2f}), "
                  f"estimate {est:.2f} s ({dt / n * 1e6:.1f} us per map "
                  f"cell, {dt / grown * 1e6:.1f} per grown-tile cell of {grown}) load {_load()}", flush=True)
    if len({n for n, _ in walls}) >= 2:
        cells, wall = np.log([n for n, _ in walls]), np.log([w for _, w in walls])
        print(f"log-log slope of the default rows' wall time over the cells: {np.polyfit(cells, wall, 1)[0]:.3f} "
              f"({len(walls)} plans)")
    print(f"load average at end: {_load()}")


if __name__ == "__main__":
    main()
