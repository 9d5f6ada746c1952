"""The ``biasedmin cover`` command and the coverage demo part."""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
from helpers import run_cli

import biasedmin as bm


@pytest.fixture()
def room_png(tmp_path):
    import imageio.v3 as iio

    grid = bm.datasets.floor_plan(30, 40, seed=2, min_room=8, door=3)
    path = tmp_path / "room.png"
    iio.imwrite(path, np.where(grid.free, 255, 0).astype(np.uint8))
    return path, grid


def test_cover_json_matches_api(room_png, tmp_path):
    path, grid = room_png
    start = tuple(int(v) for v in np.argwhere(grid.free)[0])
    out = run_cli("cover", path, "--start", f"{start[0]},{start[1]}", "--json", "--image", tmp_path / "f.png",
                  "--video", tmp_path / "v.gif")
    assert out.returncode == 0, out.stderr
    res = json.loads(out.stdout)
    read = bm.io.read_map(path)
    assert (read.free == grid.free).all()
    api = bm.cover(read, start)
    assert [tuple(p) for p in res["path"]] == api.path
    assert res["metrics"]["moves"] == api.metrics["moves"]
    assert res["metrics"]["coverage_ratio"] == 1.0
    assert (tmp_path / "f.png").stat().st_size > 0 and (tmp_path / "v.gif").stat().st_size > 0


def test_cover_rank_tour_and_robot_flags(tmp_path):
    grid = bm.datasets.room_grid(3, 4, room=5, seed=2)
    import imageio.v3 as iio

    path = tmp_path / "rooms.png"
    iio.imwrite(path, np.where(grid.free, 255, 0).astype(np.uint8))
    start = tuple(int(v) for v in np.argwhere(grid.free)[0])
    read = bm.GridMap(bm.io.read_map(path).free, connectivity=4)
    planners = []
    for flags, kw in ((["--rank-tours", "0"], {"rank_tours": 0}), ([], {}),
                      (["--speed", "1.0", "--turn-rate", "0.2"], {"speed": 1.0, "turn_rate": 0.2})):
        out = run_cli("cover", path, "--start", f"{start[0]},{start[1]}", "--connectivity", "4", "--json", *flags)
        assert out.returncode == 0, out.stderr
        res = json.loads(out.stdout)
        api = bm.cover(read, start, **kw)
        assert [tuple(p) for p in res["path"]] == api.path
        assert res["metrics"]["planner"] == api.metrics["planner"]
        planners.append(res["metrics"]["planner"])
    # the plan the passes over the kept plan started from (" + reorder", " + shortcuts", in turn, any number), a
    # rank tour or a runner-up one ("rank tour #2", planner.RUNNERS), here of a labelling with the LP's lanes
    assert [re.sub(r" #\d+", "", p.split(" + ")[0]) for p in planners[:2]] == ["incremental", "rank tour (LP lanes)"]


def test_cover_bad_start_is_one_line_error(room_png):
    path, _ = room_png
    out = run_cli("cover", path, "--start", "0,0")
    assert out.returncode == bm.DestinationError.exit_code
    assert "obstacle" in out.stderr and "Traceback" not in out.stderr
    out = run_cli("cover", path, "--start", "0,x")
    assert out.returncode == bm.ParameterError.exit_code


def test_cover_ros_map(shared_data):
    yaml_path = shared_data / "rosmaps" / "turtlebot3_navigation2" / "map.yaml"
    out = run_cli("cover", yaml_path, "--start", "180,200", "--json", "--policy", "paper")
    assert out.returncode == 0, out.stderr
    m = json.loads(out.stdout)["metrics"]
    assert m["coverage_ratio"] == 1.0 and m["n_reachable"] == 7936 and m["n_unreachable"] == 3
    assert m["resolution"] == pytest.approx(0.05)


def test_demo_coverage_part(tmp_path):
    from rich.console import Console

    from biasedmin import demo

    part = dict(demo.PARTS)["complete coverage (Fig 6)"]
    files = part(tmp_path, Console(quiet=True))
    assert {f.name for f in files} == {"fig6_coverage_paper.png", "fig6_coverage_smooth.png", "coverage.gif"}


def test_cover_refuses_to_overwrite(room_png, tmp_path):
    path, grid = room_png
    start = tuple(int(v) for v in np.argwhere(grid.free)[0])
    out = run_cli("cover", path, "--start", f"{start[0]},{start[1]}", "--image", path)
    assert out.returncode == bm.OutputError.exit_code and "input" in out.stderr
    existing = tmp_path / "exists.png"
    existing.write_bytes(b"x")
    out = run_cli("cover", path, "--start", f"{start[0]},{start[1]}", "--image", existing)
    assert out.returncode == bm.OutputError.exit_code and existing.read_bytes() == b"x"
    out = run_cli("cover", path, "--start", f"{start[0]},{start[1]}", "--image", existing, "--force")
    assert out.returncode == 0 and existing.read_bytes()[:4] == b"\x89PNG"
