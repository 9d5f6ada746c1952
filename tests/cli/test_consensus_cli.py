"""``biasedmin simulate`` with an event script and imperfect links (the CLI face of bm.Consensus)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from helpers import run_cli

import biasedmin as bm


@pytest.fixture()
def door_map(tmp_path):
    free = np.ones((7, 11), bool)
    free[:, 5] = False
    rows = ["type octile", "height 7", "width 11", "map"] + ["".join("." if f else "@" for f in r) for r in free]
    p = tmp_path / "door.map"
    p.write_text("\n".join(rows) + "\n")
    return p


def test_simulate_events_over_lossy_delayed_links(tmp_path, door_map):
    ev = tmp_path / "ev.json"
    ev.write_text(json.dumps([{"round": 40, "action": "unblock", "cells": [[3, 5]]},
                              {"round": 200, "action": "block", "cells": [[3, 5]]},
                              {"round": 201, "action": "unblock", "cells": [[0, 5]]}]))
    out = run_cli("simulate", door_map, "--goal", "3,0", "--events", ev, "--max-delay", 2, "--loss", 0.2,
                  "--seed", 3, "--json", "--image", tmp_path / "s.png")
    assert out.returncode == 0, out.stderr
    res = json.loads(out.stdout)
    assert res["mode"] == "discrete" and res["converged"] and res["max_error"] == 0.0
    assert [e["action"] for e in res["events"]] == ["unblock", "block", "unblock"]
    assert res["events"][0]["reconverged"] is not None and res["events"][2]["reconverged"] is not None
    assert (tmp_path / "s.png").stat().st_size > 0
    # the same run again: bit for bit
    again = run_cli("simulate", door_map, "--goal", "3,0", "--events", ev, "--max-delay", 2, "--loss", 0.2,
                    "--seed", 3, "--json")
    assert json.loads(again.stdout)["rounds"] == res["rounds"]


def test_simulate_events_continuous(tmp_path, door_map):
    ev = tmp_path / "ev.yaml"
    ev.write_text("- {at: 0.001, action: unblock, cells: [[3, 5]]}\n")
    out = run_cli("simulate", door_map, "--goal", "3,0", "--events", ev, "--eps", "1e-4", "--t-end", "0.01",
                  "--json")
    assert out.returncode == 0, out.stderr
    res = json.loads(out.stdout)
    assert res["mode"] == "continuous" and res["time"] == pytest.approx(0.01)
    assert res["reachable"] == 7 * 10 + 1 and res["max_error"] < 1e-6


def test_simulate_bad_link_options_and_scripts(tmp_path, door_map):
    from typer.testing import CliRunner

    from biasedmin.cli import app

    runner = CliRunner()

    def fails(*args):
        res = runner.invoke(app, ["simulate", str(door_map), "--goal", "3,0", *map(str, args)])
        assert res.exit_code != 0
        return res.exception

    for opt, val in (("--loss", 1.0), ("--max-delay", -1), ("--max-gap", 0)):
        exc = fails(opt, val)
        assert isinstance(exc, bm.ParameterError) and (opt in str(exc) or opt.strip("-").replace("-", "_") in str(exc))
    ev = tmp_path / "ev.yaml"
    ev.write_text("- {round: 3, action: block, cells: [[30, 5]]}\n")
    exc = fails("--events", ev, "--rounds", 10)
    assert isinstance(exc, bm.DestinationError) and "outside the map" in str(exc)
    ev.write_text("- {round: 3, action: melt}\n")
    exc = fails("--events", ev)
    assert isinstance(exc, bm.ParameterError) and "event 0" in str(exc)
    # errors become one line and the error's exit code
    out = run_cli("simulate", door_map, "--goal", "3,0", "--loss", 1.0)
    assert out.returncode == bm.ParameterError.exit_code and "Traceback" not in out.stderr
