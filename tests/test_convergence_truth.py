"""Truthful convergence (issue 23 item 5-6): ``converged`` and ``max_error`` of ``simulate`` and ``Consensus``
judged against the exact equilibrium (an independent scipy Dijkstra here), never against the residual alone;
followers cut off from every destination; the refusals; ``seed=None``."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from _dyn_reference import grid_reference, reference

import biasedmin as bm
from biasedmin.options import SETTLE_TOL


def _rooms():
    """Two sealed rooms (4-connected): the goal's room and one no path reaches."""
    free = np.ones((7, 13), bool)
    free[:, 6] = False
    return free


def _maze_free():
    return bm.datasets.maze(21, 21, seed=2).free


def test_simulate_unfinished_run_reports_the_true_error_not_the_residual():
    free = _maze_free()
    grid = bm.GridMap(free, connectivity=8)
    d = grid_reference(free, [(1, 1)], 8)
    with pytest.warns(bm.ConvergenceWarning, match=r"max \|x_i - d_i\| = .* against the exact distances"):
        traj = bm.simulate(grid, [(1, 1)], eps=1e-3, t_end=0.03, x0="zeros", integrator="rk4")
    fin = np.isfinite(d)
    want = np.array([np.max(np.abs(s[fin] - d[fin])) for s in traj.states])
    np.testing.assert_allclose(traj.errors, want, rtol=0, atol=1e-12)
    assert traj.max_error == want[-1] > 10  # the front is far from done after 30 eps ...
    assert traj.final_residual <= 1.0 + 1e-9  # ... while the residual sits at about w
    assert not traj.converged and traj.info["max_error"] == traj.max_error


def test_simulate_settled_run_is_converged_within_tol_against_the_solve():
    free = _maze_free()
    grid = bm.GridMap(free, connectivity=8)
    d = grid_reference(free, [(1, 1)], 8)
    traj = bm.simulate(grid, [(1, 1)], eps=1e-3, integrator="dp45", seed=3)  # default t_end: long enough
    fin = np.isfinite(d)
    err = float(np.max(np.abs(traj.final[fin] - d[fin])))
    assert traj.converged and traj.max_error == pytest.approx(err, abs=1e-12)
    assert err <= SETTLE_TOL * grid.min_weight
    # a tolerance the run has not reached: the same run is not converged
    with pytest.warns(bm.ConvergenceWarning):
        strict = bm.simulate(grid, [(1, 1)], eps=1e-3, integrator="dp45", seed=3,
                             options=bm.SimulateOptions(tol=max(err, 1e-300) / 10))
    assert not strict.converged


def test_simulate_sealed_rooms_cut_off_cells_are_inf_and_left_out_of_the_error():
    free = _rooms()
    grid = bm.GridMap(free, connectivity=4)
    d = grid_reference(free, [(3, 0)], 4)
    assert np.isinf(d[:, 7:]).all()
    traj = bm.simulate(grid, [(3, 0)], eps=1e-3, seed=1)
    assert np.isinf(traj.final[:, 7:]).all()
    fin = np.isfinite(d)
    assert traj.converged and traj.max_error == pytest.approx(np.max(np.abs(traj.final[fin] - d[fin])), abs=0)


def test_seed_none_is_fresh_entropy_and_a_seed_repeats_bit_for_bit():
    g = bm.Graph.from_edges(range(6), range(1, 7))
    kw = dict(eps=1e-3, t_end=2e-3, n_samples=3)
    a, b = (bm.simulate(g, 0, seed=None, **kw) for _ in range(2))
    assert not np.array_equal(a.states[0], b.states[0])
    c, e = (bm.simulate(g, 0, seed=1, **kw) for _ in range(2))
    assert np.array_equal(c.states, e.states)
    x, y = (bm.Consensus(g, 0, x0="random", x0_scale=5.0, seed=None).states for _ in range(2))
    assert not np.array_equal(x, y)


# ---------------------------------------------------------------------------- Consensus


