"""bm.solve_many of MovingAI scenario problems: one process vs Dask workers, and vs a loop of bm.solve.

    PYTHONPATH=src python -m benchmarks.bench_batch --quick    # 1,000 problems on 3 maps: plain2, dask2, dask2_threads
    PYTHONPATH=src python -m benchmarks.bench_batch            # also 1 worker, a plain LocalCluster, 5 repeats

Peers, on the same problems (sampled evenly from each ``.scen``, so short and long ones): ``loop``
(``bm.solve(grid, goal).distance(start)`` per problem: every field whole), ``one process`` (``bm.solve_many(...,
backend="numba")``: sequential, timed while no cluster runs), ``daskN`` (``backend="dask"`` on
:func:`~biasedmin.engines.dask.cluster.local_cluster`: N single-threaded worker processes, what ``solve_many``
starts for itself), ``dask2_threads`` (``local_cluster(2, threads=True)``: one worker in this process, 2
threads), ``plain2`` (two forked processes without Dask, each solving every other problem: what this machine
gives two processes, the ceiling of the Dask peers) and ``dask2_default`` (a plain LocalCluster with Dask's
default settings: full run, or ``--peers dask2_default``). One cluster runs at a time, each warmed first by a
batch of 32 problems per map (every worker loads the kernels; the map is sent and kept). Each peer's runs
alternate with one-process runs (one process, Dask, one process, Dask, ...: a loaded machine's share of CPU
changes from minute to minute) and the ratio printed is the median over the pairs. Every answer is asserted
equal to one process's bit for bit, and to the scenario's optimal lengths, before any time is printed. Target
(issue 23): 2 workers >= 1.7x one process on 1,000 problems of every map.

While other sessions are busy the wall-time ratios say little: Linux shares the CPU between sessions
(autogroups), so the two workers of one session get about the CPU its one process got. What does not depend
on the load is printed beside them (medians over the pairs), the factors of the ratio on two idle cores:

* ``cpu overhead``: the task slots' thread CPU summed, over one process's thread CPU for the same problems
  (1.00: a problem costs in a worker what it costs alone);
* ``imbalance``: the busiest slot's CPU over the mean slot's (1.00: both finish together), and ``work
  imbalance``, the same by cells touched (stopped searches' cells + whole fields' cells: no clock at all);
* ``serial``: the client's thread CPU during the call (validation, submission, merging: mostly in series with
  the workers), and ``extra``, the other CPU of the cluster meanwhile (scheduler, workers' event loops);
* ``by CPU``: one process's CPU / (serial + busiest slot + extra / 2), the ratio expected on two idle cores:
  about 2 / (cpu overhead x imbalance) less the serial part.

The load average is printed with every row. Writes ``benchmarks/results/NAME.json``.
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
    t1, ref = best(lambda: bm.solve_many(grid, goals, sources=starts), 1)
    row["one_process_cpu_s"] = time.process_time() - cpu0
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
    """Dask on the same problems, its runs alternating with one-process runs; answers asserted equal first."""
    grid, goals, starts, _ = problems(row["map"], args.problems, args.data)
    opts = {"client": client}
    t = time.perf_counter()
    _warm(grid, goals, starts, backend="dask", backend_options=opts)  # sends the map: later calls reuse it
    row[f"{label}_warm_s"] = time.perf_counter() - t
    row[f"{label}_load_before"] = load()
    runs = []
    for _ in range(args.repeat):
        c0, t = time.thread_time(), time.perf_counter()
        one = bm.solve_many(grid, goals, sources=starts)
        one_s, one_cpu = time.perf_counter() - t, time.thread_time() - c0
        c0, p0, t = time.thread_time(), time.process_time(), time.perf_counter()
        res = bm.solve_many(grid, goals, sources=starts, backend="dask", backend_options=opts)
        wall = time.perf_counter() - t
        serial = time.thread_time() - c0  # validation, submission, merging: in series with the workers
        here = time.process_time() - p0 - serial  # this process's other threads: scheduler (and threaded tasks)
        assert not res.info["scattered"], label
        assert np.array_equal(res.lengths, row["lengths"]) and np.array_equal(one.lengths, row["lengths"]), label
        runs.append(_factors(res.info, one, one_s, one_cpu, wall, serial, here))
    _keep(row, label, runs)


def _factors(info: dict, one, one_s: float, one_cpu: float, wall: float, serial: float, here: float) -> dict:
    """One pair of runs: the wall ratio and the factors that explain it without the load (see the docstring)."""
    slots = np.array(sorted(info["slot_cpu_seconds"].values()))
    work = np.array(sorted(info["slot_explored"].values()), dtype=float)
    threaded = all(w.startswith("inproc://") for w in info["worker_cpu_seconds"])
    # the cluster's CPU besides the tasks: the workers' other threads (processes) or this process's (threads)
    workers_other = 0.0 if threaded or not info["worker_process_cpu_seconds"] else \
        sum(info["worker_process_cpu_seconds"].values()) - slots.sum()
    extra = max(0.0, workers_other + here - (slots.sum() if threaded else 0.0))
    one_work = one.info["explored"] + one.info["whole_fields"] * one.info["states"]
    return {"one_s": one_s, "dask_s": wall, "ratio": one_s / wall, "one_cpu_s": one_cpu, "slot_cpu_s": slots.tolist(),
            "cpu_overhead": slots.sum() / one_cpu, "imbalance": slots.max() / slots.mean(),
            "work_imbalance": work.max() / work.mean(), "work_overhead": work.sum() / max(1, one_work),
            "serial_s": serial, "extra_s": extra, "page_faults": info["page_faults"], "chunks": info["chunks"],
            "by_cpu": one_cpu / (serial + slots.max() + extra / 2)}


_HELD: dict = {}


def _half(name: str, n: int, data: Path, part: int, parts: int) -> dict:
    """In a forked process of the ``plain2`` peer: problems ``part::parts`` by the numba engine, no Dask."""
    from biasedmin.engines.numba.engine import NumbaEngine

    if (name, n) not in _HELD:
        grid, goals, starts, _ = problems(name, n, data)
        _HELD[(name, n)] = (grid, [np.array([grid.state_index(g)]) for g in goals],
                            np.array([grid.state_index(s) for s in starts]))
    grid, leaders, sources = _HELD[(name, n)]
    idx = np.arange(part, len(leaders), parts)
    t = time.thread_time()
    res = NumbaEngine(threads=1).batch(grid, [leaders[k] for k in idx], sources[idx])
    return {"idx": idx, "lengths": res.lengths, "cpu": time.thread_time() - t, "pid": os.getpid(),
            "work": res.info["explored"] + res.info["whole_fields"] * res.info["states"]}


def run_plain(row: dict, label: str, pool, args) -> None:
    """``plain2``: two forked processes, no Dask, each solving every other problem: the machine's own ceiling for
    two processes (shared caches and memory), against which the Dask peers' overhead shows."""
    n, name = row["problems"], row["map"]
    pool.starmap(_half, [(name, n, args.data, k, 2) for k in range(2)], chunksize=1)  # each child loads the map
    grid, goals, starts, _ = problems(name, n, args.data)
    runs = []
    for _ in range(args.repeat):
        c0, t = time.thread_time(), time.perf_counter()
        one = bm.solve_many(grid, goals, sources=starts)
        one_s, one_cpu = time.perf_counter() - t, time.thread_time() - c0
        c0, t = time.thread_time(), time.perf_counter()
        halves = pool.starmap(_half, [(name, n, args.data, k, 2) for k in range(2)], chunksize=1)
        wall, serial = time.perf_counter() - t, time.thread_time() - c0
        lengths = np.empty(n)
        for h in halves:
            lengths[h["idx"]] = h["lengths"]
        assert np.array_equal(lengths, row["lengths"]) and np.array_equal(one.lengths, row["lengths"]), label
        info = {"slot_cpu_seconds": {k: h["cpu"] for k, h in enumerate(halves)},
                "slot_explored": {k: h["work"] for k, h in enumerate(halves)},
                "worker_cpu_seconds": {}, "worker_process_cpu_seconds": {}, "page_faults": 0, "chunks": 2}
        runs.append(_factors(info, one, one_s, one_cpu, wall, serial, 0.0))
    _keep(row, label, runs)


