"""The default engine: compiled numba kernels on CSR graphs and directly on grids (implicit neighbours)."""

from __future__ import annotations

import math
import warnings
from typing import Any

import numba
import numpy as np

from ...errors import ParameterError
from ...graph import Graph
from ...grid import GridMap
from ..base import BatchResult, Engine, IntegrateResult, LinkState, RelaxResult, RoundPlan, zero_weight_reason
from . import _common as K
from . import batch as B
from . import comm as CM
from . import csr_ode as C
from . import grid_event as F
from . import grid_event_parallel as GP
from . import grid_nd as ND
from . import grid_ode as T
from . import grid_weighted as W
from . import rounds as R
from .csr_event import bucket_plan, csr_buckets, csr_event, csr_expand, event_relax, weight_range
from .reorder import cached_order
from .threads import barriers_cheap
from .threads import decide as decide_threads
from .topology import topology

METHODS = ("event", "synchronous", "asynchronous", "continuous")
INTEGRATORS = ("dp45", "rk4", "euler")
DTYPES = (np.float64, np.float32)


class PrecisionWarning(UserWarning):
    """float32 distances beyond 2**24 steps: neighbouring states may round to the same value."""


class NumbaEngine(Engine):
    """Runs the BMC protocol with numba kernels (``cache=True``; ``parallel=True`` where a method allows).

    ``threads``: threads of the parallel kernels. ``None`` (default) lets :func:`.threads.decide` choose
    (``BIASEDMIN_THREADS``, else the cores of the CPU affinity that other runnable tasks leave idle).
    """

    name = "numba"

    def __init__(self, threads: int | None = None, limit: float | None = None) -> None:
        if threads is not None and (not isinstance(threads, (int, np.integer)) or threads < 1):
            raise ParameterError(f"threads must be a positive integer, got {threads!r}")
        self.threads = threads
        # the event search's early stop (scipy's limit, networkx's cutoff); None: run to the end
        if limit is not None and (isinstance(limit, bool) or not isinstance(limit, (int, float, np.number))
                                  or not float(limit) >= 0):
            raise ParameterError(f"limit must be a number >= 0, got {limit!r}")
        self.limit = None if limit is None else float(limit)

    def _threads(self) -> int:
        return decide_threads(self.threads)

    def can_run(self, op: str, model: Any, method: str | None = None) -> bool | str:
        """Every operation on a Graph or GridMap; ``solve_field`` (a distributed field) is for scale-out
        engines: this one returns states, which the api wraps in a :class:`~biasedmin.DistanceField`."""
        if not isinstance(model, (GridMap, Graph)):
            return f"backend 'numba' runs on a Graph or GridMap, got {type(model).__name__}"
        if op == "solve_field":
            return "backend 'numba' returns states (operation 'equilibrium'), not a distributed field"
        if op == "equilibrium" and method is not None and method not in METHODS:
            return f"unknown method {method!r}; choose one of {METHODS}"
        if op == "integrate" and method is not None and method not in INTEGRATORS:
            return f"unknown integrator {method!r}; choose one of {INTEGRATORS}"
        if op not in _OPS:
            return f"backend 'numba' has no operation {op!r}"
        if op == "batch" and method not in (None, "event"):
            return (f"a batch (bm.solve_many) is solved by the exact event method; method {method!r} converges to "
                    "the same distances: use method='event' (or 'auto'), or loop over bm.solve for its dynamics")
        if self.limit is not None and op == "batch":
            return "limit is an option of bm.solve; bm.solve_many stops each search at its source by itself"
        if op == "expand" and not isinstance(model, Graph):
            return f"operation 'expand' runs on a Graph, got {type(model).__name__}"
        if self.limit is not None and op == "equilibrium" and method != "event":
            return f"limit stops the event method early: it goes with method 'event' (or 'auto'), got method {method!r}"
        return zero_weight_reason(op, model, method) or True

    # ------------------------------------------------------------------ equilibria
    def reachable_states(self, model: Any, leaders: np.ndarray) -> np.ndarray:
        """Exact equilibrium by the event-triggered method (inf where no leader is reachable)."""
        return event_states(model, leaders)[0]

    def equilibrium(self, model: Any, leaders: np.ndarray, method: str, *, x0: np.ndarray | None = None,
                    tol: float = 0.0, max_rounds: int = 0, seed: int = 0, order: str = "random",
                    reach: np.ndarray | None = None, **options: Any) -> RelaxResult:
        if method == "event" and self.limit is not None:
            if options.get("dtype") is not None:
                raise ParameterError(f"limit stops the event method early on float64 states, got dtype "
                                     f"{options['dtype']!r}")
            return _limited_event(model, leaders, self.limit)
        if method == "event":
            workers = 1
            if _unit_grid(model) and model.n_states >= GP.PARALLEL_MIN_CELLS:
                workers = self._threads()
            info: dict[str, Any] = {}
            x, upd = event_states(model, leaders, options.get("dtype", np.float64), workers, info)
            return RelaxResult(x, "event", rounds=1, updates=int(upd), info=info)
        exact = self.reachable_states(model, leaders) if reach is None else reach
        act = np.flatnonzero(np.isfinite(exact) & ~leaders).astype(np.int64)
        x = _start(exact, leaders, act, x0)
        topo = topology(model)
        if max_rounds <= 0:
            max_rounds = 10 * (act.shape[0] + 10)
        if method == "synchronous":
            rounds, ok, nchg = R.sync_rounds(x, act, int(max_rounds), float(tol), *topo)
        elif method == "asynchronous":
            rounds, ok, nchg = R.async_rounds(x, act, int(max_rounds), float(tol), int(seed) & 0xFFFFFFFF,
                                              order == "sweep", *topo)
        elif method == "continuous":
            return self._continuous_equilibrium(model, leaders, x, act, tol, max_rounds, options)
        else:
            raise ParameterError(f"unknown method {method!r}; choose one of {METHODS}")
        _, _, res = R.residual_max(x, act, *topo)
        return RelaxResult(x, method, rounds=int(rounds), converged=bool(ok), residual=float(res),
                           info={"changed_last_round": int(nchg)})

    def _continuous_equilibrium(self, model, leaders, x, act, tol, max_time, options) -> RelaxResult:
        topo = topology(model)
        wmin = model.min_weight
        target = max(float(tol), 1e-13) * wmin
        rtol = float(options.get("rtol", 1e-8))
        atol = float(options.get("atol", 1e-10))
        s, h, steps, rej = 0.0, 0.1, 0, 0
        chunk = 8.0
        # the wave needs about D + c sqrt(D) + ln(E0 / tol) time constants, and D <= number of nodes
        s_limit = float(max_time) if max_time else 4.0 * act.shape[0] + 1000.0
        res = math.inf
        pad = _Padded(model, act, x, 1e-3, 8) if _unit_grid(model) else None
        while s < s_limit:
            s_next = min(s + chunk, s_limit)
            if pad is not None:
                # a tile may settle only once its rate is below the residual this solve must reach
                fin = x[act]
                top = float(np.max(np.abs(fin[np.isfinite(fin)]), initial=0.0))
                pad.quiet = 0.5 * target / (atol + rtol * top)
                s, h, a, r = pad.advance(s, s_next, h, rtol, atol, 1.0, False)
                pad.unpad(x)
            else:
                s, h, a, r = C.csr_dp45(x, act, topo.indptr, topo.indices, topo.weights, s, s_next, h, rtol, atol,
                                        1.0, 10**9, False)
            steps += a
            rej += r
            _, _, res = R.residual_max(x, act, *topo)
            # below a few ulps of the largest state the residual is rounding noise, not distance from equilibrium
            fin = x[act]
            floor = 64 * np.finfo(np.float64).eps * (float(np.max(np.abs(fin))) if fin.size else 0.0)
            if res <= max(target, floor):
                target = max(target, floor)
                break
            chunk = min(chunk * 1.5, 1e4)
        return RelaxResult(x, "continuous", rounds=steps, converged=res <= target, residual=float(res),
                           info={"time_over_eps": s, "rejected_steps": rej})

    # ------------------------------------------------------------------ ODE
    def integrate(self, model: Any, leaders: np.ndarray, *, x0: np.ndarray, s_samples: np.ndarray,
                  reach: np.ndarray | None = None, rtol: float = 1e-8, atol: float = 1e-10, integrator: str = "dp45",
                  ds: float | None = None, progress: Any = None, **options: Any) -> IntegrateResult:
        import numba

        from ... import _progress

        exact = self.reachable_states(model, leaders) if reach is None else reach
        step = {"rtol": rtol, "atol": atol, "integrator": integrator, "ds": ds, **options}
        before = numba.get_num_threads()
        numba.set_num_threads(self._threads())
        try:
            if progress is not None:  # the caller shows its own
                return self._integrate(model, leaders, x0, s_samples, exact, progress, step)
            # the front end's display, if any (in units of eps: the samples' scaled times)
            with _progress.task("simulating (t / eps)", total=float(s_samples[-1]) if len(s_samples) else None) as t:
                return self._integrate(model, leaders, x0, s_samples, exact, t.update, step)
        finally:
            numba.set_num_threads(before)

    def _integrate(self, model, leaders, x0, s_samples, exact, progress, options):
        rtol, atol, integrator, ds = (options.pop(k) for k in ("rtol", "atol", "integrator", "ds"))
        act = np.flatnonzero(np.isfinite(exact) & ~leaders).astype(np.int64)
        x = np.array(x0, dtype=np.float64, copy=True)
        x[leaders] = 0.0
        x[~np.isfinite(exact)] = np.inf
        topo = topology(model)
        states, emax, emin = [], [], []
        s, h = 0.0, (ds if ds else 0.05)
        steps = rej = 0
        hmax = float(options.get("max_step", 1.0))
        norm = options.get("norm", "max")
        if norm not in ("max", "rms"):
            raise ParameterError(f"norm must be 'max' or 'rms', got {norm!r}")
        rms = norm == "rms"
        pad = None
        sub = options.get("switch_substeps", 0) or 0
        if not isinstance(sub, (int, np.integer)) or isinstance(sub, bool) or not (sub == 0 or 2 <= sub <= 64):
            # >= 2: the re-integration checks itself against half as many substeps
            raise ParameterError(f"switch_substeps must be 0 (off) or an integer from 2 to 64, got {sub!r}")
        if sub and (integrator != "dp45" or not _unit_grid(model)):
            raise ParameterError("switch_substeps (the switch correction) works with integrator='dp45' on grids "
                                 "without costs only")
        if _unit_grid(model):
            # grid kernels on a padded copy: branch-free vectorised passes, settled tiles skipped (dp45)
            pad = _Padded(model, act, x, float(options.get("quiet", 1e-3)), int(options.get("recheck", 8)))
            pad.switch_substeps = int(sub)
        for target in s_samples:
            if target > s:
                if integrator == "dp45" and pad is not None:
                    s, h, a, r = pad.advance(s, float(target), h, rtol, atol, hmax, rms)
                    pad.unpad(x)
                    steps += a
                    rej += r
                elif integrator == "dp45":
                    s, h, a, r = C.csr_dp45(x, act, topo.indptr, topo.indices, topo.weights, s, float(target), h,
                                            rtol, atol, hmax, 10**9, rms)
                    steps += a
                    rej += r
                else:
                    n = max(1, int(math.ceil((target - s) / ds - 1e-9)))
                    order = 1 if integrator == "euler" else 4
                    if pad is not None:
                        pad.fixed(n, (target - s) / n, order)
                        pad.unpad(x)
                    else:
                        R.fixed_advance(x, act, n, (target - s) / n, order, *topo)
                    steps += n
                    s = float(target)
            e1, e0, _ = R.residual_max(x, act, *topo)
            states.append(x.copy())
            emax.append(e1)
            emin.append(e0)
            if progress is not None:
                progress(s)
        res = IntegrateResult(states, np.array(emax), np.array(emin), steps, rej)
        if pad is not None and integrator == "dp45":
            # the share of tiles integrated per accepted step (the rest had settled)
            res.info["tile_fraction"] = float(pad.stats[0] / max(steps * pad.live.size, 1))
            if pad.switch_substeps:
                res.info["switch_cells"] = int(pad.stats[1])  # cells re-integrated, summed over steps
                res.info["switch_steps"] = int(pad.stats[2])
        return res

    # ------------------------------------------------------------------ a running network (bm.Consensus)
    def advance(self, model: Any, x: np.ndarray, act: np.ndarray, s0: float, s1: float, h: float, *,
                rtol: float, atol: float, quiet: float = 1e-3) -> tuple[float, float, int, int]:
        return dp45_advance(model, x, act, s0, s1, h, rtol, atol, quiet=quiet)

    def rounds(self, model: Any, links: LinkState, plan: RoundPlan, faults: Any, *, seed: int,
               classical: bool = False, poison: bool = False) -> tuple[int, bool]:
        """Rounds of :func:`.comm.comm_rounds` (or :func:`.comm.poison_rounds`) on the links' arrays in place.

        On a graph ``model`` keeps the link slots of the network's first graph (failed nodes are masked by
        ``plan.alive``, not removed), so that ``links.recv`` stays indexed by slot.
        """
        topo = topology(model)
        if poison:
            done, ok = CM.poison_rounds(links.x, links.phase, links.par, plan.act, plan.watch, plan.alive,
                                        int(plan.n_rounds), plan.stop, *topo)
        else:
            done, ok = CM.comm_rounds(links.x, links.ring, links.recv, links.last, plan.act, plan.chk, plan.watch,
                                      plan.alive, plan.first_round, int(plan.n_rounds), plan.stop, float(plan.tol),
                                      plan.lo, plan.hi, seed, faults.max_gap, faults.p_active, faults.max_delay,
                                      faults.delay == "fixed", faults.loss, faults.noise, classical, *topo)
        return int(done), bool(ok)

    # ------------------------------------------------------------------ queries
    def trace(self, model: Any, x: np.ndarray, start: int, leaders: np.ndarray, max_len: int) -> np.ndarray:
        """Exact argmins from ``start`` to a leader (:func:`_common.trace_path`); empty if stuck."""
        return K.trace_path(x, int(start), leaders, int(max_len), *topology(model))

    def residual(self, model: Any, x: np.ndarray, act: np.ndarray) -> tuple[float, float, float]:
        e1, e0, res = R.residual_max(x, act, *topology(model))
        return float(e1), float(e0), float(res)

    def hops(self, model: Any, d: np.ndarray, leaders: np.ndarray) -> np.ndarray:
        """Fewest hops along tight edges (``x_i = x_j + w_ij`` within 1e-12 relative), by increasing distance."""
        order = np.argsort(d, kind="stable").astype(np.int64)
        return CM.tight_hops(d, order, leaders, 1e-12, *topology(model))

    # ------------------------------------------------------------------ batches (bm.solve_many)
    def batch(self, model: Any, leaders: list[np.ndarray], sources: np.ndarray | None = None, *,
              paths: bool = False, progress: Any = None, scratch: B.Scratch | None = None) -> BatchResult:
        """With sources: each search stops at its source (:func:`.batch.to_sources`: a short problem costs what
        it explores; past a budget on grids the whole field), in ``scratch`` (:meth:`batch_scratch` of this
        model, kept by a caller between batches) or fresh arrays. Without: each problem's whole field by
        :meth:`equilibrium` (what ``bm.solve`` runs)."""
        if sources is not None:
            sc = self.batch_scratch(model) if scratch is None else scratch
            return B.to_sources(model, leaders, sources, paths, progress, sc.full, sc)
        states = []
        for k, lead in enumerate(leaders):
            states.append(self._full(model, lead))
            if progress is not None:
                progress(k + 1)
        return BatchResult(states=states, info={"problems": len(leaders)})

    def batch_scratch(self, model: Any) -> B.Scratch:
        """The arrays a batch with sources on ``model`` works in: its whole fields by :class:`.batch.GridFields`
        (arrays kept across problems) where ``bm.solve`` would run the serial grid kernel, else by
        :meth:`equilibrium`."""
        serial = model.n_states < GP.PARALLEL_MIN_CELLS or self._threads() == 1
        if self.limit is None and _unit_grid(model) and serial:  # what _full() runs, in arrays kept
            return B.Scratch(model, B.GridFields(model))
        return B.Scratch(model, lambda lead: self._full(model, lead))

    def _full(self, model: Any, lead: np.ndarray) -> np.ndarray:
        mask = np.zeros(model.n_states, dtype=bool)
        mask[lead] = True
        return self.equilibrium(model, mask, "event").x

    def expand(self, model: Any, sources: np.ndarray, *, limit: float = np.inf,
               predecessors: bool = True) -> tuple[np.ndarray, np.ndarray | None, np.ndarray]:
        """One forward search on the graph's own rows, no reverse graph: Dinitz's buckets
        (:func:`.csr_event.csr_buckets`) where the weights allow, else the heap (:func:`.csr_event.csr_expand`)."""
        return expand_states(model, sources, limit, predecessors)


