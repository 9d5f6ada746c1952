"""The kept plan's coverage pieces re-ordered (biasedmin.coverage.reorder): pieces cut as a loop over the path
cuts them, join costs against scipy's Dijkstra on the (cell, heading) graph, complete legal walks (covered set ==
flood fill of the reachable set), T never raised, the planner's kept plan of least T."""

from __future__ import annotations

import math

import numpy as np
import pytest
from _gridcheck import heading_graph
from scipy import ndimage
from scipy.sparse.csgraph import dijkstra

import biasedmin as bm
from biasedmin.coverage import _tour_kernels as RT
from biasedmin.coverage import reorder
from biasedmin.coverage.metrics import PlanTime
from biasedmin.coverage.reorder import K_VIEWS, PieceOrder, allowance, cut_pieces, reorder_pieces

TURN = (3, 6)


def _maps():
    d = bm.datasets
    out = [d.room_grid(3, 3, room=4, seed=0), d.floor_plan(30, 40, seed=0, min_room=6, door=1),
           d.floor_plan(36, 44, seed=3, min_room=6, door=1, furniture=1.0)]
    return [bm.GridMap(g.free, connectivity=4, resolution=0.3) for g in out]


def _first_free(grid):
    r, c = np.argwhere(grid.free)[0]
    return int(r), int(c)


def _flood(free, start):
    lab, _ = ndimage.label(free)  # 4-connected by default
    return lab == lab[start]


def _check_walk(grid, start, path_f):
    """Unit 4-moves on free cells from the start, every cell of the start's component visited."""
    cols = grid.shape[1]
    r, c = np.divmod(np.asarray(path_f), cols)
    assert (r[0], c[0]) == start
    assert np.all(np.abs(np.diff(r)) + np.abs(np.diff(c)) == 1), "a jump or a diagonal"
    assert grid.free[r, c].all(), "a move onto an obstacle"
    seen = np.zeros(grid.shape, bool)
    seen[r, c] = True
    assert (seen == _flood(grid.free, start)).all(), "coverage incomplete"


def _state_matrix(reach, turn):
    """The (cell, heading) graph built with loops: a move 1, a quarter turn turn[0], a half turn turn[1]."""
    return heading_graph(reach, 1.0, turn[0], turn[1])


def _paper_path(grid, start):
    plan = bm.cover(grid, start, policy="paper")
    p = plan.path_array
    return p[:, 0] * grid.shape[1] + p[:, 1]


def _pieces_by_loop(path):
    """The reference: walk the path, a new piece wherever a position enters a new cell after one that did not."""
    seen, pieces, prev_new = set(), [], False
    for u in path:
        new = u not in seen
        seen.add(u)
        if new and prev_new:
            pieces[-1].append(u)
        elif new:
            pieces.append([u])
        prev_new = new
    return pieces


@pytest.mark.parametrize("seed", range(4))
def test_pieces_match_a_loop_over_the_path(seed):
    rng = np.random.default_rng(seed)
    path = rng.integers(0, 12, size=40)  # cutting does not need legal moves
    ptr, cells = cut_pieces(path)
    assert [cells[a:b].tolist() for a, b in zip(ptr[:-1], ptr[1:], strict=True)] == _pieces_by_loop(path.tolist())
    assert sorted(cells.tolist()) == sorted(set(path.tolist()))  # every cell in exactly one piece


def test_pieces_of_a_plan_are_unit_runs_and_their_ends_match_the_oriented_pieces():
    grid = _maps()[1]
    start = _first_free(grid)
    path = _paper_path(grid, start)
    po = PieceOrder(_flood(grid.free, start), path, TURN)
    cols = grid.shape[1]
    assert po.n_pieces > 3
    entries, exits = po.ends()
    for k in range(po.n_pieces):
        cs = po.cells[po.ptr[k]: po.ptr[k + 1]]
        d = np.abs(np.diff(cs))
        assert np.all((d == 1) | (d == cols))
        if k == 0:
            continue
        for o in range(2):
            ocs, lv, ar = po.oriented(k, o)
            assert ocs.tolist() == (cs if o == 0 else cs[::-1]).tolist()
            assert entries[2 * (k - 1) + o] == 4 * ocs[0] + lv[0]
            assert exits[2 * (k - 1) + o] == 4 * ocs[-1] + ar[-1]
            # a piece walked reversed turns as much inside as forward
            steps = np.diff(ocs)
            assert np.count_nonzero(steps[1:] != steps[:-1]) == np.count_nonzero(np.diff(cs)[1:] != np.diff(cs)[:-1])


