"""A linear-programming lower bound on the estimated time T of ANY complete coverage walk from a start
(tool 1, 4-connected moves), so a time target such as T <= 0.90 x greedy's T can be judged on a map.

The integer program is the cycle cover with turn costs of Fekete & Krupke ("Covering tours and cycle covers
with turn costs: hardness and approximation", and S. P. Fekete, D. Krupke, "Practical methods for computing
large covering tours and cycle covers with turn costs", ALENEX 2019), adapted here to an OPEN walk from a
given start, and relaxed to x >= 0. Per reachable cell c (R: the cells 4-connected to the start):

- a *pass* variable per pair {d1, d2} of c's free edges: the walk enters c through d1 and leaves through d2
  (or the reverse). N-S and E-W are straight (0 quarter turns), an L costs 1, the same edge twice (a reversal,
  the walk comes back the way it came) costs 2 (T counts a reversal as a rotation of pi);
- an *end* variable per free edge d of c: the walk starts or ends in c and its first or last move uses d.

Constraints: at every cell the passes and ends sum to >= 1 (it is covered); the ends sum to 2, those at the
start to >= 1; for every edge {c, c'} the uses of it counted at c (a reversal twice) equal those counted at
c'. With ``max_overlap`` also moves <= (|R| - 1)(1 + max_overlap). With ``cuts`` rounds, connectivity cuts
(subtour elimination for an open walk): for a set S of cells without the start, the traversals of the edges
leaving S plus the ends in S are >= 2 (the walk starts outside S and enters it; unless it ends in S it leaves
it again), added for each connected piece of the optimum's support that misses the start, and re-solved.

Why every walk is a point of it. Let v_0 = s, v_1, ..., v_m be a complete walk with m >= 1 moves. Set the end
variable of (v_0, edge v_0 v_1) and of (v_m, edge v_m v_{m-1}) to 1 (added: 2 if both are the same), and for
every 0 < i < m add 1 to the pass variable of v_i with edges {v_i v_{i-1}, v_i v_{i+1}}. Every cell is some
v_i, so its sum is >= 1; the ends sum to 2 and one is at s. Each move v_i v_{i+1} is counted once at each of
its two cells (in the pass or end of position i and of position i + 1), so each edge's counts agree and equal
its number of traversals y_e. The heading change at v_i (0 < i < m) is exactly the pass's quarter turns
(straight 0, L pi/2, back pi), and there are none at the ends (T does not count an initial heading). Summing
the edge uses over all cells counts each move twice, 2 m = 2 #passes + #ends, so m = #passes + 1. Hence the
objective

    move x (#passes + 1) + quarter x (#L passes + 2 #reversals),      move = cell / speed, quarter = (pi/2) / turn rate,

is T of the walk there, and the least value over the (relaxed) polyhedron is <= T of every complete walk.
A walk with overlap <= ``max_overlap`` has moves <= (|R| - 1)(1 + max_overlap), so with that cap the value
bounds T of every such walk. The relaxation drops connectivity (fractional cycles anywhere count), so the
bound is below the optimum where the cheapest cover is not one walk.

A safe number. Only a solve HiGHS reports optimal (scipy ``status == 0``) is used. The bound returned is not
the primal value but a dual one recomputed from HiGHS's marginals: y (inequality duals clipped to <= 0), the
reduced costs r = c - A^T y, and y scaled by (1 - delta) so that every pass's reduced cost is >= 0 (each
costs at least ``move`` > 0); the ends (cost 0) are each <= 2 on the polyhedron, so each negative reduced
cost is charged 2 x r. By weak duality that is <= c^T x for every feasible x whatever the solver's tolerance;
it is then lowered by a relative 1e-9 for the float arithmetic of this sum.

Examples
--------
>>> import numpy as np, biasedmin as bm
>>> from biasedmin.coverage.lp_bound import lp_time_bound
>>> b = lp_time_bound(bm.GridMap(np.ones((1, 5), bool), resolution=0.3), (0, 0))  # a corridor from its end
>>> b.status, round(b.t_lb, 6), round(b.quarter_turns, 6)
('optimal', 4.0, 0.0)
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp

from .._validation import positive
from ..errors import ParameterError
from ..grid import GridMap
from ._lp_solve import solve_lp

__all__ = ["LPBound", "lp_time_bound", "PASSES"]

# directions N, E, S, W as (drow, dcol); the opposite of d is (d + 2) % 4
_STEPS = ((-1, 0), (0, 1), (1, 0), (0, -1))
# the pass kinds (d1, d2, quarter turns): straight, L, reversal
PASSES = ((0, 2, 0), (1, 3, 0), (0, 1, 1), (1, 2, 1), (2, 3, 1), (3, 0, 1), (0, 0, 2), (1, 1, 2), (2, 2, 2),
          (3, 3, 2))
_SAFETY = 1e-9  # relative slack for the float sum of the dual bound


@dataclass(frozen=True)
class LPBound:
    """The LP bound on T of a map from a start (:func:`lp_time_bound`).

    Attributes
    ----------
    t_lb : float
        A lower bound on T [s] of any complete walk (with ``max_overlap``: of any walk within it); ``nan``
        unless ``status == "optimal"``.
    moves, quarter_turns : float
        Moves and quarter turns of the LP's optimal (fractional) point: its T split into its two parts, not
        bounds on a walk's moves or turns by themselves.
    n_cells : int
        |R|, the cells 4-connected to the start.
    status : str
        ``"optimal"`` or what HiGHS said (``"time limit"``, ``"infeasible"``: a cap below any walk, ...).
    seconds : float
        Building and solving.
    primal : float
        The LP's primal value (``nan`` unless optimal); ``t_lb`` is at most this.
    max_overlap : float or None
        The cap on overlap the bound was computed under.
    n_vars, n_rows : int
        The LP's size (with the cuts).
    cuts : int
        Connectivity cuts added (``cuts=`` rounds of :func:`lp_time_bound`).

    Examples
    --------
    >>> import numpy as np, biasedmin as bm
    >>> b = bm.coverage.lp_time_bound(bm.GridMap(np.ones((3, 3), bool), resolution=0.3), (1, 1))
    >>> b.optimal, b.n_cells, round(b.moves, 3), round(b.quarter_turns, 3)  # out of the centre, then around
    (True, 9, 8.0, 4.0)
    """

    t_lb: float
    moves: float
    quarter_turns: float
    n_cells: int
    status: str
    seconds: float
    primal: float
    max_overlap: float | None
    n_vars: int
    n_rows: int
    cuts: int = 0

    @property
    def optimal(self) -> bool:
        """Solved to optimality (only then is ``t_lb`` a bound)."""
        return self.status == "optimal"


def _component(free: np.ndarray, start: tuple[int, int]) -> np.ndarray:
    """The cells 4-connected to ``start``."""
    from scipy import ndimage  # here, not at the top: scipy.ndimage adds ~0.3 s to every CLI start
    lab, _ = ndimage.label(free, structure=np.array([[0, 1, 0], [1, 1, 1], [0, 1, 0]]))
    return lab == lab[start]


def _neighbours(comp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Each component cell's flat index in R order and its 4 neighbours' R indices (-1: none), N, E, S, W."""
    rows, cols = comp.shape
    ix = np.full((rows + 2, cols + 2), -1, dtype=np.int64)  # a frame of -1 so every cell has 4 neighbours
    rr, cc = np.nonzero(comp)
    ix[rr + 1, cc + 1] = np.arange(rr.size)
    nb = np.stack([ix[rr + 1 + dr, cc + 1 + dc] for dr, dc in _STEPS], axis=1)
    return rr * cols + cc, nb


