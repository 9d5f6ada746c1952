"""The plain labellings made ahead on the small maps (session 19, helper idle19): the same process, the modes in
turn per plan, so that every mode sees the same load: none (as before session 19) and the parent's in its wait for
the LP child (``planner.LP_WAIT_AHEAD``; the child's after its LP, session 19's third mode, was removed in session
20: it did not pay). Per map and mode the
median wall [s], the parent's and the children's process time, and in brackets those of the rank-tour step alone
(``_rank_tour``: the LP's collection and the search, the part the modes change), the load average; the paths
equal across modes (asserted). Run::

    PYTHONPATH=src:benchmarks python benchmarks/bench_lp_ahead.py [--reps 5] [--only SUBSTR]
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import bench_coverage as bc

import biasedmin as bm
from biasedmin.coverage import planner as pl

MODES = {"none": False, "parent": True}
TOURS: list = []  # this plan's rank-tour step (the LP's collection and the search): wall, process time [s]


def _tours_timed(fn):
    def wrapper(*a, **k):
        t0, c0 = time.perf_counter(), time.process_time()
        try:
            return fn(*a, **k)
        finally:
            TOURS.append((time.perf_counter() - t0, time.process_time() - c0))
    return wrapper


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--reps", type=int, default=5)
    ap.add_argument("--only", default="")
    args = ap.parse_args()
    pl.CoveragePlanner._rank_tour = _tours_timed(pl.CoveragePlanner._rank_tour)
    maps = [(n, g, s) for n, k, g, s, lb in bc.maps(quick=True)]
    maps += [(n, g, s) for n, k, g, s in bc.big_maps(5000) if n == "MovingAI arena.map"]
    print("| map | cells | " + " | ".join(f"{m}: wall / parent / children (rank tours: wall / parent)" for m in MODES)
          + " | load |")
    print("|---" * (len(MODES) + 3) + "|")
    for name, g, s in maps:
        if args.only not in name or g.n_free > 5000:
            continue
        bm.cover(g, s)  # warm
        runs: dict = {m: [] for m in MODES}
        paths, loads = set(), []
        names = list(MODES)
        for rep in range(args.reps):
            for mode in names[rep % 2:] + names[: rep % 2]:  # the order rotated: each mode first in turn
                pl.LP_WAIT_AHEAD = MODES[mode]
                TOURS.clear()
                t0, c0, ch0 = time.perf_counter(), time.process_time(), os.times()
                p = bm.cover(g, s)
                ch1 = os.times()
                runs[mode].append((time.perf_counter() - t0, time.process_time() - c0,
                                   ch1.children_user + ch1.children_system - ch0.children_user - ch0.children_system,
                                   *TOURS[0]))
                paths.add(tuple(p.path))
                loads.append(os.getloadavg()[0])
        pl.LP_WAIT_AHEAD = True
        assert len(paths) == 1, f"{name}: the modes' paths differ"
        cells = [" / ".join(f"{statistics.median(r[i] for r in runs[m]):.3f}" for i in range(3))
                 + " (" + " / ".join(f"{statistics.median(r[i] for r in runs[m]):.3f}" for i in (3, 4)) + ")"
                 for m in MODES]
        print(f"| {name} | {p.metrics['n_reachable']} | " + " | ".join(cells)
              + f" | {min(loads):.1f}-{max(loads):.1f} |", flush=True)


if __name__ == "__main__":
    main()
