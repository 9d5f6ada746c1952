"""A coverage walk from the LP's own structure (Fekete & Krupke's route for coverage with turn costs): solve
the cycle-cover LP of :mod:`.lp_bound`, make it integral, cut the integer cover into its pieces (one open walk
from the start and closed cycles) and merge the pieces into one walk, cheapest join first.

1. *Integral.* The LP optimum (:func:`.lp_bound._program`) is mostly integral. Its integral part is fixed, and
   the cells with a fractional variable, grown by ``grow`` rings, are solved again as an integer program by
   HiGHS (``highspy``), one 4-connected piece of them at a time, each within ``nodes`` branch-and-bound nodes.
   Fixing the rest can leave an odd number of uses crossing a piece's border, so no integer point (HiGHS
   proves it on arena for 0-2 rings; the whole-map MILP finds no feasible point in 90 s there): the re-solve
   may use extra walk ends, each charged ``end_cost``, so the cover can hold several open walks. Then the
   walk ends are *paired* (:func:`pair_ends`, no solver): two ends in 4-neighbour cells (or in one cell) become
   passes, cheapest pair first (arena: 70 ends -> 26). Then a *repair*: the cells within some rings of every
   walk end are re-solved, piece by piece, with the ends ``REPAIR_PRICE`` times dearer, each from the cover so
   far as HiGHS's start (a point of that program, so it returns one at least as good), one round per entry of
   ``REPAIR_RINGS`` (1, then 4 rings) while the ends fall (arena: 26 ends, 12, then 6), each stopped after
   ``REPAIR_NODES`` nodes. Every limit is a count, so the walk
   does not depend on the host's speed; the integer step runs in a child process (:class:`._lp_solve.Job`), so
   Ctrl-C stops it; :class:`CoverJob` starts it beside the caller's work (the planner's, on the second core).
2. *Pieces.* Every edge's uses agree at its two cells, so pairing the uses at each edge and following a pass
   through each cell cuts the cover into closed walks and open walks (one from the start).
3. *Merge.* Two pieces join by an *exchange*: a move a -> b of one and an antiparallel move c -> d of a cycle
   on the opposite side of a unit square (d beside a, c beside b) become a -> d, ..., c -> b (no move added; a
   cycle is reversed where the two moves are parallel); by a *detour* from a cell u of one to a neighbour v of
   a cycle: u -> v, around the cycle, v -> u (two moves), or one move where u ends an open walk; or by a *link*
   from an open walk's end to another open walk's end by a shortest transit. T's change is computed exactly at
   the junctions; each round makes the cheapest joins of distinct pieces, until one walk is left.
4. Optionally the planner's own passes polish the walk (:func:`.reorder.reorder_pieces`,
   :func:`.shortcut.shortcut_path`).

The walk is complete (the cover covers every cell, and joins only add visits) and legal (unit moves between
reachable cells), and both are checked before it is returned.

Examples
--------
>>> import numpy as np, biasedmin as bm
>>> from biasedmin.coverage.lp_round import lp_round_walk
>>> grid = bm.GridMap(np.ones((4, 4), bool), resolution=0.3)
>>> w = lp_round_walk(grid, (0, 0))
>>> len(set(map(tuple, w.path.tolist()))), w.n_pieces >= 1, w.t >= w.t_lp - 1e-9
(16, True, True)
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp

from ..errors import ConvergenceError, ParameterError
from . import lp_axes
from . import lp_bound as LB
from ._lp_solve import Job
from .metrics import PlanTime

__all__ = ["LPRoundWalk", "lp_round_walk", "integer_cover", "pair_ends", "cover_pieces", "merge_pieces",
           "lanes_and_lp", "CoverJob"]

_OPP = (2, 3, 0, 1)
# the repair rounds around the walk ends (integer_cover): the rings of cells around each end re-solved in each, in
# turn; a round whose ends did not fall ends them unless the next grows the rings. One ring first pairs the ends
# beside each other in small programs, then four rings the rest. Measured (benchmarks/README.md, "Session 18: LP
# rounding's time"; T / greedy's T, overlap, the repairs' process time at load 8-10): arena (4, 4, 4) 0.7327 /
# 3.21 % in 1.95 s, (1, 4, 4) the same walk in 0.82 s, (2, 4, 4) the same in 1.09 s; small-room (4, 4, 4) 0.7890 /
# 3.71 % in 12.6 s, (1, 4, 4) 0.7971 / 4.88 % in 3.8 s (the default plan there: 0.7982 / 5.54 %). After the ends
# are paired (PAIR_ENDS; "Session 20: the arena's overlap", in-process, load 2.2-3.3; arena's walk T [s] / overlap,
# the repairs' process time): () 2706.51 / 6.96 %, (1,) 2674.72 / 3.94 % in 0.05 s, (1, 4) 2642.59 / 3.26 % in
# 0.22 s, (4,) the same in 0.27 s, (3,) 2692.72 / 4.82 % in 0.22 s; the third round of (1, 4, 4) made no fewer ends
REPAIR_RINGS = (1, 4)
REPAIR_PRICE = 3.0  # the ends' price there, times integer_cover's end_cost
REPAIR_NODES = 20  # branch-and-bound nodes per repaired piece: a count, not the clock, ends it
# a repaired piece of more columns is kept as it is: HiGHS's root work on a piece grows faster than its size and is
# not bounded by REPAIR_NODES (floor_plan(40, 56, seed=2)'s 4-ring piece of 1467 columns took 0.55 s, arena's
# largest, 704 columns, 0.055 s). The integer step in one process (no split), load 1: arena 0.34 s either way (its
# walk the same), floor_plan(40, 56) seeds 1-6 0.07-0.28 s against 0.13-0.65 s, the shipped 40x48 arena 0.53
# against 1.80 s; at 600 arena's walk is worse (2691.67 s, 5.06 %; "Session 20: the arena's overlap")
REPAIR_COLS = 800
# a round's pieces (the first re-solve's, each repair round's) are shared with a helper process beside the integer
# step's (:func:`_solve_pieces`, on the host's second core) where the helper's share weighs at least this, a piece
# weighing its columns squared (HiGHS's root work grows faster than a piece's size): a helper costs a fork and its
# first HiGHS run 10-80 ms of process time (measured, load 2-2.5), and where no core is free it only adds that
# (the small-room plan's and turtlebot3's integer steps at load 3-4: 10-15 % more process time, mostly more wall);
# where one is, the small-room plan's took 2.65 s against 3.85 s (benchmarks/README.md, "Session 19: LP rounding
# within the arena's budget"). Arena's rounds stay whole: their helper's shares would be 0.06-0.6 M
SPLIT_WORK = 1_000_000
# the first re-solve's walk ends paired into passes before the repairs (:func:`pair_ends`): arena's repairs then
# start from 26 ends, not 70, and the one-ring round's largest piece (1091 columns, 0.13-0.19 s) is gone; the walk
# 2629.51 s / 3.21 % -> 2642.59 / 3.26 %, the repairs 0.32-0.51 -> 0.22 s; floor_plan(40, 56) seeds 5, 6: the
# repairs 1.7-2.3 s -> 0.26-0.29 s ("Session 20: the arena's overlap")
PAIR_ENDS = True
FIRST_NODES = 200  # branch-and-bound nodes per piece of the first re-solve (arena: each solved at its root)
# a pass (or end) variable is at most USES in the re-solves, or its value before where that is more: the LP optimum's
# largest value on the maps measured; with the bound HiGHS's root work is less (arena's largest repaired piece: 1.5 s
# against 1.9-2.3 s, load 5-7), the optimum the same
USES = 2.0
# HiGHS's MIP options: one thread (its search is then deterministic, and the host has two cores for the planner
# and this); no analytic centre at the root (an interior point solve that took 70 % of a repair's time on arena:
# 6.5 -> 1.9 s on 303 cells, the same optimum); no feasibility jump (a start heuristic, on by default in highspy
# 1.16: ~5 ms on every piece however small, 0.05-0.14 s on arena's largest; the repairs start from a point
# already, and the first re-solve's pieces found theirs without it: arena's integer step 1.0-1.15 -> 0.60 s of
# process time, the same T; benchmarks/README.md, "Session 19: LP rounding within the arena's budget"; an older
# HiGHS without the option refuses it silently); no symmetry detection, RINS, RENS nor root reduced-cost heuristic
# (sub-MIP heuristics and searches that dominated the repairs' time: arena's integer step 0.67 -> 0.49 s in-process
# at load 2.3-3.3, the same walk with (1, 4, 4) rings; "Session 20: the arena's overlap")
HIGHS_MIP = {"output_flag": False, "threads": 1, "mip_find_analytic_centre": False,
             "mip_heuristic_run_feasibility_jump": False, "mip_detect_symmetry": False,
             "mip_heuristic_run_rins": False, "mip_heuristic_run_rens": False,
             "mip_heuristic_run_root_reduced_cost": False}


@dataclass(frozen=True)
class LPRoundWalk:
    """A coverage walk made from the LP (:func:`lp_round_walk`).

    Attributes
    ----------
    path : numpy.ndarray
        (k, 2) cells (row, col), from the start.
    t : float
        T [s] of ``path`` (:class:`.metrics.PlanTime`, the arithmetic of :func:`biasedmin.coverage_metrics`).
    t_lp, t_int, t_merged : float
        T of the LP optimum, of the integer cover (its pieces' T as if free to join) and of the merged walk
        before any polishing pass.
    integral_share : float
        Share of the LP optimum's used variables (x > 0) that are integral.
    n_pieces : int
        Pieces of the integer cover (open walks + cycles).
    exchanges, detours : int
        Joins the merge made: exchanges, and detours with links (transits).
    seconds : dict
        Process time [s] of "lp+milp" (the parent's: the integer step's child process is not in it, see
        ``child_seconds``), "merge" and "polish".
    milp_status : str
        What the integer re-solves said (``"optimal"``, ``"node limit"``, the ends' prices, the repairs).
    child_seconds : float
        Process time [s] of the integer step's child process (the LP and the re-solves; 0 where it ran
        in-process).

    Examples
    --------
    >>> import numpy as np, biasedmin as bm
    >>> w = bm.coverage.lp_round.lp_round_walk(bm.GridMap(np.ones((2, 3), bool), resolution=0.3), (0, 0))
    >>> w.path.tolist(), round(w.t, 3)
    ([[0, 0], [0, 1], [0, 2], [1, 2], [1, 1], [1, 0]], 11.042)
    """

    path: np.ndarray
    t: float
    t_lp: float
    t_int: float
    t_merged: float
    integral_share: float
    n_pieces: int
    exchanges: int
    detours: int
    seconds: dict
    milp_status: str
    child_seconds: float = 0.0


def _sub_mip(c: np.ndarray, a: sp.csc_matrix, rlo: np.ndarray, rhi: np.ndarray, x: np.ndarray, cols: np.ndarray,
             nodes: int, start: bool) -> tuple[np.ndarray | None, str]:
    """The columns ``cols`` of  min c x, rlo <= a x <= rhi, 0 <= x <= max(USES, x) integer  re-solved by HiGHS
    (``highspy``), the other columns fixed at ``x`` (moved to the rows' sides; only the rows those columns touch
    are passed), within ``nodes`` branch-and-bound nodes; with ``start``, ``x[cols]`` is HiGHS's start (it must
    be feasible). The new values of ``cols`` (None: no point found) and HiGHS's status."""
    import highspy  # here, not at the top: only lp_round solves integer programs this way

    sub = a[:, cols]
    rows = np.unique(sub.indices)
    shift = (a @ x - sub @ x[cols])[rows]
    sub = sp.csc_matrix(sub.tocsr()[rows])
    _one_thread_scheduler()
    h = highspy.Highs()
    for key, value in HIGHS_MIP.items():
        h.setOptionValue(key, value)
    h.setOptionValue("mip_max_nodes", int(nodes))
    k = cols.size
    h.passModel(k, rows.size, sub.nnz, 1, 1, 0.0, np.ascontiguousarray(c[cols], dtype=np.float64), np.zeros(k),
                np.maximum(x[cols], USES), rlo[rows] - shift, rhi[rows] - shift, sub.indptr.astype(np.int32),
                sub.indices.astype(np.int32), sub.data.astype(np.float64), np.ones(k, dtype=np.int32))
    if start:
        h.setSolution(k, np.arange(k, dtype=np.int32), np.asarray(x[cols], dtype=np.float64))
    if h.run() == highspy.HighsStatus.kError:  # a refused setting, not a search that found nothing
        raise ConvergenceError(f"HiGHS refused lp_round's integer step (model status "
                               f"{h.modelStatusToString(h.getModelStatus())!r})")
    status = h.modelStatusToString(h.getModelStatus())
    if h.getInfo().primal_solution_status != 2:  # kSolutionStatusFeasible: no point
        return None, status
    return np.round(np.asarray(h.getSolution().col_value, dtype=np.float64)), status


