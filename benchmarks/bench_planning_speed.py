"""Coverage planning speed (issue 18, target 2): the non-LP planning kernels against their references, and the
whole plan against another tree of the project, with the paths asserted equal first.

1. Kernels, in this tree: the rank tours' dense cost table (``_tour_kernels._cost_table``: 16 fields swept side
   by side, Dial's buckets where they would not settle) against one Dial field per entry (``_field``, the table
   as it was made before session 16), and the candidate lists (``_argsort_head``) against numba's full argsort,
   on each map's plain labellings (source and sink side). Answers asserted equal, then process time (best of 3)
   and ratios.
2. With ``--baseline DIR`` (a checkout of another revision, e.g. ``git archive b1fcc22 | tar -x -C /tmp/base``):
   ``bm.cover`` on the same maps in this tree and in DIR (a child process with DIR/src first on the path and
   its own numba cache, compiled by a warm-up plan of each map), the path hashes asserted equal, process time
   best of 3 (one plan on maps over 30k cells) and the ratio.

Run::

    PYTHONPATH=src python benchmarks/bench_planning_speed.py --quick [--baseline DIR]   # small maps, 5k office
    PYTHONPATH=src python benchmarks/bench_planning_speed.py [--baseline DIR]   # + the 25k and 50k offices, 24k hall
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

import biasedmin as bm
from biasedmin._compile import njit
from biasedmin.coverage import _tour_kernels as RT

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import bench_coverage as B  # noqa: E402


def maps(quick: bool) -> list[tuple[str, bm.GridMap, tuple[int, int]]]:
    """The hash maps of the coverage sessions: the quick benchmark maps, the offices of small rooms (5k; 25k and
    50k unless ``quick``) and the 24k open hall (unless ``quick``)."""
    out = [(name, g, s) for name, _, g, s, _ in B.maps(quick=True)]
    for n in (5_000,) if quick else (5_000, 25_000, 50_000):
        rows = int(round(math.sqrt(n / 1.4 / 0.8)))
        g = B._at(bm.datasets.floor_plan(rows, int(rows * 1.4), seed=1, min_room=10, door=3))
        out.append((f"office {n // 1000}k", g, B.first_free(g)))
    if not quick:
        out.append(("open hall 24k", B.open_hall(25_000), None))
    return [(name, g, s or B.first_free(g)) for name, g, s in out]


def _best(fn, *args, repeat: int = 3):
    """The least process time of ``repeat`` calls ``fn(*args)``, and the last answer."""
    times, out = [], None
    for _ in range(repeat):
        t = time.process_time()
        out = fn(*args)
        times.append(time.process_time() - t)
    return min(times), out


def _dial_table(flat, cols, entries, exits, start, turn):
    """The table as before session 16: one Dial field per entry."""
    dist, head, nxt, qv = RT._buffers(flat.size, turn)
    C = np.empty((exits.size + 1, entries.size), dtype=np.int64)
    for j in range(entries.size):
        d = RT._field(flat, cols, int(entries[j]), turn, dist, head, nxt, qv, -1)
        C[:-1, j] = d[exits]
        C[-1, j] = d[4 * start : 4 * start + 4].min()
    return C


@njit(cache=False)
def _full_argsort_lists(C, K):
    out = np.empty((C.shape[0], K), dtype=np.int64)
    for u in range(C.shape[0]):
        out[u] = np.argsort(C[u])[:K]
    return out


@njit(cache=False)
def _head_lists(C, K):
    out = np.empty((C.shape[0], K), dtype=np.int64)
    for u in range(C.shape[0]):
        out[u] = RT._argsort_head(C[u], K)
    return out


def kernels(quick: bool) -> None:
    print("| map | cells | entries | table: Dial [s] | sweeps [s] | ratio | lists: argsort [s] | head [s] | ratio |")
    print("|---|---|---|---|---|---|---|---|---|")
    for name, g, s in maps(quick):
        reach = bm.cover(g, s, policy="paper").reachable  # the start's component, as the planner's
        n = int(reach.sum())
        if n > 6000:  # the dense table is made up to 5000 cells (bigger maps: the local matrix)
            continue
        flat = np.ascontiguousarray(reach.reshape(-1))
        start = s[0] * reach.shape[1] + s[1]
        parts = [RT._rank_ends(*RT.ranks_of(RT.rank_labels(reach, side=side)[0])) for side in ("source", "sink")]
        en, ex = np.unique(np.concatenate([p[0] for p in parts])), np.unique(np.concatenate([p[1] for p in parts]))
        turn = RT.turns_of((3, 6))
        args = (flat, reach.shape[1], en, ex, start, turn)
        RT._cost_table(*args)
        t_d, ref = _best(_dial_table, *args)
        t_s, C = _best(RT._cost_table, *args)
        assert np.array_equal(C, ref), name
        K = min(10, C.shape[1])
        _full_argsort_lists(C, K), _head_lists(C, K)
        t_a, la = _best(_full_argsort_lists, C, K)
        t_h, lh = _best(_head_lists, C, K)
        assert np.array_equal(la, lh), name
        print(f"| {name} | {n} | {en.size} | {t_d:.3f} | {t_s:.3f} | {t_d / t_s:.2f} | {t_a:.4f} | {t_h:.4f} | "
              f"{t_a / t_h:.2f} |", flush=True)


def plans(quick: bool) -> dict[str, tuple[str, float]]:
    """Path hash and process time (best of 3; one plan over 30k cells, after a warm-up plan) per map."""
    out = {}
    for name, g, s in maps(quick):
        bm.cover(g, s)  # compiles on a cold cache; the planner is deterministic, so the timed plans repeat it
        t, p = _best(bm.cover, g, s, repeat=1 if g.n_free > 30_000 else 3)
        out[name] = (hashlib.md5(np.asarray(p.path).tobytes()).hexdigest()[:12], t, p.metrics["planner"])
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="the quick maps and the 5k office only")
    ap.add_argument("--baseline", type=Path, help="another checkout of the project to time the plans against")
    ap.add_argument("--plans-json", action="store_true", help=argparse.SUPPRESS)  # the child's mode
    a = ap.parse_args()
    if a.plans_json:
        print(json.dumps(plans(a.quick)))
        return
    print(f"load: {os.getloadavg()}")
    kernels(a.quick)
    if a.baseline is None:
        return
    base = a.baseline.resolve()
    env = dict(os.environ, PYTHONPATH=str(base / "src"), NUMBA_CACHE_DIR=str(base / ".numba_cache"))
    cmd = [sys.executable, str(Path(__file__).resolve()), "--plans-json"] + (["--quick"] if a.quick else [])
    theirs = json.loads(subprocess.run(cmd, env=env, check=True, capture_output=True, text=True).stdout
                        .strip().splitlines()[-1])
    mine = plans(a.quick)
    print(f"\nload: {os.getloadavg()}")
    print(f"| map | planner | path hash | {base.name} [s] | this tree [s] | ratio |")
    print("|---|---|---|---|---|---|")
    for name, (h, t, planner) in mine.items():
        hb, tb, _ = theirs[name]
        assert h == hb, f"{name}: the paths differ ({hb} in {base}, {h} here)"
        print(f"| {name} | {planner} | {h} | {tb:.3f} | {t:.3f} | {tb / t:.2f} |")


if __name__ == "__main__":
    main()
