"""Never a dead end, a true diagnosis, readable output (issue 24): the set-up's fallback and report.

The fallback's logic runs against a fake set-up and planner (their answers a function of the
design and base), so the order of the changes, the planner's veto and the budget shares are
checked in milliseconds; the diagnosis runs on constructed trial records in a real scene.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import re
import sys
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest

import agents.cli.setup as cli_setup
import agents.setup.fallback as fallback
from agents.cli import build_parser, main
from agents.cli.args import load_scene_arg
from agents.setup import SetupSettings
from agents.setup.diagnosis import diagnose, outcome_title, report
from agents.setup.from_plan import PlanStep
from agents.setup.naming import param_label, primitive_labels, readable_params
from agents.setup.objective import Robustness, solved_score, trial_score
from agents.setup.run import SetupResult, TrialRecord
from armbox_gym.core.types import Evaluation, Outcome
from armbox_gym.scene.library import load_scene
from armbox_gym.scene.model import SceneError
from armbox_gym.scene.toml_io import parse_scene, scene_to_toml, write_scene
from tests.support.scenes import BAFFLE

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

REPO = Path(__file__).resolve().parents[3]


@pytest.fixture(scope="module")
def baffle_bases(tmp_path_factory: pytest.TempPathFactory):
    """The baffle box (as the ``baffle`` fixture) with a ``base_region`` to move the base in."""
    path = Path(tmp_path_factory.mktemp("fallback")) / "baffle.toml"
    text = BAFFLE.replace("BAFFLE_BOTTOM", "60.0")
    text = text.replace('self_collision = "ignore"', 'self_collision = "ignore"\n'
                        "base_region = [[-80.0, 20.0], [-40.0, 80.0]]")  # fmt: skip
    path.write_text(text)
    return load_scene(path, check_start=False)


# ------------------------------------------------------------------ scene keys


def read_back(text: str):
    return parse_scene(tomllib.loads(text), check_start=False)


def test_scene_keys_are_checked_and_read_back(baffle_bases, tmp_path) -> None:
    assert baffle_bases.base_region.tolist() == [[-80.0, 20.0], [-40.0, 80.0]]
    text = scene_to_toml(baffle_bases.replace(setup_status="unsolved: best trial 3 crash at 40%"))
    assert "base_region = [[-80.0, 20.0], [-40.0, 80.0]]" in text
    assert 'setup_status = "unsolved: best trial 3 crash at 40%"' in text
    plain = baffle_bases.replace(base_region=None)
    assert plain.source_hash != baffle_bases.source_hash
    # absent keys leave the hash as it was before they existed: the same as the file
    # without the key read back (the text has neither key)
    bare = tmp_path / "bare.toml"
    bare.write_text(BAFFLE.replace("BAFFLE_BOTTOM", "60.0"))
    assert load_scene(bare, check_start=False).source_hash == plain.source_hash
    assert "base_region" not in scene_to_toml(plain)
    unsolved = baffle_bases.replace(setup_status="unsolved: best trial 3 crash at 40%")
    assert read_back(text).source_hash == unsolved.source_hash
    with pytest.raises(SceneError, match="base_region: the rectangle .* does not contain"):
        baffle_bases.replace(base=np.array([-100.0, 50.0]))
    with pytest.raises(SceneError, match="base_region: expected .*min <= max"):
        baffle_bases.replace(base_region=np.array([[-40.0, 20.0], [-80.0, 80.0]]))
    with pytest.raises(SceneError, match='setup_status: expected "solved" or "unsolved'):
        baffle_bases.replace(setup_status="great")
    with pytest.raises(SceneError, match="setup_status: expected one line"):
        baffle_bases.replace(setup_status="unsolved:\nno")


# ------------------------------------------------------------------ naming


def test_parameters_are_named_by_primitive(baffle_bases) -> None:
    assert primitive_labels(baffle_bases) == ["door", "baffle", "floor", "back"]
    # angle_k is the k-th primitive in file order: the holds_target one (back) is not skipped
    assert param_label(baffle_bases, "angle_2") == "floor.angle"
    assert param_label(baffle_bases, "factor_1") == "baffle.factor"
    assert param_label(baffle_bases, "thickness") == "thickness"
    twins = baffle_bases.replace(
        primitives=tuple(dataclasses.replace(p, name="wall") for p in baffle_bases.primitives)
    )
    assert primitive_labels(twins) == ["opening_1", "corner_1", "wall_1", "corner_2"]
    rows = readable_params(baffle_bases, {"factor_2": 1.0, "angle_0": 90, "strength": 0.3})
    assert [k for k, _ in rows] == ["strength", "door.angle", "floor.factor"]


# ------------------------------------------------------------------ objective


def test_solved_settings_rank_generation_then_coar_then_robustness() -> None:
    rng = np.random.default_rng(0)
    cases = []
    size = 20  # one set-up, one design: one first generation
    for _ in range(300):
        gen = int(rng.integers(1, size))
        coar = float(rng.choice([0.0, 0.0005, 0.02, 0.3, 2.0, rng.uniform(0, 3)]))
        perturbed = int(rng.integers(6, 9))
        cases.append((coar, Robustness(perturbed, 8, gen, size)))
    # a plain reference: more of the generation succeeding first, then COAR02 as printed
    # (3 decimals of c / (1 + c)), then more perturbed starts succeeding

    def key(case: tuple[float, Robustness]) -> tuple[float, float, float]:
        coar, r = case
        return (-r.generation, round(coar / (1 + coar), 3), -r.fraction)

    scores = [solved_score(*c) for c in cases]
    assert all(0.0 <= s < 1.0 for s in scores)
    by_score = sorted(range(len(cases)), key=lambda k: (scores[k], k))
    by_key = sorted(range(len(cases)), key=lambda k: (key(cases[k]), k))
    assert [key(cases[k]) for k in by_score] == [key(cases[k]) for k in by_key]
    # through trial_score: still the solved tier, below every unsolved one
    ev = Evaluation(lengths=(10.0, 10.0), outcome=Outcome.SUCCESS, steps=100, coar=0.5)
    assert trial_score(ev, 1.0, Robustness(8, 8, 5, 10), 0.75) < 1.0
    assert trial_score(ev, 1.0, Robustness(5, 8, 5, 10), 0.75) >= 1.0


# ------------------------------------------------------------------ the fallback


class FakeSetup:
    """Stands in for setup_scene: solved only for the listed (design, base) pairs."""

    def __init__(self, solves: set[tuple[tuple[float, ...], tuple[float, float]]]) -> None:
        self.solves = solves
        self.calls: list[tuple[tuple[float, ...], tuple[float, float], Any]] = []
        self.steps: list[Any] = []  # the plan_step each call was given

    def __call__(self, scene, design, settings, **kw: Any) -> Any:
        design = tuple(float(v) for v in design)
        base = (float(scene.base[0]), float(scene.base[1]))
        self.calls.append((design, base, settings))
        self.steps.append(kw.get("plan_step"))
        solved = (design, base) in self.solves
        best = SimpleNamespace(
            number=3, outcome="crash", state="evaluated", progress=0.4, message="stuck",
            score=0.5 if solved else 5.0 - 0.01 * len(self.calls),
        )  # fmt: skip
        return SimpleNamespace(
            solved=solved,
            plan="path found",
            best_trial=best,
            trials=[best] * 4,
            seconds=0.1,
            space=None,
        )


def fake_plan(blocked: set[tuple[float, ...]]):
    def plan(scene, design, **kw: Any) -> PlanStep:
        found = tuple(design) not in blocked
        verdict = "path found: 9 poses" if found else "no path found in 1 s / 50 samples"
        return PlanStep(SimpleNamespace(found=found, proven_impossible=False), verdict)

    return plan


def test_the_fallback_tries_checked_changes_in_order(baffle_bases, monkeypatch) -> None:
    design = tuple(baffle_bases.initial_design)
    changes = fallback.changes_to_try(baffle_bases, design)
    kinds = [c.kind for c in changes]
    assert kinds == ["longer links", "one link more"] + ["base moved"] * fallback.MAX_BASES
    assert changes[0].design == tuple(round(v * fallback.SCALE, 3) for v in design)
    assert changes[1].design == (*design[:-1], 13.0, 13.0)  # the last link split
    bases = [c.base for c in changes if c.kind == "base moved"]
    mid_y = 50.0  # the gate's midpoint is (0, 50): nearest the opening's axis first
    assert [abs(b[1] - mid_y) for b in bases] == sorted(abs(b[1] - mid_y) for b in bases)
    assert all(-80 <= b[0] <= -40 and 20 <= b[1] <= 80 for b in bases)
    # on the axis (y = 50), nearest the door first; the scene's own base (-60, 50) left out
    assert [b.tolist() for b in bases] == [[-40.0, 50.0], [-50.0, 50.0], [-70.0, 50.0]]
    assert not any(np.allclose(b, baffle_bases.base) for b in bases)
    # the longer design has no path: the planner rules it out before the controller
    # spends anything; one link more runs but fails; the first moved base solves
    target = (design, (float(bases[0][0]), float(bases[0][1])))
    fake = FakeSetup({target})
    monkeypatch.setattr(fallback, "setup_scene", fake)
    monkeypatch.setattr(fallback, "run_plan", fake_plan({changes[0].design}))
    found = fallback.setup_with_fallback(baffle_bases, settings=SetupSettings(budget=40))
    assert [a.change.kind for a in found.attempts] == [
        "initial", "longer links", "one link more", "base moved",
    ]  # fmt: skip
    assert found.solved
    assert found.change.kind == "base moved"
    assert np.allclose(found.change.base, bases[0])
    assert found.attempts[1].result is None
    assert "ruled out by the planner: no path found in 1 s / 50 samples" in found.tried()[1]
    assert [c[0] for c in fake.calls] == [design, changes[1].design, design]
    # the initial design gets the whole trial budget, each change half of it
    assert [c[2].budget for c in fake.calls] == [40, 20, 20]


class PlanFollowingSetup(FakeSetup):
    """FakeSetup whose set-ups with the planner on follow the plan's poles, and never solve."""

    def __call__(self, scene, design, settings, **kw: Any) -> Any:
        result = super().__call__(scene, design, settings, **kw)
        result.space = SimpleNamespace(route="plan" if settings.plan else "auto")
        result.solved = result.solved and not settings.plan
        return result


