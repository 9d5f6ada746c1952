"""The maps a page can show: the built-ins, uploaded files (read with the CLI's readers) and blank grids.

The server never opens a path that the page sends: a built-in is generated in code, an upload is the bytes
the page sent, written under a fresh temporary folder with its base name only and read there with
:func:`biasedmin.io.load_map` (the same readers, options and messages as the command line). A ROS YAML may
name only an image uploaded with it.
"""

from __future__ import annotations

import base64
import binascii
import tempfile
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath
from typing import Any

import numpy as np

from .. import datasets
from ..errors import MapFormatError, ParameterError
from ..grid import GridMap
from ..io import MAP_SUFFIXES, load_map, map_inputs

__all__ = ["BUILTINS", "UPLOAD_LIMIT", "MAX_CELLS", "MapChoice", "builtin_map", "read_upload", "blank_map"]

#: Largest upload accepted (all files of one upload together), bytes.
UPLOAD_LIMIT = 16 * 1024 * 1024
#: Largest map the page accepts (cells): a 2048 x 2048 grid.
MAX_CELLS = 2048 * 2048
#: The built-in maps of the page's ``map-select``.
BUILTINS = ("paper_maze", "floor_plan", "maze")


@dataclass
class MapChoice:
    """A map shown by a page: the grid, its name, the unit of lengths and a suggested start and goals."""

    grid: GridMap
    name: str
    unit: str = "cells"
    start: tuple[int, int] | None = None
    goals: list[tuple[int, int]] = field(default_factory=list)
    summary: dict[str, Any] = field(default_factory=dict)


def builtin_map(name: str, size: int | None = None, seed: int = 0) -> MapChoice:
    """A built-in map by name (``paper_maze``, ``floor_plan`` or ``maze``); ``size`` sets the maze's side.

    Examples
    --------
    >>> from biasedmin.serve.maps import builtin_map
    >>> m = builtin_map("paper_maze")
    >>> m.grid.shape, m.start
    ((254, 254), (1, 1))
    """
    if name == "paper_maze":
        grid, start, goals = datasets.paper_maze()
        return MapChoice(grid, name, start=tuple(start), goals=[tuple(g) for g in goals])
    if name == "floor_plan":  # small enough for a coverage run in seconds
        return MapChoice(datasets.floor_plan(48, 64, seed=seed, min_room=12, door=4), name)
    if name == "maze":
        n = 129 if size is None else _side(size, "maze size")
        return MapChoice(datasets.maze(n, n, seed=seed), name, start=(1, 1))
    raise ParameterError(f"unknown built-in map {name!r}; choose one of {', '.join(BUILTINS)}")


def _side(value: Any, what: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or not 4 <= value <= 2048:
        raise ParameterError(f"{what} must be an integer in 4..2048, got {value!r}")
    return value


def blank_map(rows: Any, cols: Any, connectivity: Any = 8) -> MapChoice:
    """A blank (all free) ``rows x cols`` grid to draw walls on.

    Examples
    --------
    >>> from biasedmin.serve.maps import blank_map
    >>> blank_map(10, 20).grid.n_free
    200
    """
    r, c = _side(rows, "rows"), _side(cols, "cols")
    if connectivity not in (4, 8):
        raise ParameterError(f"connectivity must be 4 or 8, got {connectivity!r}")
    return MapChoice(GridMap(np.ones((r, c), bool), connectivity=connectivity), "drawn")


def _safe_name(name: Any) -> str:
    """The base name of an uploaded file (no folders, no dot files), or MapFormatError."""
    if not isinstance(name, str) or not name.strip():
        raise MapFormatError("an uploaded file has no name")
    base = PurePosixPath(name.replace("\\", "/")).name
    if not base or base.startswith(".") or any(ch in base for ch in "\0\n\r"):
        raise MapFormatError(f"uploaded file name {name!r} is not a plain file name")
    return base


def read_upload(files: Any, limit: int = UPLOAD_LIMIT) -> MapChoice:
    """Read an upload: ``files`` is a list of ``{"name": str, "data": base64 str}`` (the page's form).

    The map file is the one YAML among the files, else the one file with a map suffix; a YAML's ``image``
    must be one of the uploaded files. Raises :class:`~biasedmin.MapFormatError` (too large, no or several
    map files, bad base64, an image the YAML names but that was not uploaded) or the reader's own error.

    Examples
    --------
    >>> import base64
    >>> from biasedmin.serve.maps import read_upload
    >>> text = b"type octile\\nheight 1\\nwidth 3\\nmap\\n..@\\n"
    >>> m = read_upload([{"name": "t.map", "data": base64.b64encode(text).decode()}])
    >>> m.grid.shape, m.name
    ((1, 3), 't.map')
    """
    if not isinstance(files, list) or not files or not all(isinstance(f, dict) for f in files):
        raise MapFormatError("an upload is one map file (PNG/PGM image, MovingAI .map) or a ROS .yaml with its image")
    total = sum(len(f.get("data") or "") for f in files) * 3 // 4
    if total > limit:
        raise MapFormatError(f"upload too large: {total / 2**20:.1f} MiB; the limit is {limit / 2**20:.0f} MiB")
    named: dict[str, bytes] = {}
    for f in files:
        base = _safe_name(f.get("name"))
        try:
            named[base] = base64.b64decode(f.get("data") or "", validate=True)
        except (binascii.Error, ValueError, TypeError):
            raise MapFormatError(f"{base}: the upload is not valid base64 data") from None
    yamls = [n for n in named if Path(n).suffix.lower() in (".yaml", ".yml")]
    maps = yamls or [n for n in named if Path(n).suffix.lower() in MAP_SUFFIXES]
    if len(maps) != 1:
        what = "several" if maps else "no"
        raise MapFormatError(f"{what} map files in the upload ({', '.join(named)}); supported: "
                             f"{', '.join(sorted(MAP_SUFFIXES))} (a ROS .yaml with the image it names)")
    with tempfile.TemporaryDirectory(prefix="biasedmin-upload-") as tmp:
        folder = Path(tmp).resolve()
        for base, data in named.items():
            (folder / base).write_bytes(data)
        main = folder / maps[0]
        for used in map_inputs(main)[1:]:  # a YAML's image: only an uploaded file, never a server path
            if used.resolve().parent != folder or used.name not in named:
                shown = str(used.relative_to(folder)) if used.is_relative_to(folder) else str(used)
                raise MapFormatError(f"the YAML names the image {shown!r}, which was not uploaded with it; "
                                     "upload the YAML and its image together", maps[0])
        try:
            reading = load_map(main)
        except MapFormatError as exc:  # name the uploaded file, not the temporary folder
            raise MapFormatError(str(exc).replace(str(folder) + "/", "")) from None
    grid = reading.grid
    if int(np.prod(grid.shape)) > MAX_CELLS:
        raise MapFormatError(f"the map has {grid.shape[0]} x {grid.shape[1]} cells; the page shows at most "
                             f"{MAX_CELLS:,} cells", maps[0])
    summary = {k: v for k, v in reading.summary.items() if k not in ("file", "image")}
    return MapChoice(grid, maps[0], unit=reading.summary["unit"], summary=summary)
