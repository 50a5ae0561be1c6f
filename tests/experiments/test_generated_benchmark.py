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


def _planner(scene, *, time_limit, seed):
    """A stand-in with the planner's signature: 'found' when the design is long enough."""
    found = scene.total_length > scene.reach_required()
    return SimpleNamespace(found=found, verdict="path found" if found else "none", seconds=0.0)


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
