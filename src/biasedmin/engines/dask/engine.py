"""Scale-out engine: BMC on Dask, by local solves on tiles/partitions and halo exchange.

BMC is local: a node reads only its neighbours. This engine cuts the network into *parts* (rectangular
tiles of a grid, by default one row strip per worker; node partitions of a graph). A global *round* runs one
task per part whose halo improved (a part whose halo did not improve is not scheduled): the task takes the
neighbouring parts' boundary states as fixed ghost values and propagates only the improvements through its
part, from the previous round's states, with the single-process kernels (grids:
:func:`~biasedmin.engines.numba.grid_event.grid_event_seeded`, the two-queue grid kernel with the improved
ghosts as a sorted seed queue; graphs: the event relax), then returns the states its neighbours read. Rounds
repeat until no boundary state drops: then every part is at its fixed point with the true halo, which is
the global equilibrium (the unique solution of the Bellman equations), bit for bit what the numba engine
computes. Grid tiles also solve an *overlap* beyond their borders, so a path that strays into the next tile
and comes back within it costs no round (mazes: 5-30x fewer rounds). Before the first round the plan is
estimated and absurd plans refused (:mod:`.plan`).

Part states stay on the workers between rounds (Dask futures); only boundary strips move. Because every
round is an ordinary Dask task with its inputs as dependencies, a worker that dies mid-solve loses nothing
for good: the scheduler recomputes the lost states from their lineage.

Modules: :mod:`.layout` (tiles and graph partitions), :mod:`.parts` (what the worker tasks run),
:mod:`.field` (the distributed result), :mod:`.plan` (estimates, refusals, warnings), this one (the
cluster, the rounds and the engine).

Entry points: ``bm.solve(model, dest, backend="dask", backend_options={"client": ..., "chunks": ...,
"partitions": ...})`` and
:func:`solve_grid` for free masks given as numpy, Dask or Zarr arrays (maps larger than memory). Both return
a :class:`DaskDistanceField` whose ``distances`` is a Dask array and whose :meth:`~DaskDistanceField.path`
follows parents across parts without gathering the field.
"""

from __future__ import annotations

import time
import uuid
from collections.abc import Callable
from typing import Any

import numpy as np

from ...errors import ConvergenceError, MapFormatError, ParameterError
from ...graph import Graph
from ...grid import GridMap, check_cells, check_connectivity
from ..base import BatchResult, Engine, FieldSupport, RelaxResult
from . import parts as P
from .field import DaskDistanceField
from .layout import DEFAULT_TILE, _GraphLayout, _GridLayout, partition_graph
from .plan import check_plan, fits_in_memory

__all__ = ["DaskEngine", "DaskDistanceField", "solve_grid", "make_engine", "partition_graph", "DEFAULT_TILE",
           "connect"]

# ============================================================================= client scope
class _ClientScope:
    """An existing Client, a scheduler address, or a LocalCluster started (and closed) for one call."""

    def __init__(self, client: Any) -> None:
        from distributed import Client

        self.owned = None
        if client is None:
            from .cluster import local_cluster

            self.owned = local_cluster()  # single-threaded worker processes, Dask's idle housekeeping turned down
            self.client = Client(self.owned)
        elif isinstance(client, str):
            self.client = connect(client)
        elif isinstance(client, Client):
            self.client = client
        else:
            raise ParameterError(f"client must be a dask.distributed.Client, an address or None, got {client!r}")

    def close(self) -> None:
        if self.owned is not None:
            self.client.close()
            self.owned.close()
            self.owned = None


def connect(address: str, timeout: float = 5.0) -> Any:
    """A Client for a scheduler ``address``, or within ``timeout`` seconds a one-line ParameterError.

    Examples
    --------
    >>> from biasedmin.engines.dask.engine import connect
    >>> try:
    ...     connect("tcp://127.0.0.1:9", timeout=1)
    ... except Exception as exc:
    ...     print(type(exc).__name__)
    ParameterError
    """
    from distributed import Client

    try:
        return Client(address, timeout=timeout)
    except (OSError, ValueError, TypeError) as exc:   # asyncio/distributed timeouts are OSError subclasses
        msg = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise ParameterError(f"client: cannot reach a Dask scheduler at {address!r} within {timeout:g} s "
                             f"({msg})") from None


