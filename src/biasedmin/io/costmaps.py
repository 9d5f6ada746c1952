"""Costmaps saved as maps: a ROS map_server YAML + image (or a plain image) read as a costed GridMap.

A costmap published by Nav2 and saved by ``map_saver`` is an occupancy image like any map; map_server reads
it back per the YAML's ``mode`` (``trinary``, ``scale`` or ``raw``: :func:`biasedmin.io.read_ros_occupancy`)
into occupancy values -1 (unknown) and 0-100. Nav2's static layer turns those into cell values
(``StaticLayer::interpretValue``, ``nav2_costmap_2d/plugins/static_layer.cpp``): -1 is 255 (no information)
when unknown space is tracked, else 0; values at or above ``lethal_threshold`` (100) are 254 (lethal); with
``trinary_costmap`` (Nav2's default for a static map) every other value is 0, without it
``(unsigned char)(value / lethal_threshold * 254)``. NavFn's rule then gives the cell costs
(:meth:`biasedmin.GridMap.from_costmap`). A costmap reader wants the graded values, so ``trinary_costmap``
defaults to False here; save costmaps in ``scale`` or ``raw`` mode (``trinary`` keeps only 0, 100, -1).

A plain image read as a costmap uses map_server's ``scale`` rule: occupancy ``p = 1 - grey / 255``
(``grey / 255`` with ``negate``) below ``free_thresh`` is 0, above ``occupied_thresh`` 100, and in between
``rint((p - free_thresh) / (occupied_thresh - free_thresh) * 100)``; transparent pixels are unknown.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from ..costmap import FREE, LETHAL, NO_INFORMATION
from ..errors import MapFormatError, ParameterError
from ..grid import GridMap
from .images import check_thresholds, read_grey

__all__ = ["static_layer_values", "read_ros_costmap", "image_scale_occupancy"]


def static_layer_values(occupancy: Any, track_unknown_space: bool = True, lethal_threshold: int = 100,
                        trinary_costmap: bool = False) -> np.ndarray:
    """Nav2 cell values (uint8) from occupancy values -1..100, as ``StaticLayer::interpretValue`` does.

    Examples
    --------
    >>> static_layer_values([[-1, 0, 50, 99, 100]]).tolist()
    [[255, 0, 127, 251, 254]]
    >>> static_layer_values([[-1, 50]], track_unknown_space=False, trinary_costmap=True).tolist()
    [[0, 0]]
    """
    if isinstance(lethal_threshold, bool) or not isinstance(lethal_threshold, (int, np.integer)) \
            or not 1 <= lethal_threshold <= 100:
        raise ParameterError(f"lethal_threshold must be an integer in 1..100, got {lethal_threshold!r}")
    occ = np.asarray(occupancy)
    if occ.dtype.kind not in "iu":
        raise MapFormatError(f"occupancy values must be integers -1..100, got dtype {occ.dtype}")
    unknown = occ < 0
    value = np.where(unknown, 0, occ).astype(np.float64)
    out = np.floor(value / lethal_threshold * LETHAL).astype(np.uint8) if not trinary_costmap \
        else np.zeros(occ.shape, np.uint8)
    out[value >= lethal_threshold] = LETHAL
    out[unknown] = NO_INFORMATION if track_unknown_space else FREE
    return out


def image_scale_occupancy(path: str | Path, free_thresh: float, occupied_thresh: float,
                          negate: bool = False) -> np.ndarray:
    """Occupancy values (int8, -1..100) of a plain image by map_server's ``scale`` rule (see the module)."""
    free_thresh, occupied_thresh = check_thresholds(free_thresh, occupied_thresh)
    grey, alpha = read_grey(path, with_alpha=True)
    shade = grey / 255.0
    occ = shade if negate else 1.0 - shade
    out = np.rint(np.clip((occ - free_thresh) / (occupied_thresh - free_thresh), 0.0, 1.0) * 100.0).astype(np.int8)
    out[occ < free_thresh] = 0
    out[occupied_thresh < occ] = 100
    if alpha is not None:
        out[alpha < 255] = -1
    return out


def read_ros_costmap(yaml_path: str | Path, allow_unknown: bool = False, connectivity: int = 8,
                     corner_cutting: bool = False, *, lethal_threshold: int = 100, trinary_costmap: bool = False,
                     resolution: float | None = None) -> GridMap:
    """Read a costmap saved by ROS (map_server YAML + image) as a costed :class:`~biasedmin.GridMap`.

    Occupancy per the YAML's ``mode`` (:func:`~biasedmin.io.read_ros_occupancy`), Nav2 values by the static
    layer (:func:`static_layer_values`, unknown space tracked), cell costs by NavFn
    (:meth:`~biasedmin.GridMap.from_costmap`; ``allow_unknown``: unknown cells cost 253 instead of blocking).

    Examples
    --------
    >>> import numpy as np, os, tempfile, biasedmin as bm
    >>> from PIL import Image
    >>> d = tempfile.mkdtemp()
    >>> Image.fromarray(np.array([[0, 50, 100, 255]], np.uint8)).save(os.path.join(d, "c.png"))
    >>> _ = open(os.path.join(d, "c.yaml"), "w").write(
    ...     "image: c.png\\nmode: raw\\nresolution: 0.05\\norigin: [0.0, 0.0, 0.0]\\nnegate: 0\\n"
    ...     "occupied_thresh: 0.65\\nfree_thresh: 0.25\\n")
    >>> bm.io.read_ros_costmap(os.path.join(d, "c.yaml")).costs.tolist()
    [[50.0, 151.0, inf, inf]]
    """
    from .ros import read_ros_occupancy

    m = read_ros_occupancy(yaml_path)
    values = static_layer_values(m.occupancy, True, lethal_threshold, trinary_costmap)
    return GridMap.from_costmap(values, resolution=m.resolution if resolution is None else resolution,
                                allow_unknown=allow_unknown, connectivity=connectivity,
                                corner_cutting=corner_cutting, origin=(m.origin[0], m.origin[1]))
