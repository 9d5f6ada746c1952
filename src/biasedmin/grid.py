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
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from .errors import DestinationError, MapFormatError, ParameterError

__all__ = ["GridMap", "DIRECTIONS", "check_connectivity", "check_cells", "parse_cells",
           "register_reader"]

#: The eight moves (drow, dcol) in bit order: N, E, S, W, then NE, SE, SW, NW.
DIRECTIONS = np.array([(-1, 0), (0, 1), (1, 0), (0, -1), (-1, 1), (1, 1), (1, -1), (-1, -1)], dtype=np.int64)
_UNIT = np.array([1.0, 1.0, 1.0, 1.0, math.sqrt(2), math.sqrt(2), math.sqrt(2), math.sqrt(2)])


class GridMap:
    """An occupancy grid: a boolean free mask plus the movement rules.

    Parameters
    ----------
    free : array_like of bool, shape (rows, cols)
        True where a cell is free (traversable). Copied; the caller's array is never modified.
    connectivity : {4, 8}
    corner_cutting : bool
        Allow a diagonal move past a blocked orthogonal cell (default False: both must be free).
    resolution : float
        Size of a cell in map units; step lengths are ``resolution`` and ``resolution * sqrt(2)``.
    origin : (float, float)
        World ``(x, y)`` of the lower-left corner of the lower-left cell (the ROS convention).
    costs : array_like of float, shape (rows, cols), optional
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
    """

    def __init__(
        self,
        free: Any,
        connectivity: int = 8,
        corner_cutting: bool = False,
        resolution: float = 1.0,
        origin: tuple[float, float] = (0.0, 0.0),
        costs: Any = None,
    ) -> None:
        arr = np.asarray(free)
        if arr.ndim != 2:
            raise MapFormatError(f"a grid's free mask must be 2-D, got shape {arr.shape}")
        if arr.size == 0:
            raise MapFormatError(f"empty grid: shape {arr.shape}")
        if arr.dtype != bool:
            if not (np.issubdtype(arr.dtype, np.integer) or np.issubdtype(arr.dtype, np.bool_)):
                raise MapFormatError(f"a grid's free mask must be boolean (True = free), got dtype {arr.dtype}")
            arr = arr != 0
        connectivity = check_connectivity(connectivity)
        resolution = float(resolution)
        if not (math.isfinite(resolution) and resolution > 0):
            raise MapFormatError(f"resolution must be a finite number > 0, got {resolution!r}")
        free_copy = np.array(arr, dtype=bool, order="C", copy=True)
        self._costs = None if costs is None else _check_costs(costs, free_copy)  # inf cells leave free_copy
        free_copy.flags.writeable = False
        self.free = free_copy
        self.connectivity = int(connectivity)
        self.corner_cutting = bool(corner_cutting)
        self.resolution = resolution
        try:
            ox, oy = (float(v) for v in origin)
        except (TypeError, ValueError):
            raise MapFormatError(f"origin must be two numbers (x, y), got {origin!r}") from None
        if not (math.isfinite(ox) and math.isfinite(oy)):
            raise MapFormatError(f"origin must be finite, got {origin!r}")
        self.origin = (ox, oy)
        self._moves: np.ndarray | None = None
        self._node_ids: np.ndarray | None = None
        self._offsets: np.ndarray | None = None
        self._min_weight: float | None = None
        self._state_graph = None

    # ------------------------------------------------------------------ basic properties
    @property
    def shape(self) -> tuple[int, int]:
        return self.free.shape  # type: ignore[return-value]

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

        Examples
        --------
        >>> import numpy as np, biasedmin as bm
        >>> grid = bm.GridMap(np.ones((1, 3), bool), costs=[[1.0, np.inf, 2.0]])
        >>> grid.costs.tolist(), grid.free.tolist()
        ([[1.0, inf, 2.0]], [[True, False, True]])
        """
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
        if self._costs is None:
            return self.resolution
        if self._min_weight is None:
            c = self._costs
            rows, cols = c.shape
            best = math.inf
            pairs = ((0, 1), (1, 0)) + (((1, 1), (1, -1)) if self.connectivity == 8 else ())
            chunk = max(1, (1 << 18) // cols)  # rows per pass: the sums stay in the cache (no big temporaries)
            for dr, dc in pairs:  # each undirected pair once, by slices (no index arrays)
                step = self.resolution * (math.sqrt(2) if dr and dc else 1.0)
                for r0 in range(0, rows - dr, chunk):
                    r1 = min(rows - dr, r0 + chunk)
                    a = c[r0:r1, max(0, -dc):cols - max(0, dc)]
                    b = c[r0 + dr:r1 + dr, max(0, dc):cols - max(0, -dc) if dc < 0 else cols]
                    if a.size:  # fl(x * y) is monotone: the min commutes with the scaling
                        best = min(best, step * (0.5 * float(np.min(a + b))))
            self._min_weight = best if math.isfinite(best) else self.resolution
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
        if self._costs is None:
            return np.full(np.shape(index), step) if np.ndim(index) else float(step)
        c = self._costs.ravel()
        i = np.asarray(index, dtype=np.int64)
        return step * (0.5 * (c[i] + c[i + self.offsets[k]]))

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
        rc = np.asarray(cell, dtype=np.int64)
        idx = rc[..., 0] * self.shape[1] + rc[..., 1]
        return int(idx) if idx.ndim == 0 else idx

    def cell_of(self, index: Any) -> Any:
        """The ``(row, col)`` cell of a state index, or a list of cells of an array of them (the inverse of
        :meth:`state_index`; Python ints, unchecked)."""
        if np.ndim(index) == 0:
            r, c = divmod(int(index), self.shape[1])
            return r, c
        rows, cols = np.divmod(np.asarray(index, dtype=np.int64).ravel(), self.shape[1])
        return list(zip(rows.tolist(), cols.tolist(), strict=True))

    @property
    def step_costs(self) -> np.ndarray:
        """Step length of each of the eight :data:`DIRECTIONS` (diagonals unused when 4-connected): the cost
        of a move without ``costs``; with them see :meth:`move_weights`."""
        return _UNIT * self.resolution

    @property
    def moves(self) -> np.ndarray:
        """uint8 array (rows, cols): bit k set where move ``DIRECTIONS[k]`` from that cell is legal."""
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
        """(n_free, 2) array of the free cells (row, col) in node order."""
        return np.argwhere(self.free)

    def neighbors(self, cell: tuple[int, int]) -> tuple[list[tuple[int, int]], list[float]]:
        """Legal neighbour cells of ``cell`` and the cost of each move."""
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
        """Validate a (row, col) cell: inside the map and free; return it as a tuple of ints."""
        return _check_cell(cell, self.shape, self.free, what, True)

    def check_cells(self, cells: Any, what: str = "cell", need_free: bool = True) -> list[tuple[int, int]]:
        """Validate one (row, col) cell or a sequence of cells; see :func:`check_cells`."""
        return check_cells(cells, self.shape, self.free, what, need_free)

    # ------------------------------------------------------------------ conversions
    def graph(self):
        """The same network as an explicit :class:`~biasedmin.Graph` (node ids = :attr:`node_ids`)."""
        from .graph import Graph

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
        u = np.concatenate(us) if us else np.zeros(0, np.int64)
        v = np.concatenate(vs) if vs else np.zeros(0, np.int64)
        w = np.concatenate(ws) if ws else np.zeros(0)
        order = np.lexsort((v, u))
        u, v, w = u[order], v[order], w[order]
        indptr = np.zeros(n + 1, dtype=np.int64)
        np.cumsum(np.bincount(u, minlength=n), out=indptr[1:])
        return Graph(indptr, v, w, directed=False)

    def state_graph(self):
        """The grid as a :class:`~biasedmin.Graph` on the state index (every cell a node, obstacles isolated),
        with the move weights of :meth:`move_weights`; cached. Neighbours come in :data:`DIRECTIONS` order.

        The engines' route for the methods that have no cost-map grid kernel (rounds, the ODE): their
        states are the grid's flat states, so no renumbering is needed.

        Examples
        --------
        >>> import numpy as np, biasedmin as bm
        >>> g = bm.GridMap(np.ones((1, 3), bool), costs=[[1.0, 3.0, 1.0]], connectivity=4).state_graph()
        >>> g.n_nodes, g.neighbors(1)[1].tolist()
        (3, [2.0, 2.0])
        """
        if self._state_graph is None:
            from .graph import Graph

            n = self.n_states
            moves = self.moves.ravel()
            us, vs, ws = [], [], []
            for k in range(8):
                i = np.flatnonzero((moves >> k) & 1)
                us.append(i)
                vs.append(i + self.offsets[k])
                ws.append(np.asarray(self.move_weights(k, i), dtype=np.float64))
            u, v, w = np.concatenate(us), np.concatenate(vs), np.concatenate(ws)
            order = np.argsort(u, kind="stable")  # by node, then in DIRECTIONS order
            indptr = np.zeros(n + 1, dtype=np.int64)
            np.cumsum(np.bincount(u, minlength=n), out=indptr[1:])
            self._state_graph = Graph(indptr, v[order], w[order], directed=False)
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
        if self._costs is not None:
            cost = np.maximum(cost, self._costs)
        return GridMap(self.free & np.isfinite(cost), self.connectivity, self.corner_cutting, self.resolution,
                       self.origin, cost)

    def cell_to_world(self, cell: Any) -> np.ndarray:
        """World (x, y) of cell centres; rows grow downwards, y grows upwards (ROS convention)."""
        rc = np.asarray(cell, dtype=np.float64)
        r, c = rc[..., 0], rc[..., 1]
        x = self.origin[0] + (c + 0.5) * self.resolution
        y = self.origin[1] + (self.shape[0] - 1 - r + 0.5) * self.resolution
        return np.stack([x, y], axis=-1)

    def world_to_cell(self, xy: Any) -> np.ndarray:
        """(row, col) of the cell containing world point(s) (x, y); may lie outside the map."""
        p = np.asarray(xy, dtype=np.float64)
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

    def __repr__(self) -> str:
        return (
            f"GridMap(shape={self.shape}, n_free={self.n_free}, connectivity={self.connectivity}, "
            f"corner_cutting={self.corner_cutting}, resolution={self.resolution}"
            + (")" if self._costs is None else ", costs=...)")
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
    items = parse_cells(cells, what)
    if not items:
        need = "BMC needs at least one leader" if what == "destination" else "at least one is needed"
        raise DestinationError(f"no {what} given: {need}")
    return [_check_cell(c, shape, free, what, need_free) for c in items]


def parse_cells(cells: Any, what: str = "cell") -> list[tuple]:
    """``cells`` (one ``(row, col)`` pair, or a sequence / (k, 2) array of pairs) as a list of pairs, unchecked."""
    if isinstance(cells, (tuple, list, np.ndarray)) and len(cells) == 2 and all(np.ndim(v) == 0 for v in cells):
        return [tuple(cells)]  # one (row, col) pair
    try:
        arr = np.asarray(cells)
        if arr.dtype == object:  # ragged, or not numbers at all
            raise ValueError
        return [tuple(v) for v in arr.reshape(-1, 2).tolist()]
    except (TypeError, ValueError):
        raise DestinationError(f"{what} must be (row, col) cells, got {cells!r}") from None


def _check_cell(cell: Any, shape: tuple[int, int], free: Any, what: str, need_free: bool) -> tuple[int, int]:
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


def _check_costs(costs: Any, free: np.ndarray) -> np.ndarray:
    """Per-cell costs as a read-only float64 C array with inf on obstacles; clears ``free`` where they are inf.
    NaN and negative costs are refused, naming the first such cell."""
    try:
        c = np.array(costs, dtype=np.float64, order="C", copy=True)
    except (TypeError, ValueError):
        raise MapFormatError(f"costs must be an array of numbers, got {type(costs).__name__}") from None
    if c.shape != free.shape:
        raise MapFormatError(f"costs must have the free mask's shape {free.shape}, got {c.shape}")
    bad = np.isnan(c) | (c < 0)
    if bad.any():
        cell = tuple(int(v) for v in np.argwhere(bad)[0])
        raise MapFormatError(f"costs must be >= 0 or inf (an obstacle): cell {cell} has cost {float(c[cell])!r}")
    free &= np.isfinite(c)
    c[~free] = np.inf
    c.flags.writeable = False
    return c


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
