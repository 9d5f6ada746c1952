"""Lane axes from the LP bound's optimum (issue 18): where the LP relaxation of the cycle cover with turn
costs (:mod:`.lp_bound`) passes a cell decisively along one axis, a rank tour's labelling is made to give
that cell that lane axis (``_tour_kernels.rank_labels(force=...)``). Measured in benchmarks/README.md
("Session 15: LP-guided labellings", "Session 15: LP lanes in the planner"): such labellings have 15-45 %
more lanes than the fewest, but lanes the optimum turns less between, and beat the default rank tours on
every small cluttered map tried.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import ndimage

from ..errors import ParameterError
from . import lp_bound
from ._lp_solve import solve_lp
from .metrics import PlanTime

__all__ = ["lp_axes"]


def _ew_share(reach2: np.ndarray, s_flat: int, move: float, quarter: float) -> np.ndarray:
    """Per cell of ``reach2`` the E-W share of its edge uses at the LP's optimum (a straight E-W pass 1, a
    straight N-S pass 0, an L 1/2, a reversal or an end by the axis of its edge; nan outside ``reach2`` or
    where the optimum does not use the cell's edges). ``reach2`` must be 4-connected and hold ``s_flat``."""
    flat, nb = lp_bound._neighbours(reach2)
    share = np.full(reach2.size, np.nan)
    if flat.size < 2:
        return share.reshape(reach2.shape)
    s = int(np.searchsorted(flat, s_flat))
    c, a_ub, b_ub, a_eq, b_eq, _ = lp_bound._program(nb, s, move, quarter, None)
    res = solve_lp(c, A_ub=a_ub, b_ub=b_ub, A_eq=a_eq, b_eq=b_eq, bounds=(0, None), method="highs")
    if res.status != 0:  # no optimum (not expected on a connected map): nothing decisive
        return share.reshape(reach2.shape)
    cell, d1, d2, _ = lp_bound._columns(nb)  # the program's columns, in its order
    ew1 = (d1 % 2 == 1).astype(np.float64)
    ew2 = np.where(d2 < 0, ew1, d2 % 2 == 1).astype(np.float64)  # an end: the axis of its one edge
    x = np.asarray(res.x, dtype=np.float64)
    h = np.bincount(cell, x * (ew1 + ew2) / 2, minlength=flat.size)
    tot = np.bincount(cell, x, minlength=flat.size)
    share[flat] = np.where(tot > 1e-9, h / np.maximum(tot, 1e-300), np.nan)
    return share.reshape(reach2.shape)


def lp_axes(reach2: np.ndarray, start: int, objective: PlanTime, threshold: float = 0.75) -> np.ndarray:
    """Lane axes where the LP bound's optimum is decisive: per cell 1 (horizontal) where the E-W share of its
    edge uses at the optimum is >= ``threshold``, 0 (vertical) where it is <= 1 - ``threshold``, -1 (free)
    elsewhere and outside ``reach2``.

    The LP is :func:`.lp_bound.lp_time_bound`'s program (the same builders, no overlap cap), solved by HiGHS;
    a straight E-W pass counts 1, a straight N-S pass 0, an L 1/2, a reversal or an end by its edge's axis.
    HiGHS is deterministic, so the same map gives the same axes (another scipy / HiGHS version may pick
    another optimal vertex).

    Parameters
    ----------
    reach2 : numpy.ndarray of bool, 2-D
        The cells to cover: 4-connected, holding ``start``.
    start : int
        The walk's first cell, flat (``row * cols + col``).
    objective : PlanTime
        The cell size, speed and turn rate the LP prices moves and quarter turns with.
    threshold : float
        In (0.5, 1]: how decisive the optimum must be.

    Returns
    -------
    numpy.ndarray of int8
        Shaped like ``reach2``: 1, 0 or -1 per cell (``rank_labels``'s ``force``).

    Raises
    ------
    biasedmin.ParameterError
        ``reach2`` not a 2-D mask, ``start`` not one of its cells, ``threshold`` outside (0.5, 1].

    Examples
    --------
    >>> import numpy as np
    >>> from biasedmin.coverage.lp_axes import lp_axes
    >>> from biasedmin.coverage.metrics import PlanTime
    >>> reach = np.ones((3, 8), bool)  # a wide rectangle: horizontal lanes, the U-turns' cells left free
    >>> lp_axes(reach, 0, PlanTime(8, 0.3, 0.3, 0.52)).tolist()[1]
    [-1, 1, 1, 1, 1, 1, 1, -1]
    """
    reach2 = np.asarray(reach2)
    if reach2.ndim != 2 or reach2.dtype != bool:
        raise ParameterError(f"lp_axes needs a 2-D bool mask, got {reach2.dtype} of shape {reach2.shape}")
    if isinstance(start, bool) or not isinstance(start, (int, np.integer)) or not 0 <= start < reach2.size \
            or not reach2.reshape(-1)[start]:
        raise ParameterError(f"lp_axes: start must be a flat index of a cell of reach2, got {start!r}")
    if isinstance(threshold, bool) or not isinstance(threshold, (int, float)) or not math.isfinite(threshold) \
            or not 0.5 < threshold <= 1:
        raise ParameterError(f"lp_axes: threshold must be in (0.5, 1], got {threshold!r}")
    move, quarter = objective.resolution / objective.speed, (math.pi / 2) / objective.turn_rate
    share = _ew_share(reach2, int(start), move, quarter)
    out = np.full(reach2.shape, -1, dtype=np.int8)
    ok = np.isfinite(share)
    out[ok & (share >= threshold)] = 1
    out[ok & (share <= 1 - threshold)] = 0
    return out



# the LP's counted work [us] (the planning budget's unit, see rank_tour._US_KICK) per cell of the map: process time
# of lp_axes on the benchmark's maps of 400-5200 cells was 40-110 us per cell on cluttered maps, 140-210 on
# maps with open rooms (small-room plan, arena, open hall) and 430 on an open rectangle (the LP's optimum is
# degenerate there), growing with the share of cells whose 5 x 5 block is free ("open": 0.0-0.84 there); the
# estimate US_LP_CELL + US_LP_OPEN x open^2 per cell is above every one of them (benchmarks/README.md, "Session
# 15: LP lanes in the planner"). The LP is made only where the work counted before it (the portfolio's, 0.02-0.5 s
# on those maps) plus its own stays within LP_SHARE of the budget: 0.05-0.62 of it on the cluttered maps and the
# arena, 0.94 and 1.02 on the open rectangle and the open hall (skipped; the LP did not change their plans)
US_LP_CELL, US_LP_OPEN, LP_SHARE = 80.0, 520.0, 0.7


def lp_work(reach2: np.ndarray) -> float:
    """The LP's estimated work [us] on the cells ``reach2`` (``US_LP_CELL + US_LP_OPEN x open^2`` per cell,
    ``open`` the share of cells whose 5 x 5 block lies in ``reach2``).

    Examples
    --------
    >>> import numpy as np
    >>> from biasedmin.coverage.lp_axes import lp_work
    >>> lp_work(np.ones((1, 1000), bool))  # a corridor: no open cell
    80000.0
    """
    reach2 = np.asarray(reach2, dtype=bool)
    n = int(reach2.sum())
    if n == 0:
        return 0.0
    open_share = float(ndimage.binary_erosion(reach2, np.ones((5, 5), bool)).sum()) / n
    return n * (US_LP_CELL + US_LP_OPEN * open_share ** 2)
