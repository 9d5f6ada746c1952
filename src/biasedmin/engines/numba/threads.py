"""How many threads a parallel numba kernel gets: the one core-count decision of the numba engine.

:func:`decide` answers, in this order: the engine's ``threads=`` option, the environment variable
``BIASEDMIN_THREADS``, else the cores of this process's CPU affinity (``os.sched_getaffinity``) less the
runnable tasks of other processes, at least 1 and at most numba's ``NUMBA_NUM_THREADS``.

The load check is what keeps a busy machine from getting a slower parallel kernel: a parallel region on an
oversubscribed machine waits at every barrier for a descheduled thread, and was measured 7-15x *slower*
than one thread on a 2-core machine under load 8. It reads the runnable-task count of ``/proc/loadavg``
(the least of a few reads, so a passing short process does not halve the threads; this process's own
running threads are not competition), or the 1-minute load average where that file is missing.

:func:`barriers_cheap` says whether the threading layer synchronises a parallel region cheaply enough for
the striped grid kernel, which pays one barrier per bucket.
"""

from __future__ import annotations

import os
import time

import numba

ENV = "BIASEDMIN_THREADS"


def decide(requested: int | None = None) -> int:
    """Threads for a parallel kernel.

    Parameters
    ----------
    requested : int or None
        The engine's ``threads=`` option; ``None`` falls back to ``BIASEDMIN_THREADS``, then to the idle
        cores of the CPU affinity.

    Returns
    -------
    int
        Between 1 and ``numba.config.NUMBA_NUM_THREADS``.

    Examples
    --------
    >>> import numba
    >>> from biasedmin.engines.numba import threads
    >>> threads.decide(1)
    1
    >>> 1 <= threads.decide() <= numba.config.NUMBA_NUM_THREADS
    True
    """
    most = numba.config.NUMBA_NUM_THREADS
    if requested is not None:
        return max(1, min(int(requested), most))
    env = os.environ.get(ENV)
    if env and env.isdigit() and int(env) > 0:
        return min(int(env), most)
    cores, busy = _idle_cores()
    if cores is None:
        return most
    return max(1, min(most, int(cores - busy + 0.5)))


def _idle_cores() -> tuple[int | None, float]:
    """(cores of the affinity, runnable tasks of other processes), or (None, 0) when neither can be read."""
    try:
        cores = len(os.sched_getaffinity(0))
        # runnable tasks right now, less this process's (the 1-minute average lags and counts our own past
        # work); the least of a few reads
        busy = 1 << 30
        for attempt in range(3):
            if attempt:
                time.sleep(0.002)
            with open("/proc/loadavg") as fh:
                running = int(fh.read().split()[3].split("/")[0])
            busy = min(busy, max(running - _own_running_threads(), 0))
            if busy == 0:
                break
        return cores, busy
    except (OSError, AttributeError, ValueError, IndexError):
        try:
            return os.cpu_count() or 1, os.getloadavg()[0]
        except OSError:
            return None, 0.0


def _own_running_threads() -> int:
    """Threads of this process in state R (they are in /proc/loadavg's count but are not competition)."""
    n = 0
    for tid in os.listdir("/proc/self/task"):
        try:
            with open(f"/proc/self/task/{tid}/stat") as fh:
                n += fh.read().rsplit(")", 1)[1].split()[0] == "R"
        except OSError:
            pass
    return max(n, 1)


_CHEAP: list[bool] = []


def barriers_cheap() -> bool:
    """Whether numba's threading layer synchronises a parallel region in about a microsecond (OpenMP, TBB);
    its fallback ``workqueue`` takes about 80 us, which the striped kernel pays once per bucket.

    Examples
    --------
    >>> from biasedmin.engines.numba import threads
    >>> isinstance(threads.barriers_cheap(), bool)
    True
    """
    if not _CHEAP:
        from . import grid_event_parallel

        grid_event_parallel.warm_up()  # the threading layer is chosen at the first parallel launch
        _CHEAP.append(numba.threading_layer() in ("omp", "tbb"))
    return _CHEAP[0]
