"""scikit-image-compatible minimum-cost paths through n-d cost arrays, with scikit-image's answers exactly.

Drop-ins for ``skimage.graph.MCP``, ``MCP_Geometric`` and ``route_through_array`` with scikit-image's
signatures and conventions:

- ``MCP``: a path costs the sum of ``costs`` over the cells it visits, the start cell included;
- ``MCP_Geometric``: a move from a to b costs its length (``|offset|``, scaled per axis by ``sampling``) times
  ``(costs[a] + costs[b]) / 2``, and a start costs 0;
- cells of infinite or negative cost are never entered; ``offsets`` (default: the
  face neighbours, or every neighbour with ``fully_connected``) are moves from a cell, in scikit-image's order
  (``make_offsets``), and moves may cut corners, as in scikit-image;
- ``find_costs`` returns the cumulative costs (inf where not reached) and the traceback array: the index into
  ``offsets`` of the move into each cell (int16; -1 at a start, -2 where nothing arrived).

Where several cheapest moves reach a cell, scikit-image keeps the move from the predecessor its Dijkstra pops
first, and among predecessors of equal cumulative cost (integer costs make many) that is its heap's slot
order. So ``find_costs`` runs a compiled replay of scikit-image's search and heap
(:mod:`biasedmin.engines.numba.mcp_order`): the cumulative costs and traceback arrays are scikit-image's bit
for bit, ``ends`` / ``max_coverage`` cut-offs included. (Session 11 measured the alternative, the exact BMC
solve on the graph of moves plus a tie check, at 3x the replay's time on 1024^2 maps:
``benchmarks/bench_mcp_ties.py``; the grid solvers ``biasedmin.solve`` are the fast path for cost maps.)
Unlike scikit-image, a start on an impassable cell is refused (scikit-image returns meaningless costs).

Examples
--------
>>> import numpy as np
>>> from biasedmin.mcp import route_through_array
>>> image = np.array([[1, 3], [10, 12]])
>>> route_through_array(image, [0, 0], [1, 1], fully_connected=False)
([(0, 0), (0, 1), (1, 1)], 9.5)
>>> route_through_array(image, [0, 0], [1, 1], fully_connected=False, geometric=False)
([(0, 0), (0, 1), (1, 1)], 16.0)
"""

from __future__ import annotations

import itertools
import warnings
from collections.abc import Iterable
from typing import Any

import numpy as np

from ._trees import NO_PREDECESSOR
from .engines.numba.mcp_order import MCP_ABSDIFF, MCP_GEOMETRIC, MCP_SUM, replay_order
from .errors import DestinationError, MapFormatError, ParameterError

__all__ = ["MCP", "MCP_Geometric", "MCP_Diff", "route_through_array", "shortest_path", "make_offsets"]

START, UNREACHED = -1, -2  # scikit-image's traceback markers


def make_offsets(d: int, fully_connected: bool) -> np.ndarray:
    """The moves of a d-dimensional neighbourhood in scikit-image's order (lexicographic, centre left out).

    Examples
    --------
    >>> make_offsets(2, False).tolist()
    [[-1, 0], [0, -1], [0, 1], [1, 0]]
    """
    moves = [m for m in itertools.product((-1, 0, 1), repeat=d) if any(m)]
    if not fully_connected:
        moves = [m for m in moves if sum(map(abs, m)) == 1]
    return np.array(moves, dtype=np.int64).reshape(-1, d)


