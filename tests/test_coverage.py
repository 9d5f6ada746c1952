"""Coverage planner: completeness vs flood fill, legal moves, the paper's nearest-target rule vs Dijkstra,
incremental == global field, lower bounds, metrics and bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy import ndimage
from scipy.sparse.csgraph import dijkstra

import biasedmin as bm
from biasedmin.coverage import configuration_space


# ---------------------------------------------------------------------------------------------- oracles
def conf_oracle(free: np.ndarray, k: int) -> np.ndarray:
    rows, cols = free.shape
    out = np.zeros_like(free)
    for r in range(rows - k + 1):
        for c in range(cols - k + 1):
            out[r, c] = free[r : r + k, c : c + k].all()
    return out


def reachable_oracle(free: np.ndarray, start, k: int, connectivity: int, corner_cutting: bool) -> np.ndarray:
    """Fine cells under some footprint reachable from start (flood fill of the configuration space)."""
    conf = conf_oracle(free, k)
    diagonal = connectivity == 8 and corner_cutting  # without corner cutting 8-conn components are 4-conn ones
    struct = np.ones((3, 3), bool) if diagonal else ndimage.generate_binary_structure(2, 1)
    lab, _ = ndimage.label(conf, structure=struct)
    anchors = lab == lab[start]
    out = np.zeros_like(free)
    for r, c in np.argwhere(anchors):
        out[r : r + k, c : c + k] = True
    return out


def assert_legal(free: np.ndarray, path, k: int, connectivity: int, corner_cutting: bool = False) -> None:
    p = np.asarray(path)
    conf = conf_oracle(free, k)
    assert conf[p[:, 0], p[:, 1]].all(), "footprint on an obstacle"
    d = np.diff(p, axis=0)
    cheb = np.abs(d).max(axis=1)
    assert (cheb == 1).all(), "a jump (or standing still) in the path"
    diag = np.abs(d).sum(axis=1) == 2
    if connectivity == 4:
        assert not diag.any(), "diagonal move in a 4-connected plan"
    elif not corner_cutting:
        for (r, c), (dr, dc) in zip(p[:-1][diag], d[diag], strict=True):
            assert conf[r + dr, c] and conf[r, c + dc], f"diagonal from {(r, c)} cuts a corner"


def replay_covered(free: np.ndarray, path, k: int) -> np.ndarray:
    cov = np.zeros_like(free)
    for r, c in path:
        cov[r : r + k, c : c + k] = True
    return cov & free


@st.composite
def random_maps(draw, max_side=14):
    rows = draw(st.integers(3, max_side))
    cols = draw(st.integers(3, max_side))
    density = draw(st.floats(0.0, 0.45))
    seed = draw(st.integers(0, 2**31 - 1))
    rng = np.random.default_rng(seed)
    free = rng.random((rows, cols)) >= density
    # a wall splits the map into several components now and then
    if draw(st.booleans()):
        free[:, cols // 2] = False
    if not free.any():
        free[0, 0] = True
    cells = np.argwhere(free)
    start = tuple(int(v) for v in cells[draw(st.integers(0, len(cells) - 1))])
    return free, start


# ---------------------------------------------------------------------------------------------- completeness
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_maps(), st.sampled_from([4, 8]), st.sampled_from(["smooth", "paper"]), st.booleans())
def test_random_maps_complete_and_legal(data, connectivity, policy, corner_cutting):
    free, start = data
    grid = bm.GridMap(free, connectivity=connectivity, corner_cutting=corner_cutting)
    plan = bm.cover(grid, start, policy=policy)
    ref = reachable_oracle(free, start, 1, connectivity, corner_cutting)
    assert plan.path[0] == start
    assert (plan.covered == ref).all()
    assert (replay_covered(free, plan.path, 1) == ref).all()
    assert (plan.unreachable == (free & ~ref)).all()
    assert plan.metrics["coverage_ratio"] == 1.0
    if len(plan.path) > 1:
        assert_legal(free, plan.path, 1, connectivity, corner_cutting)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_maps(), st.sampled_from([4, 8]), st.integers(2, 3))
def test_random_maps_tool_footprint(data, connectivity, k):
    free, _ = data
    free = free.copy()
    free[: k + 1, : k + 1] = True  # a start where the footprint fits
    grid = bm.GridMap(free, connectivity=connectivity)
    plan = bm.cover(grid, (0, 0), tool=k)
    assert bm.cover(grid, (0, 0), tool=k, field="global").path == plan.path
    ref = reachable_oracle(free, (0, 0), k, connectivity, False)
    assert (plan.covered == ref).all()
    assert (replay_covered(free, plan.path, k) == ref).all()
    assert (plan.unreachable == (free & ~ref)).all()
    if len(plan.path) > 1:
        assert_legal(free, plan.path, k, connectivity)


# ---------------------------------------------------------------------------------------------- the paper's rule
def _state_before_each_target(free, path, targets):
    """(robot cell, covered mask, target, route) at the start of each search, replayed from a tool-1 path and
    the plan's targets: each route runs from the previous target to the first later visit of the next one."""
    cov = np.zeros_like(free)
    cov[path[0]] = True
    out = []
    i = 0
    for tgt in targets:
        j = path.index(tgt, i + 1)
        out.append((path[i], cov.copy(), tgt, path[i : j + 1]))
        for cell in path[i + 1 : j + 1]:
            cov[cell] = True
        i = j
    assert i == len(path) - 1, "the path goes on after the last target"
    return out


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_maps(), st.sampled_from([4, 8]), st.sampled_from([("paper", 0.0), ("smooth", 0.0), ("smooth", 4.0),
                                                                   ("smooth", 1.5)]))
