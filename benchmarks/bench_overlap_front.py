"""Where the open maps' revisits come from, and the trade-off between T and overlap (issue 18's open-map target).

The open target asks T <= 0.90 x plain greedy's T and overlap <= 5 %. On the 0.05 m turtlebot3 ROS map and the
MovingAI arena2 map the default plans meet T and miss the overlap. Two studies:

``--revisits``: the default plan's revisit moves (tool 1: every move into a visited cell, ``moves - (|R| - 1)``)
in maximal runs, sorted into

- *dead ends*: runs that start by reversing the last move (the walk went into a pocket or a notch of the wall
  and came out the way it went in);
- *short runs*: the other runs of 1-2 moves, split by the axis of the move that first entered the cell:
  the same axis (``lane overlap``: a U-turn that steps through the previous lane's end, a lane whose end a
  transit covered first, two lanes meeting end to end at a seam or a staircase wall) or across it (``lane
  crossing an earlier pass``: a lane that crosses the cell of an earlier transit or lane walked at right
  angles through cells not swept yet);
- *transits*: the other runs of 3 moves or more, split into the shortest path's moves between the run's two
  ends (``shortest``: the lane order's price) and the moves beyond it (``detour``: taken for fewer turns);

with a figure per map (revisited cells coloured by the kind of their first revisit), and the forced revisits of
:func:`biasedmin.coverage.forced.forced_revisits` beside them.

``--front``: the plans the planner makes when a quarter turn is priced ``k`` times its true cost
(``CoverageConfig(turn_rate=0.52 / k)``: the planner then minimises moves + k x the true turns' time, a weighted
sum of the two parts of T), each scored by the true T and overlap recomputed from the path
(:func:`biasedmin.coverage_metrics` at the default figures): the Pareto front of T against overlap, the least T
with overlap <= 5 %, and a figure; ``--round-weights``: the same with LP rounding on (``CoverageConfig.lp_round``:
10-60 s a plan, over the budget), ``--caps``: the LP bound on T of every walk within each overlap cap
(:func:`biasedmin.coverage.lp_bound.lp_time_bound`) drawn beside them.

``--passes``: the default plan, then the planner's own passes (reorder and shortcuts, no allowance) with the turns
priced ``k`` in their objective, a chain of prices in turn (``0.5>1``: 0.5, then the true 1), scored by the true T.

Usage::

    PYTHONPATH=src MPLBACKEND=Agg python benchmarks/bench_overlap_front.py --revisits [--out DIR]
    PYTHONPATH=src MPLBACKEND=Agg python benchmarks/bench_overlap_front.py --front [--weights 0.25,0.5,1,2,4] \
        [--round-weights 0.5,1] [--caps none,0.05] [--only turtlebot3]
    PYTHONPATH=src MPLBACKEND=Agg python benchmarks/bench_overlap_front.py --passes 1,0.5,0.5>1,0.2>0.4>1
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections import deque
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_coverage as bc  # noqa: E402

import biasedmin as bm  # noqa: E402

KINDS = ("dead end (walked back)", "lane overlap", "lane crossing an earlier pass", "transit (shortest)",
         "transit (detour)")
COLOURS = ("#d62728", "#ff7f0e", "#e6c700", "#1f77b4", "#9467bd")
WEIGHTS = (0.25, 0.5, 0.75, 1.0, 1.5, 2.0, 3.0, 4.0)


def the_maps() -> list[tuple[str, bm.GridMap, tuple[int, int]]]:
    """The two open maps that miss the overlap target: (name, grid, start), as the benchmark plans them."""
    out = [(n, g, s) for n, k, g, s, _ in bc.maps(quick=True) if n.startswith("turtlebot3")]
    out += [(n, g, s) for n, k, g, s in bc.big_maps(5000) if "arena2" in n]
    return out


def _slug(name: str) -> str:
    """A file name's part for a map: "turtlebot3", "arena2"."""
    return "turtlebot3" if name.startswith("turtlebot3") else name.split()[1].removesuffix(".map")


