"""``biasedmin.mcp.MCP_Geometric.find_costs`` against scikit-image's, on a map without ties and one full of them.

Run from the repository root: ``python -m benchmarks.bench_mcp_ties [--quick] [--repeat N]``.

Maps (``--quick``: 256^2 instead of 1024^2 cells), 8-connected (``fully_connected=True``), 20 % obstacles,
one start in the middle:

* "float": costs uniform in [1, 10] (no two predecessors tie: the fast path stands);
* "integer": costs in {1, 2, 3} (exact ties everywhere: the tie check fires, the replay answers).

Peers, each timed as a user calls it (construction included): scikit-image's ``MCP_Geometric.find_costs``
and biasedmin's (the compiled replay of scikit-image's search, ``engines/numba/mcp_order.py``). The cumulative
costs and the traceback arrays are asserted *equal* (bit for bit) before any time is printed. numba compile
time is kept out (one untimed warm-up). Prints the load average with the numbers.

Session 11 (load 1.4, 2 cores shared), 1024^2, float / integer map: skimage 0.37 / 0.34 s, biasedmin
0.27 / 0.24 s (1.4x). The alternative first built at commit 9f740a0 (the BMC solve on the graph of moves, a tie
check, the replay only on ties) took 1.90 / 1.18 s in ``find_costs`` against skimage's 0.44 / 0.41 s in that
run (graph construction 0.8 s; BMC solve and traceback 1.12 s; tie check 0.06 s; the replay, before its tree
grew with the queue, 0.38 s), so ``find_costs`` always replays.
"""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from biasedmin import mcp as ours
from biasedmin.engines.numba.mcp_order import replay_order


def _best(fn: Callable[[], Any], repeat: int) -> tuple[float, Any]:
    times, out = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return float(np.min(times)), out


def _map(n: int, integer: bool, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    costs = rng.integers(1, 4, (n, n)).astype(float) if integer else rng.uniform(1, 10, (n, n))
    costs[rng.random((n, n)) < 0.2] = np.inf
    costs[n // 2, n // 2] = 1.0
    return costs


def run(n: int, integer: bool, repeat: int) -> dict[str, float]:
    from skimage.graph import MCP_Geometric

    costs = _map(n, integer)
    start = [(n // 2, n // 2)]
    sk_costs = np.where(np.isfinite(costs), costs, -1.0)  # skimage's impassable: negative
    t_sk, (want, tb_ref) = _best(lambda: MCP_Geometric(sk_costs, fully_connected=True).find_costs(start), repeat)
    t_bm, (got, tb) = _best(lambda: ours.MCP_Geometric(costs, fully_connected=True).find_costs(start), repeat)
    assert np.array_equal(got, np.where(np.isfinite(costs), want, np.inf)), "cumulative costs differ"
    assert np.array_equal(tb, tb_ref), "traceback arrays differ"
    m = ours.MCP_Geometric(costs, fully_connected=True)
    sid = np.array([n // 2 * n + n // 2])
    t_replay, _ = _best(lambda: replay_order(costs, m.offsets, m._lengths(), m._mode, sid, False, None,
                                             costs.size, None, True), repeat)
    return {"skimage": t_sk, "biasedmin": t_bm, "replay": t_replay}


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="256^2 instead of 1024^2")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args(argv)
    n = 256 if args.quick else 1024
    run(32, True, 1)  # compile (untimed)
    run(32, False, 1)
    print(f"load average before: {os.getloadavg()}")
    for integer in (False, True):
        r = run(n, integer, args.repeat)
        name = "integer {1,2,3}" if integer else "float [1,10]"
        print(f"{n}^2 {name}: skimage {r['skimage']:.3f} s  biasedmin {r['biasedmin']:.3f} s "
              f"(skimage / biasedmin {r['skimage'] / r['biasedmin']:.2f}x; the replay alone {r['replay']:.3f} s)")
    print(f"load average after: {os.getloadavg()}")


if __name__ == "__main__":
    main()
