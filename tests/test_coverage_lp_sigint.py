"""The coverage LPs solve in a child process (coverage/_lp_solve.py, issue 18): Ctrl-C stops them at once.

HiGHS takes SIGINT for itself while it solves, so before this a Ctrl-C during ``lp_time_bound`` was lost (the
solve ran to its end and returned normally). Here: a SIGINT sent mid-solve to a process running
``lp_time_bound``, ``lp_axes`` or ``bm.cover`` raises KeyboardInterrupt within about a second and leaves no
child process (checked by pid); a killed parent takes its LP child with it; the answers are linprog's in-process
ones bit for bit; a child forked after the parent ran HiGHS (a multi-threaded MIP) and numba's parallel kernels
solves and returns; without fork the solve runs in-process.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest
from helpers import alive, children
from scipy.optimize import linprog

import biasedmin as bm
from biasedmin.coverage import _lp_solve, lp_axes, lp_bound
from biasedmin.coverage.lp_bound import lp_time_bound
from biasedmin.coverage.metrics import PlanTime

linux = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the LP child process is Linux only")


def _gone(pids: list[int], since: float, limit: float = 2.0) -> None:
    """Assert that the processes ``pids`` end within ``limit`` s of ``since`` (the signal)."""
    while any(alive(p) for p in pids) and time.monotonic() - since < limit:
        time.sleep(0.01)
    assert not any(alive(p) for p in pids), f"child processes still running {limit} s after the signal: {pids}"


def _program(grid: bm.GridMap, start: tuple[int, int]) -> tuple:
    comp = lp_bound._component(np.asarray(grid.free, dtype=bool), start)
    flat, nb = lp_bound._neighbours(comp)
    s = int(np.searchsorted(flat, start[0] * grid.shape[1] + start[1]))
    return lp_bound._program(nb, s, grid.resolution / 0.3, (np.pi / 2) / 0.52, None)[:5]


_MAPS = [(bm.GridMap(np.ones((4, 7), bool), resolution=0.3), (0, 0)),
         (bm.datasets.room_grid(3, 4, 5, seed=2), None),
         (bm.datasets.floor_plan(30, 40, seed=3, min_room=6, door=2), None)]
_MAPS = [(g, s if s is not None else tuple(int(v) for v in np.argwhere(g.free)[0])) for g, s in _MAPS]


# a script for a subprocess: build the map, run the call; KeyboardInterrupt -> its time printed, exit 7
_SCRIPT = """
import signal, sys, time, numpy as np, biasedmin as bm
signal.signal(signal.SIGINT, signal.default_int_handler)  # a pytest started as a background job passes SIGINT ignored
from biasedmin.coverage import lp_axes
from biasedmin.coverage.lp_bound import lp_time_bound
from biasedmin.coverage.metrics import PlanTime
{setup}
g = {grid}
s = tuple(int(v) for v in np.argwhere(g.free)[0])
try:
    {call}
    print("returned", flush=True)
except BaseException as exc:  # a Ctrl-C in a compiled kernel's call surfaces as numba's SystemError, caused by it
    t, e = time.monotonic(), exc
    while e is not None and not isinstance(e, KeyboardInterrupt):
        e = e.__cause__ or e.__context__
    if e is None:
        raise
    print("KeyboardInterrupt", t, type(exc).__name__, flush=True)
    sys.exit(7)
