"""Turn a model (Graph or GridMap) into the flat arrays the compiled kernels take."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ...graph import Graph
from ...grid import DIRECTIONS, GridMap


def _frozen(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


# Every array of a topology is read-only, as a Graph's own arrays are: the kernels then see the same types
# for graphs and grids and are compiled once for both (a writable and a read-only array are two numba types)
_EMPTY_I64 = _frozen(np.zeros(1, dtype=np.int64))
_EMPTY_I32 = _frozen(np.zeros(0, dtype=np.int32))
_EMPTY_F64 = _frozen(np.zeros(0, dtype=np.float64))
_EMPTY_U8 = _frozen(np.zeros(0, dtype=np.uint8))
_NO_OFFS = _frozen(np.zeros(8, dtype=np.int64))
_NO_COSTS = _frozen(np.zeros(8, dtype=np.float64))


class Topology(NamedTuple):
    """Kernel arguments ``(is_grid, indptr, indices, weights, moves, offs, costs)``."""

    is_grid: bool
    indptr: np.ndarray
    indices: np.ndarray
    weights: np.ndarray
    moves: np.ndarray
    offs: np.ndarray
    costs: np.ndarray


def move_offsets(cols: int) -> np.ndarray:
    """Flat-index offsets of the eight moves ``DIRECTIONS`` (N, E, S, W, NE, SE, SW, NW) on rows of ``cols``
    cells: cell ``(r, c)`` is state ``r * cols + c``, so move ``(dr, dc)`` adds ``dr * cols + dc``.

    The one place the kernels' side computes the state index of a grid (the compiled kernels use its
    unsigned form, :func:`._common.grid_steps`).

    Examples
    --------
    >>> from biasedmin.engines.numba.topology import move_offsets
    >>> move_offsets(10).tolist()
    [-10, 1, 10, -1, -9, 11, 9, -11]
    """
    return _frozen((DIRECTIONS[:, 0] * cols + DIRECTIONS[:, 1]).astype(np.int64))


def topology(model: Graph | GridMap, reverse: bool = False) -> Topology:
    """Kernel topology of a model; ``reverse`` gives who-reads-whom (the same on undirected models)."""
    if isinstance(model, Graph):
        g = model.reverse() if reverse else model
        return Topology(False, g.indptr, g.indices, g.weights, _EMPTY_U8, _NO_OFFS, _NO_COSTS)
    if isinstance(model, GridMap) and (model.ndim != 2 or model.costs is not None):
        # n-D grids and cost maps: the CSR topology of its state graph (same flat states, per-move weights; undirected)
        g = model.state_graph()
        return Topology(False, g.indptr, g.indices, g.weights, _EMPTY_U8, _NO_OFFS, _NO_COSTS)
    if isinstance(model, GridMap):
        offs = move_offsets(model.shape[1])
        moves = model.moves.ravel()
        if moves.flags.writeable:
            moves = _frozen(moves.view())
        return Topology(True, _EMPTY_I64, _EMPTY_I32, _EMPTY_F64, moves, offs,
                        _frozen(np.array(model.step_costs, dtype=np.float64)))
    raise TypeError(f"expected a Graph or GridMap, got {type(model).__name__}")


def n_states(model: Graph | GridMap) -> int:
    """Length of the flat state vector (nodes of a graph, all cells of a grid)."""
    return model.n_nodes if isinstance(model, Graph) else int(np.prod(model.shape))
