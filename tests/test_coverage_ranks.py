"""Rank tours (``bm.cover(..., rank_tours=k)``): the fewest lanes by a minimum cut, BMC transit fields on the
(cell, heading) graph, the local cost matrix of big maps, and the plan kept only when its time T is the
least."""

from __future__ import annotations

import itertools
import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.sparse.csgraph import dijkstra
from test_coverage import assert_legal, random_maps, reachable_oracle, replay_covered

import biasedmin as bm
from biasedmin._compile import njit
from biasedmin.coverage import _tour_kernels as RT
from biasedmin.coverage.tour_plan import RankOrder


def _n_ranks(free: np.ndarray, lab: np.ndarray) -> int:
    """Ranks of a labelling counted directly: maximal horizontal runs of H cells plus vertical runs of V."""
    n = 0
    rows, cols = free.shape
    for r in range(rows):
        for c in range(cols):
            if not free[r, c]:
                continue
            if lab[r, c] == 1 and not (c > 0 and free[r, c - 1] and lab[r, c - 1] == 1):
                n += 1
            if lab[r, c] == 0 and not (r > 0 and free[r - 1, c] and lab[r - 1, c] == 0):
                n += 1
    return n


@pytest.mark.parametrize("seed", range(12))
def test_rank_labels_are_a_minimum(seed):
    """The cut's labelling has as few ranks as the best of all 2^n labellings (brute force, n <= 12)."""
    rng = np.random.default_rng(seed)
    free = rng.random((3, 5)) >= 0.3
    while free.sum() > 12:
        free[tuple(rng.integers(0, [3, 5]))] = False
    cells = np.argwhere(free)
    best = None
    for bits in itertools.product((0, 1), repeat=len(cells)):
        lab = np.full(free.shape, -1)
        lab[tuple(cells.T)] = bits
        k = _n_ranks(free, lab)
        best = k if best is None else min(best, k)
    for side in ("source", "sink"):
        for noise in (0, 8):
            lab, n = RT.rank_labels(free, noise=noise, seed=seed, side=side)
            assert n == best == _n_ranks(free, lab), (side, noise)
            ptr, cells_r, axes = RT.ranks_of(lab)
            assert axes.size == n and np.sort(cells_r).tolist() == np.flatnonzero(free).tolist()


def test_transit_field_is_the_shortest_path_to_the_leader():
    """Dial's field on the (cell, heading) graph equals scipy's Dijkstra to the same leader on
    ``state_graph`` (reversed edges), for several leaders and turn costs: flat (any heading change alike) and
    by angle (a half turn dearer than a quarter, also below two quarters, where the half-turn edge matters)."""
    grid = bm.datasets.floor_plan(20, 26, seed=1, min_room=10, door=3)
    reach = grid.free
    flat = reach.reshape(-1).copy()  # writable, as the planner passes it: the kernels' compiled (cached) types
    n = flat.size
    rng = np.random.default_rng(0)
    c0 = int(np.flatnonzero(flat)[0])
    for turn_cost in ((1, 1), (4, 4), (7, 7), (3, 6), (3, 5), (2, 3)):
        A = RT.state_graph(reach, turn_cost).to_scipy()
        for h in range(4):  # the state graph's own turn weights, by angle
            for h2 in range(4):
                want = 0 if h == h2 else turn_cost[1] if abs(h - h2) == 2 else turn_cost[0]
                assert A[4 * c0 + h, 4 * c0 + h2] == want
        dist, head, nxt, qv = RT._buffers(n, turn_cost)  # reused: each search resets only what the last touched
        for i, cell in enumerate(rng.choice(np.flatnonzero(flat), 6, replace=False)):
            target = 4 * int(cell) + int(rng.integers(4))
            stop = 4 * int(rng.choice(np.flatnonzero(flat))) if i % 2 else -1  # an early stop, then a full one
            RT._field(flat, reach.shape[1], target, turn_cost, dist, head, nxt, qv, stop)
            if stop >= 0:
                continue
            ref = dijkstra(A.T.tocsr(), indices=target)
            ok = np.isfinite(ref)
            assert (dist[ok] == ref[ok]).all() and (dist[~ok] == RT.INF).all()


