"""The dynamics figures and the door video are written and show what they claim (tiny inputs)."""

from __future__ import annotations

import numpy as np
import pytest

import biasedmin as bm

pytest.importorskip("matplotlib")
pytest.importorskip("imageio")
V = pytest.importorskip("biasedmin.viz.dynamics")


def test_demo_maze_and_door():
    grid = V.demo_maze(15, 15, seed=2)
    assert grid.shape == (15, 15)
    d = bm.solve(grid, (1, 1)).distances
    assert np.all(np.isfinite(d[grid.free]))  # perfect maze: connected
    door, old, new = V.find_door(grid, (1, 1), (13, 13))
    assert not grid.free[door] and new < old
    free = grid.free.copy()
    free[door] = True
    assert bm.solve(bm.GridMap(free), (13, 13)).distance((1, 1)) == pytest.approx(new)


def test_door_video_rounds(tmp_path):
    grid = V.demo_maze(11, 11, seed=1)
    info = V.door_video(grid, (1, 1), (9, 9), tmp_path / "door.gif", strip=tmp_path / "strip.png",
                        frames_per_phase=3, fps=2)
    assert (tmp_path / "door.gif").stat().st_size > 0 and (tmp_path / "strip.png").stat().st_size > 0
    assert set(info["rounds"]) == {"converge", "door_open", "door_closed"}
    assert all(r > 0 for r in info["rounds"].values())
