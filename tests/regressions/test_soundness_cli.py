"""Issue 17, the command line's ways in: every file a command reads is protected (7), maps are read with
map_server's options and say how (12), strict JSON (15), units and world coordinates (16), graph figures (19)
and messages that keep their values (28). Each test runs the real CLI in a subprocess on real files."""

from __future__ import annotations

import json
import math
import os

import numpy as np
import pytest
from helpers import run_cli, scipy_grid_distances, strict_json
from PIL import Image

import biasedmin as bm


def ros_map(tmp, pixels, name="m", resolution=0.1, origin=(-1.5, 2.0, 0.0), negate=0, free=0.196, occ=0.65):
    Image.fromarray(np.asarray(pixels, np.uint8)).save(tmp / f"{name}.pgm")
    y = tmp / f"{name}.yaml"
    y.write_text(f"image: {name}.pgm\nresolution: {resolution}\norigin: [{origin[0]}, {origin[1]}, {origin[2]}]\n"
                 f"negate: {negate}\noccupied_thresh: {occ}\nfree_thresh: {free}\n")
    return y


def small_ros(tmp):
    px = np.full((6, 9), 254, np.uint8)
    px[2, 1:7] = 0          # a wall
    px[:, 8] = 205          # map_saver's unknown
    return ros_map(tmp, px), px


# ---------------------------------------------------------------------------------------------- item 7
def test_item07_yaml_image_is_protected(tmp_path):
    """solve MAP.yaml --image <the yaml's pgm> --force: OutputError (exit 3), the pgm unchanged byte for byte."""
    y, _ = small_ros(tmp_path)
    pgm = tmp_path / "m.pgm"
    before = pgm.read_bytes()
    res = run_cli("solve", y, "--start", "0,0", "--goal", "5,7", "--image", pgm, "--force")
    assert res.returncode == 3, res.stderr
    assert "OutputError" in res.stderr and "refusing to overwrite the input file" in res.stderr
    assert pgm.read_bytes() == before
    # the same with a PNG image, which the figure writer can produce: today it was replaced
    px = np.asarray(Image.open(pgm))
    Image.fromarray(px).save(tmp_path / "p.png")
    yp = tmp_path / "p.yaml"
    yp.write_text(y.read_text().replace("image: m.pgm", "image: p.png"))
    png = (tmp_path / "p.png").read_bytes()
    res = run_cli("solve", yp, "--start", "0,0", "--goal", "5,7", "--image", tmp_path / "p.png", "--force")
    assert res.returncode == 3 and "refusing to overwrite the input file" in res.stderr, res.stderr
    assert (tmp_path / "p.png").read_bytes() == png
    # a hard link and a symbolic link to the image are the image too; so is the image for cover / simulate
    os.link(pgm, tmp_path / "hard.png")
    os.symlink(pgm, tmp_path / "soft.png")
    for out in ("hard.png", "soft.png"):
        res = run_cli("solve", y, "--start", "0,0", "--goal", "5,7", "--image", tmp_path / out, "--force")
        assert res.returncode == 3 and "refusing to overwrite the input file" in res.stderr, (out, res.stderr)
    res = run_cli("cover", y, "--start", "0,0", "--image", tmp_path / "hard.png", "--force")
    assert res.returncode == 3 and "refusing to overwrite the input file" in res.stderr, res.stderr
    assert pgm.read_bytes() == before
    # the events script of simulate, also through a hard link
    ev = tmp_path / "ev.yaml"
    ev.write_text("- {round: 2, action: block, cells: [[0, 3]]}\n")
    os.link(ev, tmp_path / "ev_link.gif")
    text = ev.read_text()
    res = run_cli("simulate", y, "--goal", "5,7", "--events", ev, "--rounds", "5", "--video", tmp_path / "ev_link.gif",
                  "--force")
    assert res.returncode == 3 and "refusing to overwrite the input file" in res.stderr, res.stderr
    assert ev.read_text() == text


