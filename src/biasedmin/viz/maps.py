"""Figures and videos of grid maps: the map (Fig 3), state snapshots (Fig 4), the path (Fig 5), the wave.

Every length carries its unit: metres for a map with a resolution, cells otherwise (:func:`length_unit`).
Cells whose states have no equilibrium (cut off from every destination, rising without bound) stay out of
the colour scale: they are drawn grey with dark stripes, "cut off (rising)". Frames of the animations are
rendered by colormap lookup in numpy (no per-frame matplotlib) and carry a time stamp, the colour bar with
its unit and the start / destination markers.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ._frames import (  # noqa: E402
    CUT_RGB,
    CUT_STRIPE,
    INF_RGB,
    Canvas,
    colourbar_image,
    frame_size,
    length_unit,
    stripes,
    write_video,
)

__all__ = ["map_figure", "snapshots_figure", "path_figure", "wave_video", "render_frames", "WALL_RGB",
           "length_unit", "cost_unit", "cost_layer"]

WALL_RGB = np.array([40, 40, 40], dtype=np.uint8)
_CMAP = "viridis"
_START = dict(marker="s", s=170, c="tab:red", edgecolors="white", linewidths=1.6, zorder=6, clip_on=False)
_GOAL = dict(marker="o", s=150, c="tab:orange", edgecolors="black", linewidths=1.2, zorder=6, clip_on=False)


def _mark(ax: Any, start: Any, goals: Sequence[Any]) -> None:
    """Start (square) and destinations (circles), drawn over the axes' edge (corner cells stay whole)."""
    if start is not None:
        ax.scatter([start[1]], [start[0]], label="start", **_START)
    if goals:
        g = np.asarray(goals)
        ax.scatter(g[:, 1], g[:, 0], label="destinations", **_GOAL)


def _pad(ax: Any, grid: Any) -> None:
    """Limits a little beyond the map so markers on edge and corner cells are drawn whole."""
    rows, cols = grid.shape
    m = 0.5 + 0.025 * max(rows, cols)
    ax.set_xlim(-m, cols - 1 + m)
    ax.set_ylim(rows - 1 + m, -m)


def _axis_unit(grid: Any) -> str:
    return f"cells of {grid.resolution:g} m" if length_unit(grid) == "m" else "cells"


def _save(fig: Any, out: Path) -> Path:
    from .._output import IMAGE_SUFFIXES, atomic_output

    try:
        with atomic_output(out, suffixes=IMAGE_SUFFIXES, what="image") as tmp:
            fig.savefig(tmp)
    finally:
        plt.close(fig)
    return Path(out)


def _finish(fig: Any, ax: Any, out: Path, title: str, grid: Any) -> Path:
    ax.set_title(title, fontsize=10)
    ax.set_xlabel(f"column [{_axis_unit(grid)}]")
    ax.set_ylabel(f"row [{_axis_unit(grid)}]")
    fig.tight_layout()
    return _save(fig, out)


def cost_unit(grid: Any) -> str:
    """The unit of a cost map's distances: ``cost x m`` (or ``cost x cells``); the length unit without costs.

    Examples
    --------
    >>> import numpy as np, biasedmin as bm
    >>> cost_unit(bm.GridMap(np.ones((2, 2), bool), costs=np.ones((2, 2)), resolution=0.05))
    'cost x m'
    """
    unit = length_unit(grid)
    return unit if getattr(grid, "costs", None) is None else f"cost x {unit}"


def cost_layer(fig: Any, ax: Any, grid: Any) -> None:
    """Draw a cost map's per-cell costs (obstacles black) on ``ax`` with its colour bar: the cost per unit of
    length travelled (a path's cost is the cost integrated along it, so its unit is ``cost x length``)."""
    costs = np.asarray(grid.costs, dtype=float)
    fin = np.isfinite(costs)
    cmap = plt.get_cmap("YlOrBr").with_extremes(bad="black")
    lo = float(costs[fin].min()) if fin.any() else 0.0
    hi = float(costs[fin].max()) if fin.any() else 1.0
    im = ax.imshow(np.ma.masked_invalid(costs), cmap=cmap, vmin=lo, vmax=max(hi, lo + 1e-12), interpolation="nearest")
    fig.colorbar(im, ax=ax, fraction=0.046, pad=0.03, label=f"cell cost [cost per {length_unit(grid)} travelled]")


