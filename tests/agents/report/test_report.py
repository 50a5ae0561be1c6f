"""The search report without a browser: its payload, its page, its size, its command.

The page's behaviour in a browser (sorting, eq. (25) sliders, the animation) is tested in
tests/agents/report/test_report_browser.py.
"""

from __future__ import annotations

import base64
import json
import math
import re
import sqlite3
import sys
import zlib
from fnmatch import fnmatch
from importlib.resources import files
from pathlib import Path

import numpy as np
import pytest

from agents.cli import main
from agents.report import (
    ReportError,
    build_report,
    load_run,
    report_path,
    report_payload,
    write_report,
)
from agents.report.scene_svg import png_bytes, scene_svg
from agents.search.result import SearchResult
from agents.search.settings import SearchSettings
from agents.store import ResultStore
from armbox_gym.core.metrics import SCORE_COLUMNS, performance_scores
from armbox_gym.core.types import Outcome
from armbox_gym.scene.library import load_scene
from tests.support.report_store import small_search

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[3]
MAX_BYTES = 3_000_000
"""The report's size limit for a full example1 search (issue 14)."""


@pytest.fixture(scope="module")
def db(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("report") / "small.sqlite"
    small_search(path)
    return path


@pytest.fixture(scope="module")
def stored(db: Path) -> SearchResult:
    result, _, _ = load_run(db)
    return result


def run_cli(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


# --------------------------------------------------------------------------- the payload


def test_payload_lists_every_completed_design_with_its_stored_measures(
    stored: SearchResult,
) -> None:
    payload = report_payload(stored, load_scene("example1"), top=5)
    listed = {d["seq"]: d for d in payload["designs"]}
    completed = [r for r in stored.records if r.evaluation.outcome.completed]
    assert sorted(listed) == [r.seq for r in completed]
    for rec in completed:
        row, ev = listed[rec.seq], rec.evaluation
        assert row["outcome"] == ev.outcome.value
        assert row["lengths"] == list(rec.design)
        # unrounded, so the page's eq. (25) sees the numbers Python's does
        assert row["coar"] == ev.coar
        assert row["joint_displacement"] == ev.joint_displacement
        assert row["manipulability"] == ev.manipulability
        assert (row["steps"], row["dof"]) == (ev.steps, ev.dof)
    assert payload["counts"] == {
        "tested": len(stored.records),
        "successes": len(stored.successes()),
        "minor_hits": len(stored.minor_hits()),
    }


def test_payload_records_the_best_designs_trajectories(stored: SearchResult) -> None:
    weights = {"coar": 3.0}
    payload = report_payload(stored, load_scene("example1"), top=4, weights=weights)
    best = [r.record for r in stored.ranked(weights, top=4)]
    assert [t["seq"] for t in payload["trajectories"]] == [r.seq for r in best]
    for traj, rec in zip(payload["trajectories"], best, strict=True):
        assert traj["matches"], "the recorded re-run must end as the stored evaluation"
        ev = rec.evaluation
        assert (traj["t0"], traj["t1"], traj["t2"]) == (ev.t0, ev.t1, ev.t2)
        frames = np.asarray(traj["frames"])
        # one pose per step, base + joints + end effector (zero-length links removed)
        assert frames.shape == (len(traj["coar"]) + 1, 2 * (ev.dof + 1))
        assert traj["t2"] - traj["t0"] == ev.steps
    assert payload["weights"]["coar"] == 3.0
    assert payload["weights"]["dof"] == 1.0


def test_payload_history_counts_each_generation(stored: SearchResult) -> None:
    payload = report_payload(stored, load_scene("example1"), top=1)
    history = payload["history"]
    assert sum(g["tested"] for g in history) == len(stored.records)
    assert sum(g["outcomes"].get("success", 0) for g in history) == len(stored.successes())
    assert [g["generation"] for g in history] == sorted({r.generation for r in stored.records})
    assert history[0] == {"generation": 0, "tested": 1, "outcomes": {"success": 1}}
    assert {"armbox", "python", "numpy", "pymunk"} <= set(payload["versions"])
    assert payload["settings"]["budget"] == 150


def test_payload_refuses_top_0(stored: SearchResult) -> None:
    with pytest.raises(ValueError, match="top must be >= 1"):
        report_payload(stored, load_scene("example1"), top=0)


def test_payload_of_a_run_without_successes() -> None:
    empty = SearchResult(0, "example1", SearchSettings(), (100.0,) * 5, ())
    payload = report_payload(empty, load_scene("example1"))
    assert payload["designs"] == []
    assert payload["trajectories"] == []
    json.dumps(payload, allow_nan=False)


# --------------------------------------------------------------------------- the page


def test_the_page_is_self_contained(stored: SearchResult) -> None:
    html = build_report(stored, load_scene("example1"), top=3)
    assert html.startswith("<!DOCTYPE html>")
    assert "@data@" not in html
    assert "/*@js*/" not in html
    assert "<!--@scene-->" not in html
    assert not re.search(r"<(iframe|object|embed)\b", html)
    links = re.findall(r"<link\b[^>]*>", html)  # only the inline icon
    assert len(links) == 1, links
    assert links[0].startswith('<link rel="icon" href="data:'), links
    assert not re.search(r"<script[^>]*\bsrc=", html)
    # nothing to fetch: the only URLs are the SVG namespace and data: images
    urls = set(re.findall(r"https?://[^\s\"'<>)]+", html))
    assert urls <= {"http://www.w3.org/2000/svg"}, urls
    for ref in re.findall(r'\b(?:href|src)="([^"]*)"', html):
        assert ref.startswith(("data:", "#")), ref
    assert "@import" not in html
    assert "url(" not in html


def test_the_data_block_round_trips_and_cannot_end_its_script(stored: SearchResult) -> None:
    html = build_report(stored, load_scene("example1"), top=2)
    block = re.search(
        r'<script type="application/json" id="armbox-data">(.*?)</script>', html, re.S
    )
    assert block is not None
    assert "<" not in block.group(1)
    payload = json.loads(block.group(1))
    assert len(payload["designs"]) == len(stored.successes()) + len(stored.minor_hits())


def test_a_description_with_markup_stays_text(stored: SearchResult) -> None:
    scene = load_scene("example1").replace(description="</script><!-- /*@js*/ @data@")
    html = build_report(stored, scene, top=1)
    assert html.count("</script>") == 2  # the data block's and the script's
    assert html.count('"use strict"') == 1


def test_the_page_uses_the_render_palette(stored: SearchResult) -> None:
    from armbox_gym.render import style

    html = build_report(stored, load_scene("example1"), top=1)
    for colour in (style.WALL, style.FIELD, style.POLE, style.TARGET, style.ARM, style.PATH):
        assert colour in html


def test_the_scene_svg_draws_every_wall_and_pole() -> None:
    scene = load_scene("example1")
    svg = scene_svg(scene)
    assert svg.count('class="wall"') == len(scene.walls)
    assert svg.count('class="pole"') == len(scene.route)
    assert svg.count('class="subgoal"') == len(scene.target.subgoals())
    assert 'id="arm"' in svg
    assert 'class="gate"' in svg
    assert 'class="fields"' in svg
    # y points down in SVG: a wall end at (x, y) is drawn at (x, -y)
    w = scene.walls[0]
    assert f'x1="{w.a[0]:.2f}" y1="{-w.a[1]:.2f}"' in svg


def test_png_bytes_round_trips_the_pixels() -> None:
    rng = np.random.default_rng(0)
    img = rng.integers(0, 256, size=(7, 5, 4), dtype=np.uint8)
    png = png_bytes(img)
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    idat = png[png.index(b"IDAT") + 4 : png.index(b"IEND") - 8]
    raw = np.frombuffer(zlib.decompress(idat), dtype=np.uint8).reshape(7, 1 + 5 * 4)
    assert (raw[:, 0] == 0).all()
    assert np.array_equal(raw[:, 1:].reshape(7, 5, 4), img)


def test_the_field_image_is_a_small_png() -> None:
    svg = scene_svg(load_scene("example1"))
    (data,) = re.findall(r'href="data:image/png;base64,([^"]+)"', svg)
    assert base64.b64decode(data)[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(data) < 60_000


def test_the_size_stays_small(stored: SearchResult, tmp_path: Path) -> None:
    out = write_report(tmp_path / "r.html", stored, load_scene("example1"), top=50)
    size = out.stat().st_size
    # 30 animated designs of about 150 steps each: well under the 3 MB of a full search
    assert size < MAX_BYTES / 3, size


def test_templates_are_package_data() -> None:
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())
    globs = config["tool"]["setuptools"]["package-data"]["agents"]
    templates = files("agents.report") / "templates"
    names = sorted(p.name for p in templates.iterdir())
    assert names == ["report.css", "report.html", "report.js"]
    for name in names:
        assert any(fnmatch(f"report/templates/{name}", g) for g in globs), name


# --------------------------------------------------------------------------- the command


def test_report_writes_beside_the_database(
    capsys: pytest.CaptureFixture[str], db: Path, stored: SearchResult
) -> None:
    code, out, err = run_cli(capsys, "report", str(db), "--top", "2")
    assert code == 0, err
    path = report_path(db, "example1", 1)
    assert path == db.parent / "small-example1-run1-report.html"
    assert out.startswith(f"report: {path} (")
    assert f"{len(stored.successes())} successful designs" in out
    assert path.read_text(encoding="utf-8").startswith("<!DOCTYPE html>")


def test_report_out_run_and_weights(
    capsys: pytest.CaptureFixture[str], db: Path, tmp_path: Path
) -> None:
    out = tmp_path / "mine.html"
    argv = ("report", str(db), "--run", "1", "--top", "1", "--out", str(out))
    code, _, err = run_cli(capsys, *argv, "--weights", "dof=0,coar=2")
    assert code == 0, err
    html = out.read_text(encoding="utf-8")
    payload = json.loads(
        re.search(r'id="armbox-data">(.*?)</script>', html, re.S).group(1)  # type: ignore[union-attr]
    )
    assert payload["weights"]["dof"] == 0.0
    assert payload["weights"]["coar"] == 2.0


@pytest.mark.parametrize(
    ("argv", "needles"),
    [
        (["report", "{missing}"], ["no results database at"]),
        (["report", "{db}", "--run", "7"], ["has no run 7", "run 1 (example1)"]),
        (["report", "{db}", "--top", "0"], ["--top", ">= 1", "armbox report --help"]),
        (["report", "{db}", "--weights", "dof=-1"], ["--weights", ">= 0"]),
        (["report", "{db}", "--out", "{tmp}/nope/r.html"], ["--out", "does not exist"]),
        (["report", "{foreign}"], ["not an armbox results file"]),
        (["report", "{db}", "--scene", "nosuchscene"], ["nosuchscene", "no shipped scene"]),
        (["report", "{db}", "--scene", "unibody"], ["not the one run 1 used", "--scene"]),
    ],
)
def test_report_errors_are_one_line(
    capsys: pytest.CaptureFixture[str],
    db: Path,
    tmp_path: Path,
    argv: list[str],
    needles: list[str],
) -> None:
    foreign = tmp_path / "foreign.sqlite"
    with sqlite3.connect(foreign) as conn:
        conn.execute("CREATE TABLE t (x)")
    names = {"db": db, "missing": tmp_path / "none.sqlite", "tmp": tmp_path, "foreign": foreign}
    code, out, err = run_cli(capsys, *(a.format(**names) for a in argv))
    assert code == 2
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("armbox: error:")
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])


