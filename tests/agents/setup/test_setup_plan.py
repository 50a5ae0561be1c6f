"""The set-up starts from the motion plan (issue 24): first trial, proofs, no ompl, determinism.

Small budgets throughout: the planner under a sample budget (deterministic), a few trials.
"""

from __future__ import annotations

import dataclasses
import re
import sys

import numpy as np
import pytest

from agents.cli import main
from agents.plan import plan
from agents.setup import SetupError, SetupSettings, setup_scene
from agents.setup.objective import pose_violations
from armbox_gym.core.kinematics import forward_kinematics

SAMPLES = 4000
"""The planner's sample budget in these tests (the baffle's plan needs about 2,000)."""

PLANNED = SetupSettings(budget=3, seed=0, plan_samples=SAMPLES, plan_time=120.0, route="plan")
"""The plan's route asked for (``auto`` takes it only from a plan kept off the walls)."""


@pytest.fixture(scope="module")
def started(baffle):
    return setup_scene(baffle, settings=PLANNED)


def _no_seconds(verdict: str) -> str:
    return re.sub(r"in [0-9.]+ s", "in _ s", verdict)


def test_the_first_trial_is_the_plans_start_and_poles(started, baffle) -> None:
    reference = plan(baffle, baffle.initial_design, seed=0, max_samples=SAMPLES, time_limit=120.0)
    assert reference.found
    assert started.plan_found
    assert _no_seconds(started.plan) == _no_seconds(reference.verdict)
    first = started.trials[0]
    assert first.params["start"] == "plan"
    assert first.params["pole_spacing"] == 4.0
    # the scene's own fields (clipped into the searched ranges)
    assert first.params["thickness"] == pytest.approx(max(baffle.fields.thickness, 3.0))
    space = started.space
    assert space is not None
    setting = space.suggest(_fixed(first.params))
    np.testing.assert_array_equal(setting.angles, reference.start)
    assert pose_violations(baffle, np.array([setting.angles]))[0] == 0  # checked as every pose
    scene = space.apply(setting)
    poles = np.array([p.pole for p in scene.primitives if p.name.startswith("route pole")])
    # a plain reference: the planned end effector every 4 goal radii of arc length, from its
    # last entry through the gate up to (not including) t1
    ee = np.array(
        [forward_kinematics(np.asarray(baffle.initial_design), q, baffle.base)[-1]
         for q in reference.path]
    )  # fmt: skip
    t1 = reference.phases[1]
    a, b = baffle.gate
    inside = [r for r in range(1, t1 + 1) if _crossed(ee[r - 1], ee[r], a, b)]
    way = ee[inside[-1] : t1 + 1]
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(way, axis=0), axis=1))])
    want = [way[min(int(np.searchsorted(arc, s)), len(way) - 2)]
            for s in np.arange(0.0, arc[-1], 4.0 * baffle.goal_radius)]  # fmt: skip
    want = np.unique(np.array(want), axis=0)
    np.testing.assert_allclose(np.unique(poles, axis=0), want)
    # the scene's own poles are switched off: only the planned ones attract
    assert all(p.pole is None for p in scene.primitives if not p.name.startswith("route pole"))


def _crossed(p: np.ndarray, q: np.ndarray, a: np.ndarray, b: np.ndarray) -> bool:
    def side(u: np.ndarray, v: np.ndarray, w: np.ndarray) -> float:
        return float((v[0] - u[0]) * (w[1] - u[1]) - (v[1] - u[1]) * (w[0] - u[0]))

    return side(a, b, p) * side(a, b, q) <= 0 and side(p, q, a) * side(p, q, b) <= 0


def _fixed(params: dict):
    import optuna

    return optuna.trial.FixedTrial(params)


def test_same_seed_same_result_under_a_sample_budget(started, baffle) -> None:
    again = setup_scene(baffle, settings=PLANNED)
    assert [(t.params, t.score, t.angles, t.message) for t in again.trials] == [
        (t.params, t.score, t.angles, t.message) for t in started.trials
    ]
    assert _no_seconds(again.plan) == _no_seconds(started.plan)
    assert again.scene == started.scene


