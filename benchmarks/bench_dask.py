"""Dask backend vs the single-process numba engine on large grids (maze and open), and rounds vs tile size.

    PYTHONPATH=src python -m benchmarks.bench_dask                 # 4096^2 runs, tile sweep, 16384^2 runs
    PYTHONPATH=src python -m benchmarks.bench_dask --sizes 4096    # skip the 16384^2 runs

Cluster: LocalCluster of 2 single-threaded worker processes (one per core of the benchmark machine); each
measured Dask run starts from restarted workers that have loaded the numba kernels (warm-up solve), so the
peak RSS per worker belongs to that run. Every Dask result is checked: against the numba engine where it
fits in memory, else against the closed-form octile distance (open grid) and by tracing the farthest cell's
path (maze). Writes ``benchmarks/results/dask.json`` and ``benchmarks/results/dask_rounds_vs_tile.png``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import time
from pathlib import Path

import numpy as np

import biasedmin as bm

from ._mazes import maze_grid

OUT = Path(__file__).resolve().parent / "results"
ZARR_DIR = Path("/tmp/biasedmin_bench_cache/zarr")


def load() -> str:
    return "load average " + " ".join(f"{v:.2f}" for v in os.getloadavg())


def grid_for(kind: str, size: int) -> tuple[np.ndarray, tuple[int, int]]:
    if kind == "open":
        return np.ones((size, size), dtype=bool), (0, 0)
    width = max(1, size // 4096)            # 16384^2: the 4096^2 maze scaled up (corridors 4 wide)
    return maze_grid(size, width=width, seed=0), (width, width)


def _start_sampler(dask_worker=None) -> None:
    """In a worker: sample this process's RSS every 20 ms (ru_maxrss is useless here: it survives exec)."""
    import threading

    import psutil

    w = dask_worker
    w._bmc_peak = psutil.Process().memory_info().rss
    w._bmc_stop = threading.Event()

    def loop() -> None:
        proc = psutil.Process()
        while not w._bmc_stop.wait(0.02):
            w._bmc_peak = max(w._bmc_peak, proc.memory_info().rss)

    threading.Thread(target=loop, daemon=True).start()


def _stop_sampler(dask_worker=None) -> int:
    dask_worker._bmc_stop.set()
    return int(dask_worker._bmc_peak)


def worker_peak_rss(client) -> dict:
    return client.run(_stop_sampler)


class Cluster:
    """A fresh LocalCluster of 2 single-threaded worker processes, warmed up (numba kernels loaded)."""

    def __enter__(self):
        import distributed

        self.cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                                dashboard_address=":0")
        self.client = distributed.Client(self.cluster)
        f = bm.solve(bm.GridMap(np.ones((64, 64), bool)), (0, 0), backend="dask",
                     backend_options={"client": self.client, "chunks": 32})
        f.close()
        return self.client

    def __exit__(self, *exc) -> None:
        self.client.close()
        self.cluster.close()


def octile(shape: tuple[int, int], r: np.ndarray, c: np.ndarray) -> np.ndarray:
    a, b = np.maximum(r, c), np.minimum(r, c)
    return a + (math.sqrt(2) - 1) * b


def farthest(field) -> tuple[int, int]:
    import dask.array as da

    d = field.distances
    m = da.where(da.isfinite(d), d, -1.0)
    return tuple(int(v) for v in np.unravel_index(int(m.argmax().compute()), d.shape))


def crossings(path: list, field) -> int:
    rb = np.cumsum((0,) + field._layout.row_chunks)
    cb = np.cumsum((0,) + field._layout.col_chunks)
    p = np.asarray(path)
    ta = np.searchsorted(rb, p[:, 0], side="right")
    tb = np.searchsorted(cb, p[:, 1], side="right")
    return int(np.count_nonzero((np.diff(ta) != 0) | (np.diff(tb) != 0)))


def run_numba(free: np.ndarray, dest) -> tuple[float, np.ndarray]:
    grid = bm.GridMap(free)
    t = time.perf_counter()
    ref = bm.solve(grid, dest)
    return time.perf_counter() - t, ref.distances