def _pieces_of(mask: np.ndarray, nb: np.ndarray) -> list[np.ndarray]:
    """The 4-connected pieces of the cells ``mask`` (R indices), each as a sorted array of cells, by first cell."""
    from scipy.sparse.csgraph import connected_components

    idx = np.nonzero(mask)[0]
    local = np.full(nb.shape[0] + 1, -1, dtype=np.int64)  # nb's -1 (no neighbour) reads the last entry
    local[idx] = np.arange(idx.size)
    nbl = local[nb[idx]]
    a, b = np.repeat(np.arange(idx.size), 4), nbl.ravel()
    ok = b >= 0
    k, lab = connected_components(sp.coo_matrix((np.ones(int(ok.sum())), (a[ok], b[ok])), shape=(idx.size,) * 2),
                                  directed=False)
    order = np.argsort(lab, kind="stable")
    return np.split(idx[order], np.cumsum(np.bincount(lab, minlength=k))[:-1])


def _grown(cells: np.ndarray, nb: np.ndarray, rings: int) -> np.ndarray:
    """The mask of ``cells`` (a mask over R) grown by ``rings`` rings of 4-neighbours."""
    out = cells.copy()
    for _ in range(rings):
        ring = nb[out].ravel()
        out[ring[ring >= 0]] = True
    return out


def integer_cover(nb: np.ndarray, s: int, move: float, quarter: float, nodes: int = FIRST_NODES,
                  grow: int = 2, end_cost: float | None = None,
                  lp: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, str]:
    """An integer point of the cycle-cover program (:func:`.lp_bound._program`, no cap) near the LP optimum,
    solved in a child process (:class:`._lp_solve.Job`: HiGHS takes SIGINT for itself while it solves, so
    in-process a Ctrl-C would be lost until the solve ends; there it kills the child at once).

    Parameters
    ----------
    nb : numpy.ndarray
        (n, 4) neighbours in R order (:func:`.lp_bound._neighbours`).
    s : int
        The start's R index.
    move, quarter : float
        T of a move and of a quarter turn [s].
    nodes : int
        Branch-and-bound nodes for each piece of the first integer re-solve (a count: the point found does not
        depend on the host's speed).
    grow : int
        Rings of cells around the fractional ones that are solved again with them.
    end_cost : float, optional
        T [s] charged per walk end in the re-solve (extra ends: more open walks, joined by transits later);
        default half of a move and two quarter turns.
    lp : numpy.ndarray, optional
        The LP optimum, solved already (:func:`lanes_and_lp`: the planner's LP lanes solve the same program by
        the same solver); None: solved here.

    Returns
    -------
    x_lp, x_int, status : numpy.ndarray, numpy.ndarray, str
        The LP optimum, the integer point (the columns of :func:`.lp_bound._columns`) and what the re-solves
        said.

    Raises
    ------
    biasedmin.ConvergenceError
        The LP unsolved, or no integer point found within ``nodes`` (a solver's budget).

    Examples
    --------
    >>> import numpy as np
    >>> from biasedmin.coverage.lp_bound import _neighbours
    >>> from biasedmin.coverage.lp_round import integer_cover
    >>> _, nb = _neighbours(np.ones((2, 2), bool))
    >>> x_lp, x, status = integer_cover(nb, 0, 1.0, 3.0)
    >>> status.split(",")[0], int(x.sum())  # three passes (two L) and two ends: 0 -> 1 -> 3 -> 2
    ('optimal', 4)
    """
    with _cover_job(nb, s, move, quarter, int(nodes), int(grow), end_cost, lp) as job:
        return job.result()


