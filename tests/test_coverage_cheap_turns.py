"""The cheap-turn pass over the kept plan (planner.CoveragePlanner._cheap_turns, issue 18): the reorder and shortcut
passes with a quarter turn priced planner.CHEAP_K x its true time, run where the other passes stop, its result kept
only where the TRUE T (revisits breaking ties) is less. Checked: its plans are complete (the covered set is the
flood fill of the start's component, scipy.ndimage) and legal (unit 4-moves on free cells); the planner's T with it
is never above the planner's T without it (T recomputed from the path by coverage_metrics); the plan kept has the
least T of the candidates it reports; the pass stays within its allowance (planner.cheap_allowance), whose
arithmetic is checked by hand."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import check_cover_walk, first_free

import biasedmin as bm
from biasedmin.coverage import planner as PL
from biasedmin.coverage import sweeps


def _maps():
    d = bm.datasets
    out = [d.floor_plan(60, 80, seed=0, min_room=10, door=3), d.room_grid(3, 3, room=4, seed=0),
           d.floor_plan(30, 40, seed=0, min_room=6, door=1)]
    return [bm.GridMap(g.free, connectivity=4, resolution=0.3) for g in out]


def _true_time(grid, path):
    return bm.coverage_metrics(grid, path)["time_s"]


@pytest.fixture(scope="module")
def plans():
    """Each map planned with the cheap-turn pass (the default) and without it (its allowance 0)."""
    out = []
    for grid in _maps():
        start = first_free(grid)
        on = PL.CoveragePlanner(grid)
        with_it = on.plan(start)
        keep = PL.cheap_allowance
        PL.cheap_allowance = lambda *a: 0.0
        try:
            off = PL.CoveragePlanner(grid)
            without = off.plan(start)
        finally:
            PL.cheap_allowance = keep
        out.append((grid, start, on, with_it, off, without))
    return out


@pytest.mark.parametrize("i", range(3))
def test_plans_with_the_pass_are_complete_legal_and_never_slower(plans, i):
    grid, start, on, with_it, off, without = plans[i]
    check_cover_walk(grid.free, start, with_it.path)
    check_cover_walk(grid.free, start, without.path)
    t_on, t_off = _true_time(grid, with_it.path), _true_time(grid, without.path)
    assert t_on == pytest.approx(with_it.metrics["time_s"], rel=1e-12)
    assert t_on <= t_off * (1 + 1e-12)
    # the kept plan has the least T of every candidate computed, by name, with the pass or without
    for plan in (with_it, without):
        cands = plan.metrics["candidates"]
        assert plan.metrics["planner"] in cands
        assert plan.metrics["time_s"] == pytest.approx(min(cands.values()), rel=1e-12)
    assert not any("cheap turns" in n for n in without.metrics["candidates"])
    # where it kept nothing the plan is the one without it: the other passes ran the same before it
    if "cheap turns" not in with_it.metrics["planner"]:
        assert with_it.path == without.path
    assert off._pass_work == [w for w in on._pass_work[: len(off._pass_work)]]


@pytest.mark.parametrize("i", range(3))
def test_the_pass_stays_within_its_allowance(plans, i):
    grid, start, on, with_it, *_ = plans[i]
    cheap = [w for name, w, _ in on._pass_work if name == "cheap turns"]
    assert len(cheap) == 1 and cheap[0] > 0
    # the passes stop at the first step that reaches their allowance (a push, a round): an overrun of one step,
    # here under 0.1 %
    assert cheap[0] <= on._cheap_allowance * (1 + 1e-3)
    # its allowance: what cheap_allowance gives after the other passes' (their own allowance as without it), for
    # the kept start (a runner-up's: RUNNER_SHARE of both)
    n = int(with_it.metrics["n_reachable"])
    others = on._pass_allowance - on._cheap_allowance
    scale = others / sum(PL.passes_allowance(n, on._spent).values())
    assert scale == pytest.approx(1.0, rel=1e-12) or scale == pytest.approx(PL.RUNNER_SHARE, rel=1e-12)
    want = scale * PL.cheap_allowance(n, on._spent, on._region_work, others / scale)
    assert on._cheap_allowance == pytest.approx(want, rel=1e-12)
    assert sum(w for _, w, _ in on._pass_work) <= on._pass_allowance * (1 + 1e-3)


def test_the_pass_wins_on_a_small_room_plan(plans):
    """On the benchmark's small-room floor plan (60 x 80, seed 0) the pass keeps a plan: lower T than without it,
    fewer revisits (the cheaper turns buy fewer moves), named after it."""
    grid, start, on, with_it, off, without = plans[0]
    assert "cheap turns" in with_it.metrics["planner"], with_it.metrics["planner"]
    assert _true_time(grid, with_it.path) < _true_time(grid, without.path)
    assert with_it.metrics["overlap"] < without.metrics["overlap"]


def test_the_pass_alone_keeps_only_a_faster_plan():
    """``_cheap_turns`` on the paper's plan of a small office: where it keeps a plan, that plan's true key (T, revisits)
    is less than the plan it was given and it is the candidate it adds; where it keeps none, the plan given back is
    the one given. A price of 1 is the true objective: then the pass is the other passes' search."""
    from biasedmin.coverage.incremental import Workspace
    from biasedmin.coverage.metrics import PlanTime

    g = bm.datasets.floor_plan(36, 50, seed=3, min_room=5, door=1)
    grid = bm.GridMap(g.free, connectivity=4, resolution=0.3)
    start = first_free(grid)
    planner = PL.CoveragePlanner(grid)
    ws = Workspace(grid, planner._cgrid, start, "smooth", 1, 4, "incremental", planner.config)
    obj = PlanTime(ws.cols, grid.resolution, planner.config.speed, planner.config.turn_rate)
    paper = planner._paper(start)
    cols = grid.shape[1]
    flat = np.asarray(paper.path, dtype=np.int64) @ np.array([cols, 1])
    plan = (flat, np.asarray(paper.targets, dtype=np.int64) @ np.array([cols, 1]), paper.covered)
    cands = {"paper": obj.key(flat)}
    *out, kept, work = planner._cheap_turns(ws, obj, cands, "paper", plan, 2e6)
    assert work > 0
    assert kept == "paper + cheap turns", "the paper's plan is far from a local optimum: the pass must win"
    path = np.stack(np.divmod(out[0], cols), axis=1)
    check_cover_walk(grid.free, start, path)
    assert PlanTime.less(obj.key(out[0]), obj.key(flat))
    assert cands[kept] == obj.key(out[0])
    assert _true_time(grid, path) == pytest.approx(cands[kept][0], rel=1e-12)
    assert out[2].reshape(-1)[out[0]].all() and out[2].sum() == np.unique(out[0]).size
    # given its own plan again with no allowance: nothing kept, the plan as given
    again = planner._cheap_turns(ws, obj, cands, kept, tuple(out), 0.0)
    assert again[3] == kept and again[0] is out[0]


