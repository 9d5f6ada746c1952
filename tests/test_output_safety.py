import os

import pytest

import biasedmin as bm
from biasedmin._output import atomic_output, check_output


def test_atomic_output_replaces_only_on_success(tmp_path):
    target = tmp_path / "a.txt"
    target.write_text("old")
    with pytest.raises(KeyboardInterrupt):
        with atomic_output(target) as tmp:
            tmp.write_text("half")
            raise KeyboardInterrupt
    assert target.read_text() == "old"
    assert sorted(os.listdir(tmp_path)) == ["a.txt"]  # no partial file left behind
    with atomic_output(target) as tmp:
        tmp.write_text("new")
    assert target.read_text() == "new"


def test_check_output_refusals(tmp_path):
    src = tmp_path / "map.png"
    src.write_bytes(b"x")
    with pytest.raises(bm.OutputError, match="refusing to overwrite the input"):
        check_output(src, force=True, inputs=[src])
    with pytest.raises(bm.OutputError, match="exists; pass --force"):
        check_output(src)
    assert check_output(src, force=True) == src
    with pytest.raises(bm.OutputError, match="does not exist"):
        check_output(tmp_path / "nope" / "out.png")
    with pytest.raises(bm.OutputError, match="is a directory"):
        check_output(tmp_path)
