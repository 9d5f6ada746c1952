"""LP rounding shares the LP lanes' solve (issue 18, round18): :func:`lp_round.lanes_and_lp` gives
:func:`lp_axes.lp_axes`' axes bit for bit and the optimum LP rounding would solve itself (the same program and
solver), the walk from the shared optimum is the walk from its own, and the planner passes it on; the polish
takes the caller's configuration."""

from __future__ import annotations

import numpy as np
import pytest

import biasedmin as bm
from biasedmin.coverage import CoverageConfig, planner, sweeps
from biasedmin.coverage import lp_bound as LB
from biasedmin.coverage import lp_round as LR
from biasedmin.coverage.lp_axes import lp_axes
from biasedmin.coverage.metrics import PlanTime


def _maps():
    free = np.ones((9, 12), bool)
    free[3:5, 4:9] = False
    return [("floor plan", bm.datasets.floor_plan(16, 20, seed=2, min_room=5, door=2)),
            ("room grid", bm.datasets.room_grid(2, 3, room=4, seed=1)),
            ("open with a block", bm.GridMap(free, resolution=0.3))]


def _start(grid):
    return tuple(int(v) for v in np.argwhere(grid.free)[0])


@pytest.mark.parametrize("name, grid", _maps(), ids=[m[0] for m in _maps()])
def test_lanes_and_lp_is_lp_axes_and_lp_rounds_own_optimum(name, grid):
    start = _start(grid)
    reach = LB._component(np.asarray(grid.free, dtype=bool), start)
    s_flat = start[0] * grid.shape[1] + start[1]
    objective = PlanTime(grid.shape[1], grid.resolution, 0.3, 0.52)
    axes, x = LR.lanes_and_lp(reach, s_flat, objective, 0.75)
    assert np.array_equal(axes, lp_axes(reach, s_flat, objective, 0.75)) and axes.dtype == np.int8
    flat, nb = LB._neighbours(reach)
    s = int(np.searchsorted(flat, s_flat))
    move, quarter = grid.resolution / 0.3, (np.pi / 2) / 0.52
    own, _, _ = LR.integer_cover(nb, s, move, quarter)  # lp_round's own solve
    assert np.array_equal(x, own)
    # an optimum of the program, checked on its rows (not by the solver's word)
    c, a_ub, b_ub, a_eq, b_eq, _ = LB._program(nb, s, move, quarter, None)
    assert (x >= -1e-9).all() and (a_ub @ x <= b_ub + 1e-7).all() and np.allclose(a_eq @ x, b_eq, atol=1e-7)
    shared = LR.lp_round_walk(grid, start, lp=x)
    assert np.array_equal(shared.path, LR.lp_round_walk(grid, start).path)


def test_planner_passes_the_lanes_optimum_on(monkeypatch):
    grid = bm.datasets.floor_plan(16, 20, seed=2, min_room=5, door=2)
    start = _start(grid)
    seen, walk = [], LR.lp_round_walk

    def spy(*args, **kwargs):
        seen.append((kwargs.get("lp"), kwargs.get("config")))
        return walk(*args, **kwargs)

    monkeypatch.setattr(planner, "ROUND_OPEN", 0.0)
    monkeypatch.setattr(LR, "lp_round_walk", spy)
    cfg = CoverageConfig(lp_round=10_000, turn_pricing="flat")
    shared = bm.cover(grid, start, config=cfg)
    assert len(seen) == 1 and seen[0][0] is not None and seen[0][1] is cfg
    reach = LB._component(np.asarray(grid.free, dtype=bool), start)
    objective = PlanTime(grid.shape[1], grid.resolution, cfg.speed, cfg.turn_rate)
    want = LR.lanes_and_lp(reach, start[0] * grid.shape[1] + start[1], objective, cfg.lp_threshold)[1]
    assert np.array_equal(seen[0][0], want)
    # the same walk as LP rounding's own (its LP solved by itself, its integer step not started early)
    assert shared.metrics["candidates"]["LP rounding"] == pytest.approx(
        walk(grid, start, cfg.speed, cfg.turn_rate, polish=True, config=cfg).t, rel=1e-12)
    # the LP lanes not made (lp_lanes = 0): on a map of the dense rank tours no LP rounding either (its own LP
    # would cost what the LP lanes' gate refused)
    alone = bm.cover(grid, start, config=cfg.replace(lp_lanes=0))
    assert len(seen) == 1 and "LP rounding" not in alone.metrics["candidates"]


