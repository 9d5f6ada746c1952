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
    dask: str | None = typer.Option(None, "--dask", metavar="[ADDRESS]",
                                    help="solve on Dask: a scheduler ADDRESS, or 'local' (also: no value) for a "
                                         "LocalCluster"),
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
    if dask is not None:
        field, client = _solve_dask(model, goals, method, dask)
        try:
            _report(model, field, src, goals, image, as_json, extra={"rounds": field.rounds})
        finally:
            client.close()
            if hasattr(client, "_biasedmin_cluster"):
                client._biasedmin_cluster.close()
        return
    field = bm_solve(model, goals, method=method)
    _report(model, field, src, goals, image, as_json)


def _report(model, field, src, goals, image: Path | None, as_json: bool, extra: dict | None = None) -> None:
    """Print (or write) the path and length of a solved field."""
    length = field.distance(src)
    if not math.isfinite(length):
        from .errors import UnreachableError

        raise UnreachableError(f"no goal is reachable from start {src}")
    path = field.path(src)
    result = {"length": length, "path": [list(p) if isinstance(p, tuple) else p for p in path],
              "destination": list(path[-1]) if isinstance(path[-1], tuple) else path[-1]}
    result.update(extra or {})
    if image is not None and hasattr(field, "to_field"):
        field = field.to_field()   # the figure needs the whole distance array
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


@app.command()
def bench(
    quick: bool = typer.Option(False, "--quick", help="fewer and smaller cases (a few minutes)"),
    only: str = typer.Option("", "--only", help="comma list: grids,graphs,ode,memory,scaling,compile"),
    repeat: int = typer.Option(5, "--repeat", help="runs per measurement (the median is reported)"),
) -> None:
    """Run the benchmark suite (biasedmin vs scipy, scikit-image, igraph, networkx) and print the table.

    Needs the repository's ``benchmarks/`` folder (run from the repository root) and the bench extras.
    """
    import importlib
    import os

    sys.path.insert(0, os.getcwd())
    try:
        run = importlib.import_module("benchmarks.run")
    except ImportError as exc:
        raise ParameterError(f"the benchmark suite is not importable from {os.getcwd()} ({exc}); run "
                             f"'biasedmin bench' from the repository root, or 'make bench'") from None
    args = ["--repeat", str(repeat)] + (["--quick"] if quick else []) + (["--only", only] if only else [])
    run.main(args)


def _solve_dask(model, goals, method: str, address: str):
    """``solve --dask``: connect (or start a LocalCluster), print the dashboard link and each round."""
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise ParameterError("--dask needs dask[distributed]: pip install 'biasedmin[dask]'") from None
    from . import solve as bm_solve

    if address == "local":
        cluster = LocalCluster(threads_per_worker=1, processes=True, dashboard_address=":0")
        client = Client(cluster)
        client._biasedmin_cluster = cluster   # closed with the client below
    else:
        try:
            client = Client(address, timeout=10)
        except (OSError, ValueError) as exc:
            raise ParameterError(f"--dask: cannot reach the Dask scheduler at {address!r}: {exc}") from None
    err_console.print(f"dask dashboard: {client.dashboard_link}", highlight=False)

    def progress(info: dict) -> None:
        err_console.print(f"round {info['round']:4d}: {info['active_parts']} parts, {info['boundary_changed']} "
                          f"boundary cells changed, {info['bytes_moved']} bytes moved, {info['seconds']:.3f} s",
                          highlight=False)

    try:
        field = bm_solve(model, goals, method=method, backend="dask", client=client,
                         engine_options={"progress": progress})
    except BaseException:
        client.close()
        if hasattr(client, "_biasedmin_cluster"):
            client._biasedmin_cluster.close()
        raise
    return field, client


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
    events: Path | None = typer.Option(None, "--events", help="YAML/JSON script of scheduled map changes: "
                                       "[{round|at: K, action: block|unblock|fail|recover|add_destination|"
                                       "remove_destination, cells: [[R, C], ...]}, ...]; 'at' is a time (s) in "
                                       "continuous mode, a round with the link options below"),
    max_delay: int = typer.Option(0, "--max-delay", help="discrete rounds; each message is 0..N rounds old"),
    loss: float = typer.Option(0.0, "--loss", help="discrete rounds; each message is lost with probability P "
                               "(the last received value is kept)"),
    max_gap: int = typer.Option(1, "--max-gap", help="discrete rounds; each cell updates at least every B rounds"),
    noise: float = typer.Option(0.0, "--noise", help="discrete rounds; U(-D, D) noise on received values"),
    rounds: int | None = typer.Option(None, "--rounds", help="discrete rounds: stop after N rounds (default: "
                                      "until at rest after the last event)"),
) -> None:
    """Simulate the BMC dynamics on a map from random initial states (the paper's maze experiment).

    With --events the map changes while the network runs (a door opens, an obstacle appears, a goal
    moves) and the field re-converges; with --max-delay/--loss/--max-gap/--noise/--rounds the network runs
    discrete rounds over imperfect links from x(0) = inf, and event times are rounds.
    """
    from ._output import check_output
    from .io import read_map
    from .maze import simulate_maze

    for out in (image, video):  # fail before simulating, never over the input map (or events script)
        if out is not None:
            check_output(out, force=force, inputs=[map_file] + ([events] if events is not None else []))
    if video is not None and video.suffix.lower() not in (".mp4", ".gif"):
        raise ParameterError(f"--video must end in .mp4 or .gif, got {video.name!r}")
    model = read_map(map_file)
    goals = [model.check_cell(parse_cell(g), "goal") for g in goal]
    links = {"max_delay": max_delay, "loss": loss, "max_gap": max_gap, "noise": noise}
    discrete = rounds is not None or (max_delay, loss, max_gap, noise) != (0, 0.0, 1, 0.0)
    if events is not None or discrete:
        _simulate_network(model, goals, map_file, events, links if discrete else None, rounds, eps=eps,
                          t_end=t_end, seed=seed, image=image, video=video, frames=frames, as_json=as_json)
        return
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


