"""Batches of independent problems on one model: a search from each problem's destinations stopped at its source.

:func:`event_to` is :func:`.csr_event.event_relax` (the event method in Dijkstra's order, on the generic
topology of graphs and grids) with three changes for many problems on one model: it stops as soon as the
source is settled; on grids it orders the states by state + octile bound to the source (A*), with the bound
shrunk past any rounding so that the source's state is still the exact one, bit for bit; and it reuses its work
arrays, clearing only the nodes the previous problem touched, so that a short problem on a big map costs what
it explores, not the map's size. Where the bound does not help (mazes) the search gives up past
:data:`GRID_BUDGET` of the cells, and soon is not tried at all: the grid kernels solve the whole field, in
arrays kept across the problems (:class:`GridFields`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from ..._compile import njit
from ...grid import GridMap
from ..base import BatchResult
from . import grid_event as F
from ._common import NEVER, SETTLED, heap_down, heap_up, trace_path
from .topology import n_states, topology


class Work:
    """The reusable arrays of :func:`event_to` for a model of ``n`` states (``n_touched``: to clear next)."""

    def __init__(self, n: int) -> None:
        self.x = np.full(n, np.inf)
        self.pos = np.full(n, NEVER, dtype=np.uint32)
        self.hk = np.empty(max(n, 1), dtype=np.float64)
        self.hv = np.empty(max(n, 1), dtype=np.uint32)
        self.touched = np.empty(max(n, 1), dtype=np.int64)
        self.n_touched = 0


@njit(cache=True, nogil=True, inline="always")
def _h(i, cols, sr, sc, hs, hd):
    """Octile lower bound from cell ``i`` to the source cell (sr, sc); 0 when hs = hd = 0 (graphs)."""
    r = i // cols
    c = i - r * cols
    dr = abs(r - sr)
    dc = abs(c - sc)
    lo = min(dr, dc)
    return hs * (max(dr, dc) - lo) + hd * lo


@njit(cache=True, nogil=True)
def event_to(x, pos, hk, hv, touched, n_touched, leaders_idx, source, is_grid, indptr, indices, weights, moves,
             offs, costs, cols, hs, hd, budget):
    """Exact distance of ``source`` to the nearest of ``leaders_idx`` on the *reverse* topology, in ``x``.

    On entry ``x``/``pos`` hold the previous problem's states on the ``n_touched`` nodes listed in
    ``touched`` (inf/NEVER elsewhere); they are cleared first. The search stops when ``source`` is settled
    (``source < 0``: never, the whole field). States are keyed by ``x + h``, ``h`` the octile bound to the
    source (grids: A*, cells ``cols`` wide; ``hs``/``hd`` the straight/diagonal bound costs, 0 for plain
    Dijkstra order), and a settled state that still drops is queued again: the bound is kept below the
    true costs by more than rounding (see :func:`to_sources`), so ``x[source]`` is on return the minimum
    over paths of the rounded path sums, what the full search computes, bit for bit. The other states are
    upper bounds. The search gives up once more than ``budget`` nodes are touched (the caller then solves the
    whole field with the faster grid kernels). Returns (nodes touched, updates, finished).
    """
    inf = np.inf
    for k in range(n_touched):
        t = touched[k]
        x[t] = inf
        pos[t] = NEVER
    nt = 0
    one = np.uint64(1)
    size = np.uint64(0)
    sr = source // cols if source >= 0 else 0
    sc = source - sr * cols if source >= 0 else 0
    for s in leaders_idx:
        if pos[s] == NEVER:  # a leader given twice is queued once
            x[s] = 0.0
            heap_up(hk, hv, pos, size, _h(s, cols, sr, sc, hs, hd), np.uint32(s))
            size += one
            touched[nt] = s
            nt += 1
    updates = 0
    while size > 0:
        if nt > budget:
            return nt, updates, False
        j = np.uint64(hv[0])
        d = np.float64(x[j])
        pos[j] = SETTLED
        size -= one
        if size > 0:
            heap_down(hk, hv, pos, size)
        if np.int64(j) == source:
            break
        if is_grid:
            jj = np.int64(j)
            b = moves[jj]
            for k in range(8):
                if (b >> k) & 1:
                    i = jj + offs[k]
                    v = d + costs[k]
                    if v < x[i]:
                        size, nt = _lower(x, hk, hv, pos, touched, size, nt, i, v, v + _h(i, cols, sr, sc, hs, hd))
                        updates += 1
        else:
            e = np.uint64(indptr[j])
            end = np.uint64(indptr[j + one])
            while e < end:
                i = np.int64(indices[e])
                v = d + weights[e]
                if v < x[i]:
                    size, nt = _lower(x, hk, hv, pos, touched, size, nt, i, v, v)
                    updates += 1
                e += one
    return nt, updates, True


@njit(cache=True, nogil=True, inline="always")
def _lower(x, hk, hv, pos, touched, size, nt, i, v, key):
    """Lower ``x[i]`` to ``v`` and queue it with ``key``: pushed (first time, or again once settled) or moved up."""
    p = pos[i]
    x[i] = v
    if p == NEVER or p == SETTLED:
        if p == NEVER:
            touched[nt] = i
            nt += 1
        heap_up(hk, hv, pos, size, key, np.uint32(i))
        return size + np.uint64(1), nt
    heap_up(hk, hv, pos, np.uint64(p), key, np.uint32(i))
    return size, nt


#: On grids the search gives up past this share of the cells touched and the whole field is solved by the
#: grid kernels instead.
GRID_BUDGET = 1 / 16
#: What a cell touched by the heap search costs, in cells of the grid kernels' whole field (measured on the
#: MovingAI maze512 and random512 maps: 3.5-5).
HEAP_COST = 4.0


class _Chooser:
    """Whether to try the stopped search on the next grid problem, from what the tries earned so far.

    A try that finishes saves (the free cells - its cells touched x :data:`HEAP_COST`); one that gives up loses
    its cells x :data:`HEAP_COST`. The balance decays by half every 8 tries, so that it follows a scenario's
    problems as they grow longer; while it is negative only every 16th problem tries (on a maze most searches
    give up: the problems then go straight to the grid kernels, as fast as a loop of ``bm.solve``). Counted in
    cells, not seconds: the same problems take the same way whatever the load.
    """

    def __init__(self, n_free: int) -> None:
        self.balance, self.n_free, self.k = 0.0, n_free, 0

    def attempt(self) -> bool:
        self.k += 1
        return self.balance >= 0 or self.k % 16 == 0

    def tried(self, touched: int, finished: bool) -> None:
        self.balance = 0.917 * self.balance + (self.n_free if finished else 0) - HEAP_COST * touched  # 0.917^8 = 1/2


class GridFields:
    """Whole fields of a 2-D unit-step grid, one problem after another, in arrays kept across problems.

    The serial path of the engine's ``_grid_event`` (what ``bm.solve`` runs below the striped kernel's size):
    the same kernel, mode, prefetch distance and queue sizes for the same leaders, so the same states bit for
    bit, without what it does per call besides the search: allocating a state vector, a leader mask and the
    queues, and scanning the moves for the mode. Those allocations are what made a problem cost more inside a
    Dask worker than in a plain process: the nanny sets ``MALLOC_TRIM_THRESHOLD_``, which fixes glibc's mmap
    threshold, so every array over 128 KiB is mapped afresh and page-faulted on first touch (random512-10-0,
    1,000 problems: 218k minor page faults in the worker, none in a plain process). A call returns the kept
    state vector: read it before the next call.
    """

    def __init__(self, model: GridMap) -> None:
        self.rows, self.cols = model.shape
        n = self.rows * self.cols
        self.idt = np.uint32 if n < 2**32 else np.uint64
        self.moves = model.moves.ravel()
        self.c = model.step_costs.astype(np.float64)
        self.four = model.connectivity == 4
        self.mode = 0 if self.four else F.grid_mode(self.moves)
        self.ahead = F.queue_ahead(self.mode, n)
        self.x = np.empty(n)
        self._queues: dict[int, tuple[np.ndarray, np.ndarray]] = {}

    def __call__(self, lead: np.ndarray) -> np.ndarray:
        lead = np.unique(lead).astype(self.idt)  # as np.flatnonzero of a leader mask gives them
        cap = self.first_cap(lead.shape[0])
        x, c = self.x, self.c
        while True:
            x.fill(np.inf)
            x[lead] = 0.0
            q0, q1 = self._ring(cap)
            if self.four:
                upd = F.grid_bfs(x, lead, self.moves, self.cols, c[0], q0)
            elif self.mode == F.MODE_BUCKETS:
                upd = F.grid_buckets(x, lead, self.moves, self.cols, c[0], c[4], q0)
            else:
                upd = F.grid_event(x, lead, self.moves, self.cols, c[0], c[4], q0, q1, self.mode, self.ahead)
            if upd >= 0:
                return x
            cap *= 4  # a queue overflowed: longer ones, from scratch (kept for the next problems)

    def first_cap(self, n_leaders: int) -> int:
        """The first queue length ``_grid_event`` tries: a few perimeters (the wave front), a power of two."""
        return 1 << max(12, int(4 * (self.rows + self.cols) + 2 * n_leaders).bit_length())

    def _ring(self, cap: int) -> tuple[np.ndarray, np.ndarray]:
        if cap not in self._queues:
            size = (F.N_BUCKETS + 1) * cap if self.mode == F.MODE_BUCKETS and not self.four else cap
            self._queues[cap] = (np.empty(size, self.idt), np.empty(cap, self.idt))
        return self._queues[cap]


class Scratch:
    """What a batch keeps across its problems, and may keep across batches of one model (a Dask worker keeps one
    per task slot, :mod:`biasedmin.engines.dask.batch`, so that a chunk of a few dozen problems costs no fresh
    arrays): the work arrays of :func:`event_to`, the chooser's balance, the kernel topologies, and ``full``,
    the whole-field solver (:class:`GridFields` or the engine's equilibrium).

    ``restart(token)`` starts a new batch's chooser unless ``token`` is the batch it already follows (the
    chunks of one batch share what the stopped searches earned: 8 chunks that each learnt anew explored 31-36 %
    more cells than one). Only the work, never the answers, depends on it: every length is exact either way.
    """

    def __init__(self, model: Any, full: Callable[[np.ndarray], np.ndarray]) -> None:
        self.n = n_states(model)
        self.grid = isinstance(model, GridMap)
        self.full = full
        self.work = Work(self.n)
        self.is_leader = np.zeros(self.n, dtype=np.bool_)
        self._n_free = model.n_free if self.grid else self.n
        self.chooser = _Chooser(self._n_free)
        self.token: Any = None
        # built now, so that the scratch holds the model's arrays but not the model (a keeper can let it go)
        rev = topology(model, reverse=True)
        fwd = rev if self.grid else topology(model)  # a grid's moves go both ways: the same topology
        self._topologies = {False: ((*rev, *_bound(model, self.n)), None), True: ((*rev, 1, 0.0, 0.0), fwd)}

    def restart(self, token: Any) -> None:
        if token is None or token != self.token:
            self.chooser, self.token = _Chooser(self._n_free), token

    def topologies(self, paths: bool) -> tuple[tuple, Any]:
        """(reverse topology + octile bound, forward topology or None) for ``paths``."""
        return self._topologies[paths]


def to_sources(model: Any, leaders: list[np.ndarray], sources: np.ndarray, paths: bool,
               progress: Callable[[int], None] | None, full: Callable[[np.ndarray], np.ndarray],
               scratch: Scratch | None = None) -> BatchResult:
    """Problem ``k``: the exact distance from ``sources[k]`` to the nearest of ``leaders[k]`` (flat indices) by
    :func:`event_to`, or on grids where that does not pay (:class:`_Chooser`, and past :data:`GRID_BUDGET`)
    from ``full(leaders)``, the whole field as ``bm.solve`` computes it. On grids the search is A* unless
    ``paths``: then it keeps Dijkstra's order, whose partial field holds every state below the source's
    exactly, so that the path by exact argmins is the one ``DistanceField.path`` gives, whichever way the
    distance was found. ``scratch``: the arrays and chooser of an earlier call on the same model (its ``full``
    is used instead of ``full``); a fresh one by default."""
    sc = Scratch(model, full) if scratch is None else scratch
    n, grid, w, choose, is_leader = sc.n, sc.grid, sc.work, sc.chooser, sc.is_leader
    rev, fwd = sc.topologies(paths)
    budget = int(GRID_BUDGET * n) if grid else n
    lengths = np.empty(len(leaders))
    out: list[np.ndarray] | None = [] if paths else None
    info = {"updates": 0, "explored": 0, "whole_fields": 0, "states": n, "problems": len(leaders)}
    shown = time.perf_counter()
    for k, lead in enumerate(leaders):
        s = int(sources[k])
        finished = False
        if not grid or choose.attempt():
            w.n_touched, u, finished = event_to(w.x, w.pos, w.hk, w.hv, w.touched, w.n_touched, lead, s, *rev,
                                                budget)
            choose.tried(int(w.n_touched), finished)
            info["updates"] += int(u)
            info["explored"] += int(w.n_touched)
        x = w.x
        if not finished:
            x = sc.full(lead)
            info["whole_fields"] += 1
        lengths[k] = d = float(x[s])
        if out is not None:
            out.append(_path(x, w, lead, s, is_leader, rev, fwd) if math.isfinite(d) else _NO_PATH)
        if progress is not None and (k + 1 == len(leaders) or time.perf_counter() - shown > 0.1):
            shown = time.perf_counter()
            progress(k + 1)
    return BatchResult(lengths=lengths, paths=out, info=info)


_NO_PATH = np.empty(0, dtype=np.int64)


def _bound(model: Any, n: int) -> tuple[int, float, float]:
    """(cols, straight, diagonal) costs of the octile bound of :func:`event_to` (0, 0 on graphs: no bound).

    The bound is shrunk by ``delta`` > (rounding of a path sum of up to ``n`` steps, relative): then no node
    of a path shorter in rounded sums than a popped source can hold a key above it (see the kernel)."""
    if not isinstance(model, GridMap):
        return 1, 0.0, 0.0
    c = np.asarray(model.step_costs, dtype=np.float64)
    delta = max(1e-9, 4.0 * n * np.finfo(np.float64).eps)
    hs = float(c[:4].min())
    hd = 2 * hs if model.connectivity == 4 else min(float(c[4:].min()), 2 * hs)
    return int(model.shape[1]), hs * (1 - delta), hd * (1 - delta)


def _path(x: np.ndarray, w: Work, lead: np.ndarray, s: int, is_leader: np.ndarray, rev: Any,
          fwd: Any) -> np.ndarray:
    is_leader[lead] = True
    try:
        p = trace_path(x, s, is_leader, x.shape[0], *fwd)
        if p.size == 0 and x is w.x:  # argmins tied along zero-weight edges past the stop: the whole field
            w.n_touched, _, _ = event_to(w.x, w.pos, w.hk, w.hv, w.touched, w.n_touched, lead, -1, *rev[:-3], 1,
                                         0.0, 0.0, x.shape[0])
            p = trace_path(x, s, is_leader, x.shape[0], *fwd)
        return p
    finally:
        is_leader[lead] = False
