"""The RL ladder's ids: each is ArmBox-v0 on its scene, single and native vector, time-limited."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import armbox_gym  # noqa: F401  (registers the envs)
from armbox_gym import NullSpacePolicy, load_scene
from armbox_gym.envs.ladder import LADDER
from armbox_gym.envs.vector import ArmBoxVectorEnv

IDS = [task.env_id for task in LADDER]


def test_the_ladder_runs_from_the_open_box_to_ten_links() -> None:
    assert IDS[0] == "ArmBoxOpenBox-v0"
    assert [t.level for t in LADDER] == sorted(
        (t.level for t in LADDER), key="easy medium hard".split().index
    )
    dofs = [len(load_scene(t.scene).initial_design) for t in LADDER]
    assert dofs[0] == 3
    assert dofs[-1] == 10


@pytest.mark.parametrize("env_id", IDS)
def test_each_id_is_arm_box_on_its_scene(env_id: str) -> None:
    task = LADDER[IDS.index(env_id)]
    scene = load_scene(task.scene)
    env = gym.make(env_id)
    assert env.unwrapped.scene == scene
    assert env.spec.max_episode_steps == scene.max_steps
    assert env.unwrapped.reward == "progress"
    venv = gym.make_vec(env_id, num_envs=2)  # the vector entry point by default
    assert isinstance(venv.unwrapped, ArmBoxVectorEnv)
    assert venv.unwrapped.max_episode_steps == scene.max_steps
    assert venv.single_observation_space == env.observation_space
    # keyword arguments pass through
    assert gym.make(env_id, reward="paper").unwrapped.reward == "paper"


def test_open_box_passes_the_env_checker_and_truncates_at_its_limit() -> None:
    env = gym.make("ArmBoxOpenBox-v0")
    check_env(env.unwrapped, skip_render_check=True)
    env.reset(seed=0)
    zero = np.zeros(env.action_space.shape, dtype=np.float32)
    steps, truncated = 0, False
    while not truncated:
        _, _, terminated, truncated, _ = env.step(zero)
        assert not terminated  # standing still in a clear start never ends the task
        steps += 1
    assert steps == 200


def test_open_box_is_easy_for_the_baseline_and_not_for_random_actions() -> None:
    env = gym.make("ArmBoxOpenBox-v0")
    policy = NullSpacePolicy(env, saturate=False)
    wins, random_wins = 0, 0
    for seed in range(5):
        obs, _ = env.reset(seed=seed)
        done = False
        while not done:
            obs, _, terminated, truncated, info = env.step(policy.predict(obs)[0])
            done = terminated or truncated
        wins += info["is_success"]
        env.reset(seed=seed)
        env.action_space.seed(seed)
        done = False
        while not done:
            _, _, terminated, truncated, info = env.step(env.action_space.sample())
            done = terminated or truncated
        random_wins += info["is_success"]
    assert wins == 5
    assert random_wins == 0
