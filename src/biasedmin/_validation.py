"""The one validation path: every entry point turns user input into canonical form here, before any work.

As scipy.sparse.csgraph's ``validate_graph``, :func:`validate` is the first call of every public routine
that takes a model and destinations (``solve``, ``simulate``, ``iterate``, ``Consensus``; ``cover`` and the
Dask engine check their cells with the same :func:`~biasedmin.grid.check_cells`). It checks that the model
is a :class:`~biasedmin.Graph` or :class:`~biasedmin.GridMap` (both validated once, on construction) and turns
the destinations into the canonical flat leader mask over the model's state index. One error class per kind
of error: a bad model -> :class:`~biasedmin.BiasedMinError`, bad destinations or cells ->
:class:`~biasedmin.DestinationError`, bad numbers and options (connectivity included) ->
:class:`~biasedmin.ParameterError`.

Examples
--------
>>> import biasedmin as bm
>>> from biasedmin._validation import validate
>>> g, dest = bm.datasets.paper_graph()
>>> model, leaders = validate(g, dest)
>>> leaders.shape, int(leaders.sum())
((10,), 1)
"""

from __future__ import annotations

import math
import secrets
from typing import Any, NamedTuple

import numpy as np

from .errors import BiasedMinError, DestinationError, ParameterError
from .graph import Graph
from .grid import GridMap, check_cells, check_connectivity, parse_cells

__all__ = ["Model", "Problem", "validate", "check_model", "check_cells", "check_connectivity", "leaders_mask",
           "node_index", "state_shape", "positive", "seed_int", "initial_states"]

Model = Graph | GridMap


class Problem(NamedTuple):
    """A validated model and its destinations as a flat boolean leader mask (length ``model.n_states``)."""

    model: Model
    leaders: np.ndarray


def validate(model: Any, destinations: Any) -> Problem:
    """Check a model and its destinations once; return them in canonical form (see the module docstring)."""
    model = check_model(model)
    return Problem(model, leaders_mask(model, destinations))


def check_model(model: Any) -> Model:
    if isinstance(model, (Graph, GridMap)):
        return model
    raise BiasedMinError(f"expected a biasedmin Graph or GridMap, got {type(model).__name__}")


def state_shape(model: Model) -> tuple[int, ...]:
    return model.state_shape


def node_index(model: Model, node: Any, what: str = "node") -> int:
    """Flat state index of one node id (Graph), label (labelled Graph) or (row, col) cell (GridMap), validated."""
    if isinstance(model, Graph):
        if model.labels is not None:
            i = model.node_id(node)
            if i is None:
                raise DestinationError(f"{what} {node!r} is not a node of the graph (its nodes are the networkx "
                                       f"labels, e.g. {model.labels[0]!r})")
            return i
        if isinstance(node, (bool, np.bool_)) or not isinstance(node, (int, np.integer)):
            if isinstance(node, (tuple, list, np.ndarray)) and len(node) == 2:
                raise DestinationError(f"{what} {_show(node)} looks like a (row, col) cell: cells are for grids; a "
                                       "Graph takes node ids")
            raise DestinationError(f"{what} must be an integer node id, got {node!r}")
        i = int(node)
        if not 0 <= i < model.n_nodes:
            raise DestinationError(f"{what} {i} is out of range: the graph has nodes 0..{model.n_nodes - 1}")
        return i
    return model.state_index(model.check_cell(node, what))


def _show(node: Any) -> str:
    return repr(tuple(np.asarray(node).tolist())) if isinstance(node, np.ndarray) else repr(node)


def leaders_mask(model: Model, destinations: Any) -> np.ndarray:
    """Flat boolean leader mask from an id, ids, a boolean mask, or (row, col) cells on a grid.

    On a labelled graph (:attr:`Graph.labels`) ids are labels. A (row, col) pair or a (k, 2) array on a
    graph is refused: cells are for grids.
    """
    n = model.n_states
    shape = model.state_shape
    if destinations is None:
        raise DestinationError("no destinations given: BMC needs at least one leader")
    if (isinstance(model, Graph) and model.labels is not None
            and not (isinstance(destinations, np.ndarray) and destinations.dtype == bool)):
        return _mask_of(model, n, labels_of(model, destinations))
    if (isinstance(model, GridMap) and isinstance(destinations, list) and 0 < len(destinations) <= 256
            and all(type(d) is tuple and len(d) == 2 for d in destinations)):
        # the common call, a few (row, col) cells: checked one by one without building object arrays
        # (the general path below costs ~20 us, as much as solving a 2,000-cell map)
        mask = np.zeros(n, dtype=bool)
        for d in destinations:
            r, c = model.check_cell(d, "destination")
            mask[model.state_index((r, c))] = True
        return mask
    try:
        arr = np.asarray(destinations) if not isinstance(destinations, (list, tuple)) or destinations else None
    except (TypeError, ValueError):  # ragged nesting such as [[0, 1], [2]]
        raise DestinationError(f"destinations must be ids, (row, col) cells or a boolean mask, got "
                               f"{destinations!r}") from None
    if arr is not None and arr.dtype == bool:
        if arr.shape != shape:
            raise DestinationError(f"destination mask has shape {arr.shape}, expected {shape}")
        mask = arr.ravel().copy()
        if isinstance(model, GridMap):
            blocked = mask & ~model.free.ravel()
            if blocked.any():
                cell = model.cell_of(np.flatnonzero(blocked)[0])
                raise DestinationError(f"destination {cell} is on an obstacle")
        if not mask.any():
            raise DestinationError("no destinations given: BMC needs at least one leader")
        return mask
    return _mask_of(model, n, _iter_nodes(model, destinations))


