"""Shared fixtures. The test tree mirrors ``src/biasedmin`` (``engines/numba/test_grid_event.py`` tests
``engines/numba/grid_event.py``, ``io/test_ros.py`` tests ``io/ros.py``, ...); ``regressions/`` holds the tests
that pin the bugs of earlier issues, ``cli/`` the command line.

The folders have no ``__init__.py``: pytest's default ``prepend`` import mode puts each test file's folder and
this one on ``sys.path``, so the helpers here (``helpers``, ``_gridcheck``, ``_dyn_reference``, ``_exact``,
``error_catalogue``) import by their bare names from any folder; test file basenames must therefore be unique
across the whole tree.
"""

from __future__ import annotations

from pathlib import Path

import pytest

SHARED = Path(__file__).resolve().parents[1].parent / "shared"


@pytest.fixture(scope="session")
def shared_data() -> Path:
    data = SHARED / "data"
    if not data.is_dir():
        pytest.skip(f"shared data folder not found at {data} (tests on real maps need ../shared)")
    return data
