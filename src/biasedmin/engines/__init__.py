"""Engine dispatch: ``backend=`` names an engine; every engine implements :class:`~.base.Engine`.

``numba`` is built in and the default. Others register themselves lazily by name (``dask`` imports
``biasedmin.engines.dask.engine`` on first use, so Dask stays an optional dependency).
"""

from __future__ import annotations

import importlib
from typing import Any

from ..errors import ParameterError
from .base import Engine, IntegrateResult, RelaxResult

__all__ = ["get_engine", "register_engine", "available_backends", "Engine", "RelaxResult", "IntegrateResult"]

_LAZY = {"numba": "biasedmin.engines.numba.engine", "dask": "biasedmin.engines.dask.engine"}
_ENGINES: dict[str, Any] = {}


def register_engine(name: str, engine: Any) -> None:
    """Make ``engine`` available as ``backend=name``."""
    _ENGINES[name] = engine


def available_backends() -> list[str]:
    return sorted(set(_LAZY) | set(_ENGINES))


def get_engine(backend: str | Any = "numba", **options: Any) -> Any:
    """Return the engine for ``backend`` (a name, or an engine object, returned as it is)."""
    if not isinstance(backend, str):
        return backend
    if backend not in _ENGINES:
        if backend not in _LAZY:
            raise ParameterError(f"unknown backend {backend!r}; choose one of {available_backends()}")
        try:
            module = importlib.import_module(_LAZY[backend])
        except ImportError as exc:
            raise ParameterError(f"backend {backend!r} needs an optional dependency: {exc}") from None
        register_engine(backend, module.make_engine)
    factory = _ENGINES[backend]
    return factory(**options) if callable(factory) and not hasattr(factory, "equilibrium") else factory
