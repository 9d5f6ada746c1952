"""The numba engine (the default ``backend="numba"``): compiled kernels on one process, one or more cores."""
