"""A durable SQLite store for design-search results.

Results are committed a batch at a time, each batch in one transaction
(:meth:`ResultStore.add_results`; :meth:`ResultStore.add_result` for a single one): the search
commits each chunk of designs its backend evaluated as it arrives, before it reports them, so an
interrupted search (Ctrl-C, a killed process, a power cut) keeps every batch committed so far,
loses at most the batch in flight, and can be resumed.

Durability: the database runs in WAL mode with ``synchronous=NORMAL`` (SQLite's advice for WAL):
a commit is durable against a crash of the application (Ctrl-C, a killed process, an exception)
and the file is never corrupted; only a power cut or an OS crash can roll back the commits since
the last checkpoint, which a resumed search re-evaluates. ``FULL`` would sync the log on every
commit, and with the compiled evaluator that sync became most of a search's time: measured
2026-12-16 (ext4, shared 2-core VM, unibody designs, chunks of 32 as the process pool commits
them), 133 us per design with ``FULL`` against 15 us with ``NORMAL``, when a design takes
about 200 us to evaluate.

The file is marked as ours twice: ``PRAGMA application_id`` (:data:`APPLICATION_ID`) and a
``meta`` row ``schema = armbox-results``. A file that is not SQLite, or a SQLite database of
another application, is refused with :class:`StoreError` and never written to.

Schema (version :data:`SCHEMA_VERSION`)::

    meta(key, value)
    runs(id, scene, scene_hash, settings, armbox_version, created, finished)
    designs(run_id, seq, lengths, parent, generation, outcome, steps, joint_displacement,
            coar, manipulability, dof, t0, t1, t2, minor_hits, message,
            max_penetration, contact_steps)

``designs.lengths`` is the canonical JSON of the normalised design (cm); measures that are NaN
(undefined for an incomplete trajectory) are stored as NULL. ``max_penetration`` (cm) and
``contact_steps`` are :class:`~armbox_gym.core.types.Evaluation`'s fields of those names.

Migration: a version 1 database (before ``max_penetration`` and ``contact_steps``) is upgraded
in place when opened, by ``ALTER TABLE designs ADD COLUMN``; its old rows hold NULL there (not
recorded), read back as ``max_penetration = nan`` and ``contact_steps = minor_hits`` (the steps
the old rule counted as contacts).
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import sqlite3
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

from agents.permutations import normalize
from armbox_gym.core.types import Design, Evaluation, Outcome

APPLICATION_ID = 0x41524D42
"""``PRAGMA application_id`` of an armbox results database ("ARMB")."""
SCHEMA_NAME = "armbox-results"
"""The ``meta`` row ``schema`` of an armbox results database."""
SCHEMA_VERSION = 2
"""The schema version this module writes (``PRAGMA user_version`` and ``meta``)."""
_MIGRATABLE = (1,)
"""Older schema versions upgraded in place when opened (see the module docstring)."""

_SQLITE_HEADER = b"SQLite format 3\x00"
_MEMORY = ":memory:"

_SCHEMA = """
CREATE TABLE meta (
    key   TEXT PRIMARY KEY,
    value TEXT NOT NULL
);
CREATE TABLE runs (
    id             INTEGER PRIMARY KEY,
    scene          TEXT NOT NULL,
    scene_hash     TEXT NOT NULL,
    settings       TEXT NOT NULL,
    armbox_version TEXT NOT NULL,
    created        TEXT NOT NULL,
    finished       TEXT
);
CREATE TABLE designs (
    run_id             INTEGER NOT NULL REFERENCES runs(id),
    seq                INTEGER NOT NULL,
    lengths            TEXT NOT NULL,
    parent             INTEGER,
    generation         INTEGER NOT NULL,
    outcome            TEXT NOT NULL,
    steps              INTEGER NOT NULL,
    joint_displacement REAL,
    coar               REAL,
    manipulability     REAL,
    dof                INTEGER NOT NULL,
    t0                 INTEGER,
    t1                 INTEGER,
    t2                 INTEGER,
    minor_hits         INTEGER NOT NULL,
    message            TEXT NOT NULL,
    max_penetration    REAL,
    contact_steps      INTEGER,
    PRIMARY KEY (run_id, seq),
    UNIQUE (run_id, lengths)
);
"""

_DESIGN_COLUMNS = (
    "seq, lengths, parent, generation, outcome, steps, joint_displacement, coar, "
    "manipulability, dof, t0, t1, t2, minor_hits, message, max_penetration, contact_steps"
)

_MIGRATIONS = {
    1: (
        "ALTER TABLE designs ADD COLUMN max_penetration REAL",
        "ALTER TABLE designs ADD COLUMN contact_steps INTEGER",
    ),
}
"""Statements upgrading a database of each old version to the next."""


class StoreError(RuntimeError):
    """A results database that cannot be used as asked (foreign, corrupt or mismatched)."""


@dataclass(frozen=True)
class RunInfo:
    """One run in the store: a search, or another kind named in its settings.

    Attributes:
        id: the run id.
        scene: the scene name.
        scene_hash: sha256 hex of the scene file the run used.
        settings: the search settings as canonical JSON.
        armbox_version: the armbox version that created the run.
        created: ISO 8601 UTC time the run was created.
        finished: ISO 8601 UTC time the search completed, or None if it has not (yet).
    """

    id: int
    scene: str
    scene_hash: str
    settings: str
    armbox_version: str
    created: str
    finished: str | None


@dataclass(frozen=True)
class DesignRecord:
    """One tested design of a search.

    Attributes:
        seq: 0-based position in the search's deterministic test order.
        design: the normalised link lengths, cm.
        parent: ``seq`` of the design it was permuted from, or None for the initial design.
        generation: search generation (0 is the initial design and an added-link design).
        evaluation: the result of its test trajectory (without a recorded trajectory).
    """

    seq: int
    design: Design
    parent: int | None
    generation: int
    evaluation: Evaluation


def armbox_version() -> str:
    """The installed armbox version, or ``"0+unknown"`` when running from a source tree."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("armbox")
    except PackageNotFoundError:
        return "0+unknown"


