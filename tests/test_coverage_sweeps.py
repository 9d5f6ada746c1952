"""Region tours (biasedmin.coverage.sweeps): the decomposition's invariants checked by brute force on small
maps, complete and legal walks, the lane count against Konig's theorem (scipy's bipartite matching), and the
planner keeping the plan of least T with the region tour among its candidates."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import ndimage
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import maximum_bipartite_matching

import biasedmin as bm
from biasedmin.coverage import sweeps
from biasedmin.coverage.metrics import PlanTime


def _walled(rows: int, cols: int, seed: int, p: float = 0.18) -> np.ndarray:
    rng = np.random.default_rng(seed)
    free = rng.random((rows, cols)) > p
    free[0, 0] = True
    return free


def _flood(free: np.ndarray, start: tuple[int, int]) -> np.ndarray:
    lab, _ = ndimage.label(free)  # 4-connected
    return lab == lab[start]


def _tau(reach: np.ndarray) -> int:
    """The fewest maximal straight runs covering ``reach``: a minimum vertex cover of the bipartite graph
    (row run, column run) with one edge per cell, by Konig's theorem a maximum matching (scipy)."""
    runs_h = np.zeros(reach.shape, np.int64)
    runs_v = np.zeros(reach.shape, np.int64)
    nh = nv = 0
    for r in range(reach.shape[0]):
        for c in range(reach.shape[1]):
            if reach[r, c]:
                if c == 0 or not reach[r, c - 1]:
                    nh += 1
                runs_h[r, c] = nh - 1
    for c in range(reach.shape[1]):
        for r in range(reach.shape[0]):
            if reach[r, c]:
                if r == 0 or not reach[r - 1, c]:
                    nv += 1
                runs_v[r, c] = nv - 1
    g = csr_matrix((np.ones(int(reach.sum())), (runs_h[reach], runs_v[reach])), shape=(nh, nv))
    return int((maximum_bipartite_matching(g, perm_type="column") >= 0).sum())


def _check_walk(path: np.ndarray, reach: np.ndarray, start: int) -> None:
    cols = reach.shape[1]
    r, c = np.divmod(np.asarray(path), cols)
    assert path[0] == start
    assert np.all(np.abs(np.diff(r)) + np.abs(np.diff(c)) == 1), "a jump or a diagonal"
    assert reach.reshape(-1)[path].all(), "a cell outside the reachable set"
    seen = np.zeros(reach.size, bool)
    seen[path] = True
    assert (seen.reshape(reach.shape) == reach).all(), "coverage incomplete"


@pytest.mark.parametrize("size", [1, 3, 7])
def test_guide_regions_brute_force(size):
    rng = np.random.default_rng(size)
    guide = rng.integers(0, 40, 90)
    got = sweeps.guide_regions(guide, 50, size)
    want = [-1] * 50
    k = 0
    for u in guide.tolist():  # the k-th distinct cell of the guide is in region k // size
        if want[u] < 0:
            want[u] = k // size
            k += 1
    assert got.tolist() == want
    counts = np.bincount(got[got >= 0])
    assert (counts[:-1] == size).all() and 1 <= counts[-1] <= size
    with pytest.raises(ValueError, match="size"):
        sweeps.guide_regions(guide, 50, 0)


@pytest.mark.parametrize("seed", range(6))
def test_lanes_partition_reach_and_cover_counts(seed):
    free = _walled(9, 12, seed)
    reach = _flood(free, (0, 0))
    ptr, cells, axes, n_min = sweeps.RegionTour(reach, 0, 4, 10, 50).labels()
    assert np.sort(cells).tolist() == np.flatnonzero(reach.reshape(-1)).tolist()  # each cell in one lane
    for r in range(axes.size):
        cs = cells[ptr[r] : ptr[r + 1]]
        step = 1 if axes[r] == 1 else reach.shape[1]
        assert np.all(np.diff(cs) == step), "a lane that is not one straight run"
    # a partition into lanes needs at least the fewest covering runs (Konig: scipy's matching, brute-force runs)
    assert axes.size == n_min >= _tau(reach) == sweeps.fewest_lanes(reach)


