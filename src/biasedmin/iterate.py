"""``bm.iterate``: discrete-time BMC runs, x_i(k+1) = min_j (x_j(k) + w_ij), under a chosen schedule."""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ._sigint import guard
from ._validation import initial_states, positive, seed_int, state_shape, validate
from .engines import Engine, RelaxResult, get_engine
from .errors import ConvergenceError, ConvergenceWarning, ParameterError
from .options import Faults, refuse_moved

SCHEDULES = ("synchronous", "asynchronous", "event")
ORDERS = ("random", "sweep")
#: Initial follower states of discrete rounds when ``x0`` is not given, in ``iterate``, in ``solve``'s
#: discrete methods and in ``Consensus(mode="discrete")`` alike: None, +inf (over-estimates; synchronous
#: rounds are then exact after D + 1 rounds, D the hop depth, without the rising-value transient).
X0 = None
#: Round budget of :func:`iterate` when ``max_rounds`` is not given.
MAX_ROUNDS = 100_000
_FAULT_NAMES = ("max_gap", "max_delay", "loss", "noise", "delay", "p_active")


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
    >>> res = bm.iterate(g, dest)  # from +inf: exact after the hop depth of the tree, plus one round
    >>> res.rounds, res.converged, res.final.tolist()
    (6, True, [0.0, 4.0, 4.0, 3.0, 1.0, 2.0, 5.0, 6.0, 4.0, 7.0])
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


@guard
def iterate(
    model: Any,
    destinations: Any,
    schedule: str = "synchronous",
    *,
    x0: Any = X0,
    max_rounds: int = MAX_ROUNDS,
    tol: float = 0.0,
    seed: int | None = 0,
    order: str = "random",
    x0_scale: float = 1.0,
    strict: bool = False,
    backend: str | Engine = "numba",
    faults: Faults | None = None,
    **moved: Any,
) -> IterationResult:
    """Run discrete-time BMC rounds until the states stop changing (or ``max_rounds``).

    The rounds of ``bm.solve(method="synchronous" | "asynchronous")`` run through the same code
    (:func:`run_rounds`), from the same default start.

    Parameters
    ----------
    model : Graph or GridMap
    destinations : node id(s), mask or cells
    schedule : {"synchronous", "asynchronous", "event"}
        ``synchronous``: every node updates at once from the previous round's states (finite time: from
        +inf in D + 1 rounds, D the shortest-path tree depth). ``asynchronous``: every node once per round,
        one at a time, in a seeded random order (``order="sweep"``: alternating forward/backward).
        ``event``: the event-triggered work-list (exact, one pass).
    x0 : {None, "zeros", "random", "high"} or array
        Initial follower states. None (default, :data:`X0`): +inf. ``"random"``: uniform on
        ``[0, x0_scale)``; ``"zeros"`` shows the rising-value transient (about ``d_max / w_min`` rounds).
    max_rounds : int
        Round budget (default :data:`MAX_ROUNDS`).
    tol : float
        A round that moves no state by more than ``tol`` ends the run (0: exact fixed point).
    seed : int or None
        Seeds the asynchronous order, ``x0="random"`` and the fault model (same seed, same run, bit for
        bit); None draws fresh entropy, as ``numpy.random.default_rng(None)``.
    strict : bool
        Raise :class:`~biasedmin.ConvergenceError` instead of warning when ``max_rounds`` runs out.
    backend : str or Engine
    faults : Faults, optional
        Imperfect links (:class:`~biasedmin.Faults`: bounded activation gap, delays, loss, noise). Any
        fault runs the rounds of the paper's delayed/asynchronous model
        ``x_i(k+1) = min_j (x_j(k - tau_ij(k)) + w_ij)`` for active ``i`` (``schedule`` "synchronous" or
        "asynchronous" alike) through :class:`~biasedmin.Consensus`, seeded by ``seed``, until the network is
        at rest; with ``noise`` until every state is inside the ultimate band, which is returned in
        ``info["band"]``. ``info`` also holds ``round_bound`` (the derived worst case,
        :meth:`Consensus.round_bound`) and ``depth``.

    Examples
    --------
    >>> import biasedmin as bm
    >>> chain = bm.Graph.from_edges(range(5), range(1, 6))
    >>> res = bm.iterate(chain, 0)
    >>> res.rounds, res.final.tolist()
    (6, [0.0, 1.0, 2.0, 3.0, 4.0, 5.0])
    >>> bm.iterate(chain, 0, faults=bm.Faults(max_delay=1), seed=1).final.tolist()
    [0.0, 1.0, 2.0, 3.0, 4.0, 5.0]
    """
    if moved:
        refuse_moved("iterate", moved, {k: f"faults=bm.Faults({k}=...)" for k in _FAULT_NAMES})
    model, leaders = validate(model, destinations)
    if faults is not None and not isinstance(faults, Faults):
        raise ParameterError(f"faults must be a bm.Faults, got {type(faults).__name__}")
    if faults is not None and faults.any:
        return _iterate_comm(model, leaders, schedule, x0=x0, max_rounds=max_rounds, tol=tol, seed=seed,
                             x0_scale=x0_scale, strict=strict, faults=faults, backend=backend)
    if schedule not in SCHEDULES:
        raise ParameterError(f"unknown schedule {schedule!r}; choose one of {SCHEDULES}")
    _check_rounds(max_rounds)
    engine = get_engine(backend)
    seed = seed_int(seed)
    res = run_rounds(model, leaders, schedule, engine, x0=x0, scale=positive(x0_scale, "x0_scale"), tol=tol,
                     max_rounds=int(max_rounds), seed=seed, order=order)
    if not res.converged:
        msg = (f"{schedule} BMC did not converge within max_rounds={max_rounds}: residual "
               f"{res.residual:.3g} after the last round")
        if strict:
            raise ConvergenceError(msg)
        warnings.warn(msg, ConvergenceWarning, stacklevel=2)
    return IterationResult(res.x.reshape(state_shape(model)), res.rounds, res.converged, res.residual,
                           schedule, dict(res.info))


