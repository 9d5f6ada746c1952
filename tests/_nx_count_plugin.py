"""pytest plugin for networkx's own test run: counts the tests whose calls really reached the backend."""

from __future__ import annotations

import collections
import importlib

import pytest

import biasedmin.nx_backend as B

CALLS: collections.Counter = collections.Counter()
_CURRENT: list = [None]


def _counted(fn):
    def inner(*args, **kwargs):
        CALLS[_CURRENT[0]] += 1
        return fn(*args, **kwargs)

    return inner


for _name, _mod in B._MODULE_OF.items():
    module = importlib.import_module(f"biasedmin.nx_backend.{_mod}")
    setattr(module, _name, _counted(getattr(module, _name)))


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_call(item):
    _CURRENT[0] = item.nodeid
    yield
    _CURRENT[0] = None


def pytest_terminal_summary(terminalreporter):
    reached = sum(1 for k in CALLS if k)
    terminalreporter.write_line(f"BIASEDMIN_BACKEND_TESTS {reached} BIASEDMIN_BACKEND_CALLS {sum(CALLS.values())}")
