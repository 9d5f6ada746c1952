"""The portfolio of the incremental planner: the whole map planned with other weightings (``alt_weights``)
and with the ``home`` field's sink in other rooms (``sink_search``), the cheapest plan kept.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .incremental import KernelPlan, Workspace, home_field, leaf_sinks
from .metrics import turns_moves

__all__ = ["IncrementalPlans", "incremental_plans"]


@dataclass
class IncrementalPlans:
    """What the incremental planner kept: its ``plan`` (None where none was made: ``field="global"`` without
    room plans or portfolio), the ``home`` field and ``weights`` it was made with, and how many whole plans
    were made for the sink search (``n_sinks``) and the weightings (``n_weights``)."""

    plan: KernelPlan | None
    home: np.ndarray
    weights: dict
    n_sinks: int = 1
    n_weights: int = 1


def incremental_plans(ws: Workspace, paper_moves: int | None) -> IncrementalPlans:
    """The incremental plan kept after the portfolio of weightings and the sink search.

    ``paper_moves``: the moves of the paper's plan; the portfolio prefers plans with no more (None: no bound).

    Examples
    --------
    >>> import numpy as np, biasedmin as bm
    >>> from biasedmin.coverage import CoverageConfig
    >>> from biasedmin.coverage.incremental import Workspace
    >>> from biasedmin.coverage.portfolio import incremental_plans
    >>> g = bm.GridMap(np.ones((3, 4), bool), connectivity=4)
    >>> kept = incremental_plans(Workspace(g, g, (0, 0), "smooth", 1, 4, "incremental", CoverageConfig()), None)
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
        _weightings(ws, out, paper_moves)
    if n_extra > 0 and ws.plan_max > 0 and cfg.sink == "far" and ws.d_start is not None:
        _sinks(ws, out, n_extra)
    return out


def _key(path_f: np.ndarray, move_cost: float, paper_moves: int | None) -> tuple:
    """Plans with no more moves than the paper's first, then the fewest turns + move_cost x moves."""
    t, m = turns_moves(path_f)
    return (paper_moves is not None and m > paper_moves, t + move_cost * m)


def _weightings(ws: Workspace, out: IncrementalPlans, paper_moves: int | None) -> None:
    """The whole plan again with each alternative weighting; the cheapest plan wins."""
    weights, mc = ws.cfg.weights, float(ws.cfg.move_cost)
    best = _key(out.plan.path, mc, paper_moves)
    for alt in ws.cfg.alt_weights:
        w_alt = {**weights, **alt}
        if ws.plan_max == 0:  # the opening only shapes the room plans' rooms
            w_alt["room_width"] = weights["room_width"]
        if w_alt == weights:
            continue
        res_w = ws.run(ws.home, w_alt)
        out.n_weights += 1
        k_w = _key(res_w.path, mc, paper_moves)
        if k_w[0] < best[0] or (k_w[0] == best[0] and k_w[1] < best[1] - 1e-9):
            best, out.plan, out.weights = k_w, res_w, w_alt


def _sinks(ws: Workspace, out: IncrementalPlans, n_extra: int) -> None:
    """The building-level order: the wavefront field finishes the map at its sink, so the branch of the room
    graph holding the sink is covered last and every other one is left by the way it was entered. Rooms with
    one or two doors are candidates for the sink: the whole plan is made with the sink there; kept if it has
    no more turns and no more moves than the default sink's plan (so no metric gets worse) and the fewest
    turns + move_cost x moves of those."""
    mc = float(ws.cfg.move_cost)
    rm = ws.rooms_of(out.weights["room_width"])
    t0_, m0_ = turns_moves(out.plan.path)
    best = t0_ + mc * m0_
    for cell in leaf_sinks(rm.room_ptr, rm.room_cells, rm.sink_ptr, ws.d_start, ws.far)[:n_extra]:
        home_c = home_field(ws.cgrid, divmod(int(cell), ws.cols), ws.axis, float(ws.cfg.home_along))
        res_c = ws.run(home_c, out.weights)
        out.n_sinks += 1
        t_c, m_c = turns_moves(res_c.path)
        c = t_c + mc * m_c
        if t_c <= t0_ and m_c <= m0_ and c < best - 1e-9:
            best, out.plan, out.home = c, res_c, home_c
