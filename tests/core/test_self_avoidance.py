"""Self-avoidance (beyond the paper): the controller pushes non-neighbour links apart.

The term of :func:`armbox_gym.core.kernels.self_repel_kernel` against independent references:
the pair distance's gradient by finite differences of a plain NumPy distance, the commanded
rate K of the field's closed form, the end effector's velocity unchanged (null space), and the
pair's distance rate raised by the push; then the scene key's validation and its round trip.
Units: cm, rad, control steps.
"""

from __future__ import annotations

import math
import sys

import numpy as np
import pytest

from armbox_gym.core.controller import NullSpaceController, SelfAvoidance
from armbox_gym.core.kinematics import forward_kinematics
from armbox_gym.scene.library import load_scene
from armbox_gym.scene.model import SceneError
from armbox_gym.scene.toml_io import parse_scene, scene_to_toml

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib


def seg_dist(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray) -> float:
    """Least distance of two segments by dense sampling refined by a clamped projection."""
    best = math.inf
    for s in np.linspace(0.0, 1.0, 401):
        p = a + s * (b - a)
        t = np.clip(np.dot(p - c, d - c) / np.dot(d - c, d - c), 0.0, 1.0)
        best = min(best, float(np.hypot(*(p - (c + t * (d - c))))))
    for t in np.linspace(0.0, 1.0, 401):
        q = c + t * (d - c)
        s = np.clip(np.dot(q - a, b - a) / np.dot(b - a, b - a), 0.0, 1.0)
        best = min(best, float(np.hypot(*(q - (a + s * (b - a))))))
    return best


# A folded 5-link arm whose links 1 and 4 (0-based 0 and 3) pass close to each other.
LENGTHS = np.array([30.0, 12.0, 12.0, 30.0, 10.0])
ANGLES = np.array([0.0, 2.2, 1.0, 0.25, -0.6])
RADIUS = 1.0


def pair_distance(angles: np.ndarray, i: int, j: int) -> float:
    p = forward_kinematics(LENGTHS, angles, (0.0, 0.0))
    return seg_dist(p[i], p[i + 1], p[j], p[j + 1])


def controller(strength: float) -> NullSpaceController:
    field = SelfAvoidance(thickness=5.0, strength=strength) if strength else None
    return NullSpaceController(LENGTHS, 1.0, 1.0, self_avoidance=field, link_radius=RADIUS)


def test_the_pose_has_exactly_one_pair_in_the_field() -> None:
    p = forward_kinematics(LENGTHS, ANGLES, (0.0, 0.0))
    gaps = {
        (i, j): seg_dist(p[i], p[i + 1], p[j], p[j + 1]) - 2 * RADIUS
        for i in range(5)
        for j in range(i + 2, 5)
    }
    near = [k for k, g in gaps.items() if g < 5.0]
    assert near == [(0, 3)], gaps


def test_the_push_is_the_distance_gradient_through_the_null_space() -> None:
    """null = g^T K / (g g^T), g = J_d (I - J^# J), J_d the FD gradient of the pair distance."""
    x_dot = np.array([0.3, -0.2])
    base = controller(0.0).step(ANGLES, x_dot, None).theta_dot
    strength = 0.7
    pushed = controller(strength).step(ANGLES, x_dot, None).theta_dot
    null = pushed - base
    # independent reference: J_d by central differences of a sampled segment distance
    h = 1e-5
    jd = np.array(
        [
            (pair_distance(ANGLES + h * e, 0, 3) - pair_distance(ANGLES - h * e, 0, 3)) / (2 * h)
            for e in np.eye(5)
        ]
    )
    assert np.allclose(jd[0], 0.0, atol=1e-6)  # joint 1 turns both links rigidly
    pts = forward_kinematics(LENGTHS, ANGLES, (0.0, 0.0))
    je = np.array(
        [[-(pts[-1, 1] - pts[k, 1]) for k in range(5)], [pts[-1, 0] - pts[k, 0] for k in range(5)]]
    )
    proj = np.eye(5) - np.linalg.pinv(je) @ je
    g = jd @ proj
    gap = pair_distance(ANGLES, 0, 3) - 2 * RADIUS
    k = strength * 1.0 * (1.0 - gap / 5.0)
    expected = g * k / float(g @ g)
    assert np.allclose(null, expected, rtol=1e-4, atol=1e-7)
    # the end effector's velocity is unchanged, and the pair separates at the rate K
    assert np.allclose(je @ pushed, je @ base, atol=1e-9)
    rate_base = float(jd @ base)
    rate_pushed = float(jd @ pushed)
    assert rate_pushed - rate_base == pytest.approx(k, rel=1e-4)
    # and by an actual step: the pair's distance grows more than without the push
    d0 = pair_distance(ANGLES, 0, 3)
    eps = 1e-3
    assert (
        pair_distance(ANGLES + eps * pushed, 0, 3) - d0
        > pair_distance(ANGLES + eps * base, 0, 3) - d0 + 0.5 * eps * k
    )


