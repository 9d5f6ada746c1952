"""bm.Consensus: a running network re-converges to Dijkstra on the current graph after every change."""

from __future__ import annotations

import json
import warnings

import numpy as np
import pytest
from _dyn_reference import grid_reference, reference
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

import biasedmin as bm
from biasedmin.consensus import load_events, run_script
from biasedmin.options import Faults

FAST = settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])

FAULT_KEYS = ("max_gap", "max_delay", "delay", "loss", "noise", "p_active")


def consensus(model, dest, **kw):
    """``bm.Consensus`` with the fault keys of a variant grouped in one ``bm.Faults``."""
    faults = Faults(**{k: kw.pop(k) for k in FAULT_KEYS if k in kw})
    return bm.Consensus(model, dest, faults=faults, **kw)


VARIANTS = [
    {},
    {"max_gap": 3},
    {"max_delay": 2},
    {"max_delay": 2, "delay": "fixed", "max_gap": 2},
    {"loss": 0.3},
    {"noise": "small"},
    {"remedy": "poison"},
]


@st.composite
def scenario(draw):
    n = draw(st.integers(3, 14))
    directed = draw(st.booleans())
    seen, edges = set(), []
    for _ in range(draw(st.integers(n, 3 * n))):
        a, b = draw(st.integers(0, n - 1)), draw(st.integers(0, n - 1))
        key = (a, b) if directed else (min(a, b), max(a, b))
        if a != b and key not in seen:
            seen.add(key)
            edges.append([a, b, draw(st.sampled_from([1.0, 2.0, 0.5, 3.7]))])
    if not edges:
        edges = [[0, 1, 1.0]]
    dest = sorted(set(draw(st.lists(st.integers(0, n - 1), min_size=1, max_size=3))))
    changes = draw(st.lists(st.tuples(st.sampled_from(["weight", "fail", "recover", "add", "remove"]),
                                      st.integers(0, 10**6), st.sampled_from([0.25, 3.0, 12.0])),
                            min_size=1, max_size=4))
    return n, edges, dest, directed, changes


def current_reference(n, edges, dests, alive, directed):
    live = [e for e in edges if alive[e[0]] and alive[e[1]]]
    src = [i for i in dests if alive[i]]
    if not src:
        return np.full(n, np.inf)
    if not live:
        d = np.full(n, np.inf)
        d[src] = 0.0
        return d
    return reference(n, [tuple(e) for e in live], src, directed)


def check(net, d, alive, noise, w_min):
    x = net.states
    fin = np.isfinite(d) & alive
    assert np.all(np.isfinite(x[fin]))
    if noise:
        assert np.all(np.abs(x[fin] - d[fin]) <= noise * d[fin] / w_min + 1e-12)
    else:
        np.testing.assert_allclose(x[fin], d[fin], rtol=1e-9, atol=1e-12)
        f = net.field()
        np.testing.assert_array_equal(f.distances[fin], x[fin])
        assert np.all(np.isinf(f.distances[~fin & ~f.leaders]))


