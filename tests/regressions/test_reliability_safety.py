"""Output safety (atomic, --force, inputs never touched, Ctrl-C), numerical safety and determinism."""

from __future__ import annotations

import hashlib
import os
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
from error_catalogue import GOOD_MAP

import biasedmin as bm
from biasedmin import cli, protocol
from biasedmin.options import Faults


def run_main(monkeypatch, capsys, *args) -> tuple[int, str]:
    monkeypatch.setattr(sys, "argv", ["biasedmin", *map(str, args)])
    with pytest.raises(SystemExit) as info:
        cli.main()
    return info.value.code or 0, capsys.readouterr().err


def digest(p: Path) -> str:
    return hashlib.sha256(p.read_bytes()).hexdigest()


@pytest.fixture
def map_file(tmp_path) -> Path:
    p = tmp_path / "m.map"
    p.write_text(GOOD_MAP)
    return p


# ----------------------------------------------------------------------------- output safety
OUTPUT_CASES = [
    ("solve", ["--start", "0,0", "--goal", "2,3"], "--image", "out.png"),
    ("simulate", ["--goal", "2,3", "--eps", "1e-3", "--t-end", "0.02"], "--image", "out.png"),
    ("simulate", ["--goal", "2,3", "--eps", "1e-3", "--t-end", "0.02", "--frames", "5"], "--video", "out.gif"),
    ("cover", ["--start", "0,0"], "--image", "out.png"),
    ("cover", ["--start", "0,0"], "--video", "out.gif"),
]


@pytest.mark.parametrize("cmd,args,option,name", OUTPUT_CASES, ids=[f"{c[0]}{c[2]}" for c in OUTPUT_CASES])
def test_every_output_option_is_safe(cmd, args, option, name, map_file, monkeypatch, capsys):
    before = digest(map_file)
    # 1. never over the input map, even with --force
    code, err = run_main(monkeypatch, capsys, cmd, map_file, *args, option, map_file, "--force")
    assert code == 3 and "refusing to overwrite the input file" in err
    assert digest(map_file) == before
    # 2. an existing output is kept without --force (refused before any work), replaced with it
    out = map_file.parent / name
    out.write_bytes(b"old result")
    code, err = run_main(monkeypatch, capsys, cmd, map_file, *args, option, out)
    assert code == 3 and "exists; pass --force" in err and len(err.strip().splitlines()) == 1
    assert out.read_bytes() == b"old result"
    code, err = run_main(monkeypatch, capsys, cmd, map_file, *args, option, out, "--force")
    assert code == 0, err
    assert out.read_bytes() != b"old result" and out.stat().st_size > 100
    # 3. no temporary file left beside it
    assert sorted(p.name for p in map_file.parent.iterdir()) == sorted(["m.map", name])
    assert digest(map_file) == before


def test_demo_out_refusals(tmp_path, monkeypatch, capsys):
    f = tmp_path / "file.txt"
    f.write_text("x")
    code, err = run_main(monkeypatch, capsys, "demo", "--out", f)
    assert code == 3 and "is not a folder" in err
    code, err = run_main(monkeypatch, capsys, "demo", "--out", tmp_path)
    assert code == 3 and "not empty; pass --force" in err
    code, err = run_main(monkeypatch, capsys, "demo", "--out", f / "sub")
    assert code == 3 and "cannot create the output folder" in err
    assert f.read_text() == "x"


@pytest.mark.parametrize("cmd,args", [
    ("simulate", ["--goal", "2,3", "--eps", "1e-3", "--t-end", "0.02", "--frames", "5"]),
    ("cover", ["--start", "0,0"]),
])
def test_ctrl_c_during_write_leaves_no_partial_file(cmd, args, map_file, monkeypatch, capsys):
    """KeyboardInterrupt inside the video writer: exit 130, old output intact, no temporary file left."""
    import imageio.v2
    import imageio.v3

    def interrupted(path, *a, **k):
        Path(path).write_bytes(b"GIF89a half")  # the writer has begun the file...
        raise KeyboardInterrupt  # ...when the user presses Ctrl-C

    monkeypatch.setattr(imageio.v2, "mimsave", interrupted)
    monkeypatch.setattr(imageio.v3, "imwrite", interrupted)
    import PIL.Image  # GIFs are written by PIL directly (a real frame duration, issue 17 item 24)

    monkeypatch.setattr(PIL.Image.Image, "save", lambda self, fp, *a, **k: interrupted(fp))
    out = map_file.parent / "wave.gif"
    code, err = run_main(monkeypatch, capsys, cmd, map_file, *args, "--video", out)
    assert code == 130
    assert not out.exists()
    out.write_bytes(b"previous complete video")
    code, _ = run_main(monkeypatch, capsys, cmd, map_file, *args, "--video", out, "--force")
    assert code == 130
    assert out.read_bytes() == b"previous complete video"
    assert sorted(p.name for p in map_file.parent.iterdir()) == ["m.map", "wave.gif"]


