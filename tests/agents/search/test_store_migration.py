"""The contact measures in the store and the exports; a database from before them still opens.

``max_penetration`` and ``contact_steps`` round-trip through the results database and the
contact table's CSV and Markdown; a schema 1 database (without them) is migrated in place.
"""

from __future__ import annotations

import math
import sqlite3
from pathlib import Path

from agents.search.result import SearchResult
from agents.search.settings import SearchSettings
from agents.store import APPLICATION_ID, SCHEMA_VERSION, ResultStore
from armbox_gym.core.types import Evaluation, Outcome
from armbox_gym.sim.evaluation import evaluate_design
from tests.support.scenes import post_scene

SCHEMA_V1 = """
CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE runs (
    id INTEGER PRIMARY KEY, scene TEXT NOT NULL, scene_hash TEXT NOT NULL,
    settings TEXT NOT NULL, armbox_version TEXT NOT NULL, created TEXT NOT NULL, finished TEXT
);
CREATE TABLE designs (
    run_id INTEGER NOT NULL REFERENCES runs(id), seq INTEGER NOT NULL, lengths TEXT NOT NULL,
    parent INTEGER, generation INTEGER NOT NULL, outcome TEXT NOT NULL, steps INTEGER NOT NULL,
    joint_displacement REAL, coar REAL, manipulability REAL, dof INTEGER NOT NULL,
    t0 INTEGER, t1 INTEGER, t2 INTEGER, minor_hits INTEGER NOT NULL, message TEXT NOT NULL,
    PRIMARY KEY (run_id, seq), UNIQUE (run_id, lengths)
);
"""
"""The version 1 schema, as armbox wrote it before the contact columns."""


def _old_database(path: Path) -> None:
    conn = sqlite3.connect(path)
    conn.executescript(SCHEMA_V1)
    conn.executemany(
        "INSERT INTO meta VALUES (?, ?)",
        [("schema", "armbox-results"), ("version", "1"), ("created_by", "armbox 0.1")],
    )
    conn.execute(f"PRAGMA application_id = {APPLICATION_ID}")
    conn.execute("PRAGMA user_version = 1")
    conn.execute(
        "INSERT INTO runs VALUES (1, 'example1', ?, '{}', '0.1', '2024-01-01T00:00:00', NULL)",
        ("ab" * 32,),
    )
    conn.execute(
        "INSERT INTO designs VALUES (1, 0, '[100.0,110.0,75.0,60.0,50.0]', NULL, 0, "
        "'minor_hit', 90, 11.3, 0.35, 0.46, 5, 1, 20, 90, 7, 'completed with 7 mid-link hits')"
    )
    conn.commit()
    conn.close()


def test_a_schema_1_database_is_migrated_in_place(tmp_path: Path) -> None:
    path = tmp_path / "old.sqlite"
    _old_database(path)
    with ResultStore(path) as store:
        (old,) = store.results(1)
        assert old.evaluation.outcome is Outcome.MINOR_HIT
        assert old.evaluation.minor_hits == 7
        assert math.isnan(old.evaluation.max_penetration)  # not recorded then
        assert old.evaluation.contact_steps == 7  # what the old rule counted
        new = Evaluation(
            (100.0, 110.0, 75.0, 60.0, 40.0),
            Outcome.MINOR_HIT,
            80,
            dof=5,
            minor_hits=3,
            max_penetration=1.5,
            contact_steps=3,
        )
        store.add_result(1, 1, new.lengths, 0, 1, new)
    conn = sqlite3.connect(path)
    assert conn.execute("PRAGMA user_version").fetchone()[0] == SCHEMA_VERSION
    meta = dict(conn.execute("SELECT key, value FROM meta").fetchall())
    assert meta["version"] == str(SCHEMA_VERSION)
    conn.close()
    with ResultStore(path) as store:  # reopens as the current version
        records = store.results(1)
    assert [r.evaluation.max_penetration for r in records][1] == 1.5
    assert records[1].evaluation.contact_steps == 3
    assert math.isnan(records[0].evaluation.max_penetration)


def test_contact_measures_survive_the_store_and_the_exports(tmp_path: Path) -> None:
    """A link lying across a wall for many steps (``link_crossing = "minor_hit"``)."""
    scene = post_scene("minor_hit")
    ev = evaluate_design(scene, scene.initial_design)
    assert ev.outcome is Outcome.MINOR_HIT
    assert ev.contact_steps > 20
    path = tmp_path / "r.sqlite"
    with ResultStore(path) as store:
        run = store.create_run(scene.name, scene.source_hash, "{}")
        store.add_result(run, 0, scene.initial_design, None, 0, ev)
    with ResultStore(path) as store:
        (record,) = store.results(run)
    got = record.evaluation
    assert (got.minor_hits, got.contact_steps) == (ev.minor_hits, ev.contact_steps)
    assert got.max_penetration == ev.max_penetration == scene.link_radius
    result = SearchResult(run, scene.name, SearchSettings(), scene.initial_design, (record,))
    header, *rows = result.contacts_to_csv().splitlines()
    assert header.endswith("outcome,DOF,minor hits,contact steps,max pen. (cm),parent")
    assert rows == [f"0,100,110,75,60,50,minor_hit,5,{ev.minor_hits},{ev.contact_steps},2.00,"]
    assert f"| {ev.contact_steps} | 2.00 |" in result.contacts_to_markdown()
    assert result.contact_table([Outcome.SUCCESS])[1] == []
