"""The default engine: compiled numba kernels on CSR graphs and directly on grids (implicit neighbours)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..errors import ParameterError
from . import _kernels as K
from ._topology import topology
from .base import IntegrateResult, RelaxResult

METHODS = ("event", "synchronous", "asynchronous", "continuous")


class NumbaEngine:
    """Runs the BMC protocol with numba kernels (``cache=True``; ``parallel=True`` where a method allows)."""

    name = "numba"

    # ------------------------------------------------------------------ equilibria
    def reachable_states(self, model: Any, leaders: np.ndarray) -> np.ndarray:
        """Exact equilibrium by the event-triggered method (inf where no leader is reachable)."""
        x = np.full(leaders.shape[0], np.inf)
        x[leaders] = 0.0
        K.event_relax(x, np.flatnonzero(leaders).astype(np.int64), *topology(model, reverse=True))
        return x

    def equilibrium(self, model: Any, leaders: np.ndarray, method: str, *, x0: np.ndarray | None = None,
                    tol: float = 0.0, max_rounds: int = 0, seed: int = 0, order: str = "random",
                    **options: Any) -> RelaxResult:
        if method == "event":
            x = np.full(leaders.shape[0], np.inf)
            x[leaders] = 0.0
            upd = K.event_relax(x, np.flatnonzero(leaders).astype(np.int64), *topology(model, reverse=True))
            return RelaxResult(x, "event", rounds=1, updates=int(upd))
        exact = self.reachable_states(model, leaders)
        act = np.flatnonzero(np.isfinite(exact) & ~leaders).astype(np.int64)
        x = _start(exact, leaders, act, x0)
        topo = topology(model)
        if max_rounds <= 0:
            max_rounds = 10 * (act.shape[0] + 10)
        if method == "synchronous":
            rounds, ok, nchg = K.sync_rounds(x, act, int(max_rounds), float(tol), *topo)
        elif method == "asynchronous":
            rounds, ok, nchg = K.async_rounds(x, act, int(max_rounds), float(tol), int(seed) & 0xFFFFFFFF,
                                              order == "sweep", *topo)
        elif method == "continuous":
            return self._continuous_equilibrium(model, leaders, x, act, tol, max_rounds, options)
        else:
            raise ParameterError(f"unknown method {method!r}; choose one of {METHODS}")
        _, _, res = K.residual_max(x, act, *topo)
        return RelaxResult(x, method, rounds=int(rounds), converged=bool(ok), residual=float(res),
                           info={"changed_last_round": int(nchg)})

    def _continuous_equilibrium(self, model, leaders, x, act, tol, max_time, options) -> RelaxResult:
        topo = topology(model)
        wmin = _min_weight(model)
        target = max(float(tol), 1e-13) * wmin
        rtol = float(options.get("rtol", 1e-8))
        atol = float(options.get("atol", 1e-10))
        s, h, steps, rej = 0.0, 0.1, 0, 0
        chunk = 8.0
        s_limit = float(max_time) if max_time else 1e9
        res = math.inf
        while s < s_limit:
            s_next = min(s + chunk, s_limit)
            s, h, a, r = K.dp45_advance(x, act, s, s_next, h, rtol, atol, 1.0, 10**9, *topo)
            steps += a
            rej += r
            _, _, res = K.residual_max(x, act, *topo)
            if res <= target:
                break
            chunk = min(chunk * 1.5, 1e4)
        return RelaxResult(x, "continuous", rounds=steps, converged=res <= target, residual=float(res),
                           info={"time_over_eps": s, "rejected_steps": rej})

    # ------------------------------------------------------------------ ODE
    def integrate(self, model: Any, leaders: np.ndarray, *, x0: np.ndarray, s_samples: np.ndarray,
                  rtol: float = 1e-8, atol: float = 1e-10, integrator: str = "dp45", ds: float | None = None,
                  progress: Any = None, **options: Any) -> IntegrateResult:
        exact = self.reachable_states(model, leaders)
        act = np.flatnonzero(np.isfinite(exact) & ~leaders).astype(np.int64)
        x = np.array(x0, dtype=np.float64, copy=True)
        x[leaders] = 0.0
        x[~np.isfinite(exact)] = np.inf
        topo = topology(model)
        states, emax, emin = [], [], []
        s, h = 0.0, (ds if ds else 0.05)
        steps = rej = 0
        hmax = float(options.get("max_step", 1.0))
        for target in s_samples:
            if target > s:
                if integrator == "dp45":
                    s, h, a, r = K.dp45_advance(x, act, s, float(target), h, rtol, atol, hmax, 10**9, *topo)
                    steps += a
                    rej += r
                else:
                    n = max(1, int(math.ceil((target - s) / ds - 1e-9)))
                    K.fixed_advance(x, act, n, (target - s) / n, 1 if integrator == "euler" else 4, *topo)
                    steps += n
                    s = float(target)
            e1, e0, _ = K.residual_max(x, act, *topo)
            states.append(x.copy())
            emax.append(e1)
            emin.append(e0)
            if progress is not None:
                progress(s)
        return IntegrateResult(states, np.array(emax), np.array(emin), steps, rej)

    # ------------------------------------------------------------------ paths
    def trace(self, model: Any, x: np.ndarray, start: int, leaders: np.ndarray, rtol: float, atol: float,
              max_len: int) -> np.ndarray:
        return K.trace_path(x, int(start), leaders, rtol, atol, int(max_len), *topology(model))


def _start(exact: np.ndarray, leaders: np.ndarray, act: np.ndarray, x0: np.ndarray | None) -> np.ndarray:
    """Initial states: leaders 0, unreachable inf, evolving nodes from x0 (default +inf: exact in D rounds)."""
    x = exact.copy()
    if x0 is None:
        x[act] = np.inf
    else:
        x[act] = x0[act]
    return x


def _min_weight(model: Any) -> float:
    from ..graph import Graph

    if isinstance(model, Graph):
        return float(model.weights.min()) if model.weights.size else 1.0
    return float(model.resolution)


def make_engine(**options: Any) -> NumbaEngine:
    return NumbaEngine()
