"""Cost-map grids (issue 21 item 6): the weighted event kernel against scikit-image and scipy, in one run.

Run from the repository root: ``python -m benchmarks.bench_costs [--quick] [--repeat N]``.

Maps: random costs uniform in [1, 10] with 20 % obstacles (inf), one source in the middle, 8-connected with
corner cutting (scikit-image's ``fully_connected=True`` moves), 1024^2 and 4096^2 cells (``--quick``: 512^2
and 1024^2). Peers, each timed as a user calls it:

* ``biasedmin``: ``bm.solve(GridMap(costs=...), src)`` on a built grid ("solve"), and with the grid's
  construction from the cost array included ("build+solve", the scope of the targets); "build" alone is
  ``GridMap(free, costs=...)`` (one compiled pass: checks, padding, ``min_weight``);
* ``MCP_Geometric(costs, fully_connected=True).find_costs([src])`` (construction included);
* scipy: the CSR matrix of the same moves built from the cost array with numpy, then ``dijkstra``;
* the kernels on the same padded arrays: the unrolled 2-D one ("2-D", what the engine picks here), the
  generic n-D one with buckets and with the heap.

Answers are asserted equal (rtol 1e-12, same reachable set) before any time is printed. Then unit-cost
grids (no ``costs``): ``bm.solve`` on an open and a random 20 % obstacle grid, for comparison with
``python -m benchmarks.compare --base main --only grids`` (their code path is unchanged: one type test).
numba compile time is kept out (one untimed warm-up call). ``--clock cpu`` times by ``time.process_time``
(this process's CPU time): steadier than the wall clock on a machine other processes load.
"""

from __future__ import annotations

import argparse
import math
import os
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra

import biasedmin as bm
from biasedmin.engines.numba import grid_weighted as W

DIRS = np.array([(-1, 0), (0, 1), (1, 0), (0, -1), (-1, 1), (1, 1), (1, -1), (-1, -1)])


CLOCK = {"wall": time.perf_counter, "cpu": time.process_time}
_clock = time.perf_counter


def _best(fn: Callable[[], Any], repeat: int) -> tuple[float, Any]:
    times, out = [], None
    for _ in range(repeat):
        t = _clock()
        out = fn()
        times.append(_clock() - t)
    return float(np.min(times)), out


def _agree(a: np.ndarray, b: np.ndarray, what: str) -> None:
    fa, fb = np.isfinite(a), np.isfinite(b)
    assert np.array_equal(fa, fb), f"{what}: reachable sets differ"
    assert np.allclose(a[fa], b[fb], rtol=1e-12, atol=0), f"{what}: distances differ"


