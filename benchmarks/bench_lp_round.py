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


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="arena, small-room and room grid only")
    ap.add_argument("--maps", default="", help="semicolon-separated name prefixes instead")
    ap.add_argument("--nodes", type=int, default=None, help="branch-and-bound nodes per piece of the re-solve")
    ap.add_argument("--end-cost", type=float, default=None, help="T [s] per extra walk end (lp_round_walk)")
    ap.add_argument("--planner", action="store_true", help="time bm.cover with lp_round off / default / on")
    ap.add_argument("--reps", type=int, default=1, help="runs of each plan (--planner)")
    a = ap.parse_args(argv)
    names = a.maps.split(";") if a.maps else (QUICK if a.quick else MAPS)
    print(f"# {time.strftime('%H:%M:%S')} load {Path('/proc/loadavg').read_text().split()[:3]}")
    if a.planner:
        bm.cover(bm.datasets.open_rectangle(3, 3), (0, 0))  # the kernels loaded before the first timing
        planner_table(names, a.reps)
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
