"""Capped LP rounding (issue 18's overlap cap, :mod:`biasedmin.coverage.lp_capped`): the walk is complete and
legal (scipy's flood fill, :func:`helpers.check_cover_walk`), its T and overlap are those recomputed by hand from
its path (moves and quarter turns counted here, not by the module), it is the least T of the trials within the
cap, it is never slower than LP rounding's own polished walk at price 1, and bad input fails before work."""

from __future__ import annotations

import math

import numpy as np
import pytest
from helpers import check_cover_walk, first_free

import biasedmin as bm
from biasedmin.coverage.lp_capped import capped_walk
from biasedmin.coverage.lp_round import lp_round_walk

SPEED, TURN = 0.3, 0.52


def _hand_time(path: np.ndarray, res: float) -> tuple[float, float]:
    """T [s] and overlap of a 4-connected walk, counted here: a move per step, a quarter turn per
    perpendicular heading change, two per reversal."""
    d = np.diff(path, axis=0)
    dot = (d[1:] * d[:-1]).sum(axis=1)
    quarters = int((dot == 0).sum()) + 2 * int((dot < 0).sum())
    t = len(d) * res / SPEED + quarters * (math.pi / 2) / TURN
    n = len({tuple(c) for c in path.tolist()})
    return t, (len(path) - n) / n


def _pillars() -> np.ndarray:
    free = np.ones((12, 15), bool)
    free[3:5, 3:5] = free[3:5, 10:12] = free[8:10, 6:9] = False
    return free


MAPS = [("pillars", _pillars()), ("floor plan", bm.datasets.floor_plan(16, 20, seed=2, min_room=5, door=2).free)]


@pytest.mark.parametrize("name, free", MAPS, ids=[m[0] for m in MAPS])
def test_capped_walk_complete_priced_and_least_within_cap(name, free):
    grid = bm.GridMap(free, resolution=0.05)
    start = first_free(grid)
    w = capped_walk(grid, start, 0.2, SPEED, TURN, prices=(1.5, 2.5), end_costs=(None, 5.0), polish=(1.0,))
    check_cover_walk(free, start, w.path)
    t, ovl = _hand_time(w.path, 0.05)
    assert w.t == pytest.approx(t, rel=1e-12)
    assert w.overlap == pytest.approx(ovl, rel=1e-12)
    assert len(w.trials) == 2 * 2 * 2  # (price, end cost) x (its own price, 1.0)
    within = [tr for tr in w.trials if tr[4] <= 0.2]
    assert w.meets == bool(within)
    if within:
        assert w.overlap <= 0.2 + 1e-12
        assert w.t == pytest.approx(min(tr[3] for tr in within), rel=1e-12)


def test_capped_walk_never_slower_than_lp_rounding_at_price_one():
    free = _pillars()
    grid = bm.GridMap(free, resolution=0.05)
    start = first_free(grid)
    plain = lp_round_walk(grid, start, SPEED, TURN, polish=True)
    w = capped_walk(grid, start, 10.0, SPEED, TURN, prices=(1.0,), end_costs=(None,), polish=(1.0,))
    assert w.meets
    assert w.t <= _hand_time(np.asarray(plain.path), 0.05)[0] + 1e-9


def test_capped_walk_below_any_overlap_gives_the_least_overlap():
    free = _pillars()
    grid = bm.GridMap(free, resolution=0.05)
    start = first_free(grid)
    w = capped_walk(grid, start, 0.0, SPEED, TURN, prices=(1.0, 3.0), end_costs=(None,), polish=(1.0,))
    least = min(tr[4] for tr in w.trials)
    if least > 0:  # no trial walks every cell once: the least overlap comes back, flagged
        assert not w.meets and w.overlap == pytest.approx(least, rel=1e-12)
    check_cover_walk(free, start, w.path)


@pytest.mark.parametrize("kwargs, match", [
    ({"max_overlap": -0.1}, "max_overlap"),
    ({"max_overlap": float("nan")}, "max_overlap"),
    ({"max_overlap": None}, "max_overlap"),  # lp_bound's "no cap", not one here
    ({"prices": ()}, "prices"),
    ({"prices": (0.0,)}, "prices"),
    ({"prices": (True,)}, "prices"),
    ({"prices": "2"}, "prices"),
    ({"polish": (-1.0,)}, "polish"),
    ({"end_costs": (-1.0,)}, "end_costs"),
    ({"end_costs": ()}, "end_costs"),
    ({"polish": iter(())}, "polish"),
    ({"end_costs": ("a",)}, "end_costs"),
    ({"speed": 0.0}, "speed"),
    ({"turn_rate": -1.0}, "turn_rate"),
    ({"config": {"speed": 0.3}}, "config"),
])
def test_capped_walk_bad_input(kwargs, match, monkeypatch):
    from biasedmin.coverage import lp_capped as LC

    def no_work(*args):
        raise AssertionError("work started before the input was checked")
    monkeypatch.setattr(LC, "_rounded", no_work)
    grid = bm.GridMap(np.ones((3, 4), bool), resolution=0.05)
    with pytest.raises(bm.ParameterError, match=match):
        capped_walk(grid, (0, 0), **kwargs)


def test_capped_walk_takes_iterators_as_sequences():
    # each of prices, end_costs and polish read once: an iterator gives the walk and trials of the same tuple
    grid = bm.GridMap(_pillars(), resolution=0.05)
    start = first_free(grid)
    ref = capped_walk(grid, start, 0.2, SPEED, TURN, prices=(2.0,), end_costs=(None,), polish=(1.0,))
    got = capped_walk(grid, start, 0.2, SPEED, TURN, prices=iter([2.0]), end_costs=iter([None]), polish=iter([1.0]))
    assert len(ref.trials) == 2 and got.trials == ref.trials
    assert np.array_equal(got.path, ref.path)


def test_capped_walk_blocked_start():
    free = np.ones((3, 4), bool)
    free[1, 1] = False
    with pytest.raises(bm.DestinationError):
        capped_walk(bm.GridMap(free, resolution=0.05), (1, 1))
    with pytest.raises(bm.ParameterError, match="GridMap"):
        capped_walk(free, (0, 0))


# Ctrl-C: during the LP (in its child) and during a polish (compiled kernels in this process); the harness is the
# LP SIGINT tests' (a subprocess, the signal, the KeyboardInterrupt within 1 s, no child left)
from test_coverage_lp_sigint import _PLAN, _interrupt, _raised_at_once, linux  # noqa: E402

_CAPPED = "from biasedmin.coverage.lp_capped import capped_walk"
_POLISHING = _CAPPED + """
from biasedmin.coverage import lp_capped as LC
polished = LC._polished
def announce(*args):
    print("polish", flush=True)
    return polished(*args)
LC._polished = announce
"""


@linux
def test_sigint_during_capped_walks_lp():
    rc, out, seconds, kids = _interrupt("capped_walk(g, s, prices=(2.0,), end_costs=(None,))", grid=_PLAN,
                                        setup=_CAPPED)
    _raised_at_once(rc, out, seconds, kids, least_kids=1)


@linux
def test_sigint_during_capped_walks_polish():
    rc, out, seconds, kids = _interrupt("capped_walk(g, s, prices=(2.0,), end_costs=(None,), polish=(1.0, 1.5))",
                                        grid="bm.datasets.floor_plan(60, 80, seed=3, min_room=8, door=2)",
                                        setup=_POLISHING, marker="polish", wait=0.05)
    _raised_at_once(rc, out, seconds, kids, least_kids=1)
