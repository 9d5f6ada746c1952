"""Batches of independent problems on Dask: the model scattered once, chunks of problems spread over the workers.

Each problem of ``bm.solve_many`` is a whole solve of its own, so there is nothing to exchange between them:
the model goes to every worker once (``client.scatter(..., broadcast=True)``), the problems are dealt into
chunks (one per worker, up to :data:`CHUNKS_PER_WORKER` in big batches; problem ``k`` into chunk
``k % n_chunks`` so that every chunk gets a share of the short and the long ones: MovingAI scenarios list
them by length), and each chunk is one task that runs the numba engine's batch
(:meth:`~biasedmin.engines.numba.engine.NumbaEngine.batch`, the same compiled kernels, single-threaded: one
worker process per core). Only the chunk's leaders and sources go out, only lengths (and paths) or states
come back. An exception in the caller (Ctrl-C included) cancels every pending task.

What a problem costs in a worker is what it costs in one process (the task's thread CPU, in ``info``): the
whole fields reuse their arrays (:class:`~biasedmin.engines.numba.batch.GridFields`), which matters here
because a nanny's ``MALLOC_TRIM_THRESHOLD_`` makes every fresh full-map array page-fault. A cluster also
spends CPU of its own, idle or not, which competes with the tasks for the cores: the workers' statistical
profiler and every server's event-loop watchdog and system monitor. On 2 cores an idle 2-worker LocalCluster
used 13 % of a core in all; with :data:`.cluster.QUIET_CLUSTER` 1.4 %. The cluster ``solve_many`` starts
for itself (no ``client``) is started with it; :func:`.cluster.local_cluster` starts one for callers who keep
it.
"""

from __future__ import annotations

import time
import uuid
import weakref
from collections.abc import Callable
from typing import Any

import numpy as np

from ...graph import Graph
from ..base import BatchResult

#: Models up to this size stay on the workers after a call, for the next call with the same client (a bigger
#: one is scattered again: its solves dwarf the transfer, and the workers' memory is not held for it).
KEEP_SCATTERED_BYTES = 64 << 20

# model -> (client id, its future): a model is immutable (read-only arrays), so its copy on the workers stays
# valid while it lives in this process; the entry (and the workers' copy) goes with it
_SCATTERED: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()

#: Chunks per worker at most: a worker takes a second chunk only with :data:`CHUNK_PROBLEMS` problems for each.
#: Every chunk learns anew when the stopped search pays (:class:`~biasedmin.engines.numba.batch._Chooser`),
#: paying a dozen searches that give up as the problems grow long: 1,000 scenario problems in 8 chunks
#: explored 31-36 % more cells than in one (random512-10-0, Berlin_0_256). The problems are dealt so that each
#: chunk gets a share of the short and the long ones, which balances the workers without more chunks
#: (measured: the two workers' task CPU within 1-3 %); more chunks give finer progress and a quicker stop.
CHUNKS_PER_WORKER = 4
CHUNK_PROBLEMS = 2000


