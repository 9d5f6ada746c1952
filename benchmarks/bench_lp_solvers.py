"""The LP of the coverage planner's LP lanes (:func:`biasedmin.coverage.lp_axes.lp_axes`, issue 18) by each solver,
in one run: per map and solver the process time per map cell (best of ``--reps``, interleaved; solved in-process,
so the parent's process time is the whole cost), the iterations, the objective against linprog's optimum, the
share of cells whose axis (1 / 0 / -1) equals that of the solver the planner used before session 17 (linprog's
"highs" for the whole map, "highs-ds" without presolve for the windows) and the time's ratio to it.

Solvers: ``linprog`` (scipy's HiGHS wrapper) "highs" and "highs-ds" without presolve; ``highspy`` (HiGHS's own
binding, :func:`biasedmin.coverage._lp_solve.solve_highs`) dual simplex without presolve (the planner's now),
and with ``--others`` its interior point method without crossover and PDLP; with ``--pdhg`` a restarted
preconditioned PDHG in numba (benchmarks/_pdhg.py, its compile time printed). Maps: the 5k office, the
small-room plan and the MovingAI arena (the whole map's LP, as the planner solves maps of <= ``lp_lanes``
cells), the 25k office (windows 60+6, or ``--windows``; not with ``--quick``). ``--planner``: also ``lp_axes`` as
the planner calls it on the windows, before (linprog, a forked child per window) and now (highspy, one child for
all windows), with the children's CPU (``RUSAGE_CHILDREN``) and wall time. ``--T``: the planner's T / greedy's T
with each solver's axes forced into its labellings (bench_lp_lanes' ``--free`` style: the LP's work not
counted). Run::

    PYTHONPATH=src python benchmarks/bench_lp_solvers.py [--quick] [--reps 2] [--others] [--pdhg] [--planner] [--T]
"""

from __future__ import annotations

import argparse
import math
import os
import resource
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_coverage as B  # noqa: E402
import bench_lp_lanes as BL  # noqa: E402

import biasedmin as bm  # noqa: E402
from biasedmin.coverage import _lp_solve, lp_axes, lp_bound  # noqa: E402
from biasedmin.coverage.metrics import PlanTime  # noqa: E402

_REF = "linprog highs"  # the whole map's solver before session 17 (the windows': "linprog highs-ds np")
_SOLVERS = {
    "linprog highs": ("highs", None),
    "linprog highs-ds np": ("highs-ds", {"presolve": False}),
    "highspy ds np": ("highspy", _lp_solve.HIGHS_DS),
}
_OTHERS = {
    "highspy ipm no crossover": ("highspy", {"solver": "ipm", "run_crossover": "off", "presolve": "off"}),
    "highspy pdlp": ("highspy", {"solver": "pdlp", "presolve": "off"}),
}


def _maps(quick: bool) -> list[tuple[str, bm.GridMap, tuple, bool]]:
    """(name, grid, start, windowed): the whole-map LP's maps, then the windows' (unless ``quick``)."""
    small = {n: (g, s) for n, _, g, s, _ in B.maps(quick=True)}
    big = {n: (g, s) for n, _, g, s in B.big_maps(5000 if quick else 25000)}
    out = [(n, *big[n], False) for n in big if n.startswith("office") and big[n][0].n_free < 6000]
    out += [(n, *small[n], False) for n in small if n.startswith("small-room floor plan 60x80 seed 0")]
    out += [(n, *big[n], False) for n in big if n == "MovingAI arena.map"]
    if not quick:
        out += [(n, *big[n], True) for n in big if n.startswith("office") and big[n][0].n_free > 20000]
    return out


