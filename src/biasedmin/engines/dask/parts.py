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

from ...errors import MapFormatError
from ...grid import DIRECTIONS, GridMap
from ..numba import _common as K
from ..numba import grid_event as K_GRID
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
    stop: np.ndarray | None       # bool: ghost or leader (where a local trace stops); None: built on demand
    is_leader: np.ndarray | None  # bool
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
def _ring_cells(h: int, w: int) -> tuple[np.ndarray, np.ndarray]:
    """(rows, cols) of the one-cell ring of an (h + 2) x (w + 2) extended tile."""
    top = np.arange(w + 2)
    side = np.arange(1, h + 1)
    rr = np.concatenate([np.zeros(w + 2, np.int64), np.full(w + 2, h + 1), side, side])
    rc = np.concatenate([top, top, np.zeros(h, np.int64), np.full(h, w + 1)])
    return rr, rc


def grid_tile_static(pid: tuple[int, int], window: Any, region: tuple[int, int, int, int], shape: tuple[int, int],
                     recv: dict, send: dict, rules: tuple, leaders_local: np.ndarray,
                     dtype: str = "float64") -> PartStatic:
    """Build a tile's static data from its window of the free mask (its solved region plus a one-cell ring).

    ``region`` = (r0, r1, c0, c1): the cells the tile solves (its own cells and the overlap around them).
    ``window`` is a bool array covering rows ``r0-1 .. r1`` and cols ``c0-1 .. c1`` clipped to the map, or
    ``("zarr", array)`` to read exactly that window from a Zarr array (so no task ever holds more than its
    tile and halo). The legal moves are computed from this window, so the corner rule of the full map holds
    across tile borders. ``recv``/``send``: the layout's halo lists (:meth:`_GridLayout.halo`); ``rules`` is
    (connectivity, corner_cutting, resolution); ``dtype`` the states' float type.
    """
    t0 = time.perf_counter()
    connectivity, corner_cutting, resolution = rules
    r0, r1, c0, c1 = region
    h, w = r1 - r0, c1 - c0
    er0, er1, ec0, ec1 = max(r0 - 1, 0), min(r1 + 1, shape[0]), max(c0 - 1, 0), min(c1 + 1, shape[1])
    if isinstance(window, tuple) and window and window[0] == "zarr":
        window = window[1][er0:er1, ec0:ec1]
    win = np.asarray(window)
    if win.dtype.kind == "f" and np.isnan(win).any():
        raise MapFormatError(f"tile {pid}: the free mask holds NaN; a mask must be bool (True = free) or 0/1")
    if win.shape != (er1 - er0, ec1 - ec0):
        raise ValueError(f"tile {pid}: window has shape {win.shape}, expected {(er1 - er0, ec1 - ec0)}")
    ext = np.zeros((h + 2, w + 2), dtype=bool)   # outside the map = obstacle
    ext[er0 - (r0 - 1):er1 - (r0 - 1), ec0 - (c0 - 1):ec1 - (c0 - 1)] = win != 0
    local = GridMap(ext, connectivity=connectivity, corner_cutting=corner_cutting, resolution=resolution)
    moves = np.array(local.moves, dtype=np.uint8)
    in_bytes = int(win.nbytes)
    del ext, win
    # ring cells are sources only: keep their moves into the tile (the reverse of the tile's moves out);
    # only the ring is touched (a pass over the whole tile per direction cost as much as the moves)
    rr, rc = _ring_cells(h, w)
    for k, (dr, dc) in enumerate(TILE_DIRS):
        out_of_tile = (rr + dr < 1) | (rr + dr > h) | (rc + dc < 1) | (rc + dc > w)
        moves[rr[out_of_tile], rc[out_of_tile]] &= np.uint8(0xFF ^ (1 << k))
    flat = moves.ravel()
    topo = topology(local)._replace(moves=flat)
    n_local = (h + 2) * (w + 2)
    lead_local = np.asarray(leaders_local, dtype=np.int64)
    mode = K_GRID.grid_mode(flat) if connectivity == 8 else K_GRID.MODE_BRANCHY
    dt = np.dtype(dtype)
    costs = local.step_costs.astype(dt)
    grid = {"moves": flat, "width": w + 2, "c1": costs[0], "c2": costs[4], "mode": int(mode),
            "ahead": K_GRID.queue_ahead(int(mode), n_local), "dtype": dt,
            "cap": 1 << max(12, int(4 * (h + w) + 2 * lead_local.shape[0] + 64).bit_length())}
    # the trace masks (stop, is_leader) are built when a path is traced, not held all along: 2 B per cell
    return PartStatic(pid, n_local, topo, topo, lead_local, recv, send, None, None,
                      input_bytes=in_bytes,
                      extra={"region": region, "h": h, "w": w, "grid": grid,
                             "build_seconds": time.perf_counter() - t0})


def _trace_masks(static: PartStatic) -> tuple[np.ndarray, np.ndarray]:
    if static.stop is None:   # a grid tile: the ring and the leaders stop a local trace
        h, w = static.extra["h"], static.extra["w"]
        is_leader = np.zeros(static.n_local, dtype=bool)
        is_leader[static.leaders] = True
        stop = np.ones((h + 2, w + 2), dtype=bool)
        stop[1:-1, 1:-1] = False
        return stop.ravel() | is_leader, is_leader
    return static.stop, static.is_leader