def map_figure(grid: Any, start: Any, goals: Sequence[Any], out: str | Path, title: str | None = None) -> Path:
    """Fig 3: the maze (free white, walls black), the start as a square and the destinations as circles; a cost
    map shows its cost layer with a colour bar (:func:`cost_layer`)."""
    out = Path(out)
    fig, ax = plt.subplots(figsize=(6.6 if getattr(grid, "costs", None) is not None else 6, 6.3), dpi=130)
    if getattr(grid, "costs", None) is not None:
        cost_layer(fig, ax, grid)
    else:
        ax.imshow(grid.free, cmap="gray", vmin=0, vmax=1, interpolation="nearest")
    _mark(ax, start, goals)
    _pad(ax, grid)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=2, fontsize=8, frameon=False)
    rows, cols = grid.shape
    return _finish(fig, ax, out, title or f"Fig. 3 - maze {rows}x{cols} cells, {grid.n_free:,} free cells (nodes)",
                   grid)


def _masks(grid: Any, n: int, cut_off: Any, blocked: Any) -> tuple[np.ndarray, np.ndarray]:
    """(cut off, wall) masks per time, (n, rows, cols): walls are the obstacles plus cells blocked then."""
    shape = (n,) + tuple(grid.shape)
    cut = np.zeros(shape, bool) if cut_off is None else np.broadcast_to(np.asarray(cut_off, bool), shape)
    wall = ~grid.free if blocked is None else ~grid.free | np.asarray(blocked, bool)
    return cut, np.broadcast_to(wall, shape)


def _scale(states: np.ndarray, free: np.ndarray, vmax: float | None, keep: np.ndarray | None = None) -> float:
    """The colour scale's top: the largest finite state on free cells (outside ``keep``=False cells)."""
    if vmax is None:
        ok = np.broadcast_to(free, states.shape) & np.isfinite(states)
        if keep is not None:
            ok &= keep
        vals = states[ok]
        vmax = float(vals.max()) if vals.size else 1.0
    return max(vmax, 1e-12)


def _panel(x: np.ndarray, wall: np.ndarray, cut: np.ndarray, vmax: float, lut: np.ndarray, scale: int) -> np.ndarray:
    """RGB pixels of one state field: colormap on valued cells, wall colour, x = inf colour, cut-off stripes.

    Only cut-off cells with a finite state rise; a cut-off cell still at inf (never reached) is drawn as x = inf.
    """
    cut = cut & np.isfinite(x)
    ok = ~wall & ~cut & np.isfinite(x)
    idx = np.clip(np.where(ok, x, 0.0) / vmax * 255.0, 0, 255).astype(np.uint8)
    img = lut[idx]
    img[~wall & ~cut & ~ok] = INF_RGB
    img[wall] = WALL_RGB
    if scale > 1:
        img = img.repeat(scale, axis=0).repeat(scale, axis=1)
    stripes(img, cut & ~wall, scale)
    return img


def _lut(cmap: str = _CMAP) -> np.ndarray:
    return (plt.get_cmap(cmap)(np.linspace(0, 1, 256))[:, :3] * 255).astype(np.uint8)


def _legend_handles(wall: np.ndarray, cut: np.ndarray, inf: bool, start: Any, goals: Sequence[Any],
                    inf_label: str, actions: Sequence[str] = ()) -> list:
    from matplotlib.patches import Patch

    h = [Patch(facecolor=WALL_RGB / 255, edgecolor="k", label="obstacle")]
    if inf:
        h.append(Patch(facecolor=INF_RGB / 255, edgecolor="k", label=inf_label))
    if cut.any():
        h.append(Patch(facecolor=CUT_RGB / 255, edgecolor=CUT_STRIPE / 255, hatch="////",
                       label="cut off (rising)"))
    if start is not None:
        h.append(plt.Line2D([], [], linestyle="none", marker="s", markersize=9, color="tab:red",
                            markeredgecolor="white", label="start"))
    if goals:
        h.append(plt.Line2D([], [], linestyle="none", marker="o", markersize=9, color="tab:orange",
                            markeredgecolor="k", label="destinations"))
    for action in actions:
        style = _EVENT_STYLE.get(action, _EVENT_STYLE["other"])
        h.append(plt.Line2D([], [], linestyle="none", marker=style["marker"], markersize=10,
                            markerfacecolor="none", markeredgecolor=style["color"], markeredgewidth=2.2,
                            label=f"{action.replace('_', ' ')} (event)"))
    return h


