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

Entry points: ``bm.solve(model, dest, backend="dask", client=..., chunks=..., partitions=...)`` and
:func:`solve_grid` for free masks given as numpy, Dask or Zarr arrays (maps larger than memory). Both return
a :class:`DaskDistanceField` whose ``distances`` is a Dask array and whose :meth:`~DaskDistanceField.path`
follows parents across parts without gathering the field.
"""

from __future__ import annotations

import math
import time
import uuid
from collections.abc import Callable
from typing import Any

import numpy as np

from ...errors import ConvergenceError, DestinationError, MapFormatError, ParameterError, UnreachableError
from ...graph import Graph
from ...grid import DIRECTIONS, GridMap
from ..base import RelaxResult
from . import parts as P

__all__ = ["DaskEngine", "DaskDistanceField", "solve_grid", "make_engine", "DEFAULT_TILE"]

_UNIT_COSTS = np.array([1.0] * 4 + [math.sqrt(2)] * 4)

#: default tile side (cells) for grids: large enough that a task's work dwarfs Dask's ~1-4 ms per task
DEFAULT_TILE = 2048


# ============================================================================= part layouts (client side)
class _GridLayout:
    """Rectangular tiles of an H x W grid; part id = (tile row, tile col)."""

    kind = "grid"

    def __init__(self, shape: tuple[int, int], chunks: Any, window: Callable[[int, int, int, int], Any],
                 leader_cells: np.ndarray, connectivity: int, corner_cutting: bool, resolution: float) -> None:
        self.shape = (int(shape[0]), int(shape[1]))
        self.row_chunks, self.col_chunks = _normalize_chunks(chunks, self.shape)
        self.row_bounds = np.concatenate([[0], np.cumsum(self.row_chunks)]).astype(np.int64)
        self.col_bounds = np.concatenate([[0], np.cumsum(self.col_chunks)]).astype(np.int64)
        self.n_tiles = (len(self.row_chunks), len(self.col_chunks))
        self.window = window
        self.connectivity, self.corner_cutting, self.resolution = connectivity, corner_cutting, resolution
        cells = np.asarray(leader_cells, dtype=np.int64).reshape(-1, 2)
        ta = np.searchsorted(self.row_bounds, cells[:, 0], side="right") - 1
        tb = np.searchsorted(self.col_bounds, cells[:, 1], side="right") - 1
        self.leader_cells = cells
        self._leaders_by_tile: dict[tuple[int, int], np.ndarray] = {}
        for key in set(zip(ta.tolist(), tb.tolist(), strict=True)):
            sel = (ta == key[0]) & (tb == key[1])
            self._leaders_by_tile[key] = cells[sel]
        self._leader_flat = set((cells[:, 0] * self.shape[1] + cells[:, 1]).tolist())

    @property
    def pids(self) -> list:
        return [(a, b) for a in range(self.n_tiles[0]) for b in range(self.n_tiles[1])]

    def leader_parts(self) -> set:
        return set(self._leaders_by_tile)

    def _neighbour_dirs(self, pid: tuple[int, int]) -> list:
        a, b = pid
        return [(da, db) for da, db in P.TILE_DIRS
                if 0 <= a + da < self.n_tiles[0] and 0 <= b + db < self.n_tiles[1]]

    def sources(self, pid: tuple[int, int]) -> list:
        return [(pid[0] + da, pid[1] + db) for da, db in self._neighbour_dirs(pid)]

    def bounds(self, pid: tuple[int, int]) -> tuple[tuple[int, int], tuple[int, int]]:
        a, b = pid
        return ((int(self.row_bounds[a]), int(self.row_bounds[a + 1])),
                (int(self.col_bounds[b]), int(self.col_bounds[b + 1])))

    def hw(self, pid: tuple[int, int]) -> tuple[int, int]:
        return int(self.row_chunks[pid[0]]), int(self.col_chunks[pid[1]])

    def static_task(self, pid: tuple[int, int]) -> tuple:
        rows, cols = self.bounds(pid)
        er0, er1 = max(rows[0] - 1, 0), min(rows[1] + 1, self.shape[0])
        ec0, ec1 = max(cols[0] - 1, 0), min(cols[1] + 1, self.shape[1])
        lead = self._leaders_by_tile.get(pid, np.zeros((0, 2), np.int64))
        return (P.grid_tile_static, pid, self.window(er0, er1, ec0, ec1), rows, cols, self.shape,
                self._neighbour_dirs(pid), self.connectivity, self.corner_cutting, self.resolution, lead)

    # node <-> (part, local id)
    def locate(self, node: Any) -> tuple[tuple[int, int], int]:
        r, c = (int(v) for v in node)
        if not (0 <= r < self.shape[0] and 0 <= c < self.shape[1]):
            raise DestinationError(f"cell {(r, c)} is outside the map (rows 0..{self.shape[0] - 1}, "
                                   f"cols 0..{self.shape[1] - 1})")
        a = int(np.searchsorted(self.row_bounds, r, side="right") - 1)
        b = int(np.searchsorted(self.col_bounds, c, side="right") - 1)
        w = int(self.col_chunks[b])
        return (a, b), (r - int(self.row_bounds[a]) + 1) * (w + 2) + (c - int(self.col_bounds[b]) + 1)

    def to_global(self, pid: tuple[int, int], local: np.ndarray) -> list:
        w = int(self.col_chunks[pid[1]])
        r = local // (w + 2) - 1 + int(self.row_bounds[pid[0]])
        c = local % (w + 2) - 1 + int(self.col_bounds[pid[1]])
        return list(zip(r.tolist(), c.tolist(), strict=True))

    def is_leader(self, node: Any) -> bool:
        return node[0] * self.shape[1] + node[1] in self._leader_flat

    @property
    def n_states(self) -> int:
        return self.shape[0] * self.shape[1]

    def tile_shape(self) -> tuple[int, int]:
        return int(max(self.row_chunks)), int(max(self.col_chunks))


class _GraphLayout:
    """Node partitions of a CSR graph; part id = partition number; local ids = own nodes, then ghosts."""

    kind = "graph"

    def __init__(self, graph: Graph, leaders: np.ndarray, labels: np.ndarray) -> None:
        import scipy.sparse as sp

        n = graph.n_nodes
        self.n = n
        labels = np.asarray(labels, dtype=np.int64)
        uniq, labels = np.unique(labels, return_inverse=True)
        self.n_parts = int(uniq.shape[0])
        self.part_of = labels
        A = sp.csr_matrix((graph.weights, graph.indices, graph.indptr), shape=(n, n))
        order = np.argsort(labels, kind="stable")
        counts = np.bincount(labels, minlength=self.n_parts)
        starts = np.concatenate([[0], np.cumsum(counts)])
        self.own = [np.sort(order[starts[p]:starts[p + 1]]) for p in range(self.n_parts)]
        loc = np.full(n, -1, dtype=np.int64)
        self._specs: list[tuple] = []
        self._sources: list[list[int]] = []
        recv_all: list[dict] = []
        ghosts_all: list[np.ndarray] = []
        for p in range(self.n_parts):
            own = self.own[p]
            sub = A[own]
            cols = sub.indices
            ghosts = np.setdiff1d(np.unique(cols), own, assume_unique=True)
            gid = np.concatenate([own, ghosts])
            loc[gid] = np.arange(gid.shape[0])
            n_loc = gid.shape[0]
            indptr = np.concatenate([sub.indptr.astype(np.int64), np.full(ghosts.shape[0], sub.indptr[-1], np.int64)])
            fwd = sp.csr_matrix((sub.data.astype(np.float64), loc[cols].astype(np.int32), indptr),
                                shape=(n_loc, n_loc))
            rev = fwd.T.tocsr()
            rev.sort_indices()
            owner = labels[ghosts]
            recv = {int(q): loc[ghosts[owner == q]] for q in np.unique(owner)}
            self._sources.append(sorted(recv))
            recv_all.append(recv)
            ghosts_all.append(ghosts)
            lead_local = loc[own[leaders[own]]]
            self._specs.append((gid, own.shape[0], _csr(fwd), _csr(rev), lead_local.astype(np.int64)))
            loc[gid] = -1
        # send lists: what part q sends to reader p = q's own nodes among p's ghosts, in p's ghost order
        sends: list[dict] = [{} for _ in range(self.n_parts)]
        for p in range(self.n_parts):
            owner = labels[ghosts_all[p]]
            for q in recv_all[p]:
                g = ghosts_all[p][owner == q]
                sends[q][p] = np.searchsorted(self.own[q], g).astype(np.int64)
        self._recv, self._send = recv_all, sends
        self._leader_parts = set(np.unique(labels[leaders]).tolist())
        self._leaders = leaders

    @property
    def pids(self) -> list:
        return list(range(self.n_parts))

    def leader_parts(self) -> set:
        return self._leader_parts

    def sources(self, pid: int) -> list:
        return self._sources[pid]

    def static_task(self, pid: int) -> tuple:
        gid, n_own, fwd, rev, lead = self._specs[pid]
        return (P.graph_part_static, pid, gid, n_own, fwd, rev, lead, self._recv[pid], self._send[pid])

    def locate(self, node: Any) -> tuple[int, int]:
        i = int(node)
        if not 0 <= i < self.n:
            raise DestinationError(f"node {i} is out of range: the graph has nodes 0..{self.n - 1}")
        p = int(self.part_of[i])
        return p, int(np.searchsorted(self.own[p], i))

    def to_global(self, pid: int, local: np.ndarray) -> list:
        return self._specs[pid][0][local].tolist()

    def is_leader(self, node: Any) -> bool:
        return bool(self._leaders[int(node)])

    @property
    def n_states(self) -> int:
        return self.n


def _csr(m: Any) -> tuple:
    return (m.indptr.astype(np.int64), m.indices.astype(np.int32), m.data.astype(np.float64))


def _normalize_chunks(chunks: Any, shape: tuple[int, int]) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """Tile sizes per axis from an int, an (int, int), or explicit Dask-style ((rows...), (cols...))."""
    if chunks is None or chunks == "auto":
        chunks = DEFAULT_TILE
    if isinstance(chunks, (int, np.integer)) and not isinstance(chunks, bool):
        chunks = (int(chunks), int(chunks))
    try:
        a, b = chunks
    except (TypeError, ValueError):
        raise ParameterError(f"chunks must be an int, (rows, cols) or per-axis tile sizes, got {chunks!r}") from None
    out = []
    for spec, n, name in ((a, shape[0], "rows"), (b, shape[1], "cols")):
        if isinstance(spec, (int, np.integer)) and not isinstance(spec, bool):
            if spec < 1:
                raise ParameterError(f"chunks: tile {name} must be >= 1, got {spec}")
            s = min(int(spec), n)
            out.append(tuple([s] * (n // s) + ([n % s] if n % s else [])))
        else:
            sizes = tuple(int(v) for v in spec)
            if sum(sizes) != n or min(sizes) < 1:
                raise ParameterError(f"chunks: tile {name} {sizes} must be positive and sum to {n}")
            out.append(sizes)
    return out[0], out[1]


# ============================================================================= graph partitioning
def partition_graph(graph: Graph, n_parts: int, method: str = "bfs") -> np.ndarray:
    """Partition labels (0..n_parts-1) for a graph's nodes.

    ``"bfs"`` (default) cuts a breadth-first (reverse Cuthill-McKee) order into equal contiguous pieces:
    each part is a band of consecutive BFS levels, so shortest paths cross few part borders.
    ``"range"`` cuts the node ids into contiguous ranges.

    Examples
    --------
    >>> import biasedmin as bm
    >>> from biasedmin.engines.dask.engine import partition_graph
    >>> g = bm.Graph.from_edges(range(5), range(1, 6), [1.0] * 5)
    >>> partition_graph(g, 2, "range").tolist()
    [0, 0, 0, 1, 1, 1]
    """
    n = graph.n_nodes
    k = max(1, min(int(n_parts), n))
    if method == "range":
        order = np.arange(n)
    elif method == "bfs":
        import scipy.sparse as sp
        from scipy.sparse.csgraph import reverse_cuthill_mckee

        A = sp.csr_matrix((np.ones_like(graph.weights), graph.indices, graph.indptr), shape=(n, n))
        order = np.asarray(reverse_cuthill_mckee((A + A.T).tocsr(), symmetric_mode=True))
    else:
        raise ParameterError(f"unknown partition method {method!r}; choose 'bfs' or 'range'")
    labels = np.empty(n, dtype=np.int64)
    labels[order] = (np.arange(n) * k) // n
    return labels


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


# ============================================================================= the result
class DaskDistanceField:
    """The equilibrium computed by the Dask engine, kept distributed.

    Attributes
    ----------
    distances : dask.array.Array
        Grid-shaped (or one entry per graph node) distances, a lazy Dask array over the part results;
        ``.compute()`` (or :meth:`gather`) brings it to this process, ``.to_zarr`` writes it.
    rounds : int
        Global rounds (halo exchanges) until no boundary state changed.
    info : dict
        Diagnostics: ``boundary_changed_per_round``, ``bytes_moved_per_round``, ``active_parts_per_round``,
        ``updates_per_round``, ``seconds_per_round``, ``parts``, ``tile_shape`` (grids), ``dashboard``.

    Examples
    --------
    >>> import numpy as np, biasedmin as bm
    >>> from distributed import Client
    >>> client = Client(processes=False, dashboard_address=None)  # in-process; or a cluster's address
    >>> grid = bm.GridMap(np.ones((64, 64), bool))
    >>> field = bm.solve(grid, (0, 0), backend="dask", client=client, chunks=16)
    >>> field.path((63, 63))[-1], field.rounds
    ((0, 0), 8)
    >>> client.close()
    """

    method = "event"
    backend = "dask"
    converged = True
    residual = 0.0

    def __init__(self, run: _Run, info: dict, model: Any = None, scope: _ClientScope | None = None) -> None:
        self._run = run
        self._layout = run.layout
        self.model = model
        self.info = info
        self.rounds = int(info["rounds"])
        self._scope = scope
        self._distances = None

    @property
    def client(self) -> Any:
        return None if self._run.local else self._run.client

    @property
    def shape(self) -> tuple[int, ...]:
        lay = self._layout
        return lay.shape if lay.kind == "grid" else (lay.n,)

    @property
    def distances(self) -> Any:
        if self._distances is None:
            self._distances = self._assemble()
        return self._distances

    def _assemble(self) -> Any:
        import dask.array as da

        lay, run = self._layout, self._run
        if lay.kind == "grid":
            rows = []
            for a in range(lay.n_tiles[0]):
                row = []
                for b in range(lay.n_tiles[1]):
                    pid, hw = (a, b), lay.hw((a, b))
                    if pid not in run.state:
                        row.append(da.full(hw, np.inf, chunks=hw))
                    else:
                        blk = run.part_array(pid, P.tile_interior, hw)
                        row.append(da.from_array(blk, chunks=hw) if run.local
                                   else da.from_delayed(blk, hw, dtype=np.float64))
                rows.append(row)
            return da.block(rows)
        blocks, order = [], []
        for p in lay.pids:
            n_own = lay.own[p].shape[0]
            if p not in run.state:
                blocks.append(da.full((n_own,), np.inf, chunks=n_own))
            else:
                blk = run.part_array(p, P.part_own_values, n_own)
                blocks.append(da.from_array(blk, chunks=n_own) if run.local
                              else da.from_delayed(blk, (n_own,), dtype=np.float64))
            order.append(lay.own[p])
        perm = np.concatenate(order)
        arr = da.concatenate(blocks)
        if np.array_equal(perm, np.arange(perm.shape[0])):
            return arr
        inv = np.empty_like(perm)
        inv[perm] = np.arange(perm.shape[0])
        return arr[inv]

    def gather(self) -> np.ndarray:
        """The whole distance array in this process (numpy)."""
        return np.asarray(self.distances.compute())

    def to_field(self) -> Any:
        """A plain :class:`~biasedmin.DistanceField` (gathers the distances; needs the in-memory model)."""
        from ...field import DistanceField

        if self.model is None:
            raise ParameterError("to_field() needs the in-memory model; use gather() for the distances")
        from ..._validation import leaders_mask

        x = self.gather().ravel()
        leaders = leaders_mask(self.model, self.leader_nodes)
        return DistanceField(self.model, x, leaders, method="event", backend="dask", rounds=self.rounds,
                             info=dict(self.info))

    def distance(self, source: Any) -> float:
        """Distance from ``source`` to the nearest destination (one value fetched from its part)."""
        if getattr(self.model, "labels", None) is not None:
            from ..._validation import node_index

            source = node_index(self.model, source, "source")
        pid, local = self._layout.locate(source)
        if pid not in self._run.state:
            return math.inf
        return self._run.call(P.value_at, self._run.state[pid], local)

    def path(self, source: Any) -> list:
        """One shortest path from ``source`` (the exact argmin at each step, as the numba engine's trace).

        Each part the path crosses traces its own stretch on its worker; only the path comes back.

        Raises
        ------
        UnreachableError
            If no destination can be reached from ``source``.
        """
        lay, run = self._layout, self._run
        labels = getattr(self.model, "labels", None)
        key = source
        if labels is not None:
            from ..._validation import node_index

            source = node_index(self.model, source, "source")
        pid, local = lay.locate(source)
        if self.model is not None and lay.kind == "grid":
            self.model.check_cell(source, "source")
        if pid not in run.state or not math.isfinite(self.distance(key)):
            raise UnreachableError(f"source {tuple(source) if lay.kind == 'grid' else key!r} cannot reach any "
                                   "destination (distance inf)")
        out: list = []
        while True:
            nodes, ok = run.call(P.trace_local, run.state[pid], run.static[pid], local)
            keys = lay.to_global(pid, np.asarray(nodes)) if nodes.size else []
            out.extend(keys if not out else keys[1:])
            if ok:
                return out if labels is None else [labels[int(j)] for j in out]
            if nodes.size == 0 or len(out) > lay.n_states or lay.locate(keys[-1])[0] not in run.state:
                # every exact argmin already on the path (weights below the distances' resolution), or a field
                # that is not an equilibrium: the in-memory field walks by hop depth or says which
                return self.to_field().path(key)
            pid, local = lay.locate(keys[-1])

    def destination(self, source: Any) -> Any:
        """The destination reached by :meth:`path` from ``source``."""
        return self.path(source)[-1]

    @property
    def leader_nodes(self) -> list:
        """The destinations: (row, col) cells on a grid, node ids on a graph."""
        lay = self._layout
        if lay.kind == "grid":
            return [tuple(c) for c in lay.leader_cells.tolist()]
        return np.flatnonzero(lay._leaders).tolist()

    def path_length(self, path: list) -> float:
        """Sum of the move costs along ``path`` (checks that every step is a legal move or edge)."""
        lay = self._layout
        if lay.kind == "graph":
            from ...field import path_length

            return path_length(self.model, path)
        p = np.asarray(path, dtype=np.int64).reshape(-1, 2)
        step = np.diff(p, axis=0)
        if np.any(np.abs(step).max(axis=1, initial=0) != 1):
            raise ValueError("consecutive cells of the path are not neighbours")
        k = np.argmax((DIRECTIONS[None, :, :] == step[:, None, :]).all(axis=2), axis=1)
        if self.model is not None:
            legal = (self.model.moves[p[:-1, 0], p[:-1, 1]] >> k.astype(np.uint8)) & 1
            if not legal.all():
                a = int(np.flatnonzero(legal == 0)[0])
                raise ValueError(f"{tuple(p[a])} -> {tuple(p[a + 1])} is not a legal move")
        total = 0.0
        for c in (_UNIT_COSTS[k] * lay.resolution)[::-1].tolist():  # from the destination end, as BMC sums
            total = c + total
        return total

    def memory_per_worker(self) -> dict:
        """Bytes of part data (static + one state vector) held by each worker."""
        return self._run.memory_report()

    def close(self) -> None:
        """Release the part states on the cluster."""
        self._run.state.clear()
        self._run.static.clear()
        self._run.bnd.clear()
        self._distances = None

    def __repr__(self) -> str:
        return (f"DaskDistanceField(shape={self.shape}, rounds={self.rounds}, parts={self.info.get('parts')}, "
                f"local={self._run.local})")


# ============================================================================= the engine
class DaskEngine:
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

    # -------------------------------------------------------------- bm.solve entry
    def solve_field(self, model: Any, leaders: np.ndarray, method: str, *, x0: Any = None,
                    max_rounds: int = 0, **_: Any) -> DaskDistanceField:
        if method not in ("event", "auto"):
            raise ParameterError(f"backend 'dask' computes the equilibrium by tile-local event relaxation; method "
                                 f"{method!r} is not available there (use method='event' or backend='numba')")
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
            else:
                raise ParameterError(f"expected a Graph or GridMap, got {type(model).__name__}")
            return _execute(scope, layout, model, max_rounds or self.max_rounds, self.progress)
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

    # -------------------------------------------------------------- Engine protocol
    def equilibrium(self, model: Any, leaders: np.ndarray, method: str, **options: Any) -> RelaxResult:
        """Engine interface: solve and gather the flat states (for callers that want numpy)."""
        field = self.solve_field(model, leaders, method, **options)
        x = field.gather().ravel()
        return RelaxResult(x, "event", rounds=field.rounds, info=dict(field.info))


def _execute(scope: _ClientScope, layout: Any, model: Any, max_rounds: int, progress: Callable | None,
             out: Any = None) -> DaskDistanceField:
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
    return DaskDistanceField(run, info, model=model, scope=scope)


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
    if connectivity not in (4, 8):
        raise MapFormatError(f"connectivity must be 4 or 8, got {connectivity!r}")
    shape = tuple(int(v) for v in getattr(free, "shape", ()))
    if len(shape) != 2 or 0 in shape:
        raise MapFormatError(f"a grid's free mask must be 2-D and non-empty, got shape {shape}")
    kind = _array_kind(free)
    if chunks is None and kind in ("zarr", "dask"):
        chunks = tuple(int(v) for v in free.chunks) if kind == "zarr" else free.chunks
    cells = _cells(destinations, shape, free)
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


def _cells(destinations: Any, shape: tuple[int, int], free: Any) -> np.ndarray:
    try:
        cells = np.asarray(destinations, dtype=np.int64).reshape(-1, 2)
    except (TypeError, ValueError):
        raise DestinationError(f"destinations must be (row, col) cells, got {destinations!r}") from None
    if cells.shape[0] == 0:
        raise DestinationError("no destinations given: BMC needs at least one leader")
    for r, c in cells.tolist():
        if not (0 <= r < shape[0] and 0 <= c < shape[1]):
            raise DestinationError(f"destination {(r, c)} is outside the map (rows 0..{shape[0] - 1}, "
                                   f"cols 0..{shape[1] - 1})")
        v = free[r, c]
        v = v.compute() if hasattr(v, "compute") else v
        if not bool(v):
            raise DestinationError(f"destination {(r, c)} is on an obstacle")
    return cells


def make_engine(**options: Any) -> DaskEngine:
    """Factory used by ``get_engine("dask", **options)``."""
    try:
        import distributed  # noqa: F401
    except ImportError as exc:  # pragma: no cover - exercised only without the extra
        raise ParameterError(f"backend 'dask' needs dask[distributed] (pip install 'biasedmin[dask]'): {exc}") from None
    return DaskEngine(**options)

