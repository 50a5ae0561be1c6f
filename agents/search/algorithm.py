"""The heuristic search for feasible arm designs (paper section 4): the algorithm.

Starting from an initial design, each generation permutes the link lengths of every successful
and *minor-hit* design of the previous generation, two links at a time with the total length
constant (:func:`agents.permutations.two_link_permutations`); designs generated before are
eliminated before testing. The search ends when a generation yields no new success.

The search is deterministic: its test order is a pure function of the settings, the initial
design and the results so far. Results are committed to a :class:`~agents.store.ResultStore`
in test order as they arrive, a batch per transaction (see :data:`COMMIT_INTERVAL` and
:mod:`agents.search.runs`), so an interrupted search resumes where it stopped.
"""

from __future__ import annotations

import contextlib
import dataclasses
import gc
import itertools
import sys
import time
from collections import deque
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple, Protocol

from agents.executors import Backend, Evaluator, Pending, SceneEvaluator, SerialBackend
from agents.permutations import add_link, normalize, obeys_min_link_length, two_link_permutations
from agents.search.result import SearchResult
from agents.search.runs import opened_store, start_run
from agents.search.settings import SearchSettings, check_for_design
from agents.store import DesignRecord, ResultStore, StoredRow, StoreError, stored_record
from armbox_gym.core.design_space import format_design
from armbox_gym.core.kinematics import MAX_LINKS
from armbox_gym.core.types import Design, Evaluation, Outcome
from armbox_gym.scene.library import load_scene
from armbox_gym.scene.model import Scene

__all__ = ["ALREADY_FINISHED", "COMMIT_INTERVAL", "SceneLike", "heuristic_search"]

ALREADY_FINISHED = "already finished"
"""``stop_reason`` of a resumed run that had finished: nothing was evaluated or changed."""

COMMIT_INTERVAL = 0.25
"""Seconds between commits: the results collected since the last commit are committed in one
transaction once this much time has passed, and when the search stops. A killed search loses
at most this much work; an interrupted one, or one stopped by an error, loses nothing (it
commits what it has collected before it ends). Committing every chunk instead cost the parent
about 0.3 ms per chunk, a tenth of its time in a compiled search on two workers."""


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


def _children(design: Design, evaluation: Evaluation, s: SearchSettings) -> list[Design] | None:
    """The design's two-link permutations if it is expanded, else None."""
    if not _expandable(evaluation, s):
        return None
    return two_link_permutations(
        design,
        s.step,
        min_length=s.min_length,
        reduce_link=s.reduce_link,
        min_link_length=s.link_rule,
    )


class _Chunk(NamedTuple):
    """A chunk's results as the search takes them (:class:`_FollowUp` makes it)."""

    rows: list[StoredRow]
    """The results' ``designs`` rows (:func:`agents.store.stored_record`), in order."""
    records: list[DesignRecord]
    """The records they read back as."""
    children: list[list[Design] | None]
    """Each design's permutations if it is expanded, else None, without the designs the chunk
    itself holds or an earlier design of the chunk generated (which the search has seen
    before it comes to them)."""