def test_polish_takes_the_callers_transit_turns(monkeypatch):
    grid = bm.datasets.floor_plan(16, 20, seed=2, min_room=5, door=2)
    got, turns = [], sweeps.transit_turns

    def spy(config, resolution):
        got.append(config.turn_pricing)
        return turns(config, resolution)

    monkeypatch.setattr(sweeps, "transit_turns", spy)
    LR.lp_round_walk(grid, _start(grid), polish=True, config=CoverageConfig(turn_pricing="flat"))
    LR.lp_round_walk(grid, _start(grid), polish=True)
    assert got == ["flat", CoverageConfig().turn_pricing]


def test_bad_shared_input():
    grid = bm.GridMap(np.ones((3, 3), bool), resolution=0.3)
    with pytest.raises(bm.errors.ParameterError, match="lp must"):
        LR.lp_round_walk(grid, (0, 0), lp=np.zeros(3))
    with pytest.raises(bm.errors.ParameterError, match="config"):
        LR.lp_round_walk(grid, (0, 0), config={"turn_pricing": "flat"})
    objective = PlanTime(3, 0.3, 0.3, 0.52)
    with pytest.raises(bm.errors.ParameterError, match="threshold"):
        LR.lanes_and_lp(np.ones((3, 3), bool), 0, objective, 0.4)
    with pytest.raises(bm.errors.ParameterError, match="mask"):
        LR.lanes_and_lp(np.ones((3, 3), bool), 9, objective)


def test_cover_job_is_the_walks_own_integer_step():
    grid = bm.datasets.floor_plan(16, 20, seed=2, min_room=5, door=2)
    start = _start(grid)
    want = LR.lp_round_walk(grid, start, polish=True)
    with LR.CoverJob(grid, start) as job:
        got = LR.lp_round_walk(grid, start, polish=True, cover=job)
    assert np.array_equal(got.path, want.path) and got.milp_status == want.milp_status
    with LR.CoverJob(grid, start, nodes=50) as job, pytest.raises(bm.errors.ParameterError, match="cover"):
        LR.lp_round_walk(grid, start, cover=job)  # started with other limits
    other = _maps()[1][1]
    with LR.CoverJob(other, _start(other)) as job, pytest.raises(bm.errors.ParameterError, match="cover"):
        LR.lp_round_walk(grid, start, cover=job)  # on another map
    job = LR.CoverJob(grid, start)
    pid = job.job.pid
    job.cancel()
    if pid is not None:  # forked: killed and reaped
        with pytest.raises(ChildProcessError):
            import os
            os.waitpid(pid, 0)


def test_repair_rounds_never_add_ends():
    # an open map with a block: the first re-solve leaves extra ends; each repair round's ends are no more than
    # before it (each piece starts from the cover so far), and the point is one of the program (its rows, checked
    # here, not by integer_cover)
    free = np.ones((14, 18), bool)
    free[4:9, 5:12] = False
    free[2, 14] = False
    start = (0, 0)
    flat, nb = LB._neighbours(free)
    _, x, status = LR.integer_cover(nb, 0, 1.0, 3.0)
    rounds = [p.split(" ends")[0].split(": ")[1] for p in status.split("; ")[1:]]
    assert len(rounds) >= 2, status  # the map makes the repairs run
    for r in rounds:
        before, after = (int(v) for v in r.split(" -> "))
        assert after <= before
    c, a_ub, b_ub, a_eq, b_eq, q = LB._program(nb, 0, 1.0, 3.0, None)
    assert np.array_equal(x, np.round(x)) and (x >= 0).all()
    assert (a_ub @ x <= b_ub + 1e-9).all()
    assert np.allclose(a_eq[:-1] @ x, b_eq[:-1])  # every edge's uses agree (the ends' row is relaxed: >= 2, even)
    ends = x[q < 0].sum()
    assert ends >= 2 and ends % 2 == 0
    w = LR.lp_round_walk(bm.GridMap(free, resolution=0.3), start)
    assert {tuple(c) for c in w.path.tolist()} == {tuple(c) for c in np.argwhere(free).tolist()}
