"""Refuse work whose memory would exceed this machine's before allocating it (say how much is needed)."""

from __future__ import annotations

import os

from .errors import BiasedMinError


def fmt_bytes(n: float) -> str:
    """1536 -> '1.5 KB'."""
    b = float(n)
    for unit in ("B", "KB", "MB", "GB", "TB"):
        if b < 1024:
            return f"{b:.3g} {unit}"
        b /= 1024
    return f"{b:.3g} PB"


def physical_memory() -> int | None:
    """Bytes of physical memory, or None where the OS does not say."""
    try:
        return int(os.sysconf("SC_PAGE_SIZE")) * int(os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        return None


def require(nbytes: float, what: str, error: type[BiasedMinError]) -> None:
    """Raise ``error`` when ``nbytes`` exceeds the physical memory, naming what needs how much."""
    total = physical_memory()
    if total is not None and nbytes > total:
        raise error(f"{what} would need about {fmt_bytes(nbytes)} of memory, more than this machine's "
                    f"{fmt_bytes(total)}")
