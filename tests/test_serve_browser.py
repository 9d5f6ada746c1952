"""End-to-end: the page of `biasedmin serve` in headless Chromium, driven by Playwright.

Debian's chromium (/usr/bin/chromium, installed by .ci/run) is launched directly: Playwright's own browser
download does not work here. One server and one browser for the module; each step saves a screenshot under
tests/screenshots/serve/ (look at them).
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

import numpy as np
import pytest

import biasedmin as bm
from biasedmin.serve.maps import builtin_map

sync_api = pytest.importorskip("playwright.sync_api")
CHROMIUM = os.environ.get("BIASEDMIN_CHROMIUM", "/usr/bin/chromium")
if not Path(CHROMIUM).is_file():
    pytest.skip(f"no Chromium at {CHROMIUM} (.ci/run installs Debian's chromium)", allow_module_level=True)
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync"]
SHOTS = Path(__file__).resolve().parent / "screenshots" / "serve"


@pytest.fixture(scope="module")
def page(served, tmp_path_factory):
    SHOTS.mkdir(parents=True, exist_ok=True)
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
        ctx = browser.new_context(viewport={"width": 1280, "height": 800})
        pg = ctx.new_page()
        pg.set_default_timeout(120_000)   # the first solve / cover of a fresh checkout compiles kernels
        pg.goto(served.url)
        pg.wait_for_function("document.querySelector('[data-testid=map-canvas]').dataset.rows > 0")
        yield pg
        ctx.close()
        browser.close()


def _shot(pg, name: str) -> None:
    pg.screenshot(path=str(SHOTS / f"{name}.png"))


def _load(pg, name: str, rows: int) -> None:
    pg.get_by_test_id("map-select").select_option(name)
    pg.wait_for_function(f"document.querySelector('[data-testid=map-canvas]').dataset.rows == {rows}")


def _click_cell(pg, cell: tuple[int, int]) -> None:
    """Click the centre of a cell's box on the canvas."""
    box = pg.get_by_test_id("map-canvas").bounding_box()
    rows = int(pg.get_by_test_id("map-canvas").get_attribute("data-rows"))
    cols = int(pg.get_by_test_id("map-canvas").get_attribute("data-cols"))
    pg.mouse.click(box["x"] + (cell[1] + 0.5) * box["width"] / cols, box["y"] + (cell[0] + 0.5) * box["height"] / rows)


def _result_after(pg, kind: str, action) -> dict:
    """Do ``action()`` and wait for a new result of ``kind`` in the ``result`` hook."""
    previous = pg.get_by_test_id("result").text_content()
    action()
    pg.wait_for_function("([k, prev]) => { const t = document.querySelector('[data-testid=result]').textContent;"
                         " return t && t !== prev && JSON.parse(t).kind === k; }", arg=[kind, previous])
    return json.loads(pg.get_by_test_id("result").text_content())


def test_paper_maze_solve_matches_bm_solve(page):
    _paper_maze_solved(page)
    _shot(page, "1-solve-paper-maze")


def _paper_maze_solved(page) -> None:
    """Each test sets up what it needs (under pytest-xdist the tests of a module may run on two workers)."""
    grid, start, goals = bm.datasets.paper_maze()
    _load(page, "paper_maze", grid.shape[0])
    page.get_by_test_id("mode-start").click()
    _click_cell(page, start)
    page.get_by_test_id("mode-goal").click()
    _click_cell(page, goals[0])
    res = _result_after(page, "solve", page.get_by_test_id("solve").click)
    ref = bm.solve(grid, [goals[0]])
    assert res["length"] == pytest.approx(ref.distance(start), rel=1e-12)
    assert res["path"][0] == list(start) and res["destination"] == list(goals[0])
    assert res["length_unit"] == "cells"
    box = page.get_by_test_id("map-canvas").bounding_box()
    page.mouse.move(box["x"] + 1.5 * box["width"] / 254, box["y"] + 1.5 * box["height"] / 254)
    assert page.get_by_test_id("hover").text_content().startswith(f"row 1, col 1, distance {res['length']:.6g}"[:24])
    assert page.get_by_test_id("error").is_hidden()


def test_play_streams_frames_and_time_advances(page):
    _paper_maze_solved(page)
    page.get_by_test_id("play").click()
    page.wait_for_function("Number(document.querySelector('[data-testid=frames]').textContent) >= 3")
    t1, f1 = float(page.get_by_test_id("sim-time").text_content()), int(page.get_by_test_id("frames").text_content())
    time.sleep(2.0)
    t2, f2 = float(page.get_by_test_id("sim-time").text_content()), int(page.get_by_test_id("frames").text_content())
    _shot(page, "2-wave-playing")
    page.get_by_test_id("pause").click()
    assert t2 > t1 > 0 and f2 > f1


def test_a_wall_across_the_path_changes_it(page):
    _wall_across_the_path(page)
    _shot(page, "3-wall-changes-path")


