"""The coverage package's LP solves in a child process, so that Ctrl-C stops them at once (issue 18).

HiGHS takes SIGINT for itself while it solves: a Ctrl-C during ``scipy.optimize.linprog`` is lost (measured in
session 15: SIGINT 3 s into :func:`.lp_bound.lp_time_bound` on the 50k office, the solve ran 12 s more and
returned normally; a Python thread does not help). So :func:`solve_lp` forks a child that solves and sends the
answer back on a pipe while the parent waits in ``os.read``, where a SIGINT raises :class:`KeyboardInterrupt`;
on that (or any exception) the parent kills the child (SIGKILL) and reaps it before re-raising. :class:`Job`
runs any function so, and can be started early and collected later: the planner solves its LP lanes beside its
other work that way (:meth:`.planner.CoveragePlanner.plan`).

Why fork: the child inherits the matrices, only the answer is pickled back, and the child costs a few
milliseconds (benchmarks/README.md, "Session 16: LP in a child process"). After a fork the child has only the
forking thread; the parent's thread pools (OpenBLAS's, numba's, a HiGHS task executor the parent started
itself) are not in it. The child runs HiGHS (linprog's simplex and IPM; :mod:`.lp_round`'s integer step, its
LP and its ``highspy`` re-solves, one thread each; :func:`solve_highs`' highspy, whose task scheduler is another
copy of HiGHS's) and :mod:`.lp_axes`' numpy and scipy work around its LPs, and was checked to finish after the
parent had solved LPs and a multi-threaded MIP, and after numba's parallel kernels ran
(tests/test_coverage_lp_sigint.py), and after the parent ran highspy's parallel dual simplex
(tests/test_coverage_lp_highs.py). The child ignores SIGINT (the parent decides), dies with its parent
(``PR_SET_PDEATHSIG``: when the ``biasedmin`` command's supervisor kills the command's process, its LP child goes
too) and leaves by ``os._exit`` (never the parent's atexit handlers).

Where fork is not available or not wanted (not Linux, ``BIASEDMIN_NO_FORK`` set, or already in such a child),
and for LPs too small to be worth a process (``SMALL_VARS``), the call runs in-process when its result is asked
for, as before: the same answer, Ctrl-C lost as before (for a small LP: for some 20 ms).
"""

from __future__ import annotations

import contextlib
import os
import pickle
import select
import signal
import struct
import sys
import warnings
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import numpy as np

from .._interrupt import die_with

if TYPE_CHECKING:
    from scipy.optimize import OptimizeResult

__all__ = ["Job", "solve_lp", "solve_highs", "highs_options", "forks", "SMALL_VARS", "HIGHS_DS"]

_IN_CHILD = False  # set in a child: a solve there runs in-process (no grandchild)
_HEAD = struct.Struct("<Q")  # the answer's length, before the pickled answer
# LPs of at most this many variables solve in-process (:func:`solve_lp`): a child costs ~17 ms of process time
# and 20-60 ms wall here (fork of a 140-210 MB process, its exit; benchmarks/README.md, "Session 16: LP in a
# child process"), more than such a solve (linprog: 12 ms on 100 open cells, 1.2k variables; 14-21 ms on
# 200-400 cells, 2-2.5k variables), so a Ctrl-C waits at most that long, as for a compiled kernel's call
SMALL_VARS = 2500
# :func:`solve_highs`'s default HiGHS options: the dual simplex, serial, without presolve (the fastest setting
# measured on the coverage LPs: benchmarks/README.md, "Session 17: a cheaper LP for lp_axes")
HIGHS_DS: dict = {"solver": "simplex", "simplex_strategy": 1, "presolve": "off"}


def _forking() -> bool:
    """Whether this platform and environment fork at all (Linux, no ``BIASEDMIN_NO_FORK``), in a child or not."""
    return sys.platform.startswith("linux") and hasattr(os, "fork") and not os.environ.get("BIASEDMIN_NO_FORK")


def forks() -> bool:
    """Whether a :class:`Job` runs in a child process here (Linux, no ``BIASEDMIN_NO_FORK``, not in a child).

    Examples
    --------
    >>> import os, sys
    >>> from biasedmin.coverage._lp_solve import forks
    >>> forks() == (sys.platform.startswith("linux") and not os.environ.get("BIASEDMIN_NO_FORK"))
    True
    """
    return _forking() and not _IN_CHILD


