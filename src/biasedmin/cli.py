"""The ``biasedmin`` command: a thin layer over the API; errors become one line and an exit code."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import typer
from rich.console import Console

from .errors import BiasedMinError, ParameterError

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                  help="Biased min-consensus: shortest paths, mazes and complete coverage.")
console = Console()
err_console = Console(stderr=True)

GRAPH_SUFFIXES = {".txt", ".csv", ".edges", ".tsv", ".el"}


def parse_cell(text: str) -> tuple[int, int]:
    """'R,C' -> (R, C)."""
    try:
        r, c = (int(v) for v in text.split(","))
    except ValueError:
        raise ParameterError(f"a cell must be written ROW,COL (two integers), got {text!r}") from None
    return r, c


def parse_node(text: str) -> int | tuple[int, int]:
    return parse_cell(text) if "," in text else _int(text)


def _int(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise ParameterError(f"a node must be an integer id (or ROW,COL on a map), got {text!r}") from None


@app.command()
def demo(out: Path = typer.Option(Path("demo_out"), "--out", help="folder for figures and videos")) -> None:
    """Reproduce the paper's figures from built-in data."""
    from . import demo as demo_mod

    files = demo_mod.run(out, console)
    console.rule("written")
    for f in files:
        console.print(f"  {f}")


@app.command()
def solve(
    map_file: Path = typer.Argument(..., metavar="MAP", help="edge list (u v w), image, ROS .yaml or MovingAI .map"),
    start: str = typer.Option(..., "--start", help="start node id, or ROW,COL on a map"),
    goal: list[str] = typer.Option(..., "--goal", help="destination(s); repeat for several"),
    directed: bool = typer.Option(False, "--directed", help="edge list is directed (u -> v)"),
    method: str = typer.Option("auto", "--method"),
    image: Path | None = typer.Option(None, "--image", help="write the path over the map as PNG"),
    as_json: bool = typer.Option(False, "--json", help="print one JSON object"),
) -> None:
    """Shortest path from START to the nearest GOAL."""
    from . import solve as bm_solve

    if map_file.suffix.lower() in GRAPH_SUFFIXES:
        from .io import read_edgelist

        model = read_edgelist(map_file, directed=directed)
        src = _int(start)
        goals = [_int(g) for g in goal]
    else:
        from .io import read_map

        model = read_map(map_file)
        src = parse_cell(start)
        goals = [parse_cell(g) for g in goal]
    field = bm_solve(model, goals, method=method)
    path = field.path(src)
    length = field.distance(src)
    result = {"length": length, "path": [list(p) if isinstance(p, tuple) else p for p in path],
              "destination": list(path[-1]) if isinstance(path[-1], tuple) else path[-1]}
    if image is not None:
        from .viz.maps import path_figure

        path_figure(model, field, path, goals, image)
        result["image"] = str(image)
    if as_json:
        print(json.dumps(result))
    else:
        console.print(f"length      {length:.6g}")
        console.print(f"destination {result['destination']}")
        console.print(f"path        {' '.join(map(str, path)) if len(path) <= 60 else f'{len(path)} nodes'}")


def _read_map(path: Path, connectivity: int | None):
    """Read MAP with ``biasedmin.io.read_map``; a small fallback (images, ROS YAML) until it exists."""
    try:
        from .io import read_map
    except ImportError:
        read_map = None
    grid = read_map(path) if read_map is not None else _fallback_read(path)
    if connectivity is not None and connectivity != grid.connectivity:
        from .grid import GridMap

        grid = GridMap(grid.free, connectivity=connectivity, corner_cutting=grid.corner_cutting,
                       resolution=grid.resolution, origin=grid.origin)
    return grid


def _fallback_read(path: Path):
    from .errors import MapFormatError
    from .grid import GridMap

    if not path.exists():
        raise MapFormatError("file not found", path)
    suffix = path.suffix.lower()
    resolution, origin, free_thresh, negate, image = 1.0, (0.0, 0.0), None, 0, path
    if suffix in (".yaml", ".yml"):
        import yaml

        try:
            meta = yaml.safe_load(path.read_text())
            image = path.parent / meta["image"]
            resolution = float(meta.get("resolution", 1.0))
            origin = tuple(float(v) for v in meta.get("origin", (0.0, 0.0))[:2])
            free_thresh = float(meta.get("free_thresh", 0.196))
            negate = int(meta.get("negate", 0))
        except (yaml.YAMLError, KeyError, TypeError, ValueError) as exc:
            raise MapFormatError(f"not a ROS map YAML: {exc}", path) from None
    elif suffix not in (".png", ".pgm", ".bmp", ".jpg", ".jpeg", ".tif", ".tiff"):
        raise MapFormatError(f"unsupported map format {suffix!r} (image or ROS .yaml)", path)
    import imageio.v3 as iio

    try:
        img = np.asarray(iio.imread(image), dtype=np.float64)
    except Exception as exc:  # imageio raises many types
        raise MapFormatError(f"cannot read image: {exc}", image) from None
    if img.ndim == 3:
        img = img[..., :3].mean(axis=2)
    scale = 65535.0 if img.max() > 255 else 255.0
    if free_thresh is None:
        free = img > scale / 2  # light = free
    else:
        occ = img / scale if negate else (scale - img) / scale
        free = occ < free_thresh
    return GridMap(free, connectivity=4, resolution=resolution, origin=origin)


