"""The targets of `biasedmin serve` (issue 22) measured through the real server and WebSocket.

    python -m benchmarks.bench_serve [--size 512] [--seconds 5] [--browser]

Starts ``biasedmin serve --port 0 --no-browser`` in a subprocess, loads a SIZE x SIZE generated maze over the
WebSocket, places the start and the goal in opposite corners and reports:

- solve: the server's own time (``server_ms``: ``bm.solve`` + the path) and the round trip, median of 7;
- the wave: frames per second received by a page that acknowledges every frame at once (auto speed), and
  the frames received and dropped by a page that acknowledges one frame every 200 ms (the back-pressure:
  unacknowledged frames never exceed ``MAX_IN_FLIGHT``).
"""

from __future__ import annotations

import argparse
import asyncio
import json
import os
import signal
import statistics
import subprocess
import sys
import time


def _unpack(b: bytes) -> dict:
    n = int.from_bytes(b[:4], "little")
    return json.loads(b[4:4 + n])


async def _measure(url: str, size: int, seconds: float) -> dict:
    from websockets.asyncio.client import connect

    from biasedmin.serve.session import MAX_IN_FLIGHT

    ws_url = url.replace("http://", "ws://").replace("/?token=", "/ws?token=")
    out: dict = {"size": size}
    async with connect(ws_url, max_size=2**28) as ws:
        async def until(kind: str) -> dict:
            while True:
                m = await ws.recv()
                msg = _unpack(m) if isinstance(m, bytes) else json.loads(m)
                if msg["type"] == "error":
                    raise RuntimeError(msg["message"])
                if msg["type"] == kind:
                    return msg

        await ws.send(json.dumps({"op": "load", "name": "maze", "size": size}))
        head = await until("map")
        far = (head["rows"] - 1) // 2 * 2 - 1
        await ws.send(json.dumps({"op": "start", "cell": [1, 1]}))
        await until("points")
        await ws.send(json.dumps({"op": "goal", "cell": [far, far]}))
        await until("points")
        server, trip = [], []
        for _ in range(8):   # the first one loads the compiled kernels: left out
            t0 = time.perf_counter()
            await ws.send(json.dumps({"op": "solve"}))
            res = (await until("result"))["result"]
            trip.append((time.perf_counter() - t0) * 1e3)
            server.append(res["server_ms"])
        out.update(solve_server_ms=statistics.median(server[1:]), solve_round_trip_ms=statistics.median(trip[1:]),
                   path_cells=len(res["path"]), length=res["length"])

        async def play(ack_every: float, mode: str = "synchronous") -> dict:
            await ws.send(json.dumps({"op": "reset"}))
            await until("status")
            await ws.send(json.dumps({"op": "play", "mode": mode, "eps": 0.01}))
            await until("status")
            t0 = last_ack = time.perf_counter()
            n, first, last, in_flight_max, pending = 0, None, None, 0, []
            while time.perf_counter() - t0 < seconds:
                try:
                    m = await asyncio.wait_for(ws.recv(), timeout=0.05)
                except TimeoutError:
                    m = None
                if isinstance(m, bytes):
                    h = _unpack(m)
                    if h["type"] == "frame":
                        n += 1
                        first = first or h
                        last = h
                        pending.append(h["n"])
                        in_flight_max = max(in_flight_max, len(pending))
                now = time.perf_counter()
                if pending and (ack_every == 0 or now - last_ack >= ack_every):
                    await ws.send(json.dumps({"op": "ack", "n": pending[-1]}))
                    pending, last_ack = [], now
            await ws.send(json.dumps({"op": "pause"}))
            await until("status")
            return {"frames": n, "fps": n / seconds, "rounds": last["round"], "sim_time_s": last["time"],
                    "dropped": last["dropped"], "in_flight_max": in_flight_max}

        out["fast_page"] = await play(0.0)
        out["slow_page_200ms"] = await play(0.2)
        out["fast_page_ode"] = await play(0.0, "continuous")
        out["max_in_flight"] = MAX_IN_FLIGHT
    return out


def _browser(url: str, size: int, seconds: float) -> dict:
    """The same wave in the real page (headless Debian Chromium): frames drawn per second, solve in the page."""
    from playwright.sync_api import sync_playwright

    flags = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
             "--disable-background-networking", "--disable-component-update", "--disable-sync"]
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path="/usr/bin/chromium", args=flags)
        pg = browser.new_page(viewport={"width": 1280, "height": 800})
        pg.goto(url)
        pg.fill("#maze-size", str(size))
        pg.get_by_test_id("map-select").select_option("maze")
        pg.wait_for_function(f"document.querySelector('[data-testid=map-canvas]').dataset.rows == {size}")
        box = pg.get_by_test_id("map-canvas").bounding_box()
        far = (size - 1) // 2 * 2 - 1
        pg.get_by_test_id("mode-start").click()
        pg.mouse.click(box["x"] + 1.5 * box["width"] / size, box["y"] + 1.5 * box["height"] / size)
        pg.get_by_test_id("mode-goal").click()
        pg.mouse.click(box["x"] + (far + 0.5) * box["width"] / size, box["y"] + (far + 0.5) * box["height"] / size)
        t0 = time.perf_counter()
        pg.get_by_test_id("solve").click()
        pg.wait_for_function("document.querySelector('[data-testid=result]').textContent.includes('length')")
        solve_page_ms = (time.perf_counter() - t0) * 1e3
        pg.get_by_test_id("play").click()
        pg.wait_for_function("Number(document.querySelector('[data-testid=frames]').textContent) >= 1")
        f0, t0 = int(pg.get_by_test_id("frames").text_content()), time.perf_counter()
        time.sleep(seconds)
        f1, t1 = int(pg.get_by_test_id("frames").text_content()), time.perf_counter()
        # the page stays responsive while the wave runs: how long a task queued now waits (50 samples)
        lag = pg.evaluate("""async () => { const d = [];
            for (let k = 0; k < 50; k++) { const t = performance.now(); await new Promise((r) => setTimeout(r, 0));
              d.push(performance.now() - t); await new Promise((r) => setTimeout(r, 20)); }
            d.sort((a, b) => a - b); return [d[25], d[47]]; }""")
        pg.get_by_test_id("pause").click()
        browser.close()
    return {"page_fps": (f1 - f0) / (t1 - t0), "page_solve_click_to_result_ms": solve_page_ms,
            "page_task_wait_ms_median_p95": lag}


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--seconds", type=float, default=5.0)
    ap.add_argument("--browser", action="store_true", help="also in headless Chromium (/usr/bin/chromium)")
    args = ap.parse_args(argv)
    proc = subprocess.Popen([sys.executable, "-m", "biasedmin", "serve", "--port", "0", "--no-browser"],
                            stdout=subprocess.PIPE, text=True, env={**os.environ, "PYTHONUNBUFFERED": "1"})
    try:
        line = proc.stdout.readline()
        url = line.split("biasedmin serving at ", 1)[1].strip()
        res = asyncio.run(_measure(url, args.size, args.seconds))
        if args.browser:
            res["browser"] = _browser(url, args.size, args.seconds)
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=30)
    res["cpus"] = os.cpu_count()
    res["load_1min_after"] = os.getloadavg()[0]
    print(json.dumps(res, indent=1))
    return res


if __name__ == "__main__":
    main()
