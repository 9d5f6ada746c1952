"""The small maps' wait for the LP lanes' child (session 19, helper idle19): wall time of the default plan, two
source trees alternated in the same minutes.

Each round runs every map twice in a fresh process per tree (the second plan timed: the kernels it needs
loaded), the trees in turn (their order reversed every other round), so that both see the same load. Per map and
tree: the median wall time [s], the parent's process time, the children's (the LP child's, reaped by the end of
each plan), the load average, and the path's md5 (equal across the trees: the plans must be the same). Run::

    python benchmarks/bench_lp_idle.py --trees /work/main /work/wt-idle19 [--rounds 4] [--mid]

(``--mid`` adds the 25k office, the 24k hall and arena2; each tree is run with its own ``src`` first on the path
and its own ``.numba_cache``.)
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent


def _maps(mid: bool) -> list:
    """The quick maps of bench_coverage (the 8 of its quick table), the MovingAI arena, and with ``mid`` the 25k
    office, the 24k hall and arena2 (hashplans.py's maps): (name, grid, start)."""
    import bench_coverage as bc

    out = [(n, g, s) for n, k, g, s, lb in bc.maps(quick=True)]
    big = bc.big_maps(25_000)
    out += [(n, g, s) for n, k, g, s in big if n == "MovingAI arena.map"]
    if mid:
        out += [(n, g, s) for n, k, g, s in big if ("office" in n or "hall" in n or "arena2" in n) and g.n_free > 20000]
    return out


def _worker(mid: bool) -> None:
    """One pass over the maps in this process: a JSON line per map."""
    import numpy as np

    import biasedmin as bm

    for name, g, s in _maps(mid):
        bm.cover(g, s)  # warm: the kernels this map needs loaded; the second plan is timed
        t0, c0, ch0 = time.perf_counter(), time.process_time(), os.times()
        p = bm.cover(g, s)
        wall, cpu, ch1 = time.perf_counter() - t0, time.process_time() - c0, os.times()
        kids = ch1.children_user + ch1.children_system - ch0.children_user - ch0.children_system
        md5 = hashlib.md5(np.asarray(p.path, dtype=np.int64).tobytes()).hexdigest()[:12]
        print(json.dumps({"map": name, "n": p.metrics["n_reachable"], "wall": wall, "cpu": cpu, "kids": kids,
                          "load": os.getloadavg()[0], "md5": md5, "T": p.metrics["time_s"]}), flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--trees", nargs="+", default=[], help="source trees (each with src/ and .numba_cache)")
    ap.add_argument("--rounds", type=int, default=4)
    ap.add_argument("--mid", action="store_true", help="also the 25k office, the 24k hall and arena2")
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.worker:
        _worker(args.mid)
        return
    if not args.trees:
        ap.error("--trees: at least one source tree")
    rows: dict = {}
    for r in range(args.rounds):
        for tree in args.trees if r % 2 == 0 else args.trees[::-1]:  # ABBA: neither tree always first
            env = dict(os.environ, PYTHONPATH=f"{tree}/src:{HERE}", NUMBA_CACHE_DIR=f"{tree}/.numba_cache",
                       MPLBACKEND="Agg")
            cmd = [sys.executable, str(Path(__file__).resolve()), "--worker"] + (["--mid"] if args.mid else [])
            out = subprocess.run(cmd, env=env, capture_output=True, text=True, check=True).stdout
            for line in out.splitlines():
                d = json.loads(line)
                rows.setdefault(d["map"], {}).setdefault(tree, []).append(d)
        print(f"round {r + 1} of {args.rounds} done, load {os.getloadavg()[0]:.1f}", file=sys.stderr, flush=True)
    a, b = args.trees[0], args.trees[-1]
    print(f"| map | cells | budget | {a} wall (range) / parent / children | {b} the same | ratio | load | same md5 |")
    print("|---|---|---|---|---|---|---|---|")
    for name, per in rows.items():
        med = {t: {k: statistics.median(d[k] for d in per[t]) for k in ("wall", "cpu", "kids", "load")}
               for t in per}
        same = len({d["md5"] for t in per for d in per[t]}) == 1
        n = per[a][0]["n"]
        cells = [f"{med[t]['wall']:.2f} ({min(d['wall'] for d in per[t]):.2f}-{max(d['wall'] for d in per[t]):.2f})"
                 f" / {med[t]['cpu']:.2f} / {med[t]['kids']:.2f}" for t in (a, b)]
        load = statistics.median(d["load"] for t in per for d in per[t])
        print(f"| {name} | {n} | {1 + n / 1e4:.2f} | {cells[0]} | {cells[1]} | "
              f"{med[a]['wall'] / med[b]['wall']:.2f} | {load:.1f} | {'yes' if same else 'NO'} |")


if __name__ == "__main__":
    main()
