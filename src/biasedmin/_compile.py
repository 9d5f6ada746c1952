"""Compiling biasedmin's numba kernels: one specialisation per argument types, notice of first compiles, and
compiling ahead (``biasedmin compile``).

Every kernel is declared with :func:`njit` below instead of :func:`numba.njit`. The difference: numba compiles
a kernel called from another kernel once per *literal value* of each constant argument (``_stage(..., 0)`` and
``_stage(..., s)`` are two compiles of the same code, ``f(x, 1)`` and ``f(x, -1)`` two more); here a kernel is
compiled once per argument *types*, as a call from Python would be. That halved the cold compile time of the
ODE and coverage kernels (see ``biasedmin compile --help``). Compilation stays lazy: nothing is compiled at
import, each kernel is compiled for the types of its first call, and cached on disk (``cache=True``).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import numba
from numba.core import event, types
from numba.core.registry import CPUDispatcher

__all__ = ["njit", "Kernel", "KERNELS", "compile_events", "NOTICE", "warm_up", "WORKLOADS", "compile_in_background"]

#: Printed on a terminal the moment the first kernel starts compiling (see :func:`biasedmin.cli.main`).
NOTICE = "compiling biasedmin's kernels for this machine (first run only; `biasedmin compile` does it ahead)"

#: Every kernel declared with :func:`njit`, in declaration order.
KERNELS: list[Kernel] = []


class Kernel(CPUDispatcher):
    """A numba CPU dispatcher that types a call from another kernel by the plain types of its arguments.

    numba's own dispatcher compiles the callee for the literal type of a constant argument
    (``Literal[int](0)``), so each constant at each call site is one more compile of the whole callee.
    """

    def get_call_template(self, args: tuple, kws: dict) -> Any:
        return super().get_call_template(tuple(types.unliteral(a) for a in args),
                                         {k: types.unliteral(v) for k, v in kws.items()})


def njit(func: Callable | None = None, *, cache: bool = True, **options: Any) -> Any:
    """:func:`numba.njit` with a :class:`Kernel` dispatcher (no literal specialisation), cached by default.

    Takes numba's target options (``parallel``, ``nogil``, ``fastmath``, ``inline``, ``boundscheck``, ...).
    """
    def wrap(f: Callable) -> Any:
        if numba.config.DISABLE_JIT:
            return f
        targetoptions = {"nopython": True, "boundscheck": None, **options}
        disp = Kernel(py_func=f, locals={}, targetoptions=targetoptions)
        if cache:
            disp.enable_caching()
        KERNELS.append(disp)
        return disp

    return wrap(func) if func is not None else wrap


class _Listener(event.Listener):
    """Calls ``start(name)`` / ``end(name, seconds)`` for each outermost kernel compile (nested compiles of
    the kernels it calls are part of it)."""

    def __init__(self, start: Callable[[str], None] | None, end: Callable[[str, float], None] | None) -> None:
        self.start, self.end, self.stack = start, end, []

    def on_start(self, ev: Any) -> None:
        self.stack.append(time.perf_counter())
        if len(self.stack) == 1 and self.start is not None:
            self.start(_name(ev.data["dispatcher"]))

    def on_end(self, ev: Any) -> None:
        t0 = self.stack.pop()
        if not self.stack and self.end is not None:
            self.end(_name(ev.data["dispatcher"]), time.perf_counter() - t0)


def _name(dispatcher: Any) -> str:
    f = dispatcher.py_func
    return f"{f.__module__.removeprefix('biasedmin.')}.{f.__qualname__}"


@contextmanager
def compile_events(start: Callable[[str], None] | None = None,
                   end: Callable[[str, float], None] | None = None) -> Iterator[None]:
    """Within the block, call ``start(kernel)`` when numba starts compiling a kernel (a real compile, not a
    load from the disk cache) and ``end(kernel, seconds)`` when it is done."""
    with event.install_listener("numba:compile", _Listener(start, end)):
        yield


# ----------------------------------------------------------------------------- compiling ahead
def _models() -> list:
    """A graph, an open 8-connected grid, a walled 8-connected grid and a 4-connected one, each with
    (destinations, start)."""
    import numpy as np

    from . import datasets
    from .grid import GridMap

    g, dest = datasets.paper_graph()
    walls = np.ones((12, 14), bool)
    walls[3:9, 6] = False
    return [(g, dest, 9), (GridMap(np.ones((12, 14), bool), connectivity=8), [(0, 0)], (11, 13)),
            (GridMap(walls, connectivity=8), [(0, 0)], (11, 13)), (GridMap(walls, connectivity=4), [(0, 0)], (11, 13))]


def _solve(methods: tuple[str, ...]) -> Callable[[], None]:
    def work() -> None:
        from . import solve

        for model, goal, src in _models():
            for method in methods:
                solve(model, goal, method=method).path(src)

    return work


def _solve_special() -> None:
    # float32 states, and the striped parallel kernel that grids of 2**21 cells and more use
    import numpy as np

    from .engines.numba import engine as ne

    grid = _models()[1][0]
    lead = np.zeros(grid.shape[0] * grid.shape[1], bool)
    lead[0] = True
    ne.event_states(grid, lead, np.float32)
    if numba.config.NUMBA_NUM_THREADS > 1 and ne._barriers_cheap():
        ne._grid_event(grid, lead, np.full(lead.size, np.inf), 2)


def _simulate_all() -> None:
    import numpy as np

    from . import datasets, simulate
    from .grid import GridMap

    g, dest = datasets.paper_graph()
    grid = GridMap(np.ones((10, 12), bool), connectivity=8)
    for model, goal in ((g, dest), (grid, [(0, 0)])):
        for integrator in ("dp45", "rk4", "euler"):
            simulate(model, goal, eps=1e-3, t_end=2e-2, n_samples=3, integrator=integrator)


def _maze_all() -> None:
    import numpy as np

    from . import datasets
    from .maze import simulate_maze, solve_maze

    grid, start, goals = datasets.paper_maze()
    solve_maze(grid, start, goals)
    small = datasets.maze(9, 9, seed=1)
    goal = tuple(int(v) for v in np.argwhere(small.free)[0])
    simulate_maze(small, [goal], eps=1e-3, t_end=2e-3, snapshots=2, frames=2)


def _cover_demo() -> None:
    import numpy as np

    from . import cover, datasets

    plan = datasets.floor_plan(24, 30, seed=4, min_room=8, door=3)
    cover(plan, tuple(int(v) for v in np.argwhere(plan.free)[0]))  # smooth, and paper for the overlap guard


def _cover_all() -> None:
    import numpy as np

    from . import cover, datasets

    plan = datasets.floor_plan(24, 30, seed=4, min_room=8, door=3)
    start = tuple(int(v) for v in np.argwhere(plan.free)[0])
    for policy in ("paper", "smooth"):
        cover(plan, start, policy=policy)
    cover(plan, start, field="global")
    cover(plan, start, tool=2)
    cover(plan, start, connectivity=8)


def _consensus_all() -> None:
    import numpy as np

    from .consensus import Consensus
    from .grid import GridMap
    from .options import Faults

    grid = GridMap(np.ones((8, 9), bool), connectivity=8)
    net = Consensus(grid, [(0, 0)], seed=0, faults=Faults(max_delay=2, loss=0.2, max_gap=2, noise=0.01))
    net.run(rounds=20)
    Consensus(grid, [(0, 0)], seed=0).run(rounds=20)
    net = Consensus(grid, [(0, 0)], eps=1e-3, mode="continuous", x0="random", seed=0, x0_scale=1.0)
    net.run(t_end=5e-3)


#: What ``biasedmin compile`` runs: small problems through every public entry point, so that each kernel is
#: compiled for exactly the argument types the commands and the library use.
WORKLOADS: list[tuple[str, Callable[[], None]]] = [
    ("solve: event method and paths (graphs, grids)", _solve(("event",))),
    ("solve: synchronous and asynchronous rounds", _solve(("synchronous", "asynchronous"))),
    ("solve: continuous", _solve(("continuous",))),
    ("solve: float32 states, parallel striped kernel", _solve_special),
    ("simulate: dp45, rk4, euler", _simulate_all),
    ("mazes: the paper maze", _maze_all),
    ("cover: paper and smooth (the demo's)", _cover_demo),
    ("cover: paper, smooth, global field, tool 2, 8-connected", _cover_all),
    ("consensus: imperfect links, continuous", _consensus_all),
]


def warm_up(report: Callable[[str], None] = print, only: list[str] | None = None) -> dict[str, float]:
    """Run :data:`WORKLOADS` (those whose title starts with one of ``only``, if given), reporting each kernel
    compiled and its time through ``report``. Returns {kernel: seconds} of the kernels compiled (empty when
    every kernel was in the cache already)."""
    times: dict[str, float] = {}

    def end(name: str, seconds: float) -> None:
        times[name] = times.get(name, 0.0) + seconds
        report(f"  {name:<48} {seconds:6.1f} s")

    from . import _progress

    with compile_events(end=end):
        for title, work in WORKLOADS:
            if only and not any(title.startswith(o) for o in only):
                continue
            report(title)
            with _progress.task(title):  # a front end shows the kernel being compiled meanwhile
                work()
    return times


def _cached(kernel: Any) -> bool:
    """Whether the disk cache holds some compiled version of ``kernel`` (numba's cache index)."""
    try:
        return bool(kernel._cache._cache_file._load_index())
    except Exception:  # noqa: BLE001 - numba internals: when unsure, say no
        return False


def compile_in_background(part: str, probe: Any) -> Any:
    """Start ``biasedmin compile --only PART`` in a background process if ``probe`` (a kernel that part
    uses) is not in the disk cache; returns the process (``wait()`` for it before the part runs) or None.

    On a machine with a second core the part's kernels compile meanwhile, and the part then loads them.
    """
    import os
    import subprocess
    import sys

    if _cached(probe) or (os.cpu_count() or 1) < 2 or os.environ.get("BIASEDMIN_NO_PREFETCH"):
        return None
    try:
        return subprocess.Popen([sys.executable, "-m", "biasedmin", "compile", "--only", part],
                                stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    except OSError:
        return None
