"""SB3 on the native ArmBox-v0 vector env (agents.rl.vector): what DummyVecEnv would show it."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from stable_baselines3.common.vec_env import DummyVecEnv  # noqa: E402

from agents.rl import ConfigError, resolve_config, train  # noqa: E402
from agents.rl.vector import GymnasiumVecEnv  # noqa: E402

KWARGS = {"scene": "figure7", "angle_noise": 0.05}
N = 3


def _dummy() -> DummyVecEnv:
    return DummyVecEnv([lambda: gym.make("ArmBox-v0", **KWARGS) for _ in range(N)])


def _native() -> GymnasiumVecEnv:
    venv = gym.make_vec("ArmBox-v0", N, vectorization_mode="vector_entry_point", **KWARGS)
    return GymnasiumVecEnv(venv)


def test_adapter_steps_as_dummy_vec_env_over_single_envs():
    """Observations, rewards, dones, truncation flags, terminal observations and successes
    equal DummyVecEnv's over gymnasium.make envs, autoresets included."""
    a, b = _dummy(), _native()
    a.seed(7)
    b.seed(7)
    np.testing.assert_array_equal(a.reset(), b.reset())
    rng = np.random.default_rng(0)
    ends = 0
    for _ in range(150):
        actions = rng.uniform(-1, 1, size=(N, a.action_space.shape[0])).astype(np.float32)
        oa, ra, da, ia = a.step(actions)
        ob, rb, db, ib = b.step(actions)
        np.testing.assert_array_equal(oa, ob)
        assert ra.dtype == rb.dtype == np.float32
        np.testing.assert_array_equal(ra, rb)
        np.testing.assert_array_equal(da, db)
        for x, y in zip(ia, ib, strict=True):
            assert x.keys() == y.keys()
            for key in x:  # truncation flag, terminal observation, measures, reward terms
                np.testing.assert_equal(x[key], y[key], err_msg=key)
        ends += int(da.sum())
    assert ends >= N  # autoresets really happened (figure7's episodes are short)
    a.close()
    b.close()


def test_ppo_trains_the_same_parameters_on_native_and_sync():
    """Same config and seed: the compiled vector env and DummyVecEnv give PPO the same data,
    so the trained networks are equal tensor for tensor."""
    tiny = {"n_envs": N, "n_steps": 32, "batch_size": 48, "n_epochs": 2, "env_kwargs": KWARGS}

    def trained(vectorization: str):
        config = resolve_config(
            "ArmBox-v0",
            "ppo",
            timesteps=3 * 32 * N,
            seed=3,
            overrides={**tiny, "vectorization": vectorization},
        )
        assert config.vectorization == vectorization
        return train(config).model.policy.state_dict()

    sync, native = trained("sync"), trained("native")
    assert sync.keys() == native.keys()
    for key in sync:
        assert np.array_equal(sync[key].numpy(), native[key].numpy()), key


def test_native_vectorization_is_checked():
    with pytest.raises(ConfigError, match="vectorization must be one of"):
        resolve_config("ArmBox-v0", "ppo", timesteps=8, overrides={"vectorization": "async"})
    with pytest.raises(ConfigError, match="without residual_scale"):
        resolve_config(
            "ArmBox-v0",
            "ppo",
            timesteps=8,
            overrides={"vectorization": "native", "residual_scale": 0.1},
        )
    with pytest.raises(ConfigError, match="ArmBox-v0's compiled vector env"):
        resolve_config("ArmBoxDesign-v0", "ppo", timesteps=8, overrides={"vectorization": "native"})


def test_adapter_attributes_and_images_go_through_the_vector_env():
    """get_attr/set_attr/env_method reach the sub-envs through the Gymnasium API (so the
    native env checks and applies them), and get_images returns its frames."""
    a, b = _dummy(), _native()
    assert b.get_attr("angle_noise") == a.get_attr("angle_noise")
    assert b.get_attr("max_steps", indices=[1]) == [40]
    b.set_attr("crash_weight", 2.5)  # all sub-envs: the compiled step's shared weight
    for e in a.envs:  # (DummyVecEnv's set_attr sets it on the outer wrapper, not the env)
        e.unwrapped.crash_weight = 2.5
    assert b.get_attr("crash_weight") == [2.5] * N
    a.seed(1)
    b.seed(1)
    a.reset()
    b.reset()
    rng = np.random.default_rng(1)
    crashes = 0
    for _ in range(40):
        actions = rng.uniform(-1, 1, size=(N, 5)).astype(np.float32)
        _, ra, da, ia = a.step(actions)
        _, rb, _, _ = b.step(actions)
        np.testing.assert_array_equal(ra, rb)
        crashes += sum(i.get("outcome") == "crash" for i in ia)
    assert crashes > 0  # the changed weight was paid
    with pytest.raises(ValueError, match="shared"):
        b.set_attr("crash_weight", 1.0, indices=[0])  # one lane alone cannot differ
    b.set_attr("angle_noise", 0.0, indices=[2])
    assert b.get_attr("angle_noise") == [0.05, 0.05, 0.0]
    a_out = a.env_method("action_for", np.ones(5))
    np.testing.assert_array_equal(np.stack(b.env_method("action_for", np.ones(5))), a_out)
    assert b.get_images() == [None] * N
    rendering = GymnasiumVecEnv(gym.make_vec("ArmBox-v0", 2, render_mode="rgb_array", **KWARGS))
    assert rendering.render_mode == "rgb_array"
    rendering.reset()
    frames = rendering.get_images()
    assert len(frames) == 2
    assert frames[0].dtype == np.uint8
