"""Scale-out engine: BMC on Dask, by local solves on tiles/partitions and halo exchange.

BMC is local: a node reads only its neighbours. This engine cuts the network into *parts* (rectangular
tiles of a grid, node partitions of a graph). A global *round* runs one task per part whose halo changed:
the task takes the neighbouring parts' boundary states as fixed ghost values and relaxes its part to the
local fixed point with the same numba kernel the single-process engine uses (an exact multi-source event
relax, restarted from the previous round's states), then returns the states its neighbours read. Rounds
repeat until no boundary state drops: then every part is at its fixed point with the true halo, which is
the global equilibrium (the unique solution of the Bellman equations), bit for bit what the numba engine
computes. The number of rounds is about the number of part borders the longest shortest path crosses.

Part states stay on the workers between rounds (Dask futures); only boundary strips move. Because every
round is an ordinary Dask task with its inputs as dependencies, a worker that dies mid-solve loses nothing
for good: the scheduler recomputes the lost states from their lineage.

Modules: :mod:`.layout` (tiles and graph partitions), :mod:`.parts` (what the worker tasks run),
:mod:`.field` (the distributed result), this one (the cluster, the rounds and the engine).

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

__all__ = ["DaskEngine", "DaskDistanceField", "solve_grid", "make_engine", "partition_graph", "DEFAULT_TILE"]

# ============================================================================= client scope
class _ClientScope:
    """An existing Client, a scheduler address, or a LocalCluster started (and closed) for one call."""

    def __init__(self, client: Any) -> None:
        from distributed import Client

        self.owned = None
        if client is None:
            from distributed import LocalCluster

            self.owned = LocalCluster(threads_per_worker=1, processes=True, dashboard_address=":0")
            self.client = Client(self.owned)
        elif isinstance(client, str):
            self.client = Client(client)
        elif isinstance(client, Client):
            self.client = client
        else:
            raise ParameterError(f"client must be a dask.distributed.Client, an address or None, got {client!r}")

    def close(self) -> None:
        if self.owned is not None:
            self.client.close()
            self.owned.close()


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

    def solve(self, max_rounds: int, progress: Callable | None) -> dict:
        client, lay = self.client, self.layout
        active = set(lay.leader_parts())
        hist: dict[str, list] = {"active": [], "changed": [], "bytes": [], "updates": [], "seconds": [],
                                 "task_seconds": []}
        bsize: dict = {}
        t_all = time.perf_counter()
        r = 0
        while active:
            if r >= max_rounds:
                raise ConvergenceError(f"dask engine: boundaries still changing after {r} rounds; raise max_rounds")
            t0 = time.perf_counter()
            futs = []
            moved = 0
            for p in sorted(active):
                if p not in self.static:
                    fn, *args = lay.static_task(p)
                    self.static[p] = client.submit(fn, *args, key=self._key("static", p))
                inc = [self.bnd[q] for q in lay.sources(p) if q in self.bnd]
                moved += sum(bsize[q] for q in lay.sources(p) if q in self.bnd)
                s = client.submit(P.relax, self.state.get(p), self.static[p], inc, key=self._key("relax", p, r))
                b = client.submit(P.boundary, s, p, key=self._key("boundary", p, r))
                self.state[p] = s
                futs.append((p, b))
            results = client.gather([b for _, b in futs])
            nxt: set = set()
            changed = updates = 0
            busy = 0.0
            for (p, b), res in zip(futs, results, strict=True):
                self.bnd[p] = b
                bsize[p] = res.nbytes
                moved += res.nbytes   # gathered by the client for the convergence test
                nxt.update(res.changed)
                changed += sum(res.changed.values())
                updates += res.updates
                busy += res.seconds
            dt = time.perf_counter() - t0
            for k, v in (("active", len(futs)), ("changed", changed), ("bytes", moved), ("updates", updates),
                         ("seconds", dt), ("task_seconds", busy)):
                hist[k].append(v)
            if progress is not None:
                progress({"round": r + 1, "active_parts": len(futs), "boundary_changed": changed,
                          "bytes_moved": moved, "updates": updates, "seconds": dt})
            active = nxt
            r += 1
        return {"rounds": r, "active_parts_per_round": hist["active"], "boundary_changed_per_round": hist["changed"],
                "bytes_moved_per_round": hist["bytes"], "updates_per_round": hist["updates"],
                "seconds_per_round": hist["seconds"], "task_seconds_per_round": hist["task_seconds"],
                "bytes_moved": int(sum(hist["bytes"])),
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
        Called after every round with a dict (round, active_parts, boundary_changed, bytes_moved, ...).
    max_rounds : int
        Bound on global rounds (ConvergenceError beyond).
    """

    name = "dask"

    def __init__(self, client: Any = None, chunks: Any = None, partitions: Any = None, partitioner: str = "bfs",
                 progress: Callable | None = None, max_rounds: int = 1_000_000) -> None:
        self.client = client
        self.chunks = chunks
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
                layout = _GridLayout(model.shape, self.chunks, lambda r0, r1, c0, c1: free[r0:r1, c0:c1].copy(),
                                     cells, model.connectivity, model.corner_cutting, model.resolution)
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
        problems solved by the numba kernels); the client as for :meth:`solve_field`."""
        from .batch import solve_batch

        self.check("batch", model, "event")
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


def _execute(scope: _ClientScope, layout: Any, model: Any, max_rounds: int, progress: Callable | None,
             out: Any = None, support: FieldSupport | None = None) -> DaskDistanceField:
    run = _Run(scope.client, layout)
    info = run.solve(max_rounds, progress)
    info["dashboard"] = getattr(scope.client, "dashboard_link", None)
    if layout.kind == "grid":
        info["tile_shape"] = layout.tile_shape()
        info["n_tiles"] = layout.n_tiles
    mem = run.client.gather([run.client.submit(_input_bytes, s, pure=False)
                             for s in run.static.values()]) if run.static else [0]
    info["max_task_input_bytes"] = int(max(mem))
    if out is not None:
        _write_zarr(run, out)
    if scope.owned is not None:
        run.gather_all()
        scope.close()
    return DaskDistanceField(run, info, model=model, scope=scope, support=support)


def _input_bytes(static: P.PartStatic) -> int:
    return static.input_bytes


def _write_zarr(run: _Run, arr: Any) -> None:
    lay = run.layout
    futs = []
    for pid in lay.pids:
        rows, cols = lay.bounds(pid)
        futs.append(run.client.submit(P.write_tile_zarr, run.state.get(pid), lay.hw(pid), arr, rows, cols,
                                      key=run._key("zarr", pid)))
    run.client.gather(futs)


# ============================================================================= grids beyond memory
def solve_grid(free: Any, destinations: Any, *, connectivity: int = 8, corner_cutting: bool = False,
               resolution: float = 1.0, client: Any = None, chunks: Any = None, out: Any = None,
               progress: Callable | None = None, max_rounds: int = 1_000_000) -> DaskDistanceField:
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
        A float64 array of the map's shape, chunked by the tiles, that receives the distances.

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
    if chunks is None and kind in ("zarr", "dask"):
        chunks = tuple(int(v) for v in free.chunks) if kind == "zarr" else free.chunks
    cells = np.asarray(check_cells(destinations, shape, free, "destination"), dtype=np.int64)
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
        layout = _GridLayout(shape, chunks, window, cells, connectivity, corner_cutting, float(resolution))
        layout.resolution = float(resolution)
        if out is not None:
            oc = tuple(getattr(out, "chunks", ()))
            if tuple(out.shape) != shape or (oc and (any(set(layout.row_chunks[:-1]) - {oc[0]})
                                                     or any(set(layout.col_chunks[:-1]) - {oc[1]}))):
                raise ParameterError(f"out must have shape {shape} and chunks equal to the tiles {layout.tile_shape()}")
        model = None
        return _execute(scope, layout, model, max_rounds, progress, out=out)
    except BaseException:
        scope.close()
        raise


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

