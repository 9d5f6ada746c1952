"""The continuous dynamics against scipy's solve_ivp and the exact chain solution."""

import warnings

import numpy as np
import pytest
from helpers import random_pairs
from scipy.integrate import solve_ivp
from scipy.stats import poisson

import biasedmin as bm
from biasedmin import protocol
from biasedmin.options import ATOL, RTOL, SimulateOptions


def _ivp(g, leaders_mask, x0, eps, times):
    def f(_t, x):
        return protocol.rhs(g, x, leaders_mask, eps)

    sol = solve_ivp(f, (0, times[-1]), x0, method="DOP853", t_eval=times, rtol=1e-12, atol=1e-13)
    assert sol.success
    return sol.y.T


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_simulate_matches_solve_ivp(seed):
    rng = np.random.default_rng(seed)
    n = 25
    pairs = random_pairs(rng, n, 80)
    w = rng.uniform(0.2, 3.0, len(pairs))
    g = bm.Graph.from_edges(pairs[:, 0], pairs[:, 1], w, n_nodes=n)
    leaders = [0, 7]
    eps = 1e-3
    times = np.linspace(0, 0.03, 31)
    traj = bm.simulate(g, leaders, eps=eps, sample_times=times, x0="random", seed=seed)
    reach = np.isfinite(traj.final)
    mask = np.zeros(n, bool)
    mask[leaders] = True
    x0 = traj.states[0].copy()
    ref = _ivp(g, mask, np.where(reach, x0, 0.0), eps, times)
    err = np.abs(traj.states[:, reach] - ref[:, reach]).max()
    assert err < 1e-6, err


def test_chain_matches_exact_poisson_solution():
    # x_k(t) = E[min(N(t/eps), k)], N ~ Poisson  (research notes, section 4.1), default settings
    L, eps = 60, 1e-4
    g = bm.Graph.from_edges(range(L - 1), range(1, L))
    times = np.linspace(0, 50 * eps, 26)
    traj = bm.simulate(g, 0, eps=eps, sample_times=times, x0="zeros")
    k = np.arange(L)
    worst = 0.0
    for t, x in zip(times, traj.states, strict=True):
        exact = np.array([poisson.sf(np.arange(kk), t / eps).sum() for kk in k])
        worst = max(worst, float(np.abs(exact - x).max()))
    assert worst < 1e-6, worst


def test_lemmas_residual_bounds_are_monotone():
    g, dest = bm.datasets.paper_graph()
    for seed in range(5):
        traj = bm.simulate(g, dest, eps=1e-6, t_end=4e-5, seed=seed, n_samples=400)
        assert np.all(np.diff(traj.e_max) <= 1e-7), seed  # Lemma 1
        assert np.all(np.diff(traj.e_min) >= -1e-7), seed  # Lemma 2
        assert traj.e_max[0] >= 0 >= traj.e_min[0]
        assert traj.residuals[-1] < 1e-6


def test_lemmas_on_a_grid_from_high_start():
    grid = bm.GridMap(np.ones((12, 15), bool))
    traj = bm.simulate(grid, [(0, 0), (11, 14)], eps=1.0, t_end=40.0, x0="high", n_samples=200,
                       options=SimulateOptions(x0_scale=50.0))
    assert np.all(np.diff(traj.e_max) <= 1e-7)
    assert np.all(np.diff(traj.e_min) >= -1e-7)
    np.testing.assert_allclose(traj.final, bm.solve(grid, [(0, 0), (11, 14)]).distances, atol=1e-6)


def test_same_seed_bit_identical_and_different_seed_differs():
    g, dest = bm.datasets.paper_graph()
    a = bm.simulate(g, dest, eps=1e-6, t_end=1e-5, seed=11)
    b = bm.simulate(g, dest, eps=1e-6, t_end=1e-5, seed=11)
    c = bm.simulate(g, dest, eps=1e-6, t_end=1e-5, seed=12)
    assert a.states.tobytes() == b.states.tobytes()
    assert a.states.tobytes() != c.states.tobytes()


