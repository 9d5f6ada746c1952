"""Local Dask clusters for compute-bound numba tasks: the settings and the one way the engine, ``solve_many``
and the CLI start a cluster of their own."""

from __future__ import annotations

from typing import Any

#: Dask settings for a cluster of compute-bound numba tasks: no statistical profiler in the workers (it samples
#: every thread every 10 ms), the event-loop watchdog and the system monitor at 1 s and 5 s instead of 20 ms
#: and 0.5 s. Only the dashboard's profile page and early warnings of a blocked event loop are lost.
QUIET_CLUSTER = {"distributed.worker.profile.enabled": False, "distributed.admin.tick.interval": "1s",
                 "distributed.admin.system-monitor.interval": "5s"}


def local_cluster(n_workers: int | None = None, **options: Any) -> Any:
    """A LocalCluster of single-threaded worker processes with :data:`QUIET_CLUSTER`, for batches.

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
    """
    import dask
    from distributed import LocalCluster

    kw = {"threads_per_worker": 1, "processes": True, "dashboard_address": ":0", **options}
    with dask.config.set(QUIET_CLUSTER):  # read when the servers start: nannies pass it to their workers
        return LocalCluster(n_workers=n_workers, **kw)
