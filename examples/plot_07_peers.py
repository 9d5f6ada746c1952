"""
Coming from scipy, networkx or scikit-image
===========================================

The calls of :doc:`/peers`, executed: each biasedmin answer is compared with the peer library's on the same
input. (For the peers' own signatures see ``biasedmin.csgraph``, the networkx backend and ``biasedmin.mcp``.)
"""

# %%
# scipy.sparse.csgraph.dijkstra
# -----------------------------
import networkx as nx
import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra

import biasedmin as bm

rng = np.random.default_rng(0)
n = 300
A = sp.random_array((n, n), density=0.02, random_state=rng, format="csr")
A.data = 1.0 + 9.0 * A.data  # weights in [1, 10): BMC needs w_ij > 0
A.setdiag(0)
A.eliminate_zeros()
sym = (A + A.T).tocsr()
dest = [0, 7]

ours = bm.solve(bm.Graph.from_scipy(sym), dest).distances
ref = dijkstra(sym, directed=False, indices=dest, min_only=True)
print("undirected, nearest of", dest, ":", np.allclose(ours, ref, rtol=1e-12, atol=0),
      f"({np.isinf(ref).sum()} unreachable in both: {np.array_equal(np.isinf(ours), np.isinf(ref))})")

# directed: bm.solve gives the distance *to* the destinations; scipy's indices give distances *from* them
ours = bm.solve(bm.Graph.from_scipy(A.T, directed=True), dest).distances
ref = dijkstra(A, directed=True, indices=dest, min_only=True)
print("directed, from", dest, ":", np.allclose(ours, ref, rtol=1e-12, atol=0))

# %%
# networkx
# --------
G = nx.les_miserables_graph()  # string labels, integer "weight"s
g = bm.Graph.from_networkx(G, weight="weight")
field = bm.solve(g, "Valjean")
ref = nx.single_source_dijkstra_path_length(G, "Valjean", weight="weight")
print("distances equal:", all(field.distance(v) == d for v, d in ref.items()))
path = field.path("Cosette")
nx_paths = list(nx.all_shortest_paths(G, "Cosette", "Valjean", weight="weight"))
print("path", path, "is one of networkx's", len(nx_paths), "shortest paths:", path in nx_paths)

# %%
# scikit-image (skimage.graph.MCP_Geometric)
# ------------------------------------------
# Uniform costs with obstacles at ``inf``: MCP lets diagonal steps pass between two obstacles, which is
# ``corner_cutting=True``. (Skipped when scikit-image is not installed.)
grid = bm.GridMap.from_movingai(bm.datasets.sample_map_path("arena"))
goal = (35, 44)
try:
    from skimage.graph import MCP_Geometric
except ImportError:
    print("scikit-image not installed: comparison skipped")
else:
    costs = np.where(grid.free, 1.0, np.inf)
    cum, _ = MCP_Geometric(costs, fully_connected=True).find_costs([goal])
    cut = bm.solve(bm.GridMap(grid.free, connectivity=8, corner_cutting=True), [goal]).distances
    reach = np.isfinite(cut)
    print("MCP_Geometric == GridMap(corner_cutting=True):", np.allclose(cum[reach], cut[reach], rtol=1e-12),
          "| reachable sets equal:", np.array_equal(np.isfinite(cum), reach))
    strict = bm.solve(grid, [goal]).distances
    print(f"the default rule (no corner cutting) is longer by up to {np.max(strict[reach] - cut[reach]):.3f}")

    # where the two corner rules disagree: the extra length of the no-corner-cutting path, cell by cell
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(4.8, 4.0))
    extra = np.where(reach, strict - cut, np.nan)
    im = ax.imshow(extra, cmap="magma")
    ax.plot(goal[1], goal[0], "c*", ms=10)
    ax.set_title("extra length without corner cutting (cells)", fontsize=9)
    ax.set_axis_off()
    fig.colorbar(im, ax=ax, shrink=0.8)
