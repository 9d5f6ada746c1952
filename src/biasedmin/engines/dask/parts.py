"""Worker-side pieces of the Dask engine: one *part* (a grid tile or a graph partition) and its halo.

Every part has a local index space ``own cells/nodes + ghosts`` (for a tile: the tile plus a one-cell ring
holding the neighbouring tiles' boundary states). A round runs the shared numba kernel
:func:`~biasedmin.engines.numba.csr_event.event_relax` on the part with every ghost whose state dropped pushed as a
source with its own value (a multi-source event relax from a previous fixed point: exact per part), then
reports the states its readers need. Nothing here talks to Dask; these functions are what the tasks run.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ...grid import DIRECTIONS, GridMap
from ..numba import _common as K
from ..numba.csr_event import event_relax
from ..numba.topology import Topology, topology

_EMPTY_U8 = np.zeros(0, dtype=np.uint8)
_NO_OFFS = np.zeros(8, dtype=np.int64)
_NO_COSTS = np.zeros(8, dtype=np.float64)

#: the eight neighbouring tiles (da, db), in DIRECTIONS order
TILE_DIRS = tuple((int(d[0]), int(d[1])) for d in DIRECTIONS)


@dataclass
class PartStatic:
    """What a part needs every round; built once per part on a worker and kept there."""

    pid: Any
    n_local: int
    topo_rev: Topology            # who reads whom (event relax)
    topo_fwd: Topology            # whom each node reads (parent tracing)
    leaders: np.ndarray           # local ids of leaders (int64)
    recv: dict                    # source part -> local ghost ids, in the sender's order
    send: dict                    # reader part -> local own ids whose states it needs
    stop: np.ndarray              # bool: ghost or leader (where a local trace stops)
    is_leader: np.ndarray         # bool
    input_bytes: int = 0          # bytes of map/graph data this part was built from (memory bound check)
    extra: dict = field(default_factory=dict)


@dataclass
class PartState:
    """A part's states after a round (stays on its worker; only :class:`Boundary` moves)."""

    x: np.ndarray
    sent: dict                    # reader part -> states last sent
    changed: dict = field(default_factory=dict)   # reader part -> states that dropped this round
    updates: int = 0              # state decreases inside the part this round
    ghost_in: int = 0             # ghosts whose state dropped on entry (pushed as sources)
    seconds: float = 0.0          # time the round's task spent computing


@dataclass
class Boundary:
    """The states a part sends to its readers, and what changed (drives the next round)."""

    pid: Any
    values: dict                  # reader part -> states
    changed: dict                 # reader part -> number of states that dropped since last round
    updates: int
    nbytes: int
    ghost_in: int                 # ghosts whose state dropped on entry (sources pushed this round)
    seconds: float = 0.0


# ----------------------------------------------------------------------------- grid tiles
def _ring_slices(h: int, w: int, da: int, db: int, ring: bool) -> tuple[slice, slice]:
    """Rows/cols (in extended-tile coordinates) of the ring strip (``ring``) or own boundary strip
    facing the neighbour in direction (da, db)."""
    def one(d: int, n: int) -> slice:
        if d == 0:
            return slice(1, n + 1)
        if ring:
            return slice(0, 1) if d < 0 else slice(n + 1, n + 2)
        return slice(1, 2) if d < 0 else slice(n, n + 1)

    return one(da, h), one(db, w)


