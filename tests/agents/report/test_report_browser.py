"""The search report in a real browser: Debian's chromium driven by Playwright for Python.

Nothing is downloaded here: the tests launch the system chromium (``executable_path``), which
``.ci/run`` installs with apt-get; ``ARMBOX_CHROMIUM=/path/to/chromium`` points them at another
build. Without chromium or Playwright they skip and say how to get them. The page loads with
no console errors (from ``file://`` and from ``python -m http.server``), lists every
successful design, sorts, re-ranks with the eq. (25) weights exactly as
:func:`~armbox_gym.core.metrics.performance_scores` does, and animates.
"""

from __future__ import annotations

import functools
import http.server
import importlib.util
import os
import shutil
import threading
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from agents.report import load_run, write_report
from agents.search.result import SearchResult
from armbox_gym.core.metrics import SCORE_COLUMNS, performance_scores
from experiments.report_screenshot import CHROMIUM_ARGS
from tests.support.report_store import small_search

CHROMIUM = os.environ.get("ARMBOX_CHROMIUM") or shutil.which("chromium") or "/usr/bin/chromium"
"""The browser: ``$ARMBOX_CHROMIUM`` if set, else the system chromium."""
TOP = 5
"""Designs animated in the test report (fewer than the successes, to see a row without)."""

MISSING = [
    *(["Playwright for Python"] if importlib.util.find_spec("playwright") is None else []),
    *([f"chromium (not at {CHROMIUM})"] if not Path(CHROMIUM).is_file() else []),
]
if MISSING:
    pytest.skip(
        f"the report's browser tests need {' and '.join(MISSING)}: apt-get install chromium "
        "(Debian's package; .ci/run installs it) and pip install playwright (or the "
        "report-tests extra); no browser is downloaded",
        allow_module_level=True,
    )

from playwright.sync_api import Browser, Page, sync_playwright  # noqa: E402


@pytest.fixture(scope="module")
def stored(tmp_path_factory: pytest.TempPathFactory) -> tuple[SearchResult, Path]:
    folder = tmp_path_factory.mktemp("report-browser")
    db = folder / "small.sqlite"
    small_search(db)
    result, scene, run = load_run(db)
    page = write_report(folder / "report.html", result, scene, top=TOP, run=run)
    return result, page


@pytest.fixture(scope="module")
def browser() -> Iterator[Browser]:
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        yield b
        b.close()


@pytest.fixture
def errors() -> list[str]:
    return []


@pytest.fixture
def page(browser: Browser, stored: tuple[SearchResult, Path], errors: list[str]) -> Iterator[Page]:
    pg = browser.new_page(viewport={"width": 1400, "height": 900})
    watch(pg, errors)
    pg.goto(stored[1].resolve().as_uri())
    pg.wait_for_selector("#designs-body tr")
    yield pg
    pg.close()
    assert errors == []


def watch(pg: Page, errors: list[str]) -> None:
    """Collect console errors, uncaught exceptions and any request that leaves the page."""
    pg.on("console", lambda m: errors.append(f"console: {m.text}") if m.type == "error" else None)
    pg.on("pageerror", lambda e: errors.append(f"pageerror: {e}"))

    def request(r: Any) -> None:
        if not r.url.startswith(("file:", "data:", "http://127.0.0.1")):
            errors.append(f"network: {r.url}")

    pg.on("request", request)


class Quiet(http.server.SimpleHTTPRequestHandler):
    """``python -m http.server``'s handler, without its log lines."""

    def log_message(self, format: str, *args: Any) -> None:  # noqa: A002 - the base's name
        pass


def rows(pg: Page) -> list[dict[str, str]]:
    """The table's rows as their data attributes, top to bottom."""
    return pg.eval_on_selector_all("#designs-body tr", "trs => trs.map(tr => ({...tr.dataset}))")  # type: ignore[no-any-return]


def python_scores(result: SearchResult, weights: dict[str, float]) -> dict[int, float]:
    """P of eq. (25) of every success by seq, from the library."""
    ok = result.successes()
    table = {
        "dof": [r.evaluation.dof for r in ok],
        "coar": [r.evaluation.coar for r in ok],
        "joint_displacement": [r.evaluation.joint_displacement for r in ok],
        "manipulability": [r.evaluation.manipulability for r in ok],
        "steps": [r.evaluation.steps for r in ok],
    }
    p = performance_scores(table, weights)
    return {r.seq: float(s) for r, s in zip(ok, p, strict=True)}


def page_weights(pg: Page) -> dict[str, float]:
    """The weights the page's number boxes show (the sliders' values, or typed beyond them)."""
    return {c: float(pg.input_value(f"#k-{c}-value")) for c in SCORE_COLUMNS}


