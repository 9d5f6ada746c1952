"""The engine interface: every operation the api runs on an engine, and what those operations return.

This module sits below both the api (``solve``, ``simulate``, ``iterate``, ``Consensus``, the fields) and the
engines, and imports neither. An engine implements the operations it can and answers
:meth:`Engine.can_run` for each (networkx's ``_can_backend_run`` is the model): ``True``, or a sentence
saying why not, which the api raises as a :class:`~biasedmin.ParameterError`. The api never probes an engine
with ``hasattr``.

Operations (``op`` names of :meth:`Engine.can_run`):

============================  ==================================================================
``"equilibrium"``             relax to the fixed point by ``method`` (event, synchronous, ...)
``"solve_field"``             the equilibrium kept where the engine computed it (a distributed field)
``"reachable_states"``        exact distances (inf where no leader is reachable)
``"integrate"``               the ODE, sampled at scaled times ``s = t / eps``
``"trace"``                   one shortest path by exact argmins
``"rounds"``                  discrete rounds of a running network over faulty links (``Consensus``)
``"advance"``                 continuous time of a running network (``Consensus``)
``"residual"``                the largest and smallest residual ``T(x)_i - x_i``
``"hops"``                    fewest hops of a shortest path of every node
``"batch"``                   many independent exact solves of one model (``bm.solve_many``)
``"expand"``                  distances *from* sources along the edges, and their shortest-path tree
============================  ==================================================================
"""

from __future__ import annotations

import abc
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import ParameterError

OPERATIONS = ("equilibrium", "solve_field", "reachable_states", "integrate", "trace", "rounds", "advance",
              "residual", "hops", "batch", "expand")


# ============================================================================ what every engine refuses
#: Operations (and, for ``equilibrium``, methods) whose states may start or drift below the true distances, and
#: which therefore need every weight > 0: a cycle of zero-weight edges that reaches no leader holds any common
#: value below the truth as an equilibrium (the paper's theorem assumes w_ij > 0).
NEEDS_POSITIVE_WEIGHTS = {"integrate": None, "advance": None, "rounds": None, "equilibrium": ("continuous",)}


def zero_weight_reason(op: str, model: Any, method: str | None) -> str | None:
    """Why ``op`` (with ``method``) cannot run on ``model``'s zero-weight edges, or None when it can."""
    if op not in NEEDS_POSITIVE_WEIGHTS or float(getattr(model, "min_weight", 1.0)) > 0:
        return None
    methods = NEEDS_POSITIVE_WEIGHTS[op]
    if methods is not None and method not in methods:
        return None
    what = {"integrate": "the continuous dynamics (simulate)", "advance": "continuous Consensus",
            "rounds": "Consensus rounds from its running states"}.get(op, f"method {method!r}")
    return (f"the graph has zero-weight edges: {what} needs w_ij > 0 (a cycle of zero-weight edges that reaches "
            "no leader has a continuum of equilibria below the true distances); method='event' (Dijkstra's "
            "order, the default of bm.solve) is exact for w_ij >= 0, and so are discrete rounds from +inf")


# ============================================================================ results of operations
@dataclass
class RelaxResult:
    """What an engine's equilibrium run returns (flat state layout)."""

    x: np.ndarray
    method: str
    rounds: int = 0
    converged: bool = True
    updates: int = 0
    residual: float = 0.0
    info: dict[str, Any] = field(default_factory=dict)


@dataclass
class IntegrateResult:
    """What an engine's ODE integration returns: states at the requested scaled times s = t / eps."""

    states: list[np.ndarray]
    e_max: np.ndarray
    e_min: np.ndarray
    steps: int
    rejected: int
    info: dict = field(default_factory=dict)


@dataclass
class LinkState:
    """What a running network keeps between discrete rounds; ``bm.Consensus`` owns it, engines update it in place.

    ``x`` states; ``ring`` the last ``max_delay + 1`` rounds of states (delays); ``recv`` the last value
    received per link slot (loss); ``last`` the round each node last updated (activation gap); ``phase`` and
    ``par`` the poison remedy's per-node phase and parent.
    """

    x: np.ndarray
    ring: np.ndarray
    recv: np.ndarray
    last: np.ndarray
    phase: np.ndarray
    par: np.ndarray


