"""Independent references for the tests (scipy / networkx), never biasedmin's own code."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra


def reference_distances(n, u, v, w, leaders, directed):
    """Distance from every node to the nearest leader along edges u -> v (both ways if undirected)."""
    A = sp.coo_array((np.asarray(w, float), (np.asarray(u), np.asarray(v))), shape=(n, n)).tocsr()
    # from node i to leaders == from leaders on the transposed graph
    B = A.T.tocsr() if directed else A
    return dijkstra(B, directed=directed, indices=list(leaders), min_only=True)


def random_pairs(rng, n, m):
    """Distinct undirected pairs (a < b) drawn from m random end points on n nodes."""
    u, v = rng.integers(0, n, m), rng.integers(0, n, m)
    keep = u != v
    a, b = np.minimum(u[keep], v[keep]), np.maximum(u[keep], v[keep])
    return np.unique(np.stack([a, b], 1), axis=0)


def draw_free_mask(draw, min_side, max_side):
    """A hypothesis-drawn rows x cols free mask (sides in [min_side, max_side]) with at least one free cell."""
    from hypothesis import strategies as st

    rows = draw(st.integers(min_side, max_side))
    cols = draw(st.integers(min_side, max_side))
    bits = draw(st.lists(st.booleans(), min_size=rows * cols, max_size=rows * cols))
    free = np.array(bits).reshape(rows, cols)
    free.flat[draw(st.integers(0, rows * cols - 1))] = True
    return free


def scipy_grid_distances(grid, leaders):
    """Distances on a GridMap by scipy dijkstra on its explicit graph, on the full row-major cell layout
    (inf on obstacles); ``leaders`` are flat cell indices."""
    ids = grid.node_ids.ravel()
    d = dijkstra(grid.graph().to_scipy(), directed=True, indices=ids[leaders], min_only=True)
    out = np.full(grid.shape[0] * grid.shape[1], np.inf)
    out[grid.free.ravel()] = d
    return out


def run_cli(*args, cwd=None, timeout: float = 600) -> subprocess.CompletedProcess:
    """Run the real ``biasedmin`` command in a subprocess (this interpreter, so PYTHONPATH is honoured)."""
    return subprocess.run([sys.executable, "-m", "biasedmin", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, timeout=timeout)


def strict_json(text: str) -> dict:
    """``json.loads`` as a strict JSON parser reads it: ``Infinity`` / ``NaN`` are refused."""
    def refuse(name):
        raise ValueError(f"not JSON: {name}")
    return json.loads(text, parse_constant=refuse)


def colourbars(fig) -> list:
    """The colour-bar axes of a matplotlib figure."""
    return [a for a in fig.axes if hasattr(a, "_colorbar")]


def first_free(grid) -> tuple[int, int]:
    """The first free cell of ``grid`` in row-major order, as a (row, col) pair of ints."""
    r, c = np.argwhere(grid.free)[0]
    return int(r), int(c)


def check_cover_walk(free: np.ndarray, start: tuple[int, int], cells) -> None:
    """A coverage walk ``cells`` ((row, col) per step) checked against scipy's flood fill: it starts at
    ``start``, makes unit 4-moves on free cells, and visits exactly the start's 4-connected component."""
    from scipy import ndimage

    p = np.asarray(cells, dtype=np.int64).reshape(-1, 2)
    assert tuple(p[0]) == tuple(start)
    assert np.all(np.abs(np.diff(p, axis=0)).sum(axis=1) == 1), "a jump or a diagonal"
    assert free[p[:, 0], p[:, 1]].all(), "a move onto an obstacle"
    lab, _ = ndimage.label(free)  # 4-connected by default
    seen = np.zeros(free.shape, bool)
    seen[p[:, 0], p[:, 1]] = True
    assert (seen == (lab == lab[tuple(start)])).all(), "coverage incomplete"


def children(pid: int) -> list[int]:
    """The processes whose parent is ``pid`` (from /proc, Linux)."""
    out = []
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                with open(f"/proc/{d}/stat") as f:
                    stat = f.read()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                out.append(int(d))
    return out


def alive(pid: int) -> bool:
    """``pid`` exists and is not a zombie (from /proc, Linux)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False
