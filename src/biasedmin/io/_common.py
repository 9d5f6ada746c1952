"""Helpers shared by the readers: size limits and file checks."""

from __future__ import annotations

from pathlib import Path

from ..errors import MapFormatError

#: Largest number of cells a reader accepts before allocating (a 10^9-cell map would need ~1 GB per mask).
MAX_CELLS = 1_000_000_000


def check_file(path: str | Path, what: str = "map") -> Path:
    """Return ``path`` as a Path; raise MapFormatError if it is missing, a folder or empty."""
    p = Path(path)
    if not p.exists():
        raise MapFormatError(f"{what} file not found", p)
    if p.is_dir():
        raise MapFormatError(f"{what} path is a folder, not a file", p)
    if p.stat().st_size == 0:
        raise MapFormatError(f"empty {what} file", p)
    return p


def check_size(rows: int, cols: int, path: Path, line: int | None = None) -> None:
    """Refuse non-positive or huge declared sizes before anything is allocated."""
    if rows <= 0 or cols <= 0:
        raise MapFormatError(f"map size must be positive, got height {rows} x width {cols}", path, line)
    if rows * cols > MAX_CELLS:
        raise MapFormatError(
            f"declared map size {rows} x {cols} = {rows * cols:,} cells exceeds the limit of {MAX_CELLS:,}: "
            f"it would need about {memory_needed(rows * cols)} of memory", path, line)


#: Bytes per cell a solve needs at least: free mask + moves bitmask (1 + 1), float64 states and a parent index.
BYTES_PER_CELL = 1 + 1 + 8 + 8


def memory_needed(cells: int) -> str:
    """Human-readable estimate of the memory a map of ``cells`` cells needs (mask, moves, states, parents)."""
    b = float(cells) * BYTES_PER_CELL
    for unit in ("B", "KB", "MB", "GB", "TB", "PB"):
        if b < 1024 or unit == "PB":
            return f"{b:.3g} {unit}"
        b /= 1024
    return f"{b:.3g} PB"
