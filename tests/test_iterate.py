import numpy as np
import pytest
from helpers import random_pairs, reference_distances

import biasedmin as bm


def _chain(L):
    return bm.Graph.from_edges(range(L - 1), range(1, L))


def test_synchronous_from_zeros_finite_rounds_on_chain():
    # from x(0) = 0 with unit weights the discrete BMC is exact after D rounds (+1 to see no change)
    for L in (2, 5, 40):
        res = bm.iterate(_chain(L), 0, x0="zeros")
        assert res.converged and res.rounds == L
        np.testing.assert_array_equal(res.final, np.arange(L))


def test_asynchronous_and_event_schedules_agree_with_dijkstra():
    rng = np.random.default_rng(2)
    n = 300
    pairs = random_pairs(rng, n, 900)
    w = rng.uniform(0.1, 5, len(pairs))
    g = bm.Graph.from_edges(pairs[:, 0], pairs[:, 1], w, n_nodes=n)
    ref = reference_distances(n, pairs[:, 0], pairs[:, 1], w, [0, 1], False)
    fin = np.isfinite(ref)
    for sched, kw in [("synchronous", {}), ("asynchronous", {}), ("asynchronous", {"order": "sweep"}),
                      ("event", {})]:
        for x0 in ("zeros", "random", "high"):
            res = bm.iterate(g, [0, 1], schedule=sched, x0=x0, x0_scale=100.0, seed=4, **kw)
            assert res.converged
            np.testing.assert_allclose(res.final[fin], ref[fin], rtol=1e-12)
            assert np.isinf(res.final[~fin]).all()


@pytest.mark.filterwarnings("ignore::biasedmin.ConvergenceWarning")
def test_asynchronous_seeded_order_is_reproducible():
    g = _chain(50)
    a = bm.iterate(g, 0, schedule="asynchronous", seed=5, max_rounds=3).final
    b = bm.iterate(g, 0, schedule="asynchronous", seed=5, max_rounds=3).final
    c = bm.iterate(g, 0, schedule="asynchronous", seed=6, max_rounds=3).final
    assert a.tobytes() == b.tobytes() and a.tobytes() != c.tobytes()


def test_not_converged_is_reported():
    g = _chain(30)
    with pytest.warns(bm.ConvergenceWarning, match="did not converge within max_rounds=5: residual"):
        res = bm.iterate(g, 0, max_rounds=5)
    assert not res.converged and res.rounds == 5 and res.residual > 0
    with pytest.raises(bm.ConvergenceError, match="max_rounds=5"):
        bm.iterate(g, 0, max_rounds=5, strict=True)
    with pytest.raises(bm.ConvergenceError, match="did not converge"):
        bm.solve(g, 0, method="synchronous", max_rounds=3)


def test_rising_value_problem_is_slow_from_zeros():
    # source --10-- a --d-- b: from x(0) = 0 the node b can only rise by about d per round
    for d, lo in [(1.0, 9), (0.1, 90)]:
        g = bm.Graph.from_edges([0, 1], [1, 2], [10.0, d])
        res = bm.iterate(g, 0, x0="zeros")
        assert res.converged and res.rounds >= lo
        assert bm.iterate(g, 0, x0="high", x0_scale=1e3).rounds <= 4


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(schedule="chaotic"), "unknown schedule"),
        (dict(max_rounds=0), "max_rounds must be a positive integer"),
        (dict(max_rounds=2.5), "max_rounds must be a positive integer"),
        (dict(tol=-1.0), "tol must be"),
        (dict(order="zigzag"), "order must be"),
        (dict(x0_scale=0.0), "x0_scale must be"),
    ],
)
def test_iterate_bad_parameters(kwargs, match):
    with pytest.raises(bm.ParameterError, match=match):
        bm.iterate(_chain(4), 0, **kwargs)


def test_iterate_and_solve_share_the_rounds_and_the_default_start():
    # one code path (iterate.run_rounds) from one default start (X0 = None: +inf): the same states, bit for bit
    from biasedmin.iterate import X0

    assert X0 is None
    rng = np.random.default_rng(8)
    n = 120
    pairs = random_pairs(rng, n, 400)
    g = bm.Graph.from_edges(pairs[:, 0], pairs[:, 1], rng.uniform(0.1, 5, len(pairs)), n_nodes=n)
    for schedule in ("synchronous", "asynchronous"):
        res = bm.iterate(g, [0, 5], schedule=schedule, seed=3)
        field = bm.solve(g, [0, 5], method=schedule, seed=3)
        assert res.final.tobytes() == field.distances.tobytes() and res.rounds == field.rounds
    # from +inf, synchronous rounds are exact after D + 1 rounds on a chain (D = 7 hops)
    assert bm.iterate(_chain(8), 0).rounds == 8 == bm.solve(_chain(8), 0, method="synchronous").rounds


def test_fault_keywords_moved_into_faults():
    from biasedmin.options import Faults

    for name, value in (("max_gap", 2), ("max_delay", 1), ("loss", 0.1), ("noise", 0.1), ("delay", "fixed"),
                        ("p_active", 0.2)):
        with pytest.raises(bm.ParameterError, match=rf"{name}= moved: pass faults=bm.Faults\({name}="):
            bm.iterate(_chain(4), 0, **{name: value})
    with pytest.raises(bm.ParameterError, match="faults must be a bm.Faults"):
        bm.iterate(_chain(4), 0, faults={"max_delay": 1})
    # exact links given explicitly are the plain rounds
    a = bm.iterate(_chain(6), 0, faults=Faults())
    b = bm.iterate(_chain(6), 0)
    assert a.rounds == b.rounds and a.final.tobytes() == b.final.tobytes() and "round_bound" not in a.info
