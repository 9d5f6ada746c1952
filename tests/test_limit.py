"""The numba engine's ``limit`` (``bm.solve(..., backend_options={"limit": L})``): the event method stopped
early, as scipy's ``limit`` and networkx's ``cutoff``."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse.csgraph import dijkstra

import biasedmin as bm


@settings(max_examples=80, deadline=None)
@given(st.integers(2, 12), st.integers(0, 10**6), st.sampled_from([0.0, 0.5, 1.0, 2.0, 3.5, 10.0]),
       st.booleans())
def test_limit_keeps_exactly_the_states_within_it(n, seed, limit, directed):
    rng = np.random.default_rng(seed)
    m = 3 * n
    u, v = rng.integers(0, n, m), rng.integers(0, n, m)
    keep = u != v
    w = rng.choice([0.0, 0.5, 1.0, 2.0], m)
    A = sp.csr_array((w[keep], (u[keep], v[keep])), shape=(n, n))  # duplicates summed
    if not directed:
        A = A + A.T
    g = bm.Graph.from_scipy(A, directed=directed)
    full = bm.solve(g, 0).distances
    got = bm.solve(g, 0, backend_options={"limit": limit}).distances
    np.testing.assert_array_equal(got, np.where(full <= limit, full, np.inf))
    np.testing.assert_array_equal(got, dijkstra(A.T, directed=directed, indices=0, limit=limit))


@pytest.mark.parametrize("connectivity", [4, 8])
def test_limit_on_grids_stops_the_search(connectivity):
    free = np.ones((200, 200), bool)
    free[50:150, 100] = False
    grid = bm.GridMap(free, connectivity=connectivity)
    full = bm.solve(grid, [(0, 0)])
    near = bm.solve(grid, [(0, 0)], backend_options={"limit": 20.0})
    np.testing.assert_array_equal(near.distances, np.where(full.distances <= 20.0, full.distances, np.inf))
    assert near.info["limit"] == 20.0
    assert near.path((10, 10))[-1] == (0, 0)
    # the early stop: only the cells within the limit and their neighbours were ever updated (a full search
    # updates every free cell at least once)
    assert near.info["updates"] < free.sum() // 20


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"backend_options": {"limit": -1.0}}, "limit"),
    ({"backend_options": {"limit": float("nan")}}, "limit"),
    ({"backend_options": {"limit": 2.0}, "method": "synchronous"}, "goes with method 'event'"),
    ({"backend_options": {"limit": 2.0}, "dtype": np.float32}, "float64"),
])
def test_bad_limits_are_refused(kwargs, match):
    g, dest = bm.datasets.paper_graph()
    with pytest.raises(bm.ParameterError, match=match):
        bm.solve(g, dest, **kwargs)
