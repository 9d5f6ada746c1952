"""Every public name has a numpydoc docstring with a runnable Examples section (the doctests run them).

Cheap: imports and string parsing only. The examples themselves run in ``make test``
(``pytest --doctest-modules src/biasedmin``); the Sphinx site is ``make docs``.
"""

from __future__ import annotations

import importlib
import inspect
import re

import pytest

import biasedmin as bm

# numpydoc's section names (numpydoc.docscrape.NumpyDocString.sections)
SECTIONS = {
    "Signature", "Summary", "Extended Summary", "Parameters", "Returns", "Yields", "Receives", "Raises",
    "Warns", "Other Parameters", "Attributes", "Methods", "See Also", "Notes", "Warnings", "References",
    "Examples", "index",
}
_HEADER = re.compile(r"^([A-Za-z][A-Za-z ]*)\n(-+)[ \t]*$", re.M)

# Names of biasedmin.__all__ allowed without an Examples section, each with the reason. None today: every
# name there is a function, class or module that can show itself in a few lines.
NO_EXAMPLES: dict[str, str] = {}

# Public names of the subpackages that still lack an Examples section: known gaps, listed so that a new
# undocumented name fails here, and so does a gap once it is filled (then delete it from this list).
SUBPACKAGE_GAPS = {
    "io": {"RosMap", "Problem", "atomic_write", "MapReadOptions", "MapRead"},
    "datasets": {"small_arena"},
    "protocol": {"min_term", "rhs", "residual", "residual_bounds", "parents", "argmin_hops", "tie_tolerance"},
}


def own_doc(obj: object) -> str:
    """The object's own docstring: not a parent class's, not the signature a dataclass makes up."""
    if inspect.isclass(obj):
        doc = vars(obj).get("__doc__") or ""
        if doc.startswith(f"{obj.__name__}("):  # @dataclass writes "Name(field: type, ...)" when there is none
            return ""
        return inspect.cleandoc(doc)
    return inspect.cleandoc(getattr(obj, "__doc__", None) or "")


def sections(doc: str) -> dict[str, str]:
    """numpydoc sections of a docstring: header -> body (text up to the next header)."""
    found = list(_HEADER.finditer(doc))
    out = {}
    for k, m in enumerate(found):
        end = found[k + 1].start() if k + 1 < len(found) else len(doc)
        out[m.group(1).strip()] = doc[m.end():end]
    return out


def problems(obj: object) -> list[str]:
    doc = own_doc(obj)
    if not doc:
        return ["no docstring"]
    errs = []
    if "\n\n" not in doc and "\n" in doc:
        errs.append("no one-line summary followed by a blank line")
    for m in _HEADER.finditer(doc):
        title, rule = m.group(1).strip(), m.group(2)
        if title not in SECTIONS:
            errs.append(f"unknown section {title!r}")
        elif len(rule) != len(title):
            errs.append(f"section {title!r} underlined with {len(rule)} dashes, not {len(title)}")
    body = sections(doc).get("Examples")
    if body is None:
        errs.append("no Examples section")
    elif ">>>" not in body:
        errs.append("an Examples section without a >>> line")
    return errs


def test_helpers_see_what_they_should():
    def cls(doc):
        return type("C", (), {"__doc__": doc})

    assert problems(cls("Add.\n\nExamples\n--------\n>>> 1 + 1\n2\n")) == []
    assert problems(type("Bare", (), {})) == ["no docstring"]
    assert problems(cls("Add.\n\nNotes\n-----\nx\n")) == ["no Examples section"]
    assert problems(cls("Add.\n\nExamples\n-----\n>>> 1\n1\n")) == [
        "section 'Examples' underlined with 5 dashes, not 8"]
    assert problems(cls("Add.\n\nExamples\n--------\nnone here\n")) == ["an Examples section without a >>> line"]
    assert problems(cls("Add.\n\nExample\n-------\n>>> 1\n1\n")) == [
        "unknown section 'Example'", "no Examples section"]


def test_no_examples_list_names_only_public_names():
    assert set(NO_EXAMPLES) <= set(bm.__all__)


@pytest.mark.parametrize("name", bm.__all__)
def test_public_name_has_numpydoc_examples(name):
    if name in NO_EXAMPLES:
        pytest.skip(NO_EXAMPLES[name])
    assert problems(getattr(bm, name)) == [], f"bm.{name}"


@pytest.mark.parametrize("sub", sorted(SUBPACKAGE_GAPS))
def test_subpackage_names_have_examples_except_known_gaps(sub):
    mod = importlib.import_module(f"biasedmin.{sub}")
    callables = [n for n in mod.__all__ if inspect.isfunction(getattr(mod, n)) or inspect.isclass(getattr(mod, n))]
    missing = {n for n in callables if "no Examples section" in problems(getattr(mod, n))
               or "no docstring" in problems(getattr(mod, n))}
    assert missing - SUBPACKAGE_GAPS[sub] == set(), f"bm.{sub}: new names without Examples"
    assert SUBPACKAGE_GAPS[sub] - missing == set(), f"bm.{sub}: documented now, drop from SUBPACKAGE_GAPS"


def test_docs_api_pages_cover_every_public_name(tmp_path):
    """The API reference is generated from __all__ (docs/_sphinx/api_pages.py): no public name is left out."""
    import sys
    from pathlib import Path

    docs = Path(__file__).resolve().parents[1] / "docs"
    sys.path.insert(0, str(docs / "_sphinx"))
    try:
        api_pages = importlib.import_module("api_pages")
    finally:
        sys.path.remove(str(docs / "_sphinx"))
    written = api_pages.write_pages(tmp_path)
    text = {p.stem: p.read_text() for p in written}
    listed = set(re.findall(r"^   (\w+)$", text["index"], re.M))
    modules = {n for n in bm.__all__ if inspect.ismodule(getattr(bm, n))}
    assert set(bm.__all__) - modules <= listed
    assert modules <= set(text) and "viz" in text
    for sub in ("io", "datasets", "protocol"):
        mod = importlib.import_module(f"biasedmin.{sub}")
        for n in mod.__all__:
            assert re.search(rf"^(   |\.\. py:data:: ){n}$", text[sub], re.M), f"bm.{sub}.{n}"
