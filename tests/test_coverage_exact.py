"""Exact room walks of the default coverage policy (``room_exact``): the branch-and-bound search against an
independent brute force over the same walk model on small rooms, and complete, legal plans with them."""

from __future__ import annotations

import heapq

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy import ndimage
from test_coverage import assert_legal, random_maps, reachable_oracle, replay_covered

import biasedmin as bm
from biasedmin.coverage import _kernels as K
from biasedmin.grid import DIRECTIONS

MC = 0.25  # the default move_cost
D4 = ((-1, 0), (0, 1), (1, 0), (0, -1))  # N, E, S, W = move indices 0..3


def brute_force(room: np.ndarray, start, heading: int, max_rev: int) -> float:
    """Fewest turns + MC x moves of a walk covering the room from ``start`` (covered, arrived with
    ``heading``), by Dijkstra over (cell, heading, covered set, revisits used, last step a revisit). Model:
    a step onto a covered cell is allowed only from a cell with no uncovered neighbour and must be followed
    by a step onto an uncovered one; at most ``max_rev`` such steps."""
    cells = [tuple(c) for c in np.argwhere(room)]
    idx = {c: i for i, c in enumerate(cells)}
    full = (1 << len(cells)) - 1
    s0 = (idx[start], heading, 1 << idx[start], 0, False)
    best = {s0: 0.0}
    heap = [(0.0, 0, s0)]
    tick = 1
    while heap:
        cost, _, s = heapq.heappop(heap)
        if cost > best[s] + 1e-12:
            continue
        u, h, mask, revs, last = s
        if mask == full:
            return cost
        r, c = cells[u]
        nbrs = [(k, idx[(r + dr, c + dc)]) for k, (dr, dc) in enumerate(D4) if (r + dr, c + dc) in idx]
        has_new = any(not (mask >> v) & 1 for _, v in nbrs)
        for k, v in nbrs:
            new = not (mask >> v) & 1
            if not new and (has_new or last or revs >= max_rev):
                continue
            nc = cost + MC + (1.0 if h >= 0 and k != h else 0.0)
            ns = (v, k, mask | (1 << v), revs + (0 if new else 1), not new)
            if nc < best.get(ns, np.inf) - 1e-12:
                best[ns] = nc
                heapq.heappush(heap, (nc, tick, ns))
                tick += 1
    return np.inf


def kernel(room: np.ndarray, start, heading: int, max_rev: int):
    rows, cols = room.shape[0] + 2, room.shape[1] + 2
    free = np.zeros((rows, cols), bool)
    free[1:-1, 1:-1] = room
    g = bm.GridMap(free, connectivity=4)
    moves = np.ascontiguousarray(g.moves.reshape(-1))
    offs = (DIRECTIONS[:, 0] * cols + DIRECTIONS[:, 1]).astype(np.int64)
    region = np.where(free.reshape(-1), 0, -1).astype(np.int64)
    uncov = free.reshape(-1).astype(np.int64)
    s = (start[0] + 1) * cols + start[1] + 1
    uncov[s] = 0
    onst = np.zeros(rows * cols, np.int64)
    mark = np.zeros(rows * cols, np.int64)
    out = K.room_walks(moves, offs, 4, region, 0, np.flatnonzero(region == 0), uncov, free.reshape(-1), s, heading,
                       int(room.sum()) - 1, max_rev, MC, 10**7, 0.0, onst, mark, cols)
    assert not onst.any() and not mark.any(), "scratch arrays not restored"
    return out, free, s, cols


def walk_cost(free, s, cols, heading, walk):
    """Turns + MC x moves of a walk given as flat cells after s; checks unit moves inside the room."""
    cost, h, prev = 0.0, heading, s
    for v in walk:
        dr, dc = divmod(v, cols)[0] - divmod(prev, cols)[0], divmod(v, cols)[1] - divmod(prev, cols)[1]
        k = D4.index((dr, dc))
        assert free.flat[v]
        cost += MC + (1.0 if h >= 0 and k != h else 0.0)
        h, prev = k, v
    return cost


