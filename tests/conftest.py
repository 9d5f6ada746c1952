"""Shared fixtures. The test tree mirrors ``src/biasedmin`` (``engines/numba/test_grid_event.py`` tests
``engines/numba/grid_event.py``, ``io/test_ros.py`` tests ``io/ros.py``, ...); ``regressions/`` holds the tests
that pin the bugs of earlier issues, ``cli/`` the command line.

The folders have no ``__init__.py``: pytest's default ``prepend`` import mode puts each test file's folder and
this one on ``sys.path``, so the helpers here (``helpers``, ``_gridcheck``, ``_dyn_reference``, ``_exact``,
``error_catalogue``) import by their bare names from any folder; test file basenames must therefore be unique
across the whole tree.
"""

from __future__ import annotations

from pathlib import Path

import pytest

SHARED = Path(__file__).resolve().parents[1].parent / "shared"


@pytest.fixture(scope="session")
def shared_data() -> Path:
    data = SHARED / "data"
    if not data.is_dir():
        pytest.skip(f"shared data folder not found at {data} (tests on real maps need ../shared)")
    return data


class Served:
    """A ``biasedmin serve`` subprocess on a free port: ``url`` (with the token), ``base``, ``token``."""

    def __init__(self, proc, url: str) -> None:
        self.proc, self.url = proc, url
        self.base, _, self.token = url.partition("?token=")

    def stop(self) -> int:
        """Ctrl-C (SIGINT), as a person would; the exit code."""
        import signal
        import subprocess

        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        return self.proc.returncode


def start_server(*args: str, timeout: float = 180.0) -> Served:
    """Start ``python -m biasedmin serve --port 0 --no-browser ARGS`` and wait for its one line."""
    import os
    import queue
    import subprocess
    import sys
    import threading
    import time

    proc = subprocess.Popen([sys.executable, "-m", "biasedmin", "serve", "--port", "0", "--no-browser", *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "PYTHONUNBUFFERED": "1"})
    t0 = time.monotonic()
    got: queue.Queue = queue.Queue()  # a thread reads the lines: select() cannot see Python's read buffer
    threading.Thread(target=lambda: [got.put(x) for x in iter(proc.stdout.readline, "")], daemon=True).start()
    lines: list[str] = []
    while len(lines) < 5 and not (lines and "biasedmin serving at " in lines[-1]):
        try:
            lines.append(got.get(timeout=max(0.1, timeout - (time.monotonic() - t0))))
        except queue.Empty:
            break
    line = lines[-1] if lines else ""
    if "biasedmin serving at " not in line:
        proc.kill()
        raise RuntimeError(f"the server did not start ({time.monotonic() - t0:.0f} s): {line!r} "
                           f"{proc.stderr.read()[-2000:]}")
    served = Served(proc, line.split("biasedmin serving at ", 1)[1].strip())
    served.before = lines[:-1]
    return served


@pytest.fixture(scope="module")
def served():
    """A server for the tests of one module (started once, stopped with Ctrl-C at the end)."""
    s = start_server()
    yield s
    s.stop()


@pytest.fixture()
def saved_figs(monkeypatch):
    """Every matplotlib Figure saved during the test (still inspectable after plt.close)."""
    import matplotlib.figure

    figs = []
    orig = matplotlib.figure.Figure.savefig

    def spy(self, *a, **k):
        figs.append(self)
        return orig(self, *a, **k)

    monkeypatch.setattr(matplotlib.figure.Figure, "savefig", spy)
    return figs
