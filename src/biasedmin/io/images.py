"""Occupancy images (PNG, PGM, BMP, JPEG, ...) read with Pillow: light pixels are free."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import MapFormatError
from ..grid import GridMap
from ._common import MAX_CELLS, check_file, memory_needed

__all__ = ["read_image", "read_grey"]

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


def read_image(
    path: str | Path,
    threshold: float | None = None,
    invert: bool = False,
    connectivity: int = 8,
    corner_cutting: bool = False,
    resolution: float = 1.0,
    origin: tuple[float, float] = (0.0, 0.0),
) -> GridMap:
    """Read an occupancy image as a :class:`~biasedmin.GridMap`; light pixels are free by default.

    Colour images are converted to grey as the mean of R, G and B. Transparent pixels (alpha < 128) are
    blocked. Image row 0 is grid row 0 (the top).

    Parameters
    ----------
    path : str or Path
        PNG, PGM, BMP, JPEG or any image Pillow reads.
    threshold : float, optional
        Grey level in [0, 255]: a pixel is free where ``grey > threshold`` (``grey < threshold`` when
        ``invert``). Default 127.5, the middle; for JPEG noise this is robust.
    invert : bool
        Dark pixels are free instead (e.g. a maze drawn in white on black... or walls drawn light).
    connectivity, corner_cutting, resolution, origin
        Passed to :class:`~biasedmin.GridMap`.

    Examples
    --------
    >>> import numpy as np, tempfile, os
    >>> from PIL import Image
    >>> import biasedmin as bm
    >>> img = np.full((3, 5), 255, np.uint8); img[1, 1:4] = 0
    >>> f = os.path.join(tempfile.mkdtemp(), "m.png"); Image.fromarray(img).save(f)
    >>> bm.io.read_image(f).n_free
    12
    """
    grey, alpha = read_grey(path, with_alpha=True)
    if threshold is None:
        threshold = 127.5
    threshold = float(threshold)
    if not (0.0 <= threshold <= 255.0):
        raise MapFormatError(f"threshold must lie in [0, 255], got {threshold}", Path(path))
    free = grey < threshold if invert else grey > threshold
    if alpha is not None:
        free &= alpha >= 128
    return GridMap(free, connectivity=connectivity, corner_cutting=corner_cutting, resolution=resolution,
                   origin=origin)