def test_writers_use_atomic_output(tmp_path, monkeypatch):
    from biasedmin import _output

    calls = []
    real = _output.atomic_output

    def spy(*a, **k):
        calls.append(a[0])
        return real(*a, **k)

    monkeypatch.setattr("biasedmin.io.writers.atomic_output", spy)
    bm.io.write_path(tmp_path / "p.json", [(0, 0), (1, 1)], 1.4)
    bm.io.write_distances(tmp_path / "d.npy", np.zeros((2, 2)))
    assert [Path(c).name for c in calls] == ["p.json", "d.npy"]
    assert sorted(os.listdir(tmp_path)) == ["d.npy", "p.json"]


def test_os_error_during_write_is_an_output_error(tmp_path):
    from biasedmin._output import atomic_output

    target = tmp_path / "x.bin"
    with pytest.raises(bm.OutputError, match="cannot write"):
        with atomic_output(target):
            raise OSError(28, "No space left on device")
    assert os.listdir(tmp_path) == []


# ----------------------------------------------------------------------------- numerical safety
def _split_graph() -> tuple[bm.Graph, np.ndarray]:
    """Nodes 0-3 a chain with leader 0; nodes 4-6 a triangle without a leader; node 7 isolated."""
    g = bm.Graph.from_edges([0, 1, 2, 4, 5, 6], [1, 2, 3, 5, 6, 4], [1.0, 2.0, 0.5, 1.0, 1.0, 1.0], n_nodes=8)
    return g, np.array([0, 1, 3, 3.5])


def _split_grid() -> bm.GridMap:
    free = np.ones((7, 9), bool)
    free[:, 4] = False  # a wall: the right half has no leader
    return bm.GridMap(free)


@pytest.mark.parametrize("method", ["event", "synchronous", "asynchronous", "continuous", "auto"])
def test_leaderless_components_solve(method):
    g, truth = _split_graph()
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)  # no overflow / invalid value anywhere
        f = bm.solve(g, 0, method=method)
        grid_f = bm.solve(_split_grid(), (3, 0), method=method)
    np.testing.assert_allclose(f.distances[:4], truth, rtol=1e-9)
    assert np.all(np.isinf(f.distances[4:]))
    assert np.all(np.isinf(grid_f.distances[:, 5:])) and np.all(np.isfinite(grid_f.distances[:, :4]))
    with pytest.raises(bm.UnreachableError):
        f.path(5)


@pytest.mark.parametrize("schedule", ["synchronous", "asynchronous", "event"])
def test_leaderless_components_iterate(schedule):
    g, truth = _split_graph()
    for x0 in ("zeros", "random"):
        with warnings.catch_warnings():
            warnings.simplefilter("error", RuntimeWarning)
            warnings.simplefilter("ignore", bm.ConvergenceWarning)
            res = bm.iterate(g, 0, schedule=schedule, x0=x0, max_rounds=2000, seed=3)
        assert np.all(np.isfinite(res.final[:4])) and not np.any(np.isnan(res.final))
        np.testing.assert_allclose(res.final[:4], truth)
        assert res.rounds <= 2000


@pytest.mark.parametrize("integrator", ["dp45", "rk4", "euler"])
def test_leaderless_components_simulate(integrator):
    g, truth = _split_graph()
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        traj = bm.simulate(g, 0, eps=1e-3, t_end=0.05, integrator=integrator, seed=1)
    assert not np.any(np.isnan(traj.states))
    np.testing.assert_allclose(traj.final[:4], truth, atol=1e-4)
    assert np.all(np.isfinite(traj.residuals))


def test_non_convergence_reports_the_residual():
    chain = bm.Graph.from_edges(range(30), range(1, 31))
    with pytest.warns(bm.ConvergenceWarning, match=r"residual \d"):
        res = bm.iterate(chain, 0, x0="zeros", max_rounds=5)
    assert not res.converged and res.residual > 0
    with pytest.raises(bm.ConvergenceError, match=r"max_rounds=5: residual \d"):
        bm.iterate(chain, 0, x0="zeros", max_rounds=5, strict=True)
    # a simulation stopped before it settles carries its residual (max |e_i|, recomputed independently)
    traj = bm.simulate(chain, 0, eps=1e-3, t_end=5e-3, x0="zeros")
    leaders = np.zeros(31, bool)
    leaders[0] = True
    e = protocol.residual(chain, traj.final, leaders)
    assert traj.residuals[-1] == pytest.approx(np.abs(e[np.isfinite(e)]).max(), rel=1e-9)
    assert traj.residuals[-1] > 0.5


