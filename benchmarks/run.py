"""biasedmin against its peers, all in one process: every answer is checked before a ratio is printed.

Cases
-----
* P1 grids: every MovingAI map in ``../shared/data/movingai`` plus generated mazes, open and random grids.
  biasedmin (``bm.solve``, event method) vs scipy (CSR built from the mask + ``dijkstra(min_only=True)``),
  scikit-image ``MCP_Geometric`` (it cuts corners and charges cell costs, so only its time is compared),
  igraph ``distances`` (graph prebuilt) and networkx (small maps only).
* P2 sparse graphs: random geometric graphs and a road-like planar graph vs scipy dijkstra on the prebuilt
  CSR and igraph.
* P3 continuous time: ``bm.simulate`` vs ``scipy.integrate.solve_ivp`` (RK45, vectorised numpy right-hand
  side) and a vectorised numpy RK4 loop at the same step; errors against a tight reference.
* P5 memory: peak RSS increase of a grid solve per cell, measured in a fresh subprocess.
* Scaling: 4 sizes per family, fitted log-log slope; numba compile time measured in a fresh subprocess
  with an empty cache.
"""

from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
from scipy import sparse
from scipy.sparse.csgraph import dijkstra

import biasedmin as bm

from . import _maps

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results"
DIAG = np.sqrt(2.0)


# ----------------------------------------------------------------------------- helpers
def timeit(fn, repeat: int = 5, budget: float = 60.0) -> tuple[float, Any, int]:
    """Median wall time of ``repeat`` calls (fewer if one call exceeds the budget); returns (t, last, n)."""
    times: list[float] = []
    out = None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
        if sum(times) > budget and len(times) >= 1:
            break
    return float(np.median(times)), out, len(times)


def scipy_csr_from_mask(free: np.ndarray, connectivity: int = 8) -> sparse.csr_matrix:
    """What a scipy user writes: the grid graph (8-connected: no corner cutting) as CSR, from the mask."""
    rows, cols = free.shape
    pad = np.zeros((rows + 2, cols + 2), dtype=bool)
    pad[1:-1, 1:-1] = free

    def at(dr: int, dc: int) -> np.ndarray:
        return pad[1 + dr : 1 + dr + rows, 1 + dc : 1 + dc + cols]

    ids = np.full(free.shape, -1, dtype=np.int64)
    ids[free] = np.arange(int(free.sum()))
    us, vs, ws = [], [], []
    dirs = [(0, 1, 1.0), (1, 0, 1.0)] + ([(1, 1, DIAG), (1, -1, DIAG)] if connectivity == 8 else [])
    for dr, dc, w in dirs:
        ok = free & at(dr, dc)
        if dr and dc:
            ok &= at(dr, 0) & at(0, dc)
        r, c = np.nonzero(ok)
        us.append(ids[r, c])
        vs.append(ids[r + dr, c + dc])
        ws.append(np.full(r.size, w))
    u, v, w = np.concatenate(us), np.concatenate(vs), np.concatenate(ws)
    n = int(free.sum())
    a = sparse.coo_matrix((np.concatenate([w, w]), (np.concatenate([u, v]), np.concatenate([v, u]))), (n, n))
    return a.tocsr()


def agree(name: str, a: np.ndarray, b: np.ndarray, rtol: float = 1e-9) -> None:
    a = np.asarray(a, dtype=np.float64).ravel()
    b = np.asarray(b, dtype=np.float64).ravel()
    if a.shape != b.shape or not np.array_equal(np.isinf(a), np.isinf(b)):
        raise AssertionError(f"{name}: reachable sets differ")
    fin = np.isfinite(a)
    if not np.allclose(a[fin], b[fin], rtol=rtol, atol=1e-9):
        raise AssertionError(f"{name}: distances differ by up to {np.abs(a[fin] - b[fin]).max():.3g}")


def _pick_leader(grid: bm.GridMap, seed: int = 0) -> tuple[int, int]:
    cells = np.argwhere(grid.free)
    return tuple(int(v) for v in cells[np.random.default_rng(seed).integers(len(cells))])


