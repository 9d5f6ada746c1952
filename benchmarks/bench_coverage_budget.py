"""Planning time of ``bm.cover`` (the default policy) against the issue's budget, 1 s + 1 s per 10k reachable
cells, on the small maps, with another checkout's code alternated map by map at the same load.

    PYTHONPATH=src python benchmarks/bench_coverage_budget.py [--quick] [--base /work/wt-main12ref]

Each map is planned in a fresh process of each tree (its own ``src`` and ``.numba_cache``): one warm call,
then the best of 3 (wall clock, and the CPU time of that call). The estimated time T of both trees is
printed beside it (the same where the planner kept the same plan). Without ``--base`` only this tree runs.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
QUICK = ["open rectangle 40x60", "small-room floor plan 60x80 seed 0", "room grid 5x6 of 5x5, seed 0",
         "corridor tree 20x20 spacing 2", "corridor tree 10x10 spacing 4",
         "dense floor plan (6-cell rooms, 1-cell doors)", "timing_fit floor plan 60x80",
         "room grid 5x6 of 5x5, seed 16", "walled test maps (20)"]
MORE = ["small-room floor plan 60x80 seed 1", "room grid 5x6 of 5x5, seed 1", "room grid 5x6 of 5x5, seed 12",
        "small-room floor plan 60x80 seed 8", "dense floor plan seed 5"]


def _maps(name: str) -> list:
    """(grid, start) of a map name: bench_coverage's maps and held-out maps, timing_fit's 60x80 plan, the
    first 20 walled test maps of seed 1 (one entry, summed)."""
    if str(ROOT) not in sys.path:
        sys.path.insert(0, str(ROOT))
    import biasedmin as bm
    from benchmarks import bench_coverage as B

    if name == "walled test maps (20)":  # the tests' own random walled maps, timed
        if str(ROOT / "tests") not in sys.path:
            sys.path.insert(0, str(ROOT / "tests"))
        from test_coverage_ranks import _walled_maps

        return [(bm.GridMap(f, connectivity=4), s) for f, s in _walled_maps(1, 20)]
    if name == "timing_fit floor plan 60x80":
        g = bm.datasets.floor_plan(60, 80, seed=0, min_room=12, door=3)
        return [(g, B.first_free(g))]
    known = {n: (g, s) for n, _, g, s, _ in B.maps()}
    known.update({n: (g, s) for n, _, g, s in B.heldout_maps()})
    return [known[name]]


def measure(names: list[str]) -> dict:
    """Best-of-3 wall and CPU seconds and T per map name (this process's code)."""
    import biasedmin as bm

    bm.cover(bm.datasets.open_rectangle(3, 3), (0, 0))
    out = {}
    for name in names:
        cases = _maps(name)
        for g, s in cases:
            bm.cover(g, s)
        best = None
        for _ in range(3):
            c0, t0 = time.process_time(), time.perf_counter()
            ts = [bm.cover(g, s).metrics["time_s"] for g, s in cases]
            wall, cpu = time.perf_counter() - t0, time.process_time() - c0
            if best is None or wall < best[0]:
                best = (wall, cpu, sum(ts))
        cells = sum(int(g.n_free) for g, _ in cases)
        out[name] = (*best, len(cases) + cells / 10_000)  # the budget: 1 s per map + 1 s per 10k cells
    return out


def _run(tree: Path, names: list[str]) -> dict:
    env = dict(os.environ, PYTHONPATH=f"{tree}/src:{ROOT}", NUMBA_CACHE_DIR=f"{tree}/.numba_cache",
               MPLBACKEND="Agg")
    r = subprocess.run([sys.executable, str(Path(__file__).resolve()), "--child", json.dumps(names)], cwd=tree,
                       env=env, capture_output=True, text=True, check=True)
    return json.loads(r.stdout.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--base", type=Path, default=None, help="another checkout (e.g. main's) to alternate with")
    ap.add_argument("--child", default=None, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child is not None:
        print(json.dumps(measure(json.loads(args.child))))
        return
    print(f"load average at start: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    print("| map | budget [s] | base [s] (cpu) | this [s] (cpu) | this / budget | T base -> this |")
    print("|---|---|---|---|---|---|")
    for name in QUICK + ([] if args.quick else MORE):
        old = _run(args.base, [name])[name] if args.base else None
        new = _run(ROOT, [name])[name]
        base = f"{old[0]:.2f} ({old[1]:.2f})" if old else "-"
        t_old = f"{old[2]:.2f} -> " if old else ""
        print(f"| {name} | {new[3]:.2f} | {base} | {new[0]:.2f} ({new[1]:.2f}) | {new[0] / new[3]:.2f} | "
              f"{t_old}{new[2]:.2f} |", flush=True)
    print(f"load average at end: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")


if __name__ == "__main__":
    main()
