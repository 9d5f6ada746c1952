"""Ctrl-C during a library call (``bm.cover``, ``bm.solve``): a clean KeyboardInterrupt (biasedmin/_sigint.py).

Before the guard, a SIGINT handled while a compiled kernel ran Python callbacks surfaced as a ``SystemError``
caused by the KeyboardInterrupt (numba's constant unpickler, called from the kernel's code), killed the
process (SIGSEGV), or was lost (llvmlite's ctypes callbacks drop exceptions); 7 of 60 SIGINTs at random moments
of ``bm.cover`` on a floor plan (benchmarks/README.md, session 17, trim17). Random moments hit those callbacks
rarely, so here the SIGINT is tripped (``_thread.interrupt_main``, the effect of a signal's arrival) inside
them: in numba's unpickler (a wrapper standing in for it, under its file and name, as the C helper calls it) and
in the hook that llvmlite's object-cache callback calls while numba loads a cached kernel. Checked to fail
without the guard: the load-time trip is lost (the call returns), the unpickler's is a SystemError or SIGSEGV.
"""

from __future__ import annotations

import _thread
import json
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import biasedmin as bm
from biasedmin import _sigint

# the script: the hooks are wrapped before any kernel is loaded (the C helper keeps the unpickler it first
# finds; numba's engine keeps the hooks it is given when it starts); each call below runs with a trip armed
# at its k-th callback and prints one JSON line: what it raised, seconds from the trip, callbacks seen
_SCRIPT = r"""
import _thread, json, signal, sys, time
import numba.core.codegen as CG
import numba.core.serialize as S
import numpy as np

# Python's default handler, as a library user's process has it (a shell's background job inherits SIGINT ignored)
signal.signal(signal.SIGINT, signal.default_int_handler)
arm = {"unpickle": 0, "getbuffer": 0}
seen = {"unpickle": 0, "getbuffer": 0, "t": None}

def hit(kind):
    seen[kind] += 1
    if arm[kind] and seen[kind] == arm[kind]:
        seen["t"] = time.monotonic()
        _thread.interrupt_main()

ns = {"orig": S._numba_unpickle, "hit": hit}
exec(compile("def _numba_unpickle(a, b, h):\n    hit('unpickle')\n    return orig(a, b, h)\n", S.__file__, "exec"), ns)
S._numba_unpickle = ns["_numba_unpickle"]
getbuffer = CG.JITCodeLibrary._object_getbuffer_hook.__func__
def hook(cls, module):
    hit("getbuffer")
    return getbuffer(cls, module)
CG.JITCodeLibrary._object_getbuffer_hook = classmethod(hook)

import biasedmin as bm
g = bm.datasets.room_grid(3, 4, 5, seed=2)
s = tuple(int(v) for v in np.argwhere(g.free)[0])
calls = {"cover": lambda: bm.cover(g, s), "solve": lambda: bm.solve(g, [s], method="synchronous")}
for name, kind, k in [tuple(a.split(":")) for a in sys.argv[1:]]:
    arm = {"unpickle": 0, "getbuffer": 0}
    arm[kind], seen["t"] = seen[kind] + int(k), None
    try:
        calls[name]()
        out = {"raised": None}
    except BaseException as exc:
        chain, e = [], exc
        while e is not None:
            chain.append(type(e).__name__)
            e = e.__cause__ or e.__context__
        out = {"raised": chain, "dt": time.monotonic() - seen["t"] if seen["t"] else None}
    out.update(call=name, kind=kind, k=int(k), tripped=seen["t"] is not None,
               handler=signal.getsignal(signal.SIGINT) is signal.default_int_handler)
    print(json.dumps(out), flush=True)
arm = {"unpickle": 0, "getbuffer": 0}
bm.cover(g, s)  # after all that, a plain call still plans
print(json.dumps({"done": True}), flush=True)
"""

