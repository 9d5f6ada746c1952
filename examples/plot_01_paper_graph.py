"""
The paper's 10-node example (Figs 1, 2a, 2b)
=============================================

Node 1 is the only destination. :func:`biasedmin.solve` gives the equilibrium (the distance of every node to
node 1) and every shortest path from node 10; :func:`biasedmin.simulate` integrates the dynamics from random
initial states, which settle on the same values as scipy's Dijkstra. Node ``i`` of the paper is node
``i - 1`` here.
"""

# %%
# The equilibrium and the shortest paths (Fig. 1)
# ------------------------------------------------
import tempfile
from pathlib import Path

import numpy as np
from scipy.sparse.csgraph import dijkstra

import biasedmin as bm
from biasedmin.viz import paper

out = Path(tempfile.mkdtemp())  # the figures are written here (and shown below each block)

g, dest = bm.datasets.paper_graph()
field = bm.solve(g, dest)
print("distances to node 1:", field.distances)
paths = [[i + 1 for i in p] for p in field.all_paths(9)]
for p in paths:
    print("shortest path from node 10:", "-".join(map(str, p)), f"(length {field.distances[9]:g})")
paper.graph_figure(out / "fig1_graph.png", [[i - 1 for i in p] for p in paths])

# %%
# The transient from random states (Fig. 2a)
# ------------------------------------------
# ``eps = 1e-6``: the states settle within a few tens of ``eps``.
eps = 1e-6
traj = bm.simulate(g, dest, eps=eps, t_end=3e-5, seed=2, n_samples=601)
paper.transient_figure(out / "fig2a_transient.png", traj.times, traj.states, eps)

# %%
# The steady state against Dijkstra (Fig. 2b)
# -------------------------------------------
ref = dijkstra(g.to_scipy(), directed=True, indices=dest, min_only=True)
print(f"largest |x(30 eps) - Dijkstra| = {np.max(np.abs(traj.final - ref)):.2e}")
paper.steady_state_figure(out / "fig2b_steady_state.png", traj.final, ref)