def test_a_proven_impossible_design_stops_with_the_proof(baffle, folder, capsys) -> None:
    # one long link: its least reach (200 - 20 cm) is beyond the target (at most 149 cm away)
    design = (200.0, 10.0, 10.0)
    far = max(np.hypot(*(p - baffle.base)) for p in baffle.target.subgoals())
    assert 200.0 - 20.0 > far + baffle.goal_radius
    with pytest.raises(SetupError, match="planner proves.*impossible"):
        setup_scene(baffle, design, settings=PLANNED)
    path = str(folder / "baffle.toml")
    assert main(["setup", path, "--design", "200,10,10", "--budget", "2", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("armbox: error:") == 1
    assert "impossible" in err


def test_without_ompl_the_setup_runs_and_says_so(baffle, folder, capsys, monkeypatch) -> None:
    monkeypatch.setitem(sys.modules, "ompl", None)  # `import ompl` raises ImportError
    with pytest.raises(SetupError, match="not installed"):  # the plan's route needs a plan
        setup_scene(baffle, settings=PLANNED)
    result = setup_scene(baffle, settings=SetupSettings(budget=3, plan_samples=SAMPLES))
    assert len(result.trials) == 3
    assert not result.plan_found
    assert "not installed" in result.plan
    assert "pip install 'armbox[plan]'" in result.plan
    assert "start" not in result.trials[0].params  # searched as without a plan
    out = folder / "noompl-setup.toml"
    main(["setup", str(folder / "baffle.toml"), "--budget", "2", "--quiet", "--out", str(out)])
    printed = capsys.readouterr().out
    assert printed.count("not installed") == 1


def test_in_auto_a_plan_that_hugs_the_walls_gives_its_verdict_only(baffle) -> None:
    # the baffle's path with the 1 cm margin is not found in the budget: the plain plan's
    # (clearance about 0) is the verdict, and auto keeps the scene's and planned routes
    result = setup_scene(baffle, settings=SetupSettings(budget=2, plan_samples=SAMPLES))
    assert result.plan_found
    assert result.plan.startswith("path found")
    reference = plan(baffle, baffle.initial_design, seed=0, max_samples=SAMPLES, time_limit=120.0)
    assert _no_seconds(result.plan) == _no_seconds(reference.verdict)
    assert all("start" not in t.params and t.params.get("route") != "plan" for t in result.trials)
    assert result.space is not None
    assert result.space.route == "auto"


def test_in_auto_a_followable_plan_gives_the_route() -> None:
    from armbox_gym.scene.generate import generate

    drum = generate("drum", 2, "easy")
    settings = SetupSettings(budget=3, plan_samples=SAMPLES, plan_time=120.0)
    result = setup_scene(drum, settings=settings)
    # planned with the margin from a clear coil: its clearance is the margin's
    clearance = float(result.plan.split("least clearance ")[1].split(" cm")[0])
    assert clearance >= settings.plan_margin
    assert result.space is not None
    assert result.space.route == "plan"
    assert "route" not in result.trials[0].params  # the plan's poles, not a choice
    assert result.trials[0].params["start"] == "plan"
    assert all("pole_spacing" in t.params for t in result.trials)
    # the same scene with the plan's route asked for runs the same trials
    asked = setup_scene(drum, settings=dataclasses.replace(settings, route="plan"))
    assert [t.params for t in asked.trials] == [t.params for t in result.trials]


def test_no_plan_searches_as_before(baffle) -> None:
    result = setup_scene(baffle, settings=SetupSettings(budget=2, plan=False))
    assert result.plan.startswith("not run")
    assert "start" not in result.trials[0].params
    with pytest.raises(SetupError, match="needs the planner"):
        setup_scene(baffle, settings=SetupSettings(budget=2, plan=False, route="plan"))


def test_a_time_limit_spent_before_the_search_still_runs_one_batch(baffle) -> None:
    # the planner (twice, under a margin) or a first compile may spend a short limit: the
    # set-up still evaluates one batch rather than ending with no trial
    settings = SetupSettings(budget=None, time_limit=1e-9, plan_samples=SAMPLES)
    result = setup_scene(baffle, settings=settings)
    assert len(result.trials) == settings.batch_size
    assert result.seconds > settings.time_limit


def test_without_plain_a_missing_path_to_follow_is_no_verdict(monkeypatch) -> None:
    from types import SimpleNamespace

    import agents.plan as planning
    from agents.setup.from_plan import run_plan

    asked: list[float] = []

    def fake(scene, design, *, margin: float = 0.0, **kw):
        asked.append(margin)
        return SimpleNamespace(found=False, verdict=f"no path found (margin {margin:g})")

    monkeypatch.setattr(planning, "plan", fake)
    kw = {"seed": 0, "time_limit": 1.0, "max_samples": None, "margin": 2.0, "start": None}
    with_plain = run_plan(None, (1.0,), **kw)  # the followable plan, then the plain one
    assert asked == [2.0, 0.0]
    assert with_plain.result is not None
    assert with_plain.line == "no path found (margin 0)"
    asked.clear()
    alone = run_plan(None, (1.0,), plain=False, **kw)  # a path to follow, or nothing
    assert asked == [2.0]
    assert alone.result is None
    assert not alone.followable
    assert alone.line == "no path to follow (no path found (margin 2)); no plain plan asked"