@st.composite
def small_rooms(draw):
    rows, cols = draw(st.integers(2, 4)), draw(st.integers(2, 4))
    rng = np.random.default_rng(draw(st.integers(0, 2**31 - 1)))
    room = rng.random((rows, cols)) >= draw(st.floats(0.0, 0.3))
    lab, n = ndimage.label(room)
    if n == 0:
        room[0, 0] = True
        lab, n = ndimage.label(room)
    room = lab == 1 + int(np.argmax(np.bincount(lab.ravel())[1:]))
    cells = np.argwhere(room)
    start = tuple(int(v) for v in cells[draw(st.integers(0, len(cells) - 1))])
    return room, start, draw(st.integers(-1, 3)), draw(st.integers(0, 2))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(small_rooms())
def test_room_walks_reach_the_brute_force_minimum(case):
    room, start, heading, max_rev = case
    if room.sum() < 2:
        return
    (n_c, states, costs, walks, lens, exhausted, _), free, s, cols = kernel(room, start, heading, max_rev)
    ref = brute_force(room, start, heading, max_rev)
    assert not exhausted
    if not np.isfinite(ref):
        assert n_c == 0
        return
    assert n_c >= 1
    assert np.allclose(costs, ref), (costs, ref)
    for i in range(n_c):
        walk = walks[i, : lens[i]]
        assert set(walk) | {s} == set(np.flatnonzero(free)), "the walk does not cover the room"
        assert walk_cost(free, s, cols, heading, walk) == pytest.approx(costs[i])
        assert states[i] == walk[-1] * 4 + D4.index(tuple(np.subtract(divmod(walk[-1], cols),
                                                                           divmod(walk[-2] if len(walk) > 1 else s,
                                                                                  cols))))


@pytest.mark.parametrize(("start", "heading", "turns"), [((2, 0), 1, 8), ((0, 2), 2, 8), ((0, 0), 1, 8)])
def test_five_by_five_room_from_its_doors(start, heading, turns):
    """A 5 x 5 room entered at a mid-wall or corner door: a Hamiltonian lane sweep, 8 turns (the brute force
    over all walks of the model is too slow in Python here; 8 = 2 x (5 lanes - 1) is the fewest for 5 lanes
    and the matching bound proves at least 4 runs are needed after any first run)."""
    (n_c, _, costs, walks, lens, exhausted, _), *_ = kernel(np.ones((5, 5), bool), start, heading, 2)
    assert not exhausted and n_c >= 1
    assert costs.min() == pytest.approx(turns + MC * 24)
    assert (lens == 24).all()  # no revisit


def test_exact_walks_used_on_room_grids_and_cut_turns():
    """On grids of 5 x 5 rooms the default walks rooms exactly, covers everything, and the exact walks lower
    turns + move_cost x moves against the sweep plans alone (room_exact=0) on each of these maps."""
    for seed in range(3):
        grid = bm.datasets.room_grid(3, 4, room=5, seed=seed)
        start = tuple(int(v) for v in np.argwhere(grid.free)[0])
        a = bm.cover(grid, start, rank_tours=0, compare_paper=False, reorder_rounds=0, shortcuts=False).metrics
        b = bm.cover(grid, start, room_exact=0, rank_tours=0, compare_paper=False, reorder_rounds=0,
                     shortcuts=False).metrics
        assert a["coverage_ratio"] == b["coverage_ratio"] == 1.0
        assert a["rooms_exact"] >= 1 and b["rooms_exact"] == 0
        assert a["turns"] + MC * a["moves"] <= b["turns"] + MC * b["moves"]


