"""Breadth-first renumbering of big CSR graphs (engines/numba/reorder.py): same distances as scipy, cache rules."""

from __future__ import annotations

import pickle

import numpy as np
import pytest
from scipy.sparse.csgraph import dijkstra

import biasedmin as bm
from biasedmin.engines.numba import reorder as R


def _graph(seed: int, n: int, directed: bool, components: int = 1) -> bm.Graph:
    rng = np.random.default_rng(seed)
    m = 3 * n
    u = rng.integers(0, n, m)
    # edges stay inside blocks of node numbers, so there are several components, numbered at random
    block = n // components
    v = (u // block) * block + rng.integers(0, block, m)
    v = np.minimum(v, n - 1)
    pairs = np.unique(np.stack([u, v], 1) if directed else np.sort(np.stack([u, v], 1), axis=1), axis=0)
    pairs = pairs[pairs[:, 0] != pairs[:, 1]]  # one weight per edge, no loops
    perm = rng.permutation(n)
    return bm.Graph.from_edges(perm[pairs[:, 0]], perm[pairs[:, 1]], rng.uniform(0.1, 5.0, len(pairs)), n_nodes=n,
                               directed=directed)


@pytest.fixture
def small_threshold(monkeypatch):
    monkeypatch.setattr(R, "MIN_NODES", 16)


@pytest.mark.parametrize("directed", [False, True])
@pytest.mark.parametrize("components", [1, 3])
@pytest.mark.parametrize("dtype", [np.float64, np.float32])
def test_renumbered_solves_match_scipy(small_threshold, directed, components, dtype):
    g = _graph(components + 7 * directed, 600, directed, components)
    dest = [5, 77, 301]
    # BMC distance = distance *to* the nearest destination: scipy on the reversed graph from the destinations
    ref = dijkstra(g.to_scipy().T if directed else g.to_scipy(), directed=directed, indices=dest, min_only=True)
    rev = g.reverse()
    for k in range(3):  # plain, builds the order, uses it
        got = bm.solve(g, dest, dtype=dtype).distances
        np.testing.assert_array_equal(np.isinf(got), np.isinf(ref))
        fin = np.isfinite(ref)
        np.testing.assert_allclose(got[fin], ref[fin], rtol=1e-6 if dtype == np.float32 else 1e-12)
        assert ("bfs" in rev._engine_cache) == (k >= 1)


def test_small_graphs_are_never_renumbered():
    g = _graph(1, 500, False)
    for _ in range(3):
        bm.solve(g, 0)
    assert "bfs" not in g._engine_cache


def test_bfs_order_is_a_permutation_with_neighbours_close(small_threshold):
    # a 40 x 50 lattice numbered at random: the geometry a BFS order recovers
    rows, cols = 40, 50
    ids = np.arange(rows * cols).reshape(rows, cols)
    u = np.concatenate([ids[:, :-1].ravel(), ids[:-1, :].ravel()])
    v = np.concatenate([ids[:, 1:].ravel(), ids[1:, :].ravel()])
    perm = np.random.default_rng(3).permutation(rows * cols)
    g = bm.Graph.from_edges(perm[u], perm[v], np.ones(u.size), n_nodes=rows * cols)
    order = R.bfs_order(g.indptr, g.indices)
    assert np.array_equal(np.sort(order), np.arange(g.n_nodes))
    ip, ix, w, inv = R.renumber(g.indptr, g.indices, g.weights, order)
    assert np.array_equal(inv[order], np.arange(g.n_nodes))
    # the renumbered CSR is the same graph
    a = g.to_scipy()
    b = bm.Graph(ip, ix, w, False).to_scipy()
    assert (abs(a[order][:, order] - b) > 0).nnz == 0
    # locality: the median index gap along an edge shrinks (random numbering: about n / 3)
    src = np.repeat(np.arange(g.n_nodes), np.diff(ip))
    assert np.median(np.abs(ix - src)) < np.median(np.abs(g.indices - np.repeat(np.arange(g.n_nodes),
                                                                                 np.diff(g.indptr)))) / 4


def test_pickle_keeps_the_arrays_not_the_caches(small_threshold):
    g = _graph(4, 300, True)
    bm.solve(g, 0)
    bm.solve(g, 0)
    assert "bfs" in g.reverse()._engine_cache
    h = pickle.loads(pickle.dumps(g))
    assert h._engine_cache == {} and h._reverse is None and not h.indices.flags.writeable
    np.testing.assert_array_equal(bm.solve(h, 0).distances, bm.solve(g, 0).distances)
