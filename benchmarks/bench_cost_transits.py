"""Coverage transits on a cost map (issue 21 item 4): the reroute's searches against two peers, and what it buys.

Run from the repository root: ``python -m benchmarks.bench_cost_transits [--quick] [--repeat N] [--figure PNG]``.

Maps: furnished floor plans (``bm.datasets.floor_plan``, 0.05 m cells) through Nav2's inflation layer
(``grid.inflate(0.3)``), 200 x 200 cells (``--quick``: 100 x 100), covered from a corner with the paper's
procedure (greedy: hundreds of transit legs) and with the default planner. For each plan the transit legs are
rerouted three ways, answers asserted equal first (every leg's cost, rel 1e-9), then timed (the least of
``--repeat`` runs, after one untimed run):

* ``reroute``: what the planner runs (:func:`biasedmin.coverage.transits.follow_costs`): ``bm.solve`` per
  distinct end stopped at its legs' planned cost (``backend_options={"limit": ...}``), then a walk down the
  field's parents that keeps the heading where parents tie;
* ``solve_many``: one ``bm.solve_many(grid, ends, sources=starts, paths=True)``, each search from a leg's end
  stopped at its start (A* on grids), its paths ``DistanceField.path``'s;
* ``solve per end``: ``bm.solve(grid, end)`` (the whole field) once per distinct end, ``field.path(start)``;
* ``solve + limit``: ``bm.solve(grid, end, backend_options={"limit": planned cost})`` per leg,
  ``field.path(start)`` (the reroute's search without its walk).

``T path`` is the plan's T with the legs spliced from ``field.path`` (first argmin) instead of the reroute's
straight walk: the walk's gain in turns.

Then the plan's figures before and after: transit cost (summed move weights of the legs), T, overlap, and the
clearance of the legs' interior cells (``distance_transform_edt`` of the free mask, cells): the mean, the least,
and the legs whose least clearance went down. The load average is printed with every row. ``--figure`` writes
the before / after figure of the built room of ``tests/test_coverage_cost_transits.py`` and a 60 x 80 plan.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np
from scipy import ndimage

import biasedmin as bm
from benchmarks._timing import best
from biasedmin.coverage.metrics import PlanTime
from biasedmin.coverage.transits import follow_costs, path_move_costs, transit_legs

RES = 0.05


def load() -> str:
    return " ".join(f"{v:.2f}" for v in os.getloadavg())


def inflated_plan(n: int, seed: int) -> tuple[bm.GridMap, np.ndarray]:
    """A furnished ``n x n`` floor plan at 0.05 m, inflated by 0.3 m; and its raw free mask."""
    raw = bm.datasets.floor_plan(n, n, seed=seed, min_room=max(12, n // 8), door=6, resolution=RES)
    return raw.inflate(0.3), raw.free


def per_end(grid: bm.GridMap, flat: np.ndarray, legs: np.ndarray) -> list:
    """``bm.solve`` once per distinct end (whole field), ``field.path`` from each start."""
    out: list = [None] * len(legs)
    ends: dict = {}
    for j, (_, b) in enumerate(legs.tolist()):
        ends.setdefault(int(flat[b]), []).append(j)
    for end, js in ends.items():
        field = bm.solve(grid, [grid.cell_of(end)])
        for j in js:
            src = grid.cell_of(int(flat[legs[j, 0]]))
            out[j] = (field.distance(src), field.path(src))
    return out


def limited(grid: bm.GridMap, flat: np.ndarray, legs: np.ndarray, planned: np.ndarray) -> list:
    """``bm.solve`` stopped at each leg's planned cost, ``field.path`` from its start."""
    out = []
    for (a, b), cap in zip(legs.tolist(), planned, strict=True):
        field = bm.solve(grid, [grid.cell_of(int(flat[b]))], backend_options={"limit": float(cap) * (1 + 1e-9)})
        src = grid.cell_of(int(flat[a]))
        out.append((field.distance(src), field.path(src)))
    return out


