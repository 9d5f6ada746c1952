"""Run scikit-image's own MCP / spath tests against :mod:`biasedmin.mcp` (issue 21's check).

Usage::

    python tools/skimage_suite.py [SKIMAGE] [-- pytest args]

``SKIMAGE`` is a scikit-image checkout (a work tree) or its git directory (a bare mirror such as
``/work/.mirror/scikit-image+scikit-image/repo``, the default). The three files
``tests/skimage/graph/{test_mcp,test_spath,test_anisotropy}.py`` (or the older ``skimage/graph/tests/...``)
are extracted to a temporary directory, never into this repository, next to a ``conftest.py`` that points
``skimage.graph.mcp`` and ``skimage.graph.spath`` at :mod:`biasedmin.mcp` through ``sys.modules`` (and
``_skimage2._shared`` at the installed ``skimage._shared``, for test files of the skimage2 era); then pytest
runs there. Prints the pass / fail counts and exits with pytest's status.

Session 11: 21 of 21 pass. The last one, ``test_max_costs``, compares a whole traceback array in which cells
(1, 0) and (2, 0) of its 4 x 4 image each have three cheapest predecessors of equal cumulative cost 6;
scikit-image keeps the one its heap pops first, and among equal values ``heap.pyx`` pops the leftmost slot,
whose order the swap-with-last removals have shuffled, so no rule over costs and moves gives both answers.
:mod:`biasedmin.mcp` detects such ties after its fast solve and then replays scikit-image's search and heap
order (:mod:`biasedmin.engines.numba.mcp_order`), which gives the expected array.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

DEFAULT = "/work/.mirror/scikit-image+scikit-image/repo"
FILES = ("test_mcp.py", "test_spath.py", "test_anisotropy.py")
PLACES = ("tests/skimage/graph", "skimage/graph/tests")

CONFTEST = '''\
import sys, types
import biasedmin.mcp as _bm

# skimage.graph.mcp and skimage.graph.spath are biasedmin.mcp; the rest of skimage (its testing helpers)
# stays the installed one
import skimage.graph as _graph
sys.modules["skimage.graph.mcp"] = _bm
_spath = types.ModuleType("skimage.graph.spath")
_spath.shortest_path = _bm.shortest_path
sys.modules["skimage.graph.spath"] = _spath
_graph.mcp, _graph.spath = _bm, _spath
for _name in ("MCP", "MCP_Geometric", "route_through_array", "shortest_path"):
    setattr(_graph, _name, getattr(_bm, _name))

try:  # test files of the skimage2 era import their helpers from _skimage2._shared
    import _skimage2  # noqa: F401
except ImportError:
    import skimage._shared, skimage._shared.testing, skimage._shared._warnings
    _pkg = types.ModuleType("_skimage2")
    _pkg._shared = skimage._shared
    sys.modules["_skimage2"] = _pkg
    sys.modules["_skimage2._shared"] = skimage._shared
    sys.modules["_skimage2._shared.testing"] = skimage._shared.testing
    sys.modules["_skimage2._shared._warnings"] = skimage._shared._warnings
'''


def extract(source: Path, dest: Path) -> list[Path]:
    """Copy the three test files from a checkout or a git directory into ``dest``; return their paths."""
    out = []
    for name in FILES:
        text = None
        for place in PLACES:
            f = source / place / name
            if f.is_file():
                text = f.read_text()
                break
            r = subprocess.run(["git", "-C", str(source), "show", f"HEAD:{place}/{name}"], capture_output=True,
                               text=True)
            if r.returncode == 0:
                text = r.stdout
                break
        if text is None:
            raise SystemExit(f"{source}: no {name} under {' or '.join(PLACES)} (a scikit-image checkout?)")
        (dest / name).write_text(text)
        out.append(dest / name)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("skimage", nargs="?", default=DEFAULT, help="scikit-image checkout or git directory")
    ap.add_argument("pytest_args", nargs="*", help="extra pytest arguments (after --)")
    args = ap.parse_args(argv)
    source = Path(args.skimage)
    if not source.exists():
        raise SystemExit(f"{source}: no such scikit-image checkout")
    with tempfile.TemporaryDirectory(prefix="skimage_suite_") as tmp:
        d = Path(tmp)
        files = extract(source, d)
        (d / "conftest.py").write_text(CONFTEST)
        cmd = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-o", "addopts=",
               f"--rootdir={d}", *map(str, files), *args.pytest_args]
        r = subprocess.run(cmd, cwd=d, capture_output=True, text=True)
    print(r.stdout[-20000:], r.stderr[-4000:], sep="\n")
    return r.returncode


if __name__ == "__main__":
    sys.exit(main())