def test_every_target_is_a_nearest_uncovered_cell(data, connectivity, rule):
    """Dijkstra on the same state: each search's target is an uncovered cell at the minimum distance over
    uncovered cells (the paper's rule; ``smooth`` with ``window=0``), or at most ``window`` farther (the
    default ``smooth``), and the robot reaches it along a shortest path."""
    policy, window = rule
    free, start = data
    grid = bm.GridMap(free, connectivity=connectivity)
    # the strict rule without the room plans: a planned room is finished before it is left (its cells are the
    # only leaders meanwhile), so there a target is a nearest uncovered cell of the room, not of the map
    # (the rank tours, on by default on small 4-connected maps, follow a rank order instead of this rule)
    extra = {"room_plan": 0} if (policy == "smooth" and window == 0.0) else {}
    if policy == "smooth":
        extra["rank_tours"] = 0
    # the planner's own targets
    plan = bm.cover(grid, start, policy=policy, window=window, reorder_rounds=0, shortcuts=False, **extra)
    reach = plan.reachable
    g = grid.graph()
    ids = grid.node_ids
    states = _state_before_each_target(free, plan.path, plan.targets)
    for p, cov, tgt, route in states:
        d = dijkstra(g.to_scipy(), indices=ids[p])
        unc = reach & ~cov
        assert unc[tgt], (p, tgt)
        dmin = d[ids[unc]].min()
        if window == 0.0:
            assert math.isclose(d[ids[tgt]], dmin, rel_tol=1e-9), (p, tgt)
            assert not any(unc[c] for c in route[1:-1]), "an uncovered cell on the way is nearer"
        else:
            assert d[ids[tgt]] <= dmin + window + 1e-9, (p, tgt, d[ids[tgt]], dmin)
        # the route to it is a shortest path
        assert math.isclose(bm.coverage_metrics(grid, route)["length_cells"], d[ids[tgt]], rel_tol=1e-9)
    assert len(plan.targets) > 0 or plan.metrics["n_reachable"] == 1


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_maps(max_side=9), st.sampled_from([4, 8]), st.sampled_from(["paper", "smooth"]),
       st.sampled_from(["line", "far", "start"]))
def test_incremental_equals_global_bmc(data, connectivity, policy, sink):
    """The local search gives exactly the moves of the full BMC equilibrium recomputed each step."""
    free, start = data
    grid = bm.GridMap(free, connectivity=connectivity)
    a = bm.cover(grid, start, policy=policy, field="incremental", sink=sink)
    b = bm.cover(grid, start, policy=policy, field="global", sink=sink)
    assert a.path == b.path
    assert a.targets == b.targets


def test_paper_policy_is_first_argmin_of_the_global_field():
    free = np.ones((6, 8), bool)
    free[2, 1:6] = False
    free[4, 3] = False
    grid = bm.GridMap(free, connectivity=4)
    plan = bm.cover(grid, (5, 0), policy="paper")
    cov = np.zeros_like(free)
    cov[plan.path[0]] = True
    for a, b in zip(plan.path[:-1], plan.path[1:], strict=True):
        fld = bm.solve(grid, plan.reachable & ~cov)
        x = fld.distances
        # first neighbour in N, E, S, W order with x_j + 1 == x_i
        cands = [(a[0] + dr, a[1] + dc) for dr, dc in ((-1, 0), (0, 1), (1, 0), (0, -1))]
        cands = [c for c in cands if 0 <= c[0] < 6 and 0 <= c[1] < 8 and free[c]]
        best = min(x[c] for c in cands)
        assert b == next(c for c in cands if x[c] == best)
        cov[b] = True