def run_dask(client, free, dest, tile: int, zarr_input: bool = False) -> dict:
    from biasedmin.engines.dask.engine import solve_grid

    client.run(_start_sampler)
    if zarr_input:
        import zarr

        path = ZARR_DIR / f"map_{free.shape[0]}.zarr"
        shutil.rmtree(path, ignore_errors=True)
        z = zarr.create_array(store=str(path), shape=free.shape, chunks=(tile, tile), dtype=bool)
        z[:] = free
        t = time.perf_counter()
        field = solve_grid(z, [dest], client=client, chunks=tile)
    else:
        grid = bm.GridMap(free)
        t = time.perf_counter()
        field = bm.solve(grid, dest, backend="dask", backend_options={"client": client, "chunks": tile})
    seconds = time.perf_counter() - t
    info = field.info
    rss = worker_peak_rss(client)
    held = field.memory_per_worker()
    res = {"tile": tile, "seconds": seconds, "rounds": field.rounds, "bytes_moved": info["bytes_moved"],
           "tile_solves": int(sum(info["active_parts_per_round"])), "updates": int(sum(info["updates_per_round"])),
           "task_seconds": float(sum(info["task_seconds_per_round"])), "peak_rss_per_worker": sorted(rss.values()),
           "part_bytes_per_worker": sorted(held.values()), "n_tiles": list(info["n_tiles"])}
    return res, field


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", type=int, nargs="+", default=[4096, 16384])
    ap.add_argument("--tiles", type=int, nargs="+", default=[256, 512, 1024, 2048])
    ap.add_argument("--tile", type=int, default=1024, help="tile of the headline 4096^2 comparison")
    ap.add_argument("--name", default="dask", help="results/NAME.json and results/NAME_rounds_vs_tile.png")
    args = ap.parse_args()

    import sys

    import cloudpickle

    cloudpickle.register_pickle_by_value(sys.modules[__name__])   # workers need not import benchmarks/
    OUT.mkdir(parents=True, exist_ok=True)
    t = time.perf_counter()
    bm.solve(bm.GridMap(np.ones((64, 64), bool)), (0, 0))
    compile_s = time.perf_counter() - t
    results: dict = {"machine": f"{os.cpu_count()} cores, shared with other jobs", "numba_first_call_s": compile_s,
                     "runs": [], "sweep": []}
    print(f"numba first call (compile or cache load) {compile_s:.2f} s; {load()}")
    for size in [s for s in args.sizes if s <= 4096]:
        for kind in ("maze", "open"):
            free, dest = grid_for(kind, size)
            t_nb, ref = run_numba(free, dest)
            t_nb2, _ = run_numba(free, dest)
            t_nb = min(t_nb, t_nb2)
            for tile in sorted(set(args.tiles) | {args.tile}):
                with Cluster() as client:
                    res, field, d, path = run_checked(client, free, dest, tile, ref)
                res.update(size=size, kind=kind, numba_seconds=t_nb, ratio=res["seconds"] / t_nb, load=load())
                results["sweep"].append(res)
                if tile == args.tile:
                    results["runs"].append(res)
                print(f"{kind:5s} {size}^2 tile {tile:5d}: dask {res['seconds']:7.2f} s  numba {t_nb:6.2f} s  "
                      f"ratio {res['ratio']:5.2f}  rounds {res['rounds']:4d}  "
                      f"crossings {res['longest_path_tile_crossings']:4d}  moved {res['bytes_moved'] / 1e6:7.2f} MB  "
                      f"peak RSS/worker {[round(v / 2**20) for v in res['peak_rss_per_worker']]} MiB  "
                      f"err {res['max_rel_err']:.1e}  [{res['load']}]", flush=True)
            del ref, free
    for size in [s for s in args.sizes if s > 4096]:
        for kind in ("maze", "open"):
            free, dest = grid_for(kind, size)
            tile = 2048
            with Cluster() as client:
                res = run_big(client, free, dest, tile, kind, size)
            del free
            results["runs"].append(res)
            print(f"{kind:5s} {size}^2 tile {tile:5d}: dask {res['seconds']:7.2f} s  (numba single process not run: "
                  f"its event kernel needs ~{16 * 4 * size * size / 2**30:.0f} GiB of heap)  rounds {res['rounds']}  "
                  f"crossings {res['longest_path_tile_crossings']}  moved {res['bytes_moved'] / 1e6:.2f} MB  peak "
                  f"RSS/worker {[round(v / 2**20) for v in res['peak_rss_per_worker']]} MiB  "
                  f"err {res.get('max_rel_err', float('nan')):.1e}  [{res['load']}]", flush=True)
    (OUT / f"{args.name}.json").write_text(json.dumps(results, indent=1))
    plot(results, OUT / f"{args.name}_rounds_vs_tile.png")
    print(f"wrote {OUT / (args.name + '.json')} and {OUT / (args.name + '_rounds_vs_tile.png')}")


