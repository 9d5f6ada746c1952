"""Ctrl-C during a library call (``bm.cover``, ``bm.solve``, ...): a clean KeyboardInterrupt, soon.

Python runs its SIGINT handler between the bytecodes of whatever Python code runs next. While a compiled
kernel runs, that can be Python called *from* compiled or foreign code, which does not pass an exception on:

- numba's compiled code fetches constants with its C helper ``numba_unpickle``, which calls
  ``numba.core.serialize._numba_unpickle`` (for instance the ``ndarray`` type of every array a kernel returns,
  boxed at its end). Raised there, the KeyboardInterrupt makes the helper return NULL, which the kernel's code
  does not check: it passes NULL on as the array's type (NumPy then dereferences it: SIGSEGV), or calls the
  helper again with the exception set (``SystemError: ... returned a result with an exception set``, caused by
  the KeyboardInterrupt).
- llvmlite's ctypes callbacks (its object cache's, while numba loads a cached kernel): ctypes prints
  "Exception ignored" and drops the KeyboardInterrupt (the call goes on: the Ctrl-C is lost), or LLVM goes on
  with no buffer (SIGSEGV).
- finalizers (``__del__``, ``weakref.finalize``): Python drops the exception.

:func:`guard` (a decorator of the library's entry points) replaces, for the duration of the outermost call,
Python's default SIGINT handler with :func:`_handler`: it raises KeyboardInterrupt at once where no frame of
the interrupted stack is one of those callbacks (as the default handler would), and otherwise trips the signal
again (``_thread.interrupt_main``), so that it is handled anew at the interpreter's next check, until it lands
in a safe frame: in practice on the kernel call's return. The original handler is always restored. Nothing is
changed outside the main thread, or where SIGINT has another handler than Python's default (the ``biasedmin``
command's child ignores it: its parent kills it, see :mod:`biasedmin._interrupt`; a user's own handler).
"""

from __future__ import annotations

import _thread
import contextlib
import functools
import signal
import sys
import threading
import time
from collections.abc import Callable
from types import FrameType
from typing import Any, TypeVar

F = TypeVar("F", bound=Callable[..., Any])

#: The source files whose frames are callbacks from C that drop or mishandle an exception (see above), filled
#: on first use: numba's unpickler of constants, and llvmlite's ffi wrapper (a frame it called runs inside a C
#: call: a ctypes callback).
_FILES: dict[str, str] = {}


def _files() -> dict[str, str]:
    if not _FILES:
        for key, name in (("serialize", "numba.core.serialize"), ("ffi", "llvmlite.binding.ffi"),
                          ("weakref", "weakref")):
            mod = sys.modules.get(name)
            _FILES[key] = getattr(mod, "__file__", None) or f"<no {name}>"
    return _FILES


def _safe(frame: FrameType | None) -> bool:
    """Whether a KeyboardInterrupt raised in ``frame`` propagates to its callers: no frame of the stack is
    numba's constant unpickler, a callback from llvmlite's C calls, or a finalizer."""
    files = _files()
    f = frame
    while f is not None:
        code, back = f.f_code, f.f_back
        if code.co_filename == files["serialize"] or code.co_name == "__del__":
            return False
        if code.co_filename == files["weakref"] and code.co_name == "__call__":  # weakref.finalize's callback
            return False
        if back is not None and back.f_code.co_filename == files["ffi"]:  # called while ffi waits on C
            return False
        f = back
    return True


class _State:
    """The deferred Ctrl-C: ``deferred`` while a SIGINT waits for a safe frame; ``lock`` orders the watcher's
    trips against the guard's end (no trip after the original handler is back)."""

    lock = threading.RLock()  # reentrant: the handler may run in the main thread while it holds the lock
    deferred = False
    watching = False
    active = False  # an outermost guarded call is running (in the main thread)
    armed: list = []  # the frames given our tracer while deferred (main thread only)


def _watch() -> None:
    """The watcher thread (where a tracer is already set: a debugger, coverage): trips SIGINT again every
    millisecond while one is deferred. Not from the handler itself: the interpreter would handle that trip
    inside the handler, recursively, in the same unsafe place."""
    while True:
        time.sleep(0.001)
        with _State.lock:
            if not _State.deferred:
                _State.watching = False
                return
            _thread.interrupt_main()


def _line(frame: FrameType, event: str, arg: Any) -> Any:
    """The tracer while a Ctrl-C is deferred: raises it at the first line (or call) run in a safe frame, that
    is right after the kernel call returns; callbacks' frames are not traced."""
    if not _State.deferred:
        return None
    if _safe(frame):
        _disarm()
        _State.deferred = False
        raise KeyboardInterrupt
    return None if event == "call" else _line


def _arm(frame: FrameType | None) -> None:
    """Trace the lines of the interrupted stack's frames (and the calls of new ones) until one is safe.
    The signal's frame is inside the callback; its callers resume once the kernel returns."""
    f = frame
    while f is not None:
        f.f_trace, f.f_trace_lines = _line, True
        _State.armed.append(f)
        f = f.f_back
    sys.settrace(_line)


def _disarm() -> None:
    if _State.armed:
        sys.settrace(None)
        for f in _State.armed:
            f.f_trace = None
        _State.armed.clear()


def _handler(signum: int, frame: FrameType | None) -> None:
    if _safe(frame):
        with _State.lock:
            _State.deferred = False
        raise KeyboardInterrupt
    with _State.lock:
        _State.deferred = True
        if _State.armed or _State.watching:
            return
        if sys.gettrace() is None:  # the deterministic way: the next line run in a safe frame raises
            _arm(frame)
        else:  # a tracer is someone else's (a debugger, coverage): left alone, the signal is tripped again
            _State.watching = True
            _thread.start_new_thread(_watch, ())


def _checkpoint() -> None:
    """Does nothing: its call is where the interpreter handles a SIGINT still tripped (entering a function is
    one of its checks), while :func:`_handler` is still installed."""


def _leave(old: Any) -> None:
    """The end of the outermost guarded call: a Ctrl-C still deferred raises here; ``old`` is put back."""
    with _State.lock:  # the watcher trips no more; one tripped already is handled in _checkpoint, by us
        was, _State.deferred = _State.deferred, False
        _disarm()
    try:
        _checkpoint()
        if was:  # deferred, and its trip not yet sent: the call ended first, the Ctrl-C still counts
            raise KeyboardInterrupt
    finally:
        with contextlib.suppress(ValueError, OSError, TypeError):
            signal.signal(signal.SIGINT, old)
        with _State.lock:  # deferred again in _checkpoint (a guarded call inside a callback): dropped
            _State.deferred = False
            _disarm()


def guard(fn: F) -> F:
    """Decorate a library entry point: a Ctrl-C during its call raises KeyboardInterrupt, never inside
    numba's or llvmlite's callbacks (module docstring). Costs two ``signal.signal`` calls per outermost call
    (3-9 us); nested guarded calls, and calls outside the main thread, run as they are."""
    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        if threading.current_thread() is not threading.main_thread() or _State.active:
            return fn(*args, **kwargs)
        try:
            old = signal.signal(signal.SIGINT, _handler)
        except (ValueError, OSError):  # no signals here (a subinterpreter)
            return fn(*args, **kwargs)
        _State.active = True
        try:
            if old is not signal.default_int_handler:  # not ours to change: SIG_IGN, a user's handler
                signal.signal(signal.SIGINT, old)
                return fn(*args, **kwargs)
            try:
                return fn(*args, **kwargs)
            finally:
                _leave(old)
        finally:
            _State.active = False

    return wrapper  # type: ignore[return-value]
