"""Lane axes from the LP bound's optimum (issue 18): where the LP relaxation of the cycle cover with turn
costs (:mod:`.lp_bound`) passes a cell decisively along one axis, a rank tour's labelling is made to give
that cell that lane axis (``_tour_kernels.rank_labels(force=...)``). Measured in benchmarks/README.md
("Session 15: LP-guided labellings", "Session 15: LP lanes in the planner"): such labellings have 15-45 %
more lanes than the fewest, but lanes the optimum turns less between, and beat the default rank tours on
every small cluttered map tried.
"""

from __future__ import annotations

import math
import os
import struct
from collections.abc import Callable
from typing import Any

import numpy as np

from ..errors import ParameterError
from . import lp_bound
from ._lp_solve import HIGHS_DS, SMALL_VARS, Job, highs_options, solve_highs, solve_lp
from .metrics import PlanTime

__all__ = ["lp_axes", "TiledLP", "window_tiles"]

# the LPs' solvers, (method, options): a linprog method ("highs", "highs-ds", "highs-ipm") with linprog's
# options, or "highspy": HiGHS through its own binding with HiGHS's options (:func:`._lp_solve.solve_highs`).
# The windows' LPs: HiGHS's dual simplex without presolve, through highspy: the same axes as linprog's
# "highs-ds" without presolve (session 16's setting) on the 25k office, at 0.97-1.08x its process time (no gain
# by itself), 0.74-0.76x with the forks saved by solving all tiles in one child (parent + child CPU); no
# other HiGHS setting, nor IPM / PDLP / PDHG, nor one block-diagonal model of all tiles, nor column generation
# was cheaper (benchmarks/README.md, "Session 17: a cheaper LP for lp_axes")
WINDOW_SOLVER: tuple[str, dict | None] = ("highspy", HIGHS_DS)
# the whole map's LP (the small maps, <= lp_lanes cells): the same, 0.4-0.9x the process time of linprog's
# default "highs" (presolve on) that it replaces, with bit-identical axes on the 20 small maps measured (so the
# same paths: tests/test_coverage_lp_axes.py hashes them); another HiGHS version may pick another optimal vertex
WHOLE_SOLVER: tuple[str, dict | None] = ("highspy", HIGHS_DS)
_LINPROG = ("highs", "highs-ds", "highs-ipm")
_VARS_PER_CELL = 14  # the LP's variables per cell, at most (10 passes, 4 ends): the windows' child or not


def _check_solver(solver: tuple) -> tuple[str, dict | None]:
    """``solver`` = (method, options) checked before any work (:data:`WINDOW_SOLVER`): a known method, and for
    "highspy" options HiGHS takes (:func:`._lp_solve.highs_options`); else a ParameterError."""
    if not isinstance(solver, tuple) or len(solver) != 2 or solver[0] not in (*_LINPROG, "highspy") \
            or not (solver[1] is None or isinstance(solver[1], dict)):
        raise ParameterError(f"lp_axes: a solver is (method, options or None), method one of {(*_LINPROG, 'highspy')}, "
                             f"got {solver!r}")
    return (solver[0], highs_options(solver[1])) if solver[0] == "highspy" else solver


def _ew_share(reach2: np.ndarray, s_flat: int, move: float, quarter: float, method: str = "highs",
              options: dict | None = None, with_x: bool = False) -> np.ndarray | tuple:
    """Per cell of ``reach2`` the E-W share of its edge uses at the LP's optimum (a straight E-W pass 1, a
    straight N-S pass 0, an L 1/2, a reversal or an end by the axis of its edge; nan outside ``reach2`` or
    where the optimum does not use the cell's edges). ``reach2`` must be 4-connected and hold ``s_flat``.
    ``method``: linprog's, or "highspy" (:data:`WINDOW_SOLVER`), ``options`` its options. With ``with_x``:
    (share, the optimum in :func:`.lp_bound._columns`' order or None where there is none), for LP rounding
    (:func:`.lp_round.lanes_and_lp`: the same solve serves both)."""
    flat, nb = lp_bound._neighbours(reach2)
    share = np.full(reach2.size, np.nan)
    if flat.size < 2:
        return (share.reshape(reach2.shape), None) if with_x else share.reshape(reach2.shape)
    s = int(np.searchsorted(flat, s_flat))
    res = _solve(*lp_bound._program(nb, s, move, quarter, None)[:5], method, options)
    if res.status != 0:  # no optimum (not expected on a connected map): nothing decisive
        return (share.reshape(reach2.shape), None) if with_x else share.reshape(reach2.shape)
    cell, d1, d2, _ = lp_bound._columns(nb)  # the program's columns, in its order
    ew1 = (d1 % 2 == 1).astype(np.float64)
    ew2 = np.where(d2 < 0, ew1, d2 % 2 == 1).astype(np.float64)  # an end: the axis of its one edge
    x = np.asarray(res.x, dtype=np.float64)
    h = np.bincount(cell, x * (ew1 + ew2) / 2, minlength=flat.size)
    tot = np.bincount(cell, x, minlength=flat.size)
    share[flat] = np.where(tot > 1e-9, h / np.maximum(tot, 1e-300), np.nan)
    return (share.reshape(reach2.shape), x) if with_x else share.reshape(reach2.shape)