@pytest.mark.parametrize("seed", range(6))
def test_rank_regions_and_sub_maps_brute_force(seed):
    free = _walled(10, 14, seed)
    reach = _flood(free, (0, 0))
    s = 0
    guide = bm.cover(bm.GridMap(reach, connectivity=4), (0, 0), region_cells=0).path_array
    guide = guide[:, 0] * reach.shape[1] + guide[:, 1]
    tour_maker = sweeps.RegionTour(reach, s, 4, 9, 40)
    ptr, cells, axes, _ = tour_maker.labels()
    region = sweeps.guide_regions(guide, reach.size, 9)
    rreg = sweeps._rank_regions(ptr, cells, region)
    for r in range(axes.size):
        assert rreg[r] == min(region[c] for c in cells[ptr[r] : ptr[r + 1]].tolist())
    for k in np.unique(rreg):
        cs = np.concatenate([cells[ptr[r] : ptr[r + 1]] for r in np.flatnonzero(rreg == k)])
        cur = int(cs[0]) if k else s
        sub, r0, c0 = sweeps._sub_map(reach, cs, cur)
        cols = reach.shape[1]
        rr, cc = np.divmod(np.append(cs, cur), cols)
        assert sub[rr - r0, cc - c0].all(), "a region cell or the start outside its mask"
        assert not (sub & ~reach[r0 : r0 + sub.shape[0], c0 : c0 + sub.shape[1]]).any()
        lab, _ = ndimage.label(sub)
        assert lab[rr[-1] - r0, cc[-1] - c0] in set(lab[rr[:-1] - r0, cc[:-1] - c0].tolist())


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("size", [6, 25, 1000])
def test_region_tour_is_complete_legal_and_sweeps_regions_in_order(seed, size):
    free = _walled(11, 13, seed)
    reach = _flood(free, (0, 0))
    guide = bm.cover(bm.GridMap(reach, connectivity=4), (0, 0), region_cells=0).path_array
    guide = guide[:, 0] * reach.shape[1] + guide[:, 1]
    rt = sweeps.RegionTour(reach, 0, 4, size, 100)
    out = rt.plan(guide)
    _check_walk(out.path, reach, 0)
    assert np.sort(out.order.tour).tolist() == list(range(out.ranks))  # every lane once
    rreg = sweeps._rank_regions(out.order.ptr, out.order.cells, sweeps.guide_regions(guide, reach.size, size))
    along = rreg[out.order.tour]
    assert np.all(np.diff(along) >= 0) and out.regions == np.unique(along).size
    assert out.regions == math.ceil(int(reach.sum()) / size) or size < 10  # a small region may own no rank
    with pytest.raises(ValueError, match="guide"):
        rt.plan(guide[: len(guide) // 2])


def test_time_floor_is_below_every_plan():
    for seed in range(4):
        free = _walled(12, 16, seed)
        reach = _flood(free, (0, 0))
        grid = bm.GridMap(reach, connectivity=4, resolution=0.3)
        plan = bm.cover(grid, (0, 0))
        obj = PlanTime(reach.shape[1], 0.3, 0.3, 0.52)
        floor = sweeps.time_floor(obj, int(reach.sum()), sweeps.fewest_lanes(reach))
        for t in [*plan.metrics["candidates"].values(), plan.metrics["time_s"]]:
            assert t >= floor - 1e-9
        assert math.isclose(floor, (reach.sum() - 1) * 1.0 + (_tau(reach) - 1) * (math.pi / 2) / 0.52)


def _open_plan(seed: int) -> bm.GridMap:
    return bm.GridMap(bm.datasets.floor_plan(40, 56, seed=seed).free, connectivity=4, resolution=0.3)


@pytest.mark.parametrize("seed", [0, 1])
def test_planner_keeps_least_time_with_region_tour_a_candidate(seed, monkeypatch):
    from biasedmin.coverage import planner as PL

    grid = _open_plan(seed)
    start = tuple(int(v) for v in np.argwhere(grid.free)[0])
    monkeypatch.setattr(sweeps, "US_PER_CELL", float("inf"))
    # the passes on one start: with runner-ups, the region tour would also change which plans they start from
    # (tests/test_coverage_passes.py)
    monkeypatch.setattr(PL, "RUNNERS", 1)
    # the region tour itself (its plain lanes: lp_big=0)
    cfg = dict(sink_search=400, region_cells=150, region_max=10_000, shortcuts=False, lp_big=0)
    plan = bm.cover(grid, start, **cfg)
    m = plan.metrics
    cands = m["candidates"]
    assert "region tour" in cands and m["planner"] in cands
    assert m["time_s"] <= min(cands.values()) * (1 + 1e-12)
    assert math.isclose(cands[m["planner"]], m["time_s"], rel_tol=1e-9)
    reach = plan.reachable
    _check_walk(plan.path_array[:, 0] * grid.shape[1] + plan.path_array[:, 1], reach,
                start[0] * grid.shape[1] + start[1])
    off = bm.cover(grid, start, **{**cfg, "region_cells": 0}).metrics
    assert "region tour" not in off["candidates"]
    assert {k: v for k, v in cands.items() if k != "region tour"} == off["candidates"]  # nothing else changes


def test_region_tour_kept_and_replayed_with_the_full_field(monkeypatch):
    monkeypatch.setattr(sweeps, "US_PER_CELL", float("inf"))
    # the region tour itself; LP rounding off (on these 1.9k-cell open plans it replaces the plan where its T is less)
    cfg = dict(sink_search=400, region_cells=150, region_max=10_000, shortcuts=False, lp_round=0)
    kept = None
    for seed in range(2, 8):  # a map where it wins (found by this loop, not hard-coded)
        grid = _open_plan(seed)
        start = tuple(int(v) for v in np.argwhere(grid.free)[0])
        plan = bm.cover(grid, start, **cfg)
        if plan.metrics["planner"] == "region tour":
            kept = (grid, start, plan)
            break
    assert kept is not None, "the region tour won on none of six open plans"
    grid, start, plan = kept
    glob = bm.cover(grid, start, field="global", **cfg)
    assert glob.metrics["planner"] == "region tour"
    assert glob.metrics["coverage_ratio"] == 1.0
    assert np.all(np.abs(np.diff(glob.path_array, axis=0)).sum(axis=1) == 1)


def test_work_allowance_and_bound_skip(monkeypatch):
    grid = _open_plan(0)
    start = tuple(int(v) for v in np.argwhere(grid.free)[0])
    # the region tour itself; LP rounding off (its own bound skip would count too where no walk can win)
    cfg = dict(sink_search=400, region_cells=150, region_max=10_000, shortcuts=False, lp_round=0)
    monkeypatch.setattr(sweeps, "US_PER_CELL", 0.0)
    monkeypatch.setattr(sweeps, "US_BUDGET", 0.0)
    m = bm.cover(grid, start, **cfg).metrics
    assert "region tour" not in m["candidates"] and m["budget_skips"] >= 1
    monkeypatch.setattr(sweeps, "US_PER_CELL", float("inf"))
    monkeypatch.setattr(sweeps, "time_floor", lambda *a: float("inf"))  # no walk could win: not run
    m2 = bm.cover(grid, start, **cfg).metrics
    assert "region tour" not in m2["candidates"] and m2["bound_skips"] == m["bound_skips"] + 1