def _pdhg_share(reach2, s_flat, move, quarter, method, options):
    """``lp_axes._ew_share`` with the LP solved by benchmarks/_pdhg.py (``method`` "pdhg", ``options`` its
    keywords); the iterations are added to ``_pdhg_share.iters``."""
    import _pdhg

    flat, nb = lp_bound._neighbours(reach2)
    share = np.full(reach2.size, np.nan)
    if flat.size < 2:
        return share.reshape(reach2.shape)
    c, a_ub, b_ub, a_eq, b_eq, _ = lp_bound._program(nb, int(np.searchsorted(flat, s_flat)), move, quarter, None)
    x, it = _pdhg.pdhg(c, a_ub, b_ub, a_eq, b_eq, **(options or {}))
    _pdhg_share.iters += it
    cell, d1, d2, _ = lp_bound._columns(nb)
    ew1 = (d1 % 2 == 1).astype(np.float64)
    ew2 = np.where(d2 < 0, ew1, d2 % 2 == 1).astype(np.float64)
    h = np.bincount(cell, x * (ew1 + ew2) / 2, minlength=flat.size)
    tot = np.bincount(cell, x, minlength=flat.size)
    share[flat] = np.where(tot > 1e-9, h / np.maximum(tot, 1e-300), np.nan)
    return share.reshape(reach2.shape)


_pdhg_share.iters = 0
_EW_SHARE = lp_axes._ew_share


def _ew_share(reach2, s_flat, move, quarter, method="highs", options=None):
    """lp_axes' share, with "pdhg" routed to benchmarks/_pdhg.py (measuring only)."""
    if method == "pdhg":
        return _pdhg_share(reach2, s_flat, move, quarter, method, options)
    return _EW_SHARE(reach2, s_flat, move, quarter, method, options)


# the axes of ``solver`` (whole map: ``window`` None) and the process time [s] of building and solving them
_axes = BL._big_axes


def _objective(reach, s_flat, solver) -> tuple[float, int]:
    """The whole map's LP by ``solver`` (not pdhg): its objective and iterations."""
    obj = PlanTime(reach.shape[1], 0.3, 0.3, 0.52)
    flat, nb = lp_bound._neighbours(reach)
    c, a_ub, b_ub, a_eq, b_eq, _ = lp_bound._program(nb, int(np.searchsorted(flat, s_flat)), obj.resolution / 0.3,
                                                    (math.pi / 2) / 0.52, None)
    method, options = solver
    if method == "highspy":
        res = _lp_solve._highs(c, a_ub, b_ub, a_eq, b_eq, _lp_solve.highs_options(options))
    else:
        res = _lp_solve._linprog(c, a_ub, b_ub, a_eq, b_eq, (0, None), method, options)
    return (float(res.fun) if res.status == 0 else math.nan), int(res.nit)


def _planner_row(name, reach, s_flat, window) -> None:
    """lp_axes on the windows as the planner calls it, before (linprog highs-ds, a child per window's LP) and
    now (highspy, one child for all windows): parent and children process time, wall."""
    obj = PlanTime(reach.shape[1], 0.3, 0.3, 0.52)
    saved = lp_axes.WINDOW_SOLVER
    os.environ.pop("BIASEDMIN_NO_FORK", None)
    try:
        for label, solver in (("before: linprog, a child per window", ("highs-ds", {"presolve": False})),
                              ("now: highspy, one child", saved)):
            lp_axes.WINDOW_SOLVER = solver
            c0 = resource.getrusage(resource.RUSAGE_CHILDREN)
            p0, w0 = time.process_time(), time.perf_counter()
            if label.startswith("before"):  # session 16's lp_axes: _window_share in the parent, solve_lp per LP
                move, quarter = obj.resolution / obj.speed, (math.pi / 2) / obj.turn_rate
                lp_axes._window_share(reach, s_flat, move, quarter, window, solver)
            else:
                lp_axes.lp_axes(reach, s_flat, obj, window=window)
            p, w = time.process_time() - p0, time.perf_counter() - w0
            c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
            ch = (c1.ru_utime - c0.ru_utime) + (c1.ru_stime - c0.ru_stime)
            n = int(reach.sum())
            print(f"| {name} | planner's lp_axes, {label} | parent {p * 1e6 / n:.1f} + children {ch * 1e6 / n:.1f} "
                  f"us/cell | wall {w * 1e6 / n:.1f} us/cell |", flush=True)
    finally:
        lp_axes.WINDOW_SOLVER = saved
        os.environ["BIASEDMIN_NO_FORK"] = "1"