# ----------------------------------------------------------------------------- P1 grids
def grid_case(name: str, grid: bm.GridMap, repeat: int, peers: bool = True, nx_limit: int = 70_000) -> dict:
    grid.moves  # noqa: B018  (the model is in memory: its move bits are part of it)
    dest = _pick_leader(grid)
    ids = grid.node_ids
    t_bm, field, nrep = timeit(lambda: bm.solve(grid, [dest]), repeat)
    x = field.distances[grid.free]
    row: dict[str, Any] = {"case": name, "family": "P1 grid", "cells": grid.shape[0] * grid.shape[1],
                           "free": grid.n_free, "repeats": nrep, "biasedmin": t_bm}
    row["ns_per_free_cell"] = t_bm / grid.n_free * 1e9
    src = ids[dest]

    def scipy_full():
        return dijkstra(scipy_csr_from_mask(grid.free, grid.connectivity), directed=False, indices=src,
                        min_only=True)

    t, d, _ = timeit(scipy_full, repeat)
    agree(f"{name} scipy", d, x)
    row["scipy"] = t
    a = scipy_csr_from_mask(grid.free, grid.connectivity)
    t, d, _ = timeit(lambda: dijkstra(a, directed=False, indices=src, min_only=True), repeat)
    row["scipy_prebuilt"] = t
    if not peers:
        return row
    try:
        from skimage.graph import MCP_Geometric

        costs = np.where(grid.free, 1.0, np.inf)

        def mcp():
            m = MCP_Geometric(costs, fully_connected=grid.connectivity == 8)
            return m.find_costs([dest])[0]

        t, d, _ = timeit(mcp, repeat)
        # MCP cuts corners and uses mean cell costs: time only, sanity-check that it reaches the same cells
        if not np.array_equal(np.isfinite(d[grid.free]), np.isfinite(x)) and grid.connectivity == 8:
            row["skimage_note"] = "reachable sets differ (corner cutting)"
        row["skimage"] = t
    except ImportError:
        pass
    try:
        import igraph as ig

        coo = sparse.triu(a).tocoo()
        g = ig.Graph(n=a.shape[0], edges=np.stack([coo.row, coo.col], 1).tolist(), directed=False)
        w = coo.data.tolist()
        t, d, _ = timeit(lambda: np.array(g.distances(source=[int(src)], weights=w)[0]), repeat)
        agree(f"{name} igraph", d, x)
        row["igraph"] = t
    except ImportError:
        pass
    if grid.n_free <= nx_limit:
        import networkx as nx

        gx = nx.from_scipy_sparse_array(a)

        def run_nx():
            dd = nx.single_source_dijkstra_path_length(gx, int(src))
            out = np.full(a.shape[0], np.inf)
            out[list(dd)] = list(dd.values())
            return out

        t, d, _ = timeit(run_nx, min(repeat, 5))
        agree(f"{name} networkx", d, x)
        row["networkx"] = t
    return row


def grid_cases(quick: bool, repeat: int) -> list[dict]:
    rows = []
    for name, grid in _maps.movingai_maps():
        rows.append(grid_case(name, grid, repeat))
        print(f"  {name}: {rows[-1]['biasedmin'] * 1e3:.2f} ms", flush=True)
    sides = [1024] if quick else [1024, 4096]
    for side in sides:
        gens = [
            (f"maze{side}", lambda s=side: _maps.perfect_maze((s - 1) // 2, seed=1)),
            (f"open{side}", lambda s=side: _maps.open_grid(s)),
            (f"random{side}-20", lambda s=side: _maps.random_grid(s, 0.2, seed=2)),
        ]
        for name, make in gens:
            rows.append(grid_case(name, bm.GridMap(make()), repeat if side <= 1024 else max(3, repeat // 2),
                                  peers=side <= 1024 or not quick))
            print(f"  {name}: {rows[-1]['biasedmin'] * 1e3:.2f} ms", flush=True)
        g4 = bm.GridMap(_maps.open_grid(side), connectivity=4)
        rows.append(grid_case(f"open{side}-4conn", g4, repeat, peers=False))
        print(f"  open{side}-4conn: {rows[-1]['ns_per_free_cell']:.1f} ns/free cell", flush=True)
    return rows


# ----------------------------------------------------------------------------- P2 sparse graphs
def graph_case(name: str, g: bm.Graph, repeat: int) -> dict:
    src = 0
    t_bm, field, nrep = timeit(lambda: bm.solve(g, src), repeat)
    x = field.distances
    a = g.to_scipy()
    t_sp, d, _ = timeit(lambda: dijkstra(a, directed=False, indices=src, min_only=True), repeat)
    agree(f"{name} scipy", d, x)
    row = {"case": name, "family": "P2 graph", "nodes": g.n_nodes, "edges": g.n_edges, "repeats": nrep,
           "biasedmin": t_bm, "scipy_prebuilt": t_sp}
    try:
        import igraph as ig

        coo = sparse.triu(a).tocoo()
        gi = ig.Graph(n=g.n_nodes, edges=np.stack([coo.row, coo.col], 1).tolist(), directed=False)
        w = coo.data.tolist()
        t, d, _ = timeit(lambda: np.array(gi.distances(source=[src], weights=w)[0]), repeat)
        agree(f"{name} igraph", d, x)
        row["igraph"] = t
    except ImportError:
        pass
    try:
        import graphblas as gb  # optional: min-plus Bellman-Ford rounds

        A = gb.io.from_scipy_sparse(a)

        def bf():
            dv = gb.Vector(float, g.n_nodes)
            dv[src] = 0.0
            while True:
                new = dv.dup()
                new(gb.binary.min) << gb.semiring.min_plus(A @ dv)
                if new.isequal(dv):
                    return new.to_dense(fill_value=np.inf)
                dv = new

        t, d, _ = timeit(bf, 1)
        agree(f"{name} graphblas", d, x)
        row["graphblas"] = t
    except ImportError:
        row["graphblas_note"] = "python-graphblas not installed"
    return row


def graph_cases(quick: bool, repeat: int) -> list[dict]:
    rows = []
    sizes = [100_000] if quick else [100_000, 1_000_000]
    for n in sizes:
        rows.append(graph_case(f"rgg{n:.0e}".replace("+0", ""), _maps.random_geometric(n, seed=3), repeat))
        print(f"  {rows[-1]['case']}: {rows[-1]['biasedmin'] * 1e3:.1f} ms", flush=True)
        rows.append(graph_case(f"road{n:.0e}".replace("+0", ""), _maps.road_like(n, seed=4), repeat))
        print(f"  {rows[-1]['case']}: {rows[-1]['biasedmin'] * 1e3:.1f} ms", flush=True)
    return rows
