"""LP rounding's end pairing (issue 18, arena20: :func:`biasedmin.coverage.lp_round.pair_ends`) and LP rounding last
in the planner: the paired cover is a point of the program (its rows checked here, not by lp_round), each pair's
T is what the walk pieces say, the cheapest pair is made first, and the planner's plan with LP rounding is never of
more T than without it (T recomputed from the path), and bit for bit the same where LP rounding loses."""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers import check_cover_walk

import biasedmin as bm
from biasedmin.coverage import lp_bound as LB
from biasedmin.coverage import lp_round as LR
from biasedmin.coverage.config import CoverageConfig
from biasedmin.coverage.metrics import PlanTime

MOVE, QUARTER = 1.0, (math.pi / 2) / 0.52


def _first_cover(monkeypatch, free: np.ndarray, start: tuple[int, int]) -> tuple:
    """The first re-solve's cover (no pairing, no repair): nb, its start's R index and the cover."""
    monkeypatch.setattr(LR, "PAIR_ENDS", False)
    monkeypatch.setattr(LR, "REPAIR_RINGS", ())
    flat, nb = LB._neighbours(free)
    s = int(np.searchsorted(flat, start[0] * free.shape[1] + start[1]))
    LR._one_thread_scheduler()  # as integer_cover does (another test's planner may have started HiGHS's threads)
    _, x, _ = LR._integer_cover(nb, s, MOVE, QUARTER, LR.FIRST_NODES, 2, None, None)
    return nb, s, x


def _floor_plan_cover(monkeypatch, seed: int) -> tuple:
    """floor_plan(40, 56, seed)'s first re-solve (:func:`_first_cover`) from its first free cell: nb, the start's
    R index, the cover and the cells' (row, col) in R order."""
    free = bm.datasets.floor_plan(40, 56, seed=seed).free
    start = tuple(int(v) for v in np.argwhere(free)[0])
    free = LB._component(free, start)
    nb, s, x = _first_cover(monkeypatch, free, start)
    flat, _ = LB._neighbours(free)
    return nb, s, x, np.stack(np.divmod(flat, free.shape[1]), axis=1)


def _check_point(nb: np.ndarray, s: int, x: np.ndarray) -> None:
    """x integral, >= 0, every cell covered, each edge's uses equal at its two cells, an end at the start, the
    ends even and at least 2 (from the columns alone)."""
    cell, d1, d2, _ = LB._columns(nb)
    is_end = d2 < 0
    assert np.array_equal(x, np.round(x)) and (x >= 0).all()
    assert (np.bincount(cell, x, minlength=nb.shape[0]) >= 1).all()
    uses = np.zeros(nb.shape)
    np.add.at(uses, (cell, d1), x)
    np.add.at(uses, (cell[~is_end], d2[~is_end]), x[~is_end])
    r, d = np.nonzero(nb >= 0)
    assert np.array_equal(uses[r, d], uses[nb[r, d], (d + 2) % 4])
    assert x[is_end & (cell == s)].sum() >= 1
    ends = x[is_end].sum()
    assert ends >= 2 and ends % 2 == 0


def _pieces_moves_turns(nb: np.ndarray, s: int, x: np.ndarray, rc: np.ndarray) -> tuple[int, int, int]:
    """Moves and quarter turns of the cover's walks (each closed walk round once), counted on the cells, and
    the number of open walks."""
    walks, cycles = LR.cover_pieces(nb, x, s)
    moves = sum(len(w) - 1 for w in walks) + sum(len(c) for c in cycles)
    turns = 0
    for seq in walks + [c + c[:2] for c in cycles]:
        for a, b, c in zip(seq, seq[1:], seq[2:], strict=False):
            u, v = rc[b] - rc[a], rc[c] - rc[b]
            dot = int(u @ v)
            turns += 0 if dot == 1 else (2 if dot == -1 else 1)
    return moves, turns, len(walks)


