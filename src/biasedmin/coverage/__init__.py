"""Complete coverage for cleaning robots with biased min-consensus (Zhang & Li 2017, Sec. V).

The paper's procedure: on the grid of free cells the *uncovered* cells are the leaders (state 0, set S1)
and the covered ones followers; BMC settles to the distance to the nearest uncovered cell; the robot follows
parents (argmin neighbours) to that cell, every cell it passes leaves S1, and this repeats until S1 is
empty. :class:`CoveragePlanner` (and its shortcut :func:`cover`) runs it as a planner; :func:`coverage_metrics`
measures a path with the metrics of the coverage literature.

Modules: ``config`` (:class:`CoverageConfig`), ``planner`` (:class:`CoveragePlanner`, :func:`cover`),
``incremental`` (the compiled planner's workspace, rooms and home field), ``portfolio`` (weightings and
sinks), ``rank_tour`` (rank tours and splices), ``tour_plan`` (the tours' results: ranks and their order, the walked
tour, its splice), ``sweeps`` (region tours, lane covers and the lower bound on
T), ``forced`` (revisits every complete walk must make), ``transits`` (turn-priced transits), ``reorder`` and
``shortcut`` (passes over the kept plan: its pieces re-ordered, its redundant stretches dropped), ``lp_bound``
(:func:`lp_time_bound`, an LP lower bound on T of any complete walk), ``lp_capped`` (a walk under an overlap cap:
LP rounding with a move priced above its time), ``paper`` (the
full-field procedure), ``metrics``, and the compiled kernels ``_kernels``, ``_tour_kernels`` and
``_shortcut_kernels``.

Examples
--------
>>> import numpy as np, biasedmin as bm
>>> grid = bm.GridMap(np.ones((4, 6), bool), connectivity=4)
>>> plan = bm.cover(grid, (0, 0))
>>> plan.metrics["coverage_ratio"], plan.metrics["moves"], plan.metrics["moves_lower_bound"]
(1.0, 23, 23)
"""

from .config import CoverageConfig
from .lp_bound import LPBound, lp_time_bound
from .metrics import configuration_space, coverage_metrics, turn_profile
from .planner import FIELDS, POLICIES, CoveragePlan, CoveragePlanner, cover

__all__ = ["cover", "CoveragePlan", "CoveragePlanner", "CoverageConfig", "coverage_metrics", "turn_profile",
           "configuration_space", "POLICIES", "FIELDS", "lp_time_bound", "LPBound"]
