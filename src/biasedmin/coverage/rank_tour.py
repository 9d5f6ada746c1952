"""Rank tours: the fewest straight lanes ("ranks", an exact minimum s-t cut), ordered and oriented by local
search on the transits between them, every transit following a BMC field on the (cell, heading) graph; and
the splices of a rank tour with the other planners (:class:`TourSearch`). Kernels: ``_tour_kernels``.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import replace

import numpy as np

from . import _tour_kernels as RT
from .metrics import PlanTime, turns_moves
from .portfolio import US_PLAN_CELL
from .sweeps import US_BUDGET, US_PER_CELL
from .tour_plan import RankOrder, Splice, Tour

__all__ = ["TourSearch", "PlainAhead", "rank_variant", "cut_points", "local_work"]

_RANK_ITERS = 3000  # local-search kicks per rank order (25 us each on 300 ranks)
# when no tour is kept but one misses by at most 5 % (its T over the best T of the plans already made): the
# nearest is searched on from where it stopped (10000 kicks) and the last 16 orders kept are all walked
# (small-room seed 23: 4 tours at 4110-4216 moves against 4094); then splices (below); then up to 4 more labellings,
# 3000 kicks each, pools walked (room grid seed 16: tours at 516.5 against 516)
_RANK_NEAR, _RANK_POOL = 1.05, 16
_RANK_DEEP, _RANK_EXTRA, _RANK_ITERS_EXTRA = 10_000, 4, 3000
# splices, when a tour has at most 0.9 x the incremental plan's turns: the nearest tours of 3 labellings cut
# after the sweep that covers 30, 40, ..., 90 % of the cells, the rest planned incrementally (each weighting of
# the portfolio) or by the paper's procedure (small-room seed 8: every tour 4108-4242 moves against 4105)
_SPLICE_TOURS, _SPLICE_AT, _SPLICE_GAIN = 3, (0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9), 0.9
# last, the other way round: the paper's plan cut after the target that covers 15, 20, 25 or 30 % of the
# cells, the rest by rank tours of 2 labellings, 10000 kicks each, pools walked (small-room seed 25, where
# the incremental plan does more moves than the paper's and every rank tour or splice more too: 746 turns,
# 4093 moves against 1067 / 4095)
_PAPER_FIRST_AT, _PAPER_FIRST_LABELLINGS, _PAPER_FIRST_ITERS = (0.15, 0.2, 0.25, 0.3), 2, 10_000
# big maps (local cost matrix): the two extreme minimum cuts up to 50k cells, above it only the source-side
# one (the other was within 0.5 % of T on the 25k-200k office and furnished plans and arena2, and each costs
# about as much as the incremental plan at 200k; on the 313-cell room grid seed 2 only the sink side wins);
# no kicks (on the local matrix they gained -1.5..+1.3 % of T at 2-3x the time)
_LOCAL_VARIANTS, _LOCAL_ONE_ABOVE = 2, 50_000
# the counted work [us] of one local rank tour (labelling, local matrix, guided order, walk) per reachable cell,
# which the big maps' budget counts before their passes (:func:`local_work`; uncounted before session 17): process
# time of the one tour above 50k cells 0.34-0.50 s on the 50k office, 0.71-0.96 s on the 101k and 1.37-1.95 s on the
# 203k (6.7-10 us per cell, load 5-8, with and without LP lanes; benchmarks/README.md "Session 17: LP lanes on the
# big offices")
_US_LOCAL_CELL = 8.0
# the planning budget (the 1 s + 1 s per 10k cells, i.e. 1 s + 100 us per cell) counts the work of the
# whole plan, without reading the clock (so plans stay reproducible): the incremental plans of the portfolio
# (portfolio.US_PLAN_CELL), the first labellings (their cost matrices, kicks and walks), and before each later
# search (near misses, splices, more labellings, paper first) its estimate; a later search is skipped when it
# would take the total past the budget (metrics["budget_skips"]). Units: us of CPU time on this 2-core machine
# (about its quiet wall time), from cProfile / process_time on the benchmark's small maps and held-out maps:
# a kick 8 us + 0.15 us per rank (0.12-0.19 on 136-325 ranks, 12 us a kick on 35), a walk 2.5 us per cell
# (1.2-2.6), a field of the cost matrix 0.1 us per cell (0.08-0.10). Session 11 counted only the later searches,
# in units measured under load, against the same budget, so the fixed work came on top of it (room grid seed
# 16: 5.1 s at load 4, 1.6 s of CPU)
_US_KICK, _US_KICK_RANK, _US_WALK_CELL, _US_FIELD_CELL = 8.0, 0.15, 2.5, 0.1
# the first labellings past the budget are skipped too, except the two extreme minimum cuts (rank_variant 0, 1)
_RANK_ALWAYS = 2
# with lane axes forced by the LP bound's optimum (``lanes``, :mod:`.lp_axes`): the two extreme cuts forced come
# first (always run: the LP was admitted for them), _LP_ITERS kicks each, then the two plain extreme cuts, each only
# where its estimated work fits in the budget (their matrices are not made otherwise), no tie-broken ones. Measured
# (benchmarks/README.md, "Session 15: LP lanes in the planner"; T / greedy's T over 21 maps, mean on / off): 1000
# kicks 0.9870, 2000 0.9855, 3000 0.9845, the planning time on / off (median) 1.12 / 1.21 / 1.35; the tie-broken
# plain labellings only ran on maps where they changed nothing (room grid, corridor trees: +0.3 s there)
_LP_VARIANTS, _LP_PLAIN, _LP_ITERS = 2, 2, 2000


def local_work(n_reach: int, tours: int) -> float:
    """The counted work [us] of ``tours`` local rank tours (:meth:`TourSearch.run_local`) on ``n_reach`` cells.

    Examples
    --------
    >>> from biasedmin.coverage.rank_tour import local_work
    >>> local_work(50_000, 2) > local_work(50_000, 1) > 0
    True
    """
    return float(tours) * n_reach * _US_LOCAL_CELL


def rank_variant(i: int) -> tuple[int, int, str]:
    """(noise, seed, side) of the i-th labelling: the two extreme minimum cuts, then tie-broken ones.

    Examples
    --------
    >>> from biasedmin.coverage.rank_tour import rank_variant
    >>> rank_variant(0), rank_variant(3)
    ((0, 0, 'source'), (8, 2, 'source'))
    """
    return (0, 0, "source") if i == 0 else (0, 0, "sink") if i == 1 else (8, i - 1, "source" if i % 2 else "sink")


def cut_points(path: np.ndarray, ends: np.ndarray, fractions: Sequence[float], n: int) -> list[int]:
    """Where to cut ``path`` for splices: of the candidate cuts ``path[:ends[j]]``, the first j by which each
    fraction of the ``n`` cells is covered (sorted, without repeats).

    Examples
    --------
    >>> import numpy as np
    >>> from biasedmin.coverage.rank_tour import cut_points
    >>> cut_points(np.array([0, 1, 2, 3]), np.array([1, 2, 3, 4]), [0.5], 4)
    [1]
    """
    first = np.sort(np.unique(path, return_index=True)[1])
    counts = np.searchsorted(first, ends)  # distinct cells in path[:ends[j]]
    return sorted({int(np.searchsorted(counts, f * n)) for f in fractions})


class PlainAhead:
    """The plain labellings' matrices and rank orders that :meth:`TourSearch.run` takes whatever the LP lanes turn
    out to be, made ahead, one piece at a time (:meth:`step`), where a core would otherwise be idle: the small
    maps' LP lanes solve in a child process, and the parent makes these pieces while it waits for the LP
    (:meth:`.planner.CoveragePlanner._lp_lanes`). With lanes the search runs the first ``_LP_PLAIN`` plain
    labellings after the forced ones (where they fit in the budget), without lanes the same ones first; their
    matrices (:func:`._tour_kernels.shared_matrices`) and orders (:func:`._tour_kernels.plan_tour`, ``_RANK_ITERS``
    kicks) do not depend on the lanes, so those made ahead are the ones the search would make: the same tours, the
    same counted work (counted by the search, never here). What is not made ahead the search makes itself.

    Examples
    --------
    >>> import numpy as np
    >>> from biasedmin.coverage.rank_tour import PlainAhead
    >>> ahead = PlainAhead(np.ones((4, 6), bool), 0, 4, (1, 2))
    >>> pieces = []
    >>> while (piece := ahead.step()) is not None:
    ...     pieces.append(piece[0])
    >>> pieces, sorted(ahead.orders) == sorted(ahead.pres) == [(0, 0, "sink"), (0, 0, "source")]
    (['pres', 'order', 'order'], True)
    """

    def __init__(self, reach2: np.ndarray, s_flat: int, n_variants: int, turn: tuple[int, int]) -> None:
        self.reach2, self.s_flat, self.turn_cost = reach2, s_flat, RT.turns_of(turn)
        self.variants = [rank_variant(i) for i in range(min(n_variants, _LP_PLAIN))]
        self.n_forced = min(n_variants, _LP_VARIANTS)
        self.pres: dict[tuple, tuple] = {}  # variant -> its shared_matrices entry
        self.orders: dict[tuple, RankOrder] = {}  # variant -> plan_tour's order with _RANK_ITERS kicks
        self._r0: int | None = None  # the fewest ranks of any labelling (the plain minimum cut's)

    def step(self, spent: float | None = None) -> tuple | None:
        """Make the next piece (first the matrices of all the variants together, sharing their fields, then one
        order per call); the piece, ``("pres", {variant: matrices})`` or
        ``("order", variant, order)``, or None where all are made, or where with the work counted before the
        search, ``spent``, the search will run no plain labelling after the forced ones (:meth:`fits`)."""
        if spent is not None and not self.fits(spent):
            return None
        if self.variants and not self.pres:
            pre = RT.shared_matrices(self.reach2, self.s_flat, self.turn_cost, self.variants)
            self.pres = dict(zip(self.variants, pre, strict=True))
            return ("pres", self.pres)
        for v in self.variants:
            if v not in self.orders:
                self.orders[v] = RT.plan_tour(self.reach2, self.s_flat, self.turn_cost, v, _RANK_ITERS,
                                              pre=self.pres[v])
                return ("order", v, self.orders[v])
        return None

    def fits(self, spent: float) -> bool:
        """Whether, the work counted before the search being ``spent``, a plain labelling may still fit in the budget
        after the forced ones (with lanes, :meth:`TourSearch._lp_matrices`): a lower bound on what the search counts
        by then, the forced labellings having no fewer ranks than the plain minimum cut's ``r0`` (their fields, 2
        ``r0`` distinct entries at least, their kicks and walks) and the plain one estimated at ``r0`` ranks. False:
        none will run, so none is made ahead."""
        if self._r0 is None:
            self._r0 = int(RT.rank_labels(self.reach2)[1])
        r, n = self._r0, int(self.reach2.sum())
        forced = 2 * r * n * _US_FIELD_CELL + self.n_forced * (_kick_work(_LP_ITERS, r) + n * _US_WALK_CELL)
        plain = 2 * r * n * _US_FIELD_CELL + _kick_work(_RANK_ITERS, r) + n * _US_WALK_CELL
        return spent + forced + plain <= US_BUDGET + US_PER_CELL * n


class TourSearch:
    """The search for the rank tour (``n_variants`` labellings) of least estimated time T (``objective``), kept
    only if its T is below ``bar`` (the least T of the plans already made: the incremental plan's and the
    paper's procedure's).

    ``inc_turns``: the turns of the incremental plan (None: none was made); tours with fewer turns are worth
    more search. When none is kept, near misses (T within 5 % of ``bar``) get more search, and tours are
    spliced (``splice``: the pair ``(finish, weightings)``): cut after a sweep, the rest planned by
    ``finish(prefix, w)`` from the prefix's end, the prefix covered: the incremental planner with each weighting
    of ``weightings``, or the paper's procedure (``w`` None). A rank tour spends few turns but more moves in
    its transits, the other two the other way round; a splice can beat both. Last, the other way round: the
    paper's plan (``paper_plan``: flat path and targets) cut after a target, the rest by a rank tour. ``turn``
    prices the heading changes of the transits' field:
    ``(quarter, half)`` in moves (:func:`.sweeps.transit_turns`), or a float ``move_cost`` (any heading change
    ``round(1 / move_cost)`` moves, the flat pricing). ``spent``: the counted work [us] of the plans made before
    (the portfolio's), which the planning budget counts with the searches'. :meth:`run` returns the tour kept
    (a :class:`.tour_plan.Tour`; None if none) and the orders searched. ``runners``: how many of the best distinct
    tours walked, whatever their T, :meth:`runner_ups` hands back (0: none are kept; the search is the same).
    ``lanes``: lane axes to force (:func:`.lp_axes.lp_axes`; None: none): the two extreme cuts with them are the
    first labellings, then up to ``_LP_PLAIN`` plain ones (:meth:`labellings`); their tours have ``lanes`` set.

    Examples
    --------
    >>> import math
    >>> import numpy as np
    >>> from biasedmin.coverage.metrics import PlanTime
    >>> from biasedmin.coverage.rank_tour import TourSearch
    >>> reach = np.ones((4, 6), bool)
    >>> tour, tried = TourSearch(reach, 0, 2, 0.25, PlanTime(6, 1.0, 0.3, 0.52), math.inf, None).run()
    >>> len(tour.path) - 1, len(set(tour.path.tolist())), tried  # Hamiltonian: 24 cells, 23 moves
    (23, 24, 2)
    """

    def __init__(self, reach2: np.ndarray, s_flat: int, n_variants: int, turn: float | tuple[int, int],
                 objective: PlanTime,
                 bar: float, inc_turns: int | None,
                 splice: tuple[Callable[[np.ndarray, dict | None], tuple], Sequence[dict]] | None = None,
                 paper_plan: tuple[np.ndarray, np.ndarray] | None = None,
                 spent: float = 0.0, runners: int = 0, lanes: np.ndarray | None = None) -> None:
        self.reach2, self.s_flat, self.n_variants, self.objective = reach2, s_flat, n_variants, objective
        self.lanes = lanes
        self.ahead: PlainAhead | None = None  # the plain labellings' pieces made before run() (its argument)
        finish, weightings = splice if splice is not None else (None, ())
        self.inc_turns, self.finish, self.paper_plan = inc_turns, finish, paper_plan
        self.weightings = list(weightings)
        self.spent = float(spent)  # counted work [us] of the planning so far (see _US_KICK)
        if isinstance(turn, tuple):
            self.turn_cost = RT.turns_of(turn)
        else:  # the flat pricing of a move_cost
            t = int(min(1000, max(1, round(1.0 / turn)))) if turn > 0 else 1000
            self.turn_cost = (t, t)
        self.bar = bar  # the time a tour must beat
        self.best, self.best_key, self.tried, self.skipped, self.budget_skips = None, (bar, -1), 0, 0, 0
        self.near: list = []
        self.walked: list = []
        self.n_runners = int(runners)
        self.runners: list = []  # (key, path, tour) of the best n_runners distinct tours so far, least T first

    def keep(self, path: np.ndarray, plan: Tour) -> float:
        """Keep ``plan`` (whose path is ``path``) if it is the best so far; return how far its T misses the bar
        (< 1: it passes)."""
        key = self.objective.key(path)
        if self.objective.less(key, self.best_key):
            self.best_key, self.best = key, plan
        if self.n_runners > 0:
            self._runner(key, path, plan)
        return key[0] / self.bar if math.isfinite(self.bar) and self.bar > 0 else 0.0

    def _runner(self, key: tuple, path: np.ndarray, plan: Tour) -> None:
        """Keep ``plan`` among the runner-ups if it is one of the ``n_runners`` best distinct paths so far (without
        its order's big arrays: they are not needed to walk the passes)."""
        obj = self.objective
        if len(self.runners) >= self.n_runners and not obj.less(key, self.runners[-1][0]):
            return
        if any(not obj.less(key, k) and not obj.less(k, key) and np.array_equal(path, p) for k, p, _ in self.runners):
            return  # the same walk again (a pool repeats orders)
        lean = replace(plan, order=replace(plan.order, C=None, sp=None, pool=None))
        self.runners.append((key, path, lean))
        # stable: of equal keys the one found first stays first (as ``best``)
        self.runners.sort(key=functools.cmp_to_key(lambda a, b: -1 if obj.less(a[0], b[0]) else
                                                   1 if obj.less(b[0], a[0]) else 0))
        del self.runners[self.n_runners:]

    def runner_ups(self) -> list[Tour]:
        """The best ``runners`` distinct tours walked (plain, spliced or paper-first), least T first (revisits
        breaking ties), whatever their T against the bar: where :meth:`run` keeps a tour it is the first.

        Examples
        --------
        >>> import math
        >>> import numpy as np
        >>> from biasedmin.coverage.metrics import PlanTime
        >>> from biasedmin.coverage.rank_tour import TourSearch
        >>> search = TourSearch(np.ones((4, 6), bool), 0, 2, 0.25, PlanTime(6, 1.0, 0.3, 0.52), math.inf, None,
        ...                     runners=3)
        >>> tour, _ = search.run()
        >>> tours = search.runner_ups()
        >>> tours[0].path.tolist() == tour.path.tolist(), len(tours) <= 3
        (True, True)
        """
        return [t for _, _, t in self.runners]

    def hopeless(self, prefix: np.ndarray) -> bool:
        """A plan starting with ``prefix`` cannot beat the best so far: the prefix's own T plus one move per
        cell it leaves uncovered (a lower bound on any completion) is no less (the cheap bound that saves a
        whole plan of the rest)."""
        n_left = int(self.reach2.sum()) - np.unique(prefix).size
        obj = self.objective
        bound = obj.time(prefix) + n_left * obj.resolution / obj.speed
        best = self.best_key[0]
        return math.isfinite(best) and bound >= best - 1e-9 * (1.0 + abs(best))

    def consider(self, plan: RankOrder, tour: np.ndarray, ori: np.ndarray, source: int, local: bool = False
                 ) -> float:
        """Walk the order ``tour`` / ``ori`` of labelling ``source`` (``local``: ordered on the local cost
        matrix), keep it if it is the best."""
        order = replace(plan, tour=tour.copy(), ori=ori.copy())
        path, targets, stops = RT.walk(self.reach2, self.s_flat, order, self.turn_cost)
        labs = self.labellings()
        forced = source < len(labs) and len(labs[source]) > 3
        walked = Tour(order, path, targets, self.turn_cost, turns=turns_moves(path)[0], local=local, lanes=forced)
        miss = self.keep(path, walked)
        self.walked.append((miss, len(self.walked), source, walked, stops))
        return miss

    def deep(self) -> None:
        """The nearest miss searched on, every order of its pool walked."""
        _, i, plan = min(self.near, key=lambda x: x[:2])
        plan = RT.reorder(plan, _RANK_DEEP, _RANK_POOL, seed=1000 + i)
        self.tried += 1
        for tour, ori in zip(*plan.pool, strict=True):
            self.consider(plan, tour, ori, i)

    def splices(self) -> None:
        """The nearest tours cut after a sweep, the rest by the incremental planner or the paper's."""
        n = int(self.reach2.sum())
        nearest = {}  # the nearest tour of each labelling
        for w in sorted(self.walked, key=lambda x: x[:2]):
            nearest.setdefault(w[2], w)
        for _, _, _, walked, stops in sorted(nearest.values(), key=lambda x: x[:2])[:_SPLICE_TOURS]:
            path = walked.path
            for j in cut_points(path, stops, _SPLICE_AT, n):
                if j >= stops.size - 1:
                    continue
                cut = int(stops[j])
                if self.hopeless(path[:cut]):
                    self.skipped += 1
                    continue
                for w in [*self.weightings, None]:
                    rest = self.finish(path[:cut], w)
                    full = np.concatenate([path[:cut], rest.path[1:]])
                    splice = Splice("paper" if w is None else "incremental", cut, j + 1, w, rest)
                    self.keep(full, replace(walked, path=full, splice=splice, turns=None,
                                            targets=np.concatenate([walked.targets[: j + 1], rest.targets])))

    def paper_first(self) -> None:
        """The paper's plan cut after a target, the rest by rank tours of the cells left."""
        path_p, targets_p = self.paper_plan
        reach2 = self.reach2
        n = int(reach2.sum())
        first_at = np.full(reach2.size, -1, dtype=np.int64)
        cells, idx = np.unique(path_p, return_index=True)
        first_at[cells] = idx
        ends = first_at[targets_p] + 1  # a target is first entered when it is reached
        for j in cut_points(path_p, ends, _PAPER_FIRST_AT, n):
            if j >= ends.size - 1:
                continue
            cut = int(ends[j])
            if self.hopeless(path_p[:cut]):
                self.skipped += 1
                continue
            done = np.zeros(reach2.size, dtype=bool)
            done[path_p[:cut]] = True
            end = int(path_p[cut - 1])
            for i in range(_PAPER_FIRST_LABELLINGS):
                plan = RT.plan_tour(reach2, end, self.turn_cost, rank_variant(i), _PAPER_FIRST_ITERS, _RANK_POOL,
                                    todo=reach2 & ~done.reshape(reach2.shape))
                self.tried += 1
                for tour, ori in zip(*plan.pool, strict=True):
                    order = replace(plan, tour=tour.copy(), ori=ori.copy())
                    rest, rest_t, _ = RT.walk(reach2, end, order, self.turn_cost, covered0=done)
                    full = np.concatenate([path_p[:cut], rest[1:]])
                    self.keep(full, Tour(order, full, np.concatenate([targets_p[: j + 1], rest_t]), self.turn_cost,
                                         splice=Splice("paper first", cut, j + 1)))

    def extra(self, i: int, shift: int = 0) -> Callable[[], None]:
        """One more labelling, ``i`` (plain), its pool walked (as labelling ``i + shift`` of the search)."""
        def search() -> None:
            plan = RT.plan_tour(self.reach2, self.s_flat, self.turn_cost, rank_variant(i), _RANK_ITERS_EXTRA,
                                _RANK_POOL)
            self.tried += 1
            for tour, ori in zip(*plan.pool, strict=True):
                self.consider(plan, tour, ori, i + shift)
        return search

    def labellings(self) -> list[tuple]:
        """The first labellings :meth:`run` tries, in order: ``rank_variant(i)`` (noise, seed, side) for the
        ``n_variants`` plain ones; with ``lanes``, first the two extreme cuts with ``lanes`` as a fourth entry
        (the ``force`` of :func:`._tour_kernels.rank_labels`), then at most ``_LP_PLAIN`` plain ones.

        Examples
        --------
        >>> import math
        >>> import numpy as np
        >>> from biasedmin.coverage.metrics import PlanTime
        >>> from biasedmin.coverage.rank_tour import TourSearch
        >>> lanes = np.ones((3, 4), np.int8)
        >>> search = TourSearch(np.ones((3, 4), bool), 0, 4, 0.25, PlanTime(4, 1.0, 0.3, 0.52), math.inf, None,
        ...                     lanes=lanes)
        >>> [(v[2], len(v) > 3) for v in search.labellings()][:3]
        [('source', True), ('sink', True), ('source', False)]
        """
        plain = [rank_variant(i) for i in range(self.n_variants)]
        if self.lanes is None or self.n_variants == 0:
            return plain
        forced = [(*rank_variant(i), self.lanes) for i in range(min(_LP_VARIANTS, self.n_variants))]
        return forced + plain[:_LP_PLAIN]

    def run_local(self, guide: np.ndarray, local: int) -> tuple[Tour | None, int]:
        """Big maps: rank tours on a local cost matrix (``local`` successors per rank), each order started
        from the coverage path ``guide`` (the incremental plan), the labellings with ``lanes`` forced where
        given; the tour kept (None if none) and the number of rank orders searched."""
        if self.hopeless(np.array([self.s_flat], dtype=np.int64)):
            self.skipped += 1
            return None, 0
        for i in range(min(self.n_variants, _LOCAL_VARIANTS if self.reach2.sum() <= _LOCAL_ONE_ABOVE else 1)):
            plan = RT.plan_tour(self.reach2, self.s_flat, self.turn_cost, rank_variant(i), 0, 1, local=local,
                                guide=guide, force=self.lanes)
            self.tried += 1
            self.consider(plan, plan.tour, plan.ori, i, local=True)
        return self._result()

    def _result(self) -> tuple[Tour | None, int]:
        best = self.best
        if best is not None:  # the cost matrices and the pool are the big arrays: not kept with the tour
            best = replace(best, order=replace(best.order, C=None, sp=None, pool=None))
        return best, self.tried

    def run(self, ahead: PlainAhead | None = None) -> tuple[Tour | None, int]:
        """The tour kept (None if none) and the number of rank orders searched. ``ahead``: the plain labellings'
        matrices and orders made beforehand (:class:`PlainAhead`; None: none), taken instead of making them again
        (the same ones, so the same search)."""
        self.ahead = ahead
        inc = self.inc_turns
        if self.hopeless(np.array([self.s_flat], dtype=np.int64)):  # even a walk without turns cannot win
            self.skipped += 1
            return None, 0
        labs = self.labellings()
        n = int(self.reach2.sum())
        budget = US_BUDGET + US_PER_CELL * n
        if self.lanes is None:
            pre = self._shared(labs)
            # the shared matrices: one field per distinct entry, 33-52 % of all labellings' entries (measured)
            self.spent += 0.4 * sum(2 * p[2].size for p in pre) * n * _US_FIELD_CELL
        else:
            pre = self._lp_matrices(labs, n, budget)
        for i, variant in enumerate(labs):
            if pre[i] is None:  # a plain labelling after the forced ones past the budget: no matrix made
                self.budget_skips += 1
                continue
            iters = _LP_ITERS if len(variant) > 3 else _RANK_ITERS
            work = _kick_work(iters, pre[i][2].size) + n * _US_WALK_CELL
            if i >= _RANK_ALWAYS and self.spent + work > budget:  # a tie-broken labelling past the budget
                self.budget_skips += 1
                continue
            self.spent += work
            # a plain labelling (three entries; a forced one carries its lanes) may have been ordered ahead
            plan = None
            if self.ahead is not None and len(variant) == 3:
                plan = self.ahead.orders.get(variant)
            if plan is None:
                plan = RT.plan_tour(self.reach2, self.s_flat, self.turn_cost, variant[:3], iters, pre=pre[i])
            self.tried += 1
            miss = self.consider(plan, plan.tour, plan.ori, i)
            # a near miss that saves turns: a tour with no fewer turns than the incremental plan can only win on
            # moves, which rank tours spend (the corridor trees, where the incremental plan is turn-optimal)
            if miss <= _RANK_NEAR and (inc is None or self.walked[-1][3].turns < inc):
                self.near.append((miss, i, plan))
        # more work only where it can pay: more search for near misses (elsewhere rank tours lose by far, as on
        # the corridor trees), splices where a tour saves turns that the other planners can pay moves for
        steps = [(self.deep, self.work("deep"))] if self.near else []
        few_turns = inc is not None and any(w[3].turns <= _SPLICE_GAIN * inc for w in self.walked)
        if self.finish is not None and few_turns:
            steps.append((self.splices, self.work("splices")))
        if self.near:
            steps += [(self.extra(i, len(labs) - self.n_variants), self.work("extra"))
                      for i in range(self.n_variants, self.n_variants + _RANK_EXTRA)]
        if self.paper_plan is not None and few_turns:
            steps.append((self.paper_first, self.work("paper_first")))
        left = budget - self.spent
        for step, cost in steps:
            if self.best is not None:
                break
            if cost > left:  # over the planning budget: not run
                self.budget_skips += 1
                continue
            left -= cost
            step()
        return self._result()

    def _lp_matrices(self, labs: list[tuple], n: int, budget: float) -> list[tuple | None]:
        """With ``lanes``: the forced labellings' matrices (shared), then the plain ones' (shared among them) for
        those whose estimated work still fits in ``budget`` after the forced ones' (each as if it had the forced
        ones' ranks, no fewer than its own, its fields unshared), None for the rest; their fields counted."""
        n_f = sum(len(v) > 3 for v in labs)
        pre = RT.shared_matrices(self.reach2, self.s_flat, self.turn_cost, labs[:n_f])
        self.spent += _entries(pre).size * n * _US_FIELD_CELL  # one field per distinct entry
        ranks = max(p[2].size for p in pre)
        total = self.spent + sum(_kick_work(_LP_ITERS, p[2].size) + n * _US_WALK_CELL for p in pre)
        take = 0
        for _ in labs[n_f:]:
            est = 2 * ranks * n * _US_FIELD_CELL + _kick_work(_RANK_ITERS, ranks) + n * _US_WALK_CELL
            if total + est > budget:
                break
            total += est
            take += 1
        if take:
            plain = self._shared(labs[n_f : n_f + take])
            self.spent += 0.4 * sum(2 * p[2].size for p in plain) * n * _US_FIELD_CELL  # as without lanes
            pre += plain
        return pre + [None] * (len(labs) - len(pre))

    def _shared(self, variants: list[tuple]) -> list[tuple]:
        """:func:`._tour_kernels.shared_matrices` of the plain ``variants``, those made ahead (``ahead``) taken
        from there: a labelling's matrix is the same whichever others share its fields."""
        have = self.ahead.pres if self.ahead is not None else {}
        rest = [v for v in variants if v not in have]
        made = dict(zip(rest, RT.shared_matrices(self.reach2, self.s_flat, self.turn_cost, rest), strict=True)) \
            if rest else {}
        return [have[v] if v in have else made[v] for v in variants]

    def work(self, step: str) -> float:
        """The estimated work [us] of one of :meth:`run`'s later searches (see ``_US_KICK``)."""
        n = int(self.reach2.sum())
        ranks = max((w[3].ranks for w in self.walked), default=0)
        walks = _RANK_POOL * n * _US_WALK_CELL
        if step == "deep":
            return _kick_work(_RANK_DEEP, ranks) + walks
        if step == "splices":  # a plan of the cells after each cut, per weighting and the paper's procedure
            rest = sum(1.0 - f for f in _SPLICE_AT)
            return _SPLICE_TOURS * rest * (len(self.weightings) + 1) * n * US_PLAN_CELL
        if step == "extra":
            return 2 * ranks * n * _US_FIELD_CELL + _kick_work(_RANK_ITERS_EXTRA, ranks) + walks
        # paper first: per cut and labelling a matrix of the ranks after the cut, an ordering and its pool walked
        total = 0.0
        for f in _PAPER_FIRST_AT:
            r_f = int(round(ranks * (1.0 - f)))
            total += 2 * r_f * n * _US_FIELD_CELL + _kick_work(_PAPER_FIRST_ITERS, r_f) + walks
        return _PAPER_FIRST_LABELLINGS * total


def _entries(pres: list[tuple]) -> np.ndarray:
    """The distinct rank entry states of labellings' matrices (``shared_matrices``'s ``pre`` entries)."""
    parts = [RT._rank_ends(p[0], p[1], p[2])[0] for p in pres if p[2].size]
    return np.unique(np.concatenate(parts)) if parts else np.zeros(0, np.int64)


def _kick_work(iters: int, ranks: int) -> float:
    """The counted work [us] of ordering ``ranks`` ranks with ``iters`` kicks (at most KICKS_PER_RANK per rank)."""
    return min(iters, RT.KICKS_PER_RANK * ranks) * (_US_KICK + _US_KICK_RANK * ranks)