_OPS = ("equilibrium", "reachable_states", "integrate", "trace", "rounds", "advance", "residual", "hops", "batch",
        "expand")


def _unit_grid(model: Any) -> bool:
    """A 2-D grid without costs: the padded unit-step grid kernels run on it (a cost map's and an n-D grid's
    other methods go through its state graph, :meth:`~biasedmin.GridMap.state_graph`, on the CSR kernels;
    see :func:`.topology.topology`)."""
    return isinstance(model, GridMap) and model.ndim == 2 and model.costs is None


def expand_states(model: Graph, sources: np.ndarray, limit: float = np.inf,
                  predecessors: bool = True) -> tuple[np.ndarray, np.ndarray | None, np.ndarray]:
    """(distances from ``sources``, predecessors, settle order) along ``model``'s edges; see
    :meth:`Engine.expand`. A big graph searched again is searched in breadth-first numbering (built on its
    second search and kept, as for the event method: see :mod:`.reorder`), the answers mapped back."""
    n = model.n_nodes
    src = np.asarray(sources, dtype=np.int64).ravel()
    local = cached_order(model)
    if local is None:
        ip, ix, w, inv = model.indptr, model.indices, model.weights, None
    else:
        ip, ix, w, inv = local
        src = inv[src]
    x = np.full(n, np.inf)
    x[src] = 0.0
    pred = np.full(n if predecessors else 1, -1, dtype=np.int32)
    order = np.empty(n, dtype=np.int64)
    wr = model._engine_cache.get("weight_range")
    if wr is None:
        wr = model._engine_cache["weight_range"] = weight_range(model.weights)
    plan = bucket_plan(n, w.shape[0], *wr)
    if plan is None:  # a zero weight, or too wide a weight ratio: the heap
        settled = csr_expand(x, pred, order, src, ip, ix, w, float(limit), bool(predecessors))
    else:  # Dinitz's buckets (handing over to the heap if they turn out sparse)
        settled = csr_buckets(x, pred, order, src, ip, ix, w, float(limit), bool(predecessors), plan[0], plan[1],
                              n + w.shape[0])
    order = order[:settled]
    if inv is not None:
        old = model._engine_cache.get("expand_old")
        if old is None:  # new number -> old number, once per graph
            old = np.empty(n, dtype=np.int64)
            old[inv] = np.arange(n)
            model._engine_cache["expand_old"] = old
        if predecessors:
            pl = pred[inv]
            pred = np.where(pl >= 0, old[np.maximum(pl, 0)], -1).astype(np.int32)
        x, order = x[inv], old[order]
    if limit < np.inf:
        beyond = x > limit  # still tentative where the search stopped
        x[beyond] = np.inf
        if predecessors:
            pred[beyond] = -1
    return x, (pred if predecessors else None), order