@st.composite
def room_maps(draw):
    """Grids of small rooms (where exact walks are chosen), some cells blocked at random."""
    grid = bm.datasets.room_grid(draw(st.integers(1, 3)), draw(st.integers(1, 4)), room=draw(st.integers(2, 6)),
                                 door=draw(st.integers(1, 2)), extra_doors=draw(st.floats(0.0, 1.0)),
                                 seed=draw(st.integers(0, 10**6)))
    free = grid.free.copy()
    rng = np.random.default_rng(draw(st.integers(0, 2**31 - 1)))
    free &= rng.random(free.shape) >= draw(st.sampled_from([0.0, 0.0, 0.05, 0.15]))
    if not free.any():
        free[1, 1] = True
    cells = np.argwhere(free)
    return free, tuple(int(v) for v in cells[draw(st.integers(0, len(cells) - 1))])


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.one_of(room_maps(), random_maps(max_side=10)))
def test_exact_walks_complete_legal_and_replayed(data):
    """Complete and legal; ``field="global"`` (full BMC each step) replays the chosen walks move for move."""
    free, start = data
    grid = bm.GridMap(free, connectivity=4)
    a = bm.cover(grid, start, rank_tours=0, compare_paper=False)
    ref = reachable_oracle(free, start, 1, 4, False)
    assert (a.covered == ref).all()
    assert (replay_covered(free, a.path, 1) == ref).all()
    if len(a.path) > 1:
        assert_legal(free, a.path, 1, 4)
    b = bm.cover(grid, start, field="global", rank_tours=0, compare_paper=False)
    assert a.path == b.path and a.targets == b.targets
    assert a.metrics["rooms_exact"] == b.metrics["rooms_exact"]


def test_exact_walks_happen_on_the_property_maps():
    """The room maps of the property test do get exact walks (else it would test nothing new)."""
    used = 0
    for seed in range(10):
        grid = bm.datasets.room_grid(2, 3, room=5, seed=seed)
        used += bm.cover(grid, (1, 1), rank_tours=0, compare_paper=False).metrics["rooms_exact"]
    assert used >= 5


def test_room_exact_checked():
    with pytest.raises(bm.ParameterError):
        bm.cover(bm.datasets.open_rectangle(4, 4), (0, 0), room_exact=-1)


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 2**32 - 1))
def test_room_cuts_on_bit_masks_equal_the_scan(seed):
    """The exact search's cuts (pieces, dead ends, row/column matching of the uncovered room cells) computed on
    bit masks (rooms of <= 62 cells) equal the cell-by-cell scan with breadth-first search."""
    rng = np.random.default_rng(seed)
    h, w = int(rng.integers(1, 7)), int(rng.integers(1, 8))
    free = np.zeros((h + 2, w + 2), bool)
    free[1:-1, 1:-1] = rng.random((h, w)) < 0.8
    if not free.any():
        free[1, 1] = True
    grid = bm.GridMap(free, connectivity=4)
    W = free.shape[1]
    moves = np.ascontiguousarray(grid.moves.reshape(-1))
    offs = (DIRECTIONS[:, 0] * W + DIRECTIONS[:, 1]).astype(np.int64)
    lab, _ = ndimage.label(free)
    region = np.where(lab.reshape(-1) == lab.reshape(-1)[np.flatnonzero(free)[0]], 0, -1).astype(np.int64)
    cells = np.flatnonzero(region == 0).astype(np.int64)
    m = cells.size
    uncov = (rng.random(free.size) < 0.7).astype(np.int64) * (region == 0)
    onst = np.zeros(free.size, np.int64)
    onst[cells[rng.random(m) < 0.3]] = 1
    v = int(cells[rng.integers(m)])
    onst[v] += 1
    mark = np.zeros(free.size, np.int64)
    queue = np.empty(m + 1, np.int64)
    cr, cc = cells // W, cells % W
    want = K._room_pieces(cells, v, moves, offs, 4, region, 0, uncov, onst, mark, queue, 1, cr, cc,
                          np.zeros(free.shape[0], np.int64), np.zeros(W, np.int64))
    loc = {int(c): i for i, c in enumerate(cells)}
    nbm = np.zeros(m, np.int64)
    for i, c in enumerate(cells):
        for k in range(4):
            if (moves[c] >> k) & 1 and region[c + offs[k]] == 0:
                nbm[i] |= 1 << loc[int(c + offs[k])]
    u_mask = sum(1 << i for i, c in enumerate(cells) if uncov[c] > 0 and onst[c] == 0)
    got = K._room_pieces_bits(u_mask, loc[v], nbm, cr - cr.min(), cc - cc.min(), m)
    assert tuple(got) == tuple(want)