class MCP:
    """Minimum-cost paths through an n-d array: the sum of the costs of the visited cells.

    Parameters
    ----------
    costs : array_like
        Cost of each cell (n-d); inf or negative: never entered.
    offsets : iterable of n-tuples, optional
        The moves allowed from a cell (default: :func:`make_offsets` with ``fully_connected``).
    fully_connected : bool
        Without ``offsets``: diagonal moves too (else axial moves only).
    sampling : tuple of float, optional
        Distance between cells along each axis (used by :class:`MCP_Geometric`).

    Attributes
    ----------
    offsets : ndarray, shape (k, n)
        The moves; ``find_costs``'s traceback indexes into it.

    Examples
    --------
    >>> import numpy as np
    >>> from biasedmin.mcp import MCP
    >>> m = MCP(np.array([[1.0, 3.0, 2.0], [10.0, -1.0, 4.0], [np.inf, 1.0, 1.0]]))
    >>> costs, traceback = m.find_costs([(0, 0)])
    >>> costs[2, 2], m.traceback((2, 2))
    (np.float64(9.0), [(0, 0), (0, 1), (1, 2), (2, 2)])
    """

    _mode = MCP_SUM  # the travel cost, for the compiled replay of scikit-image's search order
    _use_start_cost = True

    def __init__(self, costs: Any, offsets: Iterable | None = None, fully_connected: bool = True,
                 sampling: Any = None) -> None:
        self.costs = _cost_array(costs)
        d = self.costs.ndim
        self.offsets = _offsets(offsets, d, fully_connected)
        self.sampling = _sampling(sampling, d)
        self.passable = np.isfinite(self.costs) & (self.costs >= 0)
        self._pred: np.ndarray | None = None

    # ------------------------------------------------------------------ the scikit-image interface
    def find_costs(self, starts: Iterable, ends: Iterable | None = None, find_all_ends: bool = True,
                   max_coverage: float = 1.0, max_cumulative_cost: float | None = None,
                   max_cost: float | None = None, max_step_cost: float | None = None) -> tuple:
        """Cumulative costs from the cheapest start and the traceback array (see the module docstring).

        Parameters
        ----------
        starts : iterable of n-d indices
        ends : iterable of n-d indices, optional
            The search stops once it settles the last end (``find_all_ends``) or the first one; the cells it
            did not settle are inf, and those it had queued keep their move, as in scikit-image.
        find_all_ends : bool
        max_coverage : float
            In (0, 1]: the search settles at most ``int(max_coverage * costs.size)`` cells (scikit-image's cap).
        max_cumulative_cost : float, optional
            Deprecated and without effect, as in scikit-image 0.26 (a FutureWarning).
        max_cost, max_step_cost : float, optional
            A cell costing more than this is a barrier: never entered (scikit-image's rule;
            ``max_cost`` is its older name).

        Returns
        -------
        cumulative_costs : ndarray of float64, the shape of ``costs``
        traceback : ndarray of intp, the shape of ``costs``
        """
        start_ids = self._cells(starts, "start")
        if max_cost is not None:
            warnings.warn("`max_cost` is deprecated and will be removed; use the parameter `max_step_cost` "
                          "instead", FutureWarning, stacklevel=2)
        if max_cumulative_cost is not None:
            warnings.warn("`max_cumulative_cost` is deprecated and will be removed; "
                          "do not use the parameter `max_cumulative_cost`", FutureWarning, stacklevel=2)
        step = _positive_or_none(max_step_cost if max_step_cost is not None else max_cost, "max_step_cost")
        if not 0 < float(max_coverage) <= 1:
            raise ParameterError(f"max_coverage must be in (0, 1], got {max_coverage!r}")
        # scikit-image's search, its heap's order on ties included (engines/numba/mcp_order.py); it beat the
        # BMC solve on the graph of moves plus a tie check at 1024^2 (benchmarks/bench_mcp_ties.py)
        end_ids = None if ends is None else self._cells(ends, "end")
        cum, tb, pred = replay_order(self.costs, self.offsets, self._lengths(), self._mode, start_ids,
                                     self._use_start_cost, step, int(max_coverage * self.costs.size), end_ids,
                                     find_all_ends)
        pred[pred < 0] = NO_PREDECESSOR
        self._pred = pred  # n (the virtual node) at a start, as traceback() expects
        dtype = np.int16 if len(self.offsets) < 2**15 else np.intp  # scikit-image's int16, while it fits
        return cum.reshape(self.costs.shape), tb.astype(dtype).reshape(self.costs.shape)

    def _lengths(self) -> np.ndarray:
        """The length of each move (scaled per axis by ``sampling``), as scikit-image computes it."""
        return np.sqrt(np.sum((self.sampling * self.offsets) ** 2, axis=1))

    def _reset(self) -> None:
        """Forget the last :meth:`find_costs` (scikit-image's method; ``find_costs`` starts afresh anyway)."""
        self._pred = None

    def traceback(self, end: Iterable) -> list[tuple[int, ...]]:
        """The cheapest path from a start of the last :meth:`find_costs` to ``end``, as index tuples."""
        if self._pred is None:
            raise ParameterError("call find_costs() before traceback()")
        k = int(self._cells([end], "end")[0])
        n = self.costs.size
        if self._pred[k] < 0:  # neither reached nor a start (a start's predecessor is the virtual node n)
            cell = tuple(int(i) for i in np.unravel_index(k, self.costs.shape))
            raise DestinationError(f"no path from the starts reaches {cell}")
        path = [k]
        while 0 <= self._pred[path[-1]] < n:
            path.append(int(self._pred[path[-1]]))
        return [tuple(int(i) for i in np.unravel_index(p, self.costs.shape)) for p in reversed(path)]

    def _cells(self, items: Iterable, what: str) -> np.ndarray:
        idx = np.array([tuple(p) for p in items], dtype=np.int64).reshape(-1, self.costs.ndim)
        if idx.size == 0 and what == "start":
            raise DestinationError("find_costs needs at least one start")
        shape = np.array(self.costs.shape)
        bad = np.flatnonzero(((idx < -shape) | (idx >= shape)).any(axis=1))
        if bad.size:
            raise DestinationError(f"{what} {tuple(idx[bad[0]].tolist())} is outside the array of shape "
                                   f"{self.costs.shape}")
        idx = idx % shape  # negative indices count from the end, as numpy's (and scikit-image's) do
        flat = np.ravel_multi_index(tuple(idx.T), self.costs.shape)
        if what == "start":
            blocked = np.flatnonzero(~self.passable.ravel()[flat])
            if blocked.size:
                raise DestinationError(f"start {tuple(idx[blocked[0]].tolist())} has cost "
                                       f"{self.costs.ravel()[flat[blocked[0]]]}: an infinite or negative cost "
                                       "cell cannot be a start")
        return flat


