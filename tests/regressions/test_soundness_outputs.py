"""Issue 17, outputs and options: memory checked before work (9), writers that refuse existing files (10),
the umask (11), one error for an unsupported output format (20), option ranges up front (21), readable
--help (25), a shipped sample map (26) and benchmark results kept out of the tracked files (27)."""

from __future__ import annotations

import math
import os
import resource
import stat
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import biasedmin as bm

ROOT = Path(__file__).resolve().parents[2]
SRC = str(ROOT / "src")
SMALL_MAP = "type octile\nheight 3\nwidth 4\nmap\n....\n.@@.\n....\n"


def _env(**extra: str) -> dict:
    env = {"PYTHONPATH": SRC, "PATH": "/usr/bin:/bin", "NUMBA_NUM_THREADS": "1", "MPLBACKEND": "Agg",
           "COLUMNS": "100"}
    if "NUMBA_CACHE_DIR" in os.environ:
        env["NUMBA_CACHE_DIR"] = os.environ["NUMBA_CACHE_DIR"]
    env.update(extra)
    return env


def _limit_memory() -> None:
    """A ceiling on the child's address space: code that tried to allocate what it was asked would fail
    there (MemoryError) instead of taking this machine's memory."""
    resource.setrlimit(resource.RLIMIT_AS, (6 << 30, 6 << 30))


def _cli(args: list, cwd: Path, timeout: float = 120, umask: int | None = None) -> tuple[subprocess.CompletedProcess,
                                                                                          float]:
    def pre() -> None:
        _limit_memory()
        if umask is not None:
            os.umask(umask)

    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "biasedmin", *map(str, args)], capture_output=True, text=True,
                          cwd=cwd, env=_env(), timeout=timeout, preexec_fn=pre)
    return proc, time.perf_counter() - t0


def _one_line(proc: subprocess.CompletedProcess, code: int, *fragments: str) -> str:
    err = proc.stderr.strip()
    assert proc.returncode == code, (proc.returncode, proc.stderr[-2000:])
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    for f in fragments:
        assert f in err, (f, err)
    return err


def _physical() -> int:
    return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")


def _available() -> int:
    with open("/proc/meminfo") as fh:
        return next(int(x.split()[1]) * 1024 for x in fh if x.startswith("MemAvailable:"))


def _open_map(path: Path, rows: int, cols: int) -> Path:
    path.write_text(f"type octile\nheight {rows}\nwidth {cols}\nmap\n" + "\n".join(["." * cols] * rows) + "\n")
    return path