class Job:
    """``fn(*args, **kwargs)`` in a forked child process, started now; :meth:`result` waits for its value (or
    raises its exception), :meth:`cancel` kills it. A :class:`KeyboardInterrupt` (or any exception) while
    :meth:`result` waits kills the child and propagates. Use it as a context manager, or call :meth:`cancel`
    when the result is not wanted: on leaving the ``with`` block the child is killed if still running.

    The value must be picklable (it comes back on a pipe). Where :func:`forks` is False the call runs
    in-process in :meth:`result` instead (and :meth:`cancel` skips it).

    Examples
    --------
    >>> from biasedmin.coverage._lp_solve import Job
    >>> with Job(sum, [1, 2, 3]) as job:
    ...     job.result()
    6
    """

    def __init__(self, fn: Callable[..., Any], *args: Any, **kwargs: Any) -> None:
        self._call: tuple | None = (fn, args, kwargs)
        self.pid: int | None = None  # the child's process id while it runs (None: none)
        self._fd, self._owner = -1, os.getpid()  # a forked copy of this object (in another job's child) is inert
        here, beside = kwargs.pop("_here", False), kwargs.pop("_beside", False)
        if here or not (forks() or (beside and _IN_CHILD and _forking())):
            return  # in-process, at result()
        read_fd, write_fd = os.pipe()
        parent = os.getpid()
        # no SIGINT between the fork and the parent knowing the child's pid (it would orphan the child)
        old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
        try:
            with warnings.catch_warnings():  # Python >= 3.12 warns on fork with threads: see the module docstring
                warnings.simplefilter("ignore", DeprecationWarning)
                pid = os.fork()
        except OSError:  # no process to be had (limits, memory): in-process then
            os.close(read_fd)
            os.close(write_fd)
            signal.pthread_sigmask(signal.SIG_SETMASK, old)
            return
        if pid == 0:
            _child(self._call, read_fd, write_fd, parent, old)  # never returns
        self.pid, self._fd, self._call = pid, read_fd, None
        os.close(write_fd)
        signal.pthread_sigmask(signal.SIG_SETMASK, old)  # a Ctrl-C that came meanwhile is raised here

    @classmethod
    def here(cls, fn: Callable[..., Any], *args: Any, **kwargs: Any) -> Job:
        """A job that runs in-process at :meth:`result` (a call shorter than a process costs: ``SMALL_VARS``).

        Examples
        --------
        >>> from biasedmin.coverage._lp_solve import Job
        >>> job = Job.here(sum, [1, 2])
        >>> job.pid, job.result()
        (None, 3)
        """
        return cls(fn, *args, _here=True, **kwargs)

    @classmethod
    def beside(cls, fn: Callable[..., Any], *args: Any, **kwargs: Any) -> Job:
        """A job in a child process even when called inside a job's child: a helper beside that child, on the
        other core (:mod:`.lp_round`'s integer step splits a round's pieces so). It is the child's child: it
        dies with it (``PR_SET_PDEATHSIG``), so a Ctrl-C that kills the child takes it along. Where fork is not
        wanted (:func:`forks` without the child), in-process at :meth:`result`.

        Examples
        --------
        >>> from biasedmin.coverage._lp_solve import Job
        >>> with Job.beside(max, 2, 5) as job:
        ...     job.result()
        5
        """
        return cls(fn, *args, _beside=True, **kwargs)

    def ready(self) -> bool:
        """Whether :meth:`result` would not wait for a child: its answer (or its end) is on the pipe, or it runs
        in-process (the caller then has no idle time to fill). Never blocks: a caller may do other work between
        calls while the child solves (:meth:`.planner.CoveragePlanner._lp_lanes`).

        Examples
        --------
        >>> import time
        >>> from biasedmin.coverage._lp_solve import Job, forks
        >>> with Job(time.sleep, 0.5) as job:
        ...     busy = not job.ready()  # the child still sleeps (where forks() is False: in-process, ready)
        ...     job.result()
        >>> busy == forks(), job.ready()
        (True, True)
        """
        if self.pid is None:
            return True
        return bool(select.select([self._fd], [], [], 0)[0])

    def result(self) -> Any:
        """The function's value; its exception re-raised; on an interrupt the child killed first."""
        if self.pid is None:
            if self._call is None:
                raise RuntimeError("this Job was cancelled or its result already taken")
            fn, args, kwargs = self._call
            self._call = None
            return fn(*args, **kwargs)
        try:
            kind, value = self._message()
        except EOFError:  # the child died before answering (killed from outside, out of memory, a crash)
            status = self._reap()
            raise RuntimeError(f"the LP's child process ended without an answer ({_how(status)})") from None
        except BaseException:
            self.cancel()
            raise
        self._reap()
        if kind == "err":
            raise value
        return value

    def _message(self) -> tuple:
        """The child's answer, (kind, value): "ok" (the value) or "err" (the exception). EOFError where the child
        closed the pipe first."""
        n = _HEAD.unpack(_read(self._fd, _HEAD.size))[0]
        return pickle.loads(_read(self._fd, n))

    def cancel(self) -> None:
        """Kill the child (SIGKILL) and reap it; nothing where it has ended or never ran. Idempotent."""
        self._call = None
        if self.pid is None or os.getpid() != self._owner:
            return
        old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})  # a second Ctrl-C must not leave a zombie
        try:
            with contextlib.suppress(ProcessLookupError):
                os.kill(self.pid, signal.SIGKILL)
            self._reap()
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, old)

    def _reap(self) -> int:
        """Wait for the child, close the pipe; its wait status (0 where already reaped)."""
        pid, self.pid = self.pid, None
        if self._fd >= 0:
            os.close(self._fd)
            self._fd = -1
        status = 0
        if pid is not None:
            with contextlib.suppress(ChildProcessError):
                status = os.waitpid(pid, 0)[1]
        return status

    def __enter__(self) -> Job:
        return self

    def __exit__(self, *exc: object) -> None:
        self.cancel()

    def __del__(self) -> None:  # an abandoned job: no child left behind
        with contextlib.suppress(Exception):
            self.cancel()