def test_a_failed_plan_route_is_followed_by_the_own_routes(baffle_bases, monkeypatch) -> None:
    design = tuple(baffle_bases.initial_design)
    base = (float(baffle_bases.base[0]), float(baffle_bases.base[1]))
    fake = PlanFollowingSetup({(design, base)})
    plans: list[tuple[float, ...]] = []
    planner = fake_plan(set())

    def counted(scene, design, **kw: Any) -> PlanStep:
        plans.append(tuple(design))
        return planner(scene, design, **kw)

    monkeypatch.setattr(fallback, "setup_scene", fake)
    monkeypatch.setattr(fallback, "run_plan", counted)
    found = fallback.setup_with_fallback(baffle_bases, settings=SetupSettings(budget=40))
    # the initial design followed the plan and failed; the same design and base on the
    # set-up's own routes (the planner off) solve: not a change of the scene's design or base
    assert [a.change.kind for a in found.attempts] == ["initial", fallback.OWN_ROUTES]
    assert found.solved
    assert not found.change.changed
    assert [c[2].plan for c in fake.calls] == [True, False]
    # its report says why no plan was asked, not "--no-plan" (a flag nobody passed)
    assert fake.steps[1].result is None
    assert fake.steps[1].line == fallback.OWN_ROUTES_PLAN
    assert [c[2].budget for c in fake.calls] == [40, 20]
    assert plans == []  # the fallback's planner ran for no change (the initial one is setup's)
    # a set-up that did not follow the plan gets no second try of its own routes
    plain = FakeSetup(set())
    monkeypatch.setattr(fallback, "setup_scene", plain)
    again = fallback.setup_with_fallback(baffle_bases, settings=SetupSettings(budget=40))
    assert fallback.OWN_ROUTES not in [a.change.kind for a in again.attempts]


