"""Local Dask clusters for compute-bound numba tasks: the settings and the one way the engine, ``solve_many``
and the CLI start a cluster of their own."""

from __future__ import annotations

import os
from typing import Any

#: Dask settings for a cluster of compute-bound numba tasks: no statistical profiler in the workers (it samples
#: every thread every 10 ms), the event-loop watchdog and the system monitor at 1 s and 5 s instead of 20 ms
#: and 0.5 s. Only the dashboard's profile page and early warnings of a blocked event loop are lost.
QUIET_CLUSTER = {"distributed.worker.profile.enabled": False, "distributed.admin.tick.interval": "1s",
                 "distributed.admin.system-monitor.interval": "5s"}


def local_cluster(n_workers: int | None = None, *, threads: bool = False, **options: Any) -> Any:
    """A LocalCluster for batches with :data:`QUIET_CLUSTER`: single-threaded worker processes, or with
    ``threads=True`` one worker in this process with ``n_workers`` threads (default: one per core).

    Threads share the map and send nothing (no pickling, no second copy of the model); the kernels of a batch
    release the GIL (numba ``nogil``), so two threads solve two problems at once. Processes isolate the
    workers (one lost worker is survived) and scale past one machine.

    Examples
    --------
    >>> import biasedmin as bm, numpy as np
    >>> from distributed import Client
    >>> from biasedmin.engines.dask.cluster import local_cluster
    >>> grid = bm.GridMap(np.ones((8, 8), bool))
    >>> with local_cluster(1) as cluster, Client(cluster) as client:
    ...     res = bm.solve_many(grid, [(0, 0), (7, 7)], sources=[(7, 0), (1, 7)], backend="dask",
    ...                         backend_options={"client": client})
    >>> res.lengths.tolist()
    [7.0, 6.0]
    >>> with local_cluster(2, threads=True) as cluster, Client(cluster) as client:
    ...     res = bm.solve_many(grid, [(0, 0), (7, 7)], sources=[(7, 0), (1, 7)], backend="dask",
    ...                         backend_options={"client": client})
    >>> res.lengths.tolist(), res.info["workers"], res.info["slots"]
    ([7.0, 6.0], 1, 2)
    """
    import dask
    from distributed import LocalCluster

    if threads:
        kw = {"n_workers": 1, "threads_per_worker": n_workers or os.cpu_count() or 1, "processes": False}
    else:
        kw = {"n_workers": n_workers, "threads_per_worker": 1, "processes": True}
    kw = {**kw, "dashboard_address": ":0", **options}
    with dask.config.set(QUIET_CLUSTER):  # read when the servers start: nannies pass it to their workers
        return LocalCluster(**kw)
