"""LP rounding (coverage.lp_round, issue 18): the cycle-cover LP made integral, its pieces merged into one walk,
against the default plan (``bm.cover``, the plan kept) and plain greedy on the open maps (arena, turtlebot3;
arena2 only on request) and the cluttered ones (small-room, dense, room grid, the 5k office). Per map: the LP's
integral share and pieces, T / greedy and overlap of the raw merged walk, of the walk polished by the planner's reorder
and shortcut passes, and of the kept plan, and the process time of each. Every walk is checked complete and
legal (bench_coverage.check) and T is recomputed by ``bm.coverage_metrics`` first. Process times are the
parent's and its child processes' (the integer step's, the planner's LP) together. Run::

    PYTHONPATH=src python benchmarks/bench_lp_round.py [--quick] [--maps "MovingAI arena.map;dense"] [--end-cost 3.5]

With ``--planner`` it times the planner instead: ``bm.cover`` with ``lp_round=0`` (off), the default and
``lp_round=100000`` (on wherever its gates let it), each path checked and priced as above, with the planner kept,
T / greedy, overlap, wall, the parent's and the child processes' process time, the budget and the load::

    PYTHONPATH=src python benchmarks/bench_lp_round.py --planner --maps "MovingAI arena.map;small-room"

``--split``: the integer step alone (the planner's ``CoverJob`` from the shared LP), its pieces shared with a
helper process (``lp_round.SPLIT_WORK``) and not, alternating, wall and process time, the covers compared.
``--path``: ``bm.cover`` with LP rounding on, the parent's process time before the LP, during the tours and after the
integer step, the children's, and the critical path a quiet two-core host would take from them::

    PYTHONPATH=src python benchmarks/bench_lp_round.py --path --reps 3 --maps "MovingAI arena.map"
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_coverage as B  # noqa: E402

import biasedmin as bm  # noqa: E402
from biasedmin.coverage.lp_round import _children_seconds, lp_round_walk  # noqa: E402

# arena2 (24k cells) is left out: its integer re-solve and merge ran over 4 minutes (--maps "MovingAI arena2.map")
MAPS = ("MovingAI arena.map", "turtlebot3 ROS map 0.05 m", "small-room floor plan 60x80 seed 0",
        "dense floor plan (6-cell rooms, 1-cell doors)", "room grid 5x6 of 5x5, seed 0", "office of small rooms")
QUICK = ("MovingAI arena.map", "small-room floor plan 60x80 seed 0", "room grid 5x6 of 5x5, seed 0")


def _maps(names) -> list:
    allm = {n: (g, s) for n, _, g, s, _ in B.maps(True)}
    allm.update({n: (g, s) for n, _, g, s in B.big_maps(5_000)})
    out = []
    for key in names:
        hit = [n for n in allm if n.startswith(key)]
        if hit:
            out.append((hit[0], *allm[hit[0]]))
        else:
            print(f"(no map {key!r}: ../shared/data missing?)")
    return out


def _measure(grid, start, path) -> dict:
    B.check(grid, start, path)
    return bm.coverage_metrics(grid, path, reachable=B.reachable(grid.free, start))


def planner_table(names, reps: int = 1) -> None:
    """``bm.cover`` with LP rounding off, at its default and on up to 100k cells, per map (module docstring)."""
    print("| map | \\|R\\| | lp_round | kept | T / greedy | overlap | wall [s] | parent + children [s] | budget [s] | "
          "load |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    default = bm.coverage.CoverageConfig().lp_round
    for name, grid, start in _maps(names):
        tg = _measure(grid, start, B.greedy_bfs(grid, start))["time_s"]
        for mode in (0, default, 100_000):
            for _ in range(reps):
                load = Path("/proc/loadavg").read_text().split()[0]
                t0, k0, w0 = time.process_time(), _children_seconds(), time.perf_counter()
                plan = bm.cover(grid, start, lp_round=mode)
                wall, par, kids = time.perf_counter() - w0, time.process_time() - t0, _children_seconds() - k0
                m = _measure(grid, start, plan.path)
                n = m["n_reachable"]
                print(f"| {name} | {n} | {mode} | {plan.metrics['planner']} | {m['time_s'] / tg:.4f} | "
                      f"{100 * m['overlap']:.2f} % | {wall:.2f} | {par:.2f} + {kids:.2f} | {1 + n / 1e4:.2f} | "
                      f"{load} |", flush=True)


def _shared_lp(grid, start):
    """The map's reachable cells, as a GridMap, and the cover LP's optimum as the planner's LP lanes solve it."""
    import numpy as np

    from biasedmin.coverage import lp_bound
    from biasedmin.coverage.lp_round import lanes_and_lp
    from biasedmin.coverage.metrics import PlanTime

    comp = lp_bound._component(np.asarray(grid.free, dtype=bool), tuple(start))
    _, lp = lanes_and_lp(comp, int(start[0] * grid.shape[1] + start[1]), PlanTime(grid.shape[1], grid.resolution,
                                                                                    0.3, 0.52))
    return bm.GridMap(comp, connectivity=4, resolution=grid.resolution), lp


