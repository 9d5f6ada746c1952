"""Coverage transits on the cost field (issue 21 item 4): ``coverage/transits.py`` and its hook in the planner.

The references are independent of the module: legs found by a plain loop over the path, move weights written
out from MCP_Geometric's rule, scipy's dijkstra on a CSR built here, clearance by ``distance_transform_edt``.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from helpers import run_cli
from scipy import ndimage
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

import biasedmin as bm
from biasedmin.coverage import transits
from biasedmin.coverage.transits import follow_costs, footprint_costs, transit_legs

RES = 0.05


def _room(rows: int, cols: int, blocks: list) -> np.ndarray:
    free = np.zeros((rows, cols), bool)
    free[1:-1, 1:-1] = True
    for r0, r1, c0, c1 in blocks:
        free[r0:r1, c0:c1] = False
    return free


FURNISHED = _room(30, 40, [(8, 12, 8, 18), (20, 26, 24, 28), (14, 17, 30, 37)])
# the paper's plan sweeps this room down to its bottom-left and must come back up along the left wall: the
# planned transit keeps clearance 1 all the way, the cost field's one steps two or three cells off the wall
BUILT = _room(25, 20, [(4, 9, 12, 17)])
PLAN = bm.datasets.floor_plan(30, 40, seed=2, min_room=8, door=3).free


def _legs(path: list, tool: int = 1) -> list:
    """(first, last) positions of the transit legs, by a plain loop: a position is new when its footprint
    covers a cell never covered before."""
    seen, new = set(), []
    for r, c in path:
        cells = {(r + i, c + j) for i in range(tool) for j in range(tool)}
        new.append(bool(cells - seen))
        seen |= cells
    idx = [i for i, n in enumerate(new) if n]
    return [(a, b) for a, b in zip(idx, idx[1:], strict=False) if b - a >= 2]


def _weight(costs: np.ndarray, a: tuple, b: tuple, res: float) -> float:
    """MCP_Geometric's move cost, written out: step length x the mean of the two cells' costs."""
    step = res * (math.sqrt(2) if a[0] != b[0] and a[1] != b[1] else 1.0)
    return step * (costs[a] + costs[b]) / 2


def _csr(costs: np.ndarray, conn: int, res: float) -> csr_matrix:
    """The cost grid as a CSR on flat cells (no corner cutting), built here from the costs alone."""
    rows, cols = costs.shape
    ok = np.isfinite(costs)
    steps = [(0, 1), (1, 0)] + ([(1, 1), (1, -1)] if conn == 8 else [])
    u, v, w = [], [], []
    for r in range(rows):
        for c in range(cols):
            for dr, dc in steps:
                r2, c2 = r + dr, c + dc
                if not (0 <= r2 < rows and 0 <= c2 < cols and ok[r, c] and ok[r2, c2]):
                    continue
                if dr and dc and not (ok[r + dr, c] and ok[r, c + dc]):
                    continue
                x = _weight(costs, (r, c), (r2, c2), res)
                u += [r * cols + c, r2 * cols + c2]
                v += [r2 * cols + c2, r * cols + c]
                w += [x, x]
    return csr_matrix((w, (u, v)), shape=(rows * cols, rows * cols))


def _moves_legal(path: list, free: np.ndarray, conn: int, tool: int = 1) -> bool:
    """Every footprint on free cells, every move one of ``conn``'s, no diagonal past a blocked cell."""
    fits = all(free[r:r + tool, c:c + tool].all() and free[r:r + tool, c:c + tool].size == tool * tool
               for r, c in path)
    ok = True
    for (r, c), (r2, c2) in zip(path, path[1:], strict=False):
        dr, dc = r2 - r, c2 - c
        if max(abs(dr), abs(dc)) != 1 or (conn == 4 and dr and dc):
            ok = False
        elif dr and dc:
            ok &= bool(free[r + dr:r + dr + tool, c:c + tool].all() and free[r:r + tool, c + dc:c + dc + tool].all())
    return fits and ok