def run_checked(client, free, dest, tile, ref):
    res, field = run_dask(client, free, dest, tile)
    d = field.gather()
    fin = np.isfinite(ref)
    res["max_rel_err"] = float(np.max(np.abs(d[fin] - ref[fin]) / np.maximum(ref[fin], 1)))
    res["same_reachable"] = bool(np.array_equal(np.isfinite(d), fin))
    far = tuple(int(v) for v in np.unravel_index(int(np.argmax(np.where(fin, ref, -1))), ref.shape))
    path = field.path(far)
    res["longest_path_cells"] = len(path)
    res["longest_path_tile_crossings"] = crossings(path, field)
    res["path_length_rel_err"] = abs(field.path_length(path) - ref[far]) / ref[far]
    field.close()
    return res, field, d, path


def run_big(client, free, dest, tile, kind, size):
    res, field = run_dask(client, free, dest, tile, zarr_input=True)
    if kind == "open":
        rng = np.random.default_rng(0)
        r, c = rng.integers(0, size, 2000), rng.integers(0, size, 2000)
        vals = field.distances.vindex[r, c].compute()
        res["max_rel_err"] = float(np.max(np.abs(vals - octile((size, size), r, c)) / np.maximum(vals, 1)))
    far = farthest(field)
    path = field.path(far)
    res["longest_path_cells"] = len(path)
    res["longest_path_tile_crossings"] = crossings(path, field)
    res["path_length_rel_err"] = abs(field.path_length(path) - field.distance(far)) / field.distance(far)
    res.update(size=size, kind=kind, numba_seconds=None, ratio=None, load=load(), input="zarr")
    field.close()
    return res


def plot(results: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.2))
    for kind, colour in (("maze", "tab:red"), ("open", "tab:blue")):
        rows = sorted({r["tile"]: r for r in results["sweep"] if r["kind"] == kind}.values(), key=lambda r: r["tile"])
        if not rows:
            continue
        tiles = [r["tile"] for r in rows]
        ax1.plot(tiles, [r["rounds"] for r in rows], "o-", color=colour, label=f"{kind}: global rounds")
        ax1.plot(tiles, [r["longest_path_tile_crossings"] for r in rows], "s--", color=colour, alpha=0.6,
                 label=f"{kind}: tile crossings of the longest shortest path")
        ax2.plot(tiles, [r["ratio"] for r in rows], "o-", color=colour, label=kind)
    for ax in (ax1, ax2):
        ax.set_xscale("log", base=2)
        ax.set_xlabel("tile side (cells)")
        ax.grid(alpha=0.3)
    ax1.set_yscale("log")
    ax1.set_ylabel("count")
    ax1.set_title("4096 x 4096 grid: rounds vs tile size")
    ax1.legend(fontsize=8)
    ax2.axhline(3.0, color="grey", ls=":", label="target 3x")
    ax2.set_ylabel("Dask time / single-process numba time")
    ax2.set_title("2 worker processes (shared 2-core machine)")
    ax2.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


if __name__ == "__main__":
    main()
