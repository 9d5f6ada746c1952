"""LP lanes (issue 18): :func:`biasedmin.coverage.lp_axes.lp_axes` on maps whose LP optimum is known by hand,
the forced labellings respecting the axes, and the planner with them on (``CoverageConfig.lp_lanes``) against
the same planner with them off: no higher T, a complete legal walk, the same plan where they are off or do
not fit."""

from __future__ import annotations

import hashlib
import math

import numpy as np
import pytest

import biasedmin as bm
from biasedmin.coverage import _tour_kernels as RT
from biasedmin.coverage.lp_axes import lp_axes, lp_work
from biasedmin.coverage.metrics import PlanTime
from biasedmin.coverage.rank_tour import TourSearch


def _obj(reach: np.ndarray) -> PlanTime:
    return PlanTime(reach.shape[1], 0.3, 0.3, 0.52)


def _check_walk(grid: bm.GridMap, start, path) -> None:
    """Every free cell 4-connected to the start covered, every move one 4-step."""
    p = np.asarray(path)
    assert tuple(p[0]) == tuple(start)
    assert np.all(np.abs(np.diff(p, axis=0)).sum(axis=1) == 1)
    from scipy import ndimage
    lab, _ = ndimage.label(grid.free, structure=[[0, 1, 0], [1, 1, 1], [0, 1, 0]])
    reach = lab == lab[tuple(start)]
    covered = np.zeros_like(reach)
    covered[p[:, 0], p[:, 1]] = True
    assert np.array_equal(covered, reach)
    assert grid.free[p[:, 0], p[:, 1]].all()


def _hash(path) -> str:
    return hashlib.sha1(np.asarray(path, dtype=np.int64).tobytes()).hexdigest()[:16]


def test_rectangle_one_axis_along_its_length():
    # a wide rectangle: the optimum sweeps along the long side (its end columns hold the U-turns between the
    # lanes, where the walk does move N-S); its transpose the other way round
    reach = np.ones((4, 12), bool)
    ax = lp_axes(reach, 0, _obj(reach))
    inner = ax[:, 1:-1]
    assert not (inner == 0).any() and (inner == 1).mean() >= 0.9 and (ax == 1).mean() >= 0.8
    ax_t = lp_axes(reach.T.copy(), 0, _obj(reach.T))
    inner_t = ax_t[1:-1, :]
    assert not (inner_t == 1).any() and (inner_t == 0).mean() >= 0.9 and (ax_t == 0).mean() >= 0.8
    # the same map, the same axes (HiGHS is deterministic)
    assert np.array_equal(ax, lp_axes(reach, 0, _obj(reach)))


def test_l_and_plus_corridors_by_hand():
    # an L of 1-wide corridors from the end of its horizontal arm: each arm's cells pass straight along it
    free = np.zeros((7, 9), bool)
    free[0, :] = True
    free[:, 8] = True
    ax = lp_axes(free, 0, _obj(free))
    assert (ax[0, :8] == 1).all() and (ax[1:, 8] == 0).all()
    assert ax[0, 8] == -1  # the corner: an L pass, half E-W
    assert (ax[~free] == -1).all()
    # a plus from the end of its west arm: the walk goes out and back along the other arms (reversals by their
    # axis), so every arm cell but the centre keeps its arm's axis
    plus = np.zeros((9, 9), bool)
    plus[4, :] = True
    plus[:, 4] = True
    ax = lp_axes(plus, 4 * 9, _obj(plus))
    horiz = np.zeros_like(plus)
    horiz[4, :] = True
    horiz[4, 4] = False
    vert = plus & ~horiz
    vert[4, 4] = False
    assert (ax[horiz] == 1).all() and (ax[vert] == 0).all()


def test_bad_input_is_refused():
    reach = np.ones((3, 3), bool)
    with pytest.raises(bm.ParameterError, match="threshold"):
        lp_axes(reach, 0, _obj(reach), 0.5)
    with pytest.raises(bm.ParameterError, match="start"):
        lp_axes(reach, 9, _obj(reach))
    with pytest.raises(bm.ParameterError, match="bool mask"):
        lp_axes(reach.astype(int), 0, _obj(reach))


def test_lp_work_grows_with_openness():
    corridor = np.ones((1, 1000), bool)
    square = np.ones((40, 25), bool)
    assert lp_work(corridor) == pytest.approx(80.0 * 1000)
    assert lp_work(square) > 2 * lp_work(corridor)


