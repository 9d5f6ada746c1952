"""The pieces every backend function shares: node checks, one solve, and dicts built from its arrays."""

from __future__ import annotations

from typing import Any

import networkx as nx
import numpy as np

from .._trees import FromSources
from ._convert import BiasedMinGraph, Prepared, prepared


def require(bg: BiasedMinGraph, node: Any, message: str) -> None:
    if node not in bg.G:
        raise nx.NodeNotFound(message)


def solve_from(bg: BiasedMinGraph, sources: list, weight: Any, cutoff: Any = None,
               backward: bool = False) -> tuple[Prepared, FromSources, np.ndarray, np.ndarray]:
    """(prepared graph, its solver, source ids, distances) from ``sources`` (to them when ``backward``);
    nodes farther than ``cutoff`` are inf (networkx keeps a path of length == cutoff)."""
    prep = prepared(bg, weight)
    fs = prep.backward if backward else prep.forward
    ids = prep.ids(sources)
    d, _pred, _order = fs.search(ids, np.inf if cutoff is None else float(cutoff), predecessors=False)
    return prep, fs, ids, d


def lengths(prep: Prepared, d: np.ndarray, integer: bool = False) -> dict:
    """{node: distance} of the reached nodes, in the graph's node order.

    networkx's own search yields them nearest first; its docs promise no order, and nx-cugraph too returns
    vertex order. Node order is what makes the dict cheap: its keys are read in the order they were made, so
    hashing 250k tuple labels streams through memory (50 ms on the 500 x 500 grid) instead of jumping
    (100-130 ms nearest first), which is most of a cached call.
    """
    if np.isfinite(d).all():  # everything reached: the node list itself, no gather
        keys: list = prep.nodes
        values = d
    else:
        reached = np.flatnonzero(np.isfinite(d))
        keys, values = prep.labels(reached), d[reached]
    if integer:
        values = values.astype(np.int64)
    return dict(zip(keys, values.tolist(), strict=True))


def paths(prep: Prepared, fs: FromSources, d: np.ndarray, ids: np.ndarray) -> dict:
    """{node: [source, ..., node]} along one shortest-path tree (a breadth-first tree of the tight edges)."""
    order, pred = fs.bfs(d, ids)
    nodes = prep.nodes
    out: dict = {}
    for k in ids.tolist():
        out.setdefault(nodes[k], [nodes[k]])
    for k in order.tolist():
        p = int(pred[k])
        if p >= 0:
            out[nodes[k]] = out[nodes[p]] + [nodes[k]]
    return out


def predecessor_lists(prep: Prepared, fs: FromSources, d: np.ndarray, ids: np.ndarray) -> dict:
    """{node: [every u with a tight edge u -> node]} for the reached nodes, nearest u first (a source has
    only zero-weight in-edges from nodes at distance 0, as networkx reports them)."""
    tight = fs.tight(d)
    heads, tails = fs.A.indices[tight], fs.rows[tight]
    order = np.lexsort((tails, d[tails], heads))
    heads, tails = heads[order], tails[order]
    nodes = prep.nodes
    reached = np.flatnonzero(np.isfinite(d))
    reached = reached[np.argsort(d[reached], kind="stable")]
    out: dict = {nodes[k]: [] for k in reached.tolist()}
    for h, t in zip(heads.tolist(), tails.tolist(), strict=True):
        out[nodes[h]].append(nodes[t])
    return out


def number(x: float) -> Any:
    """A distance as networkx gives it: a Python int when it is whole, else a float."""
    return int(x) if float(x).is_integer() else float(x)
