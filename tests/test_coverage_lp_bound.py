"""The LP lower bound on T (coverage/lp_bound.py) against exhaustive least-T covering walks on tiny maps
(Dijkstra over (visited set, cell, heading), written here with plain loops), against the planner's plans,
and its bad input."""

from __future__ import annotations

import heapq
import math

import numpy as np
import pytest
from _gridcheck import component as _component

import biasedmin as bm
from biasedmin.coverage.lp_bound import LPBound, lp_time_bound

STEPS = ((-1, 0), (0, 1), (1, 0), (0, -1))  # N, E, S, W
MOVE, QUARTER = 1.0, (math.pi / 2) / 0.52  # the default figures at 0.3 m cells: 1 s a move, 3.02 s a quarter turn




def _cell_graph(free: np.ndarray, start: tuple[int, int]) -> tuple[list, dict, int]:
    """The start's 4-connected component as the exhaustive searches walk it: each cell's (heading, neighbour
    index) pairs, the index of each cell, and the bit mask of all of them."""
    comp = _component(free, start)
    cells = [tuple(int(v) for v in x) for x in np.argwhere(comp)]
    ix = {c: i for i, c in enumerate(cells)}
    nbs = [[(d, ix[(r + dr, c + dc)]) for d, (dr, dc) in enumerate(STEPS) if (r + dr, c + dc) in ix]
           for r, c in cells]
    return nbs, ix, (1 << len(cells)) - 1


def _turns(h: int, d: int) -> int:
    """Quarter turns from heading ``h`` (-1: none yet) to ``d``: a reversal 2."""
    return 0 if h < 0 or d == h else (2 if (d - h) % 4 == 2 else 1)


def least_time(free: np.ndarray, start: tuple[int, int], move: float = MOVE, quarter: float = QUARTER) -> float:
    """Exhaustive: the least T of any walk from ``start`` that visits every cell of its component, by Dijkstra
    over (visited set, cell, heading); a move costs ``move`` plus ``quarter`` per quarter turn from the
    heading before it (a reversal 2, none for the first move)."""
    nbs, ix, full = _cell_graph(free, start)
    s = ix[start]
    best = {(1 << s, s, -1): 0.0}
    heap = [(0.0, 1 << s, s, -1)]
    while heap:
        t, m, u, h = heapq.heappop(heap)
        if m == full:
            return t
        if t > best[(m, u, h)]:
            continue
        for d, v in nbs[u]:
            turns = _turns(h, d)
            key = (m | (1 << v), v, d)
            tt = t + move + quarter * turns
            if tt < best.get(key, math.inf):
                best[key] = tt
                heapq.heappush(heap, (tt, *key))
    raise AssertionError("unreachable")


def least_time_capped(free: np.ndarray, start: tuple[int, int], max_moves: int) -> float:
    """Exhaustive as :func:`least_time`, among walks of at most ``max_moves`` moves (inf: none): breadth
    first over (visited set, cell, heading) layer by layer, keeping each state's least T."""
    nbs, ix, full = _cell_graph(free, start)
    layer = {(1 << ix[start], ix[start], -1): 0.0}
    best = 0.0 if full == 1 else math.inf
    for _ in range(max_moves):
        nxt: dict = {}
        for (m, u, h), t in layer.items():
            for d, v in nbs[u]:
                turns = _turns(h, d)
                key = (m | (1 << v), v, d)
                tt = t + MOVE + QUARTER * turns
                if tt < nxt.get(key, math.inf):
                    nxt[key] = tt
        best = min([best] + [t for (m, _, _), t in nxt.items() if m == full])
        layer = nxt
    return best


def _grid(free: np.ndarray) -> bm.GridMap:
    return bm.GridMap(free, resolution=0.3, connectivity=4)  # 0.3 m at 0.3 m/s: 1 s a move