def _serpentine(turns: int) -> np.ndarray:
    """A one-cell corridor folded ``turns`` times: its far end is ``turns`` heading changes away."""
    free = np.zeros((2 * (turns // 2) + 1, 7), dtype=bool)
    free[::2] = True
    for i, r in enumerate(range(1, free.shape[0], 2)):
        free[r, 6 if i % 2 == 0 else 0] = True
    return free


@pytest.mark.parametrize("case", ["rooms", "serpentine"])
def test_cost_table_is_the_shortest_transit_of_every_pair(case):
    """``_cost_table`` (many fields swept side by side, Dial's buckets where the sweeps would not settle)
    equals scipy's Dijkstra on ``state_graph`` for every (exit, entry) pair and the start row, with flat and
    angle turn pricing; on the serpentine (120 heading changes end to end) the sweeps do not settle within
    their limit, so the fallback is what is checked there."""
    if case == "rooms":
        reach = bm.datasets.floor_plan(20, 26, seed=1, min_room=10, door=3).free
    else:
        reach = _serpentine(120)
    flat = reach.reshape(-1).copy()
    cols = reach.shape[1]
    rng = np.random.default_rng(1)
    free_cells = np.flatnonzero(flat)
    start = int(free_cells[0])
    for turn_cost in ((1, 1), (3, 6), (3, 5), (2, 3)):
        states = 4 * rng.choice(free_cells, 40, replace=False) + rng.integers(0, 4, 40)
        entries, exits = np.unique(states[:37]), np.unique(states[3:])
        idx, ahead = RT._sweep_graph(flat, cols)
        D = np.full((ahead.shape[1], 4, RT._LANES), RT._INF32, dtype=np.int32)
        D[idx[free_cells[-1]], 0, 0] = 0  # the field to the far end, from every state
        settled = RT._sweep_fields(ahead, D, np.int32(turn_cost[0]), np.int32(turn_cost[1]), RT._SWEEPS)
        assert (settled > 0) == (case == "rooms")
        C = RT._cost_table(flat, cols, entries, exits, start, turn_cost)
        A = RT.state_graph(reach, turn_cost).to_scipy()
        ref = dijkstra(A.T.tocsr(), indices=entries)  # row j: every state's cost to entries[j]
        want = np.vstack([ref[:, exits].T, ref[:, 4 * start : 4 * start + 4].min(axis=1)])
        assert np.isfinite(want).all() and C.shape == want.shape and (C == want).all(), turn_cost
    blocked = flat.copy()  # an entry cut off from the exits: INF, as Dial's field leaves it
    far = int(free_cells[-1])
    blocked[far - 1] = blocked[far - cols] = False
    C = RT._cost_table(blocked, cols, np.array([4 * far]), np.array([4 * start]), start, (3, 6))
    assert (C == RT.INF).all()
    # turn costs of 2**20 and more go to Dial's buckets (int64): the int32 sweeps could overflow. On a short
    # serpentine, as Dial's buckets run through every cost up to the largest distance (2**29 took minutes)
    huge, reach = (1 << 20, 1 << 21), _serpentine(6)
    flat, cols = reach.reshape(-1).copy(), reach.shape[1]
    start, far = int(np.flatnonzero(flat)[0]), int(np.flatnonzero(flat)[-1])
    en, ex = np.array([4 * far + 1, 4 * start]), np.array([4 * start + 2, 4 * far])
    C = RT._cost_table(flat, cols, en, ex, start, huge)
    ref = dijkstra(RT.state_graph(reach, huge).to_scipy().T.tocsr(), indices=en)
    assert (C == np.vstack([ref[:, ex].T, ref[:, 4 * start : 4 * start + 4].min(axis=1)])).all()


@njit(cache=False)
def _numba_argsort(a):
    return np.argsort(a)  # numba's own quicksort, the candidate lists' reference


def test_argsort_head_is_numbas_argsort_prefix():
    """``_argsort_head(a, K)`` is ``np.argsort(a)[:K]`` as numba computes it (not NumPy: their quicksorts
    order ties differently), ties included, for sizes around the insertion-sort cut (15) and cost-matrix
    rows: few distinct values (many ties), sorted, reversed and constant rows, INF entries."""
    rng = np.random.default_rng(3)
    for n in (0, 1, 2, 14, 15, 16, 17, 40, 333, 675):
        rows = [rng.integers(0, 4, n), rng.integers(0, 10**6, n), np.arange(n), np.arange(n)[::-1].copy(),
                np.full(n, 7), np.where(rng.random(n) < 0.1, RT.INF, rng.integers(0, 50, n))]
        for a in rows:
            a = np.ascontiguousarray(a, dtype=np.int64)
            full = _numba_argsort(a)
            for K in {0, 1, 5, 10, n // 2, n}:
                assert RT._argsort_head(a, K).tolist() == full[:K].tolist(), (n, K)


@pytest.mark.parametrize("maker", [lambda: bm.datasets.room_grid(3, 4, room=5, seed=2),
                                   lambda: bm.datasets.floor_plan(30, 40, seed=2, min_room=10, door=3)])
def test_rank_tour_kept_complete_legal_guarded_and_replayed(maker):
    """Where the rank tour is kept: every reachable cell covered, every move legal, faster (T) than the
    paper's procedure and than the incremental plan alone, and ``field="global"`` (each transit from a
    full ``bm.solve`` on the state graph) gives the same path and targets."""
    grid = maker()
    start = tuple(int(v) for v in np.argwhere(grid.free)[0])
    # the rank tour itself (not reordered), of the plain labellings (LP lanes: tests/test_coverage_lp_axes.py)
    plan = bm.cover(grid, start, reorder_rounds=0, shortcuts=False, lp_lanes=0)
    assert plan.metrics["planner"] == "rank tour" and plan.metrics["ranks"] > 0
    ref = reachable_oracle(grid.free, start, 1, 4, False)
    assert (plan.covered == ref).all() and (replay_covered(grid.free, plan.path, 1) == ref).all()
    assert_legal(grid.free, plan.path, 1, 4)
    paper = bm.cover(grid, start, policy="paper")
    assert plan.metrics["time_s"] < paper.metrics["time_s"]
    alone = bm.cover(grid, start, rank_tours=0, reorder_rounds=0, shortcuts=False)
    assert alone.metrics["planner"] == "incremental"
    assert plan.metrics["time_s"] < alone.metrics["time_s"]
    glob = bm.cover(grid, start, field="global", reorder_rounds=0, shortcuts=False, lp_lanes=0)
    assert glob.path == plan.path and glob.targets == plan.targets


def test_rank_tour_beats_greedy_on_a_small_room_plan():
    """Seed 0 of the benchmark's small-room plans: at least 25 % fewer turns than the paper's procedure (plain
    greedy) with less overlap (the benchmark measures the rest)."""
    grid = bm.datasets.floor_plan(60, 80, seed=0, min_room=10, door=3)
    start = tuple(int(v) for v in np.argwhere(grid.free)[0])
    # the rank tour itself (not reordered), of the plain labellings
    plan = bm.cover(grid, start, reorder_rounds=0, shortcuts=False, lp_lanes=0).metrics
    greedy = bm.cover(grid, start, policy="paper").metrics
    assert plan["planner"] == "rank tour"
    assert plan["turns"] <= 0.75 * greedy["turns"] and plan["overlap"] <= greedy["overlap"]


def test_search_pool_and_reorder():
    """The pool holds orders the search kept: permutations with orientations, the final order first, none
    cheaper than it; going on from an order never makes it dearer."""
    grid = bm.datasets.room_grid(3, 3, room=4, seed=1)
    start = tuple(int(v) for v in np.argwhere(grid.free)[0])
    reach = bm.cover(grid, start).reachable
    s = start[0] * grid.shape[1] + start[1]
    plan = RT.plan_tour(reach, s, 4, (0, 0, "source"), 500, n_pool=8)
    R = plan.ranks
    pool_t, pool_o = plan.pool
    assert 1 <= pool_t.shape[0] <= 8 and pool_t.shape[1] == R
    assert (pool_t[0] == plan.tour).all() and (pool_o[0] == plan.ori).all()
    final = RT.tour_cost(plan.C, plan.tour, plan.ori)
    for t, o in zip(pool_t, pool_o, strict=True):
        assert sorted(t.tolist()) == list(range(R)) and set(o.tolist()) <= {0, 1}
        assert RT.tour_cost(plan.C, t, o) >= final
    before = final
    plan = RT.reorder(plan, 2000, seed=3)
    assert RT.tour_cost(plan.C, plan.tour, plan.ori) <= before


@pytest.mark.parametrize("maker", [lambda: bm.datasets.room_grid(5, 6, room=5, seed=16),
                                   lambda: bm.datasets.floor_plan(60, 80, seed=23, min_room=10, door=3),
                                   lambda: bm.datasets.floor_plan(60, 80, seed=8, min_room=10, door=3),
                                   lambda: bm.datasets.floor_plan(60, 80, seed=25, min_room=10, door=3)])
def test_near_miss_searched_on(maker):
    """Maps where, under the old objective (turns + 0.25 moves, no more moves than greedy), the first four
    tours all missed narrowly: under T the plan kept is the fastest of those computed, no slower than greedy
    or than the plan without rank tours, complete and legal; the global field replays a splice exactly."""
    grid = maker()
    start = tuple(int(v) for v in np.argwhere(grid.free)[0])
    plan = bm.cover(grid, start, lp_lanes=0)  # the plain labellings' near misses
    greedy = bm.cover(grid, start, policy="paper").metrics
    m = plan.metrics
    assert m["rank_tours_tried"] >= 4 and m["time_s"] <= min(m["candidates"].values()) * (1 + 1e-12)
    assert m["time_s"] <= greedy["time_s"] * (1 + 1e-12)
    assert (plan.covered == reachable_oracle(grid.free, start, 1, 4, False)).all()
    assert_legal(grid.free, plan.path, 1, 4)
    alone = bm.cover(grid, start, rank_tours=0).metrics
    assert m["time_s"] <= alone["time_s"] * (1 + 1e-12)
    if "rank tour +" in m["planner"]:
        glob = bm.cover(grid, start, field="global", lp_lanes=0)
        assert glob.path == plan.path and glob.targets == plan.targets


def test_paper_first_then_rank_tours():
    """The last fallback, the paper's plan first and rank tours of the cells it left (small-room seed 25, where
    the old objective kept it; under T a plain rank tour wins there, so the step is run directly): every
    candidate is complete and legal and starts with the paper's plan itself; the one kept has 25 % fewer
    turns than greedy."""
    from biasedmin.coverage.metrics import PlanTime
    from biasedmin.coverage.rank_tour import TourSearch

    grid = bm.datasets.floor_plan(60, 80, seed=25, min_room=10, door=3)
    start = tuple(int(v) for v in np.argwhere(grid.free)[0])
    paper = bm.cover(grid, start, policy="paper")
    cols = grid.shape[1]
    flat = [np.array([r * cols + c for r, c in x], dtype=np.int64) for x in (paper.path, paper.targets)]
    search = TourSearch(paper.reachable, flat[0][0], 2, 0.25, PlanTime(cols, 1.0, 0.3, 0.52), math.inf, None,
                        paper_plan=tuple(flat))
    search.paper_first()
    best = search.best
    assert best is not None and best.splice is not None and best.splice.kind == "paper first" and search.tried >= 2
    path = [divmod(int(u), cols) for u in best.path]
    assert (replay_covered(grid.free, path, 1) == reachable_oracle(grid.free, start, 1, 4, False)).all()
    assert_legal(grid.free, path, 1, 4)
    assert path[: best.splice.cut] == paper.path[: best.splice.cut]
    assert best.splice.cut > 0.1 * len(paper.path)  # the shared part: at least the first 15 % of the cells
    assert bm.coverage_metrics(grid, path)["turns"] <= 0.75 * paper.metrics["turns"]


def _walled_maps(seed, count):
    """Random maps, half of them split by walls with one-cell doors (where splices are kept)."""
    rng = np.random.default_rng(seed)
    for _ in range(count):
        h, w = rng.integers(6, 30, 2)
        free = rng.random((h, w)) >= rng.uniform(0.05, 0.35)
        if rng.random() < 0.5:
            for c in range(4, w - 1, int(rng.integers(4, 8))):
                free[:, c] = False
                free[rng.integers(0, h), c] = True
        if free.any():
            yield free, tuple(int(v) for v in np.argwhere(free)[0])


def test_splices_guarded_complete_and_replayed_by_the_global_field():
    """Spliced plans (rank tour, then the incremental planner or the paper's procedure) on random walled
    maps: complete, legal, no slower than the paper's procedure, and the global field gives the same path and
    targets; splices are kept (under the old objective both kinds were; under T the paper-suffix kind may not
    be on these maps). The maps: the first 3, 3 and 2 of three seeds, of which 3 keep a splice (as many as of
    seed 1's first 60, session 10's 81-second instance) under the flat turn pricing these maps were picked
    with (by angle, at 1 m cells a quarter turn is 1 move, and fewer of them keep a splice)."""
    kinds, kept = set(), 0
    # the splices themselves, not their reordering
    flat = {"turn_pricing": "flat", "reorder_rounds": 0, "shortcuts": False, "lp_lanes": 0}
    for free, start in (m for seed, n in ((16, 3), (31, 3), (38, 2)) for m in _walled_maps(seed, n)):
        grid = bm.GridMap(free, connectivity=4)
        plan = bm.cover(grid, start, **flat)
        if not plan.metrics["planner"].startswith("rank tour +"):
            continue
        kinds.add(plan.metrics["planner"])
        kept += 1
        assert (plan.covered == reachable_oracle(free, start, 1, 4, False)).all()
        assert_legal(free, plan.path, 1, 4)
        assert plan.metrics["time_s"] <= bm.cover(grid, start, policy="paper").metrics["time_s"] * (1 + 1e-12)
        glob = bm.cover(grid, start, field="global", **flat)
        assert glob.path == plan.path and glob.targets == plan.targets
    assert kept >= 2 and kinds <= {"rank tour + incremental", "rank tour + paper"}


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_maps(max_side=12))
def test_random_maps_rank_tour_complete_and_never_slower_than_paper(data):
    free, start = data
    grid = bm.GridMap(free, connectivity=4)
    plan = bm.cover(grid, start)
    ref = reachable_oracle(free, start, 1, 4, False)
    assert (plan.covered == ref).all() and (replay_covered(free, plan.path, 1) == ref).all()
    if len(plan.path) > 1:
        assert_legal(free, plan.path, 1, 4)
    if plan.metrics["planner"].startswith("rank tour"):
        assert plan.metrics["time_s"] <= bm.cover(grid, start, policy="paper").metrics["time_s"] * (1 + 1e-12)


def test_rank_tours_are_kept_on_random_maps():
    """The random maps of the property tests do get rank tours (else those tests would test nothing new)."""
    rng = np.random.default_rng(5)
    kept = 0
    for _ in range(20):
        free = rng.random((12, 12)) >= 0.15
        start = tuple(int(v) for v in np.argwhere(free)[0])
        kept += bm.cover(bm.GridMap(free, connectivity=4), start, shortcuts=False,
                         lp_lanes=0).metrics["planner"] == "rank tour"
    assert kept >= 3


def test_rank_tours_parameter_checked():
    grid = bm.datasets.open_rectangle(6, 6)
    for bad in (-1, 2.5, True, "4"):
        with pytest.raises(bm.ParameterError, match="rank_tours"):
            bm.cover(grid, (0, 0), rank_tours=bad)
    assert bm.cover(grid, (0, 0), rank_tours=0).metrics["rank_tours_tried"] == 0


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_maps(max_side=12), st.sampled_from([4, 8]), st.integers(1, 2))
def test_default_never_slower_than_the_paper_procedure(data, connectivity, k):
    """The time objective: the default policy's estimated time T is never above the paper's procedure's (plain
    nearest-uncovered greedy), for any connectivity and tool size, and it covers the same cells."""
    free, start = data
    if start[0] + k > free.shape[0] or start[1] + k > free.shape[1]:
        return  # the footprint cannot stand on this start
    free = free.copy()
    free[start[0] : start[0] + k, start[1] : start[1] + k] = True
    grid = bm.GridMap(free, connectivity=connectivity)
    plan = bm.cover(grid, start, tool=k)
    paper = bm.cover(grid, start, tool=k, policy="paper")
    assert plan.metrics["time_s"] <= paper.metrics["time_s"] * (1 + 1e-12)
    assert (plan.covered == paper.covered).all()


def test_time_objective_on_random_maps():
    """On cluttered random maps the plan kept is the one of least T among those computed (its T is the
    candidates' minimum, equal times broken by revisits), never slower than greedy and faster on some; the old
    ``overlap_guard`` option is refused."""
    rng = np.random.default_rng(0)
    faster = 0
    for _ in range(40):
        rows, cols = rng.integers(4, 30, 2)
        free = rng.random((rows, cols)) >= rng.uniform(0, 0.4)
        if rng.random() < 0.3:
            free[:, cols // 2] = False
        if not free.any():
            continue
        cells = np.argwhere(free)
        start = tuple(int(v) for v in cells[rng.integers(len(cells))])
        grid = bm.GridMap(free, connectivity=int(rng.choice([4, 8])))
        paper = bm.cover(grid, start, policy="paper").metrics
        m = bm.cover(grid, start).metrics
        assert math.isclose(m["time_s"], min(m["candidates"].values()), rel_tol=1e-12)
        assert math.isclose(m["candidates"][m["planner"]], m["time_s"], rel_tol=1e-12)
        assert m["time_s"] <= paper["time_s"] * (1 + 1e-12)
        faster += m["time_s"] < 0.999 * paper["time_s"]
    assert faster >= 5
    with pytest.raises(bm.ParameterError, match="overlap_guard"):
        bm.cover(bm.datasets.open_rectangle(4, 4), (0, 0), overlap_guard=1)


@pytest.mark.parametrize("threads", [1, 3])
def test_local_cost_matrix_lists_the_nearest_ranks_exactly(monkeypatch, threads):
    """The local cost matrix: each oriented rank's K listed successors are its K nearest first states of
    other ranks, at their shortest-path costs on the (cell, heading) graph (scipy's Dijkstra from its end
    state; from every heading at the start), and its reach is no more than any unlisted rank's cost. With
    its rows shared by ``threads`` threads (every row threaded here: ``_NEAR_ROWS`` 1) as with one."""
    monkeypatch.setattr(RT, "_NEAR_ROWS", 1)
    monkeypatch.setattr(RT, "_NEAR_THREADS", threads)
    monkeypatch.setattr(RT, "_near_threads", lambda: threads)  # whatever the cores of this machine
    grid = bm.datasets.floor_plan(24, 30, seed=4, min_room=8, door=2)
    reach = grid.free
    lab, _ = RT.rank_labels(reach)
    ptr, cells, axes = RT.ranks_of(lab)
    R, cols, K, turn_cost = axes.size, reach.shape[1], 6, (3, 5)
    entries = np.array([4 * RT._oriented(ptr, cells, axes, r, o)[0][0] + RT._oriented(ptr, cells, axes, r, o)[1]
                        for r in range(R) for o in range(2)], dtype=np.int64)
    exits = np.array([4 * RT._oriented(ptr, cells, axes, r, o)[0][-1] + RT._oriented(ptr, cells, axes, r, o)[1]
                      for r in range(R) for o in range(2)], dtype=np.int64)
    start = int(np.flatnonzero(reach.reshape(-1))[0])
    flat = reach.reshape(-1).copy()
    succ, scost, rad = RT._near_entries(flat, cols, entries, exits, start, turn_cost, K)
    A = RT.state_graph(reach, turn_cost).to_scipy()
    for a in [*range(0, 2 * R, 7), 2 * R]:
        src = [4 * start + h for h in range(4)] if a == 2 * R else [int(exits[a])]
        d = dijkstra(A, indices=src, min_only=True)[entries]
        if a < 2 * R:
            d[2 * (a // 2) : 2 * (a // 2) + 2] = np.inf  # the rank's own orientations
        listed = succ[a][succ[a] >= 0]
        assert listed.size == min(K, int(np.isfinite(d).sum()))
        assert (scost[a][: listed.size] == d[listed]).all()  # exact costs
        assert (np.sort(d)[: listed.size] == scost[a][: listed.size]).all()  # the nearest ones
        rest = np.setdiff1d(np.flatnonzero(np.isfinite(d)), listed)
        assert (d[rest] >= rad[a]).all()  # the reach bounds every unlisted cost from below


def test_local_rank_tours_on_big_maps_complete_least_time_and_replayed():
    """With the local cost matrix (a map above ``sink_search // 2`` cells, here by setting it to 0): the
    local rank tour is kept where its T is the least of the candidates, covers the flood fill, moves legally,
    and ``field="global"`` rebuilds the same path from full BMC equilibria; ``local_ranks=0`` turns it off. The
    same with the LP's lanes forced in it (``lp_big``, on by default: ``"rank tour (local, LP lanes)"``)."""
    grid = bm.datasets.room_grid(3, 4, room=5, seed=2)
    start = tuple(int(v) for v in np.argwhere(grid.free)[0])
    for lp_big, name in ((0, "rank tour (local)"), (10**6, "rank tour (local, LP lanes)")):
        # the local tour itself (not reordered)
        plan = bm.cover(grid, start, sink_search=0, reorder_rounds=0, shortcuts=False, lp_big=lp_big)
        m = plan.metrics
        assert m["planner"] == name and m["ranks"] > 0
        assert m["candidates"][name] == min(m["candidates"].values()) == m["time_s"]
        assert (plan.covered == reachable_oracle(grid.free, start, 1, 4, False)).all()
        assert_legal(grid.free, plan.path, 1, 4)
        glob = bm.cover(grid, start, sink_search=0, field="global", reorder_rounds=0, shortcuts=False, lp_big=lp_big)
        assert glob.path == plan.path and glob.targets == plan.targets
    off = bm.cover(grid, start, sink_search=0, local_ranks=0, reorder_rounds=0, shortcuts=False)
    assert not off.metrics["planner"].startswith("rank tour (local")
    assert not any(n.startswith("rank tour (local") for n in off.metrics["candidates"])


def test_splices_compute_both_kinds_and_each_is_complete(monkeypatch):
    """Every splice cut is completed both ways, by the incremental planner (each weighting) and by the
    paper's procedure, and every spliced candidate covers the reachable set with legal moves, whether or not
    it is kept (the stronger form of the test above, which under T can only ask for the kinds kept)."""
    from biasedmin.coverage.rank_tour import TourSearch

    seen = []
    keep = TourSearch.keep

    def spy(self, path, plan):
        if plan.splice is not None and plan.splice.rank_tour_first:
            seen.append((plan.splice.kind, plan.splice.cut, np.asarray(path).copy()))
        return keep(self, path, plan)

    monkeypatch.setattr(TourSearch, "keep", spy)
    checked = 0
    for free, start in _walled_maps(1, 60):
        seen.clear()
        grid = bm.GridMap(free, connectivity=4)
        bm.cover(grid, start, lp_lanes=0)  # the plain labellings' splices
        if not seen:
            continue
        oracle = reachable_oracle(free, start, 1, 4, False)
        by_cut: dict = {}
        for kind, cut, path in seen:
            by_cut.setdefault(cut, set()).add(kind)
            cov = np.zeros(free.size, bool)
            cov[path] = True
            assert (cov.reshape(free.shape) == oracle).all()
            assert_legal(free, [divmod(int(u), free.shape[1]) for u in path], 1, 4)
        assert all(kinds == {"incremental", "paper"} for kinds in by_cut.values()), by_cut
        checked += 1
        if checked == 3:
            break
    assert checked == 3


def test_kept_tour_drops_its_cost_matrices_and_pool():
    """A kept rank tour (dense and local) holds no cost matrix nor pool, the big arrays that the orders walked
    during the search hold; its path and targets are the walk of its own order."""
    from biasedmin.coverage.metrics import PlanTime
    from biasedmin.coverage.rank_tour import TourSearch

    grid = bm.datasets.room_grid(3, 4, room=5, seed=2)
    reach = grid.free.copy()  # writable, as the planner's reachable set: the kernels' compiled (cached) types
    s = int(np.flatnonzero(reach.reshape(-1))[0])
    obj = PlanTime(reach.shape[1], 1.0, 0.3, 0.52)
    search = TourSearch(reach, s, 2, 0.25, obj, math.inf, None)
    best, _ = search.run()
    assert best is not None and best.splice is None and not best.local
    assert best.order.C is None and best.order.sp is None and best.order.pool is None
    assert all(w[3].order.C is not None and w[3].order.pool is not None for w in search.walked)
    path, targets, _ = RT.walk(reach, s, best.order, best.turn_cost)
    assert np.array_equal(path, best.path) and np.array_equal(targets, best.targets)
    local = TourSearch(reach, s, 2, 0.25, obj, math.inf, None)
    tour, _ = local.run_local(path, 8)
    assert tour is not None and tour.local and tour.order.sp is None and tour.order.pool is None
    assert all(w[3].order.sp is not None for w in local.walked)


def test_near_miss_gate_searches_on_only_within_five_percent():
    """The near-miss rule itself (the test above only sees it through whole plans, where under T it may not
    fire): a tour that misses the bar by 1 % is searched on (the deep search and 4 more labellings, so more
    than the 4 first orders), one that misses by 10 % is not, and whatever is kept beats the bar."""
    from biasedmin.coverage.metrics import PlanTime
    from biasedmin.coverage.rank_tour import TourSearch

    grid = bm.datasets.room_grid(3, 4, room=5, seed=2)
    reach = grid.free.copy()  # writable, as the planner's reachable set: the kernels' compiled (cached) types
    s = int(np.flatnonzero(reach.reshape(-1))[0])
    obj = PlanTime(reach.shape[1], 1.0, 0.3, 0.52)
    first, tried = TourSearch(reach, s, 4, 0.25, obj, math.inf, None).run()
    assert tried == 4 and first is not None
    t0 = obj.time(first.path)
    far, tried_far = TourSearch(reach, s, 4, 0.25, obj, t0 / 1.10, None).run()
    assert tried_far == 4
    near_bar = t0 / 1.01
    near, tried_near = TourSearch(reach, s, 4, 0.25, obj, near_bar, None).run()
    assert tried_near > 4
    assert far is None or obj.time(far.path) < t0 / 1.10
    assert near is None or obj.time(near.path) < near_bar


def test_later_rank_searches_run_within_the_work_budget(monkeypatch):
    """The searches after the first labellings (near misses, splices, more labellings, paper first) and the
    tie-broken first labellings run while their counted work fits the planning budget: all of them on a
    105-cell map where every one runs and loses; with a zero budget only the two extreme minimum cuts, and the
    plan is still complete, legal and no slower than the paper's."""
    from biasedmin.coverage import rank_tour

    free, start = list(_walled_maps(38, 3))[2]
    grid = bm.GridMap(free, connectivity=4)
    # the plain labellings' searches (with LP lanes the forced ones: tests/test_coverage_lp_axes.py)
    full = bm.cover(grid, start, lp_lanes=0).metrics
    assert full["budget_skips"] == 0 and full["rank_tours_tried"] > 4
    monkeypatch.setattr(rank_tour, "US_BUDGET", 0.0)
    monkeypatch.setattr(rank_tour, "US_PER_CELL", 0.0)
    cut = bm.cover(grid, start, lp_lanes=0)
    assert cut.metrics["budget_skips"] > 0 and cut.metrics["rank_tours_tried"] == rank_tour._RANK_ALWAYS == 2
    assert (cut.covered == reachable_oracle(free, start, 1, 4, False)).all()
    assert_legal(free, cut.path, 1, 4)
    assert cut.metrics["time_s"] <= bm.cover(grid, start, policy="paper").metrics["time_s"] * (1 + 1e-12)


def test_planning_budget_counts_the_portfolio(monkeypatch):
    """The budget is the whole plan's: the work of the portfolio's plans counts against it (so what the
    portfolio spends is not given to the rank searches again). Priced at a whole budget's worth, the same
    105-cell map skips every later search and the tie-broken labellings, as with no budget at all; priced at
    nothing, it runs them all, as by default."""
    from biasedmin.coverage import portfolio, rank_tour

    free, start = list(_walled_maps(38, 3))[2]
    grid = bm.GridMap(free, connectivity=4)
    monkeypatch.setattr(portfolio, "US_PLAN_CELL", 0.0)
    monkeypatch.setattr(portfolio, "US_WALK_NODE", 0.0)
    free_plans = bm.cover(grid, start, lp_lanes=0).metrics  # the plain labellings' searches
    assert free_plans["budget_skips"] == 0 and free_plans["rank_tours_tried"] > 4
    n = int(free_plans["n_reachable"])
    monkeypatch.setattr(portfolio, "US_PLAN_CELL", (rank_tour.US_BUDGET + rank_tour.US_PER_CELL * n) / n)
    dear = bm.cover(grid, start, lp_lanes=0)
    assert dear.metrics["budget_skips"] > 0 and dear.metrics["rank_tours_tried"] == rank_tour._RANK_ALWAYS
    assert (dear.covered == reachable_oracle(free, start, 1, 4, False)).all()
    assert dear.metrics["time_s"] <= min(dear.metrics["candidates"].values()) * (1 + 1e-12)


def test_shared_matrices_equal_the_matrices_made_one_by_one():
    """The four first labellings' ranks and dense cost matrices from one field per distinct entry state are
    those plan_tour makes for each labelling alone (bit for bit), and they do share fields."""
    from biasedmin.coverage.rank_tour import rank_variant

    grid = bm.datasets.floor_plan(30, 40, seed=3, min_room=8, door=2)
    reach = reachable_oracle(grid.free, tuple(int(v) for v in np.argwhere(grid.free)[0]), 1, 4, False)
    s = int(np.flatnonzero(reach.reshape(-1))[0])
    pre = RT.shared_matrices(reach, s, 4, [rank_variant(i) for i in range(4)])
    entries = set()
    for i, (ptr, cells, axes, n_ranks, C) in enumerate(pre):
        alone = RT.plan_tour(reach, s, 4, rank_variant(i), 0)
        assert np.array_equal(ptr, alone.ptr) and np.array_equal(cells, alone.cells)
        assert np.array_equal(axes, alone.axes) and n_ranks == alone.min_ranks
        assert C.dtype == alone.C.dtype and np.array_equal(C, alone.C)
        entries |= set(RT._rank_ends(ptr, cells, axes)[0].tolist())
    assert len(entries) < sum(2 * p[2].size for p in pre)


def test_dense_rank_matrix_symmetric_under_reversal_and_kick_costs_exact():
    """What the rank-order search counts on: a transit reversed costs the same (``C[a, b] == C[b ^ 1, a ^ 1]``,
    so a reversed segment keeps its inner cost and a kick's cost is its three new edges less the local
    search's gain), checked on the dense matrices of random walled maps; and, as ``tour_cost`` counts them, the
    order it returns costs no more than the locally searched nearest-neighbour order it started from nor than
    any order of its pool (each was kept at no more than the best cost at the time)."""
    from biasedmin.coverage import _tour_kernels as RT
    from biasedmin.coverage.rank_tour import rank_variant

    checked = 0
    for free, start in _walled_maps(5, 12):
        reach = reachable_oracle(free, start, 1, 4, False)
        s = start[0] * free.shape[1] + start[1]
        for i in range(2):
            plan = RT.plan_tour(reach, s, 4, rank_variant(i), 0)
            C, R = plan.C, plan.ranks
            if R < 8:
                continue
            inner = C[: 2 * R, : 2 * R]
            idx = np.arange(2 * R) ^ 1
            assert np.array_equal(inner, inner[np.ix_(idx, idx)].T)
            nn = RT.tour_cost(C, plan.tour, plan.ori)
            kicked = RT.reorder(replace(plan, tour=np.zeros(0, np.int64), ori=np.zeros(0, np.int64)), 400, 4, 3)
            t_cost = RT.tour_cost(C, kicked.tour, kicked.ori)
            assert t_cost <= nn
            pool_t, pool_o = kicked.pool
            assert len(pool_t) > 1 and np.array_equal(pool_t[0], kicked.tour)
            assert all(t_cost <= RT.tour_cost(C, t, o) for t, o in zip(pool_t, pool_o, strict=True))
            assert sorted(kicked.tour.tolist()) == list(range(R))
            checked += 1
    assert checked >= 5


def test_plan_key_counts_revisits_as_distinct_cells_do():
    """``PlanTime.key``'s revisits (path length less its distinct cells, counted per cell) equal the count by
    ``np.unique`` on paths with and without repeats, and by hand on a small one."""
    from biasedmin.coverage.metrics import PlanTime

    obj = PlanTime(cols=7, resolution=0.3, speed=0.3, turn_rate=0.52)
    assert obj.key([0, 1, 2, 1, 0, 7])[1] == 2 and obj.key([5])[1] == 0 and obj.key([])[1] == 0
    rng = np.random.default_rng(4)
    for n in (2, 50, 5000):
        for hi in (n // 2 + 1, 10 * n):
            f = rng.integers(0, hi, n)
            assert obj.key(f)[1] == n - np.unique(f).size


def test_ranks_of_and_their_ends_match_a_scan_of_the_labels():
    """``ranks_of`` (whole arrays) against a scan cell by cell: the horizontal runs row by row, then the
    vertical ones column by column, each maximal, its cells in increasing order; ``_rank_ends`` against each
    oriented rank's first and last state as ``_oriented`` walks it. Random labellings (with -1 holes),
    none and one-cell maps among them."""
    rng = np.random.default_rng(3)
    labs = [rng.integers(-1, 2, size=(int(rng.integers(1, 12)), int(rng.integers(1, 12)))).astype(np.int8)
            for _ in range(60)] + [np.full((2, 3), -1, np.int8), np.ones((1, 1), np.int8)]
    for lab in labs:
        rows, cols = lab.shape
        runs = []
        for axis, outer, inner, cell in ((1, rows, cols, lambda i, j, c=cols: i * c + j),
                                         (0, cols, rows, lambda i, j, c=cols: j * c + i)):
            for i in range(outer):
                j = 0
                while j < inner:
                    if lab.flat[cell(i, j)] != axis:
                        j += 1
                        continue
                    run = []
                    while j < inner and lab.flat[cell(i, j)] == axis:
                        run.append(cell(i, j))
                        j += 1
                    runs.append((axis, run))
        ptr, cells, axes = RT.ranks_of(lab)
        assert axes.tolist() == [a for a, _ in runs]
        assert [cells[ptr[r]:ptr[r + 1]].tolist() for r in range(axes.size)] == [run for _, run in runs]
        entries, exits = RT._rank_ends(ptr, cells, axes)
        want = [(4 * int(cs[0]) + h, 4 * int(cs[-1]) + h) for r in range(axes.size) for o in range(2)
                for cs, h in [RT._oriented(ptr, cells, axes, r, o)]]
        assert list(zip(entries.tolist(), exits.tolist(), strict=True)) == want


def test_walk_compiled_matches_the_walk_on_full_fields():
    """``walk``'s compiled default (``_walk_order``: fields stopped where each transit starts) against its
    loop with ``field_to`` handing full fields (Dial's buckets, never stopped): the same path, targets and
    stops, for random rank orders and a covered start set (``covered0``), on a floor plan with rooms."""
    grid = bm.datasets.floor_plan(30, 40, seed=2, min_room=8, door=2)
    reach = grid.free
    flat = np.ascontiguousarray(reach.reshape(-1))
    cols, turn = reach.shape[1], RT.turns_of((3, 5))
    lab, _ = RT.rank_labels(reach)
    ptr, cells, axes = RT.ranks_of(lab)
    R = axes.size
    start = int(np.flatnonzero(flat)[0])
    dist, head, nxt, qv = RT._buffers(flat.size, turn)

    def full(state: int) -> np.ndarray:
        return RT._field(flat, cols, state, turn, dist, head, nxt, qv, -1).copy()

    rng = np.random.default_rng(5)
    for trial in range(6):
        order = RankOrder(ptr, cells, axes, rng.permutation(R).astype(np.int64), rng.integers(0, 2, R), R, None)
        done = None
        if trial % 2:
            done = np.zeros(flat.size, bool)
            done[cells[: cells.size // 3]] = True
        got = RT.walk(reach, start, order, turn, covered0=done)
        want = RT.walk(reach, start, order, turn, field_to=full, covered0=done)
        for g, w in zip(got, want, strict=True):
            assert g.dtype == w.dtype and g.tolist() == w.tolist()
        assert set(got[0].tolist()) | (set() if done is None else set(np.flatnonzero(done).tolist())) \
            == set(np.flatnonzero(flat).tolist())  # complete