def _keep(row: dict, label: str, runs: list[dict]) -> None:
    row[f"{label}_runs"] = runs
    for k in runs[0]:
        if not isinstance(runs[0][k], (list, dict)):
            row[f"{label}_{k}"] = float(np.median([r[k] for r in runs]))
    row[f"{label}_load_after"] = load()


def _cluster(label: str, workers: int):
    from distributed import LocalCluster

    from biasedmin.engines.dask.cluster import local_cluster

    if label.endswith("default"):  # a plain LocalCluster, Dask's own settings
        return LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":0")
    return local_cluster(workers, threads=label.endswith("threads"))


def _quiet_shutdown() -> None:
    """Closing a cluster logs the workers' lost connections (CommClosedError tracebacks): not results."""
    import logging

    for name in ("distributed", "tornado"):
        logging.getLogger(name).setLevel(logging.CRITICAL)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="1,000 problems on each map, 2 processes and 2 threads, "
                    "3 alternating pairs, a 50-problem bm.solve loop")
    ap.add_argument("--maps", nargs="+", default=None, help=f"scenario maps (default {' '.join(MAPS)})")
    ap.add_argument("--problems", type=int, default=None, help="problems per map (default 1000)")
    ap.add_argument("--peers", nargs="+", default=None, help="peers: plain2 (2 forked processes, no Dask), daskN "
                    "(N worker processes), dask2_threads, dask2_default (default: plain2 dask2 dask2_threads; full "
                    "run also dask1 dask2_default)")
    ap.add_argument("--repeat", type=int, default=None, help="alternating pairs per peer and map, median kept "
                    "(default 3, full run 5)")
    ap.add_argument("--loop", type=int, default=None, help="problems timed for the bm.solve loop (evenly spread, "
                    "time scaled to all; default 200, quick 50)")
    ap.add_argument("--no-loop", action="store_true", help="skip the bm.solve loop")
    ap.add_argument("--data", type=Path, default=DATA)
    ap.add_argument("--name", default=None, help="results/NAME.json (default batch, batch_quick)")
    args = ap.parse_args(argv)
    q = args.quick
    args.maps = args.maps or list(MAPS)
    args.problems = args.problems or 1000
    args.repeat = max(1, args.repeat or (3 if q else 5))
    args.loop = args.loop or (50 if q else 200)
    args.name = args.name or ("batch_quick" if q else "batch")
    labels = args.peers or (["plain2", "dask2", "dask2_threads"] if q else
                            ["plain2", "dask1", "dask2", "dask2_threads", "dask2_default"])
    from distributed import Client

    rows = [run_one(name, args) for name in args.maps]  # no cluster running meanwhile
    for label in labels:  # one cluster at a time: an idle one takes CPU too
        if label == "plain2":
            import multiprocessing

            with multiprocessing.get_context("fork").Pool(2) as pool:
                for r in rows:
                    r[f"{label}_load_before"] = load()
                    run_plain(r, label, pool, args)
            continue
        cluster = _cluster(label, int(label[4:].split("_")[0]))
        client = Client(cluster)
        try:
            for r in rows:
                run_dask(r, label, client, args)
        finally:
            _quiet_shutdown()
            client.close()
            cluster.close()
    _report(rows, labels)
    OUT.mkdir(exist_ok=True)
    for r in rows:
        r.pop("lengths")
    (OUT / f"{args.name}.json").write_text(json.dumps({"rows": rows, "cpu_count": os.cpu_count()}, indent=1))
    return 0


