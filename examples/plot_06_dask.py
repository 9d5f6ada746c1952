"""
Scale-out on a Dask cluster
===========================

``backend="dask"`` cuts a grid into tiles, relaxes each tile on a worker with the same kernel the default
engine uses, and exchanges only the tiles' boundary strips between global rounds until no boundary value
changes. The answer is the numba engine's equilibrium bit for bit. Here the cluster is a small
``LocalCluster`` of two worker processes on this machine; on a real cluster pass its ``Client`` (or the
scheduler's address) instead. See :doc:`/dask` for maps larger than memory and fault tolerance.

Run as a script, this code belongs under ``if __name__ == "__main__":``: the worker processes are spawned and
import the main module again.
"""

# %%
import logging
import time

import matplotlib.pyplot as plt
import numpy as np
from distributed import Client, LocalCluster

import biasedmin as bm

cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                       silence_logs=logging.ERROR)
client = Client(cluster)

grid = bm.datasets.floor_plan(200, 300, seed=3)
goal = tuple(int(v) for v in np.argwhere(grid.free)[0])
tile = 100
t0 = time.perf_counter()
field = bm.solve(grid, [goal], backend="dask", backend_options={"client": client, "chunks": tile})  # 2 x 3 tiles
seconds = time.perf_counter() - t0  # includes the workers' first load of the compiled kernels
dist = field.gather()
exact = bm.solve(grid, [goal]).distances
print(f"{field.info['parts']} tiles, {field.rounds} rounds, {seconds:.1f} s on 2 workers")
print("bit for bit equal to the numba engine:", np.array_equal(dist, exact))

# %%
# What each round did: only the tiles whose halo changed ran again; the boundary values that changed rise as
# the front reaches more tiles, and the rounds stop at the first one where none changed.
info = field.info
fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(9, 3.4))
ax0.imshow(np.where(np.isfinite(dist), dist, np.nan), cmap="viridis")
for b in range(tile, grid.shape[0], tile):
    ax0.axhline(b - 0.5, color="w", lw=0.8)
for b in range(tile, grid.shape[1], tile):
    ax0.axvline(b - 0.5, color="w", lw=0.8)
ax0.plot(goal[1], goal[0], "r*", ms=10)
ax0.set_title(f"distance to {goal} (red star); tile borders in white", fontsize=9)
ax0.set_axis_off()
rounds = np.arange(1, field.rounds + 1)
ax1.bar(rounds, info["active_parts_per_round"], color="tab:blue", label="tiles run")
ax1.plot(rounds, info["boundary_changed_per_round"], "o-", color="tab:orange", label="boundary values changed")
ax1.set_yscale("log")
ax1.set_xlabel("global round")
ax1.legend(fontsize=8)
fig.tight_layout()

# %%
far = tuple(int(v) for v in np.unravel_index(np.argmax(np.where(np.isfinite(dist), dist, -1)), dist.shape))
path = field.path(far)  # traced on the workers, tile by tile
print(f"farthest cell {far}: a path of {len(path)} cells, length {field.distance(far):.3f}, ends at {path[-1]}")
field.close()
client.close()
cluster.close()
