"""Generated coverage test maps: floor plans with rooms, doors and furniture, open rectangles, grids of
small rooms and tree-shaped corridor maps. Deterministic by ``seed`` (numpy Generator)."""

from __future__ import annotations

import numpy as np

from ._validation import seed_int
from .errors import ParameterError
from .grid import GridMap

__all__ = ["open_rectangle", "floor_plan", "room_grid", "corridor_tree"]


def _check_int(value: int, name: str, low: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
        raise ParameterError(f"{name} must be an integer >= {low}, got {value!r}")
    return int(value)


def _check_prob(value: float, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.number)) or not 0.0 <= value <= 1.0:
        raise ParameterError(f"{name} must be a probability in [0, 1], got {value!r}")
    return float(value)


def _check_cells(rows: int, cols: int) -> None:
    from ._memory import require

    require(18.0 * rows * cols, f"a {rows} x {cols} map", ParameterError)  # mask, moves, states, parents


def open_rectangle(rows: int = 30, cols: int = 40, connectivity: int = 4, resolution: float = 1.0) -> GridMap:
    """An obstacle-free ``rows x cols`` room (every cell free).

    Examples
    --------
    >>> import biasedmin as bm
    >>> bm.datasets.open_rectangle(3, 4).n_free
    12
    """
    rows, cols = _check_int(rows, "rows", 1), _check_int(cols, "cols", 1)
    _check_cells(rows, cols)
    return GridMap(np.ones((rows, cols), bool), connectivity=connectivity, resolution=resolution)


