"""MovingAI .map/.scen readers; BMC distances and paths against the benchmark's optimal lengths."""

from __future__ import annotations

import numpy as np
import pytest
from _gridcheck import octile_length, path_problems
from scipy import ndimage

import biasedmin as bm
from biasedmin.maze import solve_problems

MAPS = ["arena", "arena2", "Berlin_0_256", "maze512-1-0", "maze512-4-0", "maze512-32-0", "random512-10-0",
        "random512-40-0"]


def _write(tmp_path, text, name="m.map", mode="w"):
    f = tmp_path / name
    if mode == "wb":
        f.write_bytes(text)
    else:
        f.write_text(text)
    return f


def _mask_from_text(path):
    """Independent parse: rows after the 'map' line; '.', 'G', 'S' free."""
    lines = path.read_text().replace("\r", "").split("\n")
    k = lines.index("map")
    h = int(lines[1].split()[1])
    rows = lines[k + 1:k + 1 + h]
    return np.array([[ch in ".GS" for ch in r] for r in rows])


def check_problems(grid, problems, free):
    results = solve_problems(grid, problems)
    worst = 0.0
    for p, (dist, path) in zip(problems, results, strict=True):
        assert abs(dist - p.optimal) <= p.tolerance, (p, dist)
        worst = max(worst, abs(dist - p.optimal))
        assert tuple(path[0]) == p.start and tuple(path[-1]) == p.goal
        assert path_problems(free, path) == [], p
        assert abs(octile_length(path) - dist) <= 1e-9 * max(1.0, dist)
    return worst


def test_read_arena_matches_independent_parse(shared_data):
    f = shared_data / "movingai" / "arena.map"
    g = bm.io.read_movingai(f)
    assert (g.connectivity, g.corner_cutting) == (8, False)
    np.testing.assert_array_equal(g.free, _mask_from_text(f))
    assert bm.GridMap.from_movingai(f).n_free == g.n_free == bm.io.read_map(f).n_free


@pytest.mark.parametrize("name", MAPS)
def test_every_map_reads(shared_data, name):
    f = shared_data / "movingai" / f"{name}.map"
    g = bm.io.read_movingai(f)
    np.testing.assert_array_equal(g.free, _mask_from_text(f))
    probs = bm.io.read_scen(f.with_name(f.name + ".scen"))
    w, h = probs[0].map_size
    assert g.shape == (h, w)
    assert all(g.free[p.start] and g.free[p.goal] for p in probs)


def test_crlf_map(shared_data, tmp_path):
    assert b"\r\n" in (shared_data / "movingai" / "Berlin_0_256.map").read_bytes()[:200]
    f = _write(tmp_path, "type octile\r\nheight 2\r\nwidth 3\r\nmap\r\n.@.\r\nGTS\r\n")
    g = bm.io.read_movingai(f)
    assert g.free.tolist() == [[True, False, True], [True, False, True]]


def test_arena_every_problem(shared_data):
    d = shared_data / "movingai"
    grid = bm.io.read_movingai(d / "arena.map")
    probs = bm.io.read_scen(d / "arena.map.scen")
    assert len(probs) == 160
    assert probs[0].start == (11, 1) and probs[0].goal == (12, 1) and probs[0].optimal == 1.0
    check_problems(grid, probs, _mask_from_text(d / "arena.map"))


@pytest.mark.slow
def test_berlin_every_problem(shared_data):
    """Full street map (CRLF, 8-decimal generation): 930 problems."""
    d = shared_data / "movingai"
    grid = bm.io.read_movingai(d / "Berlin_0_256.map")
    probs = bm.io.read_scen(d / "Berlin_0_256.map.scen")
    assert len(probs) == 930 and all(p.decimals == 8 for p in probs)
    assert check_problems(grid, probs, _mask_from_text(d / "Berlin_0_256.map")) <= 1e-6


@pytest.mark.slow
def _tree_parents(free, x):
    """Each free cell's tight 8-neighbour (x_j + w_ij == x_i, no corner cut) from distances ``x`` alone; -1 at
    the root. On a tree every other cell has exactly one (its children sit at x_i + w), which is asserted."""
    rows, cols = free.shape
    flat = np.flatnonzero(free)
    r, c = np.divmod(flat, cols)
    parent = np.full(free.size, -1)
    n_tight = np.zeros(len(flat), dtype=int)
    for dr in (-1, 0, 1):
        for dc in (-1, 0, 1):
            if dr == dc == 0:
                continue
            rr, cc = r + dr, c + dc
            ok = (rr >= 0) & (rr < rows) & (cc >= 0) & (cc < cols)
            ok[ok] &= free[rr[ok], cc[ok]]
            if dr and dc:  # MovingAI: a diagonal move needs both side cells free
                ok[ok] &= free[r[ok] + dr, c[ok]] & free[r[ok], c[ok] + dc]
            j = np.where(ok, rr * cols + cc, 0)
            tight = ok & (np.abs(x.ravel()[j] + np.hypot(dr, dc) - x.ravel()[flat]) <= 1e-9)
            parent[flat[tight]] = j[tight]
            n_tight += tight
    root = x.ravel()[flat] == 0
    assert (n_tight[~root] == 1).all() and (n_tight[root] == 0).all()
    return parent


