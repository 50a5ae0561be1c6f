"""The contract every registered armbox env keeps (Gymnasium's tests/envs/test_envs.py style).

Parametrized over every registered id starting with "ArmBox"; env-specific settings live in
:data:`ENV_CASES` (an id not listed there runs with its defaults).
"""

from __future__ import annotations

import pickle
import warnings
from functools import partial
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import armbox_gym  # noqa: F401  (registers the envs)

ENV_CASES: dict[str, dict[str, Any]] = {
    # figure7 is the fastest shipped scene; some angle noise exercises seeded randomness.
    "ArmBox-v0": {"kwargs": {"scene": "figure7", "angle_noise": 0.02}, "reward_terms": True},
}
"""Per-id settings: ``kwargs`` for ``gym.make``; ``reward_terms``: whether info must carry
``reward_*`` terms that sum to the reward (None or absent: checked if the env reports any)."""

ENV_IDS = sorted(env_id for env_id in gym.registry if env_id.startswith("ArmBox"))


def make(env_id: str, **overrides: Any) -> gym.Env:
    kwargs = {**ENV_CASES.get(env_id, {}).get("kwargs", {}), **overrides}
    return gym.make(env_id, **kwargs)


def render_modes(env_id: str) -> list[str]:
    return list(make(env_id).metadata.get("render_modes", []))


def extreme_action(space: gym.Space, pattern: str, t: int) -> Any:
    """An adversarial action: a corner of the action space, or alternating corners."""
    flip = t % 2 == 1
    if isinstance(space, gym.spaces.Box):
        lo, hi = space.low, space.high
        if pattern == "checkerboard":
            even = np.arange(lo.size).reshape(lo.shape) % 2 == 0
            return np.where(even != flip, hi, lo).astype(space.dtype)
        low = {"plus": False, "minus": True, "alternating": flip}[pattern]
        return (lo if low else hi).copy()
    if isinstance(space, gym.spaces.Discrete):
        last = int(space.start + space.n - 1)
        choice = {"plus": last, "minus": int(space.start)}.get(pattern)
        if choice is None:  # alternating / checkerboard: swap ends every step
            choice = int(space.start) if flip else last
        return np.int64(choice)
    return space.sample()


def assert_same(a: Any, b: Any, where: str = "") -> None:
    """Exact equality of nested obs / info values (arrays compared with NaN == NaN)."""
    if isinstance(a, dict):
        assert isinstance(b, dict), where
        assert a.keys() == b.keys(), where
        for k in a:
            assert_same(a[k], b[k], f"{where}.{k}")
    elif isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        np.testing.assert_array_equal(a, b, err_msg=where)
    elif isinstance(a, float) and isinstance(b, float) and np.isnan(a):
        assert np.isnan(b), where
    else:
        assert a == b, where


def rollout(env: gym.Env, seed: int, steps: int) -> list[tuple[Any, ...]]:
    obs, info = env.reset(seed=seed)
    env.action_space.seed(seed)
    out: list[tuple[Any, ...]] = [(obs, info)]
    for _ in range(steps):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        out.append((obs, reward, terminated, truncated, info))
        if terminated or truncated:
            obs, info = env.reset()
            out.append((obs, info))
    return out