def _mask_of(model: Model, n: int, nodes: list) -> np.ndarray:
    """Flat leader mask of ``nodes`` (ids, labels or cells, each checked by :func:`node_index`)."""
    mask = np.zeros(n, dtype=bool)
    for v in nodes:
        mask[node_index(model, v, "destination")] = True
    if not mask.any():
        raise DestinationError("no destinations given: BMC needs at least one leader")
    return mask


def _iter_nodes(model: Model, items: Any) -> list:
    if isinstance(model, Graph):
        if model.labels is not None:
            return labels_of(model, items)
        if isinstance(items, (int, np.integer)) and not isinstance(items, (bool, np.bool_)):
            return [items]
        try:
            arr = np.asarray(items)
        except (TypeError, ValueError):
            raise DestinationError(f"destinations must be node ids, got {items!r}") from None
        if arr.ndim >= 2 or (arr.ndim == 1 and any(isinstance(v, (tuple, list, np.ndarray)) for v in items)):
            raise DestinationError(f"destinations {items!r} look like (row, col) cells: cells are for grids; a "
                                   "Graph takes node ids (a list or 1-D array of ints)")
        try:
            return [int(v) if isinstance(v, (np.integer,)) else v for v in arr.ravel().tolist()]
        except Exception:  # noqa: BLE001
            raise DestinationError(f"destinations must be node ids, got {items!r}") from None
    return parse_cells(items, "destinations", model.ndim)


def labels_of(model: Graph, items: Any) -> list:
    """Destinations of a labelled graph: one label, or an iterable of labels (node_index checks each)."""
    if model.node_id(items) is not None:
        return [items]
    if isinstance(items, tuple) and model.labels and isinstance(model.labels[0], tuple):
        return [items]  # a tuple on a graph of tuple labels is one (unknown) label: node_index names it whole
    if isinstance(items, (str, bytes)) or not hasattr(items, "__iter__"):
        raise DestinationError(f"destination {items!r} is not a node of the graph (its nodes are the networkx "
                               f"labels, e.g. {model.labels[0]!r})")
    return list(items)


def positive(value: Any, name: str, allow_zero: bool = False) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(f"{name} must be a number, got {value!r}") from None
    if not math.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        need = ">= 0" if allow_zero else "> 0"
        raise ParameterError(f"{name} must be a finite number {need}, got {value!r}")
    return v


def seed_int(seed: Any) -> int:
    """A seed as a non-negative int; None draws fresh entropy from the operating system, as numpy's
    ``default_rng(None)`` does (each call a different run; a given integer seed repeats bit for bit)."""
    if seed is None:
        # 63 bits (the kernels take a signed 64-bit seed) from the OS, as numpy's SeedSequence draws its
        # entropy; secrets is ~20x cheaper per call, which every solve pays even when nothing is random
        return secrets.randbits(63)
    if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ParameterError(f"seed must be a non-negative integer, got {seed!r}")
    return int(seed)


def initial_states(model: Model, x0: Any, seed: Any, scale: float) -> np.ndarray | None:
    """Flat initial states: "zeros", "random" (uniform on [0, scale)), "high" (scale), or an array."""
    n = model.n_states
    if x0 is None:
        return None
    if isinstance(x0, str):
        if x0 == "zeros":
            return np.zeros(n)
        if x0 == "random":
            rng = np.random.default_rng(seed_int(seed))
            return rng.uniform(0.0, scale, size=n)
        if x0 == "high":
            return np.full(n, float(scale))
        raise ParameterError(f"x0 must be 'zeros', 'random', 'high' or an array, got {x0!r}")
    try:
        arr = np.array(x0, dtype=np.float64)
    except (TypeError, ValueError):
        raise ParameterError("x0 must be an array of numbers") from None
    if arr.shape != model.state_shape and arr.shape != (n,):
        raise ParameterError(f"x0 has shape {arr.shape}, expected {model.state_shape}")
    arr = arr.ravel()
    if isinstance(model, GridMap):
        free = model.free.ravel()
        bad = np.flatnonzero(free & ~np.isfinite(arr))
    else:
        bad = np.flatnonzero(np.isnan(arr) | (np.isinf(arr) & (arr < 0)))
    if bad.size:
        raise ParameterError(f"x0 entry {int(bad[0])} is {arr[bad[0]]}; initial states must be finite")
    return arr
