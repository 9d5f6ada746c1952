"""Every catalogued bad input raises its documented class and message; the CLI maps each to its exit code."""

from __future__ import annotations

import os
import subprocess
import sys
import warnings
from pathlib import Path

import pytest
from error_catalogue import CATALOGUE, UsageError, exit_code

import biasedmin as bm
from biasedmin import cli

ROOT = Path(__file__).resolve().parents[2]


def test_catalogue_is_large_and_unique():
    ids = [e.id for e in CATALOGUE]
    assert len(ids) == len(set(ids)) >= 15
    areas = {e.area for e in CATALOGUE}
    assert {"graph", "map", "image", "scen", "ros", "parameter", "cli", "output", "numerics"} <= areas


@pytest.mark.parametrize("entry", CATALOGUE, ids=lambda e: e.id)
def test_entry_raises_documented_error(entry, tmp_path):
    if issubclass(entry.error, Warning):
        with pytest.warns(entry.error, match=None) as rec:
            entry.trigger(tmp_path)
        assert any(entry.fragment in str(w.message) for w in rec)
        return
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(entry.error) as info:
            entry.trigger(tmp_path)
    assert entry.fragment in str(info.value)
    if not issubclass(entry.error, UsageError):
        assert isinstance(info.value, bm.BiasedMinError)


CLI_ENTRIES = [e for e in CATALOGUE if e.cli is not None]


@pytest.mark.parametrize("entry", CLI_ENTRIES, ids=lambda e: e.id)
def test_cli_one_line_and_exit_code(entry, tmp_path, monkeypatch, capsys):
    entry_files = entry.trigger  # writes the fixture files, then fails; run it once to create them
    with pytest.raises(BaseException):  # noqa: B017 - any: the in-process trigger fails by design
        entry_files(tmp_path)
    capsys.readouterr()
    monkeypatch.setattr(sys, "argv", ["biasedmin", *[a.format(tmp=tmp_path) for a in entry.cli]])
    with pytest.raises(SystemExit) as info:
        cli.main()
    err = capsys.readouterr().err
    assert info.value.code == exit_code(entry.error)
    assert "Traceback" not in err
    if issubclass(entry.error, UsageError):
        assert "No such option" in err or "Error" in err
    else:
        lines = [ln for ln in err.splitlines() if ln.strip()]
        assert len(lines) == 1, err
        assert lines[0].startswith(f"error: {entry.error.__name__}") or entry.error.__name__ in lines[0]
        assert entry.fragment in " ".join(err.split())


def test_exit_codes_are_distinct():
    codes = {cls: cls.exit_code for cls in (bm.ParameterError, bm.MapFormatError, bm.UnreachableError,
                                            bm.ConvergenceError)}
    assert len(set(codes.values())) == 4
    assert bm.ParameterError.exit_code == 2 and bm.MapFormatError.exit_code == 3
    assert bm.UnreachableError.exit_code == 4 and bm.ConvergenceError.exit_code == 5


def test_docs_errors_md_is_current():
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    res = subprocess.run([sys.executable, str(ROOT / "docs" / "gen_errors.py"), "--check"], cwd=ROOT,
                         capture_output=True, text=True, env=env)
    assert res.returncode == 0, res.stderr + "\nregenerate with: PYTHONPATH=src python docs/gen_errors.py"
