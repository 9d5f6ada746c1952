"""``bm.iterate``: discrete-time BMC runs, x_i(k+1) = min_j (x_j(k) + w_ij), under a chosen schedule."""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ._validation import check_model, initial_states, leaders_mask, positive, seed_int, state_shape
from .engines import get_engine
from .errors import ConvergenceError, ParameterError

SCHEDULES = ("synchronous", "asynchronous", "event")


class ConvergenceWarning(UserWarning):
    """A discrete run stopped at ``max_rounds`` before reaching its fixed point.

    Examples
    --------
    >>> import warnings, biasedmin as bm
    >>> g, dest = bm.datasets.paper_graph()
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     res = bm.iterate(g, dest, max_rounds=1)
    >>> res.converged, caught[0].category is bm.ConvergenceWarning
    (False, True)
    """


@dataclass
class IterationResult:
    """Outcome of :func:`iterate`.

    Attributes
    ----------
    final : ndarray
        States after the last round (grid-shaped on a grid).
    rounds : int
        Rounds used (a round = every node updated once).
    converged : bool
        Whether a round changed no state by more than ``tol``.
    residual : float
        ``max_i |T(x)_i - x_i|`` at the end.

    Examples
    --------
    >>> import biasedmin as bm
    >>> g, dest = bm.datasets.paper_graph()
    >>> res = bm.iterate(g, dest)
    >>> res.rounds, res.converged, res.final.tolist()
    (8, True, [0.0, 4.0, 4.0, 3.0, 1.0, 2.0, 5.0, 6.0, 4.0, 7.0])
    """

    final: np.ndarray
    rounds: int
    converged: bool
    residual: float
    schedule: str
    info: dict = field(default_factory=dict)

    @property
    def states(self) -> np.ndarray:
        return self.final


def iterate(
    model: Any,
    destinations: Any,
    schedule: str = "synchronous",
    *,
    x0: Any = "zeros",
    max_rounds: int = 100_000,
    tol: float = 0.0,
    seed: int | None = 0,
    order: str = "random",
    x0_scale: float = 1.0,
    strict: bool = False,
    backend: str = "numba",
    max_gap: int = 1,
    max_delay: int = 0,
    loss: float = 0.0,
    noise: float = 0.0,
    delay: str = "uniform",
    p_active: float = 0.5,
) -> IterationResult:
    """Run discrete-time BMC rounds until the states stop changing (or ``max_rounds``).

    Parameters
    ----------
    model : Graph or GridMap
    destinations : node id(s), mask or cells
    schedule : {"synchronous", "asynchronous", "event"}
        ``synchronous``: every node updates at once from the previous round's states (finite time: from
        ``x0 = 0`` with uniform weights in D rounds, D the shortest-path tree depth). ``asynchronous``:
        every node once per round, one at a time, in a seeded random order (``order="sweep"``:
        alternating forward/backward). ``event``: the event-triggered work-list (exact, one pass).
    x0 : {"zeros", "random", "high"} or array
        Initial states (``"random"``: uniform on ``[0, x0_scale)``).
    max_rounds : int
    tol : float
        A round that moves no state by more than ``tol`` ends the run (0: exact fixed point).
    strict : bool
        Raise :class:`~biasedmin.ConvergenceError` instead of warning when ``max_rounds`` runs out.
    max_gap, max_delay, loss, noise, delay, p_active
        Communication models (see :class:`~biasedmin.Consensus`): bounded activation gap ``B`` (each node
        updates at least once in any ``B`` rounds), link delays ``0 <= tau <= max_delay``, message loss
        with probability ``loss`` (the last received value is kept), additive noise ``U(-noise, noise)`` on
        received values. Any of them runs the rounds of the paper's delayed/asynchronous model
        ``x_i(k+1) = min_j (x_j(k - tau_ij(k)) + w_ij)`` for active ``i`` (``schedule`` "synchronous" or
        "asynchronous" alike), seeded by ``seed``, until the network is at rest; with ``noise`` until
        every state is inside the ultimate band, which is returned in ``info["band"]``. ``info`` also
        holds ``round_bound`` (the derived worst case, :meth:`Consensus.round_bound`) and ``depth``.

    Examples
    --------
    >>> import biasedmin as bm
    >>> chain = bm.Graph.from_edges(range(5), range(1, 6))
    >>> res = bm.iterate(chain, 0)
    >>> res.rounds, res.final.tolist()
    (6, [0.0, 1.0, 2.0, 3.0, 4.0, 5.0])
    """
    model = check_model(model)
    given = (max_gap, max_delay, loss, noise, delay, p_active)
    comm = given != (1, 0, 0.0, 0.0, "uniform", 0.5) or any(isinstance(v, (bool, np.bool_)) for v in given)
    if comm:
        return _iterate_comm(model, destinations, schedule, x0=x0, max_rounds=max_rounds, tol=tol, seed=seed,
                             x0_scale=x0_scale, strict=strict, max_gap=max_gap, max_delay=max_delay, loss=loss,
                             noise=noise, delay=delay, p_active=p_active)
    if schedule not in SCHEDULES:
        raise ParameterError(f"unknown schedule {schedule!r}; choose one of {SCHEDULES}")
    if isinstance(max_rounds, (bool, np.bool_)) or not isinstance(max_rounds, (int, np.integer)) or max_rounds < 1:
        raise ParameterError(f"max_rounds must be a positive integer, got {max_rounds!r}")
    if order not in ("random", "sweep"):
        raise ParameterError(f"order must be 'random' or 'sweep', got {order!r}")
    tol = positive(tol, "tol", allow_zero=True)
    leaders = leaders_mask(model, destinations)
    engine = get_engine(backend)
    seed = seed_int(seed)
    x0_arr = initial_states(model, x0, seed, positive(x0_scale, "x0_scale"))
    res = engine.equilibrium(model, leaders, schedule, x0=x0_arr, tol=tol, max_rounds=min(int(max_rounds), 2**62),
                             seed=seed, order=order)
    if not res.converged:
        msg = (f"{schedule} BMC did not converge within max_rounds={max_rounds}: residual "
               f"{res.residual:.3g} after the last round")
        if strict:
            raise ConvergenceError(msg)
        warnings.warn(msg, ConvergenceWarning, stacklevel=2)
    return IterationResult(res.x.reshape(state_shape(model)), res.rounds, res.converged, res.residual,
                           schedule, dict(res.info))


