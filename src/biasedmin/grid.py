"""The grid model: an occupancy grid whose free cells are the nodes of a BMC network.

Cells are ``(row, col)`` with row 0 at the top. Neighbours are implicit: ``connectivity=4`` uses the four
orthogonal moves (cost 1), ``connectivity=8`` adds diagonals (cost sqrt(2)); without ``corner_cutting`` a
diagonal move needs both orthogonal cells beside it free (the MovingAI rule). Costs are multiplied by
``resolution`` so that distances come out in map units (metres for a ROS map).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from .errors import DestinationError, MapFormatError

__all__ = ["GridMap", "DIRECTIONS"]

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
        Size of a cell in map units; move costs are ``resolution`` and ``resolution * sqrt(2)``.
    origin : (float, float)
        World ``(x, y)`` of the lower-left corner of the lower-left cell (the ROS convention).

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
        if connectivity not in (4, 8):
            raise MapFormatError(f"connectivity must be 4 or 8, got {connectivity!r}")
        resolution = float(resolution)
        if not (math.isfinite(resolution) and resolution > 0):
            raise MapFormatError(f"resolution must be a finite number > 0, got {resolution!r}")
        free_copy = np.array(arr, dtype=bool, order="C", copy=True)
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

    # ------------------------------------------------------------------ basic properties
    @property
    def shape(self) -> tuple[int, int]:
        return self.free.shape  # type: ignore[return-value]

    @property
    def n_free(self) -> int:
        return int(np.count_nonzero(self.free))

    @property
    def n_nodes(self) -> int:
        """Number of nodes (free cells)."""
        return self.n_free

    @property
    def step_costs(self) -> np.ndarray:
        """Cost of each of the eight :data:`DIRECTIONS` (diagonals unused when 4-connected)."""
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
        costs = self.step_costs
        out, w = [], []
        for k in range(8):
            if bits >> k & 1:
                out.append((r + int(DIRECTIONS[k, 0]), c + int(DIRECTIONS[k, 1])))
                w.append(float(costs[k]))
        return out, w

    def check_cell(self, cell: Any, what: str = "cell") -> tuple[int, int]:
        """Validate a (row, col) cell: inside the map and free; return it as a tuple of ints."""
        try:
            r, c = (int(v) for v in cell)
            exact = all(isinstance(v, (int, np.integer, str)) or float(v) == int(v) for v in cell)  # not 1.5 -> 1
        except (TypeError, ValueError, OverflowError):
            raise DestinationError(f"{what} must be a (row, col) pair of integers, got {cell!r}") from None
        if not exact:
            raise DestinationError(f"{what} must be a (row, col) pair of integers, got {cell!r}")
        rows, cols = self.shape
        if not (0 <= r < rows and 0 <= c < cols):
            raise DestinationError(f"{what} {(r, c)} is outside the map (rows 0..{rows - 1}, cols 0..{cols - 1})")
        if not self.free[r, c]:
            raise DestinationError(f"{what} {(r, c)} is on an obstacle")
        return r, c

    # ------------------------------------------------------------------ conversions
    def graph(self):
        """The same network as an explicit :class:`~biasedmin.Graph` (node ids = :attr:`node_ids`)."""
        from .graph import Graph

        ids = self.node_ids
        rows, cols = self.shape
        us, vs, ws = [], [], []
        costs = self.step_costs
        for k in range(8):
            bit = (self.moves >> k) & 1
            r, c = np.nonzero(bit)
            if r.size == 0:
                continue
            us.append(ids[r, c])
            vs.append(ids[r + DIRECTIONS[k, 0], c + DIRECTIONS[k, 1]])
            ws.append(np.full(r.size, costs[k]))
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
        """Read a PNG/PGM/BMP/JPEG occupancy image (light = free); see :func:`biasedmin.io.read_image`."""
        from .io import read_image

        return read_image(path, **kwargs)

    @classmethod
    def from_ros(cls, yaml_path: str | Path, **kwargs: Any) -> GridMap:
        """Read a ROS map_server YAML + image; see :func:`biasedmin.io.read_ros`."""
        from .io import read_ros

        return read_ros(yaml_path, **kwargs)

    @classmethod
    def from_movingai(cls, map_path: str | Path, **kwargs: Any) -> GridMap:
        """Read a MovingAI ``.map`` file; see :func:`biasedmin.io.read_movingai`."""
        from .io import read_movingai

        return read_movingai(map_path, **kwargs)

    def __repr__(self) -> str:
        return (
            f"GridMap(shape={self.shape}, n_free={self.n_free}, connectivity={self.connectivity}, "
            f"corner_cutting={self.corner_cutting}, resolution={self.resolution})"
        )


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
