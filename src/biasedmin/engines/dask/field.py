"""The distance field of the Dask engine, kept distributed (a :class:`~biasedmin.engines.base.FieldResult`)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ...errors import ParameterError, UnreachableError
from ...grid import DIRECTIONS
from ..base import FieldResult, FieldSupport
from . import parts as P

__all__ = ["DaskDistanceField"]

_UNIT_COSTS = np.array([1.0] * 4 + [math.sqrt(2)] * 4)


class DaskDistanceField(FieldResult):
    """The equilibrium computed by the Dask engine, kept distributed.

    Node lookups on a labelled graph and the in-memory field of :meth:`to_field` come from the api's
    :class:`~biasedmin.engines.base.FieldSupport` (``support``), so that this engine imports no api module.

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
    >>> field = bm.solve(grid, (0, 0), backend="dask", backend_options={"client": client, "chunks": 16})
    >>> field.path((63, 63))[-1], field.rounds
    ((0, 0), 7)
    >>> client.close()
    """

    method = "event"
    backend = "dask"
    converged = True
    residual = 0.0

    def __init__(self, run: Any, info: dict, model: Any = None, scope: Any = None,
                 support: FieldSupport | None = None) -> None:
        self._run = run
        self._support = support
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
                    dt = np.dtype(lay.dtype)
                    if pid not in run.state:
                        row.append(da.full(hw, np.inf, chunks=hw, dtype=dt))
                    else:
                        blk = run.part_array(pid, P.tile_interior, lay.geom(pid), dt)
                        row.append(da.from_array(blk, chunks=hw) if run.local
                                   else da.from_delayed(blk, hw, dtype=dt))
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
        if self._run.local:
            return np.asarray(self.distances.compute())
        # on this field's own client: with several clients the default one may be another cluster's
        return np.asarray(self._run.client.compute(self.distances).result())

    def to_field(self) -> FieldResult:
        """A plain :class:`~biasedmin.DistanceField` (gathers the distances; needs the in-memory model)."""
        if self.model is None or self._support is None:
            raise ParameterError("to_field() needs the in-memory model; use gather() for the distances")
        x = self.gather().ravel()
        return self._support.local_field(self.model, x, self._leader_mask(), method="event", backend="dask",
                                         rounds=self.rounds, info=dict(self.info))

    def local(self) -> FieldResult:
        """The in-memory field (:meth:`to_field`)."""
        return self.to_field()

    def _leader_mask(self) -> np.ndarray:
        lay = self._layout
        if lay.kind == "graph":
            return np.asarray(lay._leaders, dtype=bool).copy()
        mask = np.zeros(lay.n_states, dtype=bool)
        cells = lay.leader_cells
        mask[cells[:, 0] * lay.shape[1] + cells[:, 1]] = True
        return mask

    def _index(self, source: Any) -> Any:
        """A label of a labelled graph as its node id (other nodes as they are: the layout checks them)."""
        if getattr(self.model, "labels", None) is not None and self._support is not None:
            return self._support.node_index(self.model, source, "source")
        return source

    def distance(self, source: Any) -> float:
        """Distance from ``source`` to the nearest destination (one value fetched from its part)."""
        source = self._index(source)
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
        source = self._index(source)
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
            if self.model is None or self._support is None:
                raise ParameterError("path_length on a graph needs the in-memory model")
            return self._support.path_length(self.model, path)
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
        if self._scope is not None and not self._run.local:
            self._scope.close()   # a LocalCluster started for a solve_grid(..., out=) call

    def __repr__(self) -> str:
        return (f"DaskDistanceField(shape={self.shape}, rounds={self.rounds}, parts={self.info.get('parts')}, "
                f"local={self._run.local})")