# ------------------------------------------------------------------------------------------------ item 9
def test_item09_simulate_frames_refused_at_once(tmp_path):
    """``simulate MAP --frames 100000 --video big.gif``: refused in seconds, exit 2, naming --frames.

    The map is sized from this machine's memory so that the stored states alone fit (what the old
    check looked at: 8 bytes x cells x samples is about 0.4 of the physical memory) but the states, the
    rendered frames and the GIF encoder together need several times the memory.
    """
    frames = 100_000
    side = math.isqrt(_physical() // (20 * frames))
    m = _open_map(tmp_path / "room.map", side, side)
    proc, wall = _cli(["simulate", m, "--goal", "1,1", "--frames", frames, "--video", tmp_path / "big.gif"],
                      tmp_path, timeout=60)
    err = _one_line(proc, 2, "ParameterError", f"--frames {frames}", "would need about", "available")
    assert wall < 15, wall  # import + reading a small map; the simulation would take minutes
    assert not (tmp_path / "big.gif").exists()
    assert " GB" in err or " TB" in err


def test_item09_snapshots_refused_before_work(tmp_path):
    m = _open_map(tmp_path / "room.map", 50, 50)
    proc, _ = _cli(["simulate", m, "--goal", "1,1", "--snapshots", 10**11], tmp_path, timeout=60)
    _one_line(proc, 2, "--snapshots 100000000000", "would need about")


def test_item09_cover_video_resolution_refused_before_planning(tmp_path):
    """A coverage GIF of a big map holds every frame for the encoder: refused before the plan is made."""
    from PIL import Image

    side = math.isqrt(int(1.5 * _available()) // 2000)  # about 2000 bytes a cell: 135 frames, 2 copies, encoder
    png = tmp_path / "hall.png"
    Image.new("L", (side, side), 255).save(png)
    proc, wall = _cli(["cover", png, "--start", "1,1", "--video", tmp_path / "c.gif"], tmp_path, timeout=90)
    _one_line(proc, 2, "ParameterError", "--video", "coverage video", "would need about")
    assert wall < 45, wall  # reading the image only; planning it would take many minutes
    assert not (tmp_path / "c.gif").exists()


def test_item09_library_simulate_maze_and_wave_video_refuse_before_allocating(tmp_path):
    import tracemalloc

    from biasedmin.maze import simulate_maze
    from biasedmin.viz.coverage import check_coverage_video
    from biasedmin.viz.maps import wave_video

    grid = bm.GridMap(np.ones((30, 30), bool))
    tracemalloc.start()
    try:
        with pytest.raises(bm.ParameterError, match=r"frames=1,000,000,000\) of 900 cells would need about"):
            simulate_maze(grid, [(0, 0)], frames=10**9)
        with pytest.raises(bm.ParameterError, match="100,000,000,000 snapshots"):
            simulate_maze(grid, [(0, 0)], snapshots=10**11)
        states = np.broadcast_to(np.zeros((1, 30, 30)), (10**8, 30, 30))  # a view: no memory
        with pytest.raises(bm.ParameterError, match=r"100,000,000-frame \.gif of \d+ x \d+ pixels would need"):
            wave_video(grid, states, tmp_path / "w.gif")
        with pytest.raises(bm.ParameterError, match="coverage video"):
            check_coverage_video((10**5, 10**5))
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 50e6, peak
    assert not list(tmp_path.iterdir())
    with pytest.raises(bm.ParameterError, match="frames must be 0"):
        simulate_maze(grid, [(0, 0)], frames=1)
    with pytest.raises(bm.ParameterError, match="scale must be an integer >= 1"):
        wave_video(grid, np.zeros((2, 30, 30)), tmp_path / "w.gif", scale=0)


def test_item09_memory_estimate_is_not_below_what_a_video_uses(tmp_path):
    """The estimate the refusal rests on covers the memory a real GIF run takes (measured in a child)."""
    from biasedmin._memory import video_bytes

    code = ("import resource, numpy as np, biasedmin as bm\n"
            "from biasedmin.viz.maps import wave_video\n"
            "g = bm.GridMap(np.ones((60, 60), bool))\n"
            "x = np.random.default_rng(0).random((200, 60, 60)) * 80\n"
            "import imageio.v2, PIL.Image  # imported before the baseline: their code is not frames\n"
            "base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss\n"
            f"wave_video(g, x, {str(tmp_path / 'w.gif')!r})\n"
            "print((resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - base) * 1024)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=_env(), timeout=300,
                         check=True).stdout.split()[-1]
    used = float(out)
    from PIL import Image

    with Image.open(tmp_path / "w.gif") as im:  # the frames as written: map panel, colour bar, legend
        need = video_bytes(200, im.height, im.width, ".gif")
    assert used <= need, (used, need)


# ------------------------------------------------------------------------------------------------ item 10
def test_item10_writers_refuse_existing_files_without_force(tmp_path):
    p, d, raw = tmp_path / "p.json", tmp_path / "d.npy", tmp_path / "r.bin"
    for f in (p, d, raw):
        f.write_text("keep")
    with pytest.raises(bm.OutputError, match="exists; pass --force"):
        bm.io.write_path(p, [0, 1], 1.0)
    with pytest.raises(bm.OutputError, match="exists; pass --force"):
        bm.io.write_distances(d, np.zeros(3))
    with pytest.raises(bm.OutputError, match="exists; pass --force"):
        bm.io.atomic_write(raw, b"new")
    assert all(f.read_text() == "keep" for f in (p, d, raw))
    bm.io.write_path(p, [0, 1], 1.0, force=True)
    bm.io.write_distances(d, np.arange(3.0), force=True)
    bm.io.atomic_write(raw, b"new", force=True)
    assert p.read_text().startswith('{"length": 1.0') and np.load(d).tolist() == [0.0, 1.0, 2.0]
    assert raw.read_bytes() == b"new"
    assert sorted(x.name for x in tmp_path.iterdir()) == ["d.npy", "p.json", "r.bin"]  # no temporary left


def test_item10_writers_never_replace_an_input(tmp_path):
    src = tmp_path / "m.map"
    src.write_text(SMALL_MAP)
    link = tmp_path / "same.npy"
    os.link(src, link)  # another name for the input file
    for target in (src, link):
        with pytest.raises(bm.OutputError, match="refusing to overwrite the input file"):
            bm.io.write_distances(target, np.zeros(3), inputs=[src], force=True)
    with pytest.raises(bm.OutputError, match="refusing to overwrite the input file"):
        bm.io.write_path(tmp_path / "." / "m.map", [0], inputs=[src], force=True)
    assert src.read_text() == SMALL_MAP


# ------------------------------------------------------------------------------------------------ item 11
@pytest.mark.parametrize("umask", [0o027, 0o002])
def test_item11_outputs_honour_the_umask(tmp_path, umask):
    m = tmp_path / "m.map"
    m.write_text(SMALL_MAP)
    proc, _ = _cli(["solve", m, "--start", "0,0", "--goal", "2,3", "--image", tmp_path / "p.png"], tmp_path,
                   umask=umask)
    assert proc.returncode == 0, proc.stderr
    code = (f"import biasedmin as bm; bm.io.write_path({str(tmp_path / 'p.json')!r}, [0, 1]); "
            f"bm.io.write_distances({str(tmp_path / 'd.npy')!r}, [0.0, 1.0])")
    subprocess.run([sys.executable, "-c", code], env=_env(), check=True, timeout=120,
                   preexec_fn=lambda: os.umask(umask))
    for name in ("p.png", "p.json", "d.npy"):
        assert stat.S_IMODE((tmp_path / name).stat().st_mode) == 0o666 & ~umask, name


def test_item11_a_replaced_file_keeps_its_mode(tmp_path):
    p = tmp_path / "p.json"
    p.write_text("{}")
    p.chmod(0o640)
    bm.io.write_path(p, [0, 1], force=True)
    assert stat.S_IMODE(p.stat().st_mode) == 0o640 and '"path": [0, 1]' in p.read_text()


# ------------------------------------------------------------------------------------------------ item 20
@pytest.mark.parametrize("args, option, suffix", [
    (["solve", "{m}", "--start", "0,0", "--goal", "2,3", "--image", "{t}/p.pgm"], "--image", "'.pgm'"),
    (["solve", "{m}", "--start", "0,0", "--goal", "2,3", "--image", "{t}/p"], "--image", "no suffix"),
    (["simulate", "{m}", "--goal", "0,0", "--image", "{t}/p.pgm"], "--image", "'.pgm'"),
    (["simulate", "{m}", "--goal", "0,0", "--video", "{t}/v.avi"], "--video", "'.avi'"),
    (["cover", "{m}", "--start", "0,0", "--video", "{t}/v.avi"], "--video", "'.avi'"),
    (["cover", "{m}", "--start", "0,0", "--image", "{t}/p"], "--image", "no suffix"),
])
def test_item20_unsupported_output_suffix_one_error_everywhere(tmp_path, args, option, suffix):
    from biasedmin._output import IMAGE_SUFFIXES, VIDEO_SUFFIXES

    m = tmp_path / "m.map"
    m.write_text(SMALL_MAP)
    proc, _ = _cli([a.format(m=m, t=tmp_path) for a in args], tmp_path)
    listed = ", ".join(IMAGE_SUFFIXES if option == "--image" else VIDEO_SUFFIXES)
    _one_line(proc, 3, "OutputError", option, suffix, f"supported: {listed}")
    assert sorted(x.name for x in tmp_path.iterdir()) == ["m.map"]


def test_item20_library_writers_use_the_same_check(tmp_path):
    from biasedmin._output import IMAGE_SUFFIXES, check_output
    from biasedmin.viz.coverage import coverage_figure, coverage_video
    from biasedmin.viz.maps import path_figure, wave_video

    grid = bm.GridMap(np.ones((4, 5), bool), connectivity=4)
    field = bm.solve(grid, [(3, 4)])
    plan = bm.cover(grid, (0, 0))
    with pytest.raises(bm.OutputError, match=r"unsupported image format '\.pgm'; supported: \.png"):
        path_figure(grid, field, field.path((0, 0)), [(3, 4)], tmp_path / "p.pgm")
    with pytest.raises(bm.OutputError, match="no suffix"):
        coverage_figure(plan, tmp_path / "fig")
    for bad in ("v.avi", "v.mov"):
        with pytest.raises(bm.OutputError, match=r"unsupported video format.*supported: \.gif, \.mp4"):
            wave_video(grid, np.zeros((2, 4, 5)), tmp_path / bad)
        with pytest.raises(bm.OutputError, match="unsupported video format"):
            coverage_video(plan, tmp_path / bad)
    with pytest.raises(bm.OutputError, match="unsupported distances format '.txt'"):
        bm.io.write_distances(tmp_path / "d.txt", np.zeros(2))
    with pytest.raises(bm.OutputError, match="supported: .png"):
        check_output(tmp_path / "x.bmp", suffixes=IMAGE_SUFFIXES, what="image")
    assert not list(tmp_path.iterdir())


# ------------------------------------------------------------------------------------------------ item 21
RANGE_CASES = [
    (["simulate", "{m}", "--goal", "0,0", "--frames", "0"], "--frames must be an integer >= 2"),
    (["simulate", "{m}", "--goal", "0,0", "--frames", "-5", "--video", "{t}/v.gif"], "--frames"),
    (["cover", "{m}", "--start", "0,0", "--connectivity", "6"], "--connectivity must be 4 or 8"),
    (["simulate", "{m}", "--goal", "0,0", "--eps", "0"], "--eps"),
    (["simulate", "{m}", "--goal", "0,0", "--eps", "nan"], "--eps"),
    (["simulate", "{m}", "--goal", "0,0", "--t-end", "-1"], "--t-end"),
    (["simulate", "{m}", "--goal", "0,0", "--t-end", "inf"], "--t-end"),
    (["cover", "{m}", "--start", "0,0", "--tool", "0"], "--tool"),
    (["cover", "{m}", "--start", "0,0", "--speed", "-0.3"], "--speed"),
    (["cover", "{m}", "--start", "0,0", "--omega", "0"], "--omega"),
    (["simulate", "{m}", "--goal", "0,0", "--loss", "1"], "--loss"),
    (["simulate", "{m}", "--goal", "0,0", "--loss", "-0.1"], "--loss"),
    (["simulate", "{m}", "--goal", "0,0", "--max-delay", "-1"], "--max-delay"),
    (["simulate", "{m}", "--goal", "0,0", "--max-gap", "0"], "--max-gap"),
    (["simulate", "{m}", "--goal", "0,0", "--noise", "-1"], "--noise"),
    (["simulate", "{m}", "--goal", "0,0", "--rounds", "0"], "--rounds"),
    (["simulate", "{m}", "--goal", "0,0", "--seed", "-1"], "--seed"),
    (["simulate", "{m}", "--goal", "0,0", "--snapshots", "0"], "--snapshots"),
    (["simulate", "{m}", "--goal", "0,0", "--snapshots", "0.01,7"], "--snapshots"),
    (["simulate", "{m}", "--goal", "0,0", "--snapshots", "1000", "--image", "{t}/s.png"], "--snapshots"),
    (["cover", "{m}", "--start", "0,0", "--rank-tours", "-1"], "--rank-tours"),
    (["bench", "--repeat", "0"], "--repeat"),
    (["bench", "--only", "grids,speed"], "--only"),
    (["simulate", "{m}", "--goal", "0,0", "--integrator", "leapfrog"], "--integrator must be one of"),
    (["solve", "{m}", "--start", "0,0", "--goal", "2,3", "--method", "dijkstra"], "--method must be one of"),
    (["cover", "{m}", "--start", "0,0", "--policy", "zigzag"], "--policy must be one of smooth, paper"),
    (["cover", "{m}", "--start", "0,0", "--field", "local"], "--field must be one of incremental, global"),
]


@pytest.mark.parametrize("args, fragment", RANGE_CASES, ids=lambda v: " ".join(v) if isinstance(v, list) else "")
def test_item21_option_ranges_checked_before_any_work(tmp_path, args, fragment):
    """MAP names no file: a range error (exit 2) and not 'file not found' (exit 3) shows it came first."""
    proc, wall = _cli([a.format(m=tmp_path / "nowhere.map", t=tmp_path) for a in args], tmp_path)
    _one_line(proc, 2, "ParameterError", fragment)
    assert wall < 20, wall
    assert not list(tmp_path.iterdir())


# ------------------------------------------------------------------------------------------------ item 25
def _help(command: str) -> str:
    proc = subprocess.run([sys.executable, "-m", "biasedmin", *([command] if command else []), "--help"],
                          capture_output=True, text=True,
                          env=_env(), timeout=120)
    assert proc.returncode == 0, proc.stderr
    return proc.stdout


def test_item25_help_reads_well():
    from biasedmin.coverage import FIELDS, POLICIES
    from biasedmin.simulate import INTEGRATORS
    from biasedmin.solve import METHODS

    helps = {c: _help(c) for c in ("demo", "solve", "simulate", "cover", "bench")}
    for c, text in helps.items():
        assert "<list" not in text and "<bool>" not in text and "…" not in text and "``" not in text, (c, text)
    cover = " ".join(helps["cover"].split())
    assert "linear speed in m/s" in cover and "turn rate in rad/s" in cover
    assert "--policy smooth|paper" in cover and "--field incremental|global" in cover
    assert "--connectivity 4|8" in cover
    assert set("smooth|paper".split("|")) == set(POLICIES) and set("incremental|global".split("|")) == set(FIELDS)
    solve = " ".join(helps["solve"].split())
    assert "--method " + "|".join(METHODS) in solve
    simulate = " ".join(helps["simulate"].split())
    assert "--integrator rk4|dp45|euler" in simulate and set("rk4|dp45|euler".split("|")) == set(INTEGRATORS)
    for action in ("block,", "unblock,", "fail,", "recover,", "add_destination,", "remove_destination;"):
        assert action in simulate  # the --events help in full
    assert "--max-delay, --loss, --max-gap, --noise or --rounds" in simulate
    assert "--goal ROW,COL" in simulate and "--snapshots N|T1,T2,..." in simulate
    assert "--only PART,..." in helps["bench"] and "bench_results" in helps["bench"]
    top = _help("")
    for c in ("demo", "solve", "simulate", "cover", "bench"):
        line = next(x for x in top.splitlines() if x.strip().startswith(c + " "))
        assert not line.rstrip().endswith("..."), line  # the command list is not cut


# ------------------------------------------------------------------------------------------------ item 26
def test_item26_sample_map_shipped_in_the_package():
    import scipy.sparse as sp
    from scipy.sparse.csgraph import dijkstra

    path = bm.datasets.sample_map_path("arena")
    assert path.is_file() and Path(bm.__file__).resolve().parent in path.parents
    grid = bm.datasets.small_arena()
    assert grid.shape == (40, 48) and grid.connectivity == 8 and not grid.corner_cutting
    assert np.array_equal(grid.free, bm.GridMap.from_movingai(path).free)
    # independent reference: scipy's Dijkstra on the octile graph (no corner cutting)
    free, (rows, cols) = grid.free, grid.shape
    idx = np.arange(rows * cols).reshape(rows, cols)
    u, v, w = [], [], []
    for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
        for r in range(rows):
            for c in range(cols):
                r2, c2 = r + dr, c + dc
                if not (0 <= r2 < rows and 0 <= c2 < cols and free[r, c] and free[r2, c2]):
                    continue
                if dr and dc and not (free[r, c2] and free[r2, c]):
                    continue
                u.append(idx[r, c])
                v.append(idx[r2, c2])
                w.append(math.sqrt(2) if dr and dc else 1.0)
    a = sp.coo_matrix((w, (u, v)), shape=(rows * cols,) * 2).tocsr()
    ref = dijkstra(a, directed=False, indices=idx[35, 44]).reshape(rows, cols)
    got = bm.solve(grid, [(35, 44)]).distances
    assert np.allclose(np.where(free, got, np.inf), np.where(free, ref, np.inf), rtol=1e-12, atol=0)
    assert round(float(ref[3, 3]), 3) == 58.355  # what the README prints
    with pytest.raises(bm.ParameterError, match="unknown sample map"):
        bm.datasets.sample_map_path("berlin")


# ------------------------------------------------------------------------------------------------ item 27
def test_item27_bench_writes_to_an_untracked_folder(tmp_path):
    """``biasedmin bench`` hands the suite an --out of ./bench_results (or the user's --out), never the
    tracked benchmarks/results; the suite's own default is the same, and git ignores it."""
    fake = tmp_path / "benchmarks"
    fake.mkdir()
    (fake / "__init__.py").write_text("")
    (fake / "run.py").write_text("import json, sys\n"
                                 "def main(argv):\n"
                                 "    open('argv.json', 'w').write(json.dumps(argv))\n")
    proc, _ = _cli(["bench", "--quick", "--repeat", "1"], tmp_path)
    assert proc.returncode == 0, proc.stderr
    import json

    argv = json.loads((tmp_path / "argv.json").read_text())
    assert argv[argv.index("--out") + 1] == "bench_results"
    proc, _ = _cli(["bench", "--out", tmp_path / "mine"], tmp_path)
    argv = json.loads((tmp_path / "argv.json").read_text())
    assert argv[argv.index("--out") + 1] == str(tmp_path / "mine")
    (tmp_path / "afile").write_text("x")
    proc, _ = _cli(["bench", "--out", tmp_path / "afile"], tmp_path)
    _one_line(proc, 3, "OutputError", "is not a folder")

    sys.path.insert(0, str(ROOT))
    try:
        from benchmarks.run import RESULTS, parser
    finally:
        sys.path.remove(str(ROOT))
    assert parser().parse_args([]).out == Path("bench_results") != RESULTS
    if (ROOT / ".git").exists():
        res = subprocess.run(["git", "check-ignore", "-q", "bench_results/quick-latest.json"], cwd=ROOT)
        assert res.returncode == 0, "bench_results/ is not in .gitignore"