def test_cheap_allowance_by_hand():
    n = 20_000
    budget = sweeps.US_BUDGET + sweeps.US_PER_CELL * n
    # region tours counted at REGION_CLOCK of their estimate, what is left of the budget after the other passes
    got = PL.cheap_allowance(n, spent=3.6e6, region=3.0e6, passes=0.5e6)
    assert got == pytest.approx(budget - (3.6e6 - 3.0e6 + PL.REGION_CLOCK * 3.0e6) - 0.5e6)
    # no room left: the floor, a share of the other passes' allowance
    assert PL.cheap_allowance(n, spent=9e6, region=0.0, passes=0.5e6) == pytest.approx(PL.CHEAP_FLOOR * 0.5e6)
    # the big maps' floor 0: nothing where the budget has nothing left (the pass then does not run)
    assert PL.cheap_allowance(n, spent=9e6, region=0.0, passes=0.5e6, floor=0.0) == 0.0
    # more region work counted at its clock leaves more
    assert PL.cheap_allowance(n, 3.6e6, 3.0e6, 0.5e6) > PL.cheap_allowance(n, 3.6e6, 1.0e6, 0.5e6)


def test_the_pass_needs_both_other_passes(plans):
    grid, start, *_ = plans[1]
    for kw in ({"reorder_rounds": 0}, {"shortcuts": False}):
        planner = PL.CoveragePlanner(grid, bm.coverage.CoverageConfig(**kw))
        plan = planner.plan(start)
        assert not any("cheap turns" in n for n in plan.metrics["candidates"])
        assert all(name != "cheap turns" for name, *_ in planner._pass_work)


def test_the_full_field_replay_walks_the_same_plan():
    """On a room grid (5 x 6 rooms of 5 x 5, seed 6) the pass keeps a plan; ``field="global"`` (every transit from a
    full BMC equilibrium, the cheap price's turn costs in its state graph) walks the same path."""
    g = bm.datasets.room_grid(5, 6, room=5, seed=6)
    grid = bm.GridMap(g.free, connectivity=4, resolution=0.3)
    start = first_free(grid)
    inc = bm.cover(grid, start)
    assert inc.metrics["planner"].endswith(" + cheap turns"), inc.metrics["planner"]
    glob = bm.cover(grid, start, field="global")
    check_cover_walk(grid.free, start, glob.path)
    assert glob.metrics["planner"] == inc.metrics["planner"] and glob.path == inc.path