"""


# the floor plan of 23k cells: its LP solves for ~10 s here (lp_time_bound: 3.9 s on 11k cells at load 7)
_PLAN = "bm.datasets.floor_plan(140, 200, seed=1, min_room=10, door=3)"


def _interrupt(call: str, grid: str = _PLAN, setup: str = "", marker: str = "", wait: float = 0.5,
               sig: int = signal.SIGINT, limit: float = 2.0) -> tuple:
    """Run ``call`` in a subprocess on map ``grid`` (after ``setup``), send ``sig`` ``wait`` s after its first
    child process appears (the LP's) and it printed the line ``marker``; (return code, its output, seconds from
    the signal to the KeyboardInterrupt (to the exit where there was none), the children and their children
    seen, all gone within ``limit`` s of the signal). The clock is the system's monotonic one, as the script's."""
    code = _SCRIPT.format(grid=grid, setup=setup, call=call)
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    try:
        t0 = time.monotonic()
        kids: list[int] = []
        while not kids and proc.poll() is None and time.monotonic() - t0 < 120:
            kids = children(proc.pid)
            time.sleep(0.005)
        assert kids, f"no child process appeared: {proc.communicate()}"
        seen = ""
        while marker and marker not in seen and proc.poll() is None:
            seen += proc.stdout.readline()
        time.sleep(wait)
        assert proc.poll() is None, "the call ended before the signal: make the map bigger"
        kids = sorted(set(kids) | set(children(proc.pid)))  # and those started since (lp_round's milp)
        kids = sorted(set(kids) | {g for k in kids for g in children(k)})  # their helpers (lp_round's split)
        t1 = time.monotonic()
        proc.send_signal(sig)
        _gone(kids, t1, limit)  # before communicate(): an orphan would hold the output pipes open until it ends
        out, err = proc.communicate(timeout=60)
        out = seen + out
        t2 = time.monotonic()
        for line in out.splitlines():
            if line.startswith("KeyboardInterrupt "):
                t2 = float(line.split()[1])
        return proc.returncode, out + err, t2 - t1, kids
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()


def _raised_at_once(rc: int, out: str, seconds: float, kids: list, least_kids: int = 0) -> None:
    """What every SIGINT test of an LP wait asks: a KeyboardInterrupt (the script's exit code 7), not the call's
    return, within 1 s of the signal, at least ``least_kids`` LP children seen and none of them left."""
    assert rc == 7 and "KeyboardInterrupt" in out and "returned" not in out, out
    assert seconds < 1.0, f"{seconds:.2f} s from SIGINT to KeyboardInterrupt"
    time.sleep(0.05)
    assert len(kids) >= least_kids, kids
    assert not any(alive(k) for k in kids), f"child processes left: {kids}"


@linux
@pytest.mark.parametrize("call", ["lp_time_bound(g, s)", "lp_axes.lp_axes(g.free, int(s[0] * g.shape[1] + s[1]), "
                                                         "PlanTime(g.shape[1], 1, 1, 1))",
                                  # the windows' LPs, all in one child (highspy's): 24 tiles, ~2 s here
                                  "lp_axes.lp_axes(g.free, int(s[0] * g.shape[1] + s[1]), "
                                  "PlanTime(g.shape[1], 1, 1, 1), window=(40, 6))"])
def test_sigint_mid_solve_raises_at_once(call):
    rc, out, seconds, kids = _interrupt(call)
    _raised_at_once(rc, out, seconds, kids)


# the planner's wait for its LP lanes: on an open 60 x 60 room the LP (degenerate there) takes seconds and the
# planning before it a fraction of that; the gate is opened (LP_SHARE) so that the planner waits for the LP
# rather than killing it, and the script says when it starts to collect it
def _announcing(prelude: str, method: str) -> str:
    """A setup script: ``prelude``, then the planner's ``method`` (where it collects its LP) printing
    "collecting" before it runs."""
    return prelude + f"""
collect_lp = PL.CoveragePlanner.{method}
def collect(self, *args):
    print("collecting", flush=True)
    return collect_lp(self, *args)
PL.CoveragePlanner.{method} = collect
"""


_COLLECT = _announcing("""
from biasedmin.coverage import lp_axes as LA, planner as PL
LA.LP_SHARE = 100.0
""", "_lp_lanes")


@linux
def test_sigint_while_cover_waits_for_its_lp():
    # the planner started the LP child at the beginning of plan() and now waits for it (Job.result)
    rc, out, seconds, kids = _interrupt("bm.cover(g, s)", grid="bm.datasets.open_rectangle(60, 60)", setup=_COLLECT,
                                        marker="collecting", wait=0.2)
    _raised_at_once(rc, out, seconds, kids)


# while the LP child solves, the parent makes the plain labellings' matrices and orders (rank_tour.PlainAhead.step,
# called from _lp_lanes): a Ctrl-C in one of those steps (compiled kernels) must raise there and kill the child too
_AHEAD = _COLLECT + """
from biasedmin.coverage import rank_tour as RK
ahead_step = RK.PlainAhead.step
def step(self, *args):
    print("ahead", flush=True)
    return ahead_step(self, *args)
RK.PlainAhead.step = step
RK.PlainAhead.fits = lambda self, spent: True  # the pieces made whatever the budget (the gate is opened too)
"""


@linux
def test_sigint_while_cover_works_ahead_of_its_lp():
    rc, out, seconds, kids = _interrupt("bm.cover(g, s)", grid="bm.datasets.open_rectangle(60, 60)", setup=_AHEAD,
                                        marker="ahead", wait=0.01)
    _raised_at_once(rc, out, seconds, kids, least_kids=1)
    assert "collecting" in out  # the step ran inside the LP's collection


# the big maps' LP lanes (beyond sink_search // 2 cells): the LP starts in a child at plan()'s beginning, and
# the parent collects it after the portfolio (_lp_collect), its windows then shared with a second child; on a
# 100 x 100 open room (the LP degenerate there: seconds per 60 x 60 tile, tens of seconds for the whole map's LP)
# the portfolio ends first; the gate is opened
_COLLECT_BIG = _announcing("""
from biasedmin.coverage import planner as PL
PL.BIG_LP_SHARE = 100.0
""", "_lp_collect")


@linux
@pytest.mark.parametrize("window", [0, 60])
def test_sigint_while_cover_waits_for_its_big_lp(window):
    # lp_window 0: one child solving the whole map's LP; 60: the tiles' queue, two children by then
    rc, out, seconds, kids = _interrupt(f"bm.cover(g, s, lp_big=10**6, lp_window={window})",
                                        grid="bm.datasets.open_rectangle(100, 100)", setup=_COLLECT_BIG,
                                        marker="collecting", wait=0.3)
    _raised_at_once(rc, out, seconds, kids, least_kids=1 if window == 0 else 2)


@linux
def test_a_killed_parent_takes_its_lp_child_along():
    # SIGKILL cannot be caught: the child dies with its parent (PR_SET_PDEATHSIG); the biasedmin command's
    # supervisor kills the command's process so on Ctrl-C
    rc, out, _, kids = _interrupt("lp_time_bound(g, s)", sig=signal.SIGKILL)  # the child ends within 2 s
    assert rc == -signal.SIGKILL and kids


@pytest.mark.parametrize("i", range(len(_MAPS)))
def test_answers_equal_linprog_in_process(i, monkeypatch):
    monkeypatch.setattr(_lp_solve, "SMALL_VARS", 0)  # every LP in a child, the 28-cell one too
    grid, start = _MAPS[i]
    c, a_ub, b_ub, a_eq, b_eq = _program(grid, start)
    ref = linprog(c, A_ub=a_ub, b_ub=b_ub, A_eq=a_eq, b_eq=b_eq, bounds=(0, None), method="highs")
    got = _lp_solve.solve_lp(c, A_ub=a_ub, b_ub=b_ub, A_eq=a_eq, b_eq=b_eq, bounds=(0, None), method="highs")
    assert got.status == ref.status == 0 and got.fun == ref.fun
    assert np.array_equal(got.x, ref.x)
    assert np.array_equal(got.eqlin.marginals, ref.eqlin.marginals)
    assert np.array_equal(got.ineqlin.marginals, ref.ineqlin.marginals)


@pytest.mark.parametrize("i", range(len(_MAPS)))
def test_bound_and_axes_equal_in_process(i, monkeypatch):
    monkeypatch.setattr(_lp_solve, "SMALL_VARS", 0)
    grid, start = _MAPS[i]
    forked = lp_time_bound(grid, start, max_overlap=0.2, cuts=1)
    reach, flat = lp_bound._component(np.asarray(grid.free, dtype=bool), start), start[0] * grid.shape[1] + start[1]
    objective = PlanTime(grid.shape[1], grid.resolution, 0.3, 0.52)
    axes = lp_axes.lp_axes(reach, flat, objective)
    monkeypatch.setattr(_lp_solve, "forks", lambda: False)
    here = lp_time_bound(grid, start, max_overlap=0.2, cuts=1)
    assert (forked.t_lb, forked.primal, forked.moves, forked.quarter_turns, forked.status, forked.cuts) == \
        (here.t_lb, here.primal, here.moves, here.quarter_turns, here.status, here.cuts)
    assert forked.status == "optimal"
    assert (axes >= 0).any() and np.array_equal(axes, lp_axes.lp_axes(reach, flat, objective))


def test_in_process_without_fork(monkeypatch):
    monkeypatch.setenv("BIASEDMIN_NO_FORK", "1")

    def no_fork():
        raise AssertionError("forked although BIASEDMIN_NO_FORK is set")
    monkeypatch.setattr(os, "fork", no_fork)
    assert not _lp_solve.forks()
    res = _lp_solve.solve_lp(np.array([1.0, 2.0]), A_ub=-np.eye(2), b_ub=-np.ones(2))
    assert res.status == 0 and res.x.tolist() == [1.0, 1.0]
    calls = []
    job = _lp_solve.Job(calls.append, 1)
    job.cancel()  # in-process: not run at all
    assert calls == [] and job.pid is None


@linux
def test_job_errors_and_cancel():
    with pytest.raises(ZeroDivisionError):
        _lp_solve.Job(divmod, 1, 0).result()
    job = _lp_solve.Job(time.sleep, 30)
    pid = job.pid
    assert pid is not None and alive(pid)
    job.cancel()
    assert job.pid is None and not alive(pid)
    job = _lp_solve.Job(time.sleep, 30)
    os.kill(job.pid, signal.SIGKILL)  # killed from outside: an error, not a hang or a wrong answer
    with pytest.raises(RuntimeError, match="killed by SIGKILL"):
        job.result()


@linux
def test_job_ready_never_blocks():
    job = _lp_solve.Job(time.sleep, 0.5)
    t0 = time.monotonic()
    assert not job.ready() and time.monotonic() - t0 < 0.2  # the child still sleeps; no wait for it
    while not job.ready():
        assert time.monotonic() - t0 < 30, "the child's answer never came"
        time.sleep(0.01)
    assert time.monotonic() - t0 >= 0.5 and job.result() is None and job.ready()
    job = _lp_solve.Job(time.sleep, 30)
    os.kill(job.pid, signal.SIGKILL)  # a dead child is ready too: result() then says how it ended
    t0 = time.monotonic()
    while not job.ready():
        assert time.monotonic() - t0 < 10
        time.sleep(0.01)
    with pytest.raises(RuntimeError, match="killed by SIGKILL"):
        job.result()
    assert _lp_solve.Job.here(sum, [1, 2]).ready()  # in-process: nothing to wait for


@linux
def test_child_solves_after_parent_threads():
    # the fork hazard: the parent's thread pools are not in the child. Here the parent first runs a HiGHS MIP on
    # 3 threads (HiGHS's task executor starts workers) and a numba parallel kernel (numba's pool), then the
    # child must still solve; in a subprocess so that a deadlock is a timeout, not a hung test run
    code = textwrap.dedent("""
        import os, warnings, numpy as np, numba
        from scipy.optimize import LinearConstraint, linprog, milp
        import biasedmin as bm
        from biasedmin.coverage import _lp_solve
        from biasedmin.coverage.lp_bound import lp_time_bound
        threads = lambda: len(os.listdir("/proc/self/task"))
        before = threads()
        a = np.ones((1, 40))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            milp(np.arange(1.0, 41.0), constraints=[LinearConstraint(a, 2.5, np.inf)], integrality=np.ones(40),
                 options={"threads": 3})
        after_mip = threads()
        from biasedmin._compile import njit
        @njit(parallel=True, cache=False)
        def twice(x):
            y = np.empty_like(x)
            for i in numba.prange(x.size):
                y[i] = 2 * x[i]
            return y
        twice(np.ones(1000))
        layer, at_fork = numba.threading_layer(), threads()  # raises where no pool was launched
        g = bm.datasets.floor_plan(30, 40, seed=3, min_room=6, door=2)
        s = tuple(int(v) for v in np.argwhere(g.free)[0])
        b = lp_time_bound(g, s)
        _lp_solve.forks = lambda: False
        assert b.t_lb == lp_time_bound(g, s).t_lb and b.optimal
        print("ok", before, after_mip, at_fork, layer)
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=180)
    assert out.returncode == 0 and out.stdout.startswith("ok"), out.stdout + out.stderr
    before, after_mip, at_fork = map(int, out.stdout.split()[1:4])
    assert after_mip > before  # HiGHS's workers were started in the parent
    assert at_fork > before  # threads beside the main one when the child was forked