def _random_map(rng: np.random.Generator, most: int = 12) -> tuple[np.ndarray, tuple[int, int]]:
    """A small random map (holes of density 0.1-0.4 in up to 4 x 5) and a start, 2..``most`` cells connected."""
    while True:
        shape = (int(rng.integers(1, 5)), int(rng.integers(2, 6)))
        free = rng.random(shape) > rng.uniform(0.1, 0.4)
        cells = np.argwhere(free)
        if len(cells) == 0:
            continue
        start = tuple(int(v) for v in cells[int(rng.integers(len(cells)))])
        if 2 <= _component(free, start).sum() <= most:
            return free, start


def _shape(rows: list[str]) -> np.ndarray:
    return np.array([[ch == "." for ch in r] for r in rows])


SHAPES = {  # name: (map, start)
    "rectangle 3x4": (np.ones((3, 4), bool), (0, 0)),
    "rectangle 3x4 inside": (np.ones((3, 4), bool), (1, 1)),
    "L": (_shape(["..##", "..##", "....", "...."]), (0, 0)),
    "plus": (_shape(["#.#", "...", "#.#"]), (1, 1)),
    "plus, from an arm": (_shape(["##.##", "##.##", ".....", "##.##"]), (0, 2)),
    "dead end": (_shape(["....", "...#", "....", "#.##", "#.##"]), (0, 0)),
    "ring": (_shape(["....", ".##.", "...."]), (0, 1)),
}


def test_bound_at_most_the_least_time_on_random_maps():
    rng = np.random.default_rng(15)
    tight = 0
    for _ in range(40):
        free, start = _random_map(rng)
        b = lp_time_bound(_grid(free), start)
        best = least_time(free, start)
        assert b.optimal and b.n_cells == _component(free, start).sum()
        assert b.t_lb <= best + 1e-9, (free.astype(int).tolist(), start, b.t_lb, best)
        tight += b.t_lb > best - 1e-6
    assert tight >= 25  # mostly exact on such maps (measured 34 of 40); it says something


def test_connectivity_cuts_stay_below_and_raise_the_bound():
    """With cuts (rounds of subtour cuts for an open walk) the bound is still at most the exhaustive optimum,
    never below the plain LP, and above it on some maps (measured: exact on 36 of these 40 against 34)."""
    rng = np.random.default_rng(15)
    raised = 0
    for _ in range(40):
        free, start = _random_map(rng)
        b0, b = lp_time_bound(_grid(free), start), lp_time_bound(_grid(free), start, cuts=10)
        assert b.optimal and b0.t_lb - 1e-9 <= b.t_lb <= least_time(free, start) + 1e-9
        raised += b.t_lb > b0.t_lb + 1e-6
        assert (b.cuts > 0) >= (b.t_lb > b0.t_lb + 1e-6)  # a rise needs a cut
    assert raised >= 2


@pytest.mark.parametrize("turn_rate", [0.05, 3.0, 50.0])
def test_bound_at_most_the_least_time_at_other_figures(turn_rate):
    """Turns dear (31 s a quarter turn) or nearly free: still below the exhaustive optimum at those figures."""
    rng = np.random.default_rng(int(turn_rate * 100))
    quarter = (math.pi / 2) / turn_rate
    for _ in range(12):
        free, start = _random_map(rng, most=10)
        b = lp_time_bound(_grid(free), start, turn_rate=turn_rate)
        assert b.optimal and b.t_lb <= least_time(free, start, quarter=quarter) + 1e-9


@pytest.mark.parametrize("name", sorted(SHAPES))
def test_bound_at_most_the_least_time_on_shapes(name):
    free, start = SHAPES[name]
    b = lp_time_bound(_grid(free), start)
    assert b.optimal and b.t_lb <= least_time(free, start) + 1e-9
    assert b.t_lb <= b.primal and b.primal - b.t_lb <= 1e-6 * b.primal  # the safe dual is the value, nearly
    assert b.moves >= b.n_cells - 1 - 1e-9


