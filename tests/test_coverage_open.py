"""Open plans (issue 18): the forced-revisit bound (coverage/forced.py) against exhaustive shortest covering
walks on small maps and against networkx's articulation points, and the planner's plans above it."""

from __future__ import annotations

from collections import deque

import networkx as nx
import numpy as np
import pytest
from _gridcheck import component as _component

import biasedmin as bm
from biasedmin.coverage.forced import forced_revisits, separated_children


def _least_revisits(free: np.ndarray, start: tuple[int, int]) -> int:
    """Exhaustive: the fewest moves of any walk from ``start`` that visits every cell of its component (BFS
    over (cell, visited set)), less the |R| - 1 moves that enter a new cell."""
    comp = _component(free, start)
    cells = [tuple(int(v) for v in x) for x in np.argwhere(comp)]
    ix = {c: i for i, c in enumerate(cells)}
    nbs = [[ix[(r + dr, c + dc)] for dr, dc in ((-1, 0), (0, 1), (1, 0), (0, -1)) if (r + dr, c + dc) in ix]
           for r, c in cells]
    full = (1 << len(cells)) - 1
    s = ix[start]
    dist = {(s, 1 << s): 0}
    q = deque([(s, 1 << s)])
    while q:
        u, m = q.popleft()
        d = dist[(u, m)]
        if m == full:
            return d - (len(cells) - 1)
        for v in nbs[u]:
            key = (v, m | (1 << v))
            if key not in dist:
                dist[key] = d + 1
                q.append(key)
    raise AssertionError("unreachable")


def _random_map(rng: np.random.Generator) -> tuple[np.ndarray, tuple[int, int]]:
    """A small random map (holes of density 0.2-0.5 in up to 4 x 5) and a start, at most 13 cells connected."""
    while True:
        shape = (int(rng.integers(1, 5)), int(rng.integers(2, 6)))
        free = rng.random(shape) > rng.uniform(0.2, 0.5)
        cells = np.argwhere(free)
        if len(cells) == 0:
            continue
        start = tuple(int(v) for v in cells[int(rng.integers(len(cells)))])
        if 2 <= _component(free, start).sum() <= 13:
            return free, start


def test_bound_never_above_the_least_revisits_of_any_walk():
    rng = np.random.default_rng(18)
    tight = forced = 0
    for _ in range(150):
        free, start = _random_map(rng)
        lb, best = forced_revisits(free, start), _least_revisits(free, start)
        assert 0 <= lb <= best, (free.astype(int).tolist(), start, lb, best)
        tight += lb == best
        forced += lb > 0
    assert forced > 40  # the maps have dead ends, so the bound is tested where it says something
    assert tight > 100  # and is mostly exact on them


@pytest.mark.parametrize("seed", range(6))
def test_bound_exact_on_trees(seed):
    """On a tree the best walk is depth first ending at the cell farthest from the start: every edge twice but
    those on the path to that cell, so |R| - 1 - eccentricity revisits; the bound says the same."""
    rng = np.random.default_rng(seed)
    free = np.zeros((9, 9), bool)
    free[4, 4] = True
    for _ in range(40):  # grow a tree: add a cell next to exactly one tree cell
        cand = [(r, c) for r in range(9) for c in range(9) if not free[r, c]
                and sum(free[r + dr, c + dc] for dr, dc in ((-1, 0), (0, 1), (1, 0), (0, -1))
                        if 0 <= r + dr < 9 and 0 <= c + dc < 9) == 1]
        free[cand[int(rng.integers(len(cand)))]] = True
    g = nx.grid_2d_graph(9, 9)
    g.remove_nodes_from([tuple(x) for x in np.argwhere(~free)])
    assert nx.is_tree(g)
    for start in [tuple(int(v) for v in x) for x in np.argwhere(free)][::7]:
        ecc = max(nx.single_source_shortest_path_length(g, start).values())
        assert forced_revisits(free, start) == g.number_of_nodes() - 1 - ecc


