"""biasedmin against its peers, all in one process: every answer is checked before a ratio is printed.

Cases
-----
* P1 grids: every MovingAI map in ``../shared/data/movingai`` plus generated mazes, open and random grids.
  biasedmin (``bm.solve``, event method) vs scipy (CSR built from the mask + ``dijkstra(min_only=True)``),
  scikit-image ``MCP_Geometric`` (it cuts corners and charges cell costs, so only its time is compared),
  igraph ``distances`` (graph prebuilt) and networkx (small maps only).
* P2 sparse graphs: random geometric graphs and a road-like planar graph vs scipy dijkstra on the prebuilt
  CSR and igraph.
* P3 continuous time: ``bm.simulate`` vs ``scipy.integrate.solve_ivp`` (RK45, vectorised numpy right-hand
  side) and a vectorised numpy RK4 loop at the same step; errors against a tight reference.
* P5 memory: peak RSS increase of a grid solve per cell, measured in a fresh subprocess.
* Scaling: 4 sizes per family, fitted log-log slope; numba compile time measured in a fresh subprocess
  with an empty cache.
"""

from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
from scipy import sparse
from scipy.sparse.csgraph import dijkstra

import biasedmin as bm

from . import _maps

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results"  # the tracked numbers of benchmarks/README.md: written only with --out benchmarks/results
USER_RESULTS = Path("bench_results")  # default --out: untracked (.gitignore), relative to where it runs
DIAG = np.sqrt(2.0)


# ----------------------------------------------------------------------------- helpers
def timeit(fn, repeat: int = 5, budget: float = 60.0) -> tuple[float, Any, int]:
    """Median wall time of ``repeat`` calls (fewer if one call exceeds the budget); returns (t, last, n)."""
    times: list[float] = []
    out = None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
        if sum(times) > budget and len(times) >= 1:
            break
    return float(np.median(times)), out, len(times)


def scipy_csr_from_mask(free: np.ndarray, connectivity: int = 8) -> sparse.csr_matrix:
    """What a scipy user writes: the grid graph (8-connected: no corner cutting) as CSR, from the mask."""
    rows, cols = free.shape
    pad = np.zeros((rows + 2, cols + 2), dtype=bool)
    pad[1:-1, 1:-1] = free

    def at(dr: int, dc: int) -> np.ndarray:
        return pad[1 + dr : 1 + dr + rows, 1 + dc : 1 + dc + cols]

    ids = np.full(free.shape, -1, dtype=np.int64)
    ids[free] = np.arange(int(free.sum()))
    us, vs, ws = [], [], []
    dirs = [(0, 1, 1.0), (1, 0, 1.0)] + ([(1, 1, DIAG), (1, -1, DIAG)] if connectivity == 8 else [])
    for dr, dc, w in dirs:
        ok = free & at(dr, dc)
        if dr and dc:
            ok &= at(dr, 0) & at(0, dc)
        r, c = np.nonzero(ok)
        us.append(ids[r, c])
        vs.append(ids[r + dr, c + dc])
        ws.append(np.full(r.size, w))
    u, v, w = np.concatenate(us), np.concatenate(vs), np.concatenate(ws)
    n = int(free.sum())
    a = sparse.coo_matrix((np.concatenate([w, w]), (np.concatenate([u, v]), np.concatenate([v, u]))), (n, n))
    return a.tocsr()


def agree(name: str, a: np.ndarray, b: np.ndarray, rtol: float = 1e-9) -> None:
    a = np.asarray(a, dtype=np.float64).ravel()
    b = np.asarray(b, dtype=np.float64).ravel()
    if a.shape != b.shape or not np.array_equal(np.isinf(a), np.isinf(b)):
        raise AssertionError(f"{name}: reachable sets differ")
    fin = np.isfinite(a)
    if not np.allclose(a[fin], b[fin], rtol=rtol, atol=1e-9):
        raise AssertionError(f"{name}: distances differ by up to {np.abs(a[fin] - b[fin]).max():.3g}")


def _pick_leader(grid: bm.GridMap, seed: int = 0) -> tuple[int, int]:
    cells = np.argwhere(grid.free)
    return tuple(int(v) for v in cells[np.random.default_rng(seed).integers(len(cells))])


