"""Event-kernel micro-benchmarks: the grid kernel's relaxation modes per map, against scikit-image and scipy,
its scaling on large grids, the CSR kernel against scipy, and the memory latencies that explain the scaling.

Run from the repository root: ``PYTHONPATH=src:. python benchmarks/bench_kernels.py [--quick] [--only ...]``.
Every variant runs interleaved with the others in random order in one process (the machine is shared), and
the times are medians (``--repeat``, default 9; ``--min`` for minima). All variants must agree bit for bit
before a time is printed.
"""

from __future__ import annotations

import argparse
import os
import random
import sys
import time
from pathlib import Path

import numba as nb
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import biasedmin as bm  # noqa: E402
from benchmarks import _maps  # noqa: E402
from benchmarks.run import SCALING_FAMILIES as SCALING  # noqa: E402
from benchmarks.run import _pick_leader as _leader  # noqa: E402
from biasedmin.engines.numba import grid_event as F  # noqa: E402

MODES = {"branchy": F.MODE_BRANCHY, "branch-free": F.MODE_BRANCH_FREE, "corridor": F.MODE_CORRIDOR,
         "buckets": F.MODE_BUCKETS}


STAT = np.median  # --min switches to minima (the machine is shared: the least disturbed round)


def _interleaved(fns: dict, repeat: int, check=None) -> dict[str, float]:
    """Median (or minimum) seconds per function; each round runs all of them once, in a fresh random order."""
    times: dict[str, list[float]] = {k: [] for k in fns}
    ref = None
    for r in range(repeat + 1):  # round 0 warms up and is dropped
        items = list(fns.items())
        random.shuffle(items)
        for k, fn in items:
            t = time.perf_counter()
            out = fn()
            dt = time.perf_counter() - t
            if check is not None and out is not None:
                if ref is None:
                    ref = out
                else:
                    check(k, ref, out)
            if r:
                times[k].append(dt)
    return {k: float(STAT(v)) for k, v in times.items()}


def _same(k, ref, out):
    assert np.array_equal(ref, out), f"{k} disagrees"


