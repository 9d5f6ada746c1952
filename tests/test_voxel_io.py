"""Voxel map readers (issue 21 item 2): GridMap.from_npy and GridMap.from_image_stack, and their errors."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

import biasedmin as bm


def test_npy_round_trip_free_and_occupied(tmp_path):
    rng = np.random.default_rng(0)
    free = rng.random((3, 4, 5)) > 0.3
    np.save(tmp_path / "free.npy", free)
    np.save(tmp_path / "occ.npy", (~free).astype(np.uint8))
    a = bm.GridMap.from_npy(tmp_path / "free.npy", connectivity=18, resolution=0.1)
    b = bm.GridMap.from_npy(tmp_path / "occ.npy", occupied=True, connectivity=18, resolution=0.1)
    assert np.array_equal(a.free, free) and np.array_equal(b.free, free)
    assert a.connectivity == 18 and a.resolution == 0.1
    assert bm.GridMap.from_npy(tmp_path / "free.npy").connectivity == 26  # default: every neighbour
    np.save(tmp_path / "flat.npy", free[0].astype(np.float32))
    flat = bm.GridMap.from_npy(tmp_path / "flat.npy")
    assert flat.ndim == 2 and flat.connectivity == 8 and np.array_equal(flat.free, free[0])
    assert bm.io.read_npy(tmp_path / "free.npy").shape == (3, 4, 5)


def test_npy_errors(tmp_path):
    with pytest.raises(bm.MapFormatError, match="npy file not found"):
        bm.GridMap.from_npy(tmp_path / "missing.npy")
    np.save(tmp_path / "nan.npy", np.array([[[1.0, np.nan]]]))
    with pytest.raises(bm.MapFormatError, match=r"cell \(0, 0, 1\) is NaN"):
        bm.GridMap.from_npy(tmp_path / "nan.npy")
    np.save(tmp_path / "text.npy", np.array([["a", "b"]]))
    with pytest.raises(bm.MapFormatError, match="booleans or numbers"):
        bm.GridMap.from_npy(tmp_path / "text.npy")
    (tmp_path / "junk.npy").write_bytes(b"not numpy at all")
    with pytest.raises(bm.MapFormatError, match="junk.npy"):
        bm.GridMap.from_npy(tmp_path / "junk.npy")
    np.savez(tmp_path / "two.npz", a=np.ones((2, 2)))
    with pytest.raises(bm.MapFormatError, match="npz"):
        bm.GridMap.from_npy(tmp_path / "two.npz")


def _save(path, grey):
    Image.fromarray(np.asarray(grey, np.uint8)).save(path)
    return path


def test_image_stack_folder_in_natural_order_and_list(tmp_path):
    layers = []
    for k in (1, 2, 10):  # 10 after 2: natural order, not the names' string order
        img = np.full((3, 4), 255, np.uint8)
        img[k % 3, :k % 4 + 1] = 0
        _save(tmp_path / f"slice{k}.png", img)
        layers.append(img > 128)
    (tmp_path / "readme.txt").write_text("not an image")
    grid = bm.GridMap.from_image_stack(tmp_path, connectivity=6, resolution=0.5)
    assert grid.shape == (3, 3, 4) and np.array_equal(grid.free, np.stack(layers))
    listed = bm.GridMap.from_image_stack([tmp_path / "slice10.png", tmp_path / "slice1.png"], connectivity=6)
    assert np.array_equal(listed.free, np.stack([layers[2], layers[0]]))
    # read_image's rules: dark = blocked unless invert; a single threshold
    inv = bm.GridMap.from_image_stack(tmp_path, invert=True, threshold=128)
    assert np.array_equal(inv.free, ~np.stack(layers))
    field = bm.solve(grid, [(0, 2, 3)])
    assert field.distance((2, 2, 3)) == 1.0  # two layers up, half a metre each


def test_image_stack_errors(tmp_path):
    with pytest.raises(bm.MapFormatError, match="folder not found"):
        bm.GridMap.from_image_stack(tmp_path / "nowhere")
    with pytest.raises(bm.MapFormatError, match="no image in the folder"):
        bm.GridMap.from_image_stack(tmp_path)
    with pytest.raises(bm.MapFormatError, match="at least one image"):
        bm.GridMap.from_image_stack([])
    a = _save(tmp_path / "a.png", np.full((3, 4), 255))
    b = _save(tmp_path / "b.png", np.full((4, 4), 255))
    with pytest.raises(bm.MapFormatError, match=r"b.png: image of 4 x 4 pixels in a stack whose first image \(a.png\)"):
        bm.GridMap.from_image_stack(tmp_path)
    with pytest.raises(bm.MapFormatError, match="image stack is a folder"):
        bm.GridMap.from_image_stack(a)
    with pytest.raises(bm.MapFormatError, match="image file not found"):
        bm.GridMap.from_image_stack([a, tmp_path / "c.png"])
    assert b.exists()
