"""Refuse work whose memory would exceed this machine's before allocating it (say how much is needed)."""

from __future__ import annotations

import os

from .errors import BiasedMinError

#: Extra memory of a GIF encoder (Pillow palette conversion of every frame), per byte of RGB frames;
#: measured with imageio's Pillow writer (2.2-2.5), rounded up.
GIF_ENCODER_FACTOR = 3.0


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


def available_memory() -> int | None:
    """Bytes a new allocation can get now (Linux: MemAvailable), else the physical memory, or None."""
    try:
        with open("/proc/meminfo", encoding="ascii") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    return physical_memory()


def require(nbytes: float, what: str, error: type[BiasedMinError]) -> None:
    """Raise ``error`` when ``nbytes`` exceeds the memory available now, naming what needs how much."""
    total = physical_memory()
    avail = available_memory()
    if avail is not None and nbytes > avail:
        of = f" (of {fmt_bytes(total)})" if total is not None and total != avail else ""
        raise error(f"{what} would need about {fmt_bytes(nbytes)} of memory, more than the {fmt_bytes(avail)} "
                    f"available on this machine{of}")


def video_bytes(n_frames: int, height: int, width: int, suffix: str, copies: int = 1) -> float:
    """Memory of writing ``n_frames`` RGB frames of ``height x width`` pixels as a ``suffix`` video.

    ``copies`` of the frames are held at once (the rendered array, a stacked copy); a GIF's encoder
    holds about :data:`GIF_ENCODER_FACTOR` more; MP4 frames are streamed to ffmpeg.
    """
    frames = 3.0 * n_frames * height * width
    return frames * (copies + (GIF_ENCODER_FACTOR if suffix.lower() == ".gif" else 0.0))
