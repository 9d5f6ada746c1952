"""The passes over more than one plan (planner.RUNNERS, planner.RUNNER_SHARE; issue 18): the rank searches'
runner-up tours (TourSearch.runner_ups) are distinct walks, least T first, and leave the search as it was; the
plan kept has the least T of the candidates it reports, a runner-up's name says where its passes started; one
start (RUNNERS = 1) is the plan of the passes on the best start alone; somewhere a runner-up wins; every start's
passes stay within their share of the allowance. Coverage checked against a flood fill (scipy.ndimage)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers import check_cover_walk, first_free
from scipy import ndimage

import biasedmin as bm
from biasedmin.coverage import planner as PL
from biasedmin.coverage.metrics import PlanTime
from biasedmin.coverage.planner import passes_allowance
from biasedmin.coverage.rank_tour import TourSearch


def _maps():
    d = bm.datasets
    out = [d.room_grid(5, 6, room=5, seed=0), d.room_grid(3, 3, room=4, seed=0),
           d.floor_plan(30, 40, seed=0, min_room=6, door=1)]
    return [bm.GridMap(g.free, connectivity=4, resolution=0.3) for g in out]


def _check_plan(grid, start, plan):
    """Unit 4-moves on free cells from the start, the covered set the flood fill of the start's component."""
    check_cover_walk(grid.free, start, plan.path_array)


def _start_of(name):
    """The plan the passes started from: ``name`` without its passes' suffixes."""
    while name.endswith((" + reorder", " + shortcuts", " + cheap turns")):
        name = name.rsplit(" + ", 1)[0]
    return name


def _plan(grid, start, runners, monkeypatch, **kw):
    monkeypatch.setattr(PL, "RUNNERS", runners)
    planner = PL.CoveragePlanner(grid, bm.coverage.CoverageConfig(**kw) if kw else None)
    return planner, planner.plan(start)


def _search(grid, runners):
    start = first_free(grid)
    lab, _ = ndimage.label(grid.free)
    reach = lab == lab[start]
    obj = PlanTime(grid.shape[1], 0.3, 0.3, 0.52)
    search = TourSearch(reach, start[0] * grid.shape[1] + start[1], 4, (3, 6), obj, math.inf, None,
                        runners=runners)
    return search, obj


@pytest.mark.parametrize("i", range(3))
def test_runner_ups_are_distinct_walks_least_time_first_and_leave_the_search_alone(i):
    grid = _maps()[i]
    plain, _ = _search(grid, 0)
    tour0, tried0 = plain.run()
    search, obj = _search(grid, 6)
    tour, tried = search.run()
    assert plain.runner_ups() == []
    assert tried == tried0 and np.array_equal(tour.path, tour0.path)  # the same search, the same tour kept
    tours = search.runner_ups()
    assert 1 <= len(tours) <= 6 and np.array_equal(tours[0].path, tour.path)
    keys = [obj.key(t.path) for t in tours]
    assert all(not PlanTime.less(b, a) for a, b in zip(keys, keys[1:], strict=False))  # least T first
    for a in range(len(tours)):
        for b in range(a):
            assert not np.array_equal(tours[a].path, tours[b].path)
    # every walk the search made and kept none better than the last runner-up is no better than it
    walked = {tuple(w[3].path.tolist()) for w in search.walked}
    assert {tuple(t.path.tolist()) for t in tours if t.splice is None} <= walked
    for w in search.walked:
        if not any(np.array_equal(w[3].path, t.path) for t in tours) and len(tours) == 6:
            assert not PlanTime.less(obj.key(w[3].path), keys[-1])