def _cover_job(nb: np.ndarray, s: int, move: float, quarter: float, nodes: int, grow: int, end_cost: float | None,
               lp: np.ndarray | None) -> Job:
    """:func:`integer_cover`'s child process, started now."""
    _one_thread_scheduler()  # here, before the fork: the child inherits a scheduler it can start
    return Job(_integer_cover, nb, s, move, quarter, nodes, grow, end_cost, lp)


class CoverJob:
    """LP rounding's integer step (:func:`integer_cover`) started now in a child process, beside the caller's
    work; :func:`lp_round_walk` with ``cover=`` this job collects it (the same walk as without: the same
    program and limits, the limits counts). :meth:`cancel` kills it; so does leaving a ``with`` block.

    Parameters
    ----------
    grid, start, speed, turn_rate, nodes, grow, end_cost, lp
        As :func:`lp_round_walk`'s (checked the same way).

    Examples
    --------
    >>> import numpy as np, biasedmin as bm
    >>> from biasedmin.coverage.lp_round import CoverJob, lp_round_walk
    >>> grid = bm.GridMap(np.ones((3, 4), bool), resolution=0.3)
    >>> with CoverJob(grid, (0, 0)) as job:
    ...     w = lp_round_walk(grid, (0, 0), cover=job)
    >>> np.array_equal(w.path, lp_round_walk(grid, (0, 0)).path)
    True
    """

    def __init__(self, grid: Any, start: Any, speed: float = 0.3, turn_rate: float = 0.52, nodes: int = FIRST_NODES,
                 grow: int = 2, end_cost: float | None = None, lp: np.ndarray | None = None) -> None:
        grid, st = LB._check(grid, start, 1, None)
        speed, turn_rate, end_cost = _check_args(speed, turn_rate, nodes, grow, end_cost)
        comp = LB._component(np.asarray(grid.free, dtype=bool), st)
        flat, nb = LB._neighbours(comp)
        _check_lp(lp, nb)
        self.key = _cover_key(comp, st, grid.resolution, speed, turn_rate, nodes, grow, end_cost)
        s = int(np.searchsorted(flat, st[0] * grid.shape[1] + st[1]))
        self.job = None if flat.size == 1 else _cover_job(nb, s, grid.resolution / speed, (math.pi / 2) / turn_rate,
                                                          int(nodes), int(grow), end_cost, lp)

    def cancel(self) -> None:
        """Kill the child (nothing where it ended or was collected)."""
        if self.job is not None:
            self.job.cancel()

    def __enter__(self) -> CoverJob:
        return self

    def __exit__(self, *exc: object) -> None:
        self.cancel()


def _one_thread_scheduler() -> None:
    """HiGHS's task scheduler is global and keeps the thread count it started with: after a solve of this process
    with its default threads (lp_axes' highspy LPs solved in-process) the one-thread integer step would refuse to
    run (status "Not Set"), so the scheduler is stopped here, to start again with one thread. Never in an LP child
    process: its scheduler's threads stayed in the parent, and stopping it there waits on them forever."""
    import highspy  # here, not at the top: only lp_round solves integer programs this way

    from . import _lp_solve

    if not _lp_solve._IN_CHILD and highspy.Highs.getThreadSchedulerNumThreads() > 1:
        highspy.Highs.resetGlobalScheduler(True)


def _integer_cover(nb: np.ndarray, s: int, move: float, quarter: float, nodes: int, grow: int,
                   end_cost: float | None, lp: np.ndarray | None) -> tuple[np.ndarray, np.ndarray, str]:
    """:func:`integer_cover`'s work (in its child process)."""
    c, a_ub, b_ub, a_eq, b_eq, _ = LB._program(nb, s, move, quarter, None)
    if lp is None:  # the LP lanes' solver (lp_axes.WHOLE_SOLVER): the same optimum as theirs
        method, options = lp_axes._check_solver(lp_axes.WHOLE_SOLVER)
        if method == "highspy":  # HiGHS's scheduler then starts with one thread, as the integer step needs
            options = {**options, "threads": 1}
        res = lp_axes._solve(c, a_ub, b_ub, a_eq, b_eq, method, options)
        if res.status != 0:
            raise ConvergenceError(f"the cover LP was not solved: {res.message}")
        lp = res.x
    x = np.asarray(lp, dtype=np.float64)
    cell, _, _, q = LB._columns(nb)
    frac = np.abs(x - np.round(x)) > 1e-6
    free = np.zeros(nb.shape[0], bool)
    free[cell[frac]] = True
    if not free.any():
        return x, np.round(x), "optimal"
    # The integer program without the ends' row: the uses crossing a re-solved region's border are fixed, so
    # their parity can leave it without any integer point; extra walk ends (more open walks, each pair priced as
    # one move and two quarter turns, about a short transit joining them) make every region feasible, so the ends
    # sum to at least 2, which the start's row (an end there) and parity (the ends of every cover are even:
    # 2 moves = 2 passes + ends) imply. Without that row the 4-connected pieces of the region share no row and are
    # solved one by one (smaller programs: HiGHS's work grows faster than their size).
    is_end = q < 0
    m = a_eq.shape[0] - 1
    a = sp.vstack([a_ub, a_eq[:m]], format="csc")
    rlo = np.concatenate([np.full(a_ub.shape[0], -np.inf), np.zeros(m)])
    rhi = np.concatenate([b_ub, np.zeros(m)])
    pen = (move + 2 * quarter) / 2 if end_cost is None else float(end_cost)
    xi = np.where(frac, 0.0, np.round(x))
    pieces = _pieces_of(_grown(free, nb, grow), nb)

    def first(cols: np.ndarray) -> tuple:  # a piece of the first re-solve: its point, HiGHS's status, the price
        for price in (pen, pen / 4, 0.0):  # HiGHS may find no point within its nodes where the ends are dear
            got, status = _sub_mip(np.where(is_end, price, c), a, rlo, rhi, xi, cols, nodes, False)
            if got is not None:
                return got, status, price
        raise ConvergenceError(f"no integer cover found near the LP optimum within nodes = {nodes} "
                               f"branch-and-bound nodes ({status}); a larger nodes may find one")

    said, prices = "optimal", set()
    for cols, (got, status, price) in zip(*_solve_pieces(first, pieces, cell, nb.shape[0]), strict=True):
        xi[cols] = got
        prices.add(price)
        said = said if status == "Optimal" else "node limit"
    solved = sum(p.size for p in pieces)
    status = f"{said}, end cost {', '.join(f'{p:.2f}' for p in sorted(prices, reverse=True))} s ({solved} cells)"
    if PAIR_ENDS:
        before = int(xi[is_end].sum())
        xi = pair_ends(nb, xi, s, move, quarter)
        status += f"; paired: {before} -> {int(xi[is_end].sum())} ends"
    return x, *_repair(nb, xi, c, a, rlo, rhi, is_end, cell, REPAIR_PRICE * pen, status)