def test_pockets_match_networkx():
    """The pairs (a, C) the bound counts, from networkx: for every cell a, the components C of the map less a
    that do not hold the start; their number is the sum of the separated flags, and the pairs whose C holds
    a cell e are the flags on e's tree path."""
    rng = np.random.default_rng(5)
    for _ in range(12):
        free = rng.random((9, 11)) > 0.3
        start = tuple(int(v) for v in np.argwhere(free)[0])
        comp = _component(free, start)
        sep, path = separated_children(comp, start[0] * 11 + start[1])
        g = nx.grid_2d_graph(9, 11)
        g.remove_nodes_from([tuple(x) for x in np.argwhere(~comp)])
        holds = {e: 0 for e in g.nodes}
        n_pairs = 0
        for a in g.nodes:
            for c in nx.connected_components(g.subgraph(set(g.nodes) - {a})):
                if start not in c:
                    n_pairs += 1
                    for e in c:
                        holds[e] += 1
        assert int(sep.sum()) == n_pairs
        assert all(int(path[e]) == k for e, k in holds.items())
        assert forced_revisits(free, start) == n_pairs - max(holds.values())
        assert not sep[~comp].any() and not path[~comp].any()


def test_by_hand():
    free = np.zeros((3, 7), bool)
    free[1] = True
    assert forced_revisits(free, (1, 0)) == 0  # a corridor from its end
    assert forced_revisits(free, (1, 2)) == 2  # from the third cell: two back to the start, then on
    two = np.zeros((5, 9), bool)
    two[:2, :4] = two[3:, :4] = True
    two[2, 1] = True  # a 2x4 room above, one below, joined through the one cell (2, 1)
    two[:2, 5:] = True
    two[0, 4] = True  # a third room, east of the first, through the door (0, 4)
    # the walk ends in one side room; the east one is left again: the move back into the door's inner cell
    # (0, 5) (the rest of the room is a pocket behind it), into the door (0, 4), into (0, 3): 3; the same 3 on
    # the way out of the south room, by (3, 1), (2, 1), (1, 1)
    assert forced_revisits(two, (0, 0)) == 3
    with pytest.raises(ValueError, match="not a reachable cell"):
        forced_revisits(two, (2, 0))


def test_planner_plans_above_the_bound():
    """The kept plans revisit at least the forced count (a floor plan with wide doors, a corridor tree: there
    the bound is most of the revisits)."""
    for grid in (bm.datasets.floor_plan(30, 40, seed=1), bm.datasets.corridor_tree(6, 6, spacing=2, seed=0)):
        start = tuple(int(v) for v in np.argwhere(grid.free)[0])
        plan = bm.cover(grid, start)
        n = int(plan.reachable.sum())
        lb = forced_revisits(plan.reachable, start)
        assert plan.metrics["moves"] - (n - 1) >= lb
    assert lb > n // 4  # the tree: most dead ends are walked out again


# ------------------------------------------------------------------ the time floor: balanced lanes (mu)
_Q = (np.pi / 2 / 0.52) / (0.3 / 0.3)  # a quarter turn in moves at the defaults (0.3 m cells, 0.3 m/s)


def _least_time(free: np.ndarray, start: tuple[int, int]) -> tuple[float, int]:
    """Exhaustive: the least T (in moves, a quarter turn ``_Q``) of any complete walk from ``start``, and the
    fewest quarter turns of any (Dijkstra over (cell, heading, visited set); the first move's heading is free)."""
    import heapq

    comp = _component(free, start)
    cells = [tuple(int(v) for v in x) for x in np.argwhere(comp)]
    ix = {c: i for i, c in enumerate(cells)}
    dirs = ((-1, 0), (0, 1), (1, 0), (0, -1))
    step = [[ix.get((r + dr, c + dc), -1) for dr, dc in dirs] for r, c in cells]
    full = (1 << len(cells)) - 1
    out = []
    for move, quarter in ((1.0, _Q), (0.0, 1.0)):
        s = ix[start]
        best = {(s, 4, 1 << s): 0.0}
        heap = [(0.0, s, 4, 1 << s)]
        while heap:
            d, u, h, m = heapq.heappop(heap)
            if d > best[(u, h, m)]:
                continue
            if m == full:
                out.append(d)
                break
            for h2, v in enumerate(step[u]):
                if v < 0:
                    continue
                turn = 0 if h in (4, h2) else (2 if abs(h - h2) == 2 else 1)
                key = (v, h2, m | (1 << v))
                nd = d + move + turn * quarter
                if nd < best.get(key, np.inf) - 1e-12:
                    best[key] = nd
                    heapq.heappush(heap, (nd, *key))
    return out[0], int(round(out[1]))


