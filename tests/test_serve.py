"""`biasedmin serve` without a browser: the token, uploads, the binary frames, sessions and back-pressure."""

from __future__ import annotations

import asyncio
import base64
import json
import urllib.error
import urllib.request

import numpy as np
import pytest
from conftest import start_server

import biasedmin as bm
from biasedmin.serve.maps import UPLOAD_LIMIT, builtin_map, read_upload
from biasedmin.serve.session import MAX_IN_FLIGHT, Session, pack

websockets = pytest.importorskip("websockets")
from websockets.asyncio.client import connect  # noqa: E402
from websockets.exceptions import InvalidStatus  # noqa: E402


def _status(url: str) -> int:
    try:
        with urllib.request.urlopen(url, timeout=30) as r:
            return r.status
    except urllib.error.HTTPError as exc:
        return exc.code


def _unpack(b: bytes) -> tuple[dict, bytes]:
    n = int.from_bytes(b[:4], "little")
    return json.loads(b[4:4 + n]), b[4 + n:]


def _b64(data: bytes) -> str:
    return base64.b64encode(data).decode()


# ---------------------------------------------------------------------- the server process
def test_token_required_everywhere(served):
    assert _status(served.url) == 200
    assert _status(served.base) == 403
    assert _status(served.base + "?token=" + "0" * len(served.token)) == 403
    assert _status(served.base + "static/app.js") == 403
    assert _status(served.base + "static/app.js?token=" + served.token) == 200
    assert _status(served.base + "static/..%2f..%2fcli.py?token=" + served.token) == 404
    ws = served.base.replace("http://", "ws://") + "ws"

    async def refused() -> int:
        with pytest.raises(InvalidStatus) as info:
            async with connect(ws):
                pass
        return info.value.response.status_code

    assert asyncio.run(refused()) == 403


def test_two_tabs_have_their_own_maps_and_a_bad_upload_leaves_the_server_up(served):
    ws = served.base.replace("http://", "ws://") + "ws?token=" + served.token

    async def talk() -> tuple:
        async with connect(ws, max_size=2**26) as a, connect(ws, max_size=2**26) as b:
            await a.send(json.dumps({"op": "load", "name": "maze", "size": 21}))
            await b.send(json.dumps({"op": "blank", "rows": 7, "cols": 9}))
            ha, _ = _unpack(await a.recv())
            hb, free_b = _unpack(await b.recv())
            await a.send(json.dumps({"op": "upload", "files": [{"name": "bad.map", "data": _b64(b"type octile\n")}]}))
            err = json.loads(await a.recv())
            await a.send(json.dumps({"op": "start", "cell": [1, 1]}))
            pts = json.loads(await a.recv())
            return ha, hb, free_b, err, pts

    ha, hb, free_b, err, pts = asyncio.run(talk())
    assert (ha["rows"], ha["cols"]) == (21, 21) and (hb["rows"], hb["cols"]) == (7, 9)
    assert np.frombuffer(free_b[:63], np.uint8).all()
    assert err["type"] == "error" and err["message"].startswith("MapFormatError: bad.map")
    assert pts == {"type": "points", "start": [1, 1], "goals": []}   # tab a still has its maze


def test_a_non_loopback_host_warns_and_the_one_line_is_the_address():
    s = start_server("--host", "0.0.0.0")
    try:
        assert [x for x in s.before if x.startswith("warning: serving on 0.0.0.0")]
        assert s.base.startswith("http://0.0.0.0:") and len(s.token) == 48
        assert _status(s.url.replace("0.0.0.0", "127.0.0.1")) == 200
    finally:
        s.stop()
    plain = start_server()
    try:
        assert plain.before == [] and plain.base.startswith("http://127.0.0.1:")
    finally:
        plain.stop()


def test_ctrl_c_stops_the_server_cleanly():
    s = start_server()
    assert _status(s.url) == 200
    assert s.stop() == 130
    assert "interrupted" in s.proc.stderr.read()
    with pytest.raises(urllib.error.URLError):
        urllib.request.urlopen(s.url, timeout=5)