def _edge_rows(nb: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    """For every (cell, direction) the row of its edge's consistency constraint and its sign there (+1 at the
    edge's N / W cell, -1 at its S / E cell; row -1 where there is no edge), and the number of edges."""
    n = nb.shape[0]
    row = np.full((n, 4), -1, dtype=np.int64)
    sign = np.zeros((n, 4), dtype=np.float64)
    m = 0
    for d in (1, 2):  # E and S edges, each counted once, at its W / N cell
        has = nb[:, d] >= 0
        k = int(has.sum())
        ids = np.arange(m, m + k)
        row[has, d], sign[has, d] = ids, 1.0
        row[nb[has, d], (d + 2) % 4], sign[nb[has, d], (d + 2) % 4] = ids, -1.0
        m += k
    return row, sign, m


def _columns(nb: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The variables: the cell, the two directions (d1 == d2 for a reversal; d2 = -1 for an end) and the
    quarter turns of every pass, then of every end."""
    cell, d1, d2, q = [], [], [], []
    for a, b, turns in PASSES:
        c = np.nonzero((nb[:, a] >= 0) & (nb[:, b] >= 0))[0]
        cell.append(c)
        d1.append(np.full(c.size, a))
        d2.append(np.full(c.size, b))
        q.append(np.full(c.size, turns))
    for a in range(4):
        c = np.nonzero(nb[:, a] >= 0)[0]
        cell.append(c)
        d1.append(np.full(c.size, a))
        d2.append(np.full(c.size, -1))
        q.append(np.full(c.size, -1))  # -1 marks an end
    return tuple(np.concatenate(v).astype(np.int64) for v in (cell, d1, d2, q))  # type: ignore[return-value]


def _check(grid: Any, start: Any, tool: int, max_overlap: float | None) -> tuple[GridMap, tuple[int, int]]:
    """Bad input before work starts: a GridMap, a free start inside it, tool 1, a cap >= 0."""
    if not isinstance(grid, GridMap) or grid.ndim != 2:
        raise ParameterError(f"lp_time_bound needs a 2-D GridMap, got {type(grid).__name__}")
    if isinstance(tool, bool) or not isinstance(tool, (int, np.integer)) or int(tool) != 1:
        raise ParameterError(f"lp_time_bound supports tool=1 only (one cell per footprint), got tool={tool!r}")
    if max_overlap is not None and (isinstance(max_overlap, bool) or not isinstance(max_overlap, (int, float))
                                    or not math.isfinite(max_overlap) or max_overlap < 0):
        raise ParameterError(f"max_overlap must be a finite number >= 0 or None, got {max_overlap!r}")
    return grid, grid.check_cell(start, "start")


def _program(nb: np.ndarray, s: int, move: float, quarter: float, cap: float | None) -> tuple:
    """The LP in linprog's form (c, A_ub, b_ub, A_eq, b_eq) and the columns' quarter turns (-1: an end)."""
    n = nb.shape[0]
    erow, esign, m = _edge_rows(nb)
    cell, d1, d2, q = _columns(nb)
    nv = cell.size
    is_end = q < 0
    j = np.arange(nv)
    c = np.where(is_end, 0.0, move + quarter * np.maximum(q, 0))
    # equalities: the edge counts (rows 0..m-1; a reversal's two entries add up to 2), the ends sum to 2 (row m)
    d2e = np.where(is_end, d1, d2)
    rows_eq = np.concatenate([erow[cell, d1], erow[cell, d2e][~is_end], np.full(int(is_end.sum()), m)])
    vals_eq = np.concatenate([esign[cell, d1], esign[cell, d2e][~is_end], np.ones(int(is_end.sum()))])
    cols_eq = np.concatenate([j, j[~is_end], j[is_end]])
    a_eq = sp.csr_matrix((vals_eq, (rows_eq, cols_eq)), shape=(m + 1, nv))
    b_eq = np.zeros(m + 1)
    b_eq[m] = 2.0
    # inequalities (<=): every cell covered (-sum <= -1), an end at the start, optionally the moves' cap
    at_s = is_end & (cell == s)
    rows_ub = [cell, np.full(int(at_s.sum()), n)]
    cols_ub = [j, j[at_s]]
    b_ub = [np.full(n + 1, -1.0)]
    vals_ub = [-np.ones(nv), -np.ones(int(at_s.sum()))]
    if cap is not None:  # moves = #passes + 1 <= cap
        rows_ub.append(np.full(int((~is_end).sum()), n + 1))
        cols_ub.append(j[~is_end])
        vals_ub.append(np.ones(int((~is_end).sum())))
        b_ub.append(np.array([cap - 1.0]))
    rows_ub_a = np.concatenate(rows_ub)
    a_ub = sp.csr_matrix((np.concatenate(vals_ub), (rows_ub_a, np.concatenate(cols_ub))),
                         shape=(n + 1 + (cap is not None), nv))
    return c, a_ub, np.concatenate(b_ub), a_eq, b_eq, q


def _safe_dual(c, a_ub, b_ub, a_eq, b_eq, res, is_end) -> float:
    """A lower bound on c^T x over the polyhedron from HiGHS's marginals, valid whatever their tolerance
    (module docstring): weak duality with the inequality duals clipped to <= 0 and y scaled so that every
    column of positive cost has a reduced cost >= 0; the ends (cost 0, each <= 2) pay for theirs."""
    y_eq = np.asarray(res.eqlin.marginals, dtype=np.float64)
    y_ub = np.minimum(np.asarray(res.ineqlin.marginals, dtype=np.float64), 0.0)
    r = c - a_eq.T @ y_eq - a_ub.T @ y_ub
    pos = ~is_end
    neg = pos & (r < 0)
    delta = float(np.max(-r[neg] / (c[neg] - r[neg]))) if neg.any() else 0.0
    r_scaled = delta * c + (1.0 - delta) * r
    dual = (1.0 - delta) * (float(b_eq @ y_eq) + float(b_ub @ y_ub))
    return dual + 2.0 * float(np.minimum(r_scaled[is_end], 0.0).sum())


def _cuts(x: np.ndarray, nb: np.ndarray, s: int) -> tuple[sp.csr_matrix, np.ndarray]:
    """The connectivity cuts an LP point violates, as rows of ``-coef x <= -2``: one per connected piece S of
    the point's support (cells joined by the edges its variables use) that does not hold the start ``s``;
    coef = the variable's edges leaving S (a reversal's twice) + 1 for an end in S."""
    from scipy.sparse.csgraph import connected_components

    cell, d1, d2, q = _columns(nb)
    used = x > 1e-9
    a = np.concatenate([cell[used], cell[used & (d2 >= 0)]])
    b = np.concatenate([nb[cell[used], d1[used]], nb[cell[used & (d2 >= 0)], d2[used & (d2 >= 0)]]])
    n = nb.shape[0]
    k, lab = connected_components(sp.coo_matrix((np.ones(a.size), (a, b)), shape=(n, n)), directed=False)
    if k == 1:
        return sp.csr_matrix((0, x.size)), np.zeros(0)
    own = lab[cell]
    out1 = lab[nb[cell, d1]] != own
    out2 = (d2 >= 0) & (lab[nb[cell, np.maximum(d2, 0)]] != own)
    coef = out1.astype(np.float64) + out2 + (q < 0)
    row = np.delete(np.arange(k), lab[s])  # the pieces without the start, numbered 0..k-2
    rank = np.full(k, -1)
    rank[row] = np.arange(k - 1)
    keep = (rank[own] >= 0) & (coef > 0)
    a_cut = sp.csr_matrix((-coef[keep], (rank[own][keep], np.nonzero(keep)[0])), shape=(k - 1, x.size))
    return a_cut, np.full(k - 1, -2.0)


def lp_time_bound(grid: GridMap, start: Any, speed: float = 0.3, turn_rate: float = 0.52, tool: int = 1,
                  max_overlap: float | None = None, time_limit: float | None = None,
                  method: str = "highs", cuts: int = 0) -> LPBound:
    """A lower bound on T of any complete 4-connected coverage walk (tool 1) of the cells connected to
    ``start``: the LP relaxation of the cycle cover with turn costs (Fekete & Krupke) for an open walk (module
    docstring: the program, why every walk is a point of it, how the number is made safe).

    Parameters
    ----------
    grid : GridMap
        The map; its ``resolution`` is the cell size [m]. Moves are 4-connected whatever its connectivity.
    start : (row, col)
        The walk's first cell (free).
    speed, turn_rate : float
        The robot's figures [m/s], [rad/s], as in :func:`biasedmin.coverage_metrics`.
    tool : int
        1 (the only size supported).
    max_overlap : float, optional
        With a cap (0.05: 5 %), a bound on T of any complete walk whose overlap (moves - (|R| - 1)) / |R|
        is at most it (moves <= (|R| - 1)(1 + max_overlap)); ``status`` "infeasible" proves no such walk.
    time_limit : float, optional
        Seconds for HiGHS; a solve it stops early gives no bound (``status`` "time limit", ``t_lb`` nan).
    method : str
        linprog's HiGHS method (``"highs"``, ``"highs-ds"``, ``"highs-ipm"``).
    cuts : int
        Rounds of connectivity cuts (module docstring): after each solve, a cut per piece of the support that
        misses the start, then solved again (each round a full solve); 0: none. The bound only rises.

    Returns
    -------
    LPBound

    Raises
    ------
    biasedmin.DestinationError
        The start is outside the map or blocked.
    biasedmin.ParameterError
        Not a 2-D GridMap, tool other than 1, a bad speed, turn rate, cap, time limit or number of rounds.

    Examples
    --------
    >>> import numpy as np, biasedmin as bm
    >>> from biasedmin.coverage.lp_bound import lp_time_bound
    >>> grid = bm.GridMap(np.ones((2, 3), bool), resolution=0.3)
    >>> b = lp_time_bound(grid, (0, 0))  # a U: 5 moves of 1 s and 2 quarter turns of 3.02 s
    >>> b.status, round(b.t_lb, 3), round(b.moves, 3), round(b.quarter_turns, 3)
    ('optimal', 11.042, 5.0, 2.0)
    """
    grid, st = _check(grid, start, tool, max_overlap)
    speed, turn_rate = positive(speed, "speed"), positive(turn_rate, "turn_rate")
    if time_limit is not None:
        time_limit = positive(time_limit, "time_limit")
    if isinstance(cuts, bool) or not isinstance(cuts, (int, np.integer)) or cuts < 0:
        raise ParameterError(f"cuts must be an integer >= 0 (rounds of connectivity cuts), got {cuts!r}")
    t0 = time.perf_counter()
    comp = _component(np.asarray(grid.free, dtype=bool), st)
    flat, nb = _neighbours(comp)
    n = int(flat.size)
    if n == 1:  # no move at all
        return LPBound(0.0, 0.0, 0.0, 1, "optimal", time.perf_counter() - t0, 0.0, max_overlap, 0, 0)
    move, quarter = grid.resolution / speed, (math.pi / 2) / turn_rate
    s = int(np.searchsorted(flat, st[0] * grid.shape[1] + st[1]))
    cap = None if max_overlap is None else (n - 1) * (1.0 + float(max_overlap))
    c, a_ub, b_ub, a_eq, b_eq, q = _program(nb, s, move, quarter, cap)
    options = {} if time_limit is None else {"time_limit": float(time_limit)}
    n_cuts = 0
    for r in range(cuts + 1):
        # in a child process: HiGHS would swallow a Ctrl-C here for minutes on a big map (_lp_solve)
        res = solve_lp(c, A_ub=a_ub, b_ub=b_ub, A_eq=a_eq, b_eq=b_eq, bounds=(0, None), method=method,
                       options=options)
        if res.status != 0 or r == cuts:
            break
        a_cut, b_cut = _cuts(res.x, nb, s)
        if not b_cut.size:
            break
        a_ub, b_ub, n_cuts = sp.vstack([a_ub, a_cut], format="csr"), np.concatenate([b_ub, b_cut]), n_cuts + b_cut.size
    size = (int(c.size), int(a_ub.shape[0] + a_eq.shape[0]))
    if res.status != 0:
        status = {1: "time limit", 2: "infeasible", 3: "unbounded", 4: "numerical trouble"}.get(res.status,
                                                                                            str(res.message))
        return LPBound(math.nan, math.nan, math.nan, n, status, time.perf_counter() - t0, math.nan,
                       max_overlap, *size, n_cuts)
    x = res.x
    passes = q >= 0
    dual = _safe_dual(c, a_ub, b_ub, a_eq, b_eq, res, ~passes) + move  # + the move the two ends make
    primal = float(res.fun) + move
    t_lb = min(dual, primal) * (1.0 - _SAFETY)
    return LPBound(t_lb, float(x[passes].sum()) + 1.0, float((x[passes] * q[passes]).sum()), n, "optimal",
                   time.perf_counter() - t0, primal, max_overlap, *size, n_cuts)
