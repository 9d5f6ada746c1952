"""The errors biasedmin raises on purpose.

Every error is a :class:`BiasedMinError` (itself a :class:`ValueError`), so one ``except`` catches them
all; the subclass says which kind of input was at fault and the message names where (file, line, node,
argument) and what would have been valid.

Examples
--------
>>> import biasedmin as bm
>>> try:
...     bm.Graph.from_edges([0], [1], [-1.0])
... except bm.BiasedMinError as err:
...     print(type(err).__name__)
GraphError
"""

from __future__ import annotations


class BiasedMinError(ValueError):
    """Base class of every error biasedmin raises deliberately."""

    #: exit code the command line uses for this kind of error
    exit_code: int = 3


class GraphError(BiasedMinError):
    """A graph is malformed: bad weights, ids out of range, asymmetric undirected weights, ..."""


class MapFormatError(BiasedMinError):
    """A map, image, scenario or YAML file cannot be read; the message names the file and line/pixel."""

    def __init__(self, message: str, path: object | None = None, line: int | None = None) -> None:
        where = ""
        if path is not None:
            where = f"{path}"
            if line is not None:
                where += f":{line}"
            where += ": "
        super().__init__(where + message)
        self.path = path
        self.line = line


class DestinationError(BiasedMinError):
    """Destinations (leaders), sources or cells are empty, out of range or on an obstacle."""


class ParameterError(BiasedMinError):
    """A numeric or option argument is out of its valid range (eps, tol, t_end, seeds, sizes, ...)."""

    exit_code = 2


class UnreachableError(BiasedMinError):
    """A node cannot reach any destination, so it has no finite distance and no path."""

    exit_code = 4


class ConvergenceError(BiasedMinError):
    """A run did not converge within its budget; the message gives the residual reached."""

    exit_code = 5


class OutputError(BiasedMinError):
    """An output cannot be written (unwritable path, would overwrite an input or an existing file)."""


# Warnings live here too, below every module that issues them (iterate, simulate and Consensus all warn
# ConvergenceWarning), so that no api module imports another one for a warning class.
class ConvergenceWarning(UserWarning):
    """A run stopped at its budget (``max_rounds``, ``t_end``) before reaching its fixed point."""


class StepSizeWarning(UserWarning):
    """A fixed step beyond the stability limit was clamped."""


__all__ = [
    "BiasedMinError",
    "GraphError",
    "MapFormatError",
    "DestinationError",
    "ParameterError",
    "UnreachableError",
    "ConvergenceError",
    "OutputError",
    "ConvergenceWarning",
    "StepSizeWarning",
]
