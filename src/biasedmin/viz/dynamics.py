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
    """Rounds to rest vs D, tau_max, B and loss p, with the derived bounds (``res`` from bench_dynamic).

    Every panel carries its own axis labels and a letter (a-d) with what it varies."""
    fig, axes = plt.subplots(1, 4, figsize=(16, 4.2), dpi=130)
    a = axes[0]
    D = np.array(res["depth"]["D"])
    a.plot(D, res["depth"]["rounds"], "o", label="synchronous, measured")
    a.plot(D, D + 1, "k--", lw=1, label=r"bound $D + 1$")
    a.set_xlabel(r"depth $D$ of the shortest-path tree")
    a.set_title(r"(a) synchronous, $x(0) = \infty$")
    a.set_xscale("log")
    a.set_yscale("log")
    a = axes[1]
    r = res["delay"]
    tau = np.array(r["tau"])
    a.errorbar(tau, r["uniform_mean"], yerr=[np.subtract(r["uniform_mean"], r["uniform_min"]),
                                              np.subtract(r["uniform_max"], r["uniform_mean"])],
               fmt="o-", capsize=3, label=r"uniform delays $0..\tau_{\max}$ (mean, min-max)")
    a.plot(tau, r["fixed"], "s-", label=r"every message $\tau_{\max}$ old")
    a.plot(tau, (tau + 1) * (r["D"] + 1), "k--", lw=1, label=r"bound $(\tau_{\max}+1)(D+1)$")
    a.set_xlabel(r"max delay $\tau_{\max}$ (rounds)")
    a.set_title(f"(b) delays, maze $D = {r['D']}$")
    a = axes[2]
    r = res["gap"]
    B = np.array(r["B"])
    a.plot(B, r["p_half"], "o-", label=r"active w.p. $1/2$, forced at gap $B$")
    a.plot(B, r["p_zero"], "s-", label=r"active exactly every $B$ rounds")
    a.plot(B, B * (r["D"] + 1), "k--", lw=1, label=r"bound $B(D+1)$")
    a.set_xlabel(r"max activation gap $B$ (rounds)")
    a.set_title(f"(c) asynchronous, maze $D = {r['D']}$")
    a = axes[3]
    r = res["loss"]
    p = np.array(r["p"])
    a.errorbar(p, r["mean"], yerr=[np.subtract(r["mean"], r["min"]), np.subtract(r["max"], r["mean"])],
               fmt="o-", capsize=3, label="measured (mean, min-max)")
    a.plot(p, r["D"] / (1 - p), "k:", lw=1, label=r"$D / (1 - p)$: one chain, mean")
    a.set_xlabel(r"message loss probability $p$")
    a.set_title(f"(d) lossy links, maze $D = {r['D']}$\n(no worst-case bound)")
    a.set_yscale("log")
    for a in axes:
        a.set_ylabel("rounds until at rest")
        a.title.set_fontsize(10)
        a.legend(fontsize=8)
        a.grid(alpha=0.3)
    fig.suptitle("Discrete BMC: rounds until the network is at rest (exact distances, nothing left in flight)",
                 fontsize=11)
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
    a.plot(ratio, ratio, "k--", lw=1, label=r"shortfall$\,/\,w_{\min}$")
    a.plot(ratio, r["bound"], "k:", lw=1, label=r"derived bound $(\tau + B) K + \tau + 1$")
    a.set_xscale("log")
    a.set_yscale("log")
    a.set_xlabel(r"shortfall$\,/\,w_{\min}$  (heavy edge $W$ / small weight)")
    a.set_ylabel("rounds to re-converge")
    a.set_title(f"(a) remove a destination: {r['m']} unit edges behind an edge of weight $W$", fontsize=10)
    a.legend(fontsize=8)
    a.grid(alpha=0.3)
    a = axes[1]
    b = res["bellman_ford"]
    a.plot(b["rounds"], b["bmc_err"], "-", label=r"BMC $x_i \leftarrow \min_j (x_j + w_{ij})$")
    a.plot(b["rounds"], b["bf_err"], "-", label=r"classical Bellman-Ford $x_i \leftarrow \min(x_i, \ldots)$")
    a.set_xlabel("rounds after the weight increase")
    a.set_ylabel(r"$\mathrm{max}_i |x_i - d_i|$  ($d$: Dijkstra on the new graph)")
    a.set_yscale("symlog", linthresh=1e-3)
    a.set_title("(b) " + b["title"], fontsize=10)
    a.legend(fontsize=8)
    a.grid(alpha=0.3)
    fig.tight_layout()
    return _save(fig, path)