@pytest.mark.parametrize("i", range(3))
def test_kept_plan_has_the_least_time_of_its_candidates(i, monkeypatch):
    grid = _maps()[i]
    start = first_free(grid)
    planner, plan = _plan(grid, start, 3, monkeypatch)
    _check_plan(grid, start, plan)
    m = plan.metrics
    cands = m["candidates"]
    assert m["planner"] in cands and m["time_s"] == pytest.approx(min(cands.values()), rel=1e-12)
    assert m["time_s"] == pytest.approx(bm.coverage_metrics(grid, plan.path)["time_s"], rel=1e-12)
    # the plan the passes started from is a candidate, and so is every start's
    starts = [s for s, *_ in planner._runner_work]
    assert _start_of(m["planner"]) in starts and set(starts) <= set(cands)
    assert 1 <= len(starts) <= 3 and len(set(starts)) == len(starts)
    # the starts are the candidates of least T made before the passes, least T first
    before = {n: t for n, t in cands.items() if _start_of(n) == n}
    start_t = [before[s] for s in starts]
    assert start_t == sorted(start_t) and start_t[-1] <= PL.RUNNER_GAP * start_t[0]
    if len(starts) == 3:  # fewer: every distinct plan made is a start
        assert all(t >= start_t[-1] - 1e-9 for n, t in before.items() if n not in starts)
    # each start's passes within its share: the first the whole allowance, each runner-up RUNNER_SHARE of it
    first = planner._runner_work[0][2]
    for j, (_, work, allow, _) in enumerate(planner._runner_work):
        assert work <= allow * (1 + 1e-12)
        assert allow == pytest.approx(first * (1.0 if j == 0 else PL.RUNNER_SHARE), rel=1e-12)
    assert first >= sum(passes_allowance(int(m["n_reachable"]), math.inf).values()) > 0  # at least the floors


@pytest.mark.parametrize("i", range(3))
def test_one_start_is_the_passes_on_the_best_start(i, monkeypatch):
    """RUNNERS = 1: no runner-up among the candidates, and the plan is the one the passes on the first start end
    at in a run with runner-ups (the same search, the same first start, the same allowance)."""
    grid = _maps()[i]
    start = first_free(grid)
    one_p, one = _plan(grid, start, 1, monkeypatch)
    more_p, more = _plan(grid, start, 3, monkeypatch)
    assert not any(" #" in n for n in one.metrics["candidates"])
    assert len(one_p._runner_work) == 1
    name0, work0, allow0, t0 = more_p._runner_work[0]
    assert one_p._runner_work[0] == (name0, work0, allow0, t0)
    assert one.metrics["time_s"] == pytest.approx(t0, rel=1e-12)
    # the candidates of the one-start run are those of the other that do not come from a runner-up's passes
    same = {n: t for n, t in more.metrics["candidates"].items() if _start_of(n) not in
            [s for s, *_ in more_p._runner_work[1:]]}
    assert same == one.metrics["candidates"]
    if _start_of(more.metrics["planner"]) == name0:
        assert more.path == one.path
    else:  # a runner-up won: strictly faster
        assert more.metrics["time_s"] < one.metrics["time_s"]


def test_a_runner_up_wins_somewhere(monkeypatch):
    """On the benchmark's room grid (5 x 6 rooms of 5 x 5, seed 0, 782 cells) the second rank tour's passes end
    below the first's: the plan is named after it and is faster than the passes on the best start alone; the
    full-field replay (field="global") gives the same path."""
    grid = _maps()[0]
    start = first_free(grid)
    # the plain labellings' tours (with LP lanes the first tour's passes win there: tests/test_coverage_lp_axes.py)
    _, one = _plan(grid, start, 1, monkeypatch, lp_lanes=0)
    _, two = _plan(grid, start, 2, monkeypatch, lp_lanes=0)
    _check_plan(grid, start, two)
    base = _start_of(two.metrics["planner"])
    assert base.startswith("rank tour #"), two.metrics["planner"]
    assert two.metrics["time_s"] < one.metrics["time_s"]
    assert two.metrics["candidates"][base] > two.metrics["candidates"][_start_of(one.metrics["planner"])]
    monkeypatch.setattr(PL, "RUNNERS", 2)
    glob = bm.cover(grid, start, field="global", lp_lanes=0)
    assert glob.metrics["planner"] == two.metrics["planner"] and glob.path == two.path


def test_the_paper_policy_and_no_passes_keep_one_plan(monkeypatch):
    grid = _maps()[1]
    start = first_free(grid)
    monkeypatch.setattr(PL, "RUNNERS", 3)
    paper = bm.cover(grid, start, policy="paper")
    assert paper.metrics["planner"] == "paper" and list(paper.metrics["candidates"]) == ["paper"]
    planner, plan = _plan(grid, start, 3, monkeypatch, reorder_rounds=0, shortcuts=False)
    assert [(w, a) for _, w, a, _ in planner._runner_work] == [(0, 0.0)]  # one start, no pass run
    assert not any(n.endswith((" + reorder", " + shortcuts", " + cheap turns")) for n in plan.metrics["candidates"])
    assert " + " not in plan.metrics["planner"]
    assert plan.metrics["time_s"] == pytest.approx(min(plan.metrics["candidates"].values()), rel=1e-12)