def _plans(free: np.ndarray, start: tuple, policy: str, **kw):
    grid = bm.GridMap(free, connectivity=kw.pop("grid_conn", 4), resolution=RES).inflate(0.3)
    before = bm.cover(grid, start, policy=policy, cost_transits=False, **kw)
    after = bm.cover(grid, start, policy=policy, **kw)
    return grid, before, after


# ------------------------------------------------------------------------------------------- unit-cost grids
@pytest.mark.parametrize("policy,tool,conn", [("smooth", 1, 4), ("paper", 1, 8), ("smooth", 2, 4)])
def test_unit_cost_grids_plan_bit_identically(monkeypatch, policy, tool, conn):
    grid = bm.datasets.floor_plan(16, 20, seed=3, min_room=8, door=3, connectivity=conn)
    start = tuple(int(v) for v in np.argwhere(bm.coverage.configuration_space(grid, tool))[0])
    off = bm.cover(grid, start, policy=policy, tool=tool, cost_transits=False)

    def refuse(*args, **kwargs):
        raise AssertionError("reroute called on a unit-cost grid")

    monkeypatch.setattr(transits, "reroute", refuse)
    on = bm.cover(grid, start, policy=policy, tool=tool)
    assert on.path == off.path and on.targets == off.targets
    assert (on.covered == off.covered).all()
    drop = {"compute_time_s"}
    assert {k: v for k, v in on.metrics.items() if k not in drop} == {k: v for k, v in off.metrics.items()
                                                                     if k not in drop}
    assert "transit_cost" not in on.metrics


# ------------------------------------------------------------------------------------------- inflated rooms
@pytest.mark.parametrize("name,policy", [("furnished", "smooth"), ("furnished", "paper"), ("plan", "smooth"),
                                         ("plan", "paper")])
def test_inflated_room_transits_follow_the_cost_field(name, policy):
    free = FURNISHED if name == "furnished" else PLAN
    grid, before, after = _plans(free, (1, 1), policy)
    costs, cols = grid.costs, grid.shape[1]
    m0, m1 = before.metrics, after.metrics
    # complete, legal, never on an inflated obstacle; the lanes kept, so every cell covered before still is
    assert m1["coverage_ratio"] == 1.0 and _moves_legal(after.path, grid.free, 4)
    assert all(np.isfinite(costs[c]) for c in after.path)
    assert (after.covered >= before.covered).all()
    cells = np.zeros(grid.shape, bool)
    cells[tuple(np.array(after.path).T)] = True
    assert (after.covered == cells).all()  # the covered mask is the final path's
    # the metrics are those of the final path
    ref = bm.coverage_metrics(grid, after.path, reachable=after.reachable, speed=m1["speed"],
                              turn_rate=m1["turn_rate"], connectivity=4)
    for key in ("moves", "turns", "overlap", "time_s", "length_m", "revisits"):
        assert m1[key] == ref[key], key
    # transit cost before: the legs of the planned path, weighed here; after: each leg at the least of its
    # planned cost and scipy's distance between its ends
    legs = _legs(before.path)
    assert m0["transit_legs"] == m1["transit_legs"] == len(legs)
    planned = [sum(_weight(costs, before.path[i], before.path[i + 1], RES) for i in range(a, b)) for a, b in legs]
    assert m1["transit_cost_before"] == pytest.approx(sum(planned), rel=1e-9)
    assert m0["transit_cost"] == m0["transit_cost_before"] == m1["transit_cost_before"]
    if legs:
        ends = np.array([[before.path[a][0] * cols + before.path[a][1], before.path[b][0] * cols + before.path[b][1]]
                         for a, b in legs])
        d = dijkstra(_csr(costs, 4, RES), indices=ends[:, 0])[np.arange(len(legs)), ends[:, 1]]
        best = np.where(d < np.array(planned) * (1 - 1e-9), d, planned)
        assert m1["transit_cost"] == pytest.approx(best.sum(), rel=1e-9)
        assert m1["transits_rerouted"] == int((d < np.array(planned) * (1 - 1e-9)).sum())
    assert m1["transit_cost"] <= m1["transit_cost_before"]
    # each rerouted leg: between the same ends, exactly as long as the field's distance, never closer to a wall
    flat = np.array([r * cols + c for r, c in before.path])
    res = follow_costs(grid, flat)
    assert [grid.cell_of(int(u)) for u in res.path] == after.path
    # the counts are the plan's metrics of the same names, and count the legs and reroutes returned
    assert res.info.metrics() == {k: m1[k] for k in ("transit_legs", "transits_rerouted", "transit_cost_before",
                                                      "transit_cost")}
    assert res.info.transit_legs == len(res.legs) and res.info.transits_rerouted == int(res.rerouted.sum())
    clear = ndimage.distance_transform_edt(free)
    new = after.path
    for (a, b), (pa, pb), moved in zip(res.legs.tolist(), res.placed.tolist(), res.rerouted, strict=True):
        assert new[pa] == before.path[a] and new[pb] == before.path[b]
        if not moved:
            assert new[pa:pb + 1] == before.path[a:b + 1]
            continue
        cost = sum(_weight(costs, new[i], new[i + 1], RES) for i in range(pa, pb))
        dist = dijkstra(_csr(costs, 4, RES), indices=flat[b])[flat[a]]
        assert cost == pytest.approx(dist, rel=1e-9)
        if pb - pa > 1:  # a leg rerouted to one move has no inner cell to be near a wall
            assert min(clear[c] for c in new[pa + 1:pb]) >= min(clear[c] for c in before.path[a + 1:b])