def test_consensus_sealed_room_cut_off_mask_and_converged_after_a_wall_goes_up():
    free = np.ones((7, 13), bool)
    net = bm.Consensus(bm.GridMap(free, connectivity=4), (3, 0))
    net.run_until_converged()
    assert net.converged and net.at_rest and not net.cut_off.any()
    net.block([(r, 6) for r in range(7)])  # seal the right room: its finite states now rise without bound
    d = grid_reference(_rooms(), [(3, 0)], 4)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        net.run_until_converged()
    cut = _rooms() & ~np.isfinite(d)
    np.testing.assert_array_equal(net.cut_off, cut)
    assert net.at_rest and not net.converged
    assert [str(w.message) for w in caught if "cut off" in str(w.message)]
    fin = np.isfinite(d)
    assert net.max_error == net.error() == float(np.max(np.abs(net.states[fin] - d[fin]))) == 0.0
    with pytest.raises(bm.ConvergenceError, match=f"{int(cut.sum())} followers are cut off"):
        net.run_until_converged(strict=True)
    net.unblock([(3, 6)])  # reconnected: converged again, exact
    net.run_until_converged()
    assert net.converged and not net.cut_off.any()
    np.testing.assert_allclose(net.states, grid_reference(net.model.free, [(3, 0)], 4))


def test_consensus_from_inf_a_sealed_room_stays_inf_and_is_converged():
    # no equilibrium there, but nothing rises either: x = inf is where those states stay
    net = bm.Consensus(bm.GridMap(_rooms(), connectivity=4), (3, 0))
    net.run_until_converged()
    assert net.converged and net.cut_off[:, 7:].all() and np.isinf(net.states[:, 7:]).all()


def test_consensus_unfinished_run_max_error_against_the_solve():
    u, v = list(range(9)), list(range(1, 10))
    g = bm.Graph.from_edges(u, v)
    d = reference(10, list(zip(u, v, [1.0] * 9, strict=True)), [0], False)
    net = bm.Consensus(g, 0, x0="zeros")
    net.run(rounds=4)  # the rising value: after 4 rounds the far end is still at 4 of 9
    assert net.max_error == float(np.max(np.abs(net.states - d))) == 5.0
    assert not net.converged
    net.run_until_converged()
    assert net.converged and net.max_error == 0.0


def test_fail_of_the_last_leader_is_refused_like_remove_destination_and_block():
    g = bm.Graph.from_edges([0, 1, 2], [1, 2, 3])
    net = bm.Consensus(g, [0, 3])
    net.fail(3)
    with pytest.raises(bm.DestinationError, match="every destination"):
        net.fail(0)
    with pytest.raises(bm.DestinationError, match="every destination"):
        net.remove_destination(0)
    grid = bm.Consensus(bm.GridMap(np.ones((3, 3), bool)), [(0, 0)])
    with pytest.raises(bm.DestinationError, match="every destination"):
        grid.fail([(0, 0)])
    with pytest.raises(bm.DestinationError, match="every destination"):
        grid.block([(0, 0)])


@pytest.mark.parametrize("cells, what", [([[1, 2, 3]], "shape (1, 3)"), ([[0, 1], [2]], "ragged"),
                                         ([1, 2, 3], "shape (3,)"), ([[1.5, 2]], "integer")])
def test_event_cells_of_the_wrong_shape_name_the_expected_shape(cells, what):
    net = bm.Consensus(bm.GridMap(np.ones((4, 4), bool)), [(0, 0)])
    with pytest.raises(bm.ParameterError, match="block: cells must be") as info:
        net.apply("block", cells=cells)
    assert what in str(info.value) and ("(n, 2)" in str(info.value) or what == "integer")
    net.apply("block", cells=[3, 3])  # one pair is fine
    assert not net.model.free[3, 3]


def test_run_script_labels_a_disconnection():
    free = np.ones((5, 9), bool)
    free[:, 4] = False
    free[2, 4] = True  # a door
    net = bm.Consensus(bm.GridMap(free, connectivity=4), (2, 0))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", bm.ConvergenceWarning)
        recs = bm.consensus.run_script(net, [{"round": 30, "action": "block", "cells": [[2, 4]]},
                                             {"round": 60, "action": "unblock", "cells": [[2, 4]]}])
    assert recs[0]["cut_off"] == 20 and recs[1]["cut_off"] == 0
    assert net.converged