def assert_ranked_as_python(pg: Page, result: SearchResult) -> None:
    """Every row's P equals Python's to 1e-12 and the rows run by (P, seq)."""
    expected = python_scores(result, page_weights(pg))
    shown = rows(pg)
    assert len(shown) == len(expected)
    for row in shown:
        assert abs(float(row["p"]) - expected[int(row["seq"])]) <= 1e-12, row
    order = sorted(expected, key=lambda s: (expected[s], s))
    assert [int(r["seq"]) for r in shown] == order
    assert [int(r["rank"]) for r in shown] == list(range(1, len(order) + 1))


# --------------------------------------------------------------------------- tests


def test_the_page_loads_without_errors_from_a_file(page: Page, errors: list[str]) -> None:
    assert "example1" in page.text_content("#title")  # type: ignore[operator]
    assert page.locator("#scene .wall").count() > 0
    assert errors == []


def test_the_page_loads_without_errors_from_http_server(
    browser: Browser, stored: tuple[SearchResult, Path], errors: list[str]
) -> None:
    handler = functools.partial(Quiet, directory=str(stored[1].parent))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        pg = browser.new_page()
        watch(pg, errors)
        pg.goto(f"http://127.0.0.1:{server.server_address[1]}/{stored[1].name}")
        pg.wait_for_selector("#designs-body tr")
        assert pg.locator("#designs-body tr").count() == len(stored[0].successes())
        pg.close()
    finally:
        server.shutdown()
        server.server_close()
    assert errors == []


def test_the_table_lists_every_successful_design(
    page: Page, stored: tuple[SearchResult, Path]
) -> None:
    result = stored[0]
    shown = rows(page)
    assert len(shown) == len(result.successes())
    assert {r["outcome"] for r in shown} == {"success"}
    page.check("#show-minor-hits")
    assert len(rows(page)) == len(result.successes()) + len(result.minor_hits())
    page.uncheck("#show-successes")
    assert {r["outcome"] for r in rows(page)} == {"minor_hit"}
    assert len(rows(page)) == len(result.minor_hits())
    page.check("#show-successes")
    page.uncheck('input[data-dof="5"]')
    assert rows(page) == []
    assert "0 of" in page.text_content("#row-count")  # type: ignore[operator]


def test_sorting_by_coar02_orders_the_rows(page: Page) -> None:
    header = page.locator('#designs-head th[data-key="coar"]')
    header.click()
    coar = [float(r["coar"]) for r in rows(page)]
    assert coar == sorted(coar)
    assert len(set(coar)) > 1
    assert header.get_attribute("aria-sort") == "ascending"
    header.click()
    coar = [float(r["coar"]) for r in rows(page)]
    assert coar == sorted(coar, reverse=True)
    assert header.get_attribute("aria-sort") == "descending"
    for key in ("seq", "L3", "steps", "joint_displacement", "manipulability", "dof", "outcome"):
        page.click(f'#designs-head th[data-key="{key}"]')  # every column sorts
    assert len(rows(page)) > 0


def test_the_default_ranking_is_pythons(page: Page, stored: tuple[SearchResult, Path]) -> None:
    assert page_weights(page) == dict.fromkeys(SCORE_COLUMNS, 1.0)
    assert_ranked_as_python(page, stored[0])


def test_moving_a_weight_slider_reranks_as_python_does(
    page: Page, stored: tuple[SearchResult, Path]
) -> None:
    result = stored[0]
    before = [r["seq"] for r in rows(page)]
    page.focus("#k-coar")
    page.keyboard.press("End")  # k_COAR to the slider's maximum
    page.focus("#k-dof")
    for _ in range(7):
        page.keyboard.press("ArrowLeft")  # k_DOF 1 -> 0.65 in steps of 0.05
    weights = page_weights(page)
    assert weights["coar"] == 5.0
    assert weights["dof"] == pytest.approx(0.65)
    assert page.input_value("#k-coar-value") == "5"
    assert_ranked_as_python(page, result)
    assert [r["seq"] for r in rows(page)] != before, "the weights should change the ranking"
    page.fill("#k-steps-value", "2.35")  # the number box drives the slider too
    assert page.input_value("#k-steps") == "2.35"
    assert_ranked_as_python(page, result)
    page.fill("#k-manipulability-value", "12.5")  # beyond the slider's range
    assert_ranked_as_python(page, result)
    assert "coar=5" in page.text_content("#cli-hint")  # type: ignore[operator]


def test_all_weights_zero_is_refused_as_in_python(page: Page) -> None:
    for c in SCORE_COLUMNS:
        page.fill(f"#k-{c}-value", "0")
    assert "at least one weight must be > 0" in page.text_content("#weights-message")  # type: ignore[operator]
    assert {r["p"] for r in rows(page)} == {""}
    page.click("#weights-reset")
    assert page.text_content("#weights-message") == ""
    assert all(r["p"] for r in rows(page))