def _u_turn_cuts_by_loop(cells, ptr, cols):
    """The piece starts after cutting every piece after the middle move of each U-turn inside it, by a loop."""
    starts = []
    for a, b in zip(ptr[:-1], ptr[1:], strict=True):
        starts.append(a)
        cs = cells[a:b].tolist()
        moves = [(cs[i + 1] - cs[i]) for i in range(len(cs) - 1)]
        for i in range(1, len(moves) - 1):
            if moves[i - 1] == -moves[i + 1] and moves[i] != moves[i - 1]:
                starts.append(a + i + 1)
    return starts


@pytest.mark.parametrize("i", range(3))
def test_pieces_split_at_u_turns_match_a_loop_and_walk_completely(i):
    grid = _maps()[i]
    start = _first_free(grid)
    reach = _flood(grid.free, start)
    path = bm.cover(grid, start, reorder_rounds=0).path_array
    cols = grid.shape[1]
    path = path[:, 0] * cols + path[:, 1]
    po, sp = PieceOrder(reach, path, TURN), PieceOrder(reach, path, TURN, split=True)
    assert sp.split and not po.split and np.array_equal(sp.cells, po.cells)
    assert sp.ptr[:-1].tolist() == _u_turn_cuts_by_loop(po.cells, po.ptr, cols)
    assert sp.n_pieces > po.n_pieces  # the plans sweep lanes: U-turns inside their pieces
    for k in range(1, sp.n_pieces):  # a piece cut off is entered with the heading of the move into it
        a = sp.ptr[k]
        if a not in po.ptr:
            assert sp.h_in[k] == {-cols: 0, 1: 1, cols: 2, -1: 3}[int(sp.cells[a] - sp.cells[a - 1])]
    rng = np.random.default_rng(i)
    P = sp.n_pieces - 1
    for tour, ori in ((np.arange(1, P + 1), np.zeros(P, np.int64)), (rng.permutation(P) + 1, rng.integers(0, 2, P))):
        out = sp.walk(tour, ori)
        _check_walk(grid, start, out)


def test_join_costs_are_shortest_transits_in_the_state_graph():
    grid = _maps()[0]
    start = _first_free(grid)
    reach = _flood(grid.free, start)
    po = PieceOrder(reach, _paper_path(grid, start), TURN)
    entries, exits = po.ends()
    mat = _state_matrix(reach, TURN)
    ref = dijkstra(mat, directed=True, indices=exits[:6])
    succ, scost, _ = RT._near_entries(po.flat, po.cols, entries, exits, int(po.cells[po.ptr[1] - 1]), TURN, 8)
    for i in range(6):
        for q in range(8):
            if succ[i, q] >= 0:
                assert scost[i, q] == ref[i, entries[succ[i, q]]]


@pytest.mark.parametrize("i", range(3))
def test_reordered_paths_are_complete_legal_and_never_slower(i):
    grid = _maps()[i]
    start = _first_free(grid)
    reach = _flood(grid.free, start)
    path = _paper_path(grid, start)
    obj = PlanTime(grid.shape[1], grid.resolution, 0.3, 0.52)
    for dense in (False, True):
        out, info = reorder_pieces(reach, path, TURN, obj, rounds=3, dense=dense)
        _check_walk(grid, start, out)
        assert not PlanTime.less(obj.key(path), obj.key(out))
        assert math.isclose(info.before, obj.time(path)) and math.isclose(info.after, obj.time(out))
    # every round's walk, kept or not, is complete and legal too
    po = PieceOrder(reach, path, TURN)
    _check_walk(grid, start, po.walk(*po.order(8, 0)))
    _check_walk(grid, start, po.walk(*po.order(8, 20 * po.n_pieces)))  # with kicks
    _check_walk(grid, start, po.walk(*po.order(0, 20 * po.n_pieces)))  # the dense matrix


def test_reorder_cuts_the_paper_plans_time():
    # the paper's greedy plan strands pockets and comes back for them: re-ordered, its transits get shorter
    grid = _maps()[2]
    start = _first_free(grid)
    obj = PlanTime(grid.shape[1], grid.resolution, 0.3, 0.52)
    path = _paper_path(grid, start)
    for dense in (False, True):
        out, info = reorder_pieces(_flood(grid.free, start), path, TURN, obj, dense=dense)
        assert info.rounds >= 1 and obj.time(out) < 0.99 * obj.time(path)