def test_built_room_transit_keeps_its_clearance():
    grid, before, after = _plans(BUILT, (1, 1), "paper")
    clear = ndimage.distance_transform_edt(BUILT)
    m = after.metrics
    assert m["transits_rerouted"] >= 1 and m["transit_cost"] < m["transit_cost_before"]
    flat = np.array([grid.state_index(c) for c in before.path])
    res = follow_costs(grid, flat)

    def least(path, legs):
        return min(clear[c] for a, b in legs for c in path[a + 1:b])

    assert least(after.path, res.placed.tolist()) > least(before.path, res.legs.tolist())
    assert least(before.path, res.legs.tolist()) == 1.0  # the planned transit runs along the wall


# ------------------------------------------------------------------------------------------- the robot model
@pytest.mark.parametrize("grid_conn,conn,tool", [(8, 4, 1), (8, 8, 1), (4, 4, 2)])
def test_rerouted_moves_are_the_robots(grid_conn, conn, tool):
    grid, before, after = _plans(PLAN, (1, 1), "paper", grid_conn=grid_conn, connectivity=conn, tool=tool)
    assert after.metrics["coverage_ratio"] == 1.0
    assert _moves_legal(after.path, grid.free, conn, tool)
    # the footprint's cost is the largest cell cost under it; each rerouted leg is as long as scipy's distance on
    # the footprint costs with the robot's moves
    foot = np.full(grid.shape, np.inf)
    for r in range(grid.shape[0] - tool + 1):
        for c in range(grid.shape[1] - tool + 1):
            foot[r, c] = grid.costs[r:r + tool, c:c + tool].max()
    np.testing.assert_array_equal(footprint_costs(grid, tool), foot)
    flat = np.array([grid.state_index(c) for c in before.path])
    cgrid = bm.GridMap(bm.coverage.configuration_space(grid, tool), connectivity=conn, resolution=RES)
    res = follow_costs(transits.cost_grid(cgrid, grid, tool), flat, tool)
    assert [grid.cell_of(int(u)) for u in res.path] == after.path
    assert res.rerouted.any()
    csr = _csr(foot, conn, RES)
    for (a, b), (pa, pb), moved in zip(res.legs.tolist(), res.placed.tolist(), res.rerouted, strict=True):
        if moved:
            cost = sum(_weight(foot, after.path[i], after.path[i + 1], RES) for i in range(pa, pb))
            assert cost == pytest.approx(dijkstra(csr, indices=flat[b])[flat[a]], rel=1e-9)
    assert after.metrics["transit_cost"] < after.metrics["transit_cost_before"]