def _bfs(reach: np.ndarray, a: int, b: int) -> int:
    """Moves of a shortest 4-connected path from flat cell ``a`` to ``b`` over ``reach`` (ties do not matter)."""
    rows, cols = reach.shape
    flat = reach.ravel()
    dist = {a: 0}
    q = deque([a])
    while q:
        u = q.popleft()
        if u == b:
            return dist[u]
        r, c = divmod(u, cols)
        for v, ok in ((u - cols, r > 0), (u + cols, r < rows - 1), (u - 1, c > 0), (u + 1, c < cols - 1)):
            if ok and flat[v] and v not in dist:
                dist[v] = dist[u] + 1
                q.append(v)
    raise ValueError("unreachable")


def classify(path: np.ndarray, reach: np.ndarray) -> tuple[dict, np.ndarray]:
    """The revisit moves of ``path`` ((n, 2) cells, unit moves) by kind (:data:`KINDS`): moves per kind, and a
    map-shaped int array, the kind (index + 1) of each cell's first revisit (0: never revisited)."""
    rows, cols = reach.shape
    f = path[:, 0] * cols + path[:, 1]
    seen = np.zeros(rows * cols, dtype=bool)
    seen[f[0]] = True
    new = np.zeros(f.size, dtype=bool)
    new[0] = True
    for i in range(1, f.size):
        new[i] = not seen[f[i]]
        seen[f[i]] = True
    # the axis (0: along a row, 1: along a column) of the move that first entered each cell (the start: its exit)
    step = np.abs(np.diff(f))
    axis_in = np.concatenate([[step[0] != 1], step != 1]).astype(np.int64)
    first_axis = np.full(rows * cols, -1, dtype=np.int64)
    first_axis[f[new]] = axis_in[new]
    counts = dict.fromkeys(KINDS, 0)
    runs = dict.fromkeys(KINDS, 0)
    kind_of = np.zeros(rows * cols, dtype=np.int64)
    i = 1
    while i < f.size:
        if new[i]:
            i += 1
            continue
        j = i
        while j + 1 < f.size and not new[j + 1]:
            j += 1
        cells = f[i:j + 1]
        n = j - i + 1
        back = i >= 2 and f[i] == f[i - 2]  # the run starts by walking back the way the last move came
        if back:
            parts = {KINDS[0]: n}
        elif n <= 2:
            cross = bool((first_axis[cells] != axis_in[i:j + 1]).any())
            parts = {"lane crossing an earlier pass" if cross else "lane overlap": n}
        else:
            short = _bfs(reach, int(f[i - 1]), int(f[j + 1])) - 1 if j + 1 < f.size else 0
            parts = {"transit (shortest)": short, "transit (detour)": n - short}
        for k, m in parts.items():
            counts[k] += m
            runs[k] += m > 0
        first = max(parts, key=parts.get)
        fresh = cells[kind_of[cells] == 0]
        kind_of[fresh] = KINDS.index(first) + 1
        i = j + 1
    return {"moves": counts, "runs": runs}, kind_of.reshape(rows, cols)


def revisit_figure(name: str, grid: bm.GridMap, reach: np.ndarray, path: np.ndarray, kind_of: np.ndarray,
                   counts: dict, out: Path) -> Path:
    """A PNG of the map: obstacles dark, the path thin, each revisited cell coloured by its first revisit's
    kind (legend with the moves of each kind)."""
    import matplotlib.pyplot as plt
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    rows, cols = reach.shape
    fig, ax = plt.subplots(figsize=(min(16, 4 + cols / 18), min(14, 2 + rows / 18)), dpi=110)
    ax.imshow(np.where(reach, 1.0, 0.25), cmap="gray", vmin=0, vmax=1, interpolation="nearest")
    ax.plot(path[:, 1], path[:, 0], color="#7f7f7f", lw=0.4, alpha=0.6)
    shown = np.ma.masked_where(kind_of == 0, kind_of - 1)
    ax.imshow(shown, cmap=ListedColormap(COLOURS), vmin=-0.5, vmax=len(KINDS) - 0.5, interpolation="nearest")
    n_rev = sum(counts["moves"].values())
    handles = [Patch(color=c, label=f"{k}: {counts['moves'][k]} moves in {counts['runs'][k]} runs")
               for k, c in zip(KINDS, COLOURS, strict=True)]
    handles.append(Patch(color="#7f7f7f", label="the path"))
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, title="revisits")
    ax.set_title(f"{name}: {n_rev} revisit moves ({100 * n_rev / int(reach.sum()):.2f} % of |R|), "
                 f"cells by their first revisit", fontsize=9)
    ax.set_xlabel("column [cells]")
    ax.set_ylabel("row [cells]")
    dest = out / f"revisits_{_slug(name)}.png"
    fig.savefig(dest, bbox_inches="tight")
    plt.close(fig)
    return dest


