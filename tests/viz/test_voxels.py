"""The voxel figures (issue 21 item 2): a 3-D path figure and a slice view of a 3-D field."""

from __future__ import annotations

import numpy as np
import pytest
from PIL import Image

import biasedmin as bm
from biasedmin.viz.voxels import path_figure_3d, slice_figure


def _scene():
    free = np.ones((6, 7, 8), bool)
    free[3] = False
    free[3, 1:3, 1:3] = True  # a hole in the slab
    grid = bm.GridMap(free, connectivity=26, resolution=0.5)
    field = bm.solve(grid, [(5, 6, 7)])
    return grid, field, field.path((0, 6, 7))


def _ink(path) -> float:
    """Share of pixels that are not the background white."""
    img = np.asarray(Image.open(path).convert("L"))
    return float((img < 250).mean())


def test_path_figure_3d(tmp_path):
    grid, _field, path = _scene()
    assert any(c[0] == 3 and c[1] < 3 and c[2] < 3 for c in path)  # the path climbs through the hole
    out = path_figure_3d(grid, [path, path[3:]], tmp_path / "p.png", goals=[(5, 6, 7)], max_obstacles=20)
    assert out.exists() and _ink(out) > 0.02


def test_slice_figure(tmp_path):
    grid, field, path = _scene()
    for axis in (0, 1, 2):
        out = slice_figure(field, tmp_path / f"s{axis}.png", axis=axis, path=path)
        assert _ink(out) > 0.1
    assert _ink(slice_figure(field, tmp_path / "mid.png")) > 0.1  # no path: the middle layer


def test_bad_input(tmp_path):
    grid, field, path = _scene()
    flat = bm.solve(bm.GridMap(np.ones((3, 3), bool)), [(0, 0)])
    with pytest.raises(bm.ParameterError, match="needs a 3-D grid"):
        slice_figure(flat, tmp_path / "x.png")
    with pytest.raises(bm.ParameterError, match="axis must be 0"):
        slice_figure(field, tmp_path / "x.png", axis=3)
    with pytest.raises(bm.ParameterError, match="index 9 is outside axis 0"):
        slice_figure(field, tmp_path / "x.png", index=9)
    with pytest.raises(bm.ParameterError, match="needs a 3-D grid"):
        path_figure_3d(flat.model, [], tmp_path / "x.png")
