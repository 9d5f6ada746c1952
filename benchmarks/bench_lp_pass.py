"""The big offices' windowed LP (``lp_axes`` tiles, ``CoverageConfig``'s lp_window + lp_margin) solved in one
process with session 17's model pass (the LP handed to HiGHS as a ``highspy.HighsLp``, field by field) and with
session 18's array pass (``_lp_solve._pass_model``), alternating, ``--reps`` times each: process time per run (one
OpenBLAS thread, no fork: what one LP child does), the ratio of the least times, whether the shares are equal bit
for bit, the load average. ``--windows`` instead times other (side, margin) tilings with the array pass, with their
HiGHS iterations (the LP's work, independent of the load). Run::

    PYTHONPATH=src python benchmarks/bench_lp_pass.py [--big 210000] [--smallest 20000] [--reps 3]
        [--windows 60+6 80+4 60+4]
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_coverage as B  # noqa: E402
import bench_lp_big as BB  # noqa: E402
import numpy as np  # noqa: E402

from biasedmin.coverage import CoverageConfig, lp_axes  # noqa: E402
from biasedmin.coverage import _lp_solve as S  # noqa: E402
from biasedmin.coverage.metrics import PlanTime  # noqa: E402


def _shares(reach, s_flat, window, iterations: list) -> tuple[np.ndarray, float]:
    """The windowed LP's E-W shares and its process time [s]; each LP's HiGHS iterations appended to ``iterations``."""
    obj = PlanTime(reach.shape[1], 0.3, 0.3, 0.52)
    move, quarter = obj.resolution / obj.speed, (math.pi / 2) / obj.turn_rate
    real = S._highs

    def counted(*a, **k):
        res = real(*a, **k)
        iterations.append(res.nit)
        return res
    S._highs = counted
    try:
        p0 = time.process_time()
        share = lp_axes._window_share(reach, s_flat, move, quarter, window, lp_axes.WINDOW_SOLVER)
        return share, time.process_time() - p0
    finally:
        S._highs = real


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--big", type=int, default=210_000, help="the offices of up to this many cells")
    ap.add_argument("--smallest", type=int, default=20_000, help="skip the maps of fewer cells")
    ap.add_argument("--reps", type=int, default=3, help="runs per pass (alternating)")
    ap.add_argument("--windows", nargs="*", default=None, help="side+margin tilings to time (array pass)")
    args = ap.parse_args()
    S._IN_CHILD = True  # every LP in this process, as in an LP child
    S._one_blas_thread()
    cfg = CoverageConfig()
    default = (int(cfg.lp_window), int(cfg.lp_margin))
    if args.windows is None:
        print(f"window {default}")
        print("| office | cells | session 17 pass s | array pass s | ratio (least) | shares equal | load |")
        print("|---|---|---|---|---|---|---|")
    else:
        print("| office | cells | window | grown-tile cells | process s | HiGHS iterations | load |")
        print("|---|---|---|---|---|---|---|")
    new = S._pass_model
    for name, _, grid, start in B.big_maps(args.big):
        reach = B.reachable(grid.free, start)
        n, s_flat = int(reach.sum()), start[0] * reach.shape[1] + start[1]
        if not name.startswith("office") or n < args.smallest:
            continue
        if args.windows is not None:
            for w in args.windows:
                window = tuple(int(v) for v in w.split("+"))
                its: list = []
                times = [_shares(reach, s_flat, window, its)[1] for _ in range(args.reps)]
                grown = sum(t[2] for t in lp_axes.window_tiles(reach, window))
                print(f"| {name} | {n} | {w} | {grown} | {' / '.join(f'{t:.2f}' for t in times)} | "
                      f"{sum(its) // args.reps} | {os.getloadavg()[0]:.2f} |", flush=True)
            continue
        res: dict = {"s17": [], "arrays": []}
        shares = {}
        try:
            for _ in range(args.reps):
                for key, fn in (("s17", BB._pass_model_17), ("arrays", new)):
                    S._pass_model = fn
                    shares[key], dt = _shares(reach, s_flat, default, [])
                    res[key].append(dt)
        finally:
            S._pass_model = new
        same = np.array_equal(shares["s17"], shares["arrays"], equal_nan=True)
        print(f"| {name} | {n} | {' / '.join(f'{v:.2f}' for v in res['s17'])} | "
              f"{' / '.join(f'{v:.2f}' for v in res['arrays'])} | {min(res['arrays']) / min(res['s17']):.3f} | "
              f"{same} | {os.getloadavg()[0]:.2f} |", flush=True)


if __name__ == "__main__":
    main()
