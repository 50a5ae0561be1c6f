"""ArmBox-v0's ``"progress"`` reward: potential-based shaping on the route, a constant crash.

The shaping is checked against a potential written here from its definition (NumPy norms of
the scene's targets, not the env's kernel): each step's ``reward_progress`` is
``Phi(s') - Phi(s)`` and an episode's sum is ``Phi(s_T) - Phi(s_0)``. The crash term is
``-w_crash`` whatever came before; the native vector env equals SyncVectorEnv for every
variant.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import armbox_gym  # noqa: F401  (registers the envs)
from armbox_gym import NullSpacePolicy
from armbox_gym.envs.vector import ArmBoxVectorEnv
from armbox_gym.sim.codes import REWARD_TERMS

TERMS = REWARD_TERMS  # reward_progress first, then the terms the variants share


def reference_potential(env: Any) -> float:
    """Phi from its definition: -(|ee - t_k| + route beyond t_k) * w_progress / V_e."""
    base = env.unwrapped
    task = base.task
    targets = np.asarray(task.targets, dtype=float)
    k = int(task.target_index)
    if k >= len(targets):
        return 0.0
    ee = np.asarray(task.points[-1], dtype=float)
    beyond = float(np.linalg.norm(np.diff(targets[k:], axis=0), axis=1).sum())
    togo = float(np.linalg.norm(targets[k] - ee)) + beyond
    return -base.progress_weight * togo / base.scene.ee_speed


def rollout(env: Any, choose: Any, seed: int) -> tuple[list[float], list[dict], list[float]]:
    """Potentials (start, then after each step), infos and rewards of one episode."""
    obs, _ = env.reset(seed=seed)
    phis, infos, rewards = [reference_potential(env)], [], []
    while True:
        obs, reward, terminated, truncated, info = env.step(choose(obs))
        phis.append(reference_potential(env))
        infos.append(info)
        rewards.append(reward)
        if terminated or truncated:
            return phis, infos, rewards


@pytest.mark.parametrize(("scene", "policy"), [("open_box", "baseline"), ("example1", "random")])
def test_shaping_is_the_potential_difference_and_telescopes(scene: str, policy: str) -> None:
    env = gym.make("ArmBox-v0", scene=scene, progress_weight=1.5)
    if policy == "baseline":
        choose = NullSpacePolicy(env).predict
    else:
        env.action_space.seed(3)
        choose = lambda _obs: (env.action_space.sample(), None)  # noqa: E731
    phis, infos, _ = rollout(env, lambda obs: choose(obs)[0], seed=3)
    shaping = np.array([info["reward_progress"] for info in infos])
    np.testing.assert_allclose(shaping, np.diff(phis), rtol=0, atol=1e-9)
    assert shaping.sum() == pytest.approx(phis[-1] - phis[0], abs=1e-9)
    assert all(info["reward_subgoal"] == 0.0 for info in infos)
    last = infos[-1]
    if policy == "baseline":  # the baseline completes: Phi(s_T) = 0, the whole route paid
        assert last["is_success"]
        assert phis[-1] == 0.0
        assert shaping.sum() == pytest.approx(-phis[0], abs=1e-9)
        assert last["reward_complete"] == 10.0
    else:
        assert last["outcome"] is not None  # random actions end the episode early
    # the route potential is nowhere above the end's and grows with the baseline
    assert max(phis) <= 0.0


def test_crash_penalty_does_not_depend_on_history() -> None:
    # Crash after different histories: at once (joint 2 held into the wall) and after the
    # baseline has made progress for k steps; the crash term is -w_crash every time, while
    # the "paper" reward's crash term takes back what was gained (it differs with k).
    crash_terms: dict[str, list[float]] = {"progress": [], "paper": []}
    gained: list[float] = []
    for reward in ("progress", "paper"):
        for k in (0, 10, 20):
            env = gym.make("ArmBox-v0", scene="example1", angle_noise=0.0, reward=reward)
            policy = NullSpacePolicy(env)
            obs, _ = env.reset(seed=0)
            total = 0.0
            for _ in range(k):
                obs, r, terminated, _, _ = env.step(policy.predict(obs)[0])
                total += r
                assert not terminated
            push = np.zeros(5, dtype=np.float32)
            push[1] = -1.0
            while True:
                obs, r, terminated, truncated, info = env.step(push)
                if terminated or truncated:
                    break
                total += r
            assert info["outcome"] == "crash"
            crash_terms[reward].append(info["reward_crash"])
            if reward == "progress":
                gained.append(total)
    assert crash_terms["progress"] == [-10.0, -10.0, -10.0]
    assert gained[2] > gained[0] + 5.0  # the progress made before the crash is kept
    assert len(set(crash_terms["paper"])) == 3  # the old one depends on the history


def test_sparse_is_progress_without_the_shaping() -> None:
    envs = {r: gym.make("ArmBox-v0", scene="example1", reward=r) for r in ("progress", "sparse")}
    for env in envs.values():
        env.reset(seed=5)
        env.action_space.seed(5)
    actions = [envs["sparse"].action_space.sample() for _ in range(400)]
    for a in actions:
        p = envs["progress"].step(a)
        s = envs["sparse"].step(a)
        np.testing.assert_array_equal(p[0], s[0])
        assert s[4]["reward_progress"] == 0.0
        for key in TERMS[1:]:
            assert p[4][key] == s[4][key], key
        assert p[1] - s[1] == pytest.approx(p[4]["reward_progress"], abs=1e-12)
        if p[2] or p[3]:
            break


def test_reward_argument_is_checked() -> None:
    with pytest.raises(ValueError, match="reward must be one of"):
        gym.make("ArmBox-v0", scene="open_box", reward="dense")


@pytest.mark.parametrize("reward", ["paper", "sparse", "progress"])
def test_native_vector_env_equals_sync_for_every_reward(reward: str) -> None:
    n = 3
    kwargs = {"scene": "open_box", "reward": reward, "angle_noise": 0.1}
    native = ArmBoxVectorEnv(n, **kwargs)
    ref = gym.vector.SyncVectorEnv([lambda: gym.make("ArmBox-v0", **kwargs) for _ in range(n)])
    got, want = native.reset(seed=2), ref.reset(seed=2)
    np.testing.assert_array_equal(got[0], want[0])
    native.action_space.seed(2)
    ended = 0
    for t in range(250):
        a = native.action_space.sample() * 0.5
        got, want = native.step(a), ref.step(a)
        for k in range(4):
            np.testing.assert_array_equal(got[k], want[k], err_msg=f"step {t} item {k}")
        for key in TERMS:
            if key in want[4]:
                np.testing.assert_array_equal(got[4][key], want[4][key], err_msg=key)
                np.testing.assert_array_equal(got[4][f"_{key}"], want[4][f"_{key}"])
        ended += int(want[2].sum() + want[3].sum())
    assert ended > 0
