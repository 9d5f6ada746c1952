"""CoverageConfig (every bad value a clear error), the CoveragePlanner / cover() shapes, the time objective T
(the kept plan has the least T of the plans computed) and the options that no longer exist (refused)."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
from helpers import run_cli

import biasedmin as bm
from biasedmin.coverage import CoverageConfig, CoveragePlanner

# one bad value per field, and a word the message must contain
BAD = {
    "sink": ("middle", "sink"), "home_along": (0.0, "home_along"), "window": (-1.0, "window"),
    "split_weight": (float("nan"), "split_weight"), "tool_lanes": ("yes", "tool_lanes"),
    "sweep": ("diagonal", "sweep"), "regions": ("halls", "regions"), "room_plan": (-1, "room_plan"),
    "room_exact": (1.5, "room_exact"), "sink_search": (True, "sink_search"),
    "alt_weights": ([{"speed": 1.0}], "alt_weights"), "rank_tours": (-2, "rank_tours"),
    "local_ranks": (2.5, "local_ranks"), "lp_lanes": (-1, "lp_lanes"), "lp_threshold": (0.5, "lp_threshold"),
    "lp_big": ("all", "lp_big"), "lp_window": (-1, "lp_window"), "lp_margin": (2.5, "lp_margin"),
    "lp_round": (-5, "lp_round"),
    "region_cells": (-1, "region_cells"), "region_max": (0.5, "region_max"),
    "compare_paper": (0, "compare_paper"),
    "move_cost": (-0.5, "move_cost"), "exit_weight": (float("inf"), "exit_weight"), "room_fill": (1.5, "room_fill"),
    "hug_weight": ("1", "hug_weight"), "turn_weight": (-1, "turn_weight"), "rotation_weight": (None, "rotation_weight"),
    "cross_weight": (float("nan"), "cross_weight"), "home_weight": (-3.0, "home_weight"),
    "room_width": (0, "room_width"), "speed": (0.0, "speed"), "turn_rate": (-0.52, "turn_rate"),
    "cost_transits": (1, "cost_transits"), "turn_pricing": ("by angle", "turn_pricing"),
    "reorder_rounds": (-1, "reorder_rounds"), "shortcuts": (1, "shortcuts"),
}


def test_every_field_has_a_bad_value_and_a_clear_error():
    names = {f.name for f in dataclasses.fields(CoverageConfig)}
    assert names == set(BAD), names ^ set(BAD)
    for name, (value, word) in BAD.items():
        with pytest.raises(bm.ParameterError, match=word):
            CoverageConfig(**{name: value})
        with pytest.raises(bm.ParameterError, match=word):  # replace() checks again
            CoverageConfig().replace(**{name: value})
        with pytest.raises(bm.ParameterError, match=word):  # and so does cover()'s shortcut
            bm.cover(bm.GridMap(np.ones((3, 3), bool)), (0, 0), **{name: value})


def test_fields_are_documented_one_by_one():
    doc = CoverageConfig.__doc__
    for f in dataclasses.fields(CoverageConfig):
        assert f"    {f.name} : " in doc or f"{f.name}," in doc or f", {f.name}" in doc, f.name


def test_unknown_and_removed_options_are_refused_not_ignored():
    grid = bm.GridMap(np.ones((3, 4), bool), connectivity=4)
    with pytest.raises(TypeError, match="unexpected keyword argument 'turn_weigth'"):  # as any function
        bm.cover(grid, (0, 0), turn_weigth=1.0)
    with pytest.raises(bm.ParameterError, match="unknown coverage option 'turn_weigth'"):
        bm.CoverageConfig().replace(turn_weigth=1.0)
    with pytest.raises(bm.ParameterError, match="overlap_guard"):
        bm.cover(grid, (0, 0), overlap_guard=False)
    with pytest.raises(bm.ParameterError, match="turn_rate"):
        bm.cover(grid, (0, 0), omega=1.0)
    with pytest.raises(bm.ParameterError, match="CoverageConfig"):
        bm.cover(grid, (0, 0), config={"speed": 1.0})
    with pytest.raises(bm.ParameterError, match="CoverageConfig"):
        CoveragePlanner(grid, {"speed": 1.0})


def test_cli_refuses_the_overlap_guard_flags(tmp_path):
    path = tmp_path / "m.map"
    path.write_text("type octile\nheight 3\nwidth 4\nmap\n....\n....\n....\n")
    for flag in ("--no-overlap-guard", "--overlap-guard"):
        out = run_cli("cover", path, "--start", "0,0", flag)
        assert out.returncode == 2, out.stdout
        assert "overlap" in out.stderr and "time" in out.stderr, out.stderr


def test_planner_and_shortcut_agree_and_config_is_used():
    grid = bm.datasets.room_grid(2, 3, room=4, seed=1)
    start = tuple(int(v) for v in np.argwhere(grid.free)[0])
    cfg = CoverageConfig(speed=0.5, turn_rate=1.0, rank_tours=0)
    a = CoveragePlanner(grid, cfg).plan(start)
    b = bm.cover(grid, start, config=cfg)
    c = bm.cover(grid, start, speed=0.5, turn_rate=1.0, rank_tours=0)
    assert a.path == b.path == c.path
    assert a.metrics["speed"] == 0.5 and a.metrics["turn_rate"] == 1.0


def _time(grid, path, speed, turn_rate):
    """T from the path alone: Euclidean length x resolution / speed + sum of |heading changes| / turn rate."""
    p = np.asarray(path, float)
    d = np.diff(p, axis=0)
    length = np.hypot(d[:, 0], d[:, 1]).sum() * grid.resolution
    ang = np.arctan2(-d[:, 0], d[:, 1])
    dth = np.abs((np.diff(ang) + np.pi) % (2 * np.pi) - np.pi)
    return length / speed + dth.sum() / turn_rate


@pytest.mark.parametrize("maker", [lambda: bm.datasets.room_grid(3, 4, room=5, seed=2),
                                   lambda: bm.datasets.floor_plan(30, 40, seed=3),
                                   lambda: bm.datasets.corridor_tree(4, 5, seed=1)])
def test_kept_plan_has_the_least_time_of_those_computed(maker):
    grid = maker()
    start = tuple(int(v) for v in np.argwhere(grid.free)[0])
    # turn pricing by angle (the default: quarter 1 move, half 2 at 1 m cells; 31 and 63 at the slow turn rate)
    # and flat (any heading change 4 moves) price the tours' transits differently: the objective holds for both
    for speed, rate, pricing in ((0.3, 0.52, "angle"), (0.3, 0.52, "flat"), (2.0, 0.1, "angle")):
        plan = bm.cover(grid, start, speed=speed, turn_rate=rate, turn_pricing=pricing)
        m = plan.metrics
        assert math.isclose(m["time_s"], _time(grid, plan.path, speed, rate), rel_tol=1e-9)
        cands = m["candidates"]
        assert m["planner"] in cands and len(cands) >= 2
        assert math.isclose(cands[m["planner"]], m["time_s"], rel_tol=1e-9)
        assert m["time_s"] <= min(cands.values()) * (1 + 1e-12)
        # never slower than the paper's procedure (plain nearest-uncovered greedy), measured independently
        paper = bm.cover(grid, start, policy="paper")
        assert m["time_s"] <= _time(grid, paper.path, speed, rate) * (1 + 1e-12)
        assert m["coverage_ratio"] == 1.0


def test_cli_takes_speed_turn_rate_and_resolution_and_prints_time(tmp_path):
    free = np.ones((6, 8), bool)
    free[2:4, 3:5] = False
    import imageio.v3 as iio

    png = tmp_path / "m.png"
    iio.imwrite(png, np.where(free, 255, 0).astype(np.uint8))
    runs = {}
    for res in ("1.0", "0.1"):
        out = run_cli("cover", png, "--start", "0,0", "--speed", "0.5", "--turn-rate", "2.0", "--resolution", res,
                      "--json")
        assert out.returncode == 0, out.stderr
        m = json.loads(out.stdout)["metrics"]
        assert m["speed"] == 0.5 and m["turn_rate"] == 2.0 and m["resolution"] == float(res)
        assert math.isclose(m["time_s"], m["length_m"] / 0.5 + m["rotation_rad"] / 2.0)
        runs[res] = m
    assert math.isclose(runs["0.1"]["length_m"], 0.1 * runs["1.0"]["length_cells"]) or \
        runs["0.1"]["moves"] != runs["1.0"]["moves"]
    text = run_cli("cover", png, "--start", "0,0", "--speed", "0.5", "--turn-rate", "2.0")
    assert text.returncode == 0, text.stderr
    assert "est. time" in text.stdout and "turn rate 2.0 rad/s" in text.stdout