def _tree_lca(parent, x, a, b):
    """The lowest common ancestors of the pairs (a, b) on the tree ``parent`` rooted where x == 0 (binary
    lifting, vectorised over the pairs)."""
    order = np.argsort(x, kind="stable")
    order = order[np.isfinite(x[order])]
    depth = np.zeros(len(x), dtype=int)
    for i in order:  # parents come first (smaller x)
        if parent[i] >= 0:
            depth[i] = depth[parent[i]] + 1
    up = [np.where(parent >= 0, parent, np.arange(len(x)))]
    while (1 << len(up)) <= depth.max():
        up.append(up[-1][up[-1]])
    a, b = a.copy(), b.copy()
    swap = depth[a] < depth[b]
    a[swap], b[swap] = b[swap], a[swap]
    for k in range(len(up) - 1, -1, -1):  # lift a to b's depth
        lift = (depth[a] - depth[b]) >= (1 << k)
        a[lift] = up[k][a[lift]]
    for k in range(len(up) - 1, -1, -1):
        diff = up[k][a] != up[k][b]
        a[diff], b[diff] = up[k][a[diff]], up[k][b[diff]]
    lca = np.where(a == b, a, up[0][a])
    return lca


def test_maze512_1_0_every_problem(shared_data):
    """One full 512x512 map: all 12,120 problems of maze512-1-0 (unique paths up to 4847 long).

    maze512-1-0 is a tree, so one BMC field from a single root answers every problem: the tight neighbours of
    the field are the tree, and d(s, g) = x_s + x_g - 2 x_lca. Every problem's length is checked that way
    against MovingAI's optimal length; every 12th problem (and the longest) is also solved on its own, path
    and all, by ``solve_problems`` (the full per-problem run: benchmarks/validate_movingai.py).
    """
    d = shared_data / "movingai"
    grid = bm.io.read_movingai(d / "maze512-1-0.map")
    probs = bm.io.read_scen(d / "maze512-1-0.map.scen")
    assert len(probs) == 12120
    free = _mask_from_text(d / "maze512-1-0.map")
    x = bm.solve(grid, probs[0].goal).distances.reshape(free.shape)
    parent = _tree_parents(free, x)
    cols = free.shape[1]
    s = np.array([p.start[0] * cols + p.start[1] for p in probs])
    g = np.array([p.goal[0] * cols + p.goal[1] for p in probs])
    xf = x.ravel()
    lca = _tree_lca(parent, xf, s, g)
    dist = xf[s] + xf[g] - 2 * xf[lca]
    opt = np.array([p.optimal for p in probs])
    tol = np.array([p.tolerance for p in probs])
    bad = np.flatnonzero(np.abs(dist - opt) > tol)
    assert len(bad) == 0, [(probs[i], dist[i]) for i in bad[:3]]
    pick = sorted(set(range(0, len(probs), 12)) | {len(probs) - 1})
    assert check_problems(grid, [probs[i] for i in pick], free) <= 1e-9


@pytest.mark.parametrize("name", ["maze512-1-0", "maze512-4-0", "maze512-32-0", "random512-10-0",
                                  "random512-40-0", "arena2"])
def test_sampled_problems(shared_data, name):
    """A few dozen problems per big map, always including the longest (the full set: benchmarks/validate_movingai)."""
    d = shared_data / "movingai"
    grid = bm.io.read_movingai(d / f"{name}.map")
    probs = bm.io.read_scen(d / f"{name}.map.scen")
    rng = np.random.default_rng(7)
    pick = sorted(set(rng.choice(len(probs), 24, replace=False).tolist()) | {len(probs) - 1, 0})
    check_problems(grid, [probs[i] for i in pick], _mask_from_text(d / f"{name}.map"))


def test_start_equals_goal_problem(shared_data):
    d = shared_data / "movingai"
    probs = [p for p in bm.io.read_scen(d / "maze512-1-0.map.scen") if p.start == p.goal]
    assert len(probs) == 1
    field = bm.solve(bm.io.read_movingai(d / "maze512-1-0.map"), probs[0].goal)
    assert field.distance(probs[0].start) == 0.0 and field.path(probs[0].start) == [probs[0].start]


def test_maze512_1_0_is_a_tree_with_corner_rule(shared_data):
    """maze512-1-0 has unique paths; with corner cutting most answers change (the rule matters)."""
    d = shared_data / "movingai"
    probs = bm.io.read_scen(d / "maze512-1-0.map.scen")
    p = probs[-1]
    free = _mask_from_text(d / "maze512-1-0.map")
    cut = bm.GridMap(free, connectivity=8, corner_cutting=True)
    assert bm.solve(cut, p.goal).distance(p.start) < p.optimal - 1


