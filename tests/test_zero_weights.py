"""Zero-weight edges (issue 20): exact where the method is exact for w >= 0, refused with the reason elsewhere."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse.csgraph import dijkstra

import biasedmin as bm


@st.composite
def zero_weight_graphs(draw):
    n = draw(st.integers(2, 10))
    m = draw(st.integers(1, 3 * n))
    u = draw(st.lists(st.integers(0, n - 1), min_size=m, max_size=m))
    v = draw(st.lists(st.integers(0, n - 1), min_size=m, max_size=m))
    w = draw(st.lists(st.sampled_from([0.0, 0.0, 1.0, 2.5]), min_size=m, max_size=m))
    keep = [i for i in range(m) if u[i] != v[i]]
    A = sp.csr_array((np.array(w)[keep], (np.array(u)[keep], np.array(v)[keep])), shape=(n, n))
    A.sum_duplicates()
    return A, draw(st.integers(0, n - 1))


@settings(max_examples=120, deadline=None)
@given(zero_weight_graphs(), st.sampled_from(["event", "synchronous", "asynchronous"]))
def test_exact_methods_match_scipy_with_zero_weights(case, method):
    A, dest = case
    g = bm.Graph.from_scipy(A, directed=True)  # stored zeros are zero-weight edges, as in scipy
    want = dijkstra(A.T, directed=True, indices=dest)  # distances TO dest along A's edges
    np.testing.assert_array_equal(bm.solve(g, dest, method=method).distances, want)


def test_path_reaches_the_destination_through_a_zero_weight_cycle():
    # 0 <-> 1 at weight 0, both reach 2 through 1 -> 2 (weight 3)
    g = bm.Graph.from_edges([0, 1, 1], [1, 0, 2], [0.0, 0.0, 3.0], directed=True)
    field = bm.solve(g, 2)
    assert field.distances.tolist() == [3.0, 3.0, 0.0]
    path = field.path(0)
    assert path[0] == 0 and path[-1] == 2 and field.path_length(path) == 3.0


@pytest.mark.parametrize(("call", "match"), [
    (lambda g: bm.solve(g, 2, method="continuous"), "method 'continuous' needs w_ij > 0"),
    (lambda g: bm.simulate(g, 2, eps=1e-3, t_end=1e-3), r"continuous dynamics \(simulate\) needs w_ij > 0"),
    (lambda g: bm.Consensus(g, 2), "Consensus rounds from its running states"),
    (lambda g: bm.Consensus(g, 2, mode="continuous", eps=1e-3), "continuous Consensus"),
    (lambda g: bm.iterate(g, 2, x0="zeros"), r"exact from \+inf only"),
    (lambda g: bm.solve(g, 2, method="synchronous", x0="random", seed=1), r"exact from \+inf only"),
])
def test_methods_that_need_positive_weights_refuse_them_naming_event(call, match):
    g = bm.Graph.from_edges([0, 1, 1], [1, 0, 2], [0.0, 0.0, 3.0], directed=True)
    with pytest.raises(bm.ParameterError, match=match) as info:
        call(g)
    assert "method='event'" in str(info.value)


def test_negative_weights_are_still_refused():
    with pytest.raises(bm.GraphError, match="weight -1.0 is negative"):
        bm.Graph.from_edges([0], [1], [-1.0])
