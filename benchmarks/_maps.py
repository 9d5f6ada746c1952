"""Benchmark inputs: MovingAI maps (read with the library's reader when present), generated mazes, open and
random grids, random geometric graphs and a road-like planar graph. All generators are seeded."""

from __future__ import annotations

from pathlib import Path

import numba as nb
import numpy as np

import biasedmin as bm

DATA = Path(__file__).resolve().parents[1].parent / "shared" / "data"


def read_movingai(path: Path) -> bm.GridMap:
    """A MovingAI .map as an 8-connected GridMap without corner cutting ('.' and 'G' free)."""
    try:
        from biasedmin.io import read_movingai as lib_reader  # the grid engineer's reader, once merged
    except ImportError:
        lib_reader = None
    if lib_reader is not None:
        return lib_reader(path)
    lines = Path(path).read_text().splitlines()
    h = int(lines[1].split()[1])
    w = int(lines[2].split()[1])
    rows = lines[4 : 4 + h]
    arr = np.array([list(r[:w]) for r in rows])
    return bm.GridMap(np.isin(arr, [".", "G", "S"]), connectivity=8)


def movingai_maps() -> list[tuple[str, bm.GridMap]]:
    folder = DATA / "movingai"
    if not folder.is_dir():
        return []
    return [(p.stem, read_movingai(p)) for p in sorted(folder.glob("*.map"))]


def perfect_maze(cells: int, seed: int = 0, corridor: int = 1) -> np.ndarray:
    """A perfect maze (random depth-first spanning tree) of ``cells x cells`` rooms; free mask of side
    ``cells * (corridor + 1) + 1`` (walls one cell thick)."""
    rng = np.random.default_rng(seed)
    order = rng.random((cells * cells, 4))
    side = cells * (corridor + 1) + 1
    free = np.zeros((side, side), dtype=np.bool_)
    carve_maze(free, cells, corridor, order)
    return free


@nb.njit(cache=True)
def carve_maze(free, cells, corridor, order):
    """Iterative depth-first carving; ``order[c]`` ranks the 4 directions tried from room c."""
    step = corridor + 1
    seen = np.zeros(cells * cells, dtype=np.bool_)
    stack = np.empty(cells * cells, dtype=np.int64)
    dr = np.array([-1, 0, 1, 0])
    dc = np.array([0, 1, 0, -1])
    top = 0
    stack[0] = 0
    seen[0] = True
    free[1 : 1 + corridor, 1 : 1 + corridor] = True
    while top >= 0:
        c = stack[top]
        r0, c0 = c // cells, c % cells
        moved = False
        for k in np.argsort(order[c]):
            r1, c1 = r0 + dr[k], c0 + dc[k]
            if 0 <= r1 < cells and 0 <= c1 < cells and not seen[r1 * cells + c1]:
                seen[r1 * cells + c1] = True
                ra, ca = 1 + min(r0, r1) * step, 1 + min(c0, c1) * step
                dr_, dc_ = (step if r0 != r1 else 0), (step if c0 != c1 else 0)
                free[ra : ra + corridor + dr_, ca : ca + corridor + dc_] = True
                top += 1
                stack[top] = r1 * cells + c1
                order[c, k] = 2.0  # tried
                moved = True
                break
        if not moved:
            top -= 1
    return free


def open_grid(side: int) -> np.ndarray:
    return np.ones((side, side), dtype=bool)


def random_grid(side: int, density: float = 0.2, seed: int = 0) -> np.ndarray:
    return np.random.default_rng(seed).random((side, side)) >= density


def random_geometric(n: int, degree: float = 8.0, seed: int = 0) -> bm.Graph:
    """Random geometric graph on the unit square: edges between points closer than r, weight = length."""
    from scipy.spatial import cKDTree

    rng = np.random.default_rng(seed)
    pts = rng.random((n, 2))
    r = np.sqrt(degree / (np.pi * n))
    pairs = cKDTree(pts).query_pairs(r, output_type="ndarray")
    w = np.linalg.norm(pts[pairs[:, 0]] - pts[pairs[:, 1]], axis=1)
    return bm.Graph.from_edges(pairs[:, 0], pairs[:, 1], w, n_nodes=n)


def road_like(n: int, seed: int = 0) -> bm.Graph:
    """A planar road-like graph: Delaunay triangulation of random points, thinned to degree ~3 (a random
    spanning tree kept plus ~40% of the other edges), weights = Euclidean length times a random speed."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import minimum_spanning_tree
    from scipy.spatial import Delaunay

    rng = np.random.default_rng(seed)
    pts = rng.random((n, 2))
    tri = Delaunay(pts).simplices
    e = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [0, 2]]])
    e = np.unique(np.sort(e, axis=1), axis=0)
    length = np.linalg.norm(pts[e[:, 0]] - pts[e[:, 1]], axis=1)
    a = coo_matrix((rng.random(e.shape[0]) + 0.01, (e[:, 0], e[:, 1])), shape=(n, n)).tocsr()
    t = minimum_spanning_tree(a).tocoo()
    tree = {(min(i, j), max(i, j)) for i, j in zip(t.row.tolist(), t.col.tolist(), strict=True)}
    in_tree = np.array([(int(i), int(j)) in tree for i, j in e])
    keep = in_tree | (rng.random(e.shape[0]) < 0.4)
    w = length[keep] * rng.uniform(1.0, 3.0, keep.sum())
    return bm.Graph.from_edges(e[keep, 0], e[keep, 1], w, n_nodes=n)
