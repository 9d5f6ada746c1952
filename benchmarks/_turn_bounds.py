"""Exact lower bounds on the turns of a complete coverage walk where one can be computed: 1-wide corridor trees.

Turns are counted as ``bm.coverage_metrics`` does (4-connected moves): every heading change counts 1, a 180
degree reversal counts 1, the first move is free.

On a tree every complete coverage walk from the start is, at each node, a sequence of excursions into the
child subtrees; the DP below only considers depth-first walks (each child subtree entered once, the walk
ends at some node; at every node the children may be visited in any order and the walk may end in the last
one). ``brute_force_min_turns`` searches *all* walks (0-1 BFS over (cell, heading, covered set)), and the
tests check on random small trees that the two agree, i.e. that no walk that re-enters a subtree or walks
extra moves has fewer turns.

Two quantities:

- ``min_turns_tree(..., move_optimal=False)``: the fewest turns of any complete coverage walk (any length);
  if it exceeds 0.75 x greedy's turns, a 25 % reduction is impossible on that map for every planner.
- ``min_turns_tree(..., move_optimal=True)``: the fewest turns among the walks with the fewest moves
  (2 (|R| - 1) - longest branch: they end at a deepest leaf), i.e. the best possible without extra overlap.

Run ``PYTHONPATH=src python benchmarks/_turn_bounds.py`` for the bounds on the benchmark's corridor trees.
"""

from __future__ import annotations

import heapq
from collections import deque
from itertools import permutations

import numpy as np

DIRS4 = ((-1, 0), (0, 1), (1, 0), (0, -1))  # N, E, S, W (heading codes 0..3; opposite = (h + 2) % 4)


def _tree(free: np.ndarray, start: tuple[int, int]):
    """Children lists (cell -> [(child, heading)]) and a post-order of the component of ``start``; raises
    ValueError if that component is not a tree (in the 4-connected cell graph)."""
    rows, cols = free.shape
    start = (int(start[0]), int(start[1]))
    if not free[start]:
        raise ValueError(f"start {start} is not free")
    parent = {start: None}
    order = [start]
    q = deque([start])
    n_edges = 0
    kids: dict = {start: []}
    while q:
        u = q.popleft()
        for h, (dr, dc) in enumerate(DIRS4):
            v = (u[0] + dr, u[1] + dc)
            if 0 <= v[0] < rows and 0 <= v[1] < cols and free[v]:
                n_edges += 1
                if v not in parent:
                    parent[v] = u
                    kids[v] = []
                    kids[u].append((v, h))
                    order.append(v)
                    q.append(v)
    if n_edges // 2 != len(order) - 1:
        raise ValueError("the component of the start is not a tree of 1-wide corridors (it has a cycle)")
    return kids, order[::-1]


def min_turns_tree(free: np.ndarray, start: tuple[int, int], move_optimal: bool = False) -> int:
    """Fewest turns of a complete coverage walk from ``start`` on a tree of free cells (exact tree DP).

    State per node v: the heading on entering v (fixed by the tree: the direction parent -> v). Values:
    ``closed[v]`` = turns at the nodes of v's subtree on an excursion parent -> v -> ... -> parent (the turn
    at the parent excluded), ``opened[v]`` = the same for an excursion that ends inside v's subtree. At v the
    children are taken in every order; going out to child c after coming back from child b is straight only
    if c is opposite b; after the last child the walk goes back up (straight only if that child is straight
    ahead) or ends. With ``move_optimal`` the values are (moves, turns) pairs compared lexicographically.
    """
    kids, post = _tree(np.asarray(free, bool), start)
    closed: dict = {}
    opened: dict = {}
    heading_in: dict = {start: -1}
    for ch in kids.values():
        for v, h in ch:
            heading_in[v] = h

    def val(moves: int, turns: int):
        return (moves, turns) if move_optimal else (0, turns)

    for v in post:
        ch = kids[v]
        h_in = heading_in[v]
        if not ch:
            closed[v] = val(0, 1)  # a dead end: one reversal
            opened[v] = val(0, 0)
            continue
        best_closed = None
        best_open = None
        for perm in permutations(ch):
            turns = 1 if (h_in >= 0 and perm[0][1] != h_in) else 0
            for (_, a), (_, b) in zip(perm, perm[1:], strict=False):
                turns += 1 if b != (a + 2) % 4 else 0
            inner = [closed[c] for c, _ in perm]
            cm = sum(2 + x[0] for x in inner)  # moves of the excursions below v
            ct = sum(x[1] for x in inner)
            # end at v after the last child
            cand = (cm, turns + ct) if move_optimal else (0, turns + ct)
            best_open = cand if best_open is None or cand < best_open else best_open
            # end inside the last child instead
            last, _ = perm[-1]
            om = cm - (2 + closed[last][0]) + 1 + opened[last][0]
            ot = turns + ct - closed[last][1] + opened[last][1]
            cand = (om, ot) if move_optimal else (0, ot)
            best_open = cand if cand < best_open else best_open
            if h_in >= 0:  # go back up: straight only if the last child lies straight ahead
                back = 0 if perm[-1][1] == h_in else 1
                cand = (cm, turns + ct + back) if move_optimal else (0, turns + ct + back)
                best_closed = cand if best_closed is None or cand < best_closed else best_closed
        closed[v] = best_closed if best_closed is not None else val(0, 0)
        opened[v] = best_open
    return int(opened[(int(start[0]), int(start[1]))][1])


