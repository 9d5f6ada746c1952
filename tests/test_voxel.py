"""n-D grids (3-D voxel maps, issue 21 item 2): the moves and their corner rule, the event kernel of
engines/numba/grid_nd.py against scipy's dijkstra on a graph built here cell by cell (not by grid.py), paths
legal and as long as the field, the other methods, the cell index and world coordinates, and bad input."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.csgraph as csgraph
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import biasedmin as bm
from biasedmin.grid import nd_connectivities, nd_directions


def _reference_graph(free: np.ndarray, connectivity: int, corner_cutting: bool, res: float = 1.0):
    """The grid's network written out cell by cell from the rule in words: a move along m axes (m at most
    the connectivity's) costs sqrt(m) * res, needs both ends free and, without corner cutting, every cell of
    the unit box between them."""
    d = free.ndim
    m_max = nd_connectivities(d).index(connectivity) + 1
    rows, cols, w = [], [], []
    for a in itertools.product(*map(range, free.shape)):
        if not free[a]:
            continue
        for v in itertools.product((-1, 0, 1), repeat=d):
            m = sum(map(abs, v))
            if m == 0 or m > m_max:
                continue
            b = tuple(x + o for x, o in zip(a, v, strict=True))
            if not all(0 <= x < n for x, n in zip(b, free.shape, strict=True)) or not free[b]:
                continue
            if not corner_cutting:
                box = itertools.product(*[(0, o) if o else (0,) for o in v])
                if not all(free[tuple(x + o for x, o in zip(a, u, strict=True))] for u in box):
                    continue
            rows.append(np.ravel_multi_index(a, free.shape))
            cols.append(np.ravel_multi_index(b, free.shape))
            w.append(math.sqrt(m) * res)
    n = free.size
    return sp.csr_array((w, (rows, cols)), shape=(n, n)), {(r, c): x for r, c, x in zip(rows, cols, w, strict=True)}


def _volume(draw, max_side: int = 5):
    shape = tuple(draw(st.integers(1, max_side)) for _ in range(3))
    bits = draw(st.lists(st.booleans(), min_size=int(np.prod(shape)), max_size=int(np.prod(shape))))
    free = np.array(bits, bool).reshape(shape)
    free.ravel()[draw(st.integers(0, free.size - 1))] = True
    return free


@st.composite
def _problems(draw):
    free = _volume(draw)
    cells = np.argwhere(free)
    k = draw(st.integers(1, min(3, len(cells))))
    picks = draw(st.lists(st.integers(0, len(cells) - 1), min_size=k, max_size=k, unique=True))
    return (free, draw(st.sampled_from([6, 18, 26])), draw(st.booleans()), draw(st.sampled_from([1.0, 0.25])),
            [tuple(int(v) for v in cells[i]) for i in picks])


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_problems())
def test_event_matches_scipy_dijkstra_and_paths_are_legal(problem):
    free, conn, cc, res, dests = problem
    grid = bm.GridMap(free, connectivity=conn, corner_cutting=cc, resolution=res)
    field = bm.solve(grid, dests)
    A, edges = _reference_graph(free, conn, cc, res)
    ref = csgraph.dijkstra(A, indices=[grid.state_index(d) for d in dests], min_only=True).reshape(free.shape)
    assert field.method == "event"
    assert np.array_equal(np.isinf(ref), np.isinf(field.distances))
    fin = np.isfinite(ref)
    np.testing.assert_allclose(field.distances[fin], ref[fin], rtol=1e-12, atol=0)
    for cell in [tuple(int(v) for v in c) for c in np.argwhere(fin)[::7]]:
        path = field.path(cell)
        assert path[0] == cell and path[-1] in dests
        steps = [edges[(grid.state_index(a), grid.state_index(b))] for a, b in zip(path[:-1], path[1:], strict=True)]
        assert field.path_length(path) == field.distance(cell)  # exact, as on 2-D grids
        assert math.isclose(sum(steps), field.distance(cell), rel_tol=1e-12)


def test_the_corner_rule_on_one_cube():
    """A move along m axes needs its unit box: blocking one face cell stops the edge and corner moves over it."""
    free = np.ones((2, 2, 2), bool)
    free[0, 0, 1] = False  # a face neighbour of the origin
    blocked = bm.GridMap(free, connectivity=26, corner_cutting=False)
    cut = bm.GridMap(free, connectivity=26, corner_cutting=True)
    nb, w = blocked.neighbors((0, 0, 0))
    assert sorted(nb) == [(0, 1, 0), (1, 0, 0), (1, 1, 0)]  # (0,1,1), (1,0,1), (1,1,1) pass the blocked cell
    assert sorted(w) == [1.0, 1.0, math.sqrt(2)]
    nb, w = cut.neighbors((0, 0, 0))
    assert len(nb) == 6 and max(w) == math.sqrt(3)
    assert bm.solve(blocked, [(0, 0, 0)]).distance((1, 1, 1)) == 1 + math.sqrt(2)
    assert bm.solve(cut, [(0, 0, 0)]).distance((1, 1, 1)) == math.sqrt(3)


def test_directions_and_costs():
    assert nd_connectivities(3) == (6, 18, 26) and nd_connectivities(4) == (8, 32, 64, 80)
    for conn, counts in ((6, [6, 0, 0]), (18, [6, 12, 0]), (26, [6, 12, 8])):
        grid = bm.GridMap(np.ones((3, 3, 3), bool), connectivity=conn, resolution=0.5)
        m = np.abs(grid.directions).sum(axis=1)
        assert [int((m == k).sum()) for k in (1, 2, 3)] == counts
        assert np.array_equal(grid.step_costs, np.sqrt(m) * 0.5)
        # the offsets are the state index of each move
        c = (1, 1, 1)
        for v, off in zip(grid.directions.tolist(), grid.offsets.tolist(), strict=True):
            assert grid.state_index(tuple(a + b for a, b in zip(c, v, strict=True))) == grid.state_index(c) + off
    assert nd_directions(3, 26).tolist()[:6] == [[-1, 0, 0], [0, -1, 0], [0, 0, -1], [0, 0, 1], [0, 1, 0],
                                                 [1, 0, 0]]


def test_moves_bits_and_graph_agree_with_the_reference():
    rng = np.random.default_rng(3)
    free = rng.random((4, 5, 3)) > 0.3
    for conn, cc in itertools.product((6, 18, 26), (False, True)):
        grid = bm.GridMap(free, connectivity=conn, corner_cutting=cc)
        A, edges = _reference_graph(free, conn, cc)
        S = grid.state_graph()
        B = sp.csr_array((S.weights, S.indices, S.indptr), shape=A.shape)
        assert (abs(A - B) > 1e-15).nnz == 0
        g = grid.graph()  # the dense numbering of free cells
        assert g.n_nodes == grid.n_free and g.indices.size == len(edges)
        moves = grid.moves
        for (a, b), _w in list(edges.items())[:50]:
            ca, cb = grid.cell_of(a), grid.cell_of(b)
            k = [tuple(v) for v in grid.directions.tolist()].index(tuple(y - x for x, y in zip(ca, cb, strict=True)))
            assert moves[ca] >> k & 1


@pytest.mark.parametrize("method", ["synchronous", "asynchronous", "continuous"])
def test_other_methods_agree_with_event(method):
    rng = np.random.default_rng(5)
    free = rng.random((4, 5, 6)) > 0.25
    free[0, 0, 0] = True
    grid = bm.GridMap(free, connectivity=18)
    exact = bm.solve(grid, [(0, 0, 0)]).distances
    other = bm.solve(grid, [(0, 0, 0)], method=method).distances
    fin = np.isfinite(exact)
    assert np.array_equal(fin, np.isfinite(other))
    np.testing.assert_allclose(other[fin], exact[fin], rtol=1e-9, atol=1e-9)


def test_parents_all_paths_and_float32():
    grid = bm.GridMap(np.ones((3, 3, 3), bool), connectivity=6)
    field = bm.solve(grid, [(0, 0, 0)])
    assert sorted(field.parents((1, 1, 0))) == [(0, 1, 0), (1, 0, 0)]
    paths = list(field.all_paths((1, 1, 1)))
    assert len(paths) == 6 and all(field.path_length(p) == 3.0 for p in paths)
    f32 = bm.solve(grid, [(0, 0, 0)], dtype=np.float32)
    assert f32.distances.dtype == np.float32 and np.array_equal(f32.distances, field.distances)


def test_four_dimensions():
    """n-D where it costs nothing: a 4-D grid, 8- and 80-connected (80 moves: the CSR kernel)."""
    rng = np.random.default_rng(7)
    free = rng.random((3, 3, 4, 3)) > 0.3
    free[0, 0, 0, 0] = True
    for conn in (8, 64, 80):
        grid = bm.GridMap(free, connectivity=conn)
        A, _ = _reference_graph(free, conn, False)
        ref = csgraph.dijkstra(A, indices=0).reshape(free.shape)
        d = bm.solve(grid, [(0, 0, 0, 0)]).distances
        assert np.array_equal(np.isinf(ref), np.isinf(d))
        np.testing.assert_allclose(d[np.isfinite(d)], ref[np.isfinite(ref)], rtol=1e-12)


def test_cells_index_and_world():
    grid = bm.GridMap(np.ones((2, 3, 4), bool), connectivity=26, resolution=0.5, origin=(1.0, 2.0, 3.0))
    assert grid.ndim == 3 and grid.n_states == 24 and grid.state_shape == (2, 3, 4)
    assert grid.state_index((1, 2, 3)) == 23 and grid.cell_of(23) == (1, 2, 3)
    assert grid.state_index(np.array([[0, 0, 1], [1, 0, 0]])).tolist() == [1, 12]
    assert grid.cell_of(np.array([1, 12])) == [(0, 0, 1), (1, 0, 0)]
    assert grid.check_cells([(0, 1, 2), (1, 1, 1)]) == [(0, 1, 2), (1, 1, 1)]
    xyz = grid.cell_to_world((1, 2, 3))  # x along the columns, y up the rows, z up the layers
    assert xyz.tolist() == [1.0 + 3.5 * 0.5, 2.0 + 0.5 * 0.5, 3.0 + 1.5 * 0.5]
    cells = np.argwhere(grid.free)
    assert np.array_equal(grid.world_to_cell(grid.cell_to_world(cells)), cells)
    assert bm.GridMap(np.ones((2, 2, 2), bool), connectivity=6).origin == (0.0, 0.0, 0.0)
    mask = np.zeros((2, 3, 4), bool)
    mask[1, 2, 3] = True
    assert bm.solve(grid, mask).distance((0, 0, 0)) == bm.solve(grid, [(1, 2, 3)]).distance((0, 0, 0))
    assert bm.solve(grid, np.array([[1, 2, 3]])).distance((1, 2, 3)) == 0.0


def test_bad_input():
    free = np.ones((2, 2, 2), bool)
    free[1, 1, 1] = False
    with pytest.raises(bm.ParameterError, match="connectivity of a 3-D grid must be one of 6"):
        bm.GridMap(free, connectivity=8)  # a 2-D connectivity
    assert bm.GridMap(free).connectivity == 26 and bm.GridMap(free[0]).connectivity == 8  # the full default
    with pytest.raises(bm.MapFormatError, match="2-D"):
        bm.GridMap(np.ones(4, bool))
    with pytest.raises(bm.MapFormatError, match="origin of a 3-D grid"):
        bm.GridMap(free, connectivity=6, origin=(0, 0, 0, 0))
    grid = bm.GridMap(free, connectivity=26)
    with pytest.raises(bm.DestinationError, match="3-D cell"):
        bm.solve(grid, [(0, 0)])
    with pytest.raises(bm.DestinationError, match=r"\(1, 1, 1\) is on an obstacle"):
        bm.solve(grid, [(1, 1, 1)])
    with pytest.raises(bm.DestinationError, match="outside the map"):
        bm.solve(grid, [(0, 0, 2)])
    with pytest.raises(bm.ParameterError, match="backend 'dask' tiles 2-D grids"):
        bm.solve(grid, [(0, 0, 0)], backend="dask")
    field = bm.solve(grid, [(0, 0, 0)])
    with pytest.raises(ValueError, match="is not an edge"):
        field.path_length([(0, 0, 0), (1, 1, 0), (0, 0, 1)])  # the corner move passes (1, 1, 1)


def test_consensus_and_simulate_run_on_voxels():
    grid = bm.GridMap(np.ones((3, 3, 3), bool), connectivity=6)
    exact = bm.solve(grid, [(0, 0, 0)])
    net = bm.Consensus(grid, [(0, 0, 0)])
    net.run(10)
    assert np.array_equal(net.field().distances, exact.distances)
    sim = bm.simulate(grid, [(0, 0, 0)], eps=0.1, t_end=5.0)
    np.testing.assert_allclose(np.asarray(sim.states[-1]).reshape(grid.shape), exact.distances, atol=1e-6)