def _pass_table() -> tuple[np.ndarray, np.ndarray]:
    """[a, b]: the kind (:data:`.lp_bound.PASSES`' index) and the quarter turns of a pass through edges a and b."""
    kind, turns = np.full((4, 4), -1, dtype=np.int64), np.zeros((4, 4), dtype=np.int64)
    for k, (a, b, t) in enumerate(LB.PASSES):
        kind[a, b] = kind[b, a] = k
        turns[a, b] = turns[b, a] = t
    return kind, turns


_PASS_KIND, _PASS_TURNS = _pass_table()


def _pass_columns(nb: np.ndarray) -> np.ndarray:
    """(14, n) the column of each pass kind (:data:`.lp_bound.PASSES`' order, 0-9) and of each end (10 + its
    direction) at each cell (-1: the cell has no such column), from :func:`.lp_bound._columns`."""
    cell, d1, d2, _ = LB._columns(nb)
    kind = np.full((4, 5), -1, dtype=np.int64)  # [d1, d2 + 1]: the kind of the pass (or end, d2 = -1)
    kind[:, 1:] = _PASS_KIND
    kind[np.arange(4), 0] = 10 + np.arange(4)
    out = np.full((14, nb.shape[0]), -1, dtype=np.int64)
    out[kind[d1, d2 + 1], cell] = np.arange(cell.size)
    return out


def pair_ends(nb: np.ndarray, x: np.ndarray, s: int, move: float, quarter: float) -> np.ndarray:
    """The integer cover ``x`` with walk ends paired into passes, cheapest pair first: two ends in cells u, v
    that are 4-neighbours become passes of u and v through the edge u-v (one move more, a walk fewer, or a walk
    closed into a cycle that an exchange joins at no move), two ends in one cell a pass of it (no move more); one
    end at the start ``s`` is kept (the walk's first). A pair's cost is T's change, move + quarter x (the two new
    passes' quarter turns), or quarter x the pass's turns in one cell; ties go to the lower end (cell,
    direction), then direction of the join: deterministic, no solver (on the MovingAI arena the first re-solve's
    70 ends fall to 26, and the one-ring repair after it to 12 in 0.04 s where HiGHS's own rounds took 0.5 s;
    benchmarks/README.md, "Session 20: the arena's overlap"). Each end is in at most one pair, so the work is
    linear in the ends (few: tens) after one pass over the columns.

    Parameters
    ----------
    nb : numpy.ndarray
        (n, 4) neighbours in R order (:func:`.lp_bound._neighbours`).
    x : numpy.ndarray
        An integer point of the cover program without the ends' row (:func:`integer_cover`'s columns).
    s : int
        The start's R index (one of its ends, if any, stays).
    move, quarter : float
        T of a move and of a quarter turn [s].

    Returns
    -------
    numpy.ndarray
        A new integer point: each edge's uses still agree at its two cells, every cell still covered.

    Examples
    --------
    >>> import numpy as np
    >>> from biasedmin.coverage.lp_bound import _neighbours, _columns
    >>> from biasedmin.coverage.lp_round import pair_ends, cover_pieces
    >>> _, nb = _neighbours(np.ones((2, 2), bool))  # R order 0 1 / 2 3
    >>> cell, d1, d2, q = _columns(nb)
    >>> x = np.zeros(cell.size)
    >>> for c, a, b in ((0, 1, -1), (1, 3, -1), (2, 1, -1), (3, 3, -1)):  # two walks 0 -> 1 and 2 -> 3
    ...     x[(cell == c) & (d1 == a) & (d2 == b)] = 1
    >>> cover_pieces(nb, pair_ends(nb, x, 0, 1.0, 3.0), 0)  # 1 and 3 paired: one walk, one move more
    ([[0, 1, 3, 2]], [])
    """
    col = _pass_columns(nb)
    cell, d1, _, q = LB._columns(nb)
    x = np.array(x, dtype=np.float64)
    units = [(int(cell[j]), int(d1[j])) for j in np.nonzero((q < 0) & (x > 0.5))[0] for _ in range(int(round(x[j])))]
    keep = next((i for i, (u, _) in enumerate(units) if u == s), -1)  # the start's first end stays
    at: dict = {}
    for i, (u, _) in enumerate(units):
        at.setdefault(u, []).append(i)
    cands = []  # (T's change, i, k, direction of the join u -> v, or -1 in one cell)
    for i, (u, du) in enumerate(units):
        if i == keep:
            continue
        for k in at[u]:
            if k > i and k != keep:
                cands.append((quarter * int(_PASS_TURNS[du, units[k][1]]), i, k, -1))
        for d in range(4):
            for k in at.get(int(nb[u, d]), ()):
                if k > i and k != keep:
                    turns = int(_PASS_TURNS[du, d] + _PASS_TURNS[units[k][1], _OPP[d]])
                    cands.append((move + quarter * turns, i, k, d))
    cands.sort()
    done = np.zeros(len(units), bool)
    for _, i, k, d in cands:
        if done[i] or done[k]:
            continue
        done[i] = done[k] = True
        (u, du), (v, dv) = units[i], units[k]
        x[col[10 + du, u]] -= 1
        x[col[10 + dv, v]] -= 1
        if d < 0:
            x[col[_PASS_KIND[du, dv], u]] += 1
        else:
            x[col[_PASS_KIND[du, d], u]] += 1
            x[col[_PASS_KIND[dv, _OPP[d]], v]] += 1
    return x


def _repair(nb: np.ndarray, xi: np.ndarray, c: np.ndarray, a: sp.csc_matrix, rlo: np.ndarray, rhi: np.ndarray,
            is_end: np.ndarray, cell: np.ndarray, price: float, status: str) -> tuple[np.ndarray, str]:
    """The integer cover ``xi`` repaired around its walk ends: the cells within ``REPAIR_RINGS[k]`` rings of every
    end re-solved in round k with the ends at ``price``, piece by piece (4-connected), each from the cover so far
    (a point of its program, so HiGHS has one from the start and returns one at least as good), within
    ``REPAIR_NODES`` nodes; a round whose ends did not fall ends the rounds unless the next has more rings (arena:
    72 ends, 10, then 4). The cover and ``status`` with what the repairs did."""
    cost = np.where(is_end, price, c)

    def fix(cols: np.ndarray) -> np.ndarray | None:  # a repaired piece: its new point, None to keep the old one
        if cols.size > REPAIR_COLS:  # too large to repair at a known cost: kept as it is
            return None
        got, _ = _sub_mip(cost, a, rlo, rhi, xi, cols, REPAIR_NODES, True)
        return got if got is not None and cost[cols] @ got <= cost[cols] @ xi[cols] else None

    for k, rings in enumerate(REPAIR_RINGS):
        ends = np.zeros(nb.shape[0], bool)
        ends[cell[is_end & (xi > 0.5)]] = True
        before, near = xi[is_end].sum(), _grown(ends, nb, rings)
        for cols, got in zip(*_solve_pieces(fix, _pieces_of(near, nb), cell, nb.shape[0]), strict=True):
            if got is not None:
                xi[cols] = got
        status += f"; repair: {int(before)} -> {int(xi[is_end].sum())} ends ({int(near.sum())} cells, {rings} rings)"
        if xi[is_end].sum() >= before and (k + 1 == len(REPAIR_RINGS) or REPAIR_RINGS[k + 1] <= rings):
            break
    viol = np.maximum(a @ xi - rhi, 0) + np.maximum(rlo - a @ xi, 0)
    if viol.max(initial=0.0) > 1e-6 or (xi < 0).any() or xi[is_end].sum() < 2:
        raise AssertionError("integer_cover made a point outside its program (a bug)")
    return xi, status


