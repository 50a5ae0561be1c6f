"""The set-up search (agents.setup): start pose, fields and route of a new enclosure."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

import agents.setup.run as run_module
from agents.cli import main
from agents.setup import SetupError, SetupSettings, setup_scene
from agents.setup.diagnosis import diagnose, report
from agents.setup.objective import Robustness, progress, trial_score
from armbox_gym.core.types import Evaluation, Outcome
from armbox_gym.scene.library import load_scene
from armbox_gym.scene.model import SceneError
from armbox_gym.sim.evaluation import evaluate_design, evaluate_designs
from tests.support.scenes import write_baffle


@pytest.fixture(scope="module")
def walled(folder: Path):
    """The baffle down to 0.5 cm above the floor: the target is walled off."""
    return load_scene(write_baffle(folder, 0.5, "walled"), check_start=False)


SMALL = SetupSettings(budget=40, seed=0, plan=False)  # today's search, without the planner


@pytest.fixture(scope="module")
def solved(baffle):
    return setup_scene(baffle, settings=SMALL)


def test_finds_a_working_setting_on_a_small_scene(solved, baffle) -> None:
    assert solved.solved
    # the scene as written (a straight arm: no start pose given) does not work
    assert evaluate_design(baffle, baffle.initial_design).outcome is not Outcome.SUCCESS
    assert not solved.trials[0].solved
    best = solved.best_trial
    assert best.score == min(t.score for t in solved.trials)
    # the returned scene reproduces it: a success from its start pose, at its COAR02
    ev = evaluate_design(solved.scene, solved.design)
    assert ev.outcome is Outcome.SUCCESS
    assert ev == solved.evaluation
    assert math.isclose(ev.coar, best.coar)
    np.testing.assert_allclose(solved.scene.initial_angles, best.angles)
    r = solved.robustness
    assert r is not None
    assert r.discriminated
    assert r.fraction >= SMALL.robust_fraction
    # the perturbed starts really succeed that often
    noise = np.random.default_rng(SMALL.seed).normal(
        0.0, SMALL.perturbation, (SMALL.perturbations, len(solved.design))
    )
    starts = [solved.scene.initial_angles + d for d in noise]
    evs = evaluate_designs(solved.scene, [solved.design] * len(starts), angles=starts)
    assert sum(e.outcome is Outcome.SUCCESS for e in evs) == r.perturbed


def test_same_seed_same_result(solved, baffle) -> None:
    again = setup_scene(baffle, settings=SMALL)
    assert again.trials == tuple(
        type(t)(**{**t.__dict__, "elapsed": a.elapsed})
        for t, a in zip(solved.trials, again.trials, strict=True)
    )
    assert again.scene == solved.scene


@pytest.mark.parametrize("strategy", ["tpe", "batch"])
def test_a_resumed_setup_ends_as_an_uninterrupted_one(
    baffle, tmp_path, monkeypatch, strategy
) -> None:
    settings = SetupSettings(budget=24, seed=3, plan=False, strategy=strategy, batch_size=8)
    whole = setup_scene(baffle, settings=settings, storage=tmp_path / "whole.sqlite")
    db = tmp_path / "cut.sqlite"
    if strategy == "tpe":
        owner, real = run_module._Evaluator, run_module._Evaluator.run

        def interrupted(self, trial):
            if trial.number == 13:  # mid-trial: trial 13 is left running in the storage
                raise KeyboardInterrupt
            return real(self, trial)
    else:
        owner, real = run_module.BatchEvaluator, run_module.BatchEvaluator.run

        def interrupted(self, trials):
            if trials and trials[0][0] == 16:  # mid-batch: the third batch is lost
                raise KeyboardInterrupt
            return real(self, trials)

    monkeypatch.setattr(owner, "run", interrupted)
    with pytest.raises(KeyboardInterrupt):
        setup_scene(baffle, settings=settings, storage=db)
    monkeypatch.setattr(owner, "run", real)
    with pytest.raises(SetupError, match="resume"):
        setup_scene(baffle, settings=settings, storage=db)
    resumed = setup_scene(baffle, settings=settings, storage=db, resume=True)
    key = [(t.number, t.score, t.params, t.angles, t.message) for t in whole.trials]
    assert [(t.number, t.score, t.params, t.angles, t.message) for t in resumed.trials] == key
    assert resumed.scene == whole.scene
    with pytest.raises(SetupError, match="nothing to resume"):
        setup_scene(
            baffle,
            settings=dataclasses.replace(settings, seed=4),
            storage=db,
            resume=True,
        )
    if strategy == "batch":  # a budget that ends mid-batch, resumed with a larger one
        part = tmp_path / "part.sqlite"
        setup_scene(baffle, settings=dataclasses.replace(settings, budget=20), storage=part)
        more = setup_scene(baffle, settings=settings, storage=part, resume=True)
        assert [(t.number, t.score, t.params, t.angles) for t in more.trials] == [
            (t.number, t.score, t.params, t.angles) for t in whole.trials
        ]


def test_diagnosis_of_a_walled_off_target(walled, folder, capsys) -> None:
    result = setup_scene(walled, settings=SetupSettings(budget=30, plan_samples=3000))
    assert not result.solved
    d = diagnose(result)
    assert sum(d.counts.values()) == 30
    assert set(d.counts) <= {"crash", "stuck", "singular", "minor_hit", "pose not clear",
                             "no route", "success, not robust"}  # fmt: skip
    assert any("no collision-free route" in s for s in d.findings)
    assert d.furthest == result.best_trial
    assert "furthest attempt" in d.text()
    # the planner's verdict is quoted: no path within its budget, and not called a proof
    assert result.plan.startswith("no path found")
    assert not result.plan_found
    assert "planner: no path found" in d.text()
    assert "not proven" in d.text()
    # the command line: the changes are tried (each ruled out by the planner), the best
    # attempt is written marked unsolved, exit 1 with one warning line, report and picture
    out = folder / "walled-setup.toml"
    code = main(["setup", str(folder / "walled.toml"), "--budget", "20", "--quiet",
                 "--plan-time", "1", "--out", str(out)])  # fmt: skip
    assert code == 1
    text = capsys.readouterr()
    assert "diagnosis" in text.out
    assert "no collision-free route" in text.out
    assert "planner: no path found in" in text.out
    assert "tried:" in text.out
    assert "longer links" in text.out
    assert "ruled out by the planner" in text.out
    warnings = [line for line in text.err.splitlines() if line.startswith("armbox:")]
    assert len(warnings) == 1
    assert warnings[0].startswith("armbox: warning:")
    unsolved = load_scene(out)
    assert unsolved.setup_status.startswith("unsolved: ")
    assert "diagnosis" in Path(f"{out}.report.txt").read_text()
    assert Path(f"{out}.png").stat().st_size > 0


def test_cli_writes_a_scene_that_loads_and_succeeds(baffle, folder, capsys) -> None:
    out = folder / "baffle-setup.toml"
    code = main(["setup", str(folder / "baffle.toml"), "--budget", "40", "--quiet", "--no-plan",
                 "--out", str(out)])  # fmt: skip
    assert code == 0, capsys.readouterr()
    scene = load_scene(out)  # with the start pose checked
    assert evaluate_design(scene, scene.initial_design).outcome is Outcome.SUCCESS
    assert "solved" in Path(f"{out}.report.txt").read_text()


def test_bad_inputs_get_clear_errors(baffle, folder, capsys) -> None:
    with pytest.raises(SceneError, match="reach"):
        setup_scene(baffle, (10.0, 10.0, 10.0), settings=SMALL)
    with pytest.raises(SetupError, match="at least 1"):
        setup_scene(baffle, settings=SetupSettings(budget=0))
    with pytest.raises(SetupError, match="no primitive named 'celing'.*'floor'"):
        setup_scene(baffle, settings=SetupSettings(budget=5, primitives=("celing",)))
    path = str(folder / "baffle.toml")
    assert main(["setup", path, "--design", "10,10,10", "--quiet", "--no-fallback"]) == 2
    assert "reach" in capsys.readouterr().err
    assert main(["setup", path, "--budget", "0"]) == 2
    assert "--budget: expected a number >= 1, got 0" in capsys.readouterr().err
    assert main(["setup", path, "--primitives", "celing", "--quiet"]) == 2
    assert "no primitive named 'celing'" in capsys.readouterr().err
    assert main(["setup", path, "--resume", "--quiet"]) == 2
    assert "--db" in capsys.readouterr().err


def test_report_lists_every_trial(solved) -> None:
    text = report(solved)
    assert "solved" in text.splitlines()[1]
    assert len([ln for ln in text.splitlines() if ln.strip().startswith(tuple("0123456789"))]) >= 40


def test_the_objective_ranks_further_failures_better(baffle) -> None:
    def failing(reached: int, distance: float) -> Evaluation:
        return Evaluation((26.0,) * 8, Outcome.CRASH, 10, targets_reached=reached,
                          target_distance=distance)  # fmt: skip

    start = np.array([-60.0, 50.0])
    ranked = [failing(0, 40.0), failing(0, 10.0), failing(1, 30.0), failing(1, 5.0),
              failing(3, 4.0)]  # fmt: skip
    progs = [progress(baffle, ev, start) for ev in ranked]
    assert progs == sorted(progs)
    assert len(set(progs)) == len(progs)
    scores = [trial_score(ev, p, None, 0.75) for ev, p in zip(ranked, progs, strict=True)]
    assert scores == sorted(scores, reverse=True)
    ok = Evaluation((26.0,) * 8, Outcome.SUCCESS, 50, coar=0.3)
    robust = Robustness(8, 8, 3, 20)
    assert trial_score(ok, 1.0, robust, 0.75) < 1.0 < trial_score(ok, 1.0, None, 0.75)
    assert trial_score(ok, 1.0, Robustness(8, 8, 20, 20), 0.75) >= 1.0  # all succeed
    assert max(scores) < 10.0


def test_progress_signal_is_the_same_on_both_paths() -> None:
    scene = load_scene("hyperredundant")
    rng = np.random.default_rng(1)
    starts = [scene.initial_angles + rng.normal(0.0, 0.15, 10) for _ in range(6)]
    designs = [scene.initial_design] * len(starts)
    fast = evaluate_designs(scene, designs, angles=starts)
    ref = evaluate_designs(scene, designs, angles=starts, engine="pymunk")
    assert fast == ref
    assert {e.outcome for e in fast} != {Outcome.SUCCESS}  # some fail part way
    assert all(e.target_distance >= 0.0 for e in fast)


def test_per_design_start_angles_are_checked() -> None:
    scene = load_scene("figure7")
    d = scene.initial_design
    with pytest.raises(ValueError, match="angles: 1 rows for 2 designs"):
        evaluate_designs(scene, [d, d], angles=[scene.initial_angles])
    with pytest.raises(ValueError, match="5 finite angles"):
        evaluate_designs(scene, [d], angles=[[0.0, 1.0]])
    # the scene's own angles given explicitly: the same evaluation
    assert evaluate_designs(scene, [d], angles=[scene.initial_angles]) == evaluate_designs(
        scene, [d]
    )
