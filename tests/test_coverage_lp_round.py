"""LP rounding (issue 18, :mod:`biasedmin.coverage.lp_round`): the merged walk is complete and legal on small
maps (checked against scipy's flood fill of the reachable set, not the module's own check), its T is
``coverage_metrics``' and at least the LP bound; merges of given pieces worked out by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import ndimage

import biasedmin as bm
from biasedmin.coverage import lp_round as LR
from biasedmin.coverage import planner
from biasedmin.coverage.lp_bound import _columns, _neighbours, lp_time_bound
from biasedmin.coverage.lp_round import lp_round_walk, merge_pieces


def _reach(free: np.ndarray, start) -> np.ndarray:
    lab, _ = ndimage.label(free, structure=[[0, 1, 0], [1, 1, 1], [0, 1, 0]])
    return lab == lab[tuple(start)]


def _small_maps():
    rng = np.random.default_rng(18)
    out = [("room grid", bm.datasets.room_grid(2, 3, room=4, seed=1).free, None),
           ("floor plan", bm.datasets.floor_plan(16, 20, seed=2, min_room=5, door=2).free, None),
           ("ring", np.pad(np.zeros((2, 4), bool), 1, constant_values=True), (0, 0))]
    for k in range(3):
        f = rng.random((7, 9)) > 0.2
        out.append((f"random {k}", f, None))
    return out


@pytest.mark.parametrize("name, free, start", _small_maps(), ids=[m[0] for m in _small_maps()])
def test_walk_complete_legal_and_priced(name, free, start):
    start = start or tuple(int(v) for v in np.argwhere(free)[0])
    grid = bm.GridMap(free, resolution=0.3)
    w = lp_round_walk(grid, start, polish=name == "floor plan")
    p = np.asarray(w.path)
    assert tuple(p[0]) == start
    assert np.all(np.abs(np.diff(p, axis=0)).sum(axis=1) == 1), "a move that is not one 4-step"
    assert free[p[:, 0], p[:, 1]].all(), "a cell on an obstacle"
    seen = np.zeros_like(free)
    seen[p[:, 0], p[:, 1]] = True
    assert np.array_equal(seen, _reach(free, start)), "coverage incomplete"
    m = bm.coverage_metrics(grid, p)
    assert w.t == pytest.approx(m["time_s"], rel=1e-12)
    assert w.t >= lp_time_bound(grid, start).t_lb - 1e-9
    assert w.t <= w.t_merged + 1e-9


def test_ring_is_walked_once():
    free = np.pad(np.zeros((2, 4), bool), 1, constant_values=True)  # a 4 x 6 ring of 16 cells
    w = lp_round_walk(bm.GridMap(free, resolution=0.3), (0, 0))
    assert len(w.path) == 16 and len({tuple(c) for c in w.path.tolist()}) == 16


def _grid_nb(rows: int, cols: int):
    _, nb = _neighbours(np.ones((rows, cols), bool))
    rc = np.array([(r, c) for r in range(rows) for c in range(cols)])
    return nb, rc


def test_merge_two_squares_by_exchange():
    """Two 2 x 2 cycles side by side (R order 0 1 2 3 / 4 5 6 7): the exchange of the moves 1 -> 5 and 6 -> 2
    (antiparallel, one unit apart) gives the 2 x 4 ring: no move added, the four turns at 1, 5, 2, 6 gone."""
    nb, rc = _grid_nb(2, 4)
    walk, ex, det = merge_pieces([[0, 1, 5, 4], [2, 3, 7, 6]], [True, True], nb, rc, 1.0, 3.0)
    assert (ex, det) == (1, 0)
    assert walk == [0, 1, 2, 3, 7, 6, 5, 4]


def test_merge_reverses_a_parallel_cycle():
    """The right square walked the other way (2 -> 6 beside 1 -> 5, parallel): it is reversed first."""
    nb, rc = _grid_nb(2, 4)
    walk, ex, _ = merge_pieces([[0, 1, 5, 4], [2, 6, 7, 3]], [True, True], nb, rc, 1.0, 3.0)
    assert ex == 1 and walk == [0, 1, 2, 3, 7, 6, 5, 4]


def test_merge_open_walk_and_cycle_and_link():
    """A 3 x 3 grid (0 1 2 / 3 4 5 / 6 7 8): the open walk 0 -> 1 -> 2 and the cycle 4 5 8 7; the cheapest join
    is the exchange of 1 -> 2 with the cycle's 4 -> 5 (parallel: the cycle is walked reversed; no move added);
    then the open walks 0 -> 1 -> 2 and 6 -> 3, linked from the end by the cheapest transit."""
    nb, rc = _grid_nb(3, 3)
    walk, ex, det = merge_pieces([[0, 1, 2], [4, 5, 8, 7]], [False, True], nb, rc, 1.0, 3.0)
    assert (ex, det) == (1, 0) and walk == [0, 1, 4, 7, 8, 5, 2]
    walk, ex, det = merge_pieces([[0, 1, 2], [6, 3]], [False, False], nb, rc, 1.0, 3.0)
    # from the end 2: to 3 (the guest reversed) 3 moves and 3 quarter turns either way round (2 5 4 3 or 2 1 0 3),
    # to 6 4 moves and 3 quarter turns: the link goes to 3, then 6
    assert (ex, det) == (0, 1) and walk[:3] == [0, 1, 2] and walk[-2:] == [3, 6] and len(walk) == 7
    assert walk[3:5] in ([5, 4], [1, 0])
    assert np.all(np.abs(np.diff(rc[walk], axis=0)).sum(axis=1) == 1)


def test_bad_input():
    grid = bm.GridMap(np.ones((3, 3), bool), resolution=0.3)
    with pytest.raises(bm.errors.DestinationError):
        lp_round_walk(grid, (5, 5))
    with pytest.raises(bm.errors.ParameterError):
        lp_round_walk(grid, (0, 0), speed=-1.0)
    assert math.isfinite(lp_round_walk(grid, (1, 1)).t)
    for kw in ({"nodes": 0}, {"nodes": 2.5}, {"nodes": True}, {"grow": -1}, {"grow": 1.5}, {"end_cost": -1.0}):
        with pytest.raises(bm.errors.ParameterError, match=next(iter(kw))):
            lp_round_walk(grid, (0, 0), **kw)


def test_no_integer_cover_within_the_nodes_is_a_convergence_error(monkeypatch):
    # a solver's budget, not bad input: the room grid's LP is fractional; HiGHS made to find nothing at any price of
    # the ends (the child process is forked after the patch, so it solves with it too)
    grid = bm.datasets.room_grid(3, 4, 5, seed=2)
    start = tuple(int(v) for v in np.argwhere(grid.free)[0])
    calls = []

    def nothing(c, a, rlo, rhi, x, cols, nodes, start):
        calls.append(nodes)
        return None, "Reached node limit"

    monkeypatch.setattr(LR, "_sub_mip", nothing)
    monkeypatch.setenv("BIASEDMIN_NO_FORK", "1")  # in-process: the calls are seen here
    with pytest.raises(bm.ConvergenceError, match="no integer cover .* within nodes = 7"):
        lp_round_walk(grid, start, nodes=7)
    assert calls == [7, 7, 7]  # the ends at their price, a quarter of it, free


def test_same_walk_in_a_child_and_in_process(monkeypatch):
    # the integer step's limits are counts, not the clock: the walk does not depend on where (or how fast) it runs
    grid = bm.datasets.floor_plan(16, 20, seed=2, min_room=5, door=2)
    start = tuple(int(v) for v in np.argwhere(grid.free)[0])
    a = lp_round_walk(grid, start)
    monkeypatch.setenv("BIASEDMIN_NO_FORK", "1")
    b = lp_round_walk(grid, start)
    assert np.array_equal(a.path, b.path) and a.milp_status == b.milp_status


def test_integer_cover_is_a_point_of_the_program():
    # independent of integer_cover's own check: every cell covered, each edge's uses equal at its two cells, an
    # end at the start, the ends even and at least 2, integral and >= 0
    free = bm.datasets.room_grid(2, 3, room=4, seed=1).free
    start = tuple(int(v) for v in np.argwhere(free)[0])
    flat, nb = _neighbours(_reach(free, start))
    s = int(np.searchsorted(flat, start[0] * free.shape[1] + start[1]))
    _, x, _ = LR.integer_cover(nb, s, 1.0, 3.0)
    cell, d1, d2, _ = _columns(nb)
    assert np.array_equal(x, np.round(x)) and (x >= 0).all()
    assert (np.bincount(cell, x, minlength=nb.shape[0]) >= 1).all()
    uses = np.zeros(nb.shape)
    np.add.at(uses, (cell, d1), x)
    np.add.at(uses, (cell[d2 >= 0], d2[d2 >= 0]), x[d2 >= 0])
    for c in range(nb.shape[0]):
        for d in range(4):
            if nb[c, d] >= 0:
                assert uses[c, d] == uses[nb[c, d], (d + 2) % 4]
    ends = x[d2 < 0]
    assert ends.sum() >= 2 and ends.sum() % 2 == 0 and x[(d2 < 0) & (cell == s)].sum() >= 1


def test_planner_candidate_kept_only_with_least_time(monkeypatch):
    # CoverageConfig.lp_round: one more candidate; the plan kept has the least T of all (revisits break ties), is
    # complete and legal (scipy's flood fill), and lp_round=0 computes no such candidate and the same plan as before.
    # This small floor plan is below the open share LP rounding runs on (ROUND_OPEN): no candidate by default. With
    # the gate open LP rounding runs (last, arena20) and loses to the passes' plan, which is then the plan without it
    grid = bm.datasets.floor_plan(16, 20, seed=2, min_room=5, door=2)
    start = tuple(int(v) for v in np.argwhere(grid.free)[0])
    off = bm.cover(grid, start, lp_round=0)
    assert "LP rounding" not in bm.cover(grid, start, lp_round=10_000).metrics["candidates"]
    monkeypatch.setattr(planner, "ROUND_OPEN", 0.0)
    on = bm.cover(grid, start, lp_round=10_000)
    assert "LP rounding" not in off.metrics["candidates"] and "LP rounding" in on.metrics["candidates"]
    assert on.metrics["planner"] != "LP rounding" and np.array_equal(on.path_array, off.path_array)
    p = on.path_array
    assert np.all(np.abs(np.diff(p, axis=0)).sum(axis=1) == 1)
    seen = np.zeros_like(grid.free)
    seen[p[:, 0], p[:, 1]] = True
    assert np.array_equal(seen, _reach(grid.free, start))
    t = on.metrics["time_s"]
    assert t == pytest.approx(on.metrics["candidates"][on.metrics["planner"]], rel=1e-12)
    assert t <= min(on.metrics["candidates"].values()) * (1 + 1e-9)
    assert np.array_equal(bm.cover(grid, start, lp_round=0).path_array, off.path_array)
    w = lp_round_walk(grid, start, polish=True)
    assert on.metrics["candidates"]["LP rounding"] == pytest.approx(w.t, rel=1e-12)  # the polished walk's T


def test_same_walk_after_a_parallel_highs_solve_in_this_process(monkeypatch):
    # HiGHS's task scheduler is global: a parallel dual simplex (PAMI, as lp_axes' highspy LPs may start) left it
    # at 2+ threads, and the one-thread integer step then refused to run ("Not Set": no integer cover found);
    # the walk must be the one of a fresh process, in-process and in the child
    from biasedmin.coverage import _lp_solve
    from biasedmin.coverage import lp_bound as LB

    grid = bm.datasets.floor_plan(16, 20, seed=2, min_room=5, door=2)
    start = tuple(int(v) for v in np.argwhere(grid.free)[0])
    want = lp_round_walk(grid, start)
    comp = LB._component(np.asarray(grid.free, dtype=bool), start)
    flat, nb = LB._neighbours(comp)
    prog = LB._program(nb, int(np.searchsorted(flat, start[0] * grid.shape[1] + start[1])), 1.0, 3.02, None)[:5]
    import highspy

    for env in (None, "1"):
        highspy.Highs.resetGlobalScheduler(True)  # whatever ran before: the next solve starts it with 2 threads
        assert _lp_solve._highs(*prog, {"solver": "simplex", "simplex_strategy": 3, "threads": 2}).status == 0
        if env:
            monkeypatch.setenv("BIASEDMIN_NO_FORK", env)
        got = lp_round_walk(grid, start)
        assert np.array_equal(got.path, want.path) and got.milp_status == want.milp_status
