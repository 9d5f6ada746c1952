"""Issue 17, figures and reports: cut-off cells (13), unsettled simulations (14), the plan kept (18),
GIF/MP4 timing and frame annotations (24), the path and lossy-links figures (29), units on figures (16).

Files are read back (PIL for GIF frames and durations, imageio for the MP4's frame rate); figures are
inspected through the matplotlib Figure objects they were saved from.
"""

from __future__ import annotations

import json
import math
import re
import warnings
from pathlib import Path

import numpy as np
import pytest
from helpers import colourbars, run_cli, strict_json
from PIL import Image
from scipy import ndimage
from scipy.sparse.csgraph import shortest_path

import biasedmin as bm
from biasedmin import protocol

pytest.importorskip("matplotlib")
pytest.importorskip("imageio")




def gif_frames(path: Path) -> tuple[list[np.ndarray], list[int]]:
    im = Image.open(path)
    frames, durations = [], []
    for k in range(im.n_frames):
        im.seek(k)
        durations.append(im.info.get("duration", 0))
        frames.append(np.asarray(im.convert("RGB")))
    return frames, durations


def near(img: np.ndarray, rgb, tol: int = 4) -> np.ndarray:
    return np.all(np.abs(img.astype(int) - np.asarray(rgb)) <= tol, axis=-1)


# ----------------------------------------------------------------------------- maps
def _door_png(tmp_path: Path) -> tuple[Path, np.ndarray]:
    free = np.ones((12, 20), bool)
    free[:, 10] = False
    free[5, 10] = True  # one door in the middle wall
    p = tmp_path / "door.png"
    Image.fromarray(np.where(free, 255, 0).astype(np.uint8)).save(p)
    return p, free


def _cut_reference(free: np.ndarray, goal: tuple[int, int]) -> np.ndarray:
    """Free cells in no 8-connected component holding the goal (scipy labelling; the map has no diagonal
    shortcut across the wall column, so 8- and 4-connected components agree)."""
    lab, _ = ndimage.label(free, structure=np.ones((3, 3)))
    return free & (lab != lab[goal])


