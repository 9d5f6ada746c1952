"""Dynamics measurements: rounds to converge vs D, B, tau_max, p, noise; re-convergence after changes; the
rising-value slow-down and the poisoning remedy; classical Bellman-Ford vs BMC after a weight increase.

    PYTHONPATH=src python benchmarks/bench_dynamic.py [--out DIR] [--quick] [--no-video]

Prints tables, writes ``dynamic.json`` and the figures (convergence, rising value, re-convergence, noise,
the door video) into DIR (default ``benchmarks/out/dynamic``). Every measured run ends at rest with the
states equal to the exact distances (checked here too).
"""

from __future__ import annotations

import argparse
import json
import time
import warnings
from pathlib import Path

import numpy as np

import biasedmin as bm
from biasedmin.options import Faults
from biasedmin.viz import dynamics as V

_FAULTS = ("max_gap", "max_delay", "delay", "loss", "noise", "p_active")


def consensus(model, dest, **kw) -> bm.Consensus:
    """``bm.Consensus`` with a variant's fault keys grouped in one ``bm.Faults``."""
    return bm.Consensus(model, dest, faults=Faults(**{k: kw.pop(k) for k in _FAULTS if k in kw}), **kw)


def rest(net: bm.Consensus, **kw) -> int:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        used = net.run_until_converged(**kw)
    if not net.noise:
        # the followers that reach a destination are exact; converged also says no cut-off follower rises
        assert net.at_rest and net.error() == 0.0, (net, net.error())
        assert net.converged == (not np.isfinite(net.states[net.cut_off]).any())
    return int(used)


def chain(n: int, w: float = 1.0) -> bm.Graph:
    return bm.Graph.from_edges(range(n - 1), range(1, n), [w] * (n - 1))


