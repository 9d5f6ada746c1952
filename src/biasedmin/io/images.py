"""Occupancy images (PNG, PGM, BMP, JPEG, ...) read with Pillow, classified by ROS map_server's thresholds."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import MapFormatError
from ..grid import GridMap, register_reader
from ._common import MAX_CELLS, check_file, memory_needed

__all__ = ["read_image", "read_grey", "image_occupancy", "occupancy_to_free", "check_thresholds", "FREE_THRESH",
           "OCCUPIED_THRESH", "UNKNOWN_CHOICES"]

IMAGE_SUFFIXES = {".png", ".pgm", ".ppm", ".pbm", ".bmp", ".jpg", ".jpeg", ".tif", ".tiff", ".gif"}


def read_grey(path: str | Path, with_alpha: bool = False) -> tuple[np.ndarray, np.ndarray | None]:
    """Read an image as float64 grey levels in [0, 255] (mean of R, G, B) and its alpha (or None).

    16-bit greyscale images are rescaled to [0, 255]. Raises :class:`MapFormatError` for unreadable files.
    """
    from PIL import Image, UnidentifiedImageError

    p = check_file(path, "image")
    try:
        with Image.open(p) as im:
            w, h = im.size
            if w * h > MAX_CELLS:
                raise MapFormatError(f"image of {w} x {h} pixels exceeds the limit of {MAX_CELLS:,} cells: it would "
                                     f"need about {memory_needed(w * h)} of memory", p)
            if im.format == "PPM" and p.stat().st_size < w * h * (3 if im.mode == "RGB" else 1):
                # a raw PGM/PPM holds one byte per sample: refuse a truncated file before allocating it
                raise MapFormatError(f"truncated image: the header declares {w} x {h} pixels but the file has "
                                     f"only {p.stat().st_size} bytes", p)
            im.load()
            mode = im.mode
            alpha = None
            if mode in ("I;16", "I;16B", "I;16L", "I"):
                arr = np.asarray(im, dtype=np.float64)
                top = 65535.0 if mode.startswith("I;16") or arr.max() > 255 else 255.0
                grey = arr * (255.0 / top)
            elif mode == "F":
                grey = np.asarray(im, dtype=np.float64)
            else:
                has_alpha = mode in ("RGBA", "LA", "PA") or (mode == "P" and "transparency" in im.info)
                rgba = np.asarray(im.convert("RGBA"), dtype=np.float64)
                if mode in ("L", "1", "LA"):
                    grey = rgba[..., 0]
                else:
                    grey = rgba[..., :3].mean(axis=2)  # Nav2 averages the colour channels
                if has_alpha:
                    alpha = rgba[..., 3]
    except MapFormatError:
        raise
    except Image.DecompressionBombError as exc:
        import re

        m = re.search(r"\((\d+) pixels\)", str(exc))
        need = f": it would need about {memory_needed(int(m.group(1)))} of memory" if m else ""
        raise MapFormatError(f"image too large to read safely ({exc}){need}", p) from None
    except (UnidentifiedImageError, OSError, SyntaxError, ValueError) as exc:
        raise MapFormatError(f"not a readable image ({exc})", p) from None
    if grey.ndim != 2 or grey.size == 0:
        raise MapFormatError(f"image has no pixels (shape {grey.shape})", p)
    return grey, (alpha if with_alpha else None)


#: map_server's usual thresholds (the values ``map_saver`` writes into every ROS map YAML).
FREE_THRESH = 0.196
OCCUPIED_THRESH = 0.65
#: How unknown cells (between the thresholds, or transparent) may be treated.
UNKNOWN_CHOICES = ("occupied", "free")


def check_thresholds(free_thresh: float, occupied_thresh: float, where: str = "") -> tuple[float, float]:
    """Refuse thresholds outside [0, 1] or out of order (map_server's rule: 0 <= free < occupied <= 1)."""
    from ..errors import ParameterError

    vals = []
    for name, v in (("free_thresh", free_thresh), ("occupied_thresh", occupied_thresh)):
        try:
            v = float(v)
        except (TypeError, ValueError):
            raise ParameterError(f"{name}{where} must be a number in [0, 1], got {v!r}") from None
        if not (0.0 <= v <= 1.0):
            raise ParameterError(f"{name}{where} must lie in [0, 1], got {v!r}")
        vals.append(v)
    if not vals[0] < vals[1]:
        raise ParameterError(f"thresholds out of order{where}: need free_thresh < occupied_thresh, got "
                             f"free_thresh={vals[0]}, occupied_thresh={vals[1]}")
    return vals[0], vals[1]


def image_occupancy(
    path: str | Path,
    free_thresh: float = FREE_THRESH,
    occupied_thresh: float = OCCUPIED_THRESH,
    negate: bool = False,
    threshold: float | None = None,
) -> np.ndarray:
    """Classify each pixel of an image as map_server does: int8 0 free, 100 occupied, -1 unknown.

    ``p = (255 - grey) / 255`` (``grey / 255`` when ``negate``); occupied where ``p > occupied_thresh``,
    free where ``p < free_thresh``, unknown in between. Transparent pixels (alpha < 128) are unknown.
    With ``threshold`` (a grey level in [0, 255]) there is no unknown band: free where ``grey > threshold``
    (``grey < threshold`` when ``negate``), occupied elsewhere.
    """
    grey, alpha = read_grey(path, with_alpha=True)
    out = np.full(grey.shape, 100, dtype=np.int8)
    if threshold is not None:
        threshold = float(threshold)
        if not (0.0 <= threshold <= 255.0):
            raise MapFormatError(f"threshold must lie in [0, 255], got {threshold}", Path(path))
        out[grey < threshold if negate else grey > threshold] = 0
    else:
        free_thresh, occupied_thresh = check_thresholds(free_thresh, occupied_thresh)
        p = grey / 255.0 if negate else (255.0 - grey) / 255.0
        out[p < free_thresh] = 0
        out[~(p < free_thresh) & ~(p > occupied_thresh)] = -1
    if alpha is not None:
        out[alpha < 128] = -1
    return out


def occupancy_to_free(occupancy: np.ndarray, unknown: str = "occupied") -> np.ndarray:
    """Free mask of an occupancy array (0..49 free, 50..100 occupied, -1 unknown as ``unknown`` says)."""
    if unknown == "blocked":  # read_ros's older spelling
        unknown = "occupied"
    if unknown not in UNKNOWN_CHOICES:
        from ..errors import ParameterError

        raise ParameterError(f"unknown must be 'occupied' or 'free', got {unknown!r}")
    free = (occupancy >= 0) & (occupancy < 50)
    if unknown == "free":
        free |= occupancy == -1
    return free


def read_image(
    path: str | Path,
    threshold: float | None = None,
    invert: bool = False,
    connectivity: int = 8,
    corner_cutting: bool = False,
    resolution: float = 1.0,
    origin: tuple[float, float] = (0.0, 0.0),
    *,
    free_thresh: float = FREE_THRESH,
    occupied_thresh: float = OCCUPIED_THRESH,
    unknown: str = "occupied",
) -> GridMap:
    """Read an occupancy image as a :class:`~biasedmin.GridMap` with ROS map_server's rule.

    Colour images are converted to grey as the mean of R, G and B. A pixel's occupancy is
    ``p = (255 - grey) / 255`` (``grey / 255`` when ``invert``, map_server's ``negate``): occupied where
    ``p > occupied_thresh``, free where ``p < free_thresh`` and unknown in between; transparent pixels
    (alpha < 128) are unknown. Unknown cells are blocked unless ``unknown="free"``. With the defaults
    (0.196, 0.65) grey levels above 205 are free, below 90 occupied; light-grey walls are not free.
    Image row 0 is grid row 0 (the top).

    Parameters
    ----------
    path : str or Path
        PNG, PGM, BMP, JPEG or any image Pillow reads.
    threshold : float, optional
        A single grey level in [0, 255] instead of the two thresholds: free where ``grey > threshold``
        (``grey < threshold`` when ``invert``), no unknown band.
    invert : bool
        Dark pixels are free instead (map_server's ``negate``).
    connectivity, corner_cutting, resolution, origin
        Passed to :class:`~biasedmin.GridMap`.
    free_thresh, occupied_thresh : float
        map_server's thresholds in [0, 1] (default 0.196 and 0.65, as ``map_saver`` writes them).
    unknown : {"occupied", "free"}
        How unknown pixels are treated.

    Examples
    --------
    >>> import numpy as np, tempfile, os
    >>> from PIL import Image
    >>> import biasedmin as bm
    >>> img = np.full((3, 5), 255, np.uint8); img[1, 1:4] = 0; img[0, 0] = 180   # 180: unknown
    >>> f = os.path.join(tempfile.mkdtemp(), "m.png"); Image.fromarray(img).save(f)
    >>> bm.io.read_image(f).n_free, bm.io.read_image(f, unknown="free").n_free
    (11, 12)
    """
    occ = image_occupancy(path, free_thresh, occupied_thresh, invert, threshold)
    return GridMap(occupancy_to_free(occ, unknown), connectivity=connectivity, corner_cutting=corner_cutting,
                   resolution=resolution, origin=origin)


register_reader("image", read_image)  # GridMap.from_image (grid.py does not import the readers)
