"""Figures of graphs (not grids): a layout computed with numpy/scipy, the distance field and a shortest path.

The layout is stress majorization (SMACOF, as Graphviz's ``neato``) on hop distances, started from
classical MDS: deterministic, no networkx needed. Drawing is refused up front for graphs above
:data:`MAX_DRAW_NODES` nodes or :data:`MAX_DRAW_EDGES` edges, where a node-link figure is unreadable and the
all-pairs layout would cost O(n^2) memory.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

__all__ = ["MAX_DRAW_NODES", "MAX_DRAW_EDGES", "check_drawable", "graph_layout", "graph_path_figure"]

#: Largest graphs :func:`graph_path_figure` draws (nodes, stored edges).
MAX_DRAW_NODES = 1000
MAX_DRAW_EDGES = 20_000
_LABEL_NODES = 60  # node ids are written on the nodes up to this size


def check_drawable(graph: Any) -> None:
    """Raise :class:`~biasedmin.OutputError` (before any work) when ``graph`` is too large to draw."""
    from ..errors import OutputError

    n, m = graph.n_nodes, graph.n_edges
    if n > MAX_DRAW_NODES or m > MAX_DRAW_EDGES:
        raise OutputError(f"--image draws graphs of at most {MAX_DRAW_NODES} nodes and {MAX_DRAW_EDGES:,} edges "
                          f"(a larger node-link drawing is unreadable and its layout needs n^2 memory); this graph "
                          f"has {n:,} nodes and {m:,} edges: leave out --image (use --json for the path)")


def _hop_distances(graph: Any) -> np.ndarray:
    """All-pairs hop distances of the undirected skeleton; pairs in different components get max + 1."""
    import scipy.sparse as sp
    from scipy.sparse.csgraph import shortest_path

    n = graph.n_nodes
    a = sp.csr_array((np.ones(len(graph.indices)), graph.indices, graph.indptr), shape=(n, n))
    d = shortest_path(a, directed=False, unweighted=True)
    fin = np.isfinite(d)
    d[~fin] = (d[fin].max() if fin.any() else 0.0) + 1.0
    return d


def graph_layout(graph: Any, iterations: int = 300) -> np.ndarray:
    """(n, 2) node positions: stress majorization on hop distances from a classical-MDS start."""
    n = graph.n_nodes
    if n == 1:
        return np.zeros((1, 2))
    d = _hop_distances(graph)
    # classical MDS: the two leading eigenvectors of the double-centred squared distances
    j = np.eye(n) - 1.0 / n
    b = -0.5 * j @ (d ** 2) @ j
    vals, vecs = np.linalg.eigh(b)
    x = vecs[:, -2:] * np.sqrt(np.maximum(vals[-2:], 1e-12))
    # SMACOF with weights d^-2 (Kamada-Kawai's stress): X <- L_w^+ B(X) X
    with np.errstate(divide="ignore"):
        w = np.where(d > 0, d ** -2.0, 0.0)
    lw = np.diag(w.sum(1)) - w
    lw_pinv = np.linalg.pinv(lw)
    prev = np.inf
    for _ in range(iterations):
        dist = np.sqrt(((x[:, None, :] - x[None, :, :]) ** 2).sum(-1))
        with np.errstate(divide="ignore", invalid="ignore"):
            bx = np.where(dist > 0, -w * d / dist, 0.0)
        np.fill_diagonal(bx, 0.0)
        np.fill_diagonal(bx, -bx.sum(1))
        x = lw_pinv @ (bx @ x)
        stress = float((w * (dist - d) ** 2).sum())
        if prev - stress < 1e-6 * prev:
            break
        prev = stress
    x = x - x.mean(0)
    _, _, vt = np.linalg.svd(x, full_matrices=False)  # principal axes: the long side horizontal
    return x @ vt.T


def graph_path_figure(graph: Any, field: Any, path: Sequence[int], goals: Sequence[int], out: str | Path,
                      unit: str = "weight units", title: str | None = None) -> Path:
    """Draw ``graph`` with nodes coloured by distance, the shortest ``path`` highlighted and its ends marked.

    Written atomically (see :func:`biasedmin._output.atomic_output`); raises :class:`~biasedmin.OutputError`
    for a graph above :data:`MAX_DRAW_NODES` nodes or :data:`MAX_DRAW_EDGES` edges.
    """
    from matplotlib.collections import LineCollection

    from .maps import _save

    check_drawable(graph)
    out = Path(out)
    pos = graph_layout(graph)
    n = graph.n_nodes
    src = np.repeat(np.arange(n), np.diff(graph.indptr))
    dst = np.asarray(graph.indices, dtype=np.int64)
    keep = (src < dst) if not graph.directed else np.ones(len(src), bool)
    d = np.asarray(field.distances, dtype=float).reshape(-1)
    fin = np.isfinite(d)
    big = n <= _LABEL_NODES
    size = 260 if big else max(12.0, 4000.0 / n)

    fig, ax = plt.subplots(figsize=(7, 6.4), dpi=130)
    segs = np.stack([pos[src[keep]], pos[dst[keep]]], 1)
    ax.add_collection(LineCollection(segs, colors="0.6", linewidths=0.9, zorder=1))
    if graph.directed and keep.sum() <= 400:
        for a, b in segs:  # arrow heads two thirds along each edge
            m = a + (b - a) * 0.66
            ax.annotate("", xy=m, xytext=a + (b - a) * 0.6, zorder=1,
                        arrowprops={"arrowstyle": "-|>", "color": "0.45", "lw": 0.8})
    p = np.asarray(path, dtype=np.int64)
    if p.size > 1:
        ax.plot(pos[p, 0], pos[p, 1], color="tab:red", lw=3.2, zorder=2, solid_capstyle="round",
                label="shortest path")
    if (~fin).any():
        ax.scatter(pos[~fin, 0], pos[~fin, 1], s=size, c="0.85", edgecolors="0.5", zorder=3,
                   label="no destination reachable")
    sc = ax.scatter(pos[fin, 0], pos[fin, 1], s=size, c=d[fin], cmap="viridis", vmin=0.0,
                    vmax=max(float(d[fin].max()) if fin.any() else 1.0, 1e-12), edgecolors="black",
                    linewidths=0.6, zorder=3)
    g = np.asarray(list(goals), dtype=np.int64)
    ax.scatter(pos[g, 0], pos[g, 1], s=size * 2.6, marker="*", c="tab:orange", edgecolors="black",
               linewidths=1.0, zorder=5, label="destinations")
    if p.size:
        ax.scatter([pos[p[0], 0]], [pos[p[0], 1]], s=size * 1.6, marker="s", facecolors="none",
                   edgecolors="tab:red", linewidths=2.4, zorder=6, label="start")
    if big:
        labels = getattr(graph, "labels", None)
        for i in range(n):
            name = labels[i] if labels is not None else i
            ax.text(pos[i, 0], pos[i, 1], str(name), ha="center", va="center", fontsize=7, zorder=7,
                    color="white" if fin[i] and d[i] < 0.6 * (d[fin].max() or 1) else "black")
    fig.colorbar(sc, ax=ax, shrink=0.8, label=f"distance to the nearest destination ({unit})")
    ax.set_aspect("equal")
    span = max(float(np.ptp(pos[:, 0])), float(np.ptp(pos[:, 1])), 1.0)
    for lim, c in ((ax.set_xlim, pos[:, 0]), (ax.set_ylim, pos[:, 1])):  # room for markers, also on a line
        half = max(float(np.ptp(c)) / 2 + 0.12 * span, 0.3 * span)
        lim(float(c.min() + c.max()) / 2 - half, float(c.min() + c.max()) / 2 + half)
    ax.set_axis_off()
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, 0.0), ncol=4, fontsize=8, frameon=False)
    if title is None:
        length = float(d[p[0]]) if p.size else float("nan")
        title = (f"shortest path {p[0] if p.size else ''} -> {p[-1] if p.size else ''}: length {length:.4g} {unit}, "
                 f"{len(p)} nodes\n(graph of {n} nodes, {int(keep.sum())} edges)")
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    return _save(fig, out)