# ---------------------------------------------------------------------- uploads
def test_upload_reads_like_the_cli(tmp_path):
    text = b"type octile\nheight 3\nwidth 4\nmap\n....\n.@@.\n....\n"
    m = read_upload([{"name": "../../x/t.map", "data": _b64(text)}])
    (tmp_path / "t.map").write_bytes(text)
    ref = bm.io.load_map(tmp_path / "t.map").grid
    assert m.name == "t.map" and np.array_equal(m.grid.free, ref.free) and m.grid.connectivity == ref.connectivity


def test_upload_ros_yaml_with_its_image():
    yaml = b"image: m.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\noccupied_thresh: 0.65\n" \
           b"free_thresh: 0.196\n"
    pgm = b"P5\n4 3\n255\n" + bytes([254, 254, 0, 254] * 3)
    m = read_upload([{"name": "m.yaml", "data": _b64(yaml)}, {"name": "m.pgm", "data": _b64(pgm)}])
    assert m.unit == "m" and m.grid.resolution == 0.05 and m.grid.free.sum() == 9


@pytest.mark.parametrize("image", ["/etc/hostname", "../../etc/hostname", "other.pgm"])
def test_upload_never_reads_a_server_path(image):
    yaml = f"image: {image}\nresolution: 0.05\n".encode()
    with pytest.raises(bm.MapFormatError, match="which was not uploaded with it"):
        read_upload([{"name": "m.yaml", "data": _b64(yaml)}])