def reconvergence_figure(res: dict, path: str | Path) -> Path:
    """Rounds to re-converge after each kind of change on a maze, with and without the remedy.

    A change that cuts cells off from every destination (``res["changes"]["cut_off"]``) is a disconnection,
    not a recovery: its bars are hatched, its label says how many cells it cut off, and the bar is the
    rounds until the cells that still reach a destination are at rest."""
    r = res["changes"]
    kinds = list(r["kinds"])
    cut = list(r.get("cut_off", [0] * len(kinds)))
    x = np.arange(len(kinds))
    fig, ax = plt.subplots(figsize=(10, 4.6), dpi=130)
    for k, (key, label) in enumerate((("bmc", "BMC"), ("poison", "BMC + poisoning"),
                                      ("delay", r"BMC, delays $\leq 3$"), ("loss", r"BMC, loss $p = 0.3$"))):
        bars = ax.bar(x + (k - 1.5) * 0.2, r[key], width=0.2, label=label)
        for b, c in zip(bars, cut, strict=True):
            if c:
                b.set_hatch("///")
                b.set_edgecolor("black")
    labels = [f"{name}\nDISCONNECTS {c} cells" if c else name for name, c in zip(kinds, cut, strict=True)]
    ax.set_xticks(x, labels, rotation=0, fontsize=8)
    ax.set_ylabel("rounds to re-converge")
    ax.set_yscale("log")
    ax.set_title(f"re-convergence after a change, {r['maze']} maze ($D = {r['D']}$); hatched: a disconnection "
                 "(rounds until the cells that still reach the goal are at rest)", fontsize=9)
    top = max(max(r[k]) for k in ("bmc", "poison", "delay", "loss"))
    ax.set_ylim(top=top * 12)  # room for the legend above the bars
    ax.legend(fontsize=8, ncol=4, loc="upper center")
    ax.grid(alpha=0.3, axis="y")
    fig.tight_layout()
    return _save(fig, path)


def noise_figure(res: dict, path: str | Path) -> Path:
    """Ultimate error under additive noise on received values vs the bound delta d / w_min."""
    r = res["noise"]
    d = np.array(r["delta"])
    fig, ax = plt.subplots(figsize=(6, 4.4), dpi=130)
    ax.plot(d, r["max_err"], "o-", label=r"$\mathrm{max}_i |x_i - d_i|$ over 500 rounds after entry")
    ax.plot(d, r["max_rel"], "s-", label=r"$\mathrm{max}_i |x_i - d_i| / d_i$")
    ax.plot(d, d / r["w_min"], "k--", lw=1, label=r"bound on $|x_i - d_i| / d_i$: $\delta / w_{\min}$")
    ax.plot(d, d * r["d_max"] / r["w_min"], "k:", lw=1,
            label=r"bound on $\mathrm{max}_i |x_i - d_i|$: $\delta\, d_{\max} / w_{\min}$")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(r"noise amplitude $\delta$ (received values get $U(-\delta, \delta)$)")
    ax.set_ylabel(r"ultimate error (absolute, or relative to $d_i$)")
    ax.set_title(f"noisy links, maze ($w_{{\\min}} = {r['w_min']:g}$, $d_{{\\max}} = {r['d_max']:.0f}$)",
                 fontsize=10)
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


_WALL_RGB = (0.16, 0.16, 0.16)
_INF_RGB = (0.95, 0.90, 0.77)


def _path_of(net: Any, start: tuple[int, int]) -> tuple[np.ndarray | None, str]:
    """The start's path on the current states and its length note (none while the field is still a wave)."""
    try:
        f = net.field()
        return np.array(f.path(start)), f"path length {f.distance(start):.2f}"
    except Exception:  # noqa: BLE001 - the field is still a wave: no path yet
        return None, "no consistent path yet"


