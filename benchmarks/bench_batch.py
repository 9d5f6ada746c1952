"""bm.solve_many of MovingAI scenario problems: one process vs Dask workers, and vs a loop of bm.solve.

    PYTHONPATH=src python -m benchmarks.bench_batch            # 1,000 problems on 3 maps; 1, 2 workers; plain 2
    PYTHONPATH=src python -m benchmarks.bench_batch --quick    # 200 problems on maze512-4-0, 2 workers

Peers, on the same problems (sampled evenly from each ``.scen``, so short and long ones): ``loop``
(``bm.solve(grid, goal).distance(start)`` per problem: every field whole), ``one process``
(``bm.solve_many(..., backend="numba")``: sequential, timed while no cluster runs), ``daskN``
(``backend="dask"`` on the cluster ``solve_many`` starts for itself, :func:`~biasedmin.engines.dask.cluster.
local_cluster`: N single-threaded worker processes, Dask's profiler off) and ``dask2_default`` (a plain
LocalCluster with Dask's default settings, full run or ``--default-cluster``). One cluster runs at a time,
and each is warmed first by a batch of 32 problems spread over the scenario, so that every worker has loaded
the kernels. Each repeat of a Dask peer runs one process, then Dask with the map already on the workers (sent
by an earlier call with the same client: the main column), then Dask with the map sent by the timed call:
a loaded machine's share of CPU changes from minute to minute, so each ratio is against the one-process runs
interleaved with it (the ``one proc s`` column is one process alone, before any cluster started). Every
answer is asserted equal to one process's bit for bit, and to the scenario's optimal lengths, before any time
is printed. Times: best of ``--repeat``. Target (issue 23): 2 workers >= 1.7x one process on 1,000 problems
of every map.

On a loaded machine the wall-time ratios say little: Linux shares the CPU between sessions (autogroups), so
the two workers of one session get about the CPU its one process got. The CPU accounting is printed too: one
process's thread CPU against (the client's thread CPU, in series, + the slowest worker's process CPU + half of
the in-process scheduler's and nannies' CPU), the time on two idle cores, roughly. The load average is
printed with every row. Writes ``benchmarks/results/NAME.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import numpy as np

import biasedmin as bm
from benchmarks._timing import best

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




def _warm(grid, goals, starts, **kw) -> None:
    """32 problems spread over the scenario (short ones: the stopped search; long ones: whole fields), so that
    every kernel a batch runs is compiled or loaded (in each worker too) before any timing."""
    pick = np.linspace(0, len(goals) - 1, min(32, len(goals))).round().astype(int)
    bm.solve_many(grid, [goals[k] for k in pick], sources=[starts[k] for k in pick], **kw)


def run_one(name: str, args) -> dict:
    """One process (and the bm.solve loop) on a map's problems, no cluster running."""
    grid, goals, starts, probs = problems(name, args.problems, args.data)
    n = len(goals)
    row: dict = {"map": name, "problems": n, "cells": int(grid.n_states), "free": int(grid.n_free)}
    _warm(grid, goals, starts)
    row["load_before"] = load()
    cpu0 = time.process_time()
    t1, ref = best(lambda: bm.solve_many(grid, goals, sources=starts), args.repeat)
    row["one_process_cpu_s"] = (time.process_time() - cpu0) / args.repeat
    opt = np.array([p.optimal for p in probs])
    assert (np.abs(ref.lengths - opt) <= np.array([p.tolerance for p in probs])).all(), name
    row["one_process_s"] = t1
    row["lengths"] = ref.lengths
    row["whole_fields"] = ref.info["whole_fields"]
    row["explored_share"] = ref.info["explored"] / (n * grid.n_states)
    if not args.no_loop:
        m = min(n, args.loop)
        sub = np.linspace(0, n - 1, m).round().astype(int)  # spread like the problems: short and long ones
        t_loop, lens = best(lambda: [bm.solve(grid, goals[k]).distance(starts[k]) for k in sub], 1)
        assert np.array_equal(np.array(lens), ref.lengths[sub]), name
        row["loop_s"] = t_loop * n / m  # scaled to all the problems when --loop is below them
        row["loop_problems"] = m
    row["load_after"] = load()
    return row


