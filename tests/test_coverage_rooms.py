"""Room sweep plans of the default coverage policy (``room_plan``): completeness and legality on random maps
with planning forced everywhere, the full-BMC replay, rooms finished before they are left, and a plan that is
never worse than the unplanned policy where the simulation sees the whole map (a single room)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from test_coverage import assert_legal, random_maps, reachable_oracle, replay_covered

import biasedmin as bm
from biasedmin.coverage.incremental import rooms as _rooms
from biasedmin.grid import DIRECTIONS

# every room planned, even tiny ones (the incremental planner alone: no rank tours, no paper candidate)
FORCE = {"room_width": 2, "room_plan": 10**6, "room_fill": 0.0, "rank_tours": 0, "compare_paper": False,
         "reorder_rounds": 0, "shortcuts": False}


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_maps(), st.sampled_from([4, 8]), st.booleans(), st.sampled_from([2, 3]))
def test_room_plans_complete_and_legal(data, connectivity, corner_cutting, width):
    free, start = data
    grid = bm.GridMap(free, connectivity=connectivity, corner_cutting=corner_cutting)
    plan = bm.cover(grid, start, **{**FORCE, "room_width": width})
    ref = reachable_oracle(free, start, 1, connectivity, corner_cutting)
    assert plan.path[0] == start
    assert (plan.covered == ref).all()
    assert (replay_covered(free, plan.path, 1) == ref).all()
    if len(plan.path) > 1:
        assert_legal(free, plan.path, 1, connectivity, corner_cutting)


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_maps(max_side=9), st.sampled_from([4, 8]))
def test_room_plans_replayed_by_the_global_field(data, connectivity):
    free, start = data
    grid = bm.GridMap(free, connectivity=connectivity)
    a = bm.cover(grid, start, **FORCE)
    b = bm.cover(grid, start, field="global", **FORCE)
    assert a.path == b.path
    assert a.targets == b.targets
    assert a.metrics["rooms_planned"] == b.metrics["rooms_planned"]


def test_planning_happens_on_random_maps():
    """The random maps of the property tests do get room plans (else those tests would test nothing new)."""
    rng = np.random.default_rng(3)
    planned = 0
    for _ in range(20):
        free = rng.random((12, 12)) >= 0.2
        start = tuple(int(v) for v in np.argwhere(free)[0])
        planned += bm.cover(bm.GridMap(free, connectivity=4), start, **FORCE).metrics["rooms_planned"]
    assert planned >= 20


def _cost(m):
    return m["turns"] + 0.25 * m["moves"]  # the default move_cost


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(5, 16), st.integers(5, 16), st.integers(0, 10**6), st.sampled_from([4, 8]))
def test_single_room_plan_never_worse_than_unplanned(rows, cols, pick, connectivity):
    """One room = the whole map: the simulation of each plan is the whole remaining walk, and one of the plans
    is the unplanned policy itself, so the kept plan costs at most as much (turns + move_cost * moves)."""
    grid = bm.GridMap(np.ones((rows, cols), bool), connectivity=connectivity)
    start = divmod(pick % (rows * cols), cols)
    moves = np.ascontiguousarray(grid.moves.reshape(-1))
    offs = (DIRECTIONS[:, 0] * cols + DIRECTIONS[:, 1]).astype(np.int64)
    lab, n = _rooms(grid.free, 5, moves, 4 if connectivity == 4 else 8, offs, doors=False)
    assert n == 1 and (lab == 0).all()
    planned = bm.cover(grid, start, rank_tours=0, compare_paper=False, reorder_rounds=0, shortcuts=False).metrics
    unplanned = bm.cover(grid, start, room_plan=0, rank_tours=0, compare_paper=False, reorder_rounds=0,
                         shortcuts=False).metrics
    assert planned["coverage_ratio"] == 1.0
    assert planned["rooms_planned"] == 1 and unplanned["rooms_planned"] == 0
    assert _cost(planned) <= _cost(unplanned) + 1e-9


@pytest.mark.parametrize("seed", range(3))
def test_planned_rooms_are_finished_before_they_are_left(seed):
    """Once a target lies in a planned room, every later target does too until the room is covered."""
    size = 5
    grid = bm.datasets.room_grid(3, 4, room=size, seed=seed)
    plan = bm.cover(grid, (1, 1), rank_tours=0, compare_paper=False, reorder_rounds=0, shortcuts=False)
    assert plan.metrics["coverage_ratio"] == 1.0
    room_of = np.full(grid.shape, -1)
    for i in range(3):
        for j in range(4):
            r0, c0 = 1 + i * (size + 1), 1 + j * (size + 1)
            room_of[r0 : r0 + size, c0 : c0 + size] = 4 * i + j
    seen = np.zeros(grid.shape, bool)
    seen[plan.path[0]] = True
    k = 0
    cur = -1
    n_rooms_entered = 0
    for tgt in plan.targets:
        k = plan.path.index(tgt, k + 1)
        if cur >= 0 and not seen[room_of == cur].all():
            assert room_of[tgt] == cur, f"target {tgt} outside room {cur} before it was covered"
        for cell in plan.path[: k + 1]:
            seen[cell] = True
        if room_of[tgt] >= 0 and room_of[tgt] != cur:
            cur = int(room_of[tgt])
            n_rooms_entered += 1
    assert n_rooms_entered >= 12
    assert plan.metrics["rooms_planned"] == 12


def test_room_plan_parameters_checked():
    grid = bm.datasets.open_rectangle(6, 6)
    for kw in ({"room_plan": -1}, {"room_plan": 2.5}, {"move_cost": -1.0}, {"exit_weight": float("nan")},
               {"room_fill": 1.5}, {"room_fill": True}):
        with pytest.raises(bm.ParameterError):
            bm.cover(grid, (0, 0), **kw)


def _plan_cost(plan, move_cost=0.25):
    return plan.metrics["turns"] + move_cost * plan.metrics["moves"]


def test_building_order_sink_search_lowers_turns_and_is_replayed():
    """The building-level order (``sink_search``): with the wavefront's sink in another room the 3 x 3 room
    grid (seed 7) is covered with fewer turns and moves (86 / 260 against 91 / 280 with the default sink
    only); the plan stays complete and legal and ``field="global"`` replays it move for move."""
    grid = bm.datasets.room_grid(3, 3, room=5, seed=7)
    start = tuple(int(v) for v in np.argwhere(grid.free)[0])
    plan = bm.cover(grid, start, rank_tours=0, compare_paper=False)
    one = bm.cover(grid, start, sink_search=0, rank_tours=0, compare_paper=False)
    assert one.metrics["sinks_tried"] == 1 and plan.metrics["sinks_tried"] > 1
    assert plan.metrics["turns"] < one.metrics["turns"] and plan.metrics["moves"] <= one.metrics["moves"]
    assert _plan_cost(plan) < _plan_cost(one)
    ref = reachable_oracle(grid.free, start, 1, 4, False)
    assert (plan.covered == ref).all() and (replay_covered(grid.free, plan.path, 1) == ref).all()
    assert_legal(grid.free, plan.path, 1, 4)
    glob = bm.cover(grid, start, field="global", rank_tours=0, compare_paper=False)
    assert glob.path == plan.path and glob.targets == plan.targets


@pytest.mark.parametrize("seed", range(4))
def test_sink_search_never_worse(seed):
    """The kept plan has no more turns and no more moves (so no more overlap) than the default sink's plan."""
    grid = bm.datasets.room_grid(3, 4, room=5, seed=seed)
    start = tuple(int(v) for v in np.argwhere(grid.free)[0])
    a = bm.cover(grid, start, alt_weights=(), rank_tours=0, compare_paper=False, reorder_rounds=0,
                 shortcuts=False).metrics
    b = bm.cover(grid, start, sink_search=0, rank_tours=0, compare_paper=False, reorder_rounds=0,
                 shortcuts=False).metrics
    assert a["turns"] <= b["turns"] and a["moves"] <= b["moves"] and a["coverage_ratio"] == 1.0


