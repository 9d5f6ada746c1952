"""Ctrl-C at any moment of a ``biasedmin`` command: exit 130, one line, no partial file.

A compiled kernel cannot be interrupted: numba's code never returns to the interpreter, so Python's
SIGINT handler runs only after the kernel ends, and a signal during a compile or at the boundary of a kernel
call can surface as ``SystemError`` or worse. So the command runs in a forked child process that ignores
SIGINT, and the parent only waits: on SIGINT, SIGTERM or SIGHUP it kills the child (SIGKILL, at once),
removes the temporary files the child's writers had open (:func:`biasedmin._output.atomic_output` announces
each one to :func:`announce` before creating it), prints ``interrupted`` and exits with 128 + the signal
number (130 for Ctrl-C). An output file is therefore either absent, the old one, or the complete new one.

Where fork is unsuitable (not POSIX, other threads running, standard streams that are not the process's
file descriptors 1 and 2, as under pytest's ``capsys``) the command runs in-process and a Ctrl-C is caught
as :class:`KeyboardInterrupt` once the running kernel has returned.
"""

from __future__ import annotations

import contextlib
import ctypes
import glob
import os
import signal
import sys
import threading
from collections.abc import Callable
from pathlib import Path

#: In the child: the pipe's write end on which :func:`announce` sends each temporary file's pattern.
_PIPE: list[int] = []
_SIGNALS = ("SIGINT", "SIGTERM", "SIGHUP")


def _cli_process() -> bool:
    """Whether this interpreter is running the ``biasedmin`` command (``python -m biasedmin`` or the script)."""
    argv0 = sys.argv[0] if sys.argv else ""
    return argv0 == "-m" or os.path.basename(argv0) in ("biasedmin", "biasedmin.exe", "biasedmin-script.py")


def _exit_interrupted(signum: int, frame: object) -> None:
    os.write(2, b"interrupted\n")
    os._exit(128 + signum)


def guard_import() -> None:
    """While the command's modules are imported (before :func:`supervise` takes over), a Ctrl-C exits 130
    with one line instead of a traceback. Does nothing for library users (``import biasedmin``)."""
    if _cli_process() and threading.current_thread() is threading.main_thread():
        with contextlib.suppress(ValueError, OSError):
            signal.signal(signal.SIGINT, _exit_interrupted)


def announce(folder: Path, prefix: str, suffix: str) -> None:
    """Tell the supervising parent (if any) that a temporary file ``folder/prefix*suffix`` is about to be
    created; it removes such files if it has to kill this process. One small atomic write on a pipe."""
    if _PIPE:
        msg = f"{folder}\0{prefix}\0{suffix}\n".encode("utf-8", "surrogateescape")
        if len(msg) <= 4096:  # PIPE_BUF: written whole or not at all
            with contextlib.suppress(OSError):
                os.write(_PIPE[0], msg)


def die_with(parent: int) -> None:
    """SIGKILL to this process when its parent dies (Linux ``prctl(PR_SET_PDEATHSIG)``; elsewhere nothing), so that
    a helper process never outlives the command that started it (the supervisor kills that one with SIGKILL, which
    runs no cleanup); where the parent (pid ``parent``) is gone already, leave at once."""
    with contextlib.suppress(OSError, AttributeError, TypeError):
        ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGKILL), 0, 0, 0)  # 1: PR_SET_PDEATHSIG
    if os.getppid() != parent:  # the parent died before prctl took effect
        os._exit(1)


def pid_tag() -> str:
    """A part of temporary file names that tells this process's files from another's: its pid."""
    return str(os.getpid())


def can_fork() -> bool:
    if os.name != "posix" or not hasattr(os, "fork") or os.environ.get("BIASEDMIN_NO_FORK"):
        return False
    if threading.active_count() > 1:
        return False
    try:
        return sys.stdout.fileno() == 1 and sys.stderr.fileno() == 2
    except (AttributeError, OSError, ValueError):
        return False


class _Stop(BaseException):
    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum


def _raise_stop(signum: int, frame: object) -> None:
    for name in _SIGNALS:  # a second Ctrl-C while cleaning up changes nothing
        with contextlib.suppress(ValueError, OSError):
            signal.signal(getattr(signal, name), signal.SIG_IGN)
    raise _Stop(signum)


