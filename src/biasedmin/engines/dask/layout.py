"""Part layouts of the Dask engine (client side): rectangular tiles of a grid, node partitions of a graph.

A layout knows which parts exist, which parts each part reads from (its halo sources), the task that builds
a part's static data on a worker, and the mapping between model nodes and (part, local id).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from ...errors import DestinationError, ParameterError
from ...graph import Graph
from . import parts as P

__all__ = ["DEFAULT_TILE", "DEFAULT_OVERLAP", "partition_graph"]

#: default tile side (cells) for grids: large enough that a task's work dwarfs Dask's ~1-4 ms per task
DEFAULT_TILE = 2048
#: default overlap (cells each tile also solves beyond its borders), at most 1/16 of the smallest tile side:
#: a winding path that strays less than this into the next tile comes back without a round (a perfect maze
#: of 2048^2 cut in two strips: 97 crossings of the border along its longest path, 15 beyond 64 cells of it,
#: 5 beyond 256)
DEFAULT_OVERLAP = 256


def auto_overlap(row_chunks: tuple, col_chunks: tuple, n_tiles: tuple) -> int:
    """:data:`DEFAULT_OVERLAP`, capped at 1/16 of the smallest tile side across a border (0: one tile)."""
    sides = ([min(row_chunks)] if n_tiles[0] > 1 else []) + ([min(col_chunks)] if n_tiles[1] > 1 else [])
    return min(DEFAULT_OVERLAP, min(sides) // 16) if sides else 0


# ============================================================================= part layouts (client side)
class _GridLayout:
    """Rectangular tiles of an H x W grid; part id = (tile row, tile col)."""

    kind = "grid"

    def __init__(self, shape: tuple[int, int], chunks: Any, window: Callable[[int, int, int, int], Any],
                 leader_cells: np.ndarray, connectivity: int, corner_cutting: bool, resolution: float,
                 overlap: Any = None) -> None:
        self.shape = (int(shape[0]), int(shape[1]))
        self.row_chunks, self.col_chunks = _normalize_chunks(chunks, self.shape)
        self.row_bounds = np.concatenate([[0], np.cumsum(self.row_chunks)]).astype(np.int64)
        self.col_bounds = np.concatenate([[0], np.cumsum(self.col_chunks)]).astype(np.int64)
        self.n_tiles = (len(self.row_chunks), len(self.col_chunks))
        self.window = window
        self.connectivity, self.corner_cutting, self.resolution = connectivity, corner_cutting, resolution
        self.dtype = "float64"   # the states' float type (solve_grid's dtype=)
        if overlap is None or overlap == "auto":
            overlap = auto_overlap(self.row_chunks, self.col_chunks, self.n_tiles)
        if isinstance(overlap, bool) or not isinstance(overlap, (int, np.integer)) or overlap < 0:
            raise ParameterError(f"overlap must be an int >= 0 (cells each tile also solves beyond its "
                                 f"borders), got {overlap!r}")
        self.overlap = int(overlap)
        cells = np.asarray(leader_cells, dtype=np.int64).reshape(-1, 2)
        self.leader_cells = cells
        self._leader_flat = set((cells[:, 0] * self.shape[1] + cells[:, 1]).tolist())
        self._halo: dict = {}
        # leaders seed every tile whose solved region (own cells + overlap) holds them
        self._leaders_by_tile: dict[tuple[int, int], np.ndarray] = {}
        for pid in self.pids:
            e_r0, e_r1, e_c0, e_c1 = self.ext(pid)
            sel = (cells[:, 0] >= e_r0) & (cells[:, 0] < e_r1) & (cells[:, 1] >= e_c0) & (cells[:, 1] < e_c1)
            if sel.any():
                self._leaders_by_tile[pid] = cells[sel]

    @property
    def pids(self) -> list:
        return [(a, b) for a in range(self.n_tiles[0]) for b in range(self.n_tiles[1])]

    def leader_parts(self) -> set:
        return set(self._leaders_by_tile)

    def bounds(self, pid: tuple[int, int]) -> tuple[tuple[int, int], tuple[int, int]]:
        a, b = pid
        return ((int(self.row_bounds[a]), int(self.row_bounds[a + 1])),
                (int(self.col_bounds[b]), int(self.col_bounds[b + 1])))

    def ext(self, pid: tuple[int, int]) -> tuple[int, int, int, int]:
        """The region a tile solves: its own cells and ``overlap`` cells beyond each border (in the map)."""
        (r0, r1), (c0, c1) = self.bounds(pid)
        o = self.overlap
        return max(r0 - o, 0), min(r1 + o, self.shape[0]), max(c0 - o, 0), min(c1 + o, self.shape[1])

    def geom(self, pid: tuple[int, int]) -> tuple[int, int, int, int, int, int]:
        """(h, w, local rows, local cols, top, left): own size, the local array (solved region + a one-cell
        ring) and where the own cells start in it."""
        (r0, r1), (c0, c1) = self.bounds(pid)
        e_r0, e_r1, e_c0, e_c1 = self.ext(pid)
        return r1 - r0, c1 - c0, e_r1 - e_r0 + 2, e_c1 - e_c0 + 2, r0 - e_r0 + 1, c0 - e_c0 + 1

    def hw(self, pid: tuple[int, int]) -> tuple[int, int]:
        return int(self.row_chunks[pid[0]]), int(self.col_chunks[pid[1]])

    def _owner(self, r: np.ndarray, c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return (np.searchsorted(self.row_bounds, r, side="right") - 1,
                np.searchsorted(self.col_bounds, c, side="right") - 1)

    def _local(self, pid: tuple[int, int], r: np.ndarray, c: np.ndarray) -> np.ndarray:
        e_r0, _, e_c0, _ = self.ext(pid)
        lw = self.geom(pid)[3]
        return ((r - e_r0 + 1) * lw + (c - e_c0 + 1)).astype(np.int64)

    def halo(self, pid: tuple[int, int]) -> tuple[dict, dict]:
        """(recv, send) of a tile: recv[q] = its local ids of the ring cells tile q owns; send[q] = its local
        ids of the cells that are ring cells of tile q, in q's recv order (all tiles built at the first call:
        with an overlap the readers of a tile need not be the tiles it reads)."""
        if not self._halo:
            recv: dict = {p: {} for p in self.pids}
            send: dict = {p: {} for p in self.pids}
            for p in self.pids:
                rr, rc = self._ring(p)
                ta, tb = self._owner(rr, rc)
                loc = self._local(p, rr, rc)
                for q in sorted(set(zip(ta.tolist(), tb.tolist(), strict=True))):
                    sel = (ta == q[0]) & (tb == q[1])
                    recv[p][q] = loc[sel]
                    send[q][p] = self._local(q, rr[sel], rc[sel])
            self._halo = {p: (recv[p], send[p]) for p in self.pids}
        return self._halo[pid]

    def _ring(self, pid: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
        """Global (rows, cols) of the ring around a tile's solved region, inside the map."""
        e_r0, e_r1, e_c0, e_c1 = self.ext(pid)
        cols = np.arange(e_c0 - 1, e_c1 + 1)
        rows = np.arange(e_r0, e_r1)
        rr = np.concatenate([np.full(cols.size, e_r0 - 1), np.full(cols.size, e_r1), rows, rows])
        rc = np.concatenate([cols, cols, np.full(rows.size, e_c0 - 1), np.full(rows.size, e_c1)])
        ok = (rr >= 0) & (rr < self.shape[0]) & (rc >= 0) & (rc < self.shape[1])
        return rr[ok], rc[ok]

    def sources(self, pid: tuple[int, int]) -> list:
        return sorted(self.halo(pid)[0])

    def static_task(self, pid: tuple[int, int]) -> tuple:
        recv, send = self.halo(pid)
        e_r0, e_r1, e_c0, e_c1 = self.ext(pid)
        wr0, wr1 = max(e_r0 - 1, 0), min(e_r1 + 1, self.shape[0])
        wc0, wc1 = max(e_c0 - 1, 0), min(e_c1 + 1, self.shape[1])
        lead = self._leaders_by_tile.get(pid, np.zeros((0, 2), np.int64))
        return (P.grid_tile_static, pid, self.window(wr0, wr1, wc0, wc1), (e_r0, e_r1, e_c0, e_c1), self.shape,
                recv, send, (self.connectivity, self.corner_cutting, self.resolution),
                self._local(pid, lead[:, 0], lead[:, 1]), self.dtype)

    # node <-> (part, local id)
    def locate(self, node: Any) -> tuple[tuple[int, int], int]:
        r, c = (int(v) for v in node)
        if not (0 <= r < self.shape[0] and 0 <= c < self.shape[1]):
            raise DestinationError(f"cell {(r, c)} is outside the map (rows 0..{self.shape[0] - 1}, "
                                   f"cols 0..{self.shape[1] - 1})")
        ta, tb = self._owner(np.array([r]), np.array([c]))
        pid = (int(ta[0]), int(tb[0]))
        return pid, int(self._local(pid, np.array([r]), np.array([c]))[0])

    def to_global(self, pid: tuple[int, int], local: np.ndarray) -> list:
        e_r0, _, e_c0, _ = self.ext(pid)
        lw = self.geom(pid)[3]
        r = local // lw - 1 + e_r0
        c = local % lw - 1 + e_c0
        return list(zip(r.tolist(), c.tolist(), strict=True))

    def is_leader(self, node: Any) -> bool:
        return node[0] * self.shape[1] + node[1] in self._leader_flat

    @property
    def n_states(self) -> int:
        return self.shape[0] * self.shape[1]

    def tile_shape(self) -> tuple[int, int]:
        return int(max(self.row_chunks)), int(max(self.col_chunks))