def test_fixed_step_integrators_and_clamp():
    L, eps = 20, 1.0
    g = bm.Graph.from_edges(range(L - 1), range(1, L))
    times = np.linspace(0, 30, 7)
    ref = bm.simulate(g, 0, eps=eps, sample_times=times, x0="zeros").states
    rk4 = bm.simulate(g, 0, eps=eps, sample_times=times, x0="zeros", integrator="rk4", dt=0.02).states
    assert np.abs(rk4 - ref).max() < 1e-6
    # forward Euler with dt = eps is exactly the synchronous discrete BMC
    eu = bm.simulate(g, 0, eps=eps, sample_times=np.arange(0, 6.0), x0="zeros", integrator="euler", dt=1.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", bm.ConvergenceWarning)
        sync = [bm.iterate(g, 0, x0="zeros", max_rounds=r).final for r in range(1, 6)]
    for r in range(1, 6):
        np.testing.assert_array_equal(eu.states[r], sync[r - 1])
    with pytest.warns(bm.StepSizeWarning, match="stability limit"):
        out = bm.simulate(g, 0, eps=eps, t_end=60.0, x0="zeros", integrator="euler", dt=1.5)
    assert np.all(np.isfinite(out.final)) and np.abs(out.final - np.arange(L)).max() < 1e-9


def test_unreachable_nodes_stay_inf_and_nothing_diverges():
    g = bm.Graph.from_edges([0, 2], [1, 3], [1.0, 1.0], n_nodes=4)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        traj = bm.simulate(g, 0, eps=1.0, t_end=30.0)
    assert np.isinf(traj.states[:, 2:]).all()
    assert traj.final[1] == pytest.approx(1.0, abs=1e-9)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(eps=0.0), "eps must be a finite number > 0"),
        (dict(eps=-1.0), "eps must be"),
        (dict(t_end=0.0), "t_end must be a finite number > 0"),
        (dict(t_end=float("nan")), "t_end must be"),
        (dict(sample_times=[0.0, 2.0, 1.0]), "sorted"),
        (dict(integrator="euler2"), "unknown integrator"),
        (dict(x0="ones"), "x0 must be"),
        (dict(x0=np.zeros(3)), "x0 has shape"),
        (dict(x0=np.array([0, np.nan, 0, 0, 0, 0, 0, 0, 0, 0.0])), "initial states must be finite"),
        (dict(seed=-1), "seed must be"),
        (dict(integrator="rk4", dt=-1.0), "dt must be"),
    ],
)
def test_simulate_bad_parameters(kwargs, match):
    g, dest = bm.datasets.paper_graph()
    base = dict(eps=1e-6, t_end=1e-5)
    base.update(kwargs)
    with pytest.raises(bm.ParameterError, match=match):
        bm.simulate(g, dest, **base)


def test_simulate_and_consensus_share_the_tolerances(monkeypatch):
    # one pair of DP45 tolerances for simulate and Consensus(mode="continuous"), module constants
    from biasedmin.engines.numba.engine import NumbaEngine

    g = bm.Graph.from_edges(range(11), range(1, 12), np.linspace(0.5, 2.0, 11))
    assert (SimulateOptions().rtol, SimulateOptions().atol) == (RTOL, ATOL) == (1e-9, 1e-11)
    seen = []
    real_adv, real_int = NumbaEngine.advance, NumbaEngine.integrate

    def advance(self, *args, **kw):
        seen.append(("advance", kw["rtol"], kw["atol"]))
        return real_adv(self, *args, **kw)

    def integrate(self, *args, **kw):
        seen.append(("integrate", kw["rtol"], kw["atol"]))
        return real_int(self, *args, **kw)

    monkeypatch.setattr(NumbaEngine, "advance", advance)
    monkeypatch.setattr(NumbaEngine, "integrate", integrate)
    net = bm.Consensus(g, 0, mode="continuous", eps=1.0, x0="random", seed=3, x0_scale=4.0)
    x0 = net.states
    net.run(t_end=6.0)
    net.run_until_converged()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", bm.ConvergenceWarning)
        traj = bm.simulate(g, 0, eps=1.0, sample_times=[0.0, 6.0], x0=x0)
    assert {(r, a) for _, r, a in seen} == {(RTOL, ATOL)} and {k for k, _, _ in seen} == {"advance", "integrate"}
    # the same dynamics to well within the tolerance's accuracy (the kernels' thread counts may differ)
    leaders = np.zeros(g.n_nodes, bool)
    leaders[0] = True
    ref = _ivp(g, leaders, x0, 1.0, np.array([0.0, 6.0]))[-1]
    assert 0 < np.abs(traj.final - x0).max() and np.abs(traj.final - ref).max() < 1e-6


def test_simulate_runs_the_exact_solve_once(monkeypatch):
    from biasedmin.engines.numba.engine import NumbaEngine

    calls = []
    real = NumbaEngine.reachable_states
    monkeypatch.setattr(NumbaEngine, "reachable_states", lambda self, m, lead: calls.append(1) or real(self, m, lead))
    bm.simulate(bm.GridMap(np.ones((6, 7), bool)), [(0, 0)], eps=1e-3, t_end=5e-3, n_samples=3)
    assert len(calls) == 1


def test_simulate_refuses_engines_without_the_ode_and_moved_keywords():
    g, dest = bm.datasets.paper_graph()
    # the dask engine computes equilibria only: a ParameterError with its reason, not an AttributeError
    with pytest.raises(bm.ParameterError, match="backend 'dask'"):
        bm.simulate(g, dest, eps=1e-6, t_end=1e-5, backend="dask")
    for name, value in (("rtol", 1e-6), ("atol", 1e-8), ("switch_substeps", 4), ("tol", 1e-2),
                        ("x0_scale", 2.0), ("progress", True)):
        with pytest.raises(bm.ParameterError, match=rf"{name}= moved: pass options=bm\.SimulateOptions"):
            bm.simulate(g, dest, eps=1e-6, t_end=1e-5, **{name: value})
    with pytest.raises(bm.ParameterError, match="options must be a bm.SimulateOptions"):
        bm.simulate(g, dest, eps=1e-6, t_end=1e-5, options={"rtol": 1e-6})


@pytest.mark.parametrize("kwargs, match", [
    (dict(rtol=0.0), "rtol must be a finite number > 0"),
    (dict(atol=-1.0), "atol must be"),
    (dict(tol=float("inf")), "tol must be"),
    (dict(x0_scale=0.0), "x0_scale must be"),
    (dict(switch_substeps=1), "switch_substeps must be 0"),
])
def test_simulate_options_are_checked_when_built(kwargs, match):
    with pytest.raises(bm.ParameterError, match=match):
        SimulateOptions(**kwargs)