def many(grid: bm.GridMap, flat: np.ndarray, legs: np.ndarray) -> list:
    """One ``bm.solve_many`` with the legs' ends as destinations and their starts as sources."""
    res = bm.solve_many(grid, [[grid.cell_of(int(flat[b]))] for b in legs[:, 1]],
                        sources=[grid.cell_of(int(flat[a])) for a in legs[:, 0]], paths=True)
    return list(zip(res.lengths.tolist(), res.paths, strict=True))


def spliced(grid: bm.GridMap, flat: np.ndarray, legs: np.ndarray, moved: np.ndarray, paths: list) -> np.ndarray:
    """``flat`` with the moved legs replaced by ``paths`` (cells)."""
    pieces, at = [], 0
    for (a, b), m, cells in zip(legs.tolist(), moved, paths, strict=True):
        if m:
            pieces += [flat[at:a], np.array([grid.state_index(c) for c in cells[:-1]], dtype=np.int64)]
            at = b
    return np.concatenate(pieces + [flat[at:]])


def clearance(clear: np.ndarray, path: np.ndarray, legs: np.ndarray) -> np.ndarray:
    """Least clearance over each leg's interior cells."""
    return np.array([clear[path[a + 1:b]].min() for a, b in legs.tolist()])




def row(name: str, grid: bm.GridMap, free: np.ndarray, policy: str, repeat: int) -> None:
    start = tuple(int(v) for v in np.argwhere(grid.free)[0])
    t = time.perf_counter()
    plan = bm.cover(grid, start, policy=policy, cost_transits=False)
    t_plan = time.perf_counter() - t
    flat = np.array([grid.state_index(c) for c in plan.path], dtype=np.int64)
    legs = transit_legs(flat, 1, grid.shape[1])
    w = np.concatenate([[0.0], np.cumsum(path_move_costs(grid, flat))])
    planned = w[legs[:, 1]] - w[legs[:, 0]]
    follow_costs(grid, flat)  # compiled kernels loaded (untimed)
    t_re, res = best(lambda: follow_costs(grid, flat), repeat)
    t_many, sm = best(lambda: many(grid, flat, legs), repeat)
    t_end, ends = best(lambda: per_end(grid, flat, legs), repeat)
    t_lim, lim = best(lambda: limited(grid, flat, legs, planned), repeat)
    # answers first: each leg's least cost, three ways, and the reroute's legs at exactly that cost
    for j in range(len(legs)):
        d_end, d_lim, d_many = ends[j][0], lim[j][0], sm[j][0]
        assert abs(d_end - d_lim) <= 1e-9 * d_end and abs(d_end - d_many) <= 1e-9 * d_end, (j, d_end, d_lim, d_many)
        pa, pb = res.placed[j]
        got = path_move_costs(grid, res.path[pa:pb + 1]).sum()
        want = d_end if res.rerouted[j] else planned[j]
        assert abs(got - want) <= 1e-9 * want, (j, got, want)
        assert res.rerouted[j] == (d_end < planned[j] * (1 - 1e-9)), j
    after = bm.cover(grid, start, policy=policy)
    assert after.path == [grid.cell_of(int(u)) for u in res.path] and after.metrics["coverage_ratio"] == 1.0
    clear = ndimage.distance_transform_edt(free).ravel()
    c0, c1 = clearance(clear, flat, legs), clearance(clear, res.path, res.placed)
    moved = res.rerouted
    m0, m1 = plan.metrics, after.metrics
    t_path = PlanTime(grid.shape[1], grid.resolution, m1["speed"], m1["turn_rate"]).time(
        spliced(grid, flat, legs, moved, [c for _, c in sm]))
    print(f"{name:<14} {policy:<7} {grid.n_free:>6} {m0['planner'][:18]:<18} {t_plan:>7.2f} {len(legs):>5} "
          f"{int(moved.sum()):>5} {t_re:>7.3f} {t_many:>7.3f} {t_many / t_re:>6.1f}x {t_end:>7.3f} "
          f"{t_end / t_re:>6.1f}x {t_lim:>7.3f} {t_lim / t_re:>6.1f}x | {res.info.transit_cost_before:>8.1f} "
          f"{res.info.transit_cost:>8.1f} {m0['time_s']:>7.0f} {m1['time_s']:>7.0f} {t_path:>7.0f} "
          f"{100 * m0['overlap']:>5.1f} {100 * m1['overlap']:>5.1f} "
          f"{c0[moved].mean() if moved.any() else float('nan'):>5.2f} "
          f"{c1[moved].mean() if moved.any() else float('nan'):>5.2f} {c0.min():>4.1f} {c1.min():>4.1f} "
          f"{int((c1 < c0).sum()):>4}   {load()}")