def test_some_armbox_env_is_registered() -> None:
    assert "ArmBox-v0" in ENV_IDS


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("render_mode", [None, "rgb_array"])
def test_env_checkers_pass_without_warnings(env_id: str, render_mode: str | None) -> None:
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    if render_mode is not None and render_mode not in render_modes(env_id):
        pytest.skip(f"{env_id} does not render {render_mode!r}")
    env = make(env_id) if render_mode is None else make(env_id, render_mode=render_mode)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # nothing whitelisted: both checkers are silent
        check_env(env.unwrapped)
        sb3_check_env(env.unwrapped)
    env.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_same_seed_rollouts_are_identical(env_id: str) -> None:
    a = rollout(make(env_id), seed=7, steps=120)
    b = rollout(make(env_id), seed=7, steps=120)
    assert len(a) == len(b)
    for i, (x, y) in enumerate(zip(a, b, strict=True)):
        for j, (u, v) in enumerate(zip(x, y, strict=True)):
            assert_same(u, v, f"transition {i} item {j}")


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("pattern", ["random", "plus", "minus", "alternating", "checkerboard"])
def test_observations_stay_in_space_and_finite(env_id: str, pattern: str) -> None:
    env = make(env_id)
    space = env.observation_space
    obs, _ = env.reset(seed=3)
    env.action_space.seed(3)
    for t in range(300):
        if pattern == "random":
            action = env.action_space.sample()
        else:
            action = extreme_action(env.action_space, pattern, t)
        obs, reward, terminated, truncated, _ = env.step(action)
        assert np.all(np.isfinite(obs)), t
        assert space.contains(obs), (t, obs)
        assert np.isfinite(reward), t
        if terminated or truncated:
            obs, _ = env.reset()
            assert space.contains(obs)


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("steps_before", [None, 0, 9])
def test_pickle_round_trip_continues_identically(env_id: str, steps_before: int | None) -> None:
    env = make(env_id)
    env.action_space.seed(1)
    actions = [env.action_space.sample() for _ in range(60)]
    if steps_before is not None:  # None: pickle before the first reset
        env.reset(seed=5)
        for a in actions[:steps_before]:
            if any(env.step(a)[2:4]):
                env.reset()
    copy = pickle.loads(pickle.dumps(env))
    runs = []
    for e in (env, copy):
        if steps_before is None:
            out = [e.reset(seed=5)]
            todo = actions
        else:
            out = []
            todo = actions[steps_before:]
        for a in todo:
            step = e.step(a)
            out.append(step)
            if step[2] or step[3]:
                out.append(e.reset())  # next reset draws from the pickled np_random
        runs.append(out)
    for i, (x, y) in enumerate(zip(*runs, strict=True)):
        for j, (u, v) in enumerate(zip(x, y, strict=True)):
            assert_same(u, v, f"transition {i} item {j}")


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_reward_is_the_sum_of_its_info_terms(env_id: str) -> None:
    env = make(env_id)
    env.reset(seed=0)
    env.action_space.seed(0)
    required = ENV_CASES.get(env_id, {}).get("reward_terms")
    checked = 0
    for _ in range(100):
        _, reward, terminated, truncated, info = env.step(env.action_space.sample())
        terms = [v for k, v in info.items() if k.startswith("reward_")]
        if required:
            assert terms, "no reward_* terms in info"
        if terms:
            assert reward == sum(terms)
            checked += 1
        if terminated or truncated:
            env.reset()
    if not checked:
        pytest.skip(f"{env_id} reports no reward_* terms in info")


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_render_returns_an_rgb_frame(env_id: str) -> None:
    if "rgb_array" not in render_modes(env_id):
        pytest.skip(f"{env_id} has no rgb_array render mode")
    env = make(env_id, render_mode="rgb_array")
    env.reset(seed=0)
    frame = env.render()
    assert isinstance(frame, np.ndarray)
    assert frame.dtype == np.uint8
    assert frame.ndim == 3
    assert frame.shape[2] == 3
    assert frame.std() > 0  # not a blank image
    env.step(env.action_space.sample())
    assert env.render().shape == frame.shape
    env.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_gymnasium_vector_envs(env_id: str) -> None:
    kwargs = ENV_CASES.get(env_id, {}).get("kwargs", {})
    results = []
    for mode in ("sync", "async"):
        venv = gym.make_vec(env_id, num_envs=2, vectorization_mode=mode, **kwargs)
        obs, _ = venv.reset(seed=11)
        venv.action_space.seed(11)
        frames = [obs]
        for _ in range(30):
            obs, reward, terminated, truncated, _ = venv.step(venv.action_space.sample())
            assert venv.observation_space.contains(obs)
            frames.append(obs)
        venv.close()
        results.append(np.array(frames))
    np.testing.assert_array_equal(results[0], results[1])


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_sb3_vector_envs(env_id: str) -> None:
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv

    results = []
    for cls in (DummyVecEnv, SubprocVecEnv):
        # "module:id" makes a fresh worker process import armbox_gym (and so register the id).
        kwargs = ENV_CASES.get(env_id, {}).get("kwargs", {})
        venv = cls([partial(gym.make, f"armbox_gym:{env_id}", **kwargs) for _ in range(2)])
        venv.seed(4)
        obs = venv.reset()
        venv.action_space.seed(4)
        frames = [obs]
        for _ in range(30):
            obs, _, _, _ = venv.step(np.stack([venv.action_space.sample() for _ in range(2)]))
            frames.append(obs)
        venv.close()
        results.append(np.array(frames))
    np.testing.assert_array_equal(results[0], results[1])
