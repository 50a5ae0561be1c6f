import os
import pickle
import signal
import sqlite3
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from agents.executors import (
    RAY_MISSING,
    ProcessPoolBackend,
    RayBackend,
    SceneEvaluator,
    SerialBackend,
    make_backend,
)
from agents.heuristic_search import SearchSettings, heuristic_search, load_result
from agents.permutations import add_link
from agents.store import ResultStore, StoreError
from armbox_gym.core.types import Outcome
from tests.support import fake_evaluator as fake

SCENE = fake.FakeScene()
COMPLETED = (Outcome.SUCCESS, Outcome.MINOR_HIT)


def _search(**kwargs):
    kwargs.setdefault("evaluator", fake.FakeEvaluator())
    kwargs.setdefault("progress", False)
    settings = kwargs.pop("settings", SearchSettings())
    return heuristic_search(kwargs.pop("scene", SCENE), settings, **kwargs)


# -- an independent reference: integer-cm BFS written from the paper's description -----------


def _moves(design, step):
    """All two-link moves of `step` cm over non-zero links (ints, so no rounding questions)."""
    live = [k for k, x in enumerate(design) if x > 0]
    out = []
    for i in live:
        for j in live:
            if i != j and design[j] >= step:
                new = list(design)
                new[i] += step
                new[j] -= step
                out.append(tuple(new))
    return out


def _outcome(design):
    return fake.FakeEvaluator().classify(tuple(float(x) for x in design))


def _reference_generations(initial, step=10):
    """Generation lists: permute successes and minor hits, drop anything seen, stop on a
    generation (after the first) without a success."""
    generations = [[initial]]
    seen = {initial}
    while True:
        last = generations[-1]
        if len(generations) > 1 and not any(_outcome(d) is Outcome.SUCCESS for d in last):
            return generations
        new = []
        for design in last:
            if _outcome(design) in COMPLETED:
                for child in _moves(design, step):
                    if child not in seen:
                        seen.add(child)
                        new.append(child)
        if not new:
            return generations
        generations.append(new)


def _flood_fill_successes(initial, step=10):
    """Every success connected to the initial design through successes and minor hits."""
    reached, stack = {initial}, [initial]
    while stack:
        design = stack.pop()
        if _outcome(design) in COMPLETED:
            for child in _moves(design, step):
                if child not in reached:
                    reached.add(child)
                    stack.append(child)
    return {d for d in reached if _outcome(d) is Outcome.SUCCESS}


def _as_int(design):
    return tuple(int(round(x)) for x in design)


@dataclass(frozen=True)
class _BatchedFake(fake.FakeEvaluator):
    """The fake, evaluated a chunk at a time (as a SceneEvaluator is)."""

    batched: bool = True

    def evaluate_many(self, designs, threads=None):
        return [self(d) for d in designs]


@pytest.mark.parametrize("chunk", [1, 7, 64])
def test_search_matches_reference_bfs(chunk):
    """Also when a chunk holds many designs: its worker then sends only the children that
    neither the chunk's designs nor an earlier design of the chunk generated."""
    result = _search(evaluator=_BatchedFake(), backend=SerialBackend(chunk=chunk))
    initial = _as_int(fake.INITIAL)
    expected = _reference_generations(initial)
    got = [[] for _ in expected]
    for record in result.records:
        got[record.generation].append(_as_int(record.design))
    assert got == expected
    assert [r.seq for r in result.records] == list(range(len(result.records)))
    assert result.stop_reason == "converged"
    # every success the region holds is found (true for this fake: the stop rule never cuts)
    found = {_as_int(r.design) for r in result.successes()}
    assert found == _flood_fill_successes(initial)
    assert any(r.evaluation.dof == 4 for r in result.successes())
    for record in result.records[1:]:
        parent = result.records[record.parent]
        assert parent.generation == record.generation - 1
        assert parent.evaluation.outcome in COMPLETED
        assert sum(abs(a - b) for a, b in zip(parent.design, record.design, strict=True)) == 20


def test_duplicates_are_eliminated_before_testing():
    calls = []
    inner = fake.FakeEvaluator()

    def counting(lengths):
        calls.append(tuple(lengths))
        return inner(lengths)

    result = _search(evaluator=counting)
    assert len(calls) == len(result.records) == len(set(calls))
    generated = sum(
        len(_moves(_as_int(r.design), 10))
        for r in result.records
        if r.evaluation.outcome in COMPLETED and r.generation < result.records[-1].generation
    )
    assert generated > len(calls)  # there were duplicates to eliminate


