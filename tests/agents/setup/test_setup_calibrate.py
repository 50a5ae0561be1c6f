"""Set-up by a grid: repelling fields by repeated trial trajectories (agents.setup.calibrate)."""

from __future__ import annotations

import math
import shutil

import numpy as np
import pytest

from agents.setup.calibrate import apply_fields, calibrate
from armbox_gym.core.types import Outcome
from armbox_gym.scene.library import SCENE_DIR, read_scene
from armbox_gym.sim.evaluation import evaluate_design

GRID = dict(strengths=(0.2, 0.3, 0.5), exponents=(1.0, 2.0))


@pytest.fixture(scope="module")
def result(example1):
    return calibrate(example1, **GRID)


def test_finds_the_succeeding_setting_with_the_lowest_coar(result, example1):
    assert result.succeeded
    assert len(result.rows) == 6
    ok = [r for r in result.rows if r.outcome is Outcome.SUCCESS]
    assert ok
    best = result.best_row
    assert best is not None
    assert best.outcome is Outcome.SUCCESS
    assert best.coar == min(r.coar for r in ok)
    assert result.evaluation is not None
    assert result.evaluation.coar == best.coar
    # The returned scene reproduces the returned evaluation.
    assert evaluate_design(result.scene, example1.initial_design) == result.evaluation
    assert result.scene.fields.strength == best.strength
    assert all(p.field.strength == best.strength for p in result.scene.primitives)
    assert all(p.field.exponent == best.exponent for p in result.scene.primitives)


def test_grid_order_is_deterministic(result, example1):
    again = calibrate(example1, **GRID)
    assert [(r.strength, r.exponent) for r in result.rows] == [
        (s, e) for s in GRID["strengths"] for e in GRID["exponents"]
    ]
    assert again.rows == result.rows
    assert again.best == result.best
    assert again.scene == result.scene


def test_target_primitives_keep_90_degrees(example1):
    s = apply_fields(example1, 0.5, thickness=20.0, angle_deg=45.0, exponent=1.0)
    for p in s.primitives:
        if p.walls:
            assert p.field.thickness == 20.0
            assert p.field.angle_deg == (90.0 if p.holds_target else 45.0)


def test_writing_out_gives_a_loadable_equal_scene(result, example1, tmp_path):
    out = tmp_path / "calibrated.toml"
    res = calibrate(example1, **GRID, out=out)
    assert read_scene(out) == res.scene == result.scene
    report = (tmp_path / "calibrated.toml.report.txt").read_text()
    assert "best of" in report


def test_refuses_to_overwrite_its_source(tmp_path):
    src = tmp_path / "scene.toml"
    shutil.copy(SCENE_DIR / "example1.toml", src)
    before = src.read_bytes()
    scene = read_scene(src)
    with pytest.raises(ValueError, match="overwrite"):
        calibrate(scene, strengths=(0.3,), exponents=(1.0,), out=tmp_path / "." / "scene.toml")
    assert src.read_bytes() == before


def test_nothing_succeeding_is_reported(example1, tmp_path):
    # Link 2 starts through the opening's lower stub: a crash whatever the fields.
    through_wall = example1.replace(initial_angles=np.radians([-30.0, 0.0, 150.0, 60.0, 60.0]))
    out = tmp_path / "none.toml"
    res = calibrate(through_wall, strengths=(0.3, 0.5), exponents=(1.0,), out=out)
    assert not res.succeeded
    assert res.scene is None
    assert res.evaluation is None
    assert res.best is None
    assert len(res.rows) == 2
    assert all(r.outcome is Outcome.CRASH for r in res.rows)
    assert all(math.isnan(r.coar) for r in res.rows)
    assert "no setting succeeded" in res.message
    assert "no setting succeeded" in res.report()
    assert not out.exists()
    assert "no setting succeeded" in (tmp_path / "none.toml.report.txt").read_text()


def test_the_report_says_where_the_failing_settings_failed(example1, tmp_path):
    through_wall = example1.replace(initial_angles=np.radians([-30.0, 0.0, 150.0, 60.0, 60.0]))
    out = tmp_path / "none.toml"
    res = calibrate(through_wall, strengths=(0.3, 0.5, 0.8), exponents=(1.0,), out=out)
    assert res.outcome_counts() == {Outcome.CRASH: 3}
    common = res.common_failure()
    assert common is not None
    outcome, message, n, (first, last) = common
    assert (outcome, n) == (Outcome.CRASH, 3)
    assert message == res.rows[0].message
    assert first == min(r.steps for r in res.rows)
    assert last == max(r.steps for r in res.rows)
    summary = res.failure_summary()
    assert summary.startswith("outcomes: 3 crash; most common failure: crash at step")
    assert f"{message!r} (3 of 3 settings)" in summary
    report = (tmp_path / "none.toml.report.txt").read_text()
    assert summary in report
    assert all(r.message in report for r in res.rows)  # each setting's message in the table


def test_a_success_has_no_common_failure(result):
    if all(r.succeeded for r in result.rows):
        assert result.common_failure() is None
    counts = result.outcome_counts()
    assert sum(counts.values()) == len(result.rows)
    assert list(counts.values()) == sorted(counts.values(), reverse=True)
    assert result.failure_summary().startswith("outcomes: ")


def test_invalid_grids_are_rejected(example1):
    with pytest.raises(ValueError, match="angles"):
        calibrate(example1, strengths=(0.3,), angles=(30.0,))
    with pytest.raises(ValueError, match="strengths"):
        calibrate(example1, strengths=())
    with pytest.raises(ValueError, match="thicknesses"):
        calibrate(example1, strengths=(0.3,), thicknesses=(0.0,))
