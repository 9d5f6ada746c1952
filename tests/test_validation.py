"""The one validation path (biasedmin._validation.validate) and the package's public surface."""

from __future__ import annotations

import ast
import warnings
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse.csgraph as csgraph

import biasedmin as bm
from biasedmin import _validation as V

INIT = Path(bm.__file__)


def _grid() -> bm.GridMap:
    free = np.ones((3, 4), bool)
    free[1, 1:3] = False
    return bm.GridMap(free, connectivity=4)


def test_validate_returns_the_model_and_a_flat_leader_mask():
    g, dest = bm.datasets.paper_graph()
    model, leaders = V.validate(g, dest)
    assert model is g and leaders.dtype == bool and leaders.shape == (g.n_states,)
    assert np.flatnonzero(leaders).tolist() == dest
    grid = _grid()
    problem = V.validate(grid, [(0, 0), (2, 3)])
    assert isinstance(problem, V.Problem) and problem.leaders.shape == (grid.n_states,)
    assert np.flatnonzero(problem.leaders).tolist() == [grid.state_index((0, 0)), grid.state_index((2, 3))]


@pytest.mark.parametrize("model, destinations, error, fragment", [
    ("not a model", 0, bm.BiasedMinError, "expected a biasedmin Graph or GridMap"),
    (None, 0, bm.BiasedMinError, "expected a biasedmin Graph or GridMap"),
    ("chain", [], bm.DestinationError, "no destinations given"),
    ("chain", 7, bm.DestinationError, "out of range"),
    ("chain", [(0, 1)], bm.DestinationError, "cells are for grids"),
    ("grid", (1, 1), bm.DestinationError, "on an obstacle"),
    ("grid", (5, 0), bm.DestinationError, "outside the map"),
    ("grid", [(1.5, 0)], bm.DestinationError, "pair of integers"),
    ("grid", [[0, 1], [2]], bm.DestinationError, "destinations must be"),
])
def test_validate_refuses_with_one_class_per_kind(model, destinations, error, fragment):
    model = {"chain": bm.Graph.from_edges([0, 1], [1, 2]), "grid": _grid()}.get(model, model)
    with pytest.raises(error, match=fragment.replace("(", r"\(")):
        V.validate(model, destinations)


def test_every_entry_point_refuses_a_cell_the_same_way():
    """solve, simulate, iterate, Consensus and the maze app all check cells with the one check."""
    grid = _grid()
    calls = [
        lambda: bm.solve(grid, (1, 2)),
        lambda: bm.simulate(grid, (1, 2), eps=1e-3, t_end=1e-2),
        lambda: bm.iterate(grid, (1, 2)),
        lambda: bm.Consensus(grid, (1, 2)),
        lambda: bm.Consensus(grid, (0, 0)).fail((1, 2)),
        lambda: __import__("biasedmin.maze", fromlist=["solve_maze"]).solve_maze(grid, (0, 0), [(1, 2)]),
    ]
    for call in calls:
        with pytest.raises(bm.DestinationError, match=r"\(1, 2\) is on an obstacle"):
            call()


def test_consensus_cells_follow_the_one_check():
    grid = _grid()
    net = bm.Consensus(grid, (0, 0))
    with pytest.raises(bm.DestinationError, match="no cell to block given"):
        net.block([])
    with pytest.raises(bm.DestinationError, match="pair of integers"):
        net.block([(0, 1.5)])
    with pytest.raises(bm.DestinationError, match=r"\(3, 0\) is outside the map"):
        net.block((3, 0))
    net.block([(0.0, 2.0)])  # integral floats are cells, as everywhere else
    assert not net.model.free[0, 2]
    net.run_until_converged()
    blocked = net.model
    ref = csgraph.dijkstra(blocked.graph().to_scipy(), indices=int(blocked.node_ids[0, 0]))
    expected = np.full(blocked.shape, np.inf)
    expected[blocked.free] = ref
    np.testing.assert_allclose(net.field().distances, expected)


def test_warnings_live_in_errors_under_their_public_names():
    import importlib

    errors, iterate, simulate = (importlib.import_module(f"biasedmin.{m}") for m in ("errors", "iterate", "simulate"))
    assert bm.ConvergenceWarning is errors.ConvergenceWarning is iterate.ConvergenceWarning
    assert bm.StepSizeWarning is errors.StepSizeWarning is simulate.StepSizeWarning
    g = bm.Graph.from_edges([0, 1, 2], [1, 2, 3])
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        bm.iterate(g, 0, max_rounds=1)
    assert any(issubclass(w.category, bm.ConvergenceWarning) for w in caught)


def test_init_has_one_literal_all_and_a_docstring_line_per_name():
    tree = ast.parse(INIT.read_text())
    assigns = [n for n in ast.walk(tree) if isinstance(n, (ast.Assign, ast.AugAssign, ast.AnnAssign))
               and any(isinstance(t, ast.Name) and t.id == "__all__"
                       for t in (n.targets if isinstance(n, ast.Assign) else [n.target]))]
    assert len(assigns) == 1 and isinstance(assigns[0], ast.Assign), "one plain assignment of __all__"
    value = assigns[0].value
    assert isinstance(value, ast.List) and all(isinstance(e, ast.Constant) for e in value.elts)
    names = [e.value for e in value.elts]
    assert names == bm.__all__ and len(set(names)) == len(names)
    doc_lines = {line.split()[0] for line in bm.__doc__.splitlines() if "--" in line and line.strip()}
    for name in names:
        assert hasattr(bm, name), name
        assert name in doc_lines, f"{name} is not listed in the docstring of biasedmin/__init__.py"


def test_init_only_imports_and_reexports():
    tree = ast.parse(INIT.read_text())
    kinds = {type(n).__name__ for n in tree.body}
    assert kinds <= {"Expr", "ImportFrom", "Import", "Assign"}, kinds
    assigned = [t.id for n in tree.body if isinstance(n, ast.Assign) for t in n.targets]
    assert sorted(assigned) == ["__all__", "__version__"]


def test_no_role_tags_in_the_sources():
    src = INIT.parent
    tagged = [str(p.relative_to(src)) for p in src.rglob("*.py") if "engineer)" in p.read_text()]
    assert not tagged, tagged
