"""Figures and videos of coverage plans: the paper's Fig 6 and an animation of the robot covering the map."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .._output import IMAGE_SUFFIXES, VIDEO_SUFFIXES, atomic_output, check_suffix
from ..errors import OutputError
from ._frames import Canvas, length_unit, write_video

__all__ = ["coverage_figure", "coverage_video", "check_coverage_video"]

_OBST = np.array([0.15, 0.15, 0.18])
_FREE = np.array([1.0, 1.0, 1.0])
_REACH = np.array([0.80, 0.92, 0.80])
_UNREACH = np.array([0.98, 0.72, 0.45])
_COVER = np.array([0.62, 0.80, 0.98])


def _base_rgb(plan: Any, covered: np.ndarray | None = None) -> np.ndarray:
    grid = plan.grid
    img = np.empty(grid.shape + (3,))
    img[:] = _OBST
    img[grid.free] = _FREE
    img[plan.reachable] = _REACH
    img[plan.unreachable] = _UNREACH
    if covered is not None:
        img[covered] = _COVER
    return img


def coverage_figure(plan: Any, out: str | Path, title: str | None = None, dpi: int = 130) -> Path:
    """The paper's Fig 6: (a) the map with the reachable cells and the start, (b) the path over it.

    Parameters
    ----------
    plan : CoveragePlan
    out : path of the PNG to write

    Examples
    --------
    >>> import numpy as np, biasedmin as bm, tempfile, pathlib
    >>> from biasedmin.viz.coverage import coverage_figure
    >>> plan = bm.cover(bm.GridMap(np.ones((4, 5), bool), connectivity=4), (0, 0))
    >>> p = coverage_figure(plan, pathlib.Path(tempfile.mkdtemp()) / "fig6.png")
    >>> p.exists()
    True
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    out = Path(out)
    if not out.parent.exists():
        raise OutputError(f"cannot write {out}: folder {out.parent} does not exist")
    check_suffix(out, IMAGE_SUFFIXES, "image")
    grid, m = plan.grid, plan.metrics
    rows, cols = grid.shape
    start = plan.centers[0]
    # zoom on the free part of the map (ROS maps are mostly unknown space)
    fr, fc = np.nonzero(grid.free)
    r0, r1 = max(fr.min() - 2, 0), min(fr.max() + 2, rows - 1)
    c0, c1 = max(fc.min() - 2, 0), min(fc.max() + 2, cols - 1)
    lw = float(np.clip(260.0 / max(r1 - r0, c1 - c0, 1), 0.25, 1.4))
    aspect = (c1 - c0 + 1) / (r1 - r0 + 1)
    fig, axes = plt.subplots(1, 2, figsize=(float(np.clip(2 * 4.6 * aspect + 1.0, 7, 16)), 5.8))
    ax = axes[0]
    ax.imshow(_base_rgb(plan), interpolation="nearest")
    ax.plot(start[1], start[0], marker="*", color="red", markersize=14, markeredgecolor="black", linestyle="none")
    handles = [Patch(color=_REACH, label=f"reachable ({m['n_reachable']} cells)"),
               Patch(color=_OBST, label="obstacle")]
    if m["n_unreachable"]:
        handles.append(Patch(color=_UNREACH, label=f"unreachable ({m['n_unreachable']})"))
    handles.append(plt.Line2D([], [], marker="*", color="red", markeredgecolor="black", linestyle="none",
                              markersize=12, label="start"))
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.09), ncol=2, fontsize=8, frameon=False)
    ax.set_title("(a) map, reachable cells and start", fontsize=10)
    ax = axes[1]
    ax.imshow(_base_rgb(plan, plan.covered), interpolation="nearest")
    c = plan.centers
    ax.plot(c[:, 1], c[:, 0], color="navy", linewidth=lw)
    ax.plot(start[1], start[0], marker="*", color="red", markersize=14, markeredgecolor="black", linestyle="none")
    ax.plot(c[-1, 1], c[-1, 0], marker="s", color="gold", markersize=8, markeredgecolor="black", linestyle="none")
    # name the plan actually kept (metrics["planner"]), not only the policy asked for
    # on a line of its own: the big maps' names ("rank tour (local, LP lanes) + reorder + shortcuts") ran past the
    # figure's edge on one line
    ax.set_title(f"(b) path ({m['policy']} policy), covered area shaded\nplan {m.get('planner', m['policy'])!r}",
                 fontsize=10)
    unit = length_unit(grid)
    length = f"{m['length_m']:.1f} m" if unit == "m" else f"{m['length_cells']:.1f} cells"
    txt = (f"coverage {100 * m['coverage_ratio']:.1f} %   moves {m['moves']} (lower bound {m['moves_lower_bound']})   "
           f"length {length}   overlap {100 * m['overlap']:.1f} %   turns {m['turns']} "
           f"({m['turns_per_cell']:.3f}/cell)   est. time {m['time_s']:.0f} s")
    ax.legend(handles=[Patch(color=_COVER, label="covered"),
                       plt.Line2D([], [], color="navy", label="path"),
                       plt.Line2D([], [], marker="s", color="gold", markeredgecolor="black", linestyle="none",
                                  label="end")],
              loc="upper center", bbox_to_anchor=(0.5, -0.09), ncol=3, fontsize=8, frameon=False)
    for a in axes:
        a.set_xlim(c0 - 0.5, c1 + 0.5)
        a.set_ylim(r1 + 0.5, r0 - 0.5)
        a.set_ylabel(f"row [{_axis_unit(grid)}]")
        a.set_xlabel(f"column [{_axis_unit(grid)}]", labelpad=1)
    fig.suptitle(title or "Complete coverage by biased min-consensus", fontsize=12)
    fig.text(0.5, 0.01, txt, ha="center", fontsize=8)
    fig.tight_layout(rect=(0, 0.09, 1, 0.97))
    try:
        with atomic_output(out, suffixes=IMAGE_SUFFIXES, what="image") as tmp:
            fig.savefig(tmp, dpi=dpi)
    finally:
        plt.close(fig)
    return out