#: How the cells of an event are marked on the snapshots.
_EVENT_STYLE = {"block": {"marker": "X", "color": "red"}, "unblock": {"marker": "P", "color": "lime"},
                "fail": {"marker": "X", "color": "magenta"}, "recover": {"marker": "P", "color": "cyan"},
                "add_destination": {"marker": "*", "color": "orange"},
                "remove_destination": {"marker": "*", "color": "red"}, "other": {"marker": "D", "color": "white"}}


def _event_marks(ax: Any, events: Sequence[tuple[float, str, Any]], t: float, clock: str) -> str:
    """Mark the cells of the events up to time ``t`` (hollow markers, white edge underneath; a later event on
    the same cell is drawn over an earlier one); returns a note naming the latest for the panel's title."""
    last = ""
    for at, action, cells in events:
        if at > t:
            continue
        c = np.asarray(cells, dtype=float).reshape(-1, 2)
        style = _EVENT_STYLE.get(action, _EVENT_STYLE["other"])
        for colour, width in (("white", 4.5), (style["color"], 2.2)):
            ax.scatter(c[:, 1], c[:, 0], marker=style["marker"], s=150, facecolors="none", edgecolors=colour,
                       linewidths=width, zorder=7, clip_on=False)
        when = f"round {int(round(at))}" if clock == "round" else f"{at:.3g} s"
        last = f"{action.replace('_', ' ')} at {when}"
    return last


def snapshots_figure(grid: Any, times: np.ndarray, states: np.ndarray, out: str | Path,
                     vmax: float | None = None, goals: Sequence[Any] = (), start: Any = None,
                     title: str = "Fig. 4 - BMC states during the simulation (random initial states)",
                     cut_off: np.ndarray | None = None, blocked: np.ndarray | None = None,
                     clock: str = "s", events: Sequence[tuple[float, str, Any]] = ()) -> Path:
    """Fig 4: snapshots of the state field, one panel per time, same colour scale, one colour bar.

    ``states`` is (n_times, rows, cols); obstacles are dark grey, free cells whose state is inf pale sand:
    "not reached (x = inf)" in rounds (discrete BMC starts from x(0) = inf), "reaches no destination
    (x = inf)" in continuous time (whose states start finite).
    ``cut_off`` (n_times, rows, cols), optional: cells cut off from every destination at that time; those
    whose states are finite rise without bound: they are drawn striped grey and kept out of the colour scale.
    ``blocked``: cells that are obstacles at that time (events). ``clock``: ``"s"`` (``times`` in seconds)
    or ``"round"`` (``times`` are rounds of discrete BMC, titled "round k"). ``events``: ``(time, action,
    cells)`` of the changes the run had; each panel marks the cells of those at or before its time.

    Examples
    --------
    >>> import numpy as np, os, tempfile
    >>> import biasedmin as bm
    >>> from biasedmin.viz import maps
    >>> grid = bm.GridMap(np.ones((5, 8), bool), connectivity=4)
    >>> d = bm.solve(grid, [(2, 0)]).distances
    >>> out = os.path.join(tempfile.mkdtemp(), "s.png")
    >>> maps.snapshots_figure(grid, np.array([0, 12]), np.stack([np.where(d > 0, np.inf, 0.0), d]), out,
    ...                       goals=[(2, 0)], clock="round", events=[(5, "block", [(0, 7)])]).name
    's.png'
    """
    out = Path(out)
    n = len(times)
    ncols = min(3, n)
    nrows = int(np.ceil(n / ncols))
    cut, wall = _masks(grid, n, cut_off, blocked)
    vmax = _scale(states, grid.free, vmax, keep=~cut & ~wall)
    unit = cost_unit(grid)
    s = int(np.clip(np.ceil(600 / max(grid.shape)), 1, 12))  # pixels per cell: stripes stay visible
    lut = _lut()
    rows, cols = grid.shape
    ph = 4.0 * float(np.clip(rows / cols, 0.45, 1.6))  # panel height for the map's aspect
    fig, axes = plt.subplots(nrows, ncols, figsize=(4.0 * ncols + 1.0, (ph + 0.45) * nrows + 1.3), dpi=110,
                             squeeze=False)
    if clock not in ("s", "round"):
        raise ValueError(f"clock must be 's' or 'round', got {clock!r}")
    any_inf = any_cut = False
    for k, ax in enumerate(axes.ravel()):
        if k >= n:
            ax.set_axis_off()
            continue
        x = np.asarray(states[k], dtype=float)
        any_inf |= bool((~wall[k] & ~np.isfinite(x)).any())
        any_cut |= bool((cut[k] & ~wall[k] & np.isfinite(x)).any())
        ax.imshow(_panel(x, wall[k], cut[k], vmax, lut, s), extent=(-0.5, cols - 0.5, rows - 0.5, -0.5),
                  interpolation="nearest")
        _mark(ax, start, goals)
        note = _event_marks(ax, events, float(times[k]), clock)
        _pad(ax, grid)
        when = f"round {int(round(float(times[k])))}" if clock == "round" else f"t = {times[k]:.3g} s"
        ax.set_title(when + (f"\nlast change: {note}" if note else ""), fontsize=11)
        ax.set_xticks([])
        ax.set_yticks([])
    metres = length_unit(grid) == "m"
    fig.suptitle(f"{title}\n{rows} x {cols} cells" + (f", 1 cell = {grid.resolution:g} m" if metres else ""),
                 fontsize=11)
    fig.subplots_adjust(left=0.02, right=0.86, top=0.86, bottom=0.1, wspace=0.05, hspace=0.2)
    cax = fig.add_axes((0.88, 0.12, 0.025, 0.7))
    sm = plt.cm.ScalarMappable(cmap=_CMAP, norm=plt.Normalize(0.0, vmax))
    fig.colorbar(sm, cax=cax, label=f"state $x_i(t)$: distance [{unit}]")
    actions = list(dict.fromkeys(a for _, a, _ in events))
    inf_label = "not reached (x = inf)" if clock == "round" else "reaches no destination (x = inf)"
    handles = _legend_handles(wall, np.array([any_cut]), any_inf, start, goals, inf_label, actions)
    fig.legend(handles=handles, loc="lower center", ncol=min(len(handles), 6), fontsize=9, frameon=False)
    return _save(fig, out)