@pytest.mark.parametrize("free, start, moves, quarters", [
    # by hand: a corridor from an end, straight; from its third cell: back 2, reverse, on 5
    (np.ones((1, 6), bool), (0, 0), 5, 0),
    (np.ones((1, 6), bool), (0, 2), 7, 2),
    # a 2x3 rectangle from a corner: along the long side, a U (2 quarter turns); from the middle of a long
    # side: to the corner, down, along, up (3); a walk with 2 turns from there would need a reversal or a
    # revisit (2 quarters and 2 moves more)
    (np.ones((2, 3), bool), (0, 0), 5, 2),
    (np.ones((2, 3), bool), (0, 1), 5, 3),
    (np.ones((3, 1), bool), (1, 0), 3, 2),
])
def test_bound_exact_where_the_optimum_is_known(free, start, moves, quarters):
    best = moves * MOVE + quarters * QUARTER
    assert least_time(free, start) == pytest.approx(best, abs=1e-9)
    b = lp_time_bound(_grid(free), start)
    assert b.t_lb == pytest.approx(best, rel=1e-8) and b.t_lb <= best
    assert b.moves == pytest.approx(moves, abs=1e-6) and b.quarter_turns == pytest.approx(quarters, abs=1e-6)


def test_overlap_cap_bounds_the_capped_walks():
    """With max_overlap the bound is at most the least T among walks within the cap (exhaustive, moves
    limited), at least the uncapped bound, and above it on some maps (the cap binds: walks with fewer
    revisits need more turns)."""
    rng = np.random.default_rng(7)
    raised = infeasible = 0
    for _ in range(20):
        free, start = _random_map(rng, most=10)
        n = int(_component(free, start).sum())
        base = lp_time_bound(_grid(free), start)
        for cap in (0.0, 0.2):
            b = lp_time_bound(_grid(free), start, max_overlap=cap)
            best = least_time_capped(free, start, int(math.floor((n - 1) * (1 + cap) + 1e-9)))
            if b.optimal:
                assert base.t_lb - 1e-6 <= b.t_lb <= best + 1e-9
                assert b.moves <= (n - 1) * (1 + cap) + 1e-6
                raised += b.t_lb > base.t_lb + 1e-6
            else:  # an infeasible relaxation proves that no walk is within the cap
                assert b.status == "infeasible" and best == math.inf
                infeasible += 1
    assert raised >= 5 and infeasible >= 5, (raised, infeasible)  # measured 10 and 12 of 40


def test_bound_below_the_planners_plans():
    for grid in (bm.datasets.floor_plan(20, 28, seed=1), bm.datasets.corridor_tree(4, 5, spacing=2, seed=0),
                 bm.GridMap(np.ones((9, 13), bool), connectivity=4)):
        g = bm.GridMap(grid.free, resolution=0.3, connectivity=4)
        start = tuple(int(v) for v in np.argwhere(g.free)[0])
        m = bm.cover(g, start).metrics
        b = lp_time_bound(g, start)
        assert b.optimal and b.n_cells == m["n_reachable"]
        assert b.t_lb <= m["time_s"] + 1e-9
        capped = lp_time_bound(g, start, max_overlap=max(m["overlap"], 0.0))
        assert capped.optimal and b.t_lb - 1e-6 <= capped.t_lb <= m["time_s"] + 1e-9


def test_one_cell_and_time_limit():
    one = np.zeros((3, 3), bool)
    one[1, 1] = True
    b = lp_time_bound(_grid(one), (1, 1))
    assert b.optimal and b.t_lb == 0.0 and b.n_cells == 1
    big = bm.datasets.floor_plan(60, 80, seed=0)
    start = tuple(int(v) for v in np.argwhere(big.free)[0])
    b = lp_time_bound(big, start, time_limit=1e-4)
    assert b.status == "time limit" and not b.optimal and math.isnan(b.t_lb)
    assert isinstance(b, LPBound)


