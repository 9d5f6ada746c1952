"""LP rounding's integer step shares a round's pieces with a helper process (coverage/lp_round.py,
``_solve_pieces``, session 19): the cover is the same whichever process solved which piece, and it is a point
of the cycle-cover program (checked here row by row, not by integer_cover's own check)."""

from __future__ import annotations

import os
import sys

import numpy as np
import pytest

import biasedmin as bm
from biasedmin.coverage import lp_bound as LB
from biasedmin.coverage import lp_round as LR

linux = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the helper process is Linux only")


def _problem(grid: bm.GridMap) -> tuple:
    start = tuple(int(v) for v in np.argwhere(grid.free)[0])
    comp = LB._component(np.asarray(grid.free, dtype=bool), start)
    flat, nb = LB._neighbours(comp)
    s = int(np.searchsorted(flat, start[0] * grid.shape[1] + start[1]))
    return nb, s, grid.resolution / 0.3, (np.pi / 2) / 0.52


# a 1.7k-cell floor plan of small rooms: its first re-solve and repairs have several pieces each
_GRID = bm.datasets.floor_plan(40, 60, seed=0, min_room=10, door=3)


def _cover(monkeypatch, split_work: float, tmp_path=None) -> tuple:
    """integer_cover's work in this process (its helper, where the split asks for one, forked from here) with
    ``SPLIT_WORK`` = ``split_work``; with ``tmp_path`` every helper's share writes its pid there."""
    monkeypatch.setattr(LR, "SPLIT_WORK", split_work)
    if tmp_path is not None:
        each = LR._each

        def noted(solve, cols):
            (tmp_path / f"helper{os.getpid()}").write_text(str(len(cols)))
            return each(solve, cols)

        monkeypatch.setattr(LR, "_each", noted)
    nb, s, move, quarter = _problem(_GRID)
    # as integer_cover does before its child: a planner run earlier in this process (another test) may have
    # started HiGHS's global scheduler with its default threads, and the one-thread step would not run then
    LR._one_thread_scheduler()
    return LR._integer_cover(nb, s, move, quarter, LR.FIRST_NODES, 2, None, None)


@linux
def test_the_same_cover_whichever_process_solved_which_piece(monkeypatch, tmp_path):
    # every round split (SPLIT_WORK 0: the helper takes about half of each round's pieces), none split, and all
    # in-process (no fork: the helper's share solved here at result()): the same cover and status, bit for bit
    split = _cover(monkeypatch, 0, tmp_path)
    helpers = list(tmp_path.iterdir())
    assert helpers and all(int(p.name[6:]) != os.getpid() for p in helpers)  # the helpers were other processes
    whole = _cover(monkeypatch, float("inf"))
    monkeypatch.setenv("BIASEDMIN_NO_FORK", "1")
    here = _cover(monkeypatch, 0)
    for other in (whole, here):
        assert np.array_equal(split[0], other[0]) and np.array_equal(split[1], other[1])
        assert split[2] == other[2]
    assert "repair" in split[2]  # the repairs ran, so their rounds were split too


@linux
def test_a_split_cover_is_a_point_of_the_program(monkeypatch):
    # independent of _repair's own check: integral, >= 0, every cell covered, each edge's uses equal at its two
    # cells, an end at the start, the ends even and at least 2
    _, x, _ = _cover(monkeypatch, 0)
    nb, s, _, _ = _problem(_GRID)
    cell, d1, d2, _ = LB._columns(nb)
    assert np.array_equal(x, np.round(x)) and (x >= 0).all()
    assert (np.bincount(cell, x, minlength=nb.shape[0]) >= 1).all()
    uses = np.zeros(nb.shape)
    np.add.at(uses, (cell, d1), x)
    np.add.at(uses, (cell[d2 >= 0], d2[d2 >= 0]), x[d2 >= 0])
    has = nb >= 0
    across = uses[np.nonzero(has)[0], np.nonzero(has)[1]]
    back = uses[nb[has], (np.nonzero(has)[1] + 2) % 4]
    assert np.array_equal(across, back)
    ends = x[d2 < 0]
    assert ends.sum() >= 2 and ends.sum() % 2 == 0 and x[(d2 < 0) & (cell == s)].sum() >= 1


def test_split_shares_are_even_and_cover_every_piece():
    # the largest first, each to the lighter share: every piece in exactly one share, the shares at most the
    # largest piece apart, and the same split for the same pieces
    rng = np.random.default_rng(3)
    for _ in range(20):
        work = rng.integers(1, 5000, size=int(rng.integers(1, 30))) ** 2
        theirs = LR._split(work)
        assert theirs.shape == work.shape and theirs.dtype == bool
        assert abs(int(work[theirs].sum()) - int(work[~theirs].sum())) <= int(work.max())
        assert np.array_equal(theirs, LR._split(work.copy()))
    assert not LR._split(np.array([7])).any()  # one piece: solved here


@linux
def test_the_helpers_error_reaches_the_caller(monkeypatch):
    # no point at any price of the ends in the helper only (forked after the patch; this process solves its share
    # as before): the helper's ConvergenceError comes back through its pipe, and no helper is left
    here, solve = os.getpid(), LR._sub_mip
    monkeypatch.setattr(LR, "_sub_mip", lambda *args: solve(*args) if os.getpid() == here else (None, "node limit"))
    before = set(_kids())
    with pytest.raises(bm.ConvergenceError, match="no integer cover"):
        _cover(monkeypatch, 0)
    assert set(_kids()) <= before


def _kids() -> list[int]:
    """This process's live child processes (from /proc)."""
    out = []
    for d in os.listdir("/proc"):
        if d.isdigit():
            try:
                with open(f"/proc/{d}/stat") as f:
                    fields = f.read().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == os.getpid() and fields[0] != "Z":
                out.append(int(d))
    return out
