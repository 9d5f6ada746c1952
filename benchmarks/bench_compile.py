"""First-run compile: ``biasedmin compile`` on an empty numba cache with one process and with one per core (the
default, ``--jobs 0``), one after the other in the same minutes; then a second run on the filled cache (what every
later start costs: loading). Prints the wall seconds, the process seconds of the command and all its processes
(its lanes included: every descendant is waited for), the kernels compiled and the ratio. Run::

    PYTHONPATH=src python benchmarks/bench_compile.py [--jobs 1,0] [--only PART]
"""

from __future__ import annotations

import argparse
import os
import re
import resource
import subprocess
import sys
import tempfile
import time


def _children_cpu() -> float:
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def compile_once(jobs: int, cache: str, only: list[str]) -> tuple[float, float, int, str]:
    """Wall seconds, process seconds, kernels compiled and the last line of ``biasedmin compile --jobs JOBS`` into
    ``cache``."""
    env = {**os.environ, "NUMBA_CACHE_DIR": cache, "COLUMNS": "200"}
    args = [sys.executable, "-m", "biasedmin", "compile", "--jobs", str(jobs)]
    for part in only:
        args += ["--only", part]
    t0, c0 = time.perf_counter(), _children_cpu()
    proc = subprocess.run(args, capture_output=True, text=True, env=env, check=True)
    wall, cpu = time.perf_counter() - t0, _children_cpu() - c0
    last = proc.stderr.strip().splitlines()[-1]
    m = re.match(r"compiled (\d+) kernels", last)
    return wall, cpu, int(m.group(1)) if m else 0, last


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--jobs", default="1,0", help="comma list of --jobs values (0: one process per core)")
    ap.add_argument("--only", action="append", default=[], help="a part, as biasedmin compile --only")
    args = ap.parse_args()
    rows = []
    for jobs in (int(j) for j in args.jobs.split(",")):
        with tempfile.TemporaryDirectory(prefix="bench-compile-") as cache:
            cold, cold_cpu, kernels, _ = compile_once(jobs, cache, args.only)
            warm, warm_cpu, _, last = compile_once(jobs, cache, args.only)
        rows.append((jobs, cold, cold_cpu, kernels, warm, last))
        print(f"--jobs {jobs}: {cold:6.1f} s cold ({cold_cpu:.1f} s of process time, {kernels} kernels), {warm:5.1f} s "
              f"on the filled cache ({warm_cpu:.1f} s; {last}); load {os.getloadavg()[0]:.1f}", flush=True)
    print(f"\ncores: {os.cpu_count()}")
    print("| --jobs | cold cache [s] | process [s] | kernels | filled cache [s] | cold / first row's |")
    print("|---|---|---|---|---|---|")
    for jobs, cold, cold_cpu, kernels, warm, _ in rows:
        print(f"| {jobs} | {cold:.1f} | {cold_cpu:.1f} | {kernels} | {warm:.1f} | {cold / rows[0][1]:.2f} |")


if __name__ == "__main__":
    main()
