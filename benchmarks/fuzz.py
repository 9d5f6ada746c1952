"""The long fuzz run: every parser and the CLI for a time budget; prints inputs, outcomes and escapes per target.

    PYTHONPATH=src python benchmarks/fuzz.py --budget 600            # hypothesis, budget split over targets
    PYTHONPATH=src python benchmarks/fuzz.py --targets movingai,cli --budget 60
    PYTHONPATH=src python benchmarks/fuzz.py --atheris movingai -- -max_total_time=60   # coverage-guided (optional)

The targets and strategies are those of ``tests/regressions/test_reliability_fuzz.py`` (its in-suite run is a fixed
small budget). An escape is any exception other than a ``BiasedMinError`` subclass (CLI: an exit code other than
0/2/3/4/5, a traceback, or a multi-line error), an input file modified, or an input that took longer than
``--timeout`` seconds (a hang). Exit status 1 when anything escaped.
"""

from __future__ import annotations

import argparse
import signal
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))  # error_catalogue, imported by the fuzz targets
sys.path.insert(0, str(ROOT / "tests" / "regressions"))
sys.path.insert(0, str(ROOT / "src"))


class Hang(Exception):
    pass


def _alarm(_sig, _frame):
    raise Hang


def _outcome(fn, timeout: float) -> str:
    """'ok', 'error' (a BiasedMinError), 'hang' or 'escape: ...'."""
    import biasedmin as bm

    signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, timeout)
    try:
        problem = fn()
    except Hang:
        return "hang"
    except bm.BiasedMinError:
        return "error"
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
    return "ok" if problem is None else f"escape: {problem}"


def _target(name: str, c: Counter, esc: list[str], timeout: float):
    """(strategy, one-input function) for a target; outcomes are counted in ``c``, escapes kept in ``esc``."""
    import test_reliability_fuzz as fz

    import biasedmin as bm

    if name == "cli":
        def one_cli(argv):
            with tempfile.TemporaryDirectory() as d:
                tmp = Path(d)
                fz.cli_files(tmp)
                before = fz._digests(tmp)
                before.pop("exists.png")  # an output target (--force may replace it); the rest are inputs
                res = _outcome(lambda: fz.run_cli(tmp, argv), timeout)
                if res == "ok" and {k: v for k, v in fz._digests(tmp).items() if k in before} != before:
                    res = f"escape: an input changed for {argv}"
            c[res.split(":")[0]] += 1
            if res not in ("ok", "error"):
                esc.append(f"{res} {argv}"[:500])
        return fz.cli_argv(), one_cli

    _, strategy, write, parse = next(t for t in fz.TARGETS if t[0] == name)

    def parse_counted(path):
        try:
            parse(path)
        except bm.BiasedMinError:
            c["rejected"] += 1
            raise
        c["accepted"] += 1

    def one(payload):
        res = _outcome(lambda: fz.check(write, parse_counted, payload), timeout)
        c[res.split(":")[0]] += 1
        if res not in ("ok", "error"):
            esc.append(f"{res} payload={payload!r}"[:500])
    return strategy, one


def run_hypothesis(targets: list[str], budget: float, timeout: float, chunk: int = 100) -> dict[str, Counter]:
    import warnings

    from hypothesis import HealthCheck, given, settings

    stats: dict[str, Counter] = {}
    escapes: dict[str, list[str]] = {}
    per = budget / len(targets)
    for name in targets:
        c = stats.setdefault(name, Counter())
        esc = escapes.setdefault(name, [])
        strategy, one = _target(name, c, esc, timeout)
        end = time.perf_counter() + per
        seed = 0
        while time.perf_counter() < end:
            test = settings(max_examples=chunk, deadline=None, database=None, derandomize=False,
                            suppress_health_check=list(HealthCheck))(given(strategy)(one))
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                test()
            seed += 1
        total = c["ok"] + c["escape"] + c["hang"] + c["error"]
        print(f"{name:10s} {total:7d} inputs  accepted {c['accepted']:6d}  rejected (BiasedMinError) "
              f"{c['rejected'] + c['error']:6d}  escapes {c['escape']}  hangs {c['hang']}", flush=True)
        for e in esc[:5]:
            print("    ", e)
    return stats


def run_atheris(name: str, argv: list[str]) -> None:  # pragma: no cover - optional, coverage-guided
    """Feed atheris bytes to one parser target (bytes written to the target's file)."""
    import atheris

    with atheris.instrument_imports(include=["biasedmin"]):  # coverage feedback from biasedmin's code
        import test_reliability_fuzz as fz

        import biasedmin as bm
    _, _, write, parse = next(t for t in fz.TARGETS if t[0] == name)

    def one(data: bytes) -> None:
        if name == "ros":
            fdp = atheris.FuzzedDataProvider(data)
            payload = (fdp.ConsumeBytes(fdp.ConsumeIntInRange(0, len(data))), fdp.ConsumeBytes(len(data)))
        elif name == "read_map":
            payload = ((".png", ".pgm", ".map", ".yaml")[data[0] % 4] if data else ".map", data[1:])
        else:
            payload = data
        with tempfile.TemporaryDirectory() as d:
            path = write(Path(d), payload)
            try:
                parse(path)
            except bm.BiasedMinError:
                pass

    atheris.Setup([sys.argv[0], *argv], one)
    atheris.Fuzz()


#: the parser targets of tests/regressions/test_reliability_fuzz.py, plus the CLI
TARGET_NAMES = ["edgelist", "movingai", "scen", "image_png", "image_pgm", "ros", "read_map", "cli"]


def main() -> int:
    names = TARGET_NAMES
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--budget", type=float, default=600.0, help="total seconds, split evenly over the targets")
    ap.add_argument("--targets", default=",".join(names), help=f"comma-separated subset of {','.join(names)}")
    ap.add_argument("--timeout", type=float, default=20.0, help="seconds one input may take before it is a hang")
    ap.add_argument("--atheris", metavar="TARGET", help="coverage-guided fuzzing of one parser with atheris")
    args, rest = ap.parse_known_args()
    if args.atheris:
        run_atheris(args.atheris, [a for a in rest if a != "--"])
        return 0
    targets = [t for t in args.targets.split(",") if t]
    unknown = set(targets) - set(names)
    if unknown:
        ap.error(f"unknown target(s) {sorted(unknown)}; choose from {names}")
    t0 = time.perf_counter()
    stats = run_hypothesis(targets, args.budget, args.timeout)
    bad = sum(c["escape"] + c["hang"] for c in stats.values())
    n = sum(c["ok"] + c["escape"] + c["hang"] + c["error"] for c in stats.values())
    print(f"total {n} inputs in {time.perf_counter() - t0:.0f} s: {bad} escapes/hangs")
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