def test_pairs_beyond_the_thickness_are_not_pushed_and_off_is_the_paper() -> None:
    x_dot = np.array([0.3, -0.2])
    paper = NullSpaceController(LENGTHS, 1.0, 1.0).step(ANGLES, x_dot, None)
    thin = NullSpaceController(
        LENGTHS, 1.0, 1.0, self_avoidance=SelfAvoidance(1.0, 2.0), link_radius=RADIUS
    ).step(ANGLES, x_dot, None)
    zero = controller(0.0).step(ANGLES, x_dot, None)
    assert np.array_equal(thin.theta_dot, paper.theta_dot)
    assert np.array_equal(zero.theta_dot, paper.theta_dot)
    assert thin.coar == paper.coar


SA_SCENE = "figure7"


def test_the_scene_key_round_trips_and_changes_the_hash() -> None:
    scene = load_scene(SA_SCENE)
    assert scene.self_avoidance is None
    on = scene.replace(self_avoidance=SelfAvoidance(5.0, 0.5, 2.0))
    assert on.source_hash != scene.source_hash
    text = scene_to_toml(on)
    assert "self_avoidance = {" in text
    back = parse_scene(tomllib.loads(text), source="back")
    assert back.self_avoidance == SelfAvoidance(5.0, 0.5, 2.0)
    assert back.source_hash == on.source_hash
    assert "self_avoidance" not in scene_to_toml(scene)


@pytest.mark.parametrize(
    ("value", "message"),
    [
        ({"thickness": 0.0, "strength": 1.0}, "self_avoidance.thickness: must be > 0"),
        ({"thickness": 5.0, "strength": -1.0}, "self_avoidance.strength: must be >= 0"),
        (
            {"thickness": 5.0, "strength": 1.0, "exponent": 0},
            "self_avoidance.exponent: must be > 0",
        ),
        ({"thickness": 5.0}, "self_avoidance.strength: missing required field"),
        ({"thickness": 5.0, "strenght": 1.0}, "did you mean 'strength'"),
        ("on", "self_avoidance: expected a table"),
    ],
)
def test_the_scene_key_is_validated(value: object, message: str) -> None:
    scene = load_scene(SA_SCENE)
    data = tomllib.loads(scene_to_toml(scene))
    data["self_avoidance"] = value
    with pytest.raises(SceneError, match=message.replace("(", r"\(").replace(".", r"\.")):
        parse_scene(data, source="s.toml")


def test_the_compiled_evaluator_is_the_reference_with_self_avoidance() -> None:
    """unibody's initial design self-collides; pushed apart it completes, on both engines."""
    from armbox_gym.sim.evaluation import evaluate_designs

    scene = load_scene("unibody").replace(self_collision="crash")
    design = [tuple(scene.initial_design)]
    before = evaluate_designs(scene, design, engine="compiled")[0]
    assert before.outcome.value == "self_collision"
    on = scene.replace(self_avoidance=SelfAvoidance(5.0, 1.0))
    compiled = evaluate_designs(on, design, engine="compiled")[0]
    reference = evaluate_designs(on, design, engine="pymunk")[0]
    assert compiled == reference
    assert compiled.outcome.value == "success"


