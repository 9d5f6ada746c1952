"""bm.solve_many of MovingAI scenario problems: one process vs Dask workers, and vs a loop of bm.solve.

    PYTHONPATH=src python -m benchmarks.bench_batch            # 1,000 problems on 3 maps, 1 and 2 workers
    PYTHONPATH=src python -m benchmarks.bench_batch --quick    # 200 problems on maze512-4-0, 2 workers

Peers, in the same run on the same problems (sampled evenly from each ``.scen``, so short and long ones):
``loop`` (``bm.solve(grid, goal).distance(start)`` per problem: every field whole), ``one process``
(``bm.solve_many(..., backend="numba")``: sequential), and ``dask N`` (``backend="dask"`` on a LocalCluster of
N single-threaded worker processes, warmed by one small batch first so that the workers have loaded the
kernels; the timed call includes scattering the map). Every answer is asserted equal to one process's bit for
bit, and to the scenario's optimal lengths, before any time is printed. Times: best of ``--repeat``.
Target (issue 23): 2 workers >= 1.7x one process on 1,000 problems. The load average is printed with every
row: the numbers mean little on a loaded machine. Writes ``benchmarks/results/NAME.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import numpy as np

import biasedmin as bm

DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "movingai"
OUT = Path(__file__).resolve().parent / "results"
MAPS = ("maze512-4-0", "random512-10-0", "Berlin_0_256")
TARGET = 1.7


def load() -> str:
    return " ".join(f"{v:.2f}" for v in os.getloadavg())


def problems(name: str, n: int, data: Path):
    grid = bm.io.read_movingai(data / f"{name}.map")
    probs = bm.io.read_scen(data / f"{name}.map.scen")
    pick = np.linspace(0, len(probs) - 1, min(n, len(probs))).round().astype(int)
    probs = [probs[i] for i in pick]
    return grid, [p.goal for p in probs], [p.start for p in probs], probs


def best(fn, repeat: int):
    times, out = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return min(times), out


def run_map(name: str, args, clients: dict) -> dict:
    grid, goals, starts, probs = problems(name, args.problems, args.data)
    n = len(goals)
    row: dict = {"map": name, "problems": n, "cells": int(grid.n_states), "free": int(grid.n_free)}
    bm.solve_many(grid, goals[:4], sources=starts[:4])  # compiled kernels loaded
    row["load_before"] = load()
    cpu0 = time.process_time()
    t1, ref = best(lambda: bm.solve_many(grid, goals, sources=starts), args.repeat)
    row["one_process_cpu_s"] = (time.process_time() - cpu0) / args.repeat
    opt = np.array([p.optimal for p in probs])
    assert (np.abs(ref.lengths - opt) <= np.array([p.tolerance for p in probs])).all(), name
    row["one_process_s"] = t1
    row["whole_fields"] = ref.info["whole_fields"]
    row["explored_share"] = ref.info["explored"] / (n * grid.n_states)
    if not args.no_loop:
        m = min(n, args.loop)
        sub = np.linspace(0, n - 1, m).round().astype(int)  # spread like the problems: short and long ones
        t_loop, lens = best(lambda: [bm.solve(grid, goals[k]).distance(starts[k]) for k in sub], 1)
        assert np.array_equal(np.array(lens), ref.lengths[sub]), name
        row["loop_s"] = t_loop * n / m  # scaled to all the problems when --loop is below them
        row["loop_problems"] = m
    for w, client in clients.items():
        opts = {"client": client}
        bm.solve_many(grid, goals[:2 * w], sources=starts[:2 * w], backend="dask", backend_options=opts)  # warm
        tw, res = best(lambda opts=opts: bm.solve_many(grid, goals, sources=starts, backend="dask",
                                                       backend_options=opts), args.repeat)
        assert np.array_equal(res.lengths, ref.lengths), (name, w)
        row[f"dask{w}_s"] = tw
        row[f"dask{w}_scatter_s"] = res.info["scatter_seconds"]
        row[f"dask{w}_task_s"] = res.info["task_seconds"]
        # the slowest worker's CPU seconds: the time on idle cores, less the scheduling and transfers
        row[f"dask{w}_worker_cpu_max_s"] = max(res.info["worker_cpu_seconds"].values())
    row["load_after"] = load()
    return row


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="200 problems on maze512-4-0, 2 workers, 1 repeat")
    ap.add_argument("--maps", nargs="+", default=None, help=f"scenario maps (default {' '.join(MAPS)})")
    ap.add_argument("--problems", type=int, default=None, help="problems per map (default 1000)")
    ap.add_argument("--workers", type=int, nargs="+", default=None, help="Dask worker counts (default 1 2)")
    ap.add_argument("--repeat", type=int, default=None, help="runs per measurement, best kept (default 3)")
    ap.add_argument("--loop", type=int, default=200, help="problems timed for the bm.solve loop (evenly spread, "
                    "time scaled to all)")
    ap.add_argument("--no-loop", action="store_true", help="skip the bm.solve loop")
    ap.add_argument("--data", type=Path, default=DATA)
    ap.add_argument("--name", default=None, help="results/NAME.json (default batch, batch_quick)")
    args = ap.parse_args(argv)
    q = args.quick
    args.maps = args.maps or (["maze512-4-0"] if q else list(MAPS))
    args.problems = args.problems or (200 if q else 1000)
    args.workers = args.workers or ([2] if q else [1, 2])
    args.repeat = args.repeat or (1 if q else 3)
    args.name = args.name or ("batch_quick" if q else "batch")
    from distributed import Client, LocalCluster

    clusters = {w: LocalCluster(n_workers=w, threads_per_worker=1, processes=True, dashboard_address=":0")
                for w in args.workers}
    clients = {w: Client(c) for w, c in clusters.items()}
    rows = []
    try:
        print(f"{'map':16} {'problems':>8} {'loop s':>8} {'one proc s':>10} "
              + " ".join(f"{f'dask{w} s':>8} {f'x{w}':>6}" for w in args.workers) + "   load avg before | after")
        for name in args.maps:
            r = run_map(name, args, clients)
            rows.append(r)
            loop = f"{r['loop_s']:8.3f}" if "loop_s" in r else f"{'-':>8}"
            cols = " ".join(f"{r[f'dask{w}_s']:8.3f} {r['one_process_s'] / r[f'dask{w}_s']:6.2f}" for w in args.workers)
            print(f"{name:16} {r['problems']:8d} {loop} {r['one_process_s']:10.3f} {cols}   {r['load_before']} | "
                  f"{r['load_after']}", flush=True)
            cpu = ", ".join(f"{w} workers {r['one_process_cpu_s'] / r[f'dask{w}_worker_cpu_max_s']:.2f}x"
                            for w in args.workers)
            print(f"{'':16} CPU seconds, one process / slowest worker (idle cores, no overheads): {cpu}", flush=True)
    finally:
        for c in clients.values():
            c.close()
        for c in clusters.values():
            c.close()
    if 2 in args.workers:
        total1 = sum(r["one_process_s"] for r in rows)
        total2 = sum(r["dask2_s"] for r in rows)
        ok = total1 / total2 >= TARGET
        print(f"2 workers vs one process, all maps: {total1 / total2:.2f}x (target >= {TARGET}x: "
              f"{'met' if ok else 'NOT met'}); cores {os.cpu_count()}, load average now {load()}")
    OUT.mkdir(exist_ok=True)
    (OUT / f"{args.name}.json").write_text(json.dumps({"rows": rows, "cpu_count": os.cpu_count()}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
