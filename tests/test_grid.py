"""The model's own index and costs: min_weight, n_states, the state index and move offsets, the one cell and
connectivity checks, and the readers behind GridMap.from_* (registered by biasedmin.io)."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse.csgraph as csgraph

import biasedmin as bm
from biasedmin import grid as G


def _walls(rows: int = 5, cols: int = 7) -> bm.GridMap:
    free = np.ones((rows, cols), bool)
    free[1:4, 3] = False
    free[0, 0] = False
    return bm.GridMap(free, connectivity=8, resolution=0.5)


def test_graph_min_weight_n_states_and_state_shape():
    g = bm.Graph.from_edges([0, 1, 2], [1, 2, 3], [2.5, 0.75, 4.0], n_nodes=6)
    assert g.min_weight == 0.75 == float(np.min(g.weights))
    assert g.n_states == g.n_nodes == 6 and g.state_shape == (6,)
    lone = bm.Graph.from_edges([], [], [], n_nodes=3)
    assert lone.min_weight == 1.0  # no edge: the unit of tolerances stays 1
    # a pickled copy computes it again (the cache is not part of the state)
    import pickle

    assert pickle.loads(pickle.dumps(g)).min_weight == 0.75


def test_grid_counts_nodes_and_states_apart():
    grid = _walls()
    rows, cols = grid.shape
    assert grid.n_nodes == int(grid.free.sum()) == grid.graph().n_nodes
    assert grid.n_states == rows * cols and grid.state_shape == (rows, cols)
    assert grid.min_weight == grid.resolution == 0.5
    # the api's arrays cover every state: distances have the grid's shape, inf on obstacles
    d = bm.solve(grid, (4, 6)).distances
    assert d.shape == grid.state_shape and np.isinf(d[~grid.free]).all()


def test_min_weight_is_the_cheapest_move_of_the_explicit_graph():
    for grid in (_walls(), bm.GridMap(np.ones((3, 3), bool), connectivity=4, resolution=2.0)):
        assert grid.min_weight == grid.graph().min_weight


def test_state_index_and_offsets_walk_the_grid():
    grid = _walls()
    rows, cols = grid.shape
    offs = grid.offsets
    assert offs.dtype == np.int64 and not offs.flags.writeable
    with pytest.raises(ValueError):
        offs[0] = 0
    for r in range(rows):
        for c in range(cols):
            i = grid.state_index((r, c))
            assert i == np.ravel_multi_index((r, c), grid.shape) and grid.cell_of(i) == (r, c)
            for k in range(8):
                if grid.moves[r, c] >> k & 1:  # a legal move lands where DIRECTIONS says
                    j = i + int(offs[k])
                    assert grid.cell_of(j) == (r + int(G.DIRECTIONS[k, 0]), c + int(G.DIRECTIONS[k, 1]))
    cells = np.argwhere(grid.free)
    np.testing.assert_array_equal(grid.state_index(cells), np.ravel_multi_index(cells.T, grid.shape))
    flat = np.ravel_multi_index(cells.T, grid.shape)
    assert grid.cell_of(flat) == [tuple(v) for v in cells.tolist()] and grid.cell_of(flat[:0]) == []
    assert all(type(v) is int for cell in grid.cell_of(flat) for v in cell)


def test_kernel_topology_uses_the_same_offsets():
    from biasedmin.engines.numba.topology import n_states, topology

    grid = _walls()
    np.testing.assert_array_equal(topology(grid).offs, grid.offsets)
    assert n_states(grid) == grid.n_states


def test_state_index_agrees_with_scipy_distances():
    """Distances read through the state index match scipy's dijkstra on the explicit graph."""
    grid = _walls()
    goal = (4, 6)
    ref = csgraph.dijkstra(grid.graph().to_scipy(), indices=int(grid.node_ids[goal]))
    flat = bm.solve(grid, goal).distances.ravel()
    for node, (r, c) in enumerate(grid.cells):
        assert flat[grid.state_index((int(r), int(c)))] == pytest.approx(ref[node])