def test_unreachable_pair_on_berlin(shared_data):
    d = shared_data / "movingai"
    grid = bm.io.read_movingai(d / "Berlin_0_256.map")
    lab, n = ndimage.label(grid.free)  # 4-connected components == components under the no-corner-cut rule
    assert n > 1
    sizes = np.bincount(lab.ravel())[1:]
    a = tuple(np.argwhere(lab == 1 + int(np.argmax(sizes)))[0])
    b = tuple(np.argwhere(lab == 1 + int(np.argmin(sizes)))[0])
    field = bm.solve(grid, b)
    assert field.distance(a) == np.inf
    with pytest.raises(bm.UnreachableError):
        field.path(a)
    assert np.isinf(field.distances[lab != lab[b]]).all()


# ----------------------------------------------------------------------------- scen formats
def test_scen_generations(tmp_path):
    v1 = _write(tmp_path, "version 1\n0\tmaze512-1-0.map\t512\t512\t477\t130\t476\t131\t1.41421356\n", "a.scen")
    old = _write(tmp_path, "version 1.0\n61 maps/bgmaps/AR0011SR.map 512 512 210 395 87 201 244.95\n\n", "b.scen")
    p, q = bm.io.read_scen(v1)[0], bm.io.read_scen(old)[0]
    assert (p.start, p.goal, p.bucket, p.map_name, p.decimals) == ((130, 477), (131, 476), 0, "maze512-1-0.map", 8)
    assert (q.start, q.goal, q.optimal, q.map_size, q.decimals) == ((395, 210), (201, 87), 244.95, (512, 512), 2)
    assert p.tolerance == pytest.approx(1.41421356e-6) and q.tolerance == 5e-3


@pytest.mark.parametrize("text, match", [
    ("version 2\n0 m 4 4 0 0 1 1 1.4\n", "version"),
    ("version 1\n0 m 4 4 0 0 1 1\n", "9 fields"),
    ("version 1\n0 m 4 4 0 0 x 1 1.4\n", "non-numeric"),
    ("version 1\n0 m 4 4 0 9 1 1 1.4\n", "outside"),
    ("version 1\n0 m 4 4 0 0 1 1 -2\n", ">= 0"),
    ("version 1\n", "no problems"),
])
def test_bad_scen(tmp_path, text, match):
    with pytest.raises(bm.MapFormatError, match=match) as err:
        bm.io.read_scen(_write(tmp_path, text, "x.scen"))
    assert "x.scen" in str(err.value)


# ----------------------------------------------------------------------------- bad maps
HDR = "type octile\nheight 2\nwidth 3\nmap\n"


@pytest.mark.parametrize("text, match, line", [
    ("", "empty", None),
    ("type octile\nheight 2\n", "truncated", 3),
    ("type hex\nheight 2\nwidth 3\nmap\n...\n...\n", "unsupported map type", 1),
    ("kind octile\nheight 2\nwidth 3\nmap\n...\n...\n", "expected 'type octile'", 1),
    ("type octile\nheight two\nwidth 3\nmap\n...\n...\n", "integer", 2),
    ("type octile\nheight 2\nheight 3\nmap\n...\n...\n", "malformed header", 3),
    ("type octile\nheight 2\nwidth 3\nmaps\n...\n...\n", "expected 'map'", 4),
    (HDR + "...\n..\n", "row 1 has 2", 6),
    (HDR + "...\n", "wrong row count", 6),
    (HDR + "...\n...\n...\n", "wrong row count", 7),
    (HDR + "...\n.x.\n", "unknown map character 'x' at column 1", 6),
    ("type octile\nheight 0\nwidth 3\nmap\n", "positive", 2),
    ("type octile\nheight 200000\nwidth 200000\nmap\n...\n", "exceeds the limit", 2),
])
def test_bad_maps(tmp_path, text, match, line):
    f = _write(tmp_path, text)
    with pytest.raises(bm.MapFormatError, match=match) as err:
        bm.io.read_movingai(f)
    assert err.value.path == f and err.value.line == line
    assert str(f) in str(err.value)


def test_binary_garbage(tmp_path):
    f = _write(tmp_path, bytes(range(256)) * 8, mode="wb")
    with pytest.raises(bm.MapFormatError, match="binary"):
        bm.io.read_movingai(f)
    with pytest.raises(bm.MapFormatError):
        bm.io.read_scen(f)
    with pytest.raises(bm.MapFormatError, match="not found"):
        bm.io.read_movingai(tmp_path / "missing.map")
    with pytest.raises(bm.MapFormatError, match="unknown map format"):
        bm.io.read_map(tmp_path / "x.xyz")