class _GraphLayout:
    """Node partitions of a CSR graph; part id = partition number; local ids = own nodes, then ghosts."""

    kind = "graph"

    def __init__(self, graph: Graph, leaders: np.ndarray, labels: np.ndarray) -> None:
        import scipy.sparse as sp

        n = graph.n_nodes
        self.n = n
        self.n_edges = int(graph.indices.shape[0])
        labels = np.asarray(labels, dtype=np.int64)
        uniq, labels = np.unique(labels, return_inverse=True)
        self.n_parts = int(uniq.shape[0])
        self.part_of = labels
        A = sp.csr_matrix((graph.weights, graph.indices, graph.indptr), shape=(n, n))
        order = np.argsort(labels, kind="stable")
        counts = np.bincount(labels, minlength=self.n_parts)
        starts = np.concatenate([[0], np.cumsum(counts)])
        self.own = [np.sort(order[starts[p]:starts[p + 1]]) for p in range(self.n_parts)]
        loc = np.full(n, -1, dtype=np.int64)
        self._specs: list[tuple] = []
        self._sources: list[list[int]] = []
        recv_all: list[dict] = []
        ghosts_all: list[np.ndarray] = []
        for p in range(self.n_parts):
            own = self.own[p]
            sub = A[own]
            cols = sub.indices
            ghosts = np.setdiff1d(np.unique(cols), own, assume_unique=True)
            gid = np.concatenate([own, ghosts])
            loc[gid] = np.arange(gid.shape[0])
            n_loc = gid.shape[0]
            indptr = np.concatenate([sub.indptr.astype(np.int64), np.full(ghosts.shape[0], sub.indptr[-1], np.int64)])
            fwd = sp.csr_matrix((sub.data.astype(np.float64), loc[cols].astype(np.int32), indptr),
                                shape=(n_loc, n_loc))
            rev = fwd.T.tocsr()
            rev.sort_indices()
            owner = labels[ghosts]
            recv = {int(q): loc[ghosts[owner == q]] for q in np.unique(owner)}
            self._sources.append(sorted(recv))
            recv_all.append(recv)
            ghosts_all.append(ghosts)
            lead_local = loc[own[leaders[own]]]
            self._specs.append((gid, own.shape[0], _csr(fwd), _csr(rev), lead_local.astype(np.int64)))
            loc[gid] = -1
        # send lists: what part q sends to reader p = q's own nodes among p's ghosts, in p's ghost order
        sends: list[dict] = [{} for _ in range(self.n_parts)]
        for p in range(self.n_parts):
            owner = labels[ghosts_all[p]]
            for q in recv_all[p]:
                g = ghosts_all[p][owner == q]
                sends[q][p] = np.searchsorted(self.own[q], g).astype(np.int64)
        self._recv, self._send = recv_all, sends
        self._leader_parts = set(np.unique(labels[leaders]).tolist())
        self._leaders = leaders

    @property
    def pids(self) -> list:
        return list(range(self.n_parts))

    def leader_parts(self) -> set:
        return self._leader_parts

    def sources(self, pid: int) -> list:
        return self._sources[pid]

    def static_task(self, pid: int) -> tuple:
        gid, n_own, fwd, rev, lead = self._specs[pid]
        return (P.graph_part_static, pid, gid, n_own, fwd, rev, lead, self._recv[pid], self._send[pid])

    def locate(self, node: Any) -> tuple[int, int]:
        i = int(node)
        if not 0 <= i < self.n:
            raise DestinationError(f"node {i} is out of range: the graph has nodes 0..{self.n - 1}")
        p = int(self.part_of[i])
        return p, int(np.searchsorted(self.own[p], i))

    def to_global(self, pid: int, local: np.ndarray) -> list:
        return self._specs[pid][0][local].tolist()

    def is_leader(self, node: Any) -> bool:
        return bool(self._leaders[int(node)])

    @property
    def n_states(self) -> int:
        return self.n