def test_rounds_follow_the_budget():
    grid = _maps()[2]
    start = _first_free(grid)
    reach = _flood(grid.free, start)
    obj = PlanTime(grid.shape[1], grid.resolution, 0.3, 0.52)
    path = _paper_path(grid, start)
    assert allowance(1000, spent=1e12) == 0.15 * (1e6 + 100 * 1000) and allowance(200_000) > allowance(25_000)
    po = PieceOrder(reach, path, TURN)
    # the first local round: the first view's matrix (pieces as they are), one order
    local, dense_round = po.work(K_VIEWS[0], 0), po.work(0, 10 * (po.n_pieces - 1))
    assert dense_round > local > 0
    for dense in (False, True):
        out, info = reorder_pieces(reach, path, TURN, obj, allowance=0.999 * local, dense=dense)
        assert info.rounds == 0 and info.work == 0 and out.tolist() == path.tolist()
        out, info = reorder_pieces(reach, path, TURN, obj, rounds=0, dense=dense)
        assert info.rounds == 0 and out.tolist() == path.tolist()
        out, info = reorder_pieces(reach, path, TURN, obj, allowance=1e12, dense=dense)
        assert 0 < info.work and info.rounds >= 1 and info.dense == dense
        out, info = reorder_pieces(reach, path, TURN, obj, allowance=2.5 * dense_round, dense=dense)
        assert not info.dense and info.work <= 2.5 * dense_round  # too little for 3 dense rounds: local


@pytest.mark.parametrize("i", range(3))
def test_planner_keeps_the_plan_of_least_time(i):
    grid = _maps()[i]
    start = _first_free(grid)
    plan = bm.cover(grid, start, shortcuts=False)  # the reorder pass as the last one (the shortcuts follow it)
    m = plan.metrics
    cols = grid.shape[1]
    _check_walk(grid, start, plan.path_array[:, 0] * cols + plan.path_array[:, 1])
    assert (plan.covered == _flood(grid.free, start)).all()
    assert m["planner"] in m["candidates"]
    assert math.isclose(m["candidates"][m["planner"]], m["time_s"], rel_tol=1e-9)
    assert m["time_s"] == pytest.approx(min(m["candidates"].values()), rel=1e-12)
    off = bm.cover(grid, start, reorder_rounds=0, shortcuts=False).metrics
    assert not any(n.endswith("+ reorder") for n in off["candidates"])
    # the other candidates are the same plans: the pass only adds one, and never a slower kept plan
    assert {n: t for n, t in m["candidates"].items() if not n.endswith("+ reorder")} == off["candidates"]
    assert m["time_s"] <= off["time_s"]
    if m["planner"].endswith(" + reorder"):
        assert m["planner"][: -len(" + reorder")] == off["planner"]
        assert m["time_s"] < off["time_s"]


def test_planner_reorders_somewhere_and_leaves_the_paper_policy_alone():
    kept = [bm.cover(g, _first_free(g), shortcuts=False).metrics["planner"] for g in _maps()]
    assert any(k.endswith(" + reorder") for k in kept), kept
    grid = _maps()[1]
    paper = bm.cover(grid, _first_free(grid), policy="paper").metrics
    assert paper["planner"] == "paper" and list(paper["candidates"]) == ["paper"]
    # global replays the pass on full BMC fields: where " + reorder" is kept, the same path as the incremental one
    grid = _maps()[2]
    start = _first_free(grid)
    inc = bm.cover(grid, start, shortcuts=False)
    glob = bm.cover(grid, start, field="global", shortcuts=False)
    assert inc.metrics["planner"].endswith(" + reorder") and glob.metrics["planner"] == inc.metrics["planner"]
    assert np.array_equal(glob.path_array, inc.path_array)