@dataclass(frozen=True)
class RoundPlan:
    """Which nodes a batch of discrete rounds updates and when it stops.

    ``act`` evolving followers, ``chk`` the followers that reach a destination (their rest decides the stop),
    ``watch`` the mask of ``chk``, ``alive`` the present nodes; ``stop``: 0 run all ``n_rounds``, 1 stop at
    rest, 2 stop when every watched state is inside ``[lo, hi]`` (noise band); ``tol`` a change that counts.
    """

    act: np.ndarray
    chk: np.ndarray
    watch: np.ndarray
    alive: np.ndarray
    first_round: int
    n_rounds: int
    stop: int
    tol: float
    lo: np.ndarray
    hi: np.ndarray


@dataclass
class BatchResult:
    """What an engine's batch of independent problems returns (flat state indices).

    With sources: ``lengths`` (one per problem, inf where no destination is reachable) and, when asked,
    ``paths`` (flat node indices from the source to a destination; empty where unreachable). Without sources:
    ``states`` (one flat exact state vector per problem). ``info``: what the engine measured (``updates``,
    ``seconds``, ``workers``, ...).
    """

    lengths: np.ndarray | None = None
    paths: list[np.ndarray] | None = None
    states: list[np.ndarray] | None = None
    info: dict[str, Any] = field(default_factory=dict)


# ============================================================================ what a field answers
class FieldResult(abc.ABC):
    """What every distance field answers, in memory (:class:`biasedmin.DistanceField`) or distributed.

    Attributes every field has: ``model``, ``distances`` (model-shaped; a Dask array on the Dask engine),
    ``method``, ``backend``, ``rounds``, ``converged``, ``residual``, ``info``.
    """

    model: Any
    method: str
    backend: str
    rounds: int
    converged: bool
    residual: float
    info: dict

    @abc.abstractmethod
    def distance(self, source: Any) -> float:
        """Distance from ``source`` to the nearest destination (inf if none is reachable)."""

    @abc.abstractmethod
    def path(self, source: Any) -> list:
        """One shortest path from ``source`` to its nearest destination."""

    @abc.abstractmethod
    def path_length(self, path: list) -> float:
        """Sum of the edge weights along ``path``, from the destination end."""

    @abc.abstractmethod
    def local(self) -> FieldResult:
        """The field in this process (itself when it is in memory; a distributed field gathers)."""

    def parents(self, node: Any, rtol: float | None = None, atol: float | None = None) -> list:
        """Parent set of ``node`` (the neighbours attaining the min, with floating-point ties)."""
        return self.local().parents(node, rtol, atol)

    def all_paths(self, source: Any, limit: int | None = None, rtol: float | None = None,
                  atol: float | None = None) -> Iterator[list]:
        """Every shortest path from ``source`` (ties), as an iterator."""
        return self.local().all_paths(source, limit, rtol, atol)

    def destination(self, source: Any) -> Any:
        """The destination reached by :meth:`path` from ``source``."""
        return self.path(source)[-1]


@dataclass(frozen=True)
class FieldSupport:
    """What the api lends an engine whose field stays distributed, so that the engine imports no api module.

    ``node_index(model, node, what)``: the flat state index of a node id, label or cell (validated);
    ``local_field(model, x, leaders, **meta)``: the in-memory field of gathered states;
    ``path_length(model, path)``: the length of a path of a graph.
    """

    node_index: Any
    local_field: Any
    path_length: Any