def test_item07_map_inputs_names_the_image(tmp_path):
    y, _ = small_ros(tmp_path)
    assert [p.name for p in bm.io.map_inputs(y)] == ["m.yaml", "m.pgm"]
    assert bm.io.map_inputs(tmp_path / "x.png") == [tmp_path / "x.png"]
    assert [p.name for p in bm.io.load_map(y).files] == ["m.yaml", "m.pgm"]


# ---------------------------------------------------------------------------------------------- item 12
def _plan(grey_wall: int):
    """A 20 x 30 floor plan: border and a middle wall (col 15, door rows 8..11) drawn in grey ``grey_wall``."""
    px = np.full((20, 30), 255, np.uint8)
    px[0, :] = px[-1, :] = px[:, 0] = px[:, -1] = grey_wall
    px[:, 15] = grey_wall
    px[8:12, 15] = 255
    return px


def test_item12_light_grey_walls_are_walls(tmp_path):
    px = _plan(200)                      # light grey: occupancy 55/255 = 0.216 lies between the thresholds
    f = tmp_path / "plan.png"
    Image.fromarray(px).save(f)
    walls = px == 200
    ref = bm.GridMap(~walls)             # the plan as drawn: independent of the reader
    d = scipy_grid_distances(ref, [np.ravel_multi_index((2, 27), px.shape)]).reshape(px.shape)
    res = run_cli("solve", f, "--start", "2,2", "--goal", "2,27", "--json")
    assert res.returncode == 0, res.stderr
    out = strict_json(res.stdout)
    assert math.isclose(out["length"], d[2, 2], rel_tol=1e-12)           # around through the door
    assert not any(walls[r, c] for r, c in out["path"])
    m = out["map"]
    assert (m["free"], m["unknown"], m["occupied"]) == (int((~walls).sum()), int(walls.sum()), 0)
    assert m["unknown_as"] == "occupied" and m["sources"]["free_thresh"] == "default"
    # with a free threshold above 0.216 the grey walls read as free again: the straight line
    res = run_cli("solve", f, "--start", "2,2", "--goal", "2,27", "--free-thresh", "0.25", "--json")
    out = strict_json(res.stdout)
    assert out["length"] == 25 and out["map"]["free"] == px.size
    assert out["map"]["sources"]["free_thresh"] == "option" and out["map"]["free_thresh"] == 0.25
    # coverage never crosses the walls and covers exactly the free cells
    res = run_cli("cover", f, "--start", "1,1", "--json")
    assert res.returncode == 0, res.stderr
    cov = strict_json(res.stdout)
    assert not any(walls[r, c] for r, c in cov["path"])
    assert cov["metrics"]["n_reachable"] == int((~walls).sum())
    text = run_cli("cover", f, "--start", "1,1").stdout
    assert f"{int((~walls).sum())} free, 0 occupied, {int(walls.sum())} unknown (read as occupied)" in text


def test_item12_grey_unknown_outside_is_occupied(tmp_path):
    px = np.full((10, 12), 205, np.uint8)    # map_saver's unknown grey outside the room
    px[2:8, 2:10] = 254
    f = tmp_path / "room.pgm"
    Image.fromarray(px).save(f)
    res = run_cli("solve", f, "--start", "2,2", "--goal", "7,9", "--json")
    assert res.returncode == 0, res.stderr
    m = strict_json(res.stdout)["map"]
    assert (m["free"], m["unknown"], m["nodes"]) == (48, 120 - 48, 48)
    res = run_cli("solve", f, "--start", "0,0", "--goal", "7,9")
    assert res.returncode == bm.DestinationError.exit_code and "on an obstacle" in res.stderr
    res = run_cli("solve", f, "--start", "0,0", "--goal", "7,9", "--unknown", "free", "--json")
    assert res.returncode == 0, res.stderr
    out = strict_json(res.stdout)
    assert out["map"]["nodes"] == 120 and out["map"]["unknown_as"] == "free"
    # --negate: dark is free; both greys (occupancy 254/255 and 205/255 > 0.65) become occupied
    res = run_cli("solve", f, "--start", "0,0", "--goal", "9,11", "--negate", "--unknown", "free")
    assert res.returncode == 3 and "no free cell" in res.stderr, res.stderr


