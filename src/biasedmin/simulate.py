"""``bm.simulate``: the continuous-time BMC dynamics, integrated faithfully, sampled at chosen times."""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ._sigint import guard
from ._validation import initial_states, positive, state_shape, validate
from .engines import Engine, get_engine
from .errors import ConvergenceWarning, ParameterError, StepSizeWarning
from .options import ATOL, RTOL, SETTLE_TOL, SimulateOptions, refuse_moved

__all__ = ["simulate", "Trajectory", "StepSizeWarning", "INTEGRATORS", "INTEGRATOR", "RTOL", "ATOL", "SETTLE_TOL"]

INTEGRATORS = ("dp45", "rk4", "euler")
#: The default integrator (adaptive Dormand-Prince 5(4) with :data:`RTOL` / :data:`ATOL`).
INTEGRATOR = "dp45"
#: Default fixed step of ``"rk4"`` / ``"euler"``: eps divided by this.
FIXED_STEPS_PER_EPS = {"rk4": 50, "euler": 100}
_OPTION_NAMES = ("rtol", "atol", "switch_substeps", "tol", "x0_scale", "progress")


@dataclass
class Trajectory:
    """Samples of a simulated BMC run.

    Attributes
    ----------
    times : ndarray (n_times,)
        Sample times (seconds).
    states : ndarray (n_times, n_nodes) or (n_times, rows, cols)
        States at each sample time (inf on obstacles and on nodes that reach no destination).
    residuals : ndarray (n_times,)
        ``max_i |e_i|`` at each sample. A small residual is not closeness to the answer: while a front is
        still climbing the residual sits at about ``w`` however far the states are from it.
    errors : ndarray (n_times,)
        ``max_i |x_i - d_i|`` at each sample, against the exact equilibrium ``d`` (the one exact event solve
        :func:`simulate` makes), over the nodes that reach a destination.
    e_max, e_min : ndarray (n_times,)
        Largest and smallest residual ``e_i = T(x)_i - x_i`` (Lemma 1: e_max never increases; Lemma 2:
        e_min never decreases).
    eps : float
    steps, rejected : int
        Accepted / rejected integrator steps.
    converged : bool
        Whether the run ended at the equilibrium: :attr:`max_error` ``<= tol * w_min`` (see :func:`simulate`);
        when not, ``info["t_needed"]`` estimates the end time that settling takes.

    Examples
    --------
    >>> import biasedmin as bm
    >>> g, dest = bm.datasets.paper_graph()
    >>> traj = bm.simulate(g, dest, eps=1e-6, t_end=3e-5)
    >>> traj.times.shape, traj.states.shape, traj.converged, bool(traj.max_error < 1e-3)
    ((101,), (101, 10), True, True)
    >>> round(float(traj.final[9]), 6)  # node 10 settles at its distance 7
    7.0
    """

    times: np.ndarray
    states: np.ndarray
    residuals: np.ndarray
    e_max: np.ndarray
    e_min: np.ndarray
    eps: float
    leaders: np.ndarray
    steps: int = 0
    rejected: int = 0
    info: dict = field(default_factory=dict)
    converged: bool = True
    errors: np.ndarray | None = None

    @property
    def final(self) -> np.ndarray:
        """States at the last sample time."""
        return self.states[-1]

    @property
    def final_residual(self) -> float:
        """``max_i |e_i|`` at the last sample time: how far the run ended from equilibrium."""
        return float(self.residuals[-1])

    @property
    def max_error(self) -> float:
        """``max_i |x_i - d_i|`` at the last sample time, against the exact equilibrium: how far the run ended
        from the answer (nodes that reach no destination excluded; they are inf in both)."""
        return float(self.errors[-1]) if self.errors is not None else float("nan")


