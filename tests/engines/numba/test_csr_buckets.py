"""Dinitz's bucket search (csr_buckets) against the heap search (csr_expand) and scipy's dijkstra: the same
distances bit for bit, valid predecessors (the last strict improvement, settled first), a nondecreasing settle
order, the limit, and the hand-over to the heap when buckets run empty."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from numpy.testing import assert_array_equal
from scipy.sparse import csgraph as scg

from biasedmin.engines.numba import csr_event as CE
from biasedmin.engines.numba.csr_event import BUCKET_MARGIN, bucket_plan, csr_buckets, csr_expand, weight_range


def _graph(n: int, kind: str, seed: int) -> sp.csr_array:
    rng = np.random.default_rng(seed)
    m = 4 * n
    u, v = rng.integers(0, n, m), rng.integers(0, n, m)
    if kind == "uniform":
        w = rng.uniform(1.0, 3.0, m)
    elif kind == "integer":  # many ties, buckets with several equal states
        w = rng.integers(1, 4, m).astype(float)
    elif kind == "unit":  # one bucket per breadth-first level: big buckets (the argsort path)
        w = np.ones(m)
    else:  # "spread": weights over four decades, many empty buckets
        w = 10.0 ** rng.uniform(-2.0, 2.0, m)
    keep = u != v
    A = sp.csr_array((w[keep], (u[keep], v[keep])), shape=(n, n))
    A.sum_duplicates()
    return A


def _run(kernel, A, sources, limit=np.inf, want=True, **plan):
    n = A.shape[0]
    x = np.full(n, np.inf)
    x[sources] = 0.0
    pred = np.full(n, -1, dtype=np.int32)
    order = np.empty(n, dtype=np.int64)
    ip, ix, w = A.indptr.astype(np.int64), A.indices.astype(np.int32), A.data
    if kernel is csr_expand or kernel is CE.csr_expand:
        k = csr_expand(x, pred, order, sources, ip, ix, w, limit, want)
    else:
        delta, bits = bucket_plan(n, A.nnz, *weight_range(w))
        k = kernel(x, pred, order, sources, ip, ix, w, limit, want, delta, bits, plan.get("max_empty", n + A.nnz))
    return x, pred, order[:k]


def _check(A, sources, d, pred, order):
    n = A.shape[0]
    ref = scg.dijkstra(A, indices=sources, min_only=True)
    assert_array_equal(d, ref)  # bit for bit
    assert_array_equal(np.sort(order), np.flatnonzero(np.isfinite(d)))
    assert np.all(np.diff(d[order]) >= 0)
    rank = np.full(n, -1)
    rank[order] = np.arange(order.size)
    kids = np.flatnonzero(pred >= 0)
    assert set(np.flatnonzero(np.isfinite(d) & (pred < 0))) == set(np.asarray(sources).tolist())
    p = pred[kids]
    assert np.all(A[p, kids] > 0) and np.all(d[p] + A[p, kids] == d[kids]) and np.all(rank[p] < rank[kids])


@pytest.mark.parametrize("kind", ["uniform", "integer", "unit", "spread"])
@pytest.mark.parametrize("n", [50, 3000])
def test_buckets_equal_the_heap_and_scipy(kind, n):
    A = _graph(n, kind, seed=n + len(kind))
    sources = np.array([0, n // 3, n // 3, n - 1])  # a source given twice is settled once
    d, pred, order = _run(csr_buckets, A, sources)
    _check(A, np.unique(sources), d, pred, order)
    dh, _, _ = _run(csr_expand, A, sources)
    assert_array_equal(d, dh)


@pytest.mark.parametrize("kind", ["uniform", "integer"])
def test_buckets_stop_at_the_limit(kind):
    A = _graph(2000, kind, seed=7)
    src = np.array([5])
    ref = scg.dijkstra(A, indices=5)
    lim = float(np.median(ref[np.isfinite(ref)]))
    d, _, order = _run(csr_buckets, A, src, limit=lim, want=False)
    assert_array_equal(np.sort(order), np.flatnonzero(ref <= lim))
    assert_array_equal(d[ref <= lim], ref[ref <= lim])
    assert np.all(d[ref > lim] > lim)  # tentative there: the engine turns them into inf


@pytest.mark.parametrize("max_empty", [0, 3, 400])
def test_hand_over_to_the_heap_keeps_every_answer(max_empty, monkeypatch):
    """Sparse buckets hand the search to the heap between two buckets: at the start, early or late. The
    hand-over is seen through the kernel's Python body (its call of ``_to_heap`` recorded)."""
    A = _graph(3000, "spread", seed=11)
    src = np.array([1, 2])
    d, pred, order = _run(csr_buckets, A, src, max_empty=max_empty)
    _check(A, src, d, pred, order)
    seen, heap = [], CE._to_heap

    def to_heap(*args):
        seen.append(args[3])  # the nodes settled by buckets before the hand-over
        return heap(*args)

    monkeypatch.setattr(CE, "_to_heap", to_heap)
    monkeypatch.setattr(CE, "prefetch", lambda arr, i: None)  # a compiled-code hint only
    monkeypatch.setattr(CE, "csr_buckets", CE.csr_buckets.py_func)
    d2, pred2, order2 = _run(CE.csr_buckets, A, src, max_empty=max_empty)
    assert len(seen) == 1 and src.size <= seen[0] < order.size
    assert_array_equal(d2, d)
    assert_array_equal(pred2, pred)
    assert_array_equal(order2, order)


def test_plan_refuses_what_buckets_cannot_do():
    assert bucket_plan(100, 400, 0.0, 1.0) is None  # a zero weight: no bucket is final
    assert bucket_plan(100, 400, 1e-9, 1.0) is None  # a ring far longer than the graph
    assert bucket_plan(100, 400, 1.0, np.inf) is None
    assert bucket_plan(100, 0, *weight_range(np.array([]))) is None  # no edges
    delta, bits = bucket_plan(100, 400, 0.5, 2.0)
    assert delta < 0.5 and 0.5 - delta == pytest.approx(0.5 * BUCKET_MARGIN) and 2**bits >= 2.0 / delta + 2
    assert weight_range(np.array([]))[0] == np.inf