def _iterate_comm(model: Any, destinations: Any, schedule: str, *, x0: Any, max_rounds: int, tol: float,
                  seed: Any, x0_scale: float, strict: bool, **comm: Any) -> IterationResult:
    from .consensus import Consensus

    if schedule not in ("synchronous", "asynchronous"):
        raise ParameterError(f"communication models run discrete rounds: schedule must be 'synchronous' or "
                             f"'asynchronous', got {schedule!r}")
    if isinstance(max_rounds, (bool, np.bool_)) or not isinstance(max_rounds, (int, np.integer)) or max_rounds < 1:
        raise ParameterError(f"max_rounds must be a positive integer, got {max_rounds!r}")
    tol = positive(tol, "tol", allow_zero=True)
    leaders = leaders_mask(model, destinations)
    x0_arr = initial_states(model, x0, seed_int(seed), positive(x0_scale, "x0_scale"))
    net = Consensus(model, leaders.reshape(state_shape(model)), x0=x0_arr, seed=seed, **comm)
    # like the other schedules, nodes that cannot reach a destination are inf from the start (in a running
    # Consensus their states would keep rising: no equilibrium)
    net._drop_unreachable()
    bound = net.round_bound()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        rounds = net.run_until_converged(max_rounds=int(max_rounds), tol=tol)
    info = {"round_bound": bound.get("rounds"), "depth": bound["depth"], "bound": bound}
    if net.noise > 0:
        lo, hi = net._band(net._exact())
        info["band"] = (lo.reshape(state_shape(model)), hi.reshape(state_shape(model)))
        info["round_bound"] = bound.get("band_rounds")
    if not net.converged:
        msg = f"BMC over the given links did not come to rest within max_rounds={max_rounds}"
        if strict:
            raise ConvergenceError(msg)
        warnings.warn(msg, ConvergenceWarning, stacklevel=3)
    field = net.field()
    return IterationResult(net.states, int(rounds), net.converged, field.residual, schedule, info)
