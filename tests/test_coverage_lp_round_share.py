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
    # the LP lanes not asked (lp_lanes = 0): LP rounding solves the LP itself, to the same walk
    alone = bm.cover(grid, start, config=cfg.replace(lp_lanes=0))
    assert seen[1][0] is None
    assert shared.metrics["candidates"]["LP rounding"] == alone.metrics["candidates"]["LP rounding"]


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