def test_an_expanded_design_after_the_first_adds_at_most_13_new_designs():
    """The bound behind fit_paper's explanation of Example 1's counts (section 4's moves).

    A design's 20 two-link moves include its parent and the 6 moves it shares with its
    parent (+step on link i and -step on link j: the parent's own moves through a third
    link k), all generated before: at most 13 are new. So E expanded designs give at most
    1 + 20 + 13 (E - 1) designs tested, and a search tests fewer when they cluster.
    """
    result = _search()
    children: dict[int, int] = {}
    for record in result.records[1:]:
        children[record.parent] = children.get(record.parent, 0) + 1
    assert children.pop(0) <= 20
    assert max(children.values()) == 13  # the bound is reached (a design in open space)
    expanded = 1 + sum(
        r.evaluation.outcome in COMPLETED
        for r in result.records[1:]
        if r.generation < result.records[-1].generation
    )
    assert len(result.records) <= 1 + 20 + 13 * (expanded - 1)


def test_budget_is_respected_and_can_grow_on_resume(tmp_path):
    db = tmp_path / "r.sqlite"
    part = _search(settings=SearchSettings(budget=37), store=db)
    assert len(part.records) == 37
    assert part.stop_reason == "budget"
    full = _search(store=db, resume=True)
    assert full.run_id == part.run_id
    assert full.records[:37] == part.records
    assert full.records == _search().records


def test_reduced_search_only_shortens_the_target_link():
    result = _search(settings=SearchSettings(reduce_link=3))
    assert len(result.records) > 1
    assert all(r.design[3] <= fake.INITIAL[3] for r in result.records)
    assert any(r.design[3] == 0.0 for r in result.successes())


def test_failed_initial_design_gets_a_link_added():
    evaluator = fake.FakeEvaluator(center=(150.0, 150.0, 45.0, 0.0, 50.0))
    assert evaluator(fake.INITIAL).outcome not in COMPLETED
    result = _search(evaluator=evaluator)
    assert result.records[1].design == add_link(fake.INITIAL)
    assert (result.records[1].parent, result.records[1].generation) == (0, 0)
    no_add = _search(evaluator=evaluator, settings=SearchSettings(add_link_if_initial_fails=False))
    assert len(no_add.records) == 1


def test_ranking_is_eq25_ascending_with_ties_by_seq():
    result = _search()
    ok = result.successes()
    cols = {
        k: np.array([getattr(r.evaluation, k) for r in ok], dtype=float)
        for k in ("dof", "coar", "joint_displacement", "manipulability", "steps")
    }
    p = {k: v / v.max() for k, v in cols.items()}
    score = p["dof"] + p["coar"] + p["joint_displacement"] - p["manipulability"] + p["steps"]
    by_seq = {r.seq: s for r, s in zip(ok, score, strict=True)}
    ranked = result.ranked()
    assert len(ranked) == len(ok)
    for item in ranked:
        assert item.score == pytest.approx(by_seq[item.record.seq])
    keys = [(round(x.score, 12), x.record.seq) for x in ranked]
    assert keys == sorted(keys)
    assert result.ranked(top=3) == ranked[:3]
    heavy = result.ranked(weights={"dof": 10.0})
    assert heavy[0].record.evaluation.dof == 4


def test_table_exports(tmp_path):
    result = _search()
    md = result.to_markdown(top=3).splitlines()
    lengths = " | ".join(f"L{i} (cm)" for i in range(1, 6))
    assert md[0] == f"| # | {lengths} | S02 | R02 | ŵ12 | DOF | COAR02 | P |"
    assert len(md) == 2 + 3
    assert md[2].startswith("| 1 | 100 | 110 | 75 | 10 | 100 | 100 |")
    text = result.to_csv(tmp_path / "t.csv", order="seq")
    assert (tmp_path / "t.csv").read_text(encoding="utf-8") == text
    lines = text.splitlines()
    assert lines[0].split(",")[-6:] == ["S02", "R02", "ŵ12", "DOF", "COAR02", "P"]
    assert len(lines) == 1 + len(result.successes())
    assert lines[1].split(",")[1:6] == ["100", "110", "75", "30", "80"]  # the initial design


