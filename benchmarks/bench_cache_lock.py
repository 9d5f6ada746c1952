"""Process time of numba's ``IndexDataCacheFile.load`` with and without :func:`biasedmin._warmup._locked_saves`'
shared lock (1000 loads of a 100 kB entry, three rounds). Run::

    PYTHONPATH=src python benchmarks/bench_cache_lock.py
"""

from __future__ import annotations

import os
import tempfile
import time

from numba.core import caching

from biasedmin import _warmup as W


def main() -> None:
    with tempfile.TemporaryDirectory(prefix="bench-cache-lock-") as folder:
        rounds(caching.IndexDataCacheFile(folder, "f", "stamp"))


def rounds(entry: caching.IndexDataCacheFile) -> None:
    entry.save("k", b"x" * 100_000)

    def per_load() -> float:
        t = time.process_time()
        for _ in range(1000):
            entry.load("k")
        return (time.process_time() - t) * 1e3  # us per load

    for _ in range(3):
        plain = per_load()
        with W._locked_saves():
            locked = per_load()
        print(f"per load: {plain:.1f} us plain, {locked:.1f} us under the lock (load {os.getloadavg()[0]:.2f})")


if __name__ == "__main__":
    main()