def test_a_run_of_an_unshipped_scene_asks_for_its_file(tmp_path: Path) -> None:
    db = tmp_path / "custom.sqlite"
    with ResultStore(db) as store:
        store.create_run("my_car", "0" * 64, '{"initial_design": [100, 100]}')
    with pytest.raises(ReportError, match=r"'my_car'.*not a shipped scene.*--scene PATH"):
        load_run(db)
    ResultStore(tmp_path / "empty.sqlite").close()
    with pytest.raises(ReportError, match="holds no runs"):
        load_run(tmp_path / "empty.sqlite")


def test_the_page_scores_as_python_does_in_its_own_terms(stored: SearchResult) -> None:
    """The payload's measures reproduce the stored ranking through performance_scores."""
    payload = report_payload(stored, load_scene("example1"), top=1)
    ok = [d for d in payload["designs"] if d["outcome"] == Outcome.SUCCESS.value]
    p = performance_scores({c: [d[c] for d in ok] for c in SCORE_COLUMNS})
    ranked = stored.ranked()
    by_seq = {r.record.seq: r.score for r in ranked}
    for d, score in zip(ok, p, strict=True):
        assert math.isclose(by_seq[d["seq"]], float(score), rel_tol=0, abs_tol=0)


def test_a_full_example1_search_reports_in_under_3_mb(tmp_path: Path) -> None:
    from agents.heuristic_search import heuristic_search

    db = tmp_path / "full.sqlite"
    heuristic_search("example1", store=db, progress=False)  # the main job: about 1,100 designs
    result, scene, run = load_run(db)
    assert len(result.successes()) > 100
    out = write_report(tmp_path / "full.html", result, scene, run=run)
    assert out.stat().st_size <= MAX_BYTES  # measured: 0.68 MB (docs/results.md)
