"""The portfolio of the incremental planner: the whole map planned with other weightings (``alt_weights``)
and with the ``home`` field's sink in other rooms (``sink_search``), the plan of least estimated time T kept
(revisits break ties).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .incremental import KernelPlan, Workspace, home_field, leaf_sinks
from .metrics import PlanTime

__all__ = ["IncrementalPlans", "incremental_plans"]

# the counted work of the plans [us of CPU time on this 2-core machine, about its quiet wall time]: per plan
# and reachable cell (4.6-10 on the small-room plans, 2-5 on the corridor trees and walled test maps), per node of
# the exact room walks searched (0.22-0.29 on the room grids; repeats answered by the walk memo are not counted)
US_PLAN_CELL, US_WALK_NODE = 10.0, 0.25


@dataclass
class IncrementalPlans:
    """What the incremental planner kept: its ``plan`` (None where none was made: ``field="global"`` without
    room plans or portfolio), the ``home`` field and ``weights`` it was made with, and how many whole plans
    were made for the sink search (``n_sinks``) and the weightings (``n_weights``), and their counted ``work``
    [us] (``US_PLAN_CELL``; the rank tours' planning budget counts it)."""

    plan: KernelPlan | None
    home: np.ndarray
    weights: dict
    n_sinks: int = 1
    n_weights: int = 1
    work: float = 0.0


def incremental_plans(ws: Workspace, objective: PlanTime) -> IncrementalPlans:
    """The incremental plan kept after the portfolio of weightings and the sink search, by ``objective``.

    Examples
    --------
    >>> import numpy as np, biasedmin as bm
    >>> from biasedmin.coverage import CoverageConfig
    >>> from biasedmin.coverage.incremental import Workspace
    >>> from biasedmin.coverage.metrics import PlanTime
    >>> from biasedmin.coverage.portfolio import incremental_plans
    >>> g = bm.GridMap(np.ones((3, 4), bool), connectivity=4)
    >>> ws = Workspace(g, g, (0, 0), "smooth", 1, 4, "incremental", CoverageConfig())
    >>> kept = incremental_plans(ws, PlanTime(4, 1.0, 0.3, 0.52))
    >>> len(kept.plan.path) - 1, kept.n_weights
    (11, 4)
    """
    cfg = ws.cfg
    weights = cfg.weights
    out = IncrementalPlans(None, ws.home, weights)
    n_extra = int(cfg.sink_search) // max(ws.n_reach, 1) - 1
    portfolio = n_extra > 0 and ws.pol_code == 1 and len(cfg.alt_weights) > 0
    # the global field replays the plan the incremental planner chose (room plans, weighting, sink)
    if not (ws.field == "incremental" or ws.plan_max > 0 or portfolio):
        return out
    out.plan = ws.run(ws.home, weights)
    if portfolio:
        _weightings(ws, out, objective)
    if n_extra > 0 and ws.plan_max > 0 and cfg.sink == "far" and ws.d_start is not None:
        _sinks(ws, out, n_extra, objective)
    n_plans = out.n_weights + out.n_sinks - 1
    out.work = n_plans * ws.n_reach * US_PLAN_CELL + ws.walk_nodes() * US_WALK_NODE
    return out


def _weightings(ws: Workspace, out: IncrementalPlans, objective: PlanTime) -> None:
    """The whole plan again with each alternative weighting; the plan of least T wins."""
    weights = ws.cfg.weights
    best = objective.key(out.plan.path)
    for alt in ws.cfg.alt_weights:
        w_alt = {**weights, **alt}
        if ws.plan_max == 0:  # the opening only shapes the room plans' rooms
            w_alt["room_width"] = weights["room_width"]
        if w_alt == weights:
            continue
        res_w = ws.run(ws.home, w_alt)
        out.n_weights += 1
        k_w = objective.key(res_w.path)
        if objective.less(k_w, best):
            best, out.plan, out.weights = k_w, res_w, w_alt


def _sinks(ws: Workspace, out: IncrementalPlans, n_extra: int, objective: PlanTime) -> None:
    """The building-level order: the wavefront field finishes the map at its sink, so the branch of the room
    graph holding the sink is covered last and every other one is left by the way it was entered. Rooms with
    one or two doors are candidates for the sink: the whole plan is made with the sink there; the plan of least
    T is kept."""
    rm = ws.rooms_of(out.weights["room_width"])
    best = objective.key(out.plan.path)
    for cell in leaf_sinks(rm.room_ptr, rm.room_cells, rm.sink_ptr, ws.d_start, ws.far)[:n_extra]:
        home_c = home_field(ws.cgrid, divmod(int(cell), ws.cols), ws.axis, float(ws.cfg.home_along))
        res_c = ws.run(home_c, out.weights)
        out.n_sinks += 1
        k_c = objective.key(res_c.path)
        if objective.less(k_c, best):
            best, out.plan, out.home = k_c, res_c, home_c