def test_item13_cut_off_cells_counted_inf_and_out_of_the_colour_scale(tmp_path):
    door, free = _door_png(tmp_path)
    ev = tmp_path / "cut.json"
    ev.write_text(json.dumps([{"at": 0.002, "action": "block", "cells": [[5, 10]]}]))
    out = run_cli("simulate", door, "--goal", "5,2", "--events", ev, "--eps", "1e-4", "--t-end", "0.01", "--json",
                  "--video", tmp_path / "v.gif", "--frames", "21", cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    res = strict_json(out.stdout)
    after = free.copy()
    after[5, 10] = False
    cut = _cut_reference(after, (5, 2))
    assert res["cut_off"] == int(cut.sum()) == 108
    assert res["converged_scope"] == "cells that reach a destination"
    # the cells that reach the goal are at rest, exact; the cut-off ones rise: not converged, and said so
    assert res["at_rest"] is True and res["max_error"] == 0.0
    assert res["converged"] is False and "108 cells are cut off" in out.stderr
    assert res["events"][0]["cut_off"] == 108
    # the last frame: the cut-off cells are drawn grey (striped), not in the colour scale; walls stay dark
    frames, _ = gif_frames(tmp_path / "v.gif")
    from biasedmin.viz._frames import CUT_RGB, CUT_STRIPE

    last = frames[-1]
    grey = (near(last, CUT_RGB) | near(last, CUT_STRIPE)).sum()
    wall = near(last, (40, 40, 40)).sum()  # 12 wall cells (door shut) + a legend swatch
    assert wall > 0 and 7 < grey / wall < 10  # 108 cut-off cells for 12 wall cells


def test_item13_library_cut_off_mask_and_inf_field():
    free = np.ones((6, 9), bool)
    free[:, 4] = False
    free[2, 4] = True
    grid = bm.GridMap(free, connectivity=4)
    net = bm.Consensus(grid, [(2, 0)], mode="continuous", x0="random", eps=1.0)
    net.run_until_converged()
    net.block([(2, 4)])
    net.run(t_end=net.time + 50.0)
    after = free.copy()
    after[2, 4] = False
    ref = _cut_reference(after, (2, 0))
    assert (net.cut_off == ref).all() and ref.sum() == 24
    f = net.field()
    assert np.isinf(f.distances[ref]).all() and f.info["cut_off"] == 24
    assert np.isfinite(net.states[ref]).all() and net.states[ref].min() > 20  # rising, not at rest
    assert net.error() == pytest.approx(0.0, abs=1e-6)  # error: only over cells that reach the destination


def test_item13_rising_cells_stay_out_of_the_snapshot_colour_scale(tmp_path, saved_figs):
    from biasedmin.viz import maps

    grid = bm.GridMap(np.ones((5, 8), bool), connectivity=4)
    d = bm.solve(grid, [(2, 0)]).distances
    cut = np.zeros((5, 8), bool)
    cut[:, 6:] = True
    states = np.where(cut, 1e6, d)[None].repeat(2, axis=0)  # rising values far above every distance
    maps.snapshots_figure(grid, np.array([0.0, 1.0]), states, tmp_path / "s.png", cut_off=cut[None].repeat(2, 0))
    (cb,) = colourbars(saved_figs[-1])
    assert cb.get_ylim()[1] == pytest.approx(d[~cut].max())
    labels = [t.get_text() for t in saved_figs[-1].legends[0].get_texts()]
    assert "cut off (rising)" in labels


# ----------------------------------------------------------------------------- item 14
def test_item14_simulate_warns_with_residual_and_needed_end_time():
    chain = bm.Graph.from_edges(range(30), range(1, 31))
    with pytest.warns(bm.ConvergenceWarning, match=r"residual max\|e_i\| = [\d.]+ .* about eps \* \(D \+ 3.8"):
        traj = bm.simulate(chain, 0, eps=1e3, t_end=5.0, x0="zeros")
    assert not traj.converged
    leaders = np.zeros(31, bool)
    leaders[0] = True
    e = protocol.residual(chain, traj.final, leaders)
    assert traj.final_residual == pytest.approx(np.abs(e[np.isfinite(e)]).max(), rel=1e-9) and traj.final_residual > 0.5
    D = 30  # hops of the chain (distances 0..30, unit weights)
    assert traj.info["t_needed"] == pytest.approx(1e3 * (D + 3.8 * math.sqrt(D)))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ok = bm.simulate(chain, 0, eps=1e-3, t_end=0.2, x0="zeros")  # 200 eps > D + 3.8 sqrt(D) + margin
    assert ok.converged and ok.final_residual <= 1e-3


def _maze_png(tmp_path: Path) -> Path:
    g = bm.datasets.maze(11, 11, seed=3)
    p = tmp_path / "maze.png"
    Image.fromarray(np.where(g.free, 255, 0).astype(np.uint8)).save(p)
    return p


def test_item14_cli_unsettled_simulation_warns_reports_and_strict_exits_5(tmp_path):
    maze = _maze_png(tmp_path)
    out = run_cli("simulate", maze, "--goal", "9,9", "--eps", "1e6", "--t-end", "0.05", "--json")
    assert out.returncode == 0, out.stderr
    assert "warning" in out.stderr and "--t-end" in out.stderr and len(out.stderr.strip().splitlines()) <= 3
    res = strict_json(out.stdout)
    assert res["converged"] is False and res["residual"] > 0.1 and res["residual"] == res["residuals"][-1]
    assert res["t_needed"] > 1e6
    text = run_cli("simulate", maze, "--goal", "9,9", "--eps", "1e6", "--t-end", "0.05")
    assert text.returncode == 0 and "NOT settled" in text.stdout
    strict = run_cli("simulate", maze, "--goal", "9,9", "--eps", "1e6", "--t-end", "0.05", "--strict", "--json",
                     "--image", tmp_path / "s.png")
    assert strict.returncode == 5, strict.stderr
    assert "ConvergenceError" in strict.stderr and "residual" in strict.stderr and strict.stdout == ""
    assert not (tmp_path / "s.png").exists()
    settled = run_cli("simulate", maze, "--goal", "9,9", "--eps", "1e-3", "--t-end", "0.2", "--strict", "--json")
    assert settled.returncode == 0 and strict_json(settled.stdout)["converged"] is True


# ----------------------------------------------------------------------------- item 18
def _guard_map(tmp_path: Path) -> Path:
    """A small cluttered map (where the old overlap guard used to return the paper's plan)."""
    free = np.random.default_rng(49).random((12, 14)) > 0.29
    p = tmp_path / "clutter.png"
    Image.fromarray(np.where(free, 255, 0).astype(np.uint8)).save(p)
    return p


def test_item18_cover_names_the_plan_kept(tmp_path, saved_figs):
    from typer.testing import CliRunner

    from biasedmin import cli

    m = _guard_map(tmp_path)
    grid = bm.io.read_map(m)
    grid = bm.GridMap(grid.free, connectivity=4)
    paper = bm.cover(grid, (0, 0), policy="paper")
    # the overlap guard is gone (cover minimises the time T): its flag is refused, not ignored
    off = run_cli("cover", m, "--start", "0,0", "--connectivity", "4", "--no-overlap-guard", "--json")
    assert off.returncode == 2 and "no longer exist" in off.stderr, off.stderr
    on = run_cli("cover", m, "--start", "0,0", "--connectivity", "4", "--json")
    met = strict_json(on.stdout)["metrics"]
    assert met["planner"] in met["candidates"] and met["time_s"] == pytest.approx(min(met["candidates"].values()))
    assert met["time_s"] <= paper.metrics["time_s"] * (1 + 1e-12)
    text = run_cli("cover", m, "--start", "0,0", "--connectivity", "4")
    assert f"plan: {met['planner']})" in " ".join(text.stdout.split())  # the console may wrap a long name
    # the figure's title names the plan kept, not the policy asked for
    res = CliRunner().invoke(cli.app, ["cover", str(m), "--start", "0,0", "--connectivity", "4", "--image",
                                       str(tmp_path / "c.png")])
    assert res.exit_code == 0, res.output
    titles = " ".join(a.get_title() for a in saved_figs[-1].axes)
    assert f"plan {met['planner']!r}" in titles


# ----------------------------------------------------------------------------- item 24
def test_item24_simulate_gif_and_mp4_timing_stamps_colour_bar_markers(tmp_path):
    import imageio.v3 as iio

    maze = _maze_png(tmp_path)
    for name in ("w.gif", "w.mp4"):
        out = run_cli("simulate", maze, "--goal", "9,9", "--eps", "1e-3", "--t-end", "0.1", "--json", "--video",
                      tmp_path / name, "--frames", "12")
        assert out.returncode == 0, out.stderr
    frames, durations = gif_frames(tmp_path / "w.gif")
    assert len(frames) >= 10 and all(d > 0 for d in durations) and durations[0] == 50  # 20 fps
    assert iio.immeta(tmp_path / "w.mp4")["fps"] == pytest.approx(20.0)
    first, mid = frames[0], frames[len(frames) // 2]
    assert (first[:30] != mid[:30]).any()  # the time stamp in the header changes
    assert near(mid, (255, 127, 14), 6).sum() > 20  # the destination marker (orange)
    # the colour bar spans viridis from its bottom (purple) to its top (yellow) in every frame
    assert near(first, (253, 231, 37), 12).sum() > 15 and near(first, (68, 1, 84), 12).sum() > 15


def test_item24_every_video_writer_has_real_frame_durations(tmp_path):
    """The demo's maze_wave.gif (maps.wave_video), the coverage video and the door video."""
    from biasedmin.viz import dynamics, maps

    g = bm.datasets.maze(11, 11, seed=3)
    from biasedmin.maze import simulate_maze

    traj, _, fr = simulate_maze(g, [(9, 9)], eps=1e-3, t_end=0.05, snapshots=2, frames=6)
    maps.wave_video(g, traj.states[fr], tmp_path / "maze_wave.gif", fps=12, times=traj.times[fr], goals=[(9, 9)],
                    start=(1, 1))
    _, dur = gif_frames(tmp_path / "maze_wave.gif")
    assert len(dur) == 6 and all(d == 80 for d in dur)  # 12 fps: GIF delays are whole centiseconds
    from biasedmin.viz.coverage import _clock, coverage_video

    plan = bm.cover(bm.GridMap(np.ones((6, 8), bool), connectivity=4), (0, 0))
    coverage_video(plan, tmp_path / "cover.gif", frames=8, fps=10)
    frames, dur = gif_frames(tmp_path / "cover.gif")
    assert len(frames) >= 8 and all(d >= 100 for d in dur)
    assert _clock(plan)[-1] == pytest.approx(plan.metrics["time_s"])  # the stamps' clock ends at the estimate
    dynamics.door_video(dynamics.demo_maze(11, 11, seed=1), (1, 1), (9, 9), tmp_path / "door.gif",
                        frames_per_phase=2, fps=5)
    _, dur = gif_frames(tmp_path / "door.gif")
    assert all(d >= 200 for d in dur)


# ----------------------------------------------------------------------------- item 29 and 16
def test_item29_path_figure_colour_bar_markers_and_units(tmp_path, saved_figs):
    from biasedmin.viz import maps

    for res, unit in ((1.0, "[cells]"), (0.05, "[m]")):
        grid = bm.GridMap(np.ones((9, 9), bool), connectivity=8, resolution=res)
        field = bm.solve(grid, [(8, 8), (0, 8)])
        maps.path_figure(grid, field, field.path((0, 0)), [(8, 8), (0, 8)], tmp_path / f"p{res}.png")
        fig = saved_figs[-1]
        (cb,) = colourbars(fig)
        assert unit in cb.get_ylabel() and cb.get_ylim()[1] == pytest.approx(np.nanmax(field.distances))
        ax = fig.axes[0]
        assert ("cells of 0.05 m" if res != 1.0 else "[cells]") in ax.get_xlabel()
        marks = [c for c in ax.collections if len(c.get_sizes())]
        assert marks and all(c.get_sizes().min() >= 120 and not c.get_clip_on() for c in marks)
        assert re.search(rf"length [\d.]+ {unit.strip('[]')},", ax.get_title())


def test_item29_lossy_links_figure_colours_unreached_cells_and_names_what_happened(tmp_path, saved_figs):
    from typer.testing import CliRunner

    from biasedmin import cli
    from biasedmin.viz._frames import INF_RGB

    door, free = _door_png(tmp_path)
    out = run_cli("simulate", door, "--goal", "5,2", "--loss", "0.3", "--rounds", "40", "--image",
                  tmp_path / "lossy.png", "--json")
    assert out.returncode == 0, out.stderr
    png = np.asarray(Image.open(tmp_path / "lossy.png").convert("RGB"))
    assert near(png, INF_RGB, 2).sum() > 1000  # x(0) = inf: the cells not reached yet have their own colour
    res = CliRunner().invoke(cli.app, ["simulate", str(door), "--goal", "5,2", "--loss", "0.3", "--rounds", "40",
                                       "--image", str(tmp_path / "l2.png")])
    assert res.exit_code == 0, res.output
    fig = saved_figs[-1]
    title = fig.get_suptitle()
    assert "scheduled" not in title and "loss p = 0.3" in title
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "not reached (x = inf)" in labels and "obstacle" in labels
    (cb,) = colourbars(fig)
    assert "[cells]" in cb.get_ylabel()


def test_item16_snapshot_and_coverage_figures_state_units(tmp_path, saved_figs):
    from biasedmin.viz import maps
    from biasedmin.viz.coverage import coverage_figure

    grid = bm.GridMap(np.ones((6, 7), bool), connectivity=4, resolution=0.05)
    d = bm.solve(grid, [(0, 0)]).distances
    maps.snapshots_figure(grid, np.array([0.0]), d[None], tmp_path / "s.png", goals=[(0, 0)])
    (cb,) = colourbars(saved_figs[-1])
    assert "distance [m]" in cb.get_ylabel() and "1 cell = 0.05 m" in saved_figs[-1].get_suptitle()
    coverage_figure(bm.cover(grid, (0, 0)), tmp_path / "c.png")
    ax = saved_figs[-1].axes[0]
    assert "cells of 0.05 m" in ax.get_xlabel() and "cells of 0.05 m" in ax.get_ylabel()
    # scipy check of the colour scale's top: the farthest cell's distance, in metres
    n = grid.shape[0] * grid.shape[1]
    r, c = np.divmod(np.arange(n), grid.shape[1])
    adj = (np.abs(r[:, None] - r[None]) + np.abs(c[:, None] - c[None]) == 1) * 0.05
    assert cb.get_ylim()[1] == pytest.approx(shortest_path(adj, indices=0).max())
