"""networkx's breadth-first family (``algorithms/shortest_paths/unweighted.py``): every edge counts 1."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import networkx as nx
import numpy as np

from ._convert import BiasedMinGraph
from ._paths import lengths, paths, predecessor_lists, require, solve_from

__all__ = [
    "single_source_shortest_path", "single_source_shortest_path_length", "single_target_shortest_path",
    "single_target_shortest_path_length", "bidirectional_shortest_path", "all_pairs_shortest_path",
    "all_pairs_shortest_path_length", "predecessor",
]


def single_source_shortest_path_length(G: BiasedMinGraph, source: Any, cutoff: Any = None) -> dict:
    require(G, source, f"Source {source} is not in G")
    prep, _fs, _ids, d = solve_from(G, [source], None, cutoff)
    return lengths(prep, d, integer=True)


def single_source_shortest_path(G: BiasedMinGraph, source: Any, cutoff: Any = None) -> dict:
    require(G, source, f"Source {source} not in G")
    prep, fs, ids, d = solve_from(G, [source], None, cutoff)
    return paths(prep, fs, d, ids)


def single_target_shortest_path_length(G: BiasedMinGraph, target: Any, cutoff: Any = None) -> dict:
    require(G, target, f"Target {target} is not in G")
    prep, _fs, _ids, d = solve_from(G, [target], None, cutoff, backward=True)
    return lengths(prep, d, integer=True)


def single_target_shortest_path(G: BiasedMinGraph, target: Any, cutoff: Any = None) -> dict:
    require(G, target, f"Target {target} not in G")
    prep, fs, ids, d = solve_from(G, [target], None, cutoff, backward=True)
    return {v: p[::-1] for v, p in paths(prep, fs, d, ids).items()}


def bidirectional_shortest_path(G: BiasedMinGraph, source: Any, target: Any) -> list:
    require(G, source, f"Source {source} is not in G")
    require(G, target, f"Target {target} is not in G")
    if source == target:
        return [source]
    prep, fs, ids, d = solve_from(G, [source], None)
    if not np.isfinite(d[prep.id_of(target)]):
        raise nx.NetworkXNoPath(f"No path between {source} and {target}.")
    return paths(prep, fs, d, ids)[target]


def all_pairs_shortest_path_length(G: BiasedMinGraph, cutoff: Any = None) -> Iterator:
    for n in G.G:
        yield n, single_source_shortest_path_length(G, n, cutoff=cutoff)


def all_pairs_shortest_path(G: BiasedMinGraph, cutoff: Any = None) -> Iterator:
    for n in G.G:
        yield n, single_source_shortest_path(G, n, cutoff=cutoff)


def predecessor(G: BiasedMinGraph, source: Any, target: Any = None, cutoff: Any = None,
                return_seen: Any = None) -> Any:
    require(G, source, f"Source {source} not in G")
    # networkx stops after level ``cutoff`` only when cutoff is truthy (cutoff=0 searches everything)
    prep, fs, ids, d = solve_from(G, [source], None, cutoff if cutoff else None)
    pred = predecessor_lists(prep, fs, d, ids)
    seen = lengths(prep, d, integer=True)
    if target is not None:
        if return_seen:
            return (pred[target], seen[target]) if target in pred else ([], -1)
        return pred.get(target, [])
    return (pred, seen) if return_seen else pred