def test_forced_labellings_respect_the_axes():
    grid = bm.datasets.room_grid(3, 4, room=5, seed=1)
    reach = np.asarray(grid.free, bool)
    from scipy import ndimage
    lab, _ = ndimage.label(reach, structure=[[0, 1, 0], [1, 1, 1], [0, 1, 0]])
    r0 = tuple(np.argwhere(reach)[0])
    reach = lab == lab[r0]
    s = r0[0] * reach.shape[1] + r0[1]
    force = lp_axes(reach, s, _obj(reach))
    assert (force >= 0).sum() > 0.5 * reach.sum()
    for side in ("source", "sink"):
        labels, n = RT.rank_labels(reach, side=side, force=force)
        assert np.array_equal(labels[force >= 0], force[force >= 0])
        assert n >= RT.rank_labels(reach, side=side)[1]  # no fewer lanes than the unconstrained minimum
    # the search's first labellings are the two extreme cuts forced, then the plain ones
    search = TourSearch(reach, s, 4, (3, 6), _obj(reach), math.inf, None, lanes=force)
    labs = search.labellings()
    assert [len(v) > 3 for v in labs] == [True, True, False, False]  # the plain extreme cuts, no tie-broken ones
    assert [v[2] for v in labs] == ["source", "sink", "source", "sink"]
    tour, _ = search.run()
    assert tour is not None and tour.lanes
    assert np.unique(tour.path).size == reach.sum()


@pytest.mark.parametrize("maker,lp_kept", [(lambda: bm.datasets.room_grid(5, 6, room=5, seed=0), True),
                                           (lambda: bm.datasets.room_grid(4, 4, room=5, seed=3), False)])
def test_planner_with_lp_lanes_no_slower_and_complete(maker, lp_kept):
    grid = bm.GridMap(maker().free, connectivity=4, resolution=0.3)
    start = tuple(int(v) for v in np.argwhere(grid.free)[0])
    off = bm.cover(grid, start, lp_lanes=0)
    on = bm.cover(grid, start)
    for plan in (off, on):
        _check_walk(grid, start, plan.path)
    assert on.metrics["time_s"] <= off.metrics["time_s"] * (1 + 1e-12)
    # the names say what was kept (the benchmark's room grid: an LP-lanes tour, 0.7780 -> 0.7656 x greedy's T)
    assert not any("LP lanes" in k for k in off.metrics["candidates"])
    if lp_kept:
        assert on.metrics["planner"].startswith("rank tour (LP lanes)")
        assert on.metrics["time_s"] < off.metrics["time_s"]
        # the full-field replay (field="global") walks the same LP-lanes tour and passes
        glob = bm.cover(grid, start, field="global")
        assert glob.metrics["planner"] == on.metrics["planner"] and glob.path == on.path
    assert on.metrics["planner"] in on.metrics["candidates"]
    assert on.metrics["candidates"][on.metrics["planner"]] == min(on.metrics["candidates"].values())


