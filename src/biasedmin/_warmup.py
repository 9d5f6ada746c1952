"""What ``biasedmin compile`` runs: small problems through every public entry point, so that each numba kernel
is compiled (and cached on disk) for exactly the argument types the commands and the library use.

This sits in the command-line layer: it calls the api, the apps and the engines, which themselves import only
:mod:`biasedmin._compile` (the ``njit`` wrapper and the compile-event listener, at the bottom of the layers).
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator
from typing import Any

import numba

from ._compile import compile_events

__all__ = ["WORKLOADS", "warm_up", "lanes", "compile_in_background"]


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
                if method == "event":  # the early-stopping kernel (scipy's limit, networkx's cutoff)
                    solve(model, goal, backend_options={"limit": 2.0})

    return work


def _solve_special() -> None:
    # float32 states, and the striped parallel kernel that grids of 2**21 cells and more use
    import numpy as np

    from .engines.numba import engine as ne
    from .engines.numba.threads import barriers_cheap

    grid = _models()[1][0]
    lead = np.zeros(grid.shape[0] * grid.shape[1], bool)
    lead[0] = True
    ne.event_states(grid, lead, np.float32)
    if numba.config.NUMBA_NUM_THREADS > 1 and barriers_cheap():
        ne._grid_event(grid, lead, np.full(lead.size, np.inf), 2)
    # the breadth-first renumbering a graph of reorder.MIN_NODES nodes or more gets on its second solve
    from .engines.numba import reorder

    g = _models()[0][0]
    reorder.renumber(g.indptr, g.indices, g.weights, reorder.bfs_order(g.indptr, g.indices))


def _cluttered_grid() -> Any:
    """An 8-connected grid with scattered obstacles: the buckets mode of the grid kernels (``grid_mode``)."""
    import numpy as np

    from .grid import GridMap

    free = np.random.default_rng(0).random((24, 30)) > 0.3
    free[0, 0] = True
    return GridMap(free, connectivity=8)


def _float32_and_renumbered() -> None:
    # bm.solve(..., dtype=np.float32) on every kind of model, and graphs of reorder.MIN_NODES nodes or more
    # solved (or searched, as csgraph.dijkstra and solve_many do) again: the renumbered arrays are writable
    # where the graph's own are read-only, so each is a specialisation of its own
    import numpy as np

    from . import solve
    from .engines.numba import reorder
    from .engines.numba.engine import NumbaEngine
    from .graph import Graph
    from .grid import GridMap

    clutter = _cluttered_grid()
    far = tuple(int(v) for v in np.argwhere(clutter.free)[-1])
    for model, goal, src in [*_models(), (clutter, [(0, 0)], far)]:
        solve(model, goal, dtype=np.float32).path(src)
    solve(GridMap(np.ones((4, 5, 6), bool), connectivity=6), [(0, 0, 0)], dtype=np.float32)
    min_nodes = reorder.MIN_NODES
    reorder.MIN_NODES = 1  # the paper graph stands in for a big one
    try:
        for dtype in (np.float64, np.float32):
            g = _models()[0][0]
            for _ in range(3):  # plain, builds the order, uses it
                solve(g, [0], dtype=dtype)
        for weights in ([1.0, 2.0, 1.5, 1.0], [1.0, 0.0, 1.5, 1.0]):  # Dinitz's buckets; the heap (a zero weight)
            g = Graph.from_edges([0, 1, 2, 3], [1, 2, 3, 0], weights)
            for _ in range(3):
                NumbaEngine().expand(g, np.array([0]))
    finally:
        reorder.MIN_NODES = min_nodes


def _striped_types() -> None:
    # the striped kernel's buckets mode and float32 states, each through its hand-over to the serial kernel
    import numpy as np

    from .engines.numba import engine as ne
    from .engines.numba import grid_event_parallel as gp
    from .engines.numba.threads import barriers_cheap

    if numba.config.NUMBA_NUM_THREADS < 2 or not barriers_cheap():
        return
    saved = {k: getattr(gp, k) for k in ("POP_NS", "ROUND_US", "SLACK_S")}
    for k in saved:  # every chunk of rounds counts as slow: the hand-over (``pending``) runs too
        setattr(gp, k, 0.0)
    try:
        for grid in (_models()[1][0], _cluttered_grid()):
            lead = np.zeros(grid.shape[0] * grid.shape[1], bool)
            lead[0] = True
            for dtype in (np.float64, np.float32):
                x = np.full(lead.size, np.inf, dtype)
                x[0] = 0.0
                ne._grid_event(grid, lead, x, 2)
    finally:
        for k, v in saved.items():
            setattr(gp, k, v)


def _graph_inputs() -> None:
    # scipy's matrices (int32 indices), duplicate entries summed, and the csgraph drop-in's forward search
    import numpy as np
    import scipy.sparse as sp

    from . import csgraph
    from .graph import Graph

    coo = sp.coo_matrix((np.array([1.0, 2.0, 0.5, 1.5]), (np.array([0, 1, 1, 2]), np.array([1, 2, 2, 0]))),
                        shape=(3, 3))
    for directed in (False, True):
        Graph.from_scipy(coo, directed=directed)
        Graph.from_scipy(coo.tocsr(), directed=directed)
    for a in (coo.tocsr(), sp.csr_matrix(np.array([[0, 1.0, 0], [0, 0, 2.0], [1e-12, 0, 0]]))):
        csgraph.dijkstra(a, indices=0, return_predecessors=True)


def _simulate_all() -> None:
    import numpy as np

    from . import datasets, simulate
    from .grid import GridMap
    from .options import SimulateOptions

    g, dest = datasets.paper_graph()
    grid = GridMap(np.ones((10, 12), bool), connectivity=8)
    for model, goal in ((g, dest), (grid, [(0, 0)])):
        for integrator in ("dp45", "rk4", "euler"):
            simulate(model, goal, eps=1e-3, t_end=2e-2, n_samples=3, integrator=integrator)
    # the switch correction (grids, dp45), and a cost map's states
    simulate(grid, [(0, 0)], eps=1e-3, t_end=2e-2, n_samples=3, options=SimulateOptions(switch_substeps=4))
    costs = np.arange(1.0, 1.0 + 10 * 12).reshape(10, 12) % 5 + 1
    simulate(GridMap(np.ones((10, 12), bool), costs=costs), [(0, 0)], eps=1e-3, t_end=2e-2, n_samples=3)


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
    cover(plan, tuple(int(v) for v in np.argwhere(plan.free)[0]))  # the default, which also plans the paper policy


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
    # the big maps' paths: the local rank tour and the region tours (maps of sink_search // 2 cells or more)
    cover(plan, start, sink_search=200, region_cells=150)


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
    g, dest = _models()[0][:2]  # on a graph: the poison remedy (synchronous rounds over exact links), noise
    Consensus(g, dest, seed=0, remedy="poison").run(rounds=20)
    Consensus(g, dest, seed=0, faults=Faults(noise=0.01)).run_until_converged()  # its band: tight_hops
    costs = np.arange(1.0, 1.0 + 8 * 9).reshape(8, 9) % 3 + 1  # a cost map, a cell blocked on it
    Consensus(GridMap(np.ones((8, 9), bool), costs=costs), [(0, 0)]).block((0, 8))


def _costs_voxels_batches() -> None:
    # the cost-map kernel (buckets; the heap for zero costs), the n-D kernel, and solve_many's searches
    import numpy as np

    from . import solve, solve_many
    from .grid import GridMap

    costs = np.arange(1.0, 1.0 + 12 * 14).reshape(12, 14) % 7 + 1
    for c in (costs, np.where(costs > 3, costs, 0.0), np.asfortranarray(costs)):
        solve(GridMap(np.ones((12, 14), bool), costs=c), [(0, 0)], method="event").path((11, 13))
    for conn in (6, 26):
        solve(GridMap(np.ones((4, 5, 6), bool), connectivity=conn), [(0, 0, 0)], method="event").path((3, 4, 5))
    for model, goal, src in _models():
        solve_many(model, [goal], sources=[src])
        solve_many(model, [goal], sources=[src], paths=True)
    from . import mcp  # the scikit-image drop-in's own search (its queue order), 2-D and 3-D

    for shape in ((4, 5), (3, 4, 5)):
        m = mcp.MCP_Geometric(np.ones(shape))
        m.find_costs([(0,) * len(shape)])
        m.traceback(tuple(k - 1 for k in shape))


def _dask_parts() -> None:
    # what a Dask worker runs on a tile and on a graph part (engines/dask/parts.py, no cluster needed): its
    # arrays arrive unpickled, so writable where the in-process engines pass read-only ones
    import importlib.util

    import numpy as np

    if importlib.util.find_spec("distributed") is None:  # the dask extra is not installed
        return
    from .engines.dask import parts

    free = np.ones((10, 12), bool)
    free[3:8, 5] = False
    for dtype in ("float64", "float32"):
        static = parts.grid_tile_static((0, 0), free, (0, 10, 0, 12), free.shape, {}, {}, (8, False, 1.0),
                                        np.array([14]), dtype)
        parts.trace_local(parts.relax_tile(None, static, []), static, 3 * 14 + 10)
    g = _models()[0][0]
    rev = g.reverse()
    fwd_arrays = tuple(np.array(a) for a in (g.indptr, g.indices, g.weights))
    rev_arrays = tuple(np.array(a) for a in (rev.indptr, rev.indices, rev.weights))
    static = parts.graph_part_static(0, np.arange(g.n_nodes), g.n_nodes, fwd_arrays, rev_arrays, np.array([0]),
                                     {}, {})
    parts.trace_local(parts.relax(None, static, []), static, g.n_nodes - 1)


#: What ``biasedmin compile`` runs: small problems through every public entry point, so that each kernel is
#: compiled for exactly the argument types the commands and the library use; (title, work, seconds), the seconds
#: each took on a cold cache, alone, on the 2-core host (session 20, 192 s in all): how :func:`warm_up` shares
#: them among its processes.
WORKLOADS: list[tuple[str, Callable[[], None], float]] = [
    ("solve: event method and paths (graphs, grids)", _solve(("event",)), 5.6),
    ("solve: synchronous and asynchronous rounds", _solve(("synchronous", "asynchronous")), 4.1),
    ("solve: continuous", _solve(("continuous",)), 28.6),
    ("solve: float32 states, parallel striped kernel, graph renumbering", _solve_special, 11.5),
    ("solve: cost maps, 3-D grids, batches (solve_many), biasedmin.mcp", _costs_voxels_batches, 8.4),
    ("solve: float32 states everywhere, renumbered big graphs", _float32_and_renumbered, 13.5),
    ("solve: the striped kernel's buckets and float32 states", _striped_types, 23.2),
    ("solve: scipy matrices, biasedmin.csgraph", _graph_inputs, 0.4),
    ("simulate: dp45, rk4, euler, switch correction, cost maps", _simulate_all, 26.5),
    ("mazes: the paper maze", _maze_all, 0.8),
    ("cover: paper and smooth (the demo's)", _cover_demo, 49.1),
    ("cover: paper, smooth, global field, tool 2, 8-connected", _cover_all, 2.4),
    ("consensus: imperfect links, continuous, poison remedy", _consensus_all, 12.3),
    ("dask: a tile's and a graph part's kernels (with the dask extra)", _dask_parts, 5.8),
]
MAX_JOBS = 4  # jobs=0: one process per core, at most this many (the longest workload bounds the wall time anyway)
# a lane still running after LANE_WAIT times its workloads' seconds (above) + LANE_SLACK s is killed and its share
# compiled here: a hung lane (none seen) costs that wait, never the command
LANE_WAIT, LANE_SLACK = 20.0, 300.0


def warm_up(report: Callable[[str], None] = print, only: list[str] | None = None,
            jobs: int = 1) -> dict[str, float]:
    """Run :data:`WORKLOADS` (those whose title starts with one of ``only``, if given), reporting each kernel
    compiled and its time through ``report``, in ``jobs`` processes side by side (0: one per core, at most
    ``MAX_JOBS``). Returns {kernel: seconds} of the kernels compiled (empty when every kernel was in the cache
    already).

    With more than one job the workloads are shared out (:func:`lanes`) and the others' run in child processes
    (:func:`_lane_main`) while this one runs its own; then this one runs theirs again, which loads
    what they compiled from the disk cache and compiles whatever one of them did not leave there (a child that
    failed or was killed). Every process saves to numba's cache under one lock (:func:`_locked_saves`): numba
    numbers a function's cache entries from its index, so two processes saving new entries of one function at
    once could both take the same number, and one's index would then name the other's code (and its loads share
    the lock: none reads an entry a save has named but not yet written). A lane still running after
    ``LANE_WAIT`` times its workloads' seconds + ``LANE_SLACK`` is killed (its share then compiles here). Where
    there is no file lock (no ``fcntl``, as on Windows), one process whatever ``jobs`` says.

    Examples
    --------
    >>> from biasedmin._warmup import warm_up
    >>> times = warm_up(report=lambda line: None, only=["mazes"])  # compiled already: {} (or what was missing)
    >>> all(seconds > 0 for seconds in times.values())
    True
    """
    import threading

    from .errors import ParameterError

    n = _jobs(jobs)
    unknown = [o for o in only or () if not any(t.startswith(o) for t, _, _ in WORKLOADS)]
    if unknown:  # else nothing is compiled for it, and the command says every kernel was compiled already
        parts = sorted({t.split(":")[0] for t, _, _ in WORKLOADS})
        raise ParameterError(f"only: no part's title starts with {', '.join(map(repr, unknown))} (the parts: "
                             f"{', '.join(parts)}, or a longer prefix of a title)")
    chosen = [(t, w, s) for t, w, s in WORKLOADS if not only or any(t.startswith(o) for o in only)]
    times: dict[str, float] = {}
    mutex = threading.Lock()  # the lanes' reader threads report too: one line at a time
    given_report = report

    def report(line: str) -> None:
        with mutex:
            given_report(line)

    def end(name: str, seconds: float) -> None:
        with mutex:
            times[name] = times.get(name, 0.0) + seconds
            given_report(f"  {name:<48} {seconds:6.1f} s")

    shares = lanes([(t, s) for t, _, s in chosen], n)
    if len(shares) <= 1:
        _run_lane(chosen, report, end)
        return times
    with _locked_saves() as lock:
        if lock is None:  # no file lock here (no fcntl, as on Windows): one process, never racing saves
            _run_lane(chosen, report, end)
            return times
        others: list[_Lane] = []
        try:  # each lane stopped whatever happens, one whose start failed after others had started included
            for share in shares[1:]:
                others.append(_Lane(share, lock, report, end))
            _run_lane([c for c in chosen if c[0] in shares[0]], report, end)
            for lane in others:
                lane.wait(LANE_WAIT * sum(sec for t, _, sec in chosen if t in lane.titles) + LANE_SLACK)
        finally:
            for lane in others:
                lane.stop()
        _run_lane([c for c in chosen if c[0] not in shares[0]], lambda line: None, end)  # what they left out
    return times


def lanes(workloads: list[tuple[str, float]], n: int) -> list[list[str]]:
    """The titles of ``workloads`` ((title, seconds) pairs) shared among at most ``n`` processes: the longest
    first, each to the process with the least so far (ties to the first); each share keeps the workloads' order
    (a later workload reuses what an earlier one of its process compiled). No empty share.

    Examples
    --------
    >>> from biasedmin._warmup import lanes
    >>> lanes([("a", 5.0), ("b", 30.0), ("c", 20.0), ("d", 10.0)], 2)  # 30 + 5 there, 20 + 10 here
    [['a', 'b'], ['c', 'd']]
    """
    load = [0.0] * max(1, min(n, len(workloads)))
    side = {}
    for title, seconds in sorted(workloads, key=lambda w: -w[1]):
        k = load.index(min(load))
        side[title] = k
        load[k] += seconds
    return [[t for t, _ in workloads if side[t] == k] for k in range(len(load)) if k in side.values()]


def _jobs(jobs: int) -> int:
    """``jobs`` checked: an int >= 0, 0 meaning one per core (at most ``MAX_JOBS``)."""
    import os

    from .errors import ParameterError

    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 0:
        raise ParameterError(f"jobs must be an integer >= 0 (0: one process per core), got {jobs!r}")
    return jobs or max(1, min(os.cpu_count() or 1, MAX_JOBS))


def _run_lane(chosen: list, report: Callable[[str], None], end: Callable[[str, float], None]) -> None:
    """The workloads ``chosen`` here, one after the other, their titles to ``report`` and each kernel compiled
    to ``end(kernel, seconds)``."""
    import warnings

    from . import _progress
    from .errors import ConvergenceWarning

    # the workloads are cut short on purpose: their "stopped before the dynamics settled" says nothing here
    with compile_events(end=end), warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        for title, work, _ in chosen:
            report(title)
            with _progress.task(title):  # a front end shows the kernel being compiled meanwhile
                work()


class _Lane:
    """A child process running the workloads ``titles`` (:func:`_lane_main`), its titles and kernels
    passed on to ``report`` and ``end`` as they come (a thread reads its lines); saves under the file lock
    ``lock``. :meth:`stop` kills it (nothing where it has ended); on Linux it also dies with this process, however
    this one ends (:func:`_lane_main`)."""

    def __init__(self, titles: list[str], lock: str, report: Callable[[str], None],
                 end: Callable[[str, float], None]) -> None:
        import os
        import subprocess
        import sys
        import threading

        self.titles = titles
        env = {**os.environ, _LOCK_ENV: lock, _PARENT_ENV: str(os.getpid())}
        self.proc = subprocess.Popen([sys.executable, "-c", _LANE_CODE, *titles], stdin=subprocess.DEVNULL,
                                     stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True, env=env)
        self.reader = threading.Thread(target=self._read, args=(report, end), daemon=True)
        self.reader.start()

    def _read(self, report: Callable[[str], None], end: Callable[[str, float], None]) -> None:
        for line in self.proc.stdout:
            kind, *rest = line.rstrip("\n").split("\t")
            if kind == "T" and len(rest) == 1:
                report(rest[0])
            elif kind == "K" and len(rest) == 2:
                end(rest[0], float(rest[1]))

    def wait(self, limit: float) -> None:
        """Until the process has ended and its lines are all passed on, or for ``limit`` seconds, after which it
        is killed (its exit status does not matter: the caller runs its workloads again)."""
        import subprocess

        try:
            self.proc.wait(timeout=limit)
        except subprocess.TimeoutExpired:
            self.stop()
        self.reader.join()

    def stop(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait()
        self.reader.join(timeout=5)


_LOCK_ENV = "BIASEDMIN_COMPILE_LOCK"  # a lane's lock file (set by warm_up and compile_in_background)
_PARENT_ENV = "BIASEDMIN_COMPILE_PARENT"  # the process that started a lane: the lane dies with it
_LANE_CODE = "import sys; from biasedmin._warmup import _lane_main; _lane_main(sys.argv[1:])"


@contextlib.contextmanager
def _locked_saves(path: str | None = None) -> Iterator[str | None]:
    """Within the block every numba cache save of this process holds the file lock ``path`` (a new temporary
    file where None, removed at the end) and every cache load shares it: numba's ``IndexDataCacheFile.save``
    reads the function's index, takes the first unused entry number and writes the index and the entry, so two
    processes adding entries to one function at once could both take the same number (see :func:`warm_up`);
    under the lock each save sees the other's. A load between a save's index and its entry would read the entry
    file that number named before: where the source has changed since (an old index, its entries left on disk),
    another function's or another version's code; under the shared lock it waits for the save to end. Yields the
    lock's path, for the child processes; None where there is no lock (no ``fcntl``, as on Windows, or no
    temporary file could be made): nothing is patched then, and the caller compiles in one process."""
    import os
    import tempfile
    from pathlib import Path

    try:
        import fcntl
    except ImportError:
        fcntl = None
    own = path is None
    if own and fcntl is not None:
        from ._interrupt import announce, pid_tag

        # announced first: where the command's supervisor kills this process, it removes the file
        prefix, folder = f"biasedmin-compile-{pid_tag()}-", tempfile.gettempdir()
        announce(Path(folder), prefix, ".lock")
        try:
            fd, path = tempfile.mkstemp(prefix=prefix, suffix=".lock", dir=folder)
            os.close(fd)
        except OSError:  # no writable temporary folder
            path = None
    if fcntl is None or path is None:
        yield None
        return
    from numba.core import caching

    save, load = caching.IndexDataCacheFile.save, caching.IndexDataCacheFile.load

    def locked(self: Any, key: Any, data: Any) -> None:
        with open(path, "a") as f:
            fcntl.flock(f, fcntl.LOCK_EX)  # released when f closes
            save(self, key, data)

    def shared(self: Any, key: Any) -> Any:
        with open(path, "a") as f:
            fcntl.flock(f, fcntl.LOCK_SH)  # loads side by side, never inside a save
            return load(self, key)

    caching.IndexDataCacheFile.save, caching.IndexDataCacheFile.load = locked, shared
    try:
        yield path
    finally:
        caching.IndexDataCacheFile.save, caching.IndexDataCacheFile.load = save, load
        if own:
            with contextlib.suppress(OSError):
                os.unlink(path)


def _lane_main(titles: list[str]) -> None:
    """A :class:`_Lane`'s process (``python -c _LANE_CODE TITLE...``). Runs the workloads of exactly these
    titles, printing "T<tab>title" before each and "K<tab>kernel<tab>seconds" for each kernel compiled."""
    import os

    def say(*fields: object) -> None:
        print("\t".join(map(str, fields)), flush=True)

    from ._interrupt import die_with

    # the command's supervisor kills its process with SIGKILL on Ctrl-C (no cleanup runs there): never outlive it
    die_with(int(os.environ.get(_PARENT_ENV, os.getppid())))
    chosen = [w for w in WORKLOADS if w[0] in titles]
    with _locked_saves(os.environ.get(_LOCK_ENV)):
        _run_lane(chosen, lambda title: say("T", title), lambda name, seconds: say("K", name, f"{seconds:.3f}"))


def _cached(kernel: Any) -> bool:
    """Whether the disk cache holds some compiled version of ``kernel`` (numba's cache index)."""
    try:
        return bool(kernel._cache._cache_file._load_index())
    except Exception:  # noqa: BLE001 - numba internals: when unsure, say no
        return False


def compile_in_background(part: str, probe: Any, lock: str | None) -> Any:
    """Start the workloads whose titles start with ``part`` in a background process (a lane,
    :func:`_lane_main`: it dies with this process) if ``probe`` (a kernel that part uses) is not in the disk cache
    and ``lock`` (the caller's :func:`_locked_saves` lock: the caller compiles meanwhile too, and their saves take
    turns) is one; returns the process (``wait()`` for it before the part runs) or None.

    On a machine with a second core the part's kernels compile meanwhile, and the part then loads them. Without a
    lock (no fcntl, as on Windows) there is no background process: the part compiles its kernels itself.
    """
    import os
    import subprocess
    import sys

    titles = [t for t, _, _ in WORKLOADS if t.startswith(part)]
    if (not titles or lock is None or _cached(probe) or (os.cpu_count() or 1) < 2
            or os.environ.get("BIASEDMIN_NO_PREFETCH")):
        return None
    try:
        env = {**os.environ, _LOCK_ENV: lock, _PARENT_ENV: str(os.getpid())}
        return subprocess.Popen([sys.executable, "-c", _LANE_CODE, *titles], stdin=subprocess.DEVNULL,
                                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    except OSError:
        return None