def revisit_study(out: Path) -> str:
    """The table of :func:`classify` on each map's default plan (checked: the kinds add up to the metrics'
    revisit moves) with the forced revisits, the figures written under ``out``."""
    from biasedmin.coverage.forced import forced_revisits

    lines = ["| map (plan kept) | \\|R\\| | revisit moves (overlap) | " + " | ".join(KINDS) + " | forced |",
             "|---|---|---|" + "---|" * len(KINDS) + "---|"]
    for name, grid, start in the_maps():
        plan = bm.cover(grid, start)
        reach = bc.reachable(grid.free, start)
        path = plan.path_array
        counts, kind_of = classify(path, reach)
        m = bm.coverage_metrics(grid, path, reachable=reach)
        n_rev = sum(counts["moves"].values())
        assert n_rev == m["moves"] - (m["n_reachable"] - 1), "the kinds miss revisit moves"
        dest = revisit_figure(name, grid, reach, path, kind_of, counts, out)
        cells = " | ".join(f"{counts['moves'][k]} ({counts['runs'][k]})" for k in KINDS)
        lines.append(f"| {name} ({plan.metrics['planner']}) | {m['n_reachable']} | {n_rev} "
                     f"({100 * m['overlap']:.2f} %) | {cells} | {forced_revisits(reach, start)} |")
        print(lines[-1], "->", dest, flush=True)
    return "\n".join(lines)


def _children() -> float:
    """Process time [s] of this process's finished children (the LP solves' forks)."""
    import resource

    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def sweep(grid: bm.GridMap, start: tuple[int, int], reach: np.ndarray, tg: float, weights: tuple[float, ...],
          lp_round: int = 0) -> list[tuple]:
    """The plans made with a quarter turn priced ``k`` x its true time for each ``k`` of ``weights`` (with LP
    rounding on up to ``lp_round`` cells; 0: off, the default), each checked complete and legal and scored by the
    true T (over greedy's ``tg``) and overlap recomputed from the path: (k, T / greedy, overlap, moves, quarter
    turns, wall [s], (parent, children) process time [s], load)."""
    pts = []
    for k in weights:
        cfg = bm.CoverageConfig(turn_rate=0.52 / k, lp_round=lp_round)
        c0, k0, t0 = time.process_time(), _children(), time.perf_counter()
        plan = bm.cover(grid, start, config=cfg)
        cpu, wall = (time.process_time() - c0, _children() - k0), time.perf_counter() - t0
        path = plan.path_array
        m = bm.coverage_metrics(grid, path, reachable=reach)  # the default figures: the true T
        assert m["coverage_ratio"] == 1.0 and np.abs(np.diff(path, axis=0)).sum(1).max() == 1, "not a coverage walk"
        pts.append((k, m["time_s"] / tg, m["overlap"], m["moves"], m["rotation_rad"] / (np.pi / 2), wall, cpu,
                    os.getloadavg()[0]))
    return pts


def cap_bounds(grid: bm.GridMap, start: tuple[int, int], tg: float, caps: tuple[float, ...],
               limit: float = 300.0) -> list[tuple]:
    """The LP bound (:func:`biasedmin.coverage.lp_bound.lp_time_bound`) on T of every complete walk of overlap
    <= each cap of ``caps`` (None: no cap), over greedy's ``tg``: (cap, bound or nan, seconds, status)."""
    from biasedmin.coverage.lp_bound import lp_time_bound

    out = []
    for c in caps:
        b = lp_time_bound(grid, start, max_overlap=c, time_limit=limit)
        out.append((c, b.t_lb / tg if b.optimal else float("nan"), b.seconds, b.status))
    return out


