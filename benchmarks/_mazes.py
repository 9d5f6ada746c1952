"""Benchmark maps: perfect mazes (random spanning trees) and open grids, cached under /tmp."""

from __future__ import annotations

from pathlib import Path

import numpy as np

CACHE = Path("/tmp/biasedmin_bench_cache")


def perfect_maze(cells: int, seed: int = 0) -> np.ndarray:
    """A perfect maze (one path between any two cells) of ``cells`` x ``cells`` rooms, 1-cell corridors.

    The passages are a minimum spanning tree of the room lattice with random weights; the free mask has
    shape (2 * cells + 1, 2 * cells + 1).
    """
    import scipy.sparse as sp
    from scipy.sparse.csgraph import minimum_spanning_tree

    rng = np.random.default_rng(seed)
    n = cells * cells
    ids = np.arange(n).reshape(cells, cells)
    u = np.concatenate([ids[:, :-1].ravel(), ids[:-1, :].ravel()])
    v = np.concatenate([ids[:, 1:].ravel(), ids[1:, :].ravel()])
    w = rng.random(u.shape[0]) + 1e-3
    tree = minimum_spanning_tree(sp.csr_matrix((w, (u, v)), shape=(n, n))).tocoo()
    free = np.zeros((2 * cells + 1, 2 * cells + 1), dtype=bool)
    free[1::2, 1::2] = True
    a, b = np.minimum(tree.row, tree.col), np.maximum(tree.row, tree.col)
    ra, ca = np.divmod(a, cells)
    rb, cb = np.divmod(b, cells)
    free[ra + rb + 1, ca + cb + 1] = True   # the wall cell between two rooms
    return free


def maze_grid(size: int, width: int = 1, seed: int = 0) -> np.ndarray:
    """A ``size`` x ``size`` maze with corridors ``width`` cells wide (padded with walls)."""
    cells = (size // width - 1) // 2
    key = CACHE / f"maze_{cells}_{seed}.npy"
    if key.exists():
        base = np.load(key)
    else:
        base = perfect_maze(cells, seed)
        CACHE.mkdir(parents=True, exist_ok=True)
        np.save(key, base)
    big = np.kron(base, np.ones((width, width), dtype=bool)) if width > 1 else base
    out = np.zeros((size, size), dtype=bool)
    out[:big.shape[0], :big.shape[1]] = big
    return out
