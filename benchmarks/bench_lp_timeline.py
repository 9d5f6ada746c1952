"""The parent's timeline around the small maps' LP lanes' child (session 19, helper idle19).

Per map (the quick maps of bench_coverage and the MovingAI arena; those whose LP runs in a child), median over
``--reps`` warm plans, in ms from the start of ``plan()``: where the parent reaches the LP's collection
(``_lp_lanes``), the time it then works ahead (``rank_tour.PlainAhead``'s steps, where the tree has them), the
time it blocks for the answer (``Job.result``), the rest of the plan after it; the child's start cost (fork to
the LP's first line), the LP's end and its process time, the child's whole process time
(``wait4``: the LP and, where the tree has them, the pieces it makes after it); the parent's process time and
the load average. It wraps the planner's methods (instrumentation only: the plans are the same). Run::

    PYTHONPATH=src:benchmarks python benchmarks/bench_lp_timeline.py [--reps 5] [--only SUBSTR]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import tempfile
import time

import bench_coverage as bc

import biasedmin as bm
from biasedmin.coverage import _lp_solve, rank_tour
from biasedmin.coverage import planner as pl

EV: dict = {}  # label -> list of (wall start, wall end, cpu start, cpu end), this plan's
TMP = tempfile.mkdtemp()


def _clock() -> tuple[float, float]:
    return time.perf_counter(), time.process_time()


def _timed(label: str, fn):
    def wrapper(*a, **k):
        w0, c0 = _clock()
        try:
            return fn(*a, **k)
        finally:
            EV.setdefault(label, []).append((w0, *_clock(), c0))
    return wrapper


def _child_timed(fn):
    """The LP's function as the child runs it: its start, end and process time written to a file."""
    def child_fn(*a, **k):
        w0, c0 = _clock()
        out = fn(*a, **k)
        w1, c1 = _clock()
        with open(os.path.join(TMP, f"child_{os.getpid()}.json"), "w") as f:
            json.dump([w0, w1, c1 - c0], f)
        return out
    return child_fn


def _instrument() -> None:
    """Wrap the planner's LP collection, the Job's fork / wait / reap, the parent's steps ahead."""
    plan0, lanes0, lanes_call0 = pl.CoveragePlanner.plan, pl.CoveragePlanner._lp_lanes, pl.CoveragePlanner._lanes_call
    depth = [0]

    def plan(self, start):
        depth[0] += 1
        try:
            return _timed("plan", plan0)(self, start) if depth[0] == 1 else plan0(self, start)
        finally:
            depth[0] -= 1

    pl.CoveragePlanner.plan = plan
    pl.CoveragePlanner._lp_lanes = _timed("collect", lanes0)
    def lanes_call(self, ws, objective):
        fn, *args = lanes_call0(self, ws, objective)
        return (_child_timed(fn), *args)

    pl.CoveragePlanner._lanes_call = lanes_call
    if hasattr(rank_tour, "PlainAhead"):  # the parent's steps while it waits (the child's are counted in its own)
        rank_tour.PlainAhead.step = _timed("ahead", rank_tour.PlainAhead.step)
    init0, result0 = _lp_solve.Job.__init__, _lp_solve.Job.result

    def init(self, *a, **k):
        _timed("fork", init0)(self, *a, **k)
        if self.pid is None:
            EV.pop("fork")

    def reap(self):
        pid, self.pid = self.pid, None
        if self._fd >= 0:
            os.close(self._fd)
            self._fd = -1
        if pid is None:
            return 0
        _, status, ru = os.wait4(pid, 0)
        EV.setdefault("child", []).append((ru.ru_utime + ru.ru_stime,))
        return status

    _lp_solve.Job.__init__, _lp_solve.Job.result, _lp_solve.Job._reap = init, _timed("result", result0), reap


def _one(g, s) -> dict | None:
    """One plan's timeline [ms], None where its LP ran in-process or not at all."""
    EV.clear()
    for f in os.listdir(TMP):
        os.remove(os.path.join(TMP, f))
    bm.cover(g, s)
    if "fork" not in EV or "collect" not in EV:
        return None
    t0, t_end, c_end, c0 = EV["plan"][0]
    fork_end = EV["fork"][0][1]
    res = EV["result"][0]
    kids = os.listdir(TMP)
    lp = json.load(open(os.path.join(TMP, kids[0]))) if kids else [float("nan")] * 3
    return {"wall": t_end - t0, "cpu": c_end - c0, "fork": EV["fork"][0][1] - EV["fork"][0][0],
            "reach": EV["collect"][0][0] - t0, "ahead": sum(w[1] - w[0] for w in EV.get("ahead", [])),
            "block": res[1] - res[0], "after": t_end - res[1], "child start": lp[0] - fork_end,
            "LP end": lp[1] - t0, "LP cpu": lp[2],
            "child cpu": sum(c[0] for c in EV.get("child", []))}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--only", default="")
    args = ap.parse_args()
    _instrument()
    maps = [(n, g, s) for n, k, g, s, lb in bc.maps(quick=True)]
    maps += [(n, g, s) for n, k, g, s in bc.big_maps(5000) if n == "MovingAI arena.map"]
    keys = ("wall", "cpu", "reach", "ahead", "block", "after", "fork", "child start", "LP end", "LP cpu", "child cpu")
    print("| map | cells | " + " | ".join(keys) + " | load |")
    print("|---" * (len(keys) + 3) + "|")
    for name, g, s in maps:
        if args.only not in name or g.n_free > 5000:
            continue
        bm.cover(g, s)  # warm
        runs = [r for r in (_one(g, s) for _ in range(args.reps)) if r is not None]
        if not runs:
            continue
        med = [statistics.median(r[k] for r in runs) * 1000 for k in keys]
        print(f"| {name} | {g.n_free} | " + " | ".join(f"{v:.0f}" for v in med) + f" | {os.getloadavg()[0]:.1f} |",
              flush=True)


if __name__ == "__main__":
    main()
