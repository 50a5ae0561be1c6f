"""ArmBox-v0's ``"paper"`` reward: a crash never pays more than standing still, and its scale is
the baseline's (about 1 per step) under random actions too (the default ``"progress"`` reward:
``tests/envs/test_env_reward_progress.py``)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import armbox_gym  # noqa: F401  (registers the envs)
from armbox_gym import NullSpacePolicy, list_scenes

SCENES = list_scenes()
HORIZON = 120


def still_return(scene: str, seed: int, steps: int) -> float:
    """The return of ``steps`` zero actions from the start that ``seed`` draws."""
    env = gym.make("ArmBox-v0", scene=scene, max_steps=10**6, reward="paper")  # no step limit
    env.reset(seed=seed)
    zero = np.zeros(env.action_space.shape, dtype=np.float32)
    total = 0.0
    for _ in range(steps):
        _, reward, terminated, _, _ = env.step(zero)
        assert not terminated  # a clear start: standing still never crashes nor completes
        total += reward
    return total


def run(scene: str, seed: int, actions: np.ndarray, hold: int) -> tuple[float, int, str | None]:
    """Return, steps and outcome of ``actions`` (each held ``hold`` steps) from ``seed``."""
    env = gym.make("ArmBox-v0", scene=scene, max_steps=10**6, reward="paper")  # no step limit
    env.reset(seed=seed)
    n = env.action_space.shape[0]
    total, t, outcome = 0.0, 0, None
    for a in actions:
        for _ in range(hold):
            _, reward, terminated, _, info = env.step(a[:n].astype(np.float32))
            total += reward
            t += 1
            if terminated:
                return total, t, info["outcome"]
    return total, t, outcome


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    scene=st.sampled_from(SCENES),
    seed=st.integers(0, 2**16),
    hold=st.integers(1, 12),
    raw=st.lists(st.lists(st.floats(-1.0, 1.0), min_size=10, max_size=10), min_size=1, max_size=20),
)
def test_a_crash_never_pays_more_than_standing_still(
    scene: str, seed: int, hold: int, raw: list[list[float]]
) -> None:
    actions = np.array(raw)
    total, steps, outcome = run(scene, seed, actions, hold)
    if outcome == "crash":
        assert total <= still_return(scene, seed, steps) + 1e-9


def test_holding_joint_2_into_the_wall_pays_less_than_nothing() -> None:
    # example1: joint 2 at full -1 speed crashes; it returned +17.8 against 0 for doing nothing.
    env = gym.make("ArmBox-v0", scene="example1", angle_noise=0.0, reward="paper")
    env.reset(seed=0)
    action = np.zeros(5, dtype=np.float32)
    action[1] = -1.0
    total, steps = 0.0, 0
    while True:
        _, reward, terminated, truncated, info = env.step(action)
        total += reward
        steps += 1
        if terminated or truncated:
            break
    assert info["outcome"] == "crash"
    assert total <= still_return("example1", 0, steps) - 10.0 + 1e-9


@pytest.mark.parametrize("scene", ["figure7", "hyperredundant"])
def test_random_action_rewards_are_of_the_baselines_order(scene: str) -> None:
    env = gym.make("ArmBox-v0", scene=scene, reward="paper")
    obs, _ = env.reset(seed=0)
    policy = NullSpacePolicy(env)
    baseline, done = [], False
    while not done:
        obs, reward, terminated, truncated, info = env.step(policy.predict(obs)[0])
        baseline.append(reward - info["reward_complete"] - info["reward_subgoal"])
        done = terminated or truncated
    env.action_space.seed(0)
    env.reset(seed=1)
    shaped = []
    for _ in range(400):
        _, reward, terminated, truncated, info = env.step(env.action_space.sample())
        # the dense part: once-per-episode completion and crash terms left out
        shaped.append(reward - info["reward_crash"] - info["reward_complete"])
        assert -1.0 <= info["reward_progress"] <= 1.0
        if terminated or truncated:
            env.reset()
    scale = max(abs(v) for v in baseline)
    assert scale == pytest.approx(1.0, abs=0.2)
    n_points = env.unwrapped.task.clearance.distance.size
    assert max(abs(v) for v in shaped) <= 1.0 + 1.0 + 0.1 * n_points + 1.0  # progress, targets,
    # depth, minor hit: never the +-58 / +-37 that progress / V_e reached before


@pytest.mark.parametrize("scene", SCENES)
def test_crashes_from_random_actions_pay_less_than_standing_still(scene: str) -> None:
    # The property above on seeded draws, checking that crashes do happen in every scene.
    rng = np.random.default_rng(0)
    crashes = 0
    for seed in range(12):
        actions = rng.choice([-1.0, -0.5, 0.0, 0.5, 1.0], size=(20, 10))
        total, steps, outcome = run(scene, seed, actions, hold=int(rng.integers(2, 10)))
        if outcome == "crash":
            crashes += 1
            assert total <= still_return(scene, seed, steps) + 1e-9
    assert crashes >= 3