def _t_row(name, grid, start, reach, axes: dict) -> None:
    """T / greedy's T of the planner with each solver's axes forced (the LP's work not counted)."""
    tg = B.run_one(grid, start, "greedy")["time_s"]
    cells = []
    for label, ax in axes.items():
        with BL._forced(ax):
            t, _, _ = BL._plan(grid, start, reach, lp_lanes=10**9)
        cells.append(f"{label} {t / tg:.4f}")
    print(f"| {name} | T / greedy | {' / '.join(cells)} |", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="no 25k office")
    ap.add_argument("--reps", type=int, default=2, help="timed solves per solver and map (best kept)")
    ap.add_argument("--windows", default="60+6", help="the big map's windows, side+margin")
    ap.add_argument("--others", action="store_true", help="also highspy's IPM without crossover and PDLP")
    ap.add_argument("--pdhg", action="store_true", help="also the numba PDHG of benchmarks/_pdhg.py")
    ap.add_argument("--planner", action="store_true", help="also lp_axes on the windows with its child processes")
    ap.add_argument("--T", action="store_true", help="the planner's T with each solver's axes")
    args = ap.parse_args()
    os.environ["BIASEDMIN_NO_FORK"] = "1"  # every solve in-process: the process time is the whole cost
    lp_axes._ew_share = _ew_share
    solvers = dict(_SOLVERS)
    if args.others:
        solvers.update(_OTHERS)
    if args.pdhg:
        import _pdhg
        import scipy.sparse as sp

        p0 = time.process_time()
        _pdhg.pdhg(np.ones(2), sp.csr_matrix(-np.eye(2)), -np.ones(2), sp.csr_matrix((0, 2)), np.zeros(0))
        print(f"PDHG kernels compiled or loaded in {time.process_time() - p0:.2f} s process time")
        for tol in (1e-3, 3e-4):
            solvers[f"pdhg tol {tol:g}"] = ("pdhg", {"omega": 10.0, "tol": tol, "max_iter": 4000})
    window = tuple(int(v) for v in args.windows.split("+"))
    import highspy
    import scipy

    print(f"load average at start: {' '.join(f'{v:.2f}' for v in os.getloadavg())}; scipy {scipy.__version__}, "
          f"highspy {highspy.Highs().version()}")
    print("| map | \\|R\\| | LP | solver | us per map cell | / before | iterations | objective / linprog's - 1 | "
          "axes = before's | decided |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name, grid, start, windowed in _maps(args.quick):
        reach = B.reachable(grid.free, start)
        n, s_flat = int(reach.sum()), start[0] * reach.shape[1] + start[1]
        w = window if windowed else None
        best: dict[str, float] = {}
        got: dict[str, np.ndarray] = {}
        for _ in range(max(1, args.reps)):  # interleaved: the host's load drifts within minutes
            for label, solver in solvers.items():
                _pdhg_share.iters = 0
                ax, dt = _axes(reach, s_flat, w, solver)
                best[label] = min(best.get(label, math.inf), dt)
                got[label] = ax
        before = "linprog highs-ds np" if windowed else _REF
        f_ref = _objective(reach, s_flat, _SOLVERS[_REF])[0] if not windowed else math.nan
        for label, solver in solvers.items():
            if solver[0] == "pdhg":
                _pdhg_share.iters = 0
                _axes(reach, s_flat, w, solver)
                its, gap = _pdhg_share.iters, "-"
            elif windowed:
                its, gap = "-", "-"
            else:
                f, its = _objective(reach, s_flat, solver)
                gap = f"{f / f_ref - 1:+.1e}"
            agree = float((got[label][reach] == got[before][reach]).mean())
            kind = f"windows {w[0]}+{w[1]}" if windowed else "whole"
            print(f"| {name} | {n} | {kind} | {label} | "
                  f"{best[label] * 1e6 / n:.1f} | {best[label] / best[before]:.2f} | {its} | {gap} | {agree:.4f} | "
                  f"{(got[label][reach] >= 0).mean():.3f} |", flush=True)
        if args.planner and windowed:
            _planner_row(name, reach, s_flat, window)
        if args.T:
            _t_row(name, grid, start, reach, got)
    print(f"load average at end: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")


if __name__ == "__main__":
    main()