@pytest.mark.parametrize("cells, expected", [
    ((2, 1), [(2, 1)]),
    ([2, 1], [(2, 1)]),
    (np.array([2, 1]), [(2, 1)]),
    ([(2, 1), (4, 6)], [(2, 1), (4, 6)]),
    (np.array([[2, 1], [4, 6]], dtype=np.int32), [(2, 1), (4, 6)]),
    ([(2.0, 1.0)], [(2, 1)]),
    ((np.int64(4), np.int64(6)), [(4, 6)]),
])
def test_check_cells_accepts_every_form(cells, expected):
    grid = _walls()
    out = G.check_cells(cells, grid.shape, grid.free, "goal")
    assert out == expected and all(type(v) is int for cell in out for v in cell)
    assert grid.check_cells(cells, "goal") == expected


@pytest.mark.parametrize("cells, fragment", [
    ([(1.5, 0)], "goal must be a (row, col) pair of integers"),
    ([[0, 1], [2]], "goal must be (row, col) cells"),
    ([], "no goal given"),
    ((9, 0), "goal (9, 0) is outside the map"),
    ((0, -1), "goal (0, -1) is outside the map"),
    ((2, 3), "goal (2, 3) is on an obstacle"),
    ("x", "goal must be"),
])
def test_check_cells_names_what_is_wrong(cells, fragment):
    grid = _walls()
    with pytest.raises(bm.DestinationError) as err:
        grid.check_cells(cells, "goal")
    assert fragment in str(err.value)


def test_check_cells_on_any_indexable_mask():
    """Engines without a GridMap (Dask over a Zarr array) check cells with the same function."""
    class Lazy:  # what a Zarr/Dask array gives: a 0-d array per cell, no boolean numpy mask
        shape = (2, 3)

        def __getitem__(self, rc):
            return np.asarray(rc != (1, 1))

    assert G.check_cells([(0, 0), (1, 2)], Lazy.shape, Lazy(), "destination") == [(0, 0), (1, 2)]
    with pytest.raises(bm.DestinationError, match=r"destination \(1, 1\) is on an obstacle"):
        G.check_cells((1, 1), Lazy.shape, Lazy(), "destination")
    assert G.check_cells((1, 1), Lazy.shape, Lazy(), "cell", need_free=False) == [(1, 1)]


@pytest.mark.parametrize("value", [4, 8, np.int64(8)])
def test_check_connectivity_accepts(value):
    assert G.check_connectivity(value) == int(value)
    assert bm.GridMap(np.ones((2, 2), bool), connectivity=value).connectivity == int(value)


@pytest.mark.parametrize("value", [5, 6, 0, None, "8", True])
def test_connectivity_has_one_check_and_one_class(value):
    with pytest.raises(bm.ParameterError, match="connectivity must be 4 or 8"):
        G.check_connectivity(value)
    if value is None:  # GridMap's default: the full neighbourhood
        assert bm.GridMap(np.ones((2, 2), bool), connectivity=value).connectivity == 8
        return
    with pytest.raises(bm.ParameterError, match="connectivity must be 4 or 8"):
        bm.GridMap(np.ones((2, 2), bool), connectivity=value)


def test_gridmap_readers_are_registered_by_io(tmp_path):
    f = tmp_path / "t.map"
    f.write_text("type octile\nheight 2\nwidth 3\nmap\n.@.\n...\n")
    via_class = bm.GridMap.from_movingai(f)
    direct = bm.io.read_movingai(f)
    np.testing.assert_array_equal(via_class.free, direct.free)
    assert set(G._READERS) == {"image", "ros", "movingai", "npy", "image_stack"}  # the last two: voxel maps
    assert G._READERS["image"] is bm.io.read_image and G._READERS["ros"] is bm.io.read_ros


def test_an_unregistered_reader_is_named(monkeypatch, tmp_path):
    monkeypatch.delitem(G._READERS, "ros")
    with pytest.raises(bm.MapFormatError, match="no ros reader is registered"):
        bm.GridMap.from_ros(tmp_path / "m.yaml")
