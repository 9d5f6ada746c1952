"""Forced revisits: a lower bound on the revisit moves of ANY complete 4-connected coverage walk from a start
(tool 1), so an overlap target can be judged reachable or not on a map.

The argument. Let a be a cell and C a component of the reachable cells with a removed (a *pocket behind a*)
that holds neither the start s nor the walk's end e. The walk must enter C (its cells are to be covered) and
end outside it; C's only way out is a, which the walk passed on its way in, so its last move out of C is a
move into a visited cell: a revisit. Two such pairs (a, C), (a', C') give two different moves (a move has one
target cell; for a = a' the moves leave the disjoint C and C'). So

    revisits >= #{(a, C) : s not in C, e not in C}        for the walk's end e,

and a bound for any walk is the least of that over every cell e. A 1-wide dead end of k cells is k pairs
(k revisits: walked out again), a corridor between two parts is one pair per cell when the walk ends on the
start's side, a room behind a 1-cell door one pair (the door), and a closed pocket around the start one.

Counting it (Tarjan's DFS from s): the pockets behind a that do not hold s are the DFS subtrees of a's
children c with ``low[c] >= disc[a]`` (for a = s every child), so the number of pairs is the number of such
*separated* children c; the end e lies in the pocket of c exactly when c is on e's DFS tree path from s. Hence

    forced = #separated children - max over e of #separated children on the tree path s .. e,

O(N) in all. On trees it is exact ((|R| - 1) - the start's eccentricity: depth first, ending at the farthest
cell); tests/test_coverage_open.py checks it against exhaustive shortest covering walks on small maps.
"""

from __future__ import annotations

import numpy as np

__all__ = ["forced_revisits", "separated_children"]


def separated_children(reach2: np.ndarray, s_flat: int) -> tuple[np.ndarray, np.ndarray]:
    """DFS (Tarjan) over the 4-connected cells of ``reach2`` from flat cell ``s_flat``: for every flat cell
    ``sep`` = 1 where the cell is a DFS child c of parent a with ``low[c] >= disc[a]`` (the pocket behind a that
    holds c holds no start) and ``path`` = the number of such cells on its tree path from the start (0 off the
    component).

    Examples
    --------
    >>> import numpy as np
    >>> from biasedmin.coverage.forced import separated_children
    >>> line = np.ones((1, 4), bool)
    >>> sep, path = separated_children(line, 1)
    >>> sep.tolist(), path.tolist()
    ([[1, 0, 1, 1]], [[1, 0, 1, 2]])
    """
    f = np.asarray(reach2, dtype=bool)
    rows, cols = f.shape
    n = f.size
    flat = f.ravel()
    if not flat[s_flat]:
        raise ValueError(f"the start {divmod(int(s_flat), cols)} is not a reachable cell")
    # neighbours as a (n, 4) table, -1 off the map or blocked (N, E, S, W)
    idx = np.arange(n).reshape(rows, cols)
    nb = np.full((rows, cols, 4), -1, dtype=np.int64)
    nb[1:, :, 0] = idx[:-1]
    nb[:, :-1, 1] = idx[:, 1:]
    nb[:-1, :, 2] = idx[1:]
    nb[:, 1:, 3] = idx[:, :-1]
    nb = nb.reshape(n, 4)
    nb[nb >= 0] = np.where(flat[nb[nb >= 0]], nb[nb >= 0], -1)
    nbl = nb.tolist()
    disc = [-1] * n
    low = [0] * n
    parent = [-1] * n
    order = []
    t = 0
    disc[s_flat] = low[s_flat] = t
    order.append(s_flat)
    stack = [(s_flat, 0)]
    while stack:  # iterative DFS: (cell, next neighbour slot)
        u, i = stack[-1]
        if i < 4:
            stack[-1] = (u, i + 1)
            v = nbl[u][i]
            if v < 0:
                continue
            if disc[v] < 0:
                t += 1
                disc[v] = low[v] = t
                parent[v] = u
                order.append(v)
                stack.append((v, 0))
            elif v != parent[u] and disc[v] < low[u]:
                low[u] = disc[v]
        else:
            stack.pop()
            p = parent[u]
            if p >= 0 and low[u] < low[p]:
                low[p] = low[u]
    sep = np.zeros(n, dtype=np.int64)
    path = np.zeros(n, dtype=np.int64)
    for v in order[1:]:  # discovery order: a parent before its children
        p = parent[v]
        sep[v] = low[v] >= disc[p]
        path[v] = path[p] + sep[v]
    return sep.reshape(rows, cols), path.reshape(rows, cols)


def forced_revisits(reach2: np.ndarray, start: tuple[int, int]) -> int:
    """A lower bound on the revisit moves (moves into cells visited before, ``moves - (|R| - 1)``) of any
    complete 4-connected coverage walk of the cells of ``reach2`` connected to ``start`` (tool 1): the pockets
    behind single cells that must be left again (module docstring). The overlap of such a walk is at least
    ``forced_revisits / |R|``.

    Parameters
    ----------
    reach2 : bool array (rows, cols)
        Free cells (those not connected to ``start`` are ignored).
    start : (row, col)

    Returns
    -------
    int

    Examples
    --------
    >>> import numpy as np
    >>> from biasedmin.coverage.forced import forced_revisits
    >>> comb = np.zeros((4, 5), bool); comb[0] = True; comb[1:, ::2] = True  # a row with three 3-cell teeth
    >>> forced_revisits(comb, (0, 0))  # two teeth walked out again, the walk ends in the third
    6
    >>> forced_revisits(np.ones((4, 4), bool), (0, 0))  # a boustrophedon revisits nothing
    0
    """
    f = np.asarray(reach2, dtype=bool)
    r, c = (int(v) for v in start)
    sep, path = separated_children(f, r * f.shape[1] + c)
    return int(sep.sum() - path.max())
