"""First-run compile: ``biasedmin compile`` on an empty numba cache with one process and with one per core (the
default, ``--jobs 0``), one after the other in the same minutes; then a second run on the filled cache (what every
later start costs: loading). Prints the wall seconds, the kernels compiled and the ratio. Run::

    PYTHONPATH=src python benchmarks/bench_compile.py [--jobs 1,0] [--only PART]
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import time


def compile_once(jobs: int, cache: str, only: list[str]) -> tuple[float, int, str]:
    """Wall seconds, kernels compiled and the last line of ``biasedmin compile --jobs JOBS`` into ``cache``."""
    env = {**os.environ, "NUMBA_CACHE_DIR": cache, "COLUMNS": "200"}
    args = [sys.executable, "-m", "biasedmin", "compile", "--jobs", str(jobs)]
    for part in only:
        args += ["--only", part]
    t0 = time.perf_counter()
    proc = subprocess.run(args, capture_output=True, text=True, env=env, check=True)
    wall = time.perf_counter() - t0
    last = proc.stderr.strip().splitlines()[-1]
    m = re.match(r"compiled (\d+) kernels", last)
    return wall, int(m.group(1)) if m else 0, last


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--jobs", default="1,0", help="comma list of --jobs values (0: one process per core)")
    ap.add_argument("--only", action="append", default=[], help="a part, as biasedmin compile --only")
    args = ap.parse_args()
    rows = []
    for jobs in (int(j) for j in args.jobs.split(",")):
        with tempfile.TemporaryDirectory(prefix="bench-compile-") as cache:
            cold, kernels, _ = compile_once(jobs, cache, args.only)
            warm, _, last = compile_once(jobs, cache, args.only)
        rows.append((jobs, cold, kernels, warm, last))
        print(f"--jobs {jobs}: {cold:6.1f} s cold ({kernels} kernels), {warm:5.1f} s on the filled cache ({last}); "
              f"load {os.getloadavg()[0]:.1f}", flush=True)
    print(f"\ncores: {os.cpu_count()}")
    print("| --jobs | cold cache [s] | kernels | filled cache [s] | cold / first row's |")
    print("|---|---|---|---|---|")
    for jobs, cold, kernels, warm, _ in rows:
        print(f"| {jobs} | {cold:.1f} | {kernels} | {warm:.1f} | {cold / rows[0][1]:.2f} |")


if __name__ == "__main__":
    main()
