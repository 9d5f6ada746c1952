"""bm.solve_many on Dask (a LocalCluster of 2 worker processes): equal to numba, cancellable, validated up front."""

from __future__ import annotations

import time

import numpy as np
import pytest

import biasedmin as bm

distributed = pytest.importorskip("distributed")


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None)
    cl = distributed.Client(cluster)
    yield cl
    cl.close()
    cluster.close()


def _grid_problems(n: int, seed: int = 4):
    rng = np.random.default_rng(seed)
    grid = bm.GridMap(rng.random((40, 52)) < 0.7)
    cells = [tuple(int(v) for v in c) for c in np.argwhere(grid.free)]
    sets = [[cells[i] for i in rng.choice(len(cells), rng.integers(1, 3), replace=False)] for _ in range(n)]
    return grid, sets, [cells[i] for i in rng.integers(0, len(cells), n)]


@pytest.mark.parametrize("per_chunk, chunks", [(None, 2), (10, 6)])
def test_lengths_and_paths_equal_numba(client, per_chunk, chunks, monkeypatch):
    # one chunk per worker; a batch of CHUNK_PROBLEMS per worker or more gets more (here 3 per worker, fed as
    # the workers finish)
    from biasedmin.engines.dask import batch as DB

    if per_chunk:
        monkeypatch.setattr(DB, "CHUNK_PROBLEMS", per_chunk)
    grid, sets, srcs = _grid_problems(60)
    seen = []
    res = bm.solve_many(grid, sets, sources=srcs, paths=True, backend="dask", backend_options={"client": client},
                        progress=lambda d, t: seen.append(d))
    ref = bm.solve_many(grid, sets, sources=srcs, paths=True)
    assert res.backend == "dask" and res.info["workers"] == 2 and res.info["chunks"] == chunks
    assert np.array_equal(res.lengths, ref.lengths)  # bit for bit, inf where unreachable
    assert np.isinf(res.lengths).any() and np.isfinite(res.lengths).any()
    assert res.paths == ref.paths
    assert seen[-1] == 60 and len(seen) == chunks
    for k in range(0, 60, 7):
        assert res.lengths[k] == bm.solve(grid, sets[k]).distance(srcs[k])


def test_graph_and_fields(client):
    rng = np.random.default_rng(2)
    n = 200
    pairs = np.unique(rng.integers(0, n, (700, 2)), axis=0)
    pairs = pairs[pairs[:, 0] != pairs[:, 1]]
    g = bm.Graph.from_edges(pairs[:, 0], pairs[:, 1], rng.random(len(pairs)) + 0.1, n_nodes=n, directed=True)
    sets = [[int(a)] for a in rng.integers(0, n, 12)]
    srcs = [int(a) for a in rng.integers(0, n, 12)]
    res = bm.solve_many(g, sets, sources=srcs, backend="dask", backend_options={"client": client})
    assert np.array_equal(res.lengths, bm.solve_many(g, sets, sources=srcs).lengths)
    kept = bm.solve_many(g, sets, keep_fields=True, backend="dask", backend_options={"client": client})
    lazy = bm.solve_many(g, sets, backend="dask", backend_options={"client": client})
    for k, dest in enumerate(sets):
        ref = bm.solve(g, dest).distances
        assert np.array_equal(kept[k].distances, ref)
        assert np.array_equal(lazy[k].distances, ref)
    assert [f.distances.tolist() for f in lazy] == [f.distances.tolist() for f in kept]
    assert kept[3].path(srcs[3]) == bm.solve(g, sets[3]).path(srcs[3]) or not np.isfinite(res.lengths[3])


def test_movingai_scenario(client, shared_data):
    mai = shared_data / "movingai"
    grid = bm.io.read_movingai(mai / "arena2.map")
    probs = bm.io.read_scen(mai / "arena2.map.scen")[::3]
    res = bm.solve_many(grid, [p.goal for p in probs], sources=[p.start for p in probs], backend="dask",
                        backend_options={"client": client})
    err = np.abs(res.lengths - np.array([p.optimal for p in probs]))
    assert (err <= np.array([p.tolerance for p in probs])).all(), float(err.max())