# ---------------------------------------------------------------------------------------------- lower bounds
@pytest.mark.parametrize("shape", [(1, 7), (2, 2), (5, 9), (12, 7), (20, 31)])
@pytest.mark.parametrize("connectivity", [4, 8])
@pytest.mark.parametrize("corner", ["tl", "tr", "bl", "br"])
def test_open_rectangle_reaches_lower_bound(shape, connectivity, corner):
    rows, cols = shape
    start = {"tl": (0, 0), "tr": (0, cols - 1), "bl": (rows - 1, 0), "br": (rows - 1, cols - 1)}[corner]
    plan = bm.cover(bm.GridMap(np.ones(shape, bool), connectivity=connectivity), start)
    assert plan.metrics["moves"] == rows * cols - 1
    assert plan.metrics["overlap"] == 0.0


@pytest.mark.parametrize("k", [2, 3, 5])
def test_tool_lanes_reach_the_bound_on_a_rectangle(k):
    """Lanes k apart: a 4k x 5k rectangle is swept with the minimum number of moves, every move adding k cells."""
    rows, cols = 4 * k, 5 * k
    plan = bm.cover(bm.GridMap(np.ones((rows, cols), bool), connectivity=4), (0, 0), tool=k)
    assert plan.metrics["coverage_ratio"] == 1.0
    assert plan.metrics["moves"] == plan.metrics["moves_lower_bound"]
    assert plan.metrics["overlap"] == 0.0


def test_corridor_tree_respects_tree_bound():
    grid = bm.datasets.corridor_tree(6, 7, spacing=3, seed=4)
    start = tuple(np.argwhere(grid.free)[0])
    dist = bm.solve(grid, [start]).distances
    fin = np.isfinite(dist)
    bound = 2 * (fin.sum() - 1) - dist[fin].max()
    for policy in ("smooth", "paper"):
        m = bm.cover(grid, start, policy=policy).metrics
        assert m["moves"] >= bound
        assert m["coverage_ratio"] == 1.0


@pytest.mark.parametrize("seed", range(6))
def test_far_sink_is_optimal_on_corridor_trees(seed):
    """Wavefront towards the farthest cell: side branches first, the longest last: exactly the tree bound."""
    grid = bm.datasets.corridor_tree(5 + seed, 7, spacing=2 + seed % 3, seed=seed)
    cells = np.argwhere(grid.free)
    start = tuple(int(v) for v in cells[(seed * 7919) % len(cells)])
    dist = bm.solve(grid, [start]).distances
    fin = np.isfinite(dist)
    bound = 2 * (fin.sum() - 1) - dist[fin].max()
    plan = bm.cover(grid, start, sink="far", home_weight=3.0, home_along=1.0, window=0.0)
    assert plan.metrics["moves"] == bound
    assert bm.cover(grid, start).metrics["moves"] == bound  # the default (anisotropic field, window) too


# ---------------------------------------------------------------------------------------------- metrics
def test_metrics_by_hand():
    grid = bm.GridMap(np.ones((3, 3), bool), connectivity=8, resolution=0.5)
    path = [(0, 0), (0, 1), (1, 2), (2, 2), (2, 1), (1, 1), (1, 0), (2, 0), (1, 0), (0, 0)]
    m = bm.coverage_metrics(grid, path, speed=0.25, turn_rate=1.0)
    # headings (deg): 0, -45, -90, 180, 90, 180, -90, 90, 90 -> |changes| 45, 45, 90, 90, 90, 90, 180, 0
    assert m["turns"] == 7
    assert math.isclose(m["rotation_rad"], math.radians(45 + 45 + 90 + 90 + 90 + 90 + 180))
    assert m["moves"] == 9
    assert math.isclose(m["length_cells"], 8 + math.sqrt(2))
    assert math.isclose(m["length_m"], 0.5 * (8 + math.sqrt(2)))
    assert m["n_covered"] == 8 and m["coverage_ratio"] == 8 / 9
    assert math.isclose(m["overlap"], (10 - 8) / 8)
    assert m["revisits"] == 2
    assert math.isclose(m["time_s"], m["length_m"] / 0.25 + m["rotation_rad"] / 1.0)


