"""The coverage LPs in a child process (issue 18, Ctrl-C at any moment; coverage/_lp_solve.py), measured.

1. The cost of a solve in a forked child: ``solve_lp`` against ``linprog`` in-process on the LP of
   :func:`biasedmin.coverage.lp_bound.lp_time_bound` for maps of ~100 and ~4k cells (and ~11k without
   ``--quick``), answers asserted equal first; the median wall time, the parent's process time and the child's
   (``RUSAGE_CHILDREN``) over ``--reps`` solves, interleaved.
2. The planner: ``bm.cover`` on the quick maps where the LP lanes start (at most ``lp_lanes`` cells), with the
   LP child started at the beginning of ``plan()`` and collected at the rank tours' gate (default), against
   the sequential in-process LP (``_lp_solve.forks`` off: the flow before), interleaved; the path hashes
   asserted equal first; the median planning wall time and process time (parent + child).

Run::

    PYTHONPATH=src python benchmarks/bench_lp_child.py [--quick] [--reps 7]
"""

from __future__ import annotations

import argparse
import hashlib
import os
import resource
import statistics
import sys
import time
from functools import partial, partialmethod
from pathlib import Path

import numpy as np
from scipy.optimize import linprog

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_coverage as B  # noqa: E402

import biasedmin as bm  # noqa: E402
from biasedmin.coverage import _lp_solve, lp_bound  # noqa: E402
from biasedmin.coverage import planner as PL  # noqa: E402


def _child_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def _timed(fn) -> tuple[object, float, float, float]:
    """fn()'s value, wall time, the parent's process time and the reaped children's process time [s]."""
    c0, p0, w0 = _child_cpu(), time.process_time(), time.perf_counter()
    out = fn()
    return out, time.perf_counter() - w0, time.process_time() - p0, _child_cpu() - c0


def _run_job(fn, *args):
    with _lp_solve.Job(fn, *args) as job:
        return job.result()


def _program(grid: bm.GridMap, start: tuple[int, int]) -> tuple:
    comp = lp_bound._component(np.asarray(grid.free, dtype=bool), start)
    flat, nb = lp_bound._neighbours(comp)
    s = int(np.searchsorted(flat, start[0] * grid.shape[1] + start[1]))
    return int(flat.size), lp_bound._program(nb, s, 1.0, 3.0, None)[:5]


def solves(quick: bool, reps: int) -> None:
    d = bm.datasets
    maps = [("open 10x10", d.open_rectangle(10, 10)), ("small-room 60x80", d.floor_plan(60, 80, seed=0, min_room=10,
                                                                                         door=3))]
    if not quick:
        maps.append(("floor plan 100x140", d.floor_plan(100, 140, seed=1, min_room=10, door=3)))
    print(f"solve      map                     cells    vars   in-process wall / cpu    child: wall / parent cpu + "
          f"child cpu  wall ratio  overhead wall / cpu [ms] (solve_lp: in-process to {_lp_solve.SMALL_VARS} vars)")
    for name, g in maps:
        start = B.first_free(g)
        n, (c, a_ub, b_ub, a_eq, b_eq) = _program(g, start)
        kw = dict(A_ub=a_ub, b_ub=b_ub, A_eq=a_eq, b_eq=b_eq, bounds=(0, None), method="highs")
        in_process = partial(linprog, c, **kw)
        # in a child whatever the size (solve_lp itself solves LPs of at most SMALL_VARS variables in-process)
        in_child = partial(_run_job, _lp_solve._linprog, c, a_ub, b_ub, a_eq, b_eq, (0, None), "highs", None)
        ref, got = in_process(), in_child()
        assert ref.status == got.status == 0 and np.array_equal(ref.x, got.x) and ref.fun == got.fun
        here, child = [], []
        for _ in range(reps):
            here.append(_timed(in_process)[1:])
            child.append(_timed(in_child)[1:])
        hw, hp = (statistics.median(x[i] for x in here) for i in (0, 1))
        cw, cp, cc = (statistics.median(x[i] for x in child) for i in (0, 1, 2))
        print(f"solve      {name:22s} {n:6d} {c.size:7d}   {1e3 * hw:8.1f} / {1e3 * hp:7.1f} ms    {1e3 * cw:8.1f} / "
              f"{1e3 * cp:6.1f} + {1e3 * cc:7.1f} ms        {cw / hw:5.2f}   {1e3 * (cw - hw):+7.1f} / "
              f"{1e3 * (cp + cc - hp):+6.1f}", flush=True)


def _cover(grid: bm.GridMap, start, fork: bool) -> tuple:
    _lp_solve.forks = (lambda: _forks()) if fork else (lambda: False)
    try:
        plan, wall, cpu, child = _timed(lambda: bm.cover(grid, start))
    finally:
        _lp_solve.forks = _forks
    h = hashlib.md5(np.asarray(plan.path).tobytes()).hexdigest()[:12]
    return h, plan.metrics, wall, cpu, child


def planner(reps: int) -> None:
    lanes = bm.coverage.CoverageConfig().lp_lanes
    print("\nplanner    map                                             cells  LP   sequential: wall / cpu     "
          "child: wall / cpu + child    wall ratio  cpu ratio")
    for name, _, g, s, _ in B.maps(quick=True):
        n = int(B.reachable(g.free, s).sum())
        if n > lanes:
            continue
        used: list = []
        gate = PL.CoveragePlanner._lp_lanes
        PL.CoveragePlanner._lp_lanes = partialmethod(_recorded, gate, used)
        try:
            ha, ma, *_ = _cover(g, s, False)  # warm (compiled kernels) and the reference path
            hb, mb, *_ = _cover(g, s, True)
        finally:
            PL.CoveragePlanner._lp_lanes = gate
        assert ha == hb and ma["planner"] == mb["planner"], (name, ha, hb)
        seq, par = [], []
        for _ in range(reps):
            seq.append(_cover(g, s, False)[2:])
            par.append(_cover(g, s, True)[2:])
        sw, sc = (statistics.median(x[i] + (x[2] if i == 1 else 0) for x in seq) for i in (0, 1))
        pw, pc = (statistics.median(x[i] + (x[2] if i == 1 else 0) for x in par) for i in (0, 1))
        pcc = statistics.median(x[2] for x in par)
        used = "-" if not used else "yes" if used[-1][0] is not None else "gate"  # gate: started, then killed
        print(f"planner    {name[:46]:46s} {n:6d}  {used:4s} {sw:7.3f} / {sc:6.3f} s       {pw:7.3f} / "
              f"{pc - pcc:6.3f} + {pcc:5.3f} s      {pw / sw:5.2f}      {pc / sc:5.2f}", flush=True)


_forks = _lp_solve.forks


def _recorded(self, gate, used: list, *args):
    """The planner's ``_lp_lanes``, its answers recorded in ``used``."""
    used.append(gate(self, *args))
    return used[-1]


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="the 100- and 4k-cell solves only, fewer repetitions")
    ap.add_argument("--reps", type=int, default=None, help="repetitions of each measurement (default 9, quick 5)")
    args = ap.parse_args()
    reps = args.reps or (5 if args.quick else 9)
    print(f"# {time.strftime('%Y-%m-%d %H:%M:%S')}  load average {os.getloadavg()}  reps {reps}  "
          f"fork: {_lp_solve.forks()}  runners {PL.RUNNERS}")
    solves(args.quick, reps)
    planner(reps)
    print(f"# load average at the end {os.getloadavg()}")


if __name__ == "__main__":
    main()