def figure(out: str) -> None:
    """Before / after on the cost layer: the built room (paper's plan) and a 60 x 80 plan (default planner)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    room = np.zeros((25, 20), bool)
    room[1:-1, 1:-1] = True
    room[4:9, 12:17] = False
    raw = bm.datasets.floor_plan(60, 80, seed=4, min_room=12, door=6, resolution=RES)
    cases = [("room 25 x 20, paper's procedure", bm.GridMap(room, connectivity=4, resolution=RES), "paper"),
             ("floor plan 60 x 80, default planner", raw, "smooth")]
    fig, axes = plt.subplots(2, 2, figsize=(12.5, 10.5))
    for (title, g, policy), ax_row in zip(cases, axes, strict=True):
        grid = g.inflate(0.3)
        start = tuple(int(v) for v in np.argwhere(grid.free)[0])
        plans = [bm.cover(grid, start, policy=policy, cost_transits=False), bm.cover(grid, start, policy=policy)]
        flat = np.array([grid.state_index(c) for c in plans[0].path])
        res = follow_costs(grid, flat)
        layer = np.where(grid.free, grid.costs, np.nan)
        for k, (ax, plan) in enumerate(zip(ax_row, plans, strict=True)):
            im = ax.imshow(layer, cmap="YlOrRd", interpolation="nearest", vmin=50, vmax=253)
            ax.imshow(np.where(g.free, np.nan, 0.0), cmap="gray", vmin=0, vmax=1, interpolation="nearest")
            p = plan.path_array
            ax.plot(p[:, 1], p[:, 0], color="0.35", linewidth=0.6)
            legs = res.legs if k == 0 else res.placed
            for j, (a, b) in enumerate(legs.tolist()):
                seg = p[a:b + 1]
                ax.plot(seg[:, 1], seg[:, 0], color="blue" if res.rerouted[j] else "deepskyblue", linewidth=2.0)
            m = plan.metrics
            ax.set_title(f"{title}\n{'transits as planned' if k == 0 else 'transits on the cost field'}: "
                         f"transit cost {m['transit_cost']:.1f}, T {m['time_s']:.0f} s", fontsize=9)
            ax.set_xticks([])
            ax.set_yticks([])
        fig.colorbar(im, ax=list(ax_row), shrink=0.8, label="NavFn cell cost (inflated, 0.3 m)")
    fig.suptitle("Coverage transits (blue: rerouted legs, light blue: kept legs; grey: the whole path)")
    fig.savefig(out, dpi=110)
    plt.close(fig)
    print(f"wrote {out}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="100 x 100 maps, the paper's procedure only")
    ap.add_argument("--figure", metavar="PNG", help="also write the before / after figure")
    ap.add_argument("--repeat", type=int, default=3, help="timed runs of each peer (the least is printed)")
    args = ap.parse_args()
    n = 100 if args.quick else 200
    print(f"load average at start: {load()}")
    print(f"{'map':<14} {'policy':<7} {'free':>6} {'plan kept':<18} {'plan s':>7} {'legs':>5} {'rer.':>5} "
          f"{'rerou s':>7} {'many s':>7} {'x':>7} {'end s':>7} {'x':>7} {'limit s':>7} {'x':>7} | "
          f"{'cost bef':>8} {'cost aft':>8} {'T bef':>7} {'T aft':>7} {'T path':>7} {'ov0 %':>5} {'ov1 %':>5} "
          f"{'cl0':>5} {'cl1':>5} {'min0':>4} {'min1':>4} {'worse':>4}   load")
    for seed in (0, 1):
        grid, free = inflated_plan(n, seed)
        for policy in ("paper",) if args.quick else ("paper", "smooth"):
            row(f"plan{n} s{seed}", grid, free, policy, args.repeat)
    if args.figure:
        figure(args.figure)


if __name__ == "__main__":
    main()