def split_table(names, reps: int = 3) -> None:
    """The integer step alone (``lp_round.CoverJob`` from the shared LP, as the planner starts it): its wall and
    process time (its child's and the helper's) with the split as it is (``SPLIT_WORK``) and off, alternating;
    the cover must be the same."""
    import numpy as np

    from biasedmin.coverage import lp_round as LR

    print("| map | split | wall [s] | process [s] | same cover | load |")
    print("|---|---|---|---|---|---|")
    split = LR.SPLIT_WORK
    for name, grid, start in _maps(names):
        g, lp = _shared_lp(grid, start)
        ref = None
        for _ in range(reps):
            for work in (split, float("inf")):
                LR.SPLIT_WORK = work
                load = Path("/proc/loadavg").read_text().split()[0]
                k0, w0 = _children_seconds(), time.perf_counter()
                with LR.CoverJob(g, tuple(start), lp=lp) as job:
                    x = job.job.result()[1]
                wall, cpu = time.perf_counter() - w0, _children_seconds() - k0
                ref = x if ref is None else ref
                print(f"| {name} | {'on' if work == split else 'off'} | {wall:.3f} | {cpu:.3f} | "
                      f"{np.array_equal(ref, x)} | {load} |", flush=True)
        LR.SPLIT_WORK = split


