"""Compiling biasedmin's numba kernels: one specialisation per argument types, notice of first compiles, and
compiling ahead (``biasedmin compile``).

Every kernel is declared with :func:`njit` below instead of :func:`numba.njit`. The difference: numba compiles
a kernel called from another kernel once per *literal value* of each constant argument (``_stage(..., 0)`` and
``_stage(..., s)`` are two compiles of the same code, ``f(x, 1)`` and ``f(x, -1)`` two more); here a kernel is
compiled once per argument *types*, as a call from Python would be. That halved the cold compile time of the
ODE and coverage kernels (see ``biasedmin compile --help``). Compilation stays lazy: nothing is compiled at
import, each kernel is compiled for the types of its first call, and cached on disk (``cache=True``).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import numba
from numba.core import event, types
from numba.core.registry import CPUDispatcher

__all__ = ["njit", "Kernel", "KERNELS", "compile_events", "NOTICE"]

#: Printed on a terminal the moment the first kernel starts compiling (see :func:`biasedmin.cli.main`).
NOTICE = "compiling biasedmin's kernels for this machine (first run only; `biasedmin compile` does it ahead)"

#: Every kernel declared with :func:`njit`, in declaration order.
KERNELS: list[Kernel] = []


class Kernel(CPUDispatcher):
    """A numba CPU dispatcher that types a call from another kernel by the plain types of its arguments.

    numba's own dispatcher compiles the callee for the literal type of a constant argument
    (``Literal[int](0)``), so each constant at each call site is one more compile of the whole callee.
    """

    def get_call_template(self, args: tuple, kws: dict) -> Any:
        return super().get_call_template(tuple(types.unliteral(a) for a in args),
                                         {k: types.unliteral(v) for k, v in kws.items()})


def njit(func: Callable | None = None, *, cache: bool = True, **options: Any) -> Any:
    """:func:`numba.njit` with a :class:`Kernel` dispatcher (no literal specialisation), cached by default.

    Takes numba's target options (``parallel``, ``nogil``, ``fastmath``, ``inline``, ``boundscheck``, ...).
    """
    def wrap(f: Callable) -> Any:
        if numba.config.DISABLE_JIT:
            return f
        targetoptions = {"nopython": True, "boundscheck": None, **options}
        disp = Kernel(py_func=f, locals={}, targetoptions=targetoptions)
        if cache:
            disp.enable_caching()
        KERNELS.append(disp)
        return disp

    return wrap(func) if func is not None else wrap


class _Listener(event.Listener):
    """Calls ``start(name)`` / ``end(name, seconds)`` for each outermost kernel compile (nested compiles of
    the kernels it calls are part of it)."""

    def __init__(self, start: Callable[[str], None] | None, end: Callable[[str, float], None] | None) -> None:
        self.start, self.end, self.stack = start, end, []

    def on_start(self, ev: Any) -> None:
        self.stack.append(time.perf_counter())
        if len(self.stack) == 1 and self.start is not None:
            self.start(_name(ev.data["dispatcher"]))

    def on_end(self, ev: Any) -> None:
        t0 = self.stack.pop()
        if not self.stack and self.end is not None:
            self.end(_name(ev.data["dispatcher"]), time.perf_counter() - t0)


def _name(dispatcher: Any) -> str:
    f = dispatcher.py_func
    return f"{f.__module__.removeprefix('biasedmin.')}.{f.__qualname__}"


@contextmanager
def compile_events(start: Callable[[str], None] | None = None,
                   end: Callable[[str, float], None] | None = None) -> Iterator[None]:
    """Within the block, call ``start(kernel)`` when numba starts compiling a kernel (a real compile, not a
    load from the disk cache) and ``end(kernel, seconds)`` when it is done."""
    with event.install_listener("numba:compile", _Listener(start, end)):
        yield


# ----------------------------------------------------------------------------- compiling ahead