def run_dask(row: dict, label: str, client, args) -> None:
    """Dask on the same problems, each repeat interleaved with a one-process run (a loaded machine's share of
    CPU changes from minute to minute): the map already on the workers (sent by an earlier call) and sent by
    the call (a first call with this client); answers asserted equal to one process's first."""
    from biasedmin.engines.dask.batch import _SCATTERED

    grid, goals, starts, _ = problems(row["map"], args.problems, args.data)
    opts = {"client": client}
    _warm(grid, goals, starts, backend="dask", backend_options=opts)
    row[f"{label}_load_before"] = load()
    one, kept, sent, cpu_ratio = [], [], [], []
    for _ in range(args.repeat):
        c0, t = time.thread_time(), time.perf_counter()
        bm.solve_many(grid, goals, sources=starts)
        one.append(time.perf_counter() - t)
        one_cpu = time.thread_time() - c0
        c0, p0, t = time.thread_time(), time.process_time(), time.perf_counter()
        res = bm.solve_many(grid, goals, sources=starts, backend="dask", backend_options=opts)
        kept.append(time.perf_counter() - t)
        main_cpu = time.thread_time() - c0  # validation, submission, merging: in series
        other_cpu = time.process_time() - p0 - main_cpu  # the in-process scheduler and nannies
        _SCATTERED.pop(grid, None)
        t = time.perf_counter()
        first = bm.solve_many(grid, goals, sources=starts, backend="dask", backend_options=opts)
        sent.append(time.perf_counter() - t)
        assert first.info["scattered"] and not res.info["scattered"], label
        assert np.array_equal(res.lengths, row["lengths"]) and np.array_equal(first.lengths, row["lengths"]), label
        # on 2 idle cores, roughly: the client's part in series, then the slowest worker, which shares its core
        # with half of the scheduler's and nannies' CPU
        est = main_cpu + max(res.info["worker_process_cpu_seconds"].values()) + other_cpu / 2
        cpu_ratio.append(one_cpu / est)
    row[f"{label}_one_process_s"] = min(one)
    row[f"{label}_s"] = min(kept)
    row[f"{label}_with_scatter_s"] = min(sent)
    row[f"{label}_scatter_s"] = first.info["scatter_seconds"]
    row[f"{label}_worker_cpu_s"] = sorted(res.info["worker_cpu_seconds"].values())  # the tasks' own thread
    row[f"{label}_worker_process_cpu_s"] = sorted(res.info["worker_process_cpu_seconds"].values())
    row[f"{label}_page_faults"] = res.info["page_faults"]
    row[f"{label}_client_thread_cpu_s"] = main_cpu
    row[f"{label}_client_other_cpu_s"] = other_cpu
    row[f"{label}_one_process_cpu_s"] = one_cpu
    row[f"{label}_cpu_ratios"] = cpu_ratio  # one process's CPU / the Dask estimate on idle cores, per repeat
    row[f"{label}_load_after"] = load()


def _cluster(label: str, workers: int):
    from distributed import LocalCluster

    from biasedmin.engines.dask.cluster import local_cluster

    if label.endswith("default"):  # a plain LocalCluster, Dask's own settings
        return LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":0")
    return local_cluster(workers)  # what solve_many starts for itself


