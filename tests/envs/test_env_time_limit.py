"""ArmBox-v0 truncates itself at ``max_steps``; Gymnasium's ``max_episode_steps`` only shortens.

The env's own limit is the ``max_steps`` keyword (default: the scene's ``max_steps``), so the
registration has no ``max_episode_steps`` and no additional wrapper (the one ``make_vec``'s
``vector_entry_point`` mode would refuse). ``gym.make(..., max_episode_steps=k)`` adds
Gymnasium's ``TimeLimit(k)`` around it, which ends an episode at ``min(k, max_steps)``; a
longer episode needs ``max_steps``. ``gym.make(env.spec)`` rebuilds the same chain.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.wrappers import TimeLimit

import armbox_gym  # noqa: F401  (registers the envs)
from armbox_gym import load_scene

SCENE_LIMIT = 40
"""figure7's ``max_steps``, checked below."""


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
    task's stuck verdict is off in the env, so only a step limit can end the episode.
    """
    env.reset(seed=0)
    zero = np.zeros(env.action_space.shape, dtype=np.float32)
    for t in range(1, horizon + 1):
        _, _, terminated, truncated, info = env.step(zero)
        assert not terminated, (t, info["outcome"])
        if truncated:
            return t
    return None


def test_the_registration_has_no_time_limit() -> None:
    assert load_scene("figure7").max_steps == SCENE_LIMIT
    spec = gym.spec("ArmBox-v0")
    assert spec.max_episode_steps is None
    assert spec.additional_wrappers == ()


@pytest.mark.parametrize("scene", ["figure7", "example1"])
def test_default_is_the_scenes_step_limit_and_no_time_limit_wrapper(scene: str) -> None:
    limit = load_scene(scene).max_steps
    env = gym.make("ArmBox-v0", scene=scene, angle_noise=0.0)
    assert env.unwrapped.max_steps == limit
    assert time_limits(env) == []
    assert env.spec is not None
    assert env.spec.max_episode_steps is None
    if scene == "figure7":  # the quick one: run it out
        assert truncation_step(env, limit + 10) == limit


@pytest.mark.parametrize("limit", [100, 5])
def test_max_steps_lengthens_or_shortens(limit: int) -> None:
    env = gym.make("ArmBox-v0", scene="figure7", max_steps=limit, angle_noise=0.0)
    assert time_limits(env) == []
    assert env.spec.kwargs["max_steps"] == limit
    assert truncation_step(env, 150) == limit


@pytest.mark.parametrize(("k", "ends"), [(5, 5), (100, SCENE_LIMIT)])
def test_max_episode_steps_only_shortens(k: int, ends: int) -> None:
    env = gym.make("ArmBox-v0", scene="figure7", max_episode_steps=k, angle_noise=0.0)
    assert time_limits(env) == [k]
    assert env.spec.max_episode_steps == k
    assert truncation_step(env, 150) == ends


def test_both_limits_end_at_the_smaller() -> None:
    env = gym.make("ArmBox-v0", scene="figure7", max_steps=60, max_episode_steps=80)
    env.unwrapped.angle_noise = 0.0
    assert truncation_step(env, 150) == 60
    env = gym.make("ArmBox-v0", scene="figure7", max_steps=60, max_episode_steps=7)
    assert truncation_step(env, 150) == 7


def test_truncation_restarts_with_each_episode() -> None:
    env = gym.make("ArmBox-v0", scene="figure7", max_steps=3, angle_noise=0.0)
    zero = np.zeros(5, dtype=np.float32)
    for _ in range(2):
        env.reset()
        assert [env.step(zero)[3] for _ in range(3)] == [False, False, True]


@pytest.mark.parametrize(
    "kwargs", [{}, {"max_steps": 100}, {"max_episode_steps": 7}, {"max_episode_steps": 100}]
)
def test_make_of_the_spec_round_trips(kwargs: dict) -> None:
    env = gym.make("ArmBox-v0", scene="figure7", angle_noise=0.0, **kwargs)
    remade = gym.make(env.spec)
    assert remade.spec == env.spec
    assert time_limits(remade) == time_limits(env)
    again = gym.make(remade.spec)
    assert time_limits(again) == time_limits(env)
    assert truncation_step(remade, 150) == truncation_step(env, 150)


def test_bad_max_steps() -> None:
    for bad in (0, -3, 2.5, True, "40"):
        with pytest.raises(ValueError, match="max_steps"):
            gym.make("ArmBox-v0", scene="figure7", max_steps=bad)


def test_sync_vector_env_sub_envs_truncate_themselves() -> None:
    venv = gym.make_vec("ArmBox-v0", 2, vectorization_mode="sync", scene="figure7")
    try:
        for e in venv.envs:
            assert time_limits(e) == []
            assert e.unwrapped.max_steps == SCENE_LIMIT
    finally:
        venv.close()