def test_the_animation_advances_frames(page: Page, stored: tuple[SearchResult, Path]) -> None:
    best = stored[0].ranked()[0].record
    assert page.locator("#designs-body tr.selected").get_attribute("data-seq") == str(best.seq)
    arm = page.locator("#scene .arm-links")
    start = arm.get_attribute("points")
    assert page.get_attribute("#frame-label", "data-frame") == "0"
    assert page.locator("#coar-plot").is_visible()
    assert page.locator("#player").is_visible()
    page.click("#play")
    page.wait_for_function(
        "() => Number(document.getElementById('frame-label').dataset.frame) >= 10"
    )
    assert arm.get_attribute("points") != start
    page.click("#play")  # pause
    paused = page.get_attribute("#frame-label", "data-frame")
    page.wait_for_timeout(200)
    assert page.get_attribute("#frame-label", "data-frame") == paused
    last = page.get_attribute("#scrub", "max")
    page.fill("#scrub", last)  # scrub to the end: t2 reached, every milestone passed
    assert page.get_attribute("#frame-label", "data-frame") == last
    assert page.locator("#scene .milestone:not(.passed)").count() == 0
    assert page.locator("#coar-plot .milestone.passed").count() >= 2
    points = np.asarray(
        [float(v) for pair in arm.get_attribute("points").split() for v in pair.split(",")]  # type: ignore[union-attr]
    )
    assert points.size == 2 * (best.evaluation.dof + 1)


def test_a_design_without_a_recording_says_so(
    page: Page, stored: tuple[SearchResult, Path]
) -> None:
    unrecorded = stored[0].ranked()[TOP].record.seq
    page.click(f'#designs-body tr[data-seq="{unrecorded}"]')
    assert "no trajectory recorded" in page.text_content("#caption")  # type: ignore[operator]
    assert page.locator("#player").is_hidden()
    assert page.locator("#coar-plot").is_hidden()
    recorded = stored[0].ranked()[1].record.seq
    page.click(f'#designs-body tr[data-seq="{recorded}"]')
    assert page.locator("#player").is_visible()
    assert page.locator("#coar-plot").is_visible()
    assert page.get_attribute("#frame-label", "data-frame") == "0"


def test_the_readme_screenshot_script_writes_a_small_png(
    browser: Browser, stored: tuple[SearchResult, Path], tmp_path: Path
) -> None:
    from experiments.report_screenshot import screenshot

    png = screenshot(stored[1], tmp_path / "report.png", browser=browser, size=(900, 600))
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert png.stat().st_size < 200_000


def test_a_run_without_successes_loads_and_says_so(
    browser: Browser, tmp_path: Path, errors: list[str]
) -> None:
    from agents.search.settings import SearchSettings, run_settings_json
    from agents.store import ResultStore
    from armbox_gym.core.types import Evaluation, Outcome
    from armbox_gym.scene.library import load_scene

    scene = load_scene("example1")
    db = tmp_path / "failed.sqlite"
    with ResultStore(db) as store:
        settings = run_settings_json(SearchSettings(), scene.initial_design)
        run = store.create_run("example1", scene.source_hash, settings)
        crash = Evaluation(scene.initial_design, Outcome.CRASH, 12, dof=5, message="crash")
        store.add_result(run, 0, scene.initial_design, None, 0, crash)
    result, scene, info = load_run(db)
    html = write_report(tmp_path / "failed.html", result, scene, run=info)
    pg = browser.new_page()
    watch(pg, errors)
    pg.goto(html.resolve().as_uri())
    pg.wait_for_selector("#history-table td")
    assert rows(pg) == []
    assert "no successful design" in pg.text_content("#table-note")  # type: ignore[operator]
    assert pg.locator("#player").is_hidden()
    pg.close()
    assert errors == []


def test_the_keyboard_steps_and_plays(page: Page) -> None:
    page.click("#title")  # focus on the page, not on a control
    page.keyboard.press("ArrowRight")
    page.keyboard.press("ArrowRight")
    assert page.get_attribute("#frame-label", "data-frame") == "2"
    page.keyboard.press("ArrowLeft")
    assert page.get_attribute("#frame-label", "data-frame") == "1"
    page.keyboard.press(" ")
    page.wait_for_function("() => Number(document.getElementById('frame-label').dataset.frame) > 5")
    page.keyboard.press(" ")
    paused = page.get_attribute("#frame-label", "data-frame")
    page.wait_for_timeout(150)
    assert page.get_attribute("#frame-label", "data-frame") == paused