@app.command()
def cover(
    map_file: Path = typer.Argument(..., metavar="MAP", help="image, ROS .yaml or MovingAI .map"),
    start: str = typer.Option(..., "--start", help="start cell ROW,COL (top-left cell of the tool footprint)"),
    tool: int = typer.Option(1, "--tool", help="footprint size K: a K x K square"),
    policy: str = typer.Option("smooth", "--policy", help="smooth (default) or paper"),
    connectivity: int | None = typer.Option(None, "--connectivity", help="4 or 8 (default: the map's)"),
    field: str = typer.Option("incremental", "--field", help="incremental (default) or global (full BMC each step)"),
    speed: float = typer.Option(0.3, "--speed", help="linear speed [m/s] of the time estimate"),
    omega: float = typer.Option(0.52, "--omega", help="turn rate [rad/s] of the time estimate"),
    image: Path | None = typer.Option(None, "--image", help="write the paper's Fig 6 (map, path) as PNG"),
    video: Path | None = typer.Option(None, "--video", help="write a GIF/MP4 of the robot covering the map"),
    as_json: bool = typer.Option(False, "--json", help="print one JSON object"),
    force: bool = typer.Option(False, "--force", help="replace existing --image/--video files"),
) -> None:
    """Complete coverage path from START with biased min-consensus (uncovered cells are the leaders)."""
    from ._output import check_output
    from .coverage import cover as bm_cover

    for out in (image, video):  # fail before planning, never over the input map
        if out is not None:
            check_output(out, force=force, inputs=[map_file])
    grid = _read_map(map_file, connectivity)
    plan = bm_cover(grid, parse_cell(start), policy=policy, tool=tool, field=field, speed=speed, omega=omega)
    result = {"path": [list(p) for p in plan.path], "metrics": plan.metrics,
              "unreachable": [[int(r), int(c)] for r, c in np.argwhere(plan.unreachable)]}
    if image is not None:
        from .viz.coverage import coverage_figure

        coverage_figure(plan, image, title=f"Complete coverage of {map_file.name}")
        result["image"] = str(image)
    if video is not None:
        from .viz.coverage import coverage_video

        coverage_video(plan, video)
        result["video"] = str(video)
    if as_json:
        print(json.dumps(result))
        return
    m = plan.metrics
    console.print(f"coverage     {100 * m['coverage_ratio']:.2f} % of {m['n_reachable']} reachable cells "
                  f"({m['n_unreachable']} free cells unreachable)")
    console.print(f"moves        {m['moves']} (lower bound {m['moves_lower_bound']}), {m['length_m']:.2f} m")
    console.print(f"overlap      {100 * m['overlap']:.2f} %   revisits {m['revisits']}")
    console.print(f"turns        {m['turns']} ({m['turns_per_cell']:.3f} per cell), "
                  f"rotation {m['rotation_rad']:.1f} rad")
    console.print(f"est. time    {m['time_s']:.1f} s (v = {m['speed']} m/s, omega = {m['omega']} rad/s)")
    console.print(f"compute      {m['compute_time_s']:.3f} s ({m['policy']}, {m['field']})")
    for key in ("image", "video"):
        if key in result:
            console.print(f"wrote        {result[key]}")


def main() -> None:
    """Entry point: run the app, turning biasedmin errors into one line and a distinct exit code.

    Usage errors are handled by click (exit code 2); library errors by their ``exit_code``.
    """
    try:
        app()
    except BiasedMinError as exc:
        err_console.print(f"[bold red]error:[/] {type(exc).__name__}: {exc}", highlight=False, soft_wrap=True)
        sys.exit(exc.exit_code)
    except KeyboardInterrupt:
        err_console.print("interrupted")
        sys.exit(130)


if __name__ == "__main__":
    main()
