"""The coverage LPs by HiGHS through ``highspy`` (coverage/_lp_solve.py ``solve_highs``, issue 18): the optimum
against scipy's ``linprog`` (objective, feasibility checked on the matrices), the lane axes of
:func:`biasedmin.coverage.lp_axes.lp_axes` against those from linprog (whole map and windows), the answer from
the child process equal to the in-process one, and bad options or solvers refused before any work."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
import scipy.sparse as sp
from scipy.optimize import linprog

import biasedmin as bm
from biasedmin.coverage import _lp_solve, lp_axes, lp_bound
from biasedmin.coverage.metrics import PlanTime


def _start(grid: bm.GridMap) -> tuple[int, int]:
    return tuple(int(v) for v in np.argwhere(grid.free)[0])


_MAPS = [bm.GridMap(np.ones((4, 7), bool), resolution=0.3), bm.datasets.room_grid(3, 4, 5, seed=2),
         bm.datasets.floor_plan(30, 40, seed=3, min_room=6, door=2)]


def _program(grid: bm.GridMap) -> tuple:
    """lp_axes' LP (lp_bound's program) of ``grid`` from its first free cell: (c, A_ub, b_ub, A_eq, b_eq)."""
    start = _start(grid)
    comp = lp_bound._component(np.asarray(grid.free, dtype=bool), start)
    flat, nb = lp_bound._neighbours(comp)
    s = int(np.searchsorted(flat, start[0] * grid.shape[1] + start[1]))
    return lp_bound._program(nb, s, grid.resolution / 0.3, (math.pi / 2) / 0.52, None)[:5]


def _reach(grid: bm.GridMap) -> tuple[np.ndarray, int, PlanTime]:
    start = _start(grid)
    reach = lp_bound._component(np.asarray(grid.free, dtype=bool), start)
    return reach, start[0] * grid.shape[1] + start[1], PlanTime(grid.shape[1], 0.3, 0.3, 0.52)


@pytest.mark.parametrize("grid", _MAPS, ids=["rectangle", "room grid", "floor plan"])
def test_optimum_equals_linprogs_and_is_feasible(grid):
    c, a_ub, b_ub, a_eq, b_eq = _program(grid)
    ref = linprog(c, A_ub=a_ub, b_ub=b_ub, A_eq=a_eq, b_eq=b_eq, bounds=(0, None), method="highs")
    assert ref.status == 0
    for options in (None, {"solver": "ipm"}):  # the dual simplex (default) and the IPM with crossover
        res = _lp_solve.solve_highs(c, a_ub, b_ub, a_eq, b_eq, options)
        assert res.status == 0 and res.success
        assert res.fun == pytest.approx(ref.fun, rel=1e-9)
        x = res.x
        assert x.shape == c.shape and (x >= -1e-9).all()
        assert (a_ub @ x <= b_ub + 1e-9).all()
        np.testing.assert_allclose(a_eq @ x, b_eq, atol=1e-9)
        assert float(c @ x) == pytest.approx(res.fun, rel=1e-12)


def test_infeasible_and_tiny_programs():
    # x >= 0 and x <= -1: infeasible, no point
    res = _lp_solve.solve_highs(np.ones(1), sp.csr_matrix([[1.0]]), np.array([-1.0]), sp.csr_matrix((0, 1)),
                                np.zeros(0))
    assert res.status == 2 and not res.success and res.x is None
    # min x0 + x1 with x0 + x1 == 1, x0 <= 0.25: x1 takes the rest
    res = _lp_solve.solve_highs(np.array([1.0, 1.0]), sp.csr_matrix([[1.0, 0.0]]), np.array([0.25]),
                                sp.csr_matrix([[1.0, 1.0]]), np.array([1.0]))
    assert res.status == 0 and res.fun == pytest.approx(1.0)


def test_child_answer_equals_in_process():
    # the floor plan's LP has more than SMALL_VARS variables: solved in a forked child where fork is available
    c, a_ub, b_ub, a_eq, b_eq = _program(_MAPS[2])
    assert c.size > _lp_solve.SMALL_VARS
    child = _lp_solve.solve_highs(c, a_ub, b_ub, a_eq, b_eq)
    here = _lp_solve._highs(c, a_ub, b_ub, a_eq, b_eq, _lp_solve.highs_options(None))
    assert np.array_equal(child.x, here.x) and child.fun == here.fun and child.nit == here.nit


def _highs_lp_reference(c, a_ub, b_ub, a_eq, b_eq) -> tuple:
    """The same LP passed to HiGHS as a ``highspy.HighsLp`` (session 17's way, field by field), solved with
    :data:`._lp_solve.HIGHS_DS`: (x, simplex iterations)."""
    import highspy

    a = sp.vstack([a_ub, a_eq], format="csc")
    n, m = c.size, a.shape[0]
    lp = highspy.HighsLp()
    lp.num_col_, lp.num_row_ = n, m
    lp.col_cost_, lp.col_lower_, lp.col_upper_ = c, np.zeros(n), np.full(n, highspy.kHighsInf)
    lp.row_lower_ = np.concatenate([np.full(b_ub.size, -highspy.kHighsInf), b_eq])
    lp.row_upper_ = np.concatenate([b_ub, b_eq])
    lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
    lp.a_matrix_.num_col_, lp.a_matrix_.num_row_ = n, m
    lp.a_matrix_.start_, lp.a_matrix_.index_, lp.a_matrix_.value_ = a.indptr, a.indices, a.data
    h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    for key, val in _lp_solve.HIGHS_DS.items():
        h.setOptionValue(key, val)
    h.passModel(lp)
    h.run()
    return np.asarray(h.getSolution().col_value), int(h.getInfo().simplex_iteration_count)


@pytest.mark.parametrize("grid", _MAPS, ids=["rectangle", "room grid", "floor plan"])
def test_array_model_equals_a_highs_lp(grid):
    # _highs passes the model by passModel's array overload (session 18, cheaper): the same model as a HighsLp
    # field by field, so the same simplex iterations and the same optimum bit for bit (the windows' axes, and so
    # the big maps' plans, do not move)
    c, a_ub, b_ub, a_eq, b_eq = _program(grid)
    res = _lp_solve._highs(c, a_ub, b_ub, a_eq, b_eq, _lp_solve.highs_options(None))
    x, nit = _highs_lp_reference(c, a_ub, b_ub, a_eq, b_eq)
    assert res.status == 0 and nit > 0
    assert np.array_equal(res.x, x) and res.nit == nit


@pytest.mark.parametrize("grid", _MAPS, ids=["rectangle", "room grid", "floor plan"])
def test_axes_equal_linprogs(grid, monkeypatch):
    # the whole map's axes: the same as from linprog's default (session 16's solver) on these maps, so the
    # planner's paths stay (tests/test_coverage_lp_axes.py hashes them); another HiGHS may differ in both
    reach, s, obj = _reach(grid)
    now = lp_axes.lp_axes(reach, s, obj)
    monkeypatch.setattr(lp_axes, "WHOLE_SOLVER", ("highs", None))
    assert np.array_equal(now, lp_axes.lp_axes(reach, s, obj))
    assert (now[reach] >= 0).mean() > 0.3  # the optimum decides most cells: the comparison is not empty


def test_window_axes_equal_linprogs(monkeypatch):
    # 6 tiles of 16 x 16 grown by 4 cells, solved in one child: the axes of linprog's dual simplex per tile
    grid = _MAPS[2]
    reach, s, obj = _reach(grid)
    now = lp_axes.lp_axes(reach, s, obj, window=(16, 4))
    monkeypatch.setattr(lp_axes, "WINDOW_SOLVER", ("highs-ds", {"presolve": False}))
    assert np.array_equal(now, lp_axes.lp_axes(reach, s, obj, window=(16, 4)))
    assert (now[reach] >= 0).mean() > 0.3


@pytest.mark.parametrize("options,match", [({"simplex_strategy": 99}, "simplex_strategy=99"),
                                           ({"no_such_option": 1}, "no_such_option"),
                                           ({"presolve": "sometimes"}, "presolve"),
                                           ({"output_flag": True}, "output_flag"),
                                           ({"solver": None}, "solver"),
                                           ([("solver", "ipm")], "dict")])
def test_bad_options_are_refused_before_work(options, match):
    with pytest.raises(bm.ParameterError, match=match):
        _lp_solve.highs_options(options)
    c, a_ub, b_ub, a_eq, b_eq = _program(_MAPS[0])
    with pytest.raises(bm.ParameterError, match=match):
        _lp_solve.solve_highs(c, a_ub, b_ub, a_eq, b_eq, options)


@pytest.mark.parametrize("solver", [("simplex", None), ("highspy", {"simplex_strategy": -3}), ("highs",),
                                    ["highspy", None], ("highs-ds", "presolve")])
def test_bad_solver_constant_is_refused(solver, monkeypatch):
    reach, s, obj = _reach(_MAPS[1])
    monkeypatch.setattr(lp_axes, "WHOLE_SOLVER", solver)
    with pytest.raises(bm.ParameterError):
        lp_axes.lp_axes(reach, s, obj)
    monkeypatch.setattr(lp_axes, "WHOLE_SOLVER", ("highspy", None))
    monkeypatch.setattr(lp_axes, "WINDOW_SOLVER", solver)
    with pytest.raises(bm.ParameterError):
        lp_axes.lp_axes(reach, s, obj, window=(8, 2))


_AFTER_THREADS = """
import numpy as np, biasedmin as bm
from biasedmin.coverage import _lp_solve, lp_bound
grid = bm.datasets.floor_plan(30, 40, seed=3, min_room=6, door=2)
start = tuple(int(v) for v in np.argwhere(grid.free)[0])
comp = lp_bound._component(np.asarray(grid.free, dtype=bool), start)
flat, nb = lp_bound._neighbours(comp)
prog = lp_bound._program(nb, int(np.searchsorted(flat, start[0] * grid.shape[1] + start[1])), 1.0, 3.02, None)[:5]
here = _lp_solve._highs(*prog, {"solver": "simplex", "simplex_strategy": 3})  # HiGHS's threads start here
assert here.status == 0
child = _lp_solve.solve_highs(*prog)  # forked after them: the child has none of the parent's threads
assert _lp_solve.forks() and child.status == 0 and abs(child.fun - here.fun) <= 1e-9 * abs(here.fun)
print("ok")
"""


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the LP child process is Linux only")
def test_child_solves_after_the_parent_ran_highs_threads():
    # the fork hazard (coverage/_lp_solve.py's docstring): highspy's task scheduler started in the parent by a
    # parallel dual simplex (PAMI), then a solve in a forked child; run in a fresh process, a hang times out
    out = subprocess.run([sys.executable, "-c", _AFTER_THREADS], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr
