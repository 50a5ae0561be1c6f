"""The heuristic search for feasible arm designs (paper section 4): the algorithm.

Starting from an initial design, each generation permutes the link lengths of every successful
and *minor-hit* design of the previous generation, two links at a time with the total length
constant (:func:`agents.permutations.two_link_permutations`); designs generated before are
eliminated before testing. The search ends when a generation yields no new success.

The search is deterministic: its test order is a pure function of the settings, the initial
design and the results so far. Every result is committed to a :class:`~agents.store.ResultStore`
as it arrives (:mod:`agents.search.runs`), so an interrupted search resumes where it stopped.
"""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Protocol

from agents.backends import Backend, Evaluator, SceneEvaluator, SerialBackend
from agents.permutations import add_link, normalize, two_link_permutations
from agents.search.result import SearchResult
from agents.search.runs import opened_store, start_run
from agents.search.settings import SearchSettings
from agents.store import DesignRecord, ResultStore, StoreError
from armbox_gym.core.types import Design, Evaluation, Outcome
from armbox_gym.scene.library import load_scene
from armbox_gym.scene.model import Scene

__all__ = ["SceneLike", "heuristic_search"]


class SceneLike(Protocol):
    """What the search needs of a scene (``armbox_gym.scene.library.Scene`` has it)."""

    @property
    def name(self) -> str:
        """The scene name (identifies runs in the store)."""
        ...

    @property
    def source_hash(self) -> str:
        """sha256 hex of the scene file (a changed file refuses resumption)."""
        ...

    @property
    def initial_design(self) -> Sequence[float]:
        """The initial design's link lengths, cm."""
        ...


def _expandable(ev: Evaluation, settings: SearchSettings) -> bool:
    return ev.outcome is Outcome.SUCCESS or (
        settings.expand_minor_hits and ev.outcome is Outcome.MINOR_HIT
    )


def heuristic_search(
    scene: str | Path | Scene | SceneLike,
    settings: SearchSettings = SearchSettings(),  # noqa: B008 (frozen, so safe to share)
    *,
    evaluator: Evaluator | None = None,
    backend: Backend | None = None,
    store: str | Path | ResultStore | None = None,
    resume: bool = False,
    progress: bool = True,
    initial_design: Sequence[float] | None = None,
) -> SearchResult:
    """Search for feasible designs by two-link permutations (paper section 4).

    Generation 0 is the initial design; if it is neither a success nor (with
    ``expand_minor_hits``) a minor hit and ``add_link_if_initial_fails`` is set, the design with
    one link more (:func:`agents.permutations.add_link`) is tested too, as a child of the
    initial design. Generation g+1 is the concatenation, in test order, of the permutations of
    every success and minor hit of generation g, without designs generated before. Generations
    are evaluated as batches through ``backend.map``; each result is committed as it arrives.
    The search stops after the first generation (g >= 1) without a success, when there is
    nothing left to permute, or when the budget is spent.

    Args:
        scene: a loaded :class:`~armbox_gym.scene.model.Scene`, or a scene name or file
            (loaded here, once, with :func:`~armbox_gym.scene.library.load_scene`). With an
            ``evaluator``, anything with ``name``, ``source_hash`` and ``initial_design``.
        settings: the search settings.
        evaluator: ``evaluator(lengths) -> Evaluation``; None evaluates in the scene object
            with :class:`~agents.backends.SceneEvaluator` (the backend hands it to each worker
            once). Must be deterministic for resumption.
        backend: where evaluations run; None runs them in this process. A backend passed in
            is not closed.
        store: a results database path or an open :class:`~agents.store.ResultStore`; None
            keeps results in memory only.
        resume: continue the latest run of this scene in ``store`` (a new run is started if
            there is none). Its scene file and settings (except the budget) must match.
        progress: show a tqdm progress bar on stderr.
        initial_design: link lengths in cm overriding the scene's initial design.

    Returns:
        The search's records and ranking helpers.

    Raises:
        StoreError: if the store is not an armbox results file, or a resumed run used a
            different scene file, settings or initial design (the message says which).
        KeyboardInterrupt: after Ctrl-C, once the results committed so far are safe; a
            message on stderr says how to resume.
    """
    if isinstance(scene, (str, Path)):
        scene = load_scene(scene)
    initial = normalize(scene.initial_design if initial_design is None else initial_design)
    if not initial or any(x < 0 for x in initial):
        raise ValueError(f"initial design must be non-empty non-negative lengths, got {initial}")
    if settings.reduce_link is not None and settings.reduce_link >= len(initial):
        raise ValueError(
            f"reduce_link={settings.reduce_link} is out of range for the "
            f"{len(initial)}-link initial design {initial}"
        )
    if evaluator is None:
        if not isinstance(scene, Scene):
            raise TypeError(
                f"heuristic_search needs an evaluator for {scene!r}, which is not a Scene"
            )
        # the added link (section 4) splits the last non-zero link of *this* initial design
        split = max((k for k, x in enumerate(initial) if x > 0), default=None)
        evaluator = SceneEvaluator(scene, split_link=split)
    own_backend = backend is None
    runner: Backend = SerialBackend() if backend is None else backend

    with opened_store(store) as db:
        run_id = start_run(db, scene.name, scene.source_hash, settings, initial, resume)
        stored = db.results(run_id)
        search = _Search(settings, initial, evaluator, runner, db, run_id, stored, progress)
        try:
            stop_reason = search.run()
        except KeyboardInterrupt:
            search.close_progress()
            where = "in memory only: they are lost" if db.path == ":memory:" else db.path
            print(
                f"\nInterrupted: {len(search.records)} results of run {run_id} are committed "
                f"({where}). To resume, call heuristic_search({scene.name!r}, settings, "
                f"store={db.path!r}, resume=True) with the same settings.",
                file=sys.stderr,
            )
            raise
        finally:
            search.close_progress()
            if own_backend:
                runner.close()
        db.mark_finished(run_id)
        return SearchResult(
            run_id=run_id,
            scene=scene.name,
            settings=settings,
            initial_design=initial,
            records=tuple(search.records),
            finished=True,
            stop_reason=stop_reason,
            store_path=None if db.path == ":memory:" else db.path,
        )


