"""The Dask engine (``backend="dask"``): the same protocol on tiles or graph parts spread over a cluster."""
