"""Collection of the ``>>>`` examples of src/ (``pytest --doctest-modules src/biasedmin``, part of make test)."""

from __future__ import annotations

import importlib.util

# The Dask engine's examples run a small in-process cluster and need the dask extra (installed by make);
# without it that folder is left out rather than failing on ``import distributed``.
collect_ignore: list[str] = []
if importlib.util.find_spec("distributed") is None or importlib.util.find_spec("zarr") is None:
    collect_ignore.append("src/biasedmin/engines/dask")
