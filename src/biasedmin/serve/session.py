"""One page's state (one WebSocket, one tab): its map, start, destinations, network and simulation.

Messages from the page are JSON objects ``{"op": ..., ...}``; the answers are JSON text messages
(``{"type": "result" | "error" | "status" | ...}``) or binary frames (:func:`pack`). Every computation runs
in a worker thread under the session's lock, so the event loop stays free for other tabs and for edits
while a simulation runs. Only the public API is used: ``solve``, ``Consensus``, ``cover``, the readers.
"""

from __future__ import annotations

import asyncio
import json
import math
import time
from collections.abc import Awaitable, Callable
from typing import Any

import numpy as np

from ..consensus import Consensus
from ..coverage import cover
from ..errors import BiasedMinError, DestinationError, ParameterError
from ..grid import GridMap
from ..options import Faults
from ..solve import solve
from .maps import MapChoice, blank_map, builtin_map, read_upload

__all__ = ["Session", "pack", "MODES", "MAX_IN_FLIGHT", "MAX_FPS"]

#: Simulation modes of the page: the paper's ODE and discrete rounds.
MODES = ("continuous", "synchronous", "asynchronous")
#: Frames sent but not yet acknowledged by the page; beyond this, newer states replace unsent ones.
MAX_IN_FLIGHT = 2
#: Upper bound of the frame rate (frames per second) of a simulation.
MAX_FPS = 30.0
#: Share of a frame's time that auto speed spends stepping: the rest is left to the page (often on the same
#: machine: its browser needs the CPU to draw the frames).
COMPUTE_SHARE = 0.4
#: While the page is behind, the simulation waits this long (s) for an acknowledgement before the next step.
SLOW_PAGE_WAIT = 0.1
#: Tied shortest paths sent at most (``all_paths``).
MAX_TIES = 32


def pack(header: dict, *arrays: np.ndarray) -> bytes:
    """A binary frame: uint32 length of the JSON header, the header (padded to 4 bytes), then each array's
    bytes (padded to 4 bytes); the header's ``parts`` lists each array's ``dtype`` and ``size``.

    Examples
    --------
    >>> import numpy as np
    >>> from biasedmin.serve.session import pack
    >>> b = pack({"type": "frame"}, np.zeros(3, np.float32))
    >>> int.from_bytes(b[:4], "little") % 4, len(b) % 4
    (0, 0)
    """
    parts = [{"dtype": str(a.dtype), "size": int(a.size)} for a in arrays]
    head = json.dumps({**header, "parts": parts}, allow_nan=False).encode()
    head += b" " * (-len(head) % 4)
    out = [len(head).to_bytes(4, "little"), head]
    for a in arrays:
        raw = np.ascontiguousarray(a).tobytes()
        out.append(raw + b"\0" * (-len(raw) % 4))
    return b"".join(out)


def _cell(value: Any, what: str) -> tuple[int, int]:
    try:
        r, c = value
        if isinstance(r, bool) or isinstance(c, bool):
            raise TypeError
        return int(r), int(c)
    except (TypeError, ValueError):
        raise ParameterError(f"{what} must be [row, col], got {value!r}") from None


def _number(msg: dict, key: str, default: float, low: float, high: float) -> float:
    v = msg.get(key, default)
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and low <= v <= high):
        raise ParameterError(f"{key} must be a number in [{low:g}, {high:g}], got {v!r}")
    return float(v)


def _json_path(path: list) -> list[list[int]]:
    return [[int(r), int(c)] for r, c in path]