def test_item12_resolution_scales_lengths_and_time(tmp_path):
    px = np.full((8, 11), 255, np.uint8)
    px[3, 2:9] = 0
    f = tmp_path / "r.png"
    Image.fromarray(px).save(f)
    plain = strict_json(run_cli("cover", f, "--start", "0,0", "--json").stdout)
    fine = strict_json(run_cli("cover", f, "--start", "0,0", "--json", "--resolution", "0.05").stdout)
    assert plain["path"] == fine["path"]
    a, b = plain["metrics"], fine["metrics"]
    assert math.isclose(b["length_m"], 0.05 * a["length_m"], rel_tol=1e-12)
    # time = length / speed + rotation / omega: the driving part is 20x shorter
    drive = [m["time_s"] - m["rotation_rad"] / m["omega"] for m in (a, b)]
    assert math.isclose(drive[1] * 20, drive[0], rel_tol=1e-9)
    assert (plain["map"]["unit"], fine["map"]["unit"], fine["map"]["resolution"]) == ("cells", "m", 0.05)
    assert (plain["length_unit"], fine["length_unit"]) == ("cells", "m")
    s1 = strict_json(run_cli("solve", f, "--start", "0,0", "--goal", "7,10", "--json").stdout)
    s2 = strict_json(run_cli("solve", f, "--start", "0,0", "--goal", "7,10", "--json", "--resolution", "0.05").stdout)
    assert math.isclose(s2["length"], 0.05 * s1["length"], rel_tol=1e-12)
    assert (s1["length_unit"], s2["length_unit"]) == ("cells", "m")


def test_item12_yaml_values_are_defaults_options_override(tmp_path):
    y, px = small_ros(tmp_path)
    out = strict_json(run_cli("solve", y, "--start", "0,0", "--goal", "5,7", "--json").stdout)
    m = out["map"]
    assert (m["free"], m["occupied"], m["unknown"], m["resolution"]) == (42, 6, 6, 0.1)
    assert m["sources"] == {"free_thresh": "yaml", "occupied_thresh": "yaml", "negate": "yaml", "unknown": "default",
                            "resolution": "yaml", "origin": "yaml"}
    out2 = strict_json(run_cli("solve", y, "--start", "0,0", "--goal", "5,7", "--json", "--resolution", "0.5",
                               "--origin", "10,20", "--unknown", "free").stdout)
    assert math.isclose(out2["length"], 5 * out["length"], rel_tol=1e-12)
    assert out2["map"]["sources"]["resolution"] == "option" and out2["map"]["nodes"] == 48
    assert out2["destination_world"] == [10 + 7.5 * 0.5, 20 + (6 - 1 - 5 + 0.5) * 0.5]
    text = run_cli("solve", y, "--start", "0,0", "--goal", "5,7").stdout
    assert "42 free, 6 occupied, 6 unknown" in text and "resolution 0.1 m per cell (yaml)" in text


@pytest.mark.parametrize("args, code, fragment", [
    (["--free-thresh", "1.5"], 2, "--free-thresh must be a number in [0, 1]"),
    (["--free-thresh", "0.7"], 2, "thresholds out of order"),
    (["--resolution", "-1"], 2, "--resolution must be a finite number > 0"),
    (["--origin", "1"], 2, "--origin must be written X,Y"),
    (["--unknown", "maybe"], 2, "--unknown must be one of occupied, free"),
])
def test_item12_bad_reading_options(tmp_path, args, code, fragment):
    y, _ = small_ros(tmp_path)
    res = run_cli("solve", y, "--start", "0,0", "--goal", "5,7", *args)
    assert res.returncode == code and fragment in " ".join(res.stderr.split()), res.stderr
    assert "Traceback" not in res.stderr