def solve_lp(c: np.ndarray, A_ub: Any = None, b_ub: Any = None, A_eq: Any = None, b_eq: Any = None,  # noqa: N803
             bounds: Any = (0, None), method: str = "highs", options: dict | None = None) -> OptimizeResult:
    """``scipy.optimize.linprog(c, A_ub=..., b_ub=..., A_eq=..., b_eq=..., bounds=..., method=..., options=...)``
    solved in a child process (:class:`Job`), so that Ctrl-C stops it at once: a :class:`KeyboardInterrupt`
    while it solves kills the child and propagates. The answer is linprog's, bit for bit, with what the callers
    read: ``status``, ``success``, ``message``, ``x``, ``fun``, ``nit``, and ``eqlin`` / ``ineqlin`` with their
    ``marginals`` (the duals :func:`.lp_bound.lp_time_bound` makes its safe bound from).

    Examples
    --------
    >>> import numpy as np
    >>> from biasedmin.coverage._lp_solve import solve_lp
    >>> res = solve_lp(np.array([1.0, 2.0]), A_ub=-np.eye(2), b_ub=-np.ones(2))  # x >= 1, least x0 + 2 x1
    >>> res.status, res.fun, res.x.tolist(), res.ineqlin.marginals.tolist()
    (0, 3.0, [1.0, 1.0], [-1.0, -2.0])
    """
    job = (Job.here if np.size(c) <= SMALL_VARS else Job)(_linprog, c, A_ub, b_ub, A_eq, b_eq, bounds, method,
                                                          options)
    with job:
        return job.result()


def highs_options(options: dict | None) -> dict:
    """``options`` (HiGHS option names and values; None: :data:`HIGHS_DS`) checked against HiGHS itself, before
    any work: a name HiGHS does not know or a value it refuses is a :class:`biasedmin.ParameterError`.

    Examples
    --------
    >>> from biasedmin.coverage._lp_solve import highs_options
    >>> highs_options({"solver": "ipm", "run_crossover": "off"})
    {'solver': 'ipm', 'run_crossover': 'off'}
    >>> highs_options({"simplex_strategy": 99})
    Traceback (most recent call last):
    ...
    biasedmin.errors.ParameterError: HiGHS refuses the option simplex_strategy=99 (unknown name or bad value)
    """
    from ..errors import ParameterError

    if options is None:
        return dict(HIGHS_DS)
    if not isinstance(options, dict) or not all(isinstance(k, str) for k in options):
        raise ParameterError(f"HiGHS options must be a dict of option names to values, got {options!r}")
    import highspy  # here, not at the top: ~0.05 s off every CLI start, and only the LP callers need it

    h = highspy.Highs()
    h.setOptionValue("output_flag", False)  # HiGHS prints its refusals otherwise
    for key, val in options.items():
        if key in ("output_flag", "log_to_console"):
            raise ParameterError(f"HiGHS option {key} is biasedmin's (off: the solve prints nothing), got {val!r}")
        if isinstance(val, (dict, list, tuple)) or val is None or h.setOptionValue(key, val) != highspy.HighsStatus.kOk:
            raise ParameterError(f"HiGHS refuses the option {key}={val!r} (unknown name or bad value)")
    return dict(options)


