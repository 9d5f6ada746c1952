"""The ``biasedmin`` command: a thin layer over the API; errors become one line and an exit code."""

from __future__ import annotations

import json
import math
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
def demo(out: Path = typer.Option(Path("demo_out"), "--out", help="folder for figures and videos"),
         force: bool = typer.Option(False, "--force", help="replace figures in a non-empty --out folder")) -> None:
    """Reproduce the paper's figures from built-in data."""
    from . import demo as demo_mod
    from .errors import OutputError

    if out.exists() and not out.is_dir():
        raise OutputError(f"{out}: exists and is not a folder; --out names the folder for the figures")
    if out.is_dir() and any(out.iterdir()) and not force:
        raise OutputError(f"{out}: folder is not empty; pass --force to replace the demo's figures in it")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputError(f"{out}: cannot create the output folder ({exc.strerror or exc})") from None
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
    force: bool = typer.Option(False, "--force", help="replace an existing --image file"),
) -> None:
    """Shortest path from START to the nearest GOAL."""
    from . import solve as bm_solve
    from ._output import check_output

    if image is not None:  # fail before solving, never over the input map
        check_output(image, force=force, inputs=[map_file])

    if map_file.suffix.lower() in GRAPH_SUFFIXES:
        from .io import read_edgelist

        model = read_edgelist(map_file, directed=directed)
        src = _int(start)
        goals = [_int(g) for g in goal]
    else:
        from .io import read_map

        model = read_map(map_file)
        src = model.check_cell(parse_cell(start), "start")
        goals = [model.check_cell(parse_cell(g), "goal") for g in goal]
    field = bm_solve(model, goals, method=method)
    length = field.distance(src)
    if not math.isfinite(length):
        from .errors import UnreachableError

        raise UnreachableError(f"no goal is reachable from start {src}")
    path = field.path(src)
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


def _parse_snapshots(text: str) -> int | list[float]:
    try:
        if "," in text:
            return [float(v) for v in text.split(",")]
        return int(text)
    except ValueError:
        raise ParameterError(f"--snapshots takes a count N or a list of times T1,T2,..., got {text!r}") from None


@app.command()
def simulate(
    map_file: Path = typer.Argument(..., metavar="MAP", help="image, ROS .yaml or MovingAI .map"),
    goal: list[str] = typer.Option(..., "--goal", help="destination ROW,COL; repeat for several"),
    eps: float = typer.Option(1e-4, "--eps", help="time constant eps (s)"),
    t_end: float = typer.Option(0.05, "--t-end", help="end time (s)"),
    snapshots: str = typer.Option("6", "--snapshots", help="number of evenly spaced snapshots, or T1,T2,..."),
    image: Path | None = typer.Option(None, "--image", help="write the snapshots figure (PNG)"),
    video: Path | None = typer.Option(None, "--video", help="write the wave animation (.mp4 or .gif)"),
    frames: int = typer.Option(101, "--frames", help="frames of the video"),
    seed: int = typer.Option(0, "--seed", help="seed of the random initial states"),
    integrator: str = typer.Option("rk4", "--integrator", help="rk4 (dt = eps/2), dp45 or euler"),
    as_json: bool = typer.Option(False, "--json", help="print one JSON object"),
    force: bool = typer.Option(False, "--force", help="replace existing --image/--video files"),
) -> None:
    """Simulate the BMC dynamics on a map from random initial states (the paper's maze experiment)."""
    from ._output import check_output
    from .io import read_map
    from .maze import simulate_maze

    if video is not None and video.suffix.lower() not in (".mp4", ".gif"):
        raise ParameterError(f"--video must end in .mp4 or .gif, got {video.name!r}")
    for out in (image, video):  # fail before simulating, never over the input map
        if out is not None:
            check_output(out, force=force, inputs=[map_file])
    model = read_map(map_file)
    goals = [model.check_cell(parse_cell(g), "goal") for g in goal]
    traj, snap, frame_idx = simulate_maze(model, goals, eps=eps, t_end=t_end, snapshots=_parse_snapshots(snapshots),
                                          frames=frames if video is not None else 0, seed=seed,
                                          integrator=integrator, progress=not as_json and sys.stderr.isatty())
    result: dict = {"times": traj.times[snap].tolist(), "residual": traj.residuals[snap].tolist(),
                    "steps": traj.steps}
    if image is not None or video is not None:
        import numpy as np

        from .viz import maps

        sel = traj.states[snap]
        vmax = float(np.nanmax(np.where(np.isfinite(sel) & model.free, sel, np.nan)))
        if image is not None:
            maps.snapshots_figure(model, traj.times[snap], sel, image, vmax=vmax, goals=goals,
                                  title=f"BMC states on {map_file.name} (eps = {eps:g} s)")
            result["image"] = str(image)
        if video is not None:
            maps.wave_video(model, traj.states[frame_idx], video, vmax=vmax)
            result["video"] = str(video)
    if as_json:
        print(json.dumps(result))
    else:
        for t, r in zip(result["times"], result["residual"], strict=True):
            console.print(f"t = {t:<10.4g} residual max|e_i| = {r:.4g}")
        for key in ("image", "video"):
            if key in result:
                console.print(f"wrote {result[key]}")


def _read_map(path: Path, connectivity: int | None):
    """Read MAP with :func:`biasedmin.io.read_map`, optionally with another connectivity."""
    from .io import read_map

    grid = read_map(path)
    if connectivity is not None and connectivity != grid.connectivity:
        from .grid import GridMap

        grid = GridMap(grid.free, connectivity=connectivity, corner_cutting=grid.corner_cutting,
                       resolution=grid.resolution, origin=grid.origin)
    return grid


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
