"""``biasedmin compile`` in several processes (_warmup: lanes, the lock on numba's cache saves, the lanes' end).

The command's single-process behaviour (what it compiles, the notice, the Makefile) is tested in
tests/regressions/test_soundness_runtime.py (item 22).
"""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys
from pathlib import Path

import pytest
from helpers import alive, children

import biasedmin as bm
from biasedmin import _warmup as W

SRC = str(Path(__file__).resolve().parents[1] / "src")
posix = pytest.mark.skipif(os.name != "posix", reason="flock and signals: POSIX")


def _env(**extra: str) -> dict:
    return {**os.environ, "PYTHONPATH": SRC + os.pathsep + os.environ.get("PYTHONPATH", ""), **extra}


def test_lanes_share_every_workload_once_longest_first():
    work = [(t, s) for t, _, s in W.WORKLOADS]
    for n in (1, 2, 3, 4, len(work), len(work) + 3):
        shares = W.lanes(work, n)
        assert len(shares) == min(n, len(work)) and all(shares)
        assert sorted(t for share in shares for t in share) == sorted(t for t, _ in work)
        for share in shares:  # the workloads' own order within each process
            assert share == [t for t, _ in work if t in share]
        loads = [sum(dict(work)[t] for t in share) for share in shares]
        # longest first to the least loaded: no process carries more than the least one plus the longest workload
        assert max(loads) <= min(loads) + max(s for _, s in work) + 1e-9
    # by hand: 30 to the first, 20 and then 10 to the second (less so far), 5 to the first (a tie: the first)
    assert W.lanes([("a", 5.0), ("b", 30.0), ("c", 20.0), ("d", 10.0)], 2) == [["a", "b"], ["c", "d"]]
    assert W.lanes([], 2) == []


@pytest.mark.parametrize("jobs", [-1, 1.5, True, "2", None])
def test_bad_jobs_refused_before_any_work(jobs, monkeypatch):
    ran = []
    monkeypatch.setattr(W, "_run_lane", lambda *a: ran.append(a))
    with pytest.raises(bm.ParameterError, match="jobs must be an integer >= 0"):
        W.warm_up(lambda line: None, ["mazes"], jobs)
    assert not ran


@pytest.mark.parametrize("only", [["bogus"], ["mazes", "solve: bogus"]])
def test_unknown_part_refused_before_any_work(only, monkeypatch):
    ran = []
    monkeypatch.setattr(W, "_run_lane", lambda *a: ran.append(a))
    with pytest.raises(bm.ParameterError, match=r"no part's title starts with .*bogus.*\(the parts: consensus, "):
        W.warm_up(lambda line: None, only, 1)
    assert not ran


def test_cli_refuses_negative_jobs():
    proc = subprocess.run([sys.executable, "-m", "biasedmin", "compile", "--jobs", "-1"], capture_output=True,
                          text=True, env=_env(), timeout=120)
    assert proc.returncode == 2 and "--jobs" in proc.stderr, proc.stderr


@posix
def test_saves_hold_the_lock_and_the_patch_is_undone(tmp_path, monkeypatch):
    import fcntl

    from numba.core import caching

    original, seen = caching.IndexDataCacheFile.save, []

    def probe(self, key, data):  # another process tries the lock while this save runs
        code = ("import fcntl, sys\nf = open(sys.argv[1], 'a')\ntry:\n    fcntl.flock(f, fcntl.LOCK_EX | "
                "fcntl.LOCK_NB)\nexcept BlockingIOError:\n    sys.exit(3)\n")
        seen.append(subprocess.run([sys.executable, "-c", code, lock], timeout=60).returncode)

    monkeypatch.setattr(caching.IndexDataCacheFile, "save", probe)
    with W._locked_saves() as lock:
        assert Path(lock).exists()
        caching.IndexDataCacheFile.save(None, "key", "data")
        with open(lock, "a") as f:  # between saves the lock is free
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
    assert seen == [3]  # held during the save
    assert caching.IndexDataCacheFile.save is probe and not Path(lock).exists()
    monkeypatch.setattr(caching.IndexDataCacheFile, "save", original)
    given = tmp_path / "given.lock"  # a lane's lock, given by its parent: left in place
    load = caching.IndexDataCacheFile.load
    with W._locked_saves(str(given)):
        pass
    assert caching.IndexDataCacheFile.save is original and caching.IndexDataCacheFile.load is load