def test_small_lps_solve_in_process(monkeypatch):
    grid, start = _MAPS[0]  # 28 cells: fewer variables than SMALL_VARS
    c, a_ub, b_ub, a_eq, b_eq = _program(grid, start)
    assert c.size <= _lp_solve.SMALL_VARS

    def no_fork():
        raise AssertionError("forked for a small LP")
    monkeypatch.setattr(os, "fork", no_fork)
    got = _lp_solve.solve_lp(c, A_ub=a_ub, b_ub=b_ub, A_eq=a_eq, b_eq=b_eq, bounds=(0, None), method="highs")
    ref = linprog(c, A_ub=a_ub, b_ub=b_ub, A_eq=a_eq, b_eq=b_eq, bounds=(0, None), method="highs")
    assert got.status == 0 and np.array_equal(got.x, ref.x)


@linux
def test_ctrl_c_of_biasedmin_cover_takes_the_lp_grandchild_along(tmp_path):
    # the command runs in a supervised child (_interrupt.supervise) that ignores SIGINT; on Ctrl-C the supervisor
    # SIGKILLs it, and the LP lanes' child under it must go too (PR_SET_PDEATHSIG), not solve on as an orphan
    import imageio.v3 as iio

    grid = bm.datasets.floor_plan(60, 80, seed=0, min_room=10, door=3)  # 3.9k cells: the LP lanes run
    path = tmp_path / "rooms.png"
    iio.imwrite(path, np.where(grid.free, 255, 0).astype(np.uint8))
    start = tuple(int(v) for v in np.argwhere(grid.free)[0])
    proc = subprocess.Popen([sys.executable, "-m", "biasedmin", "cover", str(path), "--start",
                             f"{start[0]},{start[1]}", "--connectivity", "4"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    try:
        t0, lp = time.monotonic(), []
        while not lp and proc.poll() is None and time.monotonic() - t0 < 120:
            lp = [g for c in children(proc.pid) for g in children(c)]
            time.sleep(0.002)
        assert lp, f"no LP child appeared under the command: {proc.communicate()}"
        proc.send_signal(signal.SIGINT)
        _gone(lp, time.monotonic())  # an orphan would solve on, holding the output pipes
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 130 and "interrupted" in err, (proc.returncode, err)


# lp_round's integer step (its LP and HiGHS's integer re-solves through highspy) runs in a child too: the script
# says when each re-solve starts (printed by the child, which shares the script's stdout); on the small-room plan
# the repairs after the second one take ~10 s here
# the integer step's HiGHS runs announced; after the second the step stays busy (its solves alone, since session
# 20's end pairing, can end before the signal: the test then saw the call return)
_MILP = """
import time
from biasedmin.coverage import lp_round as LR
mip, calls = LR._sub_mip, []
def said(*args, **kwargs):
    calls.append(1)
    print("milp", len(calls), flush=True)
    got = mip(*args, **kwargs)
    if len(calls) == 2:
        time.sleep(30)
    return got
LR._sub_mip = said
"""


@linux
def test_sigint_during_lp_round_milp():
    rc, out, seconds, kids = _interrupt("LR.lp_round_walk(g, s)", setup=_MILP, marker="milp 2", wait=1.0,
                                        grid="bm.datasets.floor_plan(60, 80, seed=0, min_room=10, door=3)")
    _raised_at_once(rc, out, seconds, kids)


# the integer step's helper (lp_round._solve_pieces: a round's pieces shared with a process beside the integer
# step's child, its child): the split forced on the first round; the helper says when it starts its share, which
# then takes 30 s (a slow solve: the signal is sent while it runs)
_HELPER = """
import os
from biasedmin.coverage import lp_round as LR
LR.SPLIT_WORK = 0
each = LR._each
def announced(solve, cols):
    print("helper", os.getpid(), flush=True)
    time.sleep(30)
    return each(solve, cols)
LR._each = announced
"""


@linux
def test_sigint_while_the_integer_steps_helper_solves():
    # a Ctrl-C while the helper solves its share: KeyboardInterrupt at once, the integer step's child and its
    # helper (the child's child, which the parent does not kill: it goes with the child, PR_SET_PDEATHSIG) both
    # gone within 1 s
    rc, out, seconds, kids = _interrupt("LR.lp_round_walk(g, s)", setup=_HELPER, marker="helper", wait=0.2,
                                        grid="bm.datasets.floor_plan(60, 80, seed=0, min_room=10, door=3)",
                                        limit=1.0)
    helper = int(next(line for line in out.splitlines() if line.startswith("helper ")).split()[1])
    assert helper in kids, (helper, kids)  # the helper was seen, so _interrupt checked it gone
    _raised_at_once(rc, out, seconds, kids, least_kids=2)


@linux
def test_sigint_during_the_planners_lp_round_integer_step():
    # the planner starts LP rounding's integer step (lp_round.CoverJob) in a child beside its rank tours, from the
    # LP lanes' optimum: a Ctrl-C while its re-solves run kills it (and any LP child) at once
    setup = _MILP + "from biasedmin.coverage import planner\nplanner.ROUND_OPEN = 0.0\n"
    rc, out, seconds, kids = _interrupt("bm.cover(g, s, lp_round=10_000)", setup=setup, marker="milp 2", wait=0.5,
                                        grid="bm.datasets.floor_plan(60, 80, seed=0, min_room=10, door=3)")
    _raised_at_once(rc, out, seconds, kids, least_kids=1)
