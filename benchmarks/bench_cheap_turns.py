"""The cheap-turn pass (``planner.CoveragePlanner._cheap_turns``, session 19) measured, and the counting it is sized by.

``--compare``: each map of ``--sets`` planned without the pass (``planner.cheap_allowance`` returning 0) and with it
(the default), interleaved, best of ``--reps`` timings: T / plain greedy's T, overlap (recomputed from the path, the
plan checked complete and 4-connected), wall, the parent's and its children's process time, the load, the path's
md5 and the plan kept. Sets: ``quick`` (bench_coverage's quick maps), ``arena`` (the MovingAI arenas), ``mid``
(bench_coverage.big_maps of 4k-25k cells), ``held`` (bench_coverage_runners' held-out small maps and
bench_coverage's held-out maps), ``big`` (the 50k-203k offices and MovingAI Berlin).

``--stages``: the default planning of the maps of ``--sets`` of more than 4k cells, each stage's counted work (the
portfolio's and tours', the region tours', the passes') beside its measured wall and process time (each stage's
call timed), to see where the counting is pessimistic.

Usage::

    PYTHONPATH=src MPLBACKEND=Agg python benchmarks/bench_cheap_turns.py --compare --sets quick,arena,mid --reps 2
    PYTHONPATH=src MPLBACKEND=Agg python benchmarks/bench_cheap_turns.py --compare --sets held
    PYTHONPATH=src MPLBACKEND=Agg python benchmarks/bench_cheap_turns.py --compare --sets big
    PYTHONPATH=src MPLBACKEND=Agg python benchmarks/bench_cheap_turns.py --stages --off --reps 2
"""

from __future__ import annotations

import argparse
import hashlib
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))

import bench_coverage as bc  # noqa: E402
import bench_coverage_runners as br  # noqa: E402

import biasedmin as bm  # noqa: E402
from biasedmin.coverage import planner as P  # noqa: E402

ON = P.cheap_allowance


def _maps(sets: list[str], only: str) -> list:
    maps = []
    if "quick" in sets:
        maps += [(n, g, s) for n, _, g, s, _ in bc.maps(quick=True)]
    if "arena" in sets:
        maps += [(n, g, s) for n, _, g, s in bc.big_maps(5000) if "arena" in n]
    if "mid" in sets:
        maps += [(n, g, s) for n, _, g, s in bc.big_maps(25_000) if "MovingAI" not in n and g.n_free > 4000]
    if "held" in sets:
        maps += br.heldout_small() + [(n, bc._at(g), s) for n, _, g, s in bc.heldout_maps()]
    if "big" in sets:
        maps += [(n, g, s) for n, _, g, s in bc.big_maps(200_000)
                 if ("office" in n or "Berlin" in n) and g.n_free > 40000]
    seen: set = set()
    return [m for m in maps if not (m[0] in seen or seen.add(m[0])) and only in m[0]]


def _run(grid: bm.GridMap, start: tuple, on: bool) -> tuple:
    """The default plan with the pass or without: (planner, plan, wall, parent CPU, children CPU) [s]."""
    P.cheap_allowance = ON if on else (lambda *a: 0.0)
    try:
        t0, c0, ch0 = time.perf_counter(), time.process_time(), os.times()
        planner = P.CoveragePlanner(grid)
        plan = planner.plan(start)
        wall, cpu, ch1 = time.perf_counter() - t0, time.process_time() - c0, os.times()
    finally:
        P.cheap_allowance = ON
    return planner, plan, wall, cpu, ch1.children_user + ch1.children_system - ch0.children_user - ch0.children_system


def _checked(grid: bm.GridMap, reach: np.ndarray, plan) -> dict:
    """The plan's metrics recomputed from its path, the path checked complete and of unit moves."""
    path = np.asarray(plan.path, dtype=np.int64)
    assert np.abs(np.diff(path, axis=0)).sum(1).max() == 1, "not a 4-connected walk"
    m = bm.coverage_metrics(grid, path, reachable=reach)
    assert m["coverage_ratio"] == 1.0, "incomplete"
    assert abs(m["time_s"] - plan.metrics["time_s"]) <= 1e-9 * m["time_s"]
    return m


