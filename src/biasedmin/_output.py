"""Safe output files: written atomically, never over an input, never over an existing file unless forced.

Every writer in biasedmin (figures, videos, arrays, JSON) goes through :func:`atomic_output`, so an
interrupted run (Ctrl-C during ``simulate`` or ``cover``) leaves either the old file or the complete new one,
never a half-written file.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path

from . import _interrupt
from .errors import OutputError


def check_output(path: str | Path, *, force: bool = False, inputs: Iterable[str | Path] = ()) -> Path:
    """Validate an output path up front (before any long computation) and return it as a Path.

    Raises :class:`~biasedmin.OutputError` when the path is one of ``inputs``, exists and ``force`` is
    False, is a directory, or its folder does not exist or is not writable.
    """
    p = Path(path)
    target = p.resolve()
    for src in inputs:
        try:
            same = Path(src).resolve() == target
        except OSError:
            same = False
        if same:
            raise OutputError(f"{p}: refusing to overwrite the input file; choose another output name")
    if p.is_dir():
        raise OutputError(f"{p}: is a directory, expected a file name")
    if p.exists() and not force:
        raise OutputError(f"{p}: exists; pass --force (force=True) to replace it")
    folder = target.parent
    if not folder.is_dir():
        raise OutputError(f"{p}: folder {folder} does not exist")
    if not os.access(folder, os.W_OK):
        raise OutputError(f"{p}: folder {folder} is not writable")
    return p


@contextlib.contextmanager
def atomic_output(path: str | Path, *, force: bool = True, inputs: Iterable[str | Path] = ()) -> Iterator[Path]:
    """Context manager yielding a temporary path beside ``path``; on success it replaces ``path`` at once.

    The temporary file keeps the target's suffix so that libraries choosing a format by extension
    (matplotlib, imageio, numpy) behave. On any exception (including KeyboardInterrupt) it is removed.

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
    p = check_output(path, force=force, inputs=inputs)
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
        os.replace(tmp, p)
    except BaseException as exc:
        with contextlib.suppress(OSError):
            tmp.unlink()
        if isinstance(exc, OSError):  # disk full, permission lost mid-write: one clear error, not a traceback
            raise OutputError(f"{p}: cannot write ({exc.strerror or exc})") from None
        raise
