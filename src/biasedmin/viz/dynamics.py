"""Figures and videos of BMC on changing networks: convergence vs delay / loss / gap, re-convergence, a
maze whose door opens and closes.

Uses only the public API (``Consensus``, ``solve``, ``datasets``); never imported by the core.
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .._output import IMAGE_SUFFIXES, atomic_output  # noqa: E402

__all__ = ["demo_maze", "find_door", "convergence_figure", "rising_value_figure", "reconvergence_figure",
           "noise_figure", "door_video"]


def demo_maze(h: int = 41, w: int = 41, seed: int = 0) -> Any:
    """A perfect DFS maze as a GridMap (:func:`biasedmin.datasets.maze`).

    Examples
    --------
    >>> from biasedmin.viz.dynamics import demo_maze
    >>> demo_maze(11, 11).shape
    (11, 11)
    """
    from .. import datasets

    return datasets.maze(h, w, seed=seed)


def find_door(grid: Any, start: tuple[int, int], goal: tuple[int, int]) -> tuple[tuple[int, int], float, float]:
    """The wall cell whose opening shortens the start-goal path the most: ``(cell, old, new length)``."""
    from ..solve import solve

    ds = solve(grid, start).distances
    dg = solve(grid, goal).distances
    free = grid.free
    best = (None, ds[goal], ds[goal])
    rows, cols = free.shape
    for r in range(1, rows - 1):
        for c in range(1, cols - 1):
            if free[r, c]:
                continue
            for (a, b) in (((r - 1, c), (r + 1, c)), ((r, c - 1), (r, c + 1))):
                if free[a] and free[b]:
                    for p, q in ((a, b), (b, a)):
                        new = ds[p] + 2 * grid.resolution + dg[q]
                        if new < best[2]:
                            best = ((r, c), ds[goal], new)
    if best[0] is None:
        raise ValueError("no wall cell between two corridors shortens the path")
    return best  # type: ignore[return-value]


def _save(fig: Any, path: str | Path) -> Path:
    with atomic_output(path, suffixes=IMAGE_SUFFIXES, what="image") as tmp:
        fig.savefig(tmp)
    plt.close(fig)
    return Path(path)


def convergence_figure(res: dict, path: str | Path) -> Path:
    """Rounds to rest vs D, tau_max, B and loss p, with the derived bounds (``res`` from bench_dynamic)."""
    fig, axes = plt.subplots(1, 4, figsize=(15, 3.8), dpi=130)
    a = axes[0]
    D = np.array(res["depth"]["D"])
    a.plot(D, res["depth"]["rounds"], "o", label="synchronous, measured")
    a.plot(D, D + 1, "k--", lw=1, label="bound D + 1")
    a.set_xlabel("depth D of the shortest-path tree")
    a.set_ylabel("rounds until at rest")
    a.set_title("synchronous, x(0) = inf", fontsize=9)
    a.set_xscale("log")
    a.set_yscale("log")
    a.legend(fontsize=8)
    a = axes[1]
    r = res["delay"]
    tau = np.array(r["tau"])
    a.errorbar(tau, r["uniform_mean"], yerr=[np.subtract(r["uniform_mean"], r["uniform_min"]),
                                              np.subtract(r["uniform_max"], r["uniform_mean"])],
               fmt="o-", capsize=3, label="uniform delays 0..tau (mean, min-max)")
    a.plot(tau, r["fixed"], "s-", label="every message tau old")
    a.plot(tau, (tau + 1) * (r["D"] + 1), "k--", lw=1, label="bound (tau+1)(D+1)")
    a.set_xlabel("max delay tau_max (rounds)")
    a.set_title(f"delays, maze D = {r['D']}", fontsize=9)
    a.legend(fontsize=8)
    a = axes[2]
    r = res["gap"]
    B = np.array(r["B"])
    a.plot(B, r["p_half"], "o-", label="active w.p. 1/2 + forced at gap B")
    a.plot(B, r["p_zero"], "s-", label="active exactly every B rounds")
    a.plot(B, B * (r["D"] + 1), "k--", lw=1, label="bound B (D+1)")
    a.set_xlabel("max activation gap B")
    a.set_title(f"asynchronous, maze D = {r['D']}", fontsize=9)
    a.legend(fontsize=8)
    a = axes[3]
    r = res["loss"]
    p = np.array(r["p"])
    a.errorbar(p, r["mean"], yerr=[np.subtract(r["mean"], r["min"]), np.subtract(r["max"], r["mean"])],
               fmt="o-", capsize=3, label="measured (mean, min-max)")
    a.plot(p, r["D"] / (1 - p), "k:", lw=1, label="D / (1 - p): one chain, mean")
    a.set_xlabel("message loss probability p")
    a.set_title(f"lossy links, maze D = {r['D']}\n(no worst-case bound)", fontsize=9)
    a.set_yscale("log")
    a.legend(fontsize=8)
    for a in axes:
        a.grid(alpha=0.3)
    fig.suptitle("Discrete BMC: rounds until the network is at rest (exact distances, nothing left in flight)",
                 fontsize=10)
    fig.tight_layout()
    return _save(fig, path)


def rising_value_figure(res: dict, path: str | Path) -> Path:
    """Re-convergence after a destination disappears behind a heavy edge: BMC vs the poisoning remedy."""
    r = res["rising"]
    ratio = np.array(r["ratio"])
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), dpi=130)
    a = axes[0]
    a.plot(ratio, r["bmc"], "o-", label="BMC (rising value)")
    a.plot(ratio, r["poison"], "s-", label="BMC + poisoning remedy")
    a.plot(ratio, ratio, "k--", lw=1, label="shortfall / w_min")
    a.plot(ratio, r["bound"], "k:", lw=1, label="derived bound (tau+B) K + tau + 1")
    a.set_xscale("log")
    a.set_yscale("log")
    a.set_xlabel("shortfall / w_min  (heavy edge W / small weight)")
    a.set_ylabel("rounds to re-converge")
    a.set_title(f"remove a destination: {r['m']} unit edges behind an edge of weight W", fontsize=9)
    a.legend(fontsize=8)
    a.grid(alpha=0.3)
    a = axes[1]
    b = res["bellman_ford"]
    a.plot(b["rounds"], b["bmc_err"], "-", label="BMC x_i <- min_j(x_j + w_ij)")
    a.plot(b["rounds"], b["bf_err"], "-", label="classical Bellman-Ford x_i <- min(x_i, ...)")
    a.set_xlabel("rounds after the weight increase")
    a.set_ylabel("max |x - d|  (d: Dijkstra on the new graph)")
    a.set_yscale("symlog", linthresh=1e-3)
    a.set_title(b["title"], fontsize=9)
    a.legend(fontsize=8)
    a.grid(alpha=0.3)
    fig.tight_layout()
    return _save(fig, path)


def reconvergence_figure(res: dict, path: str | Path) -> Path:
    """Rounds to re-converge after each kind of change on a maze, with and without the remedy."""
    r = res["changes"]
    kinds = list(r["kinds"])
    x = np.arange(len(kinds))
    fig, ax = plt.subplots(figsize=(9, 4), dpi=130)
    for k, (key, label) in enumerate((("bmc", "BMC"), ("poison", "BMC + poisoning"),
                                      ("delay", "BMC, delays <= 3"), ("loss", "BMC, loss 0.3"))):
        ax.bar(x + (k - 1.5) * 0.2, r[key], width=0.2, label=label)
    ax.set_xticks(x, kinds, rotation=15, fontsize=8)
    ax.set_ylabel("rounds to re-converge")
    ax.set_yscale("log")
    ax.set_title(f"re-convergence after a change, {r['maze']} maze (D = {r['D']})")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, axis="y")
    fig.tight_layout()
    return _save(fig, path)


def noise_figure(res: dict, path: str | Path) -> Path:
    """Ultimate error under additive noise on received values vs the bound delta d / w_min."""
    r = res["noise"]
    d = np.array(r["delta"])
    fig, ax = plt.subplots(figsize=(5.5, 4), dpi=130)
    ax.plot(d, r["max_err"], "o-", label="max |x - d| over 500 rounds after entry")
    ax.plot(d, r["max_rel"], "s-", label="max |x - d| / d")
    ax.plot(d, d / r["w_min"], "k--", lw=1, label="bound on |x - d| / d: delta / w_min")
    ax.plot(d, d * r["d_max"] / r["w_min"], "k:", lw=1, label="bound on max |x - d|: delta d_max / w_min")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("noise amplitude delta")
    ax.set_title(f"noisy links, maze (w_min = {r['w_min']:g}, d_max = {r['d_max']:.0f})")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    return _save(fig, path)


def _frame(ax: Any, net: Any, start: tuple[int, int], door: tuple[int, int], note: str, vmax: float) -> None:
    x = net.states.astype(float)
    free = net.model.free
    img = np.ma.masked_where(~np.isfinite(x) | ~free, x)
    ax.clear()
    cmap = plt.get_cmap("viridis").with_extremes(bad="white")
    ax.imshow(np.where(free, 1.0, 0.0), cmap="gray", vmin=0, vmax=1, interpolation="nearest")
    ax.imshow(img, cmap=cmap, vmin=0, vmax=vmax, interpolation="nearest")
    ax.imshow(np.ma.masked_where(free, np.zeros_like(x)), cmap="gray", vmin=0, vmax=1, interpolation="nearest")
    f = net.field()
    for g in np.argwhere(net.leaders):
        ax.plot(g[1], g[0], "r*", ms=12)
    ax.plot(start[1], start[0], "wo", ms=7, mec="k")
    ax.add_patch(plt.Rectangle((door[1] - 0.5, door[0] - 0.5), 1, 1, fill=False, ec="orange", lw=2))
    try:
        p = np.array(f.path(start))
        ax.plot(p[:, 1], p[:, 0], "-", color="red", lw=2)
        length = f.distance(start)
        txt = f"path length {length:.2f}"
    except Exception:  # noqa: BLE001 - the field is still a wave: no path yet
        txt = "no consistent path yet (the field is re-converging)"
    ax.set_title(f"round {net.round} (t = {net.time:.4g} s): {note}\n{txt}", fontsize=9)
    if not hasattr(ax, "_bmc_cbar"):
        from ._frames import length_unit

        sm = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(0, vmax))
        ax._bmc_cbar = ax.figure.colorbar(sm, ax=ax, fraction=0.046, pad=0.02,
                                          label=f"state x_i: distance [{length_unit(net.model)}]")
    ax.set_xticks([])
    ax.set_yticks([])


def door_video(grid: Any, start: tuple[int, int], goal: tuple[int, int], path: str | Path,
               strip: str | Path | None = None, frames_per_phase: int = 40, fps: int = 12,
               **comm: Any) -> dict:
    """A GIF/MP4 of a maze in which a wall opens (a door) and later closes; the field and path re-converge.

    Phases: converge from x(0) = inf, open the door (the best shortcut, :func:`find_door`), re-converge,
    close it again, re-converge (the rising-value transient is visible behind the closed door). ``strip``
    writes a PNG of six key frames. ``comm`` is passed to ``Consensus`` (e.g. ``faults=bm.Faults(...)``).
    Returns the rounds each phase took.
    """
    from ..consensus import Consensus
    from ..solve import solve
    from ._frames import write_video

    door, old, new = find_door(grid, start, goal)
    net = Consensus(grid, goal, **comm)
    fig, ax = plt.subplots(figsize=(5.6, 6.0), dpi=90)
    frames, keys, phases = [], [], {}
    d0 = solve(grid, goal).distances
    vmax = float(d0[np.isfinite(d0)].max())

    def grab(note: str, key: bool = False) -> None:
        _frame(ax, net, start, door, note, vmax)
        fig.canvas.draw()
        img = np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()
        frames.append(img)
        if key:
            keys.append(img)

    def phase(name: str, note: str) -> None:
        first = net.round
        grab(note, key=True)
        k0 = len(frames)
        while net.round - first < 50 * grid.n_free:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                net.run_until_converged(max_rounds=step)
            grab(note)
            if net.converged:
                break
        phases[name] = net.round - first
        keys.append(frames[(k0 + len(frames)) // 2])
        grab(note + " - converged", key=True)
        for _ in range(fps // 2):
            frames.append(frames[-1])

    # one frame every few rounds so each phase spans ~frames_per_phase frames
    step = max(1, int(net.round_bound()["depth"]) // frames_per_phase)
    phase("converge", "converging from x(0) = inf")
    net.unblock([door])
    phase("door_open", f"door {door} opened")
    net.block([door])
    phase("door_closed", f"door {door} closed again (rising value behind it)")
    plt.close(fig)
    out = Path(path)
    # every GIF frame lasts 1 / fps s (milliseconds in the file), an MP4 plays at fps
    write_video(frames, out, fps)
    if strip is not None:
        ncol = 3
        nrow = -(-len(keys) // ncol)
        fig, axes = plt.subplots(nrow, ncol, figsize=(4.2 * ncol, 4.5 * nrow), dpi=100)
        for a in np.ravel(axes)[len(keys):]:
            a.set_axis_off()
        for a, k in zip(np.ravel(axes), keys, strict=False):
            a.imshow(k)
            a.set_axis_off()
        fig.tight_layout()
        _save(fig, strip)
    return {"door": door, "old_length": float(old), "new_length": float(new), "rounds": phases,
            "frames": len(frames)}
