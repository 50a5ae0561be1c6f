"""``info`` a logger can trust: finite, strict JSON, equal across identical envs.

A measure that does not exist (S02 of a crash, COAR of a step without a minimum-norm part) is
absent from the single env's ``info`` and masked (``_key`` False, placeholder 0) in the native
vector env, so Gymnasium's ``check_environments_match`` and ``data_equivalence`` hold through
crashes and resets and ``json.dumps(..., allow_nan=False)`` works.
"""

from __future__ import annotations

import json
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.utils.env_checker import data_equivalence
from gymnasium.utils.env_match import check_environments_match

SCENE = "figure7"  # 40-step episodes: 2,000 steps run through many crashes and resets


def _finite(info: dict[str, Any]) -> None:
    for key, value in info.items():
        a = np.asarray(value)
        if a.dtype.kind in "fc":
            assert np.isfinite(a).all(), (key, value)


def _json(info: dict[str, Any]) -> str:
    """Strict JSON of an info dict, arrays as lists (as a logger writes them)."""
    return json.dumps(info, allow_nan=False, default=lambda o: o.tolist())


def test_two_identical_envs_match_over_2000_steps() -> None:
    a = gym.make("ArmBox-v0", scene=SCENE)
    b = gym.make("ArmBox-v0", scene=SCENE)
    check_environments_match(a, b, num_steps=2000, seed=0)


def test_single_env_info_is_finite_json_and_measures_exist_or_are_absent() -> None:
    env = gym.make("ArmBox-v0", scene=SCENE)
    obs, info = env.reset(seed=1)
    env.action_space.seed(1)
    outcomes: set[str] = set()
    for t in range(2000):
        action = env.action_space.sample() if t % 3 else np.zeros(env.action_space.shape)
        obs, _, terminated, truncated, info = env.step(action)
        _finite(info)
        json.loads(_json(info))
        mask = info["clearance_mask"]
        assert np.all(info["clearances"][~mask] == 0.0)
        assert np.all(info["clearances"][mask] >= 0.0)
        if terminated:
            outcomes.add(info["outcome"])
            assert "dof" in info
            has = {k in info for k in ("s02", "r02", "coar02", "w12")}
            assert has == {info["completed"]}, info
        if terminated or truncated:
            obs, info = env.reset()
            _finite(info)
    assert "crash" in outcomes  # the run went through crashes


def test_native_vector_info_is_finite_masked_and_deterministic() -> None:
    kwargs = {"num_envs": 6, "scene": SCENE}
    a = gym.make_vec("armbox/ArmBox-v0", **kwargs)
    b = gym.make_vec("armbox/ArmBox-v0", **kwargs)
    info_a = a.reset(seed=0)[1]
    info_b = b.reset(seed=0)[1]
    assert data_equivalence(info_a, info_b)
    a.action_space.seed(0)
    crashes = 0
    for _ in range(400):
        action = a.action_space.sample()
        out_a, out_b = a.step(action), b.step(action)
        assert data_equivalence(out_a, out_b)
        info = out_a[-1]
        _finite(info)
        json.loads(_json(info))
        if "outcome" in info:
            crashes += int(np.sum(info["outcome"] == "crash"))
        for key in ("s02", "r02", "coar02", "w12"):
            if key in info:  # only completed sub-envs report the trajectory's measures
                assert np.all(info["completed"][info[f"_{key}"]])
                assert np.all(info[key][~info[f"_{key}"]] == 0.0)
    assert crashes > 0
