"""biasedmin's benchmark suite: ``python -m benchmarks [--quick]`` (also ``make bench``, ``biasedmin bench``)."""
