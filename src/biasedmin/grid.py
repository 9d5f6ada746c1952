"""The grid model: an occupancy grid whose free cells are the nodes of a BMC network.

Cells are ``(row, col)`` with row 0 at the top. Neighbours are implicit: ``connectivity=4`` uses the four
orthogonal moves (cost 1), ``connectivity=8`` adds diagonals (cost sqrt(2)); without ``corner_cutting`` a
diagonal move needs both orthogonal cells beside it free (the MovingAI rule). Costs are multiplied by
``resolution`` so that distances come out in map units (metres for a ROS map).

Cost maps: with ``costs`` (a float per cell) a move from cell a to cell b costs its step length times
``(costs[a] + costs[b]) / 2`` (scikit-image's ``MCP_Geometric`` convention), so a path's cost integrates the
cost field along it; ``inf`` marks an obstacle, 0 a free ride (exact with ``method="event"``).

State index: state vectors (``x0``, the engines' flat states) cover *every* cell, free or not, in row-major
order: cell ``(r, c)`` is state ``r * cols + c`` (:meth:`GridMap.state_index`, :meth:`GridMap.cell_of`), there
are :attr:`GridMap.n_states` ``= rows * cols`` of them, and move ``DIRECTIONS[k]`` goes from state ``i`` to
``i + GridMap.offsets[k]``. Obstacles hold ``inf``. :attr:`GridMap.n_nodes` counts the free cells only: they
are the nodes of :meth:`GridMap.graph`, numbered by :attr:`GridMap.node_ids` (a different, dense numbering).

n-D grids (3-D voxel maps and up): a free mask of ``d >= 3`` axes is a grid whose cells are ``d``-tuples of
indices, state ``numpy.ravel_multi_index(cell, shape)`` (C order, as in 2-D). Its moves are the
:func:`nd_directions`: every offset in ``{-1, 0, 1}^d`` but the zero one, with at most ``m`` non-zero axes,
``connectivity`` counting them (3-D: 6 faces ``m = 1``, 18 with the edges ``m = 2``, 26 with the corners
``m = 3``); a move along ``m`` axes costs ``sqrt(m) * resolution``. The corner rule mirrors 2-D's: without
``corner_cutting`` a move along ``m >= 2`` axes needs free every cell it passes, i.e. every cell of the unit
box it spans (the ``2**m - 2`` cells ``a + u``, ``u`` a non-zero proper part of the move: an edge move needs
its 2 face cells, a corner move its 3 face and 3 edge cells); with ``corner_cutting`` only the target. In
3-D a cell is ``(layer, row, col)``: :meth:`GridMap.cell_to_world` maps it to ``(x, y, z)`` with x along the
columns, y up the rows (as in 2-D) and z up the layers. The event method runs the dimension-agnostic kernel
of :mod:`biasedmin.engines.numba.grid_nd`; the other methods run on :meth:`GridMap.state_graph` (CSR).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ._compile import njit
from .errors import DestinationError, MapFormatError, ParameterError

__all__ = ["GridMap", "DIRECTIONS", "check_connectivity", "check_cells", "parse_cells",
           "register_reader", "nd_directions", "nd_connectivities"]

#: The eight moves (drow, dcol) in bit order: N, E, S, W, then NE, SE, SW, NW.
DIRECTIONS = np.array([(-1, 0), (0, 1), (1, 0), (0, -1), (-1, 1), (1, 1), (1, -1), (-1, -1)], dtype=np.int64)
_UNIT = np.array([1.0, 1.0, 1.0, 1.0, math.sqrt(2), math.sqrt(2), math.sqrt(2), math.sqrt(2)])


class GridMap:
    """An occupancy grid: a boolean free mask plus the movement rules.

    Parameters
    ----------
    free : array_like of bool, shape (rows, cols), or n-D (a 3-D voxel map: (layers, rows, cols))
        True where a cell is free (traversable). Copied; the caller's array is never modified.
    connectivity : {4, 8}; in 3-D {6, 18, 26} (n-D: :func:`nd_connectivities`), optional
        Default: every neighbour of the unit box (8 in 2-D, 26 in 3-D, 3^n - 1 in n-D).
    corner_cutting : bool
        Allow a diagonal move past a blocked orthogonal cell (default False: both must be free).
    resolution : float
        Size of a cell in map units; step lengths are ``resolution`` and ``resolution * sqrt(2)``.
    origin : (float, float)
        World ``(x, y)`` of the lower-left corner of the lower-left cell (the ROS convention); n-D: one
        number per axis of the world point (``(x, y, z)`` in 3-D; a pair is padded with zeros).
    costs : array_like of float, shape (rows, cols), optional (2-D grids only)
        Per-cell traversal cost (None: every move costs its step length). A move from ``a`` to ``b`` costs
        ``step length * (costs[a] + costs[b]) / 2`` (``MCP_Geometric``'s rule); ``inf`` is an obstacle (the
        cell is not free), 0 is allowed (only ``method="event"`` and rounds from +inf handle zero weights),
        NaN and negative costs are refused. A cell that ``free`` blocks is an obstacle whatever its cost.

    Examples
    --------
    >>> import numpy as np, biasedmin as bm
    >>> grid = bm.GridMap(np.ones((3, 4), bool), connectivity=4)
    >>> grid.shape, grid.n_free
    ((3, 4), 12)
    >>> vox = bm.GridMap(np.ones((2, 3, 4), bool), connectivity=26)
    >>> vox.n_free, round(float(bm.solve(vox, [(0, 0, 0)]).distance((1, 2, 3))), 6)
    (24, 4.146264)
    """

    def __init__(
        self,
        free: Any,
        connectivity: int | None = None,
        corner_cutting: bool = False,
        resolution: float = 1.0,
        origin: tuple[float, float] = (0.0, 0.0),
        costs: Any = None,
    ) -> None:
        arr = np.asarray(free)
        if arr.ndim < 2:
            raise MapFormatError(f"a grid's free mask must be 2-D (or n-D: a voxel map), got shape {arr.shape}")
        if arr.size == 0:
            raise MapFormatError(f"empty grid: shape {arr.shape}")
        if arr.dtype != bool:
            if not (np.issubdtype(arr.dtype, np.integer) or np.issubdtype(arr.dtype, np.bool_)):
                raise MapFormatError(f"a grid's free mask must be boolean (True = free), got dtype {arr.dtype}")
            arr = arr != 0
        if connectivity is None:
            connectivity = 3**arr.ndim - 1
        connectivity = check_connectivity(connectivity) if arr.ndim == 2 else _check_nd_connectivity(
            connectivity, arr.ndim)
        resolution = float(resolution)
        if not (math.isfinite(resolution) and resolution > 0):
            raise MapFormatError(f"resolution must be a finite number > 0, got {resolution!r}")
        free_copy = np.array(arr, dtype=bool, order="C", copy=True)
        self._costs: np.ndarray | None = None  # built from the padded costs when first asked for
        self._costs_p: np.ndarray | None = None
        self._max_cost = 0.0
        self._min_weight: float | None = None
        if costs is not None and arr.ndim == 2:  # clears free where the costs are inf
            self._costs_p, self._max_cost, self._min_weight = _check_costs(
                costs, free_copy, connectivity == 8, resolution)
        free_copy.flags.writeable = False
        self.free = free_copy
        self.connectivity = int(connectivity)
        self.corner_cutting = bool(corner_cutting)
        self.resolution = resolution
        self._moves: np.ndarray | None = None
        self._node_ids: np.ndarray | None = None
        self._offsets: np.ndarray | None = None
        self._state_graph: Any = None
        if arr.ndim != 2:
            if costs is not None:
                raise ParameterError(f"per-cell costs are supported on 2-D grids; this grid is {arr.ndim}-D "
                                     "(use costs=None, or biasedmin.mcp for n-D cost arrays)")
            self.origin = _nd_origin(origin, arr.ndim)
            self._dirs = nd_directions(arr.ndim, self.connectivity)
            return
        try:
            ox, oy = (float(v) for v in origin)
        except (TypeError, ValueError):
            raise MapFormatError(f"origin must be two numbers (x, y), got {origin!r}") from None
        if not (math.isfinite(ox) and math.isfinite(oy)):
            raise MapFormatError(f"origin must be finite, got {origin!r}")
        self.origin = (ox, oy)

    # ------------------------------------------------------------------ basic properties
    @property
    def shape(self) -> tuple[int, int]:
        return self.free.shape  # type: ignore[return-value]

    @property
    def ndim(self) -> int:
        """Number of axes: 2 for a map, 3 for a voxel map."""
        return int(self.free.ndim)

    @property
    def directions(self) -> np.ndarray:
        """int64 array (k, ndim) of the moves in bit order: ``DIRECTIONS[:connectivity]`` in 2-D,
        :func:`nd_directions` in n-D (read-only)."""
        if self.ndim != 2:
            return self._dirs
        return DIRECTIONS[: self.connectivity]

    @property
    def n_free(self) -> int:
        return int(np.count_nonzero(self.free))

    @property
    def n_nodes(self) -> int:
        """Number of nodes: the free cells. State vectors are longer (every cell): see :attr:`n_states`."""
        return self.n_free

    @property
    def n_states(self) -> int:
        """Length of a flat state vector: every cell, free or not (``rows * cols``), see the state index."""
        return int(self.free.size)

    @property
    def state_shape(self) -> tuple[int, int]:
        """Shape of the states and distances the api returns: the map's ``(rows, cols)``."""
        return self.shape

    @property
    def costs(self) -> np.ndarray | None:
        """float64 array (rows, cols) of per-cell costs (read-only; inf on obstacles), or None (unit costs).

        A view into the grid's padded copy (one border cell of inf; not C-contiguous), so no second copy.

        Examples
        --------
        >>> import numpy as np, biasedmin as bm
        >>> grid = bm.GridMap(np.ones((1, 3), bool), costs=[[1.0, np.inf, 2.0]])
        >>> grid.costs.tolist(), grid.free.tolist()
        ([[1.0, inf, 2.0]], [[True, False, True]])
        """
        if self._costs is None and self._costs_p is not None:  # a view into the padded costs the kernels read
            rows, cols = self.shape
            self._costs = self._costs_p.reshape(rows + 2, cols + 2)[1:-1, 1:-1]
        return self._costs

    @property
    def min_weight(self) -> float:
        """The cheapest move (the unit of residual tolerances, the width of the cost-map kernel's buckets):
        ``resolution`` without costs, else the least ``step length * (costs[a] + costs[b]) / 2`` over pairs of
        neighbouring free cells (``resolution`` if there is none). Without corner cutting a diagonal pair whose
        move the corner rule forbids still counts: a lower bound then, exact whenever an orthogonal move or a
        legal diagonal is the cheapest.

        Examples
        --------
        >>> import numpy as np, biasedmin as bm
        >>> bm.GridMap(np.ones((1, 3), bool), costs=[[4.0, 2.0, 3.0]], resolution=0.5).min_weight
        1.25
        """
        if self._costs_p is None:
            return self.resolution
        return self._min_weight

    def move_weights(self, k: int, index: Any) -> Any:
        """Weights of move ``DIRECTIONS[k]`` from the flat states ``index`` (unchecked: the moves must be
        legal): ``step_costs[k]``, times ``(costs[i] + costs[i + offsets[k]]) / 2`` on a cost map.

        The one formula of a move's weight (kernels, graphs and path costs use it, bit for bit).

        Examples
        --------
        >>> import numpy as np, biasedmin as bm
        >>> bm.GridMap(np.ones((1, 3), bool), costs=[[4.0, 2.0, 3.0]]).move_weights(1, np.array([0, 1])).tolist()
        [3.0, 2.5]
        """
        step = self.step_costs[k]
        if self._costs_p is None:
            return np.full(np.shape(index), step) if np.ndim(index) else float(step)
        cols = self.shape[1]
        i = np.asarray(index, dtype=np.int64)
        p = i + 2 * (i // cols) + (cols + 3)  # the padded index of state i
        dr, dc = (int(v) for v in DIRECTIONS[k])
        c = self._costs_p
        return step * (0.5 * (c[p] + c[p + dr * (cols + 2) + dc]))

    @property
    def offsets(self) -> np.ndarray:
        """int64 array (8,): state-index step of each move, ``DIRECTIONS[k, 0] * cols + DIRECTIONS[k, 1]``.

        Read-only. Move ``k`` from state ``i`` (when bit ``k`` of :attr:`moves` is set there) reaches state
        ``i + offsets[k]``.

        Examples
        --------
        >>> import numpy as np, biasedmin as bm
        >>> bm.GridMap(np.ones((3, 5), bool)).offsets.tolist()
        [-5, 1, 5, -1, -4, 6, 4, -6]
        """
        if self._offsets is None and self.ndim != 2:
            strides = np.array(self.free.strides, dtype=np.int64)  # bool: one byte a cell, C order
            offs = (self._dirs @ strides).astype(np.int64)
            offs.flags.writeable = False
            self._offsets = offs
        if self._offsets is None:
            offs = (DIRECTIONS[:, 0] * self.shape[1] + DIRECTIONS[:, 1]).astype(np.int64)
            offs.flags.writeable = False
            self._offsets = offs
        return self._offsets

    def state_index(self, cell: Any) -> Any:
        """State index ``r * cols + c`` of a ``(row, col)`` cell, or of each row of a (k, 2) array (unchecked).

        Examples
        --------
        >>> import numpy as np, biasedmin as bm
        >>> grid = bm.GridMap(np.ones((3, 5), bool))
        >>> grid.state_index((2, 1)), grid.cell_of(11)
        (11, (2, 1))
        """
        if type(cell) is tuple and len(cell) == 2:  # the common call, one checked cell: no array round trip
            return int(cell[0]) * self.shape[1] + int(cell[1])
        if self.ndim != 2:
            ix = np.asarray(cell, dtype=np.int64)
            idx = np.ravel_multi_index(tuple(np.moveaxis(ix, -1, 0)), self.shape, mode="wrap")
            return int(idx) if np.ndim(idx) == 0 else np.asarray(idx, dtype=np.int64)
        rc = np.asarray(cell, dtype=np.int64)
        idx = rc[..., 0] * self.shape[1] + rc[..., 1]
        return int(idx) if idx.ndim == 0 else idx

    def cell_of(self, index: Any) -> Any:
        """The ``(row, col)`` cell of a state index, or a list of cells of an array of them (the inverse of
        :meth:`state_index`; Python ints, unchecked)."""
        if self.ndim != 2:
            ix = np.unravel_index(np.asarray(index, dtype=np.int64).ravel(), self.shape)
            cells = list(zip(*(a.tolist() for a in ix), strict=True))
            return cells[0] if np.ndim(index) == 0 else cells
        if np.ndim(index) == 0:
            r, c = divmod(int(index), self.shape[1])
            return r, c
        rows, cols = np.divmod(np.asarray(index, dtype=np.int64).ravel(), self.shape[1])
        return list(zip(rows.tolist(), cols.tolist(), strict=True))

    @property
    def step_costs(self) -> np.ndarray:
        """Step length of each of the eight :data:`DIRECTIONS` (diagonals unused when 4-connected): the cost
        of a move without ``costs``; with them see :meth:`move_weights`; n-D: of each
        of the :attr:`directions`, ``sqrt(m) * resolution`` for a move along ``m`` axes."""
        if self.ndim != 2:
            return np.sqrt(np.abs(self._dirs).sum(axis=1).astype(np.float64)) * self.resolution
        return _UNIT * self.resolution

    @property
    def moves(self) -> np.ndarray:
        """uint8 array (rows, cols): bit k set where move ``DIRECTIONS[k]`` from that cell is legal.

        n-D: uint32 bits of the :attr:`directions` (up to 32 of them: every 3-D connectivity).
        """
        if self._moves is None and self.ndim != 2:
            if len(self._dirs) > 32:
                raise ParameterError(f"move bits hold 32 moves; this {self.ndim}-D grid has {len(self._dirs)}")
            bits = np.zeros(self.shape, dtype=np.uint32)
            for k, ok in _nd_legal(self.free, self._dirs, self.corner_cutting):
                bits |= ok.astype(np.uint32) << np.uint32(k)
            bits.flags.writeable = False
            self._moves = bits
        if self._moves is None:
            self._moves = _legal_moves(self.free, self.connectivity, self.corner_cutting)
            self._moves.flags.writeable = False
        return self._moves

    @property
    def node_ids(self) -> np.ndarray:
        """int64 array (rows, cols): node id of each free cell in row-major order, -1 on obstacles."""
        if self._node_ids is None:
            ids = np.full(self.shape, -1, dtype=np.int64)
            ids[self.free] = np.arange(self.n_free)
            ids.flags.writeable = False
            self._node_ids = ids
        return self._node_ids

    @property
    def cells(self) -> np.ndarray:
        """(n_free, ndim) array of the free cells (row, col) in node order."""
        return np.argwhere(self.free)

    def neighbors(self, cell: tuple[int, int]) -> tuple[list[tuple[int, int]], list[float]]:
        """Legal neighbour cells of ``cell`` and the cost of each move."""
        if self.ndim != 2:
            return _nd_neighbors(self, tuple(int(v) for v in cell))
        r, c = cell
        bits = int(self.moves[r, c])
        i = int(r) * self.shape[1] + int(c)
        out, w = [], []
        for k in range(8):
            if bits >> k & 1:
                out.append((r + int(DIRECTIONS[k, 0]), c + int(DIRECTIONS[k, 1])))
                w.append(float(self.move_weights(k, i)))
        return out, w

    def check_cell(self, cell: Any, what: str = "cell") -> tuple[int, int]:
        """Validate a (row, col) cell (n-D: an index tuple): inside the map and free; return it as a tuple of
        ints."""
        return _check_cell(cell, self.shape, self.free, what, True)

    def check_cells(self, cells: Any, what: str = "cell", need_free: bool = True) -> list[tuple[int, int]]:
        """Validate one (row, col) cell or a sequence of cells; see :func:`check_cells`."""
        return check_cells(cells, self.shape, self.free, what, need_free)

    # ------------------------------------------------------------------ conversions
    def graph(self):
        """The same network as an explicit :class:`~biasedmin.Graph` (node ids = :attr:`node_ids`)."""

        if self.ndim != 2:
            return _nd_graph(self, self.node_ids, self.n_free)

        ids = self.node_ids
        rows, cols = self.shape
        us, vs, ws = [], [], []
        for k in range(8):
            bit = (self.moves >> k) & 1
            r, c = np.nonzero(bit)
            if r.size == 0:
                continue
            us.append(ids[r, c])
            vs.append(ids[r + DIRECTIONS[k, 0], c + DIRECTIONS[k, 1]])
            ws.append(self.move_weights(k, r * cols + c))
        n = self.n_free
        if n == 0:
            from .errors import GraphError

            raise GraphError("the grid has no free cell")
        return _edges_graph(us, vs, ws, n)

    def state_graph(self):
        """The grid as a :class:`~biasedmin.Graph` on the state index (every cell a node, obstacles isolated),
        with the move weights of :meth:`move_weights`; cached. Neighbours come in :data:`DIRECTIONS` order.

        The engines' route for the methods that have no cost-map grid kernel (rounds, the ODE): their
        states are the grid's flat states, so no renumbering is needed. n-D grids (unit costs) use it for the
        same methods (cached: 2 x 26 x 12 bytes a free voxel when 26-connected).

        Examples
        --------
        >>> import numpy as np, biasedmin as bm
        >>> g = bm.GridMap(np.ones((1, 3), bool), costs=[[1.0, 3.0, 1.0]], connectivity=4).state_graph()
        >>> g.n_nodes, g.neighbors(1)[1].tolist()
        (3, [2.0, 2.0])
        """
        if self._state_graph is None and self.ndim != 2:
            ids = np.arange(self.free.size, dtype=np.int64).reshape(self.shape)
            self._state_graph = _nd_graph(self, ids, self.free.size)
        if self._state_graph is None:

            n = self.n_states
            moves = self.moves.ravel()
            us, vs, ws = [], [], []
            for k in range(8):
                i = np.flatnonzero((moves >> k) & 1)
                us.append(i)
                vs.append(i + self.offsets[k])
                ws.append(np.asarray(self.move_weights(k, i), dtype=np.float64))
            self._state_graph = _edges_graph(us, vs, ws, n, by_target=False)  # neighbours in DIRECTIONS order
        return self._state_graph

    def with_costs(self, costs: Any) -> GridMap:
        """The same grid (free mask, moves, resolution, origin) with other per-cell ``costs`` (None: unit).

        Examples
        --------
        >>> import numpy as np, biasedmin as bm
        >>> bm.GridMap(np.ones((2, 2), bool)).with_costs(np.full((2, 2), 2.0)).min_weight
        2.0
        """
        return GridMap(self.free, self.connectivity, self.corner_cutting, self.resolution, self.origin, costs)

    @classmethod
    def from_costmap(cls, values: Any, resolution: float = 1.0, allow_unknown: bool = True,
                     connectivity: int = 8, corner_cutting: bool = False,
                     origin: tuple[float, float] = (0.0, 0.0)) -> GridMap:
        """A costed grid from Nav2 costmap values (0-252 cost, 253 inscribed, 254 lethal, 255 unknown).

        Cell costs are NavFn's (:func:`biasedmin.costmap.navfn_cost`, from ``NavFn::setCostmap``):
        ``int(50 + 0.8 v)`` for ``v < 253``; 253 and 254 are obstacles; 255 costs 253 with ``allow_unknown``
        (Nav2's default) and is an obstacle otherwise. Row 0 is the top of the map (the image's order).

        Examples
        --------
        >>> import numpy as np, biasedmin as bm
        >>> grid = bm.GridMap.from_costmap(np.array([[0, 100, 254, 255]], np.uint8), resolution=0.05)
        >>> grid.costs.tolist(), grid.free.tolist()
        ([[50.0, 130.0, inf, 253.0]], [[True, True, False, True]])
        """
        from .costmap import navfn_cost

        cost = navfn_cost(values, allow_unknown=allow_unknown)
        if cost.ndim != 2:
            raise MapFormatError(f"a costmap must be 2-D, got shape {cost.shape}")
        return cls(np.isfinite(cost), connectivity, corner_cutting, resolution, origin, cost)

    def inflate(self, radius_m: float, inscribed_radius: float = 0.0, cost_scaling_factor: float = 10.0,
                allow_unknown: bool = True) -> GridMap:
        """Nav2's inflation layer around this grid's obstacles: a new costed grid keeping clear of walls.

        The obstacles (cells that are not free) are Nav2's lethal cells; :func:`biasedmin.costmap.inflate`
        gives each cell within ``radius_m`` (map units, metres for a ROS map) of one 253 up to
        ``inscribed_radius`` and ``252 exp(-cost_scaling_factor (d - inscribed_radius))`` beyond
        (``inflation_layer.hpp``'s ``computeCost``); NavFn's rule (:meth:`from_costmap`) turns the values into
        costs, so inscribed cells become obstacles. A grid that already has costs keeps the larger of its own
        cost and the inflated one.

        Examples
        --------
        >>> import numpy as np, biasedmin as bm
        >>> free = np.ones((1, 6), bool); free[0, 0] = False
        >>> bm.GridMap(free, resolution=0.1).inflate(0.3).costs.tolist()
        [[inf, 123.0, 77.0, 59.0, 50.0, 50.0]]
        """
        from .costmap import LETHAL, inflate, navfn_cost

        values = np.where(self.free, 0, LETHAL).astype(np.uint8)
        inflated = inflate(values, resolution=self.resolution, inflation_radius=radius_m,
                           inscribed_radius=inscribed_radius, cost_scaling_factor=cost_scaling_factor)
        cost = navfn_cost(inflated, allow_unknown=allow_unknown)
        if self._costs_p is not None:
            cost = np.maximum(cost, self.costs)
        return GridMap(self.free & np.isfinite(cost), self.connectivity, self.corner_cutting, self.resolution,
                       self.origin, cost)

    def cell_to_world(self, cell: Any) -> np.ndarray:
        """World (x, y) of cell centres; rows grow downwards, y grows upwards (ROS convention).

        3-D: world (x, y, z) of ``(layer, row, col)`` cells, z up the layers; n-D (d > 3): each axis ``i``
        to ``origin[i] + (index + 0.5) * resolution``.
        """
        if self.ndim != 2:
            return _nd_to_world(self, np.asarray(cell, dtype=np.float64))
        rc = np.asarray(cell, dtype=np.float64)
        r, c = rc[..., 0], rc[..., 1]
        x = self.origin[0] + (c + 0.5) * self.resolution
        y = self.origin[1] + (self.shape[0] - 1 - r + 0.5) * self.resolution
        return np.stack([x, y], axis=-1)

    def world_to_cell(self, xy: Any) -> np.ndarray:
        """(row, col) of the cell containing world point(s) (x, y); may lie outside the map (n-D: the
        inverse of :meth:`cell_to_world`)."""
        p = np.asarray(xy, dtype=np.float64)
        if self.ndim != 2:
            return _nd_from_world(self, p)
        c = np.floor((p[..., 0] - self.origin[0]) / self.resolution).astype(np.int64)
        r = self.shape[0] - 1 - np.floor((p[..., 1] - self.origin[1]) / self.resolution).astype(np.int64)
        return np.stack([r, c], axis=-1)

    # ------------------------------------------------------------------ readers (see biasedmin.io)
    @classmethod
    def from_image(cls, path: str | Path, **kwargs: Any) -> GridMap:
        """Read a PNG/PGM/BMP/JPEG occupancy image (light = free); see :func:`biasedmin.io.read_image`.

        Examples
        --------
        >>> import numpy as np, os, tempfile, biasedmin as bm
        >>> from PIL import Image
        >>> f = os.path.join(tempfile.mkdtemp(), "m.png")
        >>> Image.fromarray(np.array([[255, 0, 255]], np.uint8)).save(f)
        >>> bm.GridMap.from_image(f).free.tolist()
        [[True, False, True]]
        """
        return _read("image", path, **kwargs)

    @classmethod
    def from_ros(cls, yaml_path: str | Path, **kwargs: Any) -> GridMap:
        """Read a ROS map_server YAML + image; see :func:`biasedmin.io.read_ros`.

        Examples
        --------
        >>> import numpy as np, os, tempfile, biasedmin as bm
        >>> from PIL import Image
        >>> d = tempfile.mkdtemp()
        >>> Image.fromarray(np.array([[254, 0, 254]], np.uint8)).save(os.path.join(d, "m.pgm"))
        >>> _ = open(os.path.join(d, "m.yaml"), "w").write(
        ...     "image: m.pgm\\nresolution: 0.05\\norigin: [0.0, 0.0, 0.0]\\nnegate: 0\\n"
        ...     "occupied_thresh: 0.65\\nfree_thresh: 0.196\\n")
        >>> grid = bm.GridMap.from_ros(os.path.join(d, "m.yaml"))
        >>> grid.free.tolist(), grid.resolution
        ([[True, False, True]], 0.05)
        """
        return _read("ros", yaml_path, **kwargs)

    @classmethod
    def from_movingai(cls, map_path: str | Path, **kwargs: Any) -> GridMap:
        """Read a MovingAI ``.map`` file; see :func:`biasedmin.io.read_movingai`.

        Examples
        --------
        >>> import biasedmin as bm, os, tempfile
        >>> f = os.path.join(tempfile.mkdtemp(), "t.map")
        >>> _ = open(f, "w").write("type octile\\nheight 1\\nwidth 3\\nmap\\n.@.\\n")
        >>> bm.GridMap.from_movingai(f).free.tolist()
        [[True, False, True]]
        """
        return _read("movingai", map_path, **kwargs)

    @classmethod
    def from_npy(cls, path: str | Path, **kwargs: Any) -> GridMap:
        """Read a voxel map (or a 2-D map) saved by :func:`numpy.save`; see :func:`biasedmin.io.read_npy`.

        Examples
        --------
        >>> import numpy as np, os, tempfile, biasedmin as bm
        >>> f = os.path.join(tempfile.mkdtemp(), "v.npy")
        >>> np.save(f, np.array([[[1, 0], [1, 1]]], np.uint8))
        >>> bm.GridMap.from_npy(f, connectivity=6).n_free
        3
        """
        return _read("npy", path, **kwargs)

    @classmethod
    def from_image_stack(cls, source: Any, **kwargs: Any) -> GridMap:
        """Read a 3-D map from a folder or a list of occupancy images, one a layer; see
        :func:`biasedmin.io.read_image_stack`.

        Examples
        --------
        >>> import numpy as np, os, tempfile, biasedmin as bm
        >>> from PIL import Image
        >>> d = tempfile.mkdtemp()
        >>> for k in range(2):
        ...     Image.fromarray(np.full((2, 3), 255, np.uint8)).save(os.path.join(d, f"{k}.png"))
        >>> bm.GridMap.from_image_stack(d).shape
        (2, 2, 3)
        """
        return _read("image_stack", source, **kwargs)

    def __repr__(self) -> str:
        return (
            f"GridMap(shape={self.shape}, n_free={self.n_free}, connectivity={self.connectivity}, "
            f"corner_cutting={self.corner_cutting}, resolution={self.resolution}"
            + (")" if self._costs_p is None else ", costs=...)")
        )


def check_connectivity(connectivity: Any) -> int:
    """A grid's connectivity, 4 or 8 (:class:`~biasedmin.ParameterError` otherwise): the one check of it.

    Examples
    --------
    >>> from biasedmin.grid import check_connectivity
    >>> check_connectivity(8)
    8
    """
    if isinstance(connectivity, (bool, np.bool_)) or connectivity not in (4, 8):
        raise ParameterError(f"connectivity must be 4 or 8, got {connectivity!r}")
    return int(connectivity)


def check_cells(cells: Any, shape: tuple[int, int], free: Any, what: str = "cell",
                need_free: bool = True) -> list[tuple[int, int]]:
    """Validate ``(row, col)`` cells against a map of ``shape`` with free mask ``free``: the one cell check.

    ``cells`` is one pair or a sequence / (k, 2) array of pairs. Each must be a pair of integers inside the
    map and, with ``need_free``, on a free cell; at least one is needed. ``free`` is any array indexable by
    ``free[r, c]`` (numpy, Zarr or Dask), so engines that hold no :class:`GridMap` check cells the same way.
    Raises :class:`~biasedmin.DestinationError` naming the cell and ``what`` it is.

    Examples
    --------
    >>> import numpy as np
    >>> from biasedmin.grid import check_cells
    >>> free = np.array([[True, False], [True, True]])
    >>> check_cells([(0, 0), (1, 1)], free.shape, free, "goal")
    [(0, 0), (1, 1)]
    >>> check_cells((0, 1), free.shape, free, "goal")
    Traceback (most recent call last):
    ...
    biasedmin.errors.DestinationError: goal (0, 1) is on an obstacle
    """
    items = parse_cells(cells, what, len(shape))
    if not items:
        need = "BMC needs at least one leader" if what == "destination" else "at least one is needed"
        raise DestinationError(f"no {what} given: {need}")
    return [_check_cell(c, shape, free, what, need_free) for c in items]


def parse_cells(cells: Any, what: str = "cell", ndim: int = 2) -> list[tuple]:
    """``cells`` (one ``(row, col)`` pair, or a sequence / (k, 2) array of pairs) as a list of pairs, unchecked.

    ``ndim``: the cells' length on an n-D grid (one index tuple, or a sequence / (k, ndim) array of them).
    """
    if (isinstance(cells, (tuple, list, np.ndarray)) and len(cells) == ndim
            and all(np.ndim(v) == 0 for v in cells)):
        return [tuple(cells)]  # one (row, col) pair
    try:
        arr = np.asarray(cells)
        if arr.dtype == object:  # ragged, or not numbers at all
            raise ValueError
        if ndim != 2 and arr.shape[-1:] != (ndim,):
            raise ValueError
        return [tuple(v) for v in arr.reshape(-1, ndim).tolist()]
    except (TypeError, ValueError):
        kind = "(row, col) cells" if ndim == 2 else f"{ndim}-D cells (index tuples of {ndim} integers)"
        raise DestinationError(f"{what} must be {kind}, got {cells!r}") from None


def _check_cell(cell: Any, shape: tuple[int, ...], free: Any, what: str, need_free: bool) -> tuple[int, ...]:
    if len(shape) != 2:
        return _check_cell_nd(cell, shape, free, what, need_free)
    try:
        r, c = (int(v) for v in cell)
        exact = all(isinstance(v, (int, np.integer, str)) or float(v) == int(v) for v in cell)  # not 1.5 -> 1
    except (TypeError, ValueError, OverflowError):
        raise DestinationError(f"{what} must be a (row, col) pair of integers, got {cell!r}") from None
    if not exact:
        raise DestinationError(f"{what} must be a (row, col) pair of integers, got {cell!r}")
    rows, cols = shape
    if not (0 <= r < rows and 0 <= c < cols):
        raise DestinationError(f"{what} {(r, c)} is outside the map (rows 0..{rows - 1}, cols 0..{cols - 1})")
    if need_free and not (free[r, c] if isinstance(free, np.ndarray) else np.asarray(free[r, c])):  # Zarr, Dask
        raise DestinationError(f"{what} {(r, c)} is on an obstacle")
    return r, c


#: The file readers behind :meth:`GridMap.from_image`, ``from_ros`` and ``from_movingai``, by format. The
#: reader modules of :mod:`biasedmin.io` build GridMaps, so they import this module and register themselves
#: (``register_reader``) rather than this module importing them: no import circle between model and io.
_READERS: dict[str, Callable[..., GridMap]] = {}


def register_reader(kind: str, reader: Callable[..., GridMap]) -> None:
    """Make ``reader`` the one behind ``GridMap.from_<kind>`` (called by the reader modules of biasedmin.io)."""
    _READERS[kind] = reader


def _read(kind: str, path: str | Path, **kwargs: Any) -> GridMap:
    reader = _READERS.get(kind)
    if reader is None:  # only if biasedmin.io was never imported (``import biasedmin`` imports it)
        raise MapFormatError(f"no {kind} reader is registered: import biasedmin.io first", path)
    return reader(path, **kwargs)


def _check_costs(costs: Any, free: np.ndarray, diagonals: bool, resolution: float) -> tuple[np.ndarray, float, float]:
    """Per-cell costs checked and padded in one compiled pass (:func:`_scan_costs`): the flat read-only float64
    padded array (a border of inf, inf on obstacles) the cost-map kernels read, the largest finite cost and
    the cheapest move (:attr:`GridMap.min_weight`). Clears ``free`` where the costs are inf. NaN and negative
    costs are refused, naming the first such cell. A float64 input is read in place (no converted copy)."""
    try:
        c = np.asarray(costs, dtype=np.float64)
    except (TypeError, ValueError):
        raise MapFormatError(f"costs must be an array of numbers, got {type(costs).__name__}") from None
    if c.shape != free.shape:
        raise MapFormatError(f"costs must have the free mask's shape {free.shape}, got {c.shape}")
    rows, cols = c.shape
    out = np.empty((rows + 2) * (cols + 2))
    bad, top, orth, diag = _scan_costs(c, free, out)
    if bad >= 0:
        cell = (int(bad) // cols, int(bad) % cols)
        raise MapFormatError(f"costs must be >= 0 or inf (an obstacle): cell {cell} has cost {float(c[cell])!r}")
    out.flags.writeable = False
    # each class's cheapest move: fl(x * y) is monotone, so the minimum commutes with the scaling
    best = resolution * (0.5 * orth)
    if diagonals:
        best = min(best, resolution * math.sqrt(2) * (0.5 * diag))
    return out, top, (best if math.isfinite(best) else resolution)


@njit(cache=True, nogil=True)
def _scan_costs(c, free, out):
    """One pass over the costs ``c`` (rows, cols): writes ``out``, the flat padded costs ((rows + 2) * (cols + 2),
    inf on the border and wherever ``free`` is False or the cost is inf), clears ``free`` where the cost is
    inf, and returns ``(bad, top, orth, diag)``: the flat index of the first NaN or negative cost (-1 if none),
    the largest finite cost, and the least ``c_a + c_b`` over orthogonal and over diagonal neighbour pairs.
    Branch-free per cell (obstacles are random on real maps); a row with a bad cost is searched again."""
    rows, cols = c.shape
    w = cols + 2
    inf = np.inf
    for p in range(w):
        out[p] = inf
        out[(rows + 1) * w + p] = inf
    top = 0.0
    for r in range(rows):
        row = (r + 1) * w
        out[row] = inf
        out[row + w - 1] = inf
        bad = False
        for q in range(cols):
            v = c[r, q]
            bad |= not v >= 0  # NaN or negative
            ok = free[r, q] & (v < inf)
            o = v if ok else inf
            out[row + q + 1] = o
            free[r, q] = ok
            top = max(top, o if ok else 0.0)
        if bad:
            for q in range(cols):
                if not c[r, q] >= 0:
                    return r * cols + q, top, inf, inf
    orth, diag = _pair_minima(out, rows, cols)
    return -1, top, orth, diag


@njit(cache=True, nogil=True, fastmath={"nnan", "nsz"})
def _pair_minima(out, rows, cols):
    """The least ``c_a + c_b`` over orthogonal and over diagonal neighbour pairs of the padded costs ``out``
    (no NaN in it: the minima may be vectorised; inf on the border, so pairs leaving the grid never count)."""
    w = cols + 2
    orth = np.inf
    diag = np.inf
    for r in range(1, rows + 1):
        row = r * w
        for p in range(row + 1, row + cols + 1):
            v = out[p]
            orth = min(orth, min(v + out[p + 1], v + out[p + w]))
            diag = min(diag, min(v + out[p + w + 1], v + out[p + w - 1]))
    return orth, diag


def _legal_moves(free: np.ndarray, connectivity: int, corner_cutting: bool) -> np.ndarray:
    rows, cols = free.shape
    pad = np.zeros((rows + 2, cols + 2), dtype=bool)
    pad[1:-1, 1:-1] = free

    def at(dr: int, dc: int) -> np.ndarray:
        return pad[1 + dr : 1 + dr + rows, 1 + dc : 1 + dc + cols]

    moves = np.zeros((rows, cols), dtype=np.uint8)
    n_dirs = 4 if connectivity == 4 else 8
    for k in range(n_dirs):
        dr, dc = int(DIRECTIONS[k, 0]), int(DIRECTIONS[k, 1])
        ok = free & at(dr, dc)
        if k >= 4 and not corner_cutting:
            ok &= at(dr, 0) & at(0, dc)
        moves |= ok.astype(np.uint8) << np.uint8(k)
    return moves


# ---------------------------------------------------------------------------------------------- n-D grids
def nd_connectivities(ndim: int) -> tuple[int, ...]:
    """The connectivities of a ``ndim``-D grid: the moves along at most 1, 2, ..., ``ndim`` axes.

    Examples
    --------
    >>> from biasedmin.grid import nd_connectivities
    >>> nd_connectivities(2), nd_connectivities(3)
    ((4, 8), (6, 18, 26))
    """
    return tuple(sum(math.comb(ndim, j) * 2**j for j in range(1, m + 1)) for m in range(1, ndim + 1))


def nd_directions(ndim: int, connectivity: int) -> np.ndarray:
    """The moves of a ``connectivity``-connected ``ndim``-D grid, in bit order: by the number of axes they
    move along (faces, then edges, then corners), lexicographic within (read-only int64 (k, ndim)).

    Examples
    --------
    >>> from biasedmin.grid import nd_directions
    >>> nd_directions(3, 6).tolist()
    [[-1, 0, 0], [0, -1, 0], [0, 0, -1], [0, 0, 1], [0, 1, 0], [1, 0, 0]]
    """
    m = nd_connectivities(ndim).index(_check_nd_connectivity(connectivity, ndim)) + 1
    moves = [v for v in itertools.product((-1, 0, 1), repeat=ndim) if 0 < sum(map(abs, v)) <= m]
    moves.sort(key=lambda v: sum(map(abs, v)))  # stable: lexicographic within a kind
    out = np.array(moves, dtype=np.int64).reshape(-1, ndim)
    out.flags.writeable = False
    return out


def _check_nd_connectivity(connectivity: Any, ndim: int) -> int:
    allowed = nd_connectivities(ndim)
    if isinstance(connectivity, (bool, np.bool_)) or connectivity not in allowed:
        names = {6: "faces", 18: "faces and edges", 26: "faces, edges and corners"}
        hint = ", ".join(f"{c} ({names[c]})" for c in allowed) if ndim == 3 else ", ".join(map(str, allowed))
        raise ParameterError(f"connectivity of a {ndim}-D grid must be one of {hint}, got {connectivity!r}")
    return int(connectivity)


def _nd_origin(origin: Any, ndim: int) -> tuple[float, ...]:
    try:
        vals = tuple(float(v) for v in origin)
    except (TypeError, ValueError):
        raise MapFormatError(f"origin must be {ndim} numbers, got {origin!r}") from None
    if len(vals) == 2:  # the default (x, y): the other axes at 0
        vals = vals + (0.0,) * (ndim - 2)
    if len(vals) != ndim or not all(math.isfinite(v) for v in vals):
        raise MapFormatError(f"origin of a {ndim}-D grid must be {ndim} finite numbers, got {origin!r}")
    return vals


def _nd_legal(free: np.ndarray, dirs: np.ndarray, corner_cutting: bool):
    """``(k, mask)`` for each move: where move ``dirs[k]`` is legal (both ends free and, without
    ``corner_cutting``, every cell of the unit box the move spans; see the module docstring)."""
    d = free.ndim
    pad = np.zeros(tuple(n + 2 for n in free.shape), dtype=bool)
    pad[(slice(1, -1),) * d] = free

    def at(v) -> np.ndarray:
        return pad[tuple(slice(1 + o, 1 + o + n) for o, n in zip(v, free.shape, strict=True))]

    for k, v in enumerate(dirs.tolist()):
        ok = free & at(v)
        axes = [i for i in range(d) if v[i]]
        if not corner_cutting and len(axes) > 1:
            for part in itertools.product((0, 1), repeat=len(axes)):
                if 0 < sum(part) < len(axes):
                    u = [0] * d
                    for i, keep in zip(axes, part, strict=True):
                        u[i] = v[i] * keep
                    ok &= at(u)
        yield k, ok


def _nd_graph(grid: GridMap, ids: np.ndarray, n: int):
    """The grid's network as a Graph on the numbering ``ids`` (-1: not a node) of ``n`` nodes."""
    from .errors import GraphError

    if grid.n_free == 0:
        raise GraphError("the grid has no free cell")
    us, vs, ws = [], [], []
    costs = grid.step_costs
    strides = np.array([int(np.prod(grid.shape[i + 1:])) for i in range(grid.ndim)], dtype=np.int64)
    flat_ids = ids.ravel()
    for k, ok in _nd_legal(grid.free, grid.directions, grid.corner_cutting):
        src = np.flatnonzero(ok)
        if src.size == 0:
            continue
        us.append(flat_ids[src])
        vs.append(flat_ids[src + int(grid.directions[k] @ strides)])
        ws.append(np.full(src.size, costs[k]))
    return _edges_graph(us, vs, ws, n)


def _edges_graph(us: list, vs: list, ws: list, n: int, by_target: bool = True) -> Any:
    """An undirected :class:`~biasedmin.Graph` of ``n`` nodes from per-move lists of edge sources, targets and
    weights; each row sorted by target (``by_target``) or kept in the order of the lists (stable)."""
    from .graph import Graph

    u = np.concatenate(us) if us else np.zeros(0, np.int64)
    v = np.concatenate(vs) if vs else np.zeros(0, np.int64)
    w = np.concatenate(ws) if ws else np.zeros(0)
    order = np.lexsort((v, u)) if by_target else np.argsort(u, kind="stable")
    indptr = np.zeros(n + 1, dtype=np.int64)
    np.cumsum(np.bincount(u, minlength=n), out=indptr[1:])
    return Graph(indptr, v[order], w[order], directed=False)


def _nd_move_ok(grid: GridMap, a: tuple[int, ...], v: Any) -> bool:
    """Whether move ``v`` from cell ``a`` is legal (the rule of :func:`_nd_legal`, at one cell)."""
    def free_at(u) -> bool:
        b = tuple(x + o for x, o in zip(a, u, strict=True))
        return all(0 <= x < n for x, n in zip(b, grid.shape, strict=True)) and bool(grid.free[b])

    if not (free_at([0] * grid.ndim) and free_at(v)):
        return False
    axes = [i for i in range(grid.ndim) if v[i]]
    if grid.corner_cutting or len(axes) < 2:
        return True
    for part in itertools.product((0, 1), repeat=len(axes)):
        if 0 < sum(part) < len(axes):
            u = [0] * grid.ndim
            for i, keep in zip(axes, part, strict=True):
                u[i] = v[i] * keep
            if not free_at(u):
                return False
    return True


def _nd_neighbors(grid: GridMap, cell: tuple[int, ...]) -> tuple[list[tuple[int, ...]], list[float]]:
    out, w = [], []
    costs = grid.step_costs
    for k, v in enumerate(grid.directions.tolist()):
        if _nd_move_ok(grid, cell, v):
            out.append(tuple(x + o for x, o in zip(cell, v, strict=True)))
            w.append(float(costs[k]))
    return out, w


def path_steps_nd(grid: GridMap, path: list) -> np.ndarray:
    """Move costs along a path of n-D cells (every cell checked, every move checked legal)."""
    cells = [grid.check_cell(c, "path node") for c in path]
    lookup = {tuple(v): k for k, v in enumerate(grid.directions.tolist())}
    costs = grid.step_costs
    out = []
    for a, b in zip(cells[:-1], cells[1:], strict=True):
        v = tuple(y - x for x, y in zip(a, b, strict=True))
        k = lookup.get(v)
        if k is None or not _nd_move_ok(grid, a, v):
            raise ValueError(f"{a} -> {b} is not an edge")
        out.append(costs[k])
    return np.asarray(out, dtype=np.float64)


def _nd_to_world(grid: GridMap, ix: np.ndarray) -> np.ndarray:
    res, o = grid.resolution, np.asarray(grid.origin)
    if grid.ndim == 3:  # (layer, row, col) -> (x, y, z): x along the columns, y up the rows, z up the layers
        lay, r, c = ix[..., 0], ix[..., 1], ix[..., 2]
        return np.stack([o[0] + (c + 0.5) * res, o[1] + (grid.shape[1] - 1 - r + 0.5) * res,
                         o[2] + (lay + 0.5) * res], axis=-1)
    return o + (ix + 0.5) * res


def _nd_from_world(grid: GridMap, p: np.ndarray) -> np.ndarray:
    res, o = grid.resolution, np.asarray(grid.origin)
    q = np.floor((p - o) / res).astype(np.int64)
    if grid.ndim == 3:
        return np.stack([q[..., 2], grid.shape[1] - 1 - q[..., 1], q[..., 0]], axis=-1)
    return q


def _check_cell_nd(cell: Any, shape: tuple[int, ...], free: Any, what: str, need_free: bool) -> tuple[int, ...]:
    d = len(shape)
    try:
        ix = tuple(int(v) for v in cell)
        exact = all(isinstance(v, (int, np.integer, str)) or float(v) == int(v) for v in cell)
    except (TypeError, ValueError, OverflowError):
        raise DestinationError(f"{what} must be a {d}-D cell ({d} integers), got {cell!r}") from None
    if not exact or len(ix) != d:
        raise DestinationError(f"{what} must be a {d}-D cell ({d} integers), got {cell!r}")
    if not all(0 <= v < n for v, n in zip(ix, shape, strict=True)):
        ranges = ", ".join(f"0..{n - 1}" for n in shape)
        raise DestinationError(f"{what} {ix} is outside the map (axes {ranges})")
    if need_free and not (free[ix] if isinstance(free, np.ndarray) else np.asarray(free[ix])):
        raise DestinationError(f"{what} {ix} is on an obstacle")
    return ix