def _quiet_shutdown() -> None:
    """Closing a cluster logs the workers' lost connections (CommClosedError tracebacks): not results."""
    import logging

    for name in ("distributed", "tornado"):
        logging.getLogger(name).setLevel(logging.CRITICAL)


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
    ap.add_argument("--default-cluster", action="store_true", default=None,
                    help="also 2 workers of a plain LocalCluster (Dask's default settings; on in the full run)")
    ap.add_argument("--data", type=Path, default=DATA)
    ap.add_argument("--name", default=None, help="results/NAME.json (default batch, batch_quick)")
    args = ap.parse_args(argv)
    q = args.quick
    args.maps = args.maps or (["maze512-4-0"] if q else list(MAPS))
    args.problems = args.problems or (200 if q else 1000)
    args.workers = args.workers or ([2] if q else [1, 2])
    args.repeat = args.repeat or (1 if q else 3)
    args.name = args.name or ("batch_quick" if q else "batch")
    args.default_cluster = (not q) if args.default_cluster is None else args.default_cluster
    from distributed import Client

    labels = [f"dask{w}" for w in args.workers] + (["dask2_default"] if args.default_cluster else [])
    rows = [run_one(name, args) for name in args.maps]  # no cluster running meanwhile
    for label in labels:  # one cluster at a time: an idle one takes CPU too
        cluster = _cluster(label, int(label[4:].split("_")[0]))
        client = Client(cluster)
        try:
            for r in rows:
                run_dask(r, label, client, args)
        finally:
            _quiet_shutdown()
            client.close()
            cluster.close()
    _report(rows, labels, args)
    OUT.mkdir(exist_ok=True)
    for r in rows:
        r.pop("lengths")
    (OUT / f"{args.name}.json").write_text(json.dumps({"rows": rows, "cpu_count": os.cpu_count()}, indent=1))
    return 0


def _report(rows: list[dict], labels: list[str], args) -> None:
    """Wall times (best of the repeats; each Dask peer against one-process runs interleaved with it), then the
    CPU accounting, which the load disturbs less (median over the repeats)."""
    print(f"{'map':16} {'problems':>8} {'loop s':>8} {'one proc s':>10} "
          + " ".join(f"{label + ' s':>14} {'x':>5}" for label in labels) + "   load avg (one process)")
    for r in rows:
        loop = f"{r['loop_s']:8.3f}" if "loop_s" in r else f"{'-':>8}"
        cols = " ".join(f"{r[f'{lb}_s']:14.3f} {r[f'{lb}_one_process_s'] / r[f'{lb}_s']:5.2f}" for lb in labels)
        print(f"{r['map']:16} {r['problems']:8d} {loop} {r['one_process_s']:10.3f} {cols}   {r['load_before']} | "
              f"{r['load_after']}")
        for lb in labels:
            one = r[f"{lb}_one_process_s"]
            print(f"{'':16} {lb}: interleaved one process {one:.3f} s; map kept {r[f'{lb}_s']:.3f} s "
                  f"({one / r[f'{lb}_s']:.2f}x), map sent by the call {r[f'{lb}_with_scatter_s']:.3f} s "
                  f"({one / r[f'{lb}_with_scatter_s']:.2f}x, scatter {r[f'{lb}_scatter_s']:.3f} s); "
                  f"load {r[f'{lb}_load_before']} | {r[f'{lb}_load_after']}")
            tasks = " ".join(f"{v:.3f}" for v in r[f"{lb}_worker_cpu_s"])
            procs = " ".join(f"{v:.3f}" for v in r[f"{lb}_worker_process_cpu_s"])
            ratio = float(np.median(r[f"{lb}_cpu_ratios"]))
            print(f"{'':16} {lb}: CPU s: one process {r[f'{lb}_one_process_cpu_s']:.3f}; client "
                  f"{r[f'{lb}_client_thread_cpu_s']:.3f} in series, scheduler+nannies "
                  f"{r[f'{lb}_client_other_cpu_s']:.3f}, worker tasks {tasks}, whole workers {procs}, page faults "
                  f"{r[f'{lb}_page_faults']}; on idle cores about {ratio:.2f}x one process")
    for lb in labels:
        if lb.startswith("dask2"):
            walls = [r[f"{lb}_one_process_s"] / r[f"{lb}_s"] for r in rows]
            cpus = [float(np.median(r[f"{lb}_cpu_ratios"])) for r in rows]
            ok = min(walls) >= TARGET
            print(f"{lb} vs one process: wall worst map {min(walls):.2f}x (target >= {TARGET}x on every map: "
                  f"{'met' if ok else 'NOT met'}), by CPU on idle cores worst {min(cpus):.2f}x; cores "
                  f"{os.cpu_count()}, load average now {load()}")


if __name__ == "__main__":
    raise SystemExit(main())
