"""Coverage walks under an overlap cap: LP rounding (:mod:`.lp_round`) with a move priced above its time.

The planner minimises T and breaks ties by revisits; a cap on the overlap (revisit moves over the cells) is no
part of its order. The cap's Lagrangian form is: price every move ``price`` times its time, so that a revisit
costs more than it takes, and let the T-minimal machinery find the walk under that price. Here that machinery
is LP rounding: the cover LP (:func:`.lp_bound.lp_time_bound`'s program) and its integer step solved at the
priced speed ``speed / price``, the pieces merged at that price, then polished by the planner's passes
(:func:`.lp_round._polish`: reorder, shortcuts, reorder) at a move price of its own, then the cheap-turn step
(the planner's :meth:`~.planner.CoveragePlanner._cheap_turns` with ``planner.CHEAP_K``), kept only where the
TRUE key falls. Every (price, end cost, polish price) is a trial; the walk returned is the one of least true
(T, revisits) among those within the cap.

Why LP rounding: it is the only strategy that reached T below the default plan's on the TurtleBot3 map (0.2642 x
greedy's T against 0.2697, session 19) and its LP bound is the same with the cap as without (0.252: the
relaxation gives up nothing for it). Measured (benchmarks/README.md, "Session 20: turtlebot3's overlap"): the
TurtleBot3 map's default plan is 2624.68 s at 6.64 % overlap; with the integer step's HiGHS repairs of session 19
this found 2622.51 s at 4.65 % (price 2.5, end cost 5, moves priced 1.5 x in the polish) and **2615.18 s at 4.10
%** (price 2.65, its own end cost, the polish at 2.65). Since the walk ends are paired before the repairs
(:data:`.lp_round.PAIR_ENDS`, session 20) the default trials there give 2634.47 s at 4.18 % (within the cap, 0.37 %
more T than the default plan), and with the pairing off 2614.26 s at 4.94 % (price 2.65, end cost 5, polish 1.0).
The walks do not follow the price (or the repair) smoothly (2.2 gave more T and more overlap than 2.0 and 2.4):
hence a few prices, end costs and polish prices, not one.
Price 1 (LP rounding's own walk) is among them: on the MovingAI arena that walk is the answer (0.7363 x greedy's T
at 3.26 %, the planner's own plan there since LP rounding is on by default; 18 s wall at load 3).

Its cost is the LP's and the integer step's per price (one LP per price, an integer step per end cost, both
in child processes: Ctrl-C stops them) and the polishes' (in this process): on the TurtleBot3 map (7936 cells)
4.6 s of process time per LP and 56 s of children's and 26 s of this process's time in all (four prices, before
price 1 joined the defaults: one LP and its trials more), far above the planner's budget (1 s + 100 us per cell =
1.79 s); on the arena 21 s against 1.21 s. So it is a tool of its own, not a strategy of the planner.

Examples
--------
>>> import numpy as np, biasedmin as bm
>>> from biasedmin.coverage.lp_capped import capped_walk
>>> free = np.ones((4, 6), bool)
>>> w = capped_walk(bm.GridMap(free, resolution=0.3), (0, 0), max_overlap=0.1, prices=(2.0,), end_costs=(None,),
...                 polish=(1.0,))
>>> len(set(map(tuple, w.path.tolist()))), w.meets, w.overlap <= 0.1
(24, True, True)
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._sigint import guard
from .._validation import positive
from ..errors import ConvergenceError, ParameterError
from . import lp_bound as LB
from .metrics import PlanTime

__all__ = ["CappedWalk", "capped_walk", "PRICES", "END_COSTS", "POLISH"]

# the move prices of the LP and its integer step, the end costs of the integer step (None: its own), and the move
# prices of the polish (each trial's own price too). The walks do not follow the price smoothly: on the TurtleBot3
# map (README, session 20, with the HiGHS repairs before the end pairing; T [s] / moves after the polish at 1.5, the
# cap 5 % = 8332 moves) price 2.4 gave 2633.7 /
# 8371, 2.45 with end cost 5 2623.1 / 8271 (within), 2.5 with end cost 5 2622.5 / 8304 (within), 2.55 2643.5 / 8339,
# 2.65 2615.5 / 8262 (within), 2.75 2618.1 / 8350; 3 of the 23 (price, end cost) pairs tried there, in 2.0-3.5,
# met the cap at no more T than the default plan's. An end cost of 8 at price 2.5 ran its integer step for over
# 3.5 min of process time (stopped by hand): the end costs here are the two measured to end.
# Price 1 is LP rounding's own walk (polished as the planner's passes would), so the answer is never slower than
# it where that walk is within the cap: on the MovingAI arena it was the one kept, 0.7327 x greedy's T at 3.21 %
# (the priced ones there 0.7347-0.7704; before the end pairing); on the TurtleBot3 map its trials are 8.1-9.9 %
PRICES = (1.0, 2.0, 2.5, 2.65, 3.0)
END_COSTS = (None, 5.0)
POLISH = (1.0, 1.5, 2.0)


@dataclass
class CappedWalk:
    """:func:`capped_walk`'s answer.

    Attributes
    ----------
    path : numpy.ndarray of int, shape (n, 2)
        The walk, (row, col) per step: the trial of least true (T, revisits) within the cap, or where none is
        the trial of least overlap.
    t : float
        Its T [s] at the true figures (:class:`.metrics.PlanTime`).
    overlap : float
        Its revisit moves over the cells it covers (the planner's ``overlap`` for tool 1).
    meets : bool
        Whether ``overlap`` is within the cap.
    trials : list of (price, end_cost, polish_price, T, overlap)
        Every trial in turn; a failed integer step (HiGHS's node limits) as ``(price, end_cost, None, inf, inf)``.
    """

    path: np.ndarray
    t: float
    overlap: float
    meets: bool
    trials: list = field(default_factory=list)


@guard  # Ctrl-C: a clean KeyboardInterrupt, never inside numba's callbacks (the polishes' kernels)
def capped_walk(grid: Any, start: Any, max_overlap: float = 0.05, speed: float = 0.3, turn_rate: float = 0.52, *,
                prices: tuple = PRICES, end_costs: tuple = END_COSTS, polish: tuple = POLISH,
                config: Any = None) -> CappedWalk:
    """A complete 4-connected coverage walk (tool 1) from ``start`` of least T with at most ``max_overlap``
    overlap, from LP rounding at each move price in ``prices`` (module docstring).

    Parameters
    ----------
    grid : GridMap
        The map; its ``resolution`` is the cell size [m]. Moves are 4-connected.
    start : (row, col)
        The walk's first cell (free).
    max_overlap : float
        The cap on revisit moves over cells, >= 0.
    speed, turn_rate : float
        The robot's figures [m/s], [rad/s]: T is priced with them.
    prices : tuple of float
        Move prices (each > 0; 1 is LP rounding's own walk) of the LP and its integer step: one LP each.
    end_costs : tuple of (float or None)
        The integer step's end costs (:func:`.lp_round.integer_cover`; None: its own): an integer step each.
    polish : tuple of float
        Move prices (each > 0) of the polish, besides the trial's own price: a polish each.
    config : CoverageConfig, optional
        The polish's transit turns (``turn_pricing``); None: the default's.

    Returns
    -------
    CappedWalk

    Raises
    ------
    biasedmin.DestinationError
        The start is outside the map or blocked.
    biasedmin.ParameterError
        Not a 2-D GridMap; a bad cap, speed, turn rate, price, end cost or config.
    """
    from .config import CoverageConfig

    if max_overlap is None:  # lp_bound's check lets None through (its "no cap"): here a cap is the point
        raise ParameterError("max_overlap must be a finite number >= 0, got None")
    grid, st = LB._check(grid, start, 1, max_overlap)
    speed, turn_rate = positive(speed, "speed"), positive(turn_rate, "turn_rate")
    prices, polish = _prices(prices, "prices"), _prices(polish, "polish")
    end_costs = _end_costs(end_costs)
    if config is not None and not isinstance(config, CoverageConfig):
        raise ParameterError(f"config must be a CoverageConfig or None, got {type(config).__name__}")
    cfg = (config if config is not None else CoverageConfig()).replace(speed=speed, turn_rate=turn_rate)
    comp = LB._component(np.asarray(grid.free, dtype=bool), st)
    cols, n = grid.shape[1], int(comp.sum())
    true = PlanTime(cols, grid.resolution, speed, turn_rate)
    trials, best, least = [], None, None  # best: within the cap, least T; least: least overlap
    for price in prices:
        for ec, raw in _rounded(comp, st, grid.resolution, speed / price, turn_rate, end_costs, cfg):
            if raw is None:
                trials.append((price, ec, None, math.inf, math.inf))
                continue
            for pp in sorted({price, *polish}, reverse=True):
                path_f = _polished(comp, raw, true, cfg, pp)
                key = true.key(path_f)
                ovl = key[1] / n
                trials.append((price, ec, pp, key[0], ovl))
                if ovl <= max_overlap and (best is None or true.less(key, best[0])):
                    best = (key, path_f, ovl)
                if least is None or (ovl, key[0]) < (least[2], least[0][0]):
                    least = (key, path_f, ovl)
    if least is None:
        raise ConvergenceError("LP rounding found no integer cover at any price (HiGHS's node limits)")
    key, path_f, ovl = best if best is not None else least
    return CappedWalk(np.stack(np.divmod(path_f, cols), axis=1), key[0], ovl, best is not None, trials)


def _rounded(comp: np.ndarray, st: tuple, res: float, speed: float, turn_rate: float, end_costs: tuple,
             cfg: Any) -> Any:
    """(end cost, unpolished LP-rounding walk as flat cells or None where HiGHS found no cover) for each end
    cost, at ``speed`` (the priced one): the LP solved once, in a child process, for all of them."""
    from ..grid import GridMap
    from . import lp_round
    from ._lp_solve import Job

    cols = comp.shape[1]
    objective = PlanTime(cols, res, speed, turn_rate)
    with Job(lp_round.lanes_and_lp, comp, st[0] * cols + st[1], objective, float(cfg.lp_threshold)) as job:
        lp = job.result()[1]
    g = GridMap(comp, connectivity=4, resolution=res)
    for ec in end_costs:
        try:
            w = lp_round.lp_round_walk(g, st, speed, turn_rate, polish=False, end_cost=ec, lp=lp)
        except ConvergenceError:  # a solver's budget at this price: the other trials stand
            yield ec, None
            continue
        yield ec, w.path[:, 0] * cols + w.path[:, 1]


def _polished(comp: np.ndarray, raw: np.ndarray, true: PlanTime, cfg: Any, price: float) -> np.ndarray:
    """``raw`` polished by the planner's passes with moves priced ``price`` x (:func:`.lp_round._polish`), then
    the cheap-turn step (reorder and shortcuts with a quarter turn priced ``planner.CHEAP_K`` x), that step kept
    only where the true key (``true``) falls."""
    from . import lp_round, reorder, shortcut, sweeps
    from .planner import CHEAP_K

    moved = cfg.replace(speed=cfg.speed / price)
    path_f = lp_round._polish(comp, raw, PlanTime(true.cols, true.resolution, moved.speed, cfg.turn_rate), moved)
    cheap = cfg.replace(turn_rate=cfg.turn_rate / CHEAP_K)
    c_obj = PlanTime(true.cols, true.resolution, cfg.speed, cheap.turn_rate)
    turn = sweeps.transit_turns(cheap, true.resolution)
    mid, _ = reorder.reorder_pieces(comp, path_f, turn, c_obj, dense=int(comp.sum()) <= reorder.DENSE_MAX)
    out, _ = shortcut.shortcut_path(comp, mid, turn, c_obj)
    best = path_f
    for p in (mid, out):  # the true key decides, never the cheap price's
        if true.less(true.key(p), true.key(best)):
            best = np.asarray(p, dtype=np.int64)
    return best


def _prices(values: Any, name: str) -> tuple:
    """A non-empty tuple of finite prices > 0, else a ParameterError naming ``name``."""
    return _numbers(values, name, "numbers > 0", lambda v: positive(v, name))


def _end_costs(values: Any) -> tuple:
    """A non-empty tuple of end costs (None or a finite number >= 0), else a ParameterError."""
    return _numbers(values, "end_costs", "numbers >= 0 or None",
                    lambda v: None if v is None else positive(v, "end_costs", allow_zero=True))


def _numbers(values: Any, name: str, what: str, check: Any) -> tuple:
    """``values`` as a non-empty tuple (read once: an iterator read twice would come back empty), no booleans,
    each through ``check``; else a ParameterError naming ``name`` and saying ``what`` it must hold."""
    if isinstance(values, (str, bytes)) or not hasattr(values, "__iter__"):
        raise ParameterError(f"{name} must be a non-empty sequence of {what}, got {values!r}")
    values = tuple(values)
    if not values:
        raise ParameterError(f"{name} must be a non-empty sequence of {what}, got {values!r}")
    if any(isinstance(v, bool) for v in values):
        raise ParameterError(f"{name} must hold {what}, not booleans, got {values!r}")
    return tuple(check(v) for v in values)
