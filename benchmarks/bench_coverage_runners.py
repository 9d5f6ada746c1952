"""The passes over more than one plan (issue 18, session 15): the candidates' plans before the passes (the
incremental plan, the paper's, the best distinct rank tours, the region tour) and the T each ends at after the
passes (reorder, shortcuts, in turn), on the best k of them.

``--measure``: every start plan's passes with no budget limit (and with today's allowance), the per-k table:
T / greedy's T of the best plan after the passes on the best k starts (k = 1: today's way).
Default (``--compare``): the planner as it is against ``runners=1`` (one start, session 14's way) in the same
run: T / greedy, the plan kept, planning time against the budget. Every path is checked first
(``bench_coverage.check``).

    PYTHONPATH=src python benchmarks/bench_coverage_runners.py --quick            # quick small maps + 5k maps
    PYTHONPATH=src python benchmarks/bench_coverage_runners.py --heldout          # also 10 held-out seeds
    PYTHONPATH=src python benchmarks/bench_coverage_runners.py --only-heldout --bench-heldout  # bench_coverage's
    PYTHONPATH=src python benchmarks/bench_coverage_runners.py --quick --big 50000  # also the 25k-50k maps
    PYTHONPATH=src python benchmarks/bench_coverage_runners.py --quick --repeat 4   # timings, best of 4
    PYTHONPATH=src python benchmarks/bench_coverage_runners.py --measure --quick  # the per-k table
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_coverage import _at, big_maps, check, first_free, greedy_bfs, heldout_maps, maps, reachable  # noqa: E402

import biasedmin as bm  # noqa: E402
from biasedmin.coverage import planner as P  # noqa: E402

KS = (1, 2, 3, 4)


def load() -> str:
    return " ".join(f"{v:.2f}" for v in os.getloadavg())


def small_maps(quick: bool) -> list:
    """The cluttered maps of the brief: small-room, dense plan, room grid (bench_coverage.maps), the 5k office and
    5k furnished plan (bench_coverage.big_maps(5000))."""
    out = [(n, g, s) for n, k, g, s, _ in maps(quick) if k == "cluttered" and "corridor" not in n]
    out += [(n, g, s) for n, k, g, s in big_maps(5000) if k == "cluttered" and "MovingAI" not in n]
    return out


def heldout_small(n: int = 10) -> list:
    """Small cluttered maps on seeds no weight was chosen on (bench_coverage's held-out seeds stop at 23, its
    sweep at 59): small-room plans 60-64, room grids 20-22, dense plans 7-8."""
    d = bm.datasets
    out = []
    for seed in range(60, 65):
        out.append((f"small-room seed {seed}", d.floor_plan(60, 80, seed=seed, min_room=10, door=3)))
    for seed in range(20, 23):
        out.append((f"room grid seed {seed}", d.room_grid(5, 6, room=5, seed=seed)))
    for seed in (7, 8):
        out.append((f"dense plan seed {seed}", d.floor_plan(60, 80, seed=seed, min_room=6, door=1, furniture=1.0)))
    return [(name, _at(g), first_free(g)) for name, g in out[:n]]


def greedy_t(grid, start) -> float:
    g = greedy_bfs(grid, start)
    check(grid, start, g)
    return bm.coverage_metrics(grid, g, reachable=reachable(grid.free, start))["time_s"]


# ------------------------------------------------------------------------------------------------ --measure
class _Capture:
    """Hooks on the planner that record the plans made before the passes, and run the passes on each."""

    def __init__(self, runners: int = 12):
        self.runners, self.got = runners, {}

    def __enter__(self):
        self._orig = (P.TourSearch, P.CoveragePlanner._passes, P.CoveragePlanner._region_tour,
                      P.CoveragePlanner._paper)
        cap = self

        def search(*a, **kw):
            kw["runners"] = max(cap.runners, kw.get("runners", 0))
            s = cap._orig[0](*a, **kw)
            cap.got["search"] = s
            return s

        def region(planner, *a, **kw):
            r = cap._orig[2](planner, *a, **kw)
            cap.got["region"] = r
            return r

        def paper(planner, start, tool=None, connectivity=None, field="incremental"):
            p = cap._orig[3](planner, start, tool, connectivity, field)
            if field == "incremental":
                cap.got.setdefault("paper", p)
            return p

        def passes(planner, ws, inc, objective, cands, plans):
            cap.got.update(planner=planner, ws=ws, inc=inc, objective=objective, cands=dict(cands))
            return cap._orig[1](planner, ws, inc, objective, cands, plans)

        P.TourSearch, P.CoveragePlanner._passes, P.CoveragePlanner._region_tour = search, passes, region
        P.CoveragePlanner._paper = paper
        return self

    def __exit__(self, *exc):
        P.TourSearch, P.CoveragePlanner._passes, P.CoveragePlanner._region_tour, P.CoveragePlanner._paper = \
            self._orig


def _plan_of(ws, path) -> tuple:
    path = np.asarray(path, dtype=np.int64)
    return P._pieced(ws, path)


def starts(got: dict) -> list:
    """(name, key, (path, targets, covered)) of every distinct plan made before the passes, least T first."""
    ws, obj = got["ws"], got["objective"]
    out = []
    if got["inc"].plan is not None:
        p = got["inc"].plan
        out.append(("incremental", obj.key(p.path), (p.path, p.targets, p.covered.reshape(ws.rows, ws.cols))))
    if "paper" in got:
        pf = P._flat(got["paper"].path, ws.cols)
        out.append(("paper", obj.key(pf), _plan_of(ws, pf)))
    s = got.get("search")
    if s is not None:
        tours = s.runner_ups()
        for i, t in enumerate(tours):
            name = P._tour_name(t).replace("rank tour", f"rank tour #{i + 1}", 1) if i else P._tour_name(t)
            out.append((name, obj.key(t.path), (t.path, t.targets, _plan_of(ws, t.path)[2])))
    if got.get("region") is not None:
        r = got["region"]
        out.append(("region tour", obj.key(r.path), (r.path, r.targets, _plan_of(ws, r.path)[2])))
    out.sort(key=lambda x: P._Key(x[1]))
    uniq = []
    for o in out:
        if not any(np.array_equal(o[2][0], u[2][0]) for u in uniq):
            uniq.append(o)
    return uniq


def run_passes(got: dict, name: str, plan: tuple, scale: float) -> tuple[float, float, str]:
    """T after the passes from ``plan`` with ``scale`` times today's allowance (inf: no limit), their counted work
    [us] and the name they end at."""
    planner, ws, inc, obj = got["planner"], got["ws"], got["inc"], got["objective"]
    orig = P.passes_allowance
    if scale != 1:
        P.passes_allowance = lambda n, spent=0.0, passes=(): {p: min(1e12, scale * a)
                                                              for p, a in orig(n, spent, passes).items()}
    try:
        cands = {name: obj.key(plan[0])}
        path, _, _, kept = P.CoveragePlanner._passes_from(planner, ws, inc, obj, cands, name, plan)
    finally:
        P.passes_allowance = orig
    work = sum(w for _, w, _ in planner._pass_work)
    return obj.key(path)[0], work, kept


SCALES = [1.0, 3.0, float("inf")]  # --scales


def measure(todo: list, n_starts: int) -> None:
    print("| map | \\|R\\| | plan before the passes: T / greedy -> after the passes, allowance x "
          + " | x ".join(map(str, SCALES)) + " | work [ms] (last) |\n|---|---|---|" + "---|" * len(SCALES))
    per_k = []
    for name, grid, start in todo:
        tg = greedy_t(grid, start)
        with _Capture() as cap:
            plan = bm.cover(grid, start)
        check(grid, start, plan.path)
        got = cap.got
        kept_t = plan.metrics["time_s"]
        got["planner"]._pass_work = []
        rows, ends = [], []
        all_starts = starts(got)
        for j, (sname, key, pl) in enumerate(all_starts):
            if j >= n_starts:
                rows.append(f"{sname}: {key[0] / tg:.4f} (no passes) | | | |")
                continue
            res = [run_passes(got, sname, pl, sc) for sc in SCALES]
            ends.append(tuple(r[0] for r in res))
            rows.append(f"{sname}: {key[0] / tg:.4f} -> " + " | ".join(f"{r[0] / tg:.4f}" for r in res)
                        + f" | {res[-1][1] / 1e3:.0f} |")
        n = plan.metrics["n_reachable"]
        print(f"| {name} (kept {plan.metrics['planner']}, {kept_t / tg:.4f}) | {n} | " + rows[0], flush=True)
        for r in rows[1:]:
            print("| | | " + r + " |", flush=True)
        per_k.append((name, [[min(e[i] for e in ends[:k]) / tg for i in range(len(SCALES))] for k in KS]))
    print("\nper k: the least T / greedy after the passes on the best k starts (times today's allowance each: "
          + " / ".join(map(str, SCALES)) + ")")
    print("| map | " + " | ".join(f"k = {k}" for k in KS) + " |\n|---|" + "---|" * len(KS))
    for name, ks in per_k:
        print(f"| {name} | " + " | ".join(" / ".join(f"{v:.4f}" for v in k) for k in ks) + " |")


# ------------------------------------------------------------------------------------------------ --compare
def _plan(grid, start, runners: int):
    """The default plan with the passes on the ``runners`` best starts (planner.RUNNERS): its metrics, wall and CPU
    time [s] and counted work [s] (the plans before the passes and every start's passes)."""
    keep, P.RUNNERS = P.RUNNERS, runners
    try:
        t0, c0 = time.perf_counter(), time.process_time()
        planner = P.CoveragePlanner(grid)
        plan = planner.plan(start)
        dt, cpu = time.perf_counter() - t0, time.process_time() - c0
    finally:
        P.RUNNERS = keep
    check(grid, start, plan.path)
    counted = (planner._spent + sum(w for _, w, *_ in planner._runner_work)) / 1e6
    return plan.metrics, (dt, cpu, counted)


def compare(todo: list, repeat: int = 1) -> None:
    print(f"| map | \\|R\\| | kept (RUNNERS = 1) | T / greedy | kept (RUNNERS = {P.RUNNERS}) | T / greedy | "
          "wall [s] 1 / default | CPU [s] 1 / default | counted [s] 1 / default | default's CPU / budget | budget [s] |"
          "\n|---|---|---|---|---|---|---|---|---|---|---|")
    lower = higher = 0
    for name, grid, start in todo:
        tg = greedy_t(grid, start)
        one, dt1 = _plan(grid, start, runners=1)
        new, dt = _plan(grid, start, runners=P.RUNNERS)
        for _ in range(repeat - 1):  # best of repeat, interleaved (the plans are deterministic: same T)
            a, b = _plan(grid, start, runners=1)[1], _plan(grid, start, runners=P.RUNNERS)[1]
            dt1, dt = tuple(map(min, dt1, a)), tuple(map(min, dt, b))
        lower += new["time_s"] < one["time_s"] * (1 - 1e-12)
        higher += new["time_s"] > one["time_s"] * (1 + 1e-12)
        n = new["n_reachable"]
        budget = 1 + n / 10_000
        print(f"| {name} | {n} | {one['planner']} | {one['time_s'] / tg:.4f} | {new['planner']} | "
              f"{new['time_s'] / tg:.4f} | {dt1[0]:.2f} / {dt[0]:.2f} | {dt1[1]:.2f} / {dt[1]:.2f} | "
              f"{dt1[2]:.2f} / {dt[2]:.2f} | {dt[1] / budget:.2f} | {budget:.2f} |", flush=True)
    print(f"\n{len(todo)} maps: T lower on {lower}, higher on {higher}; load average at end: {load()}")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="the quick set of the small maps")
    ap.add_argument("--measure", action="store_true", help="the per-k table (passes on every start, no limit)")
    ap.add_argument("--heldout", action="store_true", help="also 10 held-out small cluttered seeds")
    ap.add_argument("--bench-heldout", action="store_true",
                    help="also bench_coverage.py --heldout's maps (at 0.3 m cells)")
    ap.add_argument("--other-quick", action="store_true", help="the open maps and corridor trees of the quick set")
    ap.add_argument("--only-heldout", action="store_true", help="the held-out seeds only")
    ap.add_argument("--repeat", type=int, default=1, help="best of this many runs each, interleaved (timings)")
    ap.add_argument("--runners", type=int, default=0, help="the default's starts (planner.RUNNERS; 0: as set)")
    ap.add_argument("--share", type=float, default=0.0, help="the runner-ups' share (planner.RUNNER_SHARE; 0: as set)")
    ap.add_argument("--starts", type=int, default=4, help="--measure: passes on this many starts")
    ap.add_argument("--scales", default="", help="--measure: allowance factors, e.g. 1,0.5,inf")
    ap.add_argument("--only", default="", help="only the maps whose name contains this")
    ap.add_argument("--big", type=int, default=0, metavar="N", help="also the big maps of 25k to N cells")
    args = ap.parse_args()
    print(f"load average at start: {load()}")
    bm.cover(bm.datasets.open_rectangle(3, 3), (0, 0))  # compile outside the timings
    bm.cover(bm.datasets.room_grid(2, 2, room=4, seed=0), (1, 1))
    todo = [] if args.only_heldout else small_maps(args.quick)
    if args.other_quick:  # the rest of bench_coverage's quick maps: open plans, corridor trees
        todo = [(n, g, s) for n, k, g, s, _ in maps(True) if k == "open" or "corridor" in n]
    if args.heldout or args.only_heldout:
        todo += heldout_small()
    if args.bench_heldout:
        todo += [(n, _at(g), s) for n, _, g, s in heldout_maps()]
    if args.big:
        todo += [(n, g, s) for n, _, g, s in big_maps(args.big) if g.n_free > 6000 and "MovingAI" not in n]
    todo = [m for m in todo if args.only in m[0]]
    P.RUNNERS = args.runners or P.RUNNERS
    P.RUNNER_SHARE = args.share or P.RUNNER_SHARE
    if args.scales:
        SCALES[:] = [float(v) for v in args.scales.split(",")]
    if args.measure:
        measure(todo, args.starts)
    else:
        compare(todo, args.repeat)
    print(f"load average at end: {load()}")


if __name__ == "__main__":
    main()