@posix
def test_a_load_waits_for_a_save_under_way(tmp_path):
    # a save writes the function's index, then its entry: a load in between, where the index was stale (the
    # source edited since; its entry files left on disk), read the old entry file under the new key. Here the
    # saving thread holds the lock as another process would; the load must wait and get the new entry.
    import threading
    import time

    from numba.core import caching

    caching.IndexDataCacheFile(str(tmp_path), "f", "old stamp").save("k_old", "OLD code")  # entry 1, stale now
    new = caching.IndexDataCacheFile(str(tmp_path), "f", "new stamp")
    written, save_data = threading.Event(), caching.IndexDataCacheFile._save_data

    def slowed(self, name, data):  # the index is written already; the entry comes 0.5 s later
        written.set()
        time.sleep(0.5)
        save_data(self, name, data)

    with W._locked_saves():
        caching.IndexDataCacheFile._save_data = slowed
        try:
            saver = threading.Thread(target=new.save, args=("k", "NEW code"))
            saver.start()
            assert written.wait(30)
            got = new.load("k")
            saver.join(30)
        finally:
            caching.IndexDataCacheFile._save_data = save_data
    assert got == "NEW code"


def test_no_file_lock_means_one_process(monkeypatch):
    # no fcntl (Windows): nothing patched, no lock file, and warm_up compiles in this process alone
    from numba.core import caching

    monkeypatch.setitem(sys.modules, "fcntl", None)  # import fcntl now raises ImportError
    save, load = caching.IndexDataCacheFile.save, caching.IndexDataCacheFile.load
    with W._locked_saves() as lock:
        assert lock is None and caching.IndexDataCacheFile.save is save and caching.IndexDataCacheFile.load is load
    ran = []
    monkeypatch.setattr(W, "_run_lane", lambda chosen, report, end: ran.append([t for t, _, _ in chosen]))
    monkeypatch.setattr(W, "_Lane", None)  # never started
    W.warm_up(lambda line: None, ["mazes", "solve: scipy"], 2)
    assert ran == [["solve: scipy matrices, biasedmin.csgraph", "mazes: the paper maze"]]


@posix  # lanes need the file lock
def test_a_lane_that_fails_to_start_stops_the_others(monkeypatch):
    # the second lane's start fails (no process: out of memory, too many files): the first is stopped all the same
    made, stopped = [], []

    class Fake:
        def __init__(self, titles, lock, report, end):
            if made:
                raise OSError("no second process")
            made.append(self)

        def wait(self, limit=None):
            pass

        def stop(self):
            stopped.append(self)

    monkeypatch.setattr(W, "_Lane", Fake)
    monkeypatch.setattr(W, "_run_lane", lambda *args: None)
    with pytest.raises(OSError, match="no second process"):
        W.warm_up(lambda line: None, ["mazes", "solve: scipy", "solve: event"], 3)
    assert len(made) == 1 and stopped == made


@posix  # lanes need the file lock
def test_reports_one_line_at_a_time(monkeypatch):
    # a lane's reader thread and this process report side by side: the caller's report is never entered twice
    # at once (print's line and its newline are two writes)
    import threading
    import time

    busy, overlaps = threading.Lock(), []

    def report(line):
        if not busy.acquire(blocking=False):
            overlaps.append(line)
            return
        time.sleep(0.002)
        busy.release()

    class Fake:  # a lane whose reader reports titles and kernels while this process does
        def __init__(self, titles, lock, report, end):
            self.titles = titles
            self.thread = threading.Thread(target=lambda: [f(*a) for _ in range(100) for f, a in
                                                           ((report, ("a title",)), (end, ("kernel", 1.0)))])
            self.thread.start()

        def wait(self, limit=None):
            self.thread.join()

        stop = wait

    def here(chosen, report, end):
        for _ in range(100):
            report("my title")
            end("mine", 1.0)

    monkeypatch.setattr(W, "_Lane", Fake)
    monkeypatch.setattr(W, "_run_lane", here)
    times = W.warm_up(lambda line: report(line), ["mazes", "solve: scipy"], 2)
    assert overlaps == [] and times == {"kernel": 100.0, "mine": 200.0}  # this one ran twice (its share, the rest)