@guard
def simulate(
    model: Any,
    destinations: Any,
    eps: float = 1e-4,
    t_end: float | None = None,
    *,
    x0: Any = "random",
    seed: int | None = 0,
    sample_times: Any = None,
    n_samples: int = 101,
    integrator: str = INTEGRATOR,
    dt: float | None = None,
    backend: str | Engine = "numba",
    options: SimulateOptions | None = None,
    **moved: Any,
) -> Trajectory:
    """Integrate ``eps * dx_i/dt = -x_i + min_j (x_j + w_ij)`` (leaders held at 0) and sample it.

    Parameters
    ----------
    model : Graph or GridMap
    destinations : node id(s), mask or cells
    eps : float
        Time constant; the front advances about one hop per ``eps``.
    t_end : float
        End time (seconds). Default: long enough to settle, ``eps * (D + 4 sqrt(D) + 30)``.
    x0 : {"random", "zeros", "high"} or array
        Initial states. ``"random"`` is uniform on ``[0, x0_scale)``, with ``options.x0_scale`` defaulting
        to the largest equilibrium distance, so the field starts scrambled at the scale of the answer.
    seed : int or None
        Seed for ``x0="random"``; the same seed gives bit-identical trajectories. None: fresh entropy from
        the operating system, as ``numpy.random.default_rng(None)`` (a different run each call).
    sample_times : array_like, optional
        Times at which states are stored (only these are kept); default ``n_samples`` evenly spaced.
    integrator : {"dp45", "rk4", "euler"}
        ``"dp45"``: adaptive Dormand-Prince 5(4) with ``options.rtol``/``atol`` (default; at the defaults
        :data:`RTOL` / :data:`ATOL` the trajectory is within about 1e-6 of a tight solve_ivp reference and of
        the exact chain solution). ``"rk4"``/``"euler"``: fixed step ``dt`` (default ``eps / 50`` and
        ``eps / 100``); explicit steps are stable for BMC only up to ``dt = eps`` (two nodes that are each
        other's argmin form a 2-cycle), so a larger ``dt`` is clamped with a :class:`StepSizeWarning`. Euler
        with ``dt = eps`` is exactly the synchronous discrete BMC. With ``"dp45"`` a ``dt`` caps the step.
    backend : str or Engine
        The engine; it must run the ODE (``backend="dask"`` does not: a ParameterError says so).
    options : SimulateOptions, optional
        The rarely changed knobs (:class:`~biasedmin.SimulateOptions`): ``rtol``, ``atol``,
        ``switch_substeps`` (grids with ``"dp45"``: after each step, the cells whose parent switched within
        the step, or whose error failed their own tolerance, and the followers next to them are
        re-integrated with k RK4 substeps, checked against k / 2; at a switch the right-hand side is only
        continuous, so these few cells carry nearly all the error: 3-40x smaller at the same tolerance,
        benchmarks/README.md, P3, at about twice the cost per step), ``tol`` (the run counts as settled,
        ``Trajectory.converged``, when its final residual is at most ``tol`` times the smallest weight),
        ``x0_scale`` and ``progress`` (a rich progress bar over the sample times).

    Returns
    -------
    Trajectory

    Warns
    -----
    ConvergenceWarning
        When the run ends (at ``t_end`` or the last sample time) before it settled: the message gives the
        final error against the exact equilibrium, the residual and about the end time settling takes,
        ``eps * (D + 3.8 sqrt(D))`` with ``D`` the hop depth (estimated as the largest distance over the
        smallest weight).

    Examples
    --------
    >>> import biasedmin as bm
    >>> g, dest = bm.datasets.paper_graph()
    >>> traj = bm.simulate(g, dest, eps=1e-6, t_end=5e-5, seed=1)
    >>> bool(abs(traj.final - bm.solve(g, dest).distances).max() < 1e-6)
    True
    >>> tight = bm.simulate(g, dest, eps=1e-6, t_end=5e-5, options=bm.SimulateOptions(rtol=1e-11, atol=1e-13))
    >>> tight.converged
    True
    """
    if moved:
        refuse_moved("simulate", moved, {k: f"options=bm.SimulateOptions({k}=...)" for k in _OPTION_NAMES})
    model, leaders = validate(model, destinations)
    eps = positive(eps, "eps")
    if integrator not in INTEGRATORS:
        raise ParameterError(f"unknown integrator {integrator!r}; choose one of {INTEGRATORS}")
    if options is None:
        options = SimulateOptions()
    elif not isinstance(options, SimulateOptions):
        raise ParameterError(f"options must be a bm.SimulateOptions, got {type(options).__name__}")
    ds, max_step = _step_sizes(integrator, dt, eps)
    engine = get_engine(backend)
    engine.check("integrate", model, integrator)
    exact = engine.reachable_states(model, leaders)  # the one exact solve: reachability, depth, x0 scale
    finite = exact[np.isfinite(exact)]
    dmax = float(finite.max()) if finite.size else 0.0
    times = _sample_times(model, t_end, sample_times, n_samples, eps, dmax)
    with np.errstate(over="ignore"):
        s_samples = times / eps
    _check_budget(model, s_samples, ds, integrator)
    scale = options.x0_scale if options.x0_scale is not None else max(dmax, 1.0)
    x0_arr = initial_states(model, x0, seed, scale)
    bar = _progress(options.progress, float(s_samples[-1]))
    try:
        res = engine.integrate(model, leaders, x0=x0_arr, s_samples=s_samples, reach=exact, rtol=options.rtol,
                               atol=options.atol, integrator=integrator, ds=ds,
                               progress=bar.update if bar else None, max_step=max_step,
                               switch_substeps=options.switch_substeps)
    finally:
        if bar:
            bar.close()
    shape = state_shape(model)
    states = np.stack([s.reshape(shape) for s in res.states])
    resid = np.maximum(np.abs(res.e_max), np.abs(res.e_min))
    errors = _errors(states, exact)
    info = {"integrator": integrator, "x0_scale": scale, "residual": float(resid[-1]), **res.info}
    converged = _settled(model, float(errors[-1]), options.tol, eps, float(times[-1]), dmax, info)
    return Trajectory(times, states, resid, res.e_max, res.e_min, eps, leaders.reshape(shape), res.steps,
                      res.rejected, info, converged, errors)