def _grid(name: str) -> bm.GridMap:
    """A MovingAI map by name, or one of benchmarks.run's generated P1 grids (same seeds)."""
    if name.startswith("open"):
        return bm.GridMap(_maps.open_grid(int(name[4:])))
    if name.startswith("random") and name.endswith("-20"):
        return bm.GridMap(_maps.random_grid(int(name[6:-3]), 0.2, seed=2))
    if name.startswith("maze") and name[4:].isdigit():
        return bm.GridMap(_maps.perfect_maze((int(name[4:]) - 1) // 2, seed=1))
    return _maps.read_movingai(_maps.DATA / "movingai" / f"{name}.map")


def _kernel(grid: bm.GridMap, flat: int, mode: int, ahead: int | None = None):
    """One run of a grid kernel from one leader: the two-queue kernel in ``mode``, or the bucket kernel.
    ``ahead``: the two-queue kernel's prefetch distance (default: the engine's choice for this size)."""
    rows, cols = grid.shape
    if ahead is None:
        ahead = F.queue_ahead(mode, rows * cols)
    mv = grid.moves.ravel()
    c = grid.step_costs
    lead = np.array([flat], np.uint32)
    cap = 1 << max(12, int(4 * (rows + cols) + 2).bit_length())

    def run():
        x = np.full(rows * cols, np.inf)
        x[flat] = 0.0
        if mode == F.MODE_BUCKETS:
            upd = F.grid_buckets(x, lead, mv, cols, c[0], c[4], np.empty((F.N_BUCKETS + 1) * cap, np.uint32))
        else:
            upd = F.grid_event(x, lead, mv, cols, c[0], c[4], np.empty(cap, np.uint32), np.empty(cap, np.uint32),
                               mode, ahead)
        assert upd >= 0
        return x

    return run


def _previous_mode(mv: np.ndarray) -> int:
    """The dispatch before the bucket kernel (commit 14ab4c3): the two-queue kernel in the mode it picked."""
    if mv.shape[0] > 1 << 21:
        return F.MODE_BRANCHY
    free = max(1, int(np.count_nonzero(mv)))
    if np.count_nonzero(mv & 240) < 0.3 * free:
        return F.MODE_CORRIDOR
    return F.MODE_BRANCH_FREE if np.count_nonzero(mv == 255) < 0.25 * free else F.MODE_BRANCHY


def _load() -> str:
    return f"load average {os.getloadavg()[0]:.2f}"


def grid_table(names: list[str], repeat: int, skimage: bool = True) -> None:
    print("| map | free cells | auto mode | solve ms | solve ns/cell | " + " | ".join(f"{m} ns/cell" for m in MODES)
          + " | skimage ms | x skimage | previous mode | x skimage, previous dispatch |")
    print("|---|---|---|---|---|" + "---|" * len(MODES) + "---|---|---|---|")
    for name in names:
        grid = _grid(name)
        grid.moves  # noqa: B018  (the model is in memory)
        dest = _leader(grid, 0)
        flat = dest[0] * grid.shape[1] + dest[1]
        fns = {"solve": lambda g=grid, d=dest: bm.solve(g, [d]).distances.ravel()}
        for m, code in MODES.items():
            fns[m] = _kernel(grid, flat, code)
        prev = _previous_mode(grid.moves.ravel())
        fns["previous"] = _kernel(grid, flat, prev, 0)
        t = _interleaved(fns, repeat, _same)
        t_sk = None
        if skimage:
            from skimage.graph import MCP_Geometric

            costs = np.where(grid.free, 1.0, np.inf)
            # it cuts corners and charges mean cell costs: its time only is compared
            def mcp(c=costs, d=dest):
                return MCP_Geometric(c, fully_connected=True).find_costs([d])

            t_sk = _interleaved({"skimage": mcp, "solve": fns["solve"]}, repeat)
        nf = grid.n_free
        name_of = {v: k for k, v in MODES.items()}
        auto = name_of[F.grid_mode(grid.moves.ravel())]
        sk = prev_sk = " "
        if t_sk:
            sk = f"{t_sk['skimage'] * 1e3:.1f} | {t_sk['skimage'] / t_sk['solve']:.1f}"
            # solve time with the previous kernel in place of the current one (derived, same rounds)
            prev_sk = f"{t_sk['skimage'] / (t_sk['solve'] + t['previous'] - t[auto]):.1f}"
        print(f"| {name} | {nf} | {auto} | {t['solve'] * 1e3:.2f} | {t['solve'] / nf * 1e9:.1f} | "
              + " | ".join(f"{t[m] / nf * 1e9:.1f}" for m in MODES) + f" | {sk} | {name_of[prev]} | {prev_sk} |",
              flush=True)
    print(_load())


def scaling(sides: list[int], repeat: int) -> None:
    """Per family and size: bm.solve, the kernel it dispatches to and the previous dispatch, interleaved."""
    print("| family | variant | " + " | ".join(f"{s}^2 ns/cell" for s in sides) + " | ms | log-log slope |")
    print("|---|---|" + "---|" * len(sides) + "---|---|")
    for fam, make in SCALING.items():
        ns, ts = [], {"solve": [], "kernel": [], "previous kernel": []}
        modes = {"kernel": [], "previous kernel": []}
        for side in sides:
            grid = bm.GridMap(make(side))
            mv = grid.moves.ravel()
            dest = _leader(grid, 1)
            flat = dest[0] * grid.shape[1] + dest[1]
            auto, prev = F.grid_mode(mv), _previous_mode(mv)
            fns = {"solve": lambda g=grid, d=dest: bm.solve(g, [d]).distances.ravel(),
                   "kernel": _kernel(grid, flat, auto)}
            if prev != auto or F.queue_ahead(auto, grid.shape[0] * grid.shape[1]):
                fns["previous kernel"] = _kernel(grid, flat, prev, 0)
            t = _interleaved(fns, max(3, repeat // max(1, side // 512)), _same)
            t.setdefault("previous kernel", t["kernel"])
            ns.append(grid.n_free)
            for k in ts:
                ts[k].append(t[k])
            name_of = {v: k for k, v in MODES.items()}
            modes["kernel"].append(name_of[auto])
            modes["previous kernel"].append(name_of[prev])
        for k, v in ts.items():
            slope = float(np.polyfit(np.log(ns), np.log(v), 1)[0])
            label = k if k == "solve" else f"{k} ({', '.join(modes[k])})"
            print(f"| {fam} | {label} | " + " | ".join(f"{t / n * 1e9:.1f}" for t, n in zip(v, ns, strict=True))
                  + " | " + " / ".join(f"{t * 1e3:.3g}" for t in v) + f" | {slope:.3f} |", flush=True)
    print(_load())


def csr_table(repeat: int) -> None:
    from scipy.sparse.csgraph import dijkstra

    print("| graph | nodes | edges | solve ms | scipy prebuilt ms | x scipy |")
    print("|---|---|---|---|---|---|")
    for name, g in [("road1e5", _maps.road_like(100_000, seed=4)), ("rgg1e5", _maps.random_geometric(100_000, seed=3))]:
        a = g.to_scipy()

        def close(k, ref, out):
            np.testing.assert_allclose(out, ref, rtol=1e-12, err_msg=k)

        t = _interleaved({"solve": lambda g=g: bm.solve(g, 0).distances,
                          "scipy": lambda a=a: dijkstra(a, directed=False, indices=0, min_only=True)}, repeat, close)
        print(f"| {name} | {g.n_nodes} | {g.n_edges} | {t['solve'] * 1e3:.1f} | {t['scipy'] * 1e3:.1f} | "
              f"{t['scipy'] / t['solve']:.2f} |", flush=True)


@nb.njit(cache=True)
def _chase(nxt, steps):
    p = 0
    for _ in range(steps):
        p = nxt[p]
    return p


def latency() -> None:
    """Dependent loads over a working set of random cache lines: where the L2 and the usable L3 end."""
    rng = np.random.default_rng(0)
    print("| working set MB | ns per dependent load |")
    print("|---|---|")
    for mb in (0.25, 0.5, 1, 2, 4, 8, 32, 256):
        lines = int(mb * 2**20) // 64
        order = rng.permutation(lines) * 8
        nxt = np.zeros(lines * 8, np.int64)
        nxt[order] = np.roll(order, -1)
        _chase(nxt, 10_000)
        t = time.perf_counter()
        _chase(nxt, 2_000_000)
        print(f"| {mb} | {(time.perf_counter() - t) / 2e6 * 1e9:.1f} |", flush=True)


MAPS = ["random512-40-0", "random512-10-0", "maze512-4-0", "maze512-1-0", "maze512-32-0", "Berlin_0_256", "arena",
        "arena2", "maze1024", "open1024", "random1024-20"]


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer maps and sizes up to 2048^2")
    ap.add_argument("--only", default="grids,scaling,csr,latency")
    ap.add_argument("--repeat", type=int, default=9)
    ap.add_argument("--maps", default=None, help="comma-separated map names (default: a fixed set)")
    ap.add_argument("--min", action="store_true", help="minima of the rounds instead of medians")
    a = ap.parse_args(argv)
    global STAT
    STAT = np.min if a.min else np.median
    only = set(a.only.split(","))
    if "grids" in only:
        grid_table(a.maps.split(",") if a.maps else (MAPS[:4] if a.quick else MAPS), a.repeat)
    if "scaling" in only:
        scaling([256, 512, 1024, 2048] if a.quick else [512, 1024, 2048, 4096], a.repeat)
    if "csr" in only:
        csr_table(a.repeat)
    if "latency" in only:
        latency()


if __name__ == "__main__":
    main()
