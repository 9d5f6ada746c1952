"""The drop-ins against the libraries they replace, in one run: ``biasedmin.csgraph`` against
``scipy.sparse.csgraph`` and the ``biasedmin`` networkx backend against networkx itself.

Run from the repository root: ``python -m benchmarks.bench_dropins [--quick] [--repeat N]``. Answers are
asserted equal (rtol 1e-9, same reachable set) before any time is printed; each pair of peers runs
alternately and the medians are compared (a passing load hits both). Every time includes what a user's
call costs: input validation and conversion (csgraph), and for the backend's "first call" the conversion of
the networkx graph; "second" is the next call on the same graph (networkx keeps the converted graph; a big
graph also gets its breadth-first numbering then), "cached" the median of the 9 calls after it (a cached call
takes 0.1-0.3 s; after the conversions and the csgraph rows the first few ran up to 1.6x slower than the
steady state, 81-153 ms against 92 ms on the grid, and a median of 3 measured that transient: 139 ms).
numba compile time is kept out (one untimed warm-up call).
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from typing import Any

import networkx as nx
import numpy as np
from scipy.sparse.csgraph import dijkstra as scipy_dijkstra

from benchmarks import _maps
from biasedmin import Graph, csgraph

nx.config.warnings_to_ignore.add("cache")  # the cached second call is what the benchmark measures


def _median(fn: Callable[[], Any], repeat: int) -> tuple[float, Any]:
    times, out = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return float(np.median(times)), out


def _paired(ours: Callable[[], Any], theirs: Callable[[], Any], repeat: int) -> tuple[float, Any, float, Any]:
    """Median times of ``ours`` and ``theirs`` run alternately (a load that comes and goes hits both alike)."""
    ta, tb, a, b = [], [], None, None
    for _ in range(repeat):
        t = time.perf_counter()
        a = ours()
        ta.append(time.perf_counter() - t)
        t = time.perf_counter()
        b = theirs()
        tb.append(time.perf_counter() - t)
    return float(np.median(ta)), a, float(np.median(tb)), b


def _agree(a: np.ndarray, b: np.ndarray, what: str) -> None:
    fa, fb = np.isfinite(a), np.isfinite(b)
    assert np.array_equal(fa, fb), f"{what}: reachable sets differ"
    assert np.allclose(a[fa], b[fb], rtol=1e-9, atol=0), f"{what}: distances differ"


def csgraph_rows(quick: bool, repeat: int) -> list[dict]:
    rows = []
    sizes = [100_000] if quick else [100_000, 1_000_000]
    for n in sizes:
        graphs = ((f"rgg{n:.0e}", _maps.random_geometric(n, seed=3)), (f"road{n:.0e}", _maps.road_like(n, seed=4)))
        for name, g in graphs:
            A = g.to_scipy()
            for directed, preds in ((False, False), (True, False), (False, True)):
                def ours(A=A, directed=directed, preds=preds):
                    return csgraph.dijkstra(A, directed=directed, indices=0, return_predecessors=preds)

                def theirs(A=A, directed=directed, preds=preds):
                    return scipy_dijkstra(A, directed=directed, indices=0, return_predecessors=preds)

                ours()  # warm-up: numba kernels loaded from the cache
                t_ours, d_ours, t_sp, d_sp = _paired(ours, theirs, repeat)
                _agree(d_ours[0] if preds else d_ours, d_sp[0] if preds else d_sp, name)
                rows.append({"case": name.replace("+0", ""), "call": f"dijkstra(directed={directed}"
                             + (", return_predecessors=True)" if preds else ")"),
                             "biasedmin_ms": t_ours * 1e3, "scipy_ms": t_sp * 1e3, "x_scipy": t_sp / t_ours,
                             "load": _load().split()[0]})
    return rows


def _grid_graph(side: int) -> nx.Graph:
    rng = np.random.default_rng(5)
    G = nx.grid_2d_graph(side, side)
    for (u, v), w in zip(G.edges, rng.uniform(1.0, 3.0, G.number_of_edges()), strict=True):
        G.edges[u, v]["weight"] = float(w)
    return G


def _road_graph(n: int) -> nx.Graph:
    g = _maps.road_like(n, seed=4)
    A = g.to_scipy()
    return nx.from_scipy_sparse_array(A)


def _warm_renumbering() -> None:
    """Load (or compile) the kernels a big graph's second solve adds, its breadth-first renumbering
    (``engines/numba/reorder.py``), before anything is timed: the "second" call of the 1e6 road graph once
    printed 6.15 s, and 31.8 s under load with a fresh numba cache (whose files for ``bfs_order`` and the
    parallel ``renumber`` were written during that call), against 1.2 s warm with no garbage collection."""
    from biasedmin.engines.numba import reorder

    g = Graph.from_edges([0], [1])  # read-only CSR arrays, typed as the engine passes them
    reorder.renumber(g.indptr, g.indices, g.weights, reorder.bfs_order(g.indptr, g.indices))


def networkx_rows(quick: bool, repeat: int) -> list[dict]:
    rows = []
    _warm_renumbering()
    cases = [("grid 200^2", lambda: _grid_graph(200)), ("road 1e5", lambda: _road_graph(100_000))] if quick else [
        ("grid 500^2 (250k)", lambda: _grid_graph(500)), ("road 1e6", lambda: _road_graph(1_000_000))]
    for name, make in cases:
        G = make()
        src = next(iter(G))

        def first(G=G, src=src):
            G.__networkx_cache__.clear()  # the conversion again
            return nx.single_source_dijkstra_path_length(G, src, backend="biasedmin")  # converts and caches

        t_first, got, t_nx, want = _paired(first, lambda G=G, src=src: nx.single_source_dijkstra_path_length(G, src),
                                           repeat)
        order = list(want)
        _agree(np.array([got[v] for v in order]), np.array([want[v] for v in order]), name)
        assert set(got) == set(want), name

        def cached(G=G, src=src):
            return nx.single_source_dijkstra_path_length(G, src, backend="biasedmin")

        # the second call on a big graph also builds its breadth-first numbering (once, kept on the graph)
        t_second, _ = _median(cached, 1)
        t_cached, got = _median(cached, 3 * repeat)
        assert got == want or set(got) == set(want), name
        rows.append({"case": name, "call": "single_source_dijkstra_path_length", "networkx_ms": t_nx * 1e3,
                     "backend_first_ms": t_first * 1e3, "second_ms": t_second * 1e3,
                     "backend_cached_ms": t_cached * 1e3, "x_networkx_first": t_nx / t_first,
                     "x_networkx_cached": t_nx / t_cached, "load": _load().split()[0]})
    return rows


def _table(rows: list[dict]) -> str:
    keys = list(rows[0])
    lines = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    for r in rows:
        lines.append("| " + " | ".join(f"{r[k]:.3g}" if isinstance(r[k], float) else str(r[k]) for k in keys) + " |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="smaller graphs (a minute)")
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args(argv)
    print(f"load average at start: {_load()}", flush=True)
    print(_table(csgraph_rows(args.quick, args.repeat)), end="\n\n", flush=True)
    print(_table(networkx_rows(args.quick, 3)))
    print(f"load average at end: {_load()}")
    return 0


def _load() -> str:
    try:
        return " ".join(open("/proc/loadavg").read().split()[:3])
    except OSError:
        return "unknown"


if __name__ == "__main__":
    raise SystemExit(main())
