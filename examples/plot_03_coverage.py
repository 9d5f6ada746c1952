"""
Complete coverage of a floor plan (Fig. 6)
==========================================

A cleaning robot must pass over every reachable cell. :func:`biasedmin.cover` follows BMC distance fields
from cell to cell: ``policy="paper"`` is the paper's procedure (go to the nearest uncovered cell), the default
policy plans smoother sweeps with fewer turns. The metrics say how much of the map was covered, how many
moves and turns it took and how much was covered twice.
"""

# %%
import tempfile
from pathlib import Path

import numpy as np

import biasedmin as bm
from biasedmin.viz.coverage import coverage_figure

out = Path(tempfile.mkdtemp())

grid = bm.datasets.floor_plan(40, 60, seed=4, min_room=12, door=4)
start = tuple(int(v) for v in np.argwhere(grid.free)[0])

# %%
# The paper's procedure
# ---------------------
plan = bm.cover(grid, start, policy="paper")
m = plan.metrics
print(f"coverage {100 * m['coverage_ratio']:.1f} % of {m['n_reachable']} cells, {m['moves']} moves, "
      f"overlap {100 * m['overlap']:.1f} %, {m['turns']} turns")
coverage_figure(plan, out / "fig6_coverage_paper.png", title="Coverage by BMC, the paper's procedure")

# %%
# The default policy
# ------------------
plan = bm.cover(grid, start)
m = plan.metrics
print(f"coverage {100 * m['coverage_ratio']:.1f} % of {m['n_reachable']} cells, {m['moves']} moves, "
      f"overlap {100 * m['overlap']:.1f} %, {m['turns']} turns")
coverage_figure(plan, out / "fig6_coverage_default.png", title="Coverage by BMC, the default policy")
