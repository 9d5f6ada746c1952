"""The maze app: load any map, solve from a start to the nearest goal, simulate the BMC wave.

Uses only the public API (:func:`biasedmin.solve`, :func:`biasedmin.simulate`, :class:`biasedmin.GridMap`
and :mod:`biasedmin.io`); the figures and videos are in :mod:`biasedmin.viz.maps`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from . import io as bmio
from .errors import ParameterError, UnreachableError
from .field import DistanceField
from .grid import GridMap
from .options import SimulateOptions
from .simulate import Trajectory, simulate
from .solve import solve
from .solve_many import solve_many

__all__ = ["MazeSolution", "load", "solve_maze", "simulate_maze", "snapshot_times", "solve_problems"]


@dataclass
class MazeSolution:
    """A solved maze: the distance field, one shortest path from ``start`` and where it ends."""

    grid: GridMap
    field: DistanceField
    start: tuple[int, int]
    goals: list[tuple[int, int]]
    path: list[tuple[int, int]]
    length: float
    destination: tuple[int, int]


def load(map_or_grid: Any, **kwargs: Any) -> GridMap:
    """A :class:`GridMap` as is, or any supported map file read with :func:`biasedmin.io.read_map`."""
    if isinstance(map_or_grid, GridMap):
        return map_or_grid
    return bmio.read_map(Path(map_or_grid), **kwargs)


def solve_maze(map_or_grid: Any, start: Sequence[int], goals: Any, method: str = "auto",
               **kwargs: Any) -> MazeSolution:
    """Shortest path from ``start`` to the nearest of ``goals`` on a map file or :class:`GridMap`.

    Raises
    ------
    DestinationError
        If the start or a goal is outside the map or on an obstacle.
    UnreachableError
        If no goal can be reached from the start.

    Examples
    --------
    >>> import biasedmin as bm
    >>> from biasedmin.maze import solve_maze
    >>> sol = solve_maze(bm.datasets.maze(11, 11, seed=3), (1, 1), [(9, 9)])
    >>> sol.path[0], sol.path[-1], sol.length == len(sol.path) - 1
    ((1, 1), (9, 9), True)
    """
    grid = load(map_or_grid)
    s = grid.check_cell(start, "start")
    gl = grid.check_cells(goals, "goal")
    field = solve(grid, gl, method=method, **kwargs)
    if not np.isfinite(field.distance(s)):
        raise UnreachableError(f"no goal is reachable from start {s} (the start's region of the map holds none "
                               f"of the {len(gl)} goal(s))")
    path = field.path(s)
    return MazeSolution(grid, field, s, gl, path, field.distance(s), path[-1])


def snapshot_times(t_end: float, snapshots: int | Sequence[float] = 6) -> np.ndarray:
    """Snapshot times: ``n`` evenly spaced from 0 to ``t_end`` (the paper: 0, 0.01, ..., 0.05) or a list."""
    if isinstance(snapshots, (int, np.integer)) and not isinstance(snapshots, bool):
        if snapshots < 1:
            raise ParameterError(f"snapshots must be >= 1, got {snapshots}")
        return np.linspace(0.0, float(t_end), int(snapshots)) if snapshots > 1 else np.array([float(t_end)])
    times = np.asarray(snapshots, dtype=np.float64).ravel()
    if times.size == 0 or np.any(~np.isfinite(times)) or np.any(times < 0) or np.any(times > t_end * (1 + 1e-12)):
        raise ParameterError(f"snapshot times must lie in [0, t_end={t_end}], got {times.tolist()}")
    return np.sort(times)


def simulate_maze(map_or_grid: Any, goals: Any, eps: float = 1e-4, t_end: float = 0.05,
                  snapshots: int | Sequence[float] = 6, frames: int = 0, seed: int = 0,
                  integrator: str = "rk4", dt: float | None = None, progress: bool = False
                  ) -> tuple[Trajectory, np.ndarray, np.ndarray]:
    """Simulate the BMC dynamics on a maze from random initial states (the paper's Fig 4 experiment).

    Returns ``(trajectory, snapshot_index, frame_index)``: the trajectory is sampled at the union of the
    snapshot times and ``frames`` evenly spaced frame times; the two index arrays pick them out of it.
    The default integrator is classical RK4 with ``dt = eps / 2`` (fixed steps keep the cost of long runs
    predictable; pass ``integrator="dp45"`` for error-controlled steps).

    Examples
    --------
    >>> import biasedmin as bm
    >>> from biasedmin.maze import simulate_maze
    >>> g = bm.datasets.maze(11, 11, seed=3)
    >>> traj, snap, _ = simulate_maze(g, [(9, 9)], eps=1e-3, t_end=0.1, snapshots=3)
    >>> traj.times[snap].tolist()
    [0.0, 0.05, 0.1]
    """
    grid = load(map_or_grid)
    gl = grid.check_cells(goals, "goal")
    if isinstance(frames, bool) or not isinstance(frames, (int, np.integer)) or frames < 0 or frames == 1:
        raise ParameterError(f"frames must be 0 (no video) or an integer >= 2, got {frames!r}")
    from ._memory import require

    # the engine's samples and their stacked copy (and the sample times), before allocating any of them
    count = isinstance(snapshots, (int, np.integer)) and not isinstance(snapshots, bool)
    n_snap = max(int(snapshots), 0) if count else np.size(snapshots)
    n = n_snap + int(frames)
    require((16.0 * grid.free.size + 24.0) * n, f"simulate_maze: {n:,} stored states ({n_snap:,} snapshots, "
            f"frames={int(frames):,}) of {grid.free.size:,} cells", ParameterError)
    snap = snapshot_times(t_end, snapshots)
    frame_t = np.linspace(0.0, float(t_end), int(frames)) if frames else np.zeros(0)
    times = np.unique(np.concatenate([snap, frame_t]))
    if integrator != "dp45" and dt is None:
        dt = eps / 2
    traj = simulate(grid, gl, eps=eps, t_end=float(t_end), sample_times=times, x0="random", seed=seed,
                    integrator=integrator, dt=dt, options=SimulateOptions(progress=progress))
    return traj, np.searchsorted(times, snap), np.searchsorted(times, frame_t)


def solve_problems(grid: GridMap, problems: Sequence[Any]) -> list[tuple[float, list[tuple[int, int]]]]:
    """Solve many (start, goal) problems (e.g. a MovingAI scenario): each problem's distance and path.

    One exact search per problem through :func:`biasedmin.solve_many` (it stops as soon as the start is
    final); a problem's ``optimal`` length is only a hint for people and is not used, so a wrong hint cannot
    change an answer.

    Returns one ``(distance, path)`` per problem, in order; ``(inf, [])`` where the goal is unreachable.

    Examples
    --------
    >>> import biasedmin as bm
    >>> from biasedmin.io import Problem
    >>> g = bm.GridMap([[1, 1, 1], [0, 0, 1], [1, 1, 1]], connectivity=4)
    >>> solve_problems(g, [Problem((0, 0), (2, 0), 6.0, 0, "m", (3, 3), 4, 1)])
    [(6.0, [(0, 0), (0, 1), (0, 2), (1, 2), (2, 2), (2, 1), (2, 0)])]
    """
    if not len(problems):
        return []
    res = solve_many(grid, [[p.goal] for p in problems], sources=[p.start for p in problems], paths=True)
    return [(float(d), [tuple(c) for c in path]) for d, path in zip(res.lengths, res.paths, strict=True)]
