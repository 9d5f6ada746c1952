"""Coverage metrics measured from the path itself: coverage ratio, moves, overlap, turns, rotation and the
estimated execution time T = length / speed + rotation / turn rate.

Examples
--------
>>> import numpy as np, biasedmin as bm
>>> grid = bm.GridMap(np.ones((2, 3), bool), connectivity=4)
>>> m = bm.coverage_metrics(grid, [(0, 0), (0, 1), (0, 2), (1, 2), (1, 1), (1, 0)])
>>> m["moves"], m["turns"]
(5, 2)
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..grid import GridMap, check_connectivity

__all__ = ["coverage_metrics", "turn_profile", "configuration_space", "turns_moves", "PlanTime"]


def configuration_space(grid: GridMap, tool: int = 1) -> np.ndarray:
    """Cells where a ``tool x tool`` footprint anchored at its top-left cell lies entirely on free cells.

    Examples
    --------
    >>> import numpy as np, biasedmin as bm
    >>> from biasedmin.coverage import configuration_space
    >>> configuration_space(bm.GridMap(np.ones((3, 3), bool)), tool=2).astype(int).tolist()
    [[1, 1, 0], [1, 1, 0], [0, 0, 0]]
    """
    k = int(tool)
    free = grid.free
    if k == 1:
        return free.copy()
    rows, cols = free.shape
    conf = np.zeros_like(free)
    if k > rows or k > cols:
        return conf
    s = np.zeros((rows + 1, cols + 1), dtype=np.int64)
    s[1:, 1:] = np.cumsum(np.cumsum(free, axis=0), axis=1)
    win = s[k:, k:] - s[:-k, k:] - s[k:, :-k] + s[:-k, :-k]
    conf[: rows - k + 1, : cols - k + 1] = win == k * k
    return conf


def _dilate(mask: np.ndarray, k: int) -> np.ndarray:
    """Cells covered by some footprint anchored in ``mask`` (anchors up to k-1 above/left of the cell)."""
    if k == 1:
        return mask.copy()
    rows, cols = mask.shape
    s = np.zeros((rows + 1, cols + 1), dtype=np.int64)
    s[1:, 1:] = np.cumsum(np.cumsum(mask, axis=0), axis=1)
    r = np.arange(rows)
    c = np.arange(cols)
    r0, c0 = np.maximum(r - k + 1, 0), np.maximum(c - k + 1, 0)
    win = s[r + 1][:, c + 1] - s[r0][:, c + 1] - s[r + 1][:, c0] + s[r0][:, c0]
    return win > 0


def turn_profile(path: Any) -> tuple[np.ndarray, np.ndarray]:
    """Move vectors' headings [rad] and the heading change at every move after the first.

    A change is wrapped into (-pi, pi]; a 180 degree reversal counts as one turn of pi.

    Examples
    --------
    >>> from biasedmin.coverage import turn_profile
    >>> h, d = turn_profile([(0, 0), (0, 1), (1, 1), (1, 0)])
    >>> [round(float(v), 3) for v in d]
    [-1.571, -1.571]
    """
    p = np.asarray(path, dtype=np.float64).reshape(-1, 2)
    if len(p) < 2:
        return np.zeros(0), np.zeros(0)
    dv = np.diff(p, axis=0)
    head = np.arctan2(-dv[:, 0], dv[:, 1])  # rows grow downwards: north is -row
    dth = np.diff(head)
    dth = (dth + np.pi) % (2 * np.pi) - np.pi
    dth[np.isclose(dth, -np.pi)] = np.pi
    return head, dth


def coverage_metrics(grid: GridMap, path: Any, tool: int = 1, reachable: np.ndarray | None = None,
                     speed: float = 0.3, turn_rate: float = 0.52, connectivity: int | None = None) -> dict:
    """The standard coverage metrics of a path (coverage_anchors.md section 4).

    Definitions (R = reachable free cells, C = covered cells, counted on the map's cells):

    - ``coverage_ratio`` = |C ∩ R| / |R|; ``n_reachable``, ``n_covered``, ``n_unreachable`` (free cells not in R).
    - ``moves`` = number of steps; ``length_cells`` = Euclidean length in cells (diagonal sqrt 2);
      ``length_m`` = that times the resolution.
    - ``overlap`` = (swept - |C|) / |C| where ``swept`` counts the cells entering the footprint at every move
      (k^2 at the start, k per straight move, 2k - 1 per diagonal move). For ``tool=1`` and full coverage this
      is (moves - (|R| - 1)) / |R|, the revisit moves per free cell.
    - ``revisits`` = path positions already occupied earlier.
    - ``turns`` = heading changes (a 180 degree reversal counts 1); ``turns_per_cell`` = turns / |C|;
      ``rotation_rad`` = sum |dtheta|.
    - ``time_s`` = T = length_m / speed + rotation_rad / turn_rate (IPA's estimate, v = 0.3 m/s, omega = 0.52
      rad/s); ``turn_rate`` (also under its old key ``omega``) and ``speed`` echo the figures used.
    - ``moves_lower_bound`` = a lower bound on moves: |R| - 1 for tool 1, else ceil((|R| - k^2) / s) with s =
      k (4-connected) or 2k - 1 (diagonals).

    Parameters
    ----------
    grid : GridMap
    path : sequence of (row, col)
        Footprint anchors (top-left cells) in order.
    tool : int
    reachable : bool array, optional
        R; default: the free cells (all of them count as reachable).
    speed, turn_rate : float
        The robot's linear speed [m/s] and turn rate [rad/s] for ``time_s``.
    connectivity : {4, 8}, optional
        Moves of the plan (default: the grid's), for the lower bound on moves.

    Returns
    -------
    dict
        The metrics above.

    Examples
    --------
    >>> import numpy as np, biasedmin as bm
    >>> grid = bm.GridMap(np.ones((2, 3), bool), connectivity=4)
    >>> m = bm.coverage_metrics(grid, [(0, 0), (0, 1), (0, 2), (1, 2), (1, 1), (1, 0)])
    >>> m["coverage_ratio"], m["moves"], m["overlap"], m["turns"]
    (1.0, 5, 0.0, 2)
    """
    k = int(tool)
    p = np.asarray(path, dtype=np.int64).reshape(-1, 2)
    rows, cols = grid.shape
    reach = grid.free if reachable is None else np.asarray(reachable, dtype=bool)
    covered = np.zeros((rows, cols), dtype=bool)
    anchors = np.zeros((rows, cols), dtype=bool)
    anchors[p[:, 0], p[:, 1]] = True
    covered = _dilate(anchors, k) & grid.free
    n_r = int(reach.sum())
    n_c = int((covered & reach).sum())
    moves = len(p) - 1
    length_cells, n_diag, turns, rotation = _drive(p)
    length_m = length_cells * grid.resolution
    swept = k * k + (moves - n_diag) * k + n_diag * (2 * k - 1)
    n_cov_all = int(covered.sum())
    conn = grid.connectivity if connectivity is None else check_connectivity(connectivity)
    step = k if conn == 4 else 2 * k - 1
    lb = n_r - 1 if k == 1 else max(0, math.ceil((n_r - k * k) / step))
    uniq = int(np.unique(p[:, 0] * (int(p[:, 1].max()) + 1 if len(p) else 1) + p[:, 1]).size)
    return {
        "coverage_ratio": n_c / n_r if n_r else 1.0,
        "n_reachable": n_r,
        "n_covered": n_c,
        "n_unreachable": int((grid.free & ~reach).sum()),
        "moves": moves,
        "moves_lower_bound": lb,
        "length_cells": length_cells,
        "length_m": length_m,
        "overlap": (swept - n_cov_all) / n_cov_all if n_cov_all else 0.0,
        "revisits": len(p) - uniq,
        "turns": turns,
        "turns_per_cell": turns / n_c if n_c else 0.0,
        "rotation_rad": rotation,
        "time_s": _time(length_m, rotation, speed, turn_rate),
        "speed": speed,
        "turn_rate": turn_rate,
        "omega": turn_rate,
        "resolution": grid.resolution,
    }


def turns_moves(path_f: np.ndarray) -> tuple[int, int]:
    """Turns (heading changes) and moves of a path of flat cells (a move's flat offset gives its heading).

    Examples
    --------
    >>> from biasedmin.coverage.metrics import turns_moves
    >>> turns_moves([0, 1, 2, 7, 12])
    (1, 4)
    """
    d = np.diff(np.asarray(path_f, dtype=np.int64))
    return int(np.count_nonzero(d[1:] != d[:-1])), int(d.size)


def _drive(p: np.ndarray) -> tuple[float, int, int, float]:
    """Length in cells (diagonal sqrt 2), diagonal moves, turns and total rotation [rad] of an (n, 2) path."""
    dv = np.abs(np.diff(p, axis=0))
    diag = (dv[:, 0] == 1) & (dv[:, 1] == 1) if len(p) > 1 else np.zeros(0, bool)
    n_diag = int(diag.sum())
    length_cells = (len(p) - 1 - n_diag) + n_diag * math.sqrt(2)
    _, dth = turn_profile(p)
    return length_cells, n_diag, int(np.count_nonzero(np.abs(dth) > 1e-9)), float(np.abs(dth).sum())


def _time(length_m: float, rotation: float, speed: float, turn_rate: float) -> float:
    """The estimated execution time T [s] (IPA's): drive at ``speed``, turn on the spot at ``turn_rate``."""
    return length_m / speed + rotation / turn_rate


def _distinct(f: np.ndarray) -> int:
    """The number of distinct cells of a path of flat cells: ``np.unique(f).size``, by a count per cell (the
    planner asks it of every candidate plan: on the 50k office np.unique took ~50 ms a path, this ~1 ms)."""
    if f.size == 0 or f.min() < 0:
        return int(np.unique(f).size)
    return int(np.count_nonzero(np.bincount(f)))


class PlanTime:
    """The objective of the planner: T of a path of flat cells, and the order of plans by (T, revisits).

    The same arithmetic as :func:`coverage_metrics`, so the T a plan is chosen by is the ``time_s`` it reports.

    Parameters
    ----------
    cols : int
        Columns of the map (flat cell ``u = row * cols + col``).
    resolution, speed, turn_rate : float
        Cell size [m], linear speed [m/s] and turn rate [rad/s].

    Examples
    --------
    >>> from biasedmin.coverage.metrics import PlanTime
    >>> obj = PlanTime(cols=3, resolution=0.5, speed=0.25, turn_rate=1.0)
    >>> obj.time([0, 1, 2, 5])  # 3 moves of 0.5 m at 0.25 m/s and one quarter turn at 1 rad/s
    7.570796326794897
    >>> obj.better([0, 1, 4], [0, 3, 4])  # equal time, equal revisits: not better
    False
    """

    def __init__(self, cols: int, resolution: float, speed: float, turn_rate: float) -> None:
        self.cols, self.resolution, self.speed, self.turn_rate = int(cols), float(resolution), speed, turn_rate

    def time(self, path_f: Any) -> float:
        """T [s] of a path of flat cells."""
        f = np.asarray(path_f, dtype=np.int64)
        p = np.stack(np.divmod(f, self.cols), axis=1)
        length_cells, _, _, rotation = _drive(p)
        return _time(length_cells * self.resolution, rotation, self.speed, self.turn_rate)

    def key(self, path_f: Any) -> tuple[float, int]:
        """(T, revisits): revisits only break ties between plans of equal time."""
        f = np.asarray(path_f, dtype=np.int64)
        return self.time(f), int(f.size - _distinct(f))

    @staticmethod
    def less(a: tuple[float, int], b: tuple[float, int]) -> bool:
        """Key ``a`` strictly better than key ``b`` (times within 1e-9 relative count as equal)."""
        tol = 1e-9 * (1.0 + abs(b[0])) if math.isfinite(b[0]) else 0.0
        return a[0] < b[0] - tol or (abs(a[0] - b[0]) <= tol and a[1] < b[1])

    def better(self, path_a: Any, path_b: Any) -> bool:
        """Path ``a`` is a better plan than path ``b``."""
        return self.less(self.key(path_a), self.key(path_b))
