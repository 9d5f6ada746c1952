"""Communication models of discrete BMC (bounded gap, delays, loss, noise) against scipy Dijkstra and the
derived round bounds."""

from __future__ import annotations

import numpy as np
import pytest
from _dyn_reference import grid_reference, reference
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import biasedmin as bm
from biasedmin.options import Faults

MODELS = [
    {"delay": "fixed"},  # synchronous (tau = 0), through the communication kernel
    {"max_gap": 3},
    {"max_gap": 4, "p_active": 0.0},
    {"max_delay": 2},
    {"max_delay": 3, "delay": "fixed"},
    {"loss": 0.4},
    {"max_gap": 2, "max_delay": 2, "loss": 0.2},
]


@st.composite
def graphs(draw, max_n=18):
    n = draw(st.integers(2, max_n))
    m = draw(st.integers(1, 3 * n))
    directed = draw(st.booleans())
    pairs = draw(st.lists(st.tuples(st.integers(0, n - 1), st.integers(0, n - 1)), min_size=1, max_size=m))
    ints = draw(st.booleans())  # integer weights make ties (several shortest paths)
    seen, edges = set(), []
    for a, b in pairs:
        key = (a, b) if directed else (min(a, b), max(a, b))
        if a == b or key in seen:
            continue
        seen.add(key)
        w = float(draw(st.integers(1, 5))) if ints else draw(st.floats(0.1, 10.0))
        edges.append((a, b, w))
    if not edges:
        edges = [(0, 1, 1.0)]
    dest = sorted(set(draw(st.lists(st.integers(0, n - 1), min_size=1, max_size=3))))
    return n, edges, dest, directed


def build(n, edges, directed):
    u, v, w = zip(*edges, strict=True)
    return bm.Graph.from_edges(u, v, w, n_nodes=n, directed=directed)


def assert_equal_dist(x, d):
    x = np.asarray(x, float).ravel()
    fin = np.isfinite(d)
    assert np.all(np.isfinite(x[fin]))
    np.testing.assert_allclose(x[fin], d[fin], rtol=1e-9, atol=1e-12)


FAST = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@FAST
@given(graphs(), st.sampled_from(MODELS), st.sampled_from([None, "zeros", "random"]), st.integers(0, 3))
def test_models_reach_dijkstra_within_bound(case, comm, x0, seed):
    n, edges, dest, directed = case
    g = build(n, edges, directed)
    res = bm.iterate(g, dest, x0=x0, seed=seed, x0_scale=5.0, max_rounds=200_000, strict=True,
                     faults=Faults(**comm))
    d = reference(n, edges, dest, directed)
    assert_equal_dist(res.final, d)
    if res.info["round_bound"] is not None:
        assert res.rounds <= res.info["round_bound"]
    else:
        assert comm.get("loss", 0) > 0


@st.composite
def grids(draw):
    rows, cols = draw(st.integers(2, 9)), draw(st.integers(2, 9))
    free = np.array(draw(st.lists(st.booleans(), min_size=rows * cols, max_size=rows * cols)))
    free = free.reshape(rows, cols) | (np.arange(rows * cols).reshape(rows, cols) % 3 == 0)
    cells = np.argwhere(free)
    k = draw(st.integers(0, len(cells) - 1))
    return free, [tuple(int(v) for v in cells[k])], draw(st.sampled_from([4, 8]))


@FAST
@given(grids(), st.sampled_from(MODELS), st.integers(0, 3))
def test_models_on_grids(case, comm, seed):
    free, dest, conn = case
    grid = bm.GridMap(free, connectivity=conn)
    res = bm.iterate(grid, dest, x0=None, seed=seed, strict=True, faults=Faults(**comm))
    d = grid_reference(free, dest, conn)
    assert res.final.shape == free.shape
    assert_equal_dist(res.final, d.ravel())
    if res.info["round_bound"] is not None:
        assert res.rounds <= res.info["round_bound"]


def chain(n, w=1.0):
    return bm.Graph.from_edges(range(n - 1), range(1, n), [w] * (n - 1))


@pytest.mark.parametrize("D", [1, 7, 30])
def test_synchronous_from_inf_takes_depth_plus_one(D):
    res = bm.iterate(chain(D + 1), 0, x0=None, faults=Faults(max_delay=0, delay="fixed"))
    assert res.rounds == D + 1 == res.info["round_bound"]


@pytest.mark.parametrize("tau", [1, 2, 5])
@pytest.mark.parametrize("delay", ["uniform", "fixed"])
def test_delay_bound(tau, delay):
    D = 20
    res = bm.iterate(chain(D + 1), 0, x0=None, faults=Faults(max_delay=tau, delay=delay), seed=1)
    assert res.info["round_bound"] == (tau + 1) * (D + 1)
    assert res.rounds <= (tau + 1) * (D + 1)
    if delay == "fixed":  # a chain with every message tau old: hop h is exact at 1 + (tau + 1)(h - 1)
        assert res.rounds >= (tau + 1) * (D - 1) + 1


