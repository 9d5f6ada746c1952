"""The ``biasedmin`` command: a thin layer over the API; errors become one line and an exit code."""

from __future__ import annotations

import json
import sys
from pathlib import Path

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
    dask: str | None = typer.Option(None, "--dask", metavar="[ADDRESS]",
                                    help="solve on Dask: a scheduler ADDRESS, or 'local' (also: no value) for a "
                                         "LocalCluster"),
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
    if dask is not None:
        field, client = _solve_dask(model, goals, method, dask)
    else:
        field = bm_solve(model, goals, method=method)
    path = field.path(src)
    length = field.distance(src)
    result = {"length": length, "path": [list(p) if isinstance(p, tuple) else p for p in path],
              "destination": list(path[-1]) if isinstance(path[-1], tuple) else path[-1]}
    if dask is not None:
        result["rounds"] = field.rounds
        if image is not None:
            field = field.to_field()
        client.close()
        if hasattr(client, "_biasedmin_cluster"):
            client._biasedmin_cluster.close()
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


def main() -> None:
    """Entry point: run the app, turning biasedmin errors into one line and a distinct exit code.

    Usage errors are handled by click (exit code 2); library errors by their ``exit_code``.
    """
    try:
        app(args=_optional_values(sys.argv[1:]))
    except BiasedMinError as exc:
        err_console.print(f"[bold red]error:[/] {type(exc).__name__}: {exc}", highlight=False, soft_wrap=True)
        sys.exit(exc.exit_code)
    except KeyboardInterrupt:
        err_console.print("interrupted")
        sys.exit(130)


if __name__ == "__main__":
    main()
