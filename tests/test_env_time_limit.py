"""ArmBox-v0 has one TimeLimit, and its spec's ``max_episode_steps`` is what truncates.

The step limit defaults to the scene's ``max_steps``; ``gym.make(..., max_episode_steps=k)``
replaces it (longer or shorter), and ``gym.make(env.spec)`` rebuilds the same chain.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.wrappers import TimeLimit

import armbox_gym  # noqa: F401  (registers the envs)
from armbox_gym import load_scene


def time_limits(env: gym.Env) -> list[int]:
    """The ``max_episode_steps`` of every TimeLimit in the wrapper chain, outermost first."""
    out = []
    while isinstance(env, gym.Wrapper):
        if isinstance(env, TimeLimit):
            out.append(env._max_episode_steps)
        env = env.env
    return out


def truncation_step(env: gym.Env, horizon: int) -> int | None:
    """The step at which zero actions truncate (None: not within ``horizon``).

    Zero actions neither crash (the nominal start is clear of the walls) nor complete, and the
    task's stuck verdict is off in the env, so only a TimeLimit can end the episode.
    """
    env.reset(seed=0)
    zero = np.zeros(env.action_space.shape, dtype=np.float32)
    for t in range(1, horizon + 1):
        _, _, terminated, truncated, info = env.step(zero)
        assert not terminated, (t, info["outcome"])
        if truncated:
            return t
    return None


@pytest.mark.parametrize("limit", [100, 5])
def test_max_episode_steps_is_what_truncates(limit: int) -> None:
    env = gym.make("ArmBox-v0", scene="figure7", max_episode_steps=limit, angle_noise=0.0)
    assert load_scene("figure7").max_steps == 40  # so 100 is longer than the scene's
    assert env.spec is not None
    assert env.spec.max_episode_steps == limit
    assert time_limits(env) == [limit]
    assert truncation_step(env, 150) == limit


@pytest.mark.parametrize("scene", ["figure7", "example1"])
def test_default_is_the_scenes_step_limit(scene: str) -> None:
    limit = load_scene(scene).max_steps
    env = gym.make("ArmBox-v0", scene=scene, angle_noise=0.0)
    assert env.spec is not None
    assert env.spec.max_episode_steps == limit
    assert time_limits(env) == [limit]
    if scene == "figure7":  # the quick one: run it out
        assert truncation_step(env, limit + 10) == limit


@pytest.mark.parametrize("kwargs", [{}, {"max_episode_steps": 100}, {"max_episode_steps": 7}])
def test_make_of_the_spec_round_trips(kwargs: dict) -> None:
    env = gym.make("ArmBox-v0", scene="figure7", angle_noise=0.0, **kwargs)
    remade = gym.make(env.spec)
    assert remade.spec == env.spec
    assert time_limits(remade) == time_limits(env)
    assert len(time_limits(remade)) == 1
    again = gym.make(remade.spec)
    assert time_limits(again) == time_limits(env)
    limit = env.spec.max_episode_steps
    assert truncation_step(remade, 150) == limit


def test_vector_env_sub_envs_have_one_time_limit() -> None:
    venv = gym.make_vec("ArmBox-v0", 2, vectorization_mode="sync", scene="figure7")
    try:
        for e in venv.envs:
            assert time_limits(e) == [40]
    finally:
        venv.close()