def path_table(names, reps: int = 3) -> None:
    """``bm.cover`` with LP rounding on (``lp_round=100_000``), the parent's process time in its stages and each
    child's:
    before the LP lanes' LP is collected, the tours while the integer step runs, the tail after it (collection,
    merge, polish, passes); and the critical path a quiet two-core host would take from them: max(parent before
    the LP, the LP's child) + max(tours, the integer step's child) + tail (the fork and pipe latencies left out)."""
    from biasedmin.coverage import _lp_solve

    marks: list = []
    result = _lp_solve.Job.result

    def timed(self):  # every Job collected: the parent's clock and its reaped children's before and after
        marks.append((time.process_time(), _children_seconds()))
        out = result(self)
        marks.append((time.process_time(), _children_seconds()))
        return out

    print("| map | kept | T / greedy | wall [s] | parent: before LP, tours, tail [s] | LP child [s] | "
          "integer step child [s] | critical path [s] | budget [s] | load |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    _lp_solve.Job.result = timed
    try:
        for name, grid, start in _maps(names):
            tg = _measure(grid, start, B.greedy_bfs(grid, start))["time_s"]
            for _ in range(reps):
                marks.clear()
                load = Path("/proc/loadavg").read_text().split()[0]
                p0, w0 = (time.process_time(), _children_seconds()), time.perf_counter()
                plan = bm.cover(grid, start, lp_round=100_000)
                wall, p1 = time.perf_counter() - w0, (time.process_time(), _children_seconds())
                m = _measure(grid, start, plan.path)
                if len(marks) < 4:  # no integer step (LP rounding gated off): nothing to split up
                    print(f"| {name} | {plan.metrics['planner']} | {m['time_s'] / tg:.4f} | {wall:.2f} | "
                          f"{p1[0] - p0[0]:.2f} (no integer step) | | | | | {load} |", flush=True)
                    continue
                before, lp = marks[0][0] - p0[0], marks[1][1] - marks[0][1]
                tours, step = marks[-2][0] - marks[1][0], marks[-1][1] - marks[-2][1]
                tail = p1[0] - marks[-1][0]
                crit = max(before, lp) + max(tours, step) + tail
                n = m["n_reachable"]
                print(f"| {name} | {plan.metrics['planner']} | {m['time_s'] / tg:.4f} | {wall:.2f} | {before:.2f}, "
                      f"{tours:.2f}, {tail:.2f} | {lp:.2f} | {step:.2f} | {crit:.2f} | {1 + n / 1e4:.2f} | {load} |",
                      flush=True)
    finally:
        _lp_solve.Job.result = result


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="arena, small-room and room grid only")
    ap.add_argument("--maps", default="", help="semicolon-separated name prefixes instead")
    ap.add_argument("--nodes", type=int, default=None, help="branch-and-bound nodes per piece of the re-solve")
    ap.add_argument("--end-cost", type=float, default=None, help="T [s] per extra walk end (lp_round_walk)")
    ap.add_argument("--planner", action="store_true", help="time bm.cover with lp_round off / default / on")
    ap.add_argument("--reps", type=int, default=1, help="runs of each plan (--planner, --split, --path)")
    ap.add_argument("--split", action="store_true", help="the integer step alone, its split on and off")
    ap.add_argument("--path", action="store_true", help="bm.cover's stages and its quiet-host critical path")
    a = ap.parse_args(argv)
    names = a.maps.split(";") if a.maps else (QUICK if a.quick else MAPS)
    print(f"# {time.strftime('%H:%M:%S')} load {Path('/proc/loadavg').read_text().split()[:3]}")
    if a.planner or a.split or a.path:
        bm.cover(bm.datasets.open_rectangle(3, 3), (0, 0))  # the kernels loaded before the first timing
        (planner_table if a.planner else split_table if a.split else path_table)(names, a.reps)
        print(f"# {time.strftime('%H:%M:%S')} load {Path('/proc/loadavg').read_text().split()[:3]}")
        return
    print("| map | \\|R\\| | integral share | pieces (exch / joins) | LP / greedy | merged / greedy | plan | "
          "T / greedy | moves | turns | overlap | process time [s] |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for name, grid, start in _maps(names):
        tg = _measure(grid, start, B.greedy_bfs(grid, start))["time_s"]
        rows = []
        t0 = time.process_time()
        try:
            w = lp_round_walk(grid, start, polish=True, end_cost=a.end_cost,
                              **({} if a.nodes is None else {"nodes": a.nodes}))
        except bm.errors.ConvergenceError as e:  # HiGHS found no integer point within the limits: a result too
            print(f"| {name} | {grid.n_free} | - | - | - | - | {e} ({time.process_time() - t0:.1f} s) | | | | | |")
            continue
        rows.append(("LP rounded, merged, passes", w.path, time.process_time() - t0 + w.child_seconds))
        print(f"# {name}: integer re-solve {w.milp_status}; T / greedy: LP {w.t_lp / tg:.4f}, integer cover "
              f"{w.t_int / tg:.4f} (its walks apart), merged {w.t_merged / tg:.4f}, polished {w.t / tg:.4f}; "
              f"process time {w.seconds}, child {w.child_seconds:.2f} s", flush=True)
        t0, k0 = time.process_time(), _children_seconds()
        plan = bm.cover(grid, start)
        rows.append((f"kept: {plan.metrics['planner']}", plan.path,
                     time.process_time() - t0 + _children_seconds() - k0))
        for k, (label, path, dt) in enumerate(rows):
            m = _measure(grid, start, path)
            if k == 0:
                assert abs(m["time_s"] - w.t) <= 1e-6 * w.t, (m["time_s"], w.t)
                head = (f"| {name} | {m['n_reachable']} | {w.integral_share:.3f} | {w.n_pieces} ({w.exchanges} / "
                        f"{w.detours}) | {w.t_lp / tg:.3f} | {w.t_merged / tg:.4f} |")
            else:
                head = "| | | | | | |"
            print(f"{head} {label} | {m['time_s'] / tg:.4f} | {m['moves']} | {m['turns']} | "
                  f"{100 * m['overlap']:.2f} % | {dt:.2f} |", flush=True)
    print(f"# {time.strftime('%H:%M:%S')} load {Path('/proc/loadavg').read_text().split()[:3]}")


if __name__ == "__main__":
    main()