def test_the_own_routes_get_half_the_time_left(baffle_bases, monkeypatch) -> None:
    clock = [0.0]
    fake = PlanFollowingSetup(set())

    def spends(scene, design, settings, **kw: Any) -> Any:
        clock[0] += settings.time_limit
        return fake(scene, design, settings, **kw)

    monkeypatch.setattr(fallback, "time", SimpleNamespace(perf_counter=lambda: clock[0]))
    monkeypatch.setattr(fallback, "setup_scene", spends)
    monkeypatch.setattr(fallback, "run_plan", fake_plan(set()))
    fallback.setup_with_fallback(baffle_bases, settings=SetupSettings(budget=None, time_limit=60))
    limits = [c[2].time_limit for c in fake.calls]
    n = len(fallback.changes_to_try(baffle_bases, tuple(baffle_bases.initial_design)))
    assert limits[:2] == pytest.approx([30.0, 30.0 * fallback.OWN_ROUTES_SHARE])
    assert limits[2:] == pytest.approx([15.0 / n] * n)
    assert sum(limits) == pytest.approx(60.0)


def test_the_time_limit_is_shared(baffle_bases, monkeypatch) -> None:
    clock = [0.0]
    fake = FakeSetup(set())

    def spends(scene, design, settings, **kw: Any) -> Any:  # each set-up spends its limit
        clock[0] += settings.time_limit
        return fake(scene, design, settings, **kw)

    monkeypatch.setattr(fallback, "time", SimpleNamespace(perf_counter=lambda: clock[0]))
    monkeypatch.setattr(fallback, "setup_scene", spends)
    monkeypatch.setattr(fallback, "run_plan", fake_plan(set()))
    found = fallback.setup_with_fallback(
        baffle_bases, settings=SetupSettings(budget=None, time_limit=60)
    )
    limits = [c[2].time_limit for c in fake.calls]
    assert limits[0] == pytest.approx(30.0)
    n = len(fallback.changes_to_try(baffle_bases, tuple(baffle_bases.initial_design)))
    assert len(limits) == 1 + n
    # each change gets an equal share of what is left
    assert limits[1:] == pytest.approx([30.0 / n] * n)
    assert sum(limits) == pytest.approx(60.0)
    assert not found.solved
    # nothing solved: the attempt whose best trial scores lowest is chosen (the last here)
    assert found.chosen == len(found.attempts) - 1


