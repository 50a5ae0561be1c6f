"""Outcomes one can trust: what ``is_success`` means, and the episode-end measures.

``is_success`` is a clean success (``Outcome.SUCCESS``) in both envs, ``completed`` a finished
target workspace (success or minor hit); at the end of an ``ArmBox-v0`` episode ``info`` holds
the trajectory's S02, R02, COAR02, w12 and DOF, exactly as ``evaluate_design`` gives them.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import armbox_gym  # noqa: F401  (registers the envs)
from armbox_gym import NullSpacePolicy, evaluate_design, list_scenes, load_scene
from armbox_gym.core.design_space import move_pairs
from armbox_gym.envs.design import ArmBoxDesignEnv
from tests.support.references import scales_exactly

MINOR_HIT_DESIGN = (110.0, 110.0, 65.0, 50.0, 60.0)  # example1: completes, a link touches
MINOR_HIT_PARENT = (100.0, 110.0, 75.0, 50.0, 60.0)  # one move (10 cm from link 3 to 1) away


def drive_baseline(env: gym.Env, **reset: object) -> tuple[dict, int]:
    """Run NullSpacePolicy to the episode's end; the last info and the step count."""
    obs, info = env.reset(**reset)  # type: ignore[arg-type]
    policy = NullSpacePolicy(env)
    steps, done = 0, False
    while not done:
        obs, _, terminated, truncated, info = env.step(policy.predict(obs)[0])
        steps += 1
        done = terminated or truncated
    return info, steps


def test_minor_hit_design_really_is_one() -> None:
    assert evaluate_design("example1", MINOR_HIT_DESIGN).outcome.value == "minor_hit"


def test_control_env_minor_hit_is_completed_not_success() -> None:
    env = gym.make("ArmBox-v0", scene="example1", lengths=MINOR_HIT_DESIGN, angle_noise=0.0)
    info, _ = drive_baseline(env, seed=0)
    assert info["outcome"] == "minor_hit"
    assert info["completed"] is True
    assert info["is_success"] is False


def test_control_env_success_is_both() -> None:
    env = gym.make("ArmBox-v0", scene="figure7", angle_noise=0.0)
    info, _ = drive_baseline(env, seed=0)
    assert info["outcome"] == "success"
    assert info["completed"] is True
    assert info["is_success"] is True


def test_design_env_minor_hit_is_completed_not_success() -> None:
    env = ArmBoxDesignEnv("example1")
    pairs = move_pairs(5)
    env.reset(options={"design": list(MINOR_HIT_PARENT)})
    _, _, _, _, info = env.step(pairs.index((0, 2)))  # 10 cm from link 3 to link 1
    assert info["design"] == MINOR_HIT_DESIGN
    assert info["outcome"] == "minor_hit"
    assert info["completed"] is True
    assert info["is_success"] is False
    env.reset()
    info = env.step(pairs.index((4, 3)))[4]  # (100, 110, 75, 50, 60): a success
    assert info["outcome"] == "success"
    assert info["completed"] is True
    assert info["is_success"] is True


def test_both_envs_agree_on_one_design() -> None:
    control = gym.make("ArmBox-v0", scene="example1", lengths=MINOR_HIT_DESIGN, angle_noise=0.0)
    c_info, _ = drive_baseline(control, seed=0)
    design = ArmBoxDesignEnv("example1")
    d_info = design.reset(options={"design": list(MINOR_HIT_DESIGN)})[1]
    for key in ("outcome", "completed", "is_success"):
        assert c_info[key] == d_info[key], key


# ------------------------------------------------------------------ episode-end measures


@pytest.mark.parametrize("scene", list_scenes())
def test_episode_end_measures_are_evaluate_designs(scene: str) -> None:
    expected = evaluate_design(scene, load_scene(scene).initial_design)
    if not expected.completed:
        pytest.skip(f"{scene}: the initial design does not complete ({expected.outcome})")
    env = gym.make("ArmBox-v0", scene=scene, angle_noise=0.0)
    info, _ = drive_baseline(env, seed=0)
    assert info["s02"] == expected.steps
    assert info["dof"] == expected.dof
    # the policy's actions scale back exactly only for a power-of-two joint-speed limit
    # (example1_fitted's fitted 0.096 rad per step is not): then equal to rounding
    exact = scales_exactly(load_scene(scene).max_joint_speed)
    for key, value in (
        ("r02", expected.joint_displacement),
        ("coar02", expected.coar),
        ("w12", expected.manipulability),
    ):
        assert info[key] == (value if exact else pytest.approx(value, rel=1e-9)), key


def test_per_step_coar_has_its_own_name() -> None:
    env = gym.make("ArmBox-v0", scene="figure7", angle_noise=0.0)
    env.reset(seed=0)
    info = env.step(np.zeros(5, dtype=np.float32))[4]
    assert "coar_step" in info
    assert "coar" not in info  # ambiguous: the step's or the trajectory's?
    assert "s02" not in info  # measures come when the task ends


def test_crash_measures_are_absent_but_dof() -> None:
    env = gym.make("ArmBox-v0", scene="example1", angle_noise=0.0)
    env.reset(seed=0)
    action = np.zeros(5, dtype=np.float32)
    action[1] = -1.0  # joint 2 at full speed: into the wall
    for _ in range(400):
        _, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            break
    assert info["outcome"] == "crash"
    for key in ("s02", "r02", "coar02", "w12"):  # they do not exist for a crash
        assert key not in info
    assert info["dof"] == 5


@pytest.mark.parametrize("limit", [0.0625, 0.125, 0.25, 0.5, 0.0961641321719009, 0.3])
def test_actions_round_trip_exactly_for_a_power_of_two_limit(limit: float) -> None:
    """The rule the env tests above lean on (tests.references.scales_exactly): exact for a
    power of two, and not for example1_fitted's fitted limit (nor 0.3)."""
    theta_dot = np.random.default_rng(0).uniform(-limit, limit, 10_000)
    exact = bool(np.all(theta_dot / limit * limit == theta_dot))
    assert exact == scales_exactly(limit)
