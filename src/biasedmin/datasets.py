"""Built-in data: the paper's 10-node example, its maze, generated mazes and floor plans, a sample map file.

Examples
--------
>>> import biasedmin as bm
>>> g, dest = bm.datasets.paper_graph()
>>> g.n_nodes, dest
(10, [0])
>>> bm.datasets.maze(21, 21, seed=1).shape
(21, 21)
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ._floorplans import corridor_tree, floor_plan, open_rectangle, room_grid
from ._mazes import PAPER_MAZE_FREE, maze, paper_maze
from .graph import Graph
from .grid import GridMap

__all__ = [
    "paper_graph", "PAPER_GRAPH_EDGES", "PAPER_GRAPH_POSITIONS",  # the paper's 10-node example
    "maze", "paper_maze", "PAPER_MAZE_FREE",  # mazes (generators in _mazes.py)
    "floor_plan", "open_rectangle", "room_grid", "corridor_tree",  # coverage maps (in _floorplans.py)
    "sample_map_path", "small_arena", "SAMPLE_MAPS",  # small maps shipped in the package (biasedmin/data/)
]

#: Names of the maps in the package data, each ``biasedmin/data/<name>.map`` (MovingAI format).
SAMPLE_MAPS = ("arena",)


def sample_map_path(name: str = "arena") -> Path:
    """Path of a small MovingAI ``.map`` file shipped with biasedmin (see :data:`SAMPLE_MAPS`).

    ``"arena"``: 40 x 48 cells, octile (8-connected), an outer wall, two rooms joined by two doors,
    pillars, an L-shaped wall and a few trees (``T``, impassable). It is biasedmin's own map, in the
    format of the MovingAI benchmark maps, for examples and tests that need a file.

    Examples
    --------
    >>> import biasedmin as bm
    >>> grid = bm.GridMap.from_movingai(bm.datasets.sample_map_path("arena"))
    >>> grid.shape, grid.connectivity
    ((40, 48), 8)
    """
    from .errors import ParameterError

    if name not in SAMPLE_MAPS:
        raise ParameterError(f"unknown sample map {name!r}; choose one of {', '.join(SAMPLE_MAPS)}")
    path = Path(__file__).resolve().parent / "data" / f"{name}.map"
    if not path.is_file():  # pragma: no cover - a broken installation
        raise FileNotFoundError(f"{path}: the package data is missing; reinstall biasedmin")
    return path


def small_arena() -> GridMap:
    """The shipped ``"arena"`` map (:func:`sample_map_path`) read as a :class:`~biasedmin.GridMap`."""
    from .io import read_movingai

    return read_movingai(sample_map_path("arena"))


#: Edges (paper numbering, 1-based) and weights of the reconstructed 10-node example.
PAPER_GRAPH_EDGES = [
    (1, 2, 4.0), (1, 5, 1.0), (2, 3, 2.0), (2, 5, 4.0), (2, 7, 3.0), (3, 6, 2.0), (3, 8, 2.0), (4, 6, 1.0),
    (4, 9, 1.0), (5, 6, 1.0), (6, 7, 3.0), (7, 10, 3.0), (8, 9, 2.0), (8, 10, 1.0), (9, 10, 4.0),
]

#: Drawing positions (x, y) of nodes 1..10 for the figure.
PAPER_GRAPH_POSITIONS = np.array([
    [0.0, 0.0], [0.2, 2.0], [1.6, 1.9], [2.2, -0.6], [1.0, -0.9], [1.4, 0.4], [2.6, 1.2], [3.0, 2.4],
    [3.2, 0.2], [4.2, 1.5],
])


def paper_graph() -> tuple[Graph, list[int]]:
    """The paper's 10-node example as ``(Graph, destinations)``; node ``i`` is paper node ``i + 1``.

    Zhang & Li (2017) show a 10-node undirected weighted graph whose destination is node 1 and from whose
    node 10 there are exactly two shortest paths, 10-8-3-6-5-1 and 10-8-9-4-6-5-1. The paper's weights
    are not available, so this is a consistent *reconstruction*: 15 edges with weights chosen so that both
    paths have length 7 (w(8,3) + w(3,6) = w(8,9) + w(9,4) + w(4,6) = 4; unit weights cannot give two
    paths of equal length here) and every other route from node 10 is strictly longer. The only tie in
    the whole graph is at node 8 (parents 3 and 9).

    Examples
    --------
    >>> import biasedmin as bm
    >>> g, dest = bm.datasets.paper_graph()
    >>> g.n_nodes, g.n_edges, dest
    (10, 15, [0])
    >>> sorted([i + 1 for i in p] for p in bm.solve(g, dest).all_paths(9))
    [[10, 8, 3, 6, 5, 1], [10, 8, 9, 4, 6, 5, 1]]
    """
    u = [a - 1 for a, _, _ in PAPER_GRAPH_EDGES]
    v = [b - 1 for _, b, _ in PAPER_GRAPH_EDGES]
    w = [c for _, _, c in PAPER_GRAPH_EDGES]
    return Graph.from_edges(u, v, w, n_nodes=10), [0]
