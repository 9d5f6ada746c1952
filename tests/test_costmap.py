"""biasedmin.costmap against a cell-by-cell transcription of Nav2's rules (brute-force distances)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.distance import cdist

import biasedmin as bm
from biasedmin import costmap
from biasedmin.mcp import route_through_array


def _nav2_inflation(values, res, radius, inscribed, scale, inflate_unknown=False):
    """Nav2's computeCost and updateCosts, one cell at a time, distances by brute force."""
    lethal = np.argwhere(values == 254)
    out = values.copy()
    if lethal.size == 0:
        return out
    cells = np.argwhere(np.ones(values.shape, bool))
    dist = cdist(cells, lethal).min(axis=1).reshape(values.shape)
    for idx in np.ndindex(values.shape):
        d = dist[idx]
        if d > math.ceil(radius / res):
            continue
        if d == 0:
            cost = 254
        elif d * res <= inscribed:
            cost = 253
        else:
            cost = int(252 * math.exp(-scale * (d * res - inscribed)))
        old = int(values[idx])
        if old == 255 and (cost > 0 if inflate_unknown else cost >= 253):
            out[idx] = cost
        else:
            out[idx] = max(old, cost)
    return out


@settings(max_examples=80, deadline=None)
@given(st.integers(1, 12), st.integers(1, 12), st.data())
def test_inflation_matches_nav2s_rule(h, w, data):
    rng = np.random.default_rng(data.draw(st.integers(0, 10**6)))
    values = rng.choice(np.array([0, 0, 0, 0, 17, 254, 255], dtype=np.uint8), size=(h, w))
    res = data.draw(st.sampled_from([0.05, 0.1, 0.25]))
    radius = data.draw(st.sampled_from([0.0, 0.1, 0.3, 0.55]))
    inscribed = data.draw(st.sampled_from([0.0, 0.05, 0.2]))
    scale = data.draw(st.sampled_from([1.0, 3.0, 10.0]))
    unknown = data.draw(st.booleans())
    before = values.copy()
    got = costmap.inflate(values, res, radius, inscribed, scale, inflate_unknown=unknown)
    assert got.dtype == np.uint8 and np.array_equal(values, before)
    assert np.array_equal(got, _nav2_inflation(values, res, radius, inscribed, scale, unknown))


def test_inflate_leaves_the_input_alone_and_handles_no_obstacle():
    values = np.zeros((4, 4), dtype=np.uint8)
    values[0, 0] = 254
    before = values.copy()
    costmap.inflate(values, 0.05)
    assert np.array_equal(values, before)
    assert np.array_equal(costmap.inflate(np.zeros((2, 2), np.uint8), 0.05), np.zeros((2, 2)))


def test_navfn_cost_is_navfns_translation():
    v = np.arange(256)
    got = costmap.navfn_cost(v, allow_unknown=True)
    for value in range(256):
        if value < 253:
            assert got[value] == min(int(50 + 0.8 * value), 253)
        elif value == 255:
            assert got[value] == 253
        else:
            assert got[value] == np.inf
    assert costmap.navfn_cost([255], allow_unknown=False)[0] == np.inf


def test_costs_route_with_mcp_and_keep_clear_of_walls():
    """An inflated corridor: the cheapest route keeps to the middle, away from both walls."""
    values = np.zeros((9, 30), dtype=np.uint8)
    values[0, :] = values[-1, :] = 254
    cells = costmap.navfn_cost(costmap.inflate(values, 0.05, inflation_radius=0.3, cost_scaling_factor=3.0))
    path, _cost = route_through_array(cells, (1, 0), (7, 29))
    rows = [r for r, _ in path]
    assert max(rows) - min(rows) >= 6 and 4 in rows  # it crosses the corridor ...
    middle = [r for r, c in path if 8 <= c <= 21]
    assert set(middle) == {4}  # ... and runs along its middle row


@pytest.mark.parametrize(("call", "match"), [
    (lambda: costmap.inflate(np.array([[300]]), 0.05), "0-255"),
    (lambda: costmap.inflate(np.array([[1.5]]), 0.05), "integers"),
    (lambda: costmap.inflate(np.zeros((2, 2), np.uint8), 0.0), "resolution"),
    (lambda: costmap.inflate(np.zeros((2, 2), np.uint8), 0.05, inflation_radius=-1), "inflation_radius"),
    (lambda: costmap.navfn_cost(np.zeros((0,), np.uint8)), "non-empty"),
])
def test_bad_input_is_a_clear_error(call, match):
    with pytest.raises(bm.BiasedMinError, match=match):
        call()
