"""Issue 17, runtime items: Ctrl-C at any moment (8), the first-run compile (22), progress on long work (23).

The Ctrl-C tests send a real SIGINT to the process group of the real CLI (``python -m biasedmin``), as a
terminal's Ctrl-C does, at chosen moments of ``cover`` on generated floor plans (288,000 cells; 30,000 cells
to catch the figure's writer).
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import biasedmin as bm

SRC = str(Path(__file__).resolve().parents[2] / "src")
pytestmark = pytest.mark.skipif(os.name != "posix", reason="signals and fork: POSIX")


def _env(**extra: str) -> dict:
    env = {**os.environ, "PYTHONPATH": SRC + os.pathsep + os.environ.get("PYTHONPATH", ""), "MPLBACKEND": "Agg"}
    env.pop("BIASEDMIN_PROGRESS_INTERVAL", None)
    env.update(extra)
    return env


def _write_plan(path: Path, rows: int, cols: int) -> str:
    import imageio.v3 as iio

    grid = bm.datasets.floor_plan(rows, cols, seed=3)
    iio.imwrite(path, np.where(grid.free, 255, 0).astype(np.uint8))
    r, c = np.argwhere(grid.free)[0]
    return f"{r},{c}"


@pytest.fixture(scope="module")
def big_plan(tmp_path_factory) -> tuple[Path, str]:
    """A 480 x 600 floor plan as PNG (white = free), its start cell, and the kernels compiled for cover."""
    path = tmp_path_factory.mktemp("plan") / "plan.png"
    start = _write_plan(path, 480, 600)
    # compiled ahead, so that the moments below come when they are expected (a no-op when cached)
    subprocess.run([sys.executable, "-m", "biasedmin", "compile", "--only", "cover: paper and smooth"], env=_env(),
                   check=True,
                   capture_output=True, timeout=900)
    return path, start


@pytest.fixture(scope="module")
def small_plan(tmp_path_factory, big_plan) -> tuple[Path, str]:
    """A 150 x 200 floor plan: planned in about a second, then its figure is written."""
    path = tmp_path_factory.mktemp("small") / "small.png"
    return path, _write_plan(path, 150, 200)


_PROGRESS = re.compile(r"^(.+ > )?coverage plan \(.+\): \d+ % \([\d,]+ of [\d,]+\), \d+ s"
                       r"( \(compiling .+, first run only\))?$")


def _after(lines: list[str], mark: int) -> list[str]:
    """The stderr lines after the signal, less progress lines (the child may print one while it is killed)."""
    return [ln for ln in lines[mark:] if not _PROGRESS.match(ln)]


def _start(args: list[str], env: dict, cwd: Path) -> tuple[subprocess.Popen, list[str]]:
    """Start the CLI in a session of its own (its process group gets the signal); stderr lines are collected
    as they come."""
    proc = subprocess.Popen([sys.executable, *args], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            env=env, cwd=cwd, start_new_session=True)
    lines: list[str] = []

    def read() -> None:
        for line in proc.stderr:
            lines.append(line.rstrip("\n"))

    proc.reader = threading.Thread(target=read, daemon=True)
    proc.reader.start()
    return proc, lines


def _ctrl_c(proc: subprocess.Popen, lines: list[str], when, timeout: float = 120) -> tuple[int, list[str], int]:
    """Wait for ``when()``, then SIGINT the whole process group, as Ctrl-C in a terminal does; returns (exit
    code, stderr lines, index of the first line after the signal)."""
    t0 = time.monotonic()
    while not when():
        assert proc.poll() is None, f"the command ended before the moment came: {lines}"
        assert time.monotonic() - t0 < timeout, f"the moment never came: {lines}"
        time.sleep(0.005)
    mark = len(lines)
    os.killpg(proc.pid, signal.SIGINT)
    proc.wait(timeout=60)
    proc.reader.join(timeout=10)
    return proc.returncode, lines, mark


def _assert_clean(out_dir: Path, image: Path) -> None:
    left = [p.name for p in out_dir.iterdir() if ".partial" in p.name]
    assert left == [], f"partial files left: {left}"
    if image.exists():  # the signal came after the rename: then it is the complete figure
        data = image.read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[-8:-4] == b"IEND"


def _cover_args(plan: Path, start: str, image: Path) -> list[str]:
    return ["-m", "biasedmin", "cover", str(plan), "--start", start, "--image", str(image)]


def test_item08_ctrl_c_during_import(big_plan, tmp_path):
    plan, start = big_plan
    image = tmp_path / "fig.png"
    # -X importtime prints a line as each module finishes importing: once biasedmin._interrupt is done and
    # before biasedmin.cli is, the command is importing
    proc, lines = _start(["-X", "importtime", *_cover_args(plan, start, image)], _env(), tmp_path)
    code, lines, mark = _ctrl_c(proc, lines, lambda: any(ln.endswith("biasedmin._interrupt") for ln in lines))
    assert not any(ln.rstrip().endswith("| biasedmin.cli") for ln in lines[:mark]), "too late: imports were done"
    after = [ln for ln in lines[mark:] if not ln.startswith("import time:")]
    assert code == 130 and after == ["interrupted"], lines
    _assert_clean(tmp_path, image)
    assert not image.exists()


def test_item08_ctrl_c_during_compile(big_plan, tmp_path):
    plan, start = big_plan
    image = tmp_path / "fig.png"
    env = _env(NUMBA_CACHE_DIR=str(tmp_path / "cold_cache"), BIASEDMIN_PROGRESS_INTERVAL="0.3")
    proc, lines = _start(_cover_args(plan, start, image), env, tmp_path)
    code, lines, mark = _ctrl_c(proc, lines, lambda: any("(compiling " in ln for ln in lines))
    assert code == 130 and _after(lines, mark) == ["interrupted"], lines
    assert all(_PROGRESS.match(ln) for ln in lines[:mark]), lines  # progress lines only
    _assert_clean(tmp_path, image)
    assert not image.exists()


def test_item08_ctrl_c_during_the_planning_kernel(big_plan, tmp_path):
    plan, start = big_plan
    image = tmp_path / "fig.png"
    env = _env(BIASEDMIN_PROGRESS_INTERVAL="0.3")
    proc, lines = _start(_cover_args(plan, start, image), env, tmp_path)
    # a progress line of a running plan with some cells covered: the kernel K.plan is running
    code, lines, mark = _ctrl_c(proc, lines, lambda: any("coverage plan" in ln and ": 0 %" not in ln
                                                         and "%" in ln for ln in lines))
    assert code == 130 and _after(lines, mark) == ["interrupted"], lines
    _assert_clean(tmp_path, image)
    assert not image.exists()


def test_item08_ctrl_c_while_writing_the_image(small_plan, tmp_path):
    plan, start = small_plan
    out = tmp_path / "out"
    out.mkdir()
    image = out / "fig.png"
    proc, lines = _start(_cover_args(plan, start, image), _env(), tmp_path)
    code, lines, mark = _ctrl_c(proc, lines, lambda: any(".partial" in p.name for p in out.iterdir()))
    assert code == 130 and _after(lines, 0) == ["interrupted"], lines
    _assert_clean(out, image)


def test_item08_sigterm_also_cleans_up(small_plan, tmp_path):
    plan, start = small_plan
    out = tmp_path / "out"
    out.mkdir()
    image = out / "fig.png"
    proc, lines = _start(_cover_args(plan, start, image), _env(), tmp_path)
    t0 = time.monotonic()
    while not any(".partial" in p.name for p in out.iterdir()):
        assert proc.poll() is None and time.monotonic() - t0 < 120, lines
        time.sleep(0.005)
    proc.terminate()  # the parent only, as `kill PID` does
    proc.wait(timeout=60)
    proc.reader.join(timeout=10)
    assert proc.returncode == 128 + signal.SIGTERM
    _assert_clean(out, image)


# ----------------------------------------------------------------------------- item 23: progress
def test_item23_long_cover_reports_progress_and_json_stays_one_object(big_plan, tmp_path):
    plan, start = big_plan
    proc = subprocess.run([sys.executable, "-m", "biasedmin", "cover", str(plan), "--start", start, "--json"],
                          capture_output=True, text=True, env=_env(BIASEDMIN_PROGRESS_INTERVAL="1"), timeout=600)
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout)  # stdout: the one JSON object, nothing else
    assert result["metrics"]["coverage_ratio"] == 1.0
    lines = proc.stderr.splitlines()
    assert lines and all(_PROGRESS.match(ln) for ln in lines), proc.stderr
    done = [int(ln.split(": ")[1].split(" %")[0]) for ln in lines]
    assert max(done) > 0, proc.stderr  # the kernel's counter moved while it ran


def test_item23_short_commands_print_no_progress(tmp_path):
    m = tmp_path / "m.map"
    m.write_text("type octile\nheight 3\nwidth 4\nmap\n....\n.@@.\n....\n")
    proc = subprocess.run([sys.executable, "-m", "biasedmin", "cover", str(m), "--start", "0,0", "--json"],
                          capture_output=True, text=True, env=_env(), timeout=600)
    assert proc.returncode == 0 and proc.stderr == "", proc.stderr
    json.loads(proc.stdout)


def test_item23_progress_reporter_plain_lines():
    import io

    from biasedmin import _progress

    stream = io.StringIO()
    with _progress.showing(_progress.PlainReporter(stream, interval=0.2)):
        with _progress.task("outer"), _progress.task("inner", total=10) as t:
            t.counter[0] = 4  # as a kernel writes it
            time.sleep(1.0)
    text = stream.getvalue()
    assert "outer > inner: 40 % (4 of 10)" in text, text
    with _progress.task("nobody listens", total=1) as t:  # no reporter: nothing happens
        t.update(1)


# ----------------------------------------------------------------------------- item 22: first-run compile
def _pty_run(args: list[str], env: dict, cwd: Path) -> tuple[int, str, str]:
    """Run with stderr on a pseudo-terminal (as in a shell) and stdout on a pipe."""
    import pty

    master, slave = pty.openpty()
    proc = subprocess.Popen([sys.executable, *args], stdout=subprocess.PIPE, stderr=slave, env=env, cwd=cwd,
                            text=True)
    os.close(slave)
    err = b""
    while True:
        try:
            chunk = os.read(master, 65536)
        except OSError:
            break
        if not chunk:
            break
        err += chunk
    out = proc.stdout.read()
    proc.wait(timeout=600)
    os.close(master)
    return proc.returncode, out, err.decode("utf-8", "replace")


def test_item22_compile_notice_once_on_a_terminal_only(tmp_path):
    from biasedmin._compile import NOTICE

    m = tmp_path / "m.map"
    m.write_text("type octile\nheight 3\nwidth 4\nmap\n....\n.@@.\n....\n")
    args = ["-m", "biasedmin", "solve", str(m), "--start", "0,0", "--goal", "2,3", "--json"]
    env = _env(NUMBA_CACHE_DIR=str(tmp_path / "cache"), COLUMNS="200")
    code, out, err = _pty_run(args, env, tmp_path)
    assert code == 0, err
    assert json.loads(out)["length"] > 0  # stdout untouched
    assert err.count(NOTICE) == 1, err
    code, out, err = _pty_run(args, env, tmp_path)  # cached now: no notice
    assert code == 0 and NOTICE not in err, err
    cold = _env(NUMBA_CACHE_DIR=str(tmp_path / "cache2"))  # not a terminal: stderr stays empty
    proc = subprocess.run([sys.executable, *args], capture_output=True, text=True, env=cold, timeout=600)
    assert proc.returncode == 0 and proc.stderr == "", proc.stderr


def test_item22_compile_command_compiles_ahead(tmp_path):
    from biasedmin._compile import NOTICE

    env = _env(NUMBA_CACHE_DIR=str(tmp_path / "cache"), COLUMNS="200")
    only = ["--only", "solve: event"]  # the event method and paths: the kernels a default solve uses
    proc = subprocess.run([sys.executable, "-m", "biasedmin", "compile", *only], capture_output=True,
                          text=True, env=env, timeout=900)
    assert proc.returncode == 0, proc.stderr
    kernels = [ln.split() for ln in proc.stderr.splitlines() if ln.startswith("  ")]
    names = {k[0] for k in kernels}
    assert {"engines.numba.grid_event.grid_event", "engines.numba._common.trace_path",
            "engines.numba.csr_event.csr_event"} <= names
    assert all(k[-1] == "s" and float(k[-2]) >= 0 for k in kernels)
    assert "compiled" in proc.stderr.splitlines()[-1]
    m = tmp_path / "m.map"
    m.write_text("type octile\nheight 3\nwidth 4\nmap\n....\n.@@.\n....\n")
    code, out, err = _pty_run(["-m", "biasedmin", "solve", str(m), "--start", "0,0", "--goal", "2,3"], env,
                              tmp_path)
    assert code == 0 and NOTICE not in err, err  # nothing left to compile
    again = subprocess.run([sys.executable, "-m", "biasedmin", "compile", *only], capture_output=True,
                           text=True, env=env, timeout=900)
    assert "every kernel was compiled already" in again.stderr, again.stderr


def test_item22_make_compiles_before_demo_and_tests():
    make = (Path(__file__).resolve().parents[2] / "Makefile").read_text()
    for target, runner in (("test", "pytest"), ("demo", "biasedmin demo")):
        recipe = make.split(f"\n{target}:", 1)[1].split("\n\n", 1)[0]
        assert "biasedmin compile" in recipe and recipe.index("biasedmin compile") < recipe.index(runner), recipe


def test_item22_one_specialisation_per_argument_types(tmp_path):
    """A kernel called from kernels with different constants is compiled once (numba: once per constant; the
    DP45 stage kernel was compiled six times, once per stage index)."""
    code = ("from biasedmin._compile import njit\n"
            "@njit(cache=False)\n"
            "def callee(a, s):\n"
            "    return a + s\n"
            "@njit(cache=False)\n"
            "def caller(a):\n"
            "    return callee(a, 0) + callee(a, 1) + callee(a, 2) + callee(a, -1)\n"
            "assert caller(1.0) == 6.0\n"
            "print(len(callee.signatures), callee.signatures[0])\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300, env=_env())
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["1", "(float64,", "int64)"], proc.stdout


def test_item22_every_kernel_is_declared_through_biasedmin_compile():
    """Every compiled kernel of the package is a :class:`biasedmin._compile.Kernel` (one specialisation per
    argument types, registered for ``biasedmin compile``), none a plain numba dispatcher."""
    import importlib
    import pkgutil

    from numba.core.dispatcher import Dispatcher

    from biasedmin._compile import KERNELS, Kernel

    mine = ("biasedmin.engines.", "biasedmin.coverage._kernels", "biasedmin.coverage._tour_kernels",
            "biasedmin.coverage._shortcut_kernels")
    plain = []
    for info in pkgutil.walk_packages(bm.__path__, "biasedmin."):
        if not info.name.startswith(mine) or info.name.startswith("biasedmin.engines.dask"):
            continue
        mod = importlib.import_module(info.name)
        for name, obj in vars(mod).items():
            if isinstance(obj, Dispatcher) and obj.py_func.__module__ == info.name and not isinstance(obj, Kernel):
                plain.append(f"{info.name}.{name}")
    assert plain == [], plain
    assert len(KERNELS) > 100


def test_item22_grid_and_graph_topologies_share_kernel_types():
    """The kernels taking a topology see the same array types for a graph and a grid: one compile serves both."""
    from numba import typeof

    from biasedmin.engines.numba.topology import topology

    g, _ = bm.datasets.paper_graph()
    grid = bm.GridMap(np.ones((3, 4), bool), connectivity=8)
    tg, tm = topology(g), topology(grid)
    assert [typeof(a) for a in tg] == [typeof(a) for a in tm]