def _errors(states: np.ndarray, exact: np.ndarray) -> np.ndarray:
    """``max_i |x_i(t) - d_i|`` per sample over the nodes with a finite distance (0 when there are none)."""
    reach = np.flatnonzero(np.isfinite(exact))
    if reach.size == 0:
        return np.zeros(states.shape[0])
    flat = states.reshape(states.shape[0], -1)
    out = np.empty(states.shape[0])
    for k in range(states.shape[0]):  # one sample at a time: no second copy of every stored state
        out[k] = np.max(np.abs(flat[k, reach] - exact[reach]))
    return out


def _sample_times(model: Any, t_end: Any, sample_times: Any, n_samples: Any, eps: float, dmax: float) -> np.ndarray:
    """The sample times of :func:`simulate`, validated; the memory of the stored samples is checked here, once,
    before any array of that size exists."""
    if t_end is None and sample_times is None:
        depth = dmax / model.min_weight
        t_end = eps * (depth + 4 * np.sqrt(depth) + 30)
    if sample_times is None:
        t_end = positive(t_end, "t_end")
        if not isinstance(n_samples, (int, np.integer)) or n_samples < 2:
            raise ParameterError(f"n_samples must be an integer >= 2, got {n_samples!r}")
        _check_samples(model, int(n_samples))
        return np.linspace(0.0, t_end, int(n_samples))
    try:
        times = np.asarray(sample_times, dtype=np.float64).ravel()
    except (TypeError, ValueError):
        raise ParameterError(f"sample_times must be an array of numbers, got {sample_times!r}") from None
    if times.size == 0 or not np.all(np.isfinite(times)) or np.any(times < 0):
        raise ParameterError("sample_times must be finite, non-negative times")
    if np.any(np.diff(times) < 0):
        raise ParameterError("sample_times must be sorted in increasing order")
    if t_end is not None and positive(t_end, "t_end") < times[-1]:
        raise ParameterError(f"t_end={t_end} is before the last sample time {times[-1]}")
    _check_samples(model, times.size)
    return times


