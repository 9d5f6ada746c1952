"""networkx's generic entry points (``algorithms/shortest_paths/generic.py``) over the backend's families."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import networkx as nx

from . import unweighted as U
from . import weighted as W
from ._convert import BiasedMinGraph
from ._paths import lengths, number, paths, predecessor_lists, require, solve_from

__all__ = ["shortest_path", "shortest_path_length", "has_path", "all_shortest_paths",
           "single_source_all_shortest_paths"]

METHODS = ("dijkstra", "bellman-ford")  # both answered by the exact event BMC (weights >= 0)


def _method(method: str, weight: Any) -> str:
    if method not in METHODS:
        raise ValueError(f"method not supported: {method}")
    return "unweighted" if weight is None else "weighted"


def shortest_path(G: BiasedMinGraph, source: Any = None, target: Any = None, weight: Any = None,
                  method: str = "dijkstra") -> Any:
    kind = _method(method, weight)
    if source is None and target is None:
        return U.all_pairs_shortest_path(G) if kind == "unweighted" else W.all_pairs_dijkstra_path(G, weight=weight)
    if source is None:  # from every node that can reach the target
        if kind == "unweighted":
            return U.single_target_shortest_path(G, target)
        require(G, target, f"Node {target} not found in graph")
        prep, fs, ids, d = solve_from(G, [target], weight, backward=True)
        return {v: p[::-1] for v, p in paths(prep, fs, d, ids).items()}
    if target is None:
        return (U.single_source_shortest_path(G, source) if kind == "unweighted"
                else W.single_source_dijkstra_path(G, source, weight=weight))
    if kind == "unweighted":
        return U.bidirectional_shortest_path(G, source, target)
    return W.bidirectional_dijkstra(G, source, target, weight)[1]


def shortest_path_length(G: BiasedMinGraph, source: Any = None, target: Any = None, weight: Any = None,
                         method: str = "dijkstra") -> Any:
    kind = _method(method, weight)
    if source is None and target is None:
        return (U.all_pairs_shortest_path_length(G) if kind == "unweighted"
                else W.all_pairs_dijkstra_path_length(G, weight=weight))
    if source is None:
        if kind == "unweighted":
            return U.single_target_shortest_path_length(G, target)
        require(G, target, f"Node {target} not found in graph")
        prep, _fs, _ids, d = solve_from(G, [target], weight, backward=True)
        return lengths(prep, d)
    if target is None:
        return (U.single_source_shortest_path_length(G, source) if kind == "unweighted"
                else W.single_source_dijkstra_path_length(G, source, weight=weight))
    if kind == "unweighted":
        return len(U.bidirectional_shortest_path(G, source, target)) - 1
    return number(W.dijkstra_path_length(G, source, target, weight))


def has_path(G: BiasedMinGraph, source: Any, target: Any) -> bool:
    try:
        U.bidirectional_shortest_path(G, source, target)
    except nx.NetworkXNoPath:
        return False
    return True


def _all_paths(pred: dict, source: Any, target: Any) -> Iterator[list]:
    """Every simple path source -> target through the predecessor lists (networkx's order: depth first
    from the target, predecessors in list order)."""
    if target not in pred:
        raise nx.NetworkXNoPath(f"Target {target} cannot be reached from given sources")
    stack = [(target, iter(pred[target]))]
    on_path = {target}
    while stack:
        node, it = stack[-1]
        if node == source:
            yield [n for n, _ in reversed(stack)]
            stack.pop()
            on_path.discard(node)
            continue
        nxt = next(it, None)
        if nxt is None:
            stack.pop()
            on_path.discard(node)
        elif nxt not in on_path:
            on_path.add(nxt)
            stack.append((nxt, iter(pred[nxt])))


def all_shortest_paths(G: BiasedMinGraph, source: Any, target: Any, weight: Any = None,
                       method: str = "dijkstra") -> Iterator[list]:
    if method not in METHODS:
        raise ValueError(f"method not supported: {method}")
    require(G, source, f"source node {source} not in graph")
    prep, fs, ids, d = solve_from(G, [source], weight)
    pred = predecessor_lists(prep, fs, d, ids)
    return _all_paths(pred, source, target)


def single_source_all_shortest_paths(G: BiasedMinGraph, source: Any, weight: Any = None,
                                     method: str = "dijkstra") -> Iterator[tuple[Any, list]]:
    if method not in METHODS:
        raise ValueError(f"method not supported: {method}")
    require(G, source, f"source node {source} not in graph")
    prep, fs, ids, d = solve_from(G, [source], weight)
    pred = predecessor_lists(prep, fs, d, ids)
    for n in pred:
        yield n, list(_all_paths(pred, source, n))