def test_plan_metrics_consistent_with_path():
    grid = bm.datasets.floor_plan(30, 40, seed=3)
    start = tuple(np.argwhere(grid.free)[0])
    plan = bm.cover(grid, start, speed=0.5, turn_rate=1.0)
    m = plan.metrics
    assert m["moves"] == len(plan.path) - 1
    assert math.isclose(m["overlap"], (m["moves"] - (m["n_reachable"] - 1)) / m["n_reachable"])
    assert m["compute_time_s"] > 0 and m["speed"] == 0.5
    assert m["n_unreachable"] == int(plan.unreachable.sum())


def test_unreachable_reported():
    free = np.ones((5, 9), bool)
    free[:, 4] = False
    plan = bm.cover(bm.GridMap(free, connectivity=8), (0, 0))
    assert plan.unreachable[:, 5:].all() and not plan.unreachable[:, :4].any()
    assert plan.metrics["n_unreachable"] == 20 and plan.metrics["coverage_ratio"] == 1.0


def test_configuration_space_matches_oracle():
    rng = np.random.default_rng(5)
    free = rng.random((12, 15)) > 0.2
    grid = bm.GridMap(free)
    for k in (1, 2, 3, 4):
        assert (configuration_space(grid, k) == conf_oracle(free, k)).all()


def test_input_arrays_not_modified():
    free = np.ones((6, 6), bool)
    free[3, 1:5] = False
    before = free.copy()
    grid = bm.GridMap(free, connectivity=4)
    bm.cover(grid, (0, 0), tool=2)
    assert (free == before).all() and (grid.free == before).all()


# ---------------------------------------------------------------------------------------------- bad input
def test_bad_input_errors():
    free = np.ones((4, 5), bool)
    free[1, 1] = False
    grid = bm.GridMap(free, connectivity=4)
    with pytest.raises(bm.DestinationError, match="obstacle"):
        bm.cover(grid, (1, 1))
    with pytest.raises(bm.DestinationError, match="outside"):
        bm.cover(grid, (4, 0))
    with pytest.raises(bm.DestinationError, match="outside"):
        bm.cover(grid, (-1, 0))
    with pytest.raises(bm.DestinationError, match="pair"):
        bm.cover(grid, "a")
    with pytest.raises(bm.MapFormatError, match="larger than every free region"):
        bm.cover(grid, (0, 0), tool=5)
    with pytest.raises(bm.DestinationError, match="footprint"):
        bm.cover(grid, (0, 0), tool=2)  # (0..1, 0..1) holds the obstacle at (1, 1)
    with pytest.raises(bm.MapFormatError, match="no free cell"):
        bm.cover(bm.GridMap(np.zeros((3, 3), bool)), (0, 0))
    with pytest.raises(bm.MapFormatError, match="empty"):
        bm.cover(bm.GridMap(np.zeros((0, 3), bool)), (0, 0))
    with pytest.raises(bm.ParameterError, match="policy"):
        bm.cover(grid, (0, 0), policy="zigzag")
    with pytest.raises(bm.ParameterError, match="field"):
        bm.cover(grid, (0, 0), field="local")
    with pytest.raises(bm.ParameterError, match="tool"):
        bm.cover(grid, (0, 0), tool=0)
    with pytest.raises(bm.ParameterError, match="connectivity"):
        bm.cover(grid, (0, 0), connectivity=6)
    with pytest.raises(bm.ParameterError, match="speed"):
        bm.cover(grid, (0, 0), speed=-1.0)
    with pytest.raises(bm.ParameterError, match="sink"):
        bm.cover(grid, (0, 0), sink="dock")
    with pytest.raises(bm.ParameterError, match="regions"):
        bm.cover(grid, (0, 0), regions="voronoi")
    with pytest.raises(bm.ParameterError, match="sweep"):
        bm.cover(grid, (0, 0), sweep="diagonal")
    with pytest.raises(bm.ParameterError, match="GridMap"):
        bm.cover(np.ones((3, 3), bool), (0, 0))
    with pytest.raises(bm.ParameterError, match="window"):
        bm.cover(grid, (0, 0), window=-1.0)
    with pytest.raises(bm.ParameterError, match="home_along"):
        bm.cover(grid, (0, 0), home_along=0.0)
    with pytest.raises(bm.ParameterError, match="split_weight"):
        bm.cover(grid, (0, 0), split_weight=float("nan"))


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_maps(max_side=10), st.sampled_from([4, 8]), st.sampled_from(["vertical", "horizontal"]),
       st.sampled_from([0.15, 0.5, 1.0]))