@pytest.mark.parametrize("i", range(3))
def test_compiled_walk_is_the_walk_on_scipy_fields(i):
    # the compiled walk (stopped Dial searches) against the Python walk on fields from scipy's Dijkstra over the
    # state graph built with loops, for random orders and orientations
    grid = _maps()[i]
    start = _first_free(grid)
    reach = _flood(grid.free, start)
    po = PieceOrder(reach, _paper_path(grid, start), TURN)
    rev = _state_matrix(reach, TURN).T.tocsr()

    def field_to(state):
        d = dijkstra(rev, directed=True, indices=state)
        return np.where(np.isfinite(d), d, RT.INF).astype(np.int64)

    rng = np.random.default_rng(i)
    P = po.n_pieces - 1
    for _ in range(3):
        tour, ori = rng.permutation(P) + 1, rng.integers(0, 2, P)
        out = po.walk(tour, ori)
        assert np.array_equal(out, po.walk(tour, ori, field_to))
        _check_walk(grid, start, out)


def test_a_sliced_matrix_is_the_search_for_fewer_successors():
    grid = _maps()[2]
    start = _first_free(grid)
    po = PieceOrder(_flood(grid.free, start), _paper_path(grid, start), TURN)
    entries, exits = po.ends()
    big = po.matrix(12)
    assert po.made and po.slices(5) and not po.slices(13)
    _, cut = po.matrix(5)
    assert not po.made
    fresh = RT.local_matrix(po.flat, po.cols, entries, exits, int(po.cells[po.ptr[1] - 1]), po.turn, 5)
    for a, b in zip(cut, fresh, strict=True):
        assert np.array_equal(np.asarray(a), np.asarray(b))
    assert big[1][0].shape[1] == 12 and (fresh[2] <= big[1][2]).all()


def test_passes_in_turn_within_one_allowance(monkeypatch):
    """The passes over the kept plan (planner.PASS_ORDER) share one allowance of counted work, each a candidate
    named after the plan it started from; more cycles keep the first cycle's plan or a faster one (the cheap-turn
    pass after them off: it starts from the plan they end at, tests/test_coverage_cheap_turns.py)."""
    from biasedmin.coverage import planner as PL

    monkeypatch.setattr(PL, "cheap_allowance", lambda *a: 0.0)
    for grid in _maps():
        start = _first_free(grid)
        monkeypatch.setattr(PL, "PASS_CYCLES", 1)
        one = PL.CoveragePlanner(grid)
        m = one.plan(start).metrics
        assert one._pass_work and sum(w for _, w, _ in one._pass_work) <= one._pass_allowance
        # the name kept: the plan before the passes, then each pass that kept a plan, in turn
        base = m["planner"].split(" + ")[0]
        assert base in m["candidates"] and m["planner"] == " + ".join(
            [base] + [n for n, _, kept in one._pass_work if kept])
        assert m["time_s"] == pytest.approx(min(m["candidates"].values()), rel=1e-12)
        monkeypatch.setattr(PL, "PASS_CYCLES", 3)
        more = PL.CoveragePlanner(grid)
        plan = more.plan(start)
        assert more._pass_work[: len(one._pass_work)] == one._pass_work  # the same first cycle
        assert sum(w for _, w, _ in more._pass_work) <= more._pass_allowance
        assert plan.metrics["time_s"] <= m["time_s"]
        cols = grid.shape[1]
        _check_walk(grid, start, plan.path_array[:, 0] * cols + plan.path_array[:, 1])


def test_passes_in_turn_gain_on_a_furnished_plan(monkeypatch):
    """On the benchmark's 5k furnished floor plan a reorder after the shortcuts (the second cycle) keeps a plan:
    the default (planner.PASS_CYCLES) beats one cycle, with the name of every pass kept, in turn (the plan of
    session 16's counting: no LP lanes, ``lp_big=0``, the big maps' pass estimates unscaled and the local rank
    tours not counted; with session 17's the second cycle keeps nothing on this map; the cheap-turn pass off)."""
    from biasedmin.coverage import CoverageConfig, rank_tour
    from biasedmin.coverage import planner as PL

    monkeypatch.setattr(PL, "BIG_REORDER", 1.0)
    monkeypatch.setattr(PL, "BIG_SHORTCUTS", 1.0)
    monkeypatch.setattr(rank_tour, "_US_LOCAL_CELL", 0.0)
    # the cheap-turn pass off: with one cycle it keeps the plan the second cycle keeps here (the same T)
    monkeypatch.setattr(PL, "cheap_allowance", lambda *a: 0.0)

    g = bm.datasets.floor_plan(71, 99, seed=2, min_room=8, door=2, furniture=1.0)
    grid = bm.GridMap(g.free, connectivity=4, resolution=0.3)
    start = _first_free(grid)
    cfg = CoverageConfig(lp_big=0)
    default = PL.CoveragePlanner(grid, cfg).plan(start)
    monkeypatch.setattr(PL, "PASS_CYCLES", 1)
    one = PL.CoveragePlanner(grid, cfg).plan(start).metrics
    m = default.metrics
    assert m["time_s"] < one["time_s"] and m["planner"].startswith(one["planner"] + " + reorder")
    assert m["time_s"] == pytest.approx(min(m["candidates"].values()), rel=1e-12)
    cols = grid.shape[1]
    _check_walk(grid, start, default.path_array[:, 0] * cols + default.path_array[:, 1])


