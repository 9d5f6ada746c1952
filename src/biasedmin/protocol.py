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

__all__ = ["min_term", "rhs", "residual", "residual_bounds", "parents", "argmin_hops", "tie_tolerance"]

_EPS = float(np.finfo(np.float64).eps)


def min_term(model: Graph | GridMap, x: np.ndarray) -> np.ndarray:
    """``T(x)_i = min_{j in N(i)} (x_j + w_ij)`` for every node (inf where a node has no neighbour)."""
    if isinstance(model, GridMap) and model.ndim != 2:  # n-D grids: their network on state indices
        return min_term(model.state_graph(), np.asarray(x).reshape(-1)).reshape(model.shape)
    if isinstance(model, Graph):
        out = np.full(model.n_nodes, np.inf)
        with np.errstate(over="ignore"):  # sums beyond the float range are inf, as in the kernels
            cand = x[model.indices] + model.weights
        starts = model.indptr[:-1]
        nonempty = model.indptr[1:] > starts
        if cand.size:
            out[nonempty] = np.minimum.reduceat(cand, starts[nonempty])
        return out
    if isinstance(model, GridMap) and model.costs is not None:  # a cost map: its state graph, same states
        return min_term(model.state_graph(), np.asarray(x).ravel()).reshape(model.shape)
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


def edges_of(model: Graph | GridMap, i: int) -> tuple[np.ndarray, np.ndarray]:
    """Flat neighbour indices of flat node ``i`` and the weights ``w_ij``, in neighbour order.

    On a grid the neighbours come in :data:`DIRECTIONS` order (the order of the kernels); on an n-D grid in
    the order of :meth:`~biasedmin.GridMap.state_graph` (its kernels' topology).
    """
    if isinstance(model, GridMap) and model.ndim != 2:
        model = model.state_graph()
    if isinstance(model, Graph):
        nb, w = model.neighbors(int(i))
        return nb.astype(np.int64), w
    bits = int(model.moves.reshape(-1)[i])
    ks = [k for k in range(8) if bits >> k & 1]
    cols = model.shape[1]
    ids = np.array([i + int(DIRECTIONS[k, 0]) * cols + int(DIRECTIONS[k, 1]) for k in ks], dtype=np.int64)
    w = np.array([model.move_weights(k, int(i)) for k in ks], dtype=np.float64)
    return ids, w


def candidates(model: Graph | GridMap, x: np.ndarray, i: int) -> tuple[np.ndarray, np.ndarray]:
    """Flat neighbour indices of flat node ``i`` and their terms ``x_j + w_ij`` (``x`` flat)."""
    ids, w = edges_of(model, i)
    with np.errstate(over="ignore"):
        return ids, x[ids] + w


def tie_tolerance(m: float, hops_a: Any, hops_b: Any, slack: float = 0.0, eps: float = _EPS) -> Any:
    """Largest gap between two terms of the min that can still be a tie in exact arithmetic.

    A state is a left-to-right floating-point sum of the ``h`` weights along its argmin chain, so it is
    within ``h * u * x`` of that path's real length (``u = eps / 2``, the unit round-off); a term
    ``x_j + w_ij`` adds one more rounding. Two terms whose real values are equal therefore differ by at
    most ``(h_a + h_b + 2) * u * m``; this returns twice that, ``(h_a + h_b + 2) * eps * |m|``, the factor 2
    covering the second-order terms. ``slack`` is the distance of the states from the equilibrium per
    hop (the field's residual; 0 for an exact field), which adds ``(h_a + h_b + 2) * slack``. ``eps`` is
    the machine epsilon of the states (float64 by default; float32 for a ``dtype=float32`` field).
    """
    return (np.asarray(hops_a) + np.asarray(hops_b) + 2) * (eps * abs(m) + slack)


def state_eps(x: np.ndarray) -> float:
    """Machine epsilon of a state array (float64 unless the states are a coarser float)."""
    dt = np.asarray(x).dtype
    return max(float(np.finfo(dt).eps), _EPS) if np.issubdtype(dt, np.floating) else _EPS


def _hop_bound(model: Graph | GridMap, values: np.ndarray) -> np.ndarray:
    """An upper bound on the hops of states ``values`` (when no hop depths are at hand)."""
    if isinstance(model, Graph):
        n, wmin = model.n_nodes, float(model.weights.min()) if model.weights.size else 1.0
    else:
        n, wmin = model.n_free, float(model.resolution)
    with np.errstate(over="ignore", invalid="ignore"):
        return np.minimum(n - 1.0, np.ceil(np.asarray(values, dtype=np.float64) / wmin) + 1.0)


