import math
import sqlite3

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from agents.store import APPLICATION_ID, ResultStore, StoreError, canonical_json, design_json
from armbox_gym.core.design_space import normalize
from armbox_gym.core.types import Evaluation, Outcome
from tests.support import fake_evaluator as fake

HASH = "ab" * 32


def _evaluation(lengths, outcome=Outcome.SUCCESS):
    return Evaluation(lengths, outcome, steps=12, dof=len(lengths), t0=3, message="m")


def test_roundtrip_and_reopen(tmp_path):
    path = tmp_path / "r.sqlite"
    ev = fake.FakeEvaluator()
    designs = [fake.INITIAL, fake.CENTER, (100.0, 0.0, 85.0, 60.0, 150.0)]
    with ResultStore(path) as store:
        run = store.create_run("fake-box", HASH, '{"step":10.0}')
        for seq, d in enumerate(designs):
            store.add_result(run, seq, d, None if seq == 0 else 0, min(seq, 1), ev(d))
    with ResultStore(path) as store:
        info = store.get_run(run)
        assert (info.scene, info.scene_hash, info.finished) == ("fake-box", HASH, None)
        records = store.results(run)
        assert [r.seq for r in records] == [0, 1, 2]
        assert [r.parent for r in records] == [None, 0, 0]
        for r, d in zip(records, designs, strict=True):
            assert r.design == d
            expected = ev(d).measures()
            got = r.evaluation.measures()
            for key, value in expected.items():
                if isinstance(value, float) and math.isnan(value):
                    assert math.isnan(got[key]), key
                else:
                    assert got[key] == value, key
        assert records[2].evaluation.outcome is not Outcome.SUCCESS
        assert math.isnan(records[2].evaluation.coar)
        store.mark_finished(run)
        assert store.get_run(run).finished is not None


def test_durability_pragmas(tmp_path):
    path = tmp_path / "r.sqlite"
    ResultStore(path).close()
    conn = sqlite3.connect(path)
    assert conn.execute("PRAGMA application_id").fetchone()[0] == APPLICATION_ID
    assert conn.execute("PRAGMA journal_mode").fetchone()[0] == "wal"
    assert dict(conn.execute("SELECT key, value FROM meta"))["schema"] == "armbox-results"
    conn.close()
    store = ResultStore(path)
    assert store._conn.execute("PRAGMA synchronous").fetchone()[0] == 1  # NORMAL (WAL)
    store.close()


def test_duplicate_seq_or_design_is_refused():
    store = ResultStore(":memory:")
    run = store.create_run("s", HASH, "{}")
    store.add_result(run, 0, (1.0, 2.0), None, 0, _evaluation((1.0, 2.0)))
    with pytest.raises(StoreError, match="already has"):
        store.add_result(run, 0, (2.0, 1.0), None, 0, _evaluation((2.0, 1.0)))
    with pytest.raises(StoreError, match="already has"):
        store.add_result(run, 1, (1.0, 2.0), None, 0, _evaluation((1.0, 2.0)))
    assert len(store.results(run)) == 1


def test_garbage_file_is_refused_and_untouched(tmp_path):
    path = tmp_path / "notes.sqlite"
    data = b"this is my thesis, not a database\x00\xff" * 100
    path.write_bytes(data)
    with pytest.raises(StoreError, match="not a SQLite database"):
        ResultStore(path)
    assert path.read_bytes() == data
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.sqlite"]


def test_corrupt_sqlite_is_refused_and_untouched(tmp_path):
    path = tmp_path / "broken.sqlite"
    data = b"SQLite format 3\x00" + b"\x13" * 4000
    path.write_bytes(data)
    with pytest.raises(StoreError):
        ResultStore(path)
    assert path.read_bytes() == data


def test_foreign_sqlite_is_refused_and_untouched(tmp_path):
    path = tmp_path / "other.sqlite"
    conn = sqlite3.connect(path)
    conn.execute("CREATE TABLE designs (x INTEGER)")
    conn.execute("INSERT INTO designs VALUES (1)")
    conn.commit()
    conn.close()
    data = path.read_bytes()
    with pytest.raises(StoreError, match="another application"):
        ResultStore(path)
    assert path.read_bytes() == data


def test_other_schema_version_is_refused(tmp_path):
    path = tmp_path / "r.sqlite"
    ResultStore(path).close()
    conn = sqlite3.connect(path)
    conn.execute("UPDATE meta SET value = '99' WHERE key = 'version'")
    conn.commit()
    conn.close()
    with pytest.raises(StoreError, match="version 99"):
        ResultStore(path)


def test_empty_file_becomes_a_store(tmp_path):
    path = tmp_path / "new.sqlite"
    path.touch()
    with ResultStore(path) as store:
        assert store.runs() == []


def test_find_run_names_what_differs():
    store = ResultStore(":memory:")
    assert store.find_run("s", '{"a":1,"b":2}', HASH) is None
    run = store.create_run("s", HASH, '{"a":1,"b":2}')
    assert store.find_run("s", '{"a":1,"b":2}', HASH).id == run
    assert store.find_run("s", '{"a":1,"b":3}', HASH, compare=["a"]).id == run
    with pytest.raises(StoreError, match="'b' differs"):
        store.find_run("s", '{"a":1,"b":3}', HASH, compare=["a", "b"])
    with pytest.raises(StoreError, match="scene file changed"):
        store.find_run("s", '{"a":1,"b":2}', "cd" * 32)
    with pytest.raises(StoreError, match="settings differ"):
        store.find_run("s", '{"a":2,"b":2}')
    assert store.find_run("other", "{}") is None


def test_add_results_commits_a_batch_in_one_transaction(tmp_path):
    path = tmp_path / "r.sqlite"
    designs = [(float(k), 10.0) for k in range(1, 6)]
    with ResultStore(path) as store:
        run = store.create_run("demo", HASH, "{}")
        first = store.add_results(
            run,
            [
                (k, d, None if k == 0 else 0, min(k, 1), _evaluation(d))
                for k, d in enumerate(designs[:3])
            ],
        )
        assert [r.seq for r in first] == [0, 1, 2]
        assert store.add_results(run, []) == []
        # seq 4 is new but seq 2 repeats: the whole batch is refused, nothing of it stored
        clash = [
            (4, designs[4], 0, 1, _evaluation(designs[4])),
            (2, designs[3], 0, 1, _evaluation(designs[3])),
        ]
        with pytest.raises(StoreError, match="nothing of the batch"):
            store.add_results(run, clash)
        assert store.results(run) == first
    with ResultStore(path) as store:  # committed: a new connection reads the same records
        assert store.results(run) == first


@settings(max_examples=200, deadline=None)
@given(
    st.lists(
        st.floats(min_value=0.0, max_value=1e6, allow_nan=False, allow_infinity=False),
        min_size=1,
        max_size=10,
    )
)
def test_stored_lengths_are_canonical_json_and_read_back_as_written(lengths):
    """The row's JSON is ``design_json`` (canonical_json of the normalised design), and the
    record ``add_results`` returns is the one ``results`` reads back."""
    design = normalize(lengths)
    store = ResultStore(":memory:")
    run = store.create_run("demo", HASH, "{}")
    (returned,) = store.add_results(run, [(0, design, None, 0, _evaluation(design))])
    (raw,) = store._conn.execute("SELECT lengths FROM designs").fetchone()
    assert raw == design_json(design) == canonical_json(list(design))
    (read,) = store.results(run)
    assert returned == read
    assert returned.design == design
    store.close()
