"""
A ROS occupancy map
===================

:meth:`biasedmin.GridMap.from_ros` reads a ``map_server`` YAML file and its image with Nav2's rules (trinary
thresholds, ``negate``, unknown cells blocked by default) and keeps the resolution and origin, so distances
are in metres and :meth:`~biasedmin.GridMap.cell_to_world` gives map coordinates.

The map is TurtleBot3's navigation map from ``../shared/data/rosmaps`` when that folder is next to the
repository; otherwise a small map in the same format is written on the spot and read back.
"""

# %%
import tempfile
from pathlib import Path

import numpy as np
from PIL import Image

import biasedmin as bm
from biasedmin.viz import maps

out = Path(tempfile.mkdtemp())
# ../shared/data beside a source checkout (src/biasedmin/__init__.py -> three folders up), as the tests find it
shared = Path(bm.__file__).resolve().parents[3] / "shared" / "data"
yaml_path = shared / "rosmaps" / "turtlebot3_navigation2" / "map.yaml"
if not yaml_path.exists():
    # no shared data: a floor plan written as map_server files (254 = free, 0 = occupied), 5 cm per pixel
    plan = bm.datasets.floor_plan(80, 100, seed=1)
    Image.fromarray(np.where(plan.free, 254, 0).astype(np.uint8)).save(out / "map.pgm")
    yaml_path = out / "map.yaml"
    yaml_path.write_text("image: map.pgm\nresolution: 0.05\norigin: [-2.0, -2.0, 0.0]\nnegate: 0\n"
                         "occupied_thresh: 0.65\nfree_thresh: 0.196\n")
print("map:", yaml_path.relative_to(yaml_path.parents[1]))

grid = bm.GridMap.from_ros(yaml_path)
print(f"{grid.shape[0]} x {grid.shape[1]} cells of {grid.resolution} m, origin {grid.origin}, "
      f"{grid.n_free:,} free")

# %%
# Crop to the known area
# ----------------------
# Most of a SLAM map is unknown. A GridMap over the bounding box of the free cells (plus a margin) keeps
# the resolution; its origin moves to the box's lower-left corner, so world coordinates stay the same.
rows, cols = np.nonzero(grid.free)
r0, r1 = max(rows.min() - 3, 0), min(rows.max() + 4, grid.shape[0])
c0, c1 = max(cols.min() - 3, 0), min(cols.max() + 4, grid.shape[1])
x0, y0 = grid.cell_to_world((r1 - 1, c0)) - grid.resolution / 2
crop = bm.GridMap(grid.free[r0:r1, c0:c1], resolution=grid.resolution, origin=(float(x0), float(y0)))
assert np.allclose(crop.cell_to_world((0, 0)), grid.cell_to_world((r0, c0)))

# %%
# From the free cell nearest the map origin to the farthest one
# -------------------------------------------------------------
free_cells = crop.cells
home = tuple(int(v) for v in free_cells[np.argmin(np.linalg.norm(crop.cell_to_world(free_cells), axis=1))])
field = bm.solve(crop, [home])
d = np.where(np.isfinite(field.distances), field.distances, -1.0)
far = tuple(int(v) for v in np.unravel_index(np.argmax(d), d.shape))
path = field.path(far)
print(f"home {home} at {crop.cell_to_world(home).round(2)} m; farthest reachable cell {far} at "
      f"{crop.cell_to_world(far).round(2)} m: {field.distance(far):.2f} m along {len(path)} cells")
maps.path_figure(crop, field, path, [home], out / "ros_path.png")