def _office():
    """A small office of many rooms (the benchmark's offices, smaller) and its paper plan's pieces."""
    g = bm.datasets.floor_plan(36, 50, seed=3, min_room=5, door=1)
    grid = bm.GridMap(g.free, connectivity=4, resolution=0.3)
    start = _first_free(grid)
    reach = _flood(grid.free, start)
    return grid, start, reach, _paper_path(grid, start)


@pytest.mark.parametrize("split", [False, True])
def test_a_window_matrix_is_the_whole_maps_dense_matrix_on_its_joins(split):
    # with a sub-map holding the whole map, a window's exact matrix is the whole map's dense matrix restricted to
    # its pieces, its start row the row of the piece before it, its forced-last piece the column of the piece
    # after it (the whole map's matrix is checked against scipy's Dijkstra above)
    from biasedmin.coverage.reorder import _FAR

    grid, start, reach, path = _office()
    po = PieceOrder(reach, path, TURN, split=split)
    full, _ = po.matrix(0)
    P = po.n_pieces - 1
    big = max(grid.shape)
    for lo, hi in ((1, 7), (4, 13), (P - 5, P + 1)):
        C, n = po.window_matrix(lo, hi, K=0, margin=big)
        W = hi - lo
        assert n == reach.sum()
        ix = np.arange(2 * (lo - 1), 2 * (hi - 1))
        inner = C[: 2 * W, : 2 * W]
        assert np.array_equal(inner, full[np.ix_(ix, ix)])
        srow = full[2 * (lo - 2)] if lo > 1 else full[-1]  # the piece before, forward (piece 0: the start row)
        if lo > 1 or po.ptr[1] == 1:
            assert np.array_equal(C[-1, : 2 * W], srow[ix])
        else:  # from the start piece's last state, as walked: scipy's Dijkstra on the state graph
            c1, c0 = po.cells[po.ptr[1] - 2: po.ptr[1]]
            h = {-grid.shape[1]: 0, 1: 1, grid.shape[1]: 2, -1: 3}[int(c0 - c1)]
            ref = dijkstra(_state_matrix(reach, TURN), directed=True, indices=4 * int(c0) + h)
            assert np.array_equal(C[-1, : 2 * W], ref[po.ends()[0][ix]])
        if hi <= P:
            assert np.array_equal(C[: 2 * W, 2 * W], full[ix, 2 * (hi - 1)])  # into the piece after
            assert (C[2 * W, : 2 * W] >= _FAR).all() and (C[:, 2 * W + 1] >= _FAR).all()
        else:
            assert C.shape == (2 * W + 1, 2 * W)
        # the local searches' matrix: the same nearest join from every piece end, a join and its reversal alike
        CK, _ = po.window_matrix(lo, hi, K=6, margin=big)
        assert np.array_equal(CK[:, : 2 * W].min(axis=1)[: 2 * W], inner.min(axis=1))
        o = np.arange(2 * W) ^ 1
        assert np.array_equal(CK[: 2 * W, : 2 * W], CK[: 2 * W, : 2 * W][o][:, o].T)


