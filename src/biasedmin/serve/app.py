"""The ASGI application (Starlette) and the server (uvicorn): the page, its files and one WebSocket per tab.

Every HTTP request and WebSocket must carry the session token, as Jupyter's do: ``?token=...`` in the
address, or the cookie the page sets on its first authorised load; without it the answer is 403.
"""

from __future__ import annotations

import asyncio
import contextlib
import hmac
import json
import secrets
import socket
import sys
from importlib.resources import files
from typing import Any

from starlette.applications import Starlette
from starlette.responses import PlainTextResponse, Response
from starlette.routing import Route, WebSocketRoute
from starlette.websockets import WebSocket, WebSocketDisconnect

from ..errors import ParameterError
from .maps import UPLOAD_LIMIT, MapChoice
from .session import Session

__all__ = ["make_app", "bind", "run", "COOKIE"]

COOKIE = "biasedmin_token"
_STATIC = {"app.js": "text/javascript", "style.css": "text/css", "index.html": "text/html"}


def _static(name: str) -> bytes:
    return files("biasedmin.serve").joinpath("static", name).read_bytes()


class TokenGuard:
    """ASGI middleware: 403 for any HTTP request or WebSocket without the token (query or cookie)."""

    def __init__(self, app: Any, token: str) -> None:
        self.app, self.token = app, token

    def _ok(self, scope: dict) -> bool:
        from urllib.parse import parse_qs

        query = parse_qs(scope.get("query_string", b"").decode("latin-1"))
        given = query.get("token", [""])[0]
        if not given:
            for key, value in scope.get("headers", []):
                if key == b"cookie":
                    for part in value.decode("latin-1").split(";"):
                        name, _, val = part.strip().partition("=")
                        if name == COOKIE:
                            given = val
        return bool(given) and hmac.compare_digest(given.encode(), self.token.encode())

    async def __call__(self, scope: dict, receive: Any, send: Any) -> None:
        if scope["type"] in ("http", "websocket") and not self._ok(scope):
            if scope["type"] == "websocket":  # refused before accept: the handshake answers 403
                await send({"type": "websocket.close", "code": 1008})
                return
            await PlainTextResponse("403: this page needs the token printed by `biasedmin serve`",
                                    status_code=403)(scope, receive, send)
            return
        await self.app(scope, receive, send)


def make_app(token: str, initial: MapChoice | None = None) -> TokenGuard:
    """The application: ``/`` (the page), ``/static/<file>`` and the WebSocket ``/ws``, behind the token.

    Examples
    --------
    >>> from biasedmin.serve.app import make_app
    >>> app = make_app("secret")
    >>> type(app).__name__
    'TokenGuard'
    """
    async def index(request: Any) -> Response:
        html = _static("index.html").decode().replace("{{TOKEN}}", token).replace("{{UPLOAD_LIMIT}}", str(UPLOAD_LIMIT))
        resp = Response(html, media_type="text/html")
        resp.set_cookie(COOKIE, token, httponly=True, samesite="strict")
        return resp

    async def static(request: Any) -> Response:
        name = request.path_params["name"]
        if name not in _STATIC:  # a fixed set of package files: never a path from the request
            return PlainTextResponse("not found", status_code=404)
        return Response(_static(name), media_type=_STATIC[name])

    async def ws(websocket: WebSocket) -> None:
        await websocket.accept()
        session = Session(websocket.send_text, websocket.send_bytes, initial)
        try:
            while True:
                text = await websocket.receive_text()
                try:
                    msg = json.loads(text)
                except ValueError:
                    await session.send("error", message="ParameterError: a message must be JSON text")
                    continue
                if isinstance(msg, dict) and msg.get("op") == "ack":
                    await session.handle(msg)
                else:  # one message at a time per tab, but never blocking the receive loop for acks
                    await _serial(session, msg)
        except (WebSocketDisconnect, RuntimeError):
            pass
        finally:
            await session.close()  # a closed tab stops its simulation

    async def favicon(request: Any) -> Response:
        return Response(status_code=204)

    return TokenGuard(Starlette(routes=[Route("/", index), Route("/static/{name}", static),
                                        Route("/favicon.ico", favicon),
                                        WebSocketRoute("/ws", ws)]), token)


async def _serial(session: Session, msg: Any) -> None:
    """Run one message; the simulation loop is its own task, so play returns at once."""
    try:
        await session.handle(msg)
    except asyncio.CancelledError:
        raise
    except Exception as exc:  # noqa: BLE001 - an unexpected failure is reported; the server goes on
        await session.send("error", message=f"internal error ({type(exc).__name__}): {exc}")


def bind(host: str, port: int) -> socket.socket:
    """A listening socket on ``host:port`` (port 0: a free one); ParameterError when it cannot be bound."""
    if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
        raise ParameterError(f"--port must be an integer in 0..65535 (0: a free port), got {port!r}")
    try:
        infos = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM)
    except socket.gaierror as exc:
        raise ParameterError(f"--host {host!r} is not an address of this machine ({exc.strerror})") from None
    family, _, _, _, addr = infos[0]
    sock = socket.socket(family, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind(addr)
    except OSError as exc:
        sock.close()
        raise ParameterError(f"cannot listen on {host}:{port} ({exc.strerror}); pass another --port "
                             "(0 picks a free one)") from None
    sock.listen(128)
    sock.set_inheritable(True)
    return sock


def run(sock: socket.socket, token: str, initial: MapChoice | None = None) -> None:
    """Serve on ``sock`` until interrupted."""
    import uvicorn

    config = uvicorn.Config(make_app(token, initial), log_level="warning", ws_max_size=UPLOAD_LIMIT * 2,
                            ws="websockets-sansio", lifespan="off")
    server = uvicorn.Server(config)
    with contextlib.suppress(KeyboardInterrupt):
        server.run(sockets=[sock])
    sys.stdout.flush()


def new_token() -> str:
    """A random token of 48 hex digits."""
    return secrets.token_hex(24)
