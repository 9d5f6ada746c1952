"""Writers: distance fields (.npy), paths (JSON / CSV). Each write is atomic (temp file + rename).

Like the command line, a writer refuses an existing file unless ``force=True`` and never writes over one
of its ``inputs`` (the files the result was computed from), ``force`` or not.
"""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .._output import atomic_output, check_output
from ..errors import OutputError

__all__ = ["write_distances", "write_path", "atomic_write"]


PATH_SUFFIXES = (".json", ".csv", ".tsv")


def atomic_write(path: str | Path, data: bytes, inputs: Iterable[str | Path] = (), *, force: bool = False,
                 suffixes: Iterable[str] | None = None) -> Path:
    """Write ``data`` to ``path`` atomically (temporary file beside it + :func:`os.replace`).

    A reader never sees a half-written file. Raises :class:`~biasedmin.OutputError` when ``path`` exists
    and ``force`` is False, when it is one of ``inputs`` (even with ``force``) or does not end in one of
    ``suffixes`` (when given); see :func:`biasedmin._output.check_output`.
    """
    try:
        with atomic_output(path, force=force, inputs=inputs, suffixes=suffixes) as tmp:
            tmp.write_bytes(data)
    except OSError as exc:
        raise OutputError(f"cannot write {path}: {exc.strerror}") from None
    return Path(path)


def write_distances(path: str | Path, distances: Any, inputs: Iterable[str | Path] = (), *,
                    force: bool = False) -> Path:
    """Save a distance field (``field.distances``, any shape) as a ``.npy`` file, atomically.

    An existing ``path`` is replaced only with ``force=True``; one of ``inputs`` never (OutputError).

    Examples
    --------
    >>> import numpy as np, os, tempfile, biasedmin as bm
    >>> f = os.path.join(tempfile.mkdtemp(), "d.npy")
    >>> _ = bm.io.write_distances(f, np.array([[0.0, 1.0], [np.inf, 2.0]]))
    >>> np.load(f).tolist()
    [[0.0, 1.0], [inf, 2.0]]
    """
    check_output(path, force=force, inputs=inputs, suffixes=(".npy",), what="distances")
    buf = io.BytesIO()
    try:
        np.save(buf, np.asarray(distances, dtype=np.float64), allow_pickle=False)
    except (TypeError, ValueError) as exc:
        raise OutputError(f"distances must be an array of numbers ({exc}); nothing written to {path}") from None
    return atomic_write(path, buf.getvalue(), inputs, force=force, suffixes=(".npy",))


def write_path(path: str | Path, nodes: Sequence[Any], length: float | None = None,
               inputs: Iterable[str | Path] = (), world: Any = None, *, force: bool = False) -> Path:
    """Save a path (node ids, string labels or (row, col) cells) as JSON or CSV, chosen by the suffix, atomically.

    An existing ``path`` is replaced only with ``force=True``; one of ``inputs`` never (OutputError).

    JSON: ``{"length": ..., "path": [[r, c], ...]}`` (plus ``"world"`` when given: (x, y) per cell).
    CSV: a header (``node`` or ``row,col`` [``,x,y``]) and one line per step.

    Examples
    --------
    >>> import os, tempfile, biasedmin as bm
    >>> f = os.path.join(tempfile.mkdtemp(), "p.csv")
    >>> _ = bm.io.write_path(f, [(0, 0), (1, 1)])
    >>> open(f).read().split()
    ['row,col', '0,0', '1,1']
    """
    p = check_output(path, force=force, inputs=inputs, suffixes=PATH_SUFFIXES, what="path")
    try:
        # node ids, (row, col) cells, or the labels of a graph from networkx (strings kept as they are)
        items = [list(map(int, n)) if isinstance(n, (tuple, list, np.ndarray)) else n if isinstance(n, str)
                 else int(n) for n in nodes]
    except (TypeError, ValueError) as exc:
        raise OutputError(f"a path is node ids, string labels or (row, col) cells ({exc}); nothing written to "
                          f"{path}") from None
    xy = None if world is None else np.asarray(world, dtype=float).tolist()
    suffix = p.suffix.lower()
    if suffix == ".json":
        obj: dict[str, Any] = {"length": None if length is None else float(length), "path": items}
        if xy is not None:
            obj["world"] = xy
        data = (json.dumps(obj) + "\n").encode()
    elif suffix in (".csv", ".tsv"):
        sio = io.StringIO()
        wr = csv.writer(sio, delimiter="\t" if suffix == ".tsv" else ",", lineterminator="\n")
        cells = bool(items) and isinstance(items[0], list)
        wr.writerow((["row", "col"] if cells else ["node"]) + (["x", "y"] if xy is not None else []))
        for k, it in enumerate(items):
            wr.writerow((it if cells else [it]) + (xy[k] if xy is not None else []))
        data = sio.getvalue().encode()
    else:  # pragma: no cover - check_output refused other suffixes
        raise OutputError(f"{p}: unsupported path format {p.suffix!r}")
    return atomic_write(p, data, inputs, force=force, suffixes=PATH_SUFFIXES)
