"""Fuzzing every parser and the CLI: the only exceptions that escape are BiasedMinError subclasses.

Each :data:`TARGETS` entry is ``(name, strategy, run)``: the strategy draws one input (bytes or a small tuple),
``run(tmp, payload)`` writes it to files in ``tmp`` and parses it. :func:`check` runs one input and returns a
description of a failure (an escaped exception of another class, an input file modified) or None.

The in-suite run (marker ``fuzz``) draws ``BIASEDMIN_FUZZ_EXAMPLES`` inputs per target (default 250, well under
a minute in all); ``python benchmarks/fuzz.py --budget 600`` is the long run over the same targets.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import os
import sys
import tempfile
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import biasedmin as bm

# ----------------------------------------------------------------------------- building blocks
GOOD_MAP = b"type octile\nheight 4\nwidth 5\nmap\n.....\n.@@..\n..T..\n.....\n"
GOOD_SCEN = b"version 1\n0\tm.map\t5\t4\t0\t0\t4\t3\t5.24264069\n1 m.map 5 4 1 0 3 3 3.41421\n"
GOOD_EDGES = b"# u v w\n0 1 2.5\n1,2,1\n2\t3\t0.5\n"
GOOD_YAML = {"image": "m.pgm", "resolution": 0.05, "origin": [0.0, 0.0, 0.0], "negate": 0,
             "occupied_thresh": 0.65, "free_thresh": 0.196}


def _png(arr: np.ndarray, mode: str | None = None) -> bytes:
    from PIL import Image

    buf = io.BytesIO()
    if mode == "I;16":
        im = Image.fromarray(arr.astype(np.uint16) * 257)
    else:
        im = Image.fromarray(arr) if mode is None else Image.fromarray(arr).convert(mode)
    im.save(buf, format="PNG")
    return buf.getvalue()


def _pgm(arr: np.ndarray) -> bytes:
    return f"P5\n{arr.shape[1]} {arr.shape[0]}\n255\n".encode() + arr.astype(np.uint8).tobytes()


def mutate(data: bytes, edits: list[tuple[int, int, int]]) -> bytes:
    """Apply (kind, position, value) edits: 0 flip a byte, 1 insert, 2 delete, 3 truncate."""
    b = bytearray(data)
    for kind, pos, val in edits:
        if not b:
            break
        i = pos % (len(b) + (1 if kind == 1 else 0))
        if kind == 0 and i < len(b):
            b[i] = val
        elif kind == 1:
            b.insert(i, val)
        elif kind == 2 and i < len(b):
            del b[i]
        elif kind == 3:
            del b[i:]
    return bytes(b)


edits = st.lists(st.tuples(st.integers(0, 3), st.integers(0, 10_000), st.integers(0, 255)), max_size=6)


def mutated(seed: bytes | st.SearchStrategy) -> st.SearchStrategy[bytes]:
    base = st.just(seed) if isinstance(seed, bytes) else seed
    return st.builds(mutate, base, edits)


numbers = st.one_of(
    st.integers(-3, 12).map(str), st.sampled_from(["0", "-0", "1e309", "-1e309", "nan", "inf", "-inf", "1e-320",
                                                   "99999999999999999999", "0x10", "1_0", "", "+", "-", ".", "1.5",
                                                   "٣", "１", "2.5e", "NaN"]),
    st.floats(allow_nan=True, allow_infinity=True).map(repr))
junk = st.text(st.characters(codec="utf-8", exclude_characters="\n"), max_size=6)
token = st.one_of(numbers, junk, st.sampled_from(["#", ",", "\t", "map", "type", "octile", "height", "width",
                                                  "version", "1", "\r", "\x00", "@", ".", "m.map"]))
line = st.lists(token, max_size=10).map(" ".join)
text_lines = st.lists(line, max_size=8).map(lambda ls: "\n".join(ls).encode("utf-8", "surrogatepass"))
garbage = st.binary(max_size=300)


@st.composite
def movingai(draw) -> bytes:
    choice = draw(st.integers(0, 3))
    if choice == 0:
        return draw(mutated(GOOD_MAP))
    if choice == 1:
        return draw(st.one_of(garbage, text_lines))
    h, w = draw(st.sampled_from(["4", "0", "-1", "4.0", "1000000000", "99999999999999999999", "x", "3"])), \
        draw(st.sampled_from(["5", "0", "-5", "5e0", "2000000", "6"]))
    typ = draw(st.sampled_from(["type octile", "type", "type grid", "octile", "TYPE octile"]))
    body = draw(st.lists(st.text(st.sampled_from(".@GSOTW x\t\r"), max_size=7), max_size=6))
    return "\n".join([typ, f"height {h}", f"width {w}", draw(st.sampled_from(["map", "Map", "", "map x"])),
                      *body]).encode()


@st.composite
def scen(draw) -> bytes:
    if draw(st.booleans()):
        return draw(mutated(GOOD_SCEN))
    head = draw(st.sampled_from(["version 1\n", "version 1.0\n", "version\n", "version 2\n", "", "Version 1\n"]))
    rows = draw(st.lists(st.lists(st.one_of(numbers, st.just("m.map"), junk), min_size=7, max_size=10)
                         .map("\t".join), max_size=5))
    return (head + "\n".join(rows)).encode("utf-8", "surrogatepass")


@st.composite
def image_bytes(draw) -> bytes:
    """Valid small PNG/PGM in several modes, then maybe mutated; huge declared sizes; raw garbage."""
    from error_catalogue import noisy_png_data, png_header

    kind = draw(st.integers(0, 5))
    h, w = draw(st.integers(1, 12)), draw(st.integers(1, 12))
    arr = np.frombuffer(draw(st.binary(min_size=h * w * 4, max_size=h * w * 4)), np.uint8)
    if kind == 0:
        mode = draw(st.sampled_from([None, "RGB", "RGBA", "LA", "P", "1", "I;16"]))
        data = _png(arr[: h * w].reshape(h, w), mode)
    elif kind == 1:
        data = _pgm(arr[: h * w].reshape(h, w))
    elif kind == 2:  # declared sizes up to absurd, with or without pixel data
        W = draw(st.sampled_from([1, 7, 30_000, 2**31 - 1, 100_000]))
        H = draw(st.sampled_from([1, 5, 40_000, 2**31 - 1, 100_000]))
        data = png_header(W, H, noisy_png_data(8, 8) if draw(st.booleans()) else b"")
    elif kind == 3:
        W, H = draw(st.sampled_from(["4", "0", "-3", "99999999", "400000"])), draw(st.sampled_from(["3", "0", "70000"]))
        magic = draw(st.sampled_from(["P5", "P2", "P6", "P4", "P1", "P7"]))
        data = f"{magic}\n{W} {H}\n{draw(st.sampled_from(['255', '65535', '0', '1', '99999']))}\n".encode() + \
            draw(st.binary(max_size=64))
    elif kind == 4:
        data = draw(garbage)
    else:
        data = _png(arr[: h * w].reshape(h, w))
    return draw(mutated(data)) if draw(st.booleans()) else data


yaml_value = st.one_of(st.none(), st.booleans(), st.integers(-2, 3), st.floats(allow_nan=True),
                       st.sampled_from(["m.pgm", "missing.pgm", "notes.txt", "sub", "/nonexistent/x.png", "", "trinary",
                                        "scale", "raw", "bogus", "[1, 2]"]),
                       st.lists(st.floats(allow_nan=True, width=32), max_size=4))


@st.composite
def ros(draw) -> tuple[bytes, bytes]:
    """(yaml bytes, image bytes written as m.pgm)."""
    import yaml

    doc: dict[str, Any] = dict(GOOD_YAML)
    for key in draw(st.lists(st.sampled_from([*GOOD_YAML, "mode", "extra"]), max_size=3, unique=True)):
        if draw(st.booleans()):
            doc.pop(key, None)
        else:
            doc[key] = draw(yaml_value)
    if draw(st.integers(0, 4)) == 0:
        text = draw(st.one_of(garbage, text_lines, mutated(yaml.safe_dump(doc).encode())))
    else:
        text = yaml.safe_dump(doc).encode()
    img = draw(st.one_of(image_bytes(), st.just(_pgm(np.full((3, 4), 254, np.uint8)))))
    return text, img


def _write(tmp: Path, name: str, data: bytes) -> Path:
    p = tmp / name
    p.write_bytes(data)
    return p


def _ros_files(tmp: Path, payload: tuple[bytes, bytes]) -> Path:
    text, img = payload
    _write(tmp, "m.pgm", img)
    _write(tmp, "notes.txt", b"just some text\n")
    (tmp / "sub").mkdir(exist_ok=True)
    return _write(tmp, "m.yaml", text)


def _solve_small(model: Any) -> None:
    """Parsed models must also be usable: solve from the first free node (errors allowed, escapes not)."""
    if isinstance(model, bm.GridMap):
        if model.n_free and model.shape[0] * model.shape[1] <= 10_000:
            cells = np.argwhere(model.free)
            bm.solve(model, tuple(int(v) for v in cells[0]))
    elif isinstance(model, bm.Graph) and model.n_nodes <= 10_000:
        bm.solve(model, 0)


def _files(name: str) -> Callable[[Path, bytes], Path]:
    return lambda t, d: _write(t, name, d)


def _map_file(tmp: Path, payload: tuple[str, bytes]) -> Path:
    suffix, data = payload
    return _write(tmp, f"m{suffix}", data)


#: (name, strategy, write(tmp, payload) -> path, parse(path))
TARGETS: list[tuple[str, st.SearchStrategy, Callable[[Path, Any], Path], Callable[[Path], object]]] = [
    ("edgelist", st.one_of(mutated(GOOD_EDGES), text_lines, garbage), _files("g.txt"),
     lambda p: _solve_small(bm.io.read_edgelist(p))),
    ("movingai", movingai(), _files("m.map"), lambda p: _solve_small(bm.io.read_movingai(p))),
    ("scen", scen(), _files("a.scen"), bm.io.read_scen),
    ("image_png", image_bytes(), _files("m.png"), lambda p: _solve_small(bm.io.read_image(p))),
    ("image_pgm", image_bytes(), _files("m.pgm"), lambda p: _solve_small(bm.io.read_image(p))),
    ("ros", ros(), _ros_files, lambda p: _solve_small(bm.io.read_ros(p))),
    ("read_map", st.tuples(st.sampled_from([".png", ".pgm", ".map", ".yaml", ".yml", ".bmp", ".jpg", ".gif", ".tif",
                                             ".txt", ""]),
                           st.one_of(image_bytes(), movingai(), garbage, text_lines)),
     _map_file, lambda p: _solve_small(bm.io.read_map(p))),
]


# ----------------------------------------------------------------------------- the CLI
CLI_VALUES = ["0,0", "1,1", "3,4", "0,4", "-1,0", "99,99", "1;2", "a,b", "1,2,3", "", "0", "4", "-3", "nan", "1e309",
              "0.0", "-1", "1e-9", "2", "5", "abc", "99999999999999999999"]


@st.composite
def cli_argv(draw) -> list[str]:
    cmd = draw(st.sampled_from(["solve", "simulate", "cover", "demo", "bogus", "--help", ""]))
    maps = ["{tmp}/m.map", "{tmp}/m.pgm", "{tmp}/g.txt", "{tmp}/missing.map", "{tmp}/junk.png", "{tmp}",
            "{tmp}/m.xyz", "{tmp}/m.yaml"]
    argv = [cmd]
    if cmd == "demo":  # never a real demo run (slow): only outputs that must be refused
        return argv + draw(st.sampled_from([["--out", "{tmp}"], ["--out", "{tmp}/m.map"], ["--out", "{tmp}/m.map/x"],
                                            ["--frob"], ["--out"]]))
    if draw(st.integers(0, 9)):
        argv.append(draw(st.sampled_from(maps)))
    reading = ["--free-thresh", "--occupied-thresh", "--negate", "--no-negate", "--resolution", "--unknown",
               "--origin"]  # the map_server reading options of every MAP command
    opts = {"solve": ["--start", "--goal", "--method", "--directed", "--json", "--image", "--force", *reading],
            "simulate": ["--goal", "--eps", "--t-end", "--snapshots", "--seed", "--integrator", "--frames", "--json",
                         "--image", "--video", "--force", "--events", "--max-delay", "--loss", "--max-gap", "--noise",
                         "--rounds", "--strict", *reading],
            "cover": ["--start", "--tool", "--policy", "--connectivity", "--field", "--speed", "--omega", "--json",
                      "--image", "--video", "--force", "--rank-tours", "--overlap-guard", "--no-overlap-guard",
                      *reading]}.get(cmd, ["--x"])
    values = st.one_of(st.sampled_from(CLI_VALUES),
                       st.sampled_from(["auto", "event", "synchronous", "asynchronous", "continuous", "paper",
                                        "smooth", "global", "incremental", "rk4", "euler", "dp45", "xx"]),
                       st.sampled_from(["{tmp}/out.png", "{tmp}/m.map", "{tmp}/exists.png", "{tmp}/no/x.png",
                                        "{tmp}/w.gif", "{tmp}/w.avi", "{tmp}", "{tmp}/ev.yaml", "{tmp}/bad.yaml",
                                        "0.3", "0.99", "1.0", "0.05", "1.5", "free", "occupied", "maybe", "1,2",
                                        "{tmp}/m.pgm", "{tmp}/m.yaml", "{tmp}/p.pgm", "{tmp}/p", "{tmp}/v.mp4"]))
    flags = {"--directed", "--json", "--force", "--strict", "--negate", "--no-negate", "--overlap-guard",
             "--no-overlap-guard"}
    for _ in range(draw(st.integers(0, 6))):
        o = draw(st.sampled_from(opts))
        argv.append(o)
        if o not in flags and draw(st.integers(0, 9)):
            argv.append(draw(values))
    # keep simulations short: a tiny map settles within a few eps
    if cmd == "simulate" and "--t-end" not in argv and "--eps" not in argv:
        argv += ["--eps", "1e-3", "--t-end", "0.02"]
    return argv


def cli_files(tmp: Path) -> None:
    from error_catalogue import GOOD_MAP as MAP

    _write(tmp, "m.map", MAP.encode())
    _write(tmp, "m.pgm", _pgm(np.full((3, 4), 254, np.uint8)))
    _write(tmp, "g.txt", b"0 1 1\n1 2 1\n3 4 1\n")
    _write(tmp, "junk.png", b"\x89PNG garbage")
    _write(tmp, "m.xyz", b"?")
    _write(tmp, "m.yaml", b"image: m.pgm\nresolution: 0.05\norigin: [-1.0, -2.0, 0.0]\nnegate: 0\n"
                          b"occupied_thresh: 0.65\nfree_thresh: 0.196\n")
    _write(tmp, "exists.png", b"keep me")
    _write(tmp, "ev.yaml", b"- {round: 2, action: block, cells: [[0, 1]]}\n"
                           b"- {round: 4, action: unblock, cells: [[0, 1]]}\n")
    _write(tmp, "bad.yaml", b"- {round: x, action: explode, cells: [[99, 1]]}\n- [1, 2\n")


CLI_EXIT_CODES = {0, 2, 3, 4, 5}


def run_cli(tmp: Path, argv: list[str]) -> str | None:
    """Run ``biasedmin ARGV`` in-process; describe any misbehaviour (or None)."""
    from biasedmin import cli

    args = [a.format(tmp=tmp) for a in argv]
    out, err = io.StringIO(), io.StringIO()
    old = sys.argv
    sys.argv = ["biasedmin", *args]
    code: Any = 0
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), warnings.catch_warnings():
            warnings.simplefilter("ignore")
            cli.main()
    except SystemExit as exc:
        code = exc.code if exc.code is not None else 0
    except BaseException as exc:  # noqa: BLE001 - an escape is what we are looking for
        return f"escaped {type(exc).__name__}: {exc} for argv {args}"
    finally:
        sys.argv = old
    text = err.getvalue()
    if code not in CLI_EXIT_CODES:
        return f"exit code {code!r} for argv {args}: {text}"
    if "Traceback" in text:
        return f"traceback on stderr for argv {args}: {text}"
    if code in (3, 4, 5) or (code == 2 and "error: ParameterError" in text):
        lines = [ln for ln in text.splitlines() if ln.strip()]
        if len(lines) != 1 or not lines[0].startswith("error: "):
            return f"not a one-line error for argv {args}: {text!r}"
    return None


# ----------------------------------------------------------------------------- the check
def _digests(tmp: Path) -> dict[str, str]:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in tmp.iterdir() if p.is_file()}


def check(write: Callable[[Path, Any], Path], parse: Callable[[Path], object], payload: Any) -> str | None:
    """Parse one fuzz input in a fresh folder; describe an escape or a modified input file, else None."""
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        path = write(tmp, payload)
        before = _digests(tmp)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                parse(path)
        except bm.BiasedMinError:
            pass
        except BaseException as exc:  # noqa: BLE001 - an escape is what we are looking for
            return f"escaped {type(exc).__name__}: {exc!r}"[:400]
        if _digests(tmp) != before:
            return "an input file was modified"
    return None


def n_examples() -> int:
    return int(os.environ.get("BIASEDMIN_FUZZ_EXAMPLES", "250"))


_SETTINGS = dict(deadline=None, database=None, derandomize=True, print_blob=True,
                 suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                        HealthCheck.filter_too_much])


@pytest.mark.fuzz
@pytest.mark.parametrize("name", [t[0] for t in TARGETS])
def test_fuzz_parser(name):
    _, strategy, write, parse = next(t for t in TARGETS if t[0] == name)

    @settings(max_examples=n_examples(), **_SETTINGS)
    @given(strategy)
    def inner(payload):
        problem = check(write, parse, payload)
        assert problem is None, problem

    inner()


@pytest.mark.fuzz
def test_fuzz_cli():
    @settings(max_examples=max(20, n_examples() // 2), **_SETTINGS)
    @given(cli_argv())
    def inner(argv):
        with tempfile.TemporaryDirectory() as d:
            tmp = Path(d)
            cli_files(tmp)
            before = _digests(tmp)
            before.pop("exists.png")  # an output target: --force may replace it; every other file is an input
            problem = run_cli(tmp, argv)
            assert problem is None, problem
            after = _digests(tmp)
            assert {k: v for k, v in after.items() if k in before} == before, f"an input changed for {argv}"

    inner()
