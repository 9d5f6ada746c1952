"""scikit-image's own MCP / spath tests against biasedmin.mcp, through tools/skimage_suite.py (issue 21).

Runs when a scikit-image checkout or mirror is at hand (``BIASEDMIN_SKIMAGE`` or the session mirror) and
scikit-image itself is installed (its testing helpers); skips with the reason otherwise. All 21 must pass,
test_max_costs included (its traceback array has cells whose cheapest predecessors tie: biasedmin replays
scikit-image's heap order there).
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SOURCE = Path(os.environ.get("BIASEDMIN_SKIMAGE", "/work/.mirror/scikit-image+scikit-image/repo"))
TIES: set[str] = set()  # no failure allowed (session 11: the heap-order replay passes test_max_costs)


def test_skimage_suite_passes_all():
    if not SOURCE.exists():
        pytest.skip(f"no scikit-image checkout at {SOURCE} (set BIASEDMIN_SKIMAGE)")
    pytest.importorskip("skimage", reason="scikit-image's testing helpers are needed")
    r = subprocess.run([sys.executable, str(ROOT / "tools" / "skimage_suite.py"), str(SOURCE)], capture_output=True,
                       text=True, timeout=600)
    out = r.stdout + r.stderr
    passed = re.search(r"(\d+) passed", out)
    failed = set(re.findall(r"FAILED (\S+)", out))
    assert passed and int(passed.group(1)) >= 21, out[-3000:]
    assert failed <= TIES, out[-3000:]
