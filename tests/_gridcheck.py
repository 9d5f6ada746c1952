"""Independent checks for grid paths (no biasedmin code): legality under the MovingAI rules and length."""

from __future__ import annotations

import math

import numpy as np


def path_problems(free: np.ndarray, path, corner_cutting: bool = False, connectivity: int = 8) -> list[str]:
    """Reasons why ``path`` (list of (row, col)) is not a legal grid path; empty when it is."""
    bad = []
    p = np.asarray(path, dtype=np.int64).reshape(-1, 2)
    rows, cols = free.shape
    inside = (p[:, 0] >= 0) & (p[:, 0] < rows) & (p[:, 1] >= 0) & (p[:, 1] < cols)
    if not inside.all():
        return [f"cell outside the map: {p[~inside][0].tolist()}"]
    if not free[p[:, 0], p[:, 1]].all():
        bad.append(f"cell on an obstacle: {p[~free[p[:, 0], p[:, 1]]][0].tolist()}")
    d = np.diff(p, axis=0)
    ad = np.abs(d)
    if (ad.max(axis=1, initial=0) != 1).any() if len(d) else False:
        bad.append("a step is not to a neighbouring cell")
    diag = (ad[:, 0] == 1) & (ad[:, 1] == 1)
    if connectivity == 4 and diag.any():
        bad.append("diagonal step on a 4-connected grid")
    if not corner_cutting and diag.any():
        a = p[:-1][diag]
        dd = d[diag]
        ok = free[a[:, 0] + dd[:, 0], a[:, 1]] & free[a[:, 0], a[:, 1] + dd[:, 1]]
        if not ok.all():
            bad.append(f"corner cut at {a[~ok][0].tolist()} -> {(a[~ok][0] + dd[~ok][0]).tolist()}")
    return bad


def octile_length(path, resolution: float = 1.0) -> float:
    p = np.asarray(path, dtype=np.int64).reshape(-1, 2)
    ad = np.abs(np.diff(p, axis=0))
    diag = int(((ad[:, 0] == 1) & (ad[:, 1] == 1)).sum())
    return resolution * ((len(ad) - diag) + diag * math.sqrt(2))


def heading_graph(reach: np.ndarray, move: float, quarter: float, half: float):
    """The (cell, heading) graph built with loops, as a scipy sparse matrix: node 4 x cell + heading (N, E, S, W);
    a move along the heading costs ``move``, a quarter turn in place ``quarter``, a half turn ``half``."""
    from scipy.sparse import csr_matrix

    rows, cols = reach.shape
    src, dst, w = [], [], []
    for r in range(rows):
        for c in range(cols):
            if not reach[r, c]:
                continue
            u = r * cols + c
            for h, (dr, dc) in enumerate(((-1, 0), (0, 1), (1, 0), (0, -1))):
                rr, cc = r + dr, c + dc
                if 0 <= rr < rows and 0 <= cc < cols and reach[rr, cc]:
                    src.append(4 * u + h)
                    dst.append(4 * (rr * cols + cc) + h)
                    w.append(float(move))
                for h2 in range(4):
                    if h2 != h:
                        src.append(4 * u + h)
                        dst.append(4 * u + h2)
                        w.append(float(half if abs(h2 - h) == 2 else quarter))
    n = 4 * rows * cols
    return csr_matrix((w, (src, dst)), shape=(n, n))


def component(free: np.ndarray, start: tuple[int, int]) -> np.ndarray:
    """The cells 4-connected to ``start`` (a BFS of its own, for the coverage tests' references)."""
    from collections import deque

    seen = np.zeros_like(free)
    seen[start] = True
    q = deque([start])
    while q:
        r, c = q.popleft()
        for dr, dc in ((-1, 0), (0, 1), (1, 0), (0, -1)):
            v = (r + dr, c + dc)
            if 0 <= v[0] < free.shape[0] and 0 <= v[1] < free.shape[1] and free[v] and not seen[v]:
                seen[v] = True
                q.append(v)
    return seen