def solve_batch(client: Any, model: Any, leaders: list[np.ndarray], sources: np.ndarray | None, *, paths: bool,
                progress: Callable[[int], None] | None, chunks: int | None = None) -> BatchResult:
    """Solve the problems of a batch on ``client``'s workers; the result in the order of the problems."""
    from distributed import as_completed

    t0 = time.perf_counter()
    n = len(leaders)
    addresses = sorted(client.scheduler_info(n_workers=-1).get("workers", {}))
    workers = max(1, len(addresses))
    per_worker = max(1, min(CHUNKS_PER_WORKER, n // (CHUNK_PROBLEMS * workers)))
    n_chunks = max(1, min(n, chunks or per_worker * workers))
    groups = [np.arange(c, n, n_chunks) for c in range(n_chunks)]
    token = uuid.uuid4().hex[:10]
    futs: list = []
    try:
        mfut, scattered = _scattered(client, model)
        t_scatter = time.perf_counter() - t0
        for c, idx in enumerate(groups):
            src = None if sources is None else sources[idx]
            # dealt to the workers in turn: left to itself the scheduler put both chunks of a short batch on
            # one worker (their durations, learnt from a warm-up, looked too short to spread); a lost worker's
            # chunk still runs elsewhere
            where = {"workers": [addresses[c % workers]], "allow_other_workers": True} if addresses else {}
            futs.append(client.submit(_chunk, mfut, *_packed([leaders[k] for k in idx]), src, paths,
                                      key=f"bmc-batch-{token}-{c}", **where))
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
    proc: dict[str, float] = {}
    for p in parts:  # CPU seconds per worker: what the slowest worker needs on idle cores, whatever the load
        w = p.info["worker"]
        cpu[w] = cpu.get(w, 0.0) + p.info["cpu_seconds"]  # the tasks' own thread
        proc[w] = proc.get(w, 0.0) + p.info["process_cpu_seconds"]  # and the worker's other threads meanwhile
    out.info.update(workers=workers, chunks=n_chunks, scatter_seconds=t_scatter, scattered=scattered,
                    seconds=time.perf_counter() - t0, task_seconds=float(sum(p.info["seconds"] for p in parts)),
                    worker_cpu_seconds=cpu, worker_process_cpu_seconds=proc,
                    **{k: int(sum(p.info.get(k, 0) for p in parts))
                       for k in ("updates", "explored", "whole_fields", "page_faults")})
    return out


def _scattered(client: Any, model: Any) -> tuple[Any, bool]:
    """The model's future on ``client``'s workers and whether this call sent it: broadcast to every worker on
    first use, then reused by later calls with the same client while the model lives (up to
    :data:`KEEP_SCATTERED_BYTES`; a copy lost with its workers is sent again)."""
    held = _SCATTERED.get(model)
    if held is not None and held[0] == client.id and held[1].status == "finished":
        return held[1], False
    [fut] = client.scatter([model], broadcast=True, hash=False)
    if _nbytes(model) <= KEEP_SCATTERED_BYTES:
        _SCATTERED[model] = (client.id, fut)
    return fut, True


def _nbytes(model: Any) -> int:
    """What scattering the model sends, roughly: its arrays (a grid's free mask and move bits, a graph's CSR)."""
    if isinstance(model, Graph):
        return int(model.indptr.nbytes + model.indices.nbytes + model.weights.nbytes)
    return int(2 * model.free.nbytes + (0 if model.costs is None else model.costs.nbytes))


def _packed(leaders: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """A chunk's leader sets as one flat array and their sizes: pickled in one piece (a list of a thousand
    one-cell arrays cost 2.5 ms to pickle in the client and 1 ms to unpickle in the worker)."""
    sizes = np.array([lead.shape[0] for lead in leaders], dtype=np.int64)
    return (np.concatenate(leaders) if leaders else np.empty(0, np.int64)), sizes


def _chunk(model: Any, flat: np.ndarray, sizes: np.ndarray, sources: np.ndarray | None,
           paths: bool) -> BatchResult:
    """One task: a chunk of problems by the numba engine in the worker (its kernels are compiled per process
    and cached on disk, like any other numba engine's)."""
    from distributed import get_worker

    from ..numba.engine import NumbaEngine

    f0, t, cpu, tcpu = _faults(), time.perf_counter(), time.process_time(), time.thread_time()
    if not flat.flags.writeable:  # a buffer received zero-copy: a read-only array is another type to numba
        flat = flat.copy()
    leaders = np.split(flat.astype(np.int64, copy=False), np.cumsum(sizes)[:-1])
    res = NumbaEngine(threads=1).batch(model, leaders, sources, paths=paths)
    res.info.update(seconds=time.perf_counter() - t, process_cpu_seconds=time.process_time() - cpu,
                    cpu_seconds=time.thread_time() - tcpu, page_faults=_faults() - f0, worker=get_worker().address)
    return res


def _faults() -> int:
    """Minor page faults of this thread so far (0 where getrusage has no per-thread counts)."""
    try:
        import resource

        return int(resource.getrusage(resource.RUSAGE_THREAD).ru_minflt)
    except (ImportError, AttributeError, OSError):
        return 0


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
