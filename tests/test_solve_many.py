"""bm.solve_many: equal to a loop of bm.solve (bit for bit), to scipy's Dijkstra, and to MovingAI's optimal lengths."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import random_pairs, reference_distances, run_cli, scipy_grid_distances, strict_json

import biasedmin as bm
from biasedmin.solve_many import FieldSequence, ManyResult


def _grid(seed: int = 3, shape=(37, 45), p_free: float = 0.72, **rules) -> bm.GridMap:
    free = np.random.default_rng(seed).random(shape) < p_free
    return bm.GridMap(free, **rules)


def _problems(grid: bm.GridMap, n: int, seed: int = 5):
    """n problems of 1-3 destination cells each and one source cell, on free cells."""
    rng = np.random.default_rng(seed)
    cells = [tuple(int(v) for v in c) for c in np.argwhere(grid.free)]
    sets = [[cells[i] for i in rng.choice(len(cells), rng.integers(1, 4), replace=False)] for _ in range(n)]
    return sets, [cells[i] for i in rng.integers(0, len(cells), n)]


@pytest.mark.parametrize("rules", [{}, {"connectivity": 4, "resolution": 0.1},
                                   {"corner_cutting": True, "resolution": 0.3}])
def test_grid_lengths_and_paths_equal_a_loop_of_solve_and_scipy(rules):
    # resolutions 0.1 and 0.3 are not binary fractions: A*'s bound must not cost the last bit
    grid = _grid(**rules)
    sets, srcs = _problems(grid, 40)
    res = bm.solve_many(grid, sets, sources=srcs, paths=True)
    assert isinstance(res, ManyResult) and len(res) == 40 and res.backend == "numba"
    reached = 0
    for k, (dest, s) in enumerate(zip(sets, srcs, strict=True)):
        field = bm.solve(grid, dest)
        d = field.distance(s)
        assert res.lengths[k] == d, k  # bit for bit
        lead = [grid.state_index(c) for c in dest]
        assert res.lengths[k] == pytest.approx(scipy_grid_distances(grid, lead)[grid.state_index(s)], rel=1e-12)
        if np.isfinite(d):
            reached += 1
            assert res.paths[k] == field.path(s)  # the same path, whichever way the distance was found
            assert field.path_length(res.paths[k]) == d
        else:
            assert res.paths[k] == []
    assert 0 < reached and (reached < 40 or rules.get("corner_cutting"))  # walled-off pockets: both kinds checked
    assert res.info["explored"] < 40 * grid.n_states  # the searches stopped at their sources


def test_a_star_bound_keeps_every_bit_on_random_maps():
    # random sides, densities, rules and resolutions (most not binary fractions): lengths == bm.solve's, bitwise
    rng = np.random.default_rng(2024)
    checked = 0
    for _ in range(25):
        rules = {"connectivity": int(rng.choice([4, 8])), "corner_cutting": bool(rng.random() < 0.3),
                 "resolution": float(rng.uniform(0.01, 5.0))}
        grid = _grid(int(rng.integers(1 << 30)), tuple(rng.integers(4, 40, 2)), float(rng.uniform(0.5, 1.0)), **rules)
        if grid.n_free < 2:
            continue
        sets, srcs = _problems(grid, 12, seed=int(rng.integers(1 << 30)))
        res = bm.solve_many(grid, sets, sources=srcs)
        for k, (dest, s) in enumerate(zip(sets, srcs, strict=True)):
            assert res.lengths[k] == bm.solve(grid, dest).distance(s), (rules, k)
            checked += np.isfinite(res.lengths[k])
    assert checked > 150


def test_graph_directed_labels_and_scipy():
    rng = np.random.default_rng(11)
    n = 300
    pairs = random_pairs(rng, n, 450)  # sparse and one-way: some sources reach no destination
    u, v = pairs[:, 0], pairs[:, 1]
    flip = rng.random(u.size) < 0.5
    u, v = np.where(flip, v, u), np.where(flip, u, v)  # one-way edges in both directions
    w = rng.random(u.size) + 0.05
    g = bm.Graph.from_edges(u, v, w, n_nodes=n, directed=True)
    sets = [list(rng.choice(n, rng.integers(1, 3), replace=False)) for _ in range(30)]
    srcs = [int(s) for s in rng.integers(0, n, 30)]
    res = bm.solve_many(g, sets, sources=srcs, paths=True)
    for k, (dest, s) in enumerate(zip(sets, srcs, strict=True)):
        ref = reference_distances(n, u, v, w, dest, True)[s]
        field = bm.solve(g, dest)
        assert res.lengths[k] == field.distance(s)
        assert res.lengths[k] == pytest.approx(ref, rel=1e-12)
        assert res.paths[k] == (field.path(s) if np.isfinite(ref) else [])
    assert np.isinf(res.lengths).any() and np.isfinite(res.lengths).any()


def test_labelled_graph_paths_are_labels():
    nx = pytest.importorskip("networkx")
    G = nx.path_graph(["a", "b", "c", "d"])
    g = bm.Graph.from_networkx(G)
    res = bm.solve_many(g, ["a", ["d", "c"]], sources=["d", "a"], paths=True)
    assert res.lengths.tolist() == [3.0, 2.0]
    assert res.paths == [["d", "c", "b", "a"], ["a", "b", "c"]]


def test_fields_lazy_and_kept_equal_solve():
    grid = _grid(seed=8, shape=(20, 30))
    sets, _ = _problems(grid, 6, seed=2)
    lazy = bm.solve_many(grid, sets)
    assert isinstance(lazy, FieldSequence) and len(lazy) == 6
    kept = bm.solve_many(grid, sets, keep_fields=True)
    assert isinstance(kept, list) and len(kept) == 6
    for k, dest in enumerate(sets):
        ref = bm.solve(grid, dest).distances
        assert np.array_equal(lazy[k].distances, ref)
        assert np.array_equal(kept[k].distances, ref)
    assert [f.distances.tolist() for f in lazy] == [f.distances.tolist() for f in kept]
    assert np.array_equal(lazy[-1].distances, kept[5].distances)
    assert len(lazy[1:4]) == 3
    with pytest.raises(IndexError):
        lazy[6]


def test_progress_counts_problems():
    grid = _grid(seed=1, shape=(12, 12), p_free=1.0)
    seen = []
    bm.solve_many(grid, [(0, 0)] * 5, sources=[(11, 11)] * 5, progress=lambda done, total: seen.append((done, total)))
    assert seen and seen[-1] == (5, 5) and all(t == 5 for _, t in seen)
    assert [d for d, _ in seen] == sorted(d for d, _ in seen)


def test_validated_before_any_work_and_errors_name_the_problem():
    grid = _grid(seed=1, shape=(12, 12), p_free=1.0)
    calls = []
    tick = lambda d, t: calls.append(d)  # noqa: E731
    with pytest.raises(bm.DestinationError, match="destination set 2: .*outside"):
        bm.solve_many(grid, [(0, 0), (1, 1), (50, 0)], sources=[(3, 3)] * 3, progress=tick)
    with pytest.raises(bm.DestinationError, match="source of problem 1"):
        bm.solve_many(grid, [(0, 0), (1, 1)], sources=[(3, 3), (3, 99)], progress=tick)
    with pytest.raises(bm.ParameterError, match="sources has 1 entries for 2 destination sets"):
        bm.solve_many(grid, [(0, 0), (1, 1)], sources=[(3, 3)])
    with pytest.raises(bm.ParameterError, match="paths=True needs sources"):
        bm.solve_many(grid, [(0, 0)], paths=True)
    with pytest.raises(bm.ParameterError, match="keep_fields=True goes without sources"):
        bm.solve_many(grid, [(0, 0)], sources=[(1, 1)], keep_fields=True)
    with pytest.raises(bm.ParameterError, match="solved by the exact event method"):
        bm.solve_many(grid, [(0, 0)], sources=[(1, 1)], method="synchronous")
    with pytest.raises(bm.ParameterError, match="destination_sets must be a sequence"):
        bm.solve_many(grid, 5)
    assert calls == []
    assert len(bm.solve_many(grid, [], sources=[])) == 0


def test_movingai_scenario_optimal_lengths(shared_data):
    mai = shared_data / "movingai"
    grid = bm.io.read_movingai(mai / "Berlin_0_256.map")
    probs = bm.io.read_scen(mai / "Berlin_0_256.map.scen")
    res = bm.solve_many(grid, [p.goal for p in probs], sources=[p.start for p in probs])  # A*
    err = np.abs(res.lengths - np.array([p.optimal for p in probs]))
    assert (err <= np.array([p.tolerance for p in probs])).all(), float(err.max())
    assert len(probs) > 900
    assert 0 < res.info["whole_fields"] < len(probs)  # both the stopped search and the grid kernels answered
    some = probs[::10]
    with_paths = bm.solve_many(grid, [p.goal for p in some], sources=[p.start for p in some], paths=True)
    assert np.array_equal(with_paths.lengths, res.lengths[::10])
    for p, d, path in zip(some, with_paths.lengths, with_paths.paths, strict=True):
        assert path[0] == p.start and path[-1] == p.goal
        assert bm.field.path_length(grid, path) == d  # legal moves (no corner cutting), the length reported


def test_cli_scen(shared_data, tmp_path):
    mai = shared_data / "movingai"
    out = run_cli("scen", mai / "arena.map", mai / "arena.map.scen", "--json", "--paths")
    assert out.returncode == 0, out.stderr
    res = strict_json(out.stdout)
    probs = bm.io.read_scen(mai / "arena.map.scen")
    assert res["problems"] == len(probs) == res["agree"] and res["backend"] == "numba"
    grid = bm.io.read_movingai(mai / "arena.map")
    for p, d, path in zip(probs, res["lengths"], res["paths"], strict=True):
        assert abs(d - p.optimal) <= p.tolerance
        assert tuple(path[0]) == p.start and tuple(path[-1]) == p.goal
    assert bm.field.path_length(grid, [tuple(c) for c in res["paths"][-1]]) == res["lengths"][-1]
    # a wrong optimal length in the file: reported, exit 1
    lines = (mai / "arena.map.scen").read_text().splitlines()
    f = lines[5].split("\t")
    f[-1] = str(float(f[-1]) + 1)
    bad = tmp_path / "bad.scen"
    bad.write_text("\n".join(lines[:5] + ["\t".join(f)] + lines[6:]) + "\n")
    out = run_cli("scen", mai / "arena.map", bad)
    assert out.returncode == 1 and "line 6:" in out.stdout and f"{len(probs) - 1} of {len(probs)} agree" in out.stdout
    # a scenario of another map: refused before any work, naming the file and line
    out = run_cli("scen", mai / "arena2.map", mai / "arena.map.scen")
    assert out.returncode == 3 and "arena.map.scen:2: the problem declares a 49 x 49 map" in out.stderr


@pytest.mark.parametrize("kind", ["open", "maze", "random", "four", "overflow"])
def test_kept_array_fields_equal_solve_in_every_kernel_mode(kind, monkeypatch):
    # GridFields runs the serial grid kernels itself (arrays kept across problems): every mode, and the
    # retry after a queue overflow, give bm.solve's states bit for bit, however many problems came before
    from biasedmin.engines.numba import grid_event as F
    from biasedmin.engines.numba.batch import GridFields

    if kind == "maze":
        grid = bm.datasets.maze(41, 61, seed=3)
    elif kind == "open":
        grid = bm.GridMap(np.ones((40, 50), bool), resolution=0.3)
    else:
        grid = _grid(7, (40, 50), 0.8, **({"connectivity": 4, "resolution": 0.1} if kind == "four" else {}))
    fields = GridFields(grid)
    want = {"open": F.MODE_BRANCHY, "maze": F.MODE_CORRIDOR, "random": F.MODE_BUCKETS}
    assert fields.mode == want.get(kind, fields.mode) and fields.four == (kind == "four")
    if kind == "overflow":
        monkeypatch.setattr(GridFields, "first_cap", lambda self, n: 8)  # too short for any front
    sets, _ = _problems(grid, 6, seed=11)
    for dest in sets + sets[:2]:
        x = fields([grid.state_index(c) for c in dest])
        assert np.array_equal(x.reshape(grid.shape), bm.solve(grid, dest).distances, equal_nan=True)
    if kind == "overflow":
        assert max(fields._queues) > 8  # it grew


def test_quick_cell_sets_equal_the_full_validation():
    # a scenario's goals take a short path (no mask of the map per problem): the same leaders as validate()
    # gives, and anything wrong still gets validate()'s message with the problem's index
    from biasedmin._validation import validate
    from biasedmin.solve_many import _destination_sets

    grid = _grid(seed=2, shape=(9, 11), p_free=0.7)
    free = [tuple(int(v) for v in c) for c in np.argwhere(grid.free)]
    wall = tuple(int(v) for v in np.argwhere(~grid.free)[0])
    numpy_int = (free[6][0], np.int64(free[6][1]))  # not a plain int: the full path
    sets = [free[0], [free[3], free[1]], [free[2], free[2]], [free[4]], np.array(free[5]), numpy_int]
    _, leaders = _destination_sets(grid, sets)
    for lead, dest in zip(leaders, sets, strict=True):
        assert lead.dtype == np.int64 and np.array_equal(lead, np.flatnonzero(validate(grid, dest).leaders))
    for bad in ([free[0], wall], wall, (0, 99), [(0, -1)]):
        with pytest.raises(bm.DestinationError) as want:
            bm.solve(grid, bad)
        with pytest.raises(bm.DestinationError) as got:
            bm.solve_many(grid, [free[0], bad], sources=[free[1]] * 2)
        assert str(got.value) == f"destination set 1: {want.value}"
    # a list of single cells (a scenario's goals, and its starts) is checked at once
    goals, starts = free[:7], free[7:14]
    _, leaders = _destination_sets(grid, goals)
    assert [lead.tolist() for lead in leaders] == [[grid.state_index(g)] for g in goals]
    assert all(lead.dtype == np.int64 for lead in leaders)
    res = bm.solve_many(grid, goals, sources=starts)
    assert res.lengths.tolist() == [bm.solve(grid, g).distance(s) for g, s in zip(goals, starts, strict=True)]
    for bad in (wall, (-1, 0), (0, 11), (2**70, 0)):
        with pytest.raises(bm.DestinationError, match=r"destination set 3: destination \("):
            bm.solve_many(grid, goals[:3] + [bad] + goals[4:], sources=starts)
        with pytest.raises(bm.DestinationError, match=r"source of problem 5 \("):
            bm.solve_many(grid, goals, sources=starts[:5] + [bad] + starts[6:])