def test_no_path_for_the_initial_design_leaves_more_time_for_the_changes(
    baffle_bases, monkeypatch
) -> None:
    clock = [0.0]
    fake = FakeSetup(set())

    def spends(scene, design, settings, **kw: Any) -> Any:
        clock[0] += settings.time_limit
        return fake(scene, design, settings, **kw)

    monkeypatch.setattr(fallback, "time", SimpleNamespace(perf_counter=lambda: clock[0]))
    monkeypatch.setattr(fallback, "setup_scene", spends)
    monkeypatch.setattr(fallback, "run_plan", fake_plan({tuple(baffle_bases.initial_design)}))
    fallback.setup_with_fallback(baffle_bases, settings=SetupSettings(budget=None, time_limit=60))
    limits = [c[2].time_limit for c in fake.calls]
    assert limits[0] == pytest.approx(60.0 * fallback.NO_PATH_SHARE)
    # the five changes share the 45 s left; the moved bases (the same design: no path in the
    # fake) are ruled out by the planner and spend nothing
    assert limits[1:] == pytest.approx([9.0, 9.0])


def test_a_design_too_short_is_an_attempt_not_a_dead_end(baffle_bases, monkeypatch) -> None:
    fake = FakeSetup(set())
    monkeypatch.setattr(fallback, "run_plan", fake_plan(set()))

    def setup(scene, design, settings, **kw: Any) -> Any:
        if sum(design) < scene.reach_required():
            raise SceneError(f"design {list(design)} cannot reach the task")
        return fake(scene, design, settings, **kw)

    monkeypatch.setattr(fallback, "setup_scene", setup)
    short = (20.0, 20.0, 20.0)
    found = fallback.setup_with_fallback(baffle_bases, short, SetupSettings(budget=10))
    assert found.attempts[0].result is None
    assert "cannot reach the task" in found.attempts[0].why
    # the way in: base (-60, 50) through the door (x = 0, y in [20, 80]) to (85, 80): the
    # shortest such way is the straight line (it crosses x = 0 at y = 50 + 30 * 60 / 145)
    need = math.hypot(145.0, 30.0)
    assert fallback.length_needed(baffle_bases) == pytest.approx(need, abs=0.31)  # 60 cm / 200
    assert fallback.length_needed(baffle_bases) <= need
    # a gate off the straight line: the way bends at the gate's near end (closed form)
    high = baffle_bases.replace(base=np.array([-60.0, -40.0]), base_region=None)
    bent = math.hypot(60.0, 60.0) + math.hypot(85.0, 60.0)  # via the door's end (0, 20)
    assert fallback.length_needed(high) == pytest.approx(bent, abs=0.31)
    longer = found.attempts[1].change.design
    assert sum(longer) == pytest.approx(1.05 * fallback.length_needed(baffle_bases), abs=0.01)
    more = found.attempts[2].change.design  # a fourth link, all scaled to the length needed
    k = 1.05 * fallback.length_needed(baffle_bases) / 80.0
    assert more == pytest.approx((20.0 * k,) * 4, abs=1e-3)
    assert found.chosen is not None
    assert found.attempts[found.chosen].result is not None


