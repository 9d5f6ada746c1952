"""Figures of the paper's 10-node example (Fig 1, Fig 2a, Fig 2b)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .._output import IMAGE_SUFFIXES, atomic_output  # noqa: E402
from ..datasets import PAPER_GRAPH_EDGES, PAPER_GRAPH_POSITIONS  # noqa: E402


def _save(fig: plt.Figure, path: Path) -> None:
    try:
        with atomic_output(path, suffixes=IMAGE_SUFFIXES, what="image") as tmp:  # never a half-written figure
            fig.savefig(tmp)
    finally:
        plt.close(fig)


def graph_figure(path: Path, highlight: list[list[int]] | None = None) -> Path:
    """Fig 1: the 10-node graph with weights; destination in red, the shortest paths from node 10 bold."""
    pos = PAPER_GRAPH_POSITIONS
    fig, ax = plt.subplots(figsize=(6.4, 4.2), dpi=150)
    on_path = set()
    for p in highlight or []:
        for a, b in zip(p[:-1], p[1:], strict=True):
            on_path.add(frozenset((a, b)))
    for a, b, w in PAPER_GRAPH_EDGES:
        hot = frozenset((a - 1, b - 1)) in on_path
        (x0, y0), (x1, y1) = pos[a - 1], pos[b - 1]
        ax.plot([x0, x1], [y0, y1], color="tab:orange" if hot else "0.6", lw=3 if hot else 1.2, zorder=1)
        ax.text((x0 + x1) / 2, (y0 + y1) / 2, f"{w:g}", fontsize=8, ha="center", va="center",
                bbox=dict(boxstyle="round,pad=0.15", fc="white", ec="none"), zorder=2)
    for i, (x, y) in enumerate(pos):
        ax.scatter([x], [y], s=420, color="tab:red" if i == 0 else "tab:blue", zorder=3, edgecolor="k")
        ax.text(x, y, str(i + 1), color="white", ha="center", va="center", fontsize=10, weight="bold", zorder=4)
    ax.set_title("Fig. 1 - 10-node graph (node 1 = destination); shortest paths from node 10 in orange")
    ax.title.set_fontsize(9)
    ax.set_axis_off()
    ax.set_aspect("equal")
    fig.tight_layout()
    _save(fig, path)
    return path


def transient_figure(path: Path, times: np.ndarray, states: np.ndarray, eps: float) -> Path:
    """Fig 2a: x_i(t) of every node from random initial states."""
    fig, ax = plt.subplots(figsize=(6.4, 4.0), dpi=150)
    cmap = plt.get_cmap("tab10")
    for i in range(states.shape[1]):
        ax.plot(times * 1e6, states[:, i], color=cmap(i % 10), lw=1.6, label=f"$x_{{{i + 1}}}$")
    ax.set_xlabel(r"$t$ [$\mu$s]")
    ax.set_ylabel("state $x_i(t)$ [edge-weight units]")
    ax.set_title(f"Fig. 2a - BMC transient, $\\varepsilon$ = {eps:g} s, random initial states")
    ax.legend(ncol=5, fontsize=8, loc="lower right")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    _save(fig, path)
    return path


def steady_state_figure(path: Path, final: np.ndarray, dijkstra: np.ndarray) -> Path:
    """Fig 2b: the steady state of BMC against Dijkstra's distances, node by node."""
    fig, ax = plt.subplots(figsize=(6.4, 3.6), dpi=150)
    nodes = np.arange(1, final.size + 1)
    ax.bar(nodes - 0.2, final, width=0.4, label="BMC steady state $x_i(\\infty)$", color="tab:blue")
    ax.bar(nodes + 0.2, dijkstra, width=0.4, label="Dijkstra (scipy)", color="tab:gray")
    ax.set_xticks(nodes)
    ax.set_xlabel("node")
    ax.set_ylabel("distance to node 1 [edge-weight units]")
    err = float(np.max(np.abs(final - dijkstra)))
    ax.set_title(f"Fig. 2b - steady state vs Dijkstra ($\\mathrm{{max}}_i\\,|x_i - d_i|$ = {err:.1e})")
    ax.legend(fontsize=8, loc="upper left")
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    _save(fig, path)
    return path