def _solve_pieces(solve: Any, pieces: list[np.ndarray], cell: np.ndarray, n: int) -> tuple[list, list]:
    """The columns of each piece (cells, R indices) and ``solve(columns)`` of each, in the pieces' order. The
    pieces share no row, so each answer depends on its own piece alone (the columns of the others do not reach
    its rows), not on which process solved it nor in which order: where the helper's share (:func:`_split`)
    weighs ``SPLIT_WORK`` or more, a helper process (:meth:`._lp_solve.Job.beside`, on the other core) solves it
    while this one solves the rest. A Ctrl-C that kills this process takes the helper along; an exception in
    either is raised here (the helper killed first)."""
    inside = np.zeros(n, bool)
    cols = []
    for piece in pieces:
        inside[piece] = True
        cols.append(np.nonzero(inside[cell])[0])
        inside[piece] = False
    work = np.array([k.size for k in cols], dtype=np.int64) ** 2
    theirs = _split(work)
    if not theirs.any() or work[theirs].sum() < SPLIT_WORK:
        return cols, [solve(k) for k in cols]
    with Job.beside(_each, solve, [cols[k] for k in np.nonzero(theirs)[0]]) as helper:
        out: list = [None] * len(cols)
        for k in np.nonzero(~theirs)[0]:
            out[k] = solve(cols[k])
        for k, got in zip(np.nonzero(theirs)[0], helper.result(), strict=True):
            out[k] = got
    return cols, out


def _each(solve: Any, cols: list[np.ndarray]) -> list:
    """``solve`` of each of ``cols`` (the helper's share of :func:`_solve_pieces`)."""
    return [solve(k) for k in cols]


def _split(work: np.ndarray) -> np.ndarray:
    """The pieces (their estimated work) the helper solves (True) in :func:`_solve_pieces`: the largest first,
    each to the process with less work so far (ties to this one), so the two shares are about even.

    Examples
    --------
    >>> import numpy as np
    >>> from biasedmin.coverage.lp_round import _split
    >>> _split(np.array([700, 1100, 500, 480])).tolist()  # 1100 + 480 here, 700 + 500 there
    [True, False, True, False]
    """
    load = [0, 0]
    theirs = np.zeros(work.size, bool)
    for k in np.argsort(-work, kind="stable"):
        side = int(load[1] < load[0])
        theirs[k] = bool(side)
        load[side] += int(work[k])
    return theirs


def cover_pieces(nb: np.ndarray, x: np.ndarray, s: int) -> tuple[list, list]:
    """The integer cover ``x`` cut into its walks: the open ones, the one from ``s`` first, and the closed ones
    (R indices; a closed walk's last cell steps to its first).

    Examples
    --------
    >>> import numpy as np
    >>> from biasedmin.coverage.lp_bound import _neighbours, _columns
    >>> from biasedmin.coverage.lp_round import cover_pieces
    >>> _, nb = _neighbours(np.ones((2, 2), bool))  # R order 0 1 / 2 3
    >>> cell, d1, d2, q = _columns(nb)
    >>> x = np.zeros(cell.size)
    >>> for c, a, b in ((1, 2, 3), (3, 3, 0), (2, 1, -1), (0, 1, -1)):  # 0 -> 1 -> 3 -> 2
    ...     x[(cell == c) & (d1 == a) & (d2 == b)] = 1
    >>> cover_pieces(nb, x, 0)
    ([[0, 1, 3, 2]], [])
    """
    cell, d1, d2, _ = LB._columns(nb)
    # slots[(c, d)]: the uses of c's edge d, as (column, copy, side); side 0 is d1, side 1 is d2 (a reversal
    # has both sides on d1, an end only side 0)
    slots: dict = {}
    for j in np.nonzero(x > 0.5)[0]:
        for k in range(int(round(x[j]))):
            for side in (0, 1) if d2[j] >= 0 else (0,):
                d = d1[j] if side == 0 or d2[j] == d1[j] else d2[j]
                slots.setdefault((int(cell[j]), int(d)), []).append((int(j), k, side))
    used: set = set()

    def direction(slot) -> int:
        j, _, side = slot
        return int(d1[j] if side == 0 or d2[j] == d1[j] else d2[j])

    def trace(c: int, out) -> list:  # from cell c leaving by the slot ``out``, until an end or back
        walk = [c]
        while True:
            used.add(out)
            d = direction(out)
            c = int(nb[c, d])
            arrive = next(t for t in slots[(c, _OPP[d])] if t not in used)  # any free use: the pairing
            used.add(arrive)
            if d2[arrive[0]] < 0:
                return walk + [c]
            out = (arrive[0], arrive[1], 1 - arrive[2])
            if out in used:  # the first slot's other side: the walk is closed
                return walk
            walk.append(c)

    first = next(t for (c, _), v in slots.items() if c == s for t in v if d2[t[0]] < 0)
    walks = [trace(s, first)]
    for (c, _), v in sorted(slots.items()):  # the other open walks (an integer cover with extra ends)
        walks += [trace(c, t) for t in v if t not in used and d2[t[0]] < 0]
    cycles = []
    for (c, _), v in sorted(slots.items()):
        for t in v:
            if t not in used and d2[t[0]] >= 0:
                cycles.append(trace(c, t))
    return walks, cycles


def _turns(rc: np.ndarray, a, b, c) -> int:
    """Quarter turns at ``b`` between the moves a -> b and b -> c (0 where either is missing)."""
    if a is None or c is None:
        return 0
    u, v = rc[b] - rc[a], rc[c] - rc[b]
    dot = int(u[0] * v[0] + u[1] * v[1])
    return 0 if dot == 1 else (2 if dot == -1 else 1)


def _at(piece: list, closed: bool, i: int):
    """``piece[i]`` (cyclic where closed; None off an open walk's ends)."""
    if closed:
        return piece[i % len(piece)]
    return piece[i] if 0 <= i < len(piece) else None


def _flat_pieces(pieces: list, closed: list) -> tuple:
    """The pieces' cells in one array, for the merge's joins in arrays (:func:`_exchanges`, :func:`_detours`):
    (cells, each one's piece, its position there, the pieces' lengths, which are closed, ``at(k, off)``: the cell
    ``off`` positions on from flat index ``k``, cyclic where the piece is closed, -1 off an open one's end)."""
    lens = np.array([len(w) for w in pieces], dtype=np.int64)
    cl = np.array(closed, dtype=bool)
    starts = np.concatenate([[0], np.cumsum(lens)[:-1]])
    allc = np.concatenate([np.asarray(w, dtype=np.int64) for w in pieces])
    owner = np.repeat(np.arange(lens.size), lens)
    pos = np.arange(allc.size) - starts[owner]

    def at(k: np.ndarray, off: int) -> np.ndarray:
        q = pos[k] + off
        m = lens[owner[k]]
        ok = cl[owner[k]] | ((q >= 0) & (q < m))
        return np.where(ok, allc[starts[owner[k]] + q % m], -1)

    return allc, owner, pos, lens, cl, at