def settle(net, d, present, leaders):
    """run_until_converged, checked against the reference ``d`` of the current network: the cut-off mask is
    the present followers with no finite distance; the others are at rest; ``converged`` (and the warning)
    says whether a cut-off follower still holds a finite, rising state."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", bm.ConvergenceWarning)
        used = net.run_until_converged()
    cut = present & ~leaders & ~np.isfinite(d)
    np.testing.assert_array_equal(net.cut_off, cut)
    rising = cut & np.isfinite(net.states)
    assert net.at_rest
    assert net.converged == (not rising.any())
    msgs = [str(w.message) for w in caught if issubclass(w.category, bm.ConvergenceWarning)]
    assert bool(msgs) == bool(rising.any())
    assert all(f"{int(rising.sum())} follower" in m and "cut off" in m for m in msgs)
    return used


@FAST
@given(scenario(), st.sampled_from(VARIANTS), st.integers(0, 2))
def test_changes_on_graphs(case, variant, seed):
    n, edges, dest, directed, changes = case
    kw = dict(variant)
    noise = 0.0
    if kw.get("noise") == "small":
        noise = kw["noise"] = 0.02  # < every weight ever set (>= 0.5 * 0.25)
    g = bm.Graph.from_edges([e[0] for e in edges], [e[1] for e in edges], [e[2] for e in edges], n_nodes=n,
                            directed=directed)
    net = consensus(g, dest, seed=seed, **kw)
    dests, alive = set(dest), np.ones(n, bool)
    net.run_until_converged(strict=True)
    check(net, current_reference(n, edges, dests, alive, directed), alive, noise, 0.5)
    for kind, r, factor in changes:
        before = net.states
        if kind == "weight":
            e = edges[r % len(edges)]
            e[2] = e[2] * factor
            net.set_weights((e[0], e[1]), e[2])
        elif kind == "fail":
            i = r % n
            if not alive[i]:
                continue
            if {j for j in dests if alive[j]} <= {i}:  # the last destination: refused, as remove_destination
                with pytest.raises(bm.DestinationError, match="every destination"):
                    net.fail(i)
                continue
            net.fail(i)
            alive[i] = False
        elif kind == "recover":
            dead = np.flatnonzero(~alive)
            if dead.size == 0:
                continue
            i = int(dead[r % dead.size])
            net.recover(i)
            alive[i] = True
        elif kind == "add":
            i = r % n
            if not alive[i]:
                continue
            net.add_destination(i)
            dests.add(i)
        else:
            if len(dests) < 2:
                continue
            i = sorted(dests)[r % len(dests)]
            if {j for j in dests if alive[j]} <= {i}:  # the last one in force: refused
                with pytest.raises(bm.DestinationError, match="every destination"):
                    net.remove_destination(i)
                continue
            net.remove_destination(i)
            dests.discard(i)
        # a change keeps every state it does not define anew
        keep = np.ones(n, bool)
        keep[list(dests)] = False
        np.testing.assert_array_equal(net.states[keep], before[keep])
        bound = net.round_bound()
        d = current_reference(n, edges, dests, alive, directed)
        lead = np.zeros(n, bool)
        lead[list(dests)] = True
        used = settle(net, d, alive, lead & alive)
        check(net, d, alive, noise, min(e[2] for e in edges))
        limit = bound.get("band_rounds") if noise else bound["rounds"]
        if limit is not None:
            assert used <= limit


@st.composite
def grid_scenario(draw):
    rows, cols = draw(st.integers(3, 8)), draw(st.integers(3, 8))
    free = np.array(draw(st.lists(st.booleans(), min_size=rows * cols, max_size=rows * cols))).reshape(rows, cols)
    free |= np.add.outer(np.arange(rows), np.arange(cols)) % 2 == 0
    changes = draw(st.lists(st.tuples(st.sampled_from(["block", "unblock", "fail", "recover", "add", "remove"]),
                                      st.integers(0, 10**6)), min_size=1, max_size=5))
    return free, draw(st.sampled_from([4, 8])), changes


@FAST
@given(grid_scenario(), st.sampled_from(VARIANTS[:5] + VARIANTS[6:]), st.integers(0, 2))
def test_changes_on_grids(case, variant, seed):
    free, conn, changes = case
    free = free.copy()
    cells = [tuple(int(v) for v in c) for c in np.argwhere(free)]
    dests = {cells[0], cells[-1]}
    net = consensus(bm.GridMap(free, connectivity=conn), sorted(dests), seed=seed, **variant)
    alive = np.ones(free.shape, bool)
    net.run_until_converged(strict=True)
    for kind, r in changes:
        if kind in ("block", "fail", "add", "remove"):
            pool = sorted(dests) if kind == "remove" else [tuple(int(v) for v in c)
                                                           for c in np.argwhere(free & alive)]
            if not pool:
                continue
            c = pool[r % len(pool)]
            if kind in ("block", "remove") and {g for g in dests if alive[g]} <= {c}:
                with pytest.raises(bm.DestinationError):
                    getattr(net, "block" if kind == "block" else "remove_destination")([c])
                continue
            if kind == "fail" and {g for g in dests if alive[g]} <= {c}:
                with pytest.raises(bm.DestinationError, match="every destination"):
                    net.fail([c])
                continue
            if kind == "block":
                net.block([c])
                free[c] = False
                dests.discard(c)
            elif kind == "fail":
                net.fail([c])
                alive[c] = False
            elif kind == "add":
                net.add_destination([c])
                dests.add(c)
            else:
                net.remove_destination([c])
                dests.discard(c)
        else:
            pool = np.argwhere(~free) if kind == "unblock" else np.argwhere(~alive & free)
            if len(pool) == 0:
                continue
            c = tuple(int(v) for v in pool[r % len(pool)])
            if kind == "unblock":
                net.unblock([c])
                free[c] = True
            else:
                net.recover([c])
                alive[c] = True
        bound = net.round_bound()["rounds"]
        live = [c for c in dests if alive[c]]
        d = grid_reference(free & alive, live, conn) if live else np.full(free.shape, np.inf)
        lead = np.zeros(free.shape, bool)
        lead[tuple(np.array(live).T)] = True
        used = settle(net, d, free & alive, lead)
        x = net.states
        fin = np.isfinite(d)
        np.testing.assert_allclose(x[fin], d[fin], rtol=1e-9, atol=1e-12)
        assert np.all(np.isinf(x[~free]))
        if bound is not None:
            assert used <= bound


def door_maze():
    free = np.ones((9, 15), bool)
    free[:, 7] = False
    return free


def test_door_opens_and_closes_path_follows():
    free = door_maze()
    for kw in ({}, {"max_delay": 2}, {"loss": 0.3}, {"remedy": "poison"}):
        net = consensus(bm.GridMap(free, connectivity=4), [(4, 0)], **kw)
        net.run_until_converged(strict=True)
        assert np.isinf(net.field().distance((4, 14)))
        net.unblock([(4, 7)])
        net.run_until_converged(strict=True)
        f = net.field()
        path = f.path((4, 14))
        assert (4, 7) in path and f.path_length(path) == pytest.approx(14.0) == f.distance((4, 14))
        net.unblock([(0, 7)])
        net.block([(4, 7)])
        net.run_until_converged(strict=True)
        f = net.field()
        np.testing.assert_allclose(f.distances, grid_reference(net.model.free, [(4, 0)], 4), rtol=1e-9)
        assert (0, 7) in f.path((4, 14))


def test_classical_bellman_ford_does_not_recover_bmc_does():
    g = bm.Graph.from_edges([0, 1, 2, 0], [1, 2, 3, 3], [1.0, 1.0, 1.0, 10.0])
    out = {}
    for rule in ("bmc", "classical"):
        net = bm.Consensus(g, 0, rule=rule)
        net.run_until_converged(strict=True)
        np.testing.assert_array_equal(net.states, [0, 1, 2, 3])
        net.set_weights((0, 1), 20.0)
        net.run(rounds=200)
        out[rule] = net.states
    d = reference(4, [(0, 1, 20.0), (1, 2, 1.0), (2, 3, 1.0), (0, 3, 10.0)], [0], False)
    np.testing.assert_allclose(out["bmc"], d)  # [0, 12, 11, 10]
    np.testing.assert_array_equal(out["classical"], [0, 1, 2, 3])  # stuck at the old distances


def test_poison_remedy_beats_rising_value():
    # leader 0 --100-- 1 -- 2 -- ... -- 11 --0.1-- leader 12 (all small edges 0.1): remove leader 12
    m = 12
    u = list(range(m))
    w = [100.0] + [0.1] * (m - 1)
    g = bm.Graph.from_edges(u, [i + 1 for i in u], w)
    used = {}
    for remedy in (None, "poison"):
        net = bm.Consensus(g, [0, m], remedy=remedy)
        net.run_until_converged(strict=True)
        net.remove_destination(m)
        used[remedy] = net.run_until_converged(strict=True)
        d = reference(m + 1, list(zip(u, [i + 1 for i in u], w, strict=True)), [0], False)
        np.testing.assert_allclose(net.states, d, rtol=1e-9)
    assert used[None] >= 100 / (2 * 0.1) * 0.9  # rising value: ~ shortfall / (2 w_min) rounds
    assert used["poison"] <= 4 * (m + 1) + 2  # poison down, ack up, release down, refill: ~4 x depth


def test_failed_node_keeps_its_state():
    g = bm.Graph.from_edges([0, 1, 2, 0], [1, 2, 3, 3], [1.0, 1.0, 1.0, 5.0])
    net = bm.Consensus(g, 0)
    net.run_until_converged()
    net.fail(1)
    net.run_until_converged()
    assert net.states[1] == 1.0  # frozen
    assert np.isinf(net.field().distances[1])
    np.testing.assert_array_equal(net.states[[2, 3]], [6.0, 5.0])
    net.recover(1)
    net.run_until_converged()
    np.testing.assert_array_equal(net.states, [0, 1, 2, 3])
    with pytest.raises(bm.DestinationError, match="every destination"):  # the only leader: refused
        net.fail(0)
    net.fail([1, 2])  # node 3 stays connected to the leader through the heavy edge
    assert net.run_until_converged() > 0 and net.converged and net.max_error == 0.0
    np.testing.assert_array_equal(net.field().distances, [0.0, np.inf, np.inf, 5.0])


def test_continuous_mode_matches_solve_ivp_and_reconverges():
    u, v, w = [0, 1, 2, 3, 1], [1, 2, 3, 4, 4], [1.0, 0.5, 2.0, 1.0, 4.0]
    g = bm.Graph.from_edges(u, v, w)
    eps = 0.01
    net = bm.Consensus(g, 0, mode="continuous", eps=eps)
    net.run(t_end=0.05)
    A = np.full((5, 5), np.inf)
    A[u, v] = w
    A[v, u] = w

    def rhs(t, x):
        dx = (-x + np.min(x[None, :] + A, axis=1)) / eps
        dx[0] = 0.0
        return dx

    ref = solve_ivp(rhs, (0, 0.05), np.zeros(5), rtol=1e-11, atol=1e-13, method="DOP853").y[:, -1]
    np.testing.assert_allclose(net.states, ref, rtol=1e-6, atol=1e-9)
    assert net.time == pytest.approx(0.05)
    t = net.run_until_converged()
    assert t > 0
    np.testing.assert_allclose(net.states, reference(5, list(zip(u, v, w, strict=True)), [0], False), rtol=1e-9)
    net.set_weights((0, 1), 6.0)
    net.add_destination(4)
    net.run_until_converged()
    w2 = [6.0] + w[1:]
    np.testing.assert_allclose(net.states, reference(5, list(zip(u, v, w2, strict=True)), [0, 4], False),
                               rtol=1e-9)


def test_continuous_grid_door():
    free = door_maze()
    net = bm.Consensus(bm.GridMap(free), [(4, 0)], mode="continuous")
    net.run_until_converged()
    net.unblock([(4, 7)])
    assert np.isfinite(net.states[4, 7])
    net.run_until_converged()
    np.testing.assert_allclose(net.states, grid_reference(net.model.free, [(4, 0)], 8), rtol=1e-9)


def test_step_and_run_bookkeeping():
    g = bm.Graph.from_edges(range(5), range(1, 6))
    net = bm.Consensus(g, 0, eps=0.5)
    net.step().step()
    assert net.round == 2 and net.time == 1.0
    assert net.states.tolist()[:3] == [0, 1, 2] and np.isinf(net.states[3])
    net.run(rounds=3)
    net.run(t_end=4.0)
    assert net.round == 8
    with pytest.raises(bm.ParameterError):
        net.run(t_end=1.0)
    with pytest.raises(bm.ParameterError):
        net.run(rounds=1, t_end=9.0)
    with pytest.raises(bm.ParameterError):
        net.run()


def test_bad_changes():
    g = bm.Graph.from_edges([0, 1], [1, 2])
    net = bm.Consensus(g, 0)
    with pytest.raises(bm.DestinationError, match="7"):
        net.fail(7)
    with pytest.raises(bm.DestinationError):
        net.recover(1)
    with pytest.raises(bm.DestinationError):
        net.add_destination(-1)
    with pytest.raises(bm.DestinationError, match="not a destination"):
        net.remove_destination(2)
    with pytest.raises(bm.DestinationError, match="every destination"):
        net.remove_destination(0)
    with pytest.raises(bm.ParameterError, match="does not exist"):
        net.set_weights((0, 2), 1.0)
    with pytest.raises(bm.DestinationError):
        net.set_weights((0, 9), 1.0)
    with pytest.raises(bm.ParameterError):
        net.set_weights((0, 1), -1.0)
    with pytest.raises(bm.ParameterError, match="GridMap"):
        net.block([(0, 0)])
    grid = bm.Consensus(bm.GridMap(door_maze()), [(0, 0)])
    with pytest.raises(bm.DestinationError, match="outside"):
        grid.block([(9, 0)])
    with pytest.raises(bm.DestinationError, match="already an obstacle"):
        grid.block([(0, 7)])
    with pytest.raises(bm.DestinationError, match="not an obstacle"):
        grid.unblock([(0, 1)])
    with pytest.raises(bm.DestinationError, match="obstacle"):
        grid.fail([(3, 7)])
    with pytest.raises(bm.DestinationError, match="every destination"):
        grid.block([(0, 0)])
    with pytest.raises(bm.ParameterError, match="Graph"):
        grid.set_weights((0, 1), 2.0)
    with pytest.raises(bm.ParameterError):
        bm.Consensus(g, 0, mode="continuous", faults=Faults(max_delay=1))
    with pytest.raises(bm.ParameterError):
        bm.Consensus(g, 0, mode="sideways")
    with pytest.raises(bm.ParameterError):
        bm.Consensus(g, 0, remedy="poison", faults=Faults(loss=0.1))


def test_event_script(tmp_path):
    free = door_maze()
    events = [{"round": 5, "action": "unblock", "cells": [[4, 7]]},
              {"round": 60, "action": "block", "cells": [[4, 7]]},
              {"round": 61, "action": "unblock", "cells": [[0, 7]]}]
    p = tmp_path / "ev.json"
    p.write_text(json.dumps({"events": events}))
    py = tmp_path / "ev.yaml"
    py.write_text("- {round: 5, action: unblock, cells: [[4, 7]]}\n- {round: 60, action: block, cells: [[4, 7]]}\n"
                  "- {round: 61, action: unblock, cells: [[0, 7]]}\n")
    assert load_events(p) == load_events(py)
    net = bm.Consensus(bm.GridMap(free, connectivity=4), [(4, 0)])
    recs = run_script(net, p)
    assert [r["action"] for r in recs] == ["unblock", "block", "unblock"]
    # after the block the right half is cut off; the left half is at rest after one quiet round
    assert recs[0]["reconverged"] is not None and recs[1]["reconverged"] == 1
    assert net.converged
    np.testing.assert_allclose(net.states, grid_reference(net.model.free, [(4, 0)], 4), rtol=1e-9)
    bad = tmp_path / "bad.yaml"
    bad.write_text("- {round: 5, action: explode, cells: [[4, 7]]}\n")
    with pytest.raises(bm.ParameterError, match="event 0"):
        load_events(bad)
    bad.write_text("- {round: -1, action: block, cells: [[4, 7]]}\n")
    with pytest.raises(bm.ParameterError, match="round"):
        load_events(bad)
    with pytest.raises(bm.DestinationError):
        run_script(bm.Consensus(bm.GridMap(free), [(4, 0)]), [{"round": 1, "action": "block", "cells": [[40, 7]]}])


@pytest.mark.parametrize("variant", [{}, {"remedy": "poison"}, {"max_delay": 2, "loss": 0.2, "max_gap": 2}])
def test_changes_while_still_converging(variant):
    # changes land every few rounds, long before the network is at rest; it still ends exact
    rng = np.random.default_rng(7)
    for trial in range(12):
        n = int(rng.integers(6, 30))
        pairs = {(int(a), int(b)) for a, b in rng.integers(0, n, (3 * n, 2)) if a < b}
        edges = [[a, b, float(rng.choice([0.3, 1.0, 2.5]))] for a, b in sorted(pairs)]
        g = bm.Graph.from_edges([e[0] for e in edges], [e[1] for e in edges], [e[2] for e in edges], n_nodes=n)
        dests = {0, n - 1}
        net = consensus(g, sorted(dests), seed=trial, x0="zeros", **variant)
        for _ in range(6):
            net.run(rounds=int(rng.integers(1, 4)))
            e = edges[int(rng.integers(len(edges)))]
            e[2] = float(e[2] * rng.choice([0.2, 5.0, 30.0]))
            net.set_weights((e[0], e[1]), e[2])
            if rng.random() < 0.3 and len(dests) > 1:
                i = sorted(dests)[0]
                net.remove_destination(i)
                dests.discard(i)
            elif rng.random() < 0.3:
                i = int(rng.integers(n))
                net.add_destination(i)
                dests.add(i)
        net.run_until_converged(strict=True)
        d = current_reference(n, edges, dests, np.ones(n, bool), False)
        fin = np.isfinite(d)
        np.testing.assert_allclose(net.states[fin], d[fin], rtol=1e-9, atol=1e-12)


def test_poison_does_not_stop_before_a_cut_off_node_passes_its_poison_on():
    # found by hypothesis: removed destination 0 has no out-edges, so it is cut off and leaves the watched
    # set; its poison (0 -> inf) reaches node 1, which named it as parent, only one round later
    g = bm.Graph.from_edges([1, 1], [0, 2], [1.0, 2.0], n_nodes=3, directed=True)
    net = bm.Consensus(g, [0, 2], remedy="poison")
    net.run_until_converged(strict=True)
    net.remove_destination(0)
    net.run_until_converged(strict=True)
    np.testing.assert_array_equal(net.states, [np.inf, 2.0, 0.0])


def test_consensus_steps_through_engine_operations_only():
    # consensus.py and field.py import no engine internals: every step is an operation of the engine
    import ast
    import pathlib

    import biasedmin

    root = pathlib.Path(biasedmin.__file__).parent
    for name in ("consensus.py", "field.py"):
        tree = ast.parse((root / name).read_text())
        used = {n.module or "" for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
        assert not [m for m in used if m.startswith("engines.") or "numba" in m], (name, used)
    calls = []
    from biasedmin.engines.numba.engine import NumbaEngine

    class Recording(NumbaEngine):
        def rounds(self, *args, **kw):
            calls.append("rounds")
            return super().rounds(*args, **kw)

        def advance(self, *args, **kw):
            calls.append("advance")
            return super().advance(*args, **kw)

    g = bm.Graph.from_edges(range(5), range(1, 6))
    net = bm.Consensus(g, 0, backend=Recording(), faults=Faults(max_delay=1), seed=2)
    assert net.run_until_converged() > 0 and net.states.tolist() == [0, 1, 2, 3, 4, 5] and "rounds" in calls
    net = bm.Consensus(g, 0, backend=Recording(), mode="continuous")
    net.run(t_end=3.0)
    assert calls[-1] == "advance" and isinstance(net.engine, Recording)
    assert net.max_delay == 0 and net.faults == Faults()


def test_no_rest_while_a_cut_off_follower_still_attains_a_checked_state():
    # found by test_changes_on_graphs: after node 0 fails, follower 2 is cut off with a stale 3 that follower 1
    # (true distance 5) still attains as 3 + 1; with an activation gap node 2 had not yet updated to inf, so
    # the checked states were a fixed point of the current ones and the run stopped at 4
    edges = [[0, 7, 1.0], [0, 1, 1.0], [1, 3, 1.0], [0, 2, 1.0], [2, 4, 1.0], [3, 1, 2.0], [0, 8, 1.0],
             [3, 5, 1.0], [0, 3, 1.0], [0, 4, 1.0], [5, 8, 1.0], [2, 0, 1.0], [0, 6, 1.0], [4, 0, 1.0], [5, 0, 1.0],
             [1, 0, 1.0], [1, 4, 1.0], [3, 0, 1.0], [1, 2, 1.0], [0, 5, 1.0]]
    src, dst, w = zip(*edges, strict=True)
    g = bm.Graph.from_edges(src, dst, w, n_nodes=10, directed=True)
    net = consensus(g, [8], seed=0, max_gap=3)
    net.run_until_converged(strict=True)
    edges[7][2] = 3.0
    net.set_weights((3, 5), 3.0)
    net.run_until_converged(strict=True)
    net.fail(0)
    net.run_until_converged()
    alive = np.ones(10, bool)
    alive[0] = False
    d = current_reference(10, edges, {8}, alive, True)
    fin = np.isfinite(d) & alive
    assert d[1] == 5.0
    np.testing.assert_allclose(net.states[fin], d[fin], rtol=1e-12)


def test_rising_cut_off_cycle_stops_once_it_cannot_reach_below_the_checked_states():
    # a cut-off cycle beside a path to the leader: its states rise without bound; the run stops once their
    # least value plus the link weight is above every checked state they feed, with the exact distances
    free = np.ones((3, 6), bool)
    net = consensus(bm.GridMap(free, connectivity=4), [(1, 0)], seed=1, max_gap=2)
    net.run_until_converged(strict=True)
    net.block([(0, 3), (1, 3), (2, 3)])
    with pytest.warns(bm.ConvergenceWarning, match="cut off"):
        net.run_until_converged()
    np.testing.assert_array_equal(net.cut_off[:, 4:], True)
    d = bm.solve(bm.GridMap(free & ~np.isin(np.arange(18).reshape(3, 6) % 6, [3]), connectivity=4),
                 [(1, 0)]).distances
    left = np.isfinite(d)
    np.testing.assert_allclose(net.states[left], d[left])
    assert np.isfinite(net.states[:, 4:]).all()  # the cut-off part still holds finite, rising states
