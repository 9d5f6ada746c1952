"""Write the API reference pages (docs/api/*.rst) from the package's own ``__all__`` lists.

Run by conf.py before every build, so the reference can never miss a public name: each name in
``biasedmin.__all__`` and in the public subpackages (io, datasets, protocol, viz) gets an autosummary
entry and a generated page. The pages are build products (git-ignored), not sources to edit.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import types
from pathlib import Path

SUBPACKAGES = {
    "io": "Readers and writers for every map, graph and path format.",
    "datasets": "Built-in graphs and maps: the paper's examples, generated mazes and floor plans.",
    "protocol": "The paper's equations (right-hand side, residual, parents), shared by every engine and test.",
    "viz": "Figures and videos (matplotlib, imageio); never imported by the core.",
}
VIZ_MODULES = ("maps", "graphs", "dynamics", "coverage", "paper")


def public_names(module: types.ModuleType) -> list[str]:
    """``module.__all__``, or the public functions and classes defined in the module itself."""
    if hasattr(module, "__all__"):
        return list(module.__all__)
    return [n for n, v in vars(module).items() if not n.startswith("_")
            and (inspect.isfunction(v) or inspect.isclass(v)) and v.__module__ == module.__name__]


def _kind(obj: object) -> str:
    if isinstance(obj, types.ModuleType):
        return "module"
    if inspect.isclass(obj) and issubclass(obj, Warning):
        return "warning"
    if inspect.isclass(obj) and issubclass(obj, BaseException):
        return "error"
    if inspect.isclass(obj):
        return "class"
    if callable(obj):
        return "function"
    return "data"


def _attr_doc(module: types.ModuleType, name: str) -> str:
    """The ``#:`` comment of a constant, looked up in the module and the modules beside it (re-exports)."""
    try:
        from sphinx.pycode import ModuleAnalyzer
    except ImportError:  # tests/test_docs.py writes the pages without the docs extra: no comments then
        return ""

    pkg = module.__name__ if hasattr(module, "__path__") else module.__name__.rpartition(".")[0]
    where = getattr(module, "__path__", None) or [str(Path(module.__file__).parent)]
    siblings = [f"{pkg}.{m.name}" for m in pkgutil.iter_modules(where) if not m.name.startswith("__")]
    for modname in [module.__name__] + siblings:  # (never __main__: analysing imports it, and it runs the CLI)
        try:
            docs = ModuleAnalyzer.for_module(modname).find_attr_docs()
        except Exception:  # not analysable (compiled, missing): try the next one
            continue
        if ("", name) in docs:
            return " ".join(line.strip() for line in docs[("", name)]).strip()
    return ""


def _data(names: list[str], module: types.ModuleType) -> list[str]:
    # constants as py:data entries with their own comment (autodata would show e.g. numpy.ndarray's docstring)
    out = []
    for n in names:
        value = repr(getattr(module, n)).replace("\n", " ")
        value = value if len(value) <= 60 else type(getattr(module, n)).__name__
        out += [f".. py:data:: {n}", f"   :value: {value}", "", f"   {_attr_doc(module, n)}", ""]
    return out


def _table(names: list[str], prefix: str, template: str | None = None) -> list[str]:
    lines = [".. autosummary::", "   :toctree: generated", "   :nosignatures:"]
    if template:
        lines.append(f"   :template: {template}")
    return lines + [""] + [f"   {prefix}{n}" for n in names] + [""]


def _section(title: str, char: str = "-") -> list[str]:
    return [title, char * len(title), ""]


def _top_page(bm: types.ModuleType) -> list[str]:
    groups: dict[str, list[str]] = {}
    for name in bm.__all__:
        groups.setdefault(_kind(getattr(bm, name)), []).append(name)
    out = [".. _api:", "", "API reference", "=============", "", ".. currentmodule:: biasedmin", "",
           "Every name of ``biasedmin.__all__`` (``import biasedmin as bm``), then the public subpackages.", ""]
    titles = [("function", "Functions"), ("class", "Models, results and stateful runs"),
              ("error", "Errors"), ("warning", "Warnings"), ("data", "Constants")]
    for kind, title in titles:
        if groups.get(kind):
            tmpl = "class.rst" if kind in ("class", "error", "warning") else None
            out += _section(title) + _table(groups[kind], "", tmpl)
    out += _section("Subpackages")
    out += [".. toctree::", "   :maxdepth: 1", ""] + [f"   {s}" for s in SUBPACKAGES] + [""]
    for s, text in SUBPACKAGES.items():
        out += [f"- :doc:`bm.{s} <{s}>`: {text}"]
    return out + [""]


def _sub_page(name: str, text: str) -> list[str]:
    full = f"biasedmin.{name}"
    mod = importlib.import_module(full)
    out = [f"``bm.{name}``", "=" * (len(name) + 7), "", f".. automodule:: {full}", "   :no-members:", "",
           text, ""]
    modules = [(f"{full}.{m}", importlib.import_module(f"{full}.{m}")) for m in VIZ_MODULES] if name == "viz" \
        else [(full, mod)]
    for mname, m in modules:
        if name == "viz":
            out += _section(f"``{mname}``")
        out += [f".. currentmodule:: {mname}", ""]
        by_kind: dict[str, list[str]] = {}
        for n in public_names(m):
            by_kind.setdefault(_kind(getattr(m, n)), []).append(n)
        for kind in ("function", "class", "error"):
            if by_kind.get(kind):
                out += _table(by_kind[kind], "", None if kind == "function" else "class.rst")
        if by_kind.get("data"):
            out += _data(by_kind["data"], m)
    return out


def write_pages(docs: Path) -> list[Path]:
    """(Re)write docs/api/index.rst and one page per subpackage; unchanged files are left untouched."""
    import biasedmin as bm

    api = docs / "api"
    api.mkdir(exist_ok=True)
    pages = {"index": _top_page(bm)} | {s: _sub_page(s, t) for s, t in SUBPACKAGES.items()}
    written = []
    for stem, lines in pages.items():
        path = api / f"{stem}.rst"
        text = "\n".join(lines).rstrip() + "\n"
        if not path.exists() or path.read_text() != text:  # keep mtimes: no needless rebuilds
            path.write_text(text)
        written.append(path)
    return written
