"""DistanceField: the equilibrium of BMC, with parents and shortest paths."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import numpy as np

from . import protocol
from ._validation import Model, node_index, state_shape
from .errors import ConvergenceError, UnreachableError
from .graph import Graph


class DistanceField:
    """Distances to the nearest destination and the shortest paths they encode.

    Returned by :func:`biasedmin.solve` (and by ``Consensus.field()``). On a grid every node is a
    ``(row, col)`` cell and :attr:`distances` is grid-shaped with ``inf`` on obstacles.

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
                 engine: Any = None) -> None:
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

    # ------------------------------------------------------------------ node conversions
    def _key(self, flat: int) -> Any:
        if isinstance(self.model, Graph):
            return int(flat)
        return divmod(int(flat), self.model.shape[1])

    def distance(self, source: Any) -> float:
        """Distance from ``source`` to the nearest destination (inf if none is reachable)."""
        return float(self._x[node_index(self.model, source, "source")])

    def parents(self, node: Any, rtol: float = protocol.TIE_RTOL, atol: float = protocol.TIE_ATOL) -> list:
        """Parent set of ``node``: the neighbours attaining ``min_j (x_j + w_ij)``, ties within tolerance.

        A destination has no parent.
        """
        i = node_index(self.model, node)
        if self._x.reshape(-1)[i] == 0 and self.leaders.reshape(-1)[i]:
            return []
        return protocol.parents(self.model, self.distances, self._key(i), rtol, atol)

    def path(self, source: Any) -> list:
        """One shortest path from ``source`` to its nearest destination (first argmin at each step).

        Raises
        ------
        UnreachableError
            If no destination can be reached from ``source``.
        """
        i = node_index(self.model, source, "source")
        if not np.isfinite(self._x[i]):
            raise UnreachableError(f"source {self._key(i)} cannot reach any destination (distance inf)")
        from .engines.numba_engine import NumbaEngine

        eng = self._engine if hasattr(self._engine, "trace") else NumbaEngine()
        nodes = eng.trace(self.model, self._x, i, self.leaders.reshape(-1), protocol.TIE_RTOL,
                          protocol.TIE_ATOL, self._x.shape[0])
        if nodes.size == 0:
            raise ConvergenceError(
                f"following parents from {self._key(i)} does not reach a destination: the states are not an "
                f"equilibrium (residual {self.residual:.3g}); run longer or use method='event'"
            )
        return [self._key(j) for j in nodes.tolist()]

    def all_paths(self, source: Any, limit: int | None = None, rtol: float = protocol.TIE_RTOL,
                  atol: float = protocol.TIE_ATOL) -> Iterator[list]:
        """Every shortest path from ``source`` (every choice among tied parents), as an iterator.

        ``limit`` caps how many are produced (their number can grow exponentially on grids).
        """
        i = node_index(self.model, source, "source")
        if not np.isfinite(self._x[i]):
            raise UnreachableError(f"source {self._key(i)} cannot reach any destination (distance inf)")
        lead = self.leaders.reshape(-1)
        shape1 = self.model.shape[1] if not isinstance(self.model, Graph) else 0

        def flat(k: Any) -> int:
            return int(k) if shape1 == 0 else k[0] * shape1 + k[1]

        produced = 0
        stack: list[tuple[Any, list]] = [(self._key(i), [self._key(i)])]
        while stack:
            node, path = stack.pop()
            if lead[flat(node)]:
                yield path
                produced += 1
                if limit is not None and produced >= limit:
                    return
                continue
            if len(path) > self._x.shape[0]:
                raise ConvergenceError("parent graph has a cycle: the states are not an equilibrium")
            for p in reversed(protocol.parents(self.model, self.distances, node, rtol, atol)):
                stack.append((p, path + [p]))

    def destination(self, source: Any) -> Any:
        """The destination reached by :meth:`path` from ``source``."""
        return self.path(source)[-1]

    def path_length(self, path: list) -> float:
        """Sum of the edge weights along ``path`` (checks that each step is an edge)."""
        total = 0.0
        for a, b in zip(path[:-1], path[1:], strict=True):
            if isinstance(self.model, Graph):
                nb, w = self.model.neighbors(a)
                k = np.flatnonzero(nb == b)
            else:
                cells, w = self.model.neighbors(a)
                k = [cells.index(b)] if b in cells else []
            if len(k) == 0:
                raise ValueError(f"{a} -> {b} is not an edge")
            total += float(np.asarray(w)[k[0]])
        return total

    def __repr__(self) -> str:
        finite = np.isfinite(self.distances)
        return (f"DistanceField(method={self.method!r}, nodes={int(np.prod(self.distances.shape))}, "
                f"reachable={int(finite.sum())}, max={float(self.distances[finite].max()) if finite.any() else 0})")
