"""``bm.Consensus``: a stateful BMC network that keeps running while the graph and the links change.

BMC is a dynamical system, not a one-shot solver: its states re-converge after any change of the graph
(weights, obstacles, failing nodes, destinations) from wherever they are. :class:`Consensus` holds the
states, steps them in discrete rounds (optionally over imperfect links: bounded activation gap, delays,
message loss, additive noise: :class:`~biasedmin.Faults`; see :mod:`biasedmin.engines.numba.comm`) or in
continuous time, and applies changes between steps without resetting anything. It steps through the
operations of its engine (``backend=``, as :func:`~biasedmin.solve`): ``rounds``, ``advance``,
``reachable_states``, ``residual`` and ``hops`` of :class:`~biasedmin.engines.base.Engine`.

Convergence bounds (derived in the docstring of :meth:`Consensus.round_bound`) are checked by the tests.
"""

from __future__ import annotations

import json
import math
import warnings
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

import numpy as np

from ._sigint import guard
from ._validation import (
    check_cells,
    initial_states,
    labels_of,
    node_index,
    positive,
    seed_int,
    state_shape,
    validate,
)
from .engines import Engine, LinkState, RoundPlan, get_engine
from .errors import ConvergenceError, DestinationError, MapFormatError, ParameterError
from .field import DistanceField
from .graph import Graph
from .grid import GridMap
from .options import ATOL, RTOL, Faults, _int_param, refuse_moved

__all__ = ["Consensus", "run_script", "load_events"]

MODES = ("discrete", "continuous")
RULES = ("bmc", "classical")
REMEDIES = (None, "poison")
#: Stopping tolerance of continuous ``run_until_converged`` (times the smallest weight) when ``tol`` is not given.
CONTINUOUS_TOL = 1e-12
_FAULT_NAMES = ("max_gap", "max_delay", "loss", "noise", "delay", "p_active")


