"""Maze generators: deterministic perfect mazes (randomised depth-first search, numba) and the paper's maze."""

from __future__ import annotations

import numpy as np
from numba import njit

from ._validation import seed_int
from .errors import ParameterError

__all__ = ["maze", "maze_mask", "paper_maze", "PAPER_MAZE_FREE"]

#: Free cells of :func:`paper_maze` (the paper's maze has "about 43,826" free pixels; this one exactly that).
PAPER_MAZE_FREE = 43_826


@njit(cache=True)
def _dfs_tree(nh: int, nw: int, rnd: np.ndarray, start: int) -> tuple[np.ndarray, np.ndarray]:
    """Spanning tree of the nh x nw cell lattice by randomised depth-first search (recursive backtracker).

    Returns two bool arrays: ``east[i, j]`` (cell (i, j) joined to (i, j+1)) and ``south[i, j]``.
    ``rnd`` holds one random number per step; choices are ``rnd[k] % n_options``.
    """
    n = nh * nw
    east = np.zeros((nh, nw), dtype=np.bool_)
    south = np.zeros((nh, nw), dtype=np.bool_)
    seen = np.zeros(n, dtype=np.bool_)
    stack = np.empty(n, dtype=np.int64)
    top = 0
    stack[0] = start
    seen[start] = True
    k = 0
    opts = np.empty(4, dtype=np.int64)
    while top >= 0:
        cur = stack[top]
        i = cur // nw
        j = cur - i * nw
        m = 0
        if i > 0 and not seen[cur - nw]:
            opts[m] = 0
            m += 1
        if j < nw - 1 and not seen[cur + 1]:
            opts[m] = 1
            m += 1
        if i < nh - 1 and not seen[cur + nw]:
            opts[m] = 2
            m += 1
        if j > 0 and not seen[cur - 1]:
            opts[m] = 3
            m += 1
        if m == 0:
            top -= 1
            continue
        d = opts[rnd[k % rnd.shape[0]] % m]
        k += 1
        if d == 0:
            nxt = cur - nw
            south[i - 1, j] = True
        elif d == 1:
            nxt = cur + 1
            east[i, j] = True
        elif d == 2:
            nxt = cur + nw
            south[i, j] = True
        else:
            nxt = cur - 1
            east[i, j - 1] = True
        seen[nxt] = True
        top += 1
        stack[top] = nxt
    return east, south


def _check(h: int, w: int, corridor: int) -> tuple[int, int, int]:
    for name, v in (("h", h), ("w", w), ("corridor", corridor)):
        if not isinstance(v, (int, np.integer)) or isinstance(v, bool):
            raise ParameterError(f"{name} must be an integer, got {v!r}")
    if corridor < 1:
        raise ParameterError(f"corridor must be >= 1, got {corridor}")
    if h < corridor + 2 or w < corridor + 2:
        raise ParameterError(f"maze of {h} x {w} is too small for corridor {corridor}: need at least "
                             f"{corridor + 2} x {corridor + 2}")
    if h * w > 2_000_000_000:
        raise ParameterError(f"maze of {h} x {w} cells is too large")
    return int(h), int(w), int(corridor)


