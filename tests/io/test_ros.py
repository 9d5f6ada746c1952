"""ROS map_server maps read with Nav2's exact semantics; the turtlebot3 map; bad YAML."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

import biasedmin as bm


def _ros(tmp_path, pixels, yaml_extra="", mode_img="L", name="map.pgm", **keys):
    img = tmp_path / name
    Image.fromarray(np.asarray(pixels, dtype=np.uint8), mode=mode_img).save(img)
    vals = {"image": name, "resolution": 0.05, "origin": "[-1.0, -2.0, 0.0]", "negate": 0,
            "occupied_thresh": 0.65, "free_thresh": 0.196}
    vals.update(keys)
    text = "".join(f"{k}: {v}\n" for k, v in vals.items() if v is not None) + yaml_extra
    y = tmp_path / "map.yaml"
    y.write_text(text)
    return y


def _nav2_trinary(v, negate=False, occ_th=0.65, free_th=0.196):
    """Independent per-pixel reimplementation of nav2_map_server's trinary rule (scalar Python floats)."""
    shade = v / 255.0
    occ = shade if negate else 1.0 - shade
    return 100 if occ_th < occ else (0 if occ < free_th else -1)


def test_turtlebot3_counts(shared_data):
    y = shared_data / "rosmaps" / "turtlebot3_navigation2" / "map.yaml"
    m = bm.io.read_ros_occupancy(y)
    occ = m.occupancy
    assert occ.shape == (384, 384) and m.resolution == 0.05 and m.origin == (-10.0, -10.0, 0.0)
    assert (int((occ == 0).sum()), int((occ == 100).sum()), int((occ == -1).sum())) == (7939, 795, 138722)
    raw = np.asarray(Image.open(m.image))
    lut = np.array([_nav2_trinary(v) for v in range(256)])
    np.testing.assert_array_equal(occ, lut[raw])
    assert lut[205] == -1 and lut[254] == 0 and lut[0] == 100  # 205 is unknown only by the 4th decimal
    g = bm.io.read_ros(y)
    assert g.n_free == 7939 and g.resolution == 0.05 and g.origin == (-10.0, -10.0)
    assert bm.io.read_ros(y, unknown="free").n_free == 7939 + 138722
    assert bm.GridMap.from_ros(y).n_free == bm.io.read_map(y).n_free == 7939


def test_world_cell_round_trip(shared_data):
    g = bm.io.read_ros(shared_data / "rosmaps" / "turtlebot3_navigation2" / "map.yaml")
    cells = np.argwhere(np.ones(g.shape, bool))[::97]
    xy = g.cell_to_world(cells)
    np.testing.assert_array_equal(g.world_to_cell(xy), cells)
    # the lower-left pixel (last row, col 0) has its lower-left corner at the origin
    np.testing.assert_allclose(g.cell_to_world((383, 0)), [-10 + 0.025, -10 + 0.025])
    np.testing.assert_array_equal(g.world_to_cell([-10 + 1e-9, -10 + 1e-9]), [383, 0])
    np.testing.assert_array_equal(g.world_to_cell([-10 + 384 * 0.05 - 1e-9, -10 + 384 * 0.05 - 1e-9]), [0, 383])


def test_ros_distances_in_metres(shared_data):
    g = bm.io.read_ros(shared_data / "rosmaps" / "turtlebot3_navigation2" / "map.yaml")
    f = bm.solve(g, (200, 200))
    assert f.distance((190, 190)) == pytest.approx(10 * np.sqrt(2) * 0.05)


def test_trinary_negate_and_thresholds(tmp_path):
    px = np.arange(256, dtype=np.uint8).reshape(16, 16)
    for negate in (0, 1):
        m = bm.io.read_ros_occupancy(_ros(tmp_path, px, negate=negate))
        exp = np.array([_nav2_trinary(v, bool(negate)) for v in range(256)]).reshape(16, 16)
        np.testing.assert_array_equal(m.occupancy, exp)
    m = bm.io.read_ros_occupancy(_ros(tmp_path, px, negate="true"))
    assert m.negate is True