def _check_samples(model: Any, n_samples: int) -> None:
    """Refuse sample counts whose stored states cannot fit in memory."""
    from ._memory import require

    n_states = model.n_states
    require(8.0 * (n_states + 1) * n_samples, f"storing {n_samples:,} samples of {n_states:,} states", ParameterError)


def _step_sizes(integrator: str, dt: Any, eps: float) -> tuple[float | None, float]:
    """Scaled fixed step ``dt / eps`` (None for dp45) and dp45's largest scaled step; ``dt > eps`` is clamped.

    ``dt`` is validated here, once."""
    if dt is not None:
        dt = positive(dt, "dt")
    if integrator == "dp45":
        return None, 1.0 if dt is None else min(1.0, dt / eps)
    if dt is None:
        dt = eps / FIXED_STEPS_PER_EPS[integrator]
    if dt > eps:
        warnings.warn(f"dt={dt:g} exceeds the stability limit dt <= eps={eps:g} of explicit steps for BMC; "
                      f"clamped to {eps:g}", StepSizeWarning, stacklevel=3)
        dt = eps
    return dt / eps, 1.0


def _settled(model: Any, error: float, tol: float, eps: float, t_end: float, dmax: float, info: dict) -> bool:
    """Whether the final error against the exact equilibrium is within ``tol * w_min``; if not, warn with the
    end time settling takes (the residual alone can be small while a front is still far from the answer)."""
    w_min = model.min_weight
    target = tol * w_min
    info["max_error"] = error
    if error <= target:
        return True
    depth = dmax / w_min
    need = eps * (depth + 3.8 * np.sqrt(depth))
    info["t_needed"] = float(need)
    msg = (f"simulate stopped at t = {t_end:.6g} s before the dynamics settled: max |x_i - d_i| = {error:.3g} "
           f"against the exact distances (d_max = {dmax:.6g}; tol * w_min = {target:.3g}), residual max|e_i| = "
           f"{info['residual']:.3g} (near w_min while a front still climbs); settling takes about "
           f"eps * (D + 3.8 sqrt(D)) = {need:.3g} s (D ~ {depth:.0f} hops)")
    if need > t_end:
        msg += ": raise t_end (or lower eps)"
    else:
        msg += ", less than this run: states below their distances rise slowly (about eps * shortfall / w_min); "
        msg += "raise t_end"
    warnings.warn(msg, ConvergenceWarning, stacklevel=3)
    return False


#: Most integration steps a simulate call may take (about a minute on a small map); refused beyond.
MAX_STEPS = 2e8


def _check_budget(model: Any, s_samples: np.ndarray, ds: float | None, integrator: str) -> None:
    """Refuse before integrating a run that cannot finish (the samples' memory: :func:`_check_samples`)."""
    s_end = float(s_samples[-1])
    # dp45 takes steps of at most one eps (max_step), fixed-step integrators steps of ds eps
    steps = s_end / (ds if ds is not None else 1.0)
    if not np.isfinite(steps) or steps > MAX_STEPS:
        raise ParameterError(f"t_end / eps = {s_end:.3g} needs at least {steps:.3g} {integrator} steps (limit "
                             f"{MAX_STEPS:.0e}); shorten t_end or raise eps (the dynamics settle within about "
                             f"eps * (D + 4 sqrt(D)), D the hop depth)")


class _Bar:
    def __init__(self, total: float) -> None:
        from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

        self._p = Progress(TextColumn("simulating"), BarColumn(), TextColumn("t/eps {task.completed:.0f}"),
                           TimeElapsedColumn(), transient=True)
        self._p.start()
        self._task = self._p.add_task("sim", total=total)

    def update(self, s: float) -> None:
        self._p.update(self._task, completed=s)

    def close(self) -> None:
        self._p.stop()


def _progress(enabled: bool, total: float) -> _Bar | None:
    return _Bar(total) if enabled else None