@posix
def test_two_processes_compile_into_one_cold_cache(tmp_path):
    # two small workloads in two processes on an empty cache: the kernels of both reported (the lane's passed
    # on by its reader), the cache then complete (a second run compiles nothing), and what it compiled works
    env = _env(NUMBA_CACHE_DIR=str(tmp_path / "cache"), COLUMNS="200")
    only = ["--only", "mazes", "--only", "solve: scipy"]
    proc = subprocess.run([sys.executable, "-m", "biasedmin", "compile", "--jobs", "2", *only], capture_output=True,
                          text=True, env=env, timeout=900)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stderr.splitlines()
    assert "mazes: the paper maze" in lines and "solve: scipy matrices, biasedmin.csgraph" in lines
    names = {ln.split()[0] for ln in lines if ln.startswith("  ")}
    assert {"_mazes._dfs_tree", "engines.numba.csr_event.csr_expand"} <= names, names  # one of each workload
    assert lines[-1].startswith("compiled ")
    again = subprocess.run([sys.executable, "-m", "biasedmin", "compile", "--jobs", "1", *only],
                           capture_output=True, text=True, env=env, timeout=900)
    assert "every kernel was compiled already" in again.stderr, again.stderr
    # the kernels loaded from that cache give scipy's distances (a random graph, int32 indices as scipy's)
    check = ("import numpy as np, scipy.sparse as sp, scipy.sparse.csgraph as cg\n"
             "from biasedmin import csgraph\n"
             "a = sp.random(300, 300, density=0.02, random_state=5, format='csr') * 10 + 0\n"
             "a.data += 0.1\n"
             "d, p = csgraph.dijkstra(a, indices=0, return_predecessors=True)\n"
             "print(np.allclose(d, cg.dijkstra(a, indices=0)), np.isfinite(d).sum())\n")
    run = subprocess.run([sys.executable, "-c", check], capture_output=True, text=True, env=env, timeout=300)
    assert run.returncode == 0 and run.stdout.split()[0] == "True" and int(run.stdout.split()[1]) > 100, \
        run.stdout + run.stderr


@posix  # lanes need the file lock
def test_an_interrupted_compile_stops_its_lanes(monkeypatch):
    # a Ctrl-C (KeyboardInterrupt) in this process's own share: every lane process killed, nothing left running
    started = []
    real = W._Lane.__init__

    def spy(self, *args):
        real(self, *args)
        started.append(self)
    monkeypatch.setattr(W._Lane, "__init__", spy)

    def interrupted(chosen, report, end):
        raise KeyboardInterrupt
    monkeypatch.setattr(W, "_run_lane", interrupted)
    with pytest.raises(KeyboardInterrupt):
        W.warm_up(lambda line: None, ["mazes", "solve: scipy"], 2)
    assert len(started) == 1 and started[0].proc.poll() is not None


def test_the_background_compile_is_a_lane_under_its_callers_lock(monkeypatch):
    # compile_in_background (the demo's): a lane process for the part's workloads, under the caller's lock, dying
    # with the caller; none without a lock (no fcntl), for a part no title starts with, or where it is cached
    started = []
    monkeypatch.setattr(subprocess, "Popen", lambda args, **kw: started.append((args, kw.get("env"))) or "proc")
    monkeypatch.setattr(W, "_cached", lambda probe: False)
    monkeypatch.setattr(os, "cpu_count", lambda: 2)
    monkeypatch.delenv("BIASEDMIN_NO_PREFETCH", raising=False)
    assert W.compile_in_background("cover: paper and smooth", None, "/tmp/x.lock") == "proc"
    (args, env), = started
    assert args[1:] == ["-c", W._LANE_CODE, "cover: paper and smooth (the demo's)"]
    assert env[W._LOCK_ENV] == "/tmp/x.lock" and env[W._PARENT_ENV] == str(os.getpid())
    assert W.compile_in_background("cover: paper and smooth", None, None) is None
    assert W.compile_in_background("no such part", None, "/tmp/x.lock") is None
    monkeypatch.setattr(W, "_cached", lambda probe: True)
    assert W.compile_in_background("cover: paper and smooth", None, "/tmp/x.lock") is None and len(started) == 1


@posix
def test_a_hung_lane_is_killed_and_its_share_compiled_here(monkeypatch):
    # a lane that never ends (its process replaced by a sleep): killed after its limit, its share run here
    import time

    real = W._Lane.__init__
    lanes_made, ran = [], []

    def sleeper(self, titles, lock, report, end):
        real(self, titles, lock, report, end)
        self.proc.kill()
        self.proc.wait()
        self.reader.join()
        self.proc = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(600)"], stdout=subprocess.PIPE,
                                     text=True)
        lanes_made.append(self)
    monkeypatch.setattr(W._Lane, "__init__", sleeper)
    monkeypatch.setattr(W._Lane, "_read", lambda self, report, end: None)
    monkeypatch.setattr(W, "_run_lane", lambda chosen, report, end: ran.append([t for t, _, _ in chosen]))
    monkeypatch.setattr(W, "LANE_WAIT", 0.0)
    monkeypatch.setattr(W, "LANE_SLACK", 1.0)
    t0 = time.monotonic()
    W.warm_up(lambda line: None, ["mazes", "solve: scipy"], 2)
    assert time.monotonic() - t0 < 30
    (lane,), = [lanes_made]
    assert lane.proc.poll() is not None  # killed
    assert ran == [["mazes: the paper maze"], ["solve: scipy matrices, biasedmin.csgraph"]]  # its share here


