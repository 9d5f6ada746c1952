"""Safe output files: written atomically, never over an input, never over an existing file unless forced.

Every writer in biasedmin (figures, videos, arrays, JSON) goes through :func:`atomic_output`, so an
interrupted run (Ctrl-C during ``simulate`` or ``cover``) leaves either the old file or the complete new one,
never a half-written file. A new file gets the mode any tool gives it (``0o666`` less the umask); a replaced
file keeps its mode.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path

from . import _interrupt
from .errors import OutputError

#: Figure formats of ``--image`` (matplotlib's raster formats; by suffix).
IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".tif", ".tiff", ".webp")
#: Animation formats of ``--video`` (imageio: Pillow for GIF, ffmpeg for MP4).
VIDEO_SUFFIXES = (".gif", ".mp4")


def check_suffix(path: str | Path, suffixes: Iterable[str], what: str = "output") -> None:
    """Raise :class:`~biasedmin.OutputError` unless ``path`` ends in one of ``suffixes`` (case-insensitive)."""
    p = Path(path)
    allowed = tuple(s.lower() for s in suffixes)
    listed = ", ".join(allowed)
    if not p.suffix:
        raise OutputError(f"{p}: no suffix to tell the {what} format; supported: {listed}")
    if p.suffix.lower() not in allowed:
        raise OutputError(f"{p}: unsupported {what} format {p.suffix!r}; supported: {listed}")


def _same_file(a: Path, b: str | Path) -> bool:
    """``a`` and ``b`` name one file: the same resolved path, or (hard links) the same inode."""
    try:
        if Path(b).resolve() == a.resolve():
            return True
        return a.exists() and Path(b).exists() and os.path.samefile(a, b)
    except OSError:
        return False


def check_output(path: str | Path, *, force: bool = False, inputs: Iterable[str | Path] = (),
                 suffixes: Iterable[str] | None = None, what: str = "output") -> Path:
    """Validate an output path up front (before any long computation) and return it as a Path.

    Raises :class:`~biasedmin.OutputError` when the path is one of ``inputs`` (even with ``force``), its
    suffix is not one of ``suffixes`` (when given; ``what`` names the format in the message), it exists and
    ``force`` is False, is a directory, or its folder does not exist or is not writable.
    """
    p = Path(path)
    target = p.resolve()
    for src in inputs:
        if _same_file(p, src):
            raise OutputError(f"{p}: refusing to overwrite the input file {src}; choose another output name")
    if p.is_dir():
        raise OutputError(f"{p}: is a directory, expected a file name")
    if suffixes is not None:
        check_suffix(p, suffixes, what)
    if p.exists() and not force:
        raise OutputError(f"{p}: exists; pass --force (force=True) to replace it")
    folder = target.parent
    if not folder.is_dir():
        raise OutputError(f"{p}: folder {folder} does not exist")
    if not os.access(folder, os.W_OK):
        raise OutputError(f"{p}: folder {folder} is not writable")
    return p


_UMASK: int | None = None


def current_umask() -> int:
    """The process umask, read without changing it where the OS allows (Linux: /proc/self/status).

    Elsewhere it is read once by setting and restoring it (the only portable way), and cached.
    """
    global _UMASK
    try:
        with open("/proc/self/status", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    if _UMASK is None:
        _UMASK = os.umask(0o022)
        os.umask(_UMASK)
    return _UMASK


def _final_mode(p: Path) -> int:
    """Mode the written file gets: the replaced file's mode, else 0o666 less the umask (as open() gives)."""
    try:
        return p.stat().st_mode & 0o7777
    except OSError:
        return 0o666 & ~current_umask()


@contextlib.contextmanager
def atomic_output(path: str | Path, *, force: bool = True, inputs: Iterable[str | Path] = (),
                  suffixes: Iterable[str] | None = None, what: str = "output") -> Iterator[Path]:
    """Context manager yielding a temporary path beside ``path``; on success it replaces ``path`` at once.

    The temporary file keeps the target's suffix so that libraries choosing a format by extension
    (matplotlib, imageio, numpy) behave. On any exception (including KeyboardInterrupt) it is removed.
    The checks are :func:`check_output`'s; the file ends with the mode :func:`open` would give it.

    Examples
    --------
    >>> import tempfile, os
    >>> from biasedmin._output import atomic_output
    >>> target = os.path.join(tempfile.mkdtemp(), "out.txt")
    >>> with atomic_output(target) as tmp:
    ...     _ = tmp.write_text("done")
    >>> open(target).read()
    'done'
    """
    p = check_output(path, force=force, inputs=inputs, suffixes=suffixes, what=what)
    # the pid tells this run's temporary files apart; announced first, so that a supervising CLI process
    # that kills this one (Ctrl-C) removes the file even if it was killed inside mkstemp
    folder, prefix, suffix = p.resolve().parent, f".{p.stem}.{_interrupt.pid_tag()}.", f".partial{p.suffix}"
    _interrupt.announce(folder, prefix, suffix)
    try:
        fd, tmp_name = tempfile.mkstemp(prefix=prefix, suffix=suffix, dir=folder)
    except OSError as exc:
        raise OutputError(f"{p}: cannot write here ({exc.strerror or exc})") from None
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        yield tmp
        os.chmod(tmp, _final_mode(p))  # mkstemp makes 0600: give the mode a plain open() would
        os.replace(tmp, p)
    except BaseException as exc:
        with contextlib.suppress(OSError):
            tmp.unlink()
        if isinstance(exc, OSError):  # disk full, permission lost mid-write: one clear error, not a traceback
            raise OutputError(f"{p}: cannot write ({exc.strerror or exc})") from None
        raise
