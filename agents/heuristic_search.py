"""The heuristic search for feasible arm designs (paper section 4) and its ranking (section 5).

Starting from an initial design, each generation permutes the link lengths of every successful
and *minor-hit* design of the previous generation, two links at a time with the total length
constant (:func:`agents.permutations.two_link_permutations`); designs generated before are
eliminated before testing. The search ends when a generation yields no new success. The
successful designs are then ranked by the performance score P of eq. (25).

The search is deterministic: its test order is a pure function of the settings, the initial
design and the results so far. Every result is committed to a :class:`~agents.store.ResultStore`
as it arrives, so an interrupted search (Ctrl-C, a killed process) resumes where it stopped
(``resume=True``) and ends with exactly the records of an uninterrupted one, provided the
evaluator is deterministic.

Example (``"example_search_1"`` stands for any scene name or file ``load_scene`` accepts)::

    from agents.heuristic_search import SearchSettings, heuristic_search
    from agents.backends import ProcessPoolBackend

    with ProcessPoolBackend(workers=8) as backend:
        result = heuristic_search("example_search_1", SearchSettings(step=10.0),
                                  backend=backend, store="search1.sqlite", resume=True)
    print(result.to_markdown(top=10))
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import sys
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import asdict, dataclass, fields
from pathlib import Path
from typing import Any, NamedTuple, Protocol

from agents.backends import Backend, Evaluator, SceneEvaluator, SerialBackend
from agents.permutations import add_link, normalize, two_link_permutations
from agents.store import DesignRecord, ResultStore, StoreError, canonical_json
from armbox_gym.core.types import Design, Evaluation, Outcome

__all__ = [
    "DesignRecord",
    "RankedDesign",
    "SceneLike",
    "SearchResult",
    "SearchSettings",
    "heuristic_search",
    "load_result",
]


@dataclass(frozen=True)
class SearchSettings:
    """Settings of a heuristic design search (paper section 4)."""

    step: float = 10.0
    """Length moved between two links per permutation, cm (the paper uses 10 cm)."""
    min_length: float = 0.0
    """Shortest allowed link, cm. Zero lets the search remove links (minimising the DOF)."""
    reduce_link: int | None = None
    """The *reduced heuristic search*: only take length from this link (0-based), or None."""
    add_link_if_initial_fails: bool = True
    """If the initial design fails, also test it with one link more (split last link)."""
    budget: int | None = None
    """Maximum number of evaluations, or None. May change when resuming (it only truncates)."""
    expand_minor_hits: bool = True
    """Permute minor-hit designs too (the paper does: they often lead to successes)."""

    RESUMABLE = ("budget",)
    """Settings that may differ when a run is resumed; every other one must match."""

    def __post_init__(self) -> None:
        if not self.step > 0:
            raise ValueError(f"step must be > 0 cm, got {self.step}")
        if not self.min_length >= 0:
            raise ValueError(f"min_length must be >= 0 cm, got {self.min_length}")
        if self.reduce_link is not None and self.reduce_link < 0:
            raise ValueError(f"reduce_link must be a 0-based link index, got {self.reduce_link}")
        if self.budget is not None and self.budget < 1:
            raise ValueError(f"budget must be >= 1 evaluation or None, got {self.budget}")

    def to_dict(self) -> dict[str, Any]:
        """The settings as a plain dict."""
        return asdict(self)

    def to_json(self) -> str:
        """The settings as canonical JSON (sorted keys, compact)."""
        return canonical_json(self.to_dict())

    @classmethod
    def from_json(cls, text: str) -> SearchSettings:
        """Settings from :meth:`to_json` output (unknown keys are ignored)."""
        data = json.loads(text)
        names = {f.name for f in fields(cls)}
        return cls(**{k: v for k, v in data.items() if k in names})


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


class RankedDesign(NamedTuple):
    """A successful design with its performance score P (eq. 25; lower is better)."""

    record: DesignRecord
    score: float


_TABLE_MEASURES = ("S02", "R02", "ŵ12", "DOF", "COAR02", "P")


@dataclass(frozen=True)
class SearchResult:
    """The records of a search run, with ranking and Table 1 style export.

    Attributes:
        run_id: the run's id in its store.
        scene: the scene name.
        settings: the search settings.
        initial_design: the initial design, cm.
        records: every tested design in test order (``records[k].seq == k``).
        finished: whether the search ran to its end (not interrupted).
        stop_reason: ``"converged"`` (a generation without a new success), ``"exhausted"``
            (nothing left to permute), ``"budget"``, or None if not known (a loaded run).
        store_path: the results database, or None for an in-memory store.
    """

    run_id: int
    scene: str
    settings: SearchSettings
    initial_design: Design
    records: tuple[DesignRecord, ...]
    finished: bool = True
    stop_reason: str | None = None
    store_path: str | None = None

    def successes(self) -> list[DesignRecord]:
        """The successful designs, in test order."""
        return [r for r in self.records if r.evaluation.outcome is Outcome.SUCCESS]

    def minor_hits(self) -> list[DesignRecord]:
        """The minor-hit designs, in test order."""
        return [r for r in self.records if r.evaluation.outcome is Outcome.MINOR_HIT]

    def ranked(
        self, weights: Mapping[str, float] | None = None, top: int | None = None
    ) -> list[RankedDesign]:
        """The successful designs by ascending P of eq. (25), ties broken by test order.

        Args:
            weights: the k's of eq. (25) by measure name ("dof", "coar", "joint_displacement",
                "manipulability", "steps"); missing ones are 1 (the paper's choice).
            top: keep only the best ``top`` designs; None keeps all.

        Returns:
            The ranked designs with their scores.
        """
        from armbox_gym.core.metrics import evaluation_scores

        ok = self.successes()
        if not ok:
            return []
        scores = evaluation_scores([r.evaluation for r in ok], weights)
        ranked = sorted(
            (RankedDesign(r, float(p)) for r, p in zip(ok, scores, strict=True)),
            key=lambda x: (x.score, x.record.seq),
        )
        return ranked if top is None else ranked[:top]

    def table(
        self,
        weights: Mapping[str, float] | None = None,
        top: int | None = None,
        order: str = "rank",
    ) -> tuple[list[str], list[list[str]]]:
        """The paper's Table 1 as header and rows of strings.

        Columns: # | L1..Ln (cm) | S02 | R02 | ŵ12 | DOF | COAR02 | P, where ``#`` numbers the
        rows from 1 in the listed order.

        Args:
            weights: the k's of eq. (25), see :meth:`ranked`.
            top: list only the best ``top`` designs (by P) ; None lists all successes.
            order: ``"rank"`` (ascending P) or ``"seq"`` (test order, as in the paper).

        Returns:
            (header, rows).
        """
        if order not in ("rank", "seq"):
            raise ValueError(f"order must be 'rank' or 'seq', got {order!r}")
        ranked = self.ranked(weights, top)
        if order == "seq":
            ranked.sort(key=lambda x: x.record.seq)
        n = max((len(x.record.design) for x in ranked), default=len(self.initial_design))
        header = ["#", *(f"L{i + 1} (cm)" for i in range(n)), *_TABLE_MEASURES]
        rows = []
        for k, (rec, score) in enumerate(ranked, start=1):
            ev = rec.evaluation
            lengths = [f"{x:g}" for x in rec.design] + [""] * (n - len(rec.design))
            rows.append(
                [
                    str(k),
                    *lengths,
                    str(ev.steps),
                    f"{ev.joint_displacement:.2f}",
                    f"{ev.manipulability:.2f}",
                    str(ev.dof),
                    f"{ev.coar:.2f}",
                    f"{score:.2f}",
                ]
            )
        return header, rows

    def to_markdown(
        self,
        weights: Mapping[str, float] | None = None,
        top: int | None = None,
        order: str = "rank",
    ) -> str:
        """The successful designs as a Markdown table in the format of the paper's Table 1.

        Args:
            weights: the k's of eq. (25), see :meth:`ranked`.
            top: list only the best ``top`` designs; None lists all successes.
            order: ``"rank"`` (ascending P) or ``"seq"`` (test order).

        Returns:
            The table, one line per design, ending in a newline.
        """
        header, rows = self.table(weights, top, order)
        lines = ["| " + " | ".join(header) + " |", "|" + "---:|" * len(header)]
        lines += ["| " + " | ".join(row) + " |" for row in rows]
        return "\n".join(lines) + "\n"

    def to_csv(
        self,
        path: str | Path | None = None,
        weights: Mapping[str, float] | None = None,
        top: int | None = None,
        order: str = "rank",
    ) -> str:
        """The Table 1 rows as CSV (UTF-8), written to ``path`` if given.

        Args:
            path: a file to write, or None.
            weights: the k's of eq. (25), see :meth:`ranked`.
            top: list only the best ``top`` designs; None lists all successes.
            order: ``"rank"`` (ascending P) or ``"seq"`` (test order).

        Returns:
            The CSV text.
        """
        header, rows = self.table(weights, top, order)
        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator="\n")
        writer.writerow(header)
        writer.writerows(rows)
        text = buffer.getvalue()
        if path is not None:
            Path(path).write_text(text, encoding="utf-8")
        return text


def _run_settings_json(settings: SearchSettings, initial: Design) -> str:
    """What a run stores as its settings: the search settings plus the initial design."""
    return canonical_json({**settings.to_dict(), "initial_design": list(initial)})


def _identity_keys(settings: SearchSettings) -> list[str]:
    keys = [k for k in settings.to_dict() if k not in SearchSettings.RESUMABLE]
    return [*keys, "initial_design"]


@contextlib.contextmanager
def _opened_store(store: str | Path | ResultStore | None) -> Iterator[ResultStore]:
    if isinstance(store, ResultStore):
        yield store
        return
    owned = ResultStore(":memory:" if store is None else store)
    try:
        yield owned
    finally:
        owned.close()


def _expandable(ev: Evaluation, settings: SearchSettings) -> bool:
    return ev.outcome is Outcome.SUCCESS or (
        settings.expand_minor_hits and ev.outcome is Outcome.MINOR_HIT
    )


def heuristic_search(
    scene: str | Path | SceneLike,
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
        scene: a scene name or file (loaded with ``armbox_gym.scene.load_scene``) or a loaded
            scene: anything with ``name``, ``source_hash`` and ``initial_design``.
        settings: the search settings.
        evaluator: ``evaluator(lengths) -> Evaluation``; None evaluates in the scene with
            :class:`~agents.backends.SceneEvaluator`. Must be deterministic for resumption.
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
        from armbox_gym.scene.library import load_scene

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
        # A scene from a file travels to workers as its path; one without a file, as itself.
        path = getattr(scene, "path", None)
        split = max((k for k, x in enumerate(initial) if x > 0), default=None)
        evaluator = SceneEvaluator(scene if path is None else path, scene.source_hash, split)
    settings_json = _run_settings_json(settings, initial)
    own_backend = backend is None
    runner: Backend = SerialBackend() if backend is None else backend

    with _opened_store(store) as db:
        run_id: int | None = None
        if resume:
            run = db.find_run(
                scene.name, settings_json, scene.source_hash, compare=_identity_keys(settings)
            )
            run_id = None if run is None else run.id
        if run_id is None:
            run_id = db.create_run(scene.name, scene.source_hash, settings_json)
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


def load_result(db_path: str | Path, run_id: int | None = None) -> SearchResult:
    """Reopen a search run from its results database, for re-ranking and export.

    Args:
        db_path: the results database.
        run_id: the run; None for the latest run in the file.

    Returns:
        The run's records (``stop_reason`` is None: it is not stored).

    Raises:
        StoreError: if the file is not an armbox results database or has no such run.
    """
    if not Path(db_path).exists():
        raise StoreError(f"{db_path} does not exist")
    with ResultStore(db_path) as db:
        if run_id is None:
            runs = db.runs()
            if not runs:
                raise StoreError(f"{db_path} has no runs")
            run = runs[-1]
        else:
            run = db.get_run(run_id)
        stored = json.loads(run.settings)
        initial = normalize(stored.pop("initial_design", ()))
        return SearchResult(
            run_id=run.id,
            scene=run.scene,
            settings=SearchSettings.from_json(canonical_json(stored)),
            initial_design=initial,
            records=tuple(db.results(run.id)),
            finished=run.finished is not None,
            stop_reason=None,
            store_path=str(db_path),
        )