def _strip(snaps: list[dict], grid: Any, start: tuple[int, int], door: tuple[int, int], vmax: float,
           out: str | Path) -> Path:
    """The door strip: one column per phase (converge, door opened, door closed), re-converging above and at
    rest below, one shared colour bar, the path drawn thick with a white outline."""
    from matplotlib import patheffects

    from ._frames import length_unit

    cmap = plt.get_cmap("viridis")
    nrow = 2  # snaps come in pairs: (re-converging, at rest) per phase
    ncol = -(-len(snaps) // nrow)
    fig, axes = plt.subplots(nrow, ncol, figsize=(4.3 * ncol + 1.2, 4.6 * nrow + 0.8), dpi=110, squeeze=False)
    for k in range(len(snaps), nrow * ncol):
        axes[k % nrow, k // nrow].set_axis_off()
    outline = [patheffects.Stroke(linewidth=5.5, foreground="white"), patheffects.Normal()]
    for k, snap in enumerate(snaps):
        ax = axes[k % nrow, k // nrow]
        free = snap["free"]
        x = snap["x"]
        fin = free & np.isfinite(x)
        rgb = cmap(np.clip(np.where(fin, x, 0.0) / vmax, 0.0, 1.0))[..., :3]
        rgb[free & ~fin] = _INF_RGB  # not reached (x = inf)
        rgb[~free] = _WALL_RGB
        ax.imshow(rgb, interpolation="nearest")
        if snap["path"] is not None:
            p = snap["path"]
            ax.plot(p[:, 1], p[:, 0], "-", color="red", lw=3, path_effects=outline, label="path from the start")
        for g in np.argwhere(snap["leaders"]):
            ax.plot(g[1], g[0], "*", color="orange", mec="k", ms=16)
        ax.plot(start[1], start[0], "s", color="red", mec="white", mew=1.5, ms=9)
        ax.add_patch(plt.Rectangle((door[1] - 1.0, door[0] - 1.0), 2, 2, fill=False, ec="magenta", lw=3))
        ax.set_title(f"{snap['note']}\nround {snap['round']}: {snap['txt']}", fontsize=11)
        ax.set_xticks([])
        ax.set_yticks([])
    fig.subplots_adjust(left=0.02, right=0.88, top=0.86, bottom=0.03, wspace=0.06, hspace=0.22)
    cax = fig.add_axes((0.9, 0.1, 0.02, 0.72))
    sm = plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(0, vmax))
    fig.colorbar(sm, cax=cax, label=f"state $x_i$: distance [{length_unit(grid)}]")
    fig.suptitle("A door opens and closes: the field and the path re-converge\n(magenta square: the door; "
                 "star: the goal; red square: the start; dark: walls; pale: not reached, x = inf)", fontsize=12)
    return _save(fig, out)


def door_video(grid: Any, start: tuple[int, int], goal: tuple[int, int], path: str | Path,
               strip: str | Path | None = None, frames_per_phase: int = 40, fps: int = 12,
               **comm: Any) -> dict:
    """A GIF/MP4 of a maze in which a wall opens (a door) and later closes; the field and path re-converge.

    Phases: converge from x(0) = inf, open the door (the best shortcut, :func:`find_door`), re-converge,
    close it again, re-converge (the rising-value transient is visible behind the closed door). ``strip``
    writes a PNG of six panels, two per phase (mid-way through the re-convergence, and at rest), with one
    shared colour bar. ``comm`` is passed to ``Consensus`` (e.g. ``faults=bm.Faults(...)``).
    Returns the rounds each phase took.
    """
    from ..consensus import Consensus
    from ..solve import solve
    from ._frames import write_video

    door, old, new = find_door(grid, start, goal)
    net = Consensus(grid, goal, **comm)
    fig, ax = plt.subplots(figsize=(5.6, 6.0), dpi=90)
    frames, snaps, keys, phases = [], [], [], {}
    d0 = solve(grid, goal).distances
    vmax = float(d0[np.isfinite(d0)].max())

    def grab(note: str) -> None:
        _frame(ax, net, start, door, note, vmax)
        fig.canvas.draw()
        frames.append(np.asarray(fig.canvas.buffer_rgba())[..., :3].copy())
        p, txt = _path_of(net, start)
        snaps.append({"x": net.states.astype(float), "free": net.model.free.copy(), "leaders": net.leaders,
                      "path": p, "txt": txt, "round": net.round, "note": note})

    def phase(name: str, note: str) -> None:
        first = net.round
        grab(note)
        k0 = len(snaps)
        while net.round - first < 50 * grid.n_free:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                net.run_until_converged(max_rounds=step)
            grab(note)
            if net.converged:
                break
        phases[name] = net.round - first
        keys.append(snaps[(k0 - 1 + len(snaps) - 1) // 2])  # half-way between the phase's first and last grab
        grab(note + " - converged")
        keys.append(snaps[-1])
        for _ in range(fps // 2):
            frames.append(frames[-1])

    # one frame every few rounds so each phase spans ~frames_per_phase frames
    step = max(1, int(net.round_bound()["depth"]) // frames_per_phase)
    phase("converge", "converging from x(0) = inf")
    net.unblock([door])
    phase("door_open", f"door {door} opened")
    net.block([door])
    phase("door_closed", f"door {door} closed again")
    plt.close(fig)
    out = Path(path)
    # every GIF frame lasts 1 / fps s (milliseconds in the file), an MP4 plays at fps
    write_video(frames, out, fps)
    if strip is not None:
        _strip(keys, grid, start, door, vmax, strip)
    return {"door": door, "old_length": float(old), "new_length": float(new), "rounds": phases,
            "frames": len(frames), "strip_panels": len(keys)}
