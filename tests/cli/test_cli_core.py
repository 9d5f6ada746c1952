import json

import numpy as np
from helpers import run_cli

import biasedmin as bm


def test_solve_edge_list_json(tmp_path):
    f = tmp_path / "g.txt"
    f.write_text("# u v w\n0 1 2\n1,2,1.5\n0 2 5\n3 4 1\n")
    out = run_cli("solve", f, "--start", 2, "--goal", 0, "--json")
    assert out.returncode == 0, out.stderr
    res = json.loads(out.stdout)
    assert res == {"length": 3.5, "length_unit": "weight units", "path": [2, 1, 0], "destination": 0}


def test_solve_errors_are_one_line_with_distinct_codes(tmp_path):
    f = tmp_path / "g.txt"
    f.write_text("0 1 2\n3 4 1\n")
    unreachable = run_cli("solve", f, "--start", 3, "--goal", 0)
    assert unreachable.returncode == bm.UnreachableError.exit_code
    assert "no goal is reachable from start 3" in unreachable.stderr and "Traceback" not in unreachable.stderr
    bad = tmp_path / "bad.txt"
    bad.write_text("0 1 2\n1 2 -3\n")
    res = run_cli("solve", bad, "--start", 2, "--goal", 0)
    assert res.returncode == bm.MapFormatError.exit_code
    assert "bad.txt:2" in res.stderr and "Traceback" not in res.stderr
    usage = run_cli("solve", f, "--goal", 0)
    assert usage.returncode == 2 and "Traceback" not in usage.stderr
    assert run_cli("solve", tmp_path / "missing.txt", "--start", 1, "--goal", 0).returncode == 3


def test_demo_paper_part_writes_figures(tmp_path):
    from rich.console import Console

    from biasedmin.demo import paper_graph_part

    console = Console(record=True, width=120)
    files = paper_graph_part(tmp_path, console)
    text = console.export_text()
    assert "10-8-3-6-5-1" in text and "10-8-9-4-6-5-1" in text
    for f in files:
        assert f.exists() and f.stat().st_size > 10_000
    from PIL import Image

    assert Image.open(files[0]).size[0] >= 800


def test_edgelist_reader_reports_lines(tmp_path):
    import pytest

    for text, frag in [("0 1\n1 x 2\n", ":2"), ("0 1 2 3\n", ":1"), ("", "no edges"), ("0 -1 1\n", ":1"),
                       ("0 1 nan\n", ":1")]:
        p = tmp_path / "e.txt"
        p.write_text(text)
        with pytest.raises(bm.MapFormatError, match=frag):
            bm.io.read_edgelist(p)
    p.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(bm.MapFormatError, match="not a text file"):
        bm.io.read_edgelist(p)
    p.write_text("0 1 2\n")
    g = bm.io.read_edgelist(p, directed=True)
    assert g.directed and np.isclose(g.to_scipy()[0, 1], 2)