def canonical_json(value: Any) -> str:
    """Compact JSON with sorted keys: one string per value, safe to compare."""
    return json.dumps(value, sort_keys=True, separators=(",", ":"), allow_nan=False)


def design_json(design: Sequence[float]) -> str:
    """The canonical JSON of a design (as stored in ``designs.lengths``)."""
    return canonical_json([float(x) for x in normalize(design)])


def _now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


_OUTCOMES = {o.value: o for o in Outcome}
"""Stored outcome strings to outcomes (a dict lookup: ``Outcome(value)`` costs a few us)."""


def _nan_to_none(x: float) -> float | None:
    return None if math.isnan(x) else float(x)


def _none_to_nan(x: float | None) -> float:
    return math.nan if x is None else float(x)


PendingResult = tuple[int, Design, int | None, int, Evaluation]
"""``(seq, design, parent, generation, evaluation)``: one result to store (see ``add_result``)."""

StoredRow = tuple[Any, ...]
"""One ``designs`` row, ``run_id`` first, in the column order of ``_DESIGN_COLUMNS``."""


def stored_record(
    run_id: int, seq: int, design: Design, parent: int | None, generation: int, ev: Evaluation
) -> tuple[StoredRow, DesignRecord]:
    """The ``designs`` row of one result and the record it reads back as.

    Needs nothing of the store, so it can run where the design was evaluated (a search's
    worker process), leaving the store only the insert (:meth:`ResultStore.add_rows`). The
    record is the one :meth:`ResultStore.results` returns: the normalised design, and only the
    stored measures (``targets_reached`` and ``target_distance`` are not stored). The
    arguments are :meth:`ResultStore.add_result`'s (``ev`` its ``evaluation``).
    """
    design = normalize(design)
    measures = (
        ev.outcome.value if type(ev.outcome) is Outcome else Outcome(ev.outcome).value,
        int(ev.steps),
        _nan_to_none(ev.joint_displacement),
        _nan_to_none(ev.coar),
        _nan_to_none(ev.manipulability),
        int(ev.dof),
        ev.t0,
        ev.t1,
        ev.t2,
        int(ev.minor_hits),
        ev.message,
        _nan_to_none(ev.max_penetration),
        int(ev.contact_steps),
    )
    lengths = "[" + ",".join(map(float.__repr__, map(float, design))) + "]"  # canonical_json's
    seq, generation = int(seq), int(generation)
    row = (run_id, seq, lengths, parent, generation, *measures)
    return row, DesignRecord(seq, design, parent, generation, _stored_evaluation(design, measures))