# ============================================================================ the interface
class Engine(abc.ABC):
    """Interchangeable implementation of the BMC operations (see DESIGN.md, engines).

    Subclasses set :attr:`name`, implement :meth:`can_run` and the operations it accepts; the others keep
    the defaults below, which raise ``NotImplementedError`` (the api asks :meth:`can_run` first, so a user
    never sees them).
    """

    name: str = "engine"

    @abc.abstractmethod
    def can_run(self, op: str, model: Any, method: str | None = None) -> bool | str:
        """``True`` if this engine runs ``op`` on ``model`` (with ``method``), else the reason it does not."""

    def check(self, op: str, model: Any, method: str | None = None) -> None:
        """Raise :class:`~biasedmin.ParameterError` with the reason when :meth:`can_run` refuses ``op``."""
        ok = self.can_run(op, model, method)
        if ok is not True:
            raise ParameterError(str(ok))

    def _missing(self, op: str) -> NotImplementedError:
        return NotImplementedError(f"backend {self.name!r} does not implement {op!r}")

    # -- equilibria
    def equilibrium(self, model: Any, leaders: np.ndarray, method: str, *, x0: np.ndarray | None = None,
                    tol: float = 0.0, max_rounds: int = 0, seed: int = 0, order: str = "random",
                    reach: np.ndarray | None = None, **options: Any) -> RelaxResult:
        """Relax to the fixed point by ``method``; ``reach`` (exact states, when the caller has them) saves the
        exact solve that tells which nodes reach a leader."""
        raise self._missing("equilibrium")

    def solve_field(self, model: Any, leaders: np.ndarray, method: str, *, support: FieldSupport,
                    x0: Any = None, max_rounds: int = 0) -> FieldResult:
        """The equilibrium as a field that stays where the engine computed it."""
        raise self._missing("solve_field")

    def reachable_states(self, model: Any, leaders: np.ndarray) -> np.ndarray:
        """Exact equilibrium (inf where no leader is reachable), flat."""
        raise self._missing("reachable_states")

    # -- dynamics
    def integrate(self, model: Any, leaders: np.ndarray, *, x0: np.ndarray, s_samples: np.ndarray,
                  reach: np.ndarray | None = None, **options: Any) -> IntegrateResult:
        """Integrate ``dx/ds = T(x) - x`` from ``x0`` and sample it at ``s_samples`` (options: ``rtol``,
        ``atol``, ``integrator``, ``ds``, ``max_step``, ``switch_substeps``, ``progress``, ...)."""
        raise self._missing("integrate")

    def advance(self, model: Any, x: np.ndarray, act: np.ndarray, s0: float, s1: float, h: float, *,
                rtol: float, atol: float, quiet: float = 1e-3) -> tuple[float, float, int, int]:
        """Adaptive steps of the ODE from ``s0`` to ``s1`` in place on ``x`` for the nodes ``act``; returns
        (s, next step, accepted, rejected)."""
        raise self._missing("advance")

    def rounds(self, model: Any, links: LinkState, plan: RoundPlan, faults: Any, *, seed: int,
               classical: bool = False, poison: bool = False) -> tuple[int, bool]:
        """Discrete rounds over faulty links in place on ``links``; returns (rounds done, stopped early)."""
        raise self._missing("rounds")

    # -- queries
    def trace(self, model: Any, x: np.ndarray, start: int, leaders: np.ndarray, max_len: int) -> np.ndarray:
        """Exact argmins from ``start`` to a leader; empty if every argmin is already on the path."""
        raise self._missing("trace")

    def residual(self, model: Any, x: np.ndarray, act: np.ndarray) -> tuple[float, float, float]:
        """(largest, smallest, largest absolute) residual ``T(x)_i - x_i`` over ``act``."""
        raise self._missing("residual")

    def hops(self, model: Any, d: np.ndarray, leaders: np.ndarray) -> np.ndarray:
        """Fewest hops of a shortest path of every node on the exact states ``d`` (-1 where none)."""
        raise self._missing("hops")

    # -- batches
    def batch(self, model: Any, leaders: list[np.ndarray], sources: np.ndarray | None = None, *,
              paths: bool = False, progress: Callable[[int], None] | None = None) -> BatchResult:
        """Independent exact solves of one model: problem ``k`` has the leaders ``leaders[k]`` (flat indices)
        and, when ``sources`` is given, the source ``sources[k]`` (its length, and its path if ``paths``);
        without sources every problem's whole field (``states``). ``progress(done)`` after problems finish."""
        raise self._missing("batch")
    # -- the drop-ins' orientation (scipy.sparse.csgraph, networkx): from sources, along the edges
    def expand(self, model: Any, sources: np.ndarray, *, limit: float = np.inf,
               predecessors: bool = True) -> tuple[np.ndarray, np.ndarray | None, np.ndarray]:
        """Exact distances from the nearest of ``sources`` (node ids) along the edges of a graph (row ``u``
        holds the edges ``u -> v``; BMC's own operations solve toward leaders, along the reversed edges),
        inf beyond ``limit``, with a shortest-path tree found in the same search: ``(d, pred, order)``.
        ``pred`` is int32, -1 at the sources and at unreached nodes, ``d[v] == d[pred[v]] + w`` exactly, and
        has no cycles (zero-weight cycles included); ``order`` lists the reached nodes by nondecreasing
        distance (the order they settled). ``predecessors=False``: ``pred`` is None (not recorded)."""
        raise self._missing("expand")