def floor_plan(rows: int = 100, cols: int = 140, seed: int = 0, min_room: int = 24, door: int = 6,
               furniture: float = 0.6, connectivity: int = 4, resolution: float = 1.0) -> GridMap:
    """A building floor: rooms from a random binary split, one door per wall, furniture in rooms.

    The defaults draw an open plan at about 0.1 m per cell (rooms of 2.4 m and more, 0.6 m doors); smaller
    ``min_room`` and ``door`` give cluttered plans. The outline is a 1-cell wall; each split adds a 1-cell
    wall with a ``door``-wide gap, so the rooms form a tree and all free cells are connected. Each room gets
    furniture with probability ``furniture``: one to three rectangular blocks (tables, beds, cupboards
    against a wall) that never disconnect the floor.

    Examples
    --------
    >>> import biasedmin as bm
    >>> grid = bm.datasets.floor_plan(40, 50, seed=1, min_room=10, door=3)
    >>> grid.shape, grid.connectivity
    ((40, 50), 4)
    """
    rows, cols = _check_int(rows, "rows", 8), _check_int(cols, "cols", 8)
    _check_cells(rows, cols)
    furniture = _check_prob(furniture, "furniture")
    min_room = _check_int(min_room, "min_room", 3)
    door = _check_int(door, "door", 1)
    rng = np.random.default_rng(seed_int(seed))
    free = np.zeros((rows, cols), bool)
    from scipy import ndimage  # here, not at the top: scipy.ndimage adds ~0.3 s to every CLI start
    free[1:-1, 1:-1] = True
    doors: list[tuple[slice, slice]] = []
    rooms: list[tuple[int, int, int, int]] = []

    def split(r0: int, r1: int, c0: int, c1: int) -> None:  # interior [r0, r1) x [c0, c1)
        h, w = r1 - r0, c1 - c0
        can_h, can_v = h >= 2 * min_room + 1, w >= 2 * min_room + 1
        if not (can_h or can_v):
            rooms.append((r0, r1, c0, c1))
            return
        horizontal = can_h and (not can_v or (h > w if h != w else rng.random() < 0.5))
        if horizontal:
            r = int(rng.integers(r0 + min_room, r1 - min_room))
            free[r, c0:c1] = False
            d0 = int(rng.integers(c0, max(c0 + 1, c1 - door + 1)))
            doors.append((slice(r, r + 1), slice(d0, min(c1, d0 + door))))
            split(r0, r, c0, c1)
            split(r + 1, r1, c0, c1)
        else:
            c = int(rng.integers(c0 + min_room, c1 - min_room))
            free[r0:r1, c] = False
            d0 = int(rng.integers(r0, max(r0 + 1, r1 - door + 1)))
            doors.append((slice(d0, min(r1, d0 + door)), slice(c, c + 1)))
            split(r0, r1, c0, c)
            split(r0, r1, c + 1, c1)

    split(1, rows - 1, 1, cols - 1)
    for d in doors:
        free[d] = True
    # keep door approaches clear of furniture
    keep = np.zeros_like(free)
    for d in doors:
        keep[max(0, d[0].start - 2) : d[0].stop + 2, max(0, d[1].start - 2) : d[1].stop + 2] = True
    for r0, r1, c0, c1 in rooms:
        if rng.random() >= furniture:
            continue
        for _ in range(int(rng.integers(1, 4))):
            h = int(rng.integers(2, max(3, (r1 - r0) // 2)))
            w = int(rng.integers(2, max(3, (c1 - c0) // 2)))
            if h >= r1 - r0 - 2 or w >= c1 - c0 - 2:
                continue
            against_wall = rng.random() < 0.4
            if against_wall:
                fr = r0 if rng.random() < 0.5 else r1 - h
                fc = int(rng.integers(c0 + 2, max(c0 + 3, c1 - w - 1)))
            else:
                fr = int(rng.integers(r0 + 2, max(r0 + 3, r1 - h - 1)))
                fc = int(rng.integers(c0 + 2, max(c0 + 3, c1 - w - 1)))
            block = (slice(fr, fr + h), slice(fc, fc + w))
            if keep[block].any():
                continue
            trial = free.copy()
            trial[block] = False
            _, n_lab = ndimage.label(trial)
            if n_lab == 1:
                free = trial
    return GridMap(free, connectivity=connectivity, resolution=resolution)


def room_grid(n_rows: int = 4, n_cols: int = 5, room: int = 5, door: int = 1, extra_doors: float = 0.25,
              seed: int = 0, connectivity: int = 4, resolution: float = 1.0) -> GridMap:
    """A grid of ``n_rows x n_cols`` small square rooms (``room`` cells wide, 1-cell walls).

    Doors (``door`` cells wide, at a random place in the wall) join the rooms along a random spanning tree,
    plus each remaining wall gets a door with probability ``extra_doors``.

    Examples
    --------
    >>> import biasedmin as bm
    >>> bm.datasets.room_grid(2, 3, room=4).shape
    (11, 16)
    """
    n_rows, n_cols = _check_int(n_rows, "n_rows", 1), _check_int(n_cols, "n_cols", 1)
    room = _check_int(room, "room", 1)
    door = min(_check_int(door, "door", 1), room)
    _check_cells(n_rows * (room + 1) + 1, n_cols * (room + 1) + 1)
    extra_doors = _check_prob(extra_doors, "extra_doors")
    rng = np.random.default_rng(seed_int(seed))
    s = room + 1
    free = np.zeros((n_rows * s + 1, n_cols * s + 1), bool)
    for i in range(n_rows):
        for j in range(n_cols):
            free[1 + i * s : 1 + i * s + room, 1 + j * s : 1 + j * s + room] = True
    tree = _spanning_tree(n_rows, n_cols, rng)
    walls = [((i, j), (i + 1, j)) for i in range(n_rows - 1) for j in range(n_cols)]
    walls += [((i, j), (i, j + 1)) for i in range(n_rows) for j in range(n_cols - 1)]
    for a, b in walls:
        if (a, b) not in tree and rng.random() >= extra_doors:
            continue
        off = int(rng.integers(0, room - door + 1))
        if b[0] > a[0]:  # wall below room a
            r = (a[0] + 1) * s
            c = 1 + a[1] * s + off
            free[r, c : c + door] = True
        else:
            c = (a[1] + 1) * s
            r = 1 + a[0] * s + off
            free[r : r + door, c] = True
    return GridMap(free, connectivity=connectivity, resolution=resolution)


def corridor_tree(n_rows: int = 10, n_cols: int = 12, spacing: int = 4, seed: int = 0, connectivity: int = 4,
                  resolution: float = 1.0) -> GridMap:
    """Tree-shaped 1-wide corridors: a random spanning tree of an ``n_rows x n_cols`` lattice of junctions
    ``spacing`` cells apart (``spacing=2`` is a classic perfect maze).

    Every free cell lies on the tree, so a complete coverage walk must come back along every branch but
    the last: its lower bound is ``2 (|R| - 1) - (longest branch from the start)``.

    Examples
    --------
    >>> import biasedmin as bm
    >>> grid = bm.datasets.corridor_tree(3, 3, spacing=2)
    >>> grid.shape, grid.n_free
    ((7, 7), 17)
    """
    n_rows, n_cols = _check_int(n_rows, "n_rows", 1), _check_int(n_cols, "n_cols", 1)
    spacing = _check_int(spacing, "spacing", 2)
    _check_cells((n_rows - 1) * spacing + 3, (n_cols - 1) * spacing + 3)
    rng = np.random.default_rng(seed_int(seed))
    free = np.zeros(((n_rows - 1) * spacing + 3, (n_cols - 1) * spacing + 3), bool)
    for (a, b) in _spanning_tree(n_rows, n_cols, rng):
        r0, c0 = 1 + a[0] * spacing, 1 + a[1] * spacing
        r1, c1 = 1 + b[0] * spacing, 1 + b[1] * spacing
        free[min(r0, r1) : max(r0, r1) + 1, min(c0, c1) : max(c0, c1) + 1] = True
    if n_rows == n_cols == 1:
        free[1, 1] = True
    return GridMap(free, connectivity=connectivity, resolution=resolution)


def _spanning_tree(n_rows: int, n_cols: int, rng: np.random.Generator) -> set:
    """Random depth-first spanning tree of the lattice: a set of ((i, j), (i', j')) with (i, j) < (i', j')."""
    seen = np.zeros((n_rows, n_cols), bool)
    start = (int(rng.integers(n_rows)), int(rng.integers(n_cols)))
    stack = [start]
    seen[start] = True
    edges = set()
    while stack:
        i, j = stack[-1]
        nbrs = [(i + di, j + dj) for di, dj in ((-1, 0), (0, 1), (1, 0), (0, -1))
                if 0 <= i + di < n_rows and 0 <= j + dj < n_cols and not seen[i + di, j + dj]]
        if not nbrs:
            stack.pop()
            continue
        nxt = nbrs[int(rng.integers(len(nbrs)))]
        seen[nxt] = True
        edges.add((min((i, j), nxt), max((i, j), nxt)))
        stack.append(nxt)
    return edges
