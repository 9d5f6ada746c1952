"""The catalogue of bad inputs: each entry triggers one kind of error and says which class and message.

Used by ``tests/regressions/test_reliability_catalogue.py`` (every entry raises its class with its fragment; CLI entries
also exit with the class's code and a one-line message) and by ``docs/gen_errors.py`` (the table in
``docs/errors.md``). A trigger takes a fresh temporary folder (for the files it writes) and raises.
CLI triggers call the typer app with ``standalone_mode=False`` so the error itself propagates; the exit code
is checked separately through :func:`biasedmin.cli.main`.
"""

from __future__ import annotations

import struct
import zlib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

try:  # typer >= 0.16 vendors click
    from typer._click.exceptions import UsageError
except ImportError:  # pragma: no cover
    from click.exceptions import UsageError

import biasedmin as bm
from biasedmin.serve import maps as serve_maps


@dataclass(frozen=True)
class Entry:
    id: str
    area: str
    input: str  # what was wrong, in words
    trigger: Callable[[Path], object]
    error: type[BaseException]
    fragment: str  # a piece of the message that must appear
    cli: list[str] | None = None  # argv (after "biasedmin") when the entry is a CLI call; {tmp} is the folder


def _write(tmp: Path, name: str, data: bytes | str) -> Path:
    p = tmp / name
    p.write_bytes(data.encode() if isinstance(data, str) else data)
    return p


def png_header(width: int, height: int, idat: bytes = b"") -> bytes:
    """A PNG whose IHDR declares ``width x height`` 8-bit grey pixels, followed by ``idat`` (maybe nothing)."""
    def chunk(kind: bytes, body: bytes) -> bytes:
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF)
    ihdr = struct.pack(">IIBBBBB", width, height, 8, 0, 0, 0, 0)
    out = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", ihdr)
    if idat:
        out += chunk(b"IDAT", idat)
    return out + chunk(b"IEND", b"")


def noisy_png_data(width: int, height: int) -> bytes:
    """Zlib-compressed, incompressible 8-bit grey scanlines (filter byte 0): cutting it short truncates pixels."""
    rows = np.random.default_rng(0).integers(0, 256, (height, width + 1), dtype=np.uint8)
    rows[:, 0] = 0
    return zlib.compress(rows.tobytes())


GOOD_MAP = "type octile\nheight 3\nwidth 4\nmap\n....\n.@@.\n....\n"
GOOD_YAML = ("image: m.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\n"
             "free_thresh: 0.196\n")


def _npy(tmp: Path, arr: np.ndarray) -> Path:
    np.save(tmp / "v.npy", arr, allow_pickle=True)
    return tmp / "v.npy"


def _good_map(tmp: Path) -> Path:
    return _write(tmp, "m.map", GOOD_MAP)


def _good_pgm(tmp: Path) -> Path:
    return _write(tmp, "m.pgm", b"P5\n4 3\n255\n" + bytes([254] * 12))


def _cli(args: list[str]) -> Callable[[Path], object]:
    def run(tmp: Path) -> object:
        _good_map(tmp)
        _good_pgm(tmp)
        _write(tmp, "m.yaml", GOOD_YAML)
        _write(tmp, "badorigin.yaml", GOOD_YAML.replace("[0.0, 0.0, 0.0]", "[0.0, 0.0]"))
        _write(tmp, "g.txt", "0 1 1\n1 2 1\n3 4 1\n")
        (tmp / "exists.png").write_bytes(b"keep me")
        from biasedmin.cli import app

        return app([a.format(tmp=tmp) for a in args], standalone_mode=False, prog_name="biasedmin")
    return run


def _chain() -> bm.Graph:
    return bm.Graph.from_edges([0, 1, 2], [1, 2, 3], [1.0, 1.0, 1.0])


def _numba_engine():
    from biasedmin.engines import get_engine

    return get_engine("numba")


def _faults(**kw: object) -> object:
    from biasedmin.options import Faults

    return Faults(**kw)


def _dask_engine() -> object:
    from biasedmin.engines.dask.engine import DaskEngine  # needs no cluster: refused before any work

    return DaskEngine()


def _solve_grid(free: np.ndarray, **kw: object) -> object:
    from biasedmin.engines.dask.engine import solve_grid  # refused before any cluster starts

    return solve_grid(free, [(0, 1)], **kw)


def _load_events(events: list) -> object:
    from biasedmin.consensus import load_events

    return load_events(events)


def _solve_maze(*args: object) -> object:
    from biasedmin.maze import solve_maze

    return solve_maze(*args)


def _sparse_zero():
    import scipy.sparse as sp

    return sp.csr_array((np.array([0.0, 0.0]), np.array([1, 0]), np.array([0, 1, 2])), shape=(2, 2))


def _nx_graph(weight: object = 1.0):
    import networkx as nx

    G = nx.Graph()
    G.add_edge("a", "b", weight=1.0)
    G.add_edge("b", "c", weight=weight)
    return G


def _open(rows: int = 3, cols: int = 4) -> bm.GridMap:
    free = np.ones((rows, cols), bool)
    free[1, 1:3] = False
    return bm.GridMap(free)


def _wave(out: Path, n_frames: int) -> Path:
    """``viz.maps.wave_video`` of ``n_frames`` zero fields on :func:`_open` (a broadcast view: no memory)."""
    from biasedmin.viz.maps import wave_video

    return wave_video(_open(), np.broadcast_to(np.zeros((1, 3, 4)), (n_frames, 3, 4)), out)


def _simulate_maze(**kwargs: object) -> object:
    from biasedmin.maze import simulate_maze

    return simulate_maze(_open(), [(0, 0)], **kwargs)


def _upload(files: dict[str, bytes], limit: int | None = None) -> object:
    """``biasedmin.serve``'s reading of an upload (what the page sends: names and base64 data)."""
    import base64

    from biasedmin.serve.maps import UPLOAD_LIMIT, read_upload

    sent = [{"name": k, "data": base64.b64encode(v).decode()} for k, v in files.items()]
    return read_upload(sent, UPLOAD_LIMIT if limit is None else limit)


def _port_in_use() -> object:
    """``biasedmin serve`` on a port another socket holds."""
    import socket

    from biasedmin.serve.app import bind

    with socket.socket() as held:
        held.bind(("127.0.0.1", 0))
        held.listen(1)
        return bind("127.0.0.1", held.getsockname()[1])