@pytest.mark.parametrize("call, err, fragment", [
    (lambda g: lp_time_bound(g, (0, 1)), bm.DestinationError, "obstacle"),
    (lambda g: lp_time_bound(g, (5, 0)), bm.DestinationError, "outside"),
    (lambda g: lp_time_bound(g, (0, 0), tool=2), bm.ParameterError, "tool=1 only"),
    (lambda g: lp_time_bound(g, (0, 0), max_overlap=-0.1), bm.ParameterError, "max_overlap"),
    (lambda g: lp_time_bound(g, (0, 0), speed=0.0), bm.ParameterError, "speed"),
    (lambda g: lp_time_bound(g, (0, 0), time_limit=-1), bm.ParameterError, "time_limit"),
    (lambda g: lp_time_bound(g.free, (0, 0)), bm.ParameterError, "GridMap"),
    (lambda g: lp_time_bound(g, (0, 0), cuts=-1), bm.ParameterError, "cuts must be an integer"),
    (lambda g: lp_time_bound(bm.GridMap(np.zeros((2, 2), bool)), (0, 0)), bm.DestinationError, "obstacle"),
])
def test_bad_input(call, err, fragment):
    free = np.ones((2, 3), bool)
    free[0, 1] = False
    with pytest.raises(err, match=fragment):
        call(bm.GridMap(free, connectivity=4))


def _walk_point(comp: np.ndarray, path: list) -> np.ndarray:
    """The LP point of a walk (the module's argument, built here cell by cell): an end at each end, a pass at
    every inner position, over the columns of lp_bound._program."""
    from biasedmin.coverage.lp_bound import _columns, _neighbours

    flat, nb = _neighbours(comp)
    cell, d1, d2, _ = _columns(nb)
    where = {(int(c), int(a), int(b)): j for j, (c, a, b) in enumerate(zip(cell, d1, d2, strict=True))}
    ix = {int(f): i for i, f in enumerate(flat)}
    cols = comp.shape[1]
    at = [ix[r * cols + c] for r, c in path]

    def heading(i: int, j: int) -> int:  # the direction from path position i to position j
        return STEPS.index((path[j][0] - path[i][0], path[j][1] - path[i][1]))

    x = np.zeros(cell.size)
    x[where[(at[0], heading(0, 1), -1)]] += 1
    x[where[(at[-1], heading(-1, -2), -1)]] += 1
    for i in range(1, len(path) - 1):
        a, b = sorted((heading(i, i - 1), heading(i, i + 1)))
        key = (at[i], a, b) if (at[i], a, b) in where else (at[i], b, a)  # (W, N) is listed as (3, 0)
        x[where[key]] += 1
    return x


def test_every_walk_is_a_point_with_its_time():
    """The argument of the module docstring, checked on the planner's plans and greedy-like walks: the walk's
    point satisfies every constraint and its objective is the walk's T as coverage_metrics measures it."""
    from biasedmin.coverage.lp_bound import _neighbours, _program

    for grid in (bm.datasets.floor_plan(20, 28, seed=1), bm.datasets.corridor_tree(4, 5, spacing=2, seed=0)):
        g = bm.GridMap(grid.free, resolution=0.3, connectivity=4)
        start = tuple(int(v) for v in np.argwhere(g.free)[0])
        path = [tuple(int(v) for v in p) for p in bm.cover(g, start).path]
        comp = _component(g.free, start)
        flat, nb = _neighbours(comp)
        s = int(np.searchsorted(flat, start[0] * g.shape[1] + start[1]))
        c, a_ub, b_ub, a_eq, b_eq, _ = _program(nb, s, MOVE, QUARTER, None)
        x = _walk_point(comp, path)
        assert np.allclose(a_eq @ x, b_eq) and np.all(a_ub @ x <= b_ub + 1e-9)
        m = bm.coverage_metrics(g, path, reachable=comp)
        assert c @ x + MOVE == pytest.approx(m["time_s"], rel=1e-12)
