"""The networkx backend ``biasedmin``: networkx's shortest-path functions answered by biased min-consensus.

Registered with the ``networkx.backends`` entry point, so that::

    nx.single_source_dijkstra_path_length(G, s, backend="biasedmin")

(or ``nx.config.backend_priority.algos = ["biasedmin"]``) runs the exact event-triggered BMC on ``G``. The
functions keep networkx's signatures, return values and errors; what BMC cannot answer (negative, NaN or
infinite weights) is refused through :meth:`BackendInterface.can_run` or raises NotImplementedError at
conversion, so that networkx runs its own code where its fallback is enabled. The graph conversion is
cached through networkx's graph cache.

Examples
--------
>>> import networkx as nx
>>> from biasedmin.nx_backend import backend, BiasedMinGraph
>>> G = nx.path_graph(4)
>>> backend.single_source_dijkstra_path_length(BiasedMinGraph(G), 0)
{0: 0.0, 1: 1.0, 2: 2.0, 3: 3.0}
"""

from __future__ import annotations

import importlib
from typing import Any

__all__ = ["backend", "BackendInterface", "get_info", "FUNCTIONS"]

# The functions by module. Importing this package imports neither networkx nor the modules: networkx loads
# ``get_info`` while it is itself being imported, and a user may import this package before networkx.
FUNCTIONS = {
    "weighted": (
        "dijkstra_path", "dijkstra_path_length", "single_source_dijkstra", "single_source_dijkstra_path",
        "single_source_dijkstra_path_length", "multi_source_dijkstra", "multi_source_dijkstra_path",
        "multi_source_dijkstra_path_length", "dijkstra_predecessor_and_distance", "bidirectional_dijkstra",
        "all_pairs_dijkstra", "all_pairs_dijkstra_path", "all_pairs_dijkstra_path_length",
    ),
    "unweighted": (
        "single_source_shortest_path", "single_source_shortest_path_length", "single_target_shortest_path",
        "single_target_shortest_path_length", "bidirectional_shortest_path", "all_pairs_shortest_path",
        "all_pairs_shortest_path_length", "predecessor",
    ),
    "generic": ("shortest_path", "shortest_path_length", "has_path", "all_shortest_paths",
                "single_source_all_shortest_paths"),
}
_MODULE_OF = {name: mod for mod, names in FUNCTIONS.items() for name in names}


def __getattr__(name: str) -> Any:
    if name == "BiasedMinGraph":
        from ._convert import BiasedMinGraph

        return BiasedMinGraph
    raise AttributeError(name)


class BackendInterface:
    """What networkx's dispatcher loads from the entry point: the functions, the conversions, ``can_run``."""

    @staticmethod
    def convert_from_nx(graph: Any, **options: Any) -> Any:
        """networkx's conversion hook (see :func:`biasedmin.nx_backend._convert.convert_from_nx`)."""
        from ._convert import convert_from_nx

        return convert_from_nx(graph, **options)

    @staticmethod
    def convert_to_nx(obj: Any, *, name: str | None = None) -> Any:
        from ._convert import convert_to_nx

        return convert_to_nx(obj, name=name)

    def __getattr__(self, name: str) -> Any:
        if name not in _MODULE_OF:
            raise AttributeError(name)
        return getattr(importlib.import_module(f"{__name__}.{_MODULE_OF[name]}"), name)

    def __dir__(self) -> list[str]:
        return sorted(set(super().__dir__()) | set(_MODULE_OF))

    @staticmethod
    def can_run(name: str, args: tuple, kwargs: dict) -> bool | str:
        """True, or the reason this call is left to networkx."""
        if name not in _MODULE_OF:
            return f"{name} is not implemented by the biasedmin backend"
        method = kwargs.get("method")
        if method is not None and method not in ("dijkstra", "bellman-ford"):
            return f"method {method!r} is not supported"
        return True

    @staticmethod
    def should_run(name: str, args: tuple, kwargs: dict) -> bool | str:
        return True


backend = BackendInterface()


def get_info() -> dict:
    """networkx's ``backend_info`` entry point: the backend's name and functions, for networkx's docs."""
    return {
        "backend_name": "biasedmin",
        "project": "biasedmin",
        "package": "biasedmin",
        "short_summary": "Shortest paths by biased min-consensus (exact event-triggered BMC).",
        "functions": {name: {} for name in _MODULE_OF},
        "default_config": {},
    }
