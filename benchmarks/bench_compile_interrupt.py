"""Ctrl-C during ``biasedmin compile --jobs 2`` on a cold cache (SIGINT to the process group, as a terminal sends,
6 s in): the command's exit status, the lane processes left after it has ended and for how long, the numba temp
files left in the cache and the lock files left in the temporary folder. Run::

    PYTHONPATH=src python benchmarks/bench_compile_interrupt.py
"""

from __future__ import annotations

import glob
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time


def _lanes(group: int) -> list[str]:
    out = subprocess.run(["pgrep", "-f", "-g", str(group), "_lane_main"], capture_output=True, text=True).stdout
    return out.split()


def main() -> None:
    cache = tempfile.mkdtemp(prefix="bench-interrupt-")
    locks = set(glob.glob(os.path.join(tempfile.gettempdir(), "biasedmin-compile-*.lock")))
    only = ["--only", "solve: continuous", "--only", "cover: paper and smooth", "--only", "simulate"]
    proc = subprocess.Popen([sys.executable, "-m", "biasedmin", "compile", "--jobs", "2", *only],
                            env={**os.environ, "NUMBA_CACHE_DIR": cache}, start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    time.sleep(6)
    print("lanes before:", _lanes(proc.pid))
    os.killpg(proc.pid, signal.SIGINT)
    err = proc.communicate(timeout=60)[1]
    print("exit status", proc.returncode, "| last line:", err.strip().splitlines()[-1])
    t0 = time.monotonic()
    while _lanes(proc.pid) and time.monotonic() - t0 < 120:
        time.sleep(0.05)
    print(f"lanes left: {_lanes(proc.pid)}, the last gone {time.monotonic() - t0:.1f} s after the command ended")
    print("numba temp files left:", [f for _, _, fs in os.walk(cache) for f in fs if ".tmp." in f])
    print("lock files left:", sorted(set(glob.glob(os.path.join(tempfile.gettempdir(),
                                                                "biasedmin-compile-*.lock"))) - locks))
    shutil.rmtree(cache, ignore_errors=True)


if __name__ == "__main__":
    main()