def _exact_mu(free: np.ndarray) -> int:
    """mu by enumeration: every set A of column runs, then the row runs of the cells A leaves."""
    from biasedmin.coverage.sweeps import _run_ids

    h, v, _, n_v = _run_ids(free)
    best = 10**9
    for bits in range(1 << n_v):
        left = ((bits >> v) & 1) == 0
        best = min(best, max(bin(bits).count("1"), np.unique(h[left]).size))
    return best


def test_balanced_lanes_is_mu_on_small_maps():
    from biasedmin.coverage.sweeps import balanced_lanes

    rng = np.random.default_rng(3)
    for _ in range(40):
        free = rng.random((int(rng.integers(1, 5)), int(rng.integers(1, 6)))) > 0.25
        if free.any() and _run_ids_count(free) <= 12:
            assert balanced_lanes(free) == _exact_mu(free), free.astype(int).tolist()
    assert balanced_lanes(np.ones((40, 60), bool)) == 40  # a rectangle: all rows or all columns


def _run_ids_count(free):
    from biasedmin.coverage.sweeps import _run_ids

    return _run_ids(free)[3]


def test_time_floor_never_above_the_least_time_of_any_walk():
    from biasedmin.coverage.metrics import PlanTime
    from biasedmin.coverage.sweeps import balanced_lanes, fewest_lanes, time_floor

    rng = np.random.default_rng(11)
    obj = PlanTime(8, 0.3, 0.3, 0.52)
    sharper = 0
    for i in range(60):
        free, start = _random_map(rng) if i % 3 else (np.ones((int(rng.integers(2, 4)), int(rng.integers(2, 5))), bool),
                                                      (0, 0))
        comp = _component(free, start)
        n, tau, mu = int(comp.sum()), fewest_lanes(comp), balanced_lanes(comp)
        t_best, q_best = _least_time(free, start)
        assert max(tau - 1, 2 * mu - 2, 0) <= q_best  # quarter turns of any walk
        floor = time_floor(obj, n, tau, forced_revisits(comp, start), mu) / (0.3 / 0.3)
        assert floor <= t_best + 1e-9, (free.astype(int).tolist(), start, floor, t_best)
        sharper += time_floor(obj, n, tau) < floor - 1e-9
        if i % 3 == 0:  # a rectangle from its corner: the boustrophedon is the least time and meets the floor
            assert floor == pytest.approx(t_best)
    assert sharper > 15


# ------------------------------------------------------------------ region tours on bigger maps: bigger regions
def test_region_size_doubles_above_the_threshold_and_the_planner_uses_it(monkeypatch):
    from biasedmin.coverage import sweeps

    assert sweeps.region_size(sweeps._BIG_REGIONS, 3000) == 3000
    assert sweeps.region_size(sweeps._BIG_REGIONS + 1, 3000) == 6000
    grid = bm.GridMap(bm.datasets.floor_plan(40, 56, seed=1).free, connectivity=4, resolution=0.3)
    start = tuple(int(v) for v in np.argwhere(grid.free)[0])
    monkeypatch.setattr(sweeps, "US_PER_CELL", float("inf"))
    sizes, regions = [], []

    class Recorded(sweeps.RegionTour):
        def plan(self, guide, ranks=None):
            out = super().plan(guide, ranks)
            sizes.append(self.size)
            regions.append(out.regions)
            return out

    monkeypatch.setattr(sweeps, "RegionTour", Recorded)
    # the passes on one start: a region tour among the runner-ups (planner.RUNNERS) would get passes of its own
    from biasedmin.coverage import planner as PL

    monkeypatch.setattr(PL, "RUNNERS", 1)
    cfg = dict(sink_search=400, region_cells=150, region_max=10_000, lp_big=0)  # the plain region tours
    small = bm.cover(grid, start, **cfg).metrics
    n = small["n_reachable"]
    monkeypatch.setattr(sweeps, "_BIG_REGIONS", n - 1)  # this map now counts as big
    big = bm.cover(grid, start, **cfg).metrics
    assert sizes[0] == 150 and sizes[-1] == 300
    assert regions[-1] < regions[0]
    for m in (small, big):  # either way the kept plan has the least T of its candidates, complete
        assert m["time_s"] <= min(m["candidates"].values()) * (1 + 1e-12) and m["coverage_ratio"] == 1.0
    assert {k: v for k, v in big["candidates"].items() if k != "region tour"} == \
        {k: v for k, v in small["candidates"].items() if k != "region tour"}


