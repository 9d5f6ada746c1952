"""Independent, exact references for the protocol and field tests (no biasedmin code).

Grid moves are built here cell by cell (the MovingAI rules: 4 or 8 moves, sqrt(2) diagonals, a diagonal
past a blocked orthogonal cell only with corner cutting). Path lengths on 8-connected grids are numbers
``a + b sqrt(2)`` with integer ``a, b`` (:class:`Root2`), compared exactly, so networkx's Dijkstra finds the
ties of real arithmetic, which float states only approximate.
"""

from __future__ import annotations

import math
from collections.abc import Iterator

import networkx as nx
import numpy as np
import scipy.sparse as sp

SQRT2 = math.sqrt(2.0)
MOVES4 = [(-1, 0), (1, 0), (0, -1), (0, 1)]
MOVES8 = MOVES4 + [(-1, -1), (-1, 1), (1, -1), (1, 1)]


class Root2:
    """The exact number ``a + b * sqrt(2)`` (``a``, ``b`` integers), with exact order and equality."""

    __slots__ = ("a", "b")

    def __init__(self, a: int = 0, b: int = 0) -> None:
        self.a, self.b = int(a), int(b)

    @staticmethod
    def of(value: Root2 | int) -> Root2:
        return value if isinstance(value, Root2) else Root2(int(value))

    def __add__(self, other: Root2 | int) -> Root2:
        o = Root2.of(other)
        return Root2(self.a + o.a, self.b + o.b)

    __radd__ = __add__

    def sign(self) -> int:
        a, b = self.a, self.b
        if a >= 0 and b >= 0:
            return int(a > 0 or b > 0)
        if a <= 0 and b <= 0:
            return -1
        # opposite signs: the term of larger magnitude wins (|a| against |b| sqrt 2, squared)
        big = a * a - 2 * b * b
        return (1 if a > 0 else -1) if big > 0 else (1 if b > 0 else -1)

    def _cmp(self, other: Root2 | int) -> int:
        o = Root2.of(other)
        return Root2(self.a - o.a, self.b - o.b).sign()

    def __eq__(self, other: object) -> bool:
        return isinstance(other, (Root2, int)) and self._cmp(other) == 0

    def __lt__(self, other: Root2 | int) -> bool:
        return self._cmp(other) < 0

    def __le__(self, other: Root2 | int) -> bool:
        return self._cmp(other) <= 0

    def __gt__(self, other: Root2 | int) -> bool:
        return self._cmp(other) > 0

    def __ge__(self, other: Root2 | int) -> bool:
        return self._cmp(other) >= 0

    def __hash__(self) -> int:
        return hash((self.a, self.b))

    def __float__(self) -> float:
        return self.a + self.b * SQRT2

    def __repr__(self) -> str:
        return f"Root2({self.a}, {self.b})"


def grid_moves(free: np.ndarray, connectivity: int = 8, corner_cutting: bool = False
               ) -> Iterator[tuple[tuple[int, int], tuple[int, int], bool]]:
    """Every legal move ``(cell, neighbour, diagonal)`` of a free mask, built here cell by cell."""
    rows, cols = free.shape
    for r in range(rows):
        for c in range(cols):
            if not free[r, c]:
                continue
            for dr, dc in MOVES8 if connectivity == 8 else MOVES4:
                rr, cc = r + dr, c + dc
                if not (0 <= rr < rows and 0 <= cc < cols) or not free[rr, cc]:
                    continue
                if dr and dc and not corner_cutting and not (free[r + dr, c] and free[r, c + dc]):
                    continue
                yield (r, c), (rr, cc), bool(dr and dc)


def grid_nx(free: np.ndarray, connectivity: int = 8, corner_cutting: bool = False, resolution: float = 1.0,
            exact: bool = False) -> nx.DiGraph:
    """The grid as a networkx DiGraph on (row, col) cells; weight ``w`` float, or :class:`Root2` (exact)."""
    G = nx.DiGraph()
    G.add_nodes_from(map(tuple, np.argwhere(free).tolist()))
    for a, b, diag in grid_moves(free, connectivity, corner_cutting):
        if exact:
            w = Root2(0, 1) if diag else Root2(1, 0)
        else:
            w = resolution * (SQRT2 if diag else 1.0)
        G.add_edge(a, b, w=w)
    return G


def grid_csr(free: np.ndarray, connectivity: int = 8, corner_cutting: bool = False, resolution: float = 1.0
             ) -> sp.csr_array:
    """The grid's moves as a scipy CSR matrix on every cell (index ``r * cols + c``)."""
    cols = free.shape[1]
    u, v, w = [], [], []
    for (r, c), (rr, cc), diag in grid_moves(free, connectivity, corner_cutting):
        u.append(r * cols + c)
        v.append(rr * cols + cc)
        w.append(resolution * (SQRT2 if diag else 1.0))
    n = free.size
    return sp.csr_array((np.asarray(w, float), (np.asarray(u, int), np.asarray(v, int))), shape=(n, n))


def shortest_paths_to_nearest(G: nx.DiGraph, leaders, weight: str = "w") -> tuple[dict, dict]:
    """Exact distances to the nearest leader along the edges, and every shortest path to it.

    Returns ``(dist, paths)``: ``dist[node]`` for the nodes that reach a leader, and ``paths(node)`` a
    function giving the set of shortest paths (tuples of nodes, ending at the first leader they meet). The
    nearest leader is found through a super sink joined to every leader by a zero-weight edge.
    """
    sink = ("sink",)
    H = G.copy()
    weights = nx.get_edge_attributes(G, weight)
    zero = type(next(iter(weights.values())))(0) if weights else 0  # 0 of the weights' own number type
    for t in leaders:
        H.add_edge(t, sink, **{weight: zero})
    dist = nx.single_source_dijkstra_path_length(H.reverse(copy=True), sink, weight=weight)
    dist.pop(sink)

    def paths(node) -> set[tuple]:
        return {tuple(p[:-1]) for p in nx.all_shortest_paths(H, node, sink, weight=weight)}

    return dist, paths
