"""Progress of long operations: the library reports it, a front end (the CLI) shows it.

Library code wraps a long step in :func:`task` and updates it (``t.update(done)``), or hands a compiled
kernel the task's ``counter`` (an int64 array the kernel writes while it runs; the kernel must release the
GIL, ``nogil=True``, for the display to move meanwhile). Nothing is shown, and nothing costs more than a
function call, unless a front end installed a reporter with :func:`showing`: a rich progress bar on a
terminal, otherwise a plain line on the stream every few seconds (only for steps that last that long, so
short commands print nothing).

Examples
--------
>>> from biasedmin import _progress
>>> with _progress.task("counting", total=3) as t:
...     for i in range(3):
...         t.update(i + 1)
>>> t.completed
3
"""

from __future__ import annotations

import contextlib
import threading
import time
from collections.abc import Callable, Iterator
from typing import Any, TextIO

__all__ = ["Task", "task", "showing", "PlainReporter", "RichReporter", "compiling"]


class Task:
    """One long step: ``description``, ``total`` (None: unknown) and how much is done."""

    def __init__(self, description: str, total: float | None = None,
                 poll: Callable[[], float] | None = None) -> None:
        self.description, self.total, self.poll = description, total, poll
        self.completed: float = 0
        self.started = time.monotonic()
        self._counter: Any = None

    @property
    def counter(self) -> Any:
        """A one-element int64 array for a compiled kernel to write the amount done into (read by the
        display while the kernel runs)."""
        if self._counter is None:
            import numpy as np

            self._counter = np.zeros(1, dtype=np.int64)
        return self._counter

    def update(self, completed: float | None = None, *, description: str | None = None) -> None:
        if completed is not None:
            self.completed = completed
        if description is not None:
            self.description = description

    def done(self) -> float:
        """The amount done now (the poll, else the counter, else the last update)."""
        if self.poll is not None:
            with contextlib.suppress(Exception):
                return float(self.poll())
        if self._counter is not None:
            return float(max(self.completed, int(self._counter[0])))
        return float(self.completed)


_REPORTERS: list[Any] = []


@contextlib.contextmanager
def task(description: str, total: float | None = None, poll: Callable[[], float] | None = None) -> Iterator[Task]:
    """Report a long step to the installed reporter (if any) while the block runs."""
    t = Task(description, total, poll)
    rep = _REPORTERS[-1] if _REPORTERS else None
    if rep is not None:
        rep.add(t)
    try:
        yield t
    finally:
        if rep is not None:
            rep.remove(t)


def compiling(kernel: str | None) -> None:
    """Tell the installed reporter that numba is compiling ``kernel`` (None: done)."""
    if _REPORTERS:
        _REPORTERS[-1].compiling = kernel


class _Reporter:
    """Shows the running tasks from a daemon thread that wakes every ``tick`` seconds."""

    tick = 0.2

    def __init__(self) -> None:
        self.tasks: list[Task] = []
        self.compiling: str | None = None
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None

    def add(self, t: Task) -> None:
        with self._lock:
            self.tasks.append(t)
        if self._thread is None:
            self._thread = threading.Thread(target=self._run, name="biasedmin-progress", daemon=True)
            self._thread.start()

    def remove(self, t: Task) -> None:
        with self._lock:
            if t in self.tasks:
                self.tasks.remove(t)
            self.removed(t)

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=2)
        self.closed()

    def _run(self) -> None:
        while not self._stop.wait(self.tick):
            with self._lock:
                tasks = list(self.tasks)
                self.show(tasks, time.monotonic())

    def show(self, tasks: list[Task], now: float) -> None: ...

    def removed(self, t: Task) -> None: ...

    def closed(self) -> None: ...


def _line(t: Task, now: float, compiling: str | None) -> str:
    done = t.done()
    text = t.description
    if t.total:
        text += f": {100 * min(done / t.total, 1.0):.0f} % ({done:,.0f} of {t.total:,.0f})"
    text += f", {now - t.started:.0f} s"
    if compiling:
        text += f" (compiling {compiling}, first run only)"
    return text


class PlainReporter(_Reporter):
    """A line on ``stream`` every ``interval`` seconds for the innermost task that has run that long."""

    tick = 0.5

    def __init__(self, stream: TextIO, interval: float = 5.0) -> None:
        super().__init__()
        self.stream, self.interval = stream, interval
        self._last = 0.0

    def show(self, tasks: list[Task], now: float) -> None:
        if not tasks or now - tasks[-1].started < self.interval or now - self._last < self.interval:
            return
        self._last = now
        with contextlib.suppress(OSError, ValueError):
            self.stream.write(" > ".join(t.description for t in tasks[:-1]) + (" > " if len(tasks) > 1 else "")
                              + _line(tasks[-1], now, self.compiling) + "\n")
            self.stream.flush()


class RichReporter(_Reporter):
    """A transient rich progress bar per running task on ``console`` (shown once a task lasts 0.5 s)."""

    def __init__(self, console: Any) -> None:
        super().__init__()
        self.console = console
        self._progress: Any = None
        self._ids: dict[int, Any] = {}

    def show(self, tasks: list[Task], now: float) -> None:
        from rich.progress import BarColumn, Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

        if self._progress is None:
            if not tasks or now - tasks[0].started < 0.5:
                return
            import sys

            # stdout printed while the bar shows goes above it when both are this terminal; never to stderr
            out_tty = sys.stdout.isatty() if hasattr(sys.stdout, "isatty") else False
            self._progress = Progress(SpinnerColumn(), TextColumn("{task.description}"), BarColumn(),
                                      TextColumn("{task.fields[note]}"), TimeElapsedColumn(),
                                      console=self.console, transient=True, redirect_stdout=out_tty,
                                      redirect_stderr=False)
            self._progress.start()
        for t in tasks:
            note = f"compiling {self.compiling} (first run only)" if self.compiling and t is tasks[-1] else ""
            if id(t) not in self._ids:
                self._ids[id(t)] = self._progress.add_task(t.description, total=t.total, note=note)
            self._progress.update(self._ids[id(t)], completed=t.done(), description=t.description, note=note)

    def removed(self, t: Task) -> None:
        tid = self._ids.pop(id(t), None)
        if tid is not None and self._progress is not None:
            self._progress.remove_task(tid)
        if not self.tasks and self._progress is not None:
            self._progress.stop()
            self._progress = None
            self._ids.clear()

    def closed(self) -> None:
        if self._progress is not None:
            self._progress.stop()
            self._progress = None


@contextlib.contextmanager
def showing(reporter: Any) -> Iterator[Any]:
    """Install ``reporter`` (a :class:`PlainReporter` or :class:`RichReporter`) for the block."""
    _REPORTERS.append(reporter)
    try:
        yield reporter
    finally:
        _REPORTERS.remove(reporter)
        reporter.close()