# ------------------------------------------------------------------ region tours polished across their regions
def _legal_complete(path: np.ndarray, reach: np.ndarray, start: int) -> None:
    cols = reach.shape[1]
    assert path[0] == start and reach.ravel()[path].all()
    r, c = np.divmod(path, cols)
    assert (np.abs(np.diff(r)) + np.abs(np.diff(c)) == 1).all()
    assert np.unique(path).size == int(reach.sum())


@pytest.mark.parametrize("seed", [0, 3])
def test_polish_is_a_complete_walk_no_dearer_on_its_matrix(seed):
    from biasedmin.coverage import _tour_kernels as RT
    from biasedmin.coverage import sweeps

    free = bm.datasets.floor_plan(40, 56, seed=seed).free
    start = tuple(int(v) for v in np.argwhere(free)[0])
    reach = _component(free, start)
    s = start[0] * free.shape[1] + start[1]
    search = sweeps.RegionTour(reach, s, (3, 6), 150, 200)
    ranks = search.labels()
    out = search.plan(np.flatnonzero(reach.ravel()), ranks)
    sp = search.local_matrix(ranks, 16)
    tour0, path0 = out.order.tour.copy(), out.path.copy()
    pol = search.polish(out, sp)
    _legal_complete(pol.path, reach, s)
    assert sorted(pol.order.tour.tolist()) == list(range(out.ranks)) and pol.polished
    none = np.zeros((1, 0), np.int64)
    o, p = pol.order, out.order
    assert RT.tour_cost(none, o.tour, o.ori, sp) <= RT.tour_cost(none, p.tour, p.ori, sp)
    # the region tour itself is left as it was
    assert not out.polished and np.array_equal(out.order.tour, tour0) and np.array_equal(out.path, path0)


def test_planner_region_candidate_never_dearer_with_the_polish(monkeypatch):
    from biasedmin.coverage import sweeps

    monkeypatch.setattr(sweeps, "US_PER_CELL", float("inf"))
    # the reorder pass off: it follows whichever plan is kept, and the polish's counted work shrinks its allowance
    cfg = dict(sink_search=400, region_cells=400, region_max=10_000, reorder_rounds=0, shortcuts=False)
    gained = 0
    for seed in range(3):
        grid = bm.GridMap(bm.datasets.floor_plan(60, 80, seed=seed).free, connectivity=4, resolution=0.3)
        start = tuple(int(v) for v in np.argwhere(grid.free)[0])
        on = bm.cover(grid, start, **cfg)
        with monkeypatch.context() as mp:
            mp.setattr(sweeps.RegionTour, "polish", lambda self, out, sp: out)  # the region tours as before
            off = bm.cover(grid, start, **cfg).metrics
        m = on.metrics
        assert m["candidates"]["region tour"] <= off["candidates"]["region tour"] * (1 + 1e-12)
        assert {k: v for k, v in m["candidates"].items() if k != "region tour"} == \
            {k: v for k, v in off["candidates"].items() if k != "region tour"}
        assert m["time_s"] <= off["time_s"] * (1 + 1e-12) and m["coverage_ratio"] == 1.0
        gained += m["candidates"]["region tour"] < off["candidates"]["region tour"] * (1 - 1e-12)
        _legal_complete(on.path_array[:, 0] * grid.shape[1] + on.path_array[:, 1], on.reachable,
                        start[0] * grid.shape[1] + start[1])
    assert gained >= 1  # the polish found a cheaper order on at least one of the three


def test_polish_skipped_without_budget(monkeypatch):
    from biasedmin.coverage import sweeps

    calls = []
    real = sweeps.RegionTour.polish
    monkeypatch.setattr(sweeps.RegionTour, "polish", lambda self, out, sp: calls.append(1) or real(self, out, sp))
    grid = bm.GridMap(bm.datasets.floor_plan(40, 56, seed=1).free, connectivity=4, resolution=0.3)
    start = tuple(int(v) for v in np.argwhere(grid.free)[0])
    cfg = dict(sink_search=400, region_cells=150, region_max=10_000)
    monkeypatch.setattr(sweeps, "US_BUDGET", 1e12)  # room for both guides and both polishes
    bm.cover(grid, start, **cfg)
    assert len(calls) == 4  # one per guide and local matrix (16 and 64 successors)
    calls.clear()
    monkeypatch.setattr(sweeps, "polish_work", lambda n, k: float("inf"))
    assert "region tour" in bm.cover(grid, start, **cfg).metrics["candidates"] and not calls
    calls.clear()
    bm.cover(grid, start, **cfg, local_ranks=0)
    assert not calls