@pytest.mark.parametrize("tool", [1, 2, 3])
def test_transit_legs_match_a_plain_loop(tool):
    rng = np.random.default_rng(tool)
    cols = 9
    for _ in range(20):  # random walks revisit cells: legs of every length
        r, c, path = 3, 3, []
        for _ in range(60):
            path.append((r, c))
            dr, dc = [(0, 1), (1, 0), (0, -1), (-1, 0)][rng.integers(4)]
            r, c = min(max(r + dr, 0), 6 - tool), min(max(c + dc, 0), cols - tool)
        flat = np.array([a * cols + b for a, b in path])
        assert transit_legs(flat, tool, cols).tolist() == [list(x) for x in _legs(path, tool)]


# ------------------------------------------------------------------------------------------- config and CLI
def test_cost_transits_must_be_a_bool():
    with pytest.raises(bm.ParameterError, match="cost_transits must be True or False"):
        bm.CoverageConfig(cost_transits="yes")


def test_cli_cover_inflate_prints_the_transit_cost(tmp_path):
    import imageio.v3 as iio

    png = tmp_path / "room.png"
    iio.imwrite(png, np.where(BUILT, 255, 0).astype(np.uint8))
    args = ("cover", png, "--start", "1,1", "--policy", "paper", "--resolution", str(RES), "--inflate", "0.3")
    out = run_cli(*args, "--json")
    assert out.returncode == 0, out.stderr
    res = json.loads(out.stdout)
    api = bm.cover(bm.io.read_map(png, resolution=RES).inflate(0.3), (1, 1), policy="paper")
    assert [tuple(p) for p in res["path"]] == api.path
    assert res["metrics"]["transit_cost"] == api.metrics["transit_cost"] < api.metrics["transit_cost_before"]
    text = run_cli(*args)
    assert text.returncode == 0, text.stderr
    assert f"transits     cost {api.metrics['transit_cost']:.2f}" in text.stdout


def test_rerouted_leg_keeps_its_heading_where_parents_tie():
    # a flat field: every monotone staircase from (1, 1) to (7, 9) is cheapest; the walk entering east goes on
    # east while that is a parent, then turns once, where DistanceField.path may zigzag
    grid = bm.GridMap(np.ones((9, 11), bool), connectivity=4, costs=np.full((9, 11), 3.0), resolution=RES)
    field = bm.solve(grid, [(7, 9)])
    walk = transits._straight_walk(grid, field, grid.state_index((1, 1)), 1)
    cells = grid.cell_of(walk)
    assert cells[0] == (1, 1) and cells[-1] == (7, 9) and len(cells) == 15
    assert bm.coverage.metrics.turns_moves(walk) == (1, 14)
    assert cells[8] == (1, 9)  # straight on east first
    assert field.path_length(cells) == pytest.approx(field.distance((1, 1)), rel=1e-12)
    assert bm.coverage.metrics.turns_moves(walk)[0] <= bm.coverage.metrics.turns_moves(
        grid.state_index(np.array(field.path((1, 1)))))[0]


def test_zero_cost_cells_reroute_without_looping():
    # the paper's transit down the left wall (column 1, dear) has a free lane beside it (columns 2-3, cost 0:
    # the field is flat there, and zero-cost moves tie both ways)
    costs = np.full(BUILT.shape, 4.0)
    costs[:, 1] = 20.0
    costs[:, 2:4] = 0.0
    costs[~BUILT] = np.inf
    grid = bm.GridMap(BUILT, connectivity=4, costs=costs, resolution=RES)
    before = bm.cover(grid, (1, 1), policy="paper", cost_transits=False)
    after = bm.cover(grid, (1, 1), policy="paper")
    assert after.metrics["coverage_ratio"] == 1.0 and _moves_legal(after.path, grid.free, 4)
    flat = np.array([grid.state_index(c) for c in before.path])
    res = follow_costs(grid, flat)
    assert res.rerouted.any()
    csr = _csr(costs, 4, RES)
    for (a, b), (pa, pb), moved in zip(res.legs.tolist(), res.placed.tolist(), res.rerouted, strict=True):
        seg = after.path[pa:pb + 1]
        assert len(set(seg)) == len(seg)  # no cell twice on a rerouted leg
        if moved:
            cost = sum(_weight(costs, seg[i], seg[i + 1], RES) for i in range(len(seg) - 1))
            assert cost == pytest.approx(dijkstra(csr, indices=flat[b])[flat[a]], rel=1e-9, abs=1e-12)