def front(weights: tuple[float, ...], out: Path, round_weights: tuple[float, ...] = (), caps: tuple = (),
          only: str = "") -> str:
    """The Pareto front of T against overlap on each map (or the one whose name holds ``only``): the plans of
    :func:`sweep` at the turn prices ``weights`` (the default config) and ``round_weights`` (LP rounding on), the
    LP bounds at ``caps``; a table and a figure under ``out``."""
    import matplotlib.pyplot as plt

    lines = ["| map | plans | turn price k | T / greedy | overlap | moves | quarter turns | on the front | "
             "planning [s] (process: parent + children) | load |", "|---|---|---|---|---|---|---|---|---|---|"]
    todo = [m for m in the_maps() if only in m[0]]
    fig, axes = plt.subplots(1, len(todo), figsize=(6 * len(todo), 4.6), dpi=110, squeeze=False)
    for ax, (name, grid, start) in zip(axes[0], todo, strict=True):
        reach = bc.reachable(grid.free, start)
        tg = bm.coverage_metrics(grid, bc.greedy_bfs(grid, start), reachable=reach)["time_s"]
        series = [("default config", sweep(grid, start, reach, tg, weights))]
        if round_weights:
            series.append(("LP rounding on", sweep(grid, start, reach, tg, round_weights, 10 ** 6)))
        every = [p for _, pts in series for p in pts]
        for label, pts in series:
            for p in pts:
                on = not any(q[1] <= p[1] and q[2] <= p[2] and (q[1], q[2]) != (p[1], p[2]) for q in every)
                lines.append(f"| {name} | {label} | {p[0]:g} | {p[1]:.4f} | {100 * p[2]:.2f} % | {p[3]} | {p[4]:.0f} "
                             f"| {'yes' if on else ''} | {p[5]:.2f} ({p[6][0]:.2f} + {p[6][1]:.2f}) | {p[7]:.1f} |")
                print(lines[-1], flush=True)
            pts = sorted(pts, key=lambda p: p[2])
            ax.plot([100 * p[2] for p in pts], [p[1] for p in pts], "o" if label.startswith("default") else "^",
                    label=f"{label}, turn price k (labels)")
            for p in pts:
                ax.annotate(f"{p[0]:g}", (100 * p[2], p[1]), fontsize=6, xytext=(3, 2), textcoords="offset points")
        ok = [p for p in every if p[2] <= 0.05]
        best = min(ok, key=lambda p: p[1]) if ok else None
        default = [p for p in series[0][1] if p[0] == 1.0]
        lines.append(f"| {name} | least T with overlap <= 5 % | {'-' if best is None else f'{best[0]:g}'} | "
                     f"{'-' if best is None else f'{best[1]:.4f}'} | {'' if best is None else f'{100 * best[2]:.2f} %'}"
                     f" | | | | | |")
        if default:
            ax.plot([100 * default[0][2]], [default[0][1]], "s", ms=9, mfc="none", color="#d62728",
                    label="the default plan (k = 1)")
        for c, lb, sec, status in cap_bounds(grid, start, tg, caps):
            lines.append(f"| {name} | LP bound, overlap <= {'-' if c is None else f'{100 * c:g} %'} | | "
                         f"{lb:.4f} | | | | | {sec:.1f} ({status}) | {os.getloadavg()[0]:.1f} |")
            print(lines[-1], flush=True)
            if np.isfinite(lb) and c is not None:
                ax.plot([0, 100 * c], [lb, lb], "-", color="#7f7f7f", lw=1)
                ax.annotate(f"LP bound, overlap <= {100 * c:g} %", (0, lb), fontsize=6, xytext=(2, 2),
                            textcoords="offset points", color="#555555")
        ax.axvline(5.0, color="#2ca02c", ls="--", lw=1, label="overlap 5 % (the target)")
        ax.set_xlabel("overlap [%] (revisit moves / |R|)")
        ax.set_ylabel("T / plain greedy's T")
        ax.set_title(f"{name}: T against overlap", fontsize=9)
        ax.legend(fontsize=7)
    fig.tight_layout()
    dest = out / f"overlap_front{('_' + _slug(todo[0][0])) if len(todo) == 1 else ''}.png"
    fig.savefig(dest)
    plt.close(fig)
    lines.append("")
    lines.append(f"figure: {dest}")
    return "\n".join(lines)