def grid_tile_static(pid: tuple[int, int], window: Any, rows: tuple[int, int], cols: tuple[int, int],
                     shape: tuple[int, int], neighbours: list, connectivity: int, corner_cutting: bool,
                     resolution: float, leader_cells: np.ndarray) -> PartStatic:
    """Build a tile's static data from its window of the free mask (the tile plus a one-cell ring).

    ``window`` is a bool array covering rows ``r0-1 .. r1`` and cols ``c0-1 .. c1`` clipped to the map, or
    ``("zarr", array)`` to read exactly that window from a Zarr array (so no task ever holds more than its
    tile and halo). The legal moves of the tile's cells are computed from this window, so the
    corner rule of the full map holds across tile borders.
    """
    (r0, r1), (c0, c1) = rows, cols
    h, w = r1 - r0, c1 - c0
    er0, er1, ec0, ec1 = max(r0 - 1, 0), min(r1 + 1, shape[0]), max(c0 - 1, 0), min(c1 + 1, shape[1])
    if isinstance(window, tuple) and window and window[0] == "zarr":
        window = window[1][er0:er1, ec0:ec1]
    win = np.asarray(window)
    if win.shape != (er1 - er0, ec1 - ec0):
        raise ValueError(f"tile {pid}: window has shape {win.shape}, expected {(er1 - er0, ec1 - ec0)}")
    ext = np.zeros((h + 2, w + 2), dtype=bool)   # outside the map = obstacle
    ext[er0 - (r0 - 1):er1 - (r0 - 1), ec0 - (c0 - 1):ec1 - (c0 - 1)] = win != 0
    local = GridMap(ext, connectivity=connectivity, corner_cutting=corner_cutting, resolution=resolution)
    moves = np.array(local.moves, dtype=np.uint8)
    interior = np.zeros((h + 2, w + 2), dtype=bool)
    interior[1:-1, 1:-1] = True
    # ring cells are sources only: keep their moves into the tile (the reverse of the tile's moves out)
    pad = np.zeros((h + 4, w + 4), dtype=bool)
    pad[1:-1, 1:-1] = interior
    for k, (dr, dc) in enumerate(TILE_DIRS):
        into = pad[1 + dr:1 + dr + h + 2, 1 + dc:1 + dc + w + 2]
        clear = ~interior & ~into
        moves[clear] &= np.uint8(0xFF ^ (1 << k))
    topo = topology(local)._replace(moves=moves.ravel())
    n_local = (h + 2) * (w + 2)
    ids = np.arange(n_local, dtype=np.int64).reshape(h + 2, w + 2)
    recv, send = {}, {}
    for da, db in neighbours:
        q = (pid[0] + da, pid[1] + db)
        rs, cs = _ring_slices(h, w, da, db, ring=True)
        recv[q] = ids[rs, cs].ravel().copy()
        rs, cs = _ring_slices(h, w, da, db, ring=False)
        send[q] = ids[rs, cs].ravel().copy()
    lead = np.asarray(leader_cells, dtype=np.int64).reshape(-1, 2)
    lead_local = ((lead[:, 0] - r0 + 1) * (w + 2) + (lead[:, 1] - c0 + 1)).astype(np.int64)
    is_leader = np.zeros(n_local, dtype=bool)
    is_leader[lead_local] = True
    stop = ~interior.ravel() | is_leader
    return PartStatic(pid, n_local, topo, topo, lead_local, recv, send, stop, is_leader,
                      input_bytes=int(win.nbytes), extra={"rows": rows, "cols": cols, "h": h, "w": w})


def tile_interior(state: PartState | None, static_hw: tuple[int, int]) -> np.ndarray:
    """The tile's own states as an (h, w) array (inf if the tile was never reached)."""
    h, w = static_hw
    if state is None:
        return np.full((h, w), np.inf)
    return state.x.reshape(h + 2, w + 2)[1:-1, 1:-1].copy()


def write_tile_zarr(state: PartState | None, hw: tuple[int, int], arr: Any, rows: tuple, cols: tuple) -> int:
    """Write a tile's own states into its (chunk-aligned) region of a Zarr array; returns bytes written."""
    block = tile_interior(state, hw)
    arr[rows[0]:rows[1], cols[0]:cols[1]] = block
    return int(block.nbytes)


