"""``biasedmin serve``: a local web page to watch the consensus happen.

Draw or load a map, click a start and destinations, solve (distance field, shortest path, length), play the
BMC wave (the paper's ODE or discrete rounds) streamed as binary frames over a WebSocket, edit walls and
destinations while it runs, and run a coverage plan. The page (HTML, CSS, JavaScript) is package data;
no CDN, no build step.

serve            start the server (what the command runs)
make_app         the ASGI application behind the token (for embedding or tests)
read_upload      an uploaded map (bytes the page sent) read with the CLI's readers
builtin_map      the built-in maps of the page (paper_maze, floor_plan, maze)

Examples
--------
>>> from biasedmin.serve import builtin_map
>>> builtin_map("maze", size=21).grid.shape
(21, 21)
"""

from __future__ import annotations

from .app import bind, make_app, new_token, run
from .maps import BUILTINS, UPLOAD_LIMIT, MapChoice, blank_map, builtin_map, read_upload

__all__ = ["serve", "make_app", "read_upload", "builtin_map", "blank_map", "MapChoice", "BUILTINS", "UPLOAD_LIMIT",
           "LOOPBACK"]

#: Addresses that only this machine reaches; any other ``host`` is served with a warning.
LOOPBACK = ("127.0.0.1", "localhost", "::1")


def serve(initial: MapChoice | None = None, host: str = "127.0.0.1", port: int = 8765, open_browser: bool = True,
          token: str | None = None, say=print) -> None:
    """Serve the page on ``host:port`` until Ctrl-C; print one line with its address and token.

    Parameters
    ----------
    initial : MapChoice, optional
        The map every new tab shows first (default: the paper's maze).
    host, port : str, int
        Where to listen; port 0 picks a free port. Loopback by default.
    open_browser : bool
        Open the page in the default browser.
    token : str, optional
        The token every request must carry (default: a random one).
    say : callable
        Prints the one line (and the warning for a non-loopback host).

    Examples
    --------
    >>> from biasedmin.serve import serve   # doctest: +SKIP
    >>> serve(port=0, open_browser=False)   # doctest: +SKIP
    biasedmin serving at http://127.0.0.1:41235/?token=...
    """
    token = token or new_token()
    sock = bind(host, port)
    real_port = sock.getsockname()[1]
    shown = f"[{host}]" if ":" in host else host
    url = f"http://{shown}:{real_port}/?token={token}"
    if host not in LOOPBACK:
        say(f"warning: serving on {host}, reachable from other machines; anyone with the token can use it")
    say(f"biasedmin serving at {url}")
    if open_browser:
        import threading
        import webbrowser

        threading.Timer(0.5, webbrowser.open, args=(url,)).start()
    run(sock, token, initial)
