"""``bm.solve_many``: many independent solves of one model (start/goal pairs, MovingAI scenarios), in one call.

Every problem is a ``bm.solve`` of its own (the same destinations give the same distances, bit for bit). With
one source per problem only what users ask of such batches comes back, the lengths (and paths on request),
and each search stops at its source. Without sources the fields come one at a time, solved when asked for
(:class:`FieldSequence`), unless ``keep_fields=True`` asks for all of them in memory at once.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import _progress
from ._sigint import guard
from ._validation import check_model, node_index, validate
from .engines import Engine, get_engine
from .errors import BiasedMinError, ParameterError
from .field import DistanceField
from .graph import Graph
from .grid import GridMap
from .solve import METHODS

__all__ = ["solve_many", "ManyResult", "FieldSequence"]


@dataclass
class ManyResult:
    """What :func:`solve_many` returns with ``sources``: one length (and path) per problem, in order.

    Attributes
    ----------
    lengths : numpy.ndarray
        float64, the distance from each problem's source to its nearest destination (inf: none reachable).
    paths : list of lists, or None
        With ``paths=True``: each problem's shortest path, source first, as ``DistanceField.path`` gives it
        (node ids, labels, or (row, col) cells); ``[]`` where no destination is reachable.
    backend : str
    info : dict
        What the engine measured: ``updates``, ``explored`` (states touched by the stopped searches),
        ``whole_fields`` (problems solved whole instead); on Dask also ``workers``, ``slots`` (their threads),
        ``chunks``, ``seconds``, ``scattered`` (whether this call sent the map: a later call with the same
        client reuses it), ``scatter_seconds``, ``task_seconds``, ``worker_cpu_seconds`` (per worker, its
        tasks' threads), ``worker_process_cpu_seconds`` (the whole worker meanwhile), ``slot_cpu_seconds`` and
        ``slot_explored`` (per slot: CPU and cells touched, whole fields counted whole: its share of the work)
        and ``page_faults`` (in the tasks).
    """

    lengths: np.ndarray
    paths: list[list] | None = None
    backend: str = "numba"
    info: dict[str, Any] = field(default_factory=dict)

    def __len__(self) -> int:
        return int(self.lengths.shape[0])


class FieldSequence(Sequence):
    """The fields of :func:`solve_many` without sources, each solved when it is asked for (never all in memory).

    ``fields[k]`` solves problem ``k``; iterating solves them in order, a block at a time (one problem on
    ``numba``; a few per worker's share on Dask), so that at most one block of fields is held besides the
    ones the caller keeps.
    """

    def __init__(self, model: Any, leaders: list[np.ndarray], engine: Engine, block: int) -> None:
        self._model, self._leaders, self._engine, self._block = model, leaders, engine, block

    def __len__(self) -> int:
        return len(self._leaders)

    def __getitem__(self, k: Any) -> Any:
        if isinstance(k, slice):
            return [self[i] for i in range(*k.indices(len(self)))]
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)):
            raise TypeError(f"FieldSequence indices must be integers or slices, not {type(k).__name__}")
        i = int(k) + (len(self) if k < 0 else 0)
        if not 0 <= i < len(self):
            raise IndexError(f"problem {int(k)} out of range: {len(self)} problems")
        return self._solve([i])[0]

    def __iter__(self) -> Iterator[DistanceField]:
        for start in range(0, len(self), self._block):
            yield from self._solve(list(range(start, min(len(self), start + self._block))))

    def _solve(self, idx: list[int]) -> list[DistanceField]:
        res = self._engine.batch(self._model, [self._leaders[i] for i in idx], None)
        return [_field(self._model, x, self._leaders[i], self._engine) for i, x in zip(idx, res.states or [],
                                                                                       strict=True)]


@guard
def solve_many(
    model: Any,
    destination_sets: Sequence[Any],
    *,
    sources: Sequence[Any] | None = None,
    method: str = "auto",
    backend: str | Engine = "numba",
    backend_options: Mapping[str, Any] | None = None,
    progress: Callable[[int, int], None] | None = None,
    paths: bool = False,
    keep_fields: bool = False,
) -> ManyResult | FieldSequence | list[DistanceField]:
    """Independent solves of one model: problem ``k`` has the destinations ``destination_sets[k]``.

    Every set and source is validated (as by :func:`~biasedmin.solve`) before any work; an error names the
    problem's index.

    Parameters
    ----------
    model : Graph or GridMap
    destination_sets : sequence
        One destination set per problem, each anything ``bm.solve`` takes as ``destinations``.
    sources : sequence, optional
        One source per problem (e.g. MovingAI start cells): then only its length (and path) is returned, and
        each search stops as soon as its source is final (a short problem on a big map costs what it explores).
    method : {"auto", "event"}
        The exact event method (the other methods of ``bm.solve`` reach the same distances more slowly).
    backend : {"numba", "dask"} or Engine
        ``"numba"``: the problems one after another in this process. ``"dask"``: the model is sent to every
        worker (once per client: later calls reuse it) and a chunk of problems goes to each task slot (a
        worker's thread; solved by the numba kernels, which release the GIL).
    backend_options : mapping, optional
        Options of the engine (``dask``: ``client``, an existing Client or scheduler address; without one the
        call starts a LocalCluster of one worker in this process with a thread per core, Dask's profiler off:
        see :func:`~biasedmin.engines.dask.cluster.local_cluster`, which also starts worker processes).
    progress : callable, optional
        Called as ``progress(done, total)`` as problems finish (by chunk on Dask).
    paths : bool
        With ``sources``: also return each problem's shortest path.
    keep_fields : bool
        Without ``sources``: solve every field now and return them as a list (memory: one state per node per
        problem); by default a :class:`FieldSequence` solves each when it is asked for.

    Returns
    -------
    ManyResult
        With ``sources``.
    FieldSequence or list of DistanceField
        Without (a list with ``keep_fields=True``).

    Examples
    --------
    >>> import biasedmin as bm, numpy as np
    >>> grid = bm.GridMap(np.array([[1, 1, 1], [1, 0, 1], [1, 1, 1]], bool))  # a pillar in the middle
    >>> res = bm.solve_many(grid, [(0, 0), [(2, 2), (2, 0)], (0, 2)], sources=[(2, 2), (0, 0), (1, 2)],
    ...                     paths=True)
    >>> res.lengths.tolist()  # around the pillar; down to (2, 0); one step
    [4.0, 2.0, 1.0]
    >>> res.paths[1]
    [(0, 0), (1, 0), (2, 0)]
    >>> fields = bm.solve_many(grid, [(0, 0), (2, 2)])  # lazy: each field solved when asked for
    >>> len(fields), float(fields[1].distances[0, 0])
    (2, 4.0)
    """
    if method not in METHODS:
        raise ParameterError(f"unknown method {method!r}; choose one of {METHODS}")
    if backend_options is not None and not isinstance(backend_options, Mapping):
        raise ParameterError(f"backend_options must be a mapping of engine keyword arguments, got "
                             f"{type(backend_options).__name__}")
    model, leaders = _destination_sets(model, destination_sets)
    srcs = None if sources is None else _sources(model, sources, len(leaders))
    if paths and srcs is None:
        raise ParameterError("paths=True needs sources (one per destination set): a path starts at a source")
    if keep_fields and srcs is not None:
        raise ParameterError("keep_fields=True goes without sources (with sources only lengths and paths are kept)")
    if progress is not None and not callable(progress):
        raise ParameterError(f"progress must be a callable progress(done, total), got {type(progress).__name__}")
    engine = get_engine(backend, backend_options)
    engine.check("batch", model, "event" if method == "auto" else method)
    if srcs is None and not keep_fields:
        if backend == "dask" and not (backend_options or {}).get("client"):  # each block would start a cluster
            raise ParameterError("lazy fields on backend 'dask' need a running cluster: give backend_options="
                                 "{'client': ...}, or keep_fields=True (one LocalCluster for the whole batch)")
        return FieldSequence(model, leaders, engine, 1 if engine.name == "numba" else 16)
    n = len(leaders)
    with _progress.task("solving problems", total=n) as t:
        def tick(done: int) -> None:
            t.update(done)
            if progress is not None:
                progress(done, n)

        res = engine.batch(model, leaders, srcs, paths=paths, progress=tick) if n else None
    if srcs is None:
        return [_field(model, x, lead, engine) for x, lead in zip(res.states if res else [], leaders, strict=True)]
    lengths = res.lengths if res is not None else np.empty(0)
    out = None if not paths else [_keys(model, p) for p in (res.paths if res is not None else [])]
    return ManyResult(lengths, out, backend=engine.name, info=dict(res.info) if res is not None else {})


def _destination_sets(model: Any, destination_sets: Any) -> tuple[Any, list[np.ndarray]]:
    """Every set through :func:`~biasedmin._validation.validate`, as flat leader indices; errors name the set."""
    if isinstance(destination_sets, (str, bytes)) or not isinstance(destination_sets, (Sequence, np.ndarray)):
        raise ParameterError(f"destination_sets must be a sequence of destination sets (one per problem), got "
                             f"{type(destination_sets).__name__}")
    model = check_model(model)
    one_each = _plain_cells(model, destination_sets)
    if one_each is not None:
        return model, [np.array([i], dtype=np.int64) for i in one_each.tolist()]
    leaders = []
    for k, dest in enumerate(destination_sets):
        lead = _cells_quick(model, dest)
        if lead is None:
            try:
                model, mask = validate(model, dest)
            except BiasedMinError as exc:
                raise type(exc)(f"destination set {k}: {exc}") from None
            lead = np.flatnonzero(mask).astype(np.int64)
        leaders.append(lead)
    return model, leaders


def _cells_quick(model: Any, dest: Any) -> np.ndarray | None:
    """The common set, one (row, col) cell of a 2-D grid or a few of them (a scenario's goal), as sorted flat
    indices by the one cell check, without a mask of the whole map (which cost 57 us a problem on 512^2
    maps: in series before a Dask batch starts); None for anything else or anything wrong: then
    :func:`validate` takes it, and names the error."""
    if not isinstance(model, GridMap) or model.ndim != 2:
        return None
    cells = [dest] if type(dest) is tuple and len(dest) == 2 else dest
    if not (type(cells) is list and 0 < len(cells) <= 256
            and all(type(d) is tuple and len(d) == 2 and type(d[0]) is int and type(d[1]) is int for d in cells)):
        return None
    try:
        idx = [model.state_index(model.check_cell(d, "destination")) for d in cells]
    except BiasedMinError:
        return None
    return np.unique(np.array(idx, dtype=np.int64))


def _plain_cells(model: Any, items: Any) -> np.ndarray | None:
    """Flat indices of ``items`` when every one is a (row, col) tuple of plain ints of a 2-D grid, inside it and
    free (a scenario's goals or starts: checked at once, 1 us a problem instead of 10); None otherwise, when
    the problems go one by one and the first wrong one is named."""
    if not isinstance(model, GridMap) or model.ndim != 2 or not isinstance(items, list) or not items:
        return None
    if not all(type(d) is tuple and len(d) == 2 and type(d[0]) is int and type(d[1]) is int for d in items):
        return None
    try:
        rc = np.array(items, dtype=np.int64)
    except OverflowError:
        return None
    rows, cols = model.shape
    r, c = rc[:, 0], rc[:, 1]
    if not ((r >= 0) & (r < rows) & (c >= 0) & (c < cols)).all():
        return None
    idx = r * cols + c
    return idx if model.free.ravel()[idx].all() else None


def _sources(model: Any, sources: Any, n: int) -> np.ndarray:
    if isinstance(sources, (str, bytes)) or not isinstance(sources, (Sequence, np.ndarray)):
        raise ParameterError(f"sources must be a sequence (one source per destination set), got "
                             f"{type(sources).__name__}")
    if len(sources) != n:
        raise ParameterError(f"sources has {len(sources)} entries for {n} destination sets: give one per set")
    checked = _plain_cells(model, sources)
    if checked is not None:
        return checked
    return np.array([node_index(model, s, f"source of problem {k}") for k, s in enumerate(sources)], dtype=np.int64)


def _field(model: Any, x: np.ndarray, lead: np.ndarray, engine: Engine) -> DistanceField:
    mask = np.zeros(model.n_states, dtype=bool)
    mask[lead] = True
    return DistanceField(model, x, mask, method="event", backend=engine.name, engine=engine)


def _keys(model: Any, path: np.ndarray) -> list:
    """Flat indices as the nodes ``DistanceField.path`` returns: ids, labels, or (row, col) cells."""
    if isinstance(model, Graph):
        labels = model.labels
        return path.tolist() if labels is None else [labels[i] for i in path.tolist()]
    cols = model.shape[1]
    return [divmod(i, cols) for i in path.tolist()]