def compare(maps: list, reps: int) -> None:
    print(f"load average at start: {os.getloadavg()}")
    print("| map | cells | T / greedy off -> on | overlap off -> on | wall off / on [s] | parent + children CPU off / "
          "on [s] | budget [s] | load | md5 off / on | kept (on) |\n|---|---|---|---|---|---|---|---|---|---|")
    lower = higher = 0
    for name, grid, start in maps:
        reach = bc.reachable(grid.free, start)
        tg = bm.coverage_metrics(grid, bc.greedy_bfs(grid, start), reachable=reach)["time_s"]
        res: dict = {}
        for r in range(reps):
            for on in (False, True) if r % 2 == 0 else (True, False):
                _, plan, *t = _run(grid, start, on)
                m = _checked(grid, reach, plan)
                h = hashlib.md5(np.asarray(plan.path, dtype=np.int64).tobytes()).hexdigest()[:12]
                best = t if on not in res else list(map(min, res[on][1], t))
                res[on] = (m, best, h, plan.metrics["planner"])
        (m0, t0, h0, _), (m1, t1, h1, kept) = res[False], res[True]
        lower += m1["time_s"] < m0["time_s"] * (1 - 1e-12)
        higher += m1["time_s"] > m0["time_s"] * (1 + 1e-12)
        flag = " **higher**" if m1["time_s"] > m0["time_s"] * (1 + 1e-12) else ""
        n = m1["n_reachable"]
        print(f"| {name[:40]} | {n} | {m0['time_s'] / tg:.4f} -> {m1['time_s'] / tg:.4f}{flag} | "
              f"{100 * m0['overlap']:.2f} -> {100 * m1['overlap']:.2f} % | {t0[0]:.2f} / {t1[0]:.2f} | "
              f"{t0[1]:.2f} + {t0[2]:.2f} / {t1[1]:.2f} + {t1[2]:.2f} | {1 + n / 1e4:.2f} | "
              f"{os.getloadavg()[0]:.1f} | {h0} / {h1} | {kept} |", flush=True)
    print(f"\n{len(maps)} maps: T lower on {lower}, higher on {higher}; load average at end: {os.getloadavg()}")


def stages(maps: list, reps: int, on: bool) -> None:
    """Each stage's counted work against its measured wall / process time (the calls timed in place)."""
    timed: dict = {}

    def wrap(owner, attr: str, key: str) -> None:
        f = getattr(owner, attr)

        def g(*a, **kw):
            t0, c0 = time.perf_counter(), time.process_time()
            try:
                return f(*a, **kw)
            finally:
                w, c = timed.get(key, (0.0, 0.0))
                timed[key] = (w + time.perf_counter() - t0, c + time.process_time() - c0)
        setattr(owner, attr, g)

    wrap(P.portfolio, "incremental_plans", "portfolio")
    for attr, key in (("_rank_tour", "rank tours"), ("_local_tour", "local tour"), ("_lp_collect", "LP wait"),
                      ("_region_tour", "region tours"), ("_passes", "passes"), ("_paper", "paper"),
                      ("_finish", "metrics")):
        wrap(P.CoveragePlanner, attr, key)
    print("| map | cells | wall / parent + children CPU [s] | budget [s] | counted before the passes [s] (region "
          "tours of it) | passes counted / allowance [s] | stages measured, wall / CPU [s] | load |\n"
          "|---|---|---|---|---|---|---|---|")
    for name, grid, start in [m for m in maps if m[1].n_free > 4000]:
        for _ in range(reps):
            timed.clear()
            planner, plan, wall, cpu, ch = _run(grid, start, on)
            n = plan.metrics["n_reachable"]
            passes = sum(w for _, w, _ in planner._pass_work) / 1e6
            measured = ", ".join(f"{k} {w:.2f} / {c:.2f}" for k, (w, c) in timed.items() if w >= 0.005)
            print(f"| {name[:32]} | {n} | {wall:.2f} / {cpu:.2f} + {ch:.2f} | {1 + n / 1e4:.2f} | "
                  f"{planner._spent / 1e6:.2f} ({planner._region_work / 1e6:.2f}) | {passes:.2f} / "
                  f"{planner._pass_allowance / 1e6:.2f} | {measured} | {os.getloadavg()[0]:.2f} |", flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--compare", action="store_true", help="each map without the pass and with it")
    ap.add_argument("--stages", action="store_true", help="counted work against measured time, maps above 4k cells")
    ap.add_argument("--sets", default="quick,arena,mid", help="sets of maps, comma separated: quick,arena,mid,held,big")
    ap.add_argument("--off", action="store_true", help="--stages without the cheap-turn pass")
    ap.add_argument("--reps", type=int, default=1, help="runs per map (compare: best of, interleaved)")
    ap.add_argument("--only", default="", help="only the maps whose name holds this")
    args = ap.parse_args()
    bm.cover(bm.datasets.open_rectangle(3, 3), (0, 0))  # compile outside the timings
    sets = args.sets.split(",")
    if args.compare:
        compare(_maps(sets, args.only), args.reps)
    if args.stages:
        stages(_maps(sets, args.only), args.reps, not args.off)


if __name__ == "__main__":
    main()