def _tree(pid: int) -> list[int]:
    """The processes below ``pid`` (from /proc), children first."""
    return [k for c in children(pid) for k in (c, *_tree(c))]



@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="/proc and PR_SET_PDEATHSIG: Linux")
def test_a_killed_compile_leaves_no_process_and_no_lock(tmp_path):
    # SIGTERM to the command alone (not its process group): its supervisor kills the command's process with
    # SIGKILL, which runs no cleanup; the lane must die with it (PR_SET_PDEATHSIG) and the lock file go (announced
    # to the supervisor, which removes it)
    import signal
    import tempfile
    import time

    env = _env(NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    args = [sys.executable, "-m", "biasedmin", "compile", "--jobs", "2", "--only", "solve: continuous",
            "--only", "simulate"]
    proc = subprocess.Popen(args, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    try:
        t0, kids = time.monotonic(), []
        while len(kids) < 2 and time.monotonic() - t0 < 120:  # the command's process and its lane
            kids = _tree(proc.pid)
            time.sleep(0.05)
        assert len(kids) >= 2, proc.stderr.read() if proc.poll() is not None else kids
        time.sleep(1.0)
        kids = _tree(proc.pid)
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(timeout=60) == 128 + signal.SIGTERM
        t1 = time.monotonic()
        while any(alive(k) for k in kids) and time.monotonic() - t1 < 10:
            time.sleep(0.05)
        assert not any(alive(k) for k in kids), kids
        left = [f for f in os.listdir(tempfile.gettempdir())
                if any(f.startswith(f"biasedmin-compile-{k}-") for k in kids)]
        assert not left, left
    finally:
        if proc.poll() is None:
            proc.kill()
        for k in _tree(proc.pid):
            with contextlib.suppress(ProcessLookupError):
                os.kill(k, signal.SIGKILL)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG: Linux")
def test_die_with_kills_a_process_when_its_parent_dies():
    # a parent that starts a child (die_with, then a silent minute) and is then SIGKILLed: the child goes at once
    import signal
    import time

    child = ("import os, sys, time\nfrom biasedmin._interrupt import die_with\ndie_with(int(sys.argv[1]))\n"
             "print('ready', flush=True)\ntime.sleep(60)\n")
    parent = ("import os, subprocess, sys, time\n"
              f"p = subprocess.Popen([sys.executable, '-c', {child!r}, str(os.getpid())], stdout=subprocess.PIPE,"
              " text=True)\n"
              "assert p.stdout.readline() == 'ready\\n'\nprint(p.pid, flush=True)\ntime.sleep(60)\n")
    proc = subprocess.Popen([sys.executable, "-c", parent], stdout=subprocess.PIPE, text=True, env=_env())
    try:
        pid = int(proc.stdout.readline())
        assert alive(pid)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
        t0 = time.monotonic()
        while alive(pid) and time.monotonic() - t0 < 5:
            time.sleep(0.02)
        assert not alive(pid)
    finally:
        proc.kill()


@posix  # the lock file (fcntl)
def test_a_lane_dies_with_its_parent_and_the_lock_is_announced(tmp_path, monkeypatch):
    # the lane's process arms die_with with the pid its parent gave; the own lock file is announced to the
    # command's supervisor under a pattern that names this process only, before it is made
    from biasedmin import _interrupt

    armed, announced = [], []
    monkeypatch.setattr(_interrupt, "die_with", lambda pid: armed.append(pid))
    monkeypatch.setattr(_interrupt, "announce", lambda folder, prefix, suffix: announced.append((folder, prefix,
                                                                                                 suffix)))
    monkeypatch.setattr(W, "_run_lane", lambda chosen, report, end: None)
    monkeypatch.setenv(W._PARENT_ENV, "4242")
    monkeypatch.setenv(W._LOCK_ENV, str(tmp_path / "given.lock"))
    W._lane_main(["mazes: the paper maze"])
    assert armed == [4242] and announced == []  # a given lock is its parent's to remove
    monkeypatch.delenv(W._LOCK_ENV)
    with W._locked_saves() as lock:
        (folder, prefix, suffix), = announced
        assert prefix == f"biasedmin-compile-{os.getpid()}-" and suffix == ".lock"
        assert Path(lock).parent == folder and Path(lock).name.startswith(prefix) and lock.endswith(suffix)