def tied(model: Graph | GridMap, x: np.ndarray, ids: np.ndarray, cand: np.ndarray, rtol: float | None = None,
         atol: float | None = None, hops: np.ndarray | None = None, slack: float = 0.0, eps: float = _EPS
         ) -> np.ndarray:
    """Positions (into ``ids``) of the terms that tie with the minimum, in neighbour order.

    With ``rtol``/``atol`` both None the tie is a floating-point one (:func:`tie_tolerance`, with the hop
    depths ``hops`` of the flat nodes, or a bound on them); otherwise the band ``atol + rtol * |min|``.
    """
    if cand.size == 0:
        return np.zeros(0, dtype=np.int64)
    m = float(cand.min())
    if not np.isfinite(m):
        return np.zeros(0, dtype=np.int64)
    if rtol is not None or atol is not None:
        return np.flatnonzero(cand <= m + (atol or 0.0) + (rtol or 0.0) * abs(m))
    if hops is not None:
        h = hops[ids].astype(np.float64)
        h = np.where(h < 0, _hop_bound(model, x[ids]), h)
    else:
        h = _hop_bound(model, x[ids])
    star = int(np.argmax(cand == m))
    return np.flatnonzero(cand - m <= tie_tolerance(m, h, h[star], slack, eps))


def parents(
    model: Graph | GridMap,
    x: np.ndarray,
    node: Any,
    rtol: float | None = None,
    atol: float | None = None,
    *,
    hops: np.ndarray | None = None,
    slack: float = 0.0,
) -> list:
    """Parent set ``P(i) = argmin_j (x_j + w_ij)`` of one node, with floating-point ties.

    ``node`` is a node id on a Graph, a ``(row, col)`` cell on a GridMap; parents come back the same way.
    Two terms tie when they differ by no more than the rounding their sums can carry
    (:func:`tie_tolerance`): the hop depths ``hops`` (:func:`argmin_hops`, flat) when given, else a bound
    on them (``min(n - 1, x / w_min + 1)``). ``rtol``/``atol``, when given, replace that by the band
    ``atol + rtol * |min|``. A node with no finite candidate has no parent (empty list).
    """
    xf = np.asarray(x, dtype=np.float64).reshape(-1)
    eps = state_eps(x)
    if isinstance(model, Graph):
        i = int(node)
    else:
        i = model.state_index(tuple(int(v) for v in node))
    ids, cand = candidates(model, xf, i)
    pick = ids[tied(model, xf, ids, cand, rtol, atol, hops, slack, eps)]
    if isinstance(model, Graph):
        return [int(j) for j in pick]
    return [model.cell_of(int(j)) for j in pick]


def argmin_hops(model: Graph | GridMap, x: np.ndarray, leaders: np.ndarray) -> np.ndarray:
    """Hop depth of every node along the argmin relation (flat int64 array).

    Leaders have depth 0; a follower ``i`` has ``1 + min h_j`` over its exact argmins ``j`` (the
    neighbours whose term ``x_j + w_ij`` equals the minimum exactly), so following exact argmins of
    decreasing depth reaches a leader in ``h_i`` steps. -1 where no chain of argmins reaches a leader
    (unreachable nodes, or states that are not an equilibrium).
    """
    from scipy.sparse import coo_array
    from scipy.sparse.csgraph import dijkstra

    xf = np.asarray(x, dtype=np.float64).reshape(-1)
    lead = np.asarray(leaders, dtype=bool).reshape(-1)
    n = xf.shape[0]
    t = np.asarray(min_term(model, xf.reshape((n,) if isinstance(model, Graph) else model.shape))).reshape(-1)
    src, dst = [], []  # edges j -> i for every exact argmin j of follower i
    with np.errstate(over="ignore"):
        _argmin_edges(model, xf, t, lead, src, dst)
    s, d = np.concatenate(src), np.concatenate(dst)
    adj = coo_array((np.ones(s.size), (s, d)), shape=(n, n)).tocsr()
    roots = np.flatnonzero(lead)
    if roots.size == 0:
        return np.full(n, -1, dtype=np.int64)
    depth = dijkstra(adj, directed=True, indices=roots, unweighted=True, min_only=True)
    return np.where(np.isfinite(depth), depth, -1).astype(np.int64)


def _argmin_edges(model: Graph | GridMap, xf: np.ndarray, t: np.ndarray, lead: np.ndarray, src: list,
                  dst: list) -> None:
    n = xf.shape[0]
    if isinstance(model, GridMap) and model.ndim != 2:
        model = model.state_graph()
    if isinstance(model, Graph):
        rows = np.repeat(np.arange(n, dtype=np.int64), np.diff(model.indptr))
        cols = model.indices.astype(np.int64)
        arg = (xf[cols] + model.weights == t[rows]) & np.isfinite(t[rows]) & ~lead[rows]
        src.append(cols[arg])
        dst.append(rows[arg])
    else:
        moves = model.moves.reshape(-1)
        width = model.shape[1]
        for k in range(8):
            i = np.flatnonzero((moves >> k) & 1)
            j = i + int(DIRECTIONS[k, 0]) * width + int(DIRECTIONS[k, 1])
            arg = (xf[j] + model.move_weights(k, i) == t[i]) & np.isfinite(t[i]) & ~lead[i]
            src.append(j[arg])
            dst.append(i[arg])
