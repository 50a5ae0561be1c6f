"""Building a search report: open a run and its scene, gather the payload, write the page.

>>> report_path("results/armbox-results.sqlite", "example1", 2).as_posix()
'results/armbox-results-example1-run2-report.html'
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np

from agents.report.page import render_page
from agents.report.payload import DEFAULT_TOP, report_payload
from agents.report.scene_svg import scene_svg
from agents.search.result import SearchResult
from agents.search.runs import describe_runs, load_result, stored_runs
from agents.store import RunInfo, StoreError
from armbox_gym.core.files import atomic_write_text
from armbox_gym.scene.library import list_scenes, load_scene
from armbox_gym.scene.model import Scene, SceneError

__all__ = ["ReportError", "build_report", "load_run", "report_path", "write_report"]


class ReportError(ValueError):
    """A report that cannot be made as asked (no database, no such run, wrong scene file)."""


def report_path(db: str | Path, stem: str, run_id: int | None = None) -> Path:
    """Where a run's report goes by default: ``<db stem>-<stem>-run<N>-report.html`` beside it.

    Args:
        db: the results database.
        stem: the scene *file*'s stem (never the name written inside the file, which is display
            text and may hold ``/``).
        run_id: the run (two runs of one scene, two reports); None leaves it out.
    """
    run = "" if run_id is None else f"-run{run_id}"
    return Path(db).with_name(f"{Path(db).stem}-{stem}{run}-report.html")


def load_run(
    db: str | Path, run_id: int | None = None, scene: str | Path | None = None
) -> tuple[SearchResult, Scene, RunInfo]:
    """A stored run, the scene it ran in and its row in the store.

    Args:
        db: the results database.
        run_id: the run; None for the latest.
        scene: the scene file (or shipped name) the run used; None loads the shipped scene of
            the run's name.

    Returns:
        (the run's result, its scene, its run row).

    Raises:
        ReportError: for a missing database, an unknown run, a run of a scene that is not
            shipped without ``scene``, or a scene whose content differs from the run's.
    """
    if not Path(db).is_file():
        raise ReportError(f"no results database at {db}")
    try:
        runs = stored_runs(db)
        if not runs:
            if Path(db).stat().st_size == 0:
                load_result(db)  # says so: an empty file is not a results database
            raise ReportError(f"{db} holds no runs")
        if run_id is not None and all(r.id != run_id for r in runs):
            raise ReportError(f"{db} has no run {run_id}; it holds {describe_runs(runs)}")
        result = load_result(db, run_id)
    except StoreError as exc:
        raise ReportError(str(exc)) from None
    info = next(r for r in runs if r.id == result.run_id)
    if scene is None and info.scene not in list_scenes():
        raise ReportError(
            f"run {info.id} of {db} used scene {info.scene!r}, which is not a shipped scene; "
            "pass its file with --scene PATH"
        )
    try:
        loaded = load_scene(info.scene if scene is None else scene)
    except (SceneError, OSError) as exc:
        raise ReportError(" ".join(str(exc).split())) from None
    if loaded.source_hash != info.scene_hash:
        raise ReportError(
            f"scene {loaded.name!r} ({loaded.path}) is not the one run {info.id} used (its "
            f"content hash is {loaded.source_hash[:12]}..., the run's {info.scene_hash[:12]}...); "
            "pass the run's scene file with --scene PATH"
        )
    return result, loaded, info


def build_report(
    result: SearchResult,
    scene: Scene,
    *,
    top: int = DEFAULT_TOP,
    weights: Mapping[str, float] | None = None,
    run: RunInfo | None = None,
) -> str:
    """The report of a search run as one self-contained HTML page.

    Args:
        result: the run.
        scene: its scene.
        top: animate the best ``top`` designs by P.
        weights: the eq. (25) weights the page starts with.
        run: the run's row in the store, if known (times, scene hash, armbox version).

    Returns:
        The HTML text.
    """
    payload = report_payload(result, scene, top=top, weights=weights, run=run)
    frames = [np.reshape(f, (-1, 2)) for t in payload["trajectories"] for f in t["frames"]]
    title = f"armbox search report: {scene.name}, run {result.run_id}"
    return render_page(payload, scene_svg(scene, frames), title)


def write_report(
    path: str | Path,
    result: SearchResult,
    scene: Scene,
    *,
    top: int = DEFAULT_TOP,
    weights: Mapping[str, float] | None = None,
    run: RunInfo | None = None,
) -> Path:
    """Write :func:`build_report`'s page to ``path`` (UTF-8, atomically); return the path."""
    return atomic_write_text(path, build_report(result, scene, top=top, weights=weights, run=run))
