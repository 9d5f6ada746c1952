"""Reading a map file the way the command line does: map_server's options, what was read, which files.

:func:`load_map` reads any map (image, ROS YAML + image, MovingAI ``.map``) with :class:`MapReadOptions`
(free / occupied thresholds, negate, how unknown is treated, resolution, origin) and returns the grid
together with a summary of the read (cell counts, resolution and unit, origin, where each setting came
from) and the files it used. :func:`map_inputs` names those files before anything is read, so that
outputs can be refused over any of them (a ROS YAML's image as much as the YAML).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import MapFormatError, ParameterError
from ..grid import GridMap
from .images import (
    FREE_THRESH,
    IMAGE_SUFFIXES,
    OCCUPIED_THRESH,
    UNKNOWN_CHOICES,
    check_thresholds,
    image_occupancy,
    occupancy_to_free,
)

__all__ = ["MapReadOptions", "MapRead", "load_map", "map_inputs", "map_kind"]

#: Map file suffix -> reader kind (``read_map`` dispatches on the same table).
MAP_KINDS = {**{s: "image" for s in IMAGE_SUFFIXES}, ".yaml": "ros", ".yml": "ros", ".map": "movingai"}
_PIXEL_OPTIONS = ("free_thresh", "occupied_thresh", "negate", "unknown")


@dataclass(frozen=True)
class MapReadOptions:
    """How to read a map: map_server's settings; ``None`` = the file's value (a ROS YAML) or the default.

    Attributes
    ----------
    free_thresh, occupied_thresh : float or None
        Occupancy ``p = (255 - grey) / 255`` (``grey / 255`` with ``negate``) below ``free_thresh`` is free,
        above ``occupied_thresh`` occupied, in between unknown. Defaults 0.196 and 0.65.
    negate : bool or None
        Dark pixels are free. Default False.
    unknown : {"occupied", "free"} or None
        How unknown cells are treated. Default "occupied".
    resolution : float or None
        Metres per cell. Default: the YAML's, else 1 (lengths are then in cells).
    origin : (float, float) or None
        Map-frame (x, y) in metres of the lower-left corner of the lower-left cell. Default: the YAML's.
    costmap : True or None
        Read the map as a costmap (graded costs, :mod:`biasedmin.io.costmaps`): a ROS YAML by its ``mode``,
        an image by map_server's ``scale`` rule; unknown cells block unless ``unknown="free"`` (NavFn's
        ``allow_unknown``: cost 253).
    inflate : float or None
        Inflate the obstacles by this radius in map units (:meth:`~biasedmin.GridMap.inflate`, Nav2's
        inflation layer with its defaults).
    """

    free_thresh: float | None = None
    occupied_thresh: float | None = None
    negate: bool | None = None
    unknown: str | None = None
    resolution: float | None = None
    origin: tuple[float, float] | None = None
    costmap: bool | None = None
    inflate: float | None = None

    def __post_init__(self) -> None:
        for name in ("free_thresh", "occupied_thresh"):
            v = getattr(self, name)
            if v is not None and not (isinstance(v, (int, float)) and 0.0 <= v <= 1.0):
                raise ParameterError(f"{name} must be a number in [0, 1], got {v!r}")
        if self.free_thresh is not None and self.occupied_thresh is not None:
            check_thresholds(self.free_thresh, self.occupied_thresh)
        if self.unknown is not None and self.unknown not in UNKNOWN_CHOICES:
            raise ParameterError(f"unknown must be one of {', '.join(UNKNOWN_CHOICES)}, got {self.unknown!r}")
        r = self.resolution
        if r is not None and not (isinstance(r, (int, float)) and math.isfinite(r) and r > 0):
            raise ParameterError(f"resolution must be a finite number > 0 (metres per cell), got {r!r}")
        v = self.inflate
        if v is not None and (isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0):
            raise ParameterError(f"inflate must be a finite radius > 0 (map units), got {v!r}")
        if self.origin is not None:
            o = self.origin
            if len(o) != 2 or not all(isinstance(v, (int, float)) and math.isfinite(v) for v in o):
                raise ParameterError(f"origin must be two finite numbers (x, y) in metres, got {o!r}")

    def given(self) -> dict[str, Any]:
        """The settings that were given (not None)."""
        return {k: v for k, v in self.__dict__.items() if v is not None}


@dataclass(frozen=True)
class MapRead:
    """The result of :func:`load_map`: the grid, a JSON-ready summary of the read, and the files used."""

    grid: GridMap
    summary: dict[str, Any]
    files: list[Path] = field(default_factory=list)

    def describe(self) -> str:
        """One line saying how the map was read (for the text output)."""
        s = self.summary
        src = s["sources"]
        parts = [f"{s['rows']} x {s['cols']} cells: {s['free']:,} free, {s['occupied']:,} occupied, "
                 f"{s['unknown']:,} unknown (read as {s['unknown_as']})"]
        if s["unit"] == "m":
            parts.append(f"resolution {s['resolution']:g} m per cell ({src['resolution']})")
        else:
            parts.append("resolution not given: lengths in cells (time estimates take 1 m per cell)")
        if s.get("costmap"):
            parts.append("read as a costmap (Nav2 static layer, NavFn costs 50-253)")
        if s.get("inflate") is not None:
            parts.append(f"obstacles inflated by {s['inflate']:g} (Nav2's inflation layer)")
        if s.get("free_thresh") is not None:
            parts.append(f"free below {s['free_thresh']:g} ({src['free_thresh']}), occupied above "
                         f"{s['occupied_thresh']:g} ({src['occupied_thresh']}), negate {s['negate']} "
                         f"({src['negate']})")
        return "; ".join(parts)


def map_kind(path: str | Path) -> str:
    """``"image"``, ``"ros"`` or ``"movingai"`` from the suffix; MapFormatError for anything else."""
    p = Path(path)
    kind = MAP_KINDS.get(p.suffix.lower())
    if kind is None:
        raise MapFormatError(f"unknown map format {p.suffix or '(no suffix)'!r}; supported: "
                             f"{', '.join(sorted(MAP_KINDS))}", p)
    return kind


def map_inputs(path: str | Path) -> list[Path]:
    """Every file a read of ``path`` uses: the file itself and, for a ROS YAML, the image it names.

    Never raises on a malformed file (the read itself reports that); meant for refusing outputs over any
    input before work starts.

    Examples
    --------
    >>> import biasedmin as bm, os, tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> _ = (d / "m.yaml").write_text("image: m.pgm\\nresolution: 0.05\\n")
    >>> [f.name for f in bm.io.map_inputs(d / "m.yaml")]
    ['m.yaml', 'm.pgm']
    """
    p = Path(path)
    out = [p]
    if p.suffix.lower() in (".yaml", ".yml") and p.is_file():
        try:
            import yaml

            doc = yaml.safe_load(p.read_text(encoding="utf-8"))
        except Exception:  # noqa: BLE001 - a malformed YAML is reported by the read, not here
            return out
        image = doc.get("image") if isinstance(doc, dict) else None
        if isinstance(image, str) and image.strip():
            img = Path(image)
            out.append(img if img.is_absolute() else p.parent / img)
    return out


def load_map(path: str | Path, options: MapReadOptions | None = None, connectivity: int | None = None) -> MapRead:
    """Read a map file with ``options`` (see :class:`MapReadOptions`) and say how it was read.

    Returns a :class:`MapRead`; its ``summary`` holds ``free``, ``occupied``, ``unknown`` (cells as classified),
    ``unknown_as``, ``nodes`` (free cells of the grid), ``resolution`` and ``unit`` (``"m"`` when a resolution
    was given by the file or the options, else ``"cells"``), ``origin`` (None when neither gave one), the
    thresholds and ``sources`` (``"option"``, ``"yaml"`` or ``"default"`` for each setting). A MovingAI map
    has no pixels: the threshold, negate and unknown options are refused for it.

    Examples
    --------
    >>> import biasedmin as bm, os, tempfile
    >>> f = os.path.join(tempfile.mkdtemp(), "t.map")
    >>> _ = open(f, "w").write("type octile\\nheight 1\\nwidth 3\\nmap\\n..@\\n")
    >>> r = bm.io.load_map(f, bm.io.MapReadOptions(resolution=0.05))
    >>> r.summary["free"], r.summary["occupied"], r.summary["unit"], r.grid.resolution
    (2, 1, 'm', 0.05)
    """
    o = options or MapReadOptions()
    p = Path(path)
    kind = map_kind(p)
    conn = {} if connectivity is None else {"connectivity": connectivity}
    given = o.given()
    unknown = o.unknown or "occupied"
    src = {k: ("option" if k in given else "default") for k in (*_PIXEL_OPTIONS, "resolution", "origin")}
    info: dict[str, Any] = {"file": str(p), "format": kind}
    if kind != "ros" and o.origin is not None and o.resolution is None:
        raise ParameterError("--origin (map-frame x, y in metres) needs --resolution (metres per cell) on an "
                             f"{'image' if kind == 'image' else 'MovingAI map'}: without it lengths are in cells")
    if kind == "movingai" and o.costmap:
        raise ParameterError("--costmap: a MovingAI .map has no cost levels (its cells are characters); costmaps "
                             "are read from images and ROS maps")
    if kind == "movingai":
        bad = [f"--{k.replace('_', '-')}" for k in _PIXEL_OPTIONS if k in given]
        if bad:
            raise ParameterError(f"{', '.join(bad)}: a MovingAI .map has no grey levels to threshold (its cells are "
                                 f"characters); these options apply to images and ROS maps")
        from .movingai import read_movingai

        g = read_movingai(p, **conn)
        occ = np.where(g.free, 0, 100).astype(np.int8)
        thresholds: tuple[Any, Any, Any] = (None, None, None)
        res, origin = 1.0, None
    elif kind == "image":
        ft = FREE_THRESH if o.free_thresh is None else o.free_thresh
        ot = OCCUPIED_THRESH if o.occupied_thresh is None else o.occupied_thresh
        check_thresholds(ft, ot)
        if o.costmap:
            from .costmaps import image_scale_occupancy

            occ = image_scale_occupancy(p, ft, ot, bool(o.negate))
        else:
            occ = image_occupancy(p, ft, ot, bool(o.negate))
        thresholds = (ft, ot, bool(o.negate))
        res, origin = 1.0, None
    else:
        from .ros import read_ros_occupancy

        m = read_ros_occupancy(p, free_thresh=o.free_thresh, occupied_thresh=o.occupied_thresh, negate=o.negate)
        occ = m.occupancy
        thresholds = (m.free_thresh, m.occupied_thresh, m.negate)
        res, origin = m.resolution, (m.origin[0], m.origin[1])
        src.update({k: "yaml" for k in ("free_thresh", "occupied_thresh", "negate", "resolution", "origin")
                    if k not in given})
        info.update(image=str(m.image), mode=m.mode, origin_yaw=m.origin[2])
    res = o.resolution if o.resolution is not None else res
    origin = o.origin if o.origin is not None else origin
    if o.costmap:
        from .costmaps import static_layer_values

        grid = GridMap.from_costmap(static_layer_values(occ), resolution=res, allow_unknown=unknown == "free",
                                    origin=origin or (0.0, 0.0), **conn)
    else:
        grid = GridMap(occupancy_to_free(occ, unknown), resolution=res, origin=origin or (0.0, 0.0), **conn)
    if o.inflate is not None:
        grid = grid.inflate(o.inflate)
    if grid.n_free == 0:
        raise MapFormatError("the map has no free cell (nothing to solve on; check the thresholds, --negate and "
                             "--unknown)", p)
    n_free, n_unknown = int(((occ >= 0) & (occ < 50)).sum()), int((occ == -1).sum())
    info.update(rows=grid.shape[0], cols=grid.shape[1], free=n_free, occupied=int(occ.size) - n_free - n_unknown,
                unknown=n_unknown, unknown_as=unknown, nodes=grid.n_free, resolution=grid.resolution,
                unit="m" if src["resolution"] != "default" else "cells",
                origin=None if origin is None else [float(origin[0]), float(origin[1])],
                free_thresh=thresholds[0], occupied_thresh=thresholds[1], negate=thresholds[2], sources=src,
                costmap=bool(o.costmap), inflate=o.inflate)
    if kind == "movingai":
        for k in _PIXEL_OPTIONS[:3]:
            src.pop(k)
    files = [p] + ([Path(info["image"])] if "image" in info else [])
    return MapRead(grid, info, files)