def _limited_event(model: Any, leaders: np.ndarray, limit: float) -> RelaxResult:
    """The event method stopped early at ``limit`` (graphs and grids alike, on the generic topology kernel):
    states above it are inf, those below exact."""
    x = np.full(leaders.shape[0], np.inf)
    x[leaders] = 0.0
    upd = event_relax(x, np.flatnonzero(leaders).astype(np.int64), *topology(model, reverse=True), limit)
    x[x > limit] = np.inf
    return RelaxResult(x, "event", rounds=1, updates=int(upd), info={"limit": limit, "updates": int(upd)})


def event_states(model: Any, leaders: np.ndarray, dtype: Any = np.float64, workers: int = 1,
                 info: dict | None = None) -> tuple[np.ndarray, int]:
    """Exact equilibrium (event-triggered BMC processed smallest state first) and its update count.

    Grids use the two-queue kernel of :mod:`.grid_event` (no per-edge arrays: the state vector and the
    wave front), or with ``workers > 1`` on a mostly open 8-connected grid the striped kernel of
    :mod:`.grid_event_parallel` on that many cores (same states, bit for bit); graphs use the indexed-heap
    kernel of :mod:`.csr_event` on the reverse graph. ``dtype`` float32 halves the state memory for huge grids.
    ``info``, if given, gets ``"workers"`` (the cores of the grid kernel: 1 when serial) and
    ``"serial_finish"`` (whether the striped kernel handed over to the serial one: thin front, or a core
    taken by another process).
    """
    try:
        dt = np.dtype(dtype)
    except TypeError:
        raise ParameterError(f"dtype must be float64 or float32, got {dtype!r}") from None
    if dt not in DTYPES:
        raise ParameterError(f"dtype must be float64 or float32, got {dtype!r}")
    cost_map = isinstance(model, GridMap) and model.ndim == 2 and model.costs is not None
    x = np.full(leaders.shape[0], np.inf, dtype=dt) if not cost_map else None  # a cost map's kernel makes its own
    if x is not None:
        x[leaders] = 0.0
    if isinstance(model, GridMap) and model.ndim != 2:
        upd = _nd_event(model, leaders, x)
        if info is not None:
            info["workers"], info["serial_finish"] = 1, False
        step = float(model.resolution)
    elif cost_map:  # the kernels of .grid_weighted: their padded states, unpadded in place
        x, upd = W.weighted_states(model, leaders, dt)
        if info is not None:
            info["workers"] = 1
            info["serial_finish"] = False
        step = float(model.min_weight)
    elif isinstance(model, GridMap):
        upd, used, handed = _grid_event(model, leaders, x, workers)
        if info is not None:
            info["workers"] = used
            info["serial_finish"] = handed
        step = float(model.resolution)
    else:
        g = model.reverse()
        lead = np.flatnonzero(leaders).astype(np.int32)
        local = cached_order(g)  # big graphs, from their second solve on: renumbered for locality
        if local is None:
            upd = csr_event(x, lead, g.indptr, g.indices, g.weights)
        else:
            ip, ix, w, inv = local
            xl = np.full(x.shape[0], np.inf, dtype=dt)
            lead_l = inv[lead]
            xl[lead_l] = 0.0
            upd = csr_event(xl, lead_l, ip, ix, w)
            np.take(xl, inv, out=x)
        step = float(g.weights.min()) if g.weights.size else 1.0
    if dt == np.float32:
        top = float(K.max_finite(x))
        if top > 2.0**24 * step:
            warnings.warn(f"float32 distances reach {top:.4g}, beyond 2**24 smallest steps: "
                          f"states are no longer exact to one step; use dtype=float64", PrecisionWarning,
                          stacklevel=4)
    return x, upd