def _entries() -> list[Entry]:
    E = Entry

    def C(id: str, what: str, args: list[str], error: type[BaseException], fragment: str) -> Entry:
        return Entry(id, "cli", what, _cli(args), error, fragment, cli=args)

    G, M, D, P = bm.GraphError, bm.MapFormatError, bm.DestinationError, bm.ParameterError
    return [
        # ---------------------------------------------------------------- graphs
        E("graph-nan-weight", "graph", "an edge weight is NaN",
          lambda t: bm.Graph.from_edges([0], [1], [float("nan")]), G, "weight nan is not finite"),
        E("graph-inf-weight", "graph", "an edge weight is +inf",
          lambda t: bm.Graph.from_edges([0, 1], [1, 2], [1.0, float("inf")]), G, "is not finite"),
        E("graph-negative-weight", "graph", "an edge weight is negative",
          lambda t: bm.Graph.from_edges([0], [1], [-1.0]), G, "weight"),
        E("graph-zero-weight-continuous", "parameter", "a zero-weight edge with the continuous method (needs w > 0)",
          lambda t: bm.solve(bm.Graph.from_edges([0, 1], [1, 2], [0.0, 1.0]), 0, method="continuous"), P,
          "zero-weight edges: method 'continuous' needs w_ij > 0"),
        E("graph-zero-weight-simulate", "parameter", "simulate on a graph with a zero-weight edge",
          lambda t: bm.simulate(bm.Graph.from_edges([0, 1], [1, 2], [0.0, 1.0]), 0, eps=1e-3, t_end=1e-3), P,
          "the continuous dynamics (simulate) needs w_ij > 0"),
        E("graph-zero-weight-rounds-x0", "parameter", "discrete rounds from zeros on a zero-weight graph",
          lambda t: bm.iterate(bm.Graph.from_edges([0, 1], [1, 2], [0.0, 1.0]), 0, x0="zeros"), P,
          "exact from +inf only"),
        E("graph-asymmetric", "graph", "undirected graph given two different weights for one pair",
          lambda t: bm.Graph.from_edges([0, 1], [1, 0], [1.0, 2.0]), G, "asymmetric weights"),
        E("graph-id-out-of-range", "graph", "an edge names node 5 in a 3-node graph",
          lambda t: bm.Graph.from_edges([0], [5], [1.0], n_nodes=3), G, "out of range 0..2"),
        E("graph-empty", "graph", "no edges and no node count",
          lambda t: bm.Graph.from_edges([], [], []), G, "empty graph"),
        E("graph-text-weight", "graph", "from_edges weights with a text entry",
          lambda t: bm.Graph.from_edges([0, 1], [1, 2], [1.0, "x"]), G, "weights entry 1 (edge 1 -> 2) is 'x'"),
        E("grid-cost-nan", "map", "a GridMap cost map with a NaN cost",
          lambda t: bm.GridMap(np.ones((2, 2), bool), costs=[[1.0, np.nan], [1.0, 1.0]]), M,
          "cell (0, 1) has cost nan"),
        E("grid-cost-negative", "map", "a GridMap cost map with a negative cost",
          lambda t: bm.GridMap(np.ones((2, 2), bool), costs=[[1.0, 1.0], [-2.0, 1.0]]), M,
          "cell (1, 0) has cost -2.0"),
        E("grid-cost-shape", "map", "a GridMap cost map whose shape is not the free mask's",
          lambda t: bm.GridMap(np.ones((2, 2), bool), costs=np.ones((2, 3))), M,
          "costs must have the free mask's shape (2, 2), got (2, 3)"),
        E("grid-zero-cost-continuous", "parameter", "a cost map with zero costs and the continuous method",
          lambda t: bm.solve(bm.GridMap(np.ones((2, 3), bool), costs=np.zeros((2, 3))), (0, 0), method="continuous"),
          P, "zero-weight edges: method 'continuous' needs w_ij > 0"),
        E("consensus-unblock-infinite-cost", "parameter", "Consensus.unblock of a cost map's cell of infinite cost",
          lambda t: bm.Consensus(bm.GridMap(np.ones((2, 3), bool), costs=[[1.0, np.inf, 1.0], [1.0, 1.0, 1.0]]),
                                 (0, 0)).unblock((0, 1)), P, "(0, 1) has infinite cost on this cost map"),
        E("consensus-zero-weight", "parameter", "Consensus on a graph with a stored zero (a zero-weight edge)",
          lambda t: bm.Consensus(bm.Graph.from_scipy(_sparse_zero()), 0), P,
          "Consensus rounds from its running states"),
        E("graph-nx-text-weight", "graph", "networkx edge with weight 'heavy'",
          lambda t: bm.Graph.from_networkx(_nx_graph(weight="heavy")), G,
          "edge ('b', 'c'): weight 'heavy' is not a number"),
        E("graph-nx-one-way-function", "graph", "a weight function giving u -> v and v -> u different weights on an "
          "undirected networkx graph",
          lambda t: bm.Graph.from_networkx(_nx_graph(), weight=lambda u, v, d: 1.0 if u < v else 2.0), G,
          "on an undirected graph"),
        E("edgelist-bad-weight", "graph", "edge-list line with a non-numeric weight",
          lambda t: bm.io.read_edgelist(_write(t, "g.txt", "0 1 1\n1 2 heavy\n")), M, "g.txt:2: weight must be"),
        E("edgelist-negative-weight", "graph", "edge-list line with weight -3",
          lambda t: bm.io.read_edgelist(_write(t, "g.txt", "0 1 -3\n")), M, "finite and > 0"),
        E("edgelist-binary", "graph", "edge list that is binary garbage",
          lambda t: bm.io.read_edgelist(_write(t, "g.txt", b"\xff\xfe\x00\x81garbage")), M, "not a text file"),
        # ---------------------------------------------------------------- destinations and cells
        E("no-destinations", "destinations", "empty destination list",
          lambda t: bm.solve(_chain(), []), D, "no destinations"),
        E("destination-out-of-range", "destinations", "destination id 99 in a 4-node graph",
          lambda t: bm.solve(_chain(), 99), D, "out of range"),
        E("destination-on-obstacle", "destinations", "goal cell on a wall",
          lambda t: bm.solve(_open(), (1, 1)), D, "on an obstacle"),
        E("start-outside-map", "destinations", "coverage start outside the map",
          lambda t: bm.cover(_open(), (7, 0)), D, "outside the map"),
        E("path-from-outside", "destinations", "path() asked from a cell outside the map",
          lambda t: bm.solve(_open(), (0, 0)).path((3, 9)), D, "outside the map"),
        E("cells-on-graph", "destinations", "(row, col) cells given as destinations of a Graph",
          lambda t: bm.solve(_chain(), [(0, 1)]), D, "cells are for grids; a Graph takes node ids"),
        E("unknown-label", "destinations", "a destination that is not a label of a networkx-built graph",
          lambda t: bm.solve(bm.Graph.from_networkx(_nx_graph()), "z"), D, "destination 'z' is not a node"),
        E("unreachable-path", "destinations", "path() from a node in a component without a leader",
          lambda t: bm.solve(bm.Graph.from_edges([0, 2], [1, 3]), 0).path(3), bm.UnreachableError, "3"),
        E("solve-many-bad-set", "destinations", "bm.solve_many: the third destination set is outside the map",
          lambda t: bm.solve_many(_open(), [(0, 0), (2, 3), (9, 0)], sources=[(0, 3)] * 3), D,
          "destination set 2: destination (9, 0) is outside the map"),
        E("solve-many-bad-source", "destinations", "bm.solve_many: the second source is on a wall",
          lambda t: bm.solve_many(_open(), [(0, 0), (2, 3)], sources=[(0, 3), (1, 1)]), D,
          "source of problem 1 (1, 1) is on an obstacle"),
        E("solve-many-source-count", "parameter", "bm.solve_many: two sources for three destination sets",
          lambda t: bm.solve_many(_open(), [(0, 0)] * 3, sources=[(0, 3)] * 2), P,
          "sources has 2 entries for 3 destination sets"),
        E("solve-many-paths-no-sources", "parameter", "bm.solve_many: paths=True without sources",
          lambda t: bm.solve_many(_open(), [(0, 0)], paths=True), P, "paths=True needs sources"),
        E("solve-many-method", "parameter", "bm.solve_many with method='continuous'",
          lambda t: bm.solve_many(_open(), [(0, 0)], sources=[(0, 3)], method="continuous"), P,
          "a batch (bm.solve_many) is solved by the exact event method"),
        E("solve-many-lazy-dask", "parameter", "bm.solve_many: lazy fields on backend 'dask' without a client",
          lambda t: bm.solve_many(_open(), [(0, 0)], backend="dask"), P,
          "lazy fields on backend 'dask' need a running cluster"),
        # ---------------------------------------------------------------- MovingAI maps
        E("movingai-truncated-header", "map", "MovingAI map cut off after the height line",
          lambda t: bm.io.read_movingai(_write(t, "m.map", "type octile\nheight 3\n")), M, "truncated header"),
        E("movingai-wrong-height", "map", "header says height 4, file has 3 rows",
          lambda t: bm.io.read_movingai(_write(t, "m.map", GOOD_MAP.replace("height 3", "height 4"))), M,
          "wrong row count"),
        E("movingai-wrong-width", "map", "a row shorter than the declared width",
          lambda t: bm.io.read_movingai(_write(t, "m.map", GOOD_MAP.replace(".@@.", ".@@"))), M,
          "m.map:6: wrong row length"),
        E("movingai-bad-char", "map", "an unknown character in the grid",
          lambda t: bm.io.read_movingai(_write(t, "m.map", GOOD_MAP.replace(".@@.", ".@x."))), M,
          "unknown map character 'x'"),
        E("movingai-binary", "map", "binary garbage with a .map suffix",
          lambda t: bm.io.read_movingai(_write(t, "m.map", bytes(range(256)) * 4)), M, "binary data"),
        E("movingai-huge-size", "map", "header declares 10^6 x 10^6 cells",
          lambda t: bm.io.read_movingai(_write(t, "m.map", "type octile\nheight 1000000\nwidth 1000000\nmap\n.\n")),
          M, "would need about 16.4 TB of memory"),
        E("movingai-negative-size", "map", "header declares height -3",
          lambda t: bm.io.read_movingai(_write(t, "m.map", GOOD_MAP.replace("height 3", "height -3"))), M,
          "map size must be positive"),
        E("map-empty-file", "map", "an empty .map file", lambda t: bm.io.read_map(_write(t, "m.map", b"")), M,
          "empty MovingAI map file"),
        E("map-missing-file", "map", "a map path that does not exist",
          lambda t: bm.io.read_map(t / "nowhere.map"), M, "file not found"),
        E("map-unknown-suffix", "map", "a map file with an unsupported suffix",
          lambda t: bm.io.read_map(_write(t, "m.xyz", "x")), M, "unknown map format '.xyz'"),
        # ---------------------------------------------------------------- images
        E("image-garbage", "image", "random bytes with a .png suffix",
          lambda t: bm.io.read_image(_write(t, "m.png", b"\x89PNG not really" * 8)), M, "not a readable image"),
        E("image-truncated-pgm", "image", "raw PGM whose header declares more pixels than the file holds",
          lambda t: bm.io.read_image(_write(t, "m.pgm", b"P5\n400 300\n255\n" + bytes(100))), M, "truncated image"),
        E("image-truncated-png", "image", "PNG whose pixel data stops early",
          lambda t: bm.io.read_image(_write(t, "m.png", png_header(64, 64, noisy_png_data(64, 64)[:2000]))),
          M, "not a readable image"),
        E("image-huge-declared", "image", "PNG header declaring 100000 x 100000 pixels (a decompression bomb)",
          lambda t: bm.io.read_image(_write(t, "m.png", png_header(100_000, 100_000))), M, "of memory"),
        E("image-bad-threshold", "image", "threshold 300 outside [0, 255]",
          lambda t: bm.io.read_image(_good_pgm(t), threshold=300), M, "threshold must lie in [0, 255]"),
        # ---------------------------------------------------------------- scenario files
        E("scen-wrong-fields", "scen", "a scenario line with 8 fields instead of 9",
          lambda t: bm.io.read_scen(_write(t, "a.scen", "version 1\n0 a.map 4 3 0 0 3 2\n")), M,
          "a.scen:2: expected 9 fields"),
        E("scen-start-outside", "scen", "a problem whose start lies outside the declared map",
          lambda t: bm.io.read_scen(_write(t, "a.scen", "version 1\n0 a.map 4 3 9 0 3 2 4.0\n")), M,
          "start (x=9, y=0) outside the declared 4 x 3 map"),
        E("scen-bad-version", "scen", "version 7 header",
          lambda t: bm.io.read_scen(_write(t, "a.scen", "version 7\n")), M, "unsupported scenario header"),
        E("scen-nan-length", "scen", "optimal length nan",
          lambda t: bm.io.read_scen(_write(t, "a.scen", "version 1\n0 a.map 4 3 0 0 3 2 nan\n")), M,
          "optimal length must be a finite number"),
        # ---------------------------------------------------------------- ROS yamls
        E("ros-missing-image", "ros", "YAML naming an image that does not exist",
          lambda t: bm.io.read_ros(_write(t, "m.yaml", GOOD_YAML)), M, "m.yaml:1: image 'm.pgm' named by the YAML"),
        E("ros-non-image", "ros", "YAML naming a file that is not an image",
          lambda t: (_write(t, "m.pgm", "this is text"), bm.io.read_ros(_write(t, "m.yaml", GOOD_YAML))), M,
          "not a readable image"),
        E("ros-missing-key", "ros", "YAML without 'resolution'",
          lambda t: bm.io.read_ros(_write(t, "m.yaml", GOOD_YAML.replace("resolution: 0.05\n", ""))), M,
          "missing key(s) 'resolution'"),
        E("ros-bad-thresholds", "ros", "free_thresh above occupied_thresh",
          lambda t: (_good_pgm(t), bm.io.read_ros(_write(t, "m.yaml", GOOD_YAML.replace("0.196", "0.9"))))[1], M,
          "thresholds out of order"),
        E("ros-invalid-yaml", "ros", "a YAML syntax error",
          lambda t: bm.io.read_ros(_write(t, "m.yaml", "image: [m.pgm\nresolution: 0.05\n")), M, "invalid YAML"),
        E("ros-image-is-folder", "ros", "YAML whose image is a folder ('image: .')",
          lambda t: bm.io.read_ros(_write(t, "m.yaml", GOOD_YAML.replace("m.pgm", "."))), M,
          "m.yaml:1: image '.' named by the YAML is a folder"),
        E("ros-threshold-override-order", "ros", "free_thresh=0.7 given over a YAML whose occupied_thresh is 0.65",
          lambda t: (_good_pgm(t), bm.io.read_ros(_write(t, "m.yaml", GOOD_YAML), free_thresh=0.7))[1], P,
          "thresholds out of order (the options' values over the YAML's)"),
        E("image-bad-unknown", "image", "read_image(unknown='maybe')",
          lambda t: bm.io.read_image(_good_pgm(t), unknown="maybe"), P, "unknown must be 'occupied' or 'free'"),
        E("image-thresholds-out-of-order", "image", "read_image with free_thresh 0.8 above occupied_thresh 0.65",
          lambda t: bm.io.read_image(_good_pgm(t), free_thresh=0.8), P, "thresholds out of order"),
        E("map-options-on-movingai", "map", "load_map of a .map with negate=True (a MovingAI map has no grey levels)",
          lambda t: bm.io.load_map(_good_map(t), bm.io.MapReadOptions(negate=True)), P, "has no grey levels"),
        E("graph-too-large-to-draw", "output", "a graph figure of 1001 nodes (above MAX_DRAW_NODES)",
          lambda t: __import__("biasedmin.viz.graphs", fromlist=["check_drawable"]).check_drawable(
              bm.Graph.from_edges(range(1000), range(1, 1001))), bm.OutputError, "at most 1000 nodes"),
        E("ros-negative-resolution", "ros", "resolution -0.05",
          lambda t: (_good_pgm(t), bm.io.read_ros(_write(t, "m.yaml", GOOD_YAML.replace("0.05", "-0.05"))))[1], M,
          "'resolution' must be > 0"),
        # ---------------------------------------------------------------- parameters
        E("eps-zero", "parameter", "eps = 0", lambda t: bm.simulate(_chain(), 0, eps=0.0, t_end=1.0), P,
          "eps must be a finite number > 0"),
        E("eps-nan", "parameter", "eps = NaN", lambda t: bm.simulate(_chain(), 0, eps=float("nan"), t_end=1.0), P,
          "eps must be a finite number > 0"),
        E("t-end-zero", "parameter", "t_end = 0", lambda t: bm.simulate(_chain(), 0, eps=1e-3, t_end=0.0), P,
          "t_end must be a finite number > 0"),
        E("t-end-negative", "parameter", "t_end = -1", lambda t: bm.simulate(_chain(), 0, eps=1e-3, t_end=-1.0), P,
          "t_end must be a finite number > 0"),
        E("dt-negative", "parameter", "dt = -1 with the rk4 integrator",
          lambda t: bm.simulate(_chain(), 0, eps=1e-3, t_end=0.1, integrator="rk4", dt=-1.0), P,
          "dt must be a finite number > 0"),
        E("dt-above-eps", "parameter", "dt = 2 eps (Euler unstable): clamped to eps with a warning",
          lambda t: bm.simulate(_chain(), 0, eps=1e-3, t_end=0.01, integrator="euler", dt=2e-3), bm.StepSizeWarning,
          "exceeds the stability limit"),
        E("unknown-integrator", "parameter", "integrator 'leapfrog'",
          lambda t: bm.simulate(_chain(), 0, eps=1e-3, integrator="leapfrog"), P, "unknown integrator"),
        E("tol-negative", "parameter", "tol = -1", lambda t: bm.solve(_chain(), 0, tol=-1), P,
          "tol must be a finite number >= 0"),
        E("seed-negative", "parameter", "seed = -1", lambda t: bm.simulate(_chain(), 0, eps=1e-3, t_end=0.01, seed=-1),
          P, "seed must be a non-negative integer"),
        E("seed-float", "parameter", "seed = 1.5 for a generated floor plan",
          lambda t: bm.datasets.floor_plan(40, 50, seed=1.5), P, "seed must be a non-negative integer"),
        E("max-rounds-zero", "parameter", "max_rounds = 0", lambda t: bm.iterate(_chain(), 0, max_rounds=0), P,
          "max_rounds must be a positive integer"),
        E("tool-zero", "parameter", "coverage tool size 0", lambda t: bm.cover(_open(), (0, 0), tool=0), P,
          "tool must be an integer >= 1"),
        E("tool-too-large", "parameter", "a 5 x 5 tool on a 3 x 4 map",
          lambda t: bm.cover(_open(), (0, 0), tool=5), M, "fits nowhere"),
        E("speed-zero", "parameter", "coverage speed 0 m/s", lambda t: bm.cover(_open(), (0, 0), speed=0.0), P,
          "speed must be a finite number > 0"),
        E("maze-too-small", "parameter", "a 2 x 2 maze", lambda t: bm.datasets.maze(2, 2), P, "too small"),
        E("connectivity-5", "parameter", "grid connectivity 5",
          lambda t: bm.GridMap(np.ones((2, 2), bool), connectivity=5), P, "connectivity must be 4 or 8"),
        E("maze-no-goals", "destinations", "solve_maze with an empty goal list",
          lambda t: _solve_maze(_open(), (0, 0), []), D, "no goal given"),
        E("consensus-block-nothing", "destinations", "Consensus.block([]) on a grid (nothing to block)",
          lambda t: bm.Consensus(_open(), (0, 0)).block([]), D, "no cell to block given"),
        E("consensus-fail-last-leader", "destinations", "Consensus.fail() of the only destination (as "
          "remove_destination and block refuse it)",
          lambda t: bm.Consensus(_chain(), 0).fail(0), D, "would fail every destination (in force)"),
        E("event-cells-shape", "parameter", "an event's cells as [[1, 2, 3]] (not (row, col) pairs)",
          lambda t: bm.Consensus(_open(), (0, 0)).apply("block", cells=[[1, 2, 3]]), P,
          "cells must be one (row, col) pair, shape (2,), or a list of them, shape (n, 2); got shape (1, 3)"),
        E("cell-not-integer", "destinations", "goal cell (1.5, 0): not silently truncated to (1, 0)",
          lambda t: bm.solve(_open(), (1.5, 0)), D, "must be a (row, col) pair of integers"),
        E("destinations-ragged", "destinations", "ragged destination list [[0, 1], [2]]",
          lambda t: bm.solve(_chain(), [[0, 1], [2]]), D, "destinations must be ids"),
        E("graph-huge-node-id", "graph", "edge list naming node 10^12 (memory refused before allocating)",
          lambda t: bm.io.read_edgelist(_write(t, "g.txt", "0 1000000000000\n")), M, "of memory"),
        E("grid-bad-origin", "map", "GridMap origin with one coordinate",
          lambda t: bm.GridMap(np.ones((2, 2), bool), origin=(1.0,)), M, "origin must be two numbers"),
        E("voxel-2d-connectivity", "parameter", "a 3-D GridMap with connectivity 8 (a 2-D connectivity)",
          lambda t: bm.GridMap(np.ones((2, 2, 2), bool), connectivity=8), P,
          "connectivity of a 3-D grid must be one of 6"),
        E("voxel-cell-length", "destinations", "a (row, col) pair as a destination on a 3-D grid",
          lambda t: bm.solve(bm.GridMap(np.ones((2, 2, 2), bool), connectivity=6), [(0, 0)]), D,
          "must be a 3-D cell"),
        E("voxel-npy-object", "map", "a .npy file holding an object array (a pickle)",
          lambda t: bm.GridMap.from_npy(_npy(t, np.array([None, 1], dtype=object))), M, "not a plain .npy array"),
        E("voxel-npy-1d", "map", "a .npy file holding a 1-D array",
          lambda t: bm.GridMap.from_npy(_npy(t, np.ones(4, bool))), M, "at least 2 axes"),
        E("voxel-stack-sizes", "map", "an image stack whose images differ in size",
          lambda t: bm.GridMap.from_image_stack([_write(t, "a.pgm", b"P5\n4 3\n255\n" + bytes([254] * 12)),
                                                 _write(t, "b.pgm", b"P5\n2 2\n255\n" + bytes([254] * 4))]),
          M, "in a stack whose first image"),
        E("voxel-stack-empty-folder", "map", "an image stack folder without images",
          lambda t: bm.GridMap.from_image_stack(t), M, "no image in the folder"),
        E("simulate-too-many-steps", "parameter", "eps = 1e-300 with t_end = 1 (would never finish)",
          lambda t: bm.simulate(_chain(), 0, eps=1e-300, t_end=1.0), P, "shorten t_end or raise eps"),
        E("simulate-too-many-samples", "parameter", "n_samples = 10^13 (memory refused before allocating)",
          lambda t: bm.simulate(_chain(), 0, eps=1e-3, t_end=1.0, n_samples=10**13), P, "of memory"),
        E("sample-times-text", "parameter", "sample_times containing text",
          lambda t: bm.simulate(_chain(), 0, eps=1e-3, sample_times=[0.1, "later"]), P,
          "sample_times must be an array of numbers"),
        E("cover-weight-nan", "parameter", "coverage hug_weight NaN",
          lambda t: bm.cover(_open(), (0, 0), hug_weight=float("nan")), P, "hug_weight must be a finite number"),
        E("cover-config-turn-rate", "parameter", "CoverageConfig turn_rate 0 rad/s",
          lambda t: bm.coverage.CoverageConfig(turn_rate=0.0), P, "turn_rate must be a finite number > 0"),
        E("cover-unknown-option", "parameter", "CoverageConfig.replace() with a name that is no field",
          lambda t: bm.CoverageConfig().replace(hug_wieght=1.0), P, "unknown coverage option 'hug_wieght'"),
        E("cover-overlap-guard", "parameter", "cover(overlap_guard=False): the old objective's option, refused",
          lambda t: bm.cover(_open(), (0, 0), overlap_guard=False), P, "no longer takes overlap_guard"),
        E("cover-cost-transits-text", "parameter", "CoverageConfig cost_transits='yes' (a flag)",
          lambda t: bm.CoverageConfig(cost_transits="yes"), P, "cost_transits must be True or False"),
        E("cover-shortcuts-number", "parameter", "CoverageConfig shortcuts=1 (a flag, not a count)",
          lambda t: bm.CoverageConfig(shortcuts=1), P, "shortcuts must be True or False"),
        E("cover-turn-pricing", "parameter", "CoverageConfig turn_pricing='by angle' (no such pricing)",
          lambda t: bm.CoverageConfig(turn_pricing="by angle"), P, "turn_pricing must be 'angle' or 'flat'"),
        E("cover-room-width-0", "parameter", "coverage regions='rooms' with room_width 0",
          lambda t: bm.cover(_open(), (0, 0), regions="rooms", room_width=0), P, "room_width must be an integer"),
        E("cover-lp-threshold", "parameter", "CoverageConfig lp_threshold 0.5 (no axis would be decisive)",
          lambda t: bm.CoverageConfig(lp_threshold=0.5), P, "lp_threshold must be a number in (0.5, 1]"),
        E("cover-lp-window-negative", "parameter", "CoverageConfig lp_window -1 (cells a side of the LP's windows)",
          lambda t: bm.CoverageConfig(lp_window=-1), P, "lp_window must be an integer >= 0"),
        E("lp-axes-window", "parameter", "lp_axes with window (0, 6): a tile of no cells",
          lambda t: bm.coverage.lp_axes.lp_axes(np.ones((3, 3), bool), 0,
                                                bm.coverage.metrics.PlanTime(3, 0.3, 0.3, 0.52), window=(0, 6)),
          P, "window must be None or (side >= 1, margin >= 0)"),
        E("lp-bound-tool-2", "parameter", "the LP bound on T for a 2 x 2 tool (tool 1 only)",
          lambda t: bm.coverage.lp_time_bound(_open(), (0, 0), tool=2), P, "supports tool=1 only"),
        E("lp-bound-overlap-negative", "parameter", "the LP bound on T with max_overlap -0.05",
          lambda t: bm.coverage.lp_time_bound(_open(), (0, 0), max_overlap=-0.05), P,
          "max_overlap must be a finite number >= 0"),
        E("lp-bound-cuts-negative", "parameter", "the LP bound on T with cuts=-1 rounds",
          lambda t: bm.coverage.lp_time_bound(_open(), (0, 0), cuts=-1), P, "cuts must be an integer >= 0"),
        E("furniture-not-probability", "parameter", "floor_plan furniture = 5 (a probability)",
          lambda t: bm.datasets.floor_plan(40, 50, furniture=5), P, "furniture must be a probability"),
        E("maze-extra-openings-float", "parameter", "maze extra_openings = 1.5",
          lambda t: bm.datasets.maze(9, 9, extra_openings=1.5), P, "extra_openings must be an integer"),
        E("open-rectangle-huge", "parameter", "a 10^6 x 10^6 generated room",
          lambda t: bm.datasets.open_rectangle(10**6, 10**6), P, "of memory"),
        E("loss-not-probability", "parameter", "communication loss probability 1.5",
          lambda t: bm.iterate(_chain(), 0, faults=_faults(loss=1.5)), P, "loss must lie in [0, 1)"),
        E("max-delay-huge", "parameter", "max_delay = 10^30 rounds",
          lambda t: bm.iterate(_chain(), 0, faults=_faults(max_delay=10**30)), P, "max_delay must be an integer <="),
        E("consensus-comm-continuous", "parameter", "Consensus with message loss in continuous mode",
          lambda t: bm.Consensus(_chain(), 0, mode="continuous", faults=_faults(loss=0.1)), P, "discrete-time only"),
        E("fault-keyword-moved", "parameter", "iterate(max_delay=2): a fault option given as a keyword",
          lambda t: bm.iterate(_chain(), 0, max_delay=2), P, "max_delay= moved: pass faults=bm.Faults"),
        E("simulate-option-moved", "parameter", "simulate(rtol=1e-6): a rarely used knob given as a keyword",
          lambda t: bm.simulate(_chain(), 0, eps=1e-3, t_end=1e-2, rtol=1e-6), P,
          "rtol= moved: pass options=bm.SimulateOptions"),
        E("dask-option-moved", "parameter", "solve(chunks=64): a Dask option given as a keyword of solve",
          lambda t: bm.solve(_chain(), 0, backend="dask", chunks=64), P, "chunks= moved: pass backend_options="),
        E("simulate-on-dask", "parameter", "simulate(backend='dask'): an engine without the ODE",
          lambda t: bm.simulate(_chain(), 0, eps=1e-3, t_end=1e-2, backend=_dask_engine()), P,
          "backend 'dask' computes equilibria only"),
        E("dask-out-integer", "parameter", "solve_grid(out=an int8 array): distances would be stored as 127",
          lambda t: _solve_grid(np.ones((8, 8), bool), out=np.zeros((8, 8), np.int8)), P,
          "out must be a float64 or float32 array"),
        E("dask-mask-nan", "map", "solve_grid on a float free mask holding NaN",
          lambda t: _solve_grid(np.where(np.eye(8) > 0, np.nan, 1.0)), M, "the free mask holds NaN"),
        # ---------------------------------------------------------------- numerical budgets
        E("engine-options-on-engine-object", "parameter", "backend_options given with an engine object as backend",
          lambda t: bm.solve(_chain(), 0, backend=_numba_engine(), backend_options={"threads": 1}),
          P, "engine object"),
        E("dtype-with-synchronous", "parameter", "solve(dtype=float32) with method='synchronous'",
          lambda t: bm.solve(_chain(), 0, method="synchronous", dtype=np.float32), P, "dtype is an option of method"),
        E("event-unknown-key", "parameter", "an event script entry with a misspelt key ('cell')",
          lambda t: _load_events([{"round": 1, "action": "block", "cell": [[0, 0]]}]), P,
          "unknown key 'cell'"),
        E("no-convergence-rounds", "numerics", "synchronous iteration stopped at max_rounds=2 (strict)",
          lambda t: bm.iterate(bm.Graph.from_edges(range(9), range(1, 10)), 0, x0="zeros", max_rounds=2, strict=True),
          bm.ConvergenceError, "did not converge within max_rounds=2: residual"),
        E("no-convergence-solve", "numerics", "solve(method='synchronous') with max_rounds=1",
          lambda t: bm.solve(_chain(), 0, method="synchronous", max_rounds=1), bm.ConvergenceError,
          "residual reached"),
        E("simulate-unsettled", "numerics", "simulate ending at t_end far from equilibrium (eps = 1e6): a warning",
          lambda t: bm.simulate(_chain(), 0, eps=1e6, t_end=1.0), bm.ConvergenceWarning,
          "before the dynamics settled"),
        # ---------------------------------------------------------------- outputs (library)
        E("output-folder-missing", "output", "write_path into a folder that does not exist",
          lambda t: bm.io.write_path(t / "no" / "p.json", [0, 1]), bm.OutputError, "does not exist"),
        E("output-over-input", "output", "write_distances over the map it was computed from",
          lambda t: bm.io.write_distances(_good_map(t), np.zeros(3), inputs=[t / "m.map"]), bm.OutputError,
          "refusing to overwrite the input file"),
        E("output-bad-path-nodes", "output", "write_path given nodes that are neither ids, labels nor cells",
          lambda t: bm.io.write_path(t / "p.json", [None, {}]), bm.OutputError, "nothing written"),
        E("output-bad-distances", "output", "write_distances given Python objects",
          lambda t: bm.io.write_distances(t / "d.npy", [object()]), bm.OutputError, "nothing written"),
        E("output-unknown-format", "output", "write_path to a .xml file",
          lambda t: bm.io.write_path(t / "p.xml", [0, 1]), bm.OutputError, "unsupported path format '.xml'"),
        E("output-exists-no-force", "output", "write_path over an existing file without force=True",
          lambda t: bm.io.write_path(_write(t, "p.json", "{}"), [0, 1]), bm.OutputError, "exists; pass --force"),
        E("output-video-suffix", "output", "wave_video to a .avi file (only .gif / .mp4)",
          lambda t: _wave(t / "w.avi", 2), bm.OutputError,
          "unsupported video format '.avi'"),
        E("output-video-too-big", "output", "wave_video of 10^9 frames (memory refused before rendering)",
          lambda t: _wave(t / "w.gif", 10**9), P, "of memory"),
        E("maze-frames-too-many", "parameter", "simulate_maze with frames = 10^9 (memory refused before work)",
          lambda t: _simulate_maze(frames=10**9), P,
          "frames=1,000,000,000"),
        # ---------------------------------------------------------------- command line
        E("cli-scen-other-map", "cli", "biasedmin scen: a scenario written for a 49 x 49 map, with a 4 x 3 map",
          lambda t: (_write(t, "a.scen", "version 1\n0 arena.map 49 49 1 2 3 4 5.0\n"),
                     _cli(["scen", "{tmp}/m.map", "{tmp}/a.scen"])(t)), M,
          "a.scen:2: the problem declares a 49 x 49 map (arena.map); m.map is 4 x 3",
          cli=["scen", "{tmp}/m.map", "{tmp}/a.scen"]),
        C("cli-dask-method", "--dask with --method synchronous (refused before a cluster starts)",
          ["solve", "{tmp}/g.txt", "--start", "2", "--goal", "0", "--dask", "local", "--method", "synchronous"], P,
          "--method synchronous is not available there"),
        C("cli-bad-cell", "--start written 1;2 instead of ROW,COL",
          ["solve", "{tmp}/m.map", "--start", "1;2", "--goal", "0,0"], P, "a cell must be written ROW,COL"),
        C("cli-start-on-wall", "--start on a wall cell",
          ["solve", "{tmp}/m.map", "--start", "1,1", "--goal", "0,0"], D, "start (1, 1) is on an obstacle"),
        C("cli-missing-map", "MAP that does not exist",
          ["cover", "{tmp}/missing.map", "--start", "0,0"], M, "file not found"),
        C("cli-unreachable", "goal in another component of an edge list",
          ["solve", "{tmp}/g.txt", "--start", "0", "--goal", "4"], bm.UnreachableError, "no goal is reachable"),
        C("cli-unknown-option", "an option the command does not have",
          ["solve", "{tmp}/m.map", "--frobnicate"], UsageError, "No such option"),
        C("cli-bad-eps", "simulate --eps -1",
          ["simulate", "{tmp}/m.map", "--goal", "0,0", "--eps", "-1"], P, "eps must be a finite number > 0"),
        C("cli-bad-tool", "cover --tool 0",
          ["cover", "{tmp}/m.map", "--start", "0,0", "--tool", "0"], P, "tool must be an integer >= 1"),
        C("cli-output-is-input", "--image naming the input map",
          ["cover", "{tmp}/m.map", "--start", "0,0", "--image", "{tmp}/m.map"],
          bm.OutputError, "refusing to overwrite the input file"),
        C("cli-output-exists", "--image naming an existing file, without --force",
          ["solve", "{tmp}/m.map", "--start", "0,0", "--goal", "2,3", "--image", "{tmp}/exists.png"],
          bm.OutputError, "exists; pass --force"),
        C("cli-unwritable-output", "--video into a folder that does not exist",
          ["simulate", "{tmp}/m.map", "--goal", "0,0", "--video", "{tmp}/no/dir/w.gif"],
          bm.OutputError, "does not exist"),
        C("cli-bad-video-suffix", "--video out.avi (only .mp4 / .gif)",
          ["simulate", "{tmp}/m.map", "--goal", "0,0", "--video", "{tmp}/w.avi"],
          bm.OutputError, "unsupported --video format '.avi'; supported: .gif, .mp4"),
        C("cli-cover-video-suffix", "cover --video out.avi: the same error and exit code as simulate",
          ["cover", "{tmp}/m.map", "--start", "0,0", "--video", "{tmp}/w.avi"],
          bm.OutputError, "unsupported --video format '.avi'"),
        C("cli-bad-image-suffix", "solve --image p.pgm (not a format the figure can be written in)",
          ["solve", "{tmp}/m.map", "--start", "0,0", "--goal", "2,3", "--image", "{tmp}/p.pgm"],
          bm.OutputError, "unsupported --image format '.pgm'; supported: .png"),
        C("cli-image-no-suffix", "simulate --image p (no suffix)",
          ["simulate", "{tmp}/m.map", "--goal", "0,0", "--image", "{tmp}/p"],
          bm.OutputError, "no suffix to tell the --image format"),
        C("cli-frames-zero", "simulate --frames 0",
          ["simulate", "{tmp}/m.map", "--goal", "0,0", "--frames", "0", "--video", "{tmp}/w.gif"],
          P, "--frames must be an integer >= 2"),
        C("cli-frames-too-many", "simulate --frames 10^9 --video (memory refused before simulating)",
          ["simulate", "{tmp}/m.map", "--goal", "0,0", "--frames", "1000000000", "--video", "{tmp}/w.gif"],
          P, "(--frames 1000000000) would need about"),
        C("cli-bad-connectivity", "cover --connectivity 6",
          ["cover", "{tmp}/m.map", "--start", "0,0", "--connectivity", "6"], P, "--connectivity must be 4 or 8"),
        C("cli-bad-integrator", "simulate --integrator leapfrog",
          ["simulate", "{tmp}/m.map", "--goal", "0,0", "--integrator", "leapfrog"], P,
          "--integrator must be one of"),
        C("cli-integrator-discrete", "simulate --rounds 5 --integrator leapfrog (refused, not ignored)",
          ["simulate", "{tmp}/m.map", "--goal", "0,0", "--rounds", "5", "--integrator", "leapfrog"], P,
          "discrete rounds (--rounds, --max-delay, --loss, --max-gap, --noise) have no integrator"),
        C("cli-bad-method", "solve --method dijkstra",
          ["solve", "{tmp}/m.map", "--start", "0,0", "--goal", "2,3", "--method", "dijkstra"], P,
          "--method must be one of auto, event"),
        C("cli-bad-policy", "cover --policy zigzag",
          ["cover", "{tmp}/m.map", "--start", "0,0", "--policy", "zigzag"], P, "--policy must be one of smooth"),
        C("cli-bad-snapshots", "simulate --snapshots 0",
          ["simulate", "{tmp}/m.map", "--goal", "0,0", "--snapshots", "0"], P, "--snapshots must be a count >= 1"),
        C("cli-bad-max-gap", "simulate --max-gap 0",
          ["simulate", "{tmp}/m.map", "--goal", "0,0", "--max-gap", "0"], P, "--max-gap must be an integer >= 1"),
        C("cli-bad-rounds", "simulate --rounds 0",
          ["simulate", "{tmp}/m.map", "--goal", "0,0", "--rounds", "0"], P, "--rounds must be an integer >= 1"),
        C("cli-bad-omega", "cover --turn-rate 0 (also spelt --omega)",
          ["cover", "{tmp}/m.map", "--start", "0,0", "--turn-rate", "0"], P, "turn rate must be a finite number > 0"),
        C("cli-cover-overlap-guard", "cover --no-overlap-guard (the old objective's flag: refused, not ignored)",
          ["cover", "{tmp}/m.map", "--start", "0,0", "--no-overlap-guard"], P, "no longer exist"),
        C("cli-bad-repeat", "bench --repeat 0",
          ["bench", "--repeat", "0"], P, "--repeat must be an integer >= 1"),
        C("cli-bad-loss", "simulate --loss 2 (a probability)",
          ["simulate", "{tmp}/m.map", "--goal", "0,0", "--loss", "2"], P, "loss must lie in [0, 1)"),
        C("cli-events-missing", "simulate --events naming a file that does not exist",
          ["simulate", "{tmp}/m.map", "--goal", "0,0", "--events", "{tmp}/none.yaml"], M, "none.yaml"),
        C("cli-simulate-strict-unsettled", "simulate --strict ending at t_end before it settled (--eps 1e6)",
          ["simulate", "{tmp}/m.map", "--goal", "0,0", "--eps", "1e6", "--strict"], bm.ConvergenceError,
          "before it settled"),
        C("cli-free-thresh-range", "--free-thresh 1.5 (an occupancy in [0, 1])",
          ["solve", "{tmp}/m.pgm", "--free-thresh", "1.5", "--start", "0,0", "--goal", "2,3"], P,
          "--free-thresh must be a number in [0, 1]"),
        C("cli-thresholds-out-of-order", "--free-thresh 0.7 --occupied-thresh 0.6",
          ["cover", "{tmp}/m.pgm", "--free-thresh", "0.7", "--occupied-thresh", "0.6", "--start", "0,0"], P,
          "thresholds out of order"),
        C("cli-bad-unknown", "--unknown maybe (occupied or free)",
          ["solve", "{tmp}/m.yaml", "--unknown", "maybe", "--start", "0,0", "--goal", "2,3"], P,
          "--unknown must be one of occupied, free"),
        C("cli-bad-resolution", "--resolution 0",
          ["simulate", "{tmp}/m.map", "--resolution", "0", "--goal", "0,0"], P, "--resolution must be a finite number"),
        C("cli-bad-origin", "--origin 1 (two numbers X,Y)",
          ["solve", "{tmp}/m.yaml", "--origin", "1", "--start", "0,0", "--goal", "2,3"], P,
          "--origin must be written X,Y"),
        C("cli-origin-without-resolution", "--origin on an image without --resolution",
          ["solve", "{tmp}/m.pgm", "--origin", "1,2", "--start", "0,0", "--goal", "2,3"], P, "needs --resolution"),
        C("cli-negate-on-movingai", "--negate on a MovingAI .map",
          ["solve", "{tmp}/m.map", "--negate", "--start", "0,0", "--goal", "2,3"], P, "has no grey levels"),
        C("cli-map-option-on-edge-list", "--resolution on an edge list",
          ["solve", "{tmp}/g.txt", "--resolution", "0.05", "--start", "0", "--goal", "2"], P, "is an edge list"),
        C("cli-output-is-yaml-image", "--image naming the image a ROS YAML reads, with --force",
          ["solve", "{tmp}/m.yaml", "--start", "0,0", "--goal", "2,3", "--image", "{tmp}/m.pgm", "--force"],
          bm.OutputError, "refusing to overwrite the input file"),
        C("cli-ros-bad-origin", "ROS YAML with a two-number origin (the message keeps (x, y, yaw))",
          ["solve", "{tmp}/badorigin.yaml", "--start", "0,0", "--goal", "2,3"], M,
          "'origin' must be a list of three numbers (x, y, yaw), got [0.0, 0.0]"),
        # ---------------------------------------------------------------- biasedmin serve (the page)
        C("serve-bad-port", "serve --port 70000",
          ["serve", "--port", "70000", "--no-browser"], P, "--port must be an integer in 0..65535"),
        C("serve-missing-map", "serve MAP that does not exist",
          ["serve", "{tmp}/missing.map", "--no-browser"], M, "file not found"),
        E("serve-port-in-use", "serve", "serve on a port another program listens on",
          lambda t: _port_in_use(), P, "pass another --port (0 picks a free one)"),
        E("serve-upload-too-large", "serve", "an upload over the size limit",
          lambda t: _upload({"m.pgm": b"P5\n4 3\n255\n" + bytes(12)}, limit=8), M, "upload too large"),
        E("serve-upload-yaml-image-elsewhere", "serve", "an uploaded ROS YAML naming a server file as its image",
          lambda t: _upload({"m.yaml": GOOD_YAML.replace("m.pgm", "/etc/hostname").encode()}), M,
          "which was not uploaded with it"),
        E("serve-upload-no-map", "serve", "an upload with no map file (a .txt)",
          lambda t: _upload({"notes.txt": b"hello"}), M, "no map files in the upload"),
        E("serve-upload-bad-map", "serve", "an uploaded MovingAI map with a wrong row count (the reader's error)",
          lambda t: _upload({"broken.map": b"type octile\nheight 2\nwidth 3\nmap\n..\n"}), M,
          "broken.map:6: wrong row count"),
        E("serve-unknown-builtin", "serve", "a built-in map name the page does not have",
          lambda t: serve_maps.builtin_map("moon"), P,
          "unknown built-in map 'moon'"),
        E("serve-blank-too-big", "serve", "a blank grid of 5000 rows",
          lambda t: serve_maps.blank_map(5000, 10), P,
          "rows must be an integer in 4..2048"),
        C("cli-demo-out-not-empty", "demo --out into a non-empty folder, without --force",
          ["demo", "--out", "{tmp}"], bm.OutputError, "folder is not empty; pass --force"),
    ]


CATALOGUE: list[Entry] = _entries()


def exit_code(error: type[BaseException]) -> int | None:
    """The exit code the CLI uses for an error class (None for warnings)."""
    if issubclass(error, Warning):
        return None
    if issubclass(error, UsageError):
        return 2
    return getattr(error, "exit_code", None)
