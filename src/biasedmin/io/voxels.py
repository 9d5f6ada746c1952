"""Voxel maps (n-D grids): a NumPy ``.npy`` array, or a stack of occupancy images (one image a layer)."""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import MapFormatError
from ..grid import GridMap, nd_connectivities, register_reader
from ._common import MAX_CELLS, check_file, memory_needed
from .images import FREE_THRESH, IMAGE_SUFFIXES, OCCUPIED_THRESH, image_occupancy, occupancy_to_free

__all__ = ["read_npy", "read_image_stack", "stack_files"]


def read_npy(path: str | Path, occupied: bool = False, connectivity: int | None = None,
             corner_cutting: bool = False, resolution: float = 1.0, origin: Any = None) -> GridMap:
    """Read a ``.npy`` array (2-D or more) as a :class:`~biasedmin.GridMap`: non-zero cells are free (or, with
    ``occupied``, blocked: the array is an occupancy grid).

    Parameters
    ----------
    path : str or Path
        A file written by :func:`numpy.save` (no pickles: object arrays are refused).
    occupied : bool
        The array marks the obstacles (non-zero = blocked) instead of the free cells.
    connectivity : int, optional
        Default: every neighbour (8 in 2-D, 26 in 3-D).
    corner_cutting, resolution, origin
        Passed to :class:`~biasedmin.GridMap` (``origin`` default: zeros).

    Examples
    --------
    >>> import numpy as np, os, tempfile, biasedmin as bm
    >>> f = os.path.join(tempfile.mkdtemp(), "v.npy")
    >>> np.save(f, np.ones((2, 3, 4), bool))
    >>> grid = bm.GridMap.from_npy(f)
    >>> grid.shape, grid.connectivity
    ((2, 3, 4), 26)
    """
    p = check_file(path, "npy")
    try:
        arr = np.load(p, mmap_mode="r", allow_pickle=False)
    except ValueError as exc:  # object arrays (pickles), or a header numpy cannot read
        raise MapFormatError(f"not a plain .npy array: {exc}", p) from None
    except (OSError, EOFError) as exc:
        raise MapFormatError(f"cannot read the .npy file: {exc}", p) from None
    if not isinstance(arr, np.ndarray):
        raise MapFormatError("not a .npy array (an .npz archive? save one array with numpy.save)", p)
    if arr.ndim < 2:
        raise MapFormatError(f"a voxel map needs at least 2 axes, the array has shape {arr.shape}", p)
    if arr.size > MAX_CELLS:
        raise MapFormatError(f"array of {arr.size:,} cells exceeds the limit of {MAX_CELLS:,}: it would need about "
                             f"{memory_needed(arr.size)} of memory", p)
    if not (arr.dtype == bool or np.issubdtype(arr.dtype, np.integer) or np.issubdtype(arr.dtype, np.floating)):
        raise MapFormatError(f"a voxel map must hold booleans or numbers, got dtype {arr.dtype}", p)
    if np.issubdtype(arr.dtype, np.floating) and np.isnan(arr).any():
        bad = tuple(int(i) for i in np.argwhere(np.isnan(arr))[0])
        raise MapFormatError(f"cell {bad} is NaN: a voxel map holds 0 / non-zero", p)
    nonzero = np.asarray(arr) != 0
    return _grid(~nonzero if occupied else nonzero, connectivity, corner_cutting, resolution, origin, p)


def stack_files(source: str | Path | Sequence[str | Path]) -> list[Path]:
    """The images of a stack: a folder's image files in natural order (``2.png`` before ``10.png``), or the
    given list as it is.

    Examples
    --------
    >>> import os, tempfile
    >>> d = tempfile.mkdtemp()
    >>> for name in ("10.png", "2.png", "notes.txt"):
    ...     _ = open(os.path.join(d, name), "w").write("x")
    >>> [p.name for p in stack_files(d)]
    ['2.png', '10.png']
    """
    if isinstance(source, (str, Path)):
        d = Path(source)
        if not d.exists():
            raise MapFormatError("image stack folder not found", d)
        if not d.is_dir():
            raise MapFormatError("an image stack is a folder of images or a list of image files", d)
        files = [f for f in d.iterdir() if f.is_file() and f.suffix.lower() in IMAGE_SUFFIXES]
        if not files:
            raise MapFormatError(f"no image in the folder (suffixes {', '.join(sorted(IMAGE_SUFFIXES))})", d)
        return sorted(files, key=lambda f: [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", f.name)])
    files = [Path(f) for f in source]
    if not files:
        raise MapFormatError("an image stack needs at least one image")
    return files


def read_image_stack(source: str | Path | Sequence[str | Path], connectivity: int | None = None,
                     corner_cutting: bool = False, resolution: float = 1.0, origin: Any = None, *,
                     threshold: float | None = None, invert: bool = False, free_thresh: float = FREE_THRESH,
                     occupied_thresh: float = OCCUPIED_THRESH, unknown: str = "occupied") -> GridMap:
    """Read a stack of occupancy images as a 3-D :class:`~biasedmin.GridMap`: image ``k`` is layer ``k``.

    Each image is classified as :func:`~biasedmin.io.read_image` does (``threshold``, ``invert``,
    ``free_thresh``, ``occupied_thresh``, ``unknown``: light = free); all must have the same size. A cell is
    ``(layer, row, col)``. ``source``: a folder (its images in natural order, :func:`stack_files`) or a list.

    Examples
    --------
    >>> import numpy as np, os, tempfile, biasedmin as bm
    >>> from PIL import Image
    >>> d = tempfile.mkdtemp()
    >>> for k in range(3):
    ...     Image.fromarray(np.full((2, 4), 255 if k != 1 else 0, np.uint8)).save(os.path.join(d, f"{k}.png"))
    >>> grid = bm.GridMap.from_image_stack(d, connectivity=6)
    >>> grid.shape, grid.n_free
    ((3, 2, 4), 16)
    """
    files = stack_files(source)
    layers, first = [], None
    for f in files:
        occ = image_occupancy(f, free_thresh, occupied_thresh, invert, threshold)
        if first is None:
            first = (f, occ.shape)
        elif occ.shape != first[1]:
            raise MapFormatError(f"image of {occ.shape[1]} x {occ.shape[0]} pixels in a stack whose first image "
                                 f"({first[0].name}) has {first[1][1]} x {first[1][0]}", f)
        layers.append(occupancy_to_free(occ, unknown))
    return _grid(np.stack(layers), connectivity, corner_cutting, resolution, origin, None)


def _grid(free: np.ndarray, connectivity: int | None, corner_cutting: bool, resolution: float, origin: Any,
          path: Path | None) -> GridMap:
    conn = nd_connectivities(free.ndim)[-1] if connectivity is None else connectivity
    try:
        return GridMap(free, connectivity=conn, corner_cutting=corner_cutting, resolution=resolution,
                       origin=(0.0,) * free.ndim if origin is None else origin)
    except MapFormatError as exc:
        if path is None:
            raise
        raise MapFormatError(str(exc), path) from None


register_reader("npy", read_npy)  # GridMap.from_npy
register_reader("image_stack", read_image_stack)  # GridMap.from_image_stack