def _n_workers(client: Any) -> int:
    try:
        return max(1, len(client.scheduler_info(n_workers=-1).get("workers", {})))
    except Exception:  # noqa: BLE001 - only for the plan
        return 1


# ============================================================================= the rounds
class _Run:
    """The state of one distributed solve: futures (or, once gathered, local values) per part."""

    def __init__(self, client: Any, layout: Any) -> None:
        self.client = client
        self.layout = layout
        self.token = uuid.uuid4().hex[:10]
        self.static: dict = {}
        self.state: dict = {}
        self.bnd: dict = {}
        self.local = False

    def _key(self, what: str, pid: Any, r: int | None = None) -> str:
        p = "-".join(map(str, pid)) if isinstance(pid, tuple) else str(pid)
        return f"bmc-{what}-{self.token}-{p}" + ("" if r is None else f"-r{r}")

    def _placement(self) -> dict:
        """Part -> worker address: contiguous blocks of parts per worker, so most halo exchanges stay inside
        a worker; tasks may still move (``allow_other_workers``), e.g. when a worker dies."""
        try:
            workers = sorted(self.client.scheduler_info(n_workers=-1).get("workers", {}))
        except Exception:  # noqa: BLE001 - placement is only a hint
            workers = []
        pids = self.layout.pids
        if not workers:
            return {}
        return {p: workers[k * len(workers) // len(pids)] for k, p in enumerate(pids)}

    def _submit(self, fn: Callable, *args: Any, key: str, where: str | None) -> Any:
        if where is None:
            return self.client.submit(fn, *args, key=key)
        return self.client.submit(fn, *args, key=key, workers=[where], allow_other_workers=True)

    def solve(self, max_rounds: int, progress: Callable | None, plan: dict | None = None) -> dict:
        """The rounds: submit a relax per active part, gather the small boundary summaries, repeat.

        ``overhead_seconds_per_round`` is a round's wall time minus the busiest worker's task time: what
        Dask's scheduling, the transfers and the client's round trip cost in that round."""
        client, lay = self.client, self.layout
        place = self._placement()
        active = set(lay.leader_parts())
        hist: dict[str, list] = {k: [] for k in ("active", "changed", "bytes", "updates", "seconds",
                                                  "task_seconds", "overhead")}
        bsize: dict = {}
        t_all = time.perf_counter()
        r = big = 0
        while active:
            if r >= max_rounds:
                raise ConvergenceError(f"dask engine: boundaries still changing after {r} rounds; raise max_rounds")
            t0 = time.perf_counter()
            futs = []
            moved = 0
            for p in sorted(active):
                where = place.get(p)
                if p not in self.static:
                    fn, *args = lay.static_task(p)
                    self.static[p] = self._submit(fn, *args, key=self._key("static", p), where=where)
                inc = [self.bnd[q] for q in lay.sources(p) if q in self.bnd]
                moved += sum(bsize[q] for q in lay.sources(p) if q in self.bnd)
                s = self._submit(P.relax, self.state.get(p), self.static[p], inc, key=self._key("relax", p, r),
                                 where=where)
                b = self._submit(P.boundary, s, p, key=self._key("boundary", p, r), where=where)
                self.state[p] = s
                futs.append((p, b))
            results = client.gather([b for _, b in futs])
            nxt: set = set()
            changed = updates = 0
            per_worker: dict = {}
            for (p, b), res in zip(futs, results, strict=True):
                self.bnd[p] = b
                bsize[p] = res.nbytes
                big = max(big, res.nbytes)
                moved += res.nbytes   # gathered by the client for the convergence test
                nxt.update(res.changed)
                changed += sum(res.changed.values())
                updates += res.updates
                per_worker[place.get(p)] = per_worker.get(place.get(p), 0.0) + res.seconds
            dt = time.perf_counter() - t0
            over = max(0.0, dt - max(per_worker.values()))
            for k, v in (("active", len(futs)), ("changed", changed), ("bytes", moved), ("updates", updates),
                         ("seconds", dt), ("task_seconds", sum(per_worker.values())), ("overhead", over)):
                hist[k].append(v)
            if progress is not None:
                progress({"round": r + 1, "active_parts": len(futs), "parts": len(lay.pids),
                          "boundary_changed": changed, "bytes_moved": moved, "updates": updates, "seconds": dt,
                          "overhead_seconds": over, "estimate": plan})
            active = nxt
            r += 1
        n_r = max(1, r)
        return {"rounds": r, "active_parts_per_round": hist["active"], "boundary_changed_per_round": hist["changed"],
                "bytes_moved_per_round": hist["bytes"], "updates_per_round": hist["updates"],
                "seconds_per_round": hist["seconds"], "task_seconds_per_round": hist["task_seconds"],
                "overhead_seconds_per_round": hist["overhead"],
                "overhead_seconds": float(sum(hist["overhead"])),
                "overhead_seconds_mean": float(sum(hist["overhead"]) / n_r),
                "bytes_moved": int(sum(hist["bytes"])), "max_boundary_bytes": int(big), "estimate": plan,
                "parts": len(lay.pids), "parts_reached": len(self.state), "seconds": time.perf_counter() - t_all}

    def memory_report(self) -> dict:
        """Bytes of part data per worker (static + states), as the scheduler placed them."""
        if self.local or not self.static:
            return {}
        sizes = dict(zip(self.static, self.client.gather(
            [self.client.submit(P.part_memory, s, key=self._key("mem", p)) for p, s in self.static.items()]),
            strict=True))
        where = self.client.who_has(list(self.static.values()))
        out: dict = {}
        for p, f in self.static.items():
            for w in where.get(f.key, ()):
                out[w] = out.get(w, 0) + sizes[p]
        return out

    def gather_all(self) -> None:
        """Bring every part to this process (used when the engine started its own cluster)."""
        keys = list(self.static)
        st = self.client.gather([self.static[p] for p in keys])
        sv = self.client.gather([self.state[p] for p in keys])
        self.static = dict(zip(keys, st, strict=True))
        self.state = dict(zip(keys, sv, strict=True))
        self.bnd = {}
        self.local = True

    def call(self, fn: Callable, *args: Any) -> Any:
        if self.local:
            return fn(*args)
        return self.client.submit(fn, *args, pure=False).result()

    def part_array(self, pid: Any, fn: Callable, *args: Any) -> Any:
        """A Dask array (or, gathered, a numpy array) of one part's own states."""
        if self.local:
            return fn(self.state.get(pid), *args)
        import dask

        fut = self.client.submit(fn, self.state.get(pid), *args, key=self._key(fn.__name__, pid))
        return dask.delayed(fut)


# ============================================================================= the engine
class DaskEngine(Engine):
    """BMC on a Dask cluster: tiles/partitions relaxed locally, boundaries exchanged per global round.

    Parameters
    ----------
    client : dask.distributed.Client, str or None
        An existing client, a scheduler address (``"tcp://host:8786"``), or None: a LocalCluster (one
        single-threaded worker process per core) is started for the call, the result gathered, and closed.
    chunks : int, (int, int) or per-axis tile sizes
        Tile shape for grids (default :data:`DEFAULT_TILE` cells square).
    partitions : int or array of part labels
        Graph partitions: a number of parts (cut from a BFS order, see :func:`partition_graph`) or a
        partition vector (one label per node). Default: 2 parts per worker.
    partitioner : {"bfs", "range"}
    progress : callable, optional
        Called after every round with a dict (round, active_parts, parts, boundary_changed, bytes_moved,
        updates, seconds, overhead_seconds, estimate).
    max_rounds : int
        Bound on global rounds (ConvergenceError beyond).
    overlap : int or None
        Grids: cells each tile also solves beyond its borders (None: :data:`~.layout.DEFAULT_OVERLAP`, at
        most 1/16 of the smallest tile side); a path that strays less than this into the next tile and
        comes back costs no round.
    """

    name = "dask"

    def __init__(self, client: Any = None, chunks: Any = None, partitions: Any = None, partitioner: str = "bfs",
                 progress: Callable | None = None, max_rounds: int = 1_000_000, overlap: Any = None) -> None:
        self.client = client
        self.chunks = chunks
        self.overlap = overlap
        self.partitions = partitions
        self.partitioner = partitioner
        self.progress = progress
        self.max_rounds = int(max_rounds)

    def can_run(self, op: str, model: Any, method: str | None = None) -> bool | str:
        """The equilibrium by event relaxation on a Graph or GridMap (``solve_field``, ``equilibrium``); the
        dynamics, discrete rounds and queries of a running network run on ``backend='numba'``."""
        if op not in ("solve_field", "equilibrium", "batch"):
            what = {"integrate": "the ODE (bm.simulate)", "rounds": "discrete rounds of a running network",
                    "advance": "continuous time of a running network"}.get(op, f"operation {op!r}")
            return (f"backend 'dask' computes equilibria only (method 'event'); {what} is not available there: "
                    "use backend='numba'")
        if not isinstance(model, (Graph, GridMap)):
            return f"backend 'dask' runs on a Graph or GridMap, got {type(model).__name__}"
        if isinstance(model, GridMap) and model.ndim != 2:
            return f"backend 'dask' tiles 2-D grids; this grid is {model.ndim}-D: use backend='numba'"
        if op == "batch" and method not in (None, "event"):
            return (f"a batch (bm.solve_many) is solved by the exact event method; method {method!r} is not "
                    "available there (use method='event' or 'auto')")
        if isinstance(model, GridMap) and model.costs is not None:  # its tiles know unit steps only
            return "backend 'dask' runs grids without per-cell costs; a cost map runs on backend='numba'"
        if method not in (None, "event", "auto"):
            return (f"backend 'dask' computes the equilibrium by tile-local event relaxation; method {method!r} "
                    "is not available there (use method='event' or backend='numba')")
        return True

    # -------------------------------------------------------------- bm.solve entry
    def solve_field(self, model: Any, leaders: np.ndarray, method: str, *, support: FieldSupport | None = None,
                    x0: Any = None, max_rounds: int = 0) -> DaskDistanceField:
        self.check("solve_field", model, method)
        if x0 is not None:
            raise ParameterError("backend 'dask' starts from +inf (exact); x0 is not supported")
        scope = _ClientScope(self.client)
        try:
            if isinstance(model, GridMap):
                free = model.free
                cells = np.argwhere(leaders.reshape(model.shape))
                chunks = self.chunks if self.chunks is not None else _strips(model.shape, _n_workers(scope.client))
                layout = _GridLayout(model.shape, chunks, lambda r0, r1, c0, c1: free[r0:r1, c0:c1].copy(),
                                     cells, model.connectivity, model.corner_cutting, model.resolution,
                                     self.overlap)
            elif isinstance(model, Graph):
                layout = _GraphLayout(model, leaders, self._labels(model, scope.client))
            return _execute(scope, layout, model, max_rounds or self.max_rounds, self.progress, support=support)
        except BaseException:
            scope.close()
            raise

    def _labels(self, graph: Graph, client: Any) -> np.ndarray:
        parts = self.partitions
        if parts is None:
            n_workers = max(1, len(client.scheduler_info(n_workers=-1).get("workers", {})))
            parts = 2 * n_workers
        if isinstance(parts, (int, np.integer)) and not isinstance(parts, bool):
            if parts < 1:
                raise ParameterError(f"partitions must be >= 1, got {parts}")
            if parts > graph.n_nodes:
                sane = max(1, min(graph.n_nodes, 2 * _n_workers(client)))
                raise ParameterError(f"partitions={parts} exceeds the graph's {graph.n_nodes} nodes; use "
                                     f"partitions={sane} (2 per worker) or a label vector")
            return partition_graph(graph, int(parts), self.partitioner)
        labels = np.asarray(parts)
        if labels.shape != (graph.n_nodes,) or not np.issubdtype(labels.dtype, np.integer):
            raise ParameterError(f"partitions must be a part count or one integer label per node "
                                 f"(shape ({graph.n_nodes},)), got shape {labels.shape} dtype {labels.dtype}")
        return labels

    # -------------------------------------------------------------- bm.solve_many entry
    def batch(self, model: Any, leaders: list[np.ndarray], sources: np.ndarray | None = None, *,
              paths: bool = False, progress: Callable[[int], None] | None = None) -> BatchResult:
        """Independent problems spread over the workers (:mod:`.batch`: the model scattered once, chunks of
        problems solved by the numba kernels); the client as for :meth:`solve_field`. Without one the call
        starts ``local_cluster(threads=True)``: one worker in this process, a thread per core. It starts in
        0.05 s where worker processes take 4-5 s and 2 s more to load the kernels, which this process holds
        already (186 problems on Berlin_0_256: 0.2-0.3 s in all against 8-9 s), and spends a third to a half of their
        CPU besides the tasks (``python -m benchmarks.bench_batch``)."""
        from distributed import Client

        from .batch import solve_batch
        from .cluster import local_cluster

        self.check("batch", model, "event")
        if self.client is None:
            with local_cluster(threads=True) as cluster, Client(cluster) as client:
                return solve_batch(client, model, leaders, sources, paths=paths, progress=progress)
        scope = _ClientScope(self.client)
        try:
            return solve_batch(scope.client, model, leaders, sources, paths=paths, progress=progress)
        finally:
            scope.close()

    # -------------------------------------------------------------- Engine protocol
    def equilibrium(self, model: Any, leaders: np.ndarray, method: str, *, x0: Any = None, max_rounds: int = 0,
                    **_: Any) -> RelaxResult:
        """Engine interface: solve and gather the flat states (for callers that want numpy)."""
        field = self.solve_field(model, leaders, method, x0=x0, max_rounds=max_rounds)
        x = field.gather().ravel()
        return RelaxResult(x, "event", rounds=field.rounds, info=dict(field.info))


def _strips(shape: tuple[int, int], n_workers: int) -> tuple:
    """Default tiles of a map held in memory: one row strip per worker (the fewest borders, so the fewest
    rounds; a winding map crosses every border many times)."""
    rows = -(-shape[0] // max(1, n_workers))
    return (rows, shape[1])


def _execute(scope: _ClientScope, layout: Any, model: Any, max_rounds: int, progress: Callable | None,
             out: Any = None, support: FieldSupport | None = None, fits_here: bool = True) -> DaskDistanceField:
    n_workers = _n_workers(scope.client)
    if layout.kind == "grid":
        side = max(1024, -(-max(layout.shape) // max(1, n_workers)))
        plan = check_plan(layout, n_workers, "chunks", f"chunks of about {side} cells or more (the default: "
                          "one strip per worker)", fits_here)
    else:
        plan = check_plan(layout, n_workers, "partitions", f"partitions={2 * n_workers} (2 per worker)", fits_here)
    run = _Run(scope.client, layout)
    info = run.solve(max_rounds, progress, plan)
    info["dashboard"] = getattr(scope.client, "dashboard_link", None)
    if layout.kind == "grid":
        info["tile_shape"] = layout.tile_shape()
        info["overlap"] = layout.overlap
        info["n_tiles"] = layout.n_tiles
    mem = run.client.gather([run.client.submit(_input_bytes, s, pure=False)
                             for s in run.static.values()]) if run.static else [0]
    info["max_task_input_bytes"] = int(max(mem))
    if out is not None:
        info["bytes_written"] = _write_zarr(run, out)
    if scope.owned is not None and out is None:
        run.gather_all()
        scope.close()
    return DaskDistanceField(run, info, model=model, scope=scope, support=support)


def _input_bytes(static: P.PartStatic) -> int:
    return static.input_bytes


def _write_zarr(run: _Run, arr: Any) -> None:
    lay = run.layout
    place = run._placement()
    futs = []
    for pid in lay.pids:
        rows, cols = lay.bounds(pid)
        w = place.get(pid)
        futs.append(run.client.submit(P.write_tile_zarr, run.state.get(pid), lay.geom(pid), arr, rows, cols,
                                      key=run._key("zarr", pid), workers=[w] if w else None,
                                      allow_other_workers=True))
    return int(sum(run.client.gather(futs)))   # bytes written: ints only, nothing of the field


# ============================================================================= grids beyond memory
def solve_grid(free: Any, destinations: Any, *, connectivity: int = 8, corner_cutting: bool = False,
               resolution: float = 1.0, client: Any = None, chunks: Any = None, out: Any = None,
               progress: Callable | None = None, max_rounds: int = 1_000_000,
               dtype: Any = None, overlap: Any = None) -> DaskDistanceField:
    """Distances to the nearest destination on a grid given as a numpy, Dask or Zarr free mask.

    The map is never loaded whole: each tile task reads only its tile and a one-cell halo (from the Zarr
    store itself when ``free`` is a Zarr array), and the result stays on the cluster (or goes to ``out``).

    Parameters
    ----------
    free : numpy.ndarray, dask.array.Array or zarr.Array (bool, True = free)
    destinations : (row, col) cell or sequence of cells
    connectivity, corner_cutting, resolution
        Movement rules, as in :class:`~biasedmin.GridMap`.
    client : Client, address or None
        None starts a LocalCluster for the call (the result is then gathered before it closes).
    chunks : tile shape; default: the Zarr/Dask chunking of ``free`` if it has one, else
        :data:`DEFAULT_TILE`.
    out : zarr.Array, optional
        A float32 or float64 array of the map's shape, chunked by the tiles, that receives the distances:
        each worker writes its own tiles (nothing is gathered here). Integer arrays are refused.
    progress : callable, optional
        Called after every round with a dict (round, active_parts, parts, boundary_changed, bytes_moved,
        updates, seconds, overhead_seconds, estimate).
    max_rounds : int
    dtype : {None, "float64", "float32"}
        The states' float type; float32 halves the memory of huge maps (exact while distances stay below
        2**24 steps). None: ``out``'s dtype if given, else float64.
    overlap : int or None
        Cells each tile also solves (and reads) beyond its borders; see :class:`DaskEngine`.

    Returns
    -------
    DaskDistanceField

    Examples
    --------
    >>> import os, tempfile, zarr
    >>> from distributed import Client
    >>> from biasedmin.engines.dask.engine import solve_grid
    >>> client = Client(processes=False, dashboard_address=None)
    >>> path = os.path.join(tempfile.mkdtemp(), "map.zarr")  # real maps: (4096, 4096) in (1024, 1024) chunks
    >>> z = zarr.create_array(path, shape=(64, 64), chunks=(16, 16), dtype=bool)
    >>> z[:] = True
    >>> field = solve_grid(z, [(0, 0)], client=client)  # each tile task reads only its chunk and a halo
    >>> round(float(field.distances[-1, -1].compute()), 6)  # 63 diagonal steps
    89.095454
    >>> client.close()
    """
    connectivity = check_connectivity(connectivity)
    shape = tuple(int(v) for v in getattr(free, "shape", ()))
    if len(shape) != 2 or 0 in shape:
        raise MapFormatError(f"a grid's free mask must be 2-D and non-empty, got shape {shape}")
    kind = _array_kind(free)
    _check_mask(free, kind)
    dt = _check_out_dtype(out, dtype)
    if chunks is None and kind in ("zarr", "dask"):
        chunks = tuple(int(v) for v in free.chunks) if kind == "zarr" else free.chunks
    cells = np.asarray(check_cells(destinations, shape, free, "destination"), dtype=np.int64)
    layout = _GridLayout(shape, chunks, None, cells, connectivity, corner_cutting, float(resolution), overlap)
    layout.dtype = dt.name
    if out is not None:
        oc = tuple(getattr(out, "chunks", ()))
        if tuple(out.shape) != shape or (oc and (any(set(layout.row_chunks[:-1]) - {oc[0]})
                                                 or any(set(layout.col_chunks[:-1]) - {oc[1]}))):
            raise ParameterError(f"out must have shape {shape} and chunks equal to the tiles {layout.tile_shape()}")
    scope = _ClientScope(client)
    try:
        if kind == "zarr":
            def window(r0: int, r1: int, c0: int, c1: int) -> Any:
                return ("zarr", free)
        elif kind == "dask":
            def window(r0: int, r1: int, c0: int, c1: int) -> Any:
                return scope.client.compute(free[r0:r1, c0:c1])
        else:
            arr = np.asarray(free)

            def window(r0: int, r1: int, c0: int, c1: int) -> Any:
                return arr[r0:r1, c0:c1].copy()
        layout.window = window
        fits = kind == "numpy" or fits_in_memory(shape[0] * shape[1])
        return _execute(scope, layout, None, max_rounds, progress, out=out, fits_here=fits)
    except BaseException:
        scope.close()
        raise


def _check_mask(free: Any, kind: str) -> None:
    """A free mask is bool or numbers with 0 = blocked; NaN is neither (refused here for in-memory masks,
    by each tile task for Zarr/Dask ones, which the client never reads whole)."""
    dt = np.dtype(getattr(free, "dtype", bool))
    if dt.kind not in "biuf":
        raise MapFormatError(f"the free mask must be bool (True = free) or numeric 0/1, got dtype {dt}")
    if kind == "numpy" and dt.kind == "f" and np.isnan(np.asarray(free)).any():
        raise MapFormatError("the free mask holds NaN: a mask must be bool (True = free) or 0/1 numbers, "
                             "with no NaN (NaN is neither free nor blocked)")


def _check_out_dtype(out: Any, dtype: Any) -> np.dtype:
    """The states' dtype from ``dtype`` and ``out``; refuses integer outputs (they would store 127 for
    12279) and a float32 ``out`` for float64 states (it would round them)."""
    if dtype is not None:
        try:
            dt = np.dtype(dtype)
        except TypeError:
            dt = None
        if dt not in (np.dtype(np.float64), np.dtype(np.float32)):
            raise ParameterError(f"dtype must be float64 or float32, got {dtype!r}")
    if out is None:
        return dt if dtype is not None else np.dtype(np.float64)
    odt = np.dtype(out.dtype)
    if odt not in (np.dtype(np.float64), np.dtype(np.float32)):
        raise ParameterError(f"out must be a float64 or float32 array (distances, inf where unreachable), got "
                             f"dtype {odt}: an integer array cannot hold them")
    if dtype is None:
        return odt
    if odt.itemsize < dt.itemsize:
        raise ParameterError(f"out has dtype {odt} but dtype={dt.name}: it would round the distances; "
                             "create out as float64 or pass dtype='float32'")
    return dt
def _array_kind(free: Any) -> str:
    mod = type(free).__module__
    if mod.startswith("zarr"):
        return "zarr"
    if mod.startswith("dask"):
        return "dask"
    return "numpy"


def make_engine(**options: Any) -> DaskEngine:
    """Factory used by ``get_engine("dask", **options)``."""
    try:
        import distributed  # noqa: F401
    except ImportError as exc:  # pragma: no cover - exercised only without the extra
        raise ParameterError(f"backend 'dask' needs dask[distributed] (pip install 'biasedmin[dask]'): {exc}") from None
    return DaskEngine(**options)