def test_walk_memo_answers_as_the_search_and_keys_every_input():
    """The memo of exact walks (``room_walks_memo``) against ``room_walks`` itself: a repeat is answered from
    the memo (a hit) with the same walks and nodes charged; another entry cell, another heading, one more
    covered cell or a tighter node budget is searched afresh and equals the search."""
    from biasedmin.coverage.incremental import walk_memo

    room = np.ones((4, 5), bool)
    (n_c, _, _, walks, lens, _, used), free, s, cols = kernel(room, (0, 0), 2, 2)
    moves = np.ascontiguousarray(bm.GridMap(free, connectivity=4).moves.reshape(-1))
    offs = (DIRECTIONS[:, 0] * cols + DIRECTIONS[:, 1]).astype(np.int64)
    region = np.where(free.reshape(-1), 0, -1).astype(np.int64)
    cells = np.flatnonzero(region == 0)
    memo = walk_memo(10_000, 64)

    def both(start, heading, uncov, budget):
        args = (moves, offs, 4, region, 0, cells, uncov, free.reshape(-1), start, heading,
                int((uncov[cells] > 0).sum()), 2, MC, budget, 0.0, np.zeros(free.size, np.int64),
                np.zeros(free.size, np.int64), cols)
        ref = K.room_walks(*args)
        got = K.room_walks_memo(memo, *args)
        assert got[0] == ref[0] and got[3] == ref[6]
        assert np.array_equal(got[2], ref[4])  # each walk's length, then its cells (the rest of a row is unused)
        assert all(np.array_equal(got[1][e, :n], ref[3][e, :n]) for e, n in enumerate(ref[4]))
        return int(memo[3 + memo[1]])

    uncov = free.reshape(-1).astype(np.int64)
    uncov[s] = 0
    assert both(s, 2, uncov, 10**7) == 0
    assert both(s, 2, uncov, 10**7) == 1  # the same search: answered by the memo
    assert both(s, 2, uncov, used + 1) == 2  # a budget it did not need: the same search
    assert both(s, 1, uncov, 10**7) == 2  # another heading
    other = s + 1
    u2 = uncov.copy()
    u2[other] = 0
    assert both(other, 1, u2, 10**7) == 2  # another entry and covered set
    u3 = uncov.copy()
    u3[s + cols] = 0
    assert both(s, 2, u3, 10**7) == 2  # one more covered cell
    assert both(s, 2, uncov, used // 2) == 2  # too tight a budget: searched, cut short like the search
    assert both(s, 2, uncov, used // 2) == 3
    memo = walk_memo(12, 4)  # too small for one walk: every search runs, nothing is kept
    assert both(s, 2, uncov, 10**7) == 0 and both(s, 2, uncov, 10**7) == 0 and int(memo[0]) == 4 + 5


def test_walk_memo_keeps_every_plan_of_the_portfolio(monkeypatch):
    """The whole default plan (portfolio of weightings, sink search, rank tours, splices) is the same bit for
    bit with the memo of exact walks and without it, on maps where the memo answers most walks."""
    from biasedmin.coverage import incremental

    for grid in (bm.datasets.room_grid(3, 4, room=5, seed=0), bm.datasets.room_grid(2, 3, room=5, seed=1)):
        start = tuple(int(v) for v in np.argwhere(grid.free)[0])
        seen = []
        rooms_of = incremental.Workspace.rooms_of

        def spy(self, width, seen=seen, rooms_of=rooms_of):
            rm = rooms_of(self, width)
            seen.append(rm.walk_memo)
            return rm

        monkeypatch.setattr(incremental.Workspace, "rooms_of", spy)
        with_memo = bm.cover(grid, start)
        hits = max(int(m[3 + m[1]]) if m[1] else 0 for m in seen)
        monkeypatch.setattr(incremental.Workspace, "rooms_of", rooms_of)
        monkeypatch.setattr(incremental, "MEMO_WORDS_PER_CELL", 0)
        without = bm.cover(grid, start)
        monkeypatch.undo()
        assert hits > 10
        assert with_memo.path == without.path and with_memo.targets == without.targets
        assert with_memo.metrics["candidates"] == without.metrics["candidates"]
        assert with_memo.metrics["rooms_exact"] == without.metrics["rooms_exact"]
