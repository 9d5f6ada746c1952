"""The rank tours' and region tours' plans: the ordered ranks (:class:`RankOrder`), the walked tour
(:class:`Tour`) and a spliced tour's record (:class:`Splice`); and what a pass over the kept plan did
(:class:`PassInfo`, extended by :class:`.reorder.ReorderInfo` and :class:`.shortcut.ShortcutInfo`).

:mod:`._tour_kernels` makes and reorders a :class:`RankOrder` and walks it; :mod:`.rank_tour` and
:mod:`.sweeps` turn the walks into :class:`Tour` objects, and the planner reads them (their path and targets,
the splice to replay with the full field). None of them is public API: the planner's result is
:class:`~biasedmin.coverage.CoveragePlan`. They compare by identity (``eq=False``: their fields are arrays);
copies with a field changed are made with :func:`dataclasses.replace`, which shares the other fields' arrays.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

__all__ = ["RankOrder", "Tour", "Splice", "PassInfo"]


@dataclass(eq=False)
class RankOrder:
    """Ranks (straight lanes of cells) and the order and orientations they are swept in.

    Attributes
    ----------
    ptr : numpy.ndarray of int64, shape (R + 1,)
        Rank ``r``'s cells are ``cells[ptr[r]:ptr[r + 1]]``.
    cells : numpy.ndarray of int64
        Flat cells of all ranks, rank after rank, each rank in its forward direction.
    axes : numpy.ndarray of int64, shape (R,)
        Each rank's axis: 0 vertical (forward S), 1 horizontal (forward E).
    tour : numpy.ndarray of int64
        The ranks in the order they are swept (empty: not ordered yet).
    ori : numpy.ndarray of int64
        Each swept rank's orientation, 0 forward, 1 reversed (same length as ``tour``).
    min_ranks : int
        The fewest ranks of the labelling (the minimum cut's size); 0 where not known (a region's ranks).
    C : numpy.ndarray of int64, optional
        The dense cost matrix of the oriented ranks (``2 R + 1`` rows: the last is the start); None where
        the local matrix ``sp`` is used (or none was made).
    sp : tuple, optional
        The local cost matrix (:func:`._tour_kernels.local_matrix`); None: the dense one.
    pool : (numpy.ndarray, numpy.ndarray), optional
        The final order and the last orders the search kept, as rows of tours and orientations
        (:func:`._tour_kernels.reorder`); None before any search, and on a kept tour (dropped with ``C`` and
        ``sp``: they are the big arrays).

    Examples
    --------
    >>> import numpy as np
    >>> from biasedmin.coverage import _tour_kernels as RT
    >>> from biasedmin.coverage.tour_plan import RankOrder
    >>> i64 = lambda v: np.array(v, dtype=np.int64)
    >>> order = RankOrder(ptr=i64([0, 3, 6]), cells=i64([0, 1, 2, 3, 4, 5]), axes=i64([1, 1]),
    ...                   tour=i64([0, 1]), ori=i64([0, 1]))  # two rows of a 2 x 3 map, east then west
    >>> order.ranks
    2
    >>> path, targets, _ = RT.walk(np.ones((2, 3), bool), 0, order, (1, 2))
    >>> path.tolist(), targets.tolist()
    ([0, 1, 2, 5, 4, 3], [1, 5])
    """

    ptr: np.ndarray
    cells: np.ndarray
    axes: np.ndarray
    tour: np.ndarray
    ori: np.ndarray
    min_ranks: int = 0
    C: np.ndarray | None = None
    sp: tuple | None = None
    pool: tuple[np.ndarray, np.ndarray] | None = None

    @property
    def ranks(self) -> int:
        """R, the number of ranks."""
        return int(self.axes.size)


@dataclass(frozen=True, eq=False)
class Splice:
    """How a spliced tour was made: one planner's plan cut, the rest planned by another.

    Attributes
    ----------
    kind : str
        ``"incremental"`` or ``"paper"``: a rank tour cut after a sweep, the rest planned by the incremental
        planner or the paper's procedure; ``"paper first"``: the paper's plan cut after a target, the rest a
        rank tour.
    cut : int
        The first part is the tour's ``path[:cut]``.
    n_targets : int
        The first part's targets: the tour's ``targets[:n_targets]``.
    weights : dict, optional
        The incremental planner's weighting of the rest (kind ``"incremental"``).
    suffix : object, optional
        The rest's plan as the planner made it (kinds ``"incremental"`` and ``"paper"``: a ``KernelPlan``; the
        full-field replay replays its rooms).

    Examples
    --------
    >>> from biasedmin.coverage.tour_plan import Splice
    >>> s = Splice("paper first", cut=40, n_targets=6)
    >>> s.rank_tour_first, s.weights is None
    (False, True)
    """

    kind: str
    cut: int
    n_targets: int
    weights: dict | None = None
    suffix: Any = None

    @property
    def rank_tour_first(self) -> bool:
        """True where the rank tour is the first part (kinds ``"incremental"``, ``"paper"``)."""
        return self.kind != "paper first"


@dataclass(eq=False)
class Tour:
    """A rank order walked: the coverage path of a rank tour or region tour.

    Attributes
    ----------
    order : RankOrder
        The ranks and their order (on a kept tour without its cost matrices and pool).
    path : numpy.ndarray of int64
        Flat cells of the walk, the start first.
    targets : numpy.ndarray of int64
        The first cell of each swept span (a spliced tour: the first part's, then the rest's).
    turn_cost : (int, int)
        The transits' quarter and half turn costs in moves the walk was made with.
    turns : int, optional
        The path's turns (rank tours: the search's decisions read them); None where not counted.
    local : bool
        Ordered on the local cost matrix (the big maps' rank tours).
    splice : Splice, optional
        A spliced tour's record; None for a plain walk.
    regions : int, optional
        Region tours: the number of regions; None for rank tours.
    polished : bool
        Region tours: the order straightened across the regions (:meth:`.sweeps.RegionTour.polish`).
    lanes : bool
        Rank tours: its labelling had lane axes forced by the LP bound's optimum (:func:`.lp_axes.lp_axes`).

    Examples
    --------
    >>> import numpy as np
    >>> from biasedmin.coverage.tour_plan import RankOrder, Tour
    >>> i64 = lambda v: np.array(v, dtype=np.int64)
    >>> order = RankOrder(i64([0, 3, 6]), i64([0, 1, 2, 3, 4, 5]), i64([1, 1]), i64([0, 1]), i64([0, 1]))
    >>> tour = Tour(order, path=i64([0, 1, 2, 5, 4, 3]), targets=i64([1, 5]), turn_cost=(1, 2))
    >>> tour.ranks, tour.splice is None, tour.polished
    (2, True, False)
    """

    order: RankOrder
    path: np.ndarray
    targets: np.ndarray
    turn_cost: tuple[int, int]
    turns: int | None = None
    local: bool = False
    splice: Splice | None = None
    regions: int | None = None
    polished: bool = False
    lanes: bool = False

    @property
    def ranks(self) -> int:
        """R, the number of ranks of its order."""
        return self.order.ranks


@dataclass
class PassInfo:
    """What a pass over the kept plan did: T of the path given and of the path returned [s], and its counted
    work [us] (the planning budget's unit).

    Examples
    --------
    >>> from biasedmin.coverage.tour_plan import PassInfo
    >>> PassInfo(before=10.0, after=9.5).work
    0.0
    """

    before: float
    after: float
    work: float = 0.0