def test_interrupt_cancels_the_pending_tasks(client, monkeypatch):
    # Ctrl-C while results arrive (KeyboardInterrupt raised in the progress callback): every task is cancelled
    from biasedmin.engines.dask import batch as DB

    monkeypatch.setattr(DB, "CHUNK_PROBLEMS", 10)  # 4 chunks per worker: some still queued at the first result
    free = np.ones((300, 300), bool)
    free[:, 150] = False
    grid = bm.GridMap(free)
    n = 400
    sets = [[(0, 0)]] * n
    srcs = [(299, 299)] * n  # walled off: each problem solves a whole field, the batch takes seconds

    pending = []

    def stop(done, total):
        pending.append(sum(len(v) for v in client.processing().values()))
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        bm.solve_many(grid, sets, sources=srcs, backend="dask", backend_options={"client": client}, progress=stop)
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline and any(client.processing().values()):
        time.sleep(0.05)
    assert pending[0] > 0  # there was work left to cancel
    assert not any(client.processing().values())
    assert not [k for k in client.futures if str(k).startswith("bmc-batch-")]


def test_refused_before_a_cluster_starts():
    grid = bm.GridMap(np.ones((5, 5), bool))
    t = time.perf_counter()
    with pytest.raises(bm.DestinationError, match="destination set 1"):
        bm.solve_many(grid, [(0, 0), (9, 9)], sources=[(1, 1)] * 2, backend="dask")
    with pytest.raises(bm.ParameterError, match="lazy fields on backend 'dask' need a running cluster"):
        bm.solve_many(grid, [(0, 0)], backend="dask")
    with pytest.raises(bm.ParameterError, match="exact event method"):
        bm.solve_many(grid, [(0, 0)], sources=[(1, 1)], backend="dask", method="continuous")
    assert time.perf_counter() - t < 2  # no LocalCluster was started


def test_map_scattered_once_and_a_problem_costs_no_fresh_arrays(client):
    # the second call with the same client reuses the workers' copy of the map; a new map is sent. Whole fields
    # reuse their arrays in the worker: far fewer page faults than one fresh state vector per whole field (the
    # nanny's MALLOC_TRIM_THRESHOLD_ maps every big array afresh)
    from biasedmin.engines.dask.batch import _faults, solve_batch

    grid = bm.datasets.maze(257, 257, seed=5)  # corridors: the stopped searches give up, whole fields run
    rng = np.random.default_rng(8)
    cells = np.argwhere(grid.free)
    pick = rng.integers(0, len(cells), (80, 2))
    sets, srcs = [[tuple(cells[a])] for a, _ in pick], [tuple(cells[b]) for _, b in pick]
    opts = {"client": client}
    first = bm.solve_many(grid, sets, sources=srcs, backend="dask", backend_options=opts)
    again = bm.solve_many(grid, sets, sources=srcs, backend="dask", backend_options=opts)
    assert first.info["scattered"] and not again.info["scattered"]
    assert np.array_equal(again.lengths, first.lengths)
    assert np.array_equal(first.lengths, bm.solve_many(grid, sets, sources=srcs).lengths)
    other = bm.GridMap(grid.free)
    assert bm.solve_many(other, sets[:4], sources=srcs[:4], backend="dask", backend_options=opts).info["scattered"]
    assert set(first.info["worker_cpu_seconds"]) == set(first.info["worker_process_cpu_seconds"])
    if client.run(_faults) and max(client.run(_faults).values()) == 0:
        pytest.skip("no per-thread page fault counts on this system")
    leaders = [np.array([grid.state_index(s[0])]) for s in sets]
    sources = np.array([grid.state_index(s) for s in srcs])
    res = solve_batch(client, grid, leaders, sources, paths=False, progress=None, chunks=2)
    pages = grid.n_states * 8 // 4096  # one float64 state vector
    assert res.info["whole_fields"] >= 40
    assert res.info["page_faults"] < res.info["whole_fields"] * pages / 4, res.info