def test_a_window_reorder_is_priced_as_on_the_whole_map():
    # a window re-ordered on its own exact matrix (its sub-map: the path's box, widened by WINDOW_MARGIN, holds the
    # shortest transits on this map): spliced into the order, its joins cost on the whole map's dense matrix what
    # they saved on the window's, and no order of a window of 4 (brute force on the whole map) is cheaper
    import itertools

    import biasedmin.coverage.reorder as RO

    grid, start, reach, path = _office()
    po = PieceOrder(reach, path, TURN)
    full, _ = po.matrix(0)
    P = po.n_pieces - 1

    def cost_on_full(tour, ori, lo, hi):  # from the piece before the window into the piece after it
        nodes = [2 * (lo - 2) if lo > 1 else full.shape[0] - 1]
        nodes += [2 * (t - 1) + o for t, o in zip(tour, ori, strict=True)]
        c = sum(int(full[a, b]) for a, b in zip(nodes[:-1], nodes[1:], strict=True))
        return c + (int(full[nodes[-1], 2 * (hi - 1)]) if hi <= P else 0)

    gains = 0
    for lo, hi in ((1, 11), (11, 15), (P - 9, P + 1)):
        own = cost_on_full(np.arange(lo, hi), np.zeros(hi - lo, np.int64), lo, hi)
        tour, ori, gain = po.window_order(lo, hi, 10 * (hi - lo), seed=1, K=0)
        assert sorted(tour.tolist()) == list(range(lo, hi))
        assert cost_on_full(tour, ori, lo, hi) == own - gain
        gains += gain
        if hi - lo == 4:
            best = min(cost_on_full(np.array(p), np.array(o), lo, hi) for p in itertools.permutations(range(lo, hi))
                       for o in itertools.product((0, 1), repeat=4))
            assert own - gain >= best
        assert RO._FAR > 4 * own
    assert gains > 0


def test_windowed_rounds_walk_complete_legal_never_slower_and_within_the_allowance(monkeypatch):
    import biasedmin.coverage.reorder as RO

    monkeypatch.setattr(RO, "WINDOW_PIECES", 10)
    kept = 0
    for grid, start, reach, path in [_office()] + [(g, _first_free(g), _flood(g.free, _first_free(g)),
                                                    _paper_path(g, _first_free(g))) for g in _maps()[1:]]:
        obj = PlanTime(grid.shape[1], grid.resolution, 0.3, 0.52)
        key = obj.key(path)
        # the windows alone, from the paper's plan
        info = RO.ReorderInfo(before=key[0], after=key[0])
        state = [path, key, None, 0]
        RO._window_rounds(state, reach, TURN, obj, 6, float("inf"), 0, None, info)
        _check_walk(grid, start, state[0])
        assert not PlanTime.less(key, state[1]) and state[1] == obj.key(state[0])
        kept += info.windows
        assert info.windows == info.rounds <= state[3] <= 6
        # after the local rounds, with a share of the allowance
        monkeypatch.setattr(RO, "WINDOW_SHARE", 0.5)
        po = PieceOrder(reach, path, TURN)
        allow = 6 * po.work(K_VIEWS[0], 0)
        out, info = reorder_pieces(reach, path, TURN, obj, allowance=allow)
        _check_walk(grid, start, out)
        assert info.work <= allow and not PlanTime.less(key, obj.key(out))
        monkeypatch.setattr(RO, "WINDOW_SHARE", 0.0)
    assert kept >= 1


def test_the_dense_rounds_never_open_windows(monkeypatch):
    # maps up to DENSE_MAX keep today's rounds: the planner passes dense=True there, and no window is ordered
    import biasedmin.coverage.reorder as RO

    def no(*a, **k):
        raise AssertionError("a window on the dense path")

    monkeypatch.setattr(RO, "_window_rounds", no)
    grid, start, reach, path = _office()
    obj = PlanTime(grid.shape[1], grid.resolution, 0.3, 0.52)
    out, _ = reorder_pieces(reach, path, TURN, obj, dense=True)
    _check_walk(grid, start, out)
    assert bm.cover(grid, start).metrics["n_reachable"] <= RO.DENSE_MAX


def test_first_visits_match_numpy_unique():
    """``_first_visits`` (one compiled pass) against ``np.unique(p, return_index=True)``: the same distinct
    cells, first places and dtypes, on random paths with many repeats, one cell, none, and a negative cell
    (numpy's own then)."""
    rng = np.random.default_rng(7)
    paths = [rng.integers(0, max(1, n // 3), n) for n in (1, 2, 7, 50, 2000) for _ in range(5)]
    paths += [np.zeros(0, np.int64), np.array([5, 5, 5]), np.array([3, -1, 3])]
    for p in paths:
        p = np.asarray(p, dtype=np.int64)
        want, got = np.unique(p, return_index=True), reorder._first_visits(p)
        for w, g in zip(want, got, strict=True):
            assert w.dtype == g.dtype and w.tolist() == g.tolist()