@pytest.mark.parametrize("seed", [5, 6])
def test_paired_cover_is_a_point_and_each_pair_adds_its_price(monkeypatch, seed):
    # open 1.9k-cell floor plans (floor_plan(40, 56)): the first re-solve leaves 32 / 68 walk ends; the pairing
    # keeps a point of the program with fewer ends, and the walks' moves and quarter turns (counted on their cells)
    # are what the program's columns say, one move more per pair of neighbours at most
    nb, s, x, rc = _floor_plan_cover(monkeypatch, seed)
    y = LR.pair_ends(nb, x, s, MOVE, QUARTER)
    _check_point(nb, s, x)
    _check_point(nb, s, y)
    q = LB._columns(nb)[3]
    assert y[q < 0].sum() < x[q < 0].sum()  # pairs were made
    m0, t0, w0 = _pieces_moves_turns(nb, s, x, rc)
    m1, t1, w1 = _pieces_moves_turns(nb, s, y, rc)
    # the walks' moves are the passes + half the ends (one move more per pair of neighbours, none per pair in one
    # cell) and their quarter turns the passes' (each pass is one visit of a cell between two moves)
    pairs = int(round((x[q < 0].sum() - y[q < 0].sum()) / 2))
    for v, m, t in ((x, m0, t0), (y, m1, t1)):
        assert m == v[q >= 0].sum() + v[q < 0].sum() / 2
        assert t == (v * np.maximum(q, 0)).sum()
    assert 0 <= m1 - m0 <= pairs and w1 <= w0


def test_cheapest_pair_first():
    # a 2 x 3 room covered by three walks down its columns, 0 -> 3, 1 -> 4 and 2 -> 5 (R order 0 1 2 / 3 4 5), the
    # start at 0: ends side by side pair by a U-turn (two L: a move and 2 quarter turns), never back along a
    # column's own edge (two reversals: 4 quarter turns); 3-4 first (ties: the lower end), then 1-2, so the five
    # ends other than the start's leave one: a single walk 0, 3, 4, 1, 2, 5
    free = np.ones((2, 3), bool)
    flat, nb = LB._neighbours(free)  # R order 0 1 2 / 3 4 5
    cell, d1, d2, q = LB._columns(nb)
    x = np.zeros(cell.size)
    for c, a, b in ((0, 2, -1), (3, 0, -1), (1, 2, -1), (4, 0, -1), (2, 2, -1), (5, 0, -1)):  # 3 vertical walks
        x[(cell == c) & (d1 == a) & (d2 == b)] = 1
    y = LR.pair_ends(nb, x, 0, MOVE, QUARTER)
    _check_point(nb, 0, y)
    walks, cycles = LR.cover_pieces(nb, y, 0)
    assert y[q < 0].sum() == 2 and walks == [[0, 3, 4, 1, 2, 5]] and cycles == []


def test_two_ends_in_one_cell_become_a_pass():
    # a corridor 0 - 1 - 2 covered by two walks 0 -> 1 and 2 -> 1 (two ends in cell 1): one pass, no move more
    free = np.ones((1, 3), bool)
    flat, nb = LB._neighbours(free)
    cell, d1, d2, q = LB._columns(nb)
    x = np.zeros(cell.size)
    for c, a in ((0, 1), (1, 3), (2, 3), (1, 1)):
        x[(cell == c) & (d1 == a) & (d2 == -1)] = 1
    y = LR.pair_ends(nb, x, 0, MOVE, QUARTER)
    _check_point(nb, 0, y)
    assert LR.cover_pieces(nb, y, 0) == ([[0, 1, 2]], [])


def test_the_start_keeps_its_end():
    # two ends at the start and beside it: the start's first end is never paired
    free = np.ones((1, 2), bool)
    flat, nb = LB._neighbours(free)
    cell, d1, d2, q = LB._columns(nb)
    x = np.zeros(cell.size)
    x[(cell == 0) & (d1 == 1) & (d2 == -1)] = 1
    x[(cell == 1) & (d1 == 3) & (d2 == -1)] = 1
    assert np.array_equal(LR.pair_ends(nb, x, 0, MOVE, QUARTER), x)


def _plan_t(grid: bm.GridMap, plan) -> float:
    """T of the plan's path, recomputed (PlanTime on the flat cells)."""
    path = np.asarray(plan.path, dtype=np.int64)
    return PlanTime(grid.shape[1], grid.resolution, 0.3, 0.52).time(path[:, 0] * grid.shape[1] + path[:, 1])


