"""Validate BMC on every problem of every MovingAI scenario in ../shared/data/movingai (the full set).

For each problem: the BMC distance at the start (one exact search per problem with the goal as destination,
stopped when the start is final: ``biasedmin.maze.solve_problems`` through ``bm.solve_many``) must equal the optimal
length (1e-6 relative for the 8-decimal files, 5e-3 absolute for older ones); the path must be legal (no
obstacle, no corner cutting, unit/diagonal steps), start at the start, end at the goal, and its octile
length must equal the distance. Prints one table row per map; exits 1 if any problem fails.

    PYTHONPATH=src python benchmarks/validate_movingai.py [DATA_DIR] [--only NAME ...]
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

import biasedmin as bm
from biasedmin.maze import solve_problems

DEFAULT = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "movingai"


def legal(free: np.ndarray, path: list) -> bool:
    p = np.asarray(path, dtype=np.int64).reshape(-1, 2)
    if not free[p[:, 0], p[:, 1]].all():
        return False
    d = np.diff(p, axis=0)
    ad = np.abs(d)
    if len(d) and (ad.max(axis=1) != 1).any():
        return False
    diag = (ad[:, 0] == 1) & (ad[:, 1] == 1)
    a, dd = p[:-1][diag], d[diag]
    return bool((free[a[:, 0] + dd[:, 0], a[:, 1]] & free[a[:, 0], a[:, 1] + dd[:, 1]]).all())


def octile(path: list) -> float:
    ad = np.abs(np.diff(np.asarray(path, dtype=np.int64).reshape(-1, 2), axis=0))
    diag = int(((ad[:, 0] == 1) & (ad[:, 1] == 1)).sum())
    return (len(ad) - diag) + diag * math.sqrt(2)


def validate(map_path: Path) -> dict:
    grid = bm.io.read_movingai(map_path)
    probs = bm.io.read_scen(map_path.with_name(map_path.name + ".scen"))
    t0 = time.perf_counter()
    results = solve_problems(grid, probs)
    elapsed = time.perf_counter() - t0
    err_rel = err_abs = 0.0
    n_legal = n_ok = 0
    for p, (d, path) in zip(probs, results, strict=True):
        e = abs(d - p.optimal)
        if p.decimals >= 8:
            err_rel = max(err_rel, e / max(1.0, p.optimal))
        else:
            err_abs = max(err_abs, e)
        good_path = (bool(path) and tuple(path[0]) == p.start and tuple(path[-1]) == p.goal and legal(grid.free, path)
                     and abs(octile(path) - d) <= 1e-9 * max(1.0, d))
        n_legal += good_path
        n_ok += good_path and e <= p.tolerance
    return {"map": map_path.stem, "size": f"{grid.shape[1]}x{grid.shape[0]}", "free": grid.n_free,
            "problems": len(probs), "gen": "8-dec" if probs[0].decimals >= 8 else "old", "max_rel": err_rel,
            "max_abs": err_abs, "legal": n_legal, "ok": n_ok, "seconds": elapsed}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("data", nargs="?", type=Path, default=DEFAULT)
    ap.add_argument("--only", nargs="*", default=None, help="map names (stems) to run")
    args = ap.parse_args(argv)
    maps = sorted(p for p in args.data.glob("*.map") if p.with_name(p.name + ".scen").exists())
    if args.only:
        maps = [m for m in maps if m.stem in args.only]
    if not maps:
        print(f"no .map + .scen pairs under {args.data}", file=sys.stderr)
        return 2
    bm.solve(bm.datasets.maze(9, 9), (1, 1))  # compile outside the timings
    head = (f"{'map':<16} {'size':>8} {'free':>7} {'problems':>8} {'gen':>5} {'max rel err':>11} "
            f"{'max abs err':>11} {'legal paths':>11} {'pass':>6} {'time s':>7}")
    print(head)
    print("-" * len(head))
    total = bad = 0
    for m in maps:
        r = validate(m)
        total += r["problems"]
        bad += r["problems"] - r["ok"]
        print(f"{r['map']:<16} {r['size']:>8} {r['free']:>7} {r['problems']:>8} {r['gen']:>5} {r['max_rel']:>11.2e} "
              f"{r['max_abs']:>11.2e} {r['legal']:>11} {r['ok']:>6} {r['seconds']:>7.1f}", flush=True)
    print("-" * len(head))
    print(f"{total} problems, {total - bad} pass, {bad} fail")
    return 0 if bad == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
