"""``VectorResidualWrapper``: the residual on the native vector env is the single env's."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

import armbox_gym  # noqa: F401  (registers the ids)
from agents.rl import ResidualWrapper, VectorResidualWrapper


def test_native_residual_matches_single_env_residual() -> None:
    """Lane by lane, the native wrapper applies what ResidualWrapper on a single env does.

    Reference: n single envs, each wrapped in the (independently written) single-env
    ResidualWrapper, stepped by hand with Gymnasium's next-step autoreset, over episodes that
    end (an open box crashes under large random residuals) and restart.
    """
    n, steps, scale = 3, 150, 0.8
    native = VectorResidualWrapper(gym.make_vec("ArmBoxOpenBox-v0", num_envs=n), scale=scale)
    singles = [ResidualWrapper(gym.make("ArmBoxOpenBox-v0"), scale=scale) for _ in range(n)]
    obs, _ = native.reset(seed=[7 + i for i in range(n)])
    ref = np.stack([e.reset(seed=7 + i)[0] for i, e in enumerate(singles)])
    np.testing.assert_array_equal(obs, ref)
    rng = np.random.default_rng(0)
    ended = np.zeros(n, dtype=bool)
    resets = 0
    for _ in range(steps):
        a = rng.uniform(-1.5, 1.5, size=native.action_space.shape)
        obs, rew, term, trunc, _ = native.step(a)
        for i, e in enumerate(singles):
            if ended[i]:
                ref[i], _ = e.reset()
                ended[i] = False
                resets += 1
                np.testing.assert_array_equal(obs[i], ref[i])
                continue
            ref[i], r, t, tr, _ = e.step(a[i])
            assert (r, t, tr) == (rew[i], term[i], trunc[i])
            ended[i] = t or tr
        np.testing.assert_allclose(obs, ref, rtol=0, atol=1e-6)
    assert resets > 0  # the autoreset was exercised


def test_zero_residual_is_the_saturated_controller() -> None:
    """A zero residual gives the saturated controller's actions (the wrapper's contract)."""
    from armbox_gym import NullSpacePolicy

    env = VectorResidualWrapper(gym.make_vec("ArmBoxExample1-v0", num_envs=2), scale=0.1)
    env.reset(seed=3)
    expected, _ = NullSpacePolicy(env.env, saturate=True).predict(None)
    np.testing.assert_array_equal(env.actions(np.zeros((2, 5))), expected)
