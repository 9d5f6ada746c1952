"""Figures for papers (issue 23 item 7): what each figure says is checked on the saved matplotlib Figure."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import colourbars

import biasedmin as bm

pytest.importorskip("matplotlib")
V = pytest.importorskip("biasedmin.viz.dynamics")
from biasedmin.viz import maps  # noqa: E402


def _titles(fig) -> list[str]:
    return [a.get_title() for a in fig.axes if a.get_title()]


def test_discrete_snapshots_are_titled_in_rounds_and_mark_the_events(tmp_path, saved_figs):
    grid = bm.GridMap(np.ones((5, 8), bool), connectivity=4)
    d = bm.solve(grid, [(2, 0)]).distances
    unreached = np.where(d > 3, np.inf, d)
    cut = np.zeros((2, 5, 8), bool)
    cut[:, :, 6:] = True  # cut off but never reached (inf): not "rising"
    maps.snapshots_figure(grid, np.array([3, 40]), np.stack([unreached, np.where(cut[1], np.inf, d)]),
                          tmp_path / "s.png", goals=[(2, 0)], clock="round", cut_off=cut,
                          events=[(10, "block", [(0, 5), (1, 5)]), (20, "unblock", [(0, 5)])])
    fig = saved_figs[-1]
    titles = _titles(fig)
    assert titles[0] == "round 3" and titles[1] == "round 40\nlast change: unblock at round 20"
    assert not any(" s" in t.split("\n")[0] for t in titles)
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "block (event)" in labels and "unblock (event)" in labels
    assert "not reached (x = inf)" in labels and "cut off (rising)" not in labels  # inf cells are not rising
    assert "obstacle" in labels  # walls have their own entry, unlike unreached cells
    assert len(fig.axes[0].collections) < len(fig.axes[1].collections)  # panel 1 precedes every event
    with pytest.raises(ValueError, match="clock"):
        maps.snapshots_figure(grid, np.array([0.0]), d[None], tmp_path / "t.png", clock="hours")


def test_door_strip_has_six_panels_one_colour_bar_and_a_path(tmp_path, saved_figs):
    info = V.door_video(V.demo_maze(11, 11, seed=1), (1, 1), (9, 9), tmp_path / "door.gif",
                        strip=tmp_path / "strip.png", frames_per_phase=3, fps=2)
    fig = saved_figs[-1]
    panels = [a for a in fig.axes if a.get_images()]
    assert info["strip_panels"] == len(panels) == 6 and len(colourbars(fig)) == 1
    assert all(a.title.get_fontsize() >= 10 for a in panels)
    paths = [ln for a in panels for ln in a.get_lines() if ln.get_label() == "path from the start"]
    assert paths and all(ln.get_linewidth() >= 3 for ln in paths)
    assert "six panels" in V.door_video.__doc__


def _res():
    return {"depth": {"D": [5, 10], "rounds": [6, 11]},
            "delay": {"tau": [0, 1], "D": 10, "uniform_mean": [11, 15], "uniform_min": [11, 13],
                      "uniform_max": [11, 18], "fixed": [11, 22]},
            "gap": {"B": [1, 2], "D": 10, "p_half": [11, 16], "p_zero": [11, 21]},
            "loss": {"p": [0.0, 0.5], "D": 10, "mean": [11, 25], "min": [11, 20], "max": [11, 30]},
            "noise": {"delta": [0.01, 0.1], "w_min": 1.0, "d_max": 50.0, "max_err": [0.2, 2.0],
                      "max_rel": [0.005, 0.05]},
            "changes": {"kinds": ["open door", "block path cell"], "maze": "9x9", "D": 10, "cut_off": [0, 17],
                        "bmc": [5, 1], "poison": [5, 1], "delay": [9, 2], "loss": [12, 3]}}


def test_convergence_figure_labels_every_panel_in_mathtext(tmp_path, saved_figs):
    V.convergence_figure(_res(), tmp_path / "c.png")
    axes = saved_figs[-1].axes
    assert len(axes) == 4
    assert all(a.get_ylabel() and a.get_xlabel() and a.get_title() for a in axes)
    assert [a.get_title()[:3] for a in axes] == ["(a)", "(b)", "(c)", "(d)"]
    assert "$" in axes[1].get_xlabel() and "tau" in axes[1].get_xlabel()  # mathtext, not "tau_max"


def test_noise_figure_has_a_y_label(tmp_path, saved_figs):
    V.noise_figure(_res(), tmp_path / "n.png")
    (ax,) = saved_figs[-1].axes
    assert ax.get_ylabel() and "$" in ax.get_xlabel() and "$" in ax.get_title()


def test_reconvergence_figure_labels_disconnections(tmp_path, saved_figs):
    V.reconvergence_figure(_res(), tmp_path / "r.png")
    (ax,) = saved_figs[-1].axes
    ticks = [t.get_text() for t in ax.get_xticklabels()]
    assert ticks == ["open door", "block path cell\nDISCONNECTS 17 cells"]
    hatched = [p.get_hatch() for p in ax.patches]
    assert hatched.count("///") == 4 and hatched.count(None) == 4  # one bar per variant each
