"""networkx's Dijkstra family (``algorithms/shortest_paths/weighted.py``), answered by the exact event BMC.

Same signatures, return values and errors as networkx; one multi-source solve per call (networkx's
``_dijkstra_multisource``), distances from the sources along the edges.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import networkx as nx
import numpy as np

from ._convert import BiasedMinGraph
from ._paths import lengths, number, paths, predecessor_lists, require, solve_from

__all__ = [
    "dijkstra_path", "dijkstra_path_length", "single_source_dijkstra", "single_source_dijkstra_path",
    "single_source_dijkstra_path_length", "multi_source_dijkstra", "multi_source_dijkstra_path",
    "multi_source_dijkstra_path_length", "dijkstra_predecessor_and_distance", "bidirectional_dijkstra",
    "all_pairs_dijkstra", "all_pairs_dijkstra_path", "all_pairs_dijkstra_path_length",
]


def _sources(bg: BiasedMinGraph, sources: Any) -> list:
    sources = list(sources)
    if not sources:
        raise ValueError("sources must not be empty")
    for s in sources:
        require(bg, s, f"Node {s} not found in graph")
    return sources


def multi_source_dijkstra(G: BiasedMinGraph, sources: Any, target: Any = None, cutoff: Any = None,
                          weight: Any = "weight") -> Any:
    sources = _sources(G, sources)
    if target in sources:
        return (0, [target])
    prep, fs, ids, d = solve_from(G, sources, weight, cutoff)
    if target is None:
        return lengths(prep, d), paths(prep, fs, d, ids)
    k = prep.id_of(target)
    if k is None or not np.isfinite(d[k]):
        raise nx.NetworkXNoPath(f"No path to {target}.")
    return number(d[k]), paths(prep, fs, d, ids)[target]


def multi_source_dijkstra_path(G: BiasedMinGraph, sources: Any, cutoff: Any = None, weight: Any = "weight") -> dict:
    prep, fs, ids, d = solve_from(G, _sources(G, sources), weight, cutoff)
    return paths(prep, fs, d, ids)


def multi_source_dijkstra_path_length(G: BiasedMinGraph, sources: Any, cutoff: Any = None,
                                      weight: Any = "weight") -> dict:
    prep, _fs, _ids, d = solve_from(G, _sources(G, sources), weight, cutoff)
    return lengths(prep, d)


def single_source_dijkstra(G: BiasedMinGraph, source: Any, target: Any = None, cutoff: Any = None,
                           weight: Any = "weight") -> Any:
    return multi_source_dijkstra(G, {source}, target=target, cutoff=cutoff, weight=weight)


def single_source_dijkstra_path(G: BiasedMinGraph, source: Any, cutoff: Any = None, weight: Any = "weight") -> dict:
    return multi_source_dijkstra_path(G, {source}, cutoff=cutoff, weight=weight)


def single_source_dijkstra_path_length(G: BiasedMinGraph, source: Any, cutoff: Any = None,
                                       weight: Any = "weight") -> dict:
    return multi_source_dijkstra_path_length(G, {source}, cutoff=cutoff, weight=weight)


def dijkstra_path(G: BiasedMinGraph, source: Any, target: Any, weight: Any = "weight") -> list:
    return single_source_dijkstra(G, source, target=target, weight=weight)[1]


def dijkstra_path_length(G: BiasedMinGraph, source: Any, target: Any, weight: Any = "weight") -> Any:
    require(G, source, f"Node {source} not found in graph")
    if source == target:
        return 0
    prep, _fs, _ids, d = solve_from(G, [source], weight)
    k = prep.id_of(target)
    if k is None or not np.isfinite(d[k]):
        raise nx.NetworkXNoPath(f"Node {target} not reachable from {source}")
    return number(d[k])


def bidirectional_dijkstra(G: BiasedMinGraph, source: Any, target: Any, weight: Any = "weight") -> tuple:
    require(G, source, f"Source {source} is not in G")
    require(G, target, f"Target {target} is not in G")
    if source == target:
        return (0, [source])
    try:
        return single_source_dijkstra(G, source, target=target, weight=weight)
    except nx.NetworkXNoPath:
        raise nx.NetworkXNoPath(f"No path between {source} and {target}.") from None


def dijkstra_predecessor_and_distance(G: BiasedMinGraph, source: Any, cutoff: Any = None,
                                      weight: Any = "weight") -> tuple[dict, dict]:
    require(G, source, f"Node {source} is not found in the graph")
    prep, fs, ids, d = solve_from(G, [source], weight, cutoff)
    return predecessor_lists(prep, fs, d, ids), lengths(prep, d)


def all_pairs_dijkstra(G: BiasedMinGraph, cutoff: Any = None, weight: Any = "weight") -> Iterator:
    for n in G.G:
        prep, fs, ids, d = solve_from(G, [n], weight, cutoff)
        yield n, (lengths(prep, d), paths(prep, fs, d, ids))


def all_pairs_dijkstra_path_length(G: BiasedMinGraph, cutoff: Any = None, weight: Any = "weight") -> Iterator:
    for n in G.G:
        prep, _fs, _ids, d = solve_from(G, [n], weight, cutoff)
        yield n, lengths(prep, d)


def all_pairs_dijkstra_path(G: BiasedMinGraph, cutoff: Any = None, weight: Any = "weight") -> Iterator:
    for n in G.G:
        prep, fs, ids, d = solve_from(G, [n], weight, cutoff)
        yield n, paths(prep, fs, d, ids)