def test_without_a_client_a_threaded_cluster_in_this_process():
    # no client: the call starts one worker in this process, a thread per core (no processes to spawn, the
    # kernels already loaded), and closes it
    import os

    grid, sets, srcs = _grid_problems(40, seed=7)
    res = bm.solve_many(grid, sets, sources=srcs, backend="dask")
    assert np.array_equal(res.lengths, bm.solve_many(grid, sets, sources=srcs).lengths)
    assert res.info["workers"] == 1 and res.info["slots"] == (os.cpu_count() or 1)
    assert all(w.startswith("inproc://") for w in res.info["worker_cpu_seconds"])


def test_threaded_cluster_equal_numba():
    # one worker in this process, 2 threads (the kernels release the GIL): the same answers, two task slots
    from biasedmin.engines.dask.cluster import local_cluster

    grid, sets, srcs = _grid_problems(90, seed=6)
    ref = bm.solve_many(grid, sets, sources=srcs, paths=True)
    import gc

    from biasedmin.engines.dask.batch import _POOL

    kept, before = [], set(_POOL.idle)
    with local_cluster(2, threads=True) as cluster, distributed.Client(cluster) as cl:
        for _ in range(2):  # the second call runs in the slots' kept arrays
            res = bm.solve_many(grid, sets, sources=srcs, paths=True, backend="dask", backend_options={"client": cl})
            assert np.array_equal(res.lengths, ref.lengths) and res.paths == ref.paths
            kept.append({k: {id(x) for x in v} for k, v in _POOL.idle.items()})
    # two slots; a chunk that finishes before the other starts leaves both to one thread
    assert res.info["workers"] == 1 and res.info["slots"] == 2 and len(res.info["slot_cpu_seconds"]) in (1, 2)
    assert sum(res.info["slot_explored"].values()) > 0
    [key] = [k for k in kept[0] if k in kept[1] and k not in before]
    assert 1 <= len(kept[0][key]) <= 2 and kept[0][key] <= kept[1][key]  # one per thread used, reused again
    del grid
    gc.collect()
    assert key not in _POOL.idle  # gone with the model


# ----------------------------------------------------------------------------- fault tolerance (keep last)
def test_worker_killed_mid_batch(client):
    # the worker running most chunks dies when the first chunk is in: its chunks run on the others, every answer
    import os
    import signal

    from biasedmin.engines.dask import batch as DB

    free = np.ones((200, 200), bool)
    free[:, 100] = False
    free[150, 100] = True
    grid = bm.GridMap(free)
    rng = np.random.default_rng(9)
    cells = [tuple(int(v) for v in c) for c in np.argwhere(free)]
    n = 320
    sets = [[cells[i]] for i in rng.integers(0, len(cells), n)]
    srcs = [cells[i] for i in rng.integers(0, len(cells), n)]
    killed = []

    def kill(done, total):
        if not killed:
            busy = client.processing()
            addr = max(sorted(busy), key=lambda a: len(busy[a]))
            killed.append((addr, len(busy[addr])))
            os.kill(client.run(os.getpid)[addr], signal.SIGKILL)

    old = DB.CHUNK_PROBLEMS
    DB.CHUNK_PROBLEMS = 10  # 8 chunks: some still to run when the first is in
    try:
        res = bm.solve_many(grid, sets, sources=srcs, backend="dask", backend_options={"client": client},
                            progress=kill)
    finally:
        DB.CHUNK_PROBLEMS = old
    assert killed and killed[0][1] > 0
    assert killed[0][0] not in client.scheduler_info(n_workers=-1)["workers"]
    assert np.array_equal(res.lengths, bm.solve_many(grid, sets, sources=srcs).lengths)
    for k in range(0, n, 41):
        assert res.lengths[k] == bm.solve(grid, sets[k]).distance(srcs[k])
