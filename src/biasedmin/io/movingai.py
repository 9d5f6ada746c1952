"""MovingAI benchmark maps (``.map``): ``type octile``, ``height H``, ``width W``, ``map``, then H rows of W.

Passable: ``.`` ``G`` ``S``; blocked: ``@`` ``O`` ``T`` ``W`` (https://movingai.com/benchmarks/formats.html).
Cell (row, col) = (y, x) with (0, 0) top-left. CRLF line ends (the street maps) are accepted.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import MapFormatError
from ..grid import GridMap, register_reader
from ._common import check_file, check_size

__all__ = ["read_movingai", "PASSABLE", "BLOCKED"]

PASSABLE = b".GS"
BLOCKED = b"@OTW"

_LUT = np.full(256, 2, dtype=np.uint8)  # 2 = not a map character
for _ch in PASSABLE:
    _LUT[_ch] = 1
for _ch in BLOCKED:
    _LUT[_ch] = 0


def _header_value(line: bytes, key: str, path: Path, lineno: int) -> int:
    parts = line.split()
    if len(parts) != 2 or parts[0].decode("ascii", "replace").lower() != key:
        raise MapFormatError(f"malformed header: expected '{key} <integer>', got {_show(line)}", path, lineno)
    try:
        return int(parts[1])
    except ValueError:
        raise MapFormatError(f"malformed header: {key} must be an integer, got {_show(parts[1])}", path,
                             lineno) from None


def _show(b: bytes) -> str:
    s = b[:40].decode("ascii", "backslashreplace")
    return repr(s + ("..." if len(b) > 40 else ""))


def read_movingai(path: str | Path, connectivity: int = 8, corner_cutting: bool = False) -> GridMap:
    """Read a MovingAI ``.map`` file as a :class:`~biasedmin.GridMap` (8-connected, no corner cutting).

    Raises :class:`~biasedmin.MapFormatError` naming the file and line (and column) for a malformed header,
    a row of the wrong length, too few or too many rows, an unknown character, an empty or binary file, or a
    declared size too large to allocate.

    Examples
    --------
    >>> import biasedmin as bm, os, tempfile
    >>> f = os.path.join(tempfile.mkdtemp(), "tiny.map")
    >>> _ = open(f, "w").write("type octile\\nheight 2\\nwidth 3\\nmap\\n..@\\n.T.\\n")
    >>> g = bm.io.read_movingai(f)
    >>> g.shape, g.n_free, g.connectivity, g.corner_cutting
    ((2, 3), 4, 8, False)
    """
    p = check_file(path, "MovingAI map")
    data = p.read_bytes()
    if b"\x00" in data[:4096]:
        raise MapFormatError("binary data, not a MovingAI text map (NUL byte found)", p, 1)
    lines = data.replace(b"\r\n", b"\n").replace(b"\r", b"\n").split(b"\n")
    if len(lines) < 4:
        raise MapFormatError("truncated header: need 'type', 'height', 'width' and 'map' lines", p, len(lines))
    first = lines[0].split()
    if len(first) != 2 or first[0] != b"type":
        raise MapFormatError(f"malformed header: expected 'type octile', got {_show(lines[0])}", p, 1)
    if first[1] != b"octile":
        raise MapFormatError(f"unsupported map type {_show(first[1])} (only 'octile')", p, 1)
    dims: dict[str, int] = {}
    for ln in (1, 2):
        key = lines[ln].split()[0].decode("ascii", "replace").lower() if lines[ln].split() else ""
        if key not in ("height", "width") or key in dims:
            raise MapFormatError(f"malformed header: expected 'height H' and 'width W', got {_show(lines[ln])}",
                                 p, ln + 1)
        dims[key] = _header_value(lines[ln], key, p, ln + 1)
    if lines[3].strip() != b"map":
        raise MapFormatError(f"malformed header: expected 'map', got {_show(lines[3])}", p, 4)
    h, w = dims["height"], dims["width"]
    check_size(h, w, p, 2)
    rows = lines[4:]
    while rows and rows[-1].strip() == b"":
        rows.pop()
    if len(rows) != h:
        raise MapFormatError(f"wrong row count: header says height {h}, found {len(rows)} map rows", p,
                             5 + min(len(rows), h))
    lengths = np.fromiter((len(r) for r in rows), dtype=np.int64, count=h)
    bad = np.flatnonzero(lengths != w)
    if bad.size:
        i = int(bad[0])
        raise MapFormatError(f"wrong row length: row {i} has {lengths[i]} characters, width is {w}", p, 5 + i)
    grid = np.frombuffer(b"".join(rows), dtype=np.uint8).reshape(h, w)
    kind = _LUT[grid]
    unknown = np.argwhere(kind == 2)
    if unknown.size:
        r, c = (int(v) for v in unknown[0])
        ch = bytes([grid[r, c]]).decode("ascii", "backslashreplace")
        raise MapFormatError(f"unknown map character {ch!r} at column {c} (row {r}); expected one of "
                             f"'{PASSABLE.decode()}' (passable) or '{BLOCKED.decode()}' (blocked)", p, 5 + r)
    return GridMap(kind == 1, connectivity=connectivity, corner_cutting=corner_cutting)


register_reader("movingai", read_movingai)  # GridMap.from_movingai (grid.py does not import the readers)
