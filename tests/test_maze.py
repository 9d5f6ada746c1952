"""Maze generator, paper_maze, the maze app, its figures/videos and the solve/simulate commands."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from _gridcheck import octile_length, path_problems
from PIL import Image
from scipy import ndimage
from scipy.sparse.csgraph import dijkstra
from typer.testing import CliRunner

import biasedmin as bm
from biasedmin import cli
from biasedmin.maze import simulate_maze, snapshot_times, solve_maze

SRC = str(Path(__file__).resolve().parents[1] / "src")


def _n_edges4(free):
    return int((free[1:] & free[:-1]).sum() + (free[:, 1:] & free[:, :-1]).sum())


@pytest.mark.parametrize("h, w, c, seed", [(21, 21, 1, 0), (40, 33, 2, 5), (64, 64, 3, 1), (9, 200, 1, 2)])
def test_maze_is_perfect_and_deterministic(h, w, c, seed):
    g = bm.datasets.maze(h, w, corridor=c, seed=seed)
    free = g.free
    assert free.shape == (h, w)
    _, n_comp = ndimage.label(free)
    assert n_comp == 1
    # a perfect maze: the rooms' tree; with 1-wide corridors the free cells themselves form a tree
    if c == 1:
        assert _n_edges4(free) == g.n_free - 1
    np.testing.assert_array_equal(bm.datasets.maze(h, w, corridor=c, seed=seed).free, free)
    assert not np.array_equal(bm.datasets.maze(h, w, corridor=c, seed=seed + 1).free, free)
    pitch = c + 1
    nh, nw = (h - 1) // pitch, (w - 1) // pitch
    assert g.n_free == nh * nw * c * c + (nh * nw - 1) * c


def test_maze_large_and_bad_args():
    m = bm.datasets.maze(1025, 1025, seed=3)
    assert m.n_free == 512 * 512 * 2 - 1
    for bad in [dict(h=2, w=10), dict(h=10, w=10, corridor=0), dict(h=10.5, w=10)]:
        with pytest.raises(bm.ParameterError):
            bm.datasets.maze(**{"w": 10, **bad})


def test_paper_maze():
    grid, start, goals = bm.datasets.paper_maze()
    assert grid.shape == (254, 254) and grid.n_free == bm.datasets.PAPER_MAZE_FREE == 43826
    assert grid.connectivity == 8 and not grid.corner_cutting
    assert len(goals) >= 2 and all(grid.free[g] for g in goals) and grid.free[start]
    np.testing.assert_array_equal(bm.datasets.paper_maze()[0].free, grid.free)
    a = grid.graph().to_scipy()
    ids = grid.node_ids
    ref = dijkstra(a, indices=[ids[g] for g in goals], min_only=True)
    sol = solve_maze(grid, start, goals)
    assert sol.length == pytest.approx(ref[ids[start]], rel=1e-12)
    assert path_problems(grid.free, sol.path) == [] and octile_length(sol.path) == pytest.approx(sol.length)
    assert sol.destination in goals and sol.path[0] == start
    assert np.isfinite(ref).all()  # every free cell reaches a destination


def test_solve_maze_errors():
    g = bm.datasets.maze(11, 11, seed=3)
    with pytest.raises(bm.DestinationError, match="obstacle"):
        solve_maze(g, (0, 0), [(9, 9)])
    with pytest.raises(bm.DestinationError, match="outside"):
        solve_maze(g, (1, 1), [(99, 9)])
    free = np.zeros((5, 5), bool)
    free[1, 1] = free[1, 2] = free[3, 3] = True
    with pytest.raises(bm.UnreachableError):
        solve_maze(bm.GridMap(free), (1, 1), [(3, 3)])


def test_simulate_maze_snapshots():
    g = bm.datasets.maze(15, 15, seed=2)
    traj, snap, frames = simulate_maze(g, [(13, 13)], eps=1e-3, t_end=0.2, snapshots=6, frames=11, seed=4)
    np.testing.assert_allclose(traj.times[snap], np.linspace(0, 0.2, 6))
    assert len(frames) == 11
    exact = bm.solve(g, (13, 13)).distances
    fin = np.isfinite(exact)
    assert np.abs(traj.final[fin] - exact[fin]).max() < 1e-6
    assert not np.allclose(traj.states[snap[0]][fin], exact[fin])  # random start differs from the answer
    t2, _, _ = simulate_maze(g, [(13, 13)], eps=1e-3, t_end=0.2, snapshots=6, seed=4)
    np.testing.assert_array_equal(t2.states[0], traj.states[snap[0]])
    np.testing.assert_allclose(snapshot_times(0.05, [0.05, 0.0]), [0.0, 0.05])
    with pytest.raises(bm.ParameterError):
        snapshot_times(0.05, [0.1])


def test_figures_and_videos(tmp_path):
    from biasedmin.viz import maps

    g = bm.datasets.maze(21, 31, seed=1)
    goals = [(19, 29), (1, 29)]
    sol = solve_maze(g, (1, 1), goals)
    traj, snap, frames = simulate_maze(g, goals, eps=1e-3, t_end=0.06, snapshots=6, frames=8)
    outs = [maps.map_figure(g, (1, 1), goals, tmp_path / "m.png"),
            maps.snapshots_figure(g, traj.times[snap], traj.states[snap], tmp_path / "s.png"),
            maps.path_figure(g, sol.field, sol.path, goals, tmp_path / "p.png")]
    for f in outs:
        assert Image.open(f).size[0] > 300
    fr = maps.render_frames(g, traj.states[frames], scale=2)
    assert fr.shape == (8, 48, 64, 3) and fr.dtype == np.uint8
    assert (fr[:, 0, 0] == maps.WALL_RGB).all()  # wall colour on obstacles
    gif = maps.wave_video(g, traj.states[frames], tmp_path / "w.gif")
    mp4 = maps.wave_video(g, traj.states[frames], tmp_path / "w.mp4")
    import imageio.v2 as imageio

    assert len(imageio.mimread(gif)) == 8
    assert mp4.stat().st_size > 1000
    with pytest.raises(bm.OutputError):
        maps.wave_video(g, traj.states[frames], tmp_path / "w.avi2")


# ----------------------------------------------------------------------------- command line
def _map_file(tmp_path):
    g = bm.datasets.maze(11, 11, seed=3)
    rows = ["".join("." if v else "@" for v in r) for r in g.free]
    f = tmp_path / "m.map"
    f.write_text("type octile\nheight 11\nwidth 11\nmap\n" + "\n".join(rows) + "\n")
    return f, g


def test_cli_solve_json_and_image(tmp_path):
    f, g = _map_file(tmp_path)
    res = CliRunner().invoke(cli.app, ["solve", str(f), "--start", "1,1", "--goal", "9,9", "--json",
                                       "--image", str(tmp_path / "p.png")])
    assert res.exit_code == 0, res.output
    obj = json.loads(res.stdout.strip().splitlines()[-1])
    assert obj["path"][0] == [1, 1] and obj["destination"] == [9, 9]
    assert obj["length"] == pytest.approx(bm.solve(g, (9, 9)).distance((1, 1)))
    assert (tmp_path / "p.png").exists()


def test_cli_simulate(tmp_path):
    f, _ = _map_file(tmp_path)
    res = CliRunner().invoke(cli.app, ["simulate", str(f), "--goal", "9,9", "--eps", "1e-3", "--t-end", "0.1",
                                       "--snapshots", "3", "--json", "--image", str(tmp_path / "s.png"),
                                       "--video", str(tmp_path / "v.gif"), "--frames", "5"])
    assert res.exit_code == 0, res.output
    obj = json.loads(res.stdout.strip().splitlines()[-1])
    assert obj["times"] == [0.0, 0.05, 0.1] and obj["residuals"][-1] < 1e-3
    assert obj["converged"] and obj["residual"] == obj["residuals"][-1]
    assert (tmp_path / "s.png").exists() and (tmp_path / "v.gif").exists()


@pytest.mark.parametrize("args, code, words", [
    (["solve", "{f}", "--start", "0,0", "--goal", "9,9"], 3, "obstacle"),
    (["solve", "{f}", "--start", "1,1", "--goal", "50,9"], 3, "outside"),
    (["solve", "{u}", "--start", "1,1", "--goal", "3,3"], 4, "reachable"),
    (["solve", "{f}", "--start", "1;1", "--goal", "9,9"], 2, "ROW,COL"),
    (["simulate", "{f}", "--goal", "0,0"], 3, "obstacle"),
    (["simulate", "{f}", "--goal", "9,9", "--eps", "-1"], 2, "eps"),
    (["simulate", "{f}", "--goal", "9,9", "--video", "x.avi"], 3, "mp4"),  # OutputError, as in cover (item 20)
    (["solve", "{b}", "--start", "1,1", "--goal", "9,9"], 3, "row 0 has"),
    (["solve", "{f}", "--start", "1,1", "--goal", "9,9", "--image", "{f}"], 3, "input"),
    (["simulate", "{f}", "--goal", "9,9", "--video", "{u}"], 3, "exists"),
])
def test_cli_errors_one_line(tmp_path, args, code, words):
    f, _ = _map_file(tmp_path)
    u = tmp_path / "u.map"
    u.write_text("type octile\nheight 5\nwidth 5\nmap\n@@@@@\n@..@@\n@@@@@\n@@@.@\n@@@@@\n")
    b = tmp_path / "b.map"
    b.write_text("type octile\nheight 2\nwidth 3\nmap\n....\n...\n")
    argv = [a.format(f=f, u=u, b=b) for a in args]
    proc = subprocess.run([sys.executable, "-m", "biasedmin", *argv], capture_output=True, text=True,
                          env={"PYTHONPATH": SRC, "PATH": "/usr/bin:/bin", "NUMBA_NUM_THREADS": "1"}, timeout=120)
    assert proc.returncode == code, proc.stderr
    err = proc.stderr.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err and words in err, err


def test_solve_problems_ignores_wrong_hints():
    """solve_problems gives true distances even when the "optimal" hints are wrong (they are not used)."""
    from biasedmin.io import Problem
    from biasedmin.maze import solve_problems

    g = bm.datasets.maze(61, 61, seed=9, extra_openings=30)
    cells = np.argwhere(g.free)
    rng = np.random.default_rng(1)
    a = g.graph().to_scipy()
    ids = g.node_ids
    probs = []
    for k in range(30):
        s, t = (tuple(int(v) for v in cells[i]) for i in rng.choice(len(cells), 2, replace=False))
        true = float(dijkstra(a, indices=ids[t])[ids[s]])
        hint = true if k % 3 else true * 0.3  # every third hint far too small
        probs.append((Problem(s, t, hint, 0, "m", (61, 61), 8, k + 1), true))
    out = solve_problems(g, [p for p, _ in probs])
    for (p, true), (d, path) in zip(probs, out, strict=True):
        assert d == pytest.approx(true, rel=1e-12)
        assert tuple(path[0]) == p.start and tuple(path[-1]) == p.goal
        assert path_problems(g.free, path) == [] and octile_length(path) == pytest.approx(true)