class MCP_Geometric(MCP):  # noqa: N801  (scikit-image's name)
    """Distance-weighted minimum-cost paths: a move costs its length times the mean of its two cells' costs.

    Parameters and attributes as :class:`MCP`; ``sampling`` scales the move lengths per axis.

    Examples
    --------
    >>> import numpy as np
    >>> from biasedmin.mcp import MCP_Geometric
    >>> costs, _ = MCP_Geometric(np.ones((3, 3))).find_costs([(0, 0)])
    >>> round(float(costs[2, 2]), 6)
    2.828427
    """

    _mode, _use_start_cost = MCP_GEOMETRIC, False



class MCP_Diff(MCP):  # noqa: N801  (scikit-image's name)
    """Paths whose cost is the summed absolute change of the array along them (``skimage.graph.spath``'s).

    Examples
    --------
    >>> import numpy as np
    >>> from biasedmin.mcp import MCP_Diff
    >>> costs, _ = MCP_Diff(np.array([[1.0, 4.0, 2.0]])).find_costs([(0, 0)])
    >>> costs.tolist()
    [[0.0, 3.0, 5.0]]
    """

    _mode, _use_start_cost = MCP_ABSDIFF, False



def shortest_path(arr: Any, reach: int = 1, axis: int = -1, output_indexlist: bool = False) -> tuple[Any, float]:
    """The cheapest path across ``arr`` from its first to its last slice along ``axis``, each step one forward
    along ``axis`` and at most ``reach`` along every other axis; cost = summed absolute change
    (``skimage.graph.shortest_path``'s signature and return values).

    Returns
    -------
    path : ndarray or list of tuples
        The other axes' coordinates at each step (squeezed: 1-d for a 2-d ``arr``), or with
        ``output_indexlist`` the n-d index tuples.
    cost : float

    Examples
    --------
    >>> import numpy as np
    >>> from biasedmin.mcp import shortest_path
    >>> heights = np.array([[0.0, 4.0, 9.0, 9.0], [5.0, 1.0, 3.0, 8.0], [9.0, 6.0, 7.0, 2.0]])
    >>> path, cost = shortest_path(heights)  # one row per column; several paths tie here
    >>> path.shape, cost
    ((4,), 3.0)
    """
    a = _cost_array(arr)
    if isinstance(reach, bool) or int(reach) != reach or reach < 0:
        raise ParameterError(f"reach must be an integer >= 0, got {reach!r}")
    if not -a.ndim <= axis < a.ndim:
        raise ParameterError(f"axis {axis} is out of range for an array of {a.ndim} dimensions")
    axis %= a.ndim
    # scikit-image's orders (first axis fastest) for the moves, starts and ends: on ties its heap order, which
    # find_costs replays, and its pick of the first end reached decide the path
    others = _fortran_order((2 * int(reach) + 1,) * (a.ndim - 1)) - int(reach)
    offsets = np.insert(others, axis, 1, axis=1)
    cells = _fortran_order(tuple(n for k, n in enumerate(a.shape) if k != axis))
    starts, ends = np.insert(cells, axis, 0, axis=1), np.insert(cells, axis, a.shape[axis] - 1, axis=1)
    m = MCP_Diff(a, offsets=offsets)
    costs, _ = m.find_costs(starts, ends, find_all_ends=False)
    end_costs = costs[tuple(ends.T)]
    if not np.isfinite(end_costs).any():
        raise DestinationError(f"no path crosses the array along axis {axis}")
    end = tuple(int(i) for i in ends[int(np.flatnonzero(np.isfinite(end_costs))[0])])
    path = m.traceback(end)
    if not output_indexlist:
        path = np.squeeze(np.delete(np.array(path), axis, axis=1))
    return path, float(costs[end])


