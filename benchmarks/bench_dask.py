"""Dask backend against one process (numba), issue 23's targets: 2 workers <= 3x one process.

    PYTHONPATH=src python -m benchmarks.bench_dask            # open 4096^2, maze 8192^2, city 16384^2
    PYTHONPATH=src python -m benchmarks.bench_dask --quick    # the same maps at 1/4 the side (minutes)
    PYTHONPATH=src python -m benchmarks.bench_dask --huge     # also 32768^2 (10^9 cells) from Zarr,
                                                              # 2 workers limited to 4 GB, float32

Maps: an open grid with the goal in a corner; ``bm.datasets.maze(n, n)``; the MovingAI city map
Berlin_0_256 tiled to n x n (``np.tile``; /work/shared/data). One process = ``GridMap(free)`` plus
``bm.solve`` (the legal moves are part of both sides: the Dask tiles compute theirs). Dask = the same
``bm.solve(..., backend="dask")`` on a warmed-up LocalCluster of 1 or 2 single-threaded worker processes
(default tiles: one strip per worker). Every Dask answer is asserted equal (bit for bit) to one process
before any time is printed. "Simulated W workers": the tiles of W strips solved in this process round by
round, each round costing its busiest worker's task time plus the scheduling overhead per round measured
on the 2-worker cluster. The load average is printed with every number. Writes results/dask.json.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
import time
import warnings
from pathlib import Path

import numpy as np

import biasedmin as bm
from biasedmin.engines.dask import parts as P
from biasedmin.engines.dask.layout import _GridLayout
from biasedmin.errors import ScaleOutWarning

OUT = Path(__file__).resolve().parent / "results"
DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data" / "movingai"
ZARR_DIR = Path(os.environ.get("BM_BENCH_ZARR", "/tmp/biasedmin_bench_cache/zarr"))


def load() -> str:
    return "load " + " ".join(f"{v:.2f}" for v in os.getloadavg())


def city(n: int) -> np.ndarray:
    lines = (DATA / "Berlin_0_256.map").read_text().splitlines()
    h = int(lines[1].split()[1])
    base = np.array([[ch in ".GS" for ch in row[:h]] for row in lines[4:4 + h]], dtype=bool)
    return np.tile(base, (-(-n // h), -(-n // h)))[:n, :n].copy()


def maps(quick: bool):
    """The maps, one at a time (built when their turn comes: the 8192^2 maze takes a while)."""
    k = 4 if quick else 1
    yield "open", np.ones((4096 // k, 4096 // k), bool)
    yield "maze", np.asarray(bm.datasets.maze(8192 // k, 8192 // k).free)
    if (DATA / "Berlin_0_256.map").exists():
        yield "city", city(16384 // k)


def one_process(free: np.ndarray, goal) -> tuple[float, np.ndarray]:
    t = time.perf_counter()
    d = bm.solve(bm.GridMap(free), goal).distances
    return time.perf_counter() - t, d


def cluster(n_workers: int, memory_limit: str | None = None):
    import distributed

    kw = {"memory_limit": memory_limit} if memory_limit else {}
    c = distributed.LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=True,
                                 dashboard_address=None, **kw)
    cl = distributed.Client(c)
    bm.solve(bm.GridMap(np.ones((64, 64), bool)), (0, 0), backend="dask",
             backend_options={"client": cl, "chunks": 32}).close()   # workers load the kernels
    return c, cl


def close(c, cl) -> None:
    """Client first, then its cluster; the workers' lost connections that closing logs (CommClosedError
    tracebacks after the last row) are silenced: they are the shutdown, not a result."""
    import logging

    for name in ("distributed", "tornado", "asyncio"):
        logging.getLogger(name).setLevel(logging.CRITICAL)
    cl.close()
    c.close()


def dask_run(client, free, goal, ref) -> dict:
    t = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ScaleOutWarning)
        f = bm.solve(bm.GridMap(free), goal, backend="dask", backend_options={"client": client})
    seconds = time.perf_counter() - t
    d = f.gather()
    assert np.array_equal(d, ref), "dask answer differs from one process"
    info = f.info
    f.close()
    return {"seconds": seconds, "rounds": info["rounds"], "parts": info["parts"],
            "task_seconds": float(sum(info["task_seconds_per_round"])),
            "overhead_seconds": info["overhead_seconds"], "overhead_per_round": info["overhead_seconds_mean"],
            "bytes_moved": info["bytes_moved"], "estimate_s": info["estimate"]["seconds"], "load": load()}


def simulated(free, goal, workers: int, overhead_per_round: float, overlap=None) -> dict:
    """The rounds of ``workers`` strips in this process: per round the busiest strip's task time."""
    rows = -(-free.shape[0] // workers)
    lay = _GridLayout(free.shape, (rows, free.shape[1]), lambda a, b, c, d: free[a:b, c:d].copy(),
                      np.array([goal]), 8, False, 1.0, overlap)
    static, state, bnd, setup = {}, {}, {}, {}
    active, total, r = set(lay.leader_parts()), 0.0, 0
    while active:
        secs = []
        for p in sorted(active):
            if p not in static:
                t = time.perf_counter()
                static[p] = P.grid_tile_static(*lay.static_task(p)[1:])
                setup[p] = time.perf_counter() - t
            state[p] = P.relax(state.get(p), static[p], [bnd[q] for q in lay.sources(p) if q in bnd])
            secs.append(state[p].seconds + setup.pop(p, 0.0))
        nxt = set()
        for p in active:
            bnd[p] = P.boundary(state[p], p)
            nxt.update(bnd[p].changed)
        total += max(secs) + overhead_per_round
        active, r = nxt, r + 1
    return {"workers": workers, "seconds": total, "rounds": r, "load": load()}


def rounds_figure(n: int = 2048) -> dict:
    """Rounds vs overlap for W strips of ``bm.datasets.maze(n, n)`` and the open grid (in-process rounds,
    the same tiles and kernel as the cluster's); plotted to results/dask_rounds_vs_overlap.png."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    overlaps = [0, 4, 16, 64, 256]
    out: dict = {}
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6), sharey=True)
    for ax, (name, free) in zip(axes, [("maze", np.asarray(bm.datasets.maze(n, n).free)),
                                       ("open", np.ones((n, n), bool))], strict=True):
        goal = tuple(int(v) for v in np.argwhere(free)[0])
        for w in (2, 4, 8):
            r = [simulated(free, goal, w, 0.0, o)["rounds"] for o in overlaps]
            out[f"{name}-{w}"] = r
            ax.plot(overlaps, r, "o-", label=f"{w} strips")
        ax.set_xscale("symlog", linthresh=4)
        ax.set_xticks(overlaps, [str(o) for o in overlaps])
        ax.xaxis.set_minor_locator(matplotlib.ticker.NullLocator())
        ax.set_yscale("log")
        ax.set_xlabel("overlap (cells beyond each tile border)")
        ax.set_title(f"{name} {n}$^2$, goal in a corner")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("rounds (halo exchanges)")
    axes[0].legend()
    fig.tight_layout()
    OUT.mkdir(parents=True, exist_ok=True)
    fig.savefig(OUT / "dask_rounds_vs_overlap.png", dpi=120)
    return {"overlaps": overlaps, **out}


def huge(n: int = 32768) -> dict:
    """10^9 cells from Zarr on 2 workers limited to 4 GB each, float32, results to a Zarr out=."""
    import zarr

    from biasedmin.engines.dask.engine import solve_grid

    ZARR_DIR.mkdir(parents=True, exist_ok=True)
    src, dst = ZARR_DIR / f"city_{n}.zarr", ZARR_DIR / f"dist_{n}.zarr"
    tile = 4096
    if not src.exists():
        z = zarr.create_array(store=str(src), shape=(n, n), chunks=(tile, tile), dtype=bool)
        for a in range(0, n, tile):
            z[a:a + tile] = city(n)[a:a + tile] if n <= 16384 else np.tile(city(tile), (1, n // tile))
    shutil.rmtree(dst, ignore_errors=True)
    free = zarr.open_array(str(src), mode="r")
    out = zarr.create_array(store=str(dst), shape=(n, n), chunks=(tile, tile), dtype="f4")
    import dask

    # the tile states are the data: spill only near the limit (the default spills from 60 %)
    dask.config.set({"distributed.worker.memory.target": False, "distributed.worker.memory.spill": 0.9,
                     "distributed.worker.memory.pause": 0.95})
    c, cl = cluster(2, "4GB")
    try:
        cl.run(_start_sampler)
        t = time.perf_counter()
        f = solve_grid(free, [(0, 0)], client=cl, out=out, dtype="float32", overlap=0)   # open city: no gain
        seconds = time.perf_counter() - t
        peak = sorted(cl.run(_stop_sampler).values())
        info = dict(f.info)
        f.close()
    finally:
        close(c, cl)
    print(f"huge: dask 2 workers (4 GB each) {seconds:.1f} s, {info['rounds']} rounds, peak RSS {peak} "
          f"[{load()}]", flush=True)
    res = {"cells": n * n, "seconds": seconds, "rounds": info["rounds"], "peak_rss_per_worker": peak,
           "overhead_seconds": info["overhead_seconds"], "load": load()}
    # one process (no limit), float32: compare a sample of cells
    t = time.perf_counter()
    g = bm.GridMap(np.asarray(free[:]))
    ref = bm.solve(g, (0, 0), method="event", dtype="float32")
    res["one_process_seconds"] = time.perf_counter() - t
    if True:
        rng = np.random.default_rng(0)
        rr, cc = rng.integers(0, n, 2000), rng.integers(0, n, 2000)
        z = zarr.open_array(str(dst), mode="r")
        got = np.array([z[a, b] for a, b in zip(rr.tolist(), cc.tolist(), strict=True)])
        want = ref.distances[rr, cc]
        assert np.array_equal(got, want), "huge: sample differs from one process"
        res["sample_checked"] = 2000
    return res


def _start_sampler(dask_worker=None) -> None:
    import threading

    import psutil

    w = dask_worker
    w._bmc_peak = psutil.Process().memory_info().rss
    w._bmc_stop = threading.Event()

    def loop() -> None:
        proc = psutil.Process()
        while not w._bmc_stop.wait(0.05):
            w._bmc_peak = max(w._bmc_peak, proc.memory_info().rss)

    threading.Thread(target=loop, daemon=True).start()


def _stop_sampler(dask_worker=None) -> int:
    dask_worker._bmc_stop.set()
    return int(dask_worker._bmc_peak)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="maps at 1/4 the side (a run of minutes)")
    ap.add_argument("--huge", action="store_true", help="also the 32768^2 Zarr run (needs ~12 GB free)")
    ap.add_argument("--simulate", type=int, nargs="*", default=[4, 8], help="simulated worker counts")
    ap.add_argument("--figure", action="store_true", help="only the rounds-vs-overlap figure (no cluster)")
    ap.add_argument("--huge-only", action="store_true", help="only the 32768^2 Zarr run")
    args = ap.parse_args()
    if args.figure:
        print(json.dumps(rounds_figure(1024 if args.quick else 2048)))
        return
    import cloudpickle

    cloudpickle.register_pickle_by_value(sys.modules[__name__])   # workers need not import benchmarks/
    results: dict = {"maps": {}}
    if args.huge_only:
        print("huge:", json.dumps(huge()), flush=True)
        return
    clusters = {w: cluster(w) for w in (1, 2)}
    try:
        for name, free in maps(args.quick):
            goal = tuple(int(v) for v in np.argwhere(free)[0])
            one_process(np.ones((64, 64), bool), (0, 0))   # kernels loaded
            t1, ref = one_process(free, goal)
            row = {"shape": list(free.shape), "one_process": {"seconds": t1, "load": load()}}
            for w, (_, cl) in clusters.items():
                row[f"dask{w}"] = dask_run(cl, free, goal, ref)
            t1b, _ = one_process(free, goal)   # again after the Dask runs: the load changes
            row["one_process"]["seconds_again"] = t1b
            base = min(t1, t1b)
            for w in (1, 2):
                d = row[f"dask{w}"]
                print(f"{name} {free.shape[0]}x{free.shape[1]}: one process {base:.2f} s; dask {w} worker(s) "
                      f"{d['seconds']:.2f} s = {d['seconds'] / base:.2f}x, {d['rounds']} rounds, scheduling "
                      f"{d['overhead_seconds']:.2f} s ({1e3 * d['overhead_per_round']:.1f} ms/round), "
                      f"estimate {d['estimate_s']:.1f} s [{d['load']}]", flush=True)
            per_round = row["dask2"]["overhead_per_round"]
            row["simulated"] = [simulated(free, goal, w, per_round) for w in args.simulate]
            for s in row["simulated"]:
                print(f"{name}: simulated {s['workers']} workers {s['seconds']:.2f} s = "
                      f"{s['seconds'] / base:.2f}x, {s['rounds']} rounds [{s['load']}]", flush=True)
            results["maps"][name] = row
    finally:
        for c, cl in clusters.values():
            close(c, cl)
    if args.huge:
        results["huge"] = huge()
        print("huge:", json.dumps(results["huge"]), flush=True)
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / ("dask_quick.json" if args.quick else "dask.json")).write_text(json.dumps(results, indent=1))


if __name__ == "__main__":
    main()
