"""Coverage transits that follow a cost map: the kept plan's moves over covered cells, rerouted on the cost field.

A coverage plan sweeps lanes and, between them, *transits*: runs of moves over cells already covered. The
planners search those in unit steps on their own grid, so on an inflated costmap a transit hugs the walls the
inflation tells the robot to keep away from. Here, once a plan is final, every transit leg (the moves from
the last newly covered position to the next position that covers something new, with at least one covered
position in between) is replaced by a cost-optimal path between the same two positions on the cost field
(:func:`biasedmin.solve` with the leg's end as destination, its event search stopped at the leg's planned
cost, so a short leg costs what it explores; then the field's parents from the leg's start, keeping the
heading where parents tie). The lanes are untouched, so the plan still covers every cell it covered; a leg
is replaced only where the cost field's path is strictly cheaper.

The robot model is the planner's: the moves of the configuration grid (the tool's connectivity and the
grid's corner rule). A ``tool x tool`` footprint at an anchor costs the largest cell cost under it (Nav2's
``FootprintCollisionChecker::footprintCost`` takes the maximum over the footprint's cells), so a move costs
``step x (c_a + c_b) / 2`` of those footprint costs (:meth:`~biasedmin.GridMap.move_weights`).

Examples
--------
>>> import numpy as np, biasedmin as bm
>>> from biasedmin.coverage.transits import follow_costs, transit_legs
>>> costs = np.ones((3, 5)); costs[0, 1:4] = 9.0      # an expensive strip along the top row
>>> grid = bm.GridMap(np.ones((3, 5), bool), connectivity=4, costs=costs)
>>> path = [grid.state_index(c) for c in [(2, 0), (1, 0), (0, 0), (0, 1), (0, 2), (0, 3), (0, 4),
...                                        (0, 3), (0, 2), (0, 1), (0, 0), (1, 0), (1, 1)]]
>>> transit_legs(np.array(path), 1, 5).tolist()     # (first, last) position of each leg
[[6, 12]]
>>> out = follow_costs(grid, np.array(path))
>>> [grid.cell_of(int(u)) for u in out.path[6:]]
[(0, 4), (1, 4), (1, 3), (1, 2), (1, 1)]
>>> out.info.transit_cost_before, out.info.transit_cost
(30.0, 4.0)
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from ..grid import DIRECTIONS, GridMap

__all__ = ["reroute", "follow_costs", "transit_legs", "footprint_costs", "path_move_costs", "cost_grid",
           "TransitResult", "TransitCounts"]

# a leg is rerouted only when the cost field's path is cheaper by more than this (relative): the two costs
# are sums of the same weights in different orders, and an equal-cost reroute would only reshuffle moves
_GAIN = 1e-9
# parents within this of the least term are ties (sums of the same weights in another order): the walk's cost
# stays the field's distance to ~ steps x 1e-12
_TIE = 1e-12


@dataclass(frozen=True)
class TransitCounts:
    """A plan's transit legs counted, and what their moves cost (the plan's metrics of the same names).

    Attributes
    ----------
    transit_legs : int
        The transit legs of the path (:func:`transit_legs`).
    transits_rerouted : int
        How many of them were replaced by the cost field's path.
    transit_cost_before, transit_cost : float
        The summed move weights of the legs' moves on the cost grid, before and after.

    Examples
    --------
    >>> from biasedmin.coverage.transits import TransitCounts
    >>> TransitCounts(3, 1, 30.0, 24.5).metrics()
    {'transit_legs': 3, 'transits_rerouted': 1, 'transit_cost_before': 30.0, 'transit_cost': 24.5}
    """

    transit_legs: int
    transits_rerouted: int
    transit_cost_before: float
    transit_cost: float

    def metrics(self) -> dict[str, Any]:
        """The counts as entries of :attr:`~biasedmin.coverage.CoveragePlan.metrics`."""
        return asdict(self)


@dataclass
class TransitResult:
    """The plan after its transits follow the cost field.

    Attributes
    ----------
    path : numpy.ndarray of int64
        Flat anchors (``row * cols + col``), every move legal on the cost grid.
    legs : numpy.ndarray of int64, shape (k, 2)
        The transit legs of the original path, (first, last) position.
    rerouted : numpy.ndarray of bool, shape (k,)
        Which legs were replaced.
    placed : numpy.ndarray of int64, shape (k, 2)
        The same legs' (first, last) positions in the new ``path``.
    info : TransitCounts
        The legs counted and their costs before and after.
    """

    path: np.ndarray
    legs: np.ndarray
    rerouted: np.ndarray
    placed: np.ndarray
    info: TransitCounts


def footprint_costs(grid: GridMap, tool: int = 1) -> np.ndarray:
    """Cost of a ``tool x tool`` footprint anchored at each cell (top-left): the largest cell cost under it.

    ``inf`` where the footprint leaves the map or covers an obstacle; the grid's own costs for ``tool=1``.

    Examples
    --------
    >>> import numpy as np, biasedmin as bm
    >>> from biasedmin.coverage.transits import footprint_costs
    >>> grid = bm.GridMap(np.ones((2, 3), bool), costs=[[1.0, 5.0, 2.0], [3.0, 1.0, 1.0]])
    >>> footprint_costs(grid, 2).tolist()
    [[5.0, 5.0, inf], [inf, inf, inf]]
    """
    c = np.where(grid.free, grid.costs if grid.costs is not None else 1.0, np.inf)
    k = int(tool)
    if k == 1:
        return c
    out = np.full(c.shape, np.inf)
    rows, cols = c.shape
    if k <= rows and k <= cols:
        out[: rows - k + 1, : cols - k + 1] = np.lib.stride_tricks.sliding_window_view(c, (k, k)).max(axis=(2, 3))
    return out


def transit_legs(path_f: np.ndarray, tool: int, cols: int) -> np.ndarray:
    """The transit legs of a path of flat anchors: (first, last) positions, ``last - first >= 2``.

    Position ``i`` is *new* when the footprint there covers a cell no earlier position covered (the start
    is new). A leg runs from a new position to the next new one with only covered positions between.

    Examples
    --------
    >>> import numpy as np
    >>> from biasedmin.coverage.transits import transit_legs
    >>> transit_legs(np.array([0, 1, 2, 1, 0, 5, 6, 5, 10]), 1, 5).tolist()
    [[2, 5], [6, 8]]
    """
    p = np.asarray(path_f, dtype=np.int64)
    k = int(tool)
    if p.size < 3:
        return np.zeros((0, 2), dtype=np.int64)
    foot = (np.arange(k)[:, None] * cols + np.arange(k)[None, :]).ravel()
    cells = (p[:, None] + foot[None, :]).ravel()  # position-major: a cell's first index // k^2 is its position
    _, first = np.unique(cells, return_index=True)
    new = np.zeros(p.size, dtype=bool)
    new[first // foot.size] = True
    idx = np.flatnonzero(new)
    gap = np.diff(idx) >= 2
    return np.stack([idx[:-1][gap], idx[1:][gap]], axis=1).astype(np.int64)


def path_move_costs(grid: GridMap, path_f: np.ndarray) -> np.ndarray:
    """The weight of each move of a path of flat cells on ``grid`` (:meth:`GridMap.move_weights`).

    Raises
    ------
    ValueError
        A move that is not one of the grid's legal moves (a jump, a blocked cell or corner).

    Examples
    --------
    >>> import numpy as np, biasedmin as bm
    >>> from biasedmin.coverage.transits import path_move_costs
    >>> grid = bm.GridMap(np.ones((1, 3), bool), costs=[[4.0, 2.0, 3.0]])
    >>> path_move_costs(grid, np.array([0, 1, 2])).tolist()
    [3.0, 2.5]
    """
    p = np.asarray(path_f, dtype=np.int64)
    if p.size < 2:
        return np.zeros(0)
    d = np.diff(p)
    w = np.full(d.size, np.nan)
    bits = grid.moves.ravel()[p[:-1]]
    cols = grid.shape[1]
    rr, cc = np.divmod(p, cols)
    dr, dc = np.diff(rr), np.diff(cc)
    for k in range(grid.connectivity):
        on = (dr == DIRECTIONS[k, 0]) & (dc == DIRECTIONS[k, 1]) & ((bits >> k) & 1).astype(bool)
        if on.any():
            w[on] = grid.move_weights(k, p[:-1][on])
    if np.isnan(w).any():
        bad = int(np.flatnonzero(np.isnan(w))[0])
        raise ValueError(f"move {bad} of the path, {grid.cell_of(int(p[bad]))} -> {grid.cell_of(int(p[bad + 1]))}, "
                         f"is not a legal move of the grid")
    return w


def cost_grid(cgrid: GridMap, grid: GridMap, tool: int) -> GridMap:
    """The configuration grid ``cgrid`` (the planner's moves) with the footprint costs of ``grid``.

    Examples
    --------
    >>> import numpy as np, biasedmin as bm
    >>> from biasedmin.coverage import configuration_space
    >>> from biasedmin.coverage.transits import cost_grid
    >>> grid = bm.GridMap(np.ones((2, 3), bool), costs=[[1.0, 5.0, 2.0], [3.0, 1.0, 1.0]])
    >>> cg = cost_grid(bm.GridMap(configuration_space(grid, 2), connectivity=4), grid, 2)
    >>> cg.costs.tolist(), cg.connectivity
    ([[5.0, 5.0, inf], [inf, inf, inf]], 4)
    """
    return GridMap(cgrid.free, cgrid.connectivity, cgrid.corner_cutting, cgrid.resolution, cgrid.origin,
                   np.where(cgrid.free, footprint_costs(grid, tool), np.inf))


def follow_costs(cgrid: GridMap, path_f: np.ndarray, tool: int = 1, search: bool = True) -> TransitResult:
    """Reroute a coverage path's transit legs along the cost field of ``cgrid`` (a grid with costs).

    Parameters
    ----------
    cgrid : GridMap
        The robot's moves with the costs they pay (see :func:`cost_grid`); every move of ``path_f`` must be
        legal on it.
    path_f : numpy.ndarray of int
        Flat anchors of the plan.
    tool : int
        Footprint size (which positions cover something new, :func:`transit_legs`).
    search : bool
        False: only find the legs and their costs (nothing rerouted).

    Returns
    -------
    TransitResult

    Examples
    --------
    >>> import numpy as np, biasedmin as bm
    >>> from biasedmin.coverage.transits import follow_costs
    >>> grid = bm.GridMap(np.ones((1, 4), bool), connectivity=4, costs=[[1.0, 1.0, 1.0, 1.0]])
    >>> follow_costs(grid, np.array([0, 1, 2, 3])).info.transit_legs  # no transit at all
    0
    """
    p = np.asarray(path_f, dtype=np.int64)
    legs = transit_legs(p, tool, cgrid.shape[1])
    w = path_move_costs(cgrid, p)
    csum = np.concatenate([[0.0], np.cumsum(w)])
    before = csum[legs[:, 1]] - csum[legs[:, 0]]  # the legs' costs on the original path
    after = before.copy()
    new_legs = _searches(cgrid, p, legs, before) if len(legs) and search else [None] * len(legs)
    rerouted = np.array([seg is not None for seg in new_legs], dtype=bool)
    pieces, at, shift = [], 0, 0
    placed = legs.copy()
    for j, (a, b) in enumerate(legs.tolist()):
        placed[j] = (a + shift, b + shift)
        if rerouted[j]:
            pieces.append(p[at:a])
            pieces.append(new_legs[j][:-1])
            at = b
            shift += new_legs[j].size - 1 - (b - a)
            placed[j, 1] = a + shift + (b - a)
    pieces.append(p[at:])
    out = np.concatenate(pieces) if len(pieces) > 1 else p.copy()
    if rerouted.any():
        after[rerouted] = [float(path_move_costs(cgrid, s).sum()) for s in (new_legs[j] for j in
                                                                          np.flatnonzero(rerouted))]
    info = TransitCounts(int(len(legs)), int(rerouted.sum()), float(before.sum()), float(after.sum()))
    return TransitResult(out, legs, rerouted, placed, info)


def _searches(cgrid: GridMap, p: np.ndarray, legs: np.ndarray, before: np.ndarray) -> list:
    """The cost field's path of each leg (flat cells), or None where it is not strictly cheaper than planned.

    One ``bm.solve`` per distinct end, stopped at the dearest planned cost of its legs (every state up to it is
    exact, so is each start's distance and every cell of its cheapest paths); then a walk down the field's
    parents from each start that keeps the robot's heading while a tied parent allows it (on a flat stretch of
    the field every staircase is cheapest: the straight one has the fewest turns).
    """
    from ..solve import solve

    out: list = [None] * len(legs)
    ends: dict[int, list[int]] = {}
    for j, b in enumerate(legs[:, 1].tolist()):
        ends.setdefault(int(p[b]), []).append(j)
    for end, js in ends.items():
        cap = float(before[js].max()) * (1.0 + 1e-9)
        field = solve(cgrid, [cgrid.cell_of(end)], backend_options={"limit": cap})
        for j in js:
            a = int(legs[j, 0])
            if field.distance(cgrid.cell_of(int(p[a]))) < before[j] * (1.0 - _GAIN):
                out[j] = _straight_walk(cgrid, field, int(p[a]), int(p[a] - p[a - 1]) if a > 0 else 0)
    return out


def _straight_walk(cgrid: GridMap, field: Any, src: int, heading: int) -> np.ndarray:
    """Flat cells from ``src`` down ``field``'s parents to its destination, on in direction ``heading`` (a flat
    offset) wherever that move is a parent.

    The parents of :meth:`~biasedmin.DistanceField.parents` with ``rtol=1e-12``, computed here on flat arrays
    (one Python loop over the moves per step instead of a call per step) with the one weight formula of
    :meth:`~biasedmin.GridMap.move_weights`.
    """
    x = np.asarray(field.distances, dtype=np.float64).ravel()
    lead = np.asarray(field.leaders).ravel()
    bits, c = cgrid.moves.ravel(), cgrid.costs.ravel()
    offs = [int(o) for o in cgrid.offsets[: cgrid.connectivity]]
    steps = [float(v) for v in cgrid.step_costs[: cgrid.connectivity]]
    cells, i, seen = [src], src, {src}
    while not lead[i]:
        b, terms = int(bits[i]), []
        for k, off in enumerate(offs):
            if b >> k & 1:
                j = i + off
                terms.append((x[j] + steps[k] * (0.5 * (c[i] + c[j])), off))
        m = min(t for t, _ in terms)
        # a parent not on the walk yet: zero-cost moves tie back and forth (the distance does not fall)
        ties = [off for t, off in terms if t <= m + _TIE * abs(m) and i + off not in seen]
        if not ties:  # only where zero costs make a plateau: DistanceField.path's own walk handles those
            return np.asarray(cgrid.state_index(np.array(field.path(cgrid.cell_of(src)))), dtype=np.int64)
        heading = heading if heading in ties else ties[0]
        i += heading
        seen.add(i)
        cells.append(i)
    return np.asarray(cells, dtype=np.int64)


def reroute(cgrid: GridMap, grid: GridMap, path_f: np.ndarray, covered: np.ndarray, tool: int = 1,
            apply: bool = True) -> tuple[np.ndarray, np.ndarray, dict]:
    """The planner's hook: ``path_f`` with its transits on ``grid``'s cost field, moving as on ``cgrid``.

    Returns the new flat path, the covered mask (the old one and whatever the rerouted legs pass over) and
    the plan's metrics of :class:`TransitCounts` (a dict, :meth:`TransitCounts.metrics`). ``apply=False``
    (``CoverageConfig(cost_transits=False)``) only measures: the path as planned, its transit cost before and
    after both the planned one.

    Examples
    --------
    >>> import numpy as np, biasedmin as bm
    >>> from biasedmin.coverage.transits import reroute
    >>> grid = bm.GridMap(np.ones((2, 3), bool), connectivity=4, costs=np.ones((2, 3)))
    >>> path, covered, info = reroute(grid, grid, np.array([0, 1, 2, 5, 4, 3]), np.ones((2, 3), bool))
    >>> path.tolist(), info["transit_legs"]
    ([0, 1, 2, 5, 4, 3], 0)
    """
    from .metrics import _dilate

    res = follow_costs(cost_grid(cgrid, grid, tool), path_f, tool, search=apply)
    if not res.rerouted.any():
        return np.asarray(path_f, dtype=np.int64), covered, res.info.metrics()
    anchors = np.zeros(grid.free.size, dtype=bool)
    anchors[res.path] = True
    covered = covered | (_dilate(anchors.reshape(grid.shape), int(tool)) & grid.free)
    return res.path, covered, res.info.metrics()
