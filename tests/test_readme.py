"""The README's Python examples run as written (from the repository root)."""

import os
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_readme_examples_run(shared_data, capsys):
    blocks = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), re.S)
    assert len(blocks) >= 2
    cwd = os.getcwd()
    os.chdir(ROOT)
    try:
        for block in blocks:
            exec(compile(block, "README.md", "exec"), {})
    finally:
        os.chdir(cwd)
    out = capsys.readouterr().out
    assert "[0. 4. 4. 3. 1. 2. 5. 6. 4. 7.]" in out
    assert "[10, 8, 3, 6, 5, 1]" in out and "[10, 8, 9, 4, 6, 5, 1]" in out


def test_readme_keeps_the_two_setup_commands():
    text = (ROOT / "README.md").read_text()
    assert "make demo" in text and "make test" in text
    if not (ROOT / "Makefile").exists():
        pytest.fail("Makefile missing")