# ----------------------------------------------------------------------------- P1 grids
def grid_case(name: str, grid: bm.GridMap, repeat: int, peers: bool = True, nx_limit: int = 70_000) -> dict:
    grid.moves  # noqa: B018  (the model is in memory: its move bits are part of it)
    dest = _pick_leader(grid)
    ids = grid.node_ids
    t_bm, field, nrep = timeit(lambda: bm.solve(grid, [dest]), repeat)
    x = field.distances[grid.free]
    row: dict[str, Any] = {"case": name, "family": "P1 grid", "cells": grid.shape[0] * grid.shape[1],
                           "free": grid.n_free, "repeats": nrep, "biasedmin": t_bm,
                           "cores": field.info.get("workers", 1), "serial_finish": field.info.get("serial_finish")}
    row["ns_per_free_cell"] = t_bm / grid.n_free * 1e9
    src = ids[dest]

    def scipy_full():
        return dijkstra(scipy_csr_from_mask(grid.free, grid.connectivity), directed=False, indices=src,
                        min_only=True)

    t, d, _ = timeit(scipy_full, repeat)
    agree(f"{name} scipy", d, x)
    row["scipy"] = t
    a = scipy_csr_from_mask(grid.free, grid.connectivity)
    t, d, _ = timeit(lambda: dijkstra(a, directed=False, indices=src, min_only=True), repeat)
    row["scipy_prebuilt"] = t
    if not peers:
        return row
    try:
        from skimage.graph import MCP_Geometric

        costs = np.where(grid.free, 1.0, np.inf)

        def mcp():
            m = MCP_Geometric(costs, fully_connected=grid.connectivity == 8)
            return m.find_costs([dest])[0]

        t, d, _ = timeit(mcp, repeat)
        # MCP cuts corners and uses mean cell costs: time only, sanity-check that it reaches the same cells
        if not np.array_equal(np.isfinite(d[grid.free]), np.isfinite(x)) and grid.connectivity == 8:
            row["skimage_note"] = "reachable sets differ (corner cutting)"
        row["skimage"] = t
    except ImportError:
        pass
    try:
        import igraph as ig

        if grid.n_free > 3_000_000:
            raise ImportError  # building igraph from Python edge lists of 10^7 edges takes minutes here
        coo = sparse.triu(a).tocoo()
        g = ig.Graph(n=a.shape[0], edges=np.stack([coo.row, coo.col], 1).tolist(), directed=False)
        w = coo.data.tolist()
        t, d, _ = timeit(lambda: np.array(g.distances(source=[int(src)], weights=w)[0]), repeat)
        agree(f"{name} igraph", d, x)
        row["igraph"] = t
    except ImportError:
        pass
    if grid.n_free <= nx_limit:
        import networkx as nx

        gx = nx.from_scipy_sparse_array(a)

        def run_nx():
            dd = nx.single_source_dijkstra_path_length(gx, int(src))
            out = np.full(a.shape[0], np.inf)
            out[list(dd)] = list(dd.values())
            return out

        t, d, _ = timeit(run_nx, min(repeat, 5))
        agree(f"{name} networkx", d, x)
        row["networkx"] = t
    return row