def _stored_evaluation(design: Design, measures: Sequence[Any]) -> Evaluation:
    """The evaluation stored measures read back as (``design`` normalised).

    ``measures`` are the ``designs`` columns from ``outcome`` on, in :data:`_DESIGN_COLUMNS`
    order.
    """
    (outcome, steps, r02, coar, w12, n_dof, t0, t1, t2, minor_hits, message) = measures[:11]
    penetration, contact_steps = measures[11:]
    return Evaluation(
        lengths=design,
        outcome=_OUTCOMES[outcome],
        steps=int(steps),
        joint_displacement=_none_to_nan(r02),
        coar=_none_to_nan(coar),
        manipulability=_none_to_nan(w12),
        dof=int(n_dof),
        t0=t0,
        t1=t1,
        t2=t2,
        minor_hits=int(minor_hits),
        message=message,
        max_penetration=_none_to_nan(penetration),
        contact_steps=int(minor_hits if contact_steps is None else contact_steps),
    )


class ResultStore:
    """A results database (SQLite); see the module docstring for the schema and durability.

    Args:
        path: the database file (created if missing or empty), or ``":memory:"`` for a
            throw-away store.
        readonly: open an existing database to read only (SQLite's ``mode=ro``): nothing is
            created, migrated or written, and a missing or empty file is an error. ``select``,
            ``report`` and ``export`` open their database so.

    Raises:
        StoreError: if the file is not an armbox results database (left untouched), is
            corrupt, or cannot be opened (a missing or read-only folder); the message names
            the file. Every SQLite error of a later call is a ``StoreError`` too.

    >>> store = ResultStore(":memory:")
    >>> run = store.create_run("demo", "0" * 64, "{}")
    >>> store.results(run)
    []
    >>> store.close()
    """

    def __init__(self, path: str | Path, *, readonly: bool = False) -> None:
        self.path = str(path)
        self.readonly = readonly
        memory = self.path == _MEMORY
        if not memory:
            p = Path(self.path)
            if p.is_dir():
                raise StoreError(f"{p} is a directory, not a results database")
            if readonly:
                _check_readable(p)
            elif not p.parent.is_dir():
                raise StoreError(f"cannot create {p}: its folder {p.parent} does not exist")
            if p.exists() and p.stat().st_size > 0:
                _check_ours(p)
        with self._errors("open"):
            if readonly:
                self._conn = _connect_readonly(Path(self.path))
            else:
                self._conn = sqlite3.connect(self.path, timeout=30.0, isolation_level=None)
        try:
            with self._errors("open"):
                self._conn.execute("PRAGMA busy_timeout = 30000")
                if readonly:
                    self._conn.execute("PRAGMA query_only = ON")
                    _check_connection(self._conn, self.path)
                    self._columns = _readable_columns(self._conn)
                    return
                if not memory:
                    self._conn.execute("PRAGMA journal_mode = WAL")
                self._conn.execute("PRAGMA synchronous = NORMAL")
                self._conn.execute("PRAGMA foreign_keys = ON")
                self._initialise()
                self._columns = _DESIGN_COLUMNS
        except BaseException:
            self._conn.close()
            raise

    @contextlib.contextmanager
    def _errors(self, doing: str) -> Iterator[None]:
        """SQLite's errors as one :class:`StoreError` naming the file and what went wrong."""
        try:
            yield
        except (StoreError, sqlite3.IntegrityError):
            raise
        except sqlite3.Error as exc:
            raise StoreError(sqlite_problem(self.path, doing, exc)) from exc
        except OSError as exc:  # the file system under SQLite (a full disk, a lost folder)
            raise StoreError(f"cannot {doing} {self.path}: {exc.strerror or exc}") from exc

    def _initialise(self) -> None:
        conn = self._conn
        conn.execute("BEGIN IMMEDIATE")
        try:
            tables = {r[0] for r in conn.execute("SELECT name FROM sqlite_master")}
            if not tables:
                # One statement at a time: executescript() would COMMIT mid-transaction.
                for statement in _SCHEMA.split(";"):
                    if statement.strip():
                        conn.execute(statement)
                conn.executemany(
                    "INSERT INTO meta (key, value) VALUES (?, ?)",
                    [
                        ("schema", SCHEMA_NAME),
                        ("version", str(SCHEMA_VERSION)),
                        ("created_by", f"armbox {armbox_version()}"),
                    ],
                )
                conn.execute(f"PRAGMA application_id = {APPLICATION_ID}")
                conn.execute(f"PRAGMA user_version = {SCHEMA_VERSION}")
            else:
                _migrate(conn)
            conn.execute("COMMIT")
        except BaseException:
            conn.execute("ROLLBACK")
            raise
        _check_connection(conn, self.path)

    # -- runs -------------------------------------------------------------------------------

    def create_run(self, scene: str, scene_hash: str, settings: str) -> int:
        """Record a new search run.

        Args:
            scene: the scene name.
            scene_hash: sha256 hex of the scene file.
            settings: the search settings as canonical JSON.

        Returns:
            The new run id.
        """
        with self._transaction():
            cur = self._conn.execute(
                "INSERT INTO runs (scene, scene_hash, settings, armbox_version, created) "
                "VALUES (?, ?, ?, ?, ?)",
                (scene, scene_hash, settings, armbox_version(), _now()),
            )
        assert cur.lastrowid is not None
        return int(cur.lastrowid)

    def get_run(self, run_id: int) -> RunInfo:
        """The run with this id.

        Raises:
            StoreError: if there is no such run.
        """
        with self._errors("read"):
            row = self._conn.execute(
                "SELECT id, scene, scene_hash, settings, armbox_version, created, finished "
                "FROM runs WHERE id = ?",
                (run_id,),
            ).fetchone()
        if row is None:
            raise StoreError(f"{self.path} has no run with id {run_id}")
        return RunInfo(*row)

    def runs(self, scene: str | None = None) -> list[RunInfo]:
        """All runs (of one scene, if given), oldest first."""
        sql = "SELECT id, scene, scene_hash, settings, armbox_version, created, finished FROM runs"
        args: tuple[Any, ...] = ()
        if scene is not None:
            sql += " WHERE scene = ?"
            args = (scene,)
        with self._errors("read"):
            return [RunInfo(*row) for row in self._conn.execute(sql + " ORDER BY id", args)]

    def find_run(
        self,
        scene: str,
        settings: str,
        scene_hash: str | None = None,
        *,
        compare: Sequence[str] | None = None,
    ) -> RunInfo | None:
        """The latest run of ``scene`` to resume, checked against what the caller will do.

        Args:
            scene: the scene name.
            settings: the caller's settings as canonical JSON.
            scene_hash: the caller's scene file hash; None skips the check.
            compare: the settings keys that must agree (the rest, e.g. an evaluation budget,
                may change on resume). None compares the whole settings string.

        Returns:
            The latest run of the scene, or None if the store has none.

        Raises:
            StoreError: if the latest run used a different scene file or different settings;
                the message names what differs.
        """
        runs = self.runs(scene)
        if not runs:
            return None
        run = runs[-1]
        problems: list[str] = []
        if scene_hash is not None and run.scene_hash != scene_hash:
            problems.append(
                f"the scene file changed (stored sha256 {run.scene_hash[:12]}..., "
                f"now {scene_hash[:12]}...)"
            )
        if compare is None:
            if run.settings != settings:
                problems.append(f"settings differ (stored {run.settings}, now {settings})")
        else:
            stored = json.loads(run.settings)
            ours = json.loads(settings)
            for key in compare:
                if stored.get(key) != ours.get(key):
                    problems.append(
                        f"setting {key!r} differs (stored {stored.get(key)!r}, "
                        f"now {ours.get(key)!r})"
                    )
        if problems:
            raise StoreError(
                f"cannot resume run {run.id} of scene {scene!r} in {self.path}: "
                + "; ".join(problems)
                + ". Start a new run (resume=False) or use another results file."
            )
        return run

    def latest_run(self, scene: str, scene_hash: str, settings: str) -> RunInfo | None:
        """The latest run of exactly this scene file and settings, or None (never raises).

        For runs that are not searches, e.g. an exhaustive enumeration (settings
        ``{"kind": "exhaustive", ...}``): a run made with another scene file or other settings
        is simply not the one to continue.

        Args:
            scene: the scene name.
            scene_hash: sha256 hex of the scene file.
            settings: the run's settings as canonical JSON (compared as a whole).
        """
        same = [
            r for r in self.runs(scene) if r.scene_hash == scene_hash and r.settings == settings
        ]
        return same[-1] if same else None

    def mark_finished(self, run_id: int) -> None:
        """Record that the run's search completed."""
        with self._transaction():
            self._conn.execute("UPDATE runs SET finished = ? WHERE id = ?", (_now(), run_id))

    # -- results ----------------------------------------------------------------------------

    def add_result(
        self,
        run_id: int,
        seq: int,
        design: Design,
        parent: int | None,
        generation: int,
        evaluation: Evaluation,
    ) -> DesignRecord:
        """Commit one result (its own transaction, durable when this returns).

        Args:
            run_id: the run.
            seq: the design's position in the search order.
            design: link lengths, cm (stored normalised).
            parent: ``seq`` of the parent design, or None.
            generation: search generation.
            evaluation: the design's evaluation.

        Returns:
            The record as stored (the form :meth:`results` returns it in).

        Raises:
            StoreError: if ``seq`` or the design is already stored for this run.
        """
        (record,) = self.add_results(run_id, [(seq, design, parent, generation, evaluation)])
        return record

    def add_results(self, run_id: int, results: Iterable[PendingResult]) -> list[DesignRecord]:
        """Commit a batch of results in ONE transaction: all of them, durable, or none.

        Args:
            run_id: the run.
            results: ``(seq, design, parent, generation, evaluation)`` tuples, as for
                :meth:`add_result`.

        Returns:
            The records as stored, in the order given.

        Raises:
            StoreError: if a ``seq`` or a design is already stored for this run (or repeats
                within the batch); nothing of the batch is stored then.
        """
        stored = [stored_record(run_id, *r) for r in results]
        self.add_rows([row for row, _ in stored])
        return [record for _, record in stored]

    def add_rows(self, rows: Sequence[StoredRow]) -> None:
        """Commit rows made by :func:`stored_record` in ONE transaction: all of them, or none.

        The search commits what it collected with one call, so one commit serves many chunks;
        its workers make the rows, so the search's process only inserts them.

        Raises:
            StoreError: as :meth:`add_results`.
        """
        if not rows:
            return
        try:
            with self._transaction():
                self._conn.executemany(
                    f"INSERT INTO designs (run_id, {_DESIGN_COLUMNS}) "
                    "VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                    rows,
                )
        except sqlite3.IntegrityError as exc:
            runs = sorted({r[0] for r in rows})
            raise StoreError(
                f"run {', '.join(map(str, runs))} already has one of seq {rows[0][1]}.."
                f"{rows[-1][1]} or one of their designs stored (nothing of the batch was "
                f"stored): {exc}"
            ) from exc

    def results(self, run_id: int) -> list[DesignRecord]:
        """The run's stored results ordered by ``seq``.

        Raises:
            StoreError: for a row that does not hold a result (an unknown outcome, text in a
                number column, lengths that are not a JSON array of numbers), naming it.
        """
        with self._errors("read"):
            rows = self._conn.execute(
                f"SELECT {self._columns} FROM designs WHERE run_id = ? ORDER BY seq", (run_id,)
            ).fetchall()
        return [self._record(row, self.path, run_id) for row in rows]

    @staticmethod
    def _record(row: Sequence[Any], path: str = "", run_id: int = 0) -> DesignRecord:
        """The record a ``designs`` row (:data:`_DESIGN_COLUMNS`) reads back as."""
        try:
            seq, lengths, parent, generation = row[:4]
            design = tuple(float(x) for x in json.loads(lengths))
            evaluation = _stored_evaluation(design, row[4:])
            if parent is not None:
                parent = int(parent)
            return DesignRecord(int(seq), design, parent, int(generation), evaluation)
        except (KeyError, ValueError, TypeError, OverflowError) as exc:
            raise StoreError(
                f"{path}: run {run_id} holds a row that is not a design result (seq "
                f"{str(row[0])[:20]!r}: {' '.join(str(exc).split())[:120]}); the database was "
                "changed by something other than armbox"
            ) from None

    # -- plumbing ---------------------------------------------------------------------------

    @contextlib.contextmanager
    def _transaction(self) -> Iterator[None]:
        """``BEGIN IMMEDIATE`` ... ``COMMIT``, or ``ROLLBACK`` on any exception (Ctrl-C too).

        SQLite's errors (a full disk, a read-only file) become :class:`StoreError`; a
        constraint violation stays ``sqlite3.IntegrityError`` for the caller to name.
        """
        if self.readonly:
            raise StoreError(f"{self.path} is open read-only; nothing can be written to it")
        with self._errors("write to"):
            self._conn.execute("BEGIN IMMEDIATE")
            try:
                yield
                self._conn.execute("COMMIT")
            except BaseException:
                with contextlib.suppress(sqlite3.Error):  # SQLite may have rolled back already
                    self._conn.execute("ROLLBACK")
                raise

    def close(self) -> None:
        """Close the database (everything is already committed)."""
        self._conn.close()

    def __enter__(self) -> ResultStore:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"ResultStore({self.path!r})"


