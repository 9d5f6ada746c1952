"""DistanceField: the equilibrium of BMC, with parents and shortest paths."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import numpy as np

from . import protocol
from ._validation import Model, node_index, state_shape
from .engines import Engine, FieldResult, FieldSupport, get_engine
from .errors import ConvergenceError, DestinationError, UnreachableError
from .graph import Graph
from .grid import DIRECTIONS, GridMap, path_steps_nd

__all__ = ["DistanceField", "path_length", "SUPPORT"]


class DistanceField(FieldResult):
    """Distances to the nearest destination and the shortest paths they encode.

    Returned by :func:`biasedmin.solve` (and by ``Consensus.field()``). On a grid every node is a
    ``(row, col)`` cell and :attr:`distances` is grid-shaped with ``inf`` on obstacles. On a labelled graph
    (:attr:`Graph.labels`, built from networkx) the methods take and return labels and :attr:`distances`
    is in node order (``distances[k]`` belongs to ``model.labels[k]``).

    Paths follow exact argmins and ties are floating-point ties (see :meth:`path`, :meth:`parents`): a
    path on an exact field is exactly as long as the distance, whatever the spread of the weights.

    Attributes
    ----------
    distances : numpy.ndarray
        Equilibrium states ``x*`` (shortest-path distance to the nearest destination, inf if none).
    leaders : numpy.ndarray of bool
        The destination mask, in the same shape.
    method, backend : str
    rounds : int
        Rounds (discrete methods), steps (continuous) or 1 (event).
    converged : bool
    residual : float
        Largest ``|T(x)_i - x_i|`` at the end.

    Examples
    --------
    >>> import biasedmin as bm
    >>> g, dest = bm.datasets.paper_graph()
    >>> field = bm.solve(g, dest)
    >>> [i + 1 for i in field.path(9)]   # paper numbering
    [10, 8, 3, 6, 5, 1]
    """

    def __init__(self, model: Model, x: np.ndarray, leaders: np.ndarray, *, method: str, backend: str,
                 rounds: int = 1, converged: bool = True, residual: float = 0.0, info: dict | None = None,
                 engine: Engine | None = None) -> None:
        self.model = model
        shape = state_shape(model)
        self._x = x
        self.distances = x.reshape(shape)
        self.distances.flags.writeable = False
        self.leaders = leaders.reshape(shape)
        self.method = method
        self.backend = backend
        self.rounds = int(rounds)
        self.converged = bool(converged)
        self.residual = float(residual)
        self.info = info or {}
        self._engine = engine
        self._hop_depth: np.ndarray | None = None

    # ------------------------------------------------------------------ node conversions
    def _key(self, flat: int) -> Any:
        if isinstance(self.model, Graph):
            labels = self.model.labels
            return int(flat) if labels is None else labels[int(flat)]
        return self.model.cell_of(int(flat))

    def _hops(self) -> np.ndarray:
        """Hop depth of every node along the argmin relation (:func:`protocol.argmin_hops`), cached."""
        if self._hop_depth is None:
            self._hop_depth = protocol.argmin_hops(self.model, self._x, self.leaders.reshape(-1))
        return self._hop_depth

    def _slack(self) -> float:
        # the states' distance from the equilibrium per hop: 0 for an exact field
        r = abs(self.residual)
        return r if np.isfinite(r) else 0.0

    def distance(self, source: Any) -> float:
        """Distance from ``source`` to the nearest destination (inf if none is reachable)."""
        return float(self._x[node_index(self.model, source, "source")])

    def _parent_ids(self, i: int, rtol: float | None, atol: float | None) -> np.ndarray:
        if self.leaders.reshape(-1)[i]:
            return np.zeros(0, dtype=np.int64)
        x = np.asarray(self._x, dtype=np.float64)
        ids, cand = protocol.candidates(self.model, x, i)
        hops = self._hops() if rtol is None and atol is None else None
        return ids[protocol.tied(self.model, x, ids, cand, rtol, atol, hops, self._slack(),
                                 protocol.state_eps(self._x))]

    def parents(self, node: Any, rtol: float | None = None, atol: float | None = None) -> list:
        """Parent set of ``node``: the neighbours attaining ``min_j (x_j + w_ij)``, with floating-point ties.

        Two terms ``x_j + w_ij`` tie when they differ by no more than the rounding their sums can carry:
        ``(h_j + h_k + 2) * eps * min`` (:func:`biasedmin.protocol.tie_tolerance`), ``h`` the hop depths of
        the two neighbours along the argmin tree (computed once per field and cached), plus, for a field
        that is not exact (``residual > 0``), that many times the residual. A gap of more is a real
        difference, however small relative to the distances. ``rtol``/``atol``, when given (default
        None), replace this by the band ``atol + rtol * min``.

        A destination has no parent.
        """
        i = node_index(self.model, node)
        return [self._key(j) for j in self._parent_ids(i, rtol, atol).tolist()]

    def path(self, source: Any) -> list:
        """One shortest path from ``source`` to its nearest destination.

        Each step goes to the exact argmin ``min_j (x_j + w_ij)`` (the first neighbour on exact equality)
        that is not on the path yet; where every exact argmin is (weights below the resolution of the
        distances can make several nodes equal), the walk follows the argmin tree by hop depth instead.
        On an exact field (``method="event"``) ``path_length(path(v)) == distance(v)`` holds exactly.

        Raises
        ------
        UnreachableError
            If no destination can be reached from ``source``.
        ConvergenceError
            If the states are not an equilibrium and following argmins does not reach a destination.
        """
        i = node_index(self.model, source, "source")
        if not np.isfinite(self._x[i]):
            raise UnreachableError(f"source {self._key(i)!r} cannot reach any destination (distance inf)")
        nodes = self._tracer().trace(self.model, self._x, i, self.leaders.reshape(-1), self._x.shape[0])
        if nodes.size == 0:
            nodes = self._hop_walk(i)
        return [self._key(j) for j in nodes.tolist()]

    def _tracer(self) -> Engine:
        """The engine that computed the field if it traces paths in memory, else the default one."""
        eng = self._engine
        if eng is None or eng.can_run("trace", self.model) is not True:
            eng = get_engine("numba")
        return eng

    def local(self) -> DistanceField:
        """The field itself (it is in memory)."""
        return self

    def _hop_walk(self, i: int) -> np.ndarray:
        """Exact argmins of decreasing hop depth from ``i`` to a leader (never revisits a node)."""
        h = self._hops()
        if h[i] < 0:
            raise ConvergenceError(
                f"following parents from {self._key(i)!r} does not reach a destination: the states are not an "
                f"equilibrium (residual {self.residual:.3g}); run longer or use method='event'"
            )
        x = np.asarray(self._x, dtype=np.float64)
        lead = self.leaders.reshape(-1)
        out = [i]
        while not lead[i]:
            ids, cand = protocol.candidates(self.model, x, i)
            ok = (cand == cand.min()) & (h[ids] == h[i] - 1)
            i = int(ids[np.argmax(ok)])
            out.append(i)
        return np.asarray(out, dtype=np.int64)

    def all_paths(self, source: Any, limit: int | None = None, rtol: float | None = None,
                  atol: float | None = None) -> Iterator[list]:
        """Every shortest path from ``source`` (every choice among tied parents), as an iterator.

        Ties are floating-point ties as in :meth:`parents` (``rtol``/``atol`` override them the same way);
        paths are simple (a path never returns to a node it passed). ``limit`` caps how many are produced
        (their number can grow exponentially on grids).
        """
        i = node_index(self.model, source, "source")
        if not np.isfinite(self._x[i]):
            raise UnreachableError(f"source {self._key(i)!r} cannot reach any destination (distance inf)")
        lead = self.leaders.reshape(-1)
        produced = 0
        stack: list[tuple[int, list[int]]] = [(i, [i])]
        while stack:
            node, path = stack.pop()
            if lead[node]:
                yield [self._key(j) for j in path]
                produced += 1
                if limit is not None and produced >= limit:
                    return
                continue
            on_path = set(path)
            for p in reversed(self._parent_ids(node, rtol, atol).tolist()):
                if p not in on_path:  # a shortest path never revisits a node (w > 0)
                    stack.append((p, path + [p]))

    def destination(self, source: Any) -> Any:
        """The destination reached by :meth:`path` from ``source``."""
        return self.path(source)[-1]

    def path_length(self, path: list) -> float:
        """Sum of the edge weights along ``path`` (checks that each step is an edge).

        The sum runs from the destination end, the order in which BMC builds the distances, so for a
        path from :meth:`path` on an exact field it equals the distance bit for bit.
        """
        return path_length(self.model, path)

    def __repr__(self) -> str:
        finite = np.isfinite(self.distances)
        return (f"DistanceField(method={self.method!r}, nodes={int(np.prod(self.distances.shape))}, "
                f"reachable={int(finite.sum())}, max={float(self.distances[finite].max()) if finite.any() else 0})")


def path_length(model: Model, path: list) -> float:
    """Sum of the edge weights along ``path`` (node ids, labels or cells), from the destination end."""
    if isinstance(model, Graph) or len(path) < 2:
        ids = [node_index(model, node, "path node") for node in path]
        weights = []
        for a, b in zip(ids[:-1], ids[1:], strict=True):
            nb, w = protocol.edges_of(model, a)
            k = np.flatnonzero(nb == b)
            if k.size == 0:
                raise ValueError(f"{path[len(weights)]!r} -> {path[len(weights) + 1]!r} is not an edge")
            weights.append(float(w[k[0]]))
        steps = np.asarray(weights, dtype=np.float64)
    else:
        steps = _grid_steps(model, path)
    # the order in which BMC builds the distances (x_i = x_j + w_ij from the destination back); cumsum adds
    # strictly one term after the other
    return float(np.cumsum(steps[::-1])[-1]) if steps.size else 0.0


def _grid_steps(grid: GridMap, path: list) -> np.ndarray:
    """Move costs along a path of cells (every cell checked, every move checked legal)."""
    if grid.ndim != 2:
        return path_steps_nd(grid, path)
    try:
        p = np.asarray(path, dtype=np.int64).reshape(-1, 2)
        exact = p.shape[0] == len(path) and np.array_equal(p, np.asarray(path, dtype=np.float64).reshape(-1, 2))
    except (TypeError, ValueError):
        exact = False
    rows, cols = grid.shape
    ok = exact and bool(np.all((p >= 0) & (p < (rows, cols)))) and bool(grid.free[p[:, 0], p[:, 1]].all())
    if not ok:  # name the first bad cell the way every other call does
        for cell in path:
            grid.check_cell(cell, "path node")
        raise DestinationError(f"path must be a sequence of (row, col) cells, got {path!r}")
    d = np.diff(p, axis=0)
    match = (DIRECTIONS[None, :, :] == d[:, None, :]).all(axis=2)
    k = np.argmax(match, axis=1)
    legal = match.any(axis=1) & (((grid.moves[p[:-1, 0], p[:-1, 1]] >> k.astype(np.uint8)) & 1) == 1)
    if not legal.all():
        a = int(np.flatnonzero(~legal)[0])
        raise ValueError(f"{tuple(p[a].tolist())} -> {tuple(p[a + 1].tolist())} is not an edge")
    if grid.costs is None:
        return grid.step_costs[k]
    c, cols = grid.costs.ravel(), grid.shape[1]  # GridMap.move_weights's formula, vectorised over the path
    return grid.step_costs[k] * (0.5 * (c[p[:-1, 0] * cols + p[:-1, 1]] + c[p[1:, 0] * cols + p[1:, 1]]))


def _local_field(model: Model, x: np.ndarray, leaders: np.ndarray, **meta: Any) -> DistanceField:
    return DistanceField(model, x, leaders, **meta)


#: What an engine with a distributed field borrows from the api (see :class:`~.engines.base.FieldSupport`).
SUPPORT = FieldSupport(node_index=node_index, local_field=_local_field, path_length=path_length)