def _solve(c: np.ndarray, a_ub: Any, b_ub: np.ndarray, a_eq: Any, b_eq: np.ndarray, method: str,
           options: dict | None) -> Any:
    """The cover LP (:func:`.lp_bound._program`'s arrays, x >= 0) by ``method``: "highspy"
    (:func:`._lp_solve.solve_highs`) or a linprog method (:func:`._lp_solve.solve_lp`)."""
    if method == "highspy":
        return solve_highs(c, a_ub, b_ub, a_eq, b_eq, options)
    return solve_lp(c, A_ub=a_ub, b_ub=b_ub, A_eq=a_eq, b_eq=b_eq, bounds=(0, None), method=method, options=options)


def _window_share(reach2: np.ndarray, s_flat: int, move: float, quarter: float, window: tuple[int, int],
                  solver: tuple[str, dict | None]) -> np.ndarray:
    """:func:`_ew_share` per window: the map cut into square tiles of ``window[0]`` cells a side, each solved on
    its tile grown by ``window[1]`` cells each way (the margin, where the lanes crossing the tile's edge are
    free to end), one LP per 4-connected piece of that grown tile which holds cells of the tile (its start
    the map's start where it holds it, else its first cell); each cell's share from its own tile's LP."""
    side, rows, cols = window[0], *reach2.shape
    share = np.full(reach2.shape, np.nan)
    for r0 in range(0, rows, side):
        for c0 in range(0, cols, side):
            _solve_tile(reach2, r0, c0, window, s_flat, share, (move, quarter, *solver))
    return share


def _solve_tile(reach2: np.ndarray, r0: int, c0: int, window: tuple[int, int], s_flat: int, share: np.ndarray,
                prices: tuple) -> None:
    """The tile of ``window`` = (side, margin) whose first cell is (``r0``, ``c0``): its shares written into
    ``share`` from the LPs of the tile grown by the margin (:func:`_solve_pieces`, ``prices`` = (move, quarter,
    method, options))."""
    side, margin = window
    rows, cols = reach2.shape
    g0, g1 = max(r0 - margin, 0), min(r0 + side + margin, rows)
    h0, h1 = max(c0 - margin, 0), min(c0 + side + margin, cols)
    box = (slice(g0, g1), slice(h0, h1))
    core = np.zeros((g1 - g0, h1 - h0), bool)
    core[r0 - g0 : r0 - g0 + side, c0 - h0 : c0 - h0 + side] = True
    _solve_pieces(reach2[box], box, s_flat, cols, share, prices, keep=core)


def _solve_pieces(part: np.ndarray, box: tuple, s_flat: int, cols: int, share: np.ndarray, prices: tuple,
                  keep: np.ndarray | None = None) -> None:
    """:func:`_ew_share` on each 4-connected piece of ``part`` (the cells of a window within the map's slices
    ``box``), written into ``share[box]`` where ``keep`` (default: the piece itself); a piece's start is
    the map's ``s_flat`` where it holds it, else its first cell."""
    from scipy import ndimage  # here, not at the top: scipy.ndimage adds ~0.3 s to every CLI start
    sub_lab, n_sub = ndimage.label(part)
    sr, sc = divmod(s_flat, cols)
    r0, c0 = box[0].start, box[1].start
    for j in range(1, n_sub + 1):
        comp = sub_lab == j
        if keep is not None and not (comp & keep).any():
            continue
        inside = r0 <= sr < box[0].stop and c0 <= sc < box[1].stop and comp[sr - r0, sc - c0]
        s_loc = (sr - r0) * comp.shape[1] + (sc - c0) if inside else int(np.flatnonzero(comp)[0])
        got = _ew_share(comp, s_loc, *prices)
        mask = comp if keep is None else comp & keep
        share[box][mask] = got[mask]