def random_costs(n: int, seed: int = 0) -> tuple[np.ndarray, tuple[int, int]]:
    rng = np.random.default_rng(seed)
    costs = rng.uniform(1.0, 10.0, (n, n))
    costs[rng.random((n, n)) < 0.2] = np.inf
    src = (n // 2, n // 2)
    costs[src] = 1.0
    return costs, src


def scipy_csr(costs: np.ndarray) -> sp.csr_array:
    """The 8-connected, corner-cutting moves of ``costs`` as a CSR matrix (MCP_Geometric's weights)."""
    rows, cols = costs.shape
    n = rows * cols
    idx = np.arange(n).reshape(rows, cols)
    us, vs, ws = [], [], []
    for dr, dc in DIRS:
        r0, r1 = max(0, -dr), rows - max(0, dr)
        c0, c1 = max(0, -dc), cols - max(0, dc)
        a = costs[r0:r1, c0:c1]
        b = costs[r0 + dr:r1 + dr, c0 + dc:c1 + dc]
        ok = np.isfinite(a) & np.isfinite(b)
        us.append(idx[r0:r1, c0:c1][ok])
        vs.append(idx[r0 + dr:r1 + dr, c0 + dc:c1 + dc][ok])
        ws.append(math.hypot(dr, dc) * (0.5 * (a[ok] + b[ok])))
    return sp.csr_array((np.concatenate(ws), (np.concatenate(us), np.concatenate(vs))), shape=(n, n))


def cost_case(n: int, repeat: int, skimage_repeat: int) -> dict:
    """One map size: every peer timed, answers asserted equal first."""
    from skimage.graph import MCP_Geometric

    costs, src = random_costs(n)
    flat_src = src[0] * n + src[1]
    free = np.ones(costs.shape, bool)

    def build():
        return bm.GridMap(free, connectivity=8, corner_cutting=True, costs=costs)

    grid = build()
    bm.solve(grid, src)  # warm-up
    t_grid, _ = _best(build, repeat)
    t_solve, ours = _best(lambda: bm.solve(grid, src).distances, repeat)
    t_build, _ = _best(lambda: bm.solve(build(), src).distances, repeat)
    t_mcp, mcp = _best(lambda: MCP_Geometric(np.where(np.isfinite(costs), costs, -1.0),
                                             fully_connected=True).find_costs([src])[0], skimage_repeat)
    t_sp, ref = _best(lambda: dijkstra(scipy_csr(costs), directed=True, indices=flat_src), skimage_repeat)
    _agree(ours.ravel(), ref, f"{n}^2 scipy")
    _agree(ours, np.where(np.isfinite(costs), mcp, np.inf), f"{n}^2 skimage")
    # the two queues of the kernel on the same padded arrays
    cost_p, offs, steps, goffs, ng = W.grid_layout(grid)
    seeds = np.array([flat_src])
    ahead = W.row_offsets(grid.shape)
    nb = W.n_buckets(grid.min_weight, float(steps.max()) * float(np.max(costs[np.isfinite(costs)])))
    t_2d, x2 = _best(lambda: W.solve_2d(cost_p, grid.shape, seeds, steps, True, False, grid.min_weight, nb)[0], repeat)
    t_bk, xb = _best(lambda: W.solve_padded(cost_p, grid.shape, seeds, offs, steps, goffs, ng, grid.min_weight,
                                            ahead)[0], repeat)
    t_hp, xh = _best(lambda: W.solve_padded(cost_p, grid.shape, seeds, offs, steps, goffs, ng, 0.0)[0], repeat)
    assert np.array_equal(xb, xh) and np.array_equal(xb, ours) and np.array_equal(x2, ours), f"{n}^2: kernels differ"
    return {"case": f"random costs {n}^2", "build": t_grid, "solve": t_solve, "build+solve": t_build,
            "skimage": t_mcp, "scipy": t_sp, "2-D": t_2d, "buckets": t_bk, "heap": t_hp, "cells": n * n}


def unit_case(free: np.ndarray, repeat: int) -> float:
    n = free.shape[0]
    free[n // 2, n // 2] = True
    grid = bm.GridMap(free, connectivity=8)
    bm.solve(grid, (n // 2, n // 2))
    return _best(lambda: bm.solve(grid, (n // 2, n // 2)), repeat)[0]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="512^2 and 1024^2 instead of 1024^2 and 4096^2")
    ap.add_argument("--repeat", type=int, default=5, help="runs per measurement of biasedmin (the minimum is kept)")
    ap.add_argument("--clock", choices=sorted(CLOCK), default="wall",
                    help="wall: time.perf_counter; cpu: time.process_time (steadier on a loaded machine)")
    args = ap.parse_args(argv)
    global _clock
    _clock = CLOCK[args.clock]
    sizes = [512, 1024] if args.quick else [1024, 4096]
    print(f"load average {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} {os.getloadavg()[2]:.2f}; "
          f"{os.cpu_count()} cores", flush=True)
    rows = [cost_case(n, args.repeat, 1 if n >= 4096 else 2) for n in sizes]
    print(f"\ncost maps (answers equal to skimage and scipy, rtol 1e-12; times in s by the {args.clock} clock, "
          "best of runs)")
    print(f"{'case':22} {'build':>7} {'solve':>7} {'build+sv':>8} {'skimage':>8} {'scipy':>8} {'x skimage':>9} "
          f"{'x scipy':>8} {'2-D':>7} {'buckets':>8} {'heap':>7} {'ns/cell':>8}")
    for r in rows:
        print(f"{r['case']:22} {r['build']:7.4f} {r['solve']:7.4f} {r['build+solve']:8.4f} {r['skimage']:8.3f} "
              f"{r['scipy']:8.3f} {r['skimage'] / r['build+solve']:9.1f} {r['scipy'] / r['build+solve']:8.1f} "
              f"{r['2-D']:7.4f} {r['buckets']:8.4f} {r['heap']:7.4f} {1e9 * r['solve'] / r['cells']:8.1f}")
    print("(x skimage, x scipy: their time over biasedmin's build+solve; 2-D, buckets, heap: the kernels alone, "
          "with their state array and its unpadding)")
    print("\nunit-cost grids (compare with: python -m benchmarks.compare --base main --only grids)")
    n = sizes[0]
    for name, free in (("open", np.ones((n, n), bool)), ("random20", np.random.default_rng(1).random((n, n)) >= 0.2)):
        print(f"{'unit ' + name + ' ' + str(n) + '^2':22} {unit_case(free, args.repeat):8.3f}")
    print(f"\nload average {os.getloadavg()[0]:.2f} {os.getloadavg()[1]:.2f} {os.getloadavg()[2]:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