# ------------------------------------------------------------------ the diagnosis


def record(number: int, outcome: str | None, message: str, **kw: Any) -> TrialRecord:
    values: dict[str, Any] = dict(
        number=number, score=6.0, state="evaluated", outcome=outcome, message=message,
        steps=50, progress=0.3, heading_for="pole of 'door'", coar=math.nan, robust=-1,
        generation=-1, generation_size=0, elapsed=0.1,
    )  # fmt: skip
    values.update(kw)
    return TrialRecord(**values)


def constructed(baffle, trials: list[TrialRecord], **kw: Any) -> SetupResult:
    best = min(range(len(trials)), key=lambda k: (trials[k].score, k))
    values: dict[str, Any] = dict(
        source="baffle", design=tuple(baffle.initial_design),
        settings=SetupSettings(budget=len(trials), plan=False), trials=tuple(trials), best=best,
        scene=baffle, evaluation=Evaluation(lengths=(1.0,), outcome=Outcome.CRASH, steps=1),
        robustness=None,
        first_solved=None, seconds=1.5, study_name="x", plan="not run (--no-plan)",
    )  # fmt: skip
    values.update(kw)
    return SetupResult(**values)


def test_crashes_are_counted_over_all_crashes_by_primitive(baffle_bases) -> None:
    trials = (
        [record(k, "crash", "joint 3 within d_abort of wall 1 (baffle)") for k in range(5)]
        + [record(5 + k, "crash", "link 4 crosses wall 0 (door)") for k in range(3)]
        + [record(8, "crash", "the end effector left the scene")]
        + [record(9 + k, "stuck", "no progress for 50 steps") for k in range(2)]
        + [record(11, "stuck", "joint 3 within d_abort of wall 2 (floor)", score=5.0,
                  progress=0.55, heading_for="the target path's first point (t1)")]
    )  # fmt: skip
    d = diagnose(constructed(baffle_bases, trials))
    assert d.crashes == 9
    assert d.walls == (("'baffle' (corner)", 5), ("'door' (opening)", 3))
    text = d.text()
    assert (
        "the 9 crashes by the primitive they name: 'baffle' (corner) 5, 'door' (opening) 3; "
        "1 name no wall" in text
    )
    assert d.counts == {"crash": 9, "stuck": 3}
    assert d.furthest.number == 11
    # the furthest attempt's stop is simulated again: its outcome is the real one
    assert "furthest attempt: trial 11 (55% of the test trajectory): " in text
    for guess in ("longer design", "robust_fraction", "most crashes", "in line with"):
        assert guess not in text


def test_a_completed_best_attempt_says_why_it_is_not_solved() -> None:
    scene = load_scene("figure7")  # its hand-found start pose completes the test trajectory
    best = record(4, "success", "completed", score=1.6, robust=3, progress=1.0,
                  heading_for="done", generation=0, generation_size=4)  # fmt: skip
    result = constructed(
        scene, [record(0, "crash", "link 4 crosses wall 0 (x)"), best],
        design=tuple(scene.initial_design), robustness=Robustness(3, 8, 0, 4),
    )  # fmt: skip
    text = diagnose(result).text()
    assert (
        "furthest attempt: trial 4 (100% of the test trajectory): success: completed the "
        "test trajectory" in text
    )
    assert (
        "but 3 of 8 perturbed starts succeed (6 needed) and 0 of 4 of the first "
        "generation (not discriminated: all or none succeed)" in text
    )
    assert "1 trials completed from their nominal start but not robustly" in text
    title = outcome_title(result)
    assert (
        title == "set-up NOT solved: best attempt, trial 4 (success from its nominal start, "
        "not robust)"
    )
    body = report(result)
    assert "done: completed" not in body
    assert "heading for done" not in body
    assert "heading for pole of 'door': link 4 crosses" in body