@pytest.mark.parametrize("B", [2, 3, 6])
def test_gap_bound_is_attained(B):
    D = 15
    # p_active = 0: every node updates exactly every B rounds, in phase: the worst case of the bound
    res = bm.iterate(chain(D + 1), 0, x0=None, faults=Faults(max_gap=B, p_active=0.0))
    assert res.rounds == B * D + 1 <= B * (D + 1)
    res = bm.iterate(chain(D + 1), 0, x0=None, faults=Faults(max_gap=B, p_active=0.5), seed=3)
    assert D + 1 <= res.rounds <= B * D + 1


def test_rising_value_rounds():
    # source --10-- a --delta-- b from x0 = 0: a and b climb in steps of delta (rising value)
    for delta in (1.0, 0.1, 0.01):
        g = bm.Graph.from_edges([0, 1], [1, 2], [10.0, delta])
        res = bm.iterate(g, 0, x0="zeros", faults=Faults(delay="fixed"))
        np.testing.assert_allclose(res.final, [0, 10, 10 + delta], rtol=1e-9)
        assert res.rounds <= res.info["round_bound"]
        assert res.rounds >= 10 / (2 * delta) - 1  # a and b lift each other by <= 2 delta per two rounds


@pytest.mark.parametrize("comm", [{}, {"max_delay": 2}, {"max_gap": 3}])
def test_noise_band(comm):
    rng = np.random.default_rng(5)
    n = 60
    pts = rng.uniform(size=(n, 2))
    dd = np.linalg.norm(pts[:, None] - pts[None], axis=2)
    u, v = np.nonzero(np.triu(dd < 0.3, 1))
    w = 1.0 + dd[u, v]
    g = bm.Graph.from_edges(u, v, w, n_nodes=n)
    delta = 0.2
    res = bm.iterate(g, [0], x0=None, faults=Faults(noise=delta, **comm), seed=2)
    d = reference(n, list(zip(u, v, w, strict=True)), [0], False)
    fin = np.isfinite(d)
    assert res.converged and res.rounds <= res.info["round_bound"]
    lo, hi = res.info["band"]
    assert np.all(lo[fin] >= d[fin] * (1 - delta / w.min()) - 1e-12)
    # stays inside the band for a long time afterwards
    net = bm.Consensus(g, [0], faults=Faults(noise=delta, **comm), seed=2)
    net.run_until_converged()
    for _ in range(20):
        net.run(rounds=25)
        x = net.states
        assert np.all(x[fin] >= lo[fin]) and np.all(x[fin] <= hi[fin])
    err = np.abs(x[fin] - d[fin])
    assert err.max() > 0  # noise is really there
    assert np.all(err <= delta * d[fin] / w.min() + 1e-12)


def test_same_seed_same_run_bit_for_bit():
    rng = np.random.default_rng(0)
    n = 80
    pairs = np.unique(rng.integers(0, n, (300, 2)), axis=0)
    pairs = pairs[pairs[:, 0] != pairs[:, 1]]
    g = bm.Graph.from_edges(pairs[:, 0], pairs[:, 1], rng.uniform(0.5, 2.0, len(pairs)), n_nodes=n, directed=True)
    faults = Faults(max_gap=3, max_delay=2, loss=0.3, noise=0.1)

    def run(seed=11):
        net = bm.Consensus(g, [0, 1], faults=faults, seed=seed)
        net.run(rounds=150)
        return net.states

    a, b = run(), run()
    assert np.array_equal(a, b, equal_nan=True)
    assert not np.array_equal(a, run(seed=12), equal_nan=True)
    r1 = bm.iterate(g, [0, 1], x0="random", seed=4, faults=Faults(max_delay=3, loss=0.5))
    r2 = bm.iterate(g, [0, 1], x0="random", seed=4, faults=Faults(max_delay=3, loss=0.5))
    assert r1.rounds == r2.rounds and np.array_equal(r1.final, r2.final)


@pytest.mark.parametrize("kw", [
    {"max_delay": -1}, {"max_delay": 1.5}, {"loss": 1.0}, {"loss": -0.1}, {"loss": float("nan")},
    {"max_gap": 0}, {"max_gap": True}, {"noise": -0.1}, {"noise": 1.0}, {"p_active": 1.5},
    {"delay": "sometimes"},
])
def test_bad_parameters(kw):
    # refused when the Faults are built, or (noise >= w_min) by the run that sees the weights
    with pytest.raises(bm.ParameterError):
        bm.iterate(chain(4), 0, faults=Faults(**kw))
    with pytest.raises(bm.ParameterError):
        bm.Consensus(chain(4), 0, faults=Faults(**kw))
    # the old keywords name where they went
    with pytest.raises(bm.ParameterError, match=r"moved: pass faults=bm\.Faults"):
        bm.iterate(chain(4), 0, **kw)
    with pytest.raises(bm.ParameterError, match=r"moved: pass faults=bm\.Faults"):
        bm.Consensus(chain(4), 0, **kw)


def test_bad_schedule_and_old_signature():
    with pytest.raises(bm.ParameterError, match="schedule"):
        bm.iterate(chain(4), 0, schedule="event", faults=Faults(max_delay=1))
    res = bm.iterate(chain(6), 0)  # the existing call keeps working
    assert res.rounds == 6 and res.final.tolist() == [0, 1, 2, 3, 4, 5]
