"""ArmBoxDesign-v0: a success never scores below a failure (a minor hit sits between), and the
env renders, so SB3's make_vec_env raises no warnings."""

from __future__ import annotations

import math
import warnings

import gymnasium as gym
import numpy as np
import pytest

import armbox_gym  # noqa: F401  (registers the envs)
from armbox_gym.envs.design import ArmBoxDesignEnv


def test_success_rewards_sit_above_minor_hits_and_failures_on_figure7() -> None:
    # figure7 with min_length=10: many successful designs score P0 - P below -1 (the worst
    # -7.2), which used to earn less than a failure (-1).
    env = ArmBoxDesignEnv("figure7", min_length=10.0)
    rng = np.random.default_rng(0)
    env.reset(seed=0)
    success: list[tuple[float, float]] = []  # (reward, P)
    other: dict[str, set[float]] = {"minor_hit": set(), "failure": set()}
    for _ in range(300):
        masks = env.action_masks()
        if not masks.any():
            env.reset()
            continue
        action = int(rng.choice(np.flatnonzero(masks)))
        _, reward, terminated, truncated, info = env.step(action)
        if info["outcome"] == "success":
            success.append((reward, info["score"]))
        elif info["outcome"] == "minor_hit":
            other["minor_hit"].add(reward)
        else:
            other["failure"].add(reward)
        if terminated or truncated:
            env.reset()
    assert any(env.reference_score - p < -1.0 for _, p in success)  # the case at stake
    rewards = [r for r, _ in success]
    assert min(rewards) > env.minor_hit_reward > env.failure_reward
    assert other["minor_hit"] <= {env.minor_hit_reward}
    assert other["failure"] <= {env.failure_reward}
    by_score = sorted(success, key=lambda rp: rp[1])  # monotone: lower P, higher reward
    ordered = [r for r, _ in by_score]
    assert all(a >= b for a, b in zip(ordered, ordered[1:], strict=False))


def test_success_reward_is_p0_minus_p_when_better_and_smooth_at_zero() -> None:
    env = ArmBoxDesignEnv("figure7")
    p0 = env.reference_score
    assert env.success_reward(p0 - 0.3) == pytest.approx(0.3)
    assert env.success_reward(p0) == 0.0
    eps = 1e-7
    assert env.success_reward(p0 + eps) == pytest.approx(-eps, rel=1e-5)
    assert env.success_reward(p0 + 10.0) > env.minor_hit_reward
    assert env.success_reward(p0 + 1e6) >= env.minor_hit_reward  # exp underflows to 0 there
    assert math.isfinite(env.success_reward(p0 + 1e6))


def test_reward_order_is_required() -> None:
    with pytest.raises(ValueError, match="failure_reward <= minor_hit_reward < 0"):
        ArmBoxDesignEnv("figure7", failure_reward=-0.2, minor_hit_reward=-0.5)
    with pytest.raises(ValueError, match="failure_reward <= minor_hit_reward < 0"):
        ArmBoxDesignEnv("figure7", minor_hit_reward=0.5)


def test_rgb_array_render_draws_the_design() -> None:
    env = gym.make("ArmBoxDesign-v0", scene="figure7", render_mode="rgb_array")
    assert "render_fps" in env.metadata
    env.reset(seed=0)
    frame = env.render()
    assert isinstance(frame, np.ndarray)
    assert frame.dtype == np.uint8
    assert frame.shape[2] == 3
    env.step(int(np.flatnonzero(env.unwrapped.action_masks())[0]))
    assert not np.array_equal(env.render(), frame)  # another design, another picture
    env.close()


def test_sb3_make_vec_env_gives_no_warnings() -> None:
    pytest.importorskip("stable_baselines3")
    from stable_baselines3.common.env_util import make_vec_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        venv = make_vec_env("ArmBoxDesign-v0", n_envs=2, env_kwargs={"scene": "figure7"})
        venv.reset()
        venv.close()
