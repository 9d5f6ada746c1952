"""Cost maps from files and the command line (issue 21 items 3, 7): ROS-saved costmaps, --costmap, --inflate."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

import biasedmin as bm
from biasedmin.costmap import navfn_cost

YAML = ("image: {img}\nmode: {mode}\nresolution: 0.05\norigin: [1.0, 2.0, 0.0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.25\n")


def _write(tmp_path, pixels, mode, name="c"):
    Image.fromarray(np.asarray(pixels, np.uint8)).save(tmp_path / f"{name}.png")
    (tmp_path / f"{name}.yaml").write_text(YAML.format(img=f"{name}.png", mode=mode))
    return tmp_path / f"{name}.yaml"


def _static(occ):
    # Nav2's StaticLayer::interpretValue written out (unknown tracked, lethal 100, graded values)
    if occ < 0:
        return 255
    if occ >= 100:
        return 254
    return int(occ / 100 * 254)


@pytest.mark.parametrize("mode", ["raw", "scale", "trinary"])
def test_ros_costmap_reads_by_the_yaml_mode(tmp_path, mode):
    pixels = np.array([[0, 40, 99, 100], [160, 200, 230, 255]])
    f = _write(tmp_path, pixels, mode)
    occ = bm.io.read_ros_occupancy(f).occupancy  # map_server's reading of the mode (tested in tests/io)
    grid = bm.io.read_ros_costmap(f)
    want = navfn_cost(np.vectorize(_static)(occ).astype(np.uint8), allow_unknown=False)
    np.testing.assert_array_equal(grid.costs, want)
    assert grid.resolution == 0.05 and grid.origin == (1.0, 2.0)
    if mode == "raw":  # raw: the pixel is the occupancy value
        assert occ[0].tolist() == [0, 40, 99, 100]
        assert grid.costs[0].tolist() == [50.0, math.floor(50 + 0.8 * 101), math.floor(50 + 0.8 * 251), math.inf]
    if mode == "trinary":
        assert set(np.unique(grid.costs[np.isfinite(grid.costs)])) <= {50.0}


def test_load_map_costmap_and_inflate_options(tmp_path):
    free = np.full((20, 30), 254, np.uint8)
    free[:, 14] = 0  # a wall with a door
    free[8:12, 14] = 254
    f = _write(tmp_path, free, "trinary", "walls")
    plain = bm.io.load_map(f).grid
    inflated = bm.io.load_map(f, bm.io.MapReadOptions(inflate=0.3)).grid
    np.testing.assert_array_equal(inflated.costs, plain.inflate(0.3).costs)
    r = bm.io.load_map(f, bm.io.MapReadOptions(costmap=True, inflate=0.3))
    assert r.summary["costmap"] and r.summary["inflate"] == 0.3 and "costmap" in r.describe()
    with pytest.raises(bm.ParameterError, match="inflate must be"):
        bm.io.MapReadOptions(inflate=-1.0)
    m = tmp_path / "t.map"
    m.write_text("type octile\nheight 1\nwidth 3\nmap\n...\n")
    with pytest.raises(bm.ParameterError, match="MovingAI"):
        bm.io.load_map(m, bm.io.MapReadOptions(costmap=True))


def _cli(*args):
    out = subprocess.run([sys.executable, "-m", "biasedmin", *map(str, args)], capture_output=True, text=True,
                         timeout=300)
    return out


def test_cli_costmap_and_inflate(tmp_path):
    grey = np.full((16, 24), 254, np.uint8)
    grey[4:12, 8:16] = 120  # an expensive patch in the middle
    f = _write(tmp_path, grey, "scale")
    out = _cli("solve", f, "--costmap", "--start", "8,1", "--goal", "8,22", "--json", "--image", tmp_path / "p.png")
    assert out.returncode == 0, out.stderr
    res = json.loads(out.stdout)
    grid = bm.io.read_ros_costmap(f)
    field = bm.solve(grid, (8, 22))
    assert res["length"] == pytest.approx(field.distance((8, 1)), rel=1e-12)
    assert res["length_unit"] == "cost x m" and (tmp_path / "p.png").stat().st_size > 0
    assert not any(8 <= c < 16 and 5 <= r < 11 for r, c in res["path"])  # it goes round the patch
    out = _cli("solve", f, "--inflate", "0.1", "--start", "8,1", "--goal", "8,22", "--json")
    assert out.returncode == 0, out.stderr
    want = bm.io.read_ros(f).inflate(0.1)
    assert json.loads(out.stdout)["length"] == pytest.approx(bm.solve(want, (8, 22)).distance((8, 1)), rel=1e-12)
    edges = tmp_path / "g.txt"
    edges.write_text("0 1 1.0\n")
    out = _cli("solve", edges, "--costmap", "--start", "0", "--goal", "1")
    assert out.returncode != 0 and "--costmap" in out.stderr + out.stdout


def test_figures_show_the_cost_layer(tmp_path):
    from biasedmin.viz.maps import cost_unit, map_figure, path_figure

    rng = np.random.default_rng(0)
    costs = rng.uniform(1, 5, (12, 14))
    costs[5, 3:10] = np.inf
    grid = bm.GridMap(np.ones(costs.shape, bool), costs=costs, resolution=0.1)
    field = bm.solve(grid, (0, 0))
    p = path_figure(grid, field, field.path((11, 13)), [(0, 0)], tmp_path / "p.png")
    m = map_figure(grid, (11, 13), [(0, 0)], tmp_path / "m.png")
    assert cost_unit(grid) == "cost x m"
    with Image.open(p) as a, Image.open(m) as b:
        assert a.size[0] > b.size[0]  # two panels: the cost layer beside the field