# (call, callback, k-th callback from now): trips while solve, then cover, load their kernels (getbuffer), then
# in the unpickler at its first, 40th and 120th call of a cover (of 176 since session 18's compiled walks; 402
# before: a cover that calls its kernels fewer times unpickles fewer constants)
_MOMENTS = ["solve:getbuffer:1", "cover:getbuffer:3", "cover:unpickle:1", "cover:unpickle:40", "cover:unpickle:120"]


@pytest.mark.skipif(not hasattr(signal, "SIGINT") or sys.platform == "win32", reason="POSIX signals")
def test_sigint_in_numba_callbacks_is_a_clean_keyboard_interrupt():
    proc = subprocess.run([sys.executable, "-c", _SCRIPT, *_MOMENTS], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, f"died (return code {proc.returncode}): {proc.stdout}\n{proc.stderr[-3000:]}"
    lines = [json.loads(line) for line in proc.stdout.splitlines() if line.startswith("{")]
    assert len(lines) == len(_MOMENTS) + 1 and lines[-1] == {"done": True}, proc.stdout + proc.stderr[-3000:]
    for out in lines[:-1]:
        assert out["tripped"], f"the callback was not called as often as armed: {out}"
        # KeyboardInterrupt itself, not a SystemError caused by it; not lost (the call returning)
        assert out["raised"] and out["raised"][0] == "KeyboardInterrupt", out
        assert "SystemError" not in out["raised"], out
        assert out["dt"] < 5.0, f"{out['dt']:.2f} s from the Ctrl-C to KeyboardInterrupt: {out}"
        assert out["handler"], f"the original SIGINT handler was not restored: {out}"
    assert "Exception ignored" not in proc.stderr, proc.stderr[-3000:]


class _Finalized:
    """Trips SIGINT in its finalizer: a KeyboardInterrupt raised there would be dropped by Python."""

    def __del__(self) -> None:
        _thread.interrupt_main()


@pytest.fixture
def default_sigint():
    old = signal.signal(signal.SIGINT, signal.default_int_handler)  # pytest's workers may run with another
    yield
    signal.signal(signal.SIGINT, old)


@pytest.mark.parametrize("tracer", [False, True])
def test_a_ctrl_c_in_a_finalizer_raises_after_it(default_sigint, tracer):
    # tracer: someone else's (a debugger, coverage) is left in place; the signal is tripped again instead
    steps = []

    @_sigint.guard
    def call() -> None:
        _Finalized()  # dropped at once: its __del__ runs here
        steps.append("after")  # the deferred Ctrl-C raises at this line already (the first run in a safe frame)
        t = time.monotonic()
        while time.monotonic() - t < 2:
            pass
        steps.append("looped")  # not here (the end of the call, where it would raise at the latest)

    old = sys.gettrace()
    sys.settrace((lambda frame, event, arg: None) if tracer else None)
    try:
        with pytest.raises(KeyboardInterrupt):
            call()
    finally:
        sys.settrace(old)
    assert "looped" not in steps and (tracer or not steps), steps
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_handler_restored_and_left_alone(default_sigint):
    g = bm.GridMap(np.ones((4, 5), bool), connectivity=4)
    bm.cover(g, (0, 0))
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    with pytest.raises(bm.DestinationError):  # restored on an error too
        bm.cover(g, (9, 9))
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler

    def mine(signum, frame):
        raise RuntimeError("mine")

    signal.signal(signal.SIGINT, mine)  # a user's own handler is not replaced
    seen = []

    @_sigint.guard
    def call() -> None:
        seen.append(signal.getsignal(signal.SIGINT))

    call()
    assert seen == [mine] and signal.getsignal(signal.SIGINT) is mine


def test_nested_calls_install_once(default_sigint):
    seen = []

    @_sigint.guard
    def inner() -> None:
        seen.append(signal.getsignal(signal.SIGINT))

    @_sigint.guard
    def outer() -> None:
        inner()
        seen.append(signal.getsignal(signal.SIGINT))

    outer()
    assert seen == [_sigint._handler, _sigint._handler]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