def test_load_result_reopens_a_run(tmp_path):
    db = tmp_path / "r.sqlite"
    result = _search(store=db, settings=SearchSettings(budget=200))
    loaded = load_result(db)
    assert loaded.records == result.records
    assert loaded.settings == result.settings
    assert loaded.initial_design == fake.INITIAL
    assert loaded.finished
    assert loaded.ranked() == result.ranked()
    with pytest.raises(StoreError, match="does not exist"):
        load_result(tmp_path / "missing.sqlite")


def test_resume_refuses_other_settings_scene_or_initial_design(tmp_path):
    db = tmp_path / "r.sqlite"
    _search(store=db, settings=SearchSettings(budget=5))
    with pytest.raises(StoreError, match="'step' differs"):
        _search(store=db, resume=True, settings=SearchSettings(step=5.0, budget=5))
    changed = fake.FakeScene(source_hash="0" * 64)
    with pytest.raises(StoreError, match="scene file changed"):
        _search(store=db, resume=True, scene=changed, settings=SearchSettings(budget=5))
    with pytest.raises(StoreError, match="'initial_design' differs"):
        _search(store=db, resume=True, initial_design=fake.CENTER)
    with ResultStore(db) as store:
        assert len(store.runs()) == 1


class _InterruptAfter:
    def __init__(self, n):
        self.n = n
        self.inner = fake.FakeEvaluator()

    def __call__(self, lengths):
        self.n -= 1
        if self.n < 0:
            raise KeyboardInterrupt
        return self.inner(lengths)


def test_ctrl_c_keeps_committed_results_and_resumes(tmp_path, capsys):
    db = tmp_path / "r.sqlite"
    with pytest.raises(KeyboardInterrupt):
        _search(store=db, evaluator=_InterruptAfter(50))
    assert "resume=True" in capsys.readouterr().err
    with ResultStore(db) as store:
        (run,) = store.runs()
        assert run.finished is None
        assert len(store.results(run.id)) == 50
    resumed = _search(store=db, resume=True)
    assert resumed.records == _search().records


def _env():
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(fake.REPO_ROOT), env.get("PYTHONPATH", "")])
    return env


def _count(db):
    try:
        conn = sqlite3.connect(f"file:{db}?mode=ro", uri=True)
        try:
            return conn.execute("SELECT count(*) FROM designs").fetchone()[0]
        finally:
            conn.close()
    except sqlite3.Error:
        return 0


def test_sigkill_then_resume_equals_uninterrupted(tmp_path):
    db = tmp_path / "killed.sqlite"
    code = f"from tests.support import fake_evaluator as f; f.run_search({str(db)!r}, delay=0.01)"
    proc = subprocess.Popen([sys.executable, "-c", code], env=_env())
    try:
        deadline = time.monotonic() + 60
        while _count(db) < 40:
            assert proc.poll() is None, "the search subprocess ended early"
            assert time.monotonic() < deadline, "no results committed in 60 s"
            time.sleep(0.05)
        proc.send_signal(signal.SIGKILL)
        proc.wait(10)
    finally:
        if proc.poll() is None:
            proc.kill()
    committed = _count(db)
    reference = _search()
    assert 40 <= committed < len(reference.records)
    resumed = _search(store=db, resume=True)
    assert resumed.records == reference.records
    with ResultStore(db) as store:
        (run,) = store.runs()
        assert run.finished is not None
        assert store.results(run.id) == list(reference.records)


def _stored(db, backend):
    with backend:
        _search(store=db, backend=backend, settings=SearchSettings(budget=150))
    with ResultStore(db) as store:
        return store.results(store.runs()[-1].id)


def test_backends_store_identical_results(tmp_path, monkeypatch):
    serial = _stored(tmp_path / "serial.sqlite", SerialBackend())
    pool = _stored(tmp_path / "pool.sqlite", ProcessPoolBackend(workers=2))
    assert len(serial) == 150
    assert pool == serial


def test_ray_backend_stores_identical_results(tmp_path, monkeypatch):
    pytest.importorskip("ray")
    monkeypatch.setenv("PYTHONPATH", _env()["PYTHONPATH"])
    serial = _stored(tmp_path / "serial.sqlite", SerialBackend())
    ray_results = _stored(tmp_path / "ray.sqlite", RayBackend(num_cpus=2))
    assert ray_results == serial


def test_ray_missing_gives_install_hint(monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)
    with pytest.raises(ImportError, match=r"armbox\[ray\]"):
        list(RayBackend().map(fake.FakeEvaluator(), [fake.INITIAL]))
    assert "pip install 'armbox[ray]'" in RAY_MISSING


