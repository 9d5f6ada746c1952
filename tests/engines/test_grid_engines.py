"""Every method on grids (and grid.graph() through CSR) against an independent scipy csgraph build."""

from __future__ import annotations

import math

import numpy as np
import pytest
from _gridcheck import octile_length, path_problems
from helpers import draw_free_mask
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import dijkstra

import biasedmin as bm

METHODS = ["event", "synchronous", "asynchronous", "continuous"]


def scipy_reference(free, connectivity, corner_cutting, leaders, resolution=1.0):
    """Distances to the nearest leader by scipy dijkstra on a graph built here, cell by cell."""
    rows, cols = free.shape
    ids = -np.ones(free.shape, int)
    ids[free] = np.arange(free.sum())
    u, v, w = [], [], []
    steps = [(-1, 0), (1, 0), (0, -1), (0, 1)]
    if connectivity == 8:
        steps += [(-1, -1), (-1, 1), (1, -1), (1, 1)]
    for r in range(rows):
        for c in range(cols):
            if not free[r, c]:
                continue
            for dr, dc in steps:
                rr, cc = r + dr, c + dc
                if not (0 <= rr < rows and 0 <= cc < cols) or not free[rr, cc]:
                    continue
                if dr and dc and not corner_cutting and not (free[r + dr, c] and free[r, c + dc]):
                    continue
                u.append(ids[r, c])
                v.append(ids[rr, cc])
                w.append(resolution * (math.sqrt(2) if dr and dc else 1.0))
    n = int(free.sum())
    a = coo_matrix((w, (u, v)), shape=(n, n)).tocsr()
    src = [ids[r, c] for r, c in leaders]
    d = dijkstra(a, directed=True, indices=src, min_only=True)
    out = np.full(free.shape, np.inf)
    out[free] = d
    return out


@st.composite
def grids(draw):
    free = draw_free_mask(draw, 2, 9)
    cells = np.argwhere(free)
    k = draw(st.integers(1, min(3, len(cells))))
    idx = draw(st.lists(st.integers(0, len(cells) - 1), min_size=k, max_size=k, unique=True))
    leaders = [tuple(int(v) for v in cells[i]) for i in idx]
    conn = draw(st.sampled_from([4, 8]))
    cut = draw(st.booleans())
    return free, leaders, conn, cut


@settings(max_examples=60, deadline=None)
@given(grids())
def test_methods_match_scipy(case):
    free, leaders, conn, cut = case
    grid = bm.GridMap(free, connectivity=conn, corner_cutting=cut)
    ref = scipy_reference(free, conn, cut, leaders)
    for method in METHODS:
        f = bm.solve(grid, leaders, method=method, seed=3)
        assert f.distances.shape == free.shape
        np.testing.assert_allclose(f.distances, ref, rtol=1e-9, atol=1e-9, err_msg=method)
    gf = bm.solve(grid.graph(), [int(grid.node_ids[c]) for c in leaders])
    np.testing.assert_allclose(gf.distances, ref[free], rtol=1e-12)
    f = bm.solve(grid, leaders)
    lead = set(leaders)
    for cell in map(tuple, np.argwhere(np.isfinite(ref))[:6]):
        p = f.path(cell)
        assert tuple(p[-1]) in lead and path_problems(free, p, corner_cutting=cut, connectivity=conn) == []
        assert octile_length(p) == pytest.approx(ref[cell], rel=1e-12, abs=1e-12)


def test_generated_maze_all_methods_and_resolution():
    grid = bm.datasets.maze(31, 41, corridor=2, seed=5, extra_openings=20)
    leaders = [(1, 1), (28, 37)]
    ref = scipy_reference(grid.free, 8, False, leaders)
    for method in METHODS:
        np.testing.assert_allclose(bm.solve(grid, leaders, method=method).distances, ref, rtol=1e-9, atol=1e-9)
    scaled = bm.GridMap(grid.free, resolution=0.25)
    np.testing.assert_allclose(bm.solve(scaled, leaders).distances, 0.25 * ref, rtol=1e-12)


def test_simulate_on_grid_settles_to_scipy():
    grid = bm.datasets.maze(15, 15, seed=2)
    ref = scipy_reference(grid.free, 8, False, [(13, 13)])
    traj = bm.simulate(grid, [(13, 13)], eps=1e-3, t_end=0.2, n_samples=5, seed=1)
    assert traj.states.shape == (5, 15, 15)
    fin = np.isfinite(ref)
    np.testing.assert_allclose(traj.final[fin], ref[fin], atol=1e-6)
    assert np.isinf(traj.final[~grid.free]).all()


def test_grid_graph_matches_independent_csr():
    rng = np.random.default_rng(0)
    free = rng.random((12, 14)) < 0.7
    for conn in (4, 8):
        for cut in (False, True):
            grid = bm.GridMap(free, connectivity=conn, corner_cutting=cut)
            g = grid.graph()
            a = g.to_scipy()
            cells = np.argwhere(free)
            ref = scipy_reference(free, conn, cut, [tuple(cells[0])])
            d = dijkstra(a, indices=0)
            np.testing.assert_allclose(d, ref[free])