def _check_ours(path: Path) -> None:
    """Refuse a non-empty file that is not an armbox results database, without writing to it."""
    with path.open("rb") as f:
        header = f.read(len(_SQLITE_HEADER))
    if header != _SQLITE_HEADER:
        raise StoreError(
            f"{path} is not a SQLite database (unrecognised header); refusing to use it as "
            "an armbox results file. It was not modified."
        )
    try:
        conn = _connect_readonly(path)
    except sqlite3.Error as exc:
        raise StoreError(sqlite_problem(str(path), "open", exc) + "; not modified") from exc
    try:
        _check_connection(conn, str(path))
    except sqlite3.Error as exc:
        raise StoreError(sqlite_problem(str(path), "read", exc) + "; not modified") from exc
    finally:
        conn.close()


def _check_readable(path: Path) -> None:
    """Refuse to read a results database that is missing or empty (nothing is created)."""
    if not path.exists():
        raise StoreError(f"no results database at {path}: the file does not exist")
    if not path.is_file():
        raise StoreError(f"{path} is not a file, so not a results database")
    if path.stat().st_size == 0:
        raise StoreError(f"{path} is an empty file (0 bytes), not a results database")


def _connect_readonly(path: Path) -> sqlite3.Connection:
    """A read-only connection (``mode=ro``): SQLite creates, migrates and writes nothing.

    A database in WAL mode needs its ``-shm`` file to be read; in a read-only folder where it
    cannot be made and no ``-wal`` file holds commits, the file is opened ``immutable``.
    """
    uri = path.resolve().as_uri()
    conn = sqlite3.connect(f"{uri}?mode=ro", uri=True, isolation_level=None)
    try:
        conn.execute("SELECT 1 FROM sqlite_master LIMIT 1").fetchall()
        return conn
    except sqlite3.OperationalError:
        conn.close()
        wal = path.with_name(path.name + "-wal")
        if os.access(path.parent, os.W_OK) or (wal.exists() and wal.stat().st_size > 0):
            raise
    return sqlite3.connect(f"{uri}?mode=ro&immutable=1", uri=True, isolation_level=None)


