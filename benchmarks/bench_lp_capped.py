"""Issue 18's overlap cap on the TurtleBot3 map (session 20, helper tb320): the default plan against
:func:`biasedmin.coverage.lp_capped.capped_walk` (LP rounding with a move priced above its time), T / greedy's T,
overlap, moves, wall time, the parent's and the children's process time, the load average; then every trial of
the capped walk (move price, end cost, polish price, T, overlap). Run::

    PYTHONPATH=src:benchmarks python benchmarks/bench_lp_capped.py [--cap 0.05] [--only turtlebot3]
"""

from __future__ import annotations

import argparse
import os
import resource
import time

import bench_coverage as bc

import biasedmin as bm
from biasedmin.coverage.lp_capped import capped_walk


def _children() -> float:
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def _timed(fn, *args, **kwargs):
    t0, c0, k0 = time.perf_counter(), time.process_time(), _children()
    out = fn(*args, **kwargs)
    return out, time.perf_counter() - t0, time.process_time() - c0, _children() - k0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--cap", type=float, default=0.05)
    ap.add_argument("--only", default="turtlebot3")
    args = ap.parse_args()
    for name, _, g, s, _ in bc.maps():
        if args.only not in name:
            continue
        gr = bc.greedy_bfs(g, s)
        t_greedy = bm.coverage_metrics(g, gr, reachable=bc.reachable(g.free, s))["time_s"]
        p, wall, cpu, kids = _timed(bm.cover, g, s)
        m = p.metrics
        print(f"{name}: {m['n_reachable']} cells, greedy T {t_greedy:.2f} s")
        print(f"  default      T {m['time_s']:.2f} s ({m['time_s'] / t_greedy:.4f}) overlap {100 * m['overlap']:.2f} % "
              f"moves {len(p.path) - 1} wall {wall:.2f} parent {cpu:.2f} children {kids:.2f} s "
              f"load {os.getloadavg()[0]:.1f} ({m['planner']})", flush=True)
        w, wall, cpu, kids = _timed(capped_walk, g, s, args.cap)
        mc = bm.coverage_metrics(g, [tuple(c) for c in w.path.tolist()], reachable=bc.reachable(g.free, s))
        print(f"  capped walk  T {mc['time_s']:.2f} s ({mc['time_s'] / t_greedy:.4f}) "
              f"overlap {100 * mc['overlap']:.2f} % moves {len(w.path) - 1} within {100 * args.cap:.0f} %: {w.meets} "
              f"wall {wall:.1f} parent {cpu:.1f} "
              f"children {kids:.1f} s load {os.getloadavg()[0]:.1f}")
        for price, ec, pp, t, ovl in w.trials:
            print(f"    price {price:4.2f} end cost {ec!s:5s} polish {pp!s:5s} T {t:9.2f} overlap {100 * ovl:6.2f} %")


if __name__ == "__main__":
    main()
