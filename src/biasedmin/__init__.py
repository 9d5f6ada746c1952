"""biasedmin: the biased min-consensus protocol and its uses (shortest paths, mazes, coverage).

Leaders (destinations) hold ``x_i = 0``; every follower obeys
``eps * dx_i/dt = -x_i + min_{j in N(i)} (x_j + w_ij)``; the equilibrium is the distance to the nearest
destination and following argmin neighbours (parents) traces shortest paths.

Examples
--------
>>> import biasedmin as bm
>>> g, dest = bm.datasets.paper_graph()
>>> field = bm.solve(g, dest)
>>> float(field.distances[9])
7.0
"""

from __future__ import annotations

# _interrupt first: while the ``biasedmin`` command imports, Ctrl-C exits 130 with one line (see there)
from . import _interrupt, datasets, io, protocol  # noqa: F401
from .consensus import Consensus
from .coverage import CoveragePlan, cover, coverage_metrics
from .errors import (
    BiasedMinError,
    ConvergenceError,
    DestinationError,
    GraphError,
    MapFormatError,
    OutputError,
    ParameterError,
    UnreachableError,
)
from .field import DistanceField
from .graph import Graph
from .grid import GridMap
from .iterate import ConvergenceWarning, IterationResult, iterate
from .simulate import StepSizeWarning, Trajectory, simulate
from .solve import solve

__version__ = "0.1.0"

__all__ = [
    "BiasedMinError", "ConvergenceError", "DestinationError", "GraphError", "MapFormatError", "OutputError",
    "ParameterError", "UnreachableError", "DistanceField", "Graph", "GridMap", "IterationResult",
    "ConvergenceWarning", "StepSizeWarning", "Trajectory", "datasets", "io", "iterate", "protocol", "simulate",
    "solve", "cover", "CoveragePlan", "coverage_metrics",
]
__all__ += ["Consensus"]
