"""The big maps' parent work after the LP (issue 18, session 18): per office of ``bench_coverage.big_maps(N)``
(``--smallest``: of at least that many cells) the default plan, its path md5 and T, the whole plan's wall and
parent process time, and P2, the parent's work after :meth:`CoveragePlanner._lp_collect` (the local rank tour,
the region tour, LP rounding, the starts, the passes, the plan measured: wall and process time of those methods,
summed), with the threads that share :func:`._tour_kernels._near_entries`' rows set to 1 and to 2 in turn
(``--reps`` pairs), and the ratio of the medians (1 thread / 2 threads). The plan must be the same (md5): the
threads share independent searches. Process time counts every thread of the process, so the threads' gain
shows in the wall times alone, and only where the second core is idle. Run::

    PYTHONPATH=src python benchmarks/bench_post_lp.py [--big 50000] [--smallest 20000] [--reps 2]
"""

from __future__ import annotations

import argparse
import hashlib
import os
import statistics
import sys
import time
from collections.abc import Callable
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_coverage as B  # noqa: E402
import numpy as np  # noqa: E402

import biasedmin as bm  # noqa: E402
from biasedmin.coverage import _tour_kernels as RT  # noqa: E402
from biasedmin.coverage.planner import CoveragePlanner  # noqa: E402

# the methods _plan calls after the LP's axes are collected (P2); each runs once per plan (the paper's
# sub-planner's calls of _passes and _finish return at once)
_AFTER_LP = ("_local_tour", "_region_tour", "_lp_round", "_starts", "_start_plan", "_passes", "_finish")
_spent = {"wall": 0.0, "cpu": 0.0}


def _timed(f: Callable) -> Callable:
    def run(*args: object, **kwargs: object) -> object:
        w, c = time.perf_counter(), time.process_time()
        try:
            return f(*args, **kwargs)
        finally:
            _spent["wall"] += time.perf_counter() - w
            _spent["cpu"] += time.process_time() - c
    return run


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--big", type=int, default=50_000)
    ap.add_argument("--smallest", type=int, default=20_000)
    ap.add_argument("--reps", type=int, default=2)
    a = ap.parse_args()
    for name in _AFTER_LP:
        setattr(CoveragePlanner, name, _timed(getattr(CoveragePlanner, name)))
    maps = [(n, g, s) for n, _, g, s in B.big_maps(a.big) if "office" in n and g.n_free >= a.smallest]
    bm.cover(bm.datasets.open_rectangle(3, 3), (0, 0))  # the kernels loaded
    for name, g, s in maps:
        runs: dict[int, list] = {1: [], 2: []}
        for i in range(2 * a.reps):
            RT._NEAR_THREADS = 1 + i % 2
            _spent.update(wall=0.0, cpu=0.0)
            w, c = time.perf_counter(), time.process_time()
            p = bm.cover(g, s)
            wall, cpu = time.perf_counter() - w, time.process_time() - c
            md5 = hashlib.md5(np.asarray(p.path, dtype=np.int64).tobytes()).hexdigest()[:12]
            runs[RT._NEAR_THREADS].append((_spent["wall"], _spent["cpu"], wall))
            print(f"{name} n={p.metrics['n_reachable']} threads={RT._NEAR_THREADS} {md5} T={p.metrics['time_s']:.2f} "
                  f"wall={wall:.2f} parent_cpu={cpu:.2f} P2_wall={_spent['wall']:.2f} P2_cpu={_spent['cpu']:.2f} "
                  f"load={os.getloadavg()[0]:.2f}", flush=True)
        med = {t: [statistics.median(x[k] for x in v) for k in range(3)] for t, v in runs.items()}
        print(f"{name}: median P2 wall 1 / 2 threads {med[1][0]:.2f} / {med[2][0]:.2f} s "
              f"(ratio {med[1][0] / med[2][0]:.2f}), P2 cpu {med[1][1]:.2f} / {med[2][1]:.2f}, "
              f"plan wall {med[1][2]:.2f} / {med[2][2]:.2f}", flush=True)


if __name__ == "__main__":
    main()