def _nd_event(model: GridMap, leaders: np.ndarray, x: np.ndarray) -> int:
    """The event method on an n-D grid: :func:`.grid_nd.nd_event` (more than :data:`.grid_nd.MAX_MOVES`
    moves: the CSR kernel on the state graph). ``x`` is inf but 0 on the leaders; returns the pushes."""
    lead = np.flatnonzero(leaders).astype(np.int64)
    if len(model.directions) > ND.MAX_MOVES:
        g = model.state_graph()
        return int(csr_event(x, lead.astype(np.int32), g.indptr, g.indices, g.weights))
    fp, off, off_pad, need, group = ND.nd_arrays(model.free, model.directions, model.corner_cutting)
    pshape = tuple(n + 2 for n in model.shape)
    lead_q = np.ravel_multi_index(tuple(c + 1 for c in np.unravel_index(lead, model.shape)), pshape)
    cost = np.array([model.step_costs[np.flatnonzero(group == g)[0]] for g in range(int(group.max()) + 1)],
                    dtype=x.dtype)
    cap = 1 << max(10, int(2 * sum(model.shape) + lead.size).bit_length())
    return int(ND.nd_event(x, lead, lead_q.astype(np.int64), fp, off, off_pad, need, group, cost, cap))


def _grid_event(model: GridMap, leaders: np.ndarray, x: np.ndarray, workers: int = 1) -> tuple[int, int, bool]:
    rows, cols = model.shape
    n = rows * cols
    idt = np.uint32 if n < 2**32 else np.uint64
    lead = np.flatnonzero(leaders).astype(idt)
    moves = model.moves.ravel()
    c = model.step_costs.astype(x.dtype)
    # ring buffers hold the wave front only; start at a few perimeters and retry larger on overflow
    cap = 1 << max(12, int(4 * (rows + cols) + 2 * lead.shape[0]).bit_length())
    mode = F.grid_mode(moves) if model.connectivity == 8 else 0
    done, handed, used = 0, False, 1
    # not on mazes: their front is a few cells, too thin to share
    if workers > 1 and model.connectivity == 8 and mode in (F.MODE_BRANCHY, F.MODE_BUCKETS) and barriers_cheap():
        upd, lead = _grid_event_parallel(x, lead, moves, rows, cols, c, cap, workers, leaders, mode)
        if upd >= 0:
            return upd, workers, False
        # a thin front: the states so far are exact where relaxed; finish serially from the queued cells
        done, handed, used = -upd - 2, True, workers
        mode = F.MODE_BRANCH_FREE if mode == F.MODE_BUCKETS else mode  # the seeds need not fall into buckets
    while True:
        if model.connectivity == 4:
            upd = F.grid_bfs(x, lead, moves, cols, c[0], np.empty(cap, idt))
        elif mode == F.MODE_BUCKETS:
            upd = F.grid_buckets(x, lead, moves, cols, c[0], c[4], np.empty((F.N_BUCKETS + 1) * cap, idt))
        else:
            upd = F.grid_event(x, lead, moves, cols, c[0], c[4], np.empty(cap, idt), np.empty(cap, idt), mode,
                               F.queue_ahead(mode, n))
        if upd >= 0:
            return int(upd) + done, used, handed
        cap *= 4
        if handed:  # restart from scratch: the hand-over's seeds do not fit the serial queues' order
            done, handed, used = 0, False, 1
            lead = np.flatnonzero(leaders).astype(idt)
        x.fill(np.inf)
        x[leaders] = 0.0