def path_figure(model: Any, field: Any, path: Sequence[Any], goals: Sequence[Any], out: str | Path,
                title: str | None = None) -> Path:
    """Fig 5: the shortest path over the map, with the distance field shaded underneath and its colour bar.

    ``model`` is the GridMap, ``field`` the :class:`~biasedmin.DistanceField` of ``bm.solve``, ``path`` a
    list of (row, col) cells from the start to its nearest destination, ``goals`` all destinations.
    """
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    out = Path(out)
    unit = cost_unit(model)
    costed = getattr(model, "costs", None) is not None
    if costed:  # the cost layer beside the field, the path over both
        fig, (ax0, ax) = plt.subplots(1, 2, figsize=(13.2, 6.3), dpi=130)
        cost_layer(fig, ax0, model)
        p0 = np.asarray(path)
        if p0.size:
            ax0.plot(p0[:, 1], p0[:, 0], color="tab:blue", lw=2.0, zorder=4)
        _mark(ax0, tuple(p0[0]) if p0.size else None, goals)
        _pad(ax0, grid=model)
        ax0.set_title("cost layer and the cheapest path", fontsize=10)
    else:
        fig, ax = plt.subplots(figsize=(6.6, 6.3), dpi=130)
    d = np.asarray(field.distances, dtype=float)
    fin = np.isfinite(d) & model.free
    shade = np.where(fin, d, np.nan)
    # the light part of Blues_r (dark blue at the destinations), so the path and markers stay visible
    cmap = ListedColormap(plt.get_cmap("Blues_r")(np.linspace(0.0, 1 / 1.6, 256))).with_extremes(bad="black")
    vmax = float(d[fin].max()) if fin.any() else 1.0
    base = np.zeros(model.shape + (3,))
    base[model.free] = 0.85  # free cells that reach no destination: light grey
    ax.imshow(base, interpolation="nearest")
    im = ax.imshow(np.ma.masked_invalid(shade), cmap=cmap, vmin=0, vmax=max(vmax, 1e-12), interpolation="nearest")
    fig.colorbar(im, ax=ax, fraction=0.046, pad=0.03, label=f"distance to the nearest destination [{unit}]")
    p = np.asarray(path)
    if p.size:
        ax.plot(p[:, 1], p[:, 0], color="tab:red", lw=2.0, zorder=4, label="shortest path")
    _mark(ax, tuple(p[0]) if p.size else None, goals)
    _pad(ax, grid=model)
    handles, _ = ax.get_legend_handles_labels()
    handles.append(Patch(facecolor="black", label="obstacle"))
    if (model.free & ~fin).any():
        handles.append(Patch(facecolor="0.85", edgecolor="k", label="reaches no destination"))
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.1), ncol=3, fontsize=8, frameon=False)
    length = field.distance(tuple(p[0])) if p.size else float("nan")
    what = "cost" if costed else "length"
    sep = "\n" if costed else ", "  # half the width beside the cost layer: two lines
    return _finish(fig, ax, out, title or f"Fig. 5 - shortest path to the nearest destination: {what} {length:.2f}"
                   f" {unit}{sep}{len(p)} cells on the path", model)


