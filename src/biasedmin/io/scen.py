"""MovingAI scenario files (``.scen``): benchmark problems with their optimal lengths.

``version 1`` (or ``version 1.0``), then one problem per line with nine whitespace-separated fields:
``bucket map width height start_x start_y goal_x goal_y optimal_length``. Both generations (current
movingai.com, tab separated, 8 decimals; the 2011 HOG2 / bg512 files, 5-6 significant digits or 2
decimals, tab or space separated) are read. Cells are returned as (row, col) = (y, x).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from ..errors import MapFormatError
from ._common import check_file

__all__ = ["Problem", "read_scen"]


@dataclass(frozen=True)
class Problem:
    """One benchmark problem.

    Attributes
    ----------
    start, goal : (row, col)
    optimal : float
        The optimal octile length (sqrt(2) diagonals, no corner cutting).
    bucket : int
    map_name : str
        As written in the file (a bare name or a ``maps/...`` path).
    map_size : (width, height)
        As declared in the file.
    decimals : int
        Digits after the decimal point in ``optimal`` (8 in current files; fewer in old ones).
    line : int
        Line of the file (1-based).
    """

    start: tuple[int, int]
    goal: tuple[int, int]
    optimal: float
    bucket: int
    map_name: str
    map_size: tuple[int, int]
    decimals: int
    line: int

    @property
    def tolerance(self) -> float:
        """Absolute tolerance fitting the printed precision: 1e-6 relative for 8 decimals; else 5e-3 absolute
        (or 5e-6 relative on long paths: the 2011 files were computed in low precision, with errors of up to
        4.7e-6 relative)."""
        return 1e-6 * max(1.0, self.optimal) if self.decimals >= 8 else max(5e-3, 5e-6 * self.optimal)


def read_scen(path: str | Path) -> list[Problem]:
    """Read a MovingAI ``.scen`` file into a list of :class:`Problem`.

    The map named on each line is not opened (``map_name`` keeps it as written); read it with
    :meth:`biasedmin.GridMap.from_movingai`.

    Examples
    --------
    A problem on the map shipped with the package (:func:`biasedmin.datasets.sample_map_path`, 48 x 40
    cells), written to a temporary scenario file:

    >>> import biasedmin as bm, os, tempfile
    >>> grid = bm.GridMap.from_movingai(bm.datasets.sample_map_path("arena"))
    >>> f = os.path.join(tempfile.mkdtemp(), "arena.map.scen")
    >>> _ = open(f, "w").write("version 1\\n0\\tarena.map\\t48\\t40\\t2\\t3\\t40\\t30\\t52.69848481\\n")
    >>> p = bm.io.read_scen(f)[0]
    >>> p.start, p.goal, p.optimal, p.map_name
    ((3, 2), (30, 40), 52.69848481, 'arena.map')
    >>> bool(abs(bm.solve(grid, p.goal).distance(p.start) - p.optimal) <= p.tolerance)
    True
    """
    p = check_file(path, "scenario")
    data = p.read_bytes()
    if b"\x00" in data:
        raise MapFormatError("binary data, not a scenario file (NUL byte found)", p)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise MapFormatError(f"not a text scenario file: byte {exc.start} is not UTF-8", p) from None
    lines = text.splitlines()
    problems: list[Problem] = []
    start_line = 0
    if lines and lines[0].split()[:1] == ["version"]:
        parts = lines[0].split()
        if len(parts) != 2 or parts[1] not in ("1", "1.0"):
            raise MapFormatError(f"unsupported scenario header {lines[0]!r} (expected 'version 1')", p, 1)
        start_line = 1
    for no, raw in enumerate(lines[start_line:], start_line + 1):
        f = raw.split()
        if not f:
            continue
        if len(f) != 9:
            raise MapFormatError(f"expected 9 fields (bucket map width height sx sy gx gy length), got {len(f)}",
                                 p, no)
        try:
            bucket, w, h, sx, sy, gx, gy = (int(f[i]) for i in (0, 2, 3, 4, 5, 6, 7))
            opt = float(f[8])
        except ValueError:
            raise MapFormatError(f"non-numeric field in {raw.strip()!r}", p, no) from None
        if not math.isfinite(opt) or opt < 0:
            raise MapFormatError(f"optimal length must be a finite number >= 0, got {f[8]!r}", p, no)
        for name, x, y in (("start", sx, sy), ("goal", gx, gy)):
            if not (0 <= x < w and 0 <= y < h):
                raise MapFormatError(f"{name} (x={x}, y={y}) outside the declared {w} x {h} map", p, no)
        dec = len(f[8].split(".", 1)[1]) if "." in f[8] else 0
        problems.append(Problem((sy, sx), (gy, gx), opt, bucket, f[1], (w, h), dec, no))
    if not problems:
        raise MapFormatError("no problems in scenario file", p)
    return problems