def _axis_unit(grid: Any) -> str:
    return f"cells of {grid.resolution:g} m" if length_unit(grid) == "m" else "cells"


def _clock(plan: Any) -> np.ndarray:
    """Estimated time [s] at each path index: the metrics' estimate (length / speed + rotation / turn rate)."""
    from ..coverage import turn_profile

    m = plan.metrics
    p = np.asarray(plan.path_array, dtype=np.int64).reshape(-1, 2)
    t = np.zeros(len(p))
    if len(p) < 2:
        return t
    dv = np.abs(np.diff(p, axis=0))
    step = np.where((dv[:, 0] == 1) & (dv[:, 1] == 1), np.sqrt(2), (dv[:, 0] + dv[:, 1] > 0).astype(float))
    _, dth = turn_profile(p)
    turn = np.concatenate([[0.0], np.abs(dth)])  # the turn before move j
    rate = m.get("turn_rate", m.get("omega", 0.52))
    t[1:] = np.cumsum(step * plan.grid.resolution / m.get("speed", 0.3) + turn / rate)
    return t


_ROBOT = np.array([0.10, 0.10, 0.55])


def _default_scale(shape: tuple[int, int]) -> int:
    return int(np.clip(round(420 / max(shape)), 1, 16))


def check_coverage_video(shape: tuple[int, int], frames: int = 120, fps: int = 15, scale: int | None = None,
                         suffix: str = ".gif") -> None:
    """Refuse, before any planning, a coverage video of a ``shape`` map that would not fit in memory.

    Raises :class:`~biasedmin.ParameterError` for frames, fps or scale below 1 and when the frames (all held
    for the encoder) would need more memory than is available.
    """
    from .._memory import require, video_bytes
    from ..errors import ParameterError

    for name, val in (("frames", frames), ("fps", fps), ("scale", 1 if scale is None else scale)):
        if isinstance(val, bool) or not isinstance(val, (int, np.integer)) or val < 1:
            raise ParameterError(f"{name} must be an integer >= 1, got {val!r}")
    scale = _default_scale(shape) if scale is None else int(scale)
    h, w = shape[0] * scale, shape[1] * scale
    if suffix == ".mp4":
        h, w = h + (-h) % 16, w + (-w) % 16
    n = int(frames) + int(fps)  # the stops and the held last frame
    # the frames list and its stacked copy, plus one frame's float64 canvas while it is drawn
    require(video_bytes(n, h, w, suffix, copies=2) + 48.0 * h * w,
            f"a {n:,}-frame coverage video ({suffix}) of {w} x {h} pixels", ParameterError)