def test_make_backend():
    assert isinstance(make_backend("serial"), SerialBackend)
    assert make_backend("process", workers=3).workers == 3
    assert isinstance(make_backend("ray", address="auto"), RayBackend)
    with pytest.raises(ValueError, match="unknown backend"):
        make_backend("dask")
    with pytest.raises(ValueError, match="ray backend only"):
        make_backend("process", address="auto")


def test_scene_evaluator_pickles_with_its_scene(monkeypatch):
    from armbox_gym.scene.library import load_scene

    scene = load_scene("example1")
    evaluator = SceneEvaluator(scene, expected_hash=scene.source_hash)
    assert evaluator.scene is scene
    assert SceneEvaluator("example1").scene == scene  # a name is loaded once, up front

    def no_file_reads(*args, **kwargs):
        raise AssertionError("a worker must not read the scene file")

    monkeypatch.setattr("armbox_gym.scene.library.read_scene", no_file_reads)
    clone = pickle.loads(pickle.dumps(evaluator))
    assert clone.scene == scene
    assert clone.scene.source_hash == scene.source_hash
    assert clone(scene.initial_design) == evaluator(scene.initial_design)
    with pytest.raises(RuntimeError, match="differs"):
        SceneEvaluator(scene, expected_hash="0" * 64)


def test_pool_workers_receive_the_evaluator_once(tmp_path):
    log = tmp_path / "unpickled.txt"
    evaluator = fake.UnpickleCounting(str(log))
    designs = [fake.INITIAL] * 40
    with ProcessPoolBackend(workers=2) as pool:
        first = list(pool.map(evaluator, designs))
        again = list(pool.map(evaluator, designs))  # same evaluator: same workers, no resend
    assert first == again == [fake.FakeEvaluator()(fake.INITIAL)] * 40
    # once per started worker (a worker still spawning when the pool closes never unpickles
    # it), not once per task: 80 tasks ran
    assert 1 <= len(log.read_text().splitlines()) <= 2


def test_progress_bar_reports_designs_and_successes(capsys):
    result = _search(progress=True, settings=SearchSettings(budget=30))
    err = capsys.readouterr().err
    assert "designs" in err
    assert f"successes={len(result.successes())}" in err


def test_extend_scene_keeps_the_initial_pose():
    scenes = pytest.importorskip("armbox_gym.scene.library")
    from armbox_gym.scene.extend import extend_scene

    scene = scenes.load_scene("example1")
    extended = extend_scene(scene)
    n = len(scene.initial_design)
    assert extended.initial_design == add_link(scene.initial_design)
    assert len(extended.initial_angles) == n + 1
    assert extended.initial_angles[n] == 0.0  # the new joint between the halves is straight
    assert list(extended.initial_angles[:n]) == list(scene.initial_angles)
    assert SceneEvaluator(scene).scene_for(n + 1).initial_design == extended.initial_design


def test_a_run_scored_by_other_rules_is_not_resumed(tmp_path: Path) -> None:
    """A store written before the swept checks (no rules version) is not silently resumed."""
    import json

    from agents.search.runs import start_run
    from agents.search.settings import SearchSettings, run_settings_json
    from agents.store import ResultStore, StoreError

    settings = SearchSettings(budget=5)
    initial = (100.0, 110.0, 75.0, 60.0, 50.0)
    old = json.loads(run_settings_json(settings, initial))
    del old["rules"]
    with ResultStore(tmp_path / "old.sqlite") as db:
        db.create_run("example1", "h", json.dumps(old, sort_keys=True))
        with pytest.raises(StoreError, match="rules"):
            start_run(db, "example1", "h", settings, initial, resume=True)


class _BatchedFake:
    """The fake evaluator in batches (as SceneEvaluator), raising in the batch holding design
    number ``fail_at`` (0-based, counted over this object's evaluations)."""

    batched = True

    def __init__(self, fail_at=None):
        self.inner = fake.FakeEvaluator()
        self.fail_at = fail_at
        self.done = 0
        self.batches = []
        self.designs = []

    def __call__(self, lengths):
        return self.inner(lengths)

    def evaluate_many(self, designs, threads=None):
        designs = list(designs)
        if self.fail_at is not None and self.done <= self.fail_at < self.done + len(designs):
            raise RuntimeError("evaluator bug in the middle of a batch")
        self.done += len(designs)
        self.batches.append(len(designs))
        self.designs.extend(designs)
        return [self.inner(d) for d in designs]


