"""Batches of independent problems on Dask: the model scattered once, chunks of problems spread over the workers.

Each problem of ``bm.solve_many`` is a whole solve of its own, so there is nothing to exchange between them:
the model goes to every worker once (``client.scatter(..., broadcast=True)``), the problems are dealt into
chunks (a few per worker, problem ``k`` into chunk ``k % n_chunks`` so that every chunk gets a share of the
short and the long ones: MovingAI scenarios list them by length), and each chunk is one task that runs the
numba engine's batch (:meth:`~biasedmin.engines.numba.engine.NumbaEngine.batch`, the same compiled kernels,
single-threaded: one worker process per core). Only the chunk's leaders and sources go out, only lengths
(and paths) or states come back. An exception in the caller (Ctrl-C included) cancels every pending task.
"""

from __future__ import annotations

import time
import uuid
from collections.abc import Callable
from typing import Any

import numpy as np

from ..base import BatchResult

#: Chunks per worker: enough for the slow chunks of one worker to be balanced by the others' next ones,
#: few enough that each task's overhead (a few ms) stays small against its work.
CHUNKS_PER_WORKER = 4


def solve_batch(client: Any, model: Any, leaders: list[np.ndarray], sources: np.ndarray | None, *, paths: bool,
                progress: Callable[[int], None] | None, chunks: int | None = None) -> BatchResult:
    """Solve the problems of a batch on ``client``'s workers; the result in the order of the problems."""
    from distributed import as_completed

    t0 = time.perf_counter()
    n = len(leaders)
    workers = max(1, len(client.scheduler_info(n_workers=-1).get("workers", {})))
    n_chunks = max(1, min(n, chunks or CHUNKS_PER_WORKER * workers))
    groups = [np.arange(c, n, n_chunks) for c in range(n_chunks)]
    token = uuid.uuid4().hex[:10]
    futs: list = []
    try:
        [mfut] = client.scatter([model], broadcast=True, hash=False)
        t_scatter = time.perf_counter() - t0
        for c, idx in enumerate(groups):
            src = None if sources is None else sources[idx]
            futs.append(client.submit(_chunk, mfut, [leaders[k] for k in idx], src, paths,
                                      key=f"bmc-batch-{token}-{c}"))
        by_key = {f.key: c for c, f in enumerate(futs)}
        parts: list[Any] = [None] * n_chunks
        done = 0
        for fut in as_completed(futs):
            c = by_key[fut.key]
            parts[c] = fut.result()
            done += len(groups[c])
            if progress is not None:
                progress(done)
    except BaseException:
        client.cancel(futs)
        raise
    out = _merge(parts, groups, n, sources is not None, paths)
    cpu: dict[str, float] = {}
    for p in parts:  # CPU seconds per worker: what the slowest worker needs on idle cores, whatever the load
        cpu[p.info["worker"]] = cpu.get(p.info["worker"], 0.0) + p.info["cpu_seconds"]
    out.info.update(workers=workers, chunks=n_chunks, scatter_seconds=t_scatter, seconds=time.perf_counter() - t0,
                    task_seconds=float(sum(p.info["seconds"] for p in parts)), worker_cpu_seconds=cpu,
                    updates=int(sum(p.info.get("updates", 0) for p in parts)))
    return out


def _chunk(model: Any, leaders: list[np.ndarray], sources: np.ndarray | None, paths: bool) -> BatchResult:
    """One task: a chunk of problems by the numba engine in the worker (its kernels are compiled per process
    and cached on disk, like any other numba engine's)."""
    from distributed import get_worker

    from ..numba.engine import NumbaEngine

    t, cpu = time.perf_counter(), time.process_time()
    res = NumbaEngine(threads=1).batch(model, leaders, sources, paths=paths)
    res.info.update(seconds=time.perf_counter() - t, cpu_seconds=time.process_time() - cpu,
                    worker=get_worker().address)
    return res


def _merge(parts: list[BatchResult], groups: list[np.ndarray], n: int, with_sources: bool,
           paths: bool) -> BatchResult:
    """The chunks' results back in the order of the problems."""
    if not with_sources:
        states: list[Any] = [None] * n
        for part, idx in zip(parts, groups, strict=True):
            for k, x in zip(idx.tolist(), part.states or [], strict=True):
                states[k] = x
        return BatchResult(states=states)
    lengths = np.empty(n)
    all_paths: list[Any] | None = [None] * n if paths else None
    for part, idx in zip(parts, groups, strict=True):
        lengths[idx] = part.lengths
        if all_paths is not None:
            for k, p in zip(idx.tolist(), part.paths or [], strict=True):
                all_paths[k] = p
    return BatchResult(lengths=lengths, paths=all_paths)
