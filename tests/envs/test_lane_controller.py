"""The batched null-space controller (:func:`baseline_lanes`) is the per-env one, lane by lane.

The reference is :class:`NullSpacePolicy` on ``SyncVectorEnv`` of ``ArmBox-v0``: the pymunk
task's ``baseline_velocity`` (eq. 20 with eqs. 23-24 from Chipmunk's nearest-wall queries) as
the env's action. The batched one reads the native vector env's lanes and takes the compiled
evaluator's path; the two agree to the last bit (the evaluator equals the task, see
``experiments.compare_backends``), so the same seeds give the same actions, the same episodes
and the same success rate, not merely one within noise.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
import pytest

import armbox_gym  # noqa: F401  (registers the envs)
from armbox_gym import NullSpacePolicy
from armbox_gym.envs.vector import ArmBoxVectorEnv

FOUR = {"lengths": [50.0, 0.0, 50.0, 50.0, 50.0], "angles": [1.0, 0.0, -0.3, -0.3, -0.3]}


def both(n: int, **kwargs: Any) -> tuple[ArmBoxVectorEnv, gym.vector.VectorEnv]:
    native = gym.make_vec("ArmBox-v0", n, **kwargs)
    sync = gym.make_vec("ArmBox-v0", n, vectorization_mode="sync", **kwargs)
    return native, sync  # type: ignore[return-value]


@pytest.mark.parametrize(
    ("scene", "kwargs"),
    [("figure7", {}), ("example1", {"pad_to": 7}), ("figure7", {"max_joint_speed": 0.03125})],
)
def test_actions_equal_the_per_env_controllers_in_random_states(scene: str, kwargs: dict) -> None:
    # random actions take the lanes to states the controller never would (near walls, past
    # targets, ended); both variants must match the per-env policy in every one of them
    n = 4
    native, sync = both(n, scene=scene, **kwargs)
    policies = [
        (NullSpacePolicy(native, saturate=s), NullSpacePolicy(sync, saturate=s))
        for s in (False, True)
    ]
    options = FOUR if "pad_to" in kwargs else None
    native.reset(seed=3, options=options)
    sync.reset(seed=3, options=options)
    rng = np.random.default_rng(0)
    clipped = stopped = 0
    for t in range(60):
        for saturate, (batched, per_env) in zip((False, True), policies, strict=True):
            got, want = batched.predict(None)[0], per_env.predict(np.zeros((n, 1)))[0]
            assert got.dtype == np.float64
            np.testing.assert_array_equal(got, want, err_msg=f"step {t}, saturate={saturate}")
            if saturate:
                clipped += int((np.abs(got).max(axis=1) == 1.0).sum())
            else:
                stopped += int((~got.any(axis=1)).sum())
        actions = rng.uniform(-0.3, 0.3, size=(n, native.n_slots))
        native.step(actions)
        sync.step(actions)
    assert clipped > 0
    assert stopped > 0


def _success_rates(env: gym.vector.VectorEnv, saturate: bool, episodes: int) -> list[bool]:
    """``is_success`` of the first ``episodes`` episodes to end (a truncation: False)."""
    policy = NullSpacePolicy(env, saturate=saturate)
    obs, _ = env.reset(seed=0)
    out: list[bool] = []
    while len(out) < episodes:
        obs, _, terminated, truncated, info = env.step(policy.predict(obs)[0])
        for i in np.flatnonzero(terminated | truncated).tolist():
            out.append(bool(terminated[i] and info["is_success"][i]))
    return out[:episodes]


@pytest.mark.slow
@pytest.mark.parametrize("saturate", [False, True])
def test_success_over_200_episodes_native_equals_sync(saturate: bool) -> None:
    native, sync = both(20, scene="example1")
    got = _success_rates(native, saturate, 200)
    want = _success_rates(sync, saturate, 200)
    assert got == want  # episode by episode: the same starts, the same actions
    rate = np.mean(got)
    assert 0.2 < rate < 0.9, rate  # the controller neither always fails nor always succeeds
