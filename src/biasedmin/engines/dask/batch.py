"""Batches of independent problems on Dask: the model scattered once, chunks of problems spread over the workers.

Each problem of ``bm.solve_many`` is a whole solve of its own, so there is nothing to exchange between them:
the model goes to every worker once (``client.scatter(..., broadcast=True)``), the problems are dealt into
chunks (one per task slot, a worker's thread, up to :data:`CHUNKS_PER_SLOT` in big batches, fed to the slots
as they finish; problem ``k`` into chunk ``k % n_chunks`` so that every chunk gets a share of the short and the
long ones: MovingAI scenarios list them by length), and each chunk is one task that runs the numba engine's
batch (:meth:`~biasedmin.engines.numba.engine.NumbaEngine.batch`, the same compiled kernels, single-threaded:
one worker process per core, or one worker with a thread per core, ``local_cluster(threads=True)``: the
kernels release the GIL). Only the chunk's leaders and sources go out, only lengths (and paths) or states come
back. An exception in the caller (Ctrl-C included) cancels every pending task; a lost worker's chunks run on
the others.

What a problem costs in a worker is what it costs in one process (the task's thread CPU, in ``info``): every
slot keeps its work arrays across chunks and calls (:class:`_Pool`) and the whole fields reuse theirs
(:class:`~biasedmin.engines.numba.batch.GridFields`), which matters here because a nanny's
``MALLOC_TRIM_THRESHOLD_`` makes every fresh full-map array page-fault. A cluster also spends CPU of its own,
idle or not, which competes with the tasks for the cores: the workers' statistical profiler and every
server's event-loop watchdog and system monitor. On 2 cores an idle 2-worker LocalCluster used 13 % of a core
in all; with :data:`.cluster.QUIET_CLUSTER` 1.4 %. The cluster ``solve_many`` starts for itself (no
``client``) is started with it; :func:`.cluster.local_cluster` starts one for callers who keep it.
"""

from __future__ import annotations

import threading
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

#: Chunks per task slot (a worker's thread) at most: a slot takes a second chunk only with :data:`CHUNK_PROBLEMS`
#: problems for each. Problem ``k`` goes into chunk ``k % n_chunks``, so that every chunk gets a share of the
#: short and the long ones (MovingAI scenarios list them by length): measured in cells touched, the busiest
#: slot's share of 1,000 scenario problems was 0.1-1.2 % above the mean. More chunks cost work, not only a
#: round trip each: every slot learns for itself when the stopped search pays
#: (:class:`~biasedmin.engines.numba.batch._Chooser`), and the more its problems jump between short and long,
#: the worse it learns: 8 chunks dealt so, or 8-16 chunks of equal estimated work fed longest first as slots
#: finish, touched 3-22 % more cells than one process (1-6 % with a chooser learning by length class, tried),
#: where one chunk per slot touched 0.99-1.00x. Chunks beyond the first per slot are fed to the slots as they finish.
CHUNKS_PER_SLOT = 4
CHUNK_PROBLEMS = 2000
#: Chunks waiting at a slot besides the one it runs: the next one starts without a round trip to the client.
AHEAD = 1