def supervise(command: Callable[[], int]) -> int:
    """Run ``command()`` (which returns an exit code) in a child process; return its exit code, or
    128 + N after killing it on signal N (SIGINT, SIGTERM, SIGHUP)."""
    if not can_fork():
        return _in_process(command)
    for stream in (sys.stdout, sys.stderr):
        stream.flush()
    read_fd, write_fd = os.pipe()
    parent, pid, old = os.getpid(), None, {}
    try:
        for name in _SIGNALS:
            if hasattr(signal, name):
                old[name] = signal.signal(getattr(signal, name), _raise_stop)
        pid = os.fork()
        if pid == 0:  # the child: never returns
            _child(command, read_fd, write_fd)
        os.close(write_fd)
        write_fd = -1
        _, status = os.waitpid(pid, 0)
        code = os.waitstatus_to_exitcode(status)
    except _Stop as stop:
        if os.getpid() != parent:  # a signal in the child before it ignored SIGINT: the parent cleans up
            os._exit(128 + stop.signum)
        return _finish(pid, read_fd, write_fd, stop.signum)
    finally:
        if os.getpid() == parent:
            for name, handler in old.items():
                with contextlib.suppress(ValueError, OSError, TypeError):
                    signal.signal(getattr(signal, name), handler)
    if code < 0:  # the child died of a signal (a crash, or killed from outside): its temporary files go too
        _remove_partials(read_fd)
        os.write(2, f"error: the command was killed by signal {-code} ({_signame(-code)})\n".encode())
        return 128 - code
    os.close(read_fd)
    return code


def _child(command: Callable[[], int], read_fd: int, write_fd: int) -> None:
    code = 1
    try:
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent decides; a kernel cannot be stopped mid-way
        for name in ("SIGTERM", "SIGHUP"):
            if hasattr(signal, name):
                signal.signal(getattr(signal, name), signal.SIG_DFL)
        os.close(read_fd)
        os.set_blocking(write_fd, False)  # the parent reads only at the end: a full pipe must not block us
        _PIPE.append(write_fd)
        code = command()
    except _Stop as stop:  # a signal before SIG_IGN took effect: the parent is killing us anyway
        code = 128 + stop.signum
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
    except BaseException:  # noqa: BLE001 - report like the interpreter would, then leave
        import traceback

        traceback.print_exc()
        code = 1
    finally:
        with contextlib.suppress(BaseException):
            sys.stdout.flush()
            sys.stderr.flush()
        os._exit(code)  # not the parent's atexit handlers (its pytest, its temporary folders)


def _finish(pid: int | None, read_fd: int, write_fd: int, signum: int) -> int:
    if pid is not None:
        with contextlib.suppress(OSError):
            os.kill(pid, signal.SIGKILL)
        with contextlib.suppress(OSError):
            os.waitpid(pid, 0)
    if write_fd >= 0:
        os.close(write_fd)
    _remove_partials(read_fd)
    tty = False
    with contextlib.suppress(OSError, ValueError):
        tty = os.isatty(2)
    # on a terminal: end a progress bar's line and show the cursor again (rich hides it)
    os.write(2, (b"\r\x1b[2K\x1b[?25h" if tty else b"") + b"interrupted\n")
    return 128 + signum


def _remove_partials(read_fd: int) -> None:
    """Remove the temporary files announced on the pipe (the child is dead: nothing writes them now)."""
    data = b""
    os.set_blocking(read_fd, False)
    with contextlib.suppress(OSError):
        while chunk := os.read(read_fd, 65536):
            data += chunk
    os.close(read_fd)
    for line in data.decode("utf-8", "surrogateescape").splitlines():
        try:
            folder, prefix, suffix = line.split("\0")
        except ValueError:
            continue
        for path in glob.glob(os.path.join(glob.escape(folder), glob.escape(prefix) + "*" + glob.escape(suffix))):
            with contextlib.suppress(OSError):
                os.unlink(path)


def _signame(signum: int) -> str:
    try:
        return signal.Signals(signum).name
    except ValueError:
        return "unknown"


def _in_process(command: Callable[[], int]) -> int:
    if signal.getsignal(signal.SIGINT) is _exit_interrupted:  # the import guard: now KeyboardInterrupt again
        with contextlib.suppress(ValueError, OSError):
            signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        return command()
    except KeyboardInterrupt:
        sys.stderr.write("interrupted\n")
        return 130


guard_import()  # on import: the CLI imports this module first (biasedmin/__init__.py)
