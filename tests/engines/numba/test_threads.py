"""The numba engine's core-count decision (engines/numba/threads.py): the override order and the load check."""

from __future__ import annotations

import os

import numba
import pytest

from biasedmin.engines.numba import threads
from biasedmin.engines.numba.engine import NumbaEngine

MOST = numba.config.NUMBA_NUM_THREADS


def test_the_engine_option_wins_over_the_environment(monkeypatch):
    monkeypatch.setenv(threads.ENV, str(MOST))
    assert threads.decide(1) == 1
    assert NumbaEngine(threads=1)._threads() == 1
    assert threads.decide(10 * MOST) == MOST  # capped at numba's pool


def test_the_environment_variable_overrides_the_load_check(monkeypatch):
    monkeypatch.setattr(threads, "_idle_cores", lambda: (64, 63.0))  # a saturated machine: 1 thread
    assert threads.decide() == 1
    monkeypatch.setenv(threads.ENV, str(MOST))
    assert threads.decide() == MOST
    assert NumbaEngine()._threads() == MOST
    monkeypatch.setenv(threads.ENV, "0")  # not a positive integer: ignored
    assert threads.decide() == 1


@pytest.mark.parametrize(("cores", "busy", "want"), [(4, 0.0, 4), (4, 3.0, 1), (4, 9.0, 1), (4, 1.4, 3),
                                                     (4, 1.6, 2)])
def test_a_busy_machine_gets_fewer_threads(monkeypatch, cores, busy, want):
    monkeypatch.delenv(threads.ENV, raising=False)
    monkeypatch.setattr(threads, "_idle_cores", lambda: (cores, busy))
    assert threads.decide() == max(1, min(MOST, want))


def test_unreadable_load_gives_numbas_pool(monkeypatch):
    monkeypatch.delenv(threads.ENV, raising=False)
    monkeypatch.setattr(threads, "_idle_cores", lambda: (None, 0.0))
    assert threads.decide() == MOST


def test_idle_cores_reads_the_affinity():
    cores, busy = threads._idle_cores()
    if hasattr(os, "sched_getaffinity"):
        assert cores == len(os.sched_getaffinity(0))
    assert busy >= 0
    assert threads._own_running_threads() >= 1  # this thread is running while it reads