def render_frames(grid: Any, states: np.ndarray, vmax: float | None = None, scale: int = 2,
                  block: int = 16, cut_off: np.ndarray | None = None,
                  blocked: np.ndarray | None = None) -> np.ndarray:
    """RGB map panels (n, H, W, 3) uint8 of the state fields by 256-entry colormap lookup (no matplotlib).

    Cells are ``scale`` x ``scale`` pixels; panels are padded with wall colour to a multiple of ``block``.
    ``cut_off`` / ``blocked`` as in :func:`snapshots_figure`. :func:`wave_video` adds the time stamp,
    colour bar and markers around these panels.
    """
    cut, wall = _masks(grid, len(states), cut_off, blocked)
    vmax = _scale(states, grid.free, vmax, keep=~cut & ~wall)
    lut = _lut()
    rows, cols = grid.shape
    h = -(-rows * scale // block) * block
    w = -(-cols * scale // block) * block
    frames = np.empty((len(states), h, w, 3), dtype=np.uint8)
    frames[:] = WALL_RGB
    for k, x in enumerate(states):
        frames[k, : rows * scale, : cols * scale] = _panel(np.asarray(x, float), wall[k], cut[k], vmax, lut, scale)
    return frames


def wave_video(grid: Any, states: np.ndarray, out: str | Path, fps: int = 20, vmax: float | None = None,
               scale: int | None = None, times: Sequence[float] | Sequence[str] | None = None,
               goals: Sequence[Any] = (), start: Any = None, cut_off: np.ndarray | None = None,
               blocked: np.ndarray | None = None, inf_label: str = "not reached (x = inf)") -> Path:
    """Animate the BMC wave as GIF or MP4 (by suffix): every frame lasts ``1 / fps`` s.

    Each frame shows its time stamp (``times``: numbers in s, or strings shown verbatim), the colour bar with the
    distance unit, the start and destination markers, and a legend for obstacles and cut-off cells.
    """
    from .._memory import require, video_bytes
    from .._output import VIDEO_SUFFIXES, check_suffix
    from ..errors import ParameterError

    out = Path(out)
    check_suffix(out, VIDEO_SUFFIXES, "video")
    suffix = out.suffix.lower()
    n = len(states)
    rows, cols = grid.shape
    if scale is None:
        scale = int(np.clip(round(420 / max(rows, cols)), 1, 16))
    if isinstance(scale, bool) or not isinstance(scale, (int, np.integer)) or scale < 1:
        raise ParameterError(f"scale must be an integer >= 1 (pixels per cell), got {scale!r}")
    if suffix == ".gif":  # the GIF encoder holds every frame; an MP4 streams them to ffmpeg
        h, w = frame_size((rows * scale, cols * scale))
        require(video_bytes(n, h, w, suffix), f"a {n:,}-frame {suffix} of {w} x {h} pixels", ParameterError)
    cut, wall = _masks(grid, n, cut_off, blocked)
    vmax = _scale(states, grid.free, vmax, keep=~cut & ~wall)
    unit = cost_unit(grid)
    legend = [("box", WALL_RGB, "obstacle")]
    if np.any(~wall & ~cut & ~np.isfinite(states)):
        legend.append(("box", INF_RGB, inf_label))
    if cut.any():
        legend.append(("stripes", CUT_RGB, "cut off (rising)"))
    if goals:
        legend.append(("circle", (255, 127, 14), "destination"))
    if start is not None:
        legend.append(("square", (214, 39, 40), "start"))
    cbar = colourbar_image(_CMAP, vmax, f"state x_i: distance [{unit}]",
                           height=max(rows * scale, 220))
    canvas = Canvas((rows * scale, cols * scale), cbar, legend)
    lut = _lut()
    if times is None:
        stamps = [f"frame {k + 1}/{n}" for k in range(n)]
    else:
        stamps = [t if isinstance(t, str) else f"t = {t:.4g} s" for t in times]

    def frames():
        for k in range(n):
            panel = _panel(np.asarray(states[k], float), wall[k], cut[k], vmax, lut, scale)
            yield canvas.frame(panel, stamps[k], start=start, goals=goals, scale=scale)

    return write_video(frames(), out, fps)