def test_off_or_not_fitting_is_the_plan_without():
    # off: the plan the planner made before LP lanes (hash of this branch's base, 5991c17; a later change of the
    # planner's default plan on this map changes it)
    rg = bm.GridMap(bm.datasets.room_grid(5, 6, room=5, seed=0).free, connectivity=4, resolution=0.3)
    plan = bm.cover(rg, tuple(int(v) for v in np.argwhere(rg.free)[0]), lp_lanes=0)
    assert _hash(plan.path) == "7f180216e99e7a11" and plan.metrics["planner"] == "rank tour #2 + reorder + shortcuts"
    grid = bm.GridMap(bm.datasets.room_grid(3, 4, room=5, seed=1).free, connectivity=4, resolution=0.3)
    start = tuple(int(v) for v in np.argwhere(grid.free)[0])
    off = bm.cover(grid, start, lp_lanes=0)
    # a map above lp_lanes cells: the LP is not made, the plan is the one without
    small = bm.cover(grid, start, lp_lanes=int(grid.free.sum()) // 2)
    assert _hash(small.path) == _hash(off.path)
    # an open rectangle: the LP's estimated work does not fit the budget; skipped, counted, the same plan
    rect = bm.datasets.open_rectangle(40, 60)
    a, b = bm.cover(rect, (0, 0)), bm.cover(rect, (0, 0), lp_lanes=0)
    assert _hash(a.path) == _hash(b.path) and a.metrics["budget_skips"] == b.metrics["budget_skips"] + 1


def test_forced_labellings_always_run_the_plain_ones_within_the_budget(monkeypatch):
    """With no budget at all the two forced labellings still run (the LP was admitted for them) and the plain
    ones are skipped, each counted; with the default budget on a small map all four run."""
    from biasedmin.coverage import rank_tour

    reach = np.ones((6, 9), bool)
    reach[2:4, 3:6] = False
    force = lp_axes(reach, 0, _obj(reach))
    full = TourSearch(reach, 0, 4, (3, 6), _obj(reach), math.inf, None, lanes=force)
    full.run()
    assert full.tried == 4 and full.budget_skips == 0
    monkeypatch.setattr(rank_tour, "US_BUDGET", 0.0)
    monkeypatch.setattr(rank_tour, "US_PER_CELL", 0.0)
    cut = TourSearch(reach, 0, 4, (3, 6), _obj(reach), math.inf, None, lanes=force)
    tour, tried = cut.run()
    assert tried == 2 and cut.budget_skips == 2 and tour is not None and tour.lanes
    assert np.unique(tour.path).size == reach.sum()


def _search_outcome(search: TourSearch, ahead=None) -> tuple:
    """What a rank search decided and counted, for comparing searches: its tour, tries, counts, runner-ups
    (``ahead``: :meth:`TourSearch.run`'s pieces made beforehand)."""
    tour, tried = search.run(ahead)
    return (tour.path.tolist() if tour is not None else None, tour.targets.tolist() if tour is not None else None,
            tried, search.spent, search.budget_skips, search.skipped, [t.path.tolist() for t in search.runner_ups()])


@pytest.mark.parametrize("budget", [True, False])
def test_plain_labellings_made_ahead_are_the_searchs_own(monkeypatch, budget):
    """The plain labellings' matrices and orders made ahead (PlainAhead, while the LP child solves) are those
    plan_tour makes alone (its own dense matrix, not the shared one), and a search given any number of the steps
    made decides and counts as one given none, with the LP's lanes and without; with no budget the plain ones made
    ahead are not used (the forced ones alone run, as before)."""
    from biasedmin.coverage import rank_tour

    grid = bm.datasets.room_grid(3, 4, room=5, seed=1)
    reach = np.asarray(grid.free, bool)
    s = int(np.flatnonzero(reach.reshape(-1))[0])
    force = lp_axes(reach, s, _obj(reach))
    full = rank_tour.PlainAhead(reach, s, 4, (3, 6))
    while full.step():
        pass
    assert list(full.orders) == [rank_tour.rank_variant(0), rank_tour.rank_variant(1)]
    for v, order in full.orders.items():
        alone = RT.plan_tour(reach, s, (3, 6), v, rank_tour._RANK_ITERS)
        for f in ("ptr", "cells", "axes", "tour", "ori", "C"):
            assert np.array_equal(getattr(order, f), getattr(alone, f)), (v, f)
        assert order.min_ranks == alone.min_ranks
        assert all(np.array_equal(a, b) for a, b in zip(order.pool, alone.pool, strict=True))
    if not budget:
        monkeypatch.setattr(rank_tour, "US_BUDGET", 0.0)
        monkeypatch.setattr(rank_tour, "US_PER_CELL", 0.0)
    for lanes in (force, None):
        def search(lanes=lanes):
            return TourSearch(reach, s, 4, (3, 6), _obj(reach), math.inf, None, lanes=lanes, runners=2)

        ref = _search_outcome(search())
        assert ref[2] == (4 if budget else 2)  # without a budget: the first two alone (the forced ones, or plain)
        for steps in range(4):
            ahead = rank_tour.PlainAhead(reach, s, 4, (3, 6))
            for _ in range(steps):
                ahead.step()
            assert _search_outcome(search(), ahead) == ref, (steps, lanes is None)


@pytest.mark.parametrize("maker", [lambda: bm.datasets.room_grid(5, 6, room=5, seed=0),
                                   lambda: bm.datasets.floor_plan(60, 80, seed=0, min_room=10, door=3),
                                   lambda: bm.datasets.floor_plan(60, 80, seed=3, min_room=6, door=1, furniture=1.0)])
def test_plain_pieces_made_ahead_only_where_the_search_may_run_them(maker):
    """PlainAhead.fits is a lower bound: wherever the search (with the LP's lanes, the work counted before it
    ``spent``) makes a plain labelling's matrix, fits(spent) is True; and it does say no, not far beyond where the
    search stops making them."""
    from scipy import ndimage

    from biasedmin.coverage import rank_tour

    free = maker().free
    lab, _ = ndimage.label(free, structure=[[0, 1, 0], [1, 1, 1], [0, 1, 0]])
    r0 = tuple(np.argwhere(free)[0])
    reach = lab == lab[r0]
    s, n = r0[0] * reach.shape[1] + r0[1], int(reach.sum())
    force = lp_axes(reach, s, _obj(reach))
    budget = rank_tour.US_BUDGET + rank_tour.US_PER_CELL * n
    ahead = rank_tour.PlainAhead(reach, s, 4, (3, 6))

    def plain_runs(spent: float) -> bool:
        search = TourSearch(reach, s, 4, (3, 6), _obj(reach), math.inf, None, lanes=force, spent=spent)
        return any(p is not None for p in search._lp_matrices(search.labellings(), n, budget)[2:])

    # the most counted before the search at which it still makes a plain labelling (it does less the more was
    # counted): found by bisection, within budget / 1024
    lo, hi = -budget, budget
    for _ in range(11):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if plain_runs(mid) else (lo, mid)
    assert ahead.fits(lo) and not ahead.fits(budget)
    # and how near the bound comes: within 0.3 of the budget of the search's own threshold (measured: 0.04, 0.27,
    # 0.06; the small-room plan's forced labellings have 337 ranks against its minimum cut's 265)
    assert not ahead.fits(lo + 0.3 * budget)


def test_plans_the_same_however_much_is_made_ahead(monkeypatch):
    """The plain labellings' pieces made ahead (rank_tour.PlainAhead, by the parent while it waits for the LP child
    in _lp_lanes) change only the wall time: without a child (BIASEDMIN_NO_FORK, the reference: the search makes
    every piece itself), with none made ahead (each wait for the child made to block until its answer), with the
    parent making them all while it waits (the child's answer taken as never there until it is done) and as it
    comes, the plan and every count are the same, and each order is made once."""
    import select

    from biasedmin.coverage import _lp_solve
    from biasedmin.coverage import planner as pl
    from biasedmin.coverage.rank_tour import PlainAhead

    assert pl.LP_WAIT_AHEAD  # the default: the parent's steps
    grid = bm.GridMap(bm.datasets.room_grid(5, 6, room=5, seed=0).free, connectivity=4, resolution=0.3)
    start = tuple(int(v) for v in np.argwhere(grid.free)[0])
    made, ahead = [], []
    plan_tour, ready, step = RT.plan_tour, _lp_solve.Job.ready, PlainAhead.step

    def counted(*args, **kwargs):
        made.append(args[3])
        return plan_tour(*args, **kwargs)
    monkeypatch.setattr(RT, "plan_tour", counted)

    def stepped(self, *args):  # the pieces made ahead
        piece = step(self, *args)
        ahead.extend([] if piece is None else [piece[0]])
        return piece
    monkeypatch.setattr(PlainAhead, "step", stepped)

    def blocking(job):  # the child's next message is waited for
        return job.pid is None or bool(select.select([job._fd], [], [], 60)[0])

    def plan(mode):
        with monkeypatch.context() as m:
            if mode == "no fork":
                m.setenv("BIASEDMIN_NO_FORK", "1")
            elif mode == "none ahead":
                m.setattr(_lp_solve.Job, "ready", blocking)
            elif mode == "parent's":
                m.setattr(_lp_solve.Job, "ready", lambda job: job.pid is None)
            made.clear()
            ahead.clear()
            return bm.cover(grid, start), sorted(made)

    ref, ref_made = plan("no fork")
    keys = ("planner", "candidates", "budget_skips", "bound_skips", "time_s", "rank_tours_tried")
    assert ref.metrics["planner"].startswith("rank tour (LP lanes)") and len(ref_made) >= 4
    for mode in ("none ahead", "parent's", "as it comes"):
        got, got_made = plan(mode)
        assert got.path == ref.path, mode
        assert [got.metrics[k] for k in keys] == [ref.metrics[k] for k in keys], mode
        assert got_made == ref_made, mode  # the same orders, once each
        if mode != "as it comes":  # the parent made every piece ahead, or none
            assert ahead == (["pres", "order", "order"] if mode == "parent's" else []), mode
    assert _lp_solve.Job.ready is ready


def test_windowed_axes_by_hand_on_a_strip():
    # a 2 x 20 strip: the whole map's optimum sweeps two E-W lanes, its U-turn in the last column (free there).
    # Tiles of 5 columns without a margin: each tile's own LP turns in its last column, so those columns come
    # out free; grown by 3 cells, every tile's lanes run on through its edges and the axes are the whole map's
    strip = np.ones((2, 20), bool)
    whole = lp_axes(strip, 0, _obj(strip))
    assert (whole[:, :19] == 1).all() and (whole[:, 19] == -1).all()
    bare = lp_axes(strip, 0, _obj(strip), window=(5, 0))
    assert (bare[:, [4, 9, 14, 19]] == -1).all()
    assert (np.delete(bare, [4, 9, 14, 19], axis=1) == 1).all()
    assert np.array_equal(lp_axes(strip, 0, _obj(strip), window=(5, 3)), whole)
    # a map inside one tile: the whole map's LP itself
    assert np.array_equal(lp_axes(strip, 0, _obj(strip), window=(20, 3)), whole)
    with pytest.raises(bm.ParameterError, match="window"):
        lp_axes(strip, 0, _obj(strip), window=(5, -1))
    with pytest.raises(bm.ParameterError, match="window"):
        lp_axes(strip, 0, _obj(strip), window=[5, 3])


def test_windowed_axes_on_a_room_grid_near_the_whole_maps():
    # a 782-cell room grid in 12-cell tiles: a margin makes the tiles' axes agree with the whole map's LP on more
    # cells, and the forced rank tours of either axes are complete walks of about the same T
    grid = bm.datasets.room_grid(5, 6, room=5, seed=0)
    from scipy import ndimage
    lab, _ = ndimage.label(grid.free, structure=[[0, 1, 0], [1, 1, 1], [0, 1, 0]])
    r0 = tuple(np.argwhere(grid.free)[0])
    reach = lab == lab[r0]
    s = r0[0] * reach.shape[1] + r0[1]
    whole = lp_axes(reach, s, _obj(reach))
    bare = lp_axes(reach, s, _obj(reach), window=(12, 0))
    grown = lp_axes(reach, s, _obj(reach), window=(12, 6))
    agree = [(a[reach] == whole[reach]).mean() for a in (bare, grown)]
    assert agree[0] < agree[1] and agree[1] >= 0.8, agree
    assert ((grown >= 0) <= reach).all()  # decisive only on the map's cells
    times = []
    for force in (whole, grown):
        tour, _ = TourSearch(reach, s, 2, (3, 6), _obj(reach), math.inf, None, lanes=force).run()
        assert tour is not None and tour.lanes and np.unique(tour.path).size == reach.sum()
        times.append(_obj(reach).time(tour.path))
    assert abs(times[1] / times[0] - 1) < 0.03, times
    # the windows' estimated work counts the margins: more cells than the map's
    assert lp_work(reach, (12, 6)) > lp_work(reach) > 0


def test_lp_lanes_on_maps_beyond_the_dense_rank_tours(monkeypatch):
    # with sink_search below twice the map, the local rank tours run: lp_big above the map makes their LP (per
    # lp_window tile, grown by lp_margin), their labellings forced; lp_window 0 makes one LP of the whole map;
    # lp_lanes (the dense rank tours' limit) does not act there, and lp_big below the map (or 0) none
    from biasedmin.coverage import lp_axes as LA
    from biasedmin.coverage import planner as PL

    monkeypatch.setenv("BIASEDMIN_NO_FORK", "1")  # the LP in-process, where the spy sees it
    grid = bm.GridMap(bm.datasets.room_grid(5, 6, room=5, seed=0).free, connectivity=4, resolution=0.3)
    start = tuple(int(v) for v in np.argwhere(grid.free)[0])
    calls, forced = [], []
    real, real_plan = LA.lp_axes, RT.plan_tour

    def spy(reach2, s, objective, threshold=0.75, window=None):
        calls.append(window)
        return real(reach2, s, objective, threshold, window)

    tiled, real_tiles = [], LA.tiles_share

    def spy_tiles(*a, **k):  # the windows' LPs (lp_axes.TiledLP): the same LPs as lp_axes(window=...) solves
        tiled.append(a[3])
        return real_tiles(*a, **k)

    def spy_plan(*a, **k):  # the local rank tours' labellings: forced or not
        forced.append(k.get("local", 0) > 0 and k.get("force") is not None)
        return real_plan(*a, **k)
    monkeypatch.setattr(LA, "lp_axes", spy)
    monkeypatch.setattr(RT, "plan_tour", spy_plan)
    monkeypatch.setattr(LA, "tiles_share", spy_tiles)
    monkeypatch.setattr(PL, "BIG_LP_SHARE", math.inf)  # this small map's counted work is over the gate: lifted
    base = dict(sink_search=200, region_cells=0)
    off = bm.cover(grid, start, lp_big=0, **base)
    assert forced and not any(forced) and calls == []
    forced.clear()
    on = bm.cover(grid, start, lp_big=10**6, lp_window=12, lp_margin=6, **base)
    assert forced and all(forced)  # the LP's axes in the (only) local rank tours
    assert "rank tour (local, LP lanes)" in on.metrics["candidates"]
    assert tiled and set(tiled) == {(12, 6)} and calls == []
    one = bm.cover(grid, start, lp_big=10**6, lp_window=0, **base)
    assert calls == [None]
    for plan in (off, on, one):
        _check_walk(grid, start, plan.path)
        assert plan.metrics["candidates"][plan.metrics["planner"]] == min(plan.metrics["candidates"].values())
    calls.clear()
    low = bm.cover(grid, start, lp_big=500, lp_lanes=10**6, **base)
    assert calls == [] and _hash(low.path) == _hash(off.path)


def test_big_lp_lanes_by_default():
    # a 6k-cell office (beyond the dense rank tours' sink_search // 2 = 5000 cells): by default its LP lanes are
    # solved in children beside the portfolio, then forced in the local rank tour; the plan is complete and legal
    # and the kept plan has the least T of every candidate computed; with lp_big=0 no LP lanes
    grid = bm.datasets.floor_plan(72, 100, seed=1, min_room=10, door=3)
    start = tuple(int(v) for v in np.argwhere(grid.free)[0])
    on = bm.cover(grid, start)
    _check_walk(grid, start, on.path)
    cands = on.metrics["candidates"]
    assert "rank tour (local, LP lanes)" in cands
    assert cands[on.metrics["planner"]] == min(cands.values())
    assert on.metrics["time_s"] == pytest.approx(min(cands.values()))
    off = bm.cover(grid, start, lp_big=0)
    _check_walk(grid, start, off.path)
    assert "rank tour (local, LP lanes)" not in off.metrics["candidates"]


@pytest.mark.parametrize("fork", [True, False])
def test_tiled_lp_equals_the_windowed_axes(fork, monkeypatch):
    # lp_axes.TiledLP: the tiles queued on a pipe, taken by one child, then by two (help): lp_axes(window=...)'s
    # axes bit for bit, whichever process solved which tile; without fork the same, in-process
    from biasedmin.coverage import _lp_solve
    from biasedmin.coverage.lp_axes import TiledLP, window_tiles

    if not fork:
        monkeypatch.setenv("BIASEDMIN_NO_FORK", "1")
    elif not _lp_solve.forks():
        pytest.skip("no fork here")
    grid = bm.datasets.room_grid(5, 6, room=5, seed=0)
    from scipy import ndimage
    lab, _ = ndimage.label(grid.free, structure=[[0, 1, 0], [1, 1, 1], [0, 1, 0]])
    r0 = tuple(np.argwhere(grid.free)[0])
    reach = lab == lab[r0]
    s = r0[0] * reach.shape[1] + r0[1]
    ref = lp_axes(reach, s, _obj(reach), window=(12, 6))
    assert len(window_tiles(reach, (12, 6))) >= 4
    for helped in (False, True):
        lp = TiledLP(reach, s, _obj(reach), 0.75, (12, 6))
        if helped:
            lp.help()
        assert np.array_equal(lp.result(), ref)
        assert all(job.pid is None for job in lp.jobs)  # both children reaped
    lp = TiledLP(reach, s, _obj(reach), 0.75, (12, 6))
    lp.cancel()  # killed before it answered: nothing left, cancel again harmless
    lp.cancel()
    assert all(job.pid is None for job in lp.jobs)
