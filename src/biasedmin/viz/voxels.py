"""Figures of 3-D voxel maps: a path among the obstacles (matplotlib's 3-D axes) and a slice of the field.

Cells are ``(layer, row, col)`` and are drawn at their world points (:meth:`~biasedmin.GridMap.cell_to_world`:
x along the columns, y up the rows, z up the layers), lengths in metres for a map with a resolution, cells
otherwise.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

from ._frames import length_unit  # noqa: E402
from .maps import _save  # noqa: E402

__all__ = ["path_figure_3d", "slice_figure"]

_AXES = ("layer", "row", "col")


def _check_3d(grid: Any) -> None:
    from ..errors import ParameterError

    if getattr(grid, "ndim", 2) != 3:
        raise ParameterError(f"a voxel figure needs a 3-D grid, got shape {grid.shape}")


def path_figure_3d(grid: Any, paths: Sequence[Sequence[Any]], out: str | Path, goals: Sequence[Any] = (),
                   title: str | None = None, max_obstacles: int = 6000, seed: int = 0) -> Path:
    """A 3-D figure of paths through a voxel map: the obstacles as grey points (a random sample of at most
    ``max_obstacles``, those next to free cells first), each path as a line from its start (square) to its
    end (circle), the ``goals`` as orange circles.

    Examples
    --------
    >>> import numpy as np, os, tempfile, biasedmin as bm
    >>> from biasedmin.viz.voxels import path_figure_3d
    >>> free = np.ones((4, 5, 6), bool); free[1:3, 1:4, 2] = False
    >>> grid = bm.GridMap(free, connectivity=26)
    >>> path = bm.solve(grid, [(3, 4, 5)]).path((0, 0, 0))
    >>> path_figure_3d(grid, [path], os.path.join(tempfile.mkdtemp(), "p.png")).suffix
    '.png'
    """
    _check_3d(grid)
    fig = plt.figure(figsize=(7, 6.2), dpi=130)
    ax = fig.add_subplot(projection="3d")
    blocked = np.argwhere(~grid.free)
    if blocked.size:
        # obstacles that touch free space first: they shape the paths; the inside of a solid block does not
        from scipy.ndimage import binary_dilation

        edge = (~grid.free) & binary_dilation(grid.free)
        first = np.argwhere(edge)
        pick = first if len(first) else blocked
        if len(pick) > max_obstacles:
            pick = pick[np.random.default_rng(seed).choice(len(pick), max_obstacles, replace=False)]
        w = grid.cell_to_world(pick)
        # shaded by height, so that floors and slabs read as layers
        ax.scatter(w[:, 0], w[:, 1], w[:, 2], s=6, c=w[:, 2], cmap="copper", alpha=0.3, depthshade=False,
                   linewidths=0, label=f"obstacles ({len(pick):,} of {len(blocked):,} shown)")
    colours = plt.get_cmap("tab10")
    for k, path in enumerate(paths):
        p = grid.cell_to_world(np.asarray(path, dtype=np.int64).reshape(-1, 3))
        c = colours(k % 10 if k % 10 != 1 else 3)
        ax.plot(p[:, 0], p[:, 1], p[:, 2], "-", color=c, lw=2.4, label=f"path {k + 1} ({len(p) - 1} moves)"
                if len(paths) > 1 else f"path ({len(p) - 1} moves)")
        # its shadow on the floor: where the path is in x and y
        ax.plot(p[:, 0], p[:, 1], np.full(len(p), grid.origin[2]), ":", color=c, lw=1.0, alpha=0.8)
        ax.scatter(*p[0], marker="s", s=70, c="tab:red", edgecolors="white", depthshade=False, zorder=6)
        ax.scatter(*p[-1], marker="o", s=70, c=[c], edgecolors="black", depthshade=False, zorder=6)
    if len(goals):
        g = grid.cell_to_world(np.asarray(goals, dtype=np.int64).reshape(-1, 3))
        ax.scatter(g[:, 0], g[:, 1], g[:, 2], marker="o", s=90, c="tab:orange", edgecolors="black",
                   depthshade=False, label="destinations")
    lo = np.asarray(grid.origin)
    hi = lo + np.array(grid.shape)[[2, 1, 0]] * grid.resolution
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(lo[2], hi[2])
    ax.set_box_aspect(tuple(hi - lo))
    unit = length_unit(grid)
    ax.set_xlabel(f"x (col) [{unit}]")
    ax.set_ylabel(f"y (row, up) [{unit}]")
    ax.set_zlabel(f"z (layer) [{unit}]")
    layers, rows, cols = grid.shape
    ax.set_title(title or f"voxel map {layers}x{rows}x{cols}, {grid.connectivity}-connected, "
                 f"{grid.n_free:,} free voxels", fontsize=10)
    ax.legend(loc="upper left", fontsize=7, frameon=False)
    fig.tight_layout()
    return _save(fig, Path(out))


def slice_figure(field: Any, out: str | Path, axis: int = 0, index: int | None = None,
                 path: Sequence[Any] | None = None, title: str | None = None) -> Path:
    """One slice of a 3-D distance field (``axis`` 0: a layer, 1: a row, 2: a column; ``index`` default: the
    slice of the path's start, else the middle), obstacles dark, cells no destination reaches grey; the
    cells of ``path`` in that slice as white dots, the whole path projected onto it as a dashed line.

    Examples
    --------
    >>> import numpy as np, os, tempfile, biasedmin as bm
    >>> from biasedmin.viz.voxels import slice_figure
    >>> field = bm.solve(bm.GridMap(np.ones((3, 4, 5), bool), connectivity=18), [(0, 0, 0)])
    >>> slice_figure(field, os.path.join(tempfile.mkdtemp(), "s.png"), path=field.path((2, 3, 4))).suffix
    '.png'
    """
    from ..errors import ParameterError

    grid = field.model
    _check_3d(grid)
    if axis not in (0, 1, 2):
        raise ParameterError(f"axis must be 0 (layer), 1 (row) or 2 (col), got {axis!r}")
    cells = None if path is None else np.asarray(path, dtype=np.int64).reshape(-1, 3)
    if index is None:
        index = int(cells[0, axis]) if cells is not None and len(cells) else grid.shape[axis] // 2
    if not 0 <= index < grid.shape[axis]:
        raise ParameterError(f"index {index} is outside axis {axis} ({_AXES[axis]}s 0..{grid.shape[axis] - 1})")
    d = np.take(np.asarray(field.distances, dtype=np.float64), index, axis=axis)
    free = np.take(grid.free, index, axis=axis)
    fin = np.isfinite(d) & free
    fig, ax = plt.subplots(figsize=(6.4, 5.4), dpi=130)
    rgb = np.zeros(d.shape + (3,))
    rgb[free & ~fin] = 0.75  # free but cut off from every destination
    rgb[~free] = 0.16
    ax.imshow(rgb, interpolation="nearest")
    vmax = float(np.max(field.distances[np.isfinite(field.distances)], initial=1.0))
    im = ax.imshow(np.ma.masked_where(~fin, d), cmap="viridis", vmin=0, vmax=vmax, interpolation="nearest")
    unit = length_unit(grid)
    fig.colorbar(im, ax=ax, fraction=0.046, pad=0.04, label=f"distance to the nearest destination [{unit}]")
    rest = [a for a in range(3) if a != axis]
    if cells is not None and len(cells):
        ax.plot(cells[:, rest[1]], cells[:, rest[0]], "--", color="#ff4fb0", lw=1.1,
                label="path (projected)")
        on = cells[cells[:, axis] == index]
        if len(on):
            ax.scatter(on[:, rest[1]], on[:, rest[0]], s=18, c="white", edgecolors="black", linewidths=0.5,
                       zorder=5, label=f"path cells in this {_AXES[axis]}")
        ax.scatter([cells[0, rest[1]]], [cells[0, rest[0]]], marker="s", s=60, c="tab:red", edgecolors="white",
                   zorder=6, label="start")
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=3, fontsize=7, frameon=False)
    if rest[0] == 0:  # a vertical slice: layers go up
        ax.invert_yaxis()
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))  # cells are whole numbers
    ax.yaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_xlabel(_AXES[rest[1]])
    ax.set_ylabel(_AXES[rest[0]] + (" (up)" if rest[0] == 0 else ""))
    ax.set_title(title or f"distance field, {_AXES[axis]} {index} of {grid.shape[axis]} (axis {axis})", fontsize=10)
    fig.tight_layout()
    return _save(fig, Path(out))
