"""``biasedmin simulate``: converged / max_error against the exact distances, exit 5 under --strict, and
--integrator refused where it would be ignored (issue 23 items 5-6)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from _dyn_reference import grid_reference
from helpers import run_cli, strict_json


@pytest.fixture()
def door_map(tmp_path):
    free = np.ones((7, 11), bool)
    free[:, 5] = False
    free[3, 5] = True  # a door
    rows = ["type octile", "height 7", "width 11", "map"] + ["".join("." if f else "@" for f in r) for r in free]
    p = tmp_path / "door.map"
    p.write_text("\n".join(rows) + "\n")
    return p, free


def test_unfinished_run_reports_the_true_error_and_strict_exits_5(door_map, tmp_path):
    path, free = door_map
    d = grid_reference(free, [(3, 0)], 8)
    out = run_cli("simulate", path, "--goal", "3,0", "--eps", "1e-3", "--t-end", "0.004", "--json")
    assert out.returncode == 0, out.stderr
    res = strict_json(out.stdout)
    assert res["converged"] is False and res["max_error"] == res["errors"][-1] > 1.0
    assert "max |x - d|" in out.stderr and "against the exact distances" in out.stderr
    strict = run_cli("simulate", path, "--goal", "3,0", "--eps", "1e-3", "--t-end", "0.004", "--strict", "--json")
    assert strict.returncode == 5 and "ConvergenceError" in strict.stderr and strict.stdout == ""
    done = run_cli("simulate", path, "--goal", "3,0", "--eps", "1e-3", "--t-end", "0.2", "--strict", "--json",
                   "--integrator", "dp45")
    assert done.returncode == 0, done.stderr
    res = strict_json(done.stdout)
    assert res["converged"] is True and res["max_error"] <= 1e-3
    assert res["max_error"] == pytest.approx(res["errors"][-1]) and np.isfinite(d).sum() == free.sum()


def test_cut_off_cells_make_the_run_unconverged_and_strict_exits_5(door_map, tmp_path):
    path, free = door_map
    ev = tmp_path / "ev.json"
    ev.write_text(json.dumps([{"round": 30, "action": "block", "cells": [[3, 5]]}]))
    out = run_cli("simulate", path, "--goal", "3,0", "--events", ev, "--rounds", "80", "--json")
    assert out.returncode == 0, out.stderr
    res = strict_json(out.stdout)
    assert res["cut_off"] == res["events"][0]["cut_off"] == 35 and res["at_rest"] is True
    assert res["converged"] is False and "35 cells are cut off" in out.stderr
    text = run_cli("simulate", path, "--goal", "3,0", "--events", ev, "--rounds", "80")
    assert "cut 35 cells off from every destination" in text.stdout
    strict = run_cli("simulate", path, "--goal", "3,0", "--events", ev, "--rounds", "80", "--strict")
    assert strict.returncode == 5 and "cut off" in strict.stderr


@pytest.mark.parametrize("extra", [["--rounds", "5"], ["--max-delay", "1"]])
def test_integrator_in_discrete_mode_is_refused_not_ignored(door_map, extra):
    path, _ = door_map
    for name in ("rk4", "leapfrog"):
        out = run_cli("simulate", path, "--goal", "3,0", "--integrator", name, *extra)
        assert out.returncode == 2 and "discrete rounds" in out.stderr and "have no integrator" in out.stderr


def test_integrator_with_events_in_continuous_time_must_be_dp45(door_map, tmp_path):
    path, _ = door_map
    ev = tmp_path / "ev.json"
    ev.write_text(json.dumps([{"at": 0.001, "action": "block", "cells": [[0, 0]]}]))
    bad = run_cli("simulate", path, "--goal", "3,0", "--events", ev, "--integrator", "euler", "--t-end", "0.01")
    assert bad.returncode == 2 and "integrates continuous time with dp45" in bad.stderr
    ok = run_cli("simulate", path, "--goal", "3,0", "--events", ev, "--integrator", "dp45", "--t-end", "0.01")
    assert ok.returncode == 0, ok.stderr
