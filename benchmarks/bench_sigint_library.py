"""Ctrl-C during library calls (``bm.cover`` / ``bm.solve``) at random moments: the outcomes counted.

    python benchmarks/bench_sigint_library.py MODE N [SEED]     MODE: cover | solve | mixed

Each try starts a child interpreter that imports biasedmin, builds the 100 x 140 floor plan (seed 1), prints
"ready" and runs the calls in a loop (cover; the event, synchronous and asynchronous solves; or both in turn). The
parent sends SIGINT at a uniform random moment within [0, SPAN] s (environment, default 4) after "ready" and
classifies the child's end:

- clean: the exception raised is KeyboardInterrupt (possibly raised while handling another one);
- syserr: a SystemError (caused by the KeyboardInterrupt) was raised;
- crash: the child died of a signal (SIGSEGV; or SIGKILL after 60 s: the Ctrl-C was lost);
- other: anything else.

It prints each try (the delay, the outcome, the seconds from the signal to the exception, where it was raised) and
the counts with the load average. ``DELAY=s`` fixes the moment; ``SHOW=1`` prints the child's stderr of the tries
that were not clean or took over a second.
"""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import time

CHILD = r"""
import sys, time, numpy as np, biasedmin as bm
mode = sys.argv[1]
g = bm.datasets.floor_plan(100, 140, seed=1)
s = tuple(int(v) for v in np.argwhere(g.free)[0])
print("ready", flush=True)
k = 0
try:
    while True:
        k += 1
        if mode == "cover" or (mode == "mixed" and k % 2):
            bm.cover(g, s)
        else:
            for m in ("event", "synchronous", "asynchronous"):
                bm.solve(g, [s], method=m)
except BaseException as exc:
    import traceback
    t = time.monotonic()
    chain, e = [], exc
    while e is not None:
        chain.append(type(e).__name__)
        e = e.__cause__ or e.__context__
    tb = traceback.extract_tb(exc.__traceback__)[-1]
    print("CAUGHT", t, "/".join(chain), f"{tb.filename.split('/')[-1]}:{tb.lineno}:{tb.name}", flush=True)
    traceback.print_exc()
    sys.exit(7)
"""


def _try(mode: str, delay: float) -> tuple[str, float, str, str]:
    """One child, one SIGINT ``delay`` s after it is ready: (outcome, seconds to the exception, where, stderr)."""
    p = subprocess.Popen([sys.executable, "-c", CHILD, mode], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True)
    assert p.stdout.readline().strip() == "ready"
    time.sleep(delay)
    t1 = time.monotonic()
    p.send_signal(signal.SIGINT)
    try:
        out, err = p.communicate(timeout=60)
        dt = time.monotonic() - t1
    except subprocess.TimeoutExpired:  # the Ctrl-C was lost: the loop goes on
        p.kill()
        out, err = p.communicate()
        dt = float("inf")
    caught = [ln for ln in out.splitlines() if ln.startswith("CAUGHT ")]
    where = caught[-1].split(None, 2)[2] if caught else err.strip()[-100:]
    if caught:
        dt = float(caught[-1].split()[1]) - t1
    if p.returncode < 0:
        kind = "crash"
    elif p.returncode == 7 and where.split()[0].split("/")[0] == "KeyboardInterrupt":
        kind = "clean"
    elif p.returncode == 7 and "SystemError" in where:
        kind = "syserr"
    else:
        kind = "other"
    return kind, dt, where, err


def main() -> None:
    mode, n = sys.argv[1], int(sys.argv[2])
    rng = random.Random(int(sys.argv[3]) if len(sys.argv) > 3 else 0)
    span = float(os.environ.get("SPAN", "4"))
    counts: dict[str, int] = {}
    times = []
    for i in range(n):
        delay = float(os.environ["DELAY"]) if os.environ.get("DELAY") else rng.uniform(0, span)
        kind, dt, where, err = _try(mode, delay)
        counts[kind] = counts.get(kind, 0) + 1
        times.append(dt)
        print(f"try {i:2d} delay {delay:5.2f} s {kind:6s} {dt:6.3f} s  {where[:100]}", flush=True)
        if (kind != "clean" or dt > 1) and os.environ.get("SHOW"):
            print(err)
    times.sort()
    print("counts", counts, f"signal->exception median {times[len(times) // 2]:.3f} s, max {times[-1]:.3f} s;",
          "load", tuple(round(v, 2) for v in os.getloadavg()))


if __name__ == "__main__":
    main()
