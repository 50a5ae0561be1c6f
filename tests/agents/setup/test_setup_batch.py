"""The batched set-up: scene variants per lane, a batch against the one-at-a-time trials."""

from __future__ import annotations

import dataclasses

import numpy as np
import optuna
import pytest

import agents.setup.run as run_module
from agents.setup import SetupSettings, setup_scene
from agents.setup.batch import BatchEvaluator, coil_rows
from agents.setup.lanes import VariantRows
from agents.setup.propose import AnswerTrial, BatchProposer
from agents.setup.space import SearchSpace, coil_angles
from armbox_gym.core.kinematics import (
    forward_kinematics,
    forward_kinematics_many,
    reduce_angles,
    reduce_design,
)
from armbox_gym.sim.evaluation import evaluate_designs, evaluate_variants, scene_variants
from armbox_gym.sim.scene_arrays import compile_scene


@pytest.fixture(scope="module")
def space(baffle) -> SearchSpace:
    return SearchSpace(baffle, fields="per_primitive", pose="search", route="auto")


def random_settings(space: SearchSpace, count: int, seed: int = 0):
    """Settings drawn uniformly (each a trial's answers), with their parameters."""
    out = []
    for k in range(count):
        trial = AnswerTrial(k, {}, np.random.default_rng([seed, k]))
        out.append((k, space.suggest(trial), dict(trial.params)))
    return out


@pytest.mark.parametrize("switches", [False, True])
def test_variant_rows_are_the_compiled_scene_of_the_applied_setting(space, switches) -> None:
    if switches:  # self-avoidance and the extra avoidance points searched as well
        space = SearchSpace(
            space.scene, fields="per_primitive", pose="search", route="auto",
            self_avoidance="search", avoid_points="search",
        )  # fmt: skip
    rows = VariantRows(space)
    routes = set()
    controllers = set()
    for _, setting, params in random_settings(space, 40):
        if isinstance(setting, str):
            continue
        routes.add(params.get("route"))
        cs = compile_scene(space.apply(setting))
        (fields, targets, first, distance, controller), route = rows.row(setting)
        np.testing.assert_array_equal(fields, cs.arrays.fields)
        np.testing.assert_array_equal(targets, cs.arrays.targets)
        assert first == cs.params.first_subgoal
        assert distance == cs.params.max_distance
        p = cs.params
        assert controller.tolist() == [p.self_thickness, p.self_strength, p.self_exponent,
                                       p.avoid_mode]  # fmt: skip
        controllers.add(tuple(controller))
        assert route.reach == space.apply(setting).reach_required()
    assert routes == {"scene", "planned"}  # both kinds of route were compared
    assert (len(controllers) > 5) == switches  # the switches' values compared when searched


def test_variant_lanes_equal_per_scene_evaluation_and_the_pymunk_reference(baffle) -> None:
    scenes = [baffle, baffle.with_field(1, strength=0.9, angle_deg=45.0),
              baffle.with_field(2, thickness=20.0, exponent=2.0)]  # fmt: skip
    variants, reach = scene_variants(baffle, scenes)
    rng = np.random.default_rng(2)
    starts = [coil_angles(8, np.pi / 2 + rng.normal(0, 0.3), -1.0, -0.4, -0.3) for _ in range(6)]
    index = [0, 1, 2, 2, 1, 0]
    design = baffle.initial_design
    got = evaluate_variants(baffle, variants, reach, [design] * 6, starts, index)
    for g, a, i in zip(got, starts, index, strict=True):
        assert g == evaluate_designs(scenes[i], [design], angles=[a])[0]
    assert len({(g.steps, g.targets_reached, g.message) for g in got}) > 2  # not all alike
    # the pymunk world is the oracle of the compiled kernel: two lanes
    for g, a, i in list(zip(got, starts, index, strict=True))[1:3]:
        assert g == evaluate_designs(scenes[i], [design], angles=[a], engine="pymunk")[0]
    with pytest.raises(ValueError, match="not a variant"):
        scene_variants(baffle, [baffle.replace(base=np.array([-61.0, 50.0]))])