# ----------------------------------------------------------------------------- graph partitions
def graph_part_static(pid: int, gid: np.ndarray, n_own: int, fwd: tuple, rev: tuple, leaders_local: np.ndarray,
                      recv: dict, send: dict) -> PartStatic:
    """A graph partition: local ids ``0..n_own-1`` are its nodes, the rest ghosts (nodes it reads)."""
    n_local = gid.shape[0]
    t_f = Topology(False, fwd[0], fwd[1], fwd[2], _EMPTY_U8, _NO_OFFS, _NO_COSTS)
    t_r = Topology(False, rev[0], rev[1], rev[2], _EMPTY_U8, _NO_OFFS, _NO_COSTS)
    is_leader = np.zeros(n_local, dtype=bool)
    is_leader[leaders_local] = True
    stop = is_leader.copy()
    stop[n_own:] = True
    nbytes = sum(a.nbytes for a in (*fwd, *rev, gid))
    return PartStatic(pid, n_local, t_r, t_f, np.asarray(leaders_local, np.int64), recv, send, stop, is_leader,
                      input_bytes=int(nbytes), extra={"gid": gid, "n_own": n_own})


def part_own_values(state: PartState | None, n_own: int) -> np.ndarray:
    if state is None:
        return np.full(n_own, np.inf)
    return state.x[:n_own].copy()


# ----------------------------------------------------------------------------- the round (grids and graphs)
def relax(state: PartState | None, static: PartStatic, incoming: list) -> PartState:
    """One round on one part: take the sources' boundary states as fixed ghost values, relax to the
    part's fixed point (exact multi-source event relax), and keep what to send next.

    ``incoming`` is a list of :class:`Boundary` objects of the parts this one reads from (the latest of
    each; stale ones are harmless because states only decrease).
    """
    t0 = time.perf_counter()
    if state is None:
        x = np.full(static.n_local, np.inf)
        x[static.leaders] = 0.0
        sources = [static.leaders]
        sent = {q: np.full(ids.shape[0], np.inf) for q, ids in static.send.items()}
    else:
        x = state.x.copy()   # never mutate a task input: Dask may reuse or recompute it
        sources = []
        sent = state.sent
    n_in = 0
    for bnd in incoming:
        vals = bnd.values.get(static.pid)
        if vals is None:
            continue
        slots = static.recv[bnd.pid]
        better = vals < x[slots]
        if better.any():
            idx = slots[better]
            x[idx] = vals[better]
            sources.append(idx)
            n_in += idx.shape[0]
    src = np.concatenate(sources) if sources else np.zeros(0, np.int64)
    updates = event_relax(x, src.astype(np.int64), *static.topo_rev) if src.size else 0
    out = {q: x[ids] for q, ids in static.send.items()}
    changed = {q: int(np.count_nonzero(out[q] < sent[q])) for q in out}
    return PartState(x, out, changed, int(updates), int(n_in), time.perf_counter() - t0)


def boundary(state: PartState, pid: Any) -> Boundary:
    """The small object that leaves a part after a round."""
    changed = {q: c for q, c in state.changed.items() if c}
    values = state.sent
    nbytes = int(sum(v.nbytes for v in values.values()))
    return Boundary(pid, values, changed, state.updates, nbytes, state.ghost_in, state.seconds)


# ----------------------------------------------------------------------------- queries on a finished part
def value_at(state: PartState | None, local: int) -> float:
    return float("inf") if state is None else float(state.x[local])


def trace_local(state: PartState, static: PartStatic, start: int) -> tuple:
    """Follow exact argmins inside a part from ``start`` until a leader or a ghost.

    Returns (local ids, ended_at_leader); no ids where the walk is stuck (every exact argmin already on
    it). Uses the shared kernel ``trace_path`` with the ghosts as stop cells, so the choice at every step
    (the first exact argmin in neighbour order) is the one the single-process trace makes on the full map.
    """
    nodes = K.trace_path(state.x, int(start), static.stop, int(static.n_local), *static.topo_fwd)
    ok = nodes.size > 0 and bool(static.is_leader[nodes[-1]])
    return nodes, ok


def part_memory(static: PartStatic) -> int:
    """Bytes a part's static data and one state vector take (reported per worker)."""
    b = static.n_local * 8 + static.stop.nbytes + static.is_leader.nbytes
    for t in (static.topo_rev,) + (() if static.topo_fwd is static.topo_rev else (static.topo_fwd,)):
        b += sum(getattr(a, "nbytes", 0) for a in t[1:])
    return int(b)
