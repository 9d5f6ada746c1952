"""
A MovingAI benchmark scenario
=============================

MovingAI's grid benchmarks give maps (``.map``) and scenario files (``.scen``) of start/goal problems with
their optimal lengths (8-connected, diagonal cost sqrt(2), no corner cutting: biasedmin's default rules).
Here every problem of Dragon Age's ``arena`` scenario (from ``../shared/data/movingai`` when that folder is
next to the repository) is solved with :func:`biasedmin.solve` and its length compared with the published
optimum. Without the shared data, the small map shipped with biasedmin
(:func:`biasedmin.datasets.sample_map_path`) is used with random problems, checked against scipy's Dijkstra.
"""

# %%
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from scipy.sparse.csgraph import dijkstra

import biasedmin as bm
from biasedmin.viz import maps

out = Path(tempfile.mkdtemp())
# ../shared/data beside a source checkout (src/biasedmin/__init__.py -> three folders up), as the tests find it
movingai = Path(bm.__file__).resolve().parents[3] / "shared" / "data" / "movingai"

if (movingai / "arena.map.scen").exists():
    grid = bm.GridMap.from_movingai(movingai / "arena.map")
    problems = [(p.start, p.goal, p.optimal) for p in bm.io.read_scen(movingai / "arena.map.scen")]
    source = "the published optimum"
else:
    # no shared data: the small map shipped with biasedmin, random problems, scipy's Dijkstra as reference
    grid = bm.GridMap.from_movingai(bm.datasets.sample_map_path("arena"))
    rng = np.random.default_rng(0)
    cells = grid.cells
    g = grid.graph()  # node k is the k-th free cell in row-major order
    problems = []
    for a, b in rng.choice(len(cells), size=(60, 2)):
        ref = dijkstra(g.to_scipy(), indices=b)[a]
        if np.isfinite(ref):
            problems.append((tuple(int(v) for v in cells[a]), tuple(int(v) for v in cells[b]), float(ref)))
    source = "scipy's Dijkstra"
print(f"{len(problems)} problems on a {grid.shape[0]} x {grid.shape[1]} map")

# %%
# One solve per goal; the length is the field's value at the start
lengths = np.array([bm.solve(grid, [goal]).distance(start) for start, goal, _ in problems])
optimal = np.array([opt for _, _, opt in problems])
print(f"largest |BMC - {source}| = {np.max(np.abs(lengths - optimal)):.2e} over {len(problems)} problems")

fig, ax = plt.subplots(figsize=(5, 3.2))
ax.plot(optimal, lengths, "o", ms=3)
ax.plot([0, optimal.max()], [0, optimal.max()], "k-", lw=0.6)
ax.set_xlabel(f"{source} (cells)")
ax.set_ylabel("bm.solve (cells)")
ax.set_title(f"arena: {len(problems)} problems")
fig.tight_layout()

# %%
# The longest problem's path
start, goal, _ = problems[int(np.argmax(optimal))]
field = bm.solve(grid, [goal])
maps.path_figure(grid, field, field.path(start), [goal], out / "movingai_path.png")