def test_item12_options_that_do_not_apply_are_refused(tmp_path):
    m = tmp_path / "m.map"
    m.write_text("type octile\nheight 2\nwidth 3\nmap\n...\n...\n")
    res = run_cli("cover", m, "--start", "0,0", "--negate")
    assert res.returncode == 2 and "MovingAI .map has no grey levels" in res.stderr
    g = tmp_path / "g.txt"
    g.write_text("0 1 1\n")
    res = run_cli("solve", g, "--start", "0", "--goal", "1", "--resolution", "0.05")
    assert res.returncode == 2 and "is an edge list" in res.stderr
    Image.fromarray(np.full((3, 3), 255, np.uint8)).save(tmp_path / "p.png")
    res = run_cli("solve", tmp_path / "p.png", "--start", "0,0", "--goal", "2,2", "--origin", "1,2")
    assert res.returncode == 2 and "needs --resolution" in res.stderr


def test_item12_options_on_every_map_command():
    from biasedmin.cli import app

    try:
        from typer.main import get_command
    except ImportError:  # pragma: no cover
        pytest.skip("typer without get_command")
    group = get_command(app)
    for name in ("solve", "simulate", "cover"):
        opts = {o for p in group.commands[name].params for o in p.opts}
        assert {"--free-thresh", "--occupied-thresh", "--negate", "--resolution", "--unknown", "--origin"} <= opts


# ---------------------------------------------------------------------------------------------- item 15
def test_item15_json_is_strict(tmp_path):
    m = tmp_path / "c.map"
    m.write_text("type octile\nheight 3\nwidth 7\nmap\n.......\n.......\n.......\n")
    # after one round most cells still hold x(0) = inf: today this printed "max_error": Infinity
    res = run_cli("simulate", m, "--goal", "1,0", "--rounds", "1", "--json")
    assert res.returncode == 0, res.stderr
    out = strict_json(res.stdout)
    assert out["max_error"] is None and "+inf" in out["max_error_note"]
    # an event that cuts the map in two
    ev = tmp_path / "ev.yaml"
    ev.write_text("- {round: 2, action: block, cells: [[0, 3], [1, 3], [2, 3]]}\n")
    res = run_cli("simulate", m, "--goal", "1,0", "--events", ev, "--rounds", "20", "--json")
    assert res.returncode == 0, res.stderr
    out = strict_json(res.stdout)
    assert out["reachable"] == 9
    if out["max_error"] is None:
        assert out["max_error_note"]


def test_item15_json_helper_replaces_every_non_finite():
    from biasedmin.cli import _json_safe

    obj = {"a": float("inf"), "b": [1.0, float("nan")], "c": {"d": np.float64(-np.inf)}, "e": np.arange(2)}
    out = _json_safe(obj, {})
    json.dumps(out, allow_nan=False)
    assert out["a"] is None and out["b"] == [1.0, None] and out["c"]["d"] is None and out["e"] == [0, 1]
    assert {"a_note", "b_note"} <= set(out) and "d_note" in out["c"] and "NaN" in out["b_note"]


# ---------------------------------------------------------------------------------------------- item 16
def test_item16_world_coordinates_and_units(tmp_path):
    y, px = small_ros(tmp_path)
    out = strict_json(run_cli("solve", y, "--start", "0,0", "--goal", "5,7", "--json").stdout)
    rows = px.shape[0]
    ox, oy, res = -1.5, 2.0, 0.1   # the YAML's origin: lower-left corner of the lower-left pixel
    want = [[ox + (c + 0.5) * res, oy + (rows - 1 - r + 0.5) * res] for r, c in out["path"]]
    np.testing.assert_allclose(out["path_world"], want, rtol=0, atol=1e-12)
    assert out["destination_world"] == out["path_world"][-1]
    assert (out["length_unit"], out["world_unit"], out["world_frame"]) == ("m", "m", "map")
    # the bottom-left pixel's centre is half a cell from the origin
    assert math.isclose(out["path_world"][-1][1], oy + (rows - 1 - 5 + 0.5) * res)
    g = tmp_path / "g.txt"
    g.write_text("0 1 2.5\n1 2 1\n")
    out = strict_json(run_cli("solve", g, "--start", "0", "--goal", "2", "--json").stdout)
    assert out["length_unit"] == "weight units" and "path_world" not in out
    Image.fromarray(np.full((3, 4), 255, np.uint8)).save(tmp_path / "p.png")
    out = strict_json(run_cli("solve", tmp_path / "p.png", "--start", "0,0", "--goal", "2,3", "--json").stdout)
    assert out["length_unit"] == "cells" and "path_world" not in out and out["map"]["origin"] is None


