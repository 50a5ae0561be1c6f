"""ArmBox-v0's start state: noisy by default (a fair benchmark), the nominal start one option
away, and never a start that is already crashed or through a wall."""

from __future__ import annotations

import inspect

import gymnasium as gym
import numpy as np
import pytest

import armbox_gym  # noqa: F401  (registers the envs)
from armbox_gym import load_scene
from armbox_gym.envs.arm_box import ArmBoxEnv


def test_default_start_is_noisy_and_seeded() -> None:
    default = inspect.signature(ArmBoxEnv.__init__).parameters["angle_noise"].default
    assert default == 0.05
    env = gym.make("ArmBox-v0", scene="figure7")
    starts = []
    for seed in (1, 1, 2):
        env.reset(seed=seed)
        starts.append(env.unwrapped.task.angles.copy())
    np.testing.assert_array_equal(starts[0], starts[1])
    assert not np.array_equal(starts[0], starts[2])
    nominal = load_scene("figure7").initial_angles
    assert not np.array_equal(starts[0], nominal)
    assert np.max(np.abs(starts[0] - nominal)) < 0.5  # noise of 0.05 rad, not a new pose


def test_nominal_start_is_one_option_away() -> None:
    nominal = load_scene("figure7").initial_angles
    env = gym.make("ArmBox-v0", scene="figure7")
    env.reset(seed=3, options={"nominal": True})
    np.testing.assert_array_equal(env.unwrapped.task.angles, nominal)
    env.reset(seed=3)  # the option holds for one episode
    assert not np.array_equal(env.unwrapped.task.angles, nominal)
    quiet = gym.make("ArmBox-v0", scene="figure7", angle_noise=0.0)
    for seed in (0, 1):
        quiet.reset(seed=seed)
        np.testing.assert_array_equal(quiet.unwrapped.task.angles, nominal)
    with pytest.raises(ValueError, match="nominal"):
        env.reset(options={"nominal": "yes"})


@pytest.mark.parametrize("scene", ["figure7", "example1"])
def test_noisy_starts_are_clear_of_the_walls(scene: str) -> None:
    # figure7 at 0.05 rad: 2 of 300 raw draws start within d_ABORT or through the wall.
    env = ArmBoxEnv(scene=scene, angle_noise=0.05)
    d_abort = env.scene.d_abort
    env.reset(seed=0)
    for _ in range(300 if scene == "figure7" else 60):
        env.reset()
        task = env.task
        clear = task.clearance.distance
        assert clear.size == 0 or clear.min() >= d_abort
        assert task.ee_clearance >= d_abort
        assert not task.world.link_contacts().any()
        assert task.outcome is None


def test_redraws_come_from_the_seed() -> None:
    a, b = ArmBoxEnv(scene="figure7"), ArmBoxEnv(scene="figure7")
    for env in (a, b):
        env.reset(seed=11)
    for _ in range(50):
        a.reset()
        b.reset()
        np.testing.assert_array_equal(a.task.angles, b.task.angles)


def test_no_clear_start_is_a_clear_error() -> None:
    env = ArmBoxEnv(scene="figure7", angle_noise=1e-6)
    through_the_wall = [np.pi / 2, 0.0, 0.0, 0.0, 0.0]  # straight up, across the wall at y=95
    with pytest.raises(ValueError, match="no start clear of the walls"):
        env.reset(seed=0, options={"angles": through_the_wall})
