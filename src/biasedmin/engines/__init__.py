"""Engine dispatch: ``backend=`` names an engine; every engine is an :class:`~.base.Engine`.

``numba`` is built in and the default. Others register themselves lazily by name (``dask`` imports
``biasedmin.engines.dask.engine`` on first use, so Dask stays an optional dependency). A name maps to a
factory (called with the backend options: ``get_engine("dask", client=...)``) or to one engine instance.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from typing import Any

from ..errors import ParameterError
from .base import OPERATIONS, Engine, FieldResult, FieldSupport, IntegrateResult, LinkState, RelaxResult, RoundPlan

__all__ = ["get_engine", "register_engine", "available_backends", "Engine", "FieldResult", "FieldSupport",
           "RelaxResult", "IntegrateResult", "LinkState", "RoundPlan", "OPERATIONS"]

_LAZY = {"numba": "biasedmin.engines.numba.engine", "dask": "biasedmin.engines.dask.engine"}
_FACTORIES: dict[str, Callable[..., Engine]] = {}
_INSTANCES: dict[str, Engine] = {}


def register_engine(name: str, engine: Engine | Callable[..., Engine]) -> None:
    """Make ``engine`` available as ``backend=name``: an :class:`Engine` instance, or a factory that takes the
    backend options and returns one."""
    _INSTANCES.pop(name, None)
    _FACTORIES.pop(name, None)
    if isinstance(engine, Engine):
        _INSTANCES[name] = engine
    elif callable(engine):
        _FACTORIES[name] = engine
    else:
        raise ParameterError(f"register_engine: expected an Engine or a factory of engines, got "
                             f"{type(engine).__name__}")


def available_backends() -> list[str]:
    """Names that ``backend=`` accepts."""
    return sorted(set(_LAZY) | set(_FACTORIES) | set(_INSTANCES))


def get_engine(backend: str | Engine = "numba", options: Mapping[str, Any] | None = None, **more: Any) -> Engine:
    """Return the engine for ``backend``: a name (built with the backend ``options``), or an :class:`Engine`
    instance, returned as it is (it was configured when it was built: options are then refused)."""
    if type(backend) is str and not options and not more and backend in _FACTORIES:
        engine = _FACTORIES[backend]()   # the common call, kept to a few hundred nanoseconds
        if isinstance(engine, Engine):
            return engine
    opts = dict(options or {}, **more)
    if isinstance(backend, Engine):
        if opts:
            raise ParameterError(f"backend options {sorted(opts)} go to an engine built by name; backend is an "
                                 "engine object already (configure it when you build it)")
        return backend
    if not isinstance(backend, str):
        raise ParameterError(f"backend must be a name ({available_backends()}) or an Engine, got "
                             f"{type(backend).__name__}")
    if backend in _INSTANCES:
        if opts:
            raise ParameterError(f"backend {backend!r} is a registered engine object; it takes no options")
        return _INSTANCES[backend]
    if backend not in _FACTORIES:
        if backend not in _LAZY:
            raise ParameterError(f"unknown backend {backend!r}; choose one of {available_backends()}")
        try:
            module = importlib.import_module(_LAZY[backend])
        except ImportError as exc:
            raise ParameterError(f"backend {backend!r} needs an optional dependency: {exc}") from None
        register_engine(backend, module.make_engine)
    engine = _FACTORIES[backend](**opts)
    if not isinstance(engine, Engine):
        raise ParameterError(f"the factory of backend {backend!r} returned {type(engine).__name__}, not an Engine")
    return engine
