"""experiments.generated_benchmark: end to end with --quick, the same rows on 1 and 2 workers."""

from __future__ import annotations

import dataclasses
import json
import sys
from types import SimpleNamespace

import pytest

from armbox_gym.scene.generate import FAMILIES, LEVELS
from experiments.generated_benchmark import QUICK, load_planner, rates, run_all, scene_specs
from tests.support.quick_runs import run_quick

TIMING = ("seconds", "first_seconds", "plan_seconds")


def test_generated_benchmark_quick(tmp_path):
    config = run_quick("generated_benchmark", tmp_path)
    rows = json.loads((tmp_path / "results.json").read_text())
    assert len(rows) == config["settings"]["generated"] == 3
    assert [(r["family"], r["level"]) for r in rows] == [(f, "easy") for f in FAMILIES[:3]]
    for r in rows:
        assert r["verdict"] == "n/a"  # no planner asked for
        assert 1 <= r["trials"] <= QUICK.budget
        assert r["solved"] == (r["first_seconds"] is not None)
    text = (tmp_path / "results.md").read_text()
    assert "Per family and level" in text
    figure = tmp_path / "generated_scenes.png"
    assert figure.is_file()
    assert figure.stat().st_size < 200_000


def test_specs_cycle_through_every_family_and_level_with_seeded_scene_seeds():
    specs = scene_specs(31, 7)
    assert {(f, lv) for f, lv, _ in specs[:15]} == {(f, lv) for f in FAMILIES for lv in LEVELS}
    assert specs[15][:2] == specs[0][:2]
    assert specs == scene_specs(31, 7)
    assert [s for *_, s in specs] != [s for *_, s in scene_specs(31, 8)]


def _plain(row):
    return {k: v for k, v in row.items() if k not in TIMING}


def _planner(scene, *, time_limit, seed, max_samples):
    """A stand-in with the planner's signature: 'found' when the design is long enough."""
    found = scene.total_length > scene.reach_required()
    verdict = "path found" if found else "none"
    return SimpleNamespace(found=found, verdict=verdict, seconds=0.0, samples=10)


def test_one_and_two_workers_give_the_same_rows_under_a_trial_budget():
    cfg = dataclasses.replace(QUICK, generated=2, budget=2, time_limit=600.0)
    one = run_all(cfg, _planner, workers=1)
    two = run_all(cfg, _planner, workers=2)
    assert [_plain(r) for r in one] == [_plain(r) for r in two]
    assert all(r["verdict"] == "path found" and r["feasible"] for r in one)
    table = rates(one)
    assert [row[:4] for row in table] == [["duct", "easy", 1, 1], ["bay", "easy", 1, 1]]


def test_without_the_planner_its_flag_says_so(monkeypatch):
    monkeypatch.setitem(sys.modules, "agents.plan", None)  # as if the planner were not merged
    with pytest.raises(SystemExit, match="--planner needs agents.plan.plan"):
        load_planner()


def test_labels_are_the_sample_budgets_and_the_row_says_when_the_time_cap_ended_one():
    from experiments.generated_benchmark import PLAN_LABEL_SAMPLES, GeneratedConfig, run_one

    cfg = dataclasses.replace(QUICK, generated=1, budget=1, time_limit=600.0)
    assert GeneratedConfig().plan_samples == PLAN_LABEL_SAMPLES
    asked: list[dict] = []

    def capped(scene, **kw):  # no path, the time cap reached before the sample budget
        asked.append(kw)
        return SimpleNamespace(found=False, verdict="no path", seconds=kw["time_limit"], samples=9)

    spec = scene_specs(1, 3)[0]
    row = run_one(spec, cfg, capped)
    assert asked == [{"time_limit": cfg.plan_time, "seed": cfg.setup_seed,
                      "max_samples": cfg.plan_samples}]  # fmt: skip
    assert row["plan_timed_out"]
    assert row["plan_samples"] == 9
    spent = run_one(spec, cfg, lambda scene, **kw: SimpleNamespace(
        found=False, verdict="no path", seconds=1.0, samples=kw["max_samples"]))  # fmt: skip
    assert not spent["plan_timed_out"]  # the budget's own verdict
    from experiments.generated_benchmark import report_sections

    row.update(outcome="crash", first_seconds=None)
    head = report_sections(dataclasses.replace(cfg, planner=True), [row])[0]
    assert f"1 label(s) ended by the {cfg.plan_time:g} s cap" in head
    assert f"{cfg.plan_samples:,} samples each (deterministic)" in head


def test_a_sample_budget_gives_the_same_label_twice():
    pytest.importorskip("ompl")
    from armbox_gym.scene.generate import generate

    plan = load_planner()
    scene = generate("duct", scene_specs(1, 5)[0][2], "easy")
    first = plan(scene, time_limit=120.0, seed=0, max_samples=4000)
    again = plan(scene, time_limit=120.0, seed=0, max_samples=4000)
    assert (first.found, first.samples, first.verdict.split(" in ")[0]) == (
        again.found, again.samples, again.verdict.split(" in ")[0]
    )  # fmt: skip
    assert first.samples <= 4000 + 64  # the budget bounds it (a batch of motions past it at most)