def _wall_across_the_path(page) -> None:
    page.fill("#blank-rows", "30")
    page.fill("#blank-cols", "40")
    page.get_by_test_id("blank").click()
    page.wait_for_function("document.querySelector('[data-testid=map-canvas]').dataset.cols == 40")
    page.get_by_test_id("mode-start").click()
    _click_cell(page, (15, 3))
    page.get_by_test_id("mode-goal").click()
    _click_cell(page, (15, 36))
    before = _result_after(page, "solve", page.get_by_test_id("solve").click)
    assert before["length"] == pytest.approx(33.0)
    page.get_by_test_id("mode-wall").click()
    box = page.get_by_test_id("map-canvas").bounding_box()
    x = box["x"] + 20.5 * box["width"] / 40
    page.mouse.move(x, box["y"] + 4.5 * box["height"] / 30)
    page.mouse.down()
    for r in range(5, 27):
        page.mouse.move(x, box["y"] + (r + 0.5) * box["height"] / 30)
    after = _result_after(page, "solve", page.mouse.up)   # the page re-solves after the edit
    free = np.ones((30, 40), bool)
    free[4:27, 20] = False
    ref = bm.solve(bm.GridMap(free, connectivity=8), [(15, 36)])
    assert after["length"] == pytest.approx(ref.distance((15, 3)), rel=1e-12) and after["length"] > 33.5
    assert not any(c == 20 and 4 <= r <= 26 for r, c in after["path"])


def test_live_walls_while_playing_cut_cells_off_and_the_drawn_map_downloads(page, tmp_path):
    """The wall case, then play and box the destination in: the rest of the grid is cut off (pink)."""
    _wall_across_the_path(page)
    page.get_by_test_id("play").click()
    page.wait_for_function("Number(document.querySelector('[data-testid=frames]').textContent) >= 3")
    box = page.get_by_test_id("map-canvas").bounding_box()

    def stroke(cells: list[tuple[int, int]]) -> None:
        at = [(box["x"] + (c + 0.5) * box["width"] / 40, box["y"] + (r + 0.5) * box["height"] / 30) for r, c in cells]
        page.mouse.move(*at[0])
        page.mouse.down()
        for xy in at[1:]:
            page.mouse.move(*xy, steps=40)   # every cell on the way
        page.mouse.up()

    ring = [(12, 33), (12, 39), (18, 39), (18, 33), (12, 33)]
    for a, b in zip(ring, ring[1:], strict=False):
        stroke([a, b])
    page.wait_for_function("""() => { const c = document.querySelector('[data-testid=map-canvas]');
        const g = c.getContext('2d'), x = Math.floor(5.5 * c.width / 40), y = Math.floor(5.5 * c.height / 30);
        const p = g.getImageData(x, y, 1, 1).data; return p[0] === 227 && p[1] === 119 && p[2] === 194; }""")
    f1 = int(page.get_by_test_id("frames").text_content())
    time.sleep(0.5)
    assert int(page.get_by_test_id("frames").text_content()) > f1   # still streaming after the edits
    assert page.get_by_test_id("error").is_hidden()
    _shot(page, "3b-live-wall-cuts-off")
    page.get_by_test_id("pause").click()
    with page.expect_download() as dl:
        page.get_by_test_id("download-map").click()
    saved = tmp_path / "drawn.pgm"
    dl.value.save_as(saved)
    free = bm.io.load_map(saved).grid.free
    assert free.shape == (30, 40) and not free[4:27, 20].any() and not free[12, 33:40].any()
    assert free[5, 5] and free[15, 36] and int((~free).sum()) == 23 + 24


def test_cover_the_floor_plan_completely(page):
    grid = builtin_map("floor_plan").grid
    _load(page, "floor_plan", grid.shape[0])
    start = tuple(int(v) for v in np.argwhere(grid.free)[0])
    page.get_by_test_id("mode-start").click()
    _click_cell(page, start)
    res = _result_after(page, "cover", page.get_by_test_id("cover").click)
    assert res["metrics"]["coverage_ratio"] == 1.0 and res["path"][0] == list(start)
    covered = np.zeros_like(grid.free)
    covered[tuple(np.array(res["path"]).T)] = True
    assert np.array_equal(covered, grid.free)   # every free cell (the floor plan is connected)
    assert "coverage" in page.get_by_test_id("metrics").text_content()
    time.sleep(0.5)
    _shot(page, "4a-coverage-driving")
    time.sleep(4.5)   # the robot's drive along the whole path takes about 4 s
    _shot(page, "4b-coverage-done")


def test_bad_upload_shows_the_readers_error(page, tmp_path):
    bad = tmp_path / "broken.map"
    bad.write_text("type octile\nheight 2\nwidth 3\nmap\n..\n")
    with pytest.raises(bm.MapFormatError) as info:
        bm.io.load_map(bad)
    page.get_by_test_id("upload").set_input_files(str(bad))
    page.get_by_test_id("error").wait_for(state="visible")
    shown = page.get_by_test_id("error").text_content()
    assert shown == "MapFormatError: " + str(info.value).replace(str(tmp_path) + "/", "")
    _shot(page, "5-bad-upload")
    _load(page, "maze", 129)   # the server goes on
    assert page.get_by_test_id("error").is_hidden()


def test_the_page_without_its_token_is_refused(page, served):
    fresh = page.context.browser.new_context()   # no cookie: the tab above holds one, set by its token
    try:
        other = fresh.new_page()
        assert other.goto(served.base).status == 403
        assert other.goto(served.base + "?token=wrong").status == 403
        assert "needs the token" in other.content()
        _shot(other, "6-no-token-403")
        assert other.goto(served.url).status == 200
    finally:
        fresh.close()