def maze_mask(h: int, w: int, corridor: int = 1, seed: int = 0, extra_openings: int = 0) -> np.ndarray:
    """The free mask (True = free) of :func:`maze`; see there."""
    h, w, c = _check(h, w, corridor)
    pitch = c + 1
    nh, nw = (h - 1) // pitch, (w - 1) // pitch
    rng = np.random.default_rng(seed_int(seed))
    rnd = rng.integers(0, 2**31 - 1, size=max(2 * nh * nw, 1), dtype=np.int64)
    east, south = _dfs_tree(nh, nw, rnd, 0)
    if isinstance(extra_openings, bool) or not isinstance(extra_openings, (int, np.integer)):
        raise ParameterError(f"extra_openings must be an integer, got {extra_openings!r}")
    if extra_openings:
        # knock out walls still standing between neighbouring cells (deterministic): loops, an imperfect maze
        closed_e = np.flatnonzero(~east[:, :-1].ravel())
        closed_s = np.flatnonzero(~south[:-1, :].ravel())
        total = closed_e.size + closed_s.size
        if not (0 <= extra_openings <= total):
            raise ParameterError(f"extra_openings must lie in [0, {total}] for this maze, got {extra_openings}")
        pick = rng.choice(total, size=int(extra_openings), replace=False)
        pe, ps = pick[pick < closed_e.size], pick[pick >= closed_e.size] - closed_e.size
        ev = east[:, :-1].copy().ravel()
        ev[closed_e[pe]] = True
        east[:, :-1] = ev.reshape(nh, nw - 1)
        sv = south[:-1, :].copy().ravel()
        sv[closed_s[ps]] = True
        south[:-1, :] = sv.reshape(nh - 1, nw)
    free = np.zeros((h, w), dtype=bool)
    # cell (i, j) occupies rows 1 + i*pitch .. + c, the wall after it (east/south) is one pixel thick
    cells = np.zeros((nh * pitch + 1, nw * pitch + 1), dtype=bool)
    view = cells[1:, 1:].reshape(nh, pitch, nw, pitch)
    view[:, :c, :, :c] = True
    view[:, :c, :, c] = east[:, None, :]
    view[:, c, :, :c] = south[:, :, None]
    free[: cells.shape[0], : cells.shape[1]] = cells
    return free


def maze(h: int, w: int, corridor: int = 1, seed: int = 0, extra_openings: int = 0):
    """A deterministic perfect maze as a :class:`~biasedmin.GridMap` (8-connected, no corner cutting).

    Corridors ``corridor`` cells wide are separated by walls one cell thick; the maze fills the top-left
    ``(n*(corridor+1)+1)``-sized block of the ``h x w`` map (leftover rows/columns are wall). The passages form
    a spanning tree of the lattice of rooms (randomised depth-first search), so there is exactly one path
    between two rooms; ``extra_openings`` removes that many more walls (chosen by ``seed``) to create loops.
    The same arguments give the same maze, bit for bit. A 4096 x 4096 maze takes about a second.

    Examples
    --------
    >>> import biasedmin as bm
    >>> g = bm.datasets.maze(21, 21, seed=1)
    >>> g.shape, g.n_free          # 10 x 10 rooms + 99 openings of a spanning tree
    ((21, 21), 199)
    >>> f = bm.solve(g, (1, 1))
    >>> bool((f.distances[g.free] < float("inf")).all())   # perfect maze: everything connected
    True
    """
    from .grid import GridMap

    return GridMap(maze_mask(h, w, corridor, seed, extra_openings), connectivity=8, corner_cutting=False)


def paper_maze():
    """A built-in 254 x 254 maze of the paper's scale: ``(GridMap, start, goals)``.

    Zhang & Li (2017) solve a 254 x 254-pixel maze image whose 43,826 free pixels are the nodes. Their image
    is not available; this one is generated in code (no download) and has exactly **43,826 free cells**
    (:data:`PAPER_MAZE_FREE`): a depth-first-search maze of 84 x 84 rooms with 2-cell corridors and 1-cell
    walls (42,334 free cells) in which 746 more walls are opened (+2 cells each), so that several routes
    compete. The last row and column are wall. ``start`` is the top-left room, ``goals`` are four rooms
    (the other three corners and the centre); all are reachable. 8-connected, no corner cutting.

    Examples
    --------
    >>> import biasedmin as bm
    >>> grid, start, goals = bm.datasets.paper_maze()
    >>> grid.shape, grid.n_free, start, len(goals)
    ((254, 254), 43826, (1, 1), 4)
    """
    from .grid import GridMap

    mask = maze_mask(254, 254, corridor=2, seed=2017, extra_openings=746)
    grid = GridMap(mask, connectivity=8, corner_cutting=False)
    last = 1 + 83 * 3  # top-left pixel of the last room
    mid = 1 + 42 * 3
    start = (1, 1)
    goals = [(last + 1, last + 1), (1, last + 1), (last + 1, 1), (mid, mid)]
    return grid, start, goals