def _check_rounds(max_rounds: Any) -> None:
    if isinstance(max_rounds, (bool, np.bool_)) or not isinstance(max_rounds, (int, np.integer)) or max_rounds < 1:
        raise ParameterError(f"max_rounds must be a positive integer, got {max_rounds!r}")


def run_rounds(model: Any, leaders: np.ndarray, schedule: str, engine: Engine, *, x0: Any, scale: float, tol: float,
               max_rounds: int, seed: int, order: str) -> RelaxResult:
    """The discrete rounds of ``iterate`` and of ``solve``'s discrete methods: one code path.

    ``x0`` as the user gave it (None: +inf, :data:`X0`); ``scale`` the scale of ``"random"``/``"high"``;
    ``max_rounds`` 0: the engine's default budget (10 (n + 10)).
    """
    if order not in ORDERS:
        raise ParameterError(f"order must be 'random' or 'sweep', got {order!r}")
    tol = positive(tol, "tol", allow_zero=True)
    engine.check("equilibrium", model, schedule)
    x0_arr = initial_states(model, x0, seed, scale)
    if model.min_weight == 0 and x0_arr is not None and not np.all(np.isinf(x0_arr[~leaders.ravel()])):
        raise ParameterError("the graph has zero-weight edges: discrete rounds are exact from +inf only (x0=None); "
                             "from other states a cycle of zero-weight edges that reaches no leader can settle below "
                             "its true distance. Use x0=None, or method='event'")
    return engine.equilibrium(model, leaders, schedule, x0=x0_arr, tol=tol, max_rounds=min(int(max_rounds), 2**62),
                              seed=seed, order=order)


def _iterate_comm(model: Any, leaders: np.ndarray, schedule: str, *, x0: Any, max_rounds: int, tol: float,
                  seed: Any, x0_scale: float, strict: bool, faults: Faults, backend: Any) -> IterationResult:
    from .consensus import Consensus

    if schedule not in ("synchronous", "asynchronous"):
        raise ParameterError(f"communication models run discrete rounds: schedule must be 'synchronous' or "
                             f"'asynchronous', got {schedule!r}")
    _check_rounds(max_rounds)
    tol = positive(tol, "tol", allow_zero=True)
    x0_arr = initial_states(model, x0, seed_int(seed), positive(x0_scale, "x0_scale"))
    net = Consensus(model, leaders.reshape(state_shape(model)), x0=x0_arr, seed=seed, faults=faults,
                    backend=backend)
    # like the other schedules, nodes that cannot reach a destination are inf from the start (in a running
    # Consensus their states would keep rising: no equilibrium)
    net._drop_unreachable()
    bound = net.round_bound()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        rounds = net.run_until_converged(max_rounds=int(max_rounds), tol=tol)
    info = {"round_bound": bound.get("rounds"), "depth": bound["depth"], "bound": bound}
    if faults.noise > 0:
        lo, hi = net._band(net._sets()[0])
        info["band"] = (lo.reshape(state_shape(model)), hi.reshape(state_shape(model)))
        info["round_bound"] = bound.get("band_rounds")
    if not net.converged:
        msg = f"BMC over the given links did not come to rest within max_rounds={max_rounds}"
        if strict:
            raise ConvergenceError(msg)
        warnings.warn(msg, ConvergenceWarning, stacklevel=3)
    field = net.field()
    return IterationResult(net.states, int(rounds), net.converged, field.residual, schedule, info)