def table(title: str, header: list[str], rows: list[list]) -> None:
    print(f"\n## {title}")
    print(" | ".join(header))
    print(" | ".join("---" for _ in header))
    for r in rows:
        print(" | ".join(f"{v:.4g}" if isinstance(v, float) else str(v) for v in r))


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default="benchmarks/out/dynamic")
    ap.add_argument("--quick", action="store_true", help="fewer seeds and sizes")
    ap.add_argument("--no-video", action="store_true")
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    seeds = range(3 if args.quick else 8)
    res: dict = {}

    t0 = time.perf_counter()
    rest(consensus(chain(3), 0, max_delay=1, loss=0.1, max_gap=2))  # compile outside the timings
    compile_s = time.perf_counter() - t0

    maze = V.demo_maze(41, 41, seed=1)
    goal, start = (1, 1), (39, 39)
    D_maze = consensus(maze, goal).round_bound()["depth"]

    # ---- rounds vs D (synchronous from inf)
    Ds, rounds = [], []
    for n in (5, 10, 20, 50, 100, 200, 500):
        net = consensus(chain(n + 1), 0)
        Ds.append(n)
        rounds.append(rest(net))
    for size in (21, 41, 81):
        net = consensus(V.demo_maze(size, size, seed=2), (1, 1))
        Ds.append(net.round_bound()["depth"])
        rounds.append(rest(net))
    res["depth"] = {"D": Ds, "rounds": rounds}
    table("synchronous from x(0)=inf: rounds vs D (chains, then mazes)", ["D", "rounds", "bound D+1"],
          [[d, r, d + 1] for d, r in zip(Ds, rounds, strict=True)])

    # ---- delays
    taus = list(range(0, 9))
    uni = [[rest(consensus(maze, goal, max_delay=t, seed=s)) for s in seeds] for t in taus]
    fixed = [rest(consensus(maze, goal, max_delay=t, delay="fixed")) for t in taus]
    res["delay"] = {"tau": taus, "D": D_maze, "uniform_mean": [float(np.mean(u)) for u in uni],
                    "uniform_min": [min(u) for u in uni], "uniform_max": [max(u) for u in uni], "fixed": fixed}
    table(f"delays on a 41x41 maze (D = {D_maze}): rounds vs tau_max",
          ["tau", "uniform mean", "uniform max", "fixed", "bound (tau+1)(D+1)", "fixed / bound"],
          [[t, float(np.mean(u)), max(u), f, (t + 1) * (D_maze + 1), f / ((t + 1) * (D_maze + 1))]
           for t, u, f in zip(taus, uni, fixed, strict=True)])

    # ---- activation gap
    Bs = list(range(1, 9))
    half = [float(np.mean([rest(consensus(maze, goal, max_gap=b, seed=s)) for s in seeds])) for b in Bs]
    zero = [rest(consensus(maze, goal, max_gap=b, p_active=0.0)) for b in Bs]
    res["gap"] = {"B": Bs, "D": D_maze, "p_half": half, "p_zero": zero}
    table("bounded activation gap: rounds vs B", ["B", "p_active=0.5 (mean)", "p_active=0", "bound B(D+1)"],
          [[b, h, z, b * (D_maze + 1)] for b, h, z in zip(Bs, half, zero, strict=True)])

    # ---- loss
    ps = [0.0, 0.1, 0.2, 0.3, 0.5, 0.7, 0.8, 0.9]
    lo = [[rest(consensus(maze, goal, loss=p, seed=s)) for s in seeds] for p in ps]
    res["loss"] = {"p": ps, "D": D_maze, "mean": [float(np.mean(v)) for v in lo], "min": [min(v) for v in lo],
                   "max": [max(v) for v in lo]}
    table("message loss: rounds vs p", ["p", "mean", "min", "max", "D/(1-p)", "mean / (D/(1-p))"],
          [[p, float(np.mean(v)), min(v), max(v), D_maze / (1 - p), float(np.mean(v)) / (D_maze / (1 - p))]
           for p, v in zip(ps, lo, strict=True)])

    # ---- noise: ultimate band
    deltas = [0.01, 0.03, 0.1, 0.3, 0.6]
    d_exact = bm.solve(maze, goal).distances
    fin = np.isfinite(d_exact) & (d_exact > 0)
    nrows = []
    res["noise"] = {"delta": deltas, "w_min": 1.0, "d_max": float(d_exact[fin].max()), "max_err": [],
                    "max_rel": [], "entry": [], "entry_bound": []}
    for dl in deltas:
        net = consensus(maze, goal, noise=dl, seed=1)
        b = net.round_bound()["band_rounds"]
        entry = rest(net)
        err = rel = 0.0
        for _ in range(50):
            net.run(rounds=10)
            e = np.abs(net.states[fin] - d_exact[fin])
            err, rel = max(err, float(e.max())), max(rel, float((e / d_exact[fin]).max()))
        res["noise"]["max_err"].append(err)
        res["noise"]["max_rel"].append(rel)
        res["noise"]["entry"].append(entry)
        res["noise"]["entry_bound"].append(b)
        nrows.append([dl, entry, b, err, rel, dl / 1.0])
    table("additive noise U(-delta, delta) on received values (500 rounds after entering the band)",
          ["delta", "entry round", "entry bound", "max |x-d|", "max |x-d|/d", "bound delta/w_min"], nrows)

    # ---- re-convergence after each kind of change, on the maze
    door, old, new = V.find_door(maze, start, goal)
    f0 = bm.solve(maze, goal)
    path = f0.path(start)
    on_path = path[len(path) // 2]
    cells = np.argwhere(maze.free)
    rng = np.random.default_rng(0)
    failing = [tuple(int(v) for v in c) for c in cells[rng.choice(len(cells), len(cells) // 20, replace=False)]
               if tuple(c) != goal]
    changes = [
        ("open door", lambda n: n.unblock([door])),
        ("block path cell", lambda n: n.block([on_path])),
        ("add destination", lambda n: n.add_destination([start])),
        ("remove destination", lambda n: (n.add_destination([start]), rest(n), n.remove_destination([start]))),
        ("close door", lambda n: (n.unblock([door]), rest(n), n.block([door]))),
        ("fail 5% cells", lambda n: n.fail(failing)),
        ("recover them", lambda n: (n.fail(failing), rest(n), n.recover(failing))),
    ]
    variants = {"bmc": {}, "poison": {"remedy": "poison"}, "delay": {"max_delay": 3, "seed": 1},
                "loss": {"loss": 0.3, "seed": 1}}
    ch = {"kinds": [c[0] for c in changes], "maze": "41x41", "D": D_maze}
    for key, kw in variants.items():
        ch[key], cut = [], []
        for _, fn in changes:
            net = consensus(maze, goal, **kw)
            rest(net)
            fn(net)
            cut.append(int(net.cut_off.sum()))  # a disconnection: these cells have no equilibrium
            ch[key].append(rest(net))
        assert ch.setdefault("cut_off", cut) == cut  # the same cells whatever the links
    res["changes"] = ch

    def kind(i: int) -> str:
        c = ch["cut_off"][i]
        return ch["kinds"][i] + (f" (DISCONNECTS {c} cells: rounds until the rest is at rest)" if c else "")

    table("re-convergence after a change (41x41 maze; rounds from the change until at rest; a change that cuts "
          "cells off from the goal is a disconnection, not a recovery)",
          ["change", *variants], [[kind(i), *(ch[v][i] for v in variants)] for i in range(len(ch["kinds"]))])

    # ---- rising value: leader A --W-- chain of m unit edges -- leader B; remove B
    m = 10
    ratios = [3, 10, 30, 100, 300, 1000, 3000]
    ris = {"ratio": ratios, "m": m, "bmc": [], "poison": [], "bound": []}
    for W in ratios:
        g = bm.Graph.from_edges(range(m + 1), range(1, m + 2), [float(W)] + [1.0] * m)
        for key, kw in (("bmc", {}), ("poison", {"remedy": "poison"})):
            net = consensus(g, [0, m + 1], **kw)
            rest(net)
            net.remove_destination(m + 1)
            if key == "bmc":
                ris["bound"].append(net.round_bound()["rounds"])
            ris[key].append(rest(net))
    res["rising"] = ris
    table(f"rising value: remove a destination behind an edge of weight W (chain of {m} unit edges)",
          ["W / w_min", "BMC rounds", "poison rounds", "bound", "BMC / poison"],
          [[r, b, p, bd, b / p] for r, b, p, bd in zip(ratios, ris["bmc"], ris["poison"], ris["bound"], strict=True)])

    # ---- classical Bellman-Ford vs BMC after a weight increase (random geometric graph)
    rng = np.random.default_rng(3)
    n = 400
    pts = rng.uniform(size=(n, 2))
    dd = np.linalg.norm(pts[:, None] - pts[None], axis=2)
    u, v = np.nonzero(np.triu(dd < 0.09, 1))
    g = bm.Graph.from_edges(u, v, dd[u, v], n_nodes=n)
    f = bm.solve(g, 0)
    nb, _ = g.neighbors(0)
    # the leader's link that the most nodes' shortest paths use
    first = {}
    for i in np.flatnonzero(np.isfinite(f.distances))[:: 4]:
        p = f.path(int(i))
        if len(p) > 1:
            first[p[-2]] = first.get(p[-2], 0) + 1
    hub = max(first, key=first.get)
    bf = {"rounds": list(range(0, 301, 5)), "title": f"RGG $n = {n}$: weight of link 0-{hub} $\\times 50$"}
    for rule, key in (("bmc", "bmc_err"), ("classical", "bf_err")):
        net = consensus(g, 0, rule=rule)
        rest(net)
        w = float(g.neighbors(0)[1][list(nb).index(hub)])
        net.set_weights((0, hub), 50 * w)
        errs = []
        r0 = net.round
        for k in bf["rounds"]:
            net.run(rounds=r0 + k - net.round)
            errs.append(net.error())
        bf[key] = errs
    res["bellman_ford"] = bf
    wrows = []
    for label, factor in (("weight x50 (rising)", 50.0), ("weight / 50", 0.02)):
        row = [label]
        for kw in variants.values():
            net = consensus(g, 0, **kw)
            rest(net)
            net.set_weights((0, hub), factor * float(g.neighbors(0)[1][list(nb).index(hub)]))
            row.append(rest(net))
        wrows.append(row)
    res["graph_weights"] = {"variants": list(variants), "rows": wrows}
    table(f"re-convergence after a weight change on link 0-{hub} of the RGG (n={n})", ["change", *variants], wrows)
    table("after a weight increase: max |x - d| vs rounds", ["round", "BMC", "classical Bellman-Ford"],
          [[k, a, b] for k, a, b in list(zip(bf["rounds"], bf["bmc_err"], bf["bf_err"], strict=True))[::6]])

    # ---- cost per round of the communication kernel vs the plain synchronous kernel (same run)
    big = V.demo_maze(401, 401, seed=4)
    trow = []
    for label, kw in (("synchronous", {}), ("max_gap=3", {"max_gap": 3}), ("max_delay=3", {"max_delay": 3}),
                      ("loss=0.3", {"loss": 0.3}), ("noise=0.1", {"noise": 0.1}), ("poison", {"remedy": "poison"})):
        net = consensus(big, (1, 1), **kw)
        net.run(rounds=2)
        t = time.perf_counter()
        net.run(rounds=200)
        dt = (time.perf_counter() - t) / 200
        trow.append([label, dt * 1e3])
    t = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        bm.iterate(big, (1, 1), x0=None, max_rounds=200)
    base = (time.perf_counter() - t) / 200
    trow = [[lab, ms, ms / (base * 1e3)] for lab, ms in trow]
    trow.append(["core sync_rounds (bm.iterate)", base * 1e3, 1.0])
    res["cost"] = trow
    table(f"cost per round on a 401x401 maze ({big.n_free} cells; first-call compile {compile_s:.1f} s)",
          ["model", "ms / round", "ratio to core sync kernel"], trow)

    # ---- figures and the door video
    figs = [V.convergence_figure(res, out / "convergence.png"), V.rising_value_figure(res, out / "rising_value.png"),
            V.reconvergence_figure(res, out / "reconvergence.png"), V.noise_figure(res, out / "noise.png")]
    if not args.no_video:
        res["video"] = V.door_video(V.demo_maze(41, 41, seed=1), (1, 1), (39, 39), out / "door.gif",
                                    strip=out / "door_strip.png")
        figs += [out / "door.gif", out / "door_strip.png"]
    (out / "dynamic.json").write_text(json.dumps(res, indent=1, default=float))
    print("\nwrote", ", ".join(str(p) for p in figs), "and", out / "dynamic.json")


if __name__ == "__main__":
    main()