def test_row0_is_top(tmp_path):
    px = np.full((3, 2), 254, np.uint8)
    px[0, 0] = 0
    g = bm.io.read_ros(_ros(tmp_path, px))
    assert not g.free[0, 0] and g.free[2, 0]
    np.testing.assert_allclose(g.cell_to_world((0, 0)), [-1.0 + 0.025, -2.0 + 2.5 * 0.05])


def test_scale_and_raw_modes(tmp_path):
    px = np.arange(256, dtype=np.uint8).reshape(16, 16)
    m = bm.io.read_ros_occupancy(_ros(tmp_path, px, mode="scale"))
    for v in (0, 100, 180, 205, 230, 254):
        occ = 1 - v / 255
        exp = 100 if 0.65 < occ else (0 if occ < 0.196 else int(np.rint((occ - 0.196) / (0.65 - 0.196) * 100)))
        assert m.occupancy.ravel()[v] == exp
    r = bm.io.read_ros_occupancy(_ros(tmp_path, px, mode="raw"))
    np.testing.assert_array_equal(r.occupancy.ravel(), np.where(np.arange(256) <= 100, np.arange(256), -1))


def test_alpha(tmp_path):
    rgba = np.zeros((1, 3, 4), np.uint8)
    rgba[..., :3] = 254
    rgba[0, :, 3] = [255, 0, 128]
    y = _ros(tmp_path, rgba, mode_img="RGBA", name="a.png")
    tri = bm.io.read_ros_occupancy(y).occupancy.ravel()
    # trinary: alpha averaged in: shade = (3*254 + a) / 1020
    exp = [_nav2_trinary((3 * 254 + a) / 4) for a in (255, 0, 128)]
    assert tri.tolist() == exp
    sc = bm.io.read_ros_occupancy(_ros(tmp_path, rgba, mode_img="RGBA", name="a.png", mode="scale")).occupancy
    assert sc.ravel().tolist() == [0, -1, -1]


@pytest.mark.parametrize("change, match", [
    (dict(resolution=None), "missing key.*resolution"),
    (dict(image=None, negate=None), "missing key.*image.*negate"),
    (dict(image="nothere.pgm"), "not found"),
    (dict(free_thresh=0.7), "out of order"),
    (dict(occupied_thresh=1.5), "out of order"),
    (dict(resolution=-1), "resolution"),
    (dict(resolution="abc"), "number"),
    (dict(origin="[1, 2]"), "origin"),
    (dict(negate=3), "negate"),
    (dict(mode="fancy"), "mode"),
])
def test_bad_yaml(tmp_path, change, match):
    y = _ros(tmp_path, np.full((2, 2), 254), **change)
    with pytest.raises(bm.MapFormatError, match=match) as err:
        bm.io.read_ros(y)
    assert str(y) in str(err.value)


def test_yaml_syntax_and_garbage(tmp_path):
    y = tmp_path / "bad.yaml"
    y.write_text("image: map.pgm\nresolution: [0.05\nnegate: 0\n")
    with pytest.raises(bm.MapFormatError, match="invalid YAML") as err:
        bm.io.read_ros(y)
    assert err.value.line is not None
    y.write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00garbage")
    with pytest.raises(bm.MapFormatError):
        bm.io.read_ros(y)
    y.write_text("- just\n- a list\n")
    with pytest.raises(bm.MapFormatError, match="mapping"):
        bm.io.read_ros(y)
    (tmp_path / "e.yaml").write_text("")
    with pytest.raises(bm.MapFormatError, match="empty"):
        bm.io.read_ros(tmp_path / "e.yaml")
    with pytest.raises(bm.MapFormatError, match="unknown="):
        bm.io.read_ros(y, unknown="maybe")


def test_image_relative_to_yaml(tmp_path, monkeypatch):
    sub = tmp_path / "maps"
    sub.mkdir()
    _ros(sub, np.full((2, 2), 254))
    monkeypatch.chdir(tmp_path)
    assert bm.io.read_ros("maps/map.yaml").n_free == 4