SMALL = SetupSettings(budget=40, seed=2, plan=False, batch_size=16)


@pytest.fixture(scope="module")
def solved(baffle):
    result = setup_scene(baffle, settings=SMALL)
    assert result.solved
    return result


def paired_evaluators(space, baffle, settings, monkeypatch):
    """The one-at-a-time evaluator (the reference) and the batched one, on the same poses."""
    old = run_module._Evaluator(space, baffle.initial_design, settings)
    batch = BatchEvaluator(
        space, baffle.initial_design, seed=settings.seed, poses_per_trial=settings.poses_per_trial,
        noise=old.noise, generation=old.generation, robust_fraction=settings.robust_fraction,
        threads=1, start=0.0, batch_size=settings.batch_size,
    )  # fmt: skip
    monkeypatch.setattr(old, "candidates", lambda s, n: list(batch.candidates(s, n)))
    return old, batch


def test_a_batch_equals_its_trials_one_at_a_time(space, baffle, solved, monkeypatch) -> None:
    settings = dataclasses.replace(SMALL, budget=10)
    old, batch = paired_evaluators(space, baffle, settings, monkeypatch)
    trials = random_settings(space, 24, seed=7)
    # the set-up's solved trial (its number, so its poses): robustness runs in the second call
    best, number = solved.best_trial.params, solved.best_trial.number
    trials.append((number, space.suggest(optuna.trial.FixedTrial(best, number=number)), best))
    got = batch.run([(k, s) for k, s, _ in trials])
    states = set()
    for (k, _, params), (score, attrs) in zip(trials, got, strict=True):
        ref, ref_attrs = old.run(optuna.trial.FixedTrial(params, number=k))
        assert score == ref.score
        assert {**attrs, "elapsed": 0} == {**ref_attrs, "elapsed": 0}
        states.add(attrs["state"])
    assert "evaluated" in states
    assert len(states) > 1
    assert got[-1][1]["robust"] >= 0  # a success: robustness compared too
    assert got[-1][0] < 1.0


def test_batch_helpers_equal_their_one_pose_originals(baffle) -> None:
    rng = np.random.default_rng(0)
    h, b, ca, cb = (rng.uniform(-2, 2, 5) for _ in range(4))
    rows = coil_rows(8, h, b, ca, cb)
    for i in range(5):
        np.testing.assert_array_equal(rows[i], coil_angles(8, h[i], b[i], ca[i], cb[i]))
    design = [10.0, 0.0, 0.0, 5.0, 0.0, 7.0]
    angles = rng.normal(0, 1, (4, 6))
    red = reduce_angles(design, angles)
    lengths, _ = reduce_design(design, angles[0])
    pts = forward_kinematics_many(lengths, red, (1.0, -2.0))
    for i in range(4):
        ref_l, ref_a = reduce_design(design, angles[i])
        np.testing.assert_array_equal(red[i], ref_a)
        np.testing.assert_array_equal(pts[i], forward_kinematics(ref_l, ref_a, (1.0, -2.0)))


def test_the_proposer_is_deterministic_and_answers_in_range() -> None:
    def toy(values):  # a mixed toy space, best at x = 0.3, y = 4, c = "b"
        x, y, c = values["x"], values["y"], values["c"]
        return (x - 0.3) ** 2 + 0.01 * (y - 4) ** 2 + (c != "b")

    def search(seed):
        p = BatchProposer(seed, 12, enqueued=[{"x": 0.9, "c": "a"}])
        scores = []
        for _ in range(20):
            batch = p.propose(len(scores))
            trials = []
            for q in batch:
                t = AnswerTrial(q.number, q.values, np.random.default_rng([seed, q.number]))
                t.suggest_float("x", 0.0, 1.0)
                t.suggest_float("y", 0.0, 10.0, step=1.0)
                t.suggest_categorical("c", ("a", "b", "c"))
                trials.append(t)
            s = [toy(t.params) for t in trials]
            p.tell(batch, s, [t.params for t in trials], [t.dims for t in trials])
            scores += s
            assert all(0.0 <= t.params["x"] <= 1.0 and t.params["y"] in range(11) for t in trials)
        return scores, batch[0].values

    a, b = search(1), search(1)
    assert a == b
    assert min(a[0][-60:]) < 0.01  # CMA-ES found the optimum's neighbourhood
    assert search(2)[0] != a[0]


