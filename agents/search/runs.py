"""The store side of a search: opening the store, starting or resuming a run, reopening one.

A run is identified by its scene's name and ``source_hash`` (sha256 of the scene's content,
:meth:`~armbox_gym.scene.model.Scene.content_hash`) and by its settings, initial design
included (:func:`~agents.search.settings.run_settings_json`); a resumed run must match all of
them except the budget.
"""

from __future__ import annotations

import contextlib
import json
from collections.abc import Iterator, Sequence
from pathlib import Path

from agents.permutations import normalize
from agents.search.result import SearchResult
from agents.search.settings import SearchSettings, identity_keys, run_settings_json
from agents.store import ResultStore, RunInfo, StoreError, canonical_json

__all__ = ["describe_runs", "id_ranges", "load_result", "opened_store", "start_run", "stored_runs"]


@contextlib.contextmanager
def opened_store(store: str | Path | ResultStore | None) -> Iterator[ResultStore]:
    """A store to use: the one given (left open), or one opened here (closed on exit).

    Args:
        store: a results database path, an open store, or None for an in-memory store.
    """
    if isinstance(store, ResultStore):
        yield store
        return
    owned = ResultStore(":memory:" if store is None else store)
    try:
        yield owned
    finally:
        owned.close()


def start_run(
    db: ResultStore,
    scene_name: str,
    scene_hash: str,
    settings: SearchSettings,
    initial: Sequence[float],
    resume: bool,
) -> int:
    """The id of the run to continue (``resume`` and a matching latest run) or a new one.

    Args:
        db: the store.
        scene_name: the scene's name.
        scene_hash: sha256 hex of the scene file (``Scene.source_hash``).
        settings: the search settings.
        initial: the initial design, cm.
        resume: continue the latest run of the scene if there is one.

    Raises:
        StoreError: if the latest run used a different scene file, settings or initial design.
    """
    settings_json = run_settings_json(settings, initial)
    if resume:
        run = db.find_run(scene_name, settings_json, scene_hash, compare=identity_keys(settings))
        if run is not None:
            return run.id
    return db.create_run(scene_name, scene_hash, settings_json)


def load_result(db_path: str | Path, run_id: int | None = None) -> SearchResult:
    """Reopen a search run from its results database, for re-ranking and export.

    Args:
        db_path: the results database.
        run_id: the run; None for the latest run in the file.

    Returns:
        The run's records (``stop_reason`` is None: it is not stored).

    Raises:
        StoreError: if the file is missing, empty, not an armbox results database, corrupt,
            or has no such run. The file is opened read-only: nothing is created or changed.
    """
    with ResultStore(db_path, readonly=True) as db:
        if run_id is None:
            runs = db.runs()
            if not runs:
                raise StoreError(f"{db_path} has no runs")
            run = runs[-1]
        else:
            run = db.get_run(run_id)
        try:
            stored = json.loads(run.settings)
            initial = normalize(stored.pop("initial_design", ()))
            settings = SearchSettings.from_json(canonical_json(stored))
        except (ValueError, TypeError, AttributeError, KeyError) as exc:
            raise StoreError(
                f"{db_path}: run {run.id}'s settings are not search settings "
                f"({' '.join(str(exc).split())[:120]}); the database was changed by something "
                "other than armbox"
            ) from None
        return SearchResult(
            run_id=run.id,
            scene=run.scene,
            settings=settings,
            initial_design=initial,
            records=tuple(db.results(run.id)),
            finished=run.finished is not None,
            stop_reason=None,
            store_path=str(db_path),
        )


def stored_runs(db_path: str | Path) -> list[RunInfo]:
    """The runs already in a results database, oldest first; [] if the file does not exist.

    The file is opened read-only: a missing or empty file is not created.

    Raises:
        StoreError: if the file is not an armbox results database (it is left untouched).
    """
    path = Path(db_path)
    if not path.exists() or (path.is_file() and path.stat().st_size == 0):
        return []
    with ResultStore(path, readonly=True) as db:
        return db.runs()


def id_ranges(ids: Sequence[int]) -> str:
    """Run ids as ranges: ``[1, 2, 3, 5]`` -> ``"1-3, 5"``.

    >>> id_ranges([1, 2, 3, 5]), id_ranges([4])
    ('1-3, 5', '4')
    """
    ordered = sorted(set(ids))
    parts: list[str] = []
    i = 0
    while i < len(ordered):
        j = i
        while j + 1 < len(ordered) and ordered[j + 1] == ordered[j] + 1:
            j += 1
        parts.append(str(ordered[i]) if i == j else f"{ordered[i]}-{ordered[j]}")
        i = j + 1
    return ", ".join(parts)


def describe_runs(runs: Sequence[RunInfo]) -> str:
    """What a store holds, for messages: ``"runs 1-2 (example1)"``, or per scene if several.

    >>> r = [RunInfo(i, s, "", "{}", "0", "", None) for i, s in [(1, "a"), (2, "a"), (3, "b")]]
    >>> describe_runs(r[:2]), describe_runs(r)
    ('runs 1-2 (a)', 'runs 1-3 (a: 1-2, b: 3)')
    """
    if not runs:
        return "no runs"
    ids = [r.id for r in runs]
    head = f"run {ids[0]}" if len(ids) == 1 else f"runs {id_ranges(ids)}"
    scenes: dict[str, list[int]] = {}
    for r in runs:
        scenes.setdefault(r.scene, []).append(r.id)
    if len(scenes) == 1:
        return f"{head} ({next(iter(scenes))})"
    return f"{head} (" + ", ".join(f"{s}: {id_ranges(v)}" for s, v in scenes.items()) + ")"