def brute_force_min_turns(free: np.ndarray, start: tuple[int, int], move_optimal: bool = False) -> int:
    """Fewest turns over ALL complete coverage walks (any graph, small ones only): a shortest-path search over
    (cell, heading, covered set); cost = turns, or (moves, turns) with ``move_optimal``."""
    free = np.asarray(free, bool)
    rows, cols = free.shape
    cells = [tuple(map(int, c)) for c in np.argwhere(free)]
    idx = {c: i for i, c in enumerate(cells)}
    start = (int(start[0]), int(start[1]))
    # restrict to the component of the start
    comp = {start}
    q = deque([start])
    while q:
        u = q.popleft()
        for dr, dc in DIRS4:
            v = (u[0] + dr, u[1] + dc)
            if v in idx and v not in comp:
                comp.add(v)
                q.append(v)
    full = 0
    for c in comp:
        full |= 1 << idx[c]
    s0 = (start, -1, 1 << idx[start])
    if s0[2] == full:
        return 0
    best = {s0: (0, 0)}
    heap = [((0, 0), 0, s0)]
    tick = 0
    while heap:
        cost, _, s = heapq.heappop(heap)
        if best.get(s, None) != cost:
            continue
        u, h, mask = s
        if mask == full:
            return cost[1]
        for k, (dr, dc) in enumerate(DIRS4):
            v = (u[0] + dr, u[1] + dc)
            if v not in comp:
                continue
            t = cost[1] + (1 if (h >= 0 and k != h) else 0)
            nc = (cost[0] + 1, t) if move_optimal else (0, t)
            ns = (v, k, mask | (1 << idx[v]))
            if ns not in best or nc < best[ns]:
                best[ns] = nc
                tick += 1
                heapq.heappush(heap, (nc, tick, ns))
    raise ValueError("unreachable cells")


def random_tree(n_cells: int, box: int, rng: np.random.Generator) -> np.ndarray:
    """A random tree of free cells in a ``box x box`` grid (cells added only next to exactly one member)."""
    free = np.zeros((box, box), bool)
    free[box // 2, box // 2] = True
    for _ in range(10 * n_cells):
        if free.sum() >= n_cells:
            break
        cand = []
        for r, c in np.argwhere(~free):
            nb = sum(1 for dr, dc in DIRS4 if 0 <= r + dr < box and 0 <= c + dc < box and free[r + dr, c + dc])
            if nb == 1:
                cand.append((int(r), int(c)))
        if not cand:
            break
        free[cand[int(rng.integers(len(cand)))]] = True
    return free


def main() -> None:
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import bench_coverage as bc

    import biasedmin as bm

    cases = [(n, g, s) for n, _, g, s, _ in bc.maps() if n.startswith("corridor")]
    cases += [(n, g, s) for n, _, g, s in bc.heldout_maps() if n.startswith("corridor")]
    for name, g, s in cases:
        lb_any = min_turns_tree(g.free, s)
        lb_mo = min_turns_tree(g.free, s, move_optimal=True)
        tg = bm.coverage_metrics(g, bc.greedy_bfs(g, s))["turns"]
        ts = bm.cover(g, s).metrics["turns"]
        print(f"{name}: min turns (any walk) {lb_any}, (fewest-move walks) {lb_mo}; greedy {tg} "
              f"(0.75 x = {0.75 * tg:.1f}), smooth {ts}; best possible reduction {100 * (1 - lb_any / tg):.1f} %")


if __name__ == "__main__":
    main()