def passes(grid: bm.GridMap, reach: np.ndarray, path_f: np.ndarray, k: float) -> tuple[np.ndarray, float]:
    """The planner's passes (:func:`biasedmin.coverage.reorder.reorder_pieces`, then
    :func:`biasedmin.coverage.shortcut.shortcut_path`, up to 3 cycles, no allowance) on ``path_f`` (flat cells) with
    a quarter turn priced ``k`` x its true time, in their objective and their transits' turns: the path and their
    counted work [us]."""
    from biasedmin.coverage import reorder, shortcut, sweeps
    from biasedmin.coverage.metrics import PlanTime

    obj = PlanTime(grid.shape[1], grid.resolution, 0.3, 0.52 / k)
    turn = sweeps.transit_turns(bm.CoverageConfig(turn_rate=0.52 / k), grid.resolution)
    n, work = int(reach.sum()), 0.0
    for _ in range(3):
        g2, i1 = reorder.reorder_pieces(reach, path_f, turn, obj, 12, float("inf"), n <= reorder.DENSE_MAX)
        g3, i2 = shortcut.shortcut_path(reach, g2, turn, obj)
        work += i1.work + i2.work
        if np.array_equal(g3, path_f):
            break
        path_f = g3
    return path_f, work


def pass_chains(chains: tuple[str, ...], only: str = "") -> str:
    """The default plan of each map, then the passes (:func:`passes`) at each turn price of a chain in turn
    (``"0.5>1"``: priced 0.5, then the true 1), each result checked complete and legal and scored by the true T and
    overlap: a table with the counted work and the process time beside the planning budget."""
    lines = ["| map | chain of turn prices | T / greedy after each | overlap after each | counted work [s] | "
             "process [s] | budget [s] | load |", "|---|---|---|---|---|---|---|---|"]
    for name, grid, start in [m for m in the_maps() if only in m[0]]:
        reach = bc.reachable(grid.free, start)
        n, cols = int(reach.sum()), grid.shape[1]
        tg = bm.coverage_metrics(grid, bc.greedy_bfs(grid, start), reachable=reach)["time_s"]
        plan = bm.cover(grid, start)
        f0 = plan.path_array[:, 0] * cols + plan.path_array[:, 1]
        m0 = plan.metrics
        lines.append(f"| {name} | the default plan | {m0['time_s'] / tg:.4f} | {100 * m0['overlap']:.2f} % | | | "
                     f"{1 + n / 1e4:.2f} | {os.getloadavg()[0]:.1f} |")
        for chain in chains:
            f, ts, ovs, work, c0 = f0, [], [], 0.0, time.process_time()
            for k in (float(v) for v in chain.split(">")):
                f, w = passes(grid, reach, f, k)
                work += w
                path = np.stack(np.divmod(f, cols), axis=1)
                m = bm.coverage_metrics(grid, path, reachable=reach)  # the default figures: the true T
                assert m["coverage_ratio"] == 1.0 and np.abs(np.diff(path, axis=0)).sum(1).max() == 1
                ts.append(f"{m['time_s'] / tg:.4f}")
                ovs.append(f"{100 * m['overlap']:.2f} %")
            lines.append(f"| {name} | {chain.replace('>', ' then ')} | {' / '.join(ts)} | {' / '.join(ovs)} | "
                         f"{work / 1e6:.2f} | {time.process_time() - c0:.2f} | {1 + n / 1e4:.2f} | "
                         f"{os.getloadavg()[0]:.1f} |")
            print(lines[-1], flush=True)
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--revisits", action="store_true", help="where the default plans' revisits come from")
    ap.add_argument("--front", action="store_true", help="T against overlap as the turns' price is swept")
    ap.add_argument("--weights", default=",".join(f"{w:g}" for w in WEIGHTS), help="turn prices k, comma separated")
    ap.add_argument("--passes", default="", help="chains of the passes' turn prices on the default plans, "
                    "comma separated, e.g. 1,0.5>1")
    ap.add_argument("--round-weights", default="", help="turn prices k of plans with LP rounding on (slow)")
    ap.add_argument("--caps", default="", help="overlap caps of LP bounds, comma separated (none: no cap)")
    ap.add_argument("--only", default="", help="only the map whose name holds this")
    ap.add_argument("--out", default="benchmarks/results", help="folder for the figures")
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.revisits:
        print(revisit_study(out))
    if args.passes:
        print(pass_chains(tuple(args.passes.split(",")), args.only))
    if args.front:
        rw = tuple(float(w) for w in args.round_weights.split(",") if w)
        caps = tuple(None if c == "none" else float(c) for c in args.caps.split(",") if c)
        print(front(tuple(float(w) for w in args.weights.split(",")), out, rw, caps, args.only))


if __name__ == "__main__":
    main()