def _turns_arrays(rc: np.ndarray, x: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray:
    """:func:`_turns` of the moves x -> y -> z on arrays of cells (0 where x or z is -1, missing)."""
    u, v = rc[y] - rc[x], rc[z] - rc[y]
    dot = u[:, 0] * v[:, 0] + u[:, 1] * v[:, 1]
    return np.where((x < 0) | (z < 0), 0, np.where(dot == 1, 0, np.where(dot == -1, 2, 1)))


def _exchanges(pieces: list, closed: list, rc: np.ndarray, lookup: np.ndarray) -> list:
    """Every exchange (module docstring): (quarter turns added, 0, host, i, guest, j, reversed, None) with the host's
    move i -> i + 1 and the guest's (closed) move j -> j + 1 (j in the guest's reversed order where reversed) on
    opposite sides of a unit square, antiparallel; in the order of the host's moves, the sides (-1, 1), then the
    guest's moves. In arrays (numpy): every move of every piece at once, the guests' found by their edge's key in
    sorted order (arena: 0.57 -> 0.05 s a merge, load 5; the same joins as the loop over moves it replaces)."""
    n = rc.shape[0]
    allc, owner, pos, lens, cl, at = _flat_pieces(pieces, closed)
    mv = np.nonzero(cl[owner] | (pos < lens[owner] - 1))[0]  # every move k -> k + 1 of every piece
    a, b = allc[mv], at(mv, 1)
    mv, a, b = mv[a != b], a[a != b], b[a != b]
    key = np.minimum(a, b) * n + np.maximum(a, b)
    gsel = cl[owner[mv]]  # the guests' moves (closed pieces), sorted by key, ties in their order
    gmv, gkey = mv[gsel], key[gsel]
    order = np.argsort(gkey, kind="stable")
    gmv, gkey = gmv[order], gkey[order]
    step = rc[b] - rc[a]
    hosts, guests, sides = [], [], []
    for side in (-1, 1):  # the parallel edges beside a -> b
        r2 = rc[a] + step[:, ::-1] * side + 1
        s2 = rc[b] + step[:, ::-1] * side + 1
        ia, ib = lookup[r2[:, 0], r2[:, 1]], lookup[s2[:, 0], s2[:, 1]]
        ok = (ia >= 0) & (ib >= 0)
        k2 = np.where(ok, np.minimum(ia, ib) * n + np.maximum(ia, ib), -1)
        lo, hi = np.searchsorted(gkey, k2, "left"), np.searchsorted(gkey, k2, "right")
        cnt = np.where(ok, hi - lo, 0)
        h = np.repeat(np.arange(mv.size), cnt)
        g = np.repeat(lo, cnt) + np.arange(int(cnt.sum())) - np.repeat(np.cumsum(cnt) - cnt, cnt)
        keep = owner[gmv[g]] != owner[mv[h]]
        hosts.append(h[keep])
        guests.append(g[keep])
        sides.append(np.full(int(keep.sum()), side))
    h, g, side = np.concatenate(hosts), np.concatenate(guests), np.concatenate(sides)
    o = np.lexsort((g, side, h))  # the loop's order: host move, side, guest move
    h, g, side = h[o], g[o], side[o]
    hk, gk = mv[h], gmv[g]
    ha, hb = a[h], b[h]
    r2 = rc[ha] + step[h][:, ::-1] * side[:, None] + 1
    ia = lookup[r2[:, 0], r2[:, 1]]
    rev = allc[gk] == ia  # the guest's move runs beside a -> b the same way: walk it reversed
    c, d = np.where(rev, at(gk, 1), allc[gk]), np.where(rev, allc[gk], at(gk, 1))
    qm, qp = np.where(rev, at(gk, 2), at(gk, -1)), np.where(rev, at(gk, -1), at(gk, 2))
    pm, pp = at(hk, -1), at(hk, 2)

    def turns(x: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray:
        return _turns_arrays(rc, x, y, z)

    old = turns(pm, ha, hb) + turns(ha, hb, pp) + turns(qm, c, d) + turns(c, d, qp)
    new = turns(pm, ha, d) + turns(ha, d, qp) + turns(qm, c, hb) + turns(c, hb, pp)
    m = lens[owner[gk]]
    j = np.where(rev, (m - 2 - pos[gk]) % m, pos[gk])
    return [(dq, 0, p, i, gg, jj, rv, None) for dq, p, i, gg, jj, rv in
            zip((new - old).tolist(), owner[hk].tolist(), pos[hk].tolist(), owner[gk].tolist(), j.tolist(),
                rev.tolist(), strict=True)]


def _detours(pieces: list, closed: list, nb: np.ndarray, rc: np.ndarray) -> list:
    """Every detour (module docstring): (quarter turns added, moves added, host, i, guest, j, False, None) from the
    host's position i to the guest's (closed) position j, its 4-neighbour. In arrays (numpy), every guest cell's
    4 neighbours at once, their positions in the other pieces found in the cells' sorted order (arena: 0.05 s of
    a merge's 0.075 in the loop over cells it replaces, which :func:`_detours_loop` keeps for the tests; the same
    set of joins, and the merge sorts them by a key that tells each apart)."""
    allc, owner, pos, _, cl, at = _flat_pieces(pieces, closed)

    def turns(x: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray:
        return _turns_arrays(rc, x, y, z)

    order = np.argsort(allc, kind="stable")
    sorted_c = allc[order]
    gk = np.repeat(np.nonzero(cl[owner])[0], 4)  # every closed piece's position, once per direction
    u = nb[allc[gk], np.tile(np.arange(4), gk.size // 4)]
    lo, hi = np.searchsorted(sorted_c, u, "left"), np.searchsorted(sorted_c, u, "right")
    cnt = np.where(u >= 0, hi - lo, 0)
    g = np.repeat(gk, cnt)
    h = order[np.repeat(lo, cnt) + np.arange(int(cnt.sum())) - np.repeat(np.cumsum(cnt) - cnt, cnt)]
    keep = owner[h] != owner[g]
    g, h = g[keep], h[keep]
    uu, v = allc[h], allc[g]
    pm, pn, q1, qm = at(h, -1), at(h, 1), at(g, 1), at(g, -1)
    old = turns(pm, uu, pn) + turns(qm, v, q1)
    into = turns(pm, uu, v) + turns(uu, v, q1)
    end = pn < 0  # the open walk's end: go on into the cycle and end there
    dq = np.where(end, into, into + turns(qm, v, uu) + turns(v, uu, pn)) - old
    return [(a, b, p, i, gg, j, False, None) for a, b, p, i, gg, j in
            zip(dq.tolist(), np.where(end, 1, 2).tolist(), owner[h].tolist(), pos[h].tolist(), owner[g].tolist(),
                pos[g].tolist(), strict=True)]


def _detours_loop(pieces: list, closed: list, nb: np.ndarray, rc: np.ndarray) -> list:
    """:func:`_detours` by a loop over the guests' cells (its reference in the tests)."""
    where: dict = {}
    for p, w in enumerate(pieces):
        for i, u in enumerate(w):
            where.setdefault(u, []).append((p, i))
    out = []
    for g, gw in enumerate(pieces):
        if not closed[g]:
            continue
        m = len(gw)
        for j, v in enumerate(gw):
            q1, qm = gw[(j + 1) % m], gw[(j - 1) % m]
            for u in nb[v]:
                for p, i in where.get(int(u), ()):
                    if p == g:
                        continue
                    w, u = pieces[p], int(u)
                    pm, pn = _at(w, closed[p], i - 1), _at(w, closed[p], i + 1)
                    old = _turns(rc, pm, u, pn) + _turns(rc, qm, v, q1)
                    if pn is None:  # the open walk's end: go on into the cycle and end there
                        out.append((_turns(rc, pm, u, v) + _turns(rc, u, v, q1) - old, 1, p, i, g, j, False, None))
                    else:
                        new = _turns(rc, pm, u, v) + _turns(rc, u, v, q1) + _turns(rc, qm, v, u) + _turns(rc, v, u, pn)
                        out.append((new - old, 2, p, i, g, j, False, None))
    return out


def _seq_turns(rc: np.ndarray, seq: list) -> int:
    """Quarter turns inside a walk ``seq``."""
    return sum(_turns(rc, seq[k - 1], seq[k], seq[k + 1]) for k in range(1, len(seq) - 1))


def _links(pieces: list, closed: list, adj: sp.csr_matrix, rc: np.ndarray) -> list:
    """Every link of two open walks: the end of one (the host) to the first or last cell of another (never the
    walk from the start, which keeps its first cell) by a shortest transit: (quarter turns added, moves added,
    host, -1, guest, -1, reversed, transit cells)."""
    from scipy.sparse.csgraph import shortest_path

    opened = [k for k, cl in enumerate(closed) if not cl]
    if len(opened) < 2:
        return []
    src = [pieces[k][-1] for k in opened]
    dist, pred = shortest_path(adj, unweighted=True, indices=src, return_predecessors=True)
    out = []
    for a, p in enumerate(opened):
        w = pieces[p]
        for g in opened[1:]:
            if g == p:
                continue
            for rev in (False, True):
                gw = pieces[g][::-1] if rev else pieces[g]
                path, v = [], gw[0]
                while v != w[-1]:  # the transit back from the guest's first cell to the host's end
                    path.append(int(v))
                    v = pred[a, v]
                path = path[::-1]  # cells after w[-1], up to gw[0]
                seq = w[-2:] + path + gw[1:2]
                out.append((_seq_turns(rc, seq), int(dist[a, gw[0]]), p, -1, g, -1, rev, path))
    return out


def merge_pieces(pieces: list, closed: list, nb: np.ndarray, rc: np.ndarray, move: float,
                 quarter: float) -> tuple[list, int, int]:
    """The pieces joined into one walk, cheapest join first (module docstring): each round computes every
    exchange, detour and link and makes the cheapest ones whose pieces no cheaper join of the round touched.

    Parameters
    ----------
    pieces : list of list of int
        Walks of R indices; ``closed[k]``: piece k is a closed walk (its last cell steps to its first). The
        first is open and keeps its first cell (the start); the other open walks may be reversed.
    nb : numpy.ndarray
        (n, 4) neighbours in R order (-1: none).
    rc : numpy.ndarray
        (n, 2) row, col of each R index.
    move, quarter : float
        T of a move and of a quarter turn [s].

    Returns
    -------
    walk, exchanges, detours : list of int, int, int

    Examples
    --------
    >>> import numpy as np
    >>> from biasedmin.coverage.lp_bound import _neighbours
    >>> from biasedmin.coverage.lp_round import merge_pieces
    >>> _, nb = _neighbours(np.ones((2, 4), bool))  # R order 0 1 2 3 / 4 5 6 7
    >>> rc = np.array([(r, c) for r in range(2) for c in range(4)])
    >>> merge_pieces([[0, 1, 5, 4], [2, 3, 7, 6]], [True, True], nb, rc, 1.0, 3.0)  # two squares, one ring
    ([0, 1, 2, 3, 7, 6, 5, 4], 1, 0)
    """
    pieces, closed = [list(p) for p in pieces], list(closed)
    rows, cols = int(rc[:, 0].max()) + 3, int(rc[:, 1].max()) + 3
    lookup = np.full((rows, cols), -1, dtype=np.int64)
    lookup[rc[:, 0] + 1, rc[:, 1] + 1] = np.arange(rc.shape[0])
    n = rc.shape[0]
    a = np.repeat(np.arange(n), 4)
    b = nb.ravel()
    adj = sp.csr_matrix((np.ones(int((b >= 0).sum())), (a[b >= 0], b[b >= 0])), shape=(n, n))
    n_ex = n_det = 0
    while len(pieces) > 1:
        cands = (_exchanges(pieces, closed, rc, lookup) + _detours(pieces, closed, nb, rc)
                 + _links(pieces, closed, adj, rc))
        if not cands:
            raise ParameterError("the cover's pieces do not touch: the cells are not 4-connected")
        cands.sort(key=lambda t: (t[1] * move + t[0] * quarter, t[1], t[2], t[3], t[4], t[5]))
        touched: set = set()
        joins = []
        for cand in cands:
            p, g = cand[2], cand[4]
            if p in touched or g in touched:
                continue
            touched.update((p, g))
            joins.append(cand)
        gone = set()
        for _, extra, p, i, g, j, rev, path in joins:
            w, gw = pieces[p], pieces[g][::-1] if rev else pieces[g]
            m = len(gw)
            if path is not None:  # link: the host's end, the transit, the guest
                pieces[p] = w + path + gw[1:]
                n_det += 1
            else:
                if extra == 0:  # exchange: a, d ... c, b
                    ins = [gw[(j + 1 + t) % m] for t in range(m)]
                    n_ex += 1
                else:  # detour: u, v ... v (, u)
                    ins = [gw[(j + t) % m] for t in range(m)] + [gw[j]] + ([w[i]] if extra == 2 else [])
                    n_det += 1
                pieces[p] = w[:i + 1] + ins + w[i + 1:]
            gone.add(g)
        pieces = [w for k, w in enumerate(pieces) if k not in gone]
        closed = [cl for k, cl in enumerate(closed) if k not in gone]
    return pieces[0], n_ex, n_det


def lp_round_walk(grid: Any, start: Any, speed: float = 0.3, turn_rate: float = 0.52, nodes: int = FIRST_NODES,
                  grow: int = 2, polish: bool = False, end_cost: float | None = None, config: Any = None,
                  lp: np.ndarray | None = None, cover: CoverJob | None = None) -> LPRoundWalk:
    """A complete 4-connected coverage walk (tool 1) from ``start``: the cycle-cover LP rounded, its pieces
    merged (module docstring), optionally polished by the planner's reorder and shortcut passes.

    Parameters
    ----------
    grid : GridMap
        The map; its ``resolution`` is the cell size [m]. Moves are 4-connected.
    start : (row, col)
        The walk's first cell (free).
    speed, turn_rate : float
        The robot's figures [m/s], [rad/s].
    nodes : int
        Branch-and-bound nodes for each piece of the integer re-solve of the fractional cells
        (:func:`integer_cover`), >= 1.
    grow : int
        Rings around the fractional cells solved again with them.
    polish : bool
        Then :func:`.reorder.reorder_pieces` (dense on small maps), :func:`.shortcut.shortcut_path` and the
        reorder again (the planner's order), each kept only where T falls.
    end_cost : float, optional
        T [s] per extra walk end in the integer re-solve (:func:`integer_cover`).
    config : CoverageConfig, optional
        The planner's configuration: the polish's transit turns (``turn_pricing``); None: the default's.
    lp : numpy.ndarray, optional
        The cover LP's optimum on this map and start, solved already (:func:`lanes_and_lp`); None: solved here.
    cover : CoverJob, optional
        The integer step started already on this map, start, figures and limits (then ``lp`` is its); None:
        run here.

    Returns
    -------
    LPRoundWalk

    Raises
    ------
    biasedmin.DestinationError
        The start is outside the map or blocked.
    biasedmin.ParameterError
        Not a 2-D GridMap; a bad speed, turn rate, ``nodes``, ``grow``, ``end_cost``, ``config`` or ``lp``; a
        ``cover`` started on another map, start, figures or limits.
    biasedmin.ConvergenceError
        HiGHS found no integer cover within ``nodes`` (a solver's budget, not bad input).

    Examples
    --------
    >>> import numpy as np, biasedmin as bm
    >>> from biasedmin.coverage.lp_round import lp_round_walk
    >>> free = np.ones((3, 6), bool); free[1, 1:5] = False  # a ring of 14 cells
    >>> w = lp_round_walk(bm.GridMap(free, resolution=0.3), (0, 0))
    >>> len(w.path), w.n_pieces  # once around, no revisit
    (14, 1)
    """
    from .config import CoverageConfig

    grid, st = LB._check(grid, start, 1, None)
    speed, turn_rate, end_cost = _check_args(speed, turn_rate, nodes, grow, end_cost)
    if config is not None and not isinstance(config, CoverageConfig):
        raise ParameterError(f"config must be a CoverageConfig or None, got {type(config).__name__}")
    secs, t0 = {}, time.process_time()
    comp = LB._component(np.asarray(grid.free, dtype=bool), st)
    flat, nb = LB._neighbours(comp)
    cols = grid.shape[1]
    move, quarter = grid.resolution / speed, (math.pi / 2) / turn_rate
    objective = PlanTime(cols, grid.resolution, speed, turn_rate)
    if cover is not None and (not isinstance(cover, CoverJob) or cover.key != _cover_key(
            comp, st, grid.resolution, speed, turn_rate, nodes, grow, end_cost)):
        raise ParameterError("cover must be a CoverJob started on this map and start with these figures and limits")
    if flat.size == 1:
        return LPRoundWalk(np.array([st]), 0.0, 0.0, 0.0, 0.0, 1.0, 1, 0, 0, {}, "optimal")
    _check_lp(lp, nb)
    s = int(np.searchsorted(flat, st[0] * cols + st[1]))
    kids = _children_seconds()
    with cover.job if cover is not None else _cover_job(nb, s, move, quarter, int(nodes), grow, end_cost, lp) as job:
        x_lp, x, status = job.result()
    kids = _children_seconds() - kids  # the child's, reaped in result()
    t_lp, t_int, share = _figures(x_lp, x, LB._columns(nb)[3], move, quarter)
    secs["lp+milp"] = time.process_time() - t0
    t0 = time.process_time()
    walks, cycles = cover_pieces(nb, x, s)
    walk_r, n_ex, n_det = merge_pieces(walks + cycles, [False] * len(walks) + [True] * len(cycles), nb,
                                       np.stack(np.divmod(flat, cols), axis=1), move, quarter)
    path_f = flat[np.asarray(walk_r, dtype=np.int64)]
    secs["merge"] = time.process_time() - t0
    t_merged = objective.time(path_f)
    if polish:
        t0 = time.process_time()
        path_f = _polish(comp, path_f, objective, config if config is not None else CoverageConfig())
        secs["polish"] = time.process_time() - t0
    path = np.stack(np.divmod(path_f, cols), axis=1)
    _check_walk(comp, path, st)
    return LPRoundWalk(path, objective.time(path_f), t_lp, t_int, t_merged, share, len(walks) + len(cycles), n_ex,
                       n_det, secs, status, kids)


def _figures(x_lp: np.ndarray, x: np.ndarray, q: np.ndarray, move: float, quarter: float) -> tuple:
    """T of the LP optimum and of the integer cover (its walks as if free to join), and the LP's integral share."""
    t_lp = float(x_lp[q >= 0].sum() + 1) * move + float((x_lp * np.maximum(q, 0)).sum()) * quarter
    t_int = float(x[q >= 0].sum() + x[q < 0].sum() / 2) * move + float((x * np.maximum(q, 0)).sum()) * quarter
    used = x_lp > 1e-9
    return t_lp, t_int, float(np.mean(np.abs(x_lp[used] - np.round(x_lp[used])) < 1e-6))


def _cover_key(comp: np.ndarray, st: tuple, *figures: Any) -> tuple:
    """What a :class:`CoverJob` was started on (the cells, the start, the prices and limits), for
    :func:`lp_round_walk` to check it is asked about the same."""
    return (comp.tobytes(), comp.shape, tuple(st), *(v if v is None else float(v) for v in figures))


def _check_lp(lp: Any, nb: np.ndarray) -> None:
    """``lp`` None or an array of the program's column count (:func:`lanes_and_lp`), else a ParameterError."""
    size = LB._columns(nb)[0].size
    if lp is not None and (not isinstance(lp, np.ndarray) or lp.shape != (size,)):
        raise ParameterError(f"lp must be the cover LP's optimum, an array of {size} values (lanes_and_lp), "
                             f"got {type(lp).__name__} of shape {getattr(lp, 'shape', None)}")


def _check_args(speed: Any, turn_rate: Any, nodes: Any, grow: Any, end_cost: Any) -> tuple:
    """:func:`lp_round_walk`'s figures checked (a ParameterError naming the bad one): speed, turn rate, end cost."""
    from .._validation import positive

    speed, turn_rate = positive(speed, "speed"), positive(turn_rate, "turn_rate")
    if isinstance(nodes, bool) or not isinstance(nodes, (int, np.integer)) or nodes < 1:
        raise ParameterError(f"nodes must be an integer >= 1 (branch-and-bound nodes), got {nodes!r}")
    if isinstance(grow, bool) or not isinstance(grow, (int, np.integer)) or grow < 0:
        raise ParameterError(f"grow must be an integer >= 0 (rings of cells), got {grow!r}")
    return speed, turn_rate, None if end_cost is None else positive(end_cost, "end_cost", allow_zero=True)


def _polish(comp: np.ndarray, path_f: np.ndarray, objective: PlanTime, config: Any) -> np.ndarray:
    """The planner's passes in its order (reorder, shortcuts, reorder; dense reorder on small maps), each kept
    only where T falls, with ``config``'s transit turns."""
    from . import reorder, shortcut, sweeps

    turn = sweeps.transit_turns(config, objective.resolution)
    dense = int(comp.sum()) <= reorder.DENSE_MAX
    for step in ("reorder", "shortcut", "reorder"):
        if step == "reorder":
            out, _ = reorder.reorder_pieces(comp, path_f, turn, objective, dense=dense)
        else:
            out, _ = shortcut.shortcut_path(comp, path_f, turn, objective)
        if objective.time(out) < objective.time(path_f):
            path_f = np.asarray(out, dtype=np.int64)
    return path_f


def lanes_and_lp(reach2: np.ndarray, start: int, objective: PlanTime,
                 threshold: float = 0.75) -> tuple[np.ndarray, np.ndarray | None]:
    """The LP lanes' axes (:func:`.lp_axes.lp_axes` on the whole map, bit for bit) and the LP optimum they come
    from (in :func:`.lp_bound._columns`' order; None where there is none), from one solve: the planner's LP
    lanes and LP rounding solve the same program (:func:`.lp_bound._program`, no cap) by the same solver
    (``lp_axes.WHOLE_SOLVER``), so LP rounding takes this optimum (``lp_round_walk(lp=...)``) instead of
    solving it again (arena: 0.4-0.8 s of process time).

    Examples
    --------
    >>> import numpy as np
    >>> from biasedmin.coverage.lp_axes import lp_axes
    >>> from biasedmin.coverage.lp_round import lanes_and_lp
    >>> from biasedmin.coverage.metrics import PlanTime
    >>> reach = np.ones((3, 8), bool)
    >>> axes, x = lanes_and_lp(reach, 0, PlanTime(8, 0.3, 0.3, 0.52))
    >>> np.array_equal(axes, lp_axes(reach, 0, PlanTime(8, 0.3, 0.3, 0.52))), x.size > 0
    (True, True)
    """
    reach2 = np.asarray(reach2)
    if reach2.ndim != 2 or reach2.dtype != bool or isinstance(start, bool) \
            or not isinstance(start, (int, np.integer)) or not 0 <= start < reach2.size or not reach2.flat[start]:
        raise ParameterError(f"lanes_and_lp needs a 2-D bool mask and the flat index of one of its cells, got "
                             f"{reach2.dtype} of shape {reach2.shape} and {start!r}")
    if isinstance(threshold, bool) or not isinstance(threshold, (int, float)) or not 0.5 < threshold <= 1:
        raise ParameterError(f"lanes_and_lp: threshold must be in (0.5, 1], got {threshold!r}")
    move, quarter = objective.resolution / objective.speed, (math.pi / 2) / objective.turn_rate
    share, x = lp_axes._ew_share(reach2, int(start), move, quarter, *lp_axes._check_solver(lp_axes.WHOLE_SOLVER),
                                 with_x=True)
    return lp_axes._axes(share, threshold), x


def _children_seconds() -> float:
    """Process time [s] of this process's ended and reaped child processes so far (user + system)."""
    import resource

    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def _check_walk(comp: np.ndarray, path: np.ndarray, start: tuple[int, int]) -> None:
    """The walk starts at ``start``, makes unit moves on reachable cells and visits every one of them."""
    ok = (tuple(path[0]) == tuple(start) and bool(np.all(np.abs(np.diff(path, axis=0)).sum(axis=1) == 1))
          and bool(comp[path[:, 0], path[:, 1]].all()))
    seen = np.zeros_like(comp)
    seen[path[:, 0], path[:, 1]] = True
    if not ok or not np.array_equal(seen, comp):
        raise AssertionError("lp_round_walk made an incomplete or illegal walk (a bug)")