def test_upload_limits_and_bad_data():
    with pytest.raises(bm.MapFormatError, match="upload too large"):
        read_upload([{"name": "big.png", "data": "A" * (UPLOAD_LIMIT * 4 // 3 + 8)}])
    with pytest.raises(bm.MapFormatError, match="not valid base64"):
        read_upload([{"name": "t.map", "data": "@@@"}])
    with pytest.raises(bm.MapFormatError, match="no map files"):
        read_upload([{"name": "notes.txt", "data": _b64(b"hi")}])


# ---------------------------------------------------------------------- frames and sessions (in process)
def test_pack_layout():
    x = np.array([0.0, np.inf, np.nan, 2.5], np.float32)
    head, body = _unpack(pack({"type": "frame", "n": 3}, x, np.array([1, 0], np.uint8)))
    assert head["parts"] == [{"dtype": "float32", "size": 4}, {"dtype": "uint8", "size": 2}]
    got = np.frombuffer(body[:16], np.float32)
    assert got[0] == 0 and np.isinf(got[1]) and np.isnan(got[2]) and got[3] == 2.5
    assert list(body[16:18]) == [1, 0]


class _Page:
    """A page that records what it was sent and never acknowledges a frame (the slowest browser)."""

    def __init__(self) -> None:
        self.texts: list[dict] = []
        self.frames: list[dict] = []

    async def text(self, s: str) -> None:
        self.texts.append(json.loads(s))

    async def binary(self, b: bytes) -> None:
        self.frames.append(_unpack(b)[0])


def test_slow_page_gets_no_queue_and_a_closed_tab_stops_its_run():
    async def scenario() -> tuple:
        page = _Page()
        s = Session(page.text, page.binary, builtin_map("maze", size=21))
        await s.handle({"op": "goal", "cell": [1, 1]})
        await s.handle({"op": "play", "mode": "synchronous", "eps": 0.5, "speed": 1})
        await asyncio.sleep(0.6)
        task = s.task
        await s.close()
        rounds = s.net.round
        await asyncio.sleep(0.2)
        return page, s, task, rounds

    page, s, task, rounds = asyncio.run(scenario())
    frames = [f for f in page.frames if f["type"] == "frame"]
    assert len(frames) == MAX_IN_FLIGHT   # never acknowledged: nothing more was sent
    assert s.dropped > 0 and rounds > MAX_IN_FLIGHT
    assert task.done() and s.task is None and s.net.round == rounds   # stopped: no task left running


def test_session_solve_matches_bm_solve_and_a_live_wall_cuts_cells_off():
    grid = bm.datasets.maze(21, 21, seed=0)   # a perfect maze: one path, so a wall on it cuts the start off
    ref = bm.solve(grid, [(19, 19)])
    mid = list(ref.path((1, 1))[len(ref.path((1, 1))) // 2])

    async def scenario() -> tuple:
        page = _Page()
        s = Session(page.text, page.binary, builtin_map("maze", size=21))
        for op, cell in (("start", [1, 1]), ("goal", [19, 19])):
            await s.handle({"op": op, "cell": cell})
        await s.handle({"op": "solve"})
        first = [t["result"] for t in page.texts if t["type"] == "result"][-1]
        await s.handle({"op": "step", "mode": "synchronous", "eps": 1.0})
        await s.handle({"op": "edit", "action": "block", "cells": [mid]})
        await s.handle({"op": "step"})
        return page, s, first

    page, s, first = asyncio.run(scenario())
    assert first["length"] == pytest.approx(ref.distance((1, 1)), rel=1e-12)
    assert first["path"] == [list(p) for p in ref.path((1, 1))]
    after = [t["result"] for t in page.texts if t["type"] == "result"][-1]
    assert after["length"] is None and "no destination is reachable" in after["note"]
    free = grid.free.copy()
    free[tuple(mid)] = False
    gone = ~np.isfinite(bm.solve(bm.GridMap(free, connectivity=8), [(19, 19)]).distances) & free
    assert np.array_equal(s.net.cut_off, gone) and gone[1, 1]
    frame = page.frames[-1]
    assert frame["type"] == "frame" and frame["round"] == 2


def test_tied_paths_match_networkx_and_every_dynamics_mode_steps():
    nx = pytest.importorskip("networkx")

    async def scenario() -> tuple:
        page = _Page()
        s = Session(page.text, page.binary)
        await s.handle({"op": "blank", "rows": 4, "cols": 4, "connectivity": 4})
        for op, cell in (("start", [0, 0]), ("goal", [3, 3])):
            await s.handle({"op": op, "cell": cell})
        await s.handle({"op": "solve", "all_paths": True})
        times = {}
        for mode in ("continuous", "synchronous", "asynchronous"):
            await s.handle({"op": "reset"})
            await s.handle({"op": "step", "mode": mode, "eps": 0.25, "loss": 0.1 if mode == "asynchronous" else 0})
            times[mode] = (s.net.mode, page.frames[-1]["time"])
        return page, times

    page, times = asyncio.run(scenario())
    res = [t["result"] for t in page.texts if t["type"] == "result"][-1]
    want = {tuple(map(tuple, p)) for p in nx.all_shortest_paths(nx.grid_2d_graph(4, 4), (0, 0), (3, 3))}
    assert {tuple(map(tuple, p)) for p in res["ties"]} == want and len(want) == 20
    assert res["length"] == 6.0 and not res["ties_capped"]
    assert times == {"continuous": ("continuous", 0.25), "synchronous": ("discrete", 0.25),
                     "asynchronous": ("discrete", 0.25)}
    assert not [t for t in page.texts if t["type"] == "error"]


def test_serve_map_starts_every_tab_on_that_map():
    arena = bm.datasets.sample_map_path("arena")
    s = start_server(str(arena))
    try:
        async def first_map() -> tuple:
            ws = s.base.replace("http://", "ws://") + "ws?token=" + s.token
            async with connect(ws) as tab:
                await tab.send(json.dumps({"op": "hello"}))
                return _unpack(await tab.recv())

        head, free = asyncio.run(first_map())
    finally:
        s.stop()
    grid = bm.io.load_map(arena).grid
    assert (head["name"], head["rows"], head["cols"]) == ("arena.map", *grid.shape)
    assert np.array_equal(np.frombuffer(free[:grid.free.size], np.uint8).reshape(grid.shape), grid.free)