def test_home_field_is_the_biased_shortest_path_distance(data, connectivity, axis, along):
    """The lane-biased home field (a BMC equilibrium with one leader) against scipy's Dijkstra on the same
    biased weights: a move along the lanes costs ``along``, across 1, a diagonal hypot(along, 1)."""
    from biasedmin.coverage.incremental import home_field as _home_field

    free, start = data
    grid = bm.GridMap(free, connectivity=connectivity)
    rows, cols = free.shape
    ids = np.full(free.shape, -1)
    ids[free] = np.arange(free.sum())
    a_r, a_c = (along, 1.0) if axis == "vertical" else (1.0, along)
    steps = [(-1, 0), (0, 1), (1, 0), (0, -1)] + ([(-1, 1), (1, 1), (1, -1), (-1, -1)] if connectivity == 8 else [])
    us, vs, ws = [], [], []
    for r, c in np.argwhere(free):
        for dr, dc in steps:
            q = (r + dr, c + dc)
            if not (0 <= q[0] < rows and 0 <= q[1] < cols and free[q]):
                continue
            if dr and dc and not (free[r + dr, c] and free[r, c + dc]):
                continue  # no corner cutting
            us.append(ids[r, c])
            vs.append(ids[q])
            ws.append(math.hypot(abs(dr) * a_r, abs(dc) * a_c))
    from scipy.sparse import csr_array

    n = int(free.sum())
    ref = dijkstra(csr_array((ws, (us, vs)), shape=(n, n)), indices=ids[start])
    got = _home_field(grid, start, axis, along).reshape(free.shape)[free]
    want = np.where(np.isfinite(ref), ref, 0.0)
    assert np.allclose(got, want, rtol=1e-9, atol=1e-9)


# ---------------------------------------------------------------------------------------------- datasets
def test_floorplans_deterministic_and_connected():
    d = bm.datasets
    for make in (lambda s: d.floor_plan(40, 50, seed=s), lambda s: d.room_grid(3, 4, seed=s),
                 lambda s: d.corridor_tree(5, 6, spacing=3, seed=s)):
        a, b, c = make(1), make(1), make(2)
        assert (a.free == b.free).all()
        assert not (a.free == c.free).all()
        _, n = ndimage.label(a.free)
        assert n == 1
    tree = d.corridor_tree(6, 6, spacing=2, seed=0)
    # a tree of 1-wide corridors: |E| = |V| - 1 on the 4-neighbour graph
    f = tree.free
    n_edges = int((f[1:] & f[:-1]).sum() + (f[:, 1:] & f[:, :-1]).sum())
    assert n_edges == f.sum() - 1
    with pytest.raises(bm.ParameterError):
        d.room_grid(0, 3)


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(random_maps(max_side=9), st.sampled_from(["vertical", "horizontal", None]))
def test_regions_option_incremental_equals_global(data, sweep):
    free, start = data
    grid = bm.GridMap(free, connectivity=4)
    for regions in ("bcd", "rooms"):
        a = bm.cover(grid, start, regions=regions, sweep=sweep, room_width=3)
        b = bm.cover(grid, start, regions=regions, sweep=sweep, room_width=3, field="global")
        assert a.path == b.path
    assert a.path == b.path
    assert (a.covered == reachable_oracle(free, start, 1, 4, False)).all()


def test_figure_and_video(tmp_path):
    from biasedmin.viz.coverage import coverage_figure, coverage_video

    free = np.ones((8, 12), bool)
    free[3:5, 4:8] = False
    free[:, 10] = False
    plan = bm.cover(bm.GridMap(free, connectivity=4), (0, 0), tool=2)
    png = coverage_figure(plan, tmp_path / "fig6.png")
    gif = coverage_video(plan, tmp_path / "cover.gif", frames=6)
    import imageio.v3 as iio

    assert iio.imread(png).ndim == 3
    frames = iio.imread(gif, index=None)
    assert frames.shape[0] >= 6
    with pytest.raises(bm.OutputError):
        coverage_video(plan, tmp_path / "cover.avi")
    with pytest.raises(bm.OutputError):
        coverage_figure(plan, tmp_path / "missing" / "x.png")
