"""Readers and writers for every supported format; each raises MapFormatError with file and line."""

from __future__ import annotations

from .edgelist import read_edgelist

__all__ = ["read_edgelist"]
