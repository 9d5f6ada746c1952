"""Up-front plans of the Dask engine: rounds and time estimated before a solve starts, absurd plans refused.

The estimate uses only the map's size, the tile/partition layout and the worker count (a Zarr map is not
read for it). Constants are measured on the 2-core development machine (benchmarks/bench_dask.py):

* one process: about :data:`ONE_NS_PER_CELL` ns per cell (legal moves and the grid kernel) or
  :data:`ONE_NS_PER_EDGE` per graph edge;
* Dask: the same kernel time (a single wave front mostly crosses the tiles one after the other, so it is
  not divided by the workers), plus the tile set-up, plus :data:`TASK_S` per task (two tasks per active
  part per round) spread over the workers, plus :data:`ROUND_S` per round (the client's round trip).

Rounds: at least the tile borders between the farthest cell and its destination (tile rows + tile cols
for one destination in a corner, halved by a central one); winding maps (mazes) need many more, which no
estimate from the size alone can know: the estimate is a lower bound, said as such.
"""

from __future__ import annotations

import math
import warnings
from typing import Any

from ...errors import ParameterError, ScaleOutWarning

ONE_NS_PER_CELL = 60.0
ONE_NS_PER_EDGE = 40.0
SETUP_NS_PER_CELL = 50.0
TASK_S = 2e-3
ROUND_S = 5e-3
#: refuse a plan whose estimated Dask overhead alone exceeds this many seconds and ...
ABSURD_S = 60.0
#: ... this many times the one-process estimate
ABSURD_RATIO = 100.0


def estimate(layout: Any, n_workers: int) -> dict:
    """Estimated rounds and seconds of a solve on ``layout`` with ``n_workers`` workers (and one process).

    Examples
    --------
    >>> import numpy as np
    >>> from biasedmin.engines.dask.layout import _GridLayout
    >>> from biasedmin.engines.dask.plan import estimate
    >>> lay = _GridLayout((4096, 4096), 1024, None, np.array([[0, 0]]), 8, False, 1.0)
    >>> est = estimate(lay, 2)
    >>> est["rounds"], est["parts"]
    (7, 16)
    """
    w = max(1, int(n_workers))
    if layout.kind == "grid":
        a, b = layout.n_tiles
        cells = layout.shape[0] * layout.shape[1]
        one = cells * ONE_NS_PER_CELL * 1e-9
        rounds = max(1, a + b - 1)
        parts = a * b
        work = one + cells * SETUP_NS_PER_CELL * 1e-9 / min(w, parts)
    else:
        parts = layout.n_parts
        one = layout.n_edges * ONE_NS_PER_EDGE * 1e-9
        rounds = max(1, int(math.ceil(2 * math.sqrt(parts))))
        work = one
    # each part is active in about 2-3 rounds on an open map (first reached, then its full edge arrives)
    tasks = 2 * 3 * parts
    overhead = tasks * TASK_S / w + rounds * ROUND_S
    return {"rounds": rounds, "parts": parts, "workers": w, "seconds": work + overhead,
            "overhead_seconds": overhead, "one_process_seconds": one, "rounds_are_lower_bound": True}


def check_plan(layout: Any, n_workers: int, option: str, sane: str, fits_here: bool) -> dict:
    """Refuse an absurd plan (a :class:`ParameterError` naming ``option`` and the ``sane`` value), warn
    (:class:`~biasedmin.errors.ScaleOutWarning`) when one process would be faster and the model fits here.
    Returns the estimate."""
    est = estimate(layout, n_workers)
    if est["overhead_seconds"] > ABSURD_S and est["overhead_seconds"] > ABSURD_RATIO * est["one_process_seconds"]:
        raise ParameterError(
            f"{option}: {est['parts']} parts would cost about {est['overhead_seconds']:.0f} s of Dask overhead "
            f"(>= {est['rounds']} rounds, 2 tasks per active part per round) for a solve one process does in "
            f"about {est['one_process_seconds']:.2g} s; use {sane}")
    if fits_here and est["seconds"] > est["one_process_seconds"] + 0.5:
        warnings.warn(
            f"backend 'dask': estimated {est['seconds']:.1f} s (>= {est['rounds']} rounds over {est['parts']} "
            f"parts on {est['workers']} workers) against about {est['one_process_seconds']:.1f} s in one process; "
            "the map fits here, so backend='numba' is likely faster", ScaleOutWarning, stacklevel=5)
    return est


def fits_in_memory(n_states: int, bytes_per_state: float = 24.0) -> bool:
    """Whether a solve of ``n_states`` states would fit in this process (half the available memory)."""
    try:
        import psutil
    except ImportError:  # pragma: no cover - psutil comes with distributed
        return True
    return n_states * bytes_per_state < 0.5 * psutil.virtual_memory().available
