"""Figures and videos of grid maps: the map (Fig 3), state snapshots (Fig 4), the path (Fig 5), the wave.

Frames of the animations are rendered by colormap lookup in numpy (no per-frame matplotlib).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

__all__ = ["map_figure", "snapshots_figure", "path_figure", "wave_video", "render_frames", "WALL_RGB"]

WALL_RGB = np.array([40, 40, 40], dtype=np.uint8)
_CMAP = "viridis"


def _mark(ax: Any, start: Any, goals: Sequence[Any]) -> None:
    if start is not None:
        ax.scatter([start[1]], [start[0]], marker="s", s=90, c="tab:red", edgecolors="white", linewidths=1.2,
                   zorder=5, label="start")
    if goals:
        g = np.asarray(goals)
        ax.scatter(g[:, 1], g[:, 0], marker="o", s=90, c="tab:orange", edgecolors="black", linewidths=1.0,
                   zorder=5, label="destinations")


def _save(fig: Any, out: Path) -> Path:
    from .._output import IMAGE_SUFFIXES, atomic_output

    try:
        with atomic_output(out, suffixes=IMAGE_SUFFIXES, what="image") as tmp:
            fig.savefig(tmp)
    finally:
        plt.close(fig)
    return Path(out)


def _finish(fig: Any, ax: Any, out: Path, title: str) -> Path:
    ax.set_title(title, fontsize=10)
    ax.set_xlabel("column")
    ax.set_ylabel("row")
    fig.tight_layout()
    return _save(fig, out)


def map_figure(grid: Any, start: Any, goals: Sequence[Any], out: str | Path, title: str | None = None) -> Path:
    """Fig 3: the maze (free white, walls black), the start as a square and the destinations as circles."""
    out = Path(out)
    fig, ax = plt.subplots(figsize=(6, 6.3), dpi=130)
    ax.imshow(grid.free, cmap="gray", vmin=0, vmax=1, interpolation="nearest")
    _mark(ax, start, goals)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.08), ncol=2, fontsize=8, frameon=False)
    rows, cols = grid.shape
    return _finish(fig, ax, out, title or f"Fig. 3 - maze {rows}x{cols}, {grid.n_free:,} free cells (nodes)")


def _scale(states: np.ndarray, free: np.ndarray, vmax: float | None) -> float:
    if vmax is None:
        vals = states[:, free]
        vals = vals[np.isfinite(vals)]
        vmax = float(vals.max()) if vals.size else 1.0
    return max(vmax, 1e-12)


def snapshots_figure(grid: Any, times: np.ndarray, states: np.ndarray, out: str | Path,
                     vmax: float | None = None, goals: Sequence[Any] = (), start: Any = None,
                     title: str = "Fig. 4 - BMC states during the simulation (random initial states)") -> Path:
    """Fig 4: snapshots of the state field, one panel per time, same colour scale, one colour bar.

    ``states`` is (n_times, rows, cols); obstacles (and cells that reach no destination) are dark grey.
    """
    out = Path(out)
    n = len(times)
    ncols = min(3, n)
    nrows = int(np.ceil(n / ncols))
    vmax = _scale(states, grid.free, vmax)
    fig, axes = plt.subplots(nrows, ncols, figsize=(4.0 * ncols + 1.0, 4.0 * nrows + 0.6), dpi=110,
                             squeeze=False)
    cmap = plt.get_cmap(_CMAP).with_extremes(bad=WALL_RGB / 255.0)
    im = None
    for k, ax in enumerate(axes.ravel()):
        if k >= n:
            ax.set_axis_off()
            continue
        x = np.where(grid.free & np.isfinite(states[k]), states[k], np.nan)
        im = ax.imshow(np.ma.masked_invalid(x), cmap=cmap, vmin=0.0, vmax=vmax, interpolation="nearest")
        _mark(ax, start, goals)
        ax.set_title(f"t = {times[k]:.3g} s", fontsize=11)
        ax.set_xticks([])
        ax.set_yticks([])
    fig.suptitle(title, fontsize=12)
    fig.subplots_adjust(left=0.02, right=0.86, top=0.9, bottom=0.03, wspace=0.05, hspace=0.15)
    cax = fig.add_axes([0.88, 0.1, 0.025, 0.75])
    fig.colorbar(im, cax=cax, label="state $x_i(t)$ (distance units)")
    return _save(fig, out)


def path_figure(model: Any, field: Any, path: Sequence[Any], goals: Sequence[Any], out: str | Path,
                title: str | None = None) -> Path:
    """Fig 5: the shortest path over the map, with the distance field shaded underneath.

    ``model`` is the GridMap, ``field`` the :class:`~biasedmin.DistanceField` of ``bm.solve``, ``path`` a
    list of (row, col) cells from the start to its nearest destination, ``goals`` all destinations.
    """
    out = Path(out)
    fig, ax = plt.subplots(figsize=(6, 6.3), dpi=130)
    d = np.asarray(field.distances, dtype=float)
    fin = np.isfinite(d) & model.free
    shade = np.where(fin, d, np.nan)
    cmap = plt.get_cmap("Blues_r").with_extremes(bad="black")
    vmax = float(d[fin].max()) if fin.any() else 1.0
    # unreachable free cells: light grey
    base = np.zeros(model.shape + (3,))
    base[model.free] = 0.85
    ax.imshow(base, interpolation="nearest")
    ax.imshow(np.ma.masked_invalid(shade), cmap=cmap, vmin=0, vmax=vmax * 1.6, interpolation="nearest")
    p = np.asarray(path)
    if p.size:
        ax.plot(p[:, 1], p[:, 0], color="tab:red", lw=2.0, zorder=4, label="shortest path")
    _mark(ax, tuple(p[0]) if p.size else None, goals)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.08), ncol=3, fontsize=8, frameon=False)
    length = field.distance(tuple(p[0])) if p.size else float("nan")
    return _finish(fig, ax, out, title or f"Fig. 5 - shortest path to the nearest destination: length {length:.2f},"
                   f" {len(p)} cells")


def render_frames(grid: Any, states: np.ndarray, vmax: float | None = None, scale: int = 2,
                  block: int = 16) -> np.ndarray:
    """RGB frames (n, H, W, 3) uint8 of the state fields by 256-entry colormap lookup (no matplotlib figure).

    Cells are ``scale`` x ``scale`` pixels; frames are padded with wall colour to a multiple of ``block``
    (what H.264 encoders want).
    """
    vmax = _scale(states, grid.free, vmax)
    lut = (plt.get_cmap(_CMAP)(np.linspace(0, 1, 256))[:, :3] * 255).astype(np.uint8)
    rows, cols = grid.shape
    h = -(-rows * scale // block) * block
    w = -(-cols * scale // block) * block
    frames = np.empty((len(states), h, w, 3), dtype=np.uint8)
    frames[:] = WALL_RGB
    ok_all = grid.free
    for k, x in enumerate(states):
        ok = ok_all & np.isfinite(x)
        idx = np.clip(np.where(ok, x, 0.0) / vmax * 255.0, 0, 255).astype(np.uint8)
        img = lut[idx]
        img[~ok] = WALL_RGB
        if scale > 1:
            img = img.repeat(scale, axis=0).repeat(scale, axis=1)
        frames[k, : img.shape[0], : img.shape[1]] = img
    return frames


def wave_video(grid: Any, states: np.ndarray, out: str | Path, fps: int = 20, vmax: float | None = None,
               scale: int = 2) -> Path:
    """Animate the BMC wave as GIF or MP4 (by suffix) with imageio / imageio-ffmpeg."""
    import imageio.v2 as imageio

    from .._memory import require, video_bytes
    from .._output import VIDEO_SUFFIXES, atomic_output, check_suffix
    from ..errors import ParameterError

    out = Path(out)
    check_suffix(out, VIDEO_SUFFIXES, "video")
    suffix = out.suffix.lower()
    if isinstance(scale, bool) or not isinstance(scale, (int, np.integer)) or scale < 1:
        raise ParameterError(f"scale must be an integer >= 1 (pixels per cell), got {scale!r}")
    h, w = (-(-n * int(scale) // 16) * 16 for n in grid.shape)
    require(video_bytes(len(states), h, w, suffix), f"a {len(states):,}-frame {suffix} of {w} x {h} pixels",
            ParameterError)
    frames = render_frames(grid, states, vmax=vmax, scale=scale)
    with atomic_output(out) as tmp:
        if suffix == ".gif":
            imageio.mimsave(tmp, list(frames), duration=1.0 / fps, loop=0)
        else:
            with imageio.get_writer(tmp, fps=fps, codec="libx264", quality=7, macro_block_size=16,
                                    ffmpeg_log_level="error") as wr:
                for f in frames:
                    wr.append_data(f)
    return out