def _readable_columns(conn: sqlite3.Connection) -> str:
    """The ``designs`` columns to select, with NULL for those an older schema lacks."""
    have = {r[1] for r in conn.execute("PRAGMA table_info(designs)")}
    return ", ".join(
        c if c in have else f"NULL AS {c}" for c in (x.strip() for x in _DESIGN_COLUMNS.split(","))
    )


def sqlite_problem(path: str, doing: str, exc: BaseException) -> str:
    """One line saying what a SQLite error means for the file ``path`` (for messages).

    Args:
        path: the database file.
        doing: what was tried: ``"open"``, ``"read"``, ``"write to"``.
        exc: SQLite's error.
    """
    msg = " ".join(str(exc).split())
    code = getattr(exc, "sqlite_errorname", "")
    low = msg.lower()
    if code in ("SQLITE_CORRUPT", "SQLITE_NOTADB") or "malformed" in low or "not a database" in low:
        return (
            f"{path} is a corrupt SQLite database ({msg}); recover what you can with "
            f"`sqlite3 {Path(path).name} .recover`, or use another results file"
        )
    if code == "SQLITE_FULL" or "disk is full" in low:
        return (
            f"cannot {doing} {path}: the disk is full ({msg}); what was committed before is "
            "kept, so free some space and resume"
        )
    if code.startswith("SQLITE_READONLY") or "readonly" in low:
        return (
            f"cannot {doing} {path}: it is read-only ({msg}); make it and its folder "
            "writable, or use another results file"
        )
    if code.startswith("SQLITE_CANTOPEN") or "unable to open" in low:
        return (
            f"cannot {doing} {path} ({msg}): its folder is missing or not writable (SQLite "
            "writes -wal and -shm files beside the database)"
        )
    if code.startswith(("SQLITE_BUSY", "SQLITE_LOCKED")) or "locked" in low:
        return f"cannot {doing} {path}: another process holds it locked ({msg})"
    return f"cannot {doing} {path}: {msg}"