@dataclass(frozen=True)
class _FollowUp:
    """What a chunk's worker does with its results (``then`` of ``Backend.submit``).

    It makes the rows to insert, the records and the children (before the search's duplicate
    elimination, which needs its state; see :class:`_Chunk`), so that the work scales with the
    workers.

    Attributes:
        settings: the search settings.
        run_id: the run the rows belong to.
        start: ``seq`` of the chunk's first design.
        entries: ``(parent, generation)`` of each design of the chunk.
    """

    settings: SearchSettings
    run_id: int
    start: int
    entries: list[tuple[int | None, int]]

    def __call__(self, designs: list[Design], evaluations: list[Evaluation]) -> _Chunk:
        rows: list[StoredRow] = []
        records: list[DesignRecord] = []
        children: list[list[Design] | None] = []
        known = set(designs)
        for seq, design, evaluation, (parent, g) in zip(
            range(self.start, self.start + len(designs)),
            designs,
            evaluations,
            self.entries,
            strict=True,
        ):
            row, record = stored_record(self.run_id, seq, design, parent, g, evaluation)
            rows.append(row)
            records.append(record)
            permutations = _children(design, evaluation, self.settings)
            if permutations is not None:
                permutations = [d for d in permutations if d not in known]
                known.update(permutations)
            children.append(permutations)
        return _Chunk(rows, records, children)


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
            with :class:`~agents.executors.SceneEvaluator` (the backend hands it to each worker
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
        The search's records and ranking helpers. Resuming a run that already finished
        (converged, or stopped by its budget) replays its stored records; if that evaluates
        nothing new (the search had converged, or the budget is not larger), nothing changes,
        its finish time included, and the result holds its stored records with
        ``stop_reason`` :data:`ALREADY_FINISHED`.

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
    check_for_design(settings, initial)
    if settings.min_link_length is None:  # the scene's rule (0 for one without the key)
        hardware = getattr(scene, "hardware", None)
        rule = 0.0 if hardware is None else float(hardware.min_link_length)
        settings = dataclasses.replace(settings, min_link_length=rule)
    if not obeys_min_link_length(initial, settings.link_rule):
        short = [f"{x:g}" for x in initial if 0.0 < x < settings.link_rule]
        raise ValueError(
            f"the initial design {format_design(initial)} has links of {', '.join(short)} cm, "
            f"shorter than min_link_length = {settings.link_rule:g} cm (a link is either removed, "
            "0, or at least that long); give an initial design that obeys it"
        )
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
        finished_before = resume and db.get_run(run_id).finished is not None
        search = _Search(settings, initial, evaluator, runner, db, run_id, stored, progress)
        try:
            with _no_collections() as freeze:
                search.freeze = freeze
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
        records = tuple(search.records)
        if finished_before and len(records) <= len(stored):
            # Nothing new (the stored prefix replayed, no evaluation): the run stays as it was.
            stop_reason, records = ALREADY_FINISHED, tuple(stored)
        else:
            db.mark_finished(run_id)
        return SearchResult(
            run_id=run_id,
            scene=scene.name,
            settings=settings,
            initial_design=initial,
            records=records,
            finished=True,
            stop_reason=stop_reason,
            store_path=None if db.path == ":memory:" else db.path,
        )


@contextlib.contextmanager
def _no_collections() -> Iterator[bool]:
    """Python's cyclic garbage collector kept away from the search's objects while it runs.

    A search makes long-lived objects (its records) and almost no cyclic garbage (10 cycles in
    a whole serial unibody search with the collector off), yet every collection scanned them:
    automatic full collections cost a full unibody search on two workers (9,744 designs)
    43-95 ms of the parent's 0.29-0.34 s of CPU, in pauses of up to 58 ms that stalled both
    workers, and a young collection at each commit still cost about 2 us per design. So the
    collector is off, and each commit (:meth:`_Search.flush`) moves every object alive into
    the permanent generation (``gc.freeze``, which scans nothing); when the search ends they
    join the oldest generation (``gc.unfreeze``) as if they had survived the collections they
    missed, and the collector's state is restored.

    A process that froze objects itself (a server before it forks, say) keeps them frozen: the
    search then collects the young generations at each commit instead.

    Yields:
        Whether the search's commits freeze (True) or collect (False).
    """
    enabled = gc.isenabled()
    freeze = gc.get_freeze_count() == 0
    gc.disable()
    try:
        yield freeze
    finally:
        if freeze:
            gc.unfreeze()
        if enabled:
            gc.enable()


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
        self.order: list[tuple[Design, int | None, int]] = []
        """Every design generated so far as ``(design, parent, generation)``, indexed by seq."""
        self.seen: set[Design] = set()
        self.has_success: set[int] = set()
        """The generations with a success among the designs expanded so far."""
        self.limit = sys.maxsize if settings.budget is None else settings.budget
        """At most this many designs are tested (the budget)."""
        self.n_success = 0
        self.generation = 0
        self._rows: list[StoredRow] = []
        """The rows of the results evaluated and expanded, in order, not yet committed."""
        self._records: list[DesignRecord] = []
        """Their records (reported once committed)."""
        self._committed_at = time.monotonic()
        self.freeze = False
        """Whether each commit freezes the objects alive (see :func:`_no_collections`)."""
        self._bar = tqdm(
            total=0, unit="design", desc="designs", disable=not progress, dynamic_ncols=True
        )

    def close_progress(self) -> None:
        self._bar.close()

    def run(self) -> str:
        """Run the search to its end; returns the stop reason.

        The search is breadth first, so it is a queue: :attr:`order` holds every design
        generated so far, in test order (its index is the design's ``seq``), and accepting a
        record appends its new children. Chunks of the queue are submitted to the backend
        ahead of the record being accepted -- a generation's children as soon as their parents
        are known, before the generation is complete -- up to the backend's window, and are
        collected, expanded, committed and accepted strictly in order. The children of a
        collected chunk are submitted before it is committed, and a commit (one transaction)
        takes every result collected in the last :data:`COMMIT_INTERVAL`, so the workers never
        wait on the store. So
        the records, their ``seq`` and the stop reason are those of evaluating one generation
        after another (paper section 4); a chunk evaluated ahead of a stop is discarded.
        """
        self.seen.add(self.initial)
        self.order.append((self.initial, None, 0))
        self._bar.total = 1
        window, max_chunk = self.backend.capacity(self.evaluator)
        pending: deque[tuple[int, int, Pending | None]] = deque()
        submitted = 0

        def fill() -> None:
            """Submit chunks of the queue until ``window`` are pending or nothing is left."""
            nonlocal submitted
            available = min(len(self.order), self.limit)
            while len(pending) < window and submitted < available:
                if submitted < len(self.stored):  # resuming: reuse the stored prefix
                    end = min(available, len(self.stored))
                    pending.append((submitted, end, None))
                else:
                    size = min(max_chunk, max(1, -(-(available - submitted) // window)))
                    end = min(available, submitted + size)
                    if window == 1:  # nothing to overlap: never evaluate ahead of a stop
                        g = self.order[submitted][2]
                        end = next((k for k in range(submitted, end) if self.order[k][2] != g), end)
                    entries = self.order[submitted:end]
                    then = _FollowUp(
                        self.settings, self.run_id, submitted, [(p, g) for _, p, g in entries]
                    )
                    chunk = self.backend.submit(self.evaluator, [d for d, _, _ in entries], then)
                    pending.append((submitted, end, chunk))
                submitted = end

        try:
            while True:
                fill()
                if not pending:  # pragma: no cover - every path below returns first
                    raise RuntimeError("the search queue ran dry without a stop reason")
                start, end, chunk = pending.popleft()
                report = chunk is None
                if chunk is None:
                    stop = self._reuse(start, end)
                else:
                    stop = self._take(start, end, chunk)
                    if stop is None:
                        fill()  # the workers get the new children before this commits
                    if stop is not None or self._commit_due():
                        self.flush()
                        report = True
                # progress counts the designs evaluated (commits follow within COMMIT_INTERVAL);
                # the generation and successes are updated at each commit (formatting them for
                # every chunk cost a few per cent of the search's own time)
                if report:
                    self._bar.set_postfix(
                        generation=self.generation, successes=self.n_success, refresh=False
                    )
                self._bar.update(len(self.records) + len(self._records) - self._bar.n)
                if stop is not None:
                    self._bar.total = self._bar.n  # the designs queued beyond the stop: untested
                    self._bar.refresh()
                    return stop
        except BaseException:
            with contextlib.suppress(Exception):  # keep what was evaluated (a prefix)
                self.flush()
            raise
        finally:
            for _, _, chunk in pending:  # stopped or interrupted: drop the chunks ahead
                if chunk is not None:
                    chunk.cancel()

    def _commit_due(self) -> bool:
        return time.monotonic() - self._committed_at >= COMMIT_INTERVAL

    def flush(self) -> None:
        """Commit the uncommitted results in one transaction, then report them.

        Also freezes the objects alive, or collects the young generations if the process had
        objects frozen already (see :func:`_no_collections`).
        """
        if self._rows:
            self.store.add_rows(self._rows)
            self.records += self._records
            self._rows, self._records = [], []
        if self.freeze:
            gc.freeze()
        else:
            gc.collect(1)
        self._committed_at = time.monotonic()

    def _take(self, start: int, end: int, chunk: Pending) -> str | None:
        """Expand the evaluated designs ``order[start:end]`` (waits for them); the stop reason.

        Their rows and records wait for the next commit; designs after a stop are dropped
        (evaluated ahead, never committed).
        """
        result = chunk.result()
        if not isinstance(result, _Chunk) or [r.seq for r in result.records] != list(
            range(start, end)
        ):
            raise RuntimeError(
                f"backend {self.backend!r} did not return the results of designs {start}..{end - 1}"
            )
        taken, stop = self._advance(start, result.records, result.children)
        self._rows += result.rows[:taken]
        self._records += result.records[:taken]
        return stop

    def _reuse(self, start: int, end: int) -> str | None:
        """Accept the stored records ``order[start:end]`` (resuming); the stop reason."""
        found = self.stored[start:end]
        for rec in found:
            design, parent, g = self.order[rec.seq]
            if (rec.design, rec.parent, rec.generation) != (design, parent, g):
                raise StoreError(
                    f"run {self.run_id}: stored result {rec.seq} is design {rec.design} "
                    f"(parent {rec.parent}, generation {rec.generation}) but the search "
                    f"now generates {design} (parent {parent}, generation {g}); the run "
                    "was made by a different search version or a non-deterministic "
                    "evaluator"
                )
        s = self.settings
        children = [_children(rec.design, rec.evaluation, s) for rec in found]  # stored already
        taken, stop = self._advance(start, found, children)
        self.records += found[:taken]
        return stop

    def _advance(
        self, start: int, records: list[DesignRecord], children: list[list[Design] | None]
    ) -> tuple[int, str | None]:
        """Queue the new children of the records ``start, start + 1, ...`` in order.

        Generation g+1 is tested only if generation g (g >= 1) had a success, and at most
        ``budget`` designs are tested in all.

        Args:
            start: the first record's place in the test order.
            records: the records, in test order.
            children: each one's permutations (:func:`_children`), None if not expanded.

        Returns:
            How many records were taken (all of them, or up to a stop) and the stop reason if
            the search ends at the last of them (None if it goes on).
        """
        # one loop over the chunk, its state in locals: this is the search's inner loop
        order, seen, has_success, limit = self.order, self.seen, self.has_success, self.limit
        success = Outcome.SUCCESS
        stop = None
        seq, g, n_success = start - 1, self.generation, 0
        for seq, rec, permutations in zip(itertools.count(start), records, children):
            g = rec.generation
            if rec.evaluation.outcome is success:
                has_success.add(g)
                n_success += 1
            if permutations is not None:
                for child in permutations:
                    if child not in seen:  # eliminated before testing (section 4)
                        seen.add(child)
                        order.append((child, seq, g + 1))
            elif (
                seq == 0
                and self.settings.add_link_if_initial_fails
                and limit > 1
                and len(self.initial) < MAX_LINKS  # an arm of MAX_LINKS gets no link more
            ):
                added = add_link(self.initial)
                # tested as a child of the initial design, generation 0 (unless too short)
                if added not in seen and obeys_min_link_length(added, self.settings.link_rule):
                    seen.add(added)
                    order.append((added, seq, 0))
            done = seq + 1
            if done == len(order):
                stop = "exhausted" if g == 0 or g in has_success else "converged"
                break
            if g > 0 and order[done][2] > g and g not in has_success:
                stop = "converged"
                break
            if done >= limit:
                stop = "budget"
                break
        self.n_success += n_success
        self.generation = g  # for the progress bar, which counts designs evaluated
        self._bar.total = min(len(order), limit)
        return seq + 1 - start, stop
