"""Shortcuts: a finished coverage plan's redundant stretches dropped.

A stretch ``path[i..j]`` whose every cell is visited somewhere outside ``i..j`` is not needed for coverage. It
is replaced by the shortest turn-priced transit from the state before it (``path[i-1]``, heading as the path
arrived there) to the state after it (``path[j+1]``, heading as the path leaves it) in the rank tours'
(cell, heading) graph (:func:`._tour_kernels._field` / :func:`._tour_kernels._follow`: a move 1, a quarter or
half turn by its angle, :func:`.sweeps.transit_turns`), and the splice is kept where T falls, computed exactly
from the window around it (the moves removed and added, the rotation inside and at the two junctions), or where
T stays and moves fall. The visit counts are updated, so a cell whose other visit a splice removed is needed
from then on; a redundant tail is cut. Every cell keeps a visit and every move is a unit move between reachable
cells, so the plan stays complete and legal by construction; the caller keeps it only where its T is less.

The candidates are the maximal runs of positions whose cells are visited twice or more, and their sub-runs
between the run's ends, turns and the positions beside turns (every cell of the stretch visited outside it too),
longest first. A pass walks the path from its end, makes at most one splice per run and goes on before it;
passes repeat until one makes none or the counted work reaches the allowance.

What it gains (benchmarks/README.md, "Session 14: shortcuts"): U-turns through a row that a later transit walks
(the lanes then turn one row earlier, two moves saved each) and lane ends a later transit passes. The revisit
runs on the open maps are mostly transits across lanes that an earlier sweep crossed at right angles, and
those cells are lane interiors, which no splice can drop, so the gains are small (T 0.04-0.7 %).

Examples
--------
>>> import numpy as np
>>> from biasedmin.coverage.metrics import PlanTime
>>> from biasedmin.coverage.shortcut import shortcut_path
>>> reach = np.ones((3, 4), bool)
>>> path = np.array([0, 1, 2, 3, 7, 11, 10, 9, 8, 4, 5, 6, 7])  # ends on (1, 3) again: a redundant tail
>>> out, info = shortcut_path(reach, path, (3, 6), PlanTime(4, 0.3, 0.3, 0.52))
>>> out.tolist(), info.splices
([0, 1, 2, 3, 7, 11, 10, 9, 8, 4, 5, 6], 1)
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from . import _shortcut_kernels as SK
from . import _tour_kernels as RT
from .metrics import PlanTime
from .tour_plan import PassInfo

__all__ = ["shortcut_path", "ShortcutInfo", "allowance", "MAX_TRIES", "MAX_PASSES"]

# searches per run and pass (longest stretch first) and passes at most: on arena, arena2, turtlebot3, the 24k hall
# and the 25k office the passes end by themselves after 2 (the second makes no splice); every sub-run of every run
# of up to 40 positions tried, up to 1000 per run (the prototype), found the same T on arena, the hall and the office
MAX_TRIES, MAX_PASSES = 16, 32
# a stretch that does not pay alone is tried with the walk after it reversed up to each of the next FLIP_K turns;
# with no allowance 8 gave 0.8036 -> 0.8033 x greedy's T on the 25k office and 0.7143 -> 0.7140 on arena2 for 1.6x
# the time, 32 searches per run instead of 16 nothing
FLIP_K = 4
# counted work [us]: a state pushed by a transit's search, a path position scanned; 1.9-3.7x the process time
# on arena, arena2, turtlebot3, the 24k hall and the 25k office (11-550 ms with no allowance) at load 4, 1.2-1.6x
# on the 195k hall and the 203k office (4.6-4.8 s counted, their whole allowance; a push costs more on big maps)
_US_PUSH, _US_POS = 0.05, 0.025
# the pass may take this share of what the planning budget leaves after the plans and the reorder pass, and at
# least this share of the budget (it is cheap: 2-40 ms on 2k-25k cells)
_BUDGET_SHARE, _BUDGET_FLOOR = 0.5, 0.05


def allowance(n_reach: int, spent: float = 0.0) -> float:
    """The counted work [us] the pass may take on a map of ``n_reach`` cells, ``spent`` counted already: half
    of what is left of the planning budget (1 s + 100 us per cell), at least 5 % of the budget.

    Examples
    --------
    >>> from biasedmin.coverage.shortcut import allowance
    >>> allowance(10_000), allowance(10_000, spent=2e6)
    (1000000.0, 100000.0)
    """
    from .sweeps import budget_share

    return budget_share(n_reach, spent, _BUDGET_SHARE, _BUDGET_FLOOR)


@dataclass
class ShortcutInfo(PassInfo):
    """What :func:`shortcut_path` did: a :class:`.tour_plan.PassInfo` (T before and after, counted work)
    with the attributes below.

    Attributes
    ----------
    splices : int
        Stretches replaced (0 where the path is returned as given).
    passes : int
        Passes over the path made.

    Examples
    --------
    >>> from biasedmin.coverage.shortcut import ShortcutInfo
    >>> ShortcutInfo(before=10.0, after=10.0).splices
    0
    """

    splices: int = 0
    passes: int = 0


def shortcut_path(reach2: np.ndarray, path_f: np.ndarray, turn: tuple[int, int], objective: PlanTime,
                  allowance: float = math.inf, passes: int = MAX_PASSES, flips: int = FLIP_K,
                  field_to: Callable[[int], np.ndarray] | None = None) -> tuple[np.ndarray, ShortcutInfo]:
    """``path_f`` with its redundant stretches replaced by shorter transits where that cuts its T.

    Parameters
    ----------
    reach2 : numpy.ndarray of bool
        Reachable cells (the transits may use any of them).
    path_f : numpy.ndarray of int
        A complete coverage path (flat cells, unit moves).
    turn : (int, int)
        Quarter and half turn costs of the transits in moves (:func:`.sweeps.transit_turns`).
    objective : PlanTime
        T of a path (its figures price the splices); the result's key is never worse than ``path_f``'s.
    allowance : float
        Counted work [us] the passes may take (see :func:`allowance`).
    passes : int
        At most this many passes.
    flips : int
        Once plain splices stop paying, each redundant stretch is also tried with the walk after it reversed up to
        each of its next ``flips`` turns (the lane after a dropped lane walked the other way); 0: plain only.
    field_to : callable, optional
        ``field_to(state)``: the transit field to ``state`` (``field="global"`` passes full BMC solves on the
        same state graph); the splices found are then walked again on those fields, which give the same path.

    Returns
    -------
    path, info : numpy.ndarray, ShortcutInfo
        The path and what the passes did.

    Examples
    --------
    >>> import numpy as np
    >>> from biasedmin.coverage.metrics import PlanTime
    >>> from biasedmin.coverage.shortcut import shortcut_path
    >>> reach = np.ones((3, 3), bool)
    >>> path = np.array([0, 1, 2, 5, 4, 3, 6, 7, 8])  # a boustrophedon: nothing is redundant
    >>> out, info = shortcut_path(reach, path, (3, 6), PlanTime(3, 0.3, 0.3, 0.52))
    >>> out.tolist() == path.tolist(), info.splices
    (True, 0)
    """
    src = np.asarray(path_f, dtype=np.int64)
    flat = np.ascontiguousarray(np.asarray(reach2, dtype=bool).reshape(-1))
    cols = int(reach2.shape[1])
    tq, th = RT.turns_of(turn)
    tr = (tq, th)  # a tuple, as the rank tours pass it: the same compiled _field and _follow
    price = np.array([objective.resolution / objective.speed, (math.pi / 2) / objective.turn_rate,
                      math.pi / objective.turn_rate])
    key0 = objective.key(src)
    info = ShortcutInfo(before=key0[0], after=key0[0])
    if src.size < 3:
        return src, info
    p = np.empty(2 * src.size + 64, dtype=np.int64)  # room for splices that add moves (and save turns)
    p[: src.size] = src
    n_path = int(src.size)
    cnt = np.bincount(src, minlength=flat.size).astype(np.int64)
    log = np.zeros((4 * src.size + 16, 8), dtype=np.int64)
    n_log = 0
    # plain splices until a pass makes none, then passes that also reverse (FLIP_K), while the allowance lasts
    flip = 0
    for _ in range(int(passes)):
        n_path, made, n_log, w = SK.shortcut_pass(flat, cols, p, n_path, cnt, tr, price, (MAX_TRIES, flip),
                                                  float(allowance - info.work), (_US_PUSH, _US_POS), log, n_log)
        info.work += float(w)
        info.passes += 1
        info.splices += int(made)
        if info.work >= allowance or (made == 0 and flip == flips):
            break
        if made == 0:
            flip = flips
    out = p[:n_path].copy()
    if field_to is not None and n_log:
        again = _replay(src, log[:n_log], flat, cols, (tq, th), field_to)
        if not np.array_equal(again, out):
            raise RuntimeError("shortcuts: the full fields' transits differ from the bounded searches'")
        out = again
    key = objective.key(out)
    if not objective.less(key, key0):  # the splices' sum of exact deltas fell: never kept otherwise
        return src, replace(info, splices=0)
    info.after = key[0]
    return out, info


def _replay(path_f: np.ndarray, log: np.ndarray, flat: np.ndarray, cols: int, turn: tuple[int, int],
            field_to: Callable[[int], np.ndarray]) -> np.ndarray:
    """The splices of ``log`` made again on ``path_f``, each transit walked down ``field_to(tgt)``."""
    p = list(path_f.tolist())
    cov = np.ones(flat.size, dtype=bool)
    buf = np.empty(4 * flat.size + 4, dtype=np.int64)

    def leg(src: int, tgt: int) -> list:
        k, _ = RT._follow(flat, cols, field_to(tgt), src, turn, cov, buf)
        return buf[:k].tolist()

    for i, j, k, s1, t1, s2, t2, m in log.tolist():
        if k < 0 and m < 0:  # a tail cut
            p = p[:i]
        elif k < 0:  # a stretch dropped
            p = p[:i] + leg(s1, t1) + p[j + 2:]
        else:  # a stretch dropped and the walk after it reversed
            p = p[:i] + leg(s1, t1) + p[j + 1:k][::-1] + leg(s2, t2) + p[k + 2:]
    return np.asarray(p, dtype=np.int64)