def route_through_array(array: Any, start: Iterable, end: Iterable, fully_connected: bool = True,
                        geometric: bool = True) -> tuple[list[tuple[int, ...]], float]:
    """The cheapest path from ``start`` to ``end`` through a cost array and its cost (scikit-image's call).

    Examples
    --------
    >>> import numpy as np
    >>> route_through_array(np.array([[1, 3], [10, 12]]), [0, 0], [1, 1])
    ([(0, 0), (1, 1)], 9.19238815542512)
    """
    m = (MCP_Geometric if geometric else MCP)(array, fully_connected=fully_connected)
    costs, _ = m.find_costs([start], [end])
    return m.traceback(end), float(costs[tuple(end)])


def _fortran_order(shape: tuple[int, ...]) -> np.ndarray:
    """Every index of ``shape``, the first axis varying fastest (one row per index; one empty row for ())."""
    rows = [t[::-1] for t in itertools.product(*[range(n) for n in reversed(shape)])]
    return np.array(rows, dtype=np.int64).reshape(len(rows), len(shape))


def _cost_array(costs: Any) -> np.ndarray:
    try:
        arr = np.array(costs, dtype=np.float64)
    except (TypeError, ValueError):
        raise MapFormatError("costs must be a numeric array") from None
    if arr.ndim == 0 or arr.size == 0:
        raise MapFormatError(f"costs must be a non-empty array of at least one dimension, got shape {arr.shape}")
    if np.isnan(arr).any():
        bad = tuple(int(i) for i in np.argwhere(np.isnan(arr))[0])
        raise MapFormatError(f"costs{list(bad)} is NaN; use inf (or a negative cost) for a cell never entered")
    return arr


def _offsets(offsets: Iterable | None, d: int, fully_connected: bool) -> np.ndarray:
    if offsets is None:
        return make_offsets(d, bool(fully_connected))
    arr = np.array([tuple(o) for o in offsets], dtype=np.int64)
    if arr.ndim != 2 or arr.shape[1] != d or arr.shape[0] == 0:
        raise ParameterError(f"offsets must be a non-empty list of {d}-tuples, got shape {arr.shape}")
    if not arr.any(axis=1).all():
        raise ParameterError("offsets must not contain the zero move")
    return arr


def _sampling(sampling: Any, d: int) -> np.ndarray:
    if sampling is None:
        return np.ones(d)
    arr = np.array(sampling, dtype=np.float64).reshape(-1)
    if arr.size != d or not (np.isfinite(arr).all() and (arr > 0).all()):
        raise ParameterError(f"sampling must be {d} finite spacings > 0, got {sampling!r}")
    return arr


def _positive_or_none(value: Any, name: str) -> float | None:
    if value is None:
        return None
    v = float(value)
    if not v >= 0:
        raise ParameterError(f"{name} must be >= 0, got {value!r}")
    return v
