"""
A maze of the paper's scale (Figs 3, 4, 5)
==========================================

:func:`biasedmin.datasets.paper_maze` is a 254 x 254 maze with the paper's 43,826 free cells, one start and
four destinations. The exact equilibrium comes from :func:`biasedmin.solve` (event-triggered BMC); the
dynamics from random states, sampled at six instants, from :func:`biasedmin.simulate` (classical RK4 with
``dt = eps / 2``, as the ``biasedmin demo`` command uses). The BMC wave spreads out from the destinations
and the states settle to the distance field; the parents then trace the shortest path.
"""

# %%
# The maze (Fig. 3)
# -----------------
import tempfile
import time
from pathlib import Path

import numpy as np

import biasedmin as bm
from biasedmin.viz import maps

out = Path(tempfile.mkdtemp())

grid, start, goals = bm.datasets.paper_maze()
print(f"{grid.shape[0]} x {grid.shape[1]} maze, {grid.n_free:,} free cells, start {start}, goals {goals}")
maps.map_figure(grid, start, goals, out / "fig3_maze.png")

# %%
# The dynamics from random states (Fig. 4)
# ----------------------------------------
# One run sampled every 2 ms: every fifth sample is a panel of Fig. 4, all of them are the animation's frames.
eps, t_end = 1e-4, 0.05
times = np.linspace(0.0, t_end, 26)
t0 = time.perf_counter()
traj = bm.simulate(grid, goals, eps=eps, t_end=t_end, sample_times=times, x0="random", seed=0,
                   integrator="rk4", dt=eps / 2)
print(f"simulated to t = {t_end} s in {time.perf_counter() - t0:.1f} s")
snap = slice(None, None, 5)
finite = np.isfinite(traj.states)
vmax = float(traj.states[finite].max())
maps.snapshots_figure(grid, traj.times[snap], traj.states[snap], out / "fig4_snapshots.png", vmax=vmax,
                      goals=goals, start=start)

# %%
# The equilibrium and the shortest path (Fig. 5)
# ----------------------------------------------
field = bm.solve(grid, goals)
path = field.path(start)
reach = np.isfinite(field.distances)
print(f"length {field.distance(start):.4f} over {len(path)} cells to destination {path[-1]}; "
      f"max |x({t_end}) - distance| = {np.max(np.abs(traj.final[reach] - field.distances[reach])):.3g}")
maps.path_figure(grid, field, path, goals, out / "fig5_path.png")

# %%
# The wave as an animation
# ------------------------
# The 26 samples of the same run (``bm.viz.maps.wave_video`` writes MP4 too, by the file's suffix).
maps.wave_video(grid, traj.states, out / "maze_wave.gif", fps=5, vmax=vmax, times=traj.times, goals=goals,
                start=start)