def _csr(m: Any) -> tuple:
    return (m.indptr.astype(np.int64), m.indices.astype(np.int32), m.data.astype(np.float64))


def _normalize_chunks(chunks: Any, shape: tuple[int, int]) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """Tile sizes per axis from an int, an (int, int), or explicit Dask-style ((rows...), (cols...))."""
    if chunks is None or chunks == "auto":
        chunks = DEFAULT_TILE
    if isinstance(chunks, (int, np.integer)) and not isinstance(chunks, bool):
        chunks = (int(chunks), int(chunks))
    try:
        a, b = chunks
    except (TypeError, ValueError):
        raise ParameterError(f"chunks must be an int, (rows, cols) or per-axis tile sizes, got {chunks!r}") from None
    out = []
    for spec, n, name in ((a, shape[0], "rows"), (b, shape[1], "cols")):
        if isinstance(spec, (int, np.integer)) and not isinstance(spec, bool):
            if spec < 1:
                raise ParameterError(f"chunks: tile {name} must be >= 1, got {spec}")
            s = min(int(spec), n)
            out.append(tuple([s] * (n // s) + ([n % s] if n % s else [])))
        else:
            sizes = tuple(int(v) for v in spec)
            if sum(sizes) != n or min(sizes) < 1:
                raise ParameterError(f"chunks: tile {name} {sizes} must be positive and sum to {n}")
            out.append(sizes)
    return out[0], out[1]


# ============================================================================= graph partitioning
def partition_graph(graph: Graph, n_parts: int, method: str = "bfs") -> np.ndarray:
    """Partition labels (0..n_parts-1) for a graph's nodes.

    ``"bfs"`` (default) cuts a breadth-first (reverse Cuthill-McKee) order into equal contiguous pieces:
    each part is a band of consecutive BFS levels, so shortest paths cross few part borders.
    ``"range"`` cuts the node ids into contiguous ranges.

    Examples
    --------
    >>> import biasedmin as bm
    >>> from biasedmin.engines.dask.layout import partition_graph
    >>> g = bm.Graph.from_edges(range(5), range(1, 6), [1.0] * 5)
    >>> partition_graph(g, 2, "range").tolist()
    [0, 0, 0, 1, 1, 1]
    """
    n = graph.n_nodes
    k = max(1, min(int(n_parts), n))
    if method == "range":
        order = np.arange(n)
    elif method == "bfs":
        import scipy.sparse as sp
        from scipy.sparse.csgraph import reverse_cuthill_mckee

        A = sp.csr_matrix((np.ones_like(graph.weights), graph.indices, graph.indptr), shape=(n, n))
        order = np.asarray(reverse_cuthill_mckee((A + A.T).tocsr(), symmetric_mode=True))
    else:
        raise ParameterError(f"unknown partition method {method!r}; choose 'bfs' or 'range'")
    labels = np.empty(n, dtype=np.int64)
    labels[order] = (np.arange(n) * k) // n
    return labels