def grid_cases(quick: bool, repeat: int) -> list[dict]:
    rows = []
    for name, grid in _maps.movingai_maps():
        rows.append(grid_case(name, grid, repeat))
        print(f"  {name}: {rows[-1]['biasedmin'] * 1e3:.2f} ms", flush=True)
    sides = [1024] if quick else [1024, 4096]
    for side in sides:
        gens = [
            (f"maze{side}", lambda s=side: _maps.perfect_maze((s - 1) // 2, seed=1)),
            (f"open{side}", lambda s=side: _maps.open_grid(s)),
            (f"random{side}-20", lambda s=side: _maps.random_grid(s, 0.2, seed=2)),
        ]
        for name, make in gens:
            rows.append(grid_case(name, bm.GridMap(make()), repeat if side <= 1024 else 3))
            print(f"  {name}: {rows[-1]['biasedmin'] * 1e3:.2f} ms", flush=True)
        g4 = bm.GridMap(_maps.open_grid(side), connectivity=4)
        rows.append(grid_case(f"open{side}-4conn", g4, repeat, peers=False))
        print(f"  open{side}-4conn: {rows[-1]['ns_per_free_cell']:.1f} ns/free cell", flush=True)
    return rows


# ----------------------------------------------------------------------------- P2 sparse graphs
def graph_case(name: str, g: bm.Graph, repeat: int) -> dict:
    src = 0
    # a big graph is renumbered breadth-first on its second solve (engines/numba/reorder.py): the first solve
    # (original numbering) and the second (building the order) are timed on their own and reported
    t = time.perf_counter()
    first = bm.solve(g, src).distances
    t_first = time.perf_counter() - t
    t = time.perf_counter()
    bm.solve(g, src)
    t_second = time.perf_counter() - t
    t_bm, field, nrep = timeit(lambda: bm.solve(g, src), repeat)
    x = field.distances
    a = g.to_scipy()
    t_sp, d, _ = timeit(lambda: dijkstra(a, directed=False, indices=src, min_only=True), repeat)
    agree(f"{name} scipy", d, x)
    agree(f"{name} scipy (first solve)", d, first)
    row = {"case": name, "family": "P2 graph", "nodes": g.n_nodes, "edges": g.n_edges, "repeats": nrep,
           "biasedmin": t_bm, "scipy_prebuilt": t_sp, "biasedmin_first_solve": t_first,
           "biasedmin_second_solve": t_second, "renumbered": "bfs" in g.reverse()._engine_cache,
           "x_scipy_prebuilt_first_solve": t_sp / t_first}
    try:
        import igraph as ig

        coo = sparse.triu(a).tocoo()
        gi = ig.Graph(n=g.n_nodes, edges=np.stack([coo.row, coo.col], 1).tolist(), directed=False)
        w = coo.data.tolist()
        t, d, _ = timeit(lambda: np.array(gi.distances(source=[src], weights=w)[0]), repeat)
        agree(f"{name} igraph", d, x)
        row["igraph"] = t
    except ImportError:
        pass
    try:
        import graphblas as gb  # optional: min-plus Bellman-Ford rounds on the changed frontier

        A = gb.io.from_scipy_sparse(a)

        def bf():
            dv = gb.Vector(float, g.n_nodes)
            dv[src] = 0.0
            front = dv.dup()
            while front.nvals:
                cand = gb.semiring.min_plus(front @ A).new()  # relax the out-edges of the nodes that changed
                new = gb.Vector(float, g.n_nodes)
                new(~dv.S) << cand  # reached for the first time
                lower = gb.select.value(cand.ewise_mult(dv, gb.binary.lt) == True).new()  # noqa: E712
                new(lower.S) << cand  # improved
                dv(new.S) << new
                front = new
            return dv.to_dense(fill_value=np.inf)

        t, d, _ = timeit(bf, 1)
        agree(f"{name} graphblas", d, x)
        row["graphblas"] = t
    except ImportError:
        row["graphblas_note"] = "python-graphblas not installed"
    return row


def graph_cases(quick: bool, repeat: int) -> list[dict]:
    rows = []
    sizes = [100_000] if quick else [100_000, 1_000_000]
    for n in sizes:
        rows.append(graph_case(f"rgg{n:.0e}".replace("+0", ""), _maps.random_geometric(n, seed=3), repeat))
        print(f"  {rows[-1]['case']}: {rows[-1]['biasedmin'] * 1e3:.1f} ms", flush=True)
        rows.append(graph_case(f"road{n:.0e}".replace("+0", ""), _maps.road_like(n, seed=4), repeat))
        print(f"  {rows[-1]['case']}: {rows[-1]['biasedmin'] * 1e3:.1f} ms", flush=True)
    return rows


# ----------------------------------------------------------------------------- P3 continuous time
def paper_maze() -> tuple[bm.GridMap, list[tuple[int, int]]]:
    """``bm.datasets.paper_maze()`` when present, else the same layout generated here (84 x 84 rooms,
    2-cell corridors, 254 x 254, goals in three corners and the centre)."""
    if hasattr(bm.datasets, "paper_maze"):
        grid, _start, goals = bm.datasets.paper_maze()
        return grid, list(goals)
    free = np.zeros((254, 254), bool)
    free[:253, :253] = _maps.perfect_maze(84, seed=2017, corridor=2)
    return bm.GridMap(free), [(251, 251), (1, 251), (251, 1), (127, 127)]


def numpy_rhs(grid: bm.GridMap, leaders: np.ndarray, act: np.ndarray):
    """The vectorised numpy right-hand side a careful scipy user would write: the state scattered into a
    padded 2-D array, the min over eight shifted views plus the move costs (inf where a move is illegal).

    On the paper maze it takes 1.0 ms per evaluation; the first version here (a gather through an n x 8
    neighbour table) took 2.4 ms, so ratios against it were 2.3x too flattering."""
    from biasedmin.grid import DIRECTIONS

    rows, cols = grid.shape
    full = np.full((rows + 2, cols + 2), np.inf)
    r, c = np.divmod(np.arange(rows * cols), cols)
    pidx = ((r + 1) * (cols + 2) + c + 1)
    full.ravel()[pidx[leaders]] = 0.0
    pact = pidx[act]
    views, costs = [], []
    for k in range(8):
        dr, dc = int(DIRECTIONS[k, 0]), int(DIRECTIONS[k, 1])
        views.append(full[1 + dr : 1 + dr + rows, 1 + dc : 1 + dc + cols])
        costs.append(np.where((grid.moves >> k) & 1, grid.step_costs[k], np.inf))
    out = np.empty((rows, cols))
    tmp = np.empty((rows, cols))
    flat = full.ravel()

    def rhs(_s, y):
        flat[pact] = y
        np.add(views[0], costs[0], out=out)
        for v, w in zip(views[1:], costs[1:], strict=True):
            np.add(v, w, out=tmp)
            np.minimum(out, tmp, out=out)
        return out.ravel()[act] - y

    return rhs


class _Budget(Exception):
    pass


def ode_case(quick: bool, budget: float) -> list[dict]:
    """Work-precision comparison on the paper's maze experiment, then fixed-step RK4 against numpy.

    Every run is scored by its max abs error over all snapshots against a tight reference (our DP45 at
    rtol 1e-12, RMS norm; ``tests/engines/numba/test_grid_ode.py`` checks that kernel against solve_ivp's DOP853). For
    each solve_ivp tolerance the ratio is solve_ivp's time over the time of our fastest run whose error is
    no larger ("matched accuracy").
    """
    from scipy.integrate import solve_ivp

    from biasedmin.engines import get_engine

    grid, goals = paper_maze()
    eps = 1e-4
    t_end = 0.005 if quick else 0.05
    times = np.linspace(0.0, t_end, 11)
    s_samples = times / eps
    x0_traj = bm.simulate(grid, goals, eps=eps, sample_times=[0.0], seed=0)  # the x0 simulate uses
    x0 = x0_traj.states[0].ravel()
    leaders = x0_traj.leaders.ravel()
    act = np.flatnonzero(np.isfinite(x0) & ~leaders)
    eng = get_engine("numba")
    edges = int(np.unpackbits(grid.moves.ravel()[act][:, None], axis=1).sum())

    def ours(rt, norm, sub=0):
        return eng.integrate(grid, leaders, x0=x0, s_samples=s_samples, rtol=rt, atol=rt * 1e-2, norm=norm,
                             switch_substeps=sub)

    ours(1e-3, "rms")  # compile / cache load
    t_ref = time.perf_counter()
    ref = np.stack([s.ravel()[act] for s in ours(1e-12, "rms").states])
    t_ref = time.perf_counter() - t_ref

    def err(states) -> float:
        return float(np.abs(np.asarray(states) - ref).max())

    runs = []
    rms_tols = (1e-6, 4e-7, 2e-7, 1e-7, 4e-8, 2e-8, 1e-8, 1e-9, 1e-10)
    # (norm, rtol, switch_substeps): plain DP45, then with the switch correction (simulate(switch_substeps=k))
    plan = ([("rms", r, 0) for r in rms_tols] + [("max", r, 0) for r in (1e-7, 1e-8)]
            + [("rms", 4e-7, 4), ("rms", 1e-7, 4), ("rms", 1e-7, 8), ("rms", 1e-8, 8), ("max", 1e-7, 4),
               ("max", 1e-8, 8)])
    if quick:
        plan = [("rms", 1e-7, 0), ("rms", 1e-9, 0), ("max", 1e-7, 0), ("rms", 1e-7, 4)]
    for norm, rt, sub in plan:
        t, res, nrep = timeit(lambda rt=rt, norm=norm, sub=sub: ours(rt, norm, sub), 3, budget)
        runs.append({"norm": norm, "rtol": rt, "switch_substeps": sub, "time": t,
                     "error": err([s.ravel()[act] for s in res.states]), "steps": res.steps,
                     "rejected": res.rejected, "tile_fraction": res.info.get("tile_fraction"),
                     "switch_cells_per_step": res.info.get("switch_cells", 0) / max(res.steps, 1),
                     "edge_updates_per_s": (res.steps + res.rejected) * 6 * edges / t})
        print(f"    ours {norm} rtol {rt:g} switch {sub}: {t:.3f} s, error {runs[-1]['error']:.2e}, {res.steps} steps",
              flush=True)
    rhs = numpy_rhs(grid, leaders, act)
    # the peer's right-hand side is the paper's equation (biasedmin.protocol, plain numpy) before it is timed
    want = bm.protocol.rhs(grid, x0.reshape(grid.shape), leaders.reshape(grid.shape), 1.0).ravel()[act]
    assert np.allclose(rhs(0.0, x0[act]), want, rtol=0, atol=1e-12), "numpy right-hand side disagrees"
    deadline = [0.0]

    def capped(s, y):
        if time.perf_counter() > deadline[0]:
            raise _Budget
        return rhs(s, y)

    rows: list[dict] = []
    for rt in ((1e-7,) if quick else (1e-6, 1e-7, 1e-8, 1e-9)):
        deadline[0] = time.perf_counter() + 4 * budget
        t = time.perf_counter()
        try:
            sol = solve_ivp(capped, (0.0, s_samples[-1]), x0[act], method="RK45", t_eval=s_samples, rtol=rt,
                            atol=rt * 1e-2)
            t_ivp, e_ivp, done, nfev = time.perf_counter() - t, err(sol.y.T), True, int(sol.nfev)
        except _Budget:
            t_ivp, e_ivp, done, nfev = time.perf_counter() - t, float("nan"), False, -1
        print(f"    solve_ivp rtol {rt:g}: {t_ivp:.1f} s, error {e_ivp:.2e}", flush=True)
        ok = [r for r in runs if done and r["error"] <= e_ivp]
        best = min(ok, key=lambda r: r["time"]) if ok else None
        rows.append({"case": f"P3 maze, solve_ivp RK45 rtol={rt:g}", "family": "P3 ode", "cells": grid.n_free,
                     "t_end": t_end, "eps": eps, "solve_ivp": t_ivp if done else None,
                     "solve_ivp_lower_bound": None if done else t_ivp, "solve_ivp_error": e_ivp,
                     "solve_ivp_nfev": nfev, "biasedmin": best["time"] if best else float("nan"),
                     "biasedmin_error": best["error"] if best else float("nan"),
                     "biasedmin_run": (f"dp45 {best['norm']} rtol={best['rtol']:g}"
                                       + (f" switch {best['switch_substeps']}" if best["switch_substeps"] else "")
                                       if best else "none as accurate"),
                     "edge_updates_per_s": best["edge_updates_per_s"] if best else None,
                     "reference_time": t_ref})
    rows.append({"case": "P3 work-precision (ours)", "family": "P3 runs", "runs": runs})
    # fixed-step RK4 at the same step, ours vs numpy
    h = 0.05
    dt = h * eps
    n_steps = int(round(s_samples[-1] / h))
    t_rk, trk, nrk = timeit(lambda: bm.simulate(grid, goals, eps=eps, sample_times=times, seed=0,
                                                integrator="rk4", dt=dt), 3, budget)
    e_rk = float(np.abs(trk.states[-1].ravel()[act] - ref[-1]).max())  # final sample, as numpy's
    y = x0[act].copy()
    t = time.perf_counter()
    done = 0
    while done < n_steps and (time.perf_counter() - t < budget or done < 50):
        k1 = rhs(0, y)
        k2 = rhs(0, y + 0.5 * h * k1)
        k3 = rhs(0, y + 0.5 * h * k2)
        k4 = rhs(0, y + h * k3)
        y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        done += 1
    t_np = (time.perf_counter() - t) * n_steps / done
    e_np = float(np.abs(y - ref[-1]).max()) if done == n_steps else float("nan")
    rows.append({"case": f"P3 maze rk4 h={h} eps", "family": "P3 ode", "cells": grid.n_free, "t_end": t_end,
                 "biasedmin": t_rk, "biasedmin_error": e_rk, "numpy_rk4": t_np, "numpy_rk4_error": e_np,
                 "numpy_rk4_steps_run": done, "steps": n_steps, "repeats": nrk,
                 "edge_updates_per_s": n_steps * 4 * edges / t_rk})
    return rows


# ----------------------------------------------------------------------------- subprocess probes
_MEM_PROBE = """
import sys, time, numpy as np, biasedmin as bm
side, dtype = int(sys.argv[1]), sys.argv[2]
free = np.load(sys.argv[3]) if len(sys.argv) > 3 else np.ones((side, side), bool)
grid = bm.GridMap(free); grid.moves
cells = np.argwhere(free)
dest = tuple(cells[len(cells) // 2]) if len(sys.argv) > 3 else (side // 2, side // 2)
def status(key):
    for line in open('/proc/self/status'):
        if line.startswith(key):
            return int(line.split()[1]) * 1024
small = free[:64, :64]  # load (or compile) the kernel this map uses: same family, same mode
bm.solve(bm.GridMap(small), [tuple(np.argwhere(small)[0])], dtype=dtype)
open('/proc/self/clear_refs', 'w').write('5')   # reset the peak (VmHWM) to the current RSS
base = status('VmRSS')
t = time.perf_counter()
f = bm.solve(grid, [dest], dtype=dtype)
t = time.perf_counter() - t
peak = status('VmHWM')
assert np.isfinite(f.distances).sum() > 1
print(max(peak - base, 0) / side**2, t)
"""

_COMPILE_PROBE = """
import time, numpy as np
t = time.perf_counter()
import biasedmin as bm
t_import = time.perf_counter() - t
g = bm.GridMap(np.ones((16, 16), bool)); gr = g.graph()
out = {}
for name, fn in [("grid event", lambda: bm.solve(g, [(0, 0)])), ("csr event", lambda: bm.solve(gr, 0)),
                 ("grid dp45", lambda: bm.simulate(g, [(0, 0)], eps=1e-3, t_end=1e-2, n_samples=2)),
                 ("grid rk4", lambda: bm.simulate(g, [(0, 0)], eps=1e-3, t_end=1e-2, n_samples=2, integrator="rk4")),
                 ("csr dp45", lambda: bm.simulate(gr, 0, eps=1e-3, t_end=1e-2, n_samples=2))]:
    t = time.perf_counter(); fn(); out[name] = time.perf_counter() - t
from biasedmin.engines.numba import engine as NE, grid_event as F
lead = np.zeros(256, bool); lead[0] = True
for name, mode in (("grid striped", F.MODE_BRANCHY), ("grid striped buckets", F.MODE_BUCKETS)):
    x = np.full(256, np.inf); x[0] = 0.0
    t = time.perf_counter()
    NE._grid_event_parallel(x, np.zeros(1, np.uint32), g.moves.ravel(), 16, 16, g.step_costs, 4096, 2, lead, mode)
    out[name] = time.perf_counter() - t
print(repr(out))
"""


def _python(code: str, *args: str, env: dict | None = None, timeout: float = 900) -> str:
    src = str(Path(bm.__file__).resolve().parents[1])
    e = dict(os.environ, PYTHONPATH=src + os.pathsep + os.environ.get("PYTHONPATH", ""), **(env or {}))
    r = subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True, env=e,
                       timeout=timeout, check=True)
    return r.stdout.strip().splitlines()[-1]


def memory_cases(quick: bool, huge: bool) -> list[dict]:
    rows = []
    sides = [1024] if quick else [2048, 4096]
    if huge:
        sides.append(10_000)
    for side in sides:
        for dtype in ("float64", "float32"):
            per_cell, t = (float(v) for v in _python(_MEM_PROBE, str(side), dtype).split())
            rows.append({"case": f"P5 open{side} {dtype}", "family": "P5 memory", "cells": side * side,
                         "bytes_per_cell": per_cell, "biasedmin": t})
            print(f"  open{side} {dtype}: {per_cell:.2f} B/cell, {t:.2f} s", flush=True)
    # the irregular families too (their wave fronts, hence the queues, are larger than an open grid's)
    side = sides[-1] if sides[-1] <= 4096 else 4096
    with tempfile.TemporaryDirectory() as d:
        for fam in ("random20", "maze"):
            path = str(Path(d) / f"{fam}.npy")
            np.save(path, SCALING_FAMILIES[fam](side))
            per_cell, t = (float(v) for v in _python(_MEM_PROBE, str(side), "float64", path).split())
            rows.append({"case": f"P5 {fam}{side} float64", "family": "P5 memory", "cells": side * side,
                         "bytes_per_cell": per_cell, "biasedmin": t})
            print(f"  {fam}{side} float64: {per_cell:.2f} B/cell, {t:.2f} s", flush=True)
    return rows


def compile_times() -> dict:
    with tempfile.TemporaryDirectory() as d:
        cold = eval(_python(_COMPILE_PROBE, env={"NUMBA_CACHE_DIR": d}))  # noqa: S307 (our own repr)
        warm = eval(_python(_COMPILE_PROBE, env={"NUMBA_CACHE_DIR": d}))  # noqa: S307
    return {"compile_s": cold, "cache_load_s": warm}


# ----------------------------------------------------------------------------- scaling
SCALING_FAMILIES = {  # free masks by side length, for the scaling fits (also benchmarks/bench_kernels.py)
    "open": lambda s: _maps.open_grid(s),
    "random20": lambda s: _maps.random_grid(s, 0.2, seed=5),
    "maze": lambda s: _maps.perfect_maze((s - 1) // 2, seed=6),
}


def scaling(quick: bool, repeat: int, sides: list[int] | None = None) -> list[dict]:
    """Each family twice: as ``bm.solve`` runs it (grids of >= 2^21 cells on both cores, where free), and on
    one core (``NumbaEngine(threads=1)``). The two are timed alternately, run by run, so that both see the
    same machine (on mazes both run the same serial code: their difference is the noise)."""
    from biasedmin.engines.numba.engine import NumbaEngine

    if not sides:
        sides = [256, 512, 1024, 2048] if quick else [512, 1024, 2048, 4096]
    engines = (("", "numba"), (" (1 core)", NumbaEngine(threads=1)))
    rows = []
    for fam, make in SCALING_FAMILIES.items():
        ns, ts, cores = [], {lab: [] for lab, _ in engines}, {lab: [] for lab, _ in engines}
        for side in sides:
            grid = bm.GridMap(make(side))
            grid.moves  # noqa: B018
            dest = _pick_leader(grid, 1)
            ns.append(grid.n_free)
            runs: dict[str, list[float]] = {lab: [] for lab, _ in engines}
            for _ in range(repeat):
                for lab, eng in engines:
                    t = time.perf_counter()
                    f = bm.solve(grid, [dest], backend=eng)
                    runs[lab].append(time.perf_counter() - t)
                    if len(runs[lab]) == 1:
                        cores[lab].append(f.info.get("workers", 1))
            for lab, _ in engines:
                ts[lab].append(float(np.median(runs[lab])))
        for lab, _ in engines:
            slope = float(np.polyfit(np.log(ns), np.log(ts[lab]), 1)[0])
            rows.append({"case": f"scaling {fam}{lab}", "family": "scaling", "sizes": ns, "times": ts[lab],
                         "cores": cores[lab], "slope": slope})
            print(f"  {fam}{lab}: slope {slope:.3f}, cores {cores[lab]}", flush=True)
    return rows


def plot_scaling(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.6), dpi=120)
    colours: dict[str, str] = {}
    for r in rows:
        fam = r["case"][8:].split(" (")[0]
        one = "(1 core)" in r["case"]
        colour = colours.setdefault(fam, f"C{len(colours)}")
        ax.loglog(r["sizes"], np.array(r["times"]) * 1e3, "s--" if one else "o-", color=colour, alpha=0.6 if one else 1,
                  label=f"{r['case'][8:]} (slope {r['slope']:.2f})")
    n = np.array(rows[0]["sizes"], float)
    ax.loglog(n, rows[0]["times"][0] * 1e3 * n / n[0], "k:", label="linear")
    ax.set_xlabel("free cells")
    ax.set_ylabel("bm.solve time (ms)")
    ax.set_title("biasedmin event method on grids: time vs size")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


# ----------------------------------------------------------------------------- table
PEERS = ["scipy", "scipy_prebuilt", "skimage", "igraph", "networkx", "graphblas"]


def _ms(v: Any) -> str:
    return "" if v is None or (isinstance(v, float) and np.isnan(v)) else f"{v * 1e3:.3g}"


def table(rows: list[dict]) -> str:
    out = ["| case | size | cores | biasedmin ms | " + " | ".join(f"{p} ms" for p in PEERS) + " | "
           + " | ".join(f"x {p}" for p in PEERS) + " |",
           "|" + "---|" * (4 + 2 * len(PEERS))]
    for r in rows:
        if r["family"] not in ("P1 grid", "P2 graph"):
            continue
        size = r.get("free", r.get("nodes"))
        t = r["biasedmin"]
        vals = [_ms(r.get(p)) for p in PEERS]
        ratios = [f"{r[p] / t:.1f}" if r.get(p) else "" for p in PEERS]
        cores = str(r.get("cores", "")) + (" (then 1)" if r.get("serial_finish") else "")
        out.append(f"| {r['case']} | {size} | {cores} | {t * 1e3:.3g} | " + " | ".join(vals) + " | "
                   + " | ".join(ratios) + " |")
    p2 = [r for r in rows if r["family"] == "P2 graph" and "biasedmin_first_solve" in r]
    if p2:
        out += ["", "| P2 case | nodes | first solve ms | second solve ms (builds the BFS order) | later solves ms "
                "| scipy_prebuilt ms | x scipy first | x scipy later |", "|---|---|---|---|---|---|---|---|"]
        out += [f"| {r['case']} | {r['nodes']} | {_ms(r['biasedmin_first_solve'])} | "
                f"{_ms(r['biasedmin_second_solve'])}{'' if r['renumbered'] else ' (not renumbered)'} | "
                f"{_ms(r['biasedmin'])} | {_ms(r['scipy_prebuilt'])} | "
                f"{r['scipy_prebuilt'] / r['biasedmin_first_solve']:.1f} | {r['scipy_prebuilt'] / r['biasedmin']:.1f} |"
                for r in p2]
    ode = [r for r in rows if r["family"] == "P3 ode"]
    if ode:
        out += ["", "| P3 case | cells | biasedmin s | error | peer | peer s | peer error | ratio | edge updates/s |",
                "|---|---|---|---|---|---|---|---|---|"]
        for r in ode:
            if "numpy_rk4" in r:
                peer, tp, ep = "numpy RK4 (same step)", r["numpy_rk4"], r["numpy_rk4_error"]
                lb = r["numpy_rk4_steps_run"] < r["steps"]
            else:
                peer, ep = "solve_ivp RK45", r["solve_ivp_error"]
                tp = r["solve_ivp"] if r["solve_ivp"] is not None else r["solve_ivp_lower_bound"]
                lb = r["solve_ivp"] is None
            ratio = f"{'>' if lb and 'numpy_rk4' not in r else ''}{tp / r['biasedmin']:.1f}"
            if lb and "numpy_rk4" in r:
                ratio += " (extrapolated)"
            eps_ = f"{r.get('edge_updates_per_s', 0):.3g}" if r.get("edge_updates_per_s") else ""
            case = r["case"] + (f" (ours: {r['biasedmin_run']})" if "biasedmin_run" in r else "")
            out.append(f"| {case} | {r['cells']} | {r['biasedmin']:.3g} | {r['biasedmin_error']:.2g} | {peer} "
                       f"| {tp:.3g}{'+' if lb else ''} | {ep:.2g} | {ratio} | {eps_} |")
    for r in rows:
        if r["family"] == "P3 runs":
            out += ["", "| ours (DP45, atol = rtol / 100) | s | max abs error | steps | rejected | tiles integrated "
                    "| switch cells per step |", "|---|---|---|---|---|---|---|"]
            out += [f"| {q['norm']} norm, rtol {q['rtol']:g}"
                    + (f", switch_substeps {q['switch_substeps']}" if q.get("switch_substeps") else "")
                    + f" | {q['time']:.3g} | {q['error']:.2g} | {q['steps']} | {q['rejected']} | "
                    f"{q['tile_fraction'] or 0:.0%} | {q.get('switch_cells_per_step', 0):.0f} |" for q in r["runs"]]
    mem = [r for r in rows if r["family"] == "P5 memory"]
    if mem:
        out += ["", "| P5 case | cells | peak bytes/cell | solve s |", "|---|---|---|---|"]
        out += [f"| {r['case']} | {r['cells']} | {r['bytes_per_cell']:.2f} | {r['biasedmin']:.3g} |" for r in mem]
    sc = [r for r in rows if r["family"] == "scaling"]
    if sc:
        out += ["", "| scaling | free cells | cores | ms | log-log slope |", "|---|---|---|---|---|"]
        out += [f"| {r['case']} | {' / '.join(map(str, r['sizes']))} | {' / '.join(map(str, r.get('cores', [])))} | "
                f"{' / '.join(f'{t * 1e3:.3g}' for t in r['times'])} | {r['slope']:.3f} |" for r in sc]
    return "\n".join(out)


def machine() -> dict:
    import numba
    import scipy

    info = {"python": platform.python_version(), "numpy": np.__version__, "scipy": scipy.__version__,
            "numba": numba.__version__, "threads": numba.get_num_threads(), "cpus": os.cpu_count(),
            "platform": platform.platform(), "load_before": os.getloadavg()}
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                info["cpu"] = line.split(":", 1)[1].strip()
                break
        info["mem_gb"] = round(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") / 2**30, 1)
    except (OSError, ValueError):
        pass
    return info


def parser():
    """The command line of ``python -m benchmarks`` (and ``biasedmin bench``)."""
    import argparse

    ap = argparse.ArgumentParser(prog="python -m benchmarks", description=__doc__.split("\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer and smaller cases (a few minutes)")
    ap.add_argument("--repeat", type=int, default=5, help="runs per measurement (median reported)")
    ap.add_argument("--huge", action="store_true", help="also solve a 10^8-cell grid (about 1.5 GB)")
    ap.add_argument("--only", default="", help="comma list of parts: grids,graphs,ode,memory,scaling,compile")
    ap.add_argument("--budget", type=float, default=60.0, help="seconds per slow peer before it is cut short")
    ap.add_argument("--out", type=Path, default=USER_RESULTS,
                    help="folder for the results (default ./bench_results, untracked; the tracked numbers are "
                         "refreshed with --out benchmarks/results)")
    ap.add_argument("--tag", default="", help="suffix of the result file names")
    ap.add_argument("--sides", default="", help="comma list of the scaling grids' side lengths (default "
                    "512,1024,2048,4096; --quick 256-2048)")
    return ap


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    parts = set(args.only.split(",")) if args.only else {"grids", "graphs", "ode", "memory", "scaling", "compile"}
    info = machine()
    print(f"machine: {info}", flush=True)
    rows: list[dict] = []
    sc: list[dict] = []
    extra: dict[str, Any] = {}
    t0 = time.perf_counter()
    bm.solve(bm.GridMap(np.ones((4, 4), bool)), [(0, 0)])  # load the cached kernels before timing
    if "compile" in parts:
        print("compile times (fresh numba cache) ...", flush=True)
        extra["numba"] = compile_times()
        print(f"  {extra['numba']}", flush=True)
    if "grids" in parts:
        print("P1 grids ...", flush=True)
        rows += grid_cases(args.quick, args.repeat)
        save(args, info, rows, extra, parts, sc, t0)
    if "graphs" in parts:
        print("P2 sparse graphs ...", flush=True)
        rows += graph_cases(args.quick, args.repeat)
        save(args, info, rows, extra, parts, sc, t0)
    if "memory" in parts:
        print("P5 memory ...", flush=True)
        rows += memory_cases(args.quick, args.huge)
        save(args, info, rows, extra, parts, sc, t0)
    if "scaling" in parts:
        print("scaling ...", flush=True)
        sc = scaling(args.quick, args.repeat, [int(v) for v in args.sides.split(",") if v])
        rows += sc
        save(args, info, rows, extra, parts, sc, t0)
    if "ode" in parts:
        print("P3 continuous time ...", flush=True)
        rows += ode_case(args.quick, args.budget)
    save(args, info, rows, extra, parts, sc, t0, final=True)
    return 0


def save(args, info, rows, extra, parts, sc, t0, final=False) -> None:
    """Write the JSON and markdown (after every part too, so a cut-short run keeps what it measured)."""
    md = table(rows)
    info["load_after"] = os.getloadavg()
    info["wall_s"] = time.perf_counter() - t0
    if not final:
        name = ("quick" if args.quick else "full") + (f"-{args.tag}" if args.tag else "")
        args.out.mkdir(parents=True, exist_ok=True)
        payload = {"machine": info, "quick": args.quick, "rows": rows, **extra, "table": md, "partial": True}
        (args.out / f"{name}-latest.json").write_text(json.dumps(payload, indent=1, default=float))
        return
    print()
    print(md)
    if "numba" in extra:
        print("\nnumba first call, fresh cache (compile) / second process (cache load), seconds:")
        for k, v in extra["numba"]["compile_s"].items():
            print(f"  {k}: {v:.2f} / {extra['numba']['cache_load_s'][k]:.3f}")
    args.out.mkdir(parents=True, exist_ok=True)
    stamp = time.strftime("%Y%m%dT%H%M%S")
    name = ("quick" if args.quick else "full") + (f"-{args.tag}" if args.tag else "")
    payload = {"machine": info, "quick": args.quick, "rows": rows, **extra, "table": md}
    (args.out / f"{name}-{stamp}.json").write_text(json.dumps(payload, indent=1, default=float))
    (args.out / f"{name}-latest.json").write_text(json.dumps(payload, indent=1, default=float))
    (args.out / f"{name}-latest.md").write_text(md + "\n")
    if "scaling" in parts:
        plot_scaling(sc, args.out / f"scaling-{name}.png")
        print(f"\nwrote {args.out / f'scaling-{name}.png'}")
    print(f"wrote {args.out / f'{name}-latest.json'}")
