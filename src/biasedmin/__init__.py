"""biasedmin: the biased min-consensus protocol and its uses (shortest paths, mazes, coverage).

Leaders (destinations) hold ``x_i = 0``; every follower obeys
``eps * dx_i/dt = -x_i + min_{j in N(i)} (x_j + w_ij)``; the equilibrium is the distance to the nearest
destination and following argmin neighbours (parents) traces shortest paths.

Models
------
Graph               -- a weighted graph in CSR form (from_edges, from_scipy, from_networkx)
GridMap             -- an occupancy grid (from_image, from_ros, from_movingai); states index every cell

Solving and running the protocol
--------------------------------
solve               -- the equilibrium: distances to the nearest destination, as a DistanceField
solve_many          -- many independent solves of one model (start/goal pairs), on one process or Dask
DistanceField       -- what solve returns: distances, parents, path, all_paths
simulate            -- the continuous-time dynamics integrated and sampled, as a Trajectory
Trajectory          -- what simulate returns: times, states, residuals
iterate             -- discrete-time rounds under a schedule, as an IterationResult
IterationResult     -- what iterate returns: final states, rounds, convergence
Consensus           -- a stateful network that keeps running while the graph and the links change
Faults              -- imperfect links for iterate and Consensus: gaps, delays, loss, noise
SimulateOptions     -- simulate's rarely changed knobs: tolerances, switch substeps, settling, progress

Coverage
--------
cover               -- a coverage path over a GridMap, as a CoveragePlan (the shortcut of CoveragePlanner)
CoveragePlanner     -- the coverage planner: CoveragePlanner(grid, config).plan(start)
CoverageConfig      -- the robot's figures and the planner's tuning, validated once
CoveragePlan        -- what cover returns: path, covered cells, metrics
coverage_metrics    -- the metrics of a coverage path

Errors and warnings
-------------------
BiasedMinError      -- base of every error biasedmin raises on purpose (a ValueError)
GraphError          -- a malformed graph
MapFormatError      -- a map, image, scenario or YAML file that cannot be read
DestinationError    -- bad destinations, sources or cells
ParameterError      -- a numeric or option argument out of range
UnreachableError    -- a node that reaches no destination
ConvergenceError    -- a run that did not converge within its budget
OutputError         -- an output that cannot be written
ConvergenceWarning  -- a run stopped at its budget before reaching its fixed point
StepSizeWarning     -- a fixed step beyond the stability limit was clamped
ScaleOutWarning     -- a Dask plan that one process would run faster (estimated before it starts)

Modules
-------
datasets            -- the paper's graph and maze, generated mazes and floor plans, shipped maps
io                  -- readers and writers for every supported format
protocol            -- the paper's equations: right-hand side, residual, parents, bounds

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
from .coverage import CoverageConfig, CoveragePlan, CoveragePlanner, cover, coverage_metrics
from .errors import (
    BiasedMinError,
    ConvergenceError,
    ConvergenceWarning,
    DestinationError,
    GraphError,
    MapFormatError,
    OutputError,
    ParameterError,
    ScaleOutWarning,
    StepSizeWarning,
    UnreachableError,
)
from .field import DistanceField
from .graph import Graph
from .grid import GridMap
from .iterate import IterationResult, iterate
from .options import Faults, SimulateOptions
from .simulate import Trajectory, simulate
from .solve import solve
from .solve_many import solve_many

__version__ = "0.1.0"

__all__ = [
    "Graph", "GridMap",
    "solve", "solve_many", "DistanceField", "simulate", "Trajectory", "iterate", "IterationResult", "Consensus",
    "Faults", "SimulateOptions",
    "cover", "CoveragePlanner", "CoverageConfig", "CoveragePlan", "coverage_metrics",
    "BiasedMinError", "GraphError", "MapFormatError", "DestinationError", "ParameterError", "UnreachableError",
    "ConvergenceError", "OutputError", "ConvergenceWarning", "StepSizeWarning", "ScaleOutWarning",
    "datasets", "io", "protocol",
]