def test_planner_with_lp_rounding_never_more_t_and_the_same_plan_where_it_loses():
    # 1.9k-cell open floor plans (the tests' floor_plan(40, 56)): LP rounding runs on both; on seed 5 its walk is
    # kept (less T), on seed 6 it loses and the plan is the one made without it, bit for bit (nothing before it
    # saw its walk); T recomputed from the path, every plan complete and legal
    kept = []
    for seed in (5, 6):
        grid = bm.GridMap(bm.datasets.floor_plan(40, 56, seed=seed).free, connectivity=4, resolution=0.3)
        start = tuple(int(v) for v in np.argwhere(grid.free)[0])
        off = bm.cover(grid, start, config=CoverageConfig(lp_round=0))
        on = bm.cover(grid, start, config=CoverageConfig(lp_round=10_000))
        check_cover_walk(grid.free, start, on.path_array)
        assert "LP rounding" in on.metrics["candidates"] and "LP rounding" not in off.metrics["candidates"]
        if on.metrics["planner"] == "LP rounding":
            assert _plan_t(grid, on) < _plan_t(grid, off)
        else:
            assert np.array_equal(on.path_array, off.path_array)
        kept.append(on.metrics["planner"] == "LP rounding")
    assert kept == [True, False]  # the two cases, each on its map


def test_arena_meets_the_open_target_with_lp_rounding(shared_data):
    # the MovingAI arena (2054 cells at 0.3 m): LP rounding's walk, with its ends paired, is kept, of less T than the
    # plan without it and overlap <= 5 % (both from the path), complete and legal
    grid = bm.GridMap(bm.io.read_map(shared_data / "movingai" / "arena.map").free, connectivity=4, resolution=0.3)
    from scipy import ndimage

    lab, k = ndimage.label(grid.free)
    big = lab == 1 + int(np.argmax(np.bincount(lab.ravel())[1:]))
    start = tuple(int(v) for v in np.argwhere(big)[0])
    off = bm.cover(grid, start, config=CoverageConfig(lp_round=0))
    on = bm.cover(grid, start, config=CoverageConfig(lp_round=10_000))
    check_cover_walk(grid.free, start, on.path_array)
    n = int(big.sum())
    assert on.metrics["planner"] == "LP rounding"
    assert _plan_t(grid, on) < _plan_t(grid, off)
    assert (len(on.path_array) - n) / n <= 0.05


@pytest.mark.parametrize("seed", [5, 6])
def test_detours_in_arrays_are_the_loops(monkeypatch, seed):
    # the merge's detours made in arrays: the same set as the loop over the guests' cells, on the first re-solve's
    # pieces (tens of walks and cycles) and on the cover with its ends paired
    nb, s, x, rc = _floor_plan_cover(monkeypatch, seed)
    made = 0
    for cover in (x, LR.pair_ends(nb, x, s, MOVE, QUARTER)):
        walks, cycles = LR.cover_pieces(nb, cover, s)
        pieces, closed = walks + cycles, [False] * len(walks) + [True] * len(cycles)
        got = LR._detours(pieces, closed, nb, rc)
        assert sorted(got) == sorted(LR._detours_loop(pieces, closed, nb, rc))
        made += len(got)
    assert made > 0  # the maps have cycles beside other pieces


def test_repair_keeps_pieces_over_its_column_limit(monkeypatch):
    # REPAIR_COLS: a repaired piece of more columns is not re-solved; at 0 none is, so the integer step's cover is
    # the first re-solve's with its ends paired, bit for bit, and its status says the repairs made no fewer ends
    free = bm.datasets.floor_plan(40, 56, seed=6).free
    start = tuple(int(v) for v in np.argwhere(free)[0])
    free = LB._component(free, start)
    nb, s, x = _first_cover(monkeypatch, free, start)
    monkeypatch.setattr(LR, "PAIR_ENDS", True)
    monkeypatch.setattr(LR, "REPAIR_RINGS", (1, 4))
    monkeypatch.setattr(LR, "REPAIR_COLS", 0)
    _, y, status = LR._integer_cover(nb, s, MOVE, QUARTER, LR.FIRST_NODES, 2, None, None)
    assert np.array_equal(y, LR.pair_ends(nb, x, s, MOVE, QUARTER))
    paired = int(status.split("paired: ")[1].split(" -> ")[1].split(" ")[0])
    assert f"repair: {paired} -> {paired} ends" in status
