"""The README's Python examples run as written, from a fresh clone alone (no ../shared data)."""

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _blocks() -> list[str]:
    return re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), re.S)


def test_readme_examples_run(tmp_path, monkeypatch, capsys):
    """Item 26: every Python block runs from a folder with no ../shared beside it (a user's clone)."""
    blocks = _blocks()
    assert len(blocks) >= 2
    assert not (tmp_path.parent / "shared").exists()
    monkeypatch.chdir(tmp_path)
    for block in blocks:
        exec(compile(block, "README.md", "exec"), {})
    out = capsys.readouterr().out
    assert "[0. 4. 4. 3. 1. 2. 5. 6. 4. 7.]" in out
    assert "[10, 8, 3, 6, 5, 1]" in out and "[10, 8, 9, 4, 6, 5, 1]" in out
    assert "58.355 49" in out  # the shipped arena map: the length and cells the README's comment states
    assert "[0. 1. 1.]" in out and "\n38\n" in out and "9.19238815542512" in out  # the drop-ins' comments


def test_item26_readme_needs_no_shared_data():
    text = (ROOT / "README.md").read_text()
    assert "../shared" not in text and "shared/data" not in text


def test_readme_keeps_the_two_setup_commands():
    text = (ROOT / "README.md").read_text()
    assert "make demo" in text and "make test" in text
    if not (ROOT / "Makefile").exists():
        pytest.fail("Makefile missing")