class Consensus:
    """A running BMC network whose graph, destinations and links may change between steps.

    Leaders (destinations) hold 0; a follower ``i`` updates
    ``x_i <- min_j (v_ij + w_ij)`` in discrete rounds (``mode="discrete"``), where ``v_ij`` is the value of
    ``x_j`` that reached it, or follows ``eps dx_i/dt = -x_i + min_j (x_j + w_ij)`` (``"continuous"``).
    Its own state is not inside the min, so unlike classical Bellman-Ford it recovers from any change.

    Parameters
    ----------
    model : Graph or GridMap
        Copied: changes never modify it.
    destinations : node id(s), mask or (row, col) cells
    eps : float
        Time constant; one discrete round is ``eps`` of time (forward Euler with h = eps is exactly a round).
    x0 : {None, "inf", "zeros", "random", "high"} or array
        Initial follower states. Default: ``inf`` for discrete rounds (over-estimates: finite-time
        convergence; the default of ``iterate`` and ``solve``, :data:`biasedmin.iterate.X0`), ``"zeros"``
        for continuous time (the ODE needs finite states).
    seed : int or None
        Seeds the communication models and ``x0="random"``. Same seed, same run, bit for bit; None draws
        fresh entropy from the operating system (as ``numpy.random.default_rng(None)``): a different run
        each time.
    mode : {"discrete", "continuous"}
        Continuous time is integrated by DP45 at the tolerances of ``simulate``
        (:data:`biasedmin.options.RTOL`, :data:`biasedmin.options.ATOL`).
    faults : Faults, optional
        Imperfect links of the discrete rounds (:class:`~biasedmin.Faults`: ``max_gap``, ``max_delay``,
        ``delay``, ``loss``, ``noise``, ``p_active``); default exact links. With ``noise`` ``delta`` (which
        must be below ``w_min``) the states converge into the band
        ``d_i (1 - delta / w_min) <= x_i <= d_i + delta h_i`` (h_i: fewest hops of a shortest path) and stay
        there; see :meth:`round_bound`.
    rule : {"bmc", "classical"}
        ``"classical"`` is distributed Bellman-Ford, ``x_i <- min(x_i, min_j (x_j + w_ij))``: it can only
        decrease, so it never recovers when a weight grows or a destination disappears.
    remedy : {None, "poison"}
        ``"poison"``: the distributed reset of :func:`biasedmin.engines.numba.comm.poison_rounds` against the
        rising-value slow-down (synchronous rounds, exact links only).
    x0_scale : float
        Scale of ``x0="random"`` (uniform on ``[0, x0_scale)``) and ``x0="high"``.
    backend : str or Engine
        The engine that runs the steps (default ``"numba"``); one that cannot (``"dask"``) is refused with
        its reason.

    Attributes
    ----------
    round : int
        Rounds run so far (discrete mode).
    time : float
        Time so far (``round * eps`` in discrete mode).
    converged : bool
        Whether the last run ended at the equilibrium: the followers that reach a destination at rest and
        no follower cut off from every destination (:attr:`cut_off`) with a finite state (such a state has
        no equilibrium and rises without bound). :attr:`at_rest` is the first half alone.
    at_rest : bool
        Whether the last run brought the followers that reach a destination to rest (cut-off ones aside).
    max_error : float
        ``max |x_i - d_i|`` against the exact distances of the current network (:meth:`error`).

    Examples
    --------
    >>> import biasedmin as bm
    >>> chain = bm.Graph.from_edges(range(4), range(1, 5))
    >>> net = bm.Consensus(chain, 0)
    >>> net.run_until_converged()
    5
    >>> net.states.tolist()
    [0.0, 1.0, 2.0, 3.0, 4.0]
    >>> net.set_weights((0, 1), 10.0)
    >>> net.run_until_converged() > 0, net.states.tolist()
    (True, [0.0, 10.0, 11.0, 12.0, 13.0])
    """

    def __init__(self, model: Any, destinations: Any, *, eps: float = 1.0, x0: Any = None, seed: int | None = 0,
                 mode: str = "discrete", faults: Faults | None = None, rule: str = "bmc", remedy: str | None = None,
                 x0_scale: float = 1.0, backend: str | Engine = "numba", **moved: Any) -> None:
        if moved:
            refuse_moved("Consensus", moved, {k: f"faults=bm.Faults({k}=...)" for k in _FAULT_NAMES})
        model, leaders = validate(model, destinations)
        if mode not in MODES:
            raise ParameterError(f"mode must be one of {MODES}, got {mode!r}")
        if rule not in RULES:
            raise ParameterError(f"rule must be one of {RULES}, got {rule!r}")
        if remedy not in REMEDIES:
            raise ParameterError(f"remedy must be one of {REMEDIES}, got {remedy!r}")
        if faults is None:
            faults = Faults()
        elif not isinstance(faults, Faults):
            raise ParameterError(f"faults must be a bm.Faults, got {type(faults).__name__}")
        self.faults = faults
        self.eps = positive(eps, "eps")
        self.mode = mode
        self.rule = rule
        self.remedy = remedy
        self.seed = seed_int(seed)
        self._engine = get_engine(backend)
        for op in (("rounds", "hops") if mode == "discrete" else ("advance",)) + ("reachable_states", "residual"):
            self._engine.check(op, model, mode)
        comm = faults.comm
        if mode == "continuous" and (comm or rule != "bmc" or remedy):
            raise ParameterError("communication models, rule='classical' and remedies are discrete-time only; "
                                 "use mode='discrete'")
        if remedy and (comm or rule != "bmc"):
            raise ParameterError("remedy='poison' runs synchronous rounds over exact links (no max_gap, "
                                 "max_delay, loss, noise, rule)")
        self._is_grid = isinstance(model, GridMap)
        self._model0 = model
        if self._is_grid:
            self._free = model.free.copy()
            self._n = model.n_states
            self._n_slots = 8 * self._n
        else:
            self._indptr = model.indptr
            self._indices = model.indices
            self._w = np.array(model.weights, dtype=np.float64)
            self._n = model.n_nodes
            self._n_slots = int(self._indices.shape[0])
        self._alive = np.ones(self._n, dtype=bool)
        self._slot_graph: Graph | None = None
        self._leaders = leaders
        if self.noise > 0 and self.noise >= self._w_min():
            raise ParameterError(f"noise={self.noise} must be smaller than the smallest weight {self._w_min()}: "
                                 "otherwise noisy minima can drift down without bound")
        self._eff: Any = None
        self._sets_cache: tuple | None = None
        # ---- states
        if x0 is None:
            x0 = "inf" if mode == "discrete" else "zeros"
        if isinstance(x0, str) and x0 == "inf":
            if mode == "continuous":
                raise ParameterError("x0='inf' needs mode='discrete' (the ODE needs finite states)")
            x = np.full(self._n, np.inf)
        else:
            x = initial_states(model, x0, self.seed, positive(x0_scale, "x0_scale"))
            x = np.array(x, dtype=np.float64)
        if self._is_grid:
            x[~self._free.ravel()] = np.inf
        x[self._leaders] = 0.0
        self._x = x
        L = self.max_delay + 1
        if self.max_delay > 0:
            from ._memory import require

            require(8.0 * L * x.size, f"a delay history of max_delay + 1 = {L:,} rounds of {x.size:,} states",
                    ParameterError)
        self._ring = np.repeat(x[None, :], L, axis=0) if self.max_delay > 0 else np.zeros((1, 1))
        self._recv = np.full(self._n_slots, np.inf) if self.loss > 0 else np.zeros(0)
        if self.loss > 0:
            self._init_recv()
        self._last = np.full(self._n, -1, dtype=np.int64)
        self._phase = np.zeros(self._n, dtype=np.int8)
        self._par = np.full(self._n, -1, dtype=np.int64)
        self.round = 0
        self._s = 0.0  # scaled time t / eps of the continuous mode
        self._h = 0.05
        self.converged = False
        self.at_rest = False

    # ------------------------------------------------------------------ the fault model
    @property
    def max_gap(self) -> int:
        return self.faults.max_gap

    @property
    def max_delay(self) -> int:
        return self.faults.max_delay

    @property
    def delay(self) -> str:
        return self.faults.delay

    @property
    def loss(self) -> float:
        return self.faults.loss

    @property
    def noise(self) -> float:
        return self.faults.noise

    @property
    def p_active(self) -> float:
        return self.faults.p_active

    @property
    def engine(self) -> Engine:
        """The engine that steps the network."""
        return self._engine

    # ------------------------------------------------------------------ current network
    @property
    def time(self) -> float:
        return self.round * self.eps if self.mode == "discrete" else self._s * self.eps

    @property
    def shape(self) -> tuple[int, ...]:
        return state_shape(self._model0)

    @property
    def states(self) -> np.ndarray:
        """A copy of the current states (grid-shaped on a grid; inf on obstacles, 0 on leaders)."""
        return self._x.reshape(self.shape).copy()

    @property
    def leaders(self) -> np.ndarray:
        """Mask of the destinations currently in force (failed ones excluded), model-shaped."""
        return self._eff_leaders().reshape(self.shape).copy()

    @property
    def model(self) -> Graph | GridMap:
        """The current network: obstacles, failed nodes (their links removed) and weights applied."""
        if self._eff is None:
            if self._is_grid:
                m = self._model0
                self._eff = GridMap(self._free & self._alive.reshape(m.shape), connectivity=m.connectivity,
                                    corner_cutting=m.corner_cutting, resolution=m.resolution, origin=m.origin,
                                    costs=m.costs)
            else:
                rows = np.repeat(np.arange(self._n), np.diff(self._indptr))
                keep = self._alive[rows] & self._alive[self._indices]
                indptr = np.zeros(self._n + 1, dtype=np.int64)
                np.cumsum(np.bincount(rows[keep], minlength=self._n), out=indptr[1:])
                self._eff = Graph(indptr, self._indices[keep], self._w[keep], self._model0.directed,
                                  self._model0.labels)
        return self._eff

    def _changed(self) -> None:
        self._eff = None
        self._slot_graph = None
        self._sets_cache = None
        self.converged = False
        self.at_rest = False

    def _eff_leaders(self) -> np.ndarray:
        return self._leaders & self._alive

    def _present(self) -> np.ndarray:
        return self._alive & self._free.ravel() if self._is_grid else self._alive

    def _w_min(self) -> float:
        if self._is_grid:
            return float(self._model0.min_weight)  # resolution without costs
        return float(self._w.min()) if self._w.size else 1.0

    def _round_model(self) -> Graph | GridMap:
        """The model the rounds run on: the current grid, or on a graph the first graph's link slots with the
        current weights (failed nodes stay, masked by ``alive``, so that the link buffers keep their slots)."""
        if self._is_grid:
            return self.model
        if self._slot_graph is None:
            m = self._model0
            self._slot_graph = Graph(self._indptr, self._indices, self._w.copy(), m.directed, m.labels)
        return self._slot_graph

    def exact(self) -> np.ndarray:
        """Exact distances on the current network (event-triggered BMC = Dijkstra), model-shaped."""
        return self._exact().reshape(self.shape).copy()

    def _exact(self) -> np.ndarray:
        return self._engine.reachable_states(self.model, self._eff_leaders())

    def _drop_unreachable(self) -> None:
        """Set the states of nodes that cannot reach a destination to inf (what one-shot runs report)."""
        gone = ~np.isfinite(self._sets()[0])
        self._x[gone] = np.inf
        if self.max_delay > 0:
            self._ring[:, gone] = np.inf
        if self.loss > 0:
            self._init_recv()

    def _sets(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(exact distances, evolving followers, followers that reach a destination); cached per network."""
        if self._sets_cache is None:
            d = self._exact()
            follow = self._present() & ~self._eff_leaders()
            act = np.flatnonzero(follow).astype(np.int64)
            chk = np.flatnonzero(follow & np.isfinite(d)).astype(np.int64)
            self._sets_cache = (d, act, chk)
        return self._sets_cache

    # ------------------------------------------------------------------ stepping
    @guard
    def step(self, dt: float | None = None) -> Consensus:
        """One round (discrete), or ``dt`` of time (continuous; default ``eps``)."""
        if self.mode == "discrete":
            if dt is not None:
                raise ParameterError("dt is for mode='continuous'; a discrete step is one round")
            self._discrete(1, stop=0, tol=0.0)
        else:
            self._advance(self._s + positive(self.eps if dt is None else dt, "dt") / self.eps)
        return self

    @guard
    def run(self, rounds: int | None = None, t_end: float | None = None) -> Consensus:
        """Run ``rounds`` more rounds, or until time ``t_end`` (absolute, ``>= self.time``).

        In continuous mode ``rounds=k`` integrates for ``k * eps`` of time.
        """
        if (rounds is None) == (t_end is None):
            raise ParameterError("give exactly one of rounds= or t_end=")
        if rounds is not None:
            k = _int_param(rounds, "rounds", 0)
            if self.mode == "discrete":
                self._discrete(k, stop=0, tol=0.0)
            else:
                self._advance(self._s + k)
            return self
        t = positive(t_end, "t_end", allow_zero=True)
        if t < self.time - 1e-12 * max(1.0, self.time):
            raise ParameterError(f"t_end={t_end} is before the current time {self.time}")
        if self.mode == "discrete":
            self._discrete(max(0, int(math.ceil(t / self.eps - 1e-9)) - self.round), stop=0, tol=0.0)
        else:
            self._advance(t / self.eps)
        return self

    @guard
    def run_until_converged(self, max_rounds: int | None = None, tol: float | None = None,
                            strict: bool = False) -> int | float:
        """Run until the network is at rest; return the rounds (discrete) or the time (continuous) used.

        Discrete: stops after the first round that changed no state when no later round can change one
        either (every state is a fixed point and every value still in flight or kept on a link agrees,
        see :func:`biasedmin.engines.numba.comm.at_rest`); with ``noise`` it stops when every state has entered
        the band of :meth:`round_bound`. ``max_rounds`` defaults to the bound (plus slack) or 20 (n + 10).
        Continuous: integrates until ``max_i |T(x)_i - x_i| <= tol * w_min`` (``tol`` default 1e-12);
        ``max_rounds`` is then a budget of time in units of ``eps``.

        Followers cut off from every destination (:attr:`cut_off`) have no equilibrium: when one of them
        holds a finite state (it rises without bound) the run stops once the others are at rest, and says so:
        ``at_rest`` is True, ``converged`` False, with the warning (or error) below naming how many.

        Warns (:class:`~biasedmin.ConvergenceWarning`) or with ``strict`` raises
        :class:`~biasedmin.ConvergenceError` when the budget runs out or followers are cut off.

        Examples
        --------
        >>> import warnings
        >>> import numpy as np
        >>> import biasedmin as bm
        >>> free = np.ones((3, 5), bool)
        >>> net = bm.Consensus(bm.GridMap(free, connectivity=4), (1, 0))
        >>> net.run_until_converged(), net.converged
        (6, True)
        >>> net.block([(0, 2), (1, 2), (2, 2)])  # a wall: the right part is cut off with finite states
        >>> with warnings.catch_warnings(record=True) as caught:
        ...     warnings.simplefilter("always")
        ...     _ = net.run_until_converged()
        >>> net.at_rest, net.converged, int(net.cut_off.sum()), "cut off" in str(caught[0].message)
        (True, False, 6, True)
        """
        from .errors import ConvergenceWarning

        if self.mode == "continuous":
            used, ok = self._continuous_until(CONTINUOUS_TOL if tol is None else positive(tol, "tol"), max_rounds)
        else:
            tol = 0.0 if tol is None else positive(tol, "tol", allow_zero=True)
            if max_rounds is None:
                b = self.round_bound()
                max_rounds = 20 * (self._n + 10)
                for key in ("rounds", "band_rounds"):
                    if b.get(key) is not None:
                        max_rounds = max(max_rounds, int(b[key]) + 10)
            max_rounds = _int_param(max_rounds, "max_rounds", 1)
            if self.remedy:
                used, ok = self._discrete(max_rounds, stop=1, tol=tol)
            elif self.noise > 0:
                used, ok = self._discrete(max_rounds, stop=2, tol=tol)
            else:
                used, ok = self._discrete(max_rounds, stop=1, tol=tol)
        self.at_rest = bool(ok)
        rising = self._rising()
        self.converged = self.at_rest and rising == 0
        if not self.converged:
            msg = (f"the network did not come to rest within max_rounds={max_rounds}" if not ok else
                   f"the followers that reach a destination are at rest, but {rising} follower"
                   f"{'s are' if rising > 1 else ' is'} cut off from every destination (Consensus.cut_off): no "
                   f"equilibrium, {'their states rise' if rising > 1 else 'its state rises'} without bound")
            if strict:
                raise ConvergenceError(msg)
            warnings.warn(msg, ConvergenceWarning, stacklevel=2)
        return used

    def _discrete(self, n_rounds: int, stop: int, tol: float) -> tuple[int, bool]:
        if self.mode != "discrete":
            raise ParameterError("rounds need mode='discrete'")
        d, act, chk = self._sets()
        watch = np.zeros(self._n, dtype=bool)
        watch[chk] = True
        lo = hi = self._x
        if stop == 2 and self.remedy != "poison":
            lo, hi = self._band(d)
        links = LinkState(self._x, self._ring, self._recv, self._last, self._phase, self._par)
        plan = RoundPlan(act, chk, watch, self._present(), self.round, int(n_rounds), stop, float(tol), lo, hi)
        done, ok = self._engine.rounds(self._round_model(), links, plan, self.faults, seed=self.seed,
                                       classical=self.rule == "classical", poison=self.remedy == "poison")
        self.round += int(done)
        return int(done), bool(ok)

    def _band(self, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The ultimate band of the noisy states: ``d (1 - delta / w_min) <= x <= d + delta h``."""
        h = self._hops(d)
        rho = 1.0 - self.noise / self._w_min()
        lo = np.where(np.isfinite(d), d * rho, -np.inf)
        hi = np.where(h >= 0, d + self.noise * np.maximum(h, 0), np.inf)
        return lo, hi

    def _hops(self, d: np.ndarray) -> np.ndarray:
        return self._engine.hops(self.model, d, self._eff_leaders())

    # ------------------------------------------------------------------ continuous time
    def _cont_act(self) -> np.ndarray:
        follow = self._present() & ~self._eff_leaders()
        return np.flatnonzero(follow & np.isfinite(self._x)).astype(np.int64)

    def _advance(self, s1: float) -> None:
        if self.mode != "continuous":
            raise ParameterError("continuous time needs mode='continuous'")
        act = self._cont_act()
        if s1 > self._s:
            s, h, _, _ = self._engine.advance(self.model, self._x, act, self._s, float(s1), self._h, rtol=RTOL,
                                              atol=ATOL)
            self._s, self._h = float(s), float(h)

    def _continuous_until(self, tol: float, budget: Any) -> tuple[float, bool]:
        act = self._cont_act()
        _, _, chk = self._sets()
        target = tol * self._w_min()
        s_start = self._s
        limit = s_start + (positive(budget, "max_rounds") if budget is not None else 1e7)
        chunk = 4.0
        res = math.inf
        while True:
            res = self._engine.residual(self.model, self._x, chk)[2]
            if res <= target or self._s >= limit:
                break
            s_next = min(self._s + chunk, limit)
            fin = self._x[act]
            top = float(np.max(np.abs(fin), initial=0.0))
            # tiles may settle only below the residual this call must reach
            s, h, _, _ = self._engine.advance(self.model, self._x, act, self._s, s_next, self._h, rtol=RTOL,
                                              atol=ATOL, quiet=0.5 * target / (ATOL + RTOL * top))
            self._s, self._h = float(s), float(h)
            chunk = min(chunk * 1.5, 1e4)
        return (self._s - s_start) * self.eps, bool(res <= target)

    # ------------------------------------------------------------------ bounds
    def round_bound(self) -> dict:
        """Worst-case rounds, from the current state, until the network is at rest (discrete mode).

        Let ``d`` be the distances on the current network, ``h_i`` the fewest hops of a shortest path from
        ``i``, ``D = max h_i`` (depth of the shortest-path tree), ``w = w_min``, ``B = max_gap``,
        ``tau = max_delay`` and ``c`` the smallest follower value held now (states and ring buffer).

        * *Upper side.* Leaders are exact from the start. If a node's shortest-path parent is exact
          (``x_p(s) <= d_p``) from time ``t`` on, every value read from it in rounds ``>= t + tau`` is, and
          the node is active within ``B`` rounds, so ``x_i(s) <= d_i`` for ``s >= t + tau + B``. By
          induction ``x_i <= d_i`` from round ``h_i (tau + B)`` on, whatever the initial states.
        * *Lower side.* Every value ever read is ``>= min(d_j, c)`` (true at the start; ``min(d_j, c) +
          w_ij >= min(d_i, c)``). An update at round ``a`` reads values from rounds ``>= a - tau``, and some
          update falls in every window of ``B`` rounds, so after ``g (tau + B)`` rounds every state is
          ``>= min(d_i, c + g w)``: the states cannot lie below ``d`` after ``G = ceil((d_max - c) / w)``
          such generations (``G = 0`` for over-estimates, ``c >= d_max``). This is the rising-value term.
        * So ``x = d`` from round ``(tau + B) K`` on, ``K = max(D, G)``; ``tau`` rounds later the ring
          holds only the final values and the next quiet round detects rest:

              rounds <= (tau + B) * K + tau + 1.

          Synchronous from over-estimates: ``D + 1``; with delays ``(tau + 1)(D + 1)``; with gap ``B``:
          ``B D + 1 <= B (D + 1)``.
        * *Noise* ``delta < w``: the same two arguments with ``delta`` added per read give the band
          ``d_i (1 - delta / w) <= x_i <= d_i + delta h_i`` (lower side: ``(1 - delta/w)(d_j + w_ij) -
          delta >= (1 - delta/w) d_i``), entered after ``(tau + B) max(D, ceil(((1 - delta/w) d_max - c) /
          (w - delta)))`` rounds and never left (``band_rounds``).
        * *Loss* gives unbounded delays: no worst-case bound (``rounds`` is None); a link delivers after a
          geometric number of rounds with mean ``1 / (1 - p)``, so a chain of D hops needs ``D / (1 - p)``
          rounds on average (``expected_chain_rounds``).

        Returns
        -------
        dict
            ``depth`` (D), ``d_max``, ``w_min``, ``c``, ``K``, ``rounds`` (bound or None), ``band_rounds``
            (noise only), ``expected_chain_rounds`` (loss only).
        """
        d, act, chk = self._sets()
        exact_links = self.loss == 0 and self.noise == 0 and self.rule == "bmc" and not self.remedy
        if chk.size == 0:
            return {"depth": 0, "d_max": 0.0, "w_min": self._w_min(), "c": math.inf, "K": 0,
                    "rounds": 1 if exact_links else None, "band_rounds": 1 if self.noise else None}
        h = self._hops(d)
        D = int(h[chk].max())
        d_max = float(d[chk].max())
        w = self._w_min()
        vals = self._x[act]
        if self.max_delay > 0:
            vals = np.concatenate([vals, self._ring[:, act].ravel()])
        c = float(vals.min()) if vals.size else math.inf
        tb = self.max_delay + self.max_gap
        G = 0 if c >= d_max else int(math.ceil((d_max - c) / w * (1 + 1e-12)))
        Kq = max(D, G)
        out: dict = {"depth": D, "d_max": d_max, "w_min": w, "c": c, "K": Kq, "rounds": None}
        if exact_links:
            out["rounds"] = tb * Kq + self.max_delay + 1
        if self.noise > 0 and self.loss == 0:
            rho = 1.0 - self.noise / w
            Gn = 0 if c >= rho * d_max else int(math.ceil((rho * d_max - c) / (w - self.noise) * (1 + 1e-12)))
            out["band_rounds"] = tb * max(D, Gn)
        if self.loss > 0:
            out["expected_chain_rounds"] = D / (1.0 - self.loss)
        return out

    @property
    def cut_off(self) -> np.ndarray:
        """Mask (model-shaped) of the present followers that reach no destination on the current network.

        They have no equilibrium: with BMC their states rise without bound. :meth:`error`, ``converged``
        and :meth:`field`'s residual refer to the other cells; :meth:`field` reports these as inf.
        """
        d, _, _ = self._sets()
        gone = self._present() & ~self._eff_leaders() & ~np.isfinite(d)
        return gone.reshape(self.shape).copy()

    def _rising(self) -> int:
        """How many cut-off followers hold a finite state (with BMC it rises without bound)."""
        d, act, _ = self._sets()
        gone = act[~np.isfinite(d[act])]
        return int(np.count_nonzero(np.isfinite(self._x[gone])))

    @property
    def max_error(self) -> float:
        """``max |x_i - d_i|`` against the exact distances of the current network (:meth:`error`)."""
        return self.error()

    def error(self) -> float:
        """Largest ``|x_i - d_i|`` over the followers that can reach a destination (cut-off cells excluded,
        see :attr:`cut_off`)."""
        d, _, chk = self._sets()
        if chk.size == 0:
            return 0.0
        return float(np.max(np.abs(self._x[chk] - d[chk])))

    def field(self) -> DistanceField:
        """A :class:`~biasedmin.DistanceField` of the current states on the current network.

        Nodes that cannot reach a destination (or have failed) are reported as inf: they have no
        equilibrium (with BMC their states keep rising). ``converged`` and ``residual`` refer to the nodes
        that reach a destination; ``info["cut_off"]`` counts the present followers that reach none.
        """
        d, act, chk = self._sets()
        x = np.full(self._n, np.inf)
        lead = self._eff_leaders()
        x[chk] = self._x[chk]
        x[lead] = 0.0
        res = self._engine.residual(self.model, x, chk)[2] if chk.size else 0.0
        return DistanceField(self.model, x, lead.copy(), method=f"consensus-{self.mode}", backend=self._engine.name,
                             rounds=self.round, converged=self.converged, residual=res,
                             info={"time": self.time, "cut_off": int(np.count_nonzero(self.cut_off))},
                             engine=self._engine)

    # ------------------------------------------------------------------ changes
    def _flat_nodes(self, nodes: Any, what: str, must_be_free: bool = True) -> np.ndarray:
        if self._is_grid:
            cells = check_cells(nodes, self._free.shape, self._free, what, must_be_free)  # free: the current map
            return np.asarray(self._model0.state_index(cells), dtype=np.int64).reshape(-1)
        if self._model0.labels is not None:  # a graph from networkx: labels (tuples such as (r, c) included)
            ids = labels_of(self._model0, nodes)
        else:
            ids = [nodes] if isinstance(nodes, (int, np.integer)) else list(np.asarray(nodes).ravel().tolist())
        if not ids:
            raise DestinationError(f"no {what} given")
        return np.asarray([node_index(self._model0, v, what) for v in ids], dtype=np.int64)

    def _key(self, i: int) -> Any:
        return divmod(int(i), self._model0.shape[1]) if self._is_grid else int(i)

    def _fresh(self, idx: np.ndarray) -> None:
        """States of nodes that (re)join the network: inf (discrete) or their first reading (continuous)."""
        self._x[idx] = np.inf
        if self.max_delay > 0:
            self._ring[:, idx] = np.inf
        if self.mode == "continuous":
            t = _min_term(self.model, self._x)
            v = t[idx]
            self._x[idx] = np.where(np.isfinite(v), v, 0.0)

    def _flush_links(self, idx: np.ndarray) -> None:
        """Receivers forget what they last heard from nodes that left (a timeout drops the entry)."""
        if self.loss == 0:
            return
        if self._is_grid:
            offs = self._model0.offsets
            for k in range(8):
                src = idx - offs[k]
                ok = (src >= 0) & (src < self._n)
                self._recv[8 * src[ok] + k] = np.inf
        else:
            self._recv[np.isin(self._indices, idx)] = np.inf

    def _init_recv(self) -> None:
        if self._is_grid:
            offs = self._model0.offsets
            src = np.arange(self._n)
            for k in range(8):
                j = src + offs[k]
                ok = (j >= 0) & (j < self._n)
                self._recv[8 * src[ok] + k] = self._x[j[ok]]
        else:
            self._recv[:] = self._x[self._indices]

    def _reset_poison(self, idx: np.ndarray) -> None:
        self._phase[idx] = 0
        self._par[idx] = -1

    def set_weights(self, edges: Any, weights: Any) -> None:
        """Change the weight of existing edges (both directions on an undirected graph).

        ``edges``: one ``(u, v)`` pair or a sequence of pairs; ``weights``: one number or one per edge
        (finite, > 0). The states are kept: a weight that grows leaves them under-estimates (rising value).
        """
        if self._is_grid:
            raise ParameterError("set_weights needs a Graph; on a grid use block/unblock")
        pairs = np.asarray(edges)
        if pairs.ndim == 1:
            pairs = pairs.reshape(1, -1)
        if pairs.ndim != 2 or pairs.shape[1] != 2:
            raise ParameterError(f"edges must be (u, v) pairs, got {edges!r}")
        w = np.broadcast_to(np.asarray(weights, dtype=np.float64), (pairs.shape[0],)) \
            if np.ndim(weights) == 0 else np.asarray(weights, dtype=np.float64)
        if w.shape != (pairs.shape[0],):
            raise ParameterError(f"got {w.size} weights for {pairs.shape[0]} edges")
        slots = []
        for (u, v), wk in zip(pairs.tolist(), w.tolist(), strict=True):
            if not (math.isfinite(wk) and wk > 0):
                raise ParameterError(f"edge ({u}, {v}): weight {wk} must be finite and > 0")
            a = node_index(self._model0, u, "edge end")
            b = node_index(self._model0, v, "edge end")
            both = [(a, b)] if self._model0.directed else [(a, b), (b, a)]
            for p, q in both:
                row = self._indices[self._indptr[p]:self._indptr[p + 1]]
                k = np.flatnonzero(row == q)
                if k.size == 0:
                    raise ParameterError(f"edge ({p}, {q}) does not exist in the graph")
                slots.append((int(self._indptr[p] + k[0]), wk))
        for s, wk in slots:
            self._w[s] = wk
        if self.noise > 0 and self.noise >= self._w_min():
            raise ParameterError(f"noise={self.noise} is no longer below the smallest weight {self._w_min()}")
        self._changed()

    def block(self, cells: Any) -> None:
        """Turn free cells into obstacles (an obstacle appears, a door closes). Grid only.

        A blocked destination stops being one; its state and what neighbours heard from it are dropped.
        """
        idx = self._grid_cells(cells, "cell to block", free=True)
        rest = self._eff_leaders().copy()  # failed destinations are not in force
        rest[idx] = False
        if not rest.any():
            raise DestinationError("blocking these cells would remove every destination (in force)")
        r, c = np.divmod(idx, self._model0.shape[1])
        self._free[r, c] = False
        self._leaders[idx] = False
        self._x[idx] = np.inf
        if self.max_delay > 0:
            self._ring[:, idx] = np.inf
        self._flush_links(idx)
        self._reset_poison(idx)
        self._changed()

    def unblock(self, cells: Any) -> None:
        """Turn obstacle cells into free cells (a door opens). Grid only; new cells start knowing nothing."""
        idx = self._grid_cells(cells, "cell to unblock", free=False)
        r, c = np.divmod(idx, self._model0.shape[1])
        costs = self._model0.costs
        if costs is not None and not np.isfinite(costs[r, c]).all():  # a cost map's obstacle has no finite cost
            k = int(np.flatnonzero(~np.isfinite(costs[r, c]))[0])
            raise ParameterError(f"cell to unblock {(int(r[k]), int(c[k]))} has infinite cost on this cost map")
        self._free[r, c] = True
        self._changed()
        self._fresh(idx)
        self._flush_links(idx)
        if self.loss > 0:  # a new cell has heard nothing yet
            self._recv[(8 * idx[:, None] + np.arange(8)).ravel()] = np.inf
        self._reset_poison(idx)
        self._changed()

    def _grid_cells(self, cells: Any, what: str, free: bool) -> np.ndarray:
        if not self._is_grid:
            raise ParameterError("block/unblock need a GridMap; on a graph use set_weights or fail")
        idx = self._flat_nodes(cells, what, must_be_free=False)
        cols = self._model0.shape[1]
        for i in idx.tolist():
            if bool(self._free.ravel()[i]) != free:
                state = "already an obstacle" if free else "not an obstacle"
                raise DestinationError(f"{what} {divmod(i, cols)} is {state}")
        return np.unique(idx)

    def add_destination(self, nodes: Any) -> None:
        """Make nodes destinations (leaders): their states drop to 0 now."""
        idx = self._flat_nodes(nodes, "destination")
        dead = idx[~self._alive[idx]]
        if dead.size:
            raise DestinationError(f"destination {self._key(dead[0])} has failed; recover it first")
        self._leaders[idx] = True
        self._x[idx] = 0.0
        self._reset_poison(idx)
        self._changed()

    def remove_destination(self, nodes: Any) -> None:
        """Make destinations followers again. Their state (0) is kept: an under-estimate that must rise."""
        idx = self._flat_nodes(nodes, "destination")
        bad = idx[~self._leaders[idx]]
        if bad.size:
            raise DestinationError(f"{self._key(bad[0])} is not a destination")
        rest = self._eff_leaders().copy()  # failed destinations are not in force
        rest[idx] = False
        if not rest.any():
            raise DestinationError("cannot remove every destination (in force): BMC needs at least one leader")
        self._leaders[idx] = False
        self._reset_poison(idx)
        self._changed()

    def fail(self, nodes: Any) -> None:
        """Nodes stop sending and updating (their states are frozen and kept; a failed leader pauses)."""
        idx = self._flat_nodes(nodes, "node to fail")
        bad = idx[~self._alive[idx]]
        if bad.size:
            raise DestinationError(f"node {self._key(bad[0])} has already failed")
        rest = self._eff_leaders().copy()
        rest[idx] = False
        if not rest.any():  # as remove_destination and block refuse it
            raise DestinationError("failing these nodes would fail every destination (in force): BMC needs at least "
                                   "one leader")
        self._alive[idx] = False
        self._flush_links(idx)
        self._reset_poison(idx)
        self._changed()

    def recover(self, nodes: Any) -> None:
        """Failed nodes resume with the states they had when they failed."""
        idx = self._flat_nodes(nodes, "node to recover")
        bad = idx[self._alive[idx]]
        if bad.size:
            raise DestinationError(f"node {self._key(bad[0])} has not failed")
        self._alive[idx] = True
        self._reset_poison(idx)
        self._changed()

    def apply(self, action: str, *, nodes: Any = None, cells: Any = None, edges: Any = None,
              weights: Any = None) -> None:
        """Apply one change by name (the event-script form): ``block``, ``unblock``, ``fail``, ``recover``,
        ``add_destination``, ``remove_destination`` (keyword ``nodes`` or ``cells``) or ``set_weights``
        (``edges``, ``weights``)."""
        if action == "set_weights":
            for name, value in (("edges", edges), ("weights", weights)):
                if value is None:
                    raise ParameterError(f"set_weights needs {name!r}")
            self.set_weights(edges, weights)
            return
        if action not in ("block", "unblock", "fail", "recover", "add_destination", "remove_destination"):
            raise ParameterError(f"unknown action {action!r}")
        target = cells if cells is not None else nodes
        if target is None:
            raise ParameterError(f"{action} needs 'cells' or 'nodes'")
        if self._is_grid:
            target = _cell_pairs(target, action)
        getattr(self, action)(target)

    def __repr__(self) -> str:
        comm = f", max_gap={self.max_gap}, max_delay={self.max_delay}, loss={self.loss}, noise={self.noise}"
        return f"Consensus({self.mode}, n={self._n}, round={self.round}{comm})"


def _cell_pairs(target: Any, action: str) -> list[tuple[int, int]]:
    """The cells of an event as (row, col) pairs: one pair, shape (2,), or a list of them, shape (n, 2)."""
    try:
        arr = np.asarray(target)
    except ValueError:  # ragged lists
        arr = None
    if arr is not None and arr.size == 0:
        return []  # nothing to change: the action itself says so
    if arr is None or arr.dtype == object or not (arr.shape == (2,) or (arr.ndim == 2 and arr.shape[1] == 2)):
        got = "a ragged list" if arr is None or arr.dtype == object else f"shape {arr.shape}"
        raise ParameterError(f"{action}: cells must be one (row, col) pair, shape (2,), or a list of them, shape "
                             f"(n, 2); got {got}: {target!r}")
    if arr.size and not (np.issubdtype(arr.dtype, np.integer) or
                         (np.issubdtype(arr.dtype, np.floating) and np.all(arr == np.round(arr)))):
        raise ParameterError(f"{action}: cells must be integer (row, col) pairs, got {target!r}")
    return [tuple(c) for c in arr.reshape(-1, 2).astype(np.int64).tolist()]


def _min_term(model: Any, x: np.ndarray) -> np.ndarray:
    from . import protocol

    return np.asarray(protocol.min_term(model, x.reshape(state_shape(model)))).ravel()


# ---------------------------------------------------------------------------- event scripts
_ACTIONS = ("block", "unblock", "fail", "recover", "add_destination", "remove_destination", "set_weights")
_EVENT_KEYS = ("round", "at", "action", "nodes", "cells", "edges", "weights")


def load_events(source: str | Path | Iterable[dict]) -> list[dict]:
    """Read an event script: a YAML or JSON file (a list, or ``{"events": [...]}``) or a list of dicts.

    Each event is ``{"round": k, "action": name, "cells" | "nodes" | ("edges", "weights"): ...}``
    (``"at"`` may replace ``"round"``; in continuous mode it is a time). Raises ParameterError with the
    file and event number on a bad entry.
    """
    where = ""
    if isinstance(source, (str, Path)):
        path = Path(source)
        where = f"{path}: "
        try:
            text = path.read_text(encoding="utf-8")
        except OSError as exc:  # a missing or unreadable input file is bad input (exit 3), like a map
            raise MapFormatError(f"cannot read event script: {exc.strerror}", path) from None
        except UnicodeDecodeError as exc:
            raise MapFormatError(f"event script is not text: byte {exc.start} is not UTF-8", path) from None
        try:
            if path.suffix.lower() == ".json":
                data = json.loads(text)
            else:
                import yaml

                data = yaml.safe_load(text)
        except Exception as exc:  # noqa: BLE001 - any parse failure is the user's file
            raise ParameterError(f"{where}not valid {'JSON' if path.suffix == '.json' else 'YAML'}: {exc}") from None
    else:
        data = list(source)
    if isinstance(data, dict):
        data = data.get("events")
    if not isinstance(data, list):
        raise ParameterError(f"{where}an event script is a list of events (or {{'events': [...]}})")
    out = []
    for n, ev in enumerate(data):
        if not isinstance(ev, dict):
            raise ParameterError(f"{where}event {n}: expected a mapping, got {ev!r}")
        at = ev.get("round", ev.get("at"))
        if isinstance(at, bool) or not isinstance(at, (int, float)) or not math.isfinite(at) or at < 0:
            raise ParameterError(f"{where}event {n}: 'round' (or 'at') must be a number >= 0, got {at!r}")
        act = ev.get("action")
        if act not in _ACTIONS:
            raise ParameterError(f"{where}event {n}: action must be one of {_ACTIONS}, got {act!r}")
        unknown = sorted(str(k) for k in ev if k not in _EVENT_KEYS and k != "index")  # index: a loaded event
        if unknown:
            raise ParameterError(f"{where}event {n}: unknown key {unknown[0]!r}; an event has "
                                 f"{', '.join(_EVENT_KEYS)}")
        out.append({**{k: v for k, v in ev.items() if k not in ("round", "at")}, "at": at, "index": n})
    return sorted(out, key=lambda e: (e["at"], e["index"]))


def run_script(consensus: Consensus, events: Any, *, settle: bool = True, until: float | None = None,
               every: float | None = None, callback: Callable[[Consensus], None] | None = None) -> list[dict]:
    """Run ``consensus`` through scheduled changes; returns one record per event.

    The network runs until each event's round (time, in continuous mode), the change is applied, and so
    on; each record says when the field was back at rest after that event (``reconverged``: rounds or time
    after the event, None if the next event came first) and how many followers the change cut off from every
    destination (``cut_off``: a disconnection, not a recovery; ``reconverged`` then refers to the others).
    After the last event the run goes on until ``until`` (a round or time) if given, else with ``settle``
    until at rest. ``callback(consensus)`` is called at the start, every ``every`` rounds (time) if given,
    after every event and at the end.

    Examples
    --------
    >>> import biasedmin as bm
    >>> chain = bm.Graph.from_edges(range(4), range(1, 5))
    >>> net = bm.Consensus(chain, 0)
    >>> recs = run_script(net, [{"round": 10, "action": "set_weights", "edges": [[0, 1]], "weights": 5.0}])
    >>> recs[0]["reconverged"], recs[0]["cut_off"], net.states.tolist()
    (7, 0, [0.0, 5.0, 6.0, 7.0, 8.0])
    """
    evs = load_events(events)
    if every is not None:
        every = positive(every, "every")
    if until is not None:
        until = positive(until, "until", allow_zero=True)
    cb = callback if callback is not None else (lambda net: None)
    cb(consensus)
    records = []
    for n, ev in enumerate(evs):
        _segment(consensus, ev["at"], every, cb)
        consensus.apply(ev["action"], **{k: v for k, v in ev.items() if k not in ("at", "index", "action")})
        cut = int(np.count_nonzero(consensus.cut_off))
        cb(consensus)
        nxt = evs[n + 1]["at"] if n + 1 < len(evs) else until
        if nxt is None and not settle:
            used = None
        else:
            used = _segment(consensus, nxt, every, cb)
        records.append({"at": ev["at"], "action": ev["action"], "reconverged": used, "cut_off": cut})
    if not evs and (until is not None or settle):
        _segment(consensus, until, every, cb)
    cb(consensus)
    return records


def _now(net: Consensus) -> float:
    return net.round if net.mode == "discrete" else net.time


def _segment(net: Consensus, end: float | None, every: float | None, cb: Callable[[Consensus], None]) -> Any:
    """Run to round/time ``end`` (None: until at rest), calling ``cb`` every ``every``; returns the rounds
    (time) after which the network was at rest, or None if it was not by ``end``."""
    if end is not None and net.mode == "discrete":
        end = int(math.ceil(end))
    start = _now(net)
    if net.mode == "discrete":
        b = net.round_bound()
        cap = max([20 * (net._n + 10), *(int(b[k]) + 10 for k in ("rounds", "band_rounds") if b.get(k))])
    else:
        cap = 1e7 * net.eps
    rested = None
    while True:
        now = _now(net)
        left = (end - now) if end is not None else cap - (now - start)
        if left <= 1e-12 * max(1.0, abs(now)):
            return rested
        if rested is not None:
            _run_to(net, end, every, cb)
            return rested
        chunk = left if every is None else min(left, every)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            if net.mode == "discrete":
                net.run_until_converged(max_rounds=max(1, int(round(chunk))))
            else:
                net.run_until_converged(max_rounds=chunk / net.eps)
        if every is not None:
            cb(net)
        if net.at_rest:  # cut-off followers (no equilibrium) aside: the record counts them
            rested = _now(net) - start
            if end is None:
                return rested
        elif every is None and end is None:
            return None


def _run_to(net: Consensus, at: float, every: float | None = None,
            cb: Callable[[Consensus], None] | None = None) -> None:
    """Run to round/time ``at``, calling ``cb`` every ``every`` rounds/time on the way."""
    while True:
        if net.mode == "discrete":
            left = int(math.ceil(at)) - net.round
            if left <= 0:
                return
            k = left if every is None else min(left, max(1, int(round(every))))
            net.run(rounds=k)
            if every is not None and cb is not None and k < left:
                cb(net)
        else:
            if at <= net.time * (1 + 1e-12):
                return
            t = at if every is None else min(at, net.time + every)
            net.run(t_end=t)
            if every is not None and cb is not None and t < at:
                cb(net)