class _Search:
    """The state of one search: records so far, generated designs, the stored prefix."""

    def __init__(
        self,
        settings: SearchSettings,
        initial: Design,
        evaluator: Evaluator,
        backend: Backend,
        store: ResultStore,
        run_id: int,
        stored: list[DesignRecord],
        progress: bool,
    ) -> None:
        from tqdm.auto import tqdm

        if [r.seq for r in stored] != list(range(len(stored))):
            raise StoreError(f"run {run_id} has gaps in its stored test order; cannot resume")
        self.settings = settings
        self.initial = initial
        self.evaluator = evaluator
        self.backend = backend
        self.store = store
        self.run_id = run_id
        self.stored = stored
        self.records: list[DesignRecord] = []
        self.seen: set[Design] = set()
        self.n_success = 0
        self.generation = 0
        self._bar = tqdm(
            total=0, unit="design", desc="designs", disable=not progress, dynamic_ncols=True
        )

    def close_progress(self) -> None:
        self._bar.close()

    def remaining(self) -> float:
        budget = self.settings.budget
        return float("inf") if budget is None else budget - len(self.records)

    def run(self) -> str:
        """Run the search to its end; returns the stop reason."""
        s = self.settings
        self.seen.add(self.initial)
        current = self.batch([(self.initial, None)])
        if (
            s.add_link_if_initial_fails
            and not _expandable(current[0].evaluation, s)
            and self.remaining() > 0
        ):
            added = add_link(self.initial)
            if added not in self.seen:
                self.seen.add(added)
                current += self.batch([(added, current[0].seq)])
        while True:
            if self.generation > 0 and not any(
                r.evaluation.outcome is Outcome.SUCCESS for r in current
            ):
                return "converged"
            candidates: list[tuple[Design, int | None]] = []
            for rec in current:
                if not _expandable(rec.evaluation, s):
                    continue
                for design in two_link_permutations(
                    rec.design, s.step, min_length=s.min_length, reduce_link=s.reduce_link
                ):
                    if design not in self.seen:  # eliminated before testing (section 4)
                        self.seen.add(design)
                        candidates.append((design, rec.seq))
            if not candidates:
                return "exhausted"
            room = self.remaining()
            if room <= 0:
                return "budget"
            truncated = len(candidates) > room
            if truncated:
                candidates = candidates[: int(room)]
            self.generation += 1
            current = self.batch(candidates)
            if truncated:
                return "budget"

    def batch(self, candidates: list[tuple[Design, int | None]]) -> list[DesignRecord]:
        """Evaluate one generation's candidates (reusing stored results), committing each."""
        g = self.generation
        self._bar.total += len(candidates)
        self._bar.refresh()
        out: list[DesignRecord] = []
        start = len(self.records)
        n_stored = max(0, min(len(candidates), len(self.stored) - start))
        for k in range(n_stored):
            rec = self.stored[start + k]
            design, parent = candidates[k]
            if (rec.design, rec.parent, rec.generation) != (design, parent, g):
                raise StoreError(
                    f"run {self.run_id}: stored result {rec.seq} is design {rec.design} "
                    f"(parent {rec.parent}, generation {rec.generation}) but the search now "
                    f"generates {design} (parent {parent}, generation {g}); the run was made "
                    "by a different search version or a non-deterministic evaluator"
                )
            self._accept(rec, out)
        todo = candidates[n_stored:]
        if todo:
            results = self.backend.map(self.evaluator, [d for d, _ in todo])
            with contextlib.closing(results):  # type: ignore[type-var]
                for (design, parent), evaluation in zip(todo, results, strict=False):
                    rec = self.store.add_result(
                        self.run_id, len(self.records), design, parent, g, evaluation
                    )
                    self._accept(rec, out)
            if len(out) != len(candidates):
                raise RuntimeError(
                    f"backend {self.backend!r} returned {len(out) - n_stored} results "
                    f"for {len(todo)} designs"
                )
        return out

    def _accept(self, rec: DesignRecord, out: list[DesignRecord]) -> None:
        self.records.append(rec)
        out.append(rec)
        if rec.evaluation.outcome is Outcome.SUCCESS:
            self.n_success += 1
        self._bar.update(1)
        self._bar.set_postfix(generation=self.generation, successes=self.n_success, refresh=False)