def test_after_a_resume_trials_and_seconds_cover_the_same_span(baffle_bases) -> None:
    trials = [record(k, "crash", "link 4 crosses wall 0 (door)") for k in range(10)]
    text = report(constructed(baffle_bases, trials, resumed=6, seconds=2.0))
    assert "10 trials (6 stored before this run, 4 in this run's 2.0 s)" in text.splitlines()[1]


# ------------------------------------------------------------------ the command line


def test_every_flag_the_setup_names_exists() -> None:
    parser = build_parser()
    subs = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    # the flags `armbox setup --help` lists (its usage line and options)
    flags = set(re.findall(r"--[a-z][a-z-]*", subs.choices["setup"].format_help()))
    assert {"--time", "--no-fallback", "--plan-time", "--budget"} <= flags
    sources = ["agents/setup/diagnosis.py", "agents/setup/fallback.py",
               "agents/setup/from_plan.py", "agents/cli/setup.py"]  # fmt: skip
    named = set()
    for src in sources:
        named |= set(re.findall(r"(?<![\w-])--[a-z][a-z-]*", (REPO / src).read_text()))
    assert named, "no flag found: the pattern is wrong"
    # agents/cli/setup.py also defines `armbox calibrate` (set-up's grid strategy): its flags
    calibrate = set(re.findall(r"--[a-z][a-z-]*", subs.choices["calibrate"].format_help()))
    assert named - flags - calibrate == set()


def test_a_rerun_keeps_the_previous_outputs(tmp_path: Path) -> None:
    out = tmp_path / "box-setup.toml"
    assert cli_setup._outputs(out, explicit=False) == out
    Path(f"{out}.report.txt").write_text("old")
    second = cli_setup._outputs(out, explicit=False)
    assert second == tmp_path / "box-setup-2.toml"
    Path(f"{second}.png").write_bytes(b"x")
    assert cli_setup._outputs(out, explicit=False) == tmp_path / "box-setup-3.toml"
    assert cli_setup._outputs(out, explicit=True) == out


def test_search_runs_on_an_unsolved_scene_with_one_warning(tmp_path, capsys) -> None:
    scene = load_scene("figure7").replace(setup_status="unsolved: best trial 2 crash at 30%")
    path = write_scene(scene, tmp_path / "figure7-setup.toml")
    assert load_scene_arg(str(path)).setup_status.startswith("unsolved")
    assert capsys.readouterr().err.count("armbox: warning:") == 1
    db = tmp_path / "r.sqlite"
    code = main(["search", str(path), "--budget", "3", "--workers", "1", "--quiet",
                 "--db", str(db)])  # fmt: skip
    err = capsys.readouterr().err
    assert code == 0, err
    assert err.count("armbox: warning:") == 1
    assert "found no working setting" in err


def test_the_bases_go_first_when_links_1_and_2_cross_the_walls(baffle_bases) -> None:
    crossing = [record(k, "crash", "link 2 crosses wall 0 (door)") for k in range(3)]
    others = [record(3 + k, "stuck", "no progress") for k in range(9)]
    assert fallback.base_first(constructed(baffle_bases, crossing + others))  # 3 of 12: a quarter
    assert not fallback.base_first(constructed(baffle_bases, crossing[:2] + others))
    assert not fallback.base_first(None)
    kinds = [c.kind for c in fallback.changes_to_try(baffle_bases, baffle_bases.initial_design,
                                                     bases_first=True)]  # fmt: skip
    assert kinds == ["base moved"] * fallback.MAX_BASES + ["longer links", "one link more"]