def tile_interior(state: PartState | None, geom: tuple, dtype: Any = np.float64) -> np.ndarray:
    """The tile's own states as an (h, w) array (inf if the tile was never reached); ``geom`` is the
    layout's (h, w, local rows, local cols, top, left)."""
    h, w, lh, lw, top, left = geom
    if state is None:
        return np.full((h, w), np.inf, dtype=dtype)
    return state.x.reshape(lh, lw)[top:top + h, left:left + w].copy()


def write_tile_zarr(state: PartState | None, geom: tuple, arr: Any, rows: tuple, cols: tuple) -> int:
    """Write a tile's own states into its (chunk-aligned) region of a Zarr array; returns bytes written."""
    block = tile_interior(state, geom)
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
    if "grid" in static.extra:
        return relax_tile(state, static, incoming)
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
    n_in = _take_halo(x, static, incoming, sources)
    src = np.concatenate(sources) if sources else np.zeros(0, np.int64)
    updates = event_relax(x, src.astype(np.int64), *static.topo_rev) if src.size else 0
    out = {q: x[ids] for q, ids in static.send.items()}
    changed = {q: int(np.count_nonzero(out[q] < sent[q])) for q in out}
    return PartState(x, out, changed, int(updates), int(n_in), time.perf_counter() - t0)


def _take_halo(x: np.ndarray, static: PartStatic, incoming: list, seeds: list) -> int:
    """Lower ``x`` at the halo slots where a neighbour's boundary values are better, appending the lowered
    slots to ``seeds``; returns how many there were."""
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
            seeds.append(idx)
            n_in += idx.shape[0]
    return n_in


def relax_tile(state: PartState | None, static: PartStatic, incoming: list) -> PartState:
    """:func:`relax` on a grid tile, with the single-process grid kernel
    (:func:`~biasedmin.engines.numba.grid_event.grid_event_seeded`): only the halo cells that improved
    (and, on the first solve, the leaders) are seeds, so a round costs what the improvements reach.

    The states are lowered **in place** (a tile's state is the largest object of a solve; copying it every
    round cost as much as the solve). That is safe under Dask's recomputation: states only decrease, the
    relax of given inputs is idempotent (a rerun on already lowered states finds no seed and returns the
    same states), and what drives the rounds (``sent``, ``changed``) is a new object per round.
    """
    t0 = time.perf_counter() - static.extra.pop("build_seconds", 0.0)   # the first round counts the set-up
    g = static.extra["grid"]
    if state is None:
        x = np.full(static.n_local, np.inf, dtype=g["dtype"])
        x[static.leaders] = 0.0
        seeds = [static.leaders]
        sent = {q: np.full(ids.shape[0], np.inf, dtype=x.dtype) for q, ids in static.send.items()}
    else:
        x, seeds, sent = state.x, [], state.sent
    n_in = _take_halo(x, static, incoming, seeds)
    updates = 0
    if seeds:
        src = np.unique(np.concatenate(seeds))
        src = src[np.argsort(x[src], kind="stable")].astype(np.uint32 if x.shape[0] < 2**32 else np.uint64)
        updates = _seeded(x, src, g)
    out = {q: x[ids] for q, ids in static.send.items()}
    changed = {q: int(np.count_nonzero(out[q] < sent[q])) for q in out}
    return PartState(x, out, changed, int(updates), int(n_in), time.perf_counter() - t0)


def _seeded(x: np.ndarray, src: np.ndarray, g: dict) -> int:
    """Run the seeded grid kernel; on a queue overflow, go on from every finite state as a seed (valid:
    the states are upper bounds and the kernel is label-correcting) with queues 4x longer."""
    cap = g["cap"]
    while True:
        q0, q1 = np.empty(cap, src.dtype), np.empty(cap, src.dtype)
        upd = K_GRID.grid_event_seeded(x, src, g["moves"], g["width"], g["c1"], g["c2"], q0, q1, g["mode"],
                                       g["ahead"])
        if upd >= 0:
            g["cap"] = cap   # remembered for the next round of this tile (same worker)
            return int(upd)
        cap *= 4
        fin = np.flatnonzero(np.isfinite(x))
        src = fin[np.argsort(x[fin], kind="stable")].astype(src.dtype)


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
    stop, is_leader = _trace_masks(static)
    nodes = K.trace_path(state.x, int(start), stop, int(static.n_local), *static.topo_fwd)
    ok = nodes.size > 0 and bool(is_leader[nodes[-1]])
    return nodes, ok


def part_memory(static: PartStatic) -> int:
    """Bytes a part's static data and one state vector take (reported per worker)."""
    b = static.n_local * np.dtype(static.extra.get("grid", {}).get("dtype", np.float64)).itemsize
    b += 0 if static.stop is None else static.stop.nbytes + static.is_leader.nbytes
    for t in (static.topo_rev,) + (() if static.topo_fwd is static.topo_rev else (static.topo_fwd,)):
        b += sum(getattr(a, "nbytes", 0) for a in t[1:])
    return int(b)