def solve_batch(client: Any, model: Any, leaders: list[np.ndarray], sources: np.ndarray | None, *, paths: bool,
                progress: Callable[[int], None] | None, chunks: int | None = None) -> BatchResult:
    """Solve the problems of a batch on ``client``'s workers; the result in the order of the problems."""
    from distributed import as_completed

    t0 = time.perf_counter()
    n = len(leaders)
    slots = {a: int(w.get("nthreads", 1)) for a, w in client.scheduler_info(n_workers=-1).get("workers", {}).items()}
    n_slots = max(1, sum(slots.values()))
    per_slot = max(1, min(CHUNKS_PER_SLOT, n // (CHUNK_PROBLEMS * n_slots)))
    n_chunks = max(1, min(n, chunks or per_slot * n_slots))
    groups = [np.arange(c, n, n_chunks) for c in range(n_chunks)]
    token = uuid.uuid4().hex[:10]
    futs: list = []
    try:
        mfut, scattered = _scattered(client, model)
        t_scatter = time.perf_counter() - t0
        todo = list(range(n_chunks))[::-1]  # popped from the end: chunk 0 first

        def submit(address: str | None) -> Any:
            c = todo.pop()
            src = None if sources is None else sources[groups[c]]
            # each chunk to a chosen worker (left to itself the scheduler put both chunks of a short batch on one
            # worker: their durations, learnt from a warm-up, looked too short to spread); a lost worker's chunks
            # still run elsewhere
            where = {"workers": [address], "allow_other_workers": True} if address else {}
            fut = client.submit(_chunk, mfut, mfut.key, token, *_packed([leaders[k] for k in groups[c]]), src,
                                paths, key=f"bmc-batch-{token}-{c}", **where)
            futs.append(fut)
            return fut

        first = [a for _ in range(1 + AHEAD) for a, k in sorted(slots.items()) for _ in range(k)] or [None]
        ready = as_completed([submit(a) for a in first[:n_chunks]])
        parts: list[Any] = [None] * n_chunks
        done = 0
        for fut in ready:
            c = int(fut.key.rsplit("-", 1)[1])
            parts[c] = fut.result()
            if todo:  # the worker that finished takes the next chunk
                ready.add(submit(parts[c].info["worker"]))
            done += len(groups[c])
            if progress is not None:
                progress(done)
    except BaseException:
        client.cancel(futs)
        raise
    out = _merge(parts, groups, n, sources is not None, paths)
    out.info.update(workers=len(slots) or 1, slots=n_slots, chunks=n_chunks, scatter_seconds=t_scatter,
                    scattered=scattered, seconds=time.perf_counter() - t0, **_accounts(parts))
    return out


def _accounts(parts: list[BatchResult]) -> dict[str, Any]:
    """What the tasks measured, per worker and per slot (its thread): CPU seconds are what the slowest slot needs
    on idle cores, whatever the load; ``slot_explored``, the cells it touched, is the work it drew."""
    acc: dict[str, Any] = {k: {} for k in ("worker_cpu_seconds", "worker_process_cpu_seconds", "slot_cpu_seconds",
                                           "slot_explored")}
    for p in parts:
        i = p.info
        for name, key, value in (("worker_cpu_seconds", i["worker"], i["cpu_seconds"]),  # the tasks' own thread
                                 ("worker_process_cpu_seconds", i["worker"], i["process_cpu_seconds"]),  # + others
                                 ("slot_cpu_seconds", i["slot"], i["cpu_seconds"]),
                                 ("slot_explored", i["slot"], i["explored"] + i["whole_fields"] * i["states"])):
            acc[name][key] = acc[name].get(key, 0) + value
    acc["task_seconds"] = float(sum(p.info["seconds"] for p in parts))
    for k in ("updates", "explored", "whole_fields", "page_faults"):
        acc[k] = int(sum(p.info.get(k, 0) for p in parts))
    return acc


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


class _Pool:
    """Each worker process's scratch arrays (:class:`~biasedmin.engines.numba.batch.Scratch`), one per task slot,
    per model (the key of the model's future), for 2-D unit grids up to :data:`KEEP_STATES` cells (whose whole
    fields run in :class:`~biasedmin.engines.numba.batch.GridFields`): a slot's next chunk runs in the arrays
    its last one touched (no page faults: see the module's docstring), threads of one worker each in their own.
    An entry goes with the worker's copy of the model (on a threaded worker in the client's process, with the
    model itself), and only the last :data:`KEEP_MODELS` models keep theirs."""

    KEEP_MODELS = 2
    KEEP_STATES = 1 << 20  # about 45 MB per slot; a bigger map's fresh arrays cost little beside its fields

    def __init__(self) -> None:
        self.idle: dict[str, list[Any]] = {}
        self.lock = threading.RLock()  # a model collected while the lock is held drops its entry

    def take(self, key: str, model: Any) -> Any:
        with self.lock:
            held = self.idle.get(key)
            if held:
                return held.pop()
        from ..numba.engine import NumbaEngine

        return NumbaEngine(threads=1).batch_scratch(model)

    def give(self, key: str, model: Any, scratch: Any) -> None:
        from ..numba.batch import GridFields

        if scratch.n > self.KEEP_STATES or not isinstance(scratch.full, GridFields):
            return  # big maps; and fields by the engine's equilibrium, which allocates its own (and holds the model)
        with self.lock:
            if key not in self.idle:
                weakref.finalize(model, self.drop, key)
            self.idle[key] = self.idle.pop(key, [])  # the newest last
            self.idle[key].append(scratch)
            while len(self.idle) > self.KEEP_MODELS:
                del self.idle[next(iter(self.idle))]

    def drop(self, key: str) -> None:
        with self.lock:
            self.idle.pop(key, None)


_POOL = _Pool()


def _chunk(model: Any, model_key: str, token: str, flat: np.ndarray, sizes: np.ndarray,
           sources: np.ndarray | None, paths: bool) -> BatchResult:
    """One task: a chunk of problems by the numba engine in the worker (its kernels are compiled per process
    and cached on disk, like any other numba engine's), in the slot's kept arrays; the chunks of one batch
    (``token``) share what the stopped searches learnt."""
    from distributed import get_worker

    from ..numba.engine import NumbaEngine

    f0, t, cpu, tcpu = _faults(), time.perf_counter(), time.process_time(), time.thread_time()
    if not flat.flags.writeable:  # a buffer received zero-copy: a read-only array is another type to numba
        flat = flat.copy()
    leaders = np.split(flat.astype(np.int64, copy=False), np.cumsum(sizes)[:-1])
    if sources is None:  # whole fields, each returned: nothing to keep
        res = NumbaEngine(threads=1).batch(model, leaders, None)
    else:
        scratch = _POOL.take(str(model_key), model)
        scratch.restart(token)
        try:
            res = NumbaEngine(threads=1).batch(model, leaders, sources, paths=paths, scratch=scratch)
        finally:
            _POOL.give(str(model_key), model, scratch)
    address = get_worker().address
    res.info.update(seconds=time.perf_counter() - t, process_cpu_seconds=time.process_time() - cpu,
                    cpu_seconds=time.thread_time() - tcpu, page_faults=_faults() - f0, worker=address,
                    slot=f"{address}/{threading.get_ident()}")
    for k in ("explored", "whole_fields", "states"):
        res.info.setdefault(k, 0)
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