def lp_axes(reach2: np.ndarray, start: int, objective: PlanTime, threshold: float = 0.75,
            window: tuple[int, int] | None = None) -> np.ndarray:
    """Lane axes where the LP bound's optimum is decisive: per cell 1 (horizontal) where the E-W share of its
    edge uses at the optimum is >= ``threshold``, 0 (vertical) where it is <= 1 - ``threshold``, -1 (free)
    elsewhere and outside ``reach2``.

    The LP is :func:`.lp_bound.lp_time_bound`'s program (the same builders, no overlap cap), solved by HiGHS's
    dual simplex without presolve through ``highspy`` (``WHOLE_SOLVER``); a straight E-W pass counts 1, a
    straight N-S pass 0, an L 1/2, a reversal or an end by its edge's axis. HiGHS is deterministic, so the same
    map gives the same axes (another HiGHS version may pick another optimal vertex). With ``window`` = (side,
    margin) the map is cut into square tiles of ``side`` cells, each tile's axes from the LP of the tile grown
    by ``margin`` cells each way (one per 4-connected piece of it; the lanes crossing the grown tile's edge end
    there), by the same solver (``WINDOW_SOLVER``), all tiles in one child process: the LP's work grows
    linearly with the map instead of faster (benchmarks/README.md, "Session 16: LP lanes at scale"); a map
    inside one tile gets the whole map's LP.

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
    window : (int, int) or None
        Tiles of ``side`` >= 1 cells a side, grown by ``margin`` >= 0 cells for their LPs; None: one LP.

    Returns
    -------
    numpy.ndarray of int8
        Shaped like ``reach2``: 1, 0 or -1 per cell (``rank_labels``'s ``force``).

    Raises
    ------
    biasedmin.ParameterError
        ``reach2`` not a 2-D mask, ``start`` not one of its cells, ``threshold`` outside (0.5, 1], ``window``
        not None nor a pair of integers side >= 1, margin >= 0; ``WHOLE_SOLVER`` or ``WINDOW_SOLVER`` not a
        known method with options its solver takes.

    Examples
    --------
    >>> import numpy as np
    >>> from biasedmin.coverage.lp_axes import lp_axes
    >>> from biasedmin.coverage.metrics import PlanTime
    >>> reach = np.ones((3, 8), bool)  # a wide rectangle: horizontal lanes, the U-turns' cells left free
    >>> lp_axes(reach, 0, PlanTime(8, 0.3, 0.3, 0.52)).tolist()[1]
    [-1, 1, 1, 1, 1, 1, 1, -1]
    >>> lp_axes(reach, 0, PlanTime(8, 0.3, 0.3, 0.52), window=(4, 2)).tolist()[1]  # two tiles, 4 columns each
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
    if window is not None and (not isinstance(window, tuple) or len(window) != 2
                               or not all(isinstance(v, (int, np.integer)) and not isinstance(v, bool) for v in window)
                               or window[0] < 1 or window[1] < 0):
        raise ParameterError(f"lp_axes: window must be None or (side >= 1, margin >= 0) integers, got {window!r}")
    move, quarter = objective.resolution / objective.speed, (math.pi / 2) / objective.turn_rate
    if window is None or _one_tile(reach2, window[0]):
        share = _ew_share(reach2, int(start), move, quarter, *_check_solver(WHOLE_SOLVER))
    else:
        # every tile's LP in one child process (Ctrl-C kills it at once), not a child per tile (~17 ms each)
        args = (reach2, int(start), move, quarter, (int(window[0]), int(window[1])), _check_solver(WINDOW_SOLVER))
        with (Job.here if int(reach2.sum()) * _VARS_PER_CELL <= SMALL_VARS else Job)(_window_share, *args) as job:
            share = job.result()
    return _axes(share, threshold)


def _one_tile(reach2: np.ndarray, side: int) -> bool:
    """Whether the cells of ``reach2`` lie in one tile of ``side`` cells a side (of the tiling from 0, 0)."""
    rr, cc = np.nonzero(reach2)
    return rr.size == 0 or (rr.min() // side == rr.max() // side and cc.min() // side == cc.max() // side)


def _axes(share: np.ndarray, threshold: float) -> np.ndarray:
    """1 where ``share`` >= ``threshold``, 0 where <= 1 - ``threshold``, -1 elsewhere (nan included)."""
    out = np.full(share.shape, -1, dtype=np.int8)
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
# the windows' LPs (:func:`lp_work` with a window; the big maps only): US_LP_WIN_CELL + US_LP_WIN_OPEN x open^2 per
# grown-tile cell. Measured (session 17, benchmarks/README.md "Session 17: LP lanes on the big offices"; windows
# 60 + 6, WINDOW_SOLVER, one process, load 5, us per grown-tile cell): the offices 72 (50k and 203k alike, 60-87 per
# tile; open share 0.34; estimate 82.7), the 32k furnished plan 70 (open 0.13; 67.6), the 24k open hall 180 (open
# 0.84; 170), arena2 141 (open 0.74; 147): within -5..+15 %, where the whole map's estimate above (for the HiGHS
# default with presolve) was 0.39-0.79x off
US_LP_WIN_CELL, US_LP_WIN_OPEN = 65.0, 150.0


# where the LP runs in a child process on the second core while the portfolio plans (the lpproc16 branch's
# design), its work overlaps the portfolio's: the planning before the rank tours then counts the larger of the two
# instead of their sum (:func:`before_tours`). False here: the LP is solved in line, after the portfolio
CONCURRENT = False


def before_tours(spent: float, work: float) -> float:
    """The counted work [us] of the planning before the rank tours: the portfolio's ``spent`` and the LP's
    ``work``, added up, or the larger of them where the LP runs concurrently (``CONCURRENT``).

    Examples
    --------
    >>> from biasedmin.coverage.lp_axes import before_tours
    >>> before_tours(2.0e6, 3.0e6)
    5000000.0
    """
    return max(spent, work) if CONCURRENT else spent + work


def lp_work(reach2: np.ndarray, window: tuple[int, int] | None = None) -> float:
    """The LP's estimated work [us] on the cells ``reach2`` (``US_LP_CELL + US_LP_OPEN x open^2`` per cell,
    ``open`` the share of cells whose 5 x 5 block lies in ``reach2``); with ``window`` (:func:`lp_axes`'s) per
    cell of every grown tile (the margins counted once per tile they are in), ``US_LP_WIN_CELL + US_LP_WIN_OPEN x
    open^2`` per cell.

    Examples
    --------
    >>> import numpy as np
    >>> from biasedmin.coverage.lp_axes import lp_work
    >>> lp_work(np.ones((1, 1000), bool))  # a corridor: no open cell
    80000.0
    >>> lp_work(np.ones((1, 1000), bool), window=(100, 10))  # 10 tiles, 8 grown by 20 cells, 2 by 10: 1180 cells
    76700.0
    """
    reach2 = np.asarray(reach2, dtype=bool)
    n = int(reach2.sum())
    if n == 0:
        return 0.0
    from scipy import ndimage  # here, not at the top: scipy.ndimage adds ~0.3 s to every CLI start
    open_share = float(ndimage.binary_erosion(reach2, np.ones((5, 5), bool)).sum()) / n
    if window is not None and not _one_tile(reach2, window[0]):
        side, margin = window
        rows, cols = reach2.shape
        n = sum(int(reach2[max(r0 - margin, 0) : r0 + side + margin, max(c0 - margin, 0) : c0 + side + margin].sum())
                for r0 in range(0, rows, side) for c0 in range(0, cols, side))
        return n * (US_LP_WIN_CELL + US_LP_WIN_OPEN * open_share ** 2)
    return n * (US_LP_CELL + US_LP_OPEN * open_share ** 2)


def window_tiles(reach2: np.ndarray, window: tuple[int, int]) -> list[tuple[int, int, int]]:
    """The tiles of :func:`lp_axes`'s ``window`` = (side, margin) whose own square holds cells of ``reach2``, in
    :func:`_window_share`'s order (row-major): (first row, first column, cells of the tile grown by the margin).

    Examples
    --------
    >>> import numpy as np
    >>> from biasedmin.coverage.lp_axes import window_tiles
    >>> window_tiles(np.ones((1, 10), bool), (4, 1))
    [(0, 0, 5), (0, 4, 6), (0, 8, 3)]
    """
    side, margin = window
    rows, cols = reach2.shape
    out = []
    for r0 in range(0, rows, side):
        for c0 in range(0, cols, side):
            if reach2[r0 : r0 + side, c0 : c0 + side].any():
                grown = reach2[max(r0 - margin, 0) : r0 + side + margin, max(c0 - margin, 0) : c0 + side + margin]
                out.append((r0, c0, int(grown.sum())))
    return out


def tiles_share(reach2: np.ndarray, s_flat: int, objective: PlanTime, window: tuple[int, int],
                tiles: list[tuple[int, int, int]], take: Callable[[], int | None]) -> np.ndarray:
    """:func:`_window_share` for the tiles whose indices into ``tiles`` (:func:`window_tiles`) ``take()`` hands
    out, one at a time, until it returns None: the E-W shares of those tiles' own cells, nan elsewhere. Each
    tile's LP is the one :func:`_window_share` solves for it (the same builders, solver and start), so the shares
    of a partition of the tiles, put together, are :func:`_window_share`'s bit for bit: which process solves which
    tile changes nothing (:class:`TiledLP`)."""
    move, quarter = objective.resolution / objective.speed, (math.pi / 2) / objective.turn_rate
    share = np.full(reach2.shape, np.nan)
    while (i := take()) is not None:
        r0, c0, _ = tiles[i]
        _solve_tile(reach2, r0, c0, window, s_flat, share, (move, quarter, *WINDOW_SOLVER))
    return share


class TiledLP:
    """:func:`lp_axes` with ``window`` solved by two processes on the two cores: the tiles (:func:`window_tiles`)
    are queued on a pipe (their indices, 4 bytes each: a pipe's reads of at most ``PIPE_BUF`` bytes are atomic,
    so each tile is taken once), a child process (:class:`._lp_solve.Job`) takes them from now on; :meth:`help`
    starts a second child that takes the rest alongside it (where the parent would otherwise wait); :meth:`result`
    waits for both and puts their shares together: :func:`lp_axes`'s axes bit for bit, whichever process solved
    which tile. A KeyboardInterrupt (or any exception) while waiting kills both children (:class:`.Job`);
    :meth:`cancel` kills them too. Without fork both run in-process in :meth:`result`, the first taking all tiles.

    Examples
    --------
    >>> import numpy as np
    >>> from biasedmin.coverage.lp_axes import TiledLP, lp_axes
    >>> from biasedmin.coverage.metrics import PlanTime
    >>> reach, obj = np.ones((3, 8), bool), PlanTime(8, 0.3, 0.3, 0.52)
    >>> lp = TiledLP(reach, 0, obj, 0.75, (4, 2))
    >>> lp.help()
    >>> np.array_equal(lp.result(), lp_axes(reach, 0, obj, window=(4, 2)))
    True
    """

    def __init__(self, reach2: np.ndarray, s_flat: int, objective: PlanTime, threshold: float,
                 window: tuple[int, int]) -> None:
        self.tiles = window_tiles(reach2, window)
        self.threshold = threshold
        self._args = (reach2, s_flat, objective, window, self.tiles)
        self._fd = -1
        self.jobs: list = []
        if 4 * len(self.tiles) > _PIPE_TILES:  # more than a pipe holds unread: one child takes them all
            self.jobs.append(Job(tiles_share, *self._args, _Take(None, len(self.tiles))))
            return
        read_fd, write_fd = os.pipe()
        try:
            os.write(write_fd, b"".join(struct.pack("<I", i) for i in range(len(self.tiles))))
        finally:
            os.close(write_fd)  # the readers see the end of the queue once it is empty
        self._fd = read_fd
        self.jobs.append(Job(tiles_share, *self._args, _Take(read_fd)))

    def help(self) -> None:
        """Start the second child on the tiles still queued (nothing where there is no queue)."""
        if self._fd >= 0 and len(self.jobs) == 1:
            self.jobs.append(Job(tiles_share, *self._args, _Take(self._fd)))

    def result(self) -> np.ndarray:
        """The axes (:func:`lp_axes`'s with the window): waits for the children; their errors re-raised."""
        try:
            shares = [job.result() for job in self.jobs]
        finally:
            self.cancel()
        share = shares[0]
        for other in shares[1:]:
            share = np.where(np.isnan(share), other, share)  # each cell is in one tile's own square
        return _axes(share, self.threshold)

    def cancel(self) -> None:
        """Kill the children (where running) and close the queue. Idempotent."""
        for job in self.jobs:
            job.cancel()
        if self._fd >= 0:
            os.close(self._fd)
            self._fd = -1

    def __enter__(self) -> TiledLP:
        return self

    def __exit__(self, *exc: object) -> None:
        self.cancel()


# the tile indices a pipe holds before its writer blocks (Linux: 64 KiB; 16k tiles, far more than the maps have)
_PIPE_TILES = 65536


class _Take:
    """The next tile index from the queue ``fd`` (None at its end); without a queue (``fd`` None) 0 .. n - 1."""

    def __init__(self, fd: int | None, n: int = 0) -> None:
        self.fd, self.left = fd, iter(range(n))

    def __call__(self) -> int | None:
        if self.fd is None:
            return next(self.left, None)
        got = os.read(self.fd, 4)
        return struct.unpack("<I", got)[0] if len(got) == 4 else None
