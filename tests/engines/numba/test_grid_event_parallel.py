"""The striped multi-core grid kernel (``engines/numba/grid_event_parallel``): exact against scipy dijkstra and
bit-identical to the serial kernels, through its hand-over to the serial kernel, full outboxes and
overflowing queues."""

from __future__ import annotations

from contextlib import contextmanager

import numba
import numpy as np
import pytest
from helpers import draw_free_mask, scipy_grid_distances
from hypothesis import given, settings
from hypothesis import strategies as st

import biasedmin as bm
from biasedmin.engines.numba import engine as NE
from biasedmin.engines.numba import grid_event as F
from biasedmin.engines.numba import grid_event_parallel as GP
from biasedmin.engines.numba.threads import barriers_cheap


@contextmanager
def striped(check_rounds: int = 1024, outbox: int | None = None, mode: int = F.MODE_BRANCHY, slow: bool = False):
    """Every map takes the striped kernel of ``mode`` (two queues or buckets; meant for big maps only), with
    stripes of 2 rows, the front measured over ``check_rounds`` rounds and, if given, ``outbox`` slots.
    ``slow``: every chunk of rounds counts as slow (hand-over after the first); else none does."""
    assert barriers_cheap(), "numba's threading layer is workqueue: the striped kernel would be skipped"
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(F, "grid_mode", lambda moves: mode)
        mp.setattr(GP, "STRIPE_SHIFT", 1)
        mp.setattr(GP, "CHECK_ROUNDS", check_rounds)
        for name in ("POP_NS", "ROUND_US", "SLACK_S"):
            mp.setattr(GP, name, 0.0 if slow else 1e9)
        if outbox is not None:
            mp.setattr(GP, "OUTBOX_MIN", outbox)
            mp.setattr(GP, "OUTBOX_PER_COL", 0)
        yield


@settings(max_examples=80, deadline=None)
@given(data=st.data())
def test_striped_kernel_is_exact_and_bit_identical(data):
    free = draw_free_mask(data.draw, 2, 24)
    grid = bm.GridMap(free, corner_cutting=data.draw(st.booleans()),
                      resolution=data.draw(st.sampled_from([1.0, 0.05, 2.5])))
    cells = np.flatnonzero(free.ravel())
    leaders = np.zeros(free.size, bool)
    leaders[data.draw(st.lists(st.sampled_from(list(cells)), min_size=1, max_size=4))] = True
    dtype = data.draw(st.sampled_from([np.float64, np.float32]))
    serial, _ = NE.event_states(grid, leaders, dtype)
    workers = data.draw(st.integers(2, 4))
    # hand over to the serial kernel after 1 or 2 rounds / never; outboxes of one pop per round / roomy
    info: dict = {}
    with striped(data.draw(st.sampled_from([1, 2, 1024])), data.draw(st.sampled_from([9, None])),
                 data.draw(st.sampled_from([F.MODE_BRANCHY, F.MODE_BUCKETS])), data.draw(st.booleans())):
        got, upd = NE.event_states(grid, leaders, dtype, workers=workers, info=info)
    assert info["workers"] == workers
    assert np.array_equal(got, serial)
    if dtype == np.float64:
        ref = scipy_grid_distances(grid, np.flatnonzero(leaders))
        np.testing.assert_allclose(got, ref, rtol=1e-12, atol=1e-12)
    assert upd >= np.isfinite(got).sum() - leaders.sum()  # every reached follower was lowered at least once


def test_striped_kernel_on_an_open_map_through_solve(monkeypatch):
    """The public path: ``bm.solve`` on a mostly open map above the size limit (lowered here) runs the
    striped kernel on two workers, restores numba's thread count, and matches scipy."""
    rng = np.random.default_rng(3)
    free = rng.random((300, 217)) > 0.02
    grid = bm.GridMap(free)
    assert F.grid_mode(grid.moves.ravel()) == F.MODE_BRANCHY
    calls = []
    real = GP.grid_event_parallel

    def spy(*args):
        calls.append(args[6].shape[0])
        return real(*args)

    monkeypatch.setattr(GP, "PARALLEL_MIN_CELLS", 0)
    monkeypatch.setattr(GP, "SLACK_S", 1e9)  # never slow: a busy test machine must not make it hand over
    monkeypatch.setattr(GP, "grid_event_parallel", spy)
    dest = [tuple(int(v) for v in np.argwhere(free)[k]) for k in (0, 5000, 40000)]
    before = numba.get_num_threads()
    field = bm.solve(grid, dest, backend=NE.NumbaEngine(threads=2))
    x = field.distances.ravel()
    assert numba.get_num_threads() == before
    if numba.config.NUMBA_NUM_THREADS > 1:
        assert set(calls) == {2}
        assert field.info["workers"] == 2 and not field.info["serial_finish"]
    n_calls = len(calls)
    one = bm.solve(grid, dest, backend=NE.NumbaEngine(threads=1))
    assert one.info["workers"] == 1 and len(calls) == n_calls
    assert np.array_equal(one.distances, field.distances)
    leaders_idx = np.array([r * free.shape[1] + c for r, c in dest])
    np.testing.assert_allclose(np.where(free.ravel(), x, np.inf), scipy_grid_distances(grid, leaders_idx), rtol=1e-12)


def test_striped_kernel_retries_overflowing_queues():
    free = np.ones((40, 50), bool)
    free[10:30, 20] = False
    grid = bm.GridMap(free)
    leaders = np.zeros(free.size, bool)
    leaders[[0, 1999]] = True
    x = np.full(free.size, np.inf)
    x[leaders] = 0.0
    lead = np.flatnonzero(leaders).astype(np.uint32)
    for mode in (F.MODE_BRANCHY, F.MODE_BUCKETS):
        x[:] = np.inf
        x[leaders] = 0.0
        with striped():
            upd, _ = NE._grid_event_parallel(x, lead, grid.moves.ravel(), 40, 50, grid.step_costs, 16, 2, leaders,
                                             mode)
        assert upd > 0
        assert np.array_equal(x, NE.event_states(grid, leaders)[0])


@pytest.mark.parametrize("mode", [F.MODE_BRANCHY, F.MODE_BUCKETS])
def test_striped_kernel_hands_over_on_slow_rounds_and_thin_fronts(mode):
    """Slow rounds (another process holding a core) and a maze's thin front both hand the rest of the
    wave to the serial kernel; the states stay bit-identical."""
    rng = np.random.default_rng(5)
    open_map = bm.GridMap(rng.random((160, 150)) > 0.05)
    maze = np.zeros((81, 81), bool)  # a serpentine corridor: a front of one cell
    maze[1::2, 1:-1] = True
    maze[2:-1:4, -2] = True
    maze[4:-1:4, 1] = True
    for grid, slow, check in ((open_map, True, 1024), (bm.GridMap(maze), False, 16)):
        leaders = np.zeros(grid.free.size, bool)
        leaders[np.flatnonzero(grid.free.ravel())[0]] = True
        serial, _ = NE.event_states(grid, leaders)
        info: dict = {}
        with striped(check, mode=mode, slow=slow):
            got, _ = NE.event_states(grid, leaders, workers=2, info=info)
        assert info["serial_finish"]
        assert np.array_equal(got, serial)
        np.testing.assert_allclose(got, scipy_grid_distances(grid, np.flatnonzero(leaders)), rtol=1e-12)
