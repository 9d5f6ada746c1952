"""scipy's own ``sparse/csgraph/tests/test_shortest_path.py``, run against :mod:`biasedmin.csgraph`.

The test module is imported from the installed scipy (not copied) and its module-level ``dijkstra`` and
``shortest_path`` are pointed at ours by an autouse fixture; scipy's ``bellman_ford``, ``johnson``,
``construct_dist_matrix`` and ``yen`` stay scipy's, so they check our outputs (``construct_dist_matrix``
our predecessors). Only the tests that call ``dijkstra`` or ``shortest_path`` are collected. The three tests
with negative weights must fail with our refusal (:class:`biasedmin.csgraph.NegativeWeightError`).
"""

from __future__ import annotations

import types

import pytest

import biasedmin.csgraph as ours

suite = pytest.importorskip("scipy.sparse.csgraph.tests.test_shortest_path",
                            reason="scipy's test files are not installed")

REDIRECTED = ("dijkstra", "shortest_path")
NEGATIVE = {"test_negative_cycles", "test_negative_weights", "test_sparse_matrices"}  # the last has a -1 entry


def _names(code: types.CodeType) -> set[str]:
    names = set(code.co_names)
    for const in code.co_consts:
        if isinstance(const, types.CodeType):
            names |= _names(const)
    return names


@pytest.fixture(autouse=True)
def _redirect(monkeypatch):
    for name in REDIRECTED:
        monkeypatch.setattr(suite, name, getattr(ours, name))


def _collect() -> dict:
    tests = {}
    for name, fn in vars(suite).items():
        if not (name.startswith("test_") and isinstance(fn, types.FunctionType)):
            continue
        if not _names(fn.__code__) & set(REDIRECTED):
            continue
        if name in NEGATIVE:
            fn = pytest.mark.xfail(raises=ours.NegativeWeightError, strict=True,
                                   reason="negative weights are refused (BMC needs w >= 0)")(fn)
        tests[f"test_scipy_{name.removeprefix('test_')}"] = fn
    return tests


globals().update(_collect())


def test_the_suite_is_really_collected():
    """The redirection reaches a meaningful part of scipy's suite (guards against an empty collection)."""
    assert len(_collect()) >= 20
    assert all(getattr(suite, name) is getattr(ours, name) for name in REDIRECTED)
