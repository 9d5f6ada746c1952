"""biasedmin.csgraph against scipy.sparse.csgraph on random graphs (hypothesis), plus its own edges."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose, assert_array_equal
from scipy.sparse import csgraph as scg

import biasedmin as bm
from biasedmin import csgraph as ours

NONE = ours.NO_PREDECESSOR


@st.composite
def graphs(draw, zeros: bool = True):
    """A random sparse adjacency (explicit zeros as zero-weight edges when ``zeros``), directed or not."""
    n = draw(st.integers(1, 12))
    m = draw(st.integers(0, 3 * n))
    u = np.array(draw(st.lists(st.integers(0, n - 1), min_size=m, max_size=m)), dtype=np.int64)
    v = np.array(draw(st.lists(st.integers(0, n - 1), min_size=m, max_size=m)), dtype=np.int64)
    choices = [0.0, 0.5, 1.0, 2.0, 3.25, 1e-9, 7.0] if zeros else [0.5, 1.0, 2.0, 3.25, 1e-9, 7.0]
    w = np.array(draw(st.lists(st.sampled_from(choices), min_size=m, max_size=m)), dtype=np.float64)
    A = sp.csr_array((w, (u, v)), shape=(n, n))  # duplicates summed, as scipy does
    return A, draw(st.booleans())


def _check_tree(A: sp.csr_array, directed: bool, d: np.ndarray, pred: np.ndarray, sources: set[int]) -> None:
    """Every reached non-source node's predecessor is an edge whose weight closes the distance exactly, and
    following predecessors reaches a source without a cycle."""
    W = A.toarray()
    stored = A.copy()
    stored.data[:] = 1
    has = stored.toarray() > 0
    if not directed:
        W = np.where(has & has.T, np.minimum(W, W.T), np.where(has, W, W.T))
        has = has | has.T
    for v in range(A.shape[0]):
        if v in sources or not np.isfinite(d[v]):
            assert pred[v] == NONE
            continue
        p = int(pred[v])
        assert has[p, v] and p != v
        assert d[p] + W[p, v] == d[v]
        seen, k = set(), v
        while k not in sources:
            assert k not in seen
            seen.add(k)
            k = int(pred[k])


@settings(max_examples=200, deadline=None)
@given(graphs(), st.data())
def test_dijkstra_matches_scipy_with_valid_predecessors(case, data):
    A, directed = case
    n = A.shape[0]
    idx = data.draw(st.lists(st.integers(-n, n - 1), min_size=1, max_size=4))
    before = (A.data.copy(), A.indices.copy(), A.indptr.copy())
    d, pred = ours.dijkstra(A, directed=directed, indices=idx, return_predecessors=True)
    ref = scg.dijkstra(A, directed=directed, indices=idx)
    assert d.shape == ref.shape and d.dtype == ref.dtype and pred.dtype == np.int32
    assert_allclose(d, ref, rtol=1e-12, atol=0)
    for k, s in enumerate(idx):
        _check_tree(A, directed, d[k], pred[k], {s % n})
    assert all(np.array_equal(a, b) for a, b in zip(before, (A.data, A.indices, A.indptr), strict=True))


@settings(max_examples=100, deadline=None)
@given(graphs(), st.data())
def test_min_only_sources_are_nearest(case, data):
    A, directed = case
    n = A.shape[0]
    idx = sorted(set(data.draw(st.lists(st.integers(0, n - 1), min_size=1, max_size=4))))
    d, pred, src = ours.dijkstra(A, directed=directed, indices=idx, min_only=True, return_predecessors=True)
    full = scg.dijkstra(A, directed=directed, indices=idx)
    assert_allclose(d, full.min(axis=0), rtol=1e-12, atol=0)
    _check_tree(A, directed, d, pred, set(idx))
    for v in range(n):
        if np.isfinite(d[v]):
            assert src[v] in idx and full[idx.index(src[v]), v] == d[v]
        else:
            assert src[v] == NONE


@settings(max_examples=60, deadline=None)
@given(graphs(zeros=False), st.sampled_from([0.0, 0.5, 1.0, 2.5, np.inf]), st.booleans())
def test_limit_and_unweighted_match_scipy(case, limit, unweighted):
    A, directed = case
    ours_d = ours.dijkstra(A, directed=directed, limit=limit, unweighted=unweighted)
    assert_allclose(ours_d, scg.dijkstra(A, directed=directed, limit=limit, unweighted=unweighted), rtol=1e-12)


@settings(max_examples=40, deadline=None)
@given(graphs(zeros=False), st.sampled_from(["auto", "D", "FW", "BF", "J"]))
def test_dense_and_masked_inputs_follow_scipys_null_rules(case, method):
    A, directed = case
    dense = A.toarray()
    dense[0, 0] = np.nan  # NaN and inf entries are "no edge" in dense input, as 0 is
    if dense.shape[0] > 1:
        dense[0, 1] = np.inf
    ref = scg.shortest_path(dense, method=method, directed=directed)
    assert_allclose(ours.shortest_path(dense, method=method, directed=directed), ref, rtol=1e-12)
    a = A.toarray()
    masked = np.ma.masked_array(a, mask=a == 0)  # a full mask: scipy's own reader fails on ``nomask``
    expected = scg.shortest_path(masked, method=method, directed=directed)
    assert_allclose(ours.shortest_path(masked, method=method, directed=directed), expected, rtol=1e-12)
    if not masked.mask.any():  # ours reads a mask-free masked array too
        unmasked = np.ma.masked_array(a)
        assert_allclose(ours.shortest_path(unmasked, method=method, directed=directed), expected, rtol=1e-12)


@pytest.mark.parametrize("indices", [None, 2, [1], [0, 3], [[0, 1], [2, 3]], np.int32(1)])
def test_output_shapes_and_dtypes_are_scipys(indices):
    A = sp.random_array((5, 5), density=0.5, rng=np.random.default_rng(1), format="csr")
    for kw in ({}, {"return_predecessors": True}):
        got = ours.dijkstra(A, indices=indices, **kw)
        ref = scg.dijkstra(A, indices=indices, **kw)
        got, ref = (got, ref) if kw else ((got,), (ref,))
        for a, b in zip(got, ref, strict=True):
            assert a.shape == b.shape and a.dtype == b.dtype
        assert_allclose(got[0], ref[0])


def test_negative_weight_is_refused_naming_scipys_alternatives():
    A = np.array([[0.0, 2.0], [-1.0, 0.0]])
    with pytest.raises(ours.NegativeWeightError, match=r"entry \(1, 0\).*bellman_ford.*johnson") as info:
        ours.dijkstra(A)
    assert isinstance(info.value, ValueError) and isinstance(info.value, bm.BiasedMinError)


@pytest.mark.parametrize(("call", "match"), [
    (lambda: ours.dijkstra(np.ones((2, 3))), "square"),
    (lambda: ours.dijkstra(np.ones((3, 3)), indices=3), "out of range"),
    (lambda: ours.dijkstra(np.ones((3, 3)), indices=[0.5]), "integers"),
    (lambda: ours.dijkstra(np.ones((3, 3)), limit=-1), "limit"),
    (lambda: ours.shortest_path(np.ones((3, 3)), method="XY"), "unrecognized method"),
    (lambda: ours.shortest_path(np.ones((3, 3)), method="FW", indices=[0]), "FW"),
    (lambda: ours.dijkstra(sp.csr_array(np.array([[0, np.nan], [0, 0]]))), "NaN"),
])
def test_bad_input_is_a_clear_error(call, match):
    with pytest.raises(bm.BiasedMinError, match=match):
        call()


def test_explicit_zero_sentinel_node():
    """The "sentinel node" idiom: a zero-weight edge from an extra node to several sources."""
    A = sp.csr_array(([1.0, 5.0, 0.0, 0.0], ([0, 1, 3, 3], [1, 2, 0, 2])), shape=(4, 4))
    assert A.nnz == 4  # the zeros are stored
    assert_array_equal(ours.dijkstra(A, indices=3), scg.dijkstra(A, indices=3))
    assert_array_equal(ours.dijkstra(A, indices=3), [0.0, 1.0, 0.0, 0.0])
    assert_array_equal(ours.dijkstra(A, indices=[0, 2], min_only=True), [0.0, 1.0, 0.0, np.inf])


@settings(max_examples=120, deadline=None)
@given(graphs(), st.data())
def test_non_canonical_csr_is_summed_and_never_written(case, data):
    """A CSR with unsorted rows, duplicate entries and diagonal entries, built from its raw arrays (nothing
    canonicalises it): the one-pass scan sends it down the copying path; the caller's arrays stay as they
    were, writable."""
    A, directed = case
    n = A.shape[0]
    coo = A.tocoo()
    perm = np.array(data.draw(st.permutations(range(coo.nnz))), dtype=np.int64)
    extra = data.draw(st.lists(st.tuples(st.integers(0, n - 1), st.integers(0, n - 1),
                                         st.sampled_from([0.0, 0.5, 2.0])), max_size=4))
    u = np.concatenate([coo.row[perm], [e[0] for e in extra]]).astype(np.int64)
    v = np.concatenate([coo.col[perm], [e[1] for e in extra]]).astype(np.int64)
    w = np.concatenate([coo.data[perm], [e[2] for e in extra]])
    order = np.argsort(u, kind="stable")  # rows grouped, columns left unsorted within them
    indptr = np.concatenate([[0], np.cumsum(np.bincount(u, minlength=n))]).astype(np.int32)
    raw = sp.csr_array((w[order], v[order].astype(np.int32), indptr), shape=(n, n))
    before = (raw.data.copy(), raw.indices.copy(), raw.indptr.copy())
    canon = raw.copy()
    canon.sum_duplicates()
    idx = data.draw(st.integers(0, n - 1))
    d, pred = ours.dijkstra(raw, directed=directed, indices=idx, return_predecessors=True)
    assert_allclose(d, scg.dijkstra(canon, directed=directed, indices=idx), rtol=1e-12, atol=0)
    _check_tree(canon, directed, d, pred, {idx})
    for arr, old in zip((raw.data, raw.indices, raw.indptr), before, strict=True):
        assert np.array_equal(arr, old) and arr.flags.writeable


@settings(max_examples=150, deadline=None)
@given(st.integers(1, 9), st.data())
def test_symmetry_pass_agrees_with_the_transpose(n, data):
    from biasedmin.graph import csr_symmetric

    dense = np.array(data.draw(st.lists(st.sampled_from([0.0, 0.0, 1.0, 2.0]), min_size=n * n,
                                        max_size=n * n))).reshape(n, n)
    np.fill_diagonal(dense, 0)
    if data.draw(st.booleans()):
        dense = np.maximum(dense, dense.T)  # symmetric half the time
    stored = dense > 0
    if data.draw(st.booleans()) and n > 1:  # a stored zero: symmetric only with its mirror stored too
        stored[0, 1] = True
    u, v = np.nonzero(stored)
    A = sp.csr_array((dense[u, v], (u, v)), shape=(n, n))
    A.sort_indices()
    expect = np.array_equal(stored, stored.T) and np.array_equal(dense, dense.T)
    assert bool(csr_symmetric(A.indptr, A.indices, A.data)) == expect


@pytest.mark.parametrize("n", [300, 1 << 18])  # the second size is renumbered breadth-first from its 2nd search
def test_engine_expand_against_scipy(n):
    """The engine operation under csgraph: forward distances equal scipy's (directed, zero-weight cycles),
    every predecessor closes its distance exactly and settled before its node (so no cycle), the settle order
    is nondecreasing, the limit cuts; on a big graph the renumbered searches give the same answers."""
    from biasedmin.engines import get_engine

    rng = np.random.default_rng(n)
    m = 3 * n
    u, v = rng.integers(0, n, m), rng.integers(0, n, m)
    w = rng.choice([0.0, 0.25, 1.0, 2.5], m)
    _, first = np.unique(u * n + v, return_index=True)  # one weight per pair
    keep = first[u[first] != v[first]]
    g = bm.Graph.from_edges(u[keep], v[keep], w[keep], n_nodes=n, directed=True)
    A = g.to_scipy()
    has = sp.csr_array((np.ones(A.nnz), A.indices, A.indptr), shape=A.shape)
    eng = get_engine("numba")
    assert eng.can_run("expand", g) is True and "Graph" in eng.can_run("expand", bm.GridMap(np.ones((2, 2), bool)))
    src = np.array([0, n // 2])
    ref = scg.dijkstra(A, indices=src, min_only=True)
    first = None
    for _ in range(3):
        d, pred, order = eng.expand(g, src)
        assert_array_equal(d, ref)
        first = d if first is None else first
        assert_array_equal(d, first)
        rank = np.full(n, -1)
        rank[order] = np.arange(order.size)
        assert np.array_equal(np.sort(order), np.flatnonzero(np.isfinite(d))) and np.all(np.diff(d[order]) >= 0)
        kids = np.flatnonzero(pred >= 0)
        assert set(np.flatnonzero(np.isfinite(d) & (pred < 0))) == set(src.tolist())
        p = pred[kids]
        assert np.all(has[p, kids] == 1) and np.all(d[p] + A[p, kids] == d[kids]) and np.all(rank[p] < rank[kids])
    lim = float(np.median(ref[np.isfinite(ref)]))
    d, pred, _ = eng.expand(g, src, limit=lim, predecessors=False)
    assert pred is None
    assert_array_equal(d, np.where(ref <= lim, ref, np.inf))


@settings(max_examples=150, deadline=None)
@given(graphs(), st.booleans())
def test_from_scipy_fast_path_builds_the_general_paths_graph(case, symmetric):
    """Graph.from_scipy takes a canonical CSR as it is (compiled checks, no edge-list sort): the same arrays
    as the general path's, and the same errors (which only the general path raises)."""
    from biasedmin import graph as G

    A, directed = case
    if symmetric:
        A = A.maximum(A.T).tocsr()  # structurally and numerically symmetric
    fast = G._canonical_csr(A, directed)
    try:
        u, v, w, n, _ = G._matrix_edges(A, 0.0, True, True)
        G._check_edges(u, v, w, n)
        slow = bm.Graph._build(u, v, w, n, directed)
    except bm.GraphError:
        assert fast is None
        return
    got = bm.Graph.from_scipy(A, directed=directed)
    for a, b in ((got.indptr, slow.indptr), (got.indices, slow.indices), (got.weights, slow.weights)):
        assert a.dtype == b.dtype and np.array_equal(a, b)
    coo = A.tocoo()
    mirror = sp.csr_array((coo.data, (coo.col, coo.row)), shape=A.shape)
    same = (A != mirror).nnz == 0 and np.array_equal(_stored(A), _stored(mirror))  # values and structure
    if not np.any(coo.row == coo.col) and (directed or same):
        assert fast is not None  # the fast path was taken


def _stored(A):
    return sp.csr_array((np.ones(A.nnz), A.indices, A.indptr), shape=A.shape).toarray() > 0
