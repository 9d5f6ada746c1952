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
    """Base class of every error biasedmin raises deliberately.

    Examples
    --------
    >>> import biasedmin as bm
    >>> issubclass(bm.GraphError, bm.BiasedMinError), issubclass(bm.BiasedMinError, ValueError)
    (True, True)
    """

    #: exit code the command line uses for this kind of error
    exit_code: int = 3


class GraphError(BiasedMinError):
    """A graph is malformed: bad weights, ids out of range, asymmetric undirected weights, ...

    Examples
    --------
    >>> import biasedmin as bm
    >>> try:
    ...     bm.Graph.from_edges([0], [1], [-1.0])
    ... except bm.GraphError as err:
    ...     print(err)
    edge 0 (0 -> 1): weight -1.0 is negative; biased min-consensus needs w_ij >= 0 ...
    """


class MapFormatError(BiasedMinError):
    """A map, image, scenario or YAML file cannot be read; the message names the file and line/pixel.

    Examples
    --------
    >>> import os, tempfile, biasedmin as bm
    >>> path = os.path.join(tempfile.mkdtemp(), "map.png")
    >>> with open(path, "wb") as fh:
    ...     _ = fh.write(b"not an image")
    >>> try:
    ...     bm.GridMap.from_image(path)
    ... except bm.MapFormatError as err:
    ...     print(type(err).__name__, "map.png" in str(err))
    MapFormatError True
    """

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
    """Destinations (leaders), sources or cells are empty, out of range or on an obstacle.

    Examples
    --------
    >>> import biasedmin as bm
    >>> g, _ = bm.datasets.paper_graph()
    >>> try:
    ...     bm.solve(g, 42)
    ... except bm.DestinationError as err:
    ...     print(err)
    destination 42 is out of range: the graph has nodes 0..9
    """


class ParameterError(BiasedMinError):
    """A numeric or option argument is out of its valid range (eps, tol, t_end, seeds, sizes, ...).

    Examples
    --------
    >>> import biasedmin as bm
    >>> g, dest = bm.datasets.paper_graph()
    >>> try:
    ...     bm.simulate(g, dest, eps=-1.0)
    ... except bm.ParameterError as err:
    ...     print(err)
    eps must be a finite number > 0, got -1.0
    """

    exit_code = 2


class UnreachableError(BiasedMinError):
    """A node cannot reach any destination, so it has no finite distance and no path.

    Examples
    --------
    >>> import biasedmin as bm
    >>> field = bm.solve(bm.Graph.from_edges([0, 2], [1, 3], [1.0, 1.0]), 0)  # two components
    >>> try:
    ...     field.path(3)
    ... except bm.UnreachableError as err:
    ...     print(err)
    source 3 cannot reach any destination (distance inf)
    """

    exit_code = 4


class ConvergenceError(BiasedMinError):
    """A run did not converge within its budget; the message gives the residual reached.

    Examples
    --------
    >>> import biasedmin as bm
    >>> g, dest = bm.datasets.paper_graph()
    >>> try:
    ...     bm.solve(g, dest, method="synchronous", max_rounds=1)
    ... except bm.ConvergenceError:
    ...     print("not converged in 1 round")
    not converged in 1 round
    """

    exit_code = 5


class OutputError(BiasedMinError):
    """An output cannot be written (unwritable path, would overwrite an input or an existing file).

    Examples
    --------
    >>> import os, tempfile, biasedmin as bm
    >>> missing = os.path.join(tempfile.mkdtemp(), "no_such_folder", "path.json")
    >>> try:
    ...     bm.io.write_path(missing, [0, 1])
    ... except bm.OutputError:
    ...     print("refused")
    refused
    """


# Warnings live here too, below every module that issues them (iterate, simulate and Consensus all warn
# ConvergenceWarning), so that no api module imports another one for a warning class.
class ConvergenceWarning(UserWarning):
    """A run stopped at its budget (``max_rounds``, ``t_end``) before reaching its fixed point.

    Examples
    --------
    >>> import warnings, biasedmin as bm
    >>> g, dest = bm.datasets.paper_graph()
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     res = bm.iterate(g, dest, max_rounds=1)
    >>> res.converged, caught[0].category is bm.ConvergenceWarning
    (False, True)
    """


class StepSizeWarning(UserWarning):
    """A fixed step beyond the stability limit was clamped.

    Examples
    --------
    >>> import warnings, biasedmin as bm
    >>> g, dest = bm.datasets.paper_graph()
    >>> with warnings.catch_warnings(record=True) as caught:
    ...     warnings.simplefilter("always")
    ...     _ = bm.simulate(g, dest, eps=1e-3, t_end=0.05, integrator="euler", dt=2e-3)
    >>> any(w.category is bm.StepSizeWarning for w in caught)
    True
    """


class ScaleOutWarning(UserWarning):
    """A scale-out plan (``backend="dask"``) that one process would beat, said before the solve starts.

    Examples
    --------
    >>> import warnings, biasedmin as bm
    >>> from biasedmin.errors import ScaleOutWarning
    >>> issubclass(ScaleOutWarning, UserWarning)
    True
    """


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
    "ScaleOutWarning",
]