def coverage_video(plan: Any, out: str | Path, frames: int = 120, fps: int = 15, scale: int | None = None) -> Path:
    """A GIF (or MP4, by suffix) of the robot covering the map: covered cells fill in, the trail and robot.

    Every frame lasts ``1 / fps`` s and shows the estimated time (the metrics' ``time_s`` model), the
    moves made and the coverage so far, the start marker, and a legend with the cell size.

    Examples
    --------
    >>> import numpy as np, biasedmin as bm, tempfile, pathlib
    >>> from biasedmin.viz.coverage import coverage_video
    >>> plan = bm.cover(bm.GridMap(np.ones((4, 5), bool), connectivity=4), (0, 0))
    >>> coverage_video(plan, pathlib.Path(tempfile.mkdtemp()) / "cover.gif", frames=5).exists()
    True
    """
    out = Path(out)
    if not out.parent.exists():
        raise OutputError(f"cannot write {out}: folder {out.parent} does not exist")
    check_suffix(out, VIDEO_SUFFIXES, "video")
    grid = plan.grid
    rows, cols = grid.shape
    if scale is None:
        scale = _default_scale(grid.shape)
    check_coverage_video(grid.shape, frames, fps, scale, out.suffix.lower())
    k = plan.tool
    p = plan.path_array
    n = len(p)
    stops = np.unique(np.linspace(1, n, max(2, min(frames, n))).astype(int))
    clock = _clock(plan)
    n_reach = max(int(plan.reachable.sum()), 1)
    legend = [("box", (_OBST * 255).astype(int), "obstacle"), ("box", (_REACH * 255).astype(int), "to cover"),
              ("box", (_COVER * 255).astype(int), "covered"), ("box", (_ROBOT * 255).astype(int), "robot"),
              ("square", (214, 39, 40), "start"),
              ("text", None, f"1 cell = {grid.resolution:g} m" if length_unit(grid) == "m" else "lengths in cells")]
    if plan.unreachable.any():
        legend.insert(2, ("box", (_UNREACH * 255).astype(int), "unreachable"))
    canvas = Canvas((rows * scale, cols * scale), None, legend)
    start = plan.centers[0]  # the footprint's centre (row, col)

    def render():
        base = _base_rgb(plan)
        cov = np.zeros(grid.shape, bool)
        visited = np.zeros(grid.shape, bool)
        done = 0
        frame = None
        for stop in stops:
            for r, c in p[done:stop]:
                cov[r : r + k, c : c + k] = True
                visited[r, c] = True
            done = stop
            img = base.copy()
            img[cov & grid.free] = _COVER
            img[visited] = img[visited] * 0.75
            r, c = p[stop - 1]
            img[r : r + k, c : c + k] = _ROBOT
            big = (np.kron(img, np.ones((scale, scale, 1))) * 255).astype(np.uint8)
            share = 100.0 * (cov & plan.reachable).sum() / n_reach
            stamp = f"t = {clock[stop - 1]:.0f} s (est.)   move {stop - 1}/{n - 1}   covered {share:.1f} %"
            frame = canvas.frame(big, stamp, start=start, scale=scale)
            yield frame
        for _ in range(max(1, fps)):  # hold the last frame for a second
            yield frame

    return write_video(render(), out, fps)
