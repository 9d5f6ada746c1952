"""``biasedmin demo``: reproduce the paper's figures from built-in data.

Each part is a function ``part(out, console) -> list[Path]``; :data:`PARTS` lists them in order.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np


def paper_graph_part(out: Path, console: Any) -> list[Path]:
    """Fig 1, Fig 2a and Fig 2b on the 10-node example, and both shortest paths from node 10."""
    from scipy.sparse.csgraph import dijkstra

    from . import datasets, simulate, solve
    from .viz import paper

    g, dest = datasets.paper_graph()
    field = solve(g, dest)
    paths = [[i + 1 for i in p] for p in field.all_paths(9)]
    for p in paths:
        console.print(f"shortest path from node 10: {'-'.join(map(str, p))} (length {field.distances[9]:g})")
    eps = 1e-6
    traj = simulate(g, dest, eps=eps, t_end=3e-5, seed=2, n_samples=601)
    ref = dijkstra(g.to_scipy(), directed=True, indices=dest, min_only=True)
    err = float(np.max(np.abs(traj.final - ref)))
    console.print(f"largest |steady state - scipy Dijkstra| at t = 30 eps: {err:.3e}")
    files = [
        paper.graph_figure(out / "fig1_graph.png", [[i - 1 for i in p] for p in paths]),
        paper.transient_figure(out / "fig2a_transient.png", traj.times, traj.states, eps),
        paper.steady_state_figure(out / "fig2b_steady_state.png", traj.final, ref),
    ]
    return files


def paper_maze_part(out: Path, console: Any) -> list[Path]:
    """Figs 3-5 on the built-in 254x254 maze, plus the BMC wave as GIF and MP4."""
    import time

    from . import datasets
    from .maze import simulate_maze, solve_maze
    from .viz import maps

    grid, start, goals = datasets.paper_maze()
    console.print(f"maze {grid.shape[0]}x{grid.shape[1]}: {grid.n_free:,} free cells, {len(goals)} destinations")
    t0 = time.perf_counter()
    sol = solve_maze(grid, start, goals)
    console.print(f"shortest path from {start} to destination {sol.destination}: length {sol.length:.4f}, "
                  f"{len(sol.path)} cells ({time.perf_counter() - t0:.2f} s)")
    t0 = time.perf_counter()
    traj, snap, frames = simulate_maze(grid, goals, eps=1e-4, t_end=0.05, snapshots=6, frames=101, seed=0)
    fin = np.isfinite(sol.field.distances)
    err = float(np.max(np.abs(traj.final[fin] - sol.field.distances[fin])))
    console.print(f"simulated eps=1e-4 to t=0.05 s from random states ({time.perf_counter() - t0:.1f} s); "
                  f"max |x(0.05) - distance| = {err:.3g}")
    vmax = float(np.nanmax(np.where(np.isfinite(traj.states[snap]), traj.states[snap], np.nan)))
    return [
        maps.map_figure(grid, start, goals, out / "fig3_maze.png"),
        maps.snapshots_figure(grid, traj.times[snap], traj.states[snap], out / "fig4_snapshots.png", vmax=vmax,
                              goals=goals, start=start),
        maps.path_figure(grid, sol.field, sol.path, goals, out / "fig5_path.png"),
        maps.wave_video(grid, traj.states[frames], out / "maze_wave.gif", fps=12, vmax=vmax, times=traj.times[frames],
                        goals=goals, start=start),
        maps.wave_video(grid, traj.states[frames], out / "maze_wave.mp4", fps=12, vmax=vmax, times=traj.times[frames],
                        goals=goals, start=start),
    ]


def coverage_part(out: Path, console: Any) -> list[Path]:
    """Fig 6: complete coverage of a built-in room map (paper policy and the default), with a GIF."""
    from . import cover, datasets
    from .viz.coverage import coverage_figure, coverage_video

    grid = datasets.floor_plan(40, 60, seed=4, min_room=12, door=4)
    start = tuple(int(v) for v in np.argwhere(grid.free)[0])
    files = []
    for policy in ("paper", "smooth"):
        plan = cover(grid, start, policy=policy)
        m = plan.metrics
        console.print(f"{policy:>6}: coverage {100 * m['coverage_ratio']:.1f} % of {m['n_reachable']} cells, "
                      f"{m['moves']} moves (lower bound {m['moves_lower_bound']}), overlap {100 * m['overlap']:.1f} %, "
                      f"{m['turns']} turns, est. {m['time_s']:.0f} s, computed in {m['compute_time_s']:.3f} s")
        files.append(coverage_figure(plan, out / f"fig6_coverage_{policy}.png",
                                     title=f"Complete coverage by BMC on a room map (policy {policy!r})"))
    files.append(coverage_video(plan, out / "coverage.gif", frames=80))
    return files


PARTS: list[tuple[str, Callable[[Path, Any], list[Path]]]] = [
    ("10-node example (Figs 1-2)", paper_graph_part),
    ("paper maze (Figs 3-5, wave video)", paper_maze_part),
    ("complete coverage (Fig 6)", coverage_part),
]


def run(out: Path, console: Any) -> list[Path]:
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    from . import _progress
    from ._warmup import _locked_saves, compile_in_background
    from .coverage import _kernels as _coverage_kernels

    # a cold cache: the coverage kernels compile on the second core while the first two parts run (and compile
    # theirs: both processes' cache saves take turns under one lock)
    with _locked_saves() as lock:
        ahead = compile_in_background("cover: paper and smooth", _coverage_kernels.plan, lock)
        for title, part in PARTS:
            if part is coverage_part and ahead is not None:
                with _progress.task("waiting for the coverage kernels to compile (first run only)"):
                    ahead.wait()
            console.rule(title)
            with _progress.task(title):
                written += part(out, console)
    return written
