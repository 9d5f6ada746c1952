"""The biased min-consensus protocol: the paper's equations, written once.

Leaders (destinations, set S1) hold ``x_i = 0``; every follower obeys

    eps * dx_i/dt = -x_i + min_{j in N(i)} (x_j + w_ij)

Its equilibrium is the shortest-path distance to the nearest leader. With ``T(x)_i = min_j (x_j + w_ij)``
(``T(x)_i = 0`` on leaders) the follower's *residual* is ``e_i = T(x)_i - x_i``; Lemma 1 of Zhang & Li
(2017) says ``e_max = max_i e_i`` never increases along a trajectory, Lemma 2 that ``e_min`` never
decreases, and both reach 0 at the equilibrium. The parents of ``i`` are the neighbours attaining the
minimum; following parents from any node traces a shortest path, ties give several.

These functions are vectorised numpy references used by the API, the tests and every engine's checks;
the engines' compiled kernels compute exactly the same quantities.

Examples
--------
>>> import numpy as np, biasedmin as bm
>>> from biasedmin import protocol
>>> g = bm.Graph.from_edges([0, 1], [1, 2], [1.0, 1.0])
>>> leaders = np.array([True, False, False])
>>> protocol.residual(g, np.array([0.0, 1.0, 2.0]), leaders).tolist()
[0.0, 0.0, 0.0]
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .graph import Graph
from .grid import DIRECTIONS, GridMap

__all__ = ["min_term", "rhs", "residual", "residual_bounds", "parents", "TIE_RTOL", "TIE_ATOL"]

#: Default tolerances for deciding that two candidates of the min tie (states converge only
#: asymptotically, so exact float equality would miss ties of a simulated field).
TIE_RTOL = 1e-9
TIE_ATOL = 1e-12


def min_term(model: Graph | GridMap, x: np.ndarray) -> np.ndarray:
    """``T(x)_i = min_{j in N(i)} (x_j + w_ij)`` for every node (inf where a node has no neighbour)."""
    if isinstance(model, Graph):
        out = np.full(model.n_nodes, np.inf)
        cand = x[model.indices] + model.weights
        starts = model.indptr[:-1]
        nonempty = model.indptr[1:] > starts
        if cand.size:
            out[nonempty] = np.minimum.reduceat(cand, starts[nonempty])
        return out
    if isinstance(model, GridMap):
        rows, cols = model.shape
        pad = np.full((rows + 2, cols + 2), np.inf)
        pad[1:-1, 1:-1] = x
        out = np.full((rows, cols), np.inf)
        costs = model.step_costs
        moves = model.moves
        for k in range(8):
            dr, dc = int(DIRECTIONS[k, 0]), int(DIRECTIONS[k, 1])
            ok = (moves >> k) & 1 == 1
            if not ok.any():
                continue
            nb = pad[1 + dr : 1 + dr + rows, 1 + dc : 1 + dc + cols] + costs[k]
            np.minimum(out, np.where(ok, nb, np.inf), out=out)
        return out
    raise TypeError(f"expected a Graph or GridMap, got {type(model).__name__}")


def residual(model: Graph | GridMap, x: np.ndarray, leaders: np.ndarray) -> np.ndarray:
    """Equilibrium residual ``e_i = T(x)_i - x_i`` of followers, ``-x_i`` on leaders.

    Nodes whose state and min term are both infinite (no leader reachable) get 0.
    """
    t = min_term(model, x)
    t = np.where(leaders, 0.0, t)
    with np.errstate(invalid="ignore"):
        e = t - x
    e[np.isinf(t) & np.isinf(x)] = 0.0
    if isinstance(model, GridMap):
        e[~model.free] = 0.0
    return e


def rhs(model: Graph | GridMap, x: np.ndarray, leaders: np.ndarray, eps: float) -> np.ndarray:
    """Right-hand side ``dx/dt = (-x + T(x)) / eps`` (leaders: ``-x / eps``, which keeps them at 0)."""
    return residual(model, x, leaders) / eps


def residual_bounds(e: np.ndarray) -> tuple[float, float]:
    """``(e_max, e_min)`` of a residual array, ignoring non-finite entries (Lemmas 1 and 2)."""
    f = e[np.isfinite(e)]
    if f.size == 0:
        return 0.0, 0.0
    return float(f.max()), float(f.min())


def parents(
    model: Graph | GridMap,
    x: np.ndarray,
    node: Any,
    rtol: float = TIE_RTOL,
    atol: float = TIE_ATOL,
) -> list:
    """Parent set ``P(i) = argmin_j (x_j + w_ij)`` of one node, ties within ``rtol``/``atol``.

    ``node`` is a node id on a Graph, a ``(row, col)`` cell on a GridMap; parents come back the same way.
    A node with no finite candidate has no parent (empty list).
    """
    if isinstance(model, Graph):
        nb, w = model.neighbors(int(node))
        cand = x[nb] + w
        keys: list = [int(j) for j in nb]
    else:
        cells, w = model.neighbors(node)
        cand = np.array([x[c] for c in cells]) + np.array(w) if cells else np.zeros(0)
        keys = cells
    if cand.size == 0:
        return []
    m = float(cand.min())
    if not np.isfinite(m):
        return []
    tol = atol + rtol * abs(m)
    return [keys[k] for k in np.flatnonzero(cand <= m + tol)]