def test_batched_commits_survive_an_exception_mid_search_and_resume(tmp_path):
    db = tmp_path / "r.sqlite"
    reference = _search(evaluator=_BatchedFake(), backend=SerialBackend(chunk=16))
    assert len(reference.records) > 100
    failing = _BatchedFake(fail_at=70)
    with pytest.raises(RuntimeError, match="middle of a batch"):
        _search(store=db, evaluator=failing, backend=SerialBackend(chunk=16))
    assert max(failing.batches) > 1  # the search really committed in batches
    committed = sum(failing.batches)
    assert committed <= 70 < committed + 16  # only the batch in flight is lost
    with ResultStore(db) as store:
        (run,) = store.runs()
        assert run.finished is None
        assert store.results(run.id) == list(reference.records[:committed])
    resumer = _BatchedFake()
    resumed = _search(store=db, resume=True, evaluator=resumer, backend=SerialBackend(chunk=16))
    assert resumed.records == reference.records
    # only the missing designs are evaluated (serially, never a chunk ahead of the stop)
    assert resumer.designs == [r.design for r in reference.records[committed:]]
    with ResultStore(db) as store:
        assert store.results(store.runs()[-1].id) == list(reference.records)


@pytest.mark.parametrize("budget", [None, 1, 2, 37, 150])
def test_pool_stores_the_serial_records_and_stop_reason(tmp_path, budget):
    settings = SearchSettings(budget=budget)
    serial = _search(store=tmp_path / "s.sqlite", settings=settings)
    with ProcessPoolBackend(workers=2, chunk=3) as pool:  # many chunks ahead in flight
        pooled = _search(store=tmp_path / "p.sqlite", settings=settings, backend=pool)
    assert pooled.stop_reason == serial.stop_reason
    assert pooled.records == serial.records
    assert load_result(tmp_path / "p.sqlite").records == serial.records


@pytest.mark.parametrize("enabled", [True, False])
def test_the_collector_is_off_during_a_search_and_restored_after(enabled):
    """The search runs without automatic collections (they scanned every record so far) and
    leaves the collector as it found it, also when the search raises."""
    import gc

    inner = fake.FakeEvaluator()
    during = []

    def recording(lengths):
        during.append(gc.isenabled())
        return inner(lengths)

    def failing(lengths):
        raise RuntimeError("evaluator broke")

    (gc.enable if enabled else gc.disable)()
    try:
        _search(evaluator=recording, settings=SearchSettings(budget=30))
        assert during
        assert not any(during)
        assert gc.isenabled() is enabled
        assert gc.get_freeze_count() == 0  # the objects frozen at each commit are handed back
        held = [[k] for k in range(1000)]  # a process that froze objects itself keeps them
        gc.freeze()
        before = gc.get_freeze_count()
        assert before >= len(held)
        _search(evaluator=recording, settings=SearchSettings(budget=30))
        # neither handed back (0) nor frozen more (the search's records); frozen objects
        # that die meanwhile still leave the count
        assert len(held) <= gc.get_freeze_count() <= before
        gc.unfreeze()
        with pytest.raises(RuntimeError, match="evaluator broke"):
            _search(evaluator=failing)
        assert gc.isenabled() is enabled
    finally:
        gc.enable()


def test_the_old_backends_module_re_exports_the_executors() -> None:
    import agents.backends
    import agents.executors
    from agents.executors.process import ProcessPoolBackend as InItsModule

    assert agents.backends.__all__ == agents.executors.__all__
    for name in agents.executors.__all__:
        assert getattr(agents.backends, name) is getattr(agents.executors, name)
    assert agents.backends.ProcessPoolBackend is InItsModule


def test_a_failing_initial_design_of_the_most_links_gets_no_added_link() -> None:
    # hyperredundant's 10-link initial design self-collides under the rule: the search may not
    # add an 11th link (more than any design may have), it stops with the initial design
    from armbox_gym.scene.library import load_scene

    scene = load_scene("hyperredundant").replace(self_collision="crash")
    result = heuristic_search(scene, SearchSettings(), progress=False)
    assert len(result.records) == 1
    assert result.records[0].evaluation.outcome is Outcome.SELF_COLLISION
    assert result.stop_reason == "exhausted"
