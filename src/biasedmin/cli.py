"""The ``biasedmin`` command: a thin layer over the API; errors become one line and an exit code."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
import typer
from rich.console import Console
from rich.markup import escape

from .coverage import FIELDS, POLICIES
from .errors import BiasedMinError, ParameterError
from .simulate import INTEGRATORS
from .solve import METHODS

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                  help="Biased min-consensus: shortest paths, mazes and complete coverage.",
                  rich_markup_mode=None)  # plain help: brackets such as [m/s] are text, not markup
console = Console()
err_console = Console(stderr=True)

GRAPH_SUFFIXES = {".txt", ".csv", ".edges", ".tsv", ".el"}
BENCH_PARTS = ("grids", "graphs", "ode", "memory", "scaling", "compile")

# How a MAP is read (ROS map_server's options), shared by solve, simulate and cover: see biasedmin.io.load_map.
FREE_THRESH = typer.Option(None, "--free-thresh", help="a pixel is free where its occupancy (255 - grey) / 255 is "
                           "below this (0..1); default: the YAML's value, else 0.196")
OCCUPIED_THRESH = typer.Option(None, "--occupied-thresh", help="a pixel is occupied where its occupancy is above "
                               "this (0..1); in between it is unknown; default: the YAML's value, else 0.65")
NEGATE = typer.Option(None, "--negate/--no-negate", help="dark pixels are free (occupancy = grey / 255); default: "
                      "the YAML's value, else no")
RESOLUTION = typer.Option(None, "--resolution", help="metres per cell; default: the YAML's value, else none "
                          "(lengths in cells)")
UNKNOWN = typer.Option(None, "--unknown", metavar="occupied|free", help="unknown cells (between the thresholds, "
                       "or transparent): occupied (default) or free")
ORIGIN = typer.Option(None, "--origin", metavar="X,Y", help="map-frame x,y in metres of the lower-left corner of "
                      "the map; default: the YAML's value")
COSTMAP = typer.Option(False, "--costmap", metavar="", help="read MAP as a costmap (Nav2's static layer and NavFn's "
                       "costs 50-253: darker = costlier; ROS YAML by its mode, images by the scale rule); paths then "
                       "minimise the cost integrated along them")
INFLATE = typer.Option(None, "--inflate", metavar="RADIUS", help="inflate the obstacles by RADIUS (map units, metres "
                       "with a resolution) as Nav2's inflation layer does: paths keep clear of walls")


def parse_cell(text: str) -> tuple[int, int]:
    """'R,C' -> (R, C)."""
    try:
        r, c = (int(v) for v in text.split(","))
    except ValueError:
        raise ParameterError(f"a cell must be written ROW,COL (two integers), got {text!r}") from None
    return r, c


def parse_node(text: str) -> int | tuple[int, int]:
    return parse_cell(text) if "," in text else _int(text)


def _map_options(free_thresh: float | None, occupied_thresh: float | None, negate: bool | None,
                 resolution: float | None, unknown: str | None, origin: str | None, costmap: bool = False,
                 inflate: float | None = None):
    """The MAP reading options as a :class:`biasedmin.io.MapReadOptions` (checked before any work)."""
    from .io import MapReadOptions

    xy = None
    if origin is not None:
        try:
            xy = tuple(float(v) for v in origin.split(","))
        except ValueError:
            xy = ()
        if len(xy) != 2 or not all(math.isfinite(v) for v in xy):
            raise ParameterError(f"--origin must be written X,Y (two finite numbers, metres), got {origin!r}")
    try:
        return MapReadOptions(free_thresh, occupied_thresh, negate, unknown, resolution, xy, costmap or None, inflate)
    except ParameterError as exc:  # name the option, as the user wrote it
        msg = str(exc)
        for name in ("free_thresh", "occupied_thresh", "unknown", "resolution", "inflate"):
            msg = msg.replace(f"{name} must", f"--{name.replace('_', '-')} must")
        raise ParameterError(msg) from None


def _load_map(map_file: Path, opts, as_json: bool, connectivity: int | None = None):
    """Read MAP with the reading options; in text mode say how it was read (before the work starts)."""
    from .io import load_map

    reading = load_map(map_file, opts, connectivity=connectivity)
    if not as_json:
        console.print(f"map         {reading.describe()}", highlight=False, soft_wrap=True)
    return reading


def _json_safe(obj, notes: dict, key: str = ""):
    """``obj`` with numpy values as Python ones and non-finite floats as None (a reason goes to ``notes``)."""
    if isinstance(obj, dict):
        out = {}
        for k, v in obj.items():
            sub: dict = {}
            out[k] = _json_safe(v, sub, str(k))
            out.update({f"{k}_note": n for n in sub.values() if f"{k}_note" not in obj})
        return out
    if isinstance(obj, (list, tuple, np.ndarray)):
        return [_json_safe(v, notes, key) for v in (obj.tolist() if isinstance(obj, np.ndarray) else obj)]
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        what = "NaN" if math.isnan(obj) else ("+inf" if obj > 0 else "-inf")
        notes[key] = f"{what} in the result, written as null: " + _JSON_NOTES.get(key, "not a finite number")
        return None
    return obj


_JSON_NOTES = {
    "max_error": "some states are still +inf or unbounded: cells the wave from the destinations has not reached "
                 "yet, or cells cut off from every destination",
    "residual": "some states are +inf or unbounded (cells not reached yet, or cut off from every destination)",
    "length": "no destination is reachable",
}


def _print_json(result: dict) -> None:
    """Print one strict JSON object: never ``Infinity``/``NaN`` (null with a ``<key>_note`` saying why)."""
    print(json.dumps(_json_safe(result, {}), allow_nan=False))


def _int(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise ParameterError(f"a node must be an integer id (or ROW,COL on a map), got {text!r}") from None


@app.command()
def demo(out: Path = typer.Option(Path("demo_out"), "--out", metavar="DIR", help="folder for figures and videos"),
         force: bool = typer.Option(False, "--force", metavar="", help="replace figures in a non-empty --out folder")
         ) -> None:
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
    free_thresh: float | None = FREE_THRESH,
    occupied_thresh: float | None = OCCUPIED_THRESH,
    negate: bool | None = NEGATE,
    resolution: float | None = RESOLUTION,
    unknown: str | None = UNKNOWN,
    origin: str | None = ORIGIN,
    costmap: bool = COSTMAP,
    inflate: float | None = INFLATE,
    start: str = typer.Option(..., "--start", metavar="NODE|ROW,COL", help="start node id, or ROW,COL on a map"),
    goal: list[str] = typer.Option(..., "--goal", metavar="NODE|ROW,COL",
                                   help="destination; repeat --goal for several (the path goes to the nearest)"),
    directed: bool = typer.Option(False, "--directed", metavar="", help="edge list is directed (u -> v)"),
    method: str = typer.Option("auto", "--method", metavar="|".join(METHODS),
                               help="event (event-triggered BMC, what auto picks), synchronous or asynchronous "
                                    "rounds, continuous (the paper's ODE)"),
    image: Path | None = typer.Option(None, "--image", metavar="FILE",
                                      help="write the path over the map (.png, .jpg, .tif or .webp)"),
    as_json: bool = typer.Option(False, "--json", metavar="", help="print one JSON object"),
    force: bool = typer.Option(False, "--force", metavar="", help="replace an existing --image file"),
    dask: str | None = typer.Option(None, "--dask", metavar="[ADDRESS]",
                                    help="solve on Dask: a scheduler ADDRESS, or 'local' (also: no value) for a "
                                         "LocalCluster"),
) -> None:
    """Shortest path from START to the nearest GOAL."""
    from . import solve as bm_solve
    from ._output import check_output
    from .io import map_inputs

    _check_solve(method)
    opts = _map_options(free_thresh, occupied_thresh, negate, resolution, unknown, origin, costmap, inflate)
    is_graph = map_file.suffix.lower() in GRAPH_SUFFIXES
    if image is not None:  # fail before solving, never over any file the command reads
        check_output(image, force=force, inputs=[map_file] if is_graph else map_inputs(map_file))
    _check_suffixes(image, None)

    reading = None
    if is_graph:
        from .io import read_edgelist

        if opts.given():
            names = [f"--{k.replace('_', '-')}" for k in opts.given()]
            raise ParameterError(f"{', '.join(names)}: {'options' if len(names) > 1 else 'an option'} for reading "
                                 f"maps, but {map_file.name} is an edge list (its weights are the lengths)")
        model = read_edgelist(map_file, directed=directed)
        src = _int(start)
        goals = [_int(g) for g in goal]
        if image is not None:
            from .viz.graphs import check_drawable

            check_drawable(model)
    else:
        reading = _load_map(map_file, opts, as_json)
        model = reading.grid
        src = model.check_cell(parse_cell(start), "start")
        goals = [model.check_cell(parse_cell(g), "goal") for g in goal]
    if dask is not None:
        field, close = _solve_dask(model, goals, method, dask)
        try:
            _report(model, field, src, goals, image, as_json, extra={"rounds": field.rounds}, reading=reading)
        finally:
            close()
        return
    field = bm_solve(model, goals, method=method)
    _report(model, field, src, goals, image, as_json, reading=reading)


def _report(model, field, src, goals, image: Path | None, as_json: bool, extra: dict | None = None,
            reading=None) -> None:
    """Print (or write) the path and length of a solved field (lengths with their unit; world x, y on a map
    with an origin)."""
    length = field.distance(src)
    if not math.isfinite(length):
        from .errors import UnreachableError

        raise UnreachableError(f"no goal is reachable from start {src}")
    path = field.path(src)
    unit = "weight units" if reading is None else reading.summary["unit"]
    if getattr(model, "costs", None) is not None:  # a cost map: the cost integrated along the path
        unit = f"cost x {unit}"
    result = {"length": length, "length_unit": unit, "path": [list(p) if isinstance(p, tuple) else p for p in path],
              "destination": list(path[-1]) if isinstance(path[-1], tuple) else path[-1]}
    if reading is not None:
        result["map"] = reading.summary
        if reading.summary["origin"] is not None:  # map frame (ROS): x right, y up, metres, cell centres
            xy = model.cell_to_world(path)
            result.update(world_frame="map", world_unit="m", path_world=xy.tolist(), destination_world=xy[-1].tolist())
    result.update(extra or {})
    if image is not None:
        field = field.local()   # the figure needs the whole distance array (a distributed field gathers)
    if image is not None and reading is None:
        from .viz.graphs import graph_path_figure

        graph_path_figure(model, field, path, goals, image)
        result["image"] = str(image)
    elif image is not None:
        from .viz.maps import path_figure

        path_figure(model, field, path, goals, image)
        result["image"] = str(image)
    if as_json:
        _print_json(result)
    else:
        console.print(f"length      {length:.6g} {unit}")
        console.print(f"destination {result['destination']}")
        console.print(f"path        {' '.join(map(str, path)) if len(path) <= 60 else f'{len(path)} nodes'}")


@app.command()
def bench(
    quick: bool = typer.Option(False, "--quick", metavar="", help="fewer and smaller cases (a few minutes)"),
    only: str = typer.Option("", "--only", metavar="PART,...",
                             help="comma list of parts: " + ", ".join(BENCH_PARTS) + " (default: all)"),
    repeat: int = typer.Option(5, "--repeat", help="runs per measurement, >= 1 (the median is reported)"),
    out: Path = typer.Option(Path("bench_results"), "--out", metavar="DIR",
                             help="folder for the result files (JSON, markdown, plot)"),
) -> None:
    """Benchmarks against scipy, scikit-image, igraph and networkx.

    Runs the benchmark suite (biasedmin and the peers on the same inputs) and prints the table.

    Needs the repository's benchmarks/ folder (run from the repository root) and the bench extras.
    The results go to --out (./bench_results by default), never over the repository's tracked numbers.
    """
    import importlib
    import os

    _check_bench(repeat, only, out)

    sys.path.insert(0, os.getcwd())
    try:
        run = importlib.import_module("benchmarks.run")
    except ImportError as exc:
        raise ParameterError(f"the benchmark suite is not importable from {os.getcwd()} ({exc}); run "
                             f"'biasedmin bench' from the repository root, or 'make bench'") from None
    args = ["--repeat", str(repeat), "--out", str(out)] + (["--quick"] if quick else []) + \
        (["--only", only] if only else [])
    run.main(args)


def _solve_dask(model, goals, method: str, address: str):
    """``solve --dask``: connect (or start a LocalCluster), print the dashboard link and each round."""
    try:
        from distributed import Client
    except ImportError:
        raise ParameterError("--dask needs dask[distributed]: pip install 'biasedmin[dask]'") from None
    from . import solve as bm_solve

    if method not in ("event", "auto"):   # before any cluster starts (the engine would refuse it later)
        raise ParameterError(f"--dask computes the equilibrium by tile-local event relaxation; --method {method} "
                             "is not available there: use --method event, or drop --dask")
    cluster = None
    if address == "local":
        from .engines.dask.cluster import local_cluster

        cluster = local_cluster()
        client = Client(cluster)
    else:
        from .engines.dask.engine import connect

        client = connect(address)   # a one-line ParameterError within seconds
    err_console.print(f"dask dashboard: {client.dashboard_link}", highlight=False)

    def progress(info: dict) -> None:
        if info["round"] == 1 and info.get("estimate"):
            est = info["estimate"]
            err_console.print(f"dask plan: {est['parts']} parts on {est['workers']} workers, >= {est['rounds']} "
                              f"rounds, about {est['seconds']:.1f} s (one process: {est['one_process_seconds']:.1f} s)",
                              highlight=False)
        err_console.print(f"round {info['round']:4d}: {info['active_parts']}/{info['parts']} parts active, "
                          f"{info['boundary_changed']} boundary cells changed, {info['bytes_moved']} bytes moved, "
                          f"{info['seconds']:.3f} s ({info['overhead_seconds']:.3f} s scheduling)", highlight=False)

    def close() -> None:
        client.close()
        if cluster is not None:   # the one started here
            cluster.close()

    try:
        field = bm_solve(model, goals, method=method, backend="dask",
                         backend_options={"client": client, "progress": progress})
    except BaseException:
        close()
        raise
    return field, close


def _optional_values(argv: list[str]) -> list[str]:
    """Give ``--dask`` its optional value: a bare ``--dask`` means ``--dask local`` (typer has no such option)."""
    out = []
    for k, arg in enumerate(argv):
        out.append(arg)
        if arg == "--dask" and (k + 1 == len(argv) or argv[k + 1].startswith("-")):
            out.append("local")
    return out


def _parse_snapshots(text: str) -> int | list[float]:
    try:
        if "," in text:
            return [float(v) for v in text.split(",")]
        return int(text)
    except ValueError:
        raise ParameterError(f"--snapshots takes a count N or a list of times T1,T2,..., got {text!r}") from None


# ---------------------------------------------------------------- up-front checks (before any work)
_AGG_MAX_PX = 1 << 16  # matplotlib's Agg canvas refuses figures this many pixels (or more) on a side


def _need(ok: bool, message: str, value: object) -> None:
    """Refuse an option value out of its range: one line naming the option and its rule."""
    if not ok:
        raise ParameterError(f"{message}, got {value!r}")


def _real(x: float, low: float, *, strict: bool = False, high: float | None = None) -> bool:
    """``x`` is finite, above ``low`` (or equal unless ``strict``) and below ``high`` when given."""
    return math.isfinite(x) and (x > low if strict else x >= low) and (high is None or x < high)


def _choice(value: str, option: str, choices: tuple[str, ...]) -> None:
    _need(value in choices, f"{option} must be one of {', '.join(choices)}", value)


def _check_suffixes(image: Path | None, video: Path | None) -> None:
    """An output format the writer cannot produce is an OutputError (exit 3) before any work, in every command."""
    from ._output import IMAGE_SUFFIXES, VIDEO_SUFFIXES, check_suffix

    if image is not None:
        check_suffix(image, IMAGE_SUFFIXES, "--image")
    if video is not None:
        check_suffix(video, VIDEO_SUFFIXES, "--video")


def _check_solve(method: str) -> None:
    _choice(method, "--method", METHODS)


def _check_simulate(*, eps: float, t_end: float, snapshots: str, frames: int, seed: int, integrator: str,
                    max_delay: int, loss: float, max_gap: int, noise: float, rounds: int | None,
                    image: Path | None, events: Path | None) -> int | list[float]:
    """Range of every ``simulate`` option; returns the parsed --snapshots (a count or a list of times)."""
    _need(_real(eps, 0, strict=True), "--eps: eps must be a finite number > 0", eps)
    _need(_real(t_end, 0, strict=True), "--t-end: t_end must be a finite number > 0", t_end)
    snaps = _parse_snapshots(snapshots)
    if isinstance(snaps, int):
        _need(snaps >= 1, "--snapshots must be a count >= 1 (or times T1,T2,...)", snapshots)
    else:
        _need(all(_real(t, 0) and t <= t_end for t in snaps),
              f"--snapshots times must lie in [0, --t-end = {t_end:g}]", snapshots)
    _need(frames >= 2, "--frames must be an integer >= 2 (frames of the video)", frames)
    _need(seed >= 0, "--seed must be an integer >= 0", seed)
    discrete = rounds is not None or (max_delay, loss, max_gap, noise) != (0, 0.0, 1, 0.0)
    network = events is not None or discrete
    # refused, not ignored: discrete rounds have no integrator, --events runs Consensus' dp45
    _need(integrator is None or not discrete, "--integrator: discrete rounds (--rounds, --max-delay, --loss, "
          "--max-gap, --noise) have no integrator; leave --integrator out", integrator)
    if integrator is not None:
        _choice(integrator, "--integrator", INTEGRATORS)
    _need(integrator in (None, "dp45") or not network, "--integrator: simulate --events integrates continuous "
          "time with dp45 (Consensus); leave --integrator out or give dp45", integrator)
    _need(max_delay >= 0, "--max-delay must be an integer >= 0 (rounds)", max_delay)
    _need(_real(loss, 0, high=1), "--loss: loss must lie in [0, 1) (a probability)", loss)
    _need(max_gap >= 1, "--max-gap must be an integer >= 1 (rounds)", max_gap)
    _need(_real(noise, 0), "--noise must be a finite number >= 0", noise)
    _need(rounds is None or rounds >= 1, "--rounds must be an integer >= 1", rounds)
    if image is not None and not network:  # the figure has a panel per snapshot
        n_snap = snaps if isinstance(snaps, int) else len(snaps)
        rows_px = (4 * -(-n_snap // 3) + 0.6) * 110  # viz.maps.snapshots_figure: 3 panels a row, 4 in, 110 dpi
        _need(rows_px < _AGG_MAX_PX, f"--snapshots with --image: at most {3 * int((_AGG_MAX_PX / 110 - 0.6) / 4)} "
              f"panels fit in one figure (matplotlib's limit is {_AGG_MAX_PX} pixels a side)", n_snap)
    return snaps


def _check_simulate_memory(model, snaps: int | list[float], frames: int, image: Path | None, video: Path | None,
                           network: bool) -> None:
    """Refuse, before simulating, sizes whose stored states, figure or video cannot fit in memory."""
    from ._memory import require, video_bytes

    n = model.n_states
    n_snap = snaps if isinstance(snaps, int) else len(snaps)
    f = frames if video is not None or (network and image is not None) else 0
    kept = f + 2 if network else n_snap + f  # states held: engine's list + stacked copy (+ the frames picked)
    need = 16.0 * n * kept + (8.0 * n * f if video is not None else 0.0)
    what = f"{kept:,} stored states of {n:,} cells (--frames {frames}" + ("" if network else f", --snapshots {n_snap}")
    what += ")"
    if video is not None:
        h, w = (-(-s * 2 // 16) * 16 for s in model.shape)  # viz.maps.wave_video: 2 pixels a cell, 16-pixel blocks
        need += video_bytes(f, h, w, video.suffix)
        what += f" and a {f:,}-frame {video.suffix.lower()} of {w} x {h} pixels (--frames {frames})"
    require(need, what, ParameterError)


def _check_cover(*, tool: int, policy: str, connectivity: int | None, field: str, speed: float, turn_rate: float,
                 rank_tours: int, overlap_guard: bool | None) -> None:
    if overlap_guard is not None:  # the flag of the old objective: refused, never ignored
        raise ParameterError("--overlap-guard/--no-overlap-guard no longer exist: cover minimises the estimated "
                             "time T (length / --speed + rotation / --turn-rate) and overlap only breaks ties")
    _need(tool >= 1, "--tool: tool must be an integer >= 1 (footprint size in cells)", tool)
    _choice(policy, "--policy", POLICIES)
    _need(connectivity in (None, 4, 8), "--connectivity must be 4 or 8", connectivity)
    _choice(field, "--field", FIELDS)
    _need(_real(speed, 0, strict=True), "--speed: speed must be a finite number > 0 (m/s)", speed)
    _need(_real(turn_rate, 0, strict=True), "--turn-rate (--omega): the turn rate must be a finite number > 0 "
          "(rad/s)", turn_rate)
    _need(rank_tours >= 0, "--rank-tours must be an integer >= 0 (0: off)", rank_tours)


def _check_bench(repeat: int, only: str, out: Path) -> None:
    from .errors import OutputError

    _need(repeat >= 1, "--repeat must be an integer >= 1", repeat)
    parts = [p for p in only.split(",") if p] if only else []
    _need(all(p in BENCH_PARTS for p in parts), f"--only takes a comma list of {', '.join(BENCH_PARTS)}", only)
    if out.exists() and not out.is_dir():
        raise OutputError(f"{out}: exists and is not a folder; --out names the folder for the results")


@app.command()
def simulate(
    map_file: Path = typer.Argument(..., metavar="MAP", help="image, ROS .yaml or MovingAI .map"),
    free_thresh: float | None = FREE_THRESH,
    occupied_thresh: float | None = OCCUPIED_THRESH,
    negate: bool | None = NEGATE,
    resolution: float | None = RESOLUTION,
    unknown: str | None = UNKNOWN,
    origin: str | None = ORIGIN,
    costmap: bool = COSTMAP,
    inflate: float | None = INFLATE,
    goal: list[str] = typer.Option(..., "--goal", metavar="ROW,COL", help="destination cell; repeat for several"),
    eps: float = typer.Option(1e-4, "--eps", help="time constant eps in s (> 0)"),
    t_end: float = typer.Option(0.05, "--t-end", help="end time in s (> 0)"),
    snapshots: str = typer.Option("6", "--snapshots", metavar="N|T1,T2,...",
                                  help="number of evenly spaced snapshots (>= 1), or times in [0, --t-end]"),
    image: Path | None = typer.Option(None, "--image", metavar="FILE",
                                      help="write the snapshots figure (.png, .jpg, .tif or .webp)"),
    video: Path | None = typer.Option(None, "--video", metavar="FILE", help="write the wave animation (.gif or .mp4)"),
    frames: int = typer.Option(101, "--frames", help="frames of the video (>= 2)"),
    seed: int = typer.Option(0, "--seed", help="seed of the random initial states (>= 0)"),
    integrator: str | None = typer.Option(None, "--integrator", metavar="rk4|dp45|euler",
                                          help="continuous time without --events: rk4 (default; fixed steps dt = "
                                               "eps/2), dp45 (adaptive) or euler"),
    as_json: bool = typer.Option(False, "--json", metavar="", help="print one JSON object"),
    force: bool = typer.Option(False, "--force", metavar="", help="replace existing --image/--video files"),
    events: Path | None = typer.Option(None, "--events", metavar="FILE",
                                       help="YAML or JSON list of scheduled map changes, each {at: T, action: A, "
                                            "cells: [[R, C], ...]}; A is one of block, unblock, fail, recover, "
                                            "add_destination, remove_destination; T is a time in s, or a round "
                                            "('round: K' also works) with the link options below"),
    max_delay: int = typer.Option(0, "--max-delay", help="discrete rounds; each message is 0..N rounds old (>= 0)"),
    loss: float = typer.Option(0.0, "--loss", help="discrete rounds; each message is lost with probability P in "
                               "[0, 1) (the last received value is kept)"),
    max_gap: int = typer.Option(1, "--max-gap", help="discrete rounds; each cell updates at least every B rounds "
                                "(>= 1)"),
    noise: float = typer.Option(0.0, "--noise", help="discrete rounds; U(-D, D) noise on received values (D >= 0)"),
    rounds: int | None = typer.Option(None, "--rounds", help="discrete rounds: stop after N >= 1 rounds (default: "
                                      "until at rest after the last event)"),
    strict: bool = typer.Option(False, "--strict", help="exit 5 (ConvergenceError) when the run ends before it "
                                "settled, instead of a warning"),
) -> None:
    """Simulate the BMC wave on a map (the paper's maze experiment).

    From random initial states by default. With --events the map changes while the network runs (a door
    opens, an obstacle appears, a goal moves) and the field re-converges.

    \b
    With the link options --max-delay, --loss, --max-gap, --noise or --rounds
    the network runs discrete rounds over imperfect links from x(0) = inf,
    and event times are rounds.
    """
    from ._output import check_output
    from .io import map_inputs
    from .maze import simulate_maze

    snaps = _check_simulate(eps=eps, t_end=t_end, snapshots=snapshots, frames=frames, seed=seed,
                            integrator=integrator, max_delay=max_delay, loss=loss, max_gap=max_gap, noise=noise,
                            rounds=rounds, image=image, events=events)
    opts = _map_options(free_thresh, occupied_thresh, negate, resolution, unknown, origin, costmap, inflate)
    inputs = map_inputs(map_file) + ([events] if events is not None else [])
    for out in (image, video):  # fail before simulating, never over any file the command reads
        if out is not None:
            check_output(out, force=force, inputs=inputs)
    _check_suffixes(image, video)
    reading = _load_map(map_file, opts, as_json)
    model = reading.grid
    goals = [model.check_cell(parse_cell(g), "goal") for g in goal]
    links = {"max_delay": max_delay, "loss": loss, "max_gap": max_gap, "noise": noise}
    discrete = rounds is not None or (max_delay, loss, max_gap, noise) != (0, 0.0, 1, 0.0)
    _check_simulate_memory(model, snaps, frames, image, video, network=events is not None or discrete)
    if events is not None or discrete:
        _simulate_network(model, goals, map_file, events, links if discrete else None, rounds, eps=eps,
                          t_end=t_end, seed=seed, image=image, video=video, frames=frames, as_json=as_json,
                          strict=strict, map_info=reading.summary)
        return
    import warnings

    from .errors import ConvergenceWarning

    with warnings.catch_warnings():  # reported below as one line (or ConvergenceError under --strict)
        warnings.simplefilter("ignore", ConvergenceWarning)
        traj, snap, frame_idx = simulate_maze(model, goals, eps=eps, t_end=t_end,
                                              snapshots=snaps,
                                              frames=frames if video is not None else 0, seed=seed,
                                              integrator=integrator or "rk4",
                                              progress=not as_json and sys.stderr.isatty())
    residual = traj.final_residual
    if not traj.converged:  # judged against the exact distances: the residual can be w with the answer far off
        _unsettled(f"the simulation ended at t = {traj.times[-1]:.6g} s before it settled: max |x - d| = "
                   f"{traj.max_error:.4g} against the exact distances (residual max|e_i| = {residual:.3g}); settling "
                   f"takes about {traj.info['t_needed']:.3g} s (eps * (D + 3.8 sqrt(D))): raise --t-end or lower "
                   f"--eps", strict)
    result: dict = {"times": traj.times[snap].tolist(), "residuals": traj.residuals[snap].tolist(),
                    "errors": traj.errors[snap].tolist(), "residual": float(residual),
                    "max_error": traj.max_error, "converged": bool(traj.converged), "steps": traj.steps}
    if not traj.converged:
        result["t_needed"] = float(traj.info["t_needed"])
    result.update(length_unit=reading.summary["unit"], map=reading.summary)
    result.update(_trajectory_outputs(model, goals, traj, snap, frame_idx, image, video,
                                      title=f"BMC states on {map_file.name} (eps = {eps:g} s)"))
    if as_json:
        _print_json(result)
    else:
        for t, r, e in zip(result["times"], traj.residuals[snap], traj.errors[snap], strict=True):
            console.print(f"t = {t:<10.4g} max |x - d| = {e:<10.4g} residual max|e_i| = {r:.4g}")
        console.print(f"final max |x - d| {traj.max_error:.4g}, residual {residual:.4g} "
                      f"({'settled' if traj.converged else 'NOT settled'})")
        for key in ("image", "video"):
            if key in result:
                console.print(f"wrote {result[key]}")


def _unsettled(note: str, strict: bool) -> None:
    """A run that ended before it settled: ConvergenceError under --strict, else one warning line."""
    if strict:
        from .errors import ConvergenceError

        raise ConvergenceError(note)
    err_console.print(f"warning: {note}", highlight=False, soft_wrap=True)


def _trajectory_outputs(model, goals, traj, snap, frame_idx, image: Path | None, video: Path | None, *,
                        title: str) -> dict:
    """Write ``simulate``'s snapshots figure and wave video (those asked for); returns their paths by key."""
    if image is None and video is None:
        return {}
    from .viz import maps

    sel = traj.states[snap]
    vmax = float(np.nanmax(np.where(np.isfinite(sel) & model.free, sel, np.nan)))
    written = {}
    if image is not None:
        maps.snapshots_figure(model, traj.times[snap], sel, image, vmax=vmax, goals=goals, title=title)
        written["image"] = str(image)
    if video is not None:
        maps.wave_video(model, traj.states[frame_idx], video, vmax=vmax, times=traj.times[frame_idx], goals=goals,
                        inf_label="no destination (x = inf)")
        written["video"] = str(video)
    return written


def _simulate_network(model, goals, map_file, events, links, rounds, *, eps, t_end, seed, image, video, frames,
                      as_json, strict=False, map_info=None) -> None:
    """``simulate --events`` / link options: a :class:`~biasedmin.Consensus` driven by an event script.

    Cells that an event cuts off from every destination have no equilibrium (their states rise without
    bound): they are counted (``cut_off``), inf in the field, kept out of the figures' colour scale, and
    ``converged`` / ``max_error`` refer to the cells that reach a destination.
    """
    import numpy as np

    from .consensus import Consensus, load_events, run_script
    from .grid import GridMap

    evs = load_events(events) if events is not None else []
    if links is not None:
        from .options import Faults

        net = Consensus(model, goals, seed=seed, faults=Faults(**links))
        until = rounds
        last = max([e["at"] for e in evs], default=0)
        span = rounds if rounds is not None else max(last, 1) + 2 * net.round_bound()["depth"]
    else:
        net = Consensus(model, goals, eps=eps, mode="continuous", x0="random", seed=seed, x0_scale=1.0)
        until = max(t_end, max([e["at"] for e in evs], default=0.0))
        span = until
    shots: list = []
    union = model.free.copy()

    def record(c) -> None:
        nonlocal union
        union |= c.model.free
        shots.append((c.time if links is None else c.round, c.states, c.cut_off, ~c.model.free))

    every = None
    if video is not None or image is not None:
        every = span / max(frames - 1, 1) if links is None else max(1, int(span // max(frames - 1, 1)))
    recs = run_script(net, evs, until=until, every=every, callback=record)
    field = net.field()
    fin = np.isfinite(field.distances)
    cut = net.cut_off
    scope = "cells that reach a destination"  # of at_rest and max_error; converged: also none cut off and rising
    result: dict = {"mode": "discrete" if links is not None else "continuous",
                    "rounds" if links is not None else "time": net.round if links is not None else net.time,
                    "converged": bool(net.converged), "at_rest": bool(net.at_rest), "converged_scope": scope,
                    "events": recs,
                    "max_error": float(net.error()), "residual": float(field.residual),
                    "reachable": int(fin.sum()), "cut_off": int(cut.sum())}
    if links is not None:
        result["links"] = links
    result.update(length_unit=None if map_info is None else map_info["unit"], map=map_info)
    when = f"round {net.round}" if links is not None else f"t = {net.time:.6g} s"
    if not net.at_rest:
        _unsettled(f"the network was not at rest at the end ({when}; {scope}): max |x - d| = {net.error():.3g}; "
                   f"raise {'--rounds' if links is not None else '--t-end'}", strict)
    elif not net.converged:  # the rest is at rest; these have no equilibrium at all
        _unsettled(f"not converged at the end ({when}): {int(cut.sum())} cells are cut off from every destination "
                   f"and their states rise without bound (the {int(fin.sum())} cells that reach one are at rest, "
                   f"max |x - d| = {net.error():.3g})", strict)
    if image is not None or video is not None:
        from .viz import maps

        grid = GridMap(union, connectivity=model.connectivity, corner_cutting=model.corner_cutting,
                       resolution=model.resolution)
        states = np.array([x for _, x, _, _ in shots])
        cuts = np.array([m for _, _, m, _ in shots])
        walls = np.array([w for _, _, _, w in shots]) & union
        vals = states[np.isfinite(states) & union & ~cuts & ~walls]  # rising cells stay out of the colour scale
        vmax = float(vals.max()) if vals.size else 1.0
        times = np.array([t for t, _, _, _ in shots], float)  # rounds in discrete mode, else seconds
        if image is not None:
            pick = np.unique(np.linspace(0, len(shots) - 1, min(6, len(shots))).round().astype(int))
            marks = [(e["at"], e["action"], e.get("cells", e.get("nodes"))) for e in evs
                     if e.get("cells", e.get("nodes")) is not None]
            maps.snapshots_figure(grid, times[pick], states[pick], image, vmax=vmax, goals=goals,
                                  title=_network_title(map_file.name, evs, links, eps), cut_off=cuts[pick],
                                  blocked=walls[pick], clock="round" if links is not None else "s", events=marks)
            result["image"] = str(image)
        if video is not None:
            stamps = times if links is None else [f"round {int(t)} (t = {t * eps:.4g} s)" for t in times]
            maps.wave_video(grid, states, video, vmax=vmax, times=stamps, goals=goals, cut_off=cuts, blocked=walls)
            result["video"] = str(video)
    if as_json:
        _print_json(result)
        return
    for r in recs:
        after = "not before the next event" if r["reconverged"] is None else f"{r['reconverged']:.6g}"
        if r["cut_off"]:  # a disconnection, not a recovery
            console.print(f"at {r['at']:<8g} {r['action']:<20} cut {r['cut_off']} cells off from every destination;"
                          f" the others at rest after {after}")
        else:
            console.print(f"at {r['at']:<8g} {r['action']:<20} re-converged after {after}")
    console.print(f"{result['mode']}: {'rounds' if links is not None else 'time'} "
                  f"{result.get('rounds', result.get('time')):.6g}, at rest: {result['at_rest']}, "
                  f"max |x - d| = {net.error():.3g} ({scope}), converged: {result['converged']}")
    if result["cut_off"]:
        console.print(f"cut off: {result['cut_off']} cells reach no destination (no equilibrium: their states "
                      f"rise without bound; inf in the field)")
    for key in ("image", "video"):
        if key in result:
            console.print(f"wrote {result[key]}")


def _network_title(name: str, evs: list, links: dict | None, eps: float) -> str:
    """The snapshots' title from what the run had: scheduled changes and / or imperfect links."""
    parts = []
    if evs:
        parts.append(f"{len(evs)} scheduled change{'s' if len(evs) > 1 else ''}")
    if links is not None:
        told = {"max_delay": "max delay {} rounds", "loss": "loss p = {}", "max_gap": "max gap {} rounds",
                "noise": "noise {}"}
        default = {"max_delay": 0, "loss": 0.0, "max_gap": 1, "noise": 0.0}
        kinds = [told[k].format(v) for k, v in links.items() if v != default[k]]
        parts.append("links: " + (", ".join(kinds) if kinds else "exact") + f"; round = eps = {eps:g} s")
    how = "discrete rounds" if links is not None else "continuous time"
    return f"BMC on {name}, {how}" + (f" ({'; '.join(parts)})" if parts else "")


@app.command()
def cover(
    map_file: Path = typer.Argument(..., metavar="MAP", help="image, ROS .yaml or MovingAI .map"),
    free_thresh: float | None = FREE_THRESH,
    occupied_thresh: float | None = OCCUPIED_THRESH,
    negate: bool | None = NEGATE,
    resolution: float | None = RESOLUTION,
    unknown: str | None = UNKNOWN,
    origin: str | None = ORIGIN,
    costmap: bool = COSTMAP,
    inflate: float | None = INFLATE,
    start: str = typer.Option(..., "--start", metavar="ROW,COL",
                              help="start cell (top-left cell of the tool footprint)"),
    tool: int = typer.Option(1, "--tool", help="footprint size K >= 1: a K x K square"),
    policy: str = typer.Option("smooth", "--policy", metavar="|".join(POLICIES),
                               help="smooth (fewer turns) or paper (the paper's procedure)"),
    connectivity: int | None = typer.Option(None, "--connectivity", metavar="4|8", help="moves between cells "
                                            "(default: the map's)"),
    field: str = typer.Option("incremental", "--field", metavar="|".join(FIELDS),
                              help="incremental (default) or global (full BMC each step)"),
    speed: float = typer.Option(0.3, "--speed", help="the robot's linear speed in m/s (the time T it minimises; "
                                "cells are --resolution or the map's resolution metres)"),
    turn_rate: float = typer.Option(0.52, "--turn-rate", "--omega", help="the robot's turn rate in rad/s (the "
                                    "time T it minimises)"),
    rank_tours: int = typer.Option(4, "--rank-tours", help="rank-tour labellings tried on small 4-connected maps "
                                   "(0: off)"),
    overlap_guard: bool | None = typer.Option(None, "--overlap-guard/--no-overlap-guard", hidden=True),
    image: Path | None = typer.Option(None, "--image", metavar="FILE",
                                      help="write the paper's Fig 6 (map, path): .png, .jpg, .tif or .webp"),
    video: Path | None = typer.Option(None, "--video", metavar="FILE",
                                      help="write a .gif or .mp4 of the robot covering the map"),
    as_json: bool = typer.Option(False, "--json", metavar="", help="print one JSON object"),
    force: bool = typer.Option(False, "--force", metavar="", help="replace existing --image/--video files"),
) -> None:
    """Complete coverage path from START by biased min-consensus.

    The uncovered cells are the leaders (destinations) of the field the robot descends.
    """
    from ._output import check_output
    from .coverage import cover as bm_cover
    from .io import map_inputs

    _check_cover(tool=tool, policy=policy, connectivity=connectivity, field=field, speed=speed, turn_rate=turn_rate,
                 rank_tours=rank_tours, overlap_guard=overlap_guard)
    opts = _map_options(free_thresh, occupied_thresh, negate, resolution, unknown, origin, costmap, inflate)
    for out in (image, video):  # fail before planning, never over any file the command reads
        if out is not None:
            check_output(out, force=force, inputs=map_inputs(map_file))
    _check_suffixes(image, video)
    reading = _load_map(map_file, opts, as_json, connectivity)
    grid = reading.grid
    if video is not None:  # the frames are held for the encoder: refuse before planning what cannot fit
        from .viz.coverage import check_coverage_video

        try:
            check_coverage_video(grid.shape, suffix=video.suffix.lower())
        except ParameterError as exc:
            raise ParameterError(f"--video {video}: {exc}") from None
    plan = bm_cover(grid, parse_cell(start), policy=policy, tool=tool, field=field, speed=speed, turn_rate=turn_rate,
                    rank_tours=rank_tours)
    result = {"path": [list(p) for p in plan.path], "metrics": plan.metrics,
              "unreachable": [[int(r), int(c)] for r, c in np.argwhere(plan.unreachable)]}
    result.update(length_unit=reading.summary["unit"], map=reading.summary)
    if image is not None:
        from .viz.coverage import coverage_figure

        coverage_figure(plan, image, title=f"Complete coverage of {map_file.name} (plan: {plan.metrics['planner']})")
        result["image"] = str(image)
    if video is not None:
        from .viz.coverage import coverage_video

        coverage_video(plan, video)
        result["video"] = str(video)
    if as_json:
        _print_json(result)
        return
    m = plan.metrics
    console.print(f"coverage     {100 * m['coverage_ratio']:.2f} % of {m['n_reachable']} reachable cells "
                  f"({m['n_unreachable']} free cells unreachable)")
    length = f"{m['length_m']:.2f} {'m' if reading.summary['unit'] == 'm' else 'cells'}"
    console.print(f"moves        {m['moves']} (lower bound {m['moves_lower_bound']}), {length}")
    console.print(f"overlap      {100 * m['overlap']:.2f} %   revisits {m['revisits']}")
    console.print(f"turns        {m['turns']} ({m['turns_per_cell']:.3f} per cell), "
                  f"rotation {m['rotation_rad']:.1f} rad")
    cell = f"{m['resolution']:g} m cells" if reading.summary["unit"] == "m" else "1 m cells (no resolution given)"
    console.print(f"est. time    T = {m['time_s']:.1f} s (speed {m['speed']} m/s, turn rate {m['turn_rate']} rad/s, "
                  f"{cell})")
    console.print(f"compute      {m['compute_time_s']:.3f} s ({m['policy']}, {m['field']}, plan: {m['planner']})")
    if "transit_cost" in m:  # a cost map: the transits follow its field
        console.print(f"transits     cost {m['transit_cost']:.2f} (as planned {m['transit_cost_before']:.2f}): "
                      f"{m['transits_rerouted']} of {m['transit_legs']} legs rerouted on the cost field")
    for key in ("image", "video"):
        if key in result:
            console.print(f"wrote        {result[key]}")


@app.command()
def scen(
    map_file: Path = typer.Argument(..., metavar="MAP", help="MovingAI .map (8-connected, no corner cutting)"),
    scen_file: Path = typer.Argument(..., metavar="SCEN", help="MovingAI .scen: one start/goal problem per line"),
    dask: str | None = typer.Option(None, "--dask", metavar="[N|ADDRESS]",
                                    help="spread the problems over Dask workers: N local worker processes, "
                                         "'local' (also: no value) for one per core, or a scheduler ADDRESS"),
    paths: bool = typer.Option(False, "--paths", metavar="", help="also find each path (listed with --json)"),
    as_json: bool = typer.Option(False, "--json", metavar="", help="print one JSON object"),
) -> None:
    """Solve every problem of a MovingAI scenario (bm.solve_many) and compare with its optimal lengths.

    Exits 1 when a length differs from the scenario's beyond the precision the file is written in.
    """
    import time

    from .errors import MapFormatError
    from .io import read_scen
    from .solve_many import solve_many

    reading = _load_map(map_file, _map_options(None, None, None, None, None, None), as_json, connectivity=8)
    grid = reading.grid
    probs = read_scen(scen_file)
    rows, cols = grid.shape
    for p in probs:  # before any work: a scenario of another map
        if p.map_size != (cols, rows):
            raise MapFormatError(f"the problem declares a {p.map_size[0]} x {p.map_size[1]} map ({p.map_name}); "
                                 f"{map_file.name} is {cols} x {rows}", scen_file, p.line)
    options, close, workers = None, (lambda: None), 1
    if dask is not None:
        try:
            from distributed import Client
        except ImportError:
            raise ParameterError("--dask needs dask[distributed]: pip install 'biasedmin[dask]'") from None
        if dask.isdigit() or dask == "local":
            if dask.isdigit() and int(dask) < 1:
                raise ParameterError(f"--dask N needs N >= 1 workers, got {dask}")
            from .engines.dask.cluster import local_cluster

            cluster = local_cluster(int(dask) if dask.isdigit() else None)
            client = Client(cluster)
        else:
            cluster = None
            try:
                client = Client(dask, timeout=10)
            except (OSError, ValueError) as exc:
                raise ParameterError(f"--dask: cannot reach the Dask scheduler at {dask!r}: {exc}") from None
        err_console.print(f"dask dashboard: {client.dashboard_link}", highlight=False)

        def close() -> None:
            client.close()
            if cluster is not None:
                cluster.close()

        options = {"client": client}
        workers = len(client.scheduler_info(n_workers=-1).get("workers", {}))
    try:
        t0 = time.perf_counter()
        res = solve_many(grid, [p.goal for p in probs], sources=[p.start for p in probs], paths=paths,
                         backend="numba" if dask is None else "dask", backend_options=options)
        seconds = time.perf_counter() - t0
    finally:
        close()
    opt = np.array([p.optimal for p in probs])
    diff = np.abs(res.lengths - opt)
    bad = np.flatnonzero(~(diff <= np.array([p.tolerance for p in probs])))
    result = {"map": str(map_file), "scenario": str(scen_file), "problems": len(probs), "agree": len(probs) - bad.size,
              "max_difference": float(diff.max()), "backend": res.backend, "workers": workers, "seconds": seconds,
              "lengths": res.lengths, "optimal": opt, "lines": [p.line for p in probs]}
    if paths:
        result["paths"] = [[list(c) for c in path] for path in res.paths]
    if as_json:
        _print_json(result)
    else:
        console.print(f"problems    {len(probs)} ({scen_file.name})")
        console.print(f"optimal     {result['agree']} of {len(probs)} agree with the scenario's lengths (largest "
                      f"difference {result['max_difference']:.3g})", soft_wrap=True)
        for k in bad[:5].tolist():
            console.print(f"differs     line {probs[k].line}: {res.lengths[k]:.8g}, scenario {opt[k]:.8g}")
        where = "one process" if dask is None else f"{workers} Dask workers"
        console.print(f"time        {seconds:.3f} s ({where}, {1e3 * seconds / max(len(probs), 1):.3g} ms per problem)")
    if bad.size:
        raise typer.Exit(1)


@app.command()
def serve(
    map_file: Path | None = typer.Argument(None, metavar="MAP", help="map shown first (image, ROS .yaml or "
                                           "MovingAI .map); default: the paper's maze"),
    port: int = typer.Option(8765, "--port", metavar="N", help="port to listen on (0: a free one)"),
    host: str = typer.Option("127.0.0.1", "--host", metavar="ADDR",
                             help="address to listen on; anything but loopback is reachable from other machines"),
    no_browser: bool = typer.Option(False, "--no-browser", metavar="", help="do not open the page in a browser"),
) -> None:
    """Watch BMC in a local web page: maps, paths, the wave, coverage.

    Draw or load a map, click a start and destinations, solve, play the wave and change walls while it runs.

    Prints one line with the page's address and its token (every request needs it); Ctrl-C stops it.
    """
    from .serve import MapChoice
    from .serve import serve as bm_serve

    initial = None
    if map_file is not None:
        reading = _load_map(map_file, None, True)
        initial = MapChoice(reading.grid, map_file.name, unit=reading.summary["unit"],
                            summary={k: v for k, v in reading.summary.items() if k not in ("file", "image")})
    bm_serve(initial, host=host, port=port, open_browser=not no_browser,
             say=lambda line: print(line, flush=True))


@app.command("compile")
def compile_kernels(
    only: list[str] = typer.Option([], "--only", help="compile for these parts only (repeatable): solve, "
                                   "simulate, mazes, cover, consensus, dask, or a longer prefix of a part's title "
                                   "('solve: event')"),
    jobs: int = typer.Option(0, "--jobs", min=0, help="processes compiling side by side (0: one per core, at "
                             "most 4)"),
) -> None:
    """Compile every kernel ahead, once per machine (else each command's first run does: minutes).

    The compiled code is cached on disk (NUMBA_CACHE_DIR, default: __pycache__ beside the sources) and
    reused by every later run and process. Prints each kernel compiled and its time.
    """
    import time

    from ._warmup import warm_up

    t0 = time.perf_counter()
    times = warm_up(lambda line: err_console.print(line, highlight=False, markup=False), only or None, jobs)
    total = time.perf_counter() - t0
    if times:
        err_console.print(f"compiled {len(times)} kernels in {total:.1f} s", highlight=False)
    else:
        err_console.print(f"every kernel was compiled already (checked in {total:.1f} s)", highlight=False)


def _run(argv: list[str]) -> int:
    """The command itself (in the supervised child process): an exit code; errors as one line."""
    import os

    from . import _compile, _progress

    tty = sys.stderr.isatty()
    if tty:
        reporter = _progress.RichReporter(err_console)
    else:  # a plain line every BIASEDMIN_PROGRESS_INTERVAL seconds (5) for work that lasts that long
        try:
            every = float(os.environ.get("BIASEDMIN_PROGRESS_INTERVAL", "5"))
        except ValueError:
            every = 5.0
        reporter = _progress.PlainReporter(sys.stderr, interval=every if every > 0 else 5.0)
    noticed: list[bool] = []

    def started(kernel: str) -> None:
        _progress.compiling(kernel)
        if tty and not noticed and argv[:1] != ["compile"]:  # a terminal only: scripts' stderr as it was
            noticed.append(True)
            reporter.console.print(_compile.NOTICE, highlight=False, markup=False)

    try:
        with _progress.showing(reporter), _compile.compile_events(started, lambda k, s: _progress.compiling(None)):
            app(args=argv)
    except SystemExit as exc:
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    except BiasedMinError as exc:
        err_console.print(f"[bold red]error:[/] {type(exc).__name__}: {escape(str(exc))}", highlight=False,
                          soft_wrap=True)
        return exc.exit_code
    except KeyboardInterrupt:
        err_console.print("interrupted")
        return 130
    return 0


def main() -> None:
    """Entry point: run the app, turning biasedmin errors into one line and a distinct exit code.

    Usage errors are handled by click (exit code 2); library errors by their ``exit_code``. The command runs
    in a child process that the parent kills on Ctrl-C (exit 130, one line, no partial output file; see
    :mod:`biasedmin._interrupt`).
    """
    from ._interrupt import supervise

    argv = _optional_values(sys.argv[1:])
    sys.exit(supervise(lambda: _run(argv)))


if __name__ == "__main__":
    main()
