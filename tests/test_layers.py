"""The import structure of src/biasedmin: no module imports upward in the layer order, and no import cycles.

The layers are those of DESIGN.md section 2 (arrows point to what a layer may import)::

    cli/demo/package  ->  viz  ->  apps (maze, coverage, datasets)  ->  api (solve, simulate, iterate, field,
    consensus, _validation)  ->  engines  ->  io, protocol  ->  model (graph, grid)  ->  base (errors, utilities)

Imports are read with ``ast`` from every file, function-level imports included (a lazy import is still a
dependency). A module may import its own layer or any layer below it; an import within one layer must not
close a cycle. Importing the package ``biasedmin`` itself (``import biasedmin as bm``) counts as importing the
top layer.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src"
PKG = SRC / "biasedmin"

# Layer of each module, lowest first; a module belongs to the longest prefix listed (``biasedmin.engines``
# covers every engine module, ``biasedmin.io`` every reader). A new module must be given a layer here.
LAYERS: list[tuple[str, ...]] = [
    # base: errors and utilities every layer may use
    ("errors", "_compile", "_memory", "_interrupt", "_sigint", "_progress", "_output"),
    # model (costmap: Nav2's cell rules as arrays, which GridMap.from_costmap and GridMap.inflate apply)
    ("graph", "grid", "costmap"),
    # formats and the paper's equations, both over the model only
    ("io", "protocol"),
    # engines (interchangeable implementations of the operations)
    ("engines",),
    # api: the entry points and their one validation path
    ("_validation", "options", "solve", "solve_many", "simulate", "iterate", "field", "consensus"),
    # apps and built-in data (over the api and the model)
    ("maze", "coverage", "datasets", "_mazes", "_floorplans", "csgraph", "mcp", "nx_backend", "_trees"),
    # figures and videos: never imported by the layers above
    ("viz",),
    # the command line, the paper's demo, and the package's public facade
    ("cli", "demo", "__main__", "_warmup", "serve", ""),
]

# Upward edges being removed in parallel (the lead empties this list at merge). Each is (importer, imported).
ALLOWED_UPWARD: dict[tuple[str, str], str] = {}  # empty since the layout push: keep it so


def _name(path: Path) -> str:
    parts = list(path.relative_to(PKG).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)  # "" is the package itself


def _modules() -> dict[str, Path]:
    return {_name(p): p for p in PKG.rglob("*.py")}


def _imports(name: str, path: Path, modules: dict[str, Path]) -> set[str]:
    """Modules of biasedmin that ``name`` imports anywhere in its file (names relative to the package)."""
    package = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
    package = [p for p in package if p]
    out: set[str] = set()

    def add(dotted: str) -> None:
        rel = dotted[len("biasedmin"):].lstrip(".")
        while rel and rel not in modules:  # biasedmin.engines.get_engine -> biasedmin.engines
            rel = rel.rpartition(".")[0]
        out.add(rel)

    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name == "biasedmin" or alias.name.startswith("biasedmin."):
                    add(alias.name)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - (node.level - 1)] if node.level > 1 else package
                target = ".".join(["biasedmin", *base, *([node.module] if node.module else [])])
            elif node.module and (node.module == "biasedmin" or node.module.startswith("biasedmin.")):
                target = node.module
            else:
                continue
            for alias in node.names:
                add(f"{target}.{alias.name}")  # ``from . import io`` imports the module biasedmin.io
    out.discard(name)
    return out


def _layer(name: str) -> int:
    best, rank = -1, None
    for k, members in enumerate(LAYERS):
        for prefix in members:
            if (name == prefix or name.startswith(prefix + ".")) and len(prefix) > best:
                best, rank = len(prefix), k
    if rank is None:
        raise AssertionError(f"module biasedmin.{name} has no layer: add it to LAYERS in tests/test_layers.py")
    return rank


def _graph() -> dict[str, set[str]]:
    modules = _modules()
    return {name: _imports(name, path, modules) for name, path in modules.items()}


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan's algorithm)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def _show(name: str) -> str:
    return "biasedmin" + (f".{name}" if name else "")


def test_every_module_has_a_layer():
    for name in _modules():
        _layer(name)


def test_no_module_imports_upward():
    bad = [f"{_show(a)} (layer {_layer(a)}) imports {_show(b)} (layer {_layer(b)})"
           for a, targets in sorted(_graph().items()) for b in sorted(targets)
           if _layer(b) > _layer(a) and (a, b) not in ALLOWED_UPWARD]
    assert not bad, "upward imports:\n" + "\n".join(bad)


def test_allow_list_is_not_stale():
    graph = _graph()
    stale = [f"{_show(a)} -> {_show(b)}" for a, b in ALLOWED_UPWARD if b not in graph.get(a, set())]
    assert not stale, "allowed upward imports that no longer exist (remove them):\n" + "\n".join(stale)


def test_no_import_cycles():
    graph = {a: {b for b in targets if (a, b) not in ALLOWED_UPWARD} for a, targets in _graph().items()}
    cycles = _cycles(graph)
    assert not cycles, "import cycles:\n" + "\n".join(" <-> ".join(map(_show, c)) for c in cycles)


@pytest.mark.parametrize("source, expected", [
    ("from . import io, protocol\nfrom .errors import GraphError\n", {"io", "protocol", "errors"}),
    ("def f():\n    from .grid import GridMap\n    import biasedmin as bm\n", {"grid", ""}),
    ("from .engines import get_engine\nfrom .engines.numba import _common as K\n",
     {"engines", "engines.numba._common"}),
])
def test_imports_are_read_from_the_whole_file(tmp_path, source, expected):
    """The parser sees module- and function-level imports and resolves names to modules (checked on samples)."""
    path = tmp_path / "sample.py"
    path.write_text(source)
    modules = {m: Path() for m in ("", "io", "protocol", "errors", "grid", "engines", "engines.numba",
                                   "engines.numba._common", "sample")}
    assert _imports("sample", path, modules) == expected


def test_cycle_finder_finds_a_cycle():
    assert _cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]
    assert _cycles({"a": {"b"}, "b": set()}) == []