def _report(rows: list[dict], labels: list[str]) -> None:
    """Per map and peer: the median wall ratio over the alternating pairs, then the factors that explain it."""
    print(f"{'map':16} {'problems':>8} {'loop s':>8} {'one proc s':>10}   load avg (one process)")
    for r in rows:
        loop = f"{r['loop_s']:8.3f}" if "loop_s" in r else f"{'-':>8}"
        print(f"{r['map']:16} {r['problems']:8d} {loop} {r['one_process_s']:10.3f}   {r['load_before']} | "
              f"{r['load_after']}")
    print(f"\n{'peer':14} {'map':16} {'one s':>6} {'dask s':>6} {'ratio':>5} {'by CPU':>6} {'cpu ovh':>7} "
          f"{'imbal':>5} {'work imb':>8} {'work ovh':>8} {'serial s':>8} {'extra s':>7} {'chunks':>6}  load avg")
    keys = ("one_s", "dask_s", "ratio", "by_cpu", "cpu_overhead", "imbalance", "work_imbalance", "work_overhead",
            "serial_s", "extra_s")
    for lb in labels:
        for r in rows:
            v = [r[f"{lb}_{k}"] for k in keys]
            ratios = " ".join(f"{x['ratio']:.2f}" for x in r[f"{lb}_runs"])
            print(f"{lb:14} {r['map']:16} {v[0]:6.3f} {v[1]:6.3f} {v[2]:5.2f} {v[3]:6.2f} {v[4]:7.3f} {v[5]:5.3f} "
                  f"{v[6]:8.3f} {v[7]:8.3f} {v[8]:8.3f} {v[9]:7.3f} {int(r[f'{lb}_chunks']):6d}  "
                  f"{r[f'{lb}_load_before']} | {r[f'{lb}_load_after']}  (pairs: {ratios})")
    for lb in labels:
        if lb.startswith("dask2") or lb == "plain2":
            walls = [r[f"{lb}_ratio"] for r in rows]
            cpus = [r[f"{lb}_by_cpu"] for r in rows]
            ok = min(walls) >= TARGET
            if lb == "plain2":
                print(f"plain2 (2 forked processes, no Dask: this machine's ceiling) vs one process: wall worst map "
                      f"{min(walls):.2f}x, by CPU worst {min(cpus):.2f}x")
                continue
            print(f"{lb} vs one process: wall worst map {min(walls):.2f}x (median of {len(rows[0][f'{lb}_runs'])} "
                  f"alternating pairs; target >= {TARGET}x on every map: {'met' if ok else 'NOT met'}), by CPU on "
                  f"idle cores worst {min(cpus):.2f}x; cores {os.cpu_count()}, load average now {load()}")


if __name__ == "__main__":
    raise SystemExit(main())
