"""Nav2 costmaps: the cell values, NavFn's traversal cost and the inflation layer, as arrays.

Nav2 (``nav2_costmap_2d/cost_values.hpp``) stores one byte per cell: 0 free, 1-252 increasingly costly,
253 inscribed-inflated obstacle (the robot's centre there means a collision), 254 lethal obstacle, 255 no
information. Two of Nav2's rules are reproduced here, each from its source:

- :func:`navfn_cost` -- ``NavFn::setCostmap`` (``nav2_navfn_planner/src/navfn.cpp``): a value ``v < 253``
  costs ``int(COST_NEUTRAL + COST_FACTOR * v)`` = ``int(50 + 0.8 v)`` per cell (capped at 253); 253 and 254
  are obstacles; 255 is an obstacle, or costs 253 where unknown space is allowed (``allow_unknown``). NavFn
  also walls off the map's outer ring; that is left to the caller.
- :func:`inflate` -- the inflation layer's ``computeCost`` (``inflation_layer.hpp``): at Euclidean distance
  ``d`` (cells) from the nearest lethal cell, 254 at ``d = 0``, 253 while ``d * resolution <=
  inscribed_radius``, else ``int(252 * exp(-cost_scaling_factor * (d * resolution - inscribed_radius)))``,
  for cells within ``ceil(inflation_radius / resolution)`` cells (``Costmap2D::cellDistance``); a cell keeps
  the larger of its own value and the inflated one. Distances are exact Euclidean distance transforms
  (``scipy.ndimage.distance_transform_edt``), which Nav2's wave-front propagation approximates.

The float costs of :func:`navfn_cost` are what :mod:`biasedmin.mcp` (``MCP_Geometric``) and the solvers take.

Examples
--------
>>> import numpy as np
>>> from biasedmin import costmap
>>> values = np.zeros((1, 7), dtype=np.uint8)
>>> values[0, 0] = costmap.LETHAL
>>> costmap.inflate(values, resolution=0.05, inflation_radius=0.2, inscribed_radius=0.05).tolist()
[[254, 253, 152, 92, 56, 0, 0]]
>>> costmap.navfn_cost(np.array([0, 100, 252, 253, 254, 255])).tolist()
[50.0, 130.0, 251.0, inf, inf, 253.0]
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .errors import MapFormatError, ParameterError

__all__ = ["FREE", "INSCRIBED", "LETHAL", "NO_INFORMATION", "COST_NEUTRAL", "COST_FACTOR", "navfn_cost", "inflate"]

FREE, INSCRIBED, LETHAL, NO_INFORMATION = 0, 253, 254, 255
COST_NEUTRAL, COST_FACTOR = 50, 0.8  # NavFn's translation of costmap values into cell costs


def _values(values: Any) -> np.ndarray:
    arr = np.asarray(values)
    if arr.ndim == 0 or arr.size == 0:
        raise MapFormatError(f"a costmap must be a non-empty array, got shape {arr.shape}")
    if arr.dtype.kind not in "iu" or arr.min() < 0 or arr.max() > 255:
        raise MapFormatError("costmap values must be integers 0-255 (Nav2's cost_values.hpp), got "
                             f"dtype {arr.dtype}, range {arr.min()}-{arr.max()}")
    return arr.astype(np.uint8)


def navfn_cost(values: Any, allow_unknown: bool = True) -> np.ndarray:
    """Cell costs NavFn plans with, from Nav2 costmap values (inf = never entered).

    Parameters
    ----------
    values : array_like of int, 0-255
    allow_unknown : bool
        Unknown cells (255) cost 253 (Nav2's default ``allow_unknown: true``) instead of being obstacles.

    Returns
    -------
    ndarray of float64, the shape of ``values``

    Examples
    --------
    >>> navfn_cost([[0, 253, 255]], allow_unknown=False).tolist()
    [[50.0, inf, inf]]
    """
    v = _values(values).astype(np.int64)
    cost = np.full(v.shape, np.inf)
    ok = v < INSCRIBED
    cost[ok] = np.minimum(np.floor(COST_NEUTRAL + COST_FACTOR * v[ok]), LETHAL - 1)
    if allow_unknown:
        cost[v == NO_INFORMATION] = LETHAL - 1
    return cost


def inflate(values: Any, resolution: float, inflation_radius: float = 0.55, inscribed_radius: float = 0.0,
            cost_scaling_factor: float = 10.0, inflate_unknown: bool = False,
            inflate_around_unknown: bool = False) -> np.ndarray:
    """Nav2's inflation layer over a costmap: the exponential decay around every lethal cell.

    Parameters
    ----------
    values : array_like of int, 0-255
        The costmap before inflation (its lethal cells, 254, are the obstacles inflated).
    resolution : float
        Metres per cell.
    inflation_radius : float
        Metres around a lethal cell that get a cost (Nav2's default 0.55).
    inscribed_radius : float
        The robot's inscribed radius in metres: 253 within it.
    cost_scaling_factor : float
        The decay rate per metre (Nav2's default 10).
    inflate_unknown : bool
        An unknown cell (255) takes any inflated cost above 0; by default only 253 and 254 replace it
        (Nav2's ``updateCosts``).
    inflate_around_unknown : bool
        Unknown cells are inflated around as lethal ones are.

    Returns
    -------
    ndarray of uint8, the shape of ``values``

    Examples
    --------
    >>> import numpy as np
    >>> grid = np.zeros((3, 3), dtype=np.uint8)
    >>> grid[1, 1] = 254
    >>> inflate(grid, resolution=0.1, inflation_radius=0.15).tolist()
    [[61, 92, 61], [92, 254, 92], [61, 92, 61]]
    """
    v = _values(values)
    res = _positive(resolution, "resolution")
    radius = _non_negative(inflation_radius, "inflation_radius")
    inscribed = _non_negative(inscribed_radius, "inscribed_radius")
    scale = _non_negative(cost_scaling_factor, "cost_scaling_factor")
    lethal = (v == LETHAL) | ((v == NO_INFORMATION) if inflate_around_unknown else False)
    if not lethal.any():
        return v.copy()
    from scipy import ndimage  # here, not at the top: scipy.ndimage adds ~0.3 s to every CLI start
    d = ndimage.distance_transform_edt(~lethal)  # cells from the nearest lethal cell
    within = d <= math.ceil(radius / res)
    out = np.zeros(v.shape, dtype=np.float64)
    decay = within & (d * res > inscribed)
    out[decay] = np.floor((INSCRIBED - 1) * np.exp(-scale * (d[decay] * res - inscribed)))
    out[within & (d * res <= inscribed)] = INSCRIBED
    out[lethal] = LETHAL
    out = out.astype(np.uint8)
    merged = np.maximum(v, out)
    unknown = v == NO_INFORMATION
    takes = unknown & ((out > FREE) if inflate_unknown else (out >= INSCRIBED))
    merged[takes] = out[takes]
    return merged


def _positive(value: Any, name: str) -> float:
    v = float(value)
    if not (math.isfinite(v) and v > 0):
        raise ParameterError(f"{name} must be a finite number > 0, got {value!r}")
    return v


def _non_negative(value: Any, name: str) -> float:
    v = float(value)
    if not (math.isfinite(v) and v >= 0):
        raise ParameterError(f"{name} must be a finite number >= 0, got {value!r}")
    return v
