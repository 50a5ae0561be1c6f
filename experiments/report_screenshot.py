"""Regenerate the README's screenshot of a search report, taken by the system chromium.

Run: ``python -m experiments.report_screenshot`` (writes ``docs/img/report.png``). It runs the
main job (the example1 search) into a temporary store, writes its report, opens it in Debian's
chromium through Playwright (``apt-get install chromium``, ``pip install playwright``; nothing
is downloaded), scrubs the best design's trajectory to the middle of its test trajectory and
saves the top of the page as a 256-colour PNG.
"""

from __future__ import annotations

import argparse
import os
import shutil
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING

from agents.heuristic_search import SearchSettings, heuristic_search
from agents.report import load_run, write_report
from experiments.common import compact_png

if TYPE_CHECKING:
    from playwright.sync_api import Browser

CHROMIUM_ARGS = (
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
)
"""Headless chromium that asks nothing of the network (as in
tests/agents/report/test_report_browser.py)."""


def screenshot(
    html: Path,
    out: Path,
    *,
    browser: Browser | None = None,
    chromium: str | None = None,
    size: tuple[int, int] = (1360, 820),
) -> Path:
    """Save a screenshot of a report page: the best design a little past t1.

    Args:
        html: the report.
        out: the PNG to write.
        browser: a running Playwright browser; None launches ``chromium`` for this picture.
        chromium: the browser executable to launch (default: ``chromium`` on the PATH).
        size: the viewport, pixels.
    """
    if browser is None:
        from playwright.sync_api import sync_playwright

        exe = chromium or shutil.which("chromium") or "/usr/bin/chromium"
        with sync_playwright() as p:
            launched = p.chromium.launch(executable_path=exe, args=list(CHROMIUM_ARGS))
            try:
                return screenshot(html, out, browser=launched, size=size)
            finally:
                launched.close()
    page = browser.new_page(viewport={"width": size[0], "height": size[1]})
    try:
        page.goto(html.resolve().as_uri())
        page.wait_for_selector("#designs-body tr")
        frame = page.evaluate(
            "() => { const t = window.armboxReport.data.trajectories[0];"
            " return t ? Math.min(t.frames.length - 1, (t.t1 ?? 0) + 12) : 0; }"
        )
        page.fill("#scrub", str(frame))
        page.locator("#scrub").blur()
        page.screenshot(path=str(out))
    finally:
        page.close()
    compact_png(out)
    return out


def main(out: str = "docs/img/report.png", budget: int | None = None) -> Path:
    """Run the example1 search, write its report and save the screenshot to ``out``."""
    path = Path(out).resolve()
    cwd = Path.cwd()
    with tempfile.TemporaryDirectory() as tmp:
        os.chdir(tmp)  # the page names the store as given: the README's default name
        try:
            db = Path("armbox-results.sqlite")
            heuristic_search("example1", SearchSettings(budget=budget), store=db, progress=False)
            result, scene, run = load_run(db)
            html = write_report(Path(tmp) / "report.html", result, scene, run=run)
            mb = html.stat().st_size / 1e6
            print(f"report: {mb:.2f} MB, {len(result.successes())} successes")
            screenshot(html, path)
        finally:
            os.chdir(cwd)
    print(f"screenshot: {path} ({path.stat().st_size / 1e3:.0f} kB)")
    return path


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="docs/img/report.png")
    parser.add_argument("--budget", type=int, help="designs to test (default: the whole search)")
    args = parser.parse_args()
    main(args.out, args.budget)