def solve_highs(c: np.ndarray, A_ub: Any, b_ub: np.ndarray, A_eq: Any, b_eq: np.ndarray,  # noqa: N803
                options: dict | None = None) -> OptimizeResult:
    """``min c x`` over ``A_ub x <= b_ub``, ``A_eq x == b_eq``, ``x >= 0`` (sparse matrices), by HiGHS through its
    own binding ``highspy``: the model passed as arrays (no Python loop over its columns, as scipy's wrapper has),
    with ``options`` (:func:`highs_options`; None: the dual simplex without presolve, :data:`HIGHS_DS`), in a
    child process as :func:`solve_lp` (Ctrl-C stops it at once; in-process for at most ``SMALL_VARS`` variables).
    The answer has linprog's ``status`` (0 optimal, 1 a limit, 2 infeasible, 3 unbounded, 4 other), ``success``,
    ``message``, ``x``, ``fun``, ``nit`` (simplex + IPM + PDLP iterations); no duals.

    Examples
    --------
    >>> import numpy as np, scipy.sparse as sp
    >>> from biasedmin.coverage._lp_solve import solve_highs
    >>> res = solve_highs(np.array([1.0, 2.0]), sp.csr_matrix(-np.eye(2)), -np.ones(2), sp.csr_matrix((0, 2)),
    ...                   np.zeros(0))  # x >= 1, least x0 + 2 x1
    >>> res.status, res.fun, res.x.tolist()
    (0, 3.0, [1.0, 1.0])
    """
    options = highs_options(options)
    job = (Job.here if np.size(c) <= SMALL_VARS else Job)(_highs, c, A_ub, b_ub, A_eq, b_eq, options)
    with job:
        return job.result()


def _highs(c: np.ndarray, a_ub: Any, b_ub: np.ndarray, a_eq: Any, b_eq: np.ndarray, options: dict) -> OptimizeResult:
    """:func:`solve_highs`'s solve: one HiGHS model, rows ``A_ub`` (``-inf <= . <= b_ub``) then ``A_eq``."""
    import highspy
    from scipy.optimize import OptimizeResult

    h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    for key, val in options.items():
        h.setOptionValue(key, val)
    _pass_model(h, c, a_ub, b_ub, a_eq, b_eq)
    h.run()
    ms, info = h.getModelStatus(), h.getInfo()
    codes = {highspy.HighsModelStatus.kOptimal: 0, highspy.HighsModelStatus.kTimeLimit: 1,
             highspy.HighsModelStatus.kIterationLimit: 1, highspy.HighsModelStatus.kInfeasible: 2,
             highspy.HighsModelStatus.kUnbounded: 3}
    status = codes.get(ms, 4)
    nit = int(info.simplex_iteration_count) + int(info.ipm_iteration_count) + int(info.pdlp_iteration_count)
    x = np.asarray(h.getSolution().col_value, dtype=np.float64) if status == 0 else None
    return OptimizeResult(status=status, success=status == 0, message=h.modelStatusToString(ms), x=x,
                          fun=float(np.dot(c, x)) if x is not None else None, nit=nit)


def _pass_model(h: Any, c: np.ndarray, a_ub: Any, b_ub: np.ndarray, a_eq: Any, b_eq: np.ndarray) -> None:
    """The LP ``min c x``, ``A_ub x <= b_ub``, ``A_eq x == b_eq``, ``x >= 0`` into the ``highspy.Highs`` ``h`` by
    ``passModel``'s array overload (HiGHS's C-style ``passModel``: the arrays' buffers read in C). Not through a
    ``HighsLp``: its fields are ``std::vector``s that pybind11 fills one element at a time (33-41 ms against
    9-11 ms here for a 52k-column LP; 0.72 s of the 50k office's 6.7 s of tile solves; benchmarks/README.md,
    "Session 18: the big offices' LP children"). The model HiGHS gets is the same, so the same iterations and the
    same optimum bit for bit (the 50k office's 83 tile LPs; tests/test_coverage_lp_highs.py)."""
    import highspy
    import scipy.sparse as sp

    a = sp.vstack([a_ub, a_eq], format="csc")
    n, m, inf = int(np.size(c)), int(a.shape[0]), highspy.kHighsInf
    row_lower = np.concatenate([np.full(np.size(b_ub), -inf), b_eq]).astype(np.float64)
    row_upper = np.concatenate([b_ub, b_eq]).astype(np.float64)
    status = h.passModel(n, m, int(a.nnz), int(highspy.MatrixFormat.kColwise), int(highspy.ObjSense.kMinimize), 0.0,
                         np.asarray(c, dtype=np.float64), np.zeros(n), np.full(n, inf), row_lower, row_upper,
                         a.indptr.astype(np.int32, copy=False), a.indices.astype(np.int32, copy=False),
                         a.data.astype(np.float64, copy=False),
                         np.zeros(n, dtype=np.int32))  # integrality: every column continuous
    if status == highspy.HighsStatus.kError:
        raise RuntimeError(f"HiGHS refused the LP's model ({n} columns, {m} rows)")