def _check_connection(conn: sqlite3.Connection, path: str) -> None:
    app_id = conn.execute("PRAGMA application_id").fetchone()[0]
    if app_id != APPLICATION_ID:
        tables = sorted(
            r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type = 'table'")
        )
        if {"studies", "trials", "version_info"} <= set(tables):
            raise StoreError(
                f"{path} is an Optuna study database (the --db of `armbox setup`), not an "
                "armbox results file; it was not modified. Use another results file."
            )
        raise StoreError(
            f"{path} is a SQLite database of another application (application_id "
            f"{app_id:#x}, tables {tables}), not an armbox results file; it was not modified."
        )
    try:
        meta = dict(conn.execute("SELECT key, value FROM meta").fetchall())
    except sqlite3.OperationalError as exc:
        raise StoreError(f"{path} is marked as armbox but has no meta table ({exc})") from exc
    if meta.get("schema") != SCHEMA_NAME:
        raise StoreError(f"{path}: meta schema is {meta.get('schema')!r}, not {SCHEMA_NAME!r}")
    try:
        version = int(meta.get("version", "-1"))
    except ValueError:
        raise StoreError(
            f"{path}: meta version is {meta.get('version')!r:.40}, not a whole number; the "
            "database was changed by something other than armbox"
        ) from None
    if version != SCHEMA_VERSION and version not in _MIGRATABLE:
        raise StoreError(
            f"{path} has armbox results schema version {version}; this armbox reads version "
            f"{SCHEMA_VERSION}. Use a matching armbox version or a new results file."
        )


def _migrate(conn: sqlite3.Connection) -> None:
    """Upgrade an older armbox results database to :data:`SCHEMA_VERSION`, in place.

    Runs in the caller's transaction (``BEGIN IMMEDIATE``, so two processes opening the file
    never both migrate it); a database of the current version is left alone.
    """
    version = int(conn.execute("SELECT value FROM meta WHERE key = 'version'").fetchone()[0])
    while version in _MIGRATIONS:
        for statement in _MIGRATIONS[version]:
            conn.execute(statement)
        version += 1
        conn.execute("UPDATE meta SET value = ? WHERE key = 'version'", (str(version),))
        conn.execute(f"PRAGMA user_version = {version}")