# ---------------------------------------------------------------------------------------------- item 19
def test_item19_edge_list_image_is_drawn(tmp_path):
    g = tmp_path / "g.txt"
    g.write_text("0 1 1\n1 2 1\n0 3 4\n3 2 1\n4 5 1\n")
    out = tmp_path / "g.png"
    res = run_cli("solve", g, "--start", "0", "--goal", "2", "--image", out)
    assert res.returncode == 0, res.stderr
    assert "Traceback" not in res.stderr
    im = Image.open(out)
    assert im.format == "PNG" and im.size[0] >= 600
    rgb = np.asarray(im.convert("RGB")).reshape(-1, 3).astype(int)
    red = (rgb[:, 0] > 180) & (rgb[:, 1] < 80) & (rgb[:, 2] < 80)    # the highlighted path
    assert red.sum() > 200
    assert not list(tmp_path.glob(".*partial*"))


def test_item19_large_graph_refused_up_front(tmp_path):
    from biasedmin.viz.graphs import MAX_DRAW_NODES

    g = tmp_path / "chain.txt"
    n = MAX_DRAW_NODES + 1
    g.write_text("".join(f"{i} {i + 1} 1\n" for i in range(n - 1)))
    res = run_cli("solve", g, "--start", "0", "--goal", str(n - 1), "--image", tmp_path / "c.png")
    assert res.returncode == 3 and "OutputError" in res.stderr and f"at most {MAX_DRAW_NODES} nodes" in res.stderr
    assert not (tmp_path / "c.png").exists() and "length" not in res.stdout


def test_item19_layout_is_a_good_drawing():
    """The stress layout puts graph neighbours closer than non-neighbours (a grid graph keeps its shape)."""
    from biasedmin.viz.graphs import graph_layout

    grid = bm.GridMap(np.ones((5, 6), bool), connectivity=4).graph()
    pos = graph_layout(grid)
    d = np.sqrt(((pos[:, None] - pos[None]) ** 2).sum(-1))
    cells = np.argwhere(np.ones((5, 6), bool))
    manhattan = np.abs(cells[:, None] - cells[None]).sum(-1)
    iu = np.triu_indices(len(cells), 1)
    assert np.corrcoef(d[iu], manhattan[iu])[0, 1] > 0.95


# ---------------------------------------------------------------------------------------------- item 28
def test_item28_io_messages_keep_their_values(tmp_path):
    px = np.full((3, 3), 254, np.uint8)
    y = ros_map(tmp_path, px)
    y.write_text(y.read_text().replace("image: m.pgm", "image: ."))
    res = run_cli("solve", y, "--start", "0,0", "--goal", "1,1")
    assert res.returncode == 3 and "is a folder" in res.stderr and "not found" not in res.stderr, res.stderr
    y = ros_map(tmp_path, px, name="o")
    y.write_text(y.read_text().replace("origin: [-1.5, 2.0, 0.0]", "origin: [0.0, 0.0]"))
    res = run_cli("solve", y, "--start", "0,0", "--goal", "1,1")
    assert res.returncode == 3
    assert "three numbers (x, y, yaw), got [0.0, 0.0]" in " ".join(res.stderr.split()), res.stderr
    # an edge list's bad weight names the line and the edge
    g = tmp_path / "g.txt"
    g.write_text("0 1 1\n1 2 heavy\n")
    res = run_cli("solve", g, "--start", "0", "--goal", "2")
    assert res.returncode == 3 and "g.txt:2: weight must be a number, got 'heavy' (edge 1 2)" in res.stderr
    # a value in square brackets (a file name here) is printed as written, not eaten as markup
    res = run_cli("solve", tmp_path / "[plan].map", "--start", "0,0", "--goal", "1,1")
    assert res.returncode == 3 and "[plan].map" in res.stderr, res.stderr