def test_a_set_up_turns_self_avoidance_on_where_the_scene_needs_it() -> None:
    """unibody's pose and fields kept: only the self-avoidance switch can solve it."""
    from agents.setup import SetupSettings, setup_scene

    scene = load_scene("unibody").replace(self_collision="crash")
    common = dict(
        budget=6, seed=0, fields="scene", pose="scene", route="scene", plan=False,
        avoid_points="off", perturbations=4, step=0.0,
    )  # fmt: skip
    off = setup_scene(scene, settings=SetupSettings(self_avoidance="off", **common))  # type: ignore[arg-type]
    assert not off.solved
    assert {t.outcome for t in off.trials} == {"self_collision"}
    on = setup_scene(scene, settings=SetupSettings(self_avoidance="on", **common))  # type: ignore[arg-type]
    assert on.solved
    assert on.scene.self_avoidance is not None
    written = parse_scene(tomllib.loads(scene_to_toml(on.scene)), source="written")
    assert written.self_avoidance == on.scene.self_avoidance


def test_the_set_up_settings_and_space_refuse_bad_modes() -> None:
    from agents.setup import SetupError, SetupSettings
    from agents.setup.space import SearchSpace

    with pytest.raises(SetupError, match="self_avoidance must be one of"):
        SetupSettings(self_avoidance="yes").check()
    with pytest.raises(SetupError, match="avoid_points must be one of"):
        SetupSettings(avoid_points="all").check()
    with pytest.raises(SetupError, match="margin must be >= 0"):
        SetupSettings(plan_margin=-1.0).check()
    scene = load_scene("unibody")
    with pytest.raises(ValueError, match="avoid_points must be 'off' or 'search'"):
        SearchSpace(scene, fields="scene", pose="scene", route="scene", avoid_points="on")
    assert SetupSettings().self_avoid_mode(scene, 3) == "off"  # the paper's scene ignores it
    crash = scene.replace(self_collision="crash")
    assert SetupSettings().self_avoid_mode(crash, 3) == "search"
    assert SetupSettings().self_avoid_mode(crash, 2) == "off"  # no non-neighbour links


def test_the_planner_start_is_a_clear_coil_outside_the_opening() -> None:
    from agents.setup.objective import pose_violations
    from agents.setup.run import coil_start

    scene = load_scene("example1").replace(self_collision="crash")
    pose = coil_start(scene, 0)
    assert pose is not None
    assert int(pose_violations(scene, pose)) == 0
    assert np.any(np.abs(pose[1:]) > 0.05)  # not the straight pose
    again = coil_start(scene, 0)
    assert again is not None
    assert np.array_equal(pose, again)  # seeded


@pytest.mark.parametrize("mode", ["all_joints", "midpoints"])
def test_avoid_points_round_trip_and_validation(mode: str) -> None:
    scene = load_scene(SA_SCENE)
    on = scene.replace(avoid_points=mode)
    assert on.source_hash != scene.source_hash
    back = parse_scene(tomllib.loads(scene_to_toml(on)), source="back")
    assert back.avoid_points == mode
    assert back.source_hash == on.source_hash
    data = tomllib.loads(scene_to_toml(scene))
    data["avoid_points"] = "joints"
    with pytest.raises(SceneError, match="avoid_points: expected one of"):
        parse_scene(data, source="s.toml")


def test_the_search_space_writes_its_switches_into_the_scene() -> None:
    import optuna

    from agents.setup.space import SearchSpace

    scene = load_scene("unibody").replace(self_collision="crash")
    space = SearchSpace(
        scene, fields="scene", pose="scene", route="scene", self_avoidance="search",
        avoid_points="search",
    )  # fmt: skip
    params = {"self_avoid": True, "self_thickness": 4.0, "self_strength": 0.3}
    setting = space.suggest(optuna.trial.FixedTrial({**params, "avoid_points": "midpoints"}))
    assert not isinstance(setting, str)
    built = space.apply(setting)
    assert built.self_avoidance == SelfAvoidance(4.0, 0.3)
    assert built.avoid_points == "midpoints"
    off = space.suggest(optuna.trial.FixedTrial({"self_avoid": False, "avoid_points": "paper"}))
    assert not isinstance(off, str)
    assert space.apply(off).self_avoidance is None
    assert space.scene_params()["self_avoid"] is False  # the first trial: the scene's own
