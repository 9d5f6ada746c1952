"""biasedmin.mcp against scikit-image's MCP / MCP_Geometric / route_through_array on random cost arrays."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from numpy.testing import assert_allclose

import biasedmin as bm
from biasedmin import mcp as ours

skg = pytest.importorskip("skimage.graph", reason="scikit-image is the reference")


@st.composite
def cost_arrays(draw):
    ndim = draw(st.integers(1, 3))
    shape = tuple(draw(st.lists(st.integers(1, 6 if ndim < 3 else 4), min_size=ndim, max_size=ndim)))
    n = int(np.prod(shape))
    values = draw(st.lists(st.sampled_from([0.0, 0.5, 1.0, 2.0, 3.0, 7.5, np.inf, -1.0]), min_size=n, max_size=n))
    costs = np.array(values).reshape(shape)
    free = np.argwhere(np.isfinite(costs) & (costs >= 0))
    if free.size == 0:
        costs.flat[0] = 1.0
        free = np.argwhere(np.isfinite(costs) & (costs >= 0))
    picks = draw(st.lists(st.integers(0, len(free) - 1), min_size=1, max_size=3))
    return costs, [tuple(int(i) for i in free[p]) for p in picks]


def _pair(geometric: bool):
    return (ours.MCP_Geometric, skg.MCP_Geometric) if geometric else (ours.MCP, skg.MCP)


@settings(max_examples=200, deadline=None)
@given(cost_arrays(), st.booleans(), st.booleans())
def test_cumulative_costs_match_scikit_image(case, geometric, fully):
    costs, starts = case
    mine, theirs = _pair(geometric)
    m, s = mine(costs, fully_connected=fully), theirs(costs, fully_connected=fully)
    got, tb = m.find_costs(starts)
    want, tb_ref = s.find_costs(starts)
    assert got.shape == want.shape and got.dtype == want.dtype
    np.testing.assert_array_equal(got, want)  # bit for bit: the same sums in the same order
    tb_ref = np.asarray(tb_ref)
    assert tb.dtype == tb_ref.dtype
    np.testing.assert_array_equal(tb, tb_ref)
    assert np.array_equal(tb == -2, tb_ref == -2) and np.array_equal(tb == -1, tb_ref == -1)
    assert np.array_equal(np.asarray(m.offsets), np.asarray(s.offsets))
    for end in map(tuple, np.argwhere(np.isfinite(got))):
        path = m.traceback(end)
        assert path[0] in starts and path[-1] == end
        assert_allclose(_cost_of(costs, path, geometric), got[end], rtol=1e-12, atol=1e-12)


def _cost_of(costs, path, geometric):
    if not geometric:
        return sum(costs[p] for p in path)
    steps = zip(path, path[1:], strict=False)
    return sum(np.linalg.norm(np.subtract(b, a)) * (costs[a] + costs[b]) / 2 for a, b in steps)


@settings(max_examples=80, deadline=None)
@given(cost_arrays(), st.booleans(), st.sampled_from([None, 0.75, 2.0]), st.data())
def test_ends_and_step_limits_match_scikit_image(case, geometric, max_step, data):
    costs, starts = case
    ends = [tuple(int(i) for i in np.unravel_index(k, costs.shape))
            for k in data.draw(st.lists(st.integers(0, costs.size - 1), min_size=1, max_size=3))]
    mine, theirs = _pair(geometric)
    got, tb = mine(costs).find_costs(starts, ends, max_step_cost=max_step)
    want, tb_ref = theirs(costs).find_costs(starts, ends, max_step_cost=max_step)
    np.testing.assert_array_equal(got, want)  # the whole arrays: scikit-image stops at the last end
    np.testing.assert_array_equal(tb, tb_ref)


@settings(max_examples=60, deadline=None)
@given(cost_arrays(), st.booleans(), st.booleans())
def test_route_through_array_matches_scikit_image(case, geometric, fully):
    costs, starts = case
    reach, _ = skg.MCP(costs, fully_connected=fully).find_costs(starts[:1])
    ends = np.argwhere(np.isfinite(reach))
    end = tuple(int(i) for i in ends[-1])
    path, cost = ours.route_through_array(costs, starts[0], end, fully_connected=fully, geometric=geometric)
    want_path, want = skg.route_through_array(costs, starts[0], end, fully_connected=fully, geometric=geometric)
    assert_allclose(cost, want, rtol=1e-12, atol=1e-12)
    assert path[0] == starts[0] and path[-1] == end
    assert path == [tuple(int(i) for i in p) for p in want_path]  # the same path, ties included


def test_sampling_scales_geometric_moves():
    costs = np.random.default_rng(0).uniform(0.5, 2.0, (7, 5, 4))
    got, _ = ours.MCP_Geometric(costs, sampling=(2.0, 1.0, 0.5)).find_costs([(0, 0, 0)])
    want, _ = skg.MCP_Geometric(costs, sampling=(2.0, 1.0, 0.5)).find_costs([(0, 0, 0)])
    assert_allclose(got, want, rtol=1e-12)


def test_custom_offsets():
    costs = np.ones((6, 6))
    knight = [(1, 2), (2, 1), (-1, 2), (-2, 1), (1, -2), (2, -1), (-1, -2), (-2, -1)]
    got, _ = ours.MCP(costs, offsets=knight).find_costs([(0, 0)])
    want, _ = skg.MCP(costs, offsets=knight).find_costs([(0, 0)])
    assert_allclose(got, want)


@pytest.mark.parametrize(("call", "match"), [
    (lambda: ours.MCP(np.ones((3, 3))).find_costs([(3, 0)]), "outside"),
    (lambda: ours.MCP(np.array([[1.0, np.inf]])).find_costs([(0, 1)]), "cannot be a start"),
    (lambda: ours.MCP(np.array([[1.0, np.nan]])), "NaN"),
    (lambda: ours.MCP(np.ones((2, 2)), offsets=[(0, 0)]), "zero move"),
    (lambda: ours.MCP(np.ones((2, 2)), offsets=[(1, 0, 0)]), "2-tuples"),
    (lambda: ours.MCP_Geometric(np.ones((2, 2)), sampling=(1.0, -1.0)), "sampling"),
    (lambda: ours.MCP(np.ones((2, 2))).traceback((1, 1)), "find_costs"),
    (lambda: ours.MCP(np.ones((2, 2))).find_costs([(0, 0)], max_coverage=0), "max_coverage"),
])
def test_bad_input_is_a_clear_error(call, match):
    with pytest.raises(bm.BiasedMinError, match=match):
        call()


def test_unreachable_end_is_named():
    m = ours.MCP(np.array([[1.0, np.inf, 1.0]]))
    m.find_costs([(0, 0)])
    with pytest.raises(bm.DestinationError, match=r"\(0, 2\)"):
        m.traceback((0, 2))


@settings(max_examples=80, deadline=None)
@given(st.integers(2, 3), st.integers(0, 2), st.data())
def test_spath_shortest_path_matches_scikit_image(ndim, reach, data):
    shape = tuple(data.draw(st.lists(st.integers(2, 5), min_size=ndim, max_size=ndim)))
    arr = np.array(data.draw(st.lists(st.sampled_from([0.0, 1.0, 2.5, 4.0, 9.0]), min_size=int(np.prod(shape)),
                                      max_size=int(np.prod(shape))))).reshape(shape)
    axis = data.draw(st.integers(-ndim, ndim - 1))
    path, cost = ours.shortest_path(arr, reach=reach, axis=axis)
    want_path, want_cost = skg.shortest_path(arr, reach=reach, axis=axis)
    assert_allclose(cost, want_cost, rtol=1e-12, atol=1e-12)
    assert np.shape(path) == np.shape(want_path)
    np.testing.assert_array_equal(path, want_path)  # the same path, ties included
    cells, _ = ours.shortest_path(arr, reach=reach, axis=axis, output_indexlist=True)
    ax = axis % ndim
    assert [c[ax] for c in cells] == list(range(arr.shape[ax]))
    assert_allclose(sum(abs(arr[b] - arr[a]) for a, b in zip(cells, cells[1:], strict=False)), cost, atol=1e-12)


@pytest.mark.parametrize("fully", [False, True])
def test_traceback_follows_scikit_images_first_settled_rule(fully):
    # integer costs make exact ties: a cell with several cheapest-path predecessors of different cumulative
    # costs. scikit-image keeps the first one its Dijkstra settles (strict < on update): the cheapest one.
    # Where that one is unique the traceback must be scikit-image's exactly; elsewhere (predecessors of equal
    # cumulative cost: its heap's slot order decides) it must be a valid cheapest move.
    rng = np.random.default_rng(7)
    costs = rng.integers(1, 5, (14, 17)).astype(float)
    costs[rng.random(costs.shape) < 0.1] = np.inf
    starts = [(0, 0), (13, 16)]
    costs[0, 0] = costs[13, 16] = 1.0
    m = ours.MCP_Geometric(costs, fully_connected=fully)
    d, tb = m.find_costs(starts)
    ref_d, ref_tb = skg.MCP_Geometric(np.where(np.isfinite(costs), costs, -1), fully_connected=fully).find_costs(starts)
    np.testing.assert_array_equal(d, np.where(np.isfinite(costs), ref_d, np.inf))
    np.testing.assert_array_equal(tb, ref_tb)  # the whole array, ties included (the heap-order replay)
    decided = tied = 0
    for cell in zip(*np.nonzero(np.isfinite(d) & (tb >= 0)), strict=True):
        cands = []
        for k, off in enumerate(m.offsets):
            a = tuple(np.subtract(cell, off))
            if all(0 <= a[i] < costs.shape[i] for i in range(2)) and np.isfinite(d[a]):
                w = float(np.hypot(*off)) * (costs[a] + costs[cell]) / 2
                if d[a] + w == d[cell]:
                    cands.append((d[a], k))
        assert (d[tuple(np.subtract(cell, m.offsets[tb[cell]]))], tb[cell]) in cands  # a cheapest move
        least = min(c[0] for c in cands)
        if sum(c[0] == least for c in cands) == 1:
            decided += 1
            tied += len(cands) > 1
            assert tb[cell] == ref_tb[cell], cell
    assert tied > (10 if not fully else 1)  # the rule was exercised (diagonals of sqrt 2 seldom tie exactly)


@st.composite
def integer_cases(draw):
    """Integer costs (many exact ties), zeros included, 2-D or 3-D, several starts, optional custom offsets."""
    ndim = draw(st.integers(2, 3))
    shape = tuple(draw(st.lists(st.integers(2, 7 if ndim == 2 else 4), min_size=ndim, max_size=ndim)))
    n = int(np.prod(shape))
    costs = np.array(draw(st.lists(st.sampled_from([0.0, 1.0, 1.0, 2.0, 3.0, np.inf]), min_size=n,
                                   max_size=n))).reshape(shape)
    costs.flat[0] = 1.0
    free = np.argwhere(np.isfinite(costs))
    picks = draw(st.lists(st.integers(0, len(free) - 1), min_size=1, max_size=4))
    offsets = None
    if draw(st.booleans()):
        every = ours.make_offsets(ndim, True).tolist()
        offsets = draw(st.lists(st.sampled_from(every), min_size=1, max_size=len(every), unique_by=tuple))
    return costs, [tuple(int(i) for i in free[p]) for p in picks], offsets


@settings(max_examples=250, deadline=None)
@given(integer_cases(), st.booleans(), st.booleans(), st.sampled_from(["plain", "ends", "coverage", "step",
                                                                          "cumulative"]), st.data())
def test_tied_tracebacks_equal_scikit_images(case, geometric, fully, limit, data):
    # the traceback arrays (not only valid ones) and the costs, bit for bit, where predecessors tie
    costs, starts, offsets = case
    kw = {}
    if limit == "ends":
        free = np.argwhere(np.isfinite(costs))
        kw["ends"] = [tuple(int(i) for i in free[data.draw(st.integers(0, len(free) - 1))]) for _ in range(2)]
        kw["find_all_ends"] = data.draw(st.booleans())
    elif limit == "coverage":
        kw["max_coverage"] = data.draw(st.sampled_from([0.2, 0.5, 0.9]))
    elif limit == "step":
        kw["max_step_cost"] = 1.0
    elif limit == "cumulative":
        kw["max_cumulative_cost"] = 2.0
    mine, theirs = _pair(geometric)
    m, s = mine(costs, offsets=offsets, fully_connected=fully), theirs(costs, offsets=offsets,
                                                                      fully_connected=fully)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FutureWarning)
        got, tb = m.find_costs(starts, **kw)
        want, tb_ref = s.find_costs(starts, **kw)
    np.testing.assert_array_equal(got, want)
    np.testing.assert_array_equal(tb, np.asarray(tb_ref))
    for end in map(tuple, np.argwhere(np.isfinite(want))):
        assert m.traceback(end) == s.traceback(end)


def test_float_costs_tracebacks_equal_scikit_images():
    # without ties too, the traceback array is scikit-image's
    rng = np.random.default_rng(4)
    costs = rng.uniform(1, 10, (30, 25))
    costs[rng.random(costs.shape) < 0.2] = np.inf
    costs[0, 0] = costs[29, 24] = 1.0
    for mine, theirs in (_pair(True), _pair(False)):
        got, tb = mine(costs).find_costs([(0, 0), (29, 24)])
        want, tb_ref = theirs(costs).find_costs([(0, 0), (29, 24)])
        np.testing.assert_array_equal(got, want)
        np.testing.assert_array_equal(tb, tb_ref)


@pytest.mark.parametrize(("geometric", "shape", "n_starts"), [(True, (90, 110), 150), (False, (18, 21, 17), 3)])
def test_wide_fronts_and_many_starts_equal_scikit_images(geometric, shape, n_starts):
    # queues and start lists longer than the replay's first tree (64 slots): growing keeps the slot order
    rng = np.random.default_rng(5)
    costs = rng.integers(0, 4, shape).astype(float)
    costs[rng.random(shape) < 0.15] = np.inf
    free = np.argwhere(np.isfinite(costs))
    starts = [tuple(int(i) for i in free[p]) for p in rng.integers(0, len(free), n_starts)]
    mine, theirs = _pair(geometric)
    got, tb = mine(costs).find_costs(starts)
    want, tb_ref = theirs(costs).find_costs(starts)
    np.testing.assert_array_equal(got, want)
    np.testing.assert_array_equal(tb, tb_ref)
