"""The grid-specialised ODE kernels against solve_ivp and the exact chain solution."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.stats import poisson

import biasedmin as bm
from biasedmin.engines import get_engine


def _numpy_rhs(grid: bm.GridMap, leaders: np.ndarray, act: np.ndarray):
    """Independent vectorised right-hand side dx/ds = min_j (x_j + w_ij) - x_i on the evolving cells."""
    from biasedmin.grid import DIRECTIONS

    n = grid.shape[0] * grid.shape[1]
    offs = DIRECTIONS[:, 0] * grid.shape[1] + DIRECTIONS[:, 1]
    legal = ((grid.moves.ravel()[act][:, None] >> np.arange(8)) & 1).astype(bool)
    nbr = np.where(legal, act[:, None] + offs[None, :], n)
    cost = np.where(legal, grid.step_costs[None, :], np.inf)
    full = np.full(n + 1, np.inf)
    full[:n][leaders] = 0.0

    def rhs(_t, y):
        full[act] = y
        return np.min(full[nbr] + cost, axis=1) - y

    return rhs


@pytest.mark.parametrize("integrator", ["dp45", "rk4"])
def test_grid_simulate_matches_solve_ivp(integrator):
    free = np.random.default_rng(4).random((14, 17)) > 0.2
    grid = bm.GridMap(free)
    dest = [tuple(np.argwhere(free)[0]), tuple(np.argwhere(free)[-1])]
    eps = 1e-3
    times = np.linspace(0, 0.03, 7)
    traj = bm.simulate(grid, dest, eps=eps, sample_times=times, seed=2, integrator=integrator, dt=eps / 40)
    leaders = traj.leaders.ravel()
    x0 = traj.states[0].ravel()
    act = np.flatnonzero(np.isfinite(x0) & ~leaders)
    ref = solve_ivp(_numpy_rhs(grid, leaders, act), (0, times[-1] / eps), x0[act], method="DOP853",
                    t_eval=times / eps, rtol=1e-12, atol=1e-12)
    got = traj.states.reshape(len(times), -1)[:, act].T
    # kinks (argmin switches) limit explicit RK accuracy: about 3e-6 at rtol=1e-8 here, generic kernel alike
    assert np.abs(got - ref.y).max() < (1e-5 if integrator == "dp45" else 5e-5)


def test_rms_norm_option_is_accurate_on_grids_and_graphs():
    free = np.ones((12, 12), bool)
    grid = bm.GridMap(free)
    eng = get_engine("numba")
    leaders = np.zeros(144, bool)
    leaders[0] = True
    x0 = np.random.default_rng(1).random(144) * 20
    s = np.array([0.0, 5.0, 30.0])
    a = eng.integrate(grid, leaders, x0=x0, s_samples=s, rtol=1e-8, atol=1e-10, norm="rms")
    b = eng.integrate(grid, leaders, x0=x0, s_samples=s, rtol=1e-11, atol=1e-12)
    assert max(np.abs(p - q).max() for p, q in zip(a.states, b.states, strict=True)) < 1e-4
    # the same cells as a CSR graph: the CSR kernel, same norm, same answer
    c = eng.integrate(grid.graph(), leaders, x0=x0, s_samples=s, rtol=1e-8, atol=1e-10, norm="rms")
    assert max(np.abs(p - q).max() for p, q in zip(c.states, b.states, strict=True)) < 1e-4
    with pytest.raises(bm.BiasedMinError):
        eng.integrate(grid, leaders, x0=x0, s_samples=s, norm="l1")


@pytest.mark.parametrize("as_grid", [True, False])
def test_chain_matches_poisson_solution(as_grid):
    # a unit chain from x(0) = 0: x_k(t) = E[min(N(t/eps), k)], N a Poisson process (exact solution)
    k_max = 40
    if as_grid:
        model = bm.GridMap(np.ones((1, k_max + 1), bool), connectivity=4)
        dest = [(0, 0)]
    else:
        model = bm.Graph.from_edges(np.arange(k_max), np.arange(1, k_max + 1), np.ones(k_max))
        dest = 0
    eps = 1e-4
    times = np.linspace(0, 6e-3, 13)
    traj = bm.simulate(model, dest, eps=eps, sample_times=times, x0="zeros")
    k = np.arange(k_max + 1)
    for t, state in zip(times, traj.states.reshape(len(times), -1), strict=True):
        lam = t / eps
        exact = np.array([np.sum(np.minimum(np.arange(kk + 1), kk) * poisson.pmf(np.arange(kk + 1), lam))
                          + kk * poisson.sf(kk, lam) for kk in k])
        assert np.abs(state - exact).max() <= 1e-6


def test_settled_tiles_wake_when_a_disturbance_reaches_them():
    # equilibrium everywhere except a lowered patch far from the leader (false sources): the tiles near the
    # leader settle at once, the others settle and must wake as the false wave spreads from the patch, exactly
    # as in an integration that skips nothing
    rng = np.random.default_rng(11)
    free = rng.random((32, 130)) > 0.12
    free[16, :] = True
    grid = bm.GridMap(free)
    eng = get_engine("numba")
    leaders = np.zeros(free.size, bool)
    leaders[16 * 130 + 2] = True
    d = bm.solve(grid, (16, 2)).distances.ravel()
    x0 = d.copy()
    patch = np.zeros((32, 130), bool)
    patch[12:21, 105:115] = True
    low = (patch & free).ravel() & np.isfinite(d)
    x0[low] *= 0.3
    s = np.array([0.0, 3.0, 10.0, 30.0, 60.0])
    tiled = eng.integrate(grid, leaders, x0=x0, s_samples=s, rtol=1e-10, atol=1e-12)
    full = eng.integrate(grid, leaders, x0=x0, s_samples=s, rtol=1e-10, atol=1e-12, quiet=-1.0)
    assert tiled.info["tile_fraction"] < 0.8  # a good part of the tile-steps was skipped
    assert full.info["tile_fraction"] == 1.0
    act = np.flatnonzero(np.isfinite(d) & ~leaders)
    a = np.stack([st[act] for st in tiled.states])
    b = np.stack([st[act] for st in full.states])
    assert np.abs(a - b).max() < 1e-8  # skipping settled tiles changes nothing beyond the tolerance
    # (the integration itself is checked against solve_ivp above; this test is about the skipping)
    # the disturbance did travel: by s = 30 cells well outside the patch have moved
    moved = np.zeros(d.size)
    moved[act] = np.abs(tiled.states[3][act] - d[act])
    assert (moved.reshape(32, 130)[:, :95] > 1e-3).any()


def test_switch_correction_is_more_accurate_at_the_same_tolerance():
    # a small maze-like map: many argmin switches as the wave meets the random start
    free = np.random.default_rng(7).random((24, 31)) > 0.25
    grid = bm.GridMap(free)
    cells = np.argwhere(free)
    leaders = np.zeros(free.size, bool)
    leaders[np.ravel_multi_index(cells[[0, -1]].T, free.shape)] = True
    eng = get_engine("numba")
    exact = eng.reachable_states(grid, leaders)
    act = np.flatnonzero(np.isfinite(exact) & ~leaders)
    x0 = np.where(np.isfinite(exact), np.random.default_rng(3).random(free.size) * exact[act].max(), np.inf)
    s = np.linspace(0, 60, 7)
    # the reference (DOP853 at 1e-13 on a non-smooth right-hand side) is most of this test's time: computed
    # once for both error norms (they were two parametrisations, each computing the same reference)
    ref = solve_ivp(_numpy_rhs(grid, leaders, act), (0, s[-1]), x0[act], method="DOP853", t_eval=s, rtol=1e-13,
                    atol=1e-13).y.T

    def err(norm, **kw):
        r = eng.integrate(grid, leaders, x0=x0, s_samples=s, rtol=1e-6, atol=1e-8, norm=norm, **kw)
        return np.abs(np.stack([q[act] for q in r.states]) - ref).max(), r

    for norm in ("rms", "max"):
        plain, _ = err(norm)
        fixed, r = err(norm, switch_substeps=8)
        assert r.info["switch_steps"] > 0 and r.info["switch_cells"] > 0, norm
        assert fixed < plain / 3, (norm, plain, fixed)
        assert fixed < 1e-3, norm


def test_switch_correction_options_are_checked():
    grid = bm.GridMap(np.ones((4, 5), bool))
    eng = get_engine("numba")
    leaders = np.zeros(20, bool)
    leaders[0] = True
    x0 = np.zeros(20)
    for bad in (-1, 1, 65, 2.5, True):
        with pytest.raises(bm.ParameterError, match="switch_substeps"):
            eng.integrate(grid, leaders, x0=x0, s_samples=np.array([0.0, 1.0]), switch_substeps=bad)
    with pytest.raises(bm.ParameterError, match="on grids without costs only"):
        eng.integrate(grid.graph(), leaders, x0=x0, s_samples=np.array([0.0, 1.0]), switch_substeps=4)


def test_switch_correction_is_deterministic_across_threads():
    # clusters of re-integrated cells run in parallel; a boundary cell shared by two clusters once made the
    # result depend on thread timing
    free = np.random.default_rng(5).random((40, 53)) > 0.3
    grid = bm.GridMap(free)
    leaders = np.zeros(free.size, bool)
    leaders[np.flatnonzero(free.ravel())[[0, 50, 300]]] = True
    x0 = np.random.default_rng(1).random(free.size) * 50
    s = np.linspace(0, 40, 5)
    runs = [get_engine("numba", threads=t).integrate(grid, leaders, x0=x0, s_samples=s, rtol=1e-7, atol=1e-9,
                                                     norm="rms", switch_substeps=4) for t in (2, 2, 1)]
    for r in runs[1:]:
        assert r.steps == runs[0].steps and r.info["switch_cells"] == runs[0].info["switch_cells"]
        for p, q in zip(r.states, runs[0].states, strict=True):
            np.testing.assert_array_equal(p, q)


@pytest.mark.parametrize("connectivity,corner_cutting", [(8, False), (8, True), (4, False)])
def test_rule_kernels_are_bit_identical_to_masked_ones(monkeypatch, connectivity, corner_cutting):
    # plain grids read the move rule off the inf states (engines/numba/grid_ode.move_rule); forcing the masked
    # code must give the same bits, for DP45, RK4 and the switch correction
    from biasedmin.engines.numba import grid_ode

    free = np.random.default_rng(5).random((30, 41)) > 0.3
    grid = bm.GridMap(free, connectivity=connectivity, corner_cutting=corner_cutting)
    leaders = np.zeros(free.size, bool)
    leaders[np.flatnonzero(free.ravel())[[0, 40, 200]]] = True
    x0 = np.random.default_rng(1).random(free.size) * 40
    s = np.linspace(0, 30, 4)
    eng = get_engine("numba")
    act = np.flatnonzero(np.isfinite(eng.reachable_states(grid, leaders)) & ~leaders)
    assert grid_ode.move_rule(grid.free, grid.moves, act, connectivity, corner_cutting) > 0

    def runs():
        return [eng.integrate(grid, leaders, x0=x0, s_samples=s, rtol=1e-7, atol=1e-9, norm="rms"),
                eng.integrate(grid, leaders, x0=x0, s_samples=s, integrator="rk4", ds=0.1),
                eng.integrate(grid, leaders, x0=x0, s_samples=s, rtol=1e-7, atol=1e-9, switch_substeps=4)]

    fast = runs()
    monkeypatch.setattr(grid_ode, "move_rule", lambda *a, **k: 0)
    masked = runs()
    for a, b in zip(fast, masked, strict=True):
        for p, q in zip(a.states, b.states, strict=True):
            np.testing.assert_array_equal(p, q)


@pytest.mark.parametrize("order", [1, 4])
def test_banded_fixed_steps_are_bit_identical_for_any_band_count(order):
    # each band computes the rows its later stages read next to its edges itself (both neighbours write the
    # same bits there), so the split must not change a single bit
    from biasedmin.engines.numba import grid_ode
    from biasedmin.engines.numba.engine import _Padded

    free = np.random.default_rng(2).random((45, 38)) > 0.25
    grid = bm.GridMap(free)
    leaders = np.zeros(free.size, bool)
    leaders[np.flatnonzero(free.ravel())[[0, 77]]] = True
    eng = get_engine("numba")
    exact = eng.reachable_states(grid, leaders)
    act = np.flatnonzero(np.isfinite(exact) & ~leaders)
    x0 = np.where(np.isfinite(exact), np.random.default_rng(4).random(free.size) * 30, np.inf)
    x0[leaders] = 0.0
    outs = []
    for bands in (1, 2, 3, 7):
        pad = _Padded(grid, act, x0.copy(), 1e-3, 8)
        grid_ode.tiled_fixed(pad.xp, pad.mv, 45, 38, pad.c1, pad.c2, 60, 0.1, order, pad.rule, bands)
        outs.append(pad.xp.copy())
    for o in outs[1:]:
        np.testing.assert_array_equal(o, outs[0])
    # and it is the textbook method: the same 60 steps written out in numpy on an independent right-hand side
    rhs = _numpy_rhs(grid, leaders, act)
    y = x0[act].copy()
    for _ in range(60):
        if order == 1:
            y = y + 0.1 * rhs(0, y)
        else:
            k1 = rhs(0, y)
            k2 = rhs(0, y + 0.05 * k1)
            k3 = rhs(0, y + 0.05 * k2)
            k4 = rhs(0, y + 0.1 * k3)
            y = y + 0.1 / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    got = outs[0].reshape(47, 40)[1:-1, 1:-1].ravel()[act]
    assert np.abs(got - y).max() < 1e-9
