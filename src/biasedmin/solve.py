"""``bm.solve``: the equilibrium of biased min-consensus (shortest-path distances to the destinations)."""

from __future__ import annotations

from typing import Any

import numpy as np

from ._validation import initial_states, positive, seed_int, validate
from .engines import get_engine
from .errors import ParameterError
from .field import DistanceField

METHODS = ("auto", "event", "synchronous", "asynchronous", "continuous")


def solve(
    model: Any,
    destinations: Any,
    method: str = "auto",
    backend: str = "numba",
    *,
    eps: float = 1.0,
    tol: float | None = None,
    x0: Any = None,
    seed: int | None = None,
    max_rounds: int | None = None,
    order: str = "random",
    client: Any = None,
    chunks: Any = None,
    partitions: Any = None,
    dtype: Any = None,
    engine_options: dict | None = None,
) -> DistanceField:
    """Run BMC to its equilibrium: the distance from every node to the nearest destination.

    Parameters
    ----------
    model : Graph or GridMap
    destinations : int, sequence, bool mask, or (row, col) cells on a grid
        The leaders (set S1), held at state 0.
    method : {"auto", "event", "synchronous", "asynchronous", "continuous"}
        Execution semantics, all converging to the same equilibrium. ``"event"`` (event-triggered BMC: a
        node recomputes only when a neighbour's state changed, smallest first) is exact and fastest and is
        what ``"auto"`` picks. ``"synchronous"``: all nodes update at once per round. ``"asynchronous"``:
        one node at a time in a seeded random order (``order="sweep"``: alternating sweeps).
        ``"continuous"``: the ODE integrated until the residual is below ``tol`` times the smallest weight.
    backend : str
        Engine name (``"numba"`` default, ``"dask"`` for scale-out).
    eps : float
        Time constant of the continuous dynamics (only scales the reported time).
    tol : float, optional
        Stopping tolerance: discrete methods stop when no state moves by more than ``tol`` (default 0,
        the exact fixed point); continuous stops at residual ``tol * w_min`` (default 1e-12).
    x0 : {"zeros", "random", "high"} or array, optional
        Initial follower states (default: +inf for discrete methods, a uniform over-estimate for
        continuous, which avoids the slow "rising value" transient).
    seed : int, optional
        Seed of the asynchronous order and of random ``x0``.
    max_rounds : int, optional
        Round budget of the discrete methods (default 10 * n); scaled-time budget of continuous.
    client, chunks, partitions : optional
        Options of ``backend="dask"`` (a ``dask.distributed.Client`` or scheduler address, the tile shape
        of a grid, the graph partitions); the result is then a ``DaskDistanceField`` (distributed).
    dtype : {None, numpy.float64, numpy.float32}, optional
        State type of ``method="event"`` (or "auto") on the numba backend (float32 halves the memory of
        huge grids; default float64); refused with the other methods and backends.
    engine_options : dict, optional
        Keyword arguments of the engine named by ``backend`` (``numba``: ``threads``; ``dask``: ``client``,
        ``chunks``, ``partitions``, ``partitioner``, ``progress``, ``max_rounds``); an unknown key is a
        TypeError, as an unknown keyword of ``solve`` itself is.

    On a labelled graph (:attr:`Graph.labels`, from networkx) ``destinations`` are labels.

    Returns
    -------
    DistanceField

    Examples
    --------
    >>> import biasedmin as bm
    >>> g = bm.Graph.from_edges([0, 1, 2], [1, 2, 3], [1.0, 2.0, 0.5])
    >>> bm.solve(g, 0).distances.tolist()
    [0.0, 1.0, 3.0, 3.5]
    >>> bm.solve(g, [0, 3], method="synchronous").distances.tolist()
    [0.0, 1.0, 0.5, 0.0]
    """
    model, leaders = validate(model, destinations)
    if method not in METHODS:
        raise ParameterError(f"unknown method {method!r}; choose one of {METHODS}")
    eps = positive(eps, "eps")
    if engine_options is not None and not isinstance(engine_options, dict):
        raise ParameterError(f"engine_options must be a dict of engine keyword arguments, got "
                             f"{type(engine_options).__name__}")
    opts = dict(engine_options or {})
    for key, value in (("client", client), ("chunks", chunks), ("partitions", partitions)):
        if value is not None:
            opts[key] = value
    if opts and not isinstance(backend, str):
        raise ParameterError(f"engine options {sorted(opts)} go to an engine built by name; backend is an engine "
                             "object already (configure it when you build it)")
    engine = get_engine(backend, **opts)
    if method == "auto":
        method = "event"
    if tol is None:
        tol = 1e-12 if method == "continuous" else 0.0
    tol = positive(tol, "tol", allow_zero=True)
    seed = seed_int(seed)
    if max_rounds is not None and (not isinstance(max_rounds, (int, np.integer)) or max_rounds < 1):
        raise ParameterError(f"max_rounds must be a positive integer, got {max_rounds!r}")
    if hasattr(engine, "solve_field"):  # scale-out engines keep their result distributed
        if dtype is not None:
            raise ParameterError(f"dtype is an option of backend 'numba' (got backend {backend!r})")
        return engine.solve_field(model, leaders, method, x0=x0, max_rounds=int(max_rounds or 0))
    if dtype is not None and method != "event":
        raise ParameterError(f"dtype is an option of method 'event' (got method {method!r}); the other methods "
                             "iterate float64 states")
    if method == "continuous" and x0 is None:
        x0 = "high"
    x0_arr = initial_states(model, x0, seed, _upper_bound(model)) if x0 is not None else None
    res = engine.equilibrium(model, leaders, method, x0=x0_arr, tol=tol, max_rounds=min(int(max_rounds or 0), 2**62),
                             seed=seed, order=order, **({} if dtype is None else {"dtype": dtype}))
    info = dict(res.info)
    if method == "continuous":
        info["time"] = info.get("time_over_eps", 0.0) * eps
    if not res.converged:
        from .errors import ConvergenceError

        raise ConvergenceError(
            f"method {method!r} did not converge within its budget ({res.rounds} rounds/steps); residual "
            f"reached {res.residual:.3g}; raise max_rounds or use method='event'"
        )
    return DistanceField(model, res.x, leaders, method=method, backend=getattr(engine, "name", str(backend)),
                         rounds=res.rounds, converged=res.converged, residual=res.residual, info=info,
                         engine=engine)


def _upper_bound(model: Any) -> float:
    """A state no shortest path can exceed (used for over-estimating initial states)."""
    from .graph import Graph

    if isinstance(model, Graph):
        wmax = float(model.weights.max()) if model.weights.size else 1.0
        return max(1.0, (model.n_nodes - 1) * wmax)
    return max(1.0, model.n_free * model.resolution * np.sqrt(2))
