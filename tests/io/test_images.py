"""Image maps (PNG, PGM, BMP, JPEG; grey, colour, alpha), read_map dispatch and the writers."""

from __future__ import annotations

import json

import numpy as np
import pytest
from PIL import Image

import biasedmin as bm


@pytest.fixture
def grey():
    img = np.full((6, 8), 255, np.uint8)
    img[2, 1:7] = 0
    img[4, 3] = 100
    img[0, 0] = 200
    return img


@pytest.mark.parametrize("suffix", [".png", ".pgm", ".bmp"])
def test_lossless_formats(tmp_path, grey, suffix):
    f = tmp_path / f"m{suffix}"
    Image.fromarray(grey).save(f)
    g = bm.io.read_image(f)
    p = (255.0 - grey) / 255.0  # map_server's occupancy; free below 0.196, occupied above 0.65, else unknown
    np.testing.assert_array_equal(g.free, p < 0.196)
    assert bm.io.read_map(f).n_free == g.n_free == bm.GridMap.from_image(f).n_free
    np.testing.assert_array_equal(bm.io.read_image(f, unknown="free").free, p <= 0.65)
    np.testing.assert_array_equal(bm.io.read_image(f, threshold=150).free, grey > 150)
    np.testing.assert_array_equal(bm.io.read_image(f, invert=True).free, grey / 255.0 < 0.196)


def test_jpeg_and_colour(tmp_path, grey):
    f = tmp_path / "m.jpg"
    Image.fromarray(grey).convert("RGB").save(f, quality=95)
    np.testing.assert_array_equal(bm.io.read_image(f).free, (255.0 - grey) / 255.0 < 0.196)
    rgb = np.zeros((1, 3, 3), np.uint8)
    rgb[0, 0] = [255, 255, 255]
    rgb[0, 1] = [255, 0, 0]      # mean 85: p = 0.67 -> occupied
    rgb[0, 2] = [255, 255, 0]    # mean 170: p = 0.33 -> unknown
    f2 = tmp_path / "c.png"
    Image.fromarray(rgb).save(f2)
    assert bm.io.read_image(f2).free.tolist() == [[True, False, False]]
    assert bm.io.read_image(f2, unknown="free").free.tolist() == [[True, False, True]]


def test_alpha_blocks_transparent(tmp_path):
    rgba = np.full((1, 2, 4), 255, np.uint8)
    rgba[0, 1, 3] = 0
    f = tmp_path / "a.png"
    Image.fromarray(rgba).save(f)
    assert bm.io.read_image(f).free.tolist() == [[True, False]]


def test_options_reach_grid(tmp_path, grey):
    f = tmp_path / "m.png"
    Image.fromarray(grey).save(f)
    g = bm.io.read_image(f, connectivity=4, corner_cutting=True, resolution=0.1)
    assert (g.connectivity, g.corner_cutting, g.resolution) == (4, True, 0.1)


def test_bad_images(tmp_path):
    f = tmp_path / "x.png"
    f.write_bytes(b"not an image at all")
    with pytest.raises(bm.MapFormatError, match="not a readable image") as err:
        bm.io.read_image(f)
    assert str(f) in str(err.value)
    (tmp_path / "e.png").write_bytes(b"")
    with pytest.raises(bm.MapFormatError, match="empty"):
        bm.io.read_map(tmp_path / "e.png")
    with pytest.raises(bm.MapFormatError, match="not found"):
        bm.io.read_image(tmp_path / "none.png")
    Image.fromarray(np.zeros((2, 2), np.uint8)).save(tmp_path / "ok.png")
    with pytest.raises(bm.MapFormatError, match="threshold"):
        bm.io.read_image(tmp_path / "ok.png", threshold=300)


@pytest.mark.parametrize("size, match", [("100000 100000", "too large"), ("20000 20000", "too large|truncated"),
                                         ("300 300", "truncated")])
def test_huge_or_truncated_pgm_refused(tmp_path, size, match):
    f = tmp_path / "h.pgm"
    f.write_bytes(b"P5\n" + size.encode() + b"\n255\n\x00\x00")
    with pytest.raises(bm.MapFormatError, match=match):
        bm.io.read_image(f)


def test_all_blocked_grid_solve_error(tmp_path):
    Image.fromarray(np.zeros((2, 2), np.uint8)).save(tmp_path / "b.png")
    g = bm.io.read_image(tmp_path / "b.png")
    assert g.n_free == 0
    with pytest.raises(bm.DestinationError):
        bm.solve(g, (0, 0))
    with pytest.raises(bm.MapFormatError, match="no free cell"):
        bm.io.read_map(tmp_path / "b.png")


def test_writers(tmp_path):
    g = bm.datasets.maze(11, 11, seed=1)
    f = bm.solve(g, (9, 9))
    path = f.path((1, 1))
    npy = bm.io.write_distances(tmp_path / "d.npy", f.distances)
    np.testing.assert_array_equal(np.load(npy), f.distances)
    js = bm.io.write_path(tmp_path / "p.json", path, f.distance((1, 1)), world=g.cell_to_world(path))
    obj = json.loads(js.read_text())
    assert obj["path"] == [list(p) for p in path] and obj["length"] == f.distance((1, 1))
    assert len(obj["world"]) == len(path)
    cs = bm.io.write_path(tmp_path / "p.csv", path)
    lines = cs.read_text().split()
    assert lines[0] == "row,col" and lines[1] == "1,1" and len(lines) == len(path) + 1
    assert not list(tmp_path.glob(".*.tmp"))  # atomic: no temp files left
    src = tmp_path / "in.map"
    src.write_text("x")
    with pytest.raises(bm.OutputError, match="input"):
        bm.io.write_distances(src, f.distances, inputs=[src])
    assert src.read_text() == "x"
    with pytest.raises(bm.OutputError, match="format"):
        bm.io.write_path(tmp_path / "p.xml", path)
    with pytest.raises(bm.OutputError, match="does not exist"):
        bm.io.write_distances(tmp_path / "no" / "d.npy", f.distances)