def _linprog(c: np.ndarray, a_ub: Any, b_ub: Any, a_eq: Any, b_eq: Any, bounds: Any, method: str,
             options: dict | None) -> OptimizeResult:
    """linprog's answer, trimmed to what is read (the slacks and bound duals stay behind: less to pickle)."""
    from scipy.optimize import OptimizeResult, linprog  # here, not at the top: ~0.2 s off every CLI start
    res = linprog(c, A_ub=a_ub, b_ub=b_ub, A_eq=a_eq, b_eq=b_eq, bounds=bounds, method=method,
                  options={} if options is None else options)
    out = OptimizeResult(status=res.status, success=res.success, message=res.message, x=res.get("x"),
                         fun=res.get("fun"), nit=res.get("nit"))
    for side in ("eqlin", "ineqlin"):
        if res.get(side) is not None:
            out[side] = OptimizeResult(marginals=res[side].marginals)
    return out


def _child(call: tuple, read_fd: int, write_fd: int, parent: int, mask: Any) -> None:
    """In the child: run ``call``, send ("ok", value) or ("err", exception) to the parent, leave."""
    global _IN_CHILD
    try:
        _IN_CHILD = True
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # a terminal's Ctrl-C reaches us too: the parent decides
        signal.pthread_sigmask(signal.SIG_SETMASK, mask)
        os.close(read_fd)
        die_with(parent)
        _one_blas_thread()
        fn, args, kwargs = call
        try:
            out = ("ok", fn(*args, **kwargs))
        except BaseException as exc:  # noqa: BLE001 - the parent re-raises it
            out = ("err", exc)
        _send(write_fd, out)
    finally:
        os._exit(0)


def _send(fd: int, out: tuple) -> None:
    """One message to the parent: its length, then ``out`` pickled (an unpicklable one as an error saying so)."""
    try:
        data = pickle.dumps(out, protocol=pickle.HIGHEST_PROTOCOL)
    except Exception as exc:  # noqa: BLE001 - an unpicklable value or exception: say so
        data = pickle.dumps(("err", RuntimeError(f"the LP child's answer could not be sent back: {exc!r}")))
    view = memoryview(_HEAD.pack(len(data)) + data)
    while view:
        view = view[os.write(fd, view):]


def _one_blas_thread() -> None:
    """One OpenBLAS thread in the child. numpy's and scipy's OpenBLAS keep worker threads that spin after a call:
    in an LP child they took 1.2-2.5 s of CPU per 5 s of HiGHS's (the 50k office's tiles, quiet host) from the
    parent and the other LP child on a 2-core machine; the LPs' arithmetic runs in HiGHS, not in BLAS."""
    from threadpoolctl import threadpool_limits

    threadpool_limits(1, user_api="blas")


def _read(fd: int, n: int) -> bytes:
    """Exactly ``n`` bytes from ``fd`` (EOFError where the writer closed first)."""
    parts, left = [], n
    while left:
        chunk = os.read(fd, min(left, 1 << 20))
        if not chunk:
            raise EOFError
        parts.append(chunk)
        left -= len(chunk)
    return b"".join(parts)


def _how(status: int) -> str:
    """A child's wait status in words."""
    if os.WIFSIGNALED(status):
        sig = os.WTERMSIG(status)
        with contextlib.suppress(ValueError):
            return f"killed by {signal.Signals(sig).name}"
        return f"killed by signal {sig}"
    return f"exit code {os.waitstatus_to_exitcode(status)}"