def test_a_degenerate_cma_run_is_restarted(monkeypatch) -> None:
    def failing(_solutions) -> None:
        raise np.linalg.LinAlgError("Eigenvalues did not converge")

    p = BatchProposer(0, 8)
    batches = []
    for _ in range(4):
        batch = p.propose(8 * len(batches))
        trials = []
        for q in batch:
            t = AnswerTrial(q.number, q.values, np.random.default_rng(q.number))
            t.suggest_float("x", 0.0, 1.0)
            trials.append(t)
        if p.cma is not None:  # cmaes failing as it does on a non-positive-definite covariance
            monkeypatch.setattr(p.cma, "tell", failing)
        p.tell(batch, [1.0] * 8, [t.params for t in trials], [t.dims for t in trials])
        batches.append(batch)
    assert p.run >= 2  # restarted after each failure
    assert all(len(b) == 8 for b in batches)


def test_same_seed_same_batched_setup(baffle, solved) -> None:
    settings = SMALL
    one, two = solved, setup_scene(baffle, settings=settings)
    strip = [dataclasses.replace(t, elapsed=0.0) for t in one.trials]
    assert strip == [dataclasses.replace(t, elapsed=0.0) for t in two.trials]
    assert one.scene == two.scene
    other = setup_scene(baffle, settings=dataclasses.replace(settings, seed=3))
    assert [t.params for t in other.trials] != [t.params for t in one.trials]


@pytest.mark.slow
def test_bench_setup_runs(capsys) -> None:
    from experiments.bench_setup import main as bench

    assert bench(["--time", "0.3", "--scenes", "cabinet"]) == 0
    out = capsys.readouterr().out
    assert "trials/s / tpe" in out
    assert "| cabinet | batch |" in out


def test_bad_batch_settings_get_clear_errors() -> None:
    from agents.setup import SetupError

    with pytest.raises(SetupError, match="strategy must be 'batch' or 'tpe'"):
        SetupSettings(strategy="cma").check()  # type: ignore[arg-type]
    with pytest.raises(SetupError, match="batch_size must be >= 4"):
        SetupSettings(batch_size=2).check()
    with pytest.raises(SetupError, match=r"explore must be in \[0, 1\)"):
        SetupSettings(explore=1.0).check()


def test_a_batch_with_the_controller_switches_searched_equals_one_at_a_time(
    baffle, monkeypatch
) -> None:
    # self-avoidance and the extra avoidance points are per-lane variants too: the batch runs
    # every switch setting in one call, and must equal the reference (each trial's own scene)
    space = SearchSpace(
        baffle, fields="per_primitive", pose="search", route="auto",
        self_avoidance="search", avoid_points="search",
    )  # fmt: skip
    settings = dataclasses.replace(SMALL, budget=10)
    old, batch = paired_evaluators(space, baffle, settings, monkeypatch)
    trials = random_settings(space, 16, seed=3)
    switches = {
        (s.keep_self_avoidance or s.self_avoidance is None, s.avoid_points)
        for _, s, _ in trials
        if not isinstance(s, str)
    }
    assert len(switches) > 2  # the batch mixes switch settings
    got = batch.run([(k, s) for k, s, _ in trials])
    for (k, _, params), (score, attrs) in zip(trials, got, strict=True):
        ref, ref_attrs = old.run(optuna.trial.FixedTrial(params, number=k))
        assert score == ref.score
        assert {**attrs, "elapsed": 0} == {**ref_attrs, "elapsed": 0}