def _simulate_network(model, goals, map_file, events, links, rounds, *, eps, t_end, seed, image, video, frames,
                      as_json) -> None:
    """``simulate --events`` / link options: a :class:`~biasedmin.Consensus` driven by an event script."""
    import numpy as np

    from .consensus import Consensus, load_events, run_script
    from .grid import GridMap

    evs = load_events(events) if events is not None else []
    if links is not None:
        net = Consensus(model, goals, seed=seed, **links)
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
        shots.append((c.time if links is None else c.round, c.states))

    every = None
    if video is not None or image is not None:
        every = span / max(frames - 1, 1) if links is None else max(1, int(span // max(frames - 1, 1)))
    recs = run_script(net, evs, until=until, every=every, callback=record)
    field = net.field()
    fin = np.isfinite(field.distances)
    result: dict = {"mode": "discrete" if links is not None else "continuous",
                    "rounds" if links is not None else "time": net.round if links is not None else net.time,
                    "converged": bool(net.converged), "events": recs,
                    "max_error": net.error(), "reachable": int(fin.sum())}
    if links is not None:
        result["links"] = links
    if image is not None or video is not None:
        from .viz import maps

        grid = GridMap(union, connectivity=model.connectivity, corner_cutting=model.corner_cutting,
                       resolution=model.resolution)
        states = np.array([x for _, x in shots])
        vals = states[np.isfinite(states) & union]
        vmax = float(vals.max()) if vals.size else 1.0
        if image is not None:
            pick = np.unique(np.linspace(0, len(shots) - 1, min(6, len(shots))).round().astype(int))
            # the figure labels times in seconds: one discrete round lasts eps
            scale = eps if links is not None else 1.0
            note = f", round = eps = {eps:g} s" if links is not None else ""
            maps.snapshots_figure(grid, np.array([shots[k][0] * scale for k in pick], float), states[pick], image,
                                  vmax=vmax, goals=goals, title=f"BMC on {map_file.name} with scheduled changes{note}")
            result["image"] = str(image)
        if video is not None:
            maps.wave_video(grid, states, video, vmax=vmax)
            result["video"] = str(video)
    if as_json:
        print(json.dumps(result, default=float))
        return
    for r in recs:
        after = "not before the next event" if r["reconverged"] is None else f"{r['reconverged']:.6g}"
        console.print(f"at {r['at']:<8g} {r['action']:<20} re-converged after {after}")
    console.print(f"{result['mode']}: {'rounds' if links is not None else 'time'} "
                  f"{result.get('rounds', result.get('time')):.6g}, at rest: {result['converged']}, "
                  f"max |x - d| = {result['max_error']:.3g}")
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
    rank_tours: int = typer.Option(4, "--rank-tours", help="rank-tour labellings tried on small 4-connected maps "
                                   "(0: off)"),
    overlap_guard: bool = typer.Option(True, "--overlap-guard/--no-overlap-guard",
                                       help="never more overlap than the paper's procedure (smooth policy)"),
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
    plan = bm_cover(grid, parse_cell(start), policy=policy, tool=tool, field=field, speed=speed, omega=omega,
                    rank_tours=rank_tours, overlap_guard=overlap_guard)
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
    console.print(f"compute      {m['compute_time_s']:.3f} s ({m['policy']}, {m['field']}, plan: {m['planner']})")
    for key in ("image", "video"):
        if key in result:
            console.print(f"wrote        {result[key]}")


@app.command("compile")
def compile_kernels(
    only: list[str] = typer.Option([], "--only", help="compile for these parts only (repeatable): solve, "
                                   "simulate, mazes, cover, consensus, or a longer prefix of a part's title "
                                   "('solve: event')"),
) -> None:
    """Compile every kernel ahead (the first run of a command otherwise compiles what it uses: minutes).

    The compiled code is cached on disk (NUMBA_CACHE_DIR, default: __pycache__ beside the sources) and
    reused by every later run and process. Prints each kernel compiled and its time.
    """
    import time

    from ._compile import warm_up

    t0 = time.perf_counter()
    times = warm_up(lambda line: err_console.print(line, highlight=False, markup=False), only or None)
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
        err_console.print(f"[bold red]error:[/] {type(exc).__name__}: {exc}", highlight=False, soft_wrap=True)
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