@pytest.mark.parametrize("seed", range(3))
def test_weight_portfolio_keeps_the_cheapest_plan(seed):
    """The portfolio (``alt_weights``): the plan kept takes no more estimated time T than the plan of the default
    weights or of any alternative alone (each without portfolio and sink search), its weights are reported, and
    ``field="global"`` replays it."""
    grid = bm.datasets.room_grid(3, 4, room=5, seed=seed)
    start = tuple(int(v) for v in np.argwhere(grid.free)[0])
    alts = ({"turn_weight": 1.5}, {"home_weight": 2.0}, {"room_width": 3})
    plan = bm.cover(grid, start, alt_weights=alts, rank_tours=0, compare_paper=False, reorder_rounds=0, shortcuts=False)
    assert plan.metrics["weightings_tried"] == 4
    alone = [bm.cover(grid, start, sink_search=0, rank_tours=0, compare_paper=False, reorder_rounds=0, shortcuts=False)]
    alone += [bm.cover(grid, start, sink_search=0, **a, rank_tours=0, compare_paper=False, reorder_rounds=0,
                       shortcuts=False)
              for a in alts]
    assert plan.metrics["time_s"] <= min(p.metrics["time_s"] for p in alone) + 1e-9
    chosen = plan.metrics["weights"]
    for p in alone:
        if p.metrics["weights"] == chosen:
            assert plan.metrics["time_s"] <= p.metrics["time_s"] + 1e-9
            break
    else:
        raise AssertionError(f"the kept weights {chosen} are none of the portfolio's")
    ref = reachable_oracle(grid.free, start, 1, 4, False)
    assert (plan.covered == ref).all() and (replay_covered(grid.free, plan.path, 1) == ref).all()
    assert_legal(grid.free, plan.path, 1, 4)
    glob = bm.cover(grid, start, field="global", alt_weights=alts, rank_tours=0, compare_paper=False,
                    reorder_rounds=0, shortcuts=False)
    assert glob.path == plan.path and glob.targets == plan.targets


def test_weight_portfolio_bad_values():
    grid = bm.datasets.room_grid(2, 2, room=5)
    for bad in ([{"turn_wieght": 1.0}], [{"turn_weight": -1.0}], [{"home_weight": float("nan")}], [1.5], 3,
                [{"room_width": 0}], [{"room_width": 2.5}]):
        with pytest.raises(bm.ParameterError, match="alt_weights"):
            bm.cover(grid, (1, 1), alt_weights=bad)


def test_sink_search_bad_value():
    grid = bm.datasets.room_grid(2, 2, room=5)
    with pytest.raises(bm.ParameterError, match="sink_search"):
        bm.cover(grid, (1, 1), sink_search=-1)