def _grid_event_parallel(x, lead, moves, rows, cols, c, cap, workers, leaders, mode=F.MODE_BRANCHY):
    """Run the striped kernel (two queues, or buckets in ``MODE_BUCKETS``); returns (updates, leaders) or,
    when it hands over to the serial kernel, (-2 - updates, seeds)."""
    ocap = max(GP.OUTBOX_MIN, GP.OUTBOX_PER_COL * cols)
    # at least 4 stripes per worker, so that each gets a share of any front
    shift = max(1, min(GP.STRIPE_SHIFT, (rows // (4 * workers)).bit_length() - 1))
    before = numba.get_num_threads()
    numba.set_num_threads(min(workers, numba.config.NUMBA_NUM_THREADS))
    try:
        while True:
            upd, cells = _striped(x, lead, moves, cols, c, cap, workers, mode, ocap, shift)
            if upd != -1:
                return upd, cells
            cap *= 4
            x.fill(np.inf)
            x[leaders] = 0.0
    finally:
        numba.set_num_threads(before)


def _striped(x, lead, moves, cols, c, cap, workers, mode, ocap, shift):
    """One try with queues of ``cap`` slots, in chunks of rounds: the serial kernel takes over when the
    rounds run slow or the front is thin (see :mod:`.grid_event_parallel`)."""
    import time

    idt = lead.dtype
    st = _own_lines(workers, 8)
    gs = np.zeros(4)
    obox = (np.empty((2, workers, ocap), idt), np.empty((2, workers, ocap), x.dtype))
    ob_n = _ob_counts(workers)
    if mode == F.MODE_BUCKETS:
        off = _own_lines(workers, F.N_BUCKETS + 1)
        off[:] = np.arange(F.N_BUCKETS + 1) * cap
        qs = (np.empty((workers, (F.N_BUCKETS + 1) * cap), idt), off, _own_lines(workers, F.N_BUCKETS),
              np.empty((workers, cap), idt))
        kernel, rest = GP.grid_buckets_parallel, GP.pending_buckets
        tail: tuple = (ob_n, shift, F.BUCKET_AHEAD)
        mid = obox
    else:
        qs = (np.empty((workers, cap), idt), np.empty((workers, cap), idt))
        kernel, rest = GP.grid_event_parallel, GP.pending
        tail = (ob_n, shift, c[0], F.QUEUE_AHEAD)
        mid = (*obox, np.empty((2, workers, ocap), np.uint8))
    seeds, n, mark, mark_rounds = lead, 4, 0, 0
    while True:
        pops, rounds = int(st[:, 6].sum()), gs[3]
        t = time.perf_counter()
        upd = kernel(x, seeds, moves, cols, c[0], c[4], *qs, st, gs, *mid, *tail, n)
        dt = time.perf_counter() - t
        if upd != -3:
            return int(upd), lead
        seeds = lead[:0]
        pops, rounds = int(st[:, 6].sum()) - pops, gs[3] - rounds
        slow = dt > 3 * (pops * GP.POP_NS * 1e-9 + rounds * GP.ROUND_US * 1e-6) + GP.SLACK_S
        thin = False
        if gs[3] - mark_rounds >= GP.CHECK_ROUNDS:
            thin = int(st[:, 6].sum()) - mark < GP.MIN_FRONT * (gs[3] - mark_rounds)
            mark, mark_rounds = int(st[:, 6].sum()), gs[3]
        if slow or thin:
            cells, done = rest(x, *qs, st, gs, *obox, ob_n)
            return -2 - int(done), cells
        # chunks of about CHUNK_S: a core lost mid-chunk costs at most that chunk's rounds
        n = int(min(max(GP.CHUNK_S * rounds / max(dt, 1e-9), 4), GP.CHECK_ROUNDS))


def _own_lines(rows: int, cols: int) -> np.ndarray:
    """int64 zeros, each row on cache lines of its own (a strided view): the workers write their own rows
    of the counters at every push, and rows sharing a line would bounce it between the cores."""
    return np.zeros((rows, 16 * (1 + cols // 16)), np.int64)[:, :cols]


def _ob_counts(workers: int) -> np.ndarray:
    """The (2, workers) outbox counts, each on its own cache lines (see :func:`_own_lines`)."""
    return np.zeros((2, workers, 16), np.int64)[:, :, 0]


def _start(exact: np.ndarray, leaders: np.ndarray, act: np.ndarray, x0: np.ndarray | None) -> np.ndarray:
    """Initial states: leaders 0, unreachable inf, evolving nodes from x0 (default +inf: exact in D rounds)."""
    x = exact.copy()
    if x0 is None:
        x[act] = np.inf
    else:
        x[act] = x0[act]
    return x


def make_engine(**options: Any) -> NumbaEngine:
    return NumbaEngine(**options)


def dp45_advance(model: Any, x: np.ndarray, act: np.ndarray, s0: float, s1: float, h: float, rtol: float,
                 atol: float, hmax: float = 1.0, quiet: float = 1e-3) -> tuple[float, float, int, int]:
    """Adaptive DP45 of ``dx/ds = T(x) - x`` from s0 to s1, in place on the flat states ``x``, for the nodes ``act``.

    The engine's kernels without its bookkeeping, for callers that keep their own state (``bm.Consensus``):
    grids get the tiled kernel (``quiet``: see :func:`.grid_ode.tiled_dp45`), graphs the CSR kernel.
    Returns (s, h_next, accepted, rejected).
    """
    if _unit_grid(model):
        pad = _Padded(model, act, x, quiet, 8)
        out = pad.advance(s0, s1, h, rtol, atol, hmax, False)
        pad.unpad(x)
        return out
    topo = topology(model)
    return C.csr_dp45(x, act, topo.indptr, topo.indices, topo.weights, s0, s1, h, rtol, atol, hmax, 10**9, False)


class _Padded:
    """The padded state and move bits that :func:`.grid_ode.tiled_dp45` works on, and its tile flags."""

    def __init__(self, model: GridMap, act: np.ndarray, x: np.ndarray, quiet: float, recheck: int) -> None:
        rows, cols = model.shape
        self.rows, self.cols = rows, cols
        xp = np.full((rows + 2, cols + 2), np.inf)
        xp[1:-1, 1:-1] = x.reshape(rows, cols)
        mv = np.zeros(rows * cols, np.uint8)
        mv[act] = model.moves.ravel()[act]
        mvp = np.zeros((rows + 2, cols + 2), np.uint8)
        mvp[1:-1, 1:-1] = mv.reshape(rows, cols)
        # the move bits are the plain grid rule on every follower: the kernels read the rule off the inf
        # states instead (bit-identical, fewer operations); obstacles must then hold inf
        self.rule = T.move_rule(model.free, model.moves, act, model.connectivity, model.corner_cutting)
        if self.rule:
            xp[1:-1, 1:-1][~model.free] = np.inf
        self.xp, self.mv = xp.ravel(), mvp.ravel()
        self.live = np.ones(T.n_tiles(rows, cols), np.uint8)
        self.n_follow = int(act.size)
        self.c1, self.c2 = float(model.step_costs[0]), float(model.step_costs[4])
        self.quiet, self.recheck = quiet, recheck
        self.stats = np.zeros(3, np.int64)

    switch_substeps = 0  # > 0: the switch correction of :func:`.grid_ode._correct`

    def advance(self, s0: float, s1: float, h: float, rtol: float, atol: float, hmax: float, rms: bool):
        return T.tiled_dp45(self.xp, self.mv, self.rows, self.cols, self.c1, self.c2, s0, s1, h, rtol, atol, hmax,
                            10**9, rms, self.n_follow, self.live, self.quiet, self.recheck, self.stats,
                            # None, not 0: the kernel is then compiled without the switch correction's code
                            self.switch_substeps or None, 0.25, 1, self.rule)

    def fixed(self, n: int, h: float, order: int) -> None:
        import numba

        T.tiled_fixed(self.xp, self.mv, self.rows, self.cols, self.c1, self.c2, n, h, order, self.rule,
                      numba.get_num_threads())

    def unpad(self, x: np.ndarray) -> None:
        x.reshape(self.rows, self.cols)[...] = self.xp.reshape(self.rows + 2, self.cols + 2)[1:-1, 1:-1]