def test_a_link_1_that_cannot_swing_in_is_shortened_first_at_the_same_length() -> None:
    # engine_bay: link 1 is 60 cm, the base 50 cm above the hatch, whose stubs block its turn
    scene = load_scene(REPO / "experiments/scenes/engine_bay.toml", check_start=False)
    design = tuple(scene.initial_design)
    short = fallback.shorter_first_link(scene, design)
    assert short is not None
    distance = scene.base[1] - 100.0  # the bonnet (the gate line) is y = 100
    assert short[0] == pytest.approx(fallback.FIRST_LINK_SHARE * distance)
    k = short[1] / design[1]  # links 2..n scaled by one factor: the total and taper kept
    assert k > 1
    assert np.allclose(np.array(short[1:]) / design[1:], k, atol=1e-4)
    assert sum(short) == pytest.approx(sum(design), abs=1e-2)
    assert fallback.base_link_entry(scene, short[0]) is None  # now it can swing in
    for bases_first in (False, True):
        changes = fallback.changes_to_try(scene, design, bases_first=bases_first)
        assert changes[0].kind == "shorter link 1"
        assert changes[0].design == short
        assert [c.kind for c in changes].count("shorter link 1") == 1


def test_no_shorter_link_1_where_it_can_swing_in(baffle_bases) -> None:
    design = tuple(baffle_bases.initial_design)
    assert fallback.base_link_entry(baffle_bases, design[0]) is None
    assert fallback.shorter_first_link(baffle_bases, design) is None
    assert "shorter link 1" not in [c.kind for c in fallback.changes_to_try(baffle_bases, design)]


def test_a_dead_end_link_1_gives_the_shorter_link_1_the_time(monkeypatch) -> None:
    scene = load_scene(REPO / "experiments/scenes/engine_bay.toml", check_start=False)
    design = tuple(scene.initial_design)
    short = fallback.shorter_first_link(scene, design)
    clock = [0.0]
    fake = FakeSetup(set())
    steps: list[Any] = []

    def spends(scene, design, settings, **kw: Any) -> Any:
        clock[0] += settings.time_limit
        steps.append(kw.get("plan_step"))
        return fake(scene, design, settings, **kw)

    planned: list[tuple[float, ...]] = []

    def no_path(scene, design, **kw: Any) -> PlanStep:  # no path for any design in its budget
        planned.append(tuple(design))
        return fake_plan({tuple(design)})(scene, design, **kw)

    monkeypatch.setattr(fallback, "time", SimpleNamespace(perf_counter=lambda: clock[0]))
    monkeypatch.setattr(fallback, "setup_scene", spends)
    monkeypatch.setattr(fallback, "run_plan", no_path)
    found = fallback.setup_with_fallback(scene, settings=SetupSettings(budget=None, time_limit=60))
    # the initial design: no planner (its start has link 1 outside), the dead end's share
    assert planned[0] == short  # the first plan asked is the shorter link 1's
    assert steps[0].result is None
    assert steps[0].line == f"not run: {fallback.DEAD_END}"
    assert [c[0] for c in fake.calls][:2] == [design, short]
    limits = [c[2].time_limit for c in fake.calls]
    first = 60.0 * fallback.DEAD_END_SHARE
    assert limits[:2] == pytest.approx([first, (60.0 - first) * fallback.SHORTER_SHARE])
    # no path in its budget does not rule the shorter link 1 out; it does the other changes
    assert found.attempts[1].change.kind == fallback.SHORTER
    assert found.attempts[1].result is not None
    assert all(a.result is None for a in found.attempts[2:])
    # a proof that it cannot pass does rule it out
    proven = PlanStep(SimpleNamespace(found=False, proven_impossible=True), "impossible: short")
    monkeypatch.setattr(fallback, "run_plan", lambda scene, design, **kw: proven)
    fake.calls.clear()
    again = fallback.setup_with_fallback(scene, settings=SetupSettings(budget=None, time_limit=60))
    assert again.attempts[1].result is None
    assert "ruled out by the planner: impossible" in again.tried()[1]


def test_no_link_more_for_a_design_with_the_most_links(baffle_bases) -> None:
    from armbox_gym.core.kinematics import MAX_LINKS

    most = (8.0,) * MAX_LINKS
    kinds = [c.kind for c in fallback.changes_to_try(baffle_bases, most)]
    assert "one link more" not in kinds
    assert "longer links" in kinds
    fewer = [c.kind for c in fallback.changes_to_try(baffle_bases, most[:-1])]
    assert "one link more" in fewer
