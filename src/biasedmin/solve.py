"""``bm.solve``: the equilibrium of biased min-consensus (shortest-path distances to the destinations)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from ._sigint import guard
from ._validation import initial_states, positive, seed_int, validate
from .engines import Engine, FieldResult, get_engine
from .errors import ConvergenceError, ParameterError
from .field import SUPPORT, DistanceField
from .iterate import X0, run_rounds
from .options import refuse_moved

METHODS = ("auto", "event", "synchronous", "asynchronous", "continuous")
#: What ``method="auto"`` picks: the exact event-triggered relaxation, the fastest.
AUTO = "event"
#: Stopping tolerance of ``method="continuous"`` (times the smallest weight) when ``tol`` is not given.
CONTINUOUS_TOL = 1e-12
_BACKEND_ONLY = ("client", "chunks", "partitions", "partitioner", "progress", "threads")


@guard
def solve(
    model: Any,
    destinations: Any,
    method: str = "auto",
    backend: str | Engine = "numba",
    *,
    eps: float = 1.0,
    tol: float | None = None,
    x0: Any = X0,
    seed: int | None = None,
    max_rounds: int | None = None,
    order: str = "random",
    dtype: Any = None,
    backend_options: Mapping[str, Any] | None = None,
    **moved: Any,
) -> FieldResult:
    """Run BMC to its equilibrium: the distance from every node to the nearest destination.

    Parameters
    ----------
    model : Graph or GridMap
    destinations : int, sequence, bool mask, or (row, col) cells on a grid
        The leaders (set S1), held at state 0.
    method : {"auto", "event", "synchronous", "asynchronous", "continuous"}
        Execution semantics, all converging to the same equilibrium. ``"event"`` (event-triggered BMC: a
        node recomputes only when a neighbour's state changed, smallest first) is exact and fastest and is
        what ``"auto"`` picks (:data:`AUTO`). ``"synchronous"``: all nodes update at once per round.
        ``"asynchronous"``: one node at a time in a seeded random order (``order="sweep"``: alternating
        sweeps); both are the rounds of :func:`~biasedmin.iterate`, run by the same code.
        ``"continuous"``: the ODE integrated until the residual is below ``tol`` times the smallest weight.
    backend : str or Engine
        Engine name (``"numba"`` default, ``"dask"`` for scale-out), or an engine object. The api asks the
        engine whether it runs ``method`` on ``model`` and raises :class:`~biasedmin.ParameterError` with
        its reason when not.
    eps : float
        Time constant of the continuous dynamics (only scales the reported time).
    tol : float, optional
        Stopping tolerance: discrete methods stop when no state moves by more than ``tol`` (default 0,
        the exact fixed point); continuous stops at residual ``tol * w_min`` (default
        :data:`CONTINUOUS_TOL`).
    x0 : {None, "zeros", "random", "high"} or array, optional
        Initial follower states. None (default, as in ``iterate``): +inf for the discrete methods, a uniform
        over-estimate (``"high"``) for continuous, which avoids the slow "rising value" transient.
    seed : int, optional
        Seed of the asynchronous order and of random ``x0``.
    max_rounds : int, optional
        Round budget of the discrete methods (default 10 (n + 10)); scaled-time budget of continuous.
    dtype : {None, numpy.float64, numpy.float32}, optional
        State type of ``method="event"`` (or "auto") on the numba backend (float32 halves the memory of
        huge grids; default float64); refused with the other methods and backends.
    backend_options : mapping, optional
        Keyword arguments of the engine named by ``backend`` (``numba``: ``threads``, and ``limit``, which stops
        the event search once every state up to it is final, scipy's ``limit`` and networkx's ``cutoff``: nodes
        farther are inf, the others exact; ``dask``: ``client``, ``chunks``, ``overlap`` (cells a tile solves
        beyond its border), ``partitions``, ``partitioner``, ``progress``, ``max_rounds``; see ``docs/dask.md``);
        with ``backend="dask"`` the result is a ``DaskDistanceField`` (distributed). An unknown key is a
        TypeError, as an unknown keyword of ``solve`` itself is.

    On a labelled graph (:attr:`Graph.labels`, from networkx) ``destinations`` are labels.

    Returns
    -------
    DistanceField
        (a :class:`~biasedmin.engines.base.FieldResult`; distributed on ``backend="dask"``)

    Examples
    --------
    >>> import biasedmin as bm
    >>> g = bm.Graph.from_edges([0, 1, 2], [1, 2, 3], [1.0, 2.0, 0.5])
    >>> bm.solve(g, 0).distances.tolist()
    [0.0, 1.0, 3.0, 3.5]
    >>> bm.solve(g, [0, 3], method="synchronous").distances.tolist()
    [0.0, 1.0, 0.5, 0.0]
    >>> bm.solve(g, 0, backend_options={"threads": 1}).distance(3)
    3.5
    """
    if moved:
        refuse_moved("solve", moved, {k: f"backend_options={{{k!r}: ...}}" for k in _BACKEND_ONLY}
                     | {"engine_options": "backend_options= (the same mapping)"})
    model, leaders = validate(model, destinations)
    if method not in METHODS:
        raise ParameterError(f"unknown method {method!r}; choose one of {METHODS}")
    eps = positive(eps, "eps")
    if backend_options is not None and not isinstance(backend_options, Mapping):
        raise ParameterError(f"backend_options must be a mapping of engine keyword arguments, got "
                             f"{type(backend_options).__name__}")
    engine = get_engine(backend, backend_options)
    if method == "auto":
        method = AUTO
    if tol is None:
        tol = CONTINUOUS_TOL if method == "continuous" else 0.0
    tol = positive(tol, "tol", allow_zero=True)
    if max_rounds is not None and (not isinstance(max_rounds, (int, np.integer)) or max_rounds < 1):
        raise ParameterError(f"max_rounds must be a positive integer, got {max_rounds!r}")
    if engine.can_run("solve_field", model, method) is True:  # scale-out engines keep their result distributed
        if dtype is not None:
            raise ParameterError(f"dtype is an option of backend 'numba' (got backend {engine.name!r})")
        return engine.solve_field(model, leaders, method, support=SUPPORT, x0=x0, max_rounds=int(max_rounds or 0))
    engine.check("equilibrium", model, method)
    if dtype is not None and method != "event":
        raise ParameterError(f"dtype is an option of method 'event' (got method {method!r}); the other methods "
                             "iterate float64 states")
    seed = seed_int(seed)
    if method in ("synchronous", "asynchronous"):
        res = run_rounds(model, leaders, method, engine, x0=x0, scale=_upper_bound(model),
                         tol=tol, max_rounds=int(max_rounds or 0), seed=seed, order=order)
    else:
        res = _relax(model, leaders, method, engine, x0=x0, tol=tol, max_rounds=int(max_rounds or 0), seed=seed,
                     options={} if dtype is None else {"dtype": dtype})
    info = dict(res.info)
    if method == "continuous":
        info["time"] = info.get("time_over_eps", 0.0) * eps
    if not res.converged:
        raise ConvergenceError(
            f"method {method!r} did not converge within its budget ({res.rounds} rounds/steps); residual "
            f"reached {res.residual:.3g}; raise max_rounds or use method='event'"
        )
    return DistanceField(model, res.x, leaders, method=method, backend=engine.name, rounds=res.rounds,
                         converged=res.converged, residual=res.residual, info=info, engine=engine)


def _relax(model: Any, leaders: np.ndarray, method: str, engine: Engine, *, x0: Any, tol: float, max_rounds: int,
           seed: int, options: dict) -> Any:
    """``event`` and ``continuous``: the engine's equilibrium (continuous starts from a high over-estimate)."""
    if method == "continuous" and x0 is None:
        x0 = "high"
    x0_arr = initial_states(model, x0, seed, _upper_bound(model)) if x0 is not None else None
    return engine.equilibrium(model, leaders, method, x0=x0_arr, tol=tol, max_rounds=min(max_rounds, 2**62),
                              seed=seed, **options)


def _upper_bound(model: Any) -> float:
    """A state no shortest path can exceed (used for over-estimating initial states)."""
    from .graph import Graph

    if isinstance(model, Graph):
        wmax = float(model.weights.max()) if model.weights.size else 1.0
        return max(1.0, (model.n_nodes - 1) * wmax)
    return max(1.0, model.n_free * model.resolution * np.sqrt(2))