class Session:
    """The state of one page; ``handle(msg)`` runs one message, ``send_text`` / ``send_bytes`` answer.

    Parameters
    ----------
    send_text, send_bytes : async callables
        How to answer the page (the WebSocket's methods).
    initial : MapChoice, optional
        The map shown first (the command's MAP), else the paper's maze.
    """

    def __init__(self, send_text: Callable[[str], Awaitable[None]], send_bytes: Callable[[bytes], Awaitable[None]],
                 initial: MapChoice | None = None) -> None:
        self._send_text, self._send_bytes = send_text, send_bytes
        self.lock = asyncio.Lock()
        self.map: MapChoice | None = initial
        self.start: tuple[int, int] | None = None
        self.goals: list[tuple[int, int]] = []
        self.net: Consensus | None = None
        self.task: asyncio.Task | None = None
        self.running = False
        self.sim: dict[str, Any] = {}
        self.frames_sent = 0
        self.acked = 0
        self.dropped = 0
        self.solved = False
        self.acked_event = asyncio.Event()

    # ------------------------------------------------------------------ answers
    async def send(self, kind: str, **payload: Any) -> None:
        await self._send_text(json.dumps({"type": kind, **payload}, allow_nan=False))

    async def error(self, exc: BaseException) -> None:
        await self.send("error", message=f"{type(exc).__name__}: {exc}")

    @property
    def grid(self) -> GridMap:
        if self.map is None:
            raise ParameterError("no map loaded yet: choose a built-in map, upload one or draw one")
        return self.map.grid

    async def send_map(self) -> None:
        g = self.grid
        head = {"type": "map", "name": self.map.name, "rows": g.shape[0], "cols": g.shape[1],
                "unit": self.map.unit, "connectivity": g.connectivity, "start": self.start,
                "goals": [list(x) for x in self.goals], "summary": self.map.summary}
        await self._send_bytes(pack(head, g.free.astype(np.uint8).ravel()))

    # ------------------------------------------------------------------ dispatch
    async def handle(self, msg: Any) -> None:
        """Run one message from the page; a BiasedMinError goes back to the page as an ``error`` message."""
        try:
            if not isinstance(msg, dict) or not isinstance(msg.get("op"), str):
                raise ParameterError('a message is a JSON object {"op": ..., ...}')
            op = msg["op"]
            if op == "ack":  # the page drew a frame: no lock, it must never wait for the simulation
                self.acked = max(self.acked, int(msg.get("n", 0)))
                self.acked_event.set()
                return
            handler = getattr(self, f"op_{op}", None) if op.isidentifier() else None
            if handler is None:
                raise ParameterError(f"unknown op {op!r}")
            await handler(msg)
        except BiasedMinError as exc:
            await self.error(exc)

    async def close(self) -> None:
        """The tab closed: stop its simulation (no task is left running)."""
        self.running = False
        if self.task is not None:
            self.task.cancel()
            try:
                await self.task
            except (asyncio.CancelledError, Exception):  # noqa: BLE001 - closing anyway
                pass
            self.task = None

    # ------------------------------------------------------------------ maps
    async def _set_map(self, choice: MapChoice) -> None:
        await self.close()
        self.map, self.net, self.solved = choice, None, False
        self.start, self.goals = None, []
        await self.send_map()

    async def op_hello(self, msg: dict) -> None:
        if self.map is None:
            self.map = await asyncio.to_thread(builtin_map, "paper_maze")
        await self.send_map()

    async def op_load(self, msg: dict) -> None:
        size = msg.get("size")
        choice = await asyncio.to_thread(builtin_map, msg.get("name"), None if size in (None, "") else size)
        await self._set_map(choice)

    async def op_upload(self, msg: dict) -> None:
        choice = await asyncio.to_thread(read_upload, msg.get("files"))
        await self._set_map(choice)

    async def op_blank(self, msg: dict) -> None:
        await self._set_map(blank_map(msg.get("rows"), msg.get("cols"), msg.get("connectivity", 8)))

    # ------------------------------------------------------------------ clicks
    async def op_start(self, msg: dict) -> None:
        cell = self.grid.check_cell(_cell(msg.get("cell"), "start"), "start")
        self.start = tuple(cell)
        await self.send("points", start=list(self.start), goals=[list(g) for g in self.goals])
        if self.solved:
            await self.op_solve({})

    async def op_goal(self, msg: dict) -> None:
        """Add a destination (or remove it when it is one already); a running network follows."""
        cell = tuple(self.grid.check_cell(_cell(msg.get("cell"), "destination"), "destination"))
        async with self.lock:
            if cell in self.goals:
                if self.net is not None:
                    if len(self.goals) == 1:
                        raise DestinationError("cannot remove the last destination while the network runs")
                    self.net.remove_destination([cell])
                self.goals.remove(cell)
            else:
                if self.net is not None:
                    self.net.add_destination([cell])
                self.goals.append(cell)
        await self.send("points", start=None if self.start is None else list(self.start),
                        goals=[list(g) for g in self.goals])
        if self.solved and self.goals:
            await self.op_solve({})

    async def op_edit(self, msg: dict) -> None:
        """Draw (``block``) or erase (``unblock``) walls; a running network re-converges around them."""
        action = msg.get("action")
        if action not in ("block", "unblock"):
            raise ParameterError(f"edit action must be 'block' or 'unblock', got {action!r}")
        cells = msg.get("cells")
        if not isinstance(cells, list) or len(cells) > 100_000:
            raise ParameterError("edit cells must be a list of [row, col] (at most 100,000)")
        g = self.grid
        rows, cols = g.shape
        want = action == "unblock"
        pick = [(r, c) for r, c in (_cell(x, "cell") for x in cells) if 0 <= r < rows and 0 <= c < cols]
        pick = sorted({(r, c) for r, c in pick if bool(g.free[r, c]) != want})
        if action == "block":
            pick = [p for p in pick if p != self.start and p not in self.goals]
        if not pick:
            return
        async with self.lock:
            free = g.free.copy()
            rr, cc = np.array(pick).T
            free[rr, cc] = want
            self.map.grid = GridMap(free, connectivity=g.connectivity, corner_cutting=g.corner_cutting,
                                    resolution=g.resolution, origin=g.origin)
            if self.net is not None:
                (self.net.unblock if want else self.net.block)(pick)
        await self.send("edit", action=action, cells=[list(p) for p in pick])
        if self.solved:
            await self.op_solve({})

    # ------------------------------------------------------------------ solve
    def _solve(self, all_paths: bool) -> tuple[dict, np.ndarray]:
        t0 = time.perf_counter()
        field = solve(self.grid, self.goals)
        length = field.distance(self.start)
        path = field.path(self.start) if math.isfinite(length) else []
        server_ms = (time.perf_counter() - t0) * 1e3
        res: dict[str, Any] = {"kind": "solve", "length": length if math.isfinite(length) else None,
                               "length_unit": self.map.unit, "path": _json_path(path),
                               "destination": list(path[-1]) if path else None, "start": list(self.start),
                               "server_ms": round(server_ms, 3)}
        if not path:
            res["note"] = "no destination is reachable from the start"
        if all_paths and path:
            ties = []
            for p in field.all_paths(self.start):
                ties.append(_json_path(p))
                if len(ties) >= MAX_TIES:
                    break
            res.update(ties=ties, ties_capped=len(ties) >= MAX_TIES)
        return res, np.asarray(field.distances, dtype=np.float32)

    async def op_solve(self, msg: dict) -> None:
        if self.start is None or not self.goals:
            raise DestinationError("place a start (mode start) and at least one destination (mode goal) first")
        async with self.lock:
            res, dist = await asyncio.to_thread(self._solve, bool(msg.get("all_paths", self.sim.get("ties"))))
        self.sim["ties"] = bool(msg.get("all_paths", self.sim.get("ties")))
        self.solved = True
        finite = dist[np.isfinite(dist)]
        vmax = float(finite.max()) if finite.size else 0.0
        await self._send_bytes(pack({"type": "field", "max": vmax}, dist.ravel()))
        await self.send("result", result=res)

    # ------------------------------------------------------------------ the wave
    def _new_net(self, msg: dict) -> Consensus:
        mode = msg.get("mode", "synchronous")
        if mode not in MODES:
            raise ParameterError(f"mode must be one of {', '.join(MODES)}, got {mode!r}")
        if not self.goals:
            raise DestinationError("place at least one destination (mode goal) before playing")
        eps = _number(msg, "eps", 0.01, 1e-9, 1e6)
        if mode == "continuous":
            return Consensus(self.grid, self.goals, eps=eps, mode="continuous")
        loss = _number(msg, "loss", 0.0, 0.0, 0.95)
        delay = int(_number(msg, "delay", 0, 0, 50))
        gap = 4 if mode == "asynchronous" else 1
        return Consensus(self.grid, self.goals, eps=eps, mode="discrete",
                         faults=Faults(max_gap=gap, loss=loss, max_delay=delay))

    def _frame(self) -> bytes:
        net = self.net
        x = net.states.astype(np.float32)
        x[net.cut_off] = np.nan  # cut off from every destination: no equilibrium, shown as such
        err = net.error()  # inf until the wave has reached every cell that can be reached
        head = {"type": "frame", "n": self.frames_sent + 1, "time": net.time, "round": net.round,
                "error": err if math.isfinite(err) else None, "dropped": self.dropped}
        return pack(head, x.ravel())

    async def op_play(self, msg: dict) -> None:
        if self.running:
            return
        async with self.lock:
            if self.net is None or msg.get("restart"):
                self.net = await asyncio.to_thread(self._new_net, msg)
                self.sim = {**self.sim, **{k: msg[k] for k in ("mode", "eps", "loss", "delay") if k in msg}}
            auto = msg.get("speed") is None  # auto: as many rounds per frame as keep MAX_FPS
            cont = self.net.mode == "continuous"  # the ODE may advance a fraction of eps per frame
            speed = 1.0 if auto else _number(msg, "speed", 1, 0.01 if cont else 1, 10_000)
            self.sim["speed"] = speed if cont else int(speed)
            self.sim["auto"] = auto
        self.running = True
        self.task = asyncio.create_task(self._loop())
        await self.send("status", running=True)

    async def op_pause(self, msg: dict) -> None:
        await self.close()
        await self.send("status", running=False)

    async def op_step(self, msg: dict) -> None:
        await self.close()
        async with self.lock:
            if self.net is None:
                self.net = await asyncio.to_thread(self._new_net, msg)
            frame = await asyncio.to_thread(self._advance, 1)
        await self._emit(frame)
        await self.send("status", running=False)

    async def op_reset(self, msg: dict) -> None:
        await self.close()
        self.net, self.frames_sent, self.acked, self.dropped = None, 0, 0, 0
        await self.send("status", running=False, reset=True)

    def _advance(self, rounds: float) -> bytes:
        """``rounds`` rounds, or ``rounds * eps`` of time for the ODE (fractions allowed there)."""
        if self.net.mode == "continuous":
            self.net.run(t_end=self.net.time + rounds * self.net.eps)
        else:
            self.net.run(rounds=int(rounds))
        return self._frame()

    async def _emit(self, frame: bytes) -> None:
        self.frames_sent += 1
        await self._send_bytes(frame)

    async def _loop(self) -> None:
        """Advance ``speed`` rounds (or ``speed * eps`` of time) per frame (auto: what keeps MAX_FPS);
        send a frame only while fewer than MAX_IN_FLIGHT are unacknowledged: a slow page gets the newest
        state, never a growing queue."""
        loop = asyncio.get_running_loop()
        try:
            while self.running:
                t0 = loop.time()
                async with self.lock:
                    k = self.sim["speed"]
                    t1 = loop.time()
                    work = asyncio.ensure_future(asyncio.to_thread(self._advance, k))
                    try:
                        frame = await asyncio.shield(work)
                    except asyncio.CancelledError:  # a thread cannot be stopped: let its rounds end first,
                        await work                   # so that nothing runs once close() returns
                        raise
                    if self.sim["auto"]:  # the wave crosses the map in ~4 s, within the frame's time budget
                        per_round = max(1e-6, (loop.time() - t1) / k)
                        watchable = math.ceil(sum(self.net.shape) / (4 * MAX_FPS))
                        fit = min(COMPUTE_SHARE / MAX_FPS / per_round, 2 * k, watchable)
                        cont = self.net.mode == "continuous"
                        self.sim["speed"] = max(0.01, fit) if cont else int(max(1, fit))
                if self.frames_sent - self.acked < MAX_IN_FLIGHT:
                    await self._emit(frame)
                    await asyncio.sleep(max(0.0, 1.0 / MAX_FPS - (loop.time() - t0)))
                else:  # the page is behind: this state is dropped (the next replaces it); give the page's
                    self.dropped += 1  # machine the CPU for a while rather than racing ahead
                    self.acked_event.clear()
                    try:
                        await asyncio.wait_for(self.acked_event.wait(), timeout=SLOW_PAGE_WAIT)
                    except TimeoutError:
                        pass
        except asyncio.CancelledError:
            raise
        except BiasedMinError as exc:
            self.running = False
            await self.error(exc)

    # ------------------------------------------------------------------ coverage
    def _cover(self, start: tuple[int, int]) -> dict:
        t0 = time.perf_counter()
        plan = cover(self.grid, start)
        m = {k: v for k, v in plan.metrics.items() if isinstance(v, (int, float, str)) and not isinstance(v, bool)}
        m = {k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in m.items()}
        return {"kind": "cover", "path": _json_path(plan.path), "metrics": m, "start": list(start),
                "server_ms": round((time.perf_counter() - t0) * 1e3, 3)}

    async def op_cover(self, msg: dict) -> None:
        start = msg.get("cell")
        start = self.start if start is None else _cell(start, "robot")
        if start is None:
            raise DestinationError("place the robot first (mode start, then click a free cell)")
        start = tuple(self.grid.check_cell(start, "robot"))
        await self.close()
        async with self.lock:
            res = await asyncio.to_thread(self._cover, start)
        await self.send("result", result=res)
