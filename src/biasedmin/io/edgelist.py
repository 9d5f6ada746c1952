"""Edge-list files: one edge per line, ``u v [w]``, whitespace or comma separated, ``#`` comments."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import GraphError, MapFormatError
from ..graph import Graph


def read_edgelist(path: str | Path, directed: bool = False, n_nodes: int | None = None) -> Graph:
    """Read a graph from an edge-list text file.

    Each non-empty line that is not a ``#`` comment holds ``u v`` or ``u v w`` (integers ``u``, ``v`` >= 0,
    weight > 0, default 1), separated by spaces, tabs or commas.

    Examples
    --------
    >>> import tempfile, os, biasedmin as bm
    >>> p = os.path.join(tempfile.mkdtemp(), "g.txt")
    >>> _ = open(p, "w").write("# u v w\\n0 1 2.5\\n1,2,1\\n")
    >>> bm.io.read_edgelist(p).n_edges
    2
    """
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise MapFormatError(f"cannot read edge list: {exc.strerror}", path) from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise MapFormatError("not a text file (cannot decode as UTF-8)", path) from None
    us: list[int] = []
    vs: list[int] = []
    ws: list[float] = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        body = line.split("#", 1)[0].strip()
        if not body:
            continue
        parts = body.replace(",", " ").split()
        if len(parts) not in (2, 3):
            raise MapFormatError(f"expected 'u v' or 'u v w', got {len(parts)} fields: {body!r}", path, lineno)
        try:
            u, v = int(parts[0]), int(parts[1])
        except ValueError:
            raise MapFormatError(f"node ids must be integers, got {parts[0]!r} {parts[1]!r}", path, lineno) from None
        try:
            w = float(parts[2]) if len(parts) == 3 else 1.0
        except ValueError:
            raise MapFormatError(f"weight must be a number, got {parts[2]!r} (edge {u} {v})", path, lineno) from None
        if u < 0 or v < 0:
            raise MapFormatError(f"node ids must be >= 0, got {u} {v}", path, lineno)
        if not np.isfinite(w) or w <= 0:
            raise MapFormatError(f"weight must be finite and > 0, got {parts[2]} (edge {u} {v})", path, lineno)
        us.append(u)
        vs.append(v)
        ws.append(w)
    if not us:
        raise MapFormatError("no edges in file", path)
    try:
        return Graph.from_edges(us, vs, ws, n_nodes=n_nodes, directed=directed)
    except GraphError as exc:
        raise MapFormatError(str(exc), path) from None
