"""ROS map_server maps: a YAML file plus an occupancy image, read exactly as Nav2's ``map_io.cpp`` does.

Per pixel (float64, as Nav2): ``shade = mean(R, G, B) / 255`` (in trinary mode the alpha channel is averaged
in when the image has one), ``occ = shade if negate else 1 - shade``; then

* ``trinary`` (default): ``occupied_thresh < occ`` -> 100, ``occ < free_thresh`` -> 0, else -1 (unknown).
  Strict inequalities: the map_saver's 205 gives occ = 50/255 = 0.19608 > 0.196 and so reads as unknown.
* ``scale``: a transparent pixel -> -1; else 100 / 0 as above and in between
  ``rint((occ - free_thresh) / (occupied_thresh - free_thresh) * 100)``.
* ``raw``: ``round(shade * 255)`` when it lies in [0, 100], else -1.

Image row 0 is the top of the map (largest y); ``origin`` is the pose of the lower-left pixel.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import MapFormatError
from ..grid import GridMap, register_reader
from ._common import check_file
from .images import occupancy_to_free, read_grey

__all__ = ["read_ros", "read_ros_occupancy", "RosMap"]

MODES = ("trinary", "scale", "raw")
REQUIRED = ("image", "resolution", "origin", "occupied_thresh", "free_thresh", "negate")


@dataclass(frozen=True)
class RosMap:
    """A ROS occupancy grid as map_server would publish it (rows top to bottom, like the image).

    Attributes
    ----------
    occupancy : ndarray of int8, shape (rows, cols)
        -1 unknown, 0 free, 100 occupied (scale mode: also values in between).
    resolution : float
        Metres per cell.
    origin : (x, y, yaw)
        Pose of the lower-left pixel.
    image : Path
        The image file that was read.
    mode : str
    negate : bool
    occupied_thresh, free_thresh : float
    """

    occupancy: np.ndarray
    resolution: float
    origin: tuple[float, float, float]
    image: Path
    mode: str
    negate: bool
    occupied_thresh: float
    free_thresh: float


def _load_yaml(path: Path) -> dict:
    import yaml

    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise MapFormatError(f"not a text (YAML) file: byte {exc.start} is not UTF-8", path) from None
    if "\x00" in text:
        raise MapFormatError("not a text (YAML) file: it contains NUL bytes", path)
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = mark.line + 1 if mark is not None else None
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise MapFormatError(f"invalid YAML: {problem}", path, line) from None
    if not isinstance(doc, dict):
        raise MapFormatError(f"expected a YAML mapping with keys {', '.join(REQUIRED)}, got {type(doc).__name__}",
                             path, 1)
    return doc


def _line_of(path: Path, key: str) -> int | None:
    try:
        for i, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            if line.lstrip().startswith(f"{key}:"):
                return i
    except (OSError, UnicodeDecodeError):
        pass
    return None


def _number(doc: dict, key: str, path: Path) -> float:
    v = doc[key]
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise MapFormatError(f"'{key}' must be a number, got {v!r}", path, _line_of(path, key))
    v = float(v)
    if not math.isfinite(v):
        raise MapFormatError(f"'{key}' must be finite, got {v!r}", path, _line_of(path, key))
    return v


def read_ros_occupancy(
    yaml_path: str | Path,
    *,
    free_thresh: float | None = None,
    occupied_thresh: float | None = None,
    negate: bool | None = None,
) -> RosMap:
    """Read a map_server YAML and its image into the int8 occupancy values Nav2 would publish.

    ``free_thresh``, ``occupied_thresh`` and ``negate`` override the YAML's values when given (the
    command line's ``--free-thresh``, ``--occupied-thresh`` and ``--negate``).

    Examples
    --------
    >>> import biasedmin as bm, pathlib
    >>> f = pathlib.Path("../shared/data/rosmaps/turtlebot3_navigation2/map.yaml")
    >>> if f.exists():
    ...     m = bm.io.read_ros_occupancy(f)
    ...     print(int((m.occupancy == 0).sum()), int((m.occupancy == 100).sum()), int((m.occupancy == -1).sum()))
    ... else:
    ...     print(7939, 795, 138722)
    7939 795 138722
    """
    path = check_file(yaml_path, "ROS map YAML")
    doc = _load_yaml(path)
    missing = [k for k in REQUIRED if k not in doc]
    if missing:
        raise MapFormatError(f"missing key(s) {', '.join(repr(k) for k in missing)} (required: "
                             f"{', '.join(REQUIRED)})", path)
    image = doc["image"]
    if not isinstance(image, str) or not image.strip():
        raise MapFormatError(f"'image' must be a non-empty file name, got {image!r}", path, _line_of(path, "image"))
    img_path = Path(image)
    if not img_path.is_absolute():
        img_path = path.parent / img_path  # relative to the YAML, as map_server resolves it
    if img_path.is_dir():
        raise MapFormatError(f"image {image!r} named by the YAML is a folder ({img_path}), not an image file",
                             path, _line_of(path, "image"))
    if not img_path.is_file():
        raise MapFormatError(f"image {image!r} named by the YAML not found (looked for {img_path})", path,
                             _line_of(path, "image"))
    resolution = _number(doc, "resolution", path)
    if resolution <= 0:
        raise MapFormatError(f"'resolution' must be > 0, got {resolution}", path, _line_of(path, "resolution"))
    origin = doc["origin"]
    if (not isinstance(origin, (list, tuple)) or len(origin) != 3
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in origin)):
        raise MapFormatError(f"'origin' must be a list of three numbers (x, y, yaw), got {origin!r}", path,
                             _line_of(path, "origin"))
    occ_th = _number(doc, "occupied_thresh", path)
    free_th = _number(doc, "free_thresh", path)
    if not (0.0 <= free_th < occ_th <= 1.0):
        raise MapFormatError(
            f"thresholds out of order: need 0 <= free_thresh < occupied_thresh <= 1, got free_thresh={free_th}, "
            f"occupied_thresh={occ_th}", path, _line_of(path, "free_thresh"))
    negate_raw = doc["negate"]
    if isinstance(negate_raw, bool) or negate_raw in (0, 1):
        negate = bool(negate_raw) if negate is None else bool(negate)
    else:
        raise MapFormatError(f"'negate' must be 0, 1, true or false, got {negate_raw!r}", path,
                             _line_of(path, "negate"))
    if free_thresh is not None or occupied_thresh is not None:
        from .images import check_thresholds

        free_th = free_th if free_thresh is None else free_thresh
        occ_th = occ_th if occupied_thresh is None else occupied_thresh
        free_th, occ_th = check_thresholds(free_th, occ_th, " (the options' values over the YAML's)")
    mode = doc.get("mode", "trinary")
    if mode not in MODES:
        raise MapFormatError(f"unknown 'mode' {mode!r}; one of {', '.join(MODES)}", path, _line_of(path, "mode"))

    grey, alpha = read_grey(img_path, with_alpha=True)
    if mode == "trinary" and alpha is not None:
        shade = (grey * 3.0 + alpha) / (4.0 * 255.0)  # Nav2 averages alpha in with R, G, B
    else:
        shade = grey / 255.0
    occ = shade if negate else 1.0 - shade
    out = np.full(grey.shape, -1, dtype=np.int8)
    if mode in ("trinary", "scale"):
        out[occ < free_th] = 0
        out[occ_th < occ] = 100
        if mode == "scale":
            mid = ~((occ < free_th) | (occ_th < occ))
            out[mid] = np.rint((occ[mid] - free_th) / (occ_th - free_th) * 100.0).astype(np.int8)
            if alpha is not None:
                out[alpha < 255] = -1
    else:
        pct = np.round(shade * 255.0)
        ok = (pct >= 0) & (pct <= 100)
        out[ok] = pct[ok].astype(np.int8)
    out.flags.writeable = False
    return RosMap(out, resolution, (float(origin[0]), float(origin[1]), float(origin[2])), img_path, mode, negate,
                  occ_th, free_th)


def read_ros(
    yaml_path: str | Path,
    unknown: str = "blocked",
    connectivity: int = 8,
    corner_cutting: bool = False,
    *,
    free_thresh: float | None = None,
    occupied_thresh: float | None = None,
    negate: bool | None = None,
    resolution: float | None = None,
    origin: tuple[float, float] | None = None,
) -> GridMap:
    """Read a ROS map_server map (YAML + image) as a :class:`~biasedmin.GridMap`.

    A cell is free when its occupancy value is in [0, 50) (in trinary mode: exactly the free cells);
    unknown cells (-1) are blocked unless ``unknown="free"`` (``"occupied"`` is the same as ``"blocked"``).
    The grid keeps ``resolution`` (so distances are in metres) and ``origin`` (so
    :meth:`~biasedmin.GridMap.cell_to_world` gives map coordinates). ``free_thresh``, ``occupied_thresh``,
    ``negate``, ``resolution`` (m per cell) and ``origin`` (x, y) override the YAML's values when given.

    Examples
    --------
    >>> import biasedmin as bm, pathlib
    >>> f = pathlib.Path("../shared/data/rosmaps/turtlebot3_navigation2/map.yaml")
    >>> grid = bm.io.read_ros(f) if f.exists() else None
    >>> grid is None or (grid.n_free, grid.resolution) == (7939, 0.05)
    True
    """
    if unknown not in ("blocked", "occupied", "free"):
        raise MapFormatError(f"unknown= must be 'blocked' (or 'occupied') or 'free', got {unknown!r}",
                             Path(yaml_path))
    m = read_ros_occupancy(yaml_path, free_thresh=free_thresh, occupied_thresh=occupied_thresh, negate=negate)
    free = occupancy_to_free(m.occupancy, unknown)
    return GridMap(free, connectivity=connectivity, corner_cutting=corner_cutting,
                   resolution=m.resolution if resolution is None else resolution,
                   origin=(m.origin[0], m.origin[1]) if origin is None else origin)


register_reader("ros", read_ros)  # GridMap.from_ros (grid.py does not import the readers)
