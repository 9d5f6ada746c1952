"""One tree's side of ``python -m benchmarks.compare``: times biasedmin's public calls on fixed inputs.

Prints one JSON line per case: {"case", "part", "t" (median seconds), "hash" (of the answer)}. The inputs
come from ``benchmarks/_maps.py`` of the checkout that runs the comparison; ``biasedmin`` is whichever tree
is first on PYTHONPATH. ``--warm-only`` runs every case once untimed (compiles and caches the kernels).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import time
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np

import biasedmin as bm
from benchmarks import _maps


def _hash(a: Any) -> str:
    return hashlib.sha1(np.ascontiguousarray(np.asarray(a, dtype=float)).tobytes()).hexdigest()[:12]


def _leader(grid: bm.GridMap, seed: int = 0) -> tuple[int, int]:
    cells = np.argwhere(grid.free)
    return tuple(int(v) for v in cells[np.random.default_rng(seed).integers(len(cells))])


def _grids(full: bool) -> Iterator[tuple[str, Callable[[], Any]]]:
    sides = [1024, 4096] if full else [1024]
    maps = list(_maps.movingai_maps())
    for side in sides:
        maps += [(f"maze{side}", bm.GridMap(_maps.perfect_maze((side - 1) // 2, seed=1))),
                 (f"open{side}", bm.GridMap(_maps.open_grid(side))),
                 (f"random{side}-20", bm.GridMap(_maps.random_grid(side, 0.2, seed=2))),
                 (f"open{side}-4conn", bm.GridMap(_maps.open_grid(side), connectivity=4))]
    for name, grid in maps:
        dest = _leader(grid)
        yield name, (lambda g=grid, d=dest: bm.solve(g, [d]).distances)


def _graphs(full: bool) -> Iterator[tuple[str, Callable[[], Any]]]:
    for n in [100_000, 1_000_000] if full else [100_000]:
        graphs = ((f"rgg{n:.0e}", _maps.random_geometric(n, seed=3)), (f"road{n:.0e}", _maps.road_like(n, seed=4)))
        for name, g in graphs:
            yield name.replace("+0", ""), (lambda g=g: bm.solve(g, 0).distances)


def _ode(full: bool) -> Iterator[tuple[str, Callable[[], Any]]]:
    grid, _start, goals = bm.datasets.paper_maze()
    t_end = 0.05 if full else 0.005
    yield f"paper maze simulate t_end={t_end}", (
        lambda: bm.simulate(grid, list(goals), eps=1e-4, t_end=t_end, seed=0).final)
    g, dest = bm.datasets.paper_graph()
    yield "paper graph simulate t_end=0.05", (lambda: bm.simulate(g, dest, eps=1e-4, t_end=0.05, seed=0).final)
    arena = bm.datasets.small_arena()
    yield "arena solve continuous", (lambda: bm.solve(arena, [_leader(arena)], method="continuous").distances)


def _rounds(full: bool) -> Iterator[tuple[str, Callable[[], Any]]]:
    arena = bm.datasets.small_arena()
    d = [_leader(arena)]
    for method in ("synchronous", "asynchronous"):
        yield f"arena solve {method}", (lambda m=method: bm.solve(arena, d, method=m).distances)
    g = _maps.road_like(20_000, seed=4)
    yield "road2e4 solve synchronous", (lambda: bm.solve(g, 0, method="synchronous").distances)


def _coverage(full: bool) -> Iterator[tuple[str, Callable[[], Any]]]:
    arena = bm.datasets.small_arena()
    start = _leader(arena)
    yield "arena cover", (lambda: np.asarray(bm.cover(arena, start).path))
    room = bm.datasets.room_grid(6, 8, seed=0)
    yield "room grid 6x8 cover", (lambda: np.asarray(bm.cover(room, _leader(room)).path))


PARTS = {"grids": _grids, "graphs": _graphs, "ode": _ode, "rounds": _rounds, "coverage": _coverage}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--only", default=",".join(PARTS))
    ap.add_argument("--full", action="store_true")
    ap.add_argument("--warm-only", action="store_true")
    args = ap.parse_args()
    for part in args.only.split(","):
        for case, fn in PARTS[part](args.full):
            out = fn()
            if args.warm_only:
                continue
            times = []
            for _ in range(args.repeat):
                t = time.perf_counter()
                out = fn()
                times.append(time.perf_counter() - t)
            print(json.dumps({"case": case, "part": part, "t": float(np.median(times)), "hash": _hash(out)}),
                  flush=True)


if __name__ == "__main__":
    main()
