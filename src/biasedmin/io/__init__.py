"""Readers and writers for every supported format; each raises MapFormatError with file and line.

Examples
--------
>>> import os, tempfile, biasedmin as bm
>>> f = os.path.join(tempfile.mkdtemp(), "bad.map")
>>> _ = open(f, "w").write("type octile\\nheight 1\\nwidth 2\\nmap\\n.x\\n")
>>> try:
...     bm.io.read_map(f)
... except bm.MapFormatError as err:
...     print(str(err).startswith(f))  # the message names the file (and the line)
True
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ..errors import MapFormatError
from .costmaps import read_ros_costmap, static_layer_values
from .edgelist import read_edgelist
from .images import IMAGE_SUFFIXES, read_image
from .maps import MapRead, MapReadOptions, load_map, map_inputs
from .movingai import read_movingai
from .ros import RosMap, read_ros, read_ros_occupancy
from .scen import Problem, read_scen
from .voxels import read_image_stack, read_npy
from .writers import atomic_write, write_distances, write_path

__all__ = [
    "read_edgelist", "read_image", "read_ros", "read_ros_occupancy", "RosMap", "read_movingai", "read_scen",
    "Problem", "read_map", "write_distances", "write_path", "atomic_write", "MAP_SUFFIXES", "load_map", "map_inputs",
    "MapReadOptions", "MapRead", "read_npy", "read_image_stack", "read_ros_costmap", "static_layer_values",
]

MAP_SUFFIXES = {**{s: "image" for s in IMAGE_SUFFIXES}, ".yaml": "ros", ".yml": "ros", ".map": "movingai"}


def read_map(path: str | Path, **kwargs: Any):
    """Read any supported map file as a :class:`~biasedmin.GridMap`, choosing the reader by suffix.

    ``.png .pgm .bmp .jpg .jpeg ...`` -> :func:`read_image`; ``.yaml .yml`` -> :func:`read_ros`;
    ``.map`` -> :func:`read_movingai`. Keyword arguments go to that reader. A map without any free cell is
    refused with :class:`~biasedmin.MapFormatError`.

    Examples
    --------
    >>> import biasedmin as bm, os, tempfile
    >>> f = os.path.join(tempfile.mkdtemp(), "t.map")
    >>> _ = open(f, "w").write("type octile\\nheight 1\\nwidth 2\\nmap\\n..\\n")
    >>> bm.io.read_map(f).shape
    (1, 2)
    """
    p = Path(path)
    kind = MAP_SUFFIXES.get(p.suffix.lower())
    if kind is None:
        raise MapFormatError(f"unknown map format {p.suffix or '(no suffix)'!r}; supported: "
                             f"{', '.join(sorted(MAP_SUFFIXES))}", p)
    reader = {"image": read_image, "ros": read_ros, "movingai": read_movingai}[kind]
    grid = reader(p, **kwargs)
    if grid.n_free == 0:
        raise MapFormatError("the map has no free cell (nothing to solve on; check the thresholds, negate/invert and "
                             "unknown)", p)
    return grid