def test_far_sink_with_isolated_start():
    """Regression: sink='far' picked cell 0 (an obstacle) when the start reaches no other cell."""
    free = np.array([[False, True, False], [True, False, False], [False, False, True]])
    grid = bm.GridMap(free, connectivity=4)
    for fld in ("incremental", "global"):
        plan = bm.cover(grid, (0, 1), sink="far", field=fld)
        assert plan.path == [(0, 1)]


def test_huge_max_rounds_is_accepted():
    res = bm.iterate(bm.Graph.from_edges([0, 1], [1, 2]), 0, max_rounds=10**30)
    assert res.converged and res.final.tolist() == [0.0, 1.0, 2.0]


def test_huge_declared_maps_refused_before_allocating(tmp_path):
    import tracemalloc

    f = tmp_path / "m.map"
    f.write_text("type octile\nheight 900000\nwidth 900000\nmap\n.\n")
    tracemalloc.start()
    with pytest.raises(bm.MapFormatError, match="of memory"):
        bm.io.read_map(f)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 50e6  # refused from the header, nothing of the declared size allocated


def test_inputs_are_not_modified():
    g, _ = _split_graph()
    arrays = [g.indptr.copy(), g.indices.copy(), g.weights.copy()]
    x0 = np.random.default_rng(0).uniform(0, 3, 8)
    x0_copy = x0.copy()
    mask = np.zeros(8, bool)
    mask[0] = True
    bm.solve(g, mask)
    bm.iterate(g, mask, x0=x0, max_rounds=50)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        bm.simulate(g, mask, eps=1e-3, t_end=0.01, x0=x0)
    for a, b in zip(arrays, [g.indptr, g.indices, g.weights], strict=True):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(x0, x0_copy)
    assert mask.sum() == 1 and mask[0]
    free = np.ones((4, 5), bool)
    free_copy = free.copy()
    grid = bm.GridMap(free, connectivity=4)
    bm.cover(grid, (0, 0))
    np.testing.assert_array_equal(free, free_copy)


# ----------------------------------------------------------------------------- determinism
def _bytes(*arrays) -> bytes:
    return b"".join(np.ascontiguousarray(a).tobytes() for a in arrays)


RANDOMISED = {
    "simulate random x0": lambda s: _bytes(bm.simulate(bm.datasets.maze(15, 15, seed=2), (1, 1), eps=1e-3,
                                                       t_end=0.02, x0="random", seed=s).states),
    "simulate rk4 random x0": lambda s: _bytes(bm.simulate(bm.datasets.paper_graph()[0], 0, eps=1e-3, t_end=0.01,
                                                           integrator="rk4", seed=s).states),
    "iterate asynchronous": lambda s: _bytes(bm.iterate(bm.datasets.maze(15, 15, seed=1), (1, 1), "asynchronous",
                                                        x0="random", x0_scale=30.0, seed=s, max_rounds=2).final),
    "solve asynchronous": lambda s: _bytes(bm.solve(bm.datasets.maze(15, 15), (1, 1), method="asynchronous",
                                                    seed=s).distances),
    "coverage": lambda s: _bytes(bm.cover(bm.datasets.floor_plan(30, 40, seed=s, min_room=8, door=3),
                                          (1, 1)).path_array),
    "iterate lossy delayed links": lambda s: _bytes(bm.iterate(bm.datasets.maze(15, 15, seed=1), (1, 1),
                                                              faults=Faults(loss=0.3, max_delay=2, max_gap=2,
                                                                            noise=0.01),
                                                              x0="zeros", seed=s, max_rounds=40).final),
    "Consensus comm model": lambda s: _bytes(bm.Consensus(bm.datasets.maze(15, 15, seed=1), (1, 1),
                                                          faults=Faults(loss=0.3, max_delay=2), x0="random",
                                                          seed=s).run(rounds=5).states),
    "maze generator": lambda s: _bytes(bm.datasets.maze(21, 31, seed=s, extra_openings=5).free),
    "floor plan": lambda s: _bytes(bm.datasets.floor_plan(40, 50, seed=s, min_room=10, door=3).free),
    "room grid": lambda s: _bytes(bm.datasets.room_grid(3, 4, seed=s).free),
    "corridor tree": lambda s: _bytes(bm.datasets.corridor_tree(4, 5, seed=s).free),
}


@pytest.mark.parametrize("name", list(RANDOMISED))
@pytest.mark.filterwarnings("ignore::biasedmin.ConvergenceWarning")
def test_same_seed_same_bytes(name):
    run = RANDOMISED[name]
    a, b = run(7), run(7)
    assert hashlib.sha256(a).hexdigest() == hashlib.sha256(b).hexdigest()
    if name not in ("solve asynchronous",):  # the solve answer is seed-independent by design
        assert run(8) != a, "the seed should matter"
