"""3-D voxel maps (issue 21 item 2): the n-D event kernel against scipy's dijkstra, and a 256^3 map solved
with its time and peak bytes per voxel.

Run from the repository root: ``python -m benchmarks.bench_voxel [--quick] [--repeat N] [--side N]``.

1. Peers, same run: ``bm.solve(GridMap(free, connectivity=c))`` (the kernel of ``engines/numba/grid_nd.py``)
   against scipy (``GridMap.graph()`` as a CSR matrix, then ``dijkstra``; the build is timed apart) on random
   voxel maps (20 % obstacles) of 64^3 (and 96^3 without ``--quick``), 6/18/26-connected. Answers are
   asserted equal (same reachable set, rtol 1e-12) before any time is printed.
2. The target: a ``--side``^3 map (default 256, 128 with ``--quick``), 26-connected, solved from one corner in a
   fresh process, so that its peak memory is its own: peak bytes per voxel by tracemalloc (numpy's
   allocations during the solve) and by the process's peak RSS (``VmHWM``, reset before the solve through
   ``/proc/self/clear_refs``; numba's own allocations, the queues, count there only). The target is 16 B.

numba compile time is kept out (one untimed warm-up call on a small map). The load average is printed
with every table: the machine may be shared.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from typing import Any

import numpy as np


def _load() -> str:
    return "load average " + " ".join(f"{v:.2f}" for v in os.getloadavg())


def _volume(side: int, seed: int, p_blocked: float = 0.2) -> np.ndarray:
    """A random voxel map built layer by layer (no side^3 float temporaries), corner (0, 0, 0) free."""
    rng = np.random.default_rng(seed)
    free = np.empty((side, side, side), dtype=bool)
    for k in range(side):
        free[k] = rng.random((side, side)) >= p_blocked
    free[0, 0, 0] = True
    return free


def _median(fn, repeat: int) -> tuple[float, Any]:
    times, out = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return float(np.median(times)), out


def peers(quick: bool, repeat: int) -> list[dict]:
    import scipy.sparse as sp
    from scipy.sparse.csgraph import dijkstra

    import biasedmin as bm

    bm.solve(bm.GridMap(np.ones((4, 4, 4), bool), connectivity=26), [(0, 0, 0)])  # warm-up
    rows = []
    for side in ([64] if quick else [64, 96]):
        free = _volume(side, seed=side)
        for conn in (6, 18, 26):
            grid = bm.GridMap(free, connectivity=conn)
            t_bm, field = _median(lambda grid=grid: bm.solve(grid, [(0, 0, 0)]), repeat)
            t = time.perf_counter()
            g = grid.graph()
            A = sp.csr_array((g.weights, g.indices, g.indptr), shape=(g.n_nodes, g.n_nodes))
            t_build = time.perf_counter() - t
            src = int(grid.node_ids[0, 0, 0])
            t_sp, d = _median(lambda A=A, src=src: dijkstra(A, indices=src), repeat)
            ref = np.full(free.shape, np.inf)
            ref[free] = d
            fin = np.isfinite(ref)
            assert np.array_equal(fin, np.isfinite(field.distances)), "reachable sets differ"
            assert np.allclose(field.distances[fin], ref[fin], rtol=1e-12, atol=0), "distances differ"
            rows.append({"map": f"{side}^3", "conn": conn, "bm_s": t_bm, "scipy_s": t_sp, "build_s": t_build,
                         "x_scipy": t_sp / t_bm, "x_scipy_build": (t_sp + t_build) / t_bm})
    return rows


def target(side: int) -> dict:
    """The big map, in this process (called in a fresh one by :func:`main`)."""
    import tracemalloc

    import biasedmin as bm

    bm.solve(bm.GridMap(np.ones((4, 4, 4), bool), connectivity=26), [(0, 0, 0)])  # warm-up (compile)
    free = _volume(side, seed=1)
    grid = bm.GridMap(free, connectivity=26)
    del free
    reset = _reset_peak_rss()
    base = _rss("VmRSS")
    tracemalloc.start()
    t = time.perf_counter()
    field = bm.solve(grid, [(0, 0, 0)])
    dt = time.perf_counter() - t
    _cur, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    hwm = _rss("VmHWM")
    n = grid.n_states
    fin = np.isfinite(field.distances)
    # a spot check against the map's own rule: the farthest voxel's path is legal and as long as its distance
    far = tuple(int(v) for v in np.unravel_index(np.argmax(np.where(fin, field.distances, -1)), grid.shape))
    path = field.path(far)
    assert field.path_length(path) == field.distance(far)
    return {"side": side, "voxels": n, "reached": int(fin.sum()), "seconds": dt, "ns_per_voxel": 1e9 * dt / n,
            "tracemalloc_B_per_voxel": peak / n,
            "rss_B_per_voxel": (hwm - base) / n if reset and hwm is not None and base is not None else None,
            "farthest": float(field.distance(far)), "path_moves": len(path) - 1}


def _rss(key: str) -> int | None:
    try:
        with open("/proc/self/status") as fh:
            for line in fh:
                if line.startswith(key + ":"):
                    return int(line.split()[1]) * 1024
    except OSError:
        return None
    return None


def _reset_peak_rss() -> bool:
    try:
        with open("/proc/self/clear_refs", "w") as fh:
            fh.write("5")  # resets VmHWM to the current RSS (Linux >= 4.0)
        return True
    except OSError:
        return False


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="64^3 peers and a 128^3 target (a minute)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--side", type=int, default=None, help="side of the target map (default 256; 128 quick)")
    ap.add_argument("--target-only", type=int, default=None, help=argparse.SUPPRESS)  # the fresh process
    args = ap.parse_args(argv)
    if args.target_only is not None:
        print(json.dumps(target(args.target_only)))
        return 0
    print(f"peers ({_load()})")
    print(f"{'map':>6} {'conn':>4} {'biasedmin s':>12} {'scipy s':>9} {'CSR build s':>12} {'x scipy':>8} "
          f"{'x scipy+build':>14}")
    for r in peers(args.quick, args.repeat):
        print(f"{r['map']:>6} {r['conn']:>4} {r['bm_s']:12.3f} {r['scipy_s']:9.3f} {r['build_s']:12.3f} "
              f"{r['x_scipy']:8.2f} {r['x_scipy_build']:14.2f}")
    side = args.side or (128 if args.quick else 256)
    out = subprocess.run([sys.executable, "-m", "benchmarks.bench_voxel", "--target-only", str(side)],
                         capture_output=True, text=True, check=True)
    r = json.loads(out.stdout.strip().splitlines()[-1])
    rss = "n/a" if r["rss_B_per_voxel"] is None else f"{r['rss_B_per_voxel']:.2f}"
    print(f"\ntarget: {side}^3 = {r['voxels']:,} voxels, 26-connected, 20 % obstacles ({_load()})")
    print(f"  solved in {r['seconds']:.2f} s ({r['ns_per_voxel']:.0f} ns a voxel), {r['reached']:,} reached; "
          f"farthest {r['farthest']:.3f} ({r['path_moves']} moves, path length == distance)")
    print(f"  peak bytes per voxel: tracemalloc {r['tracemalloc_B_per_voxel']:.2f}, RSS {rss} (target <= 16)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
