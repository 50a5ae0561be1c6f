"""NullSpacePolicy's two variants are what they say, through the single and the vector envs.

The paper's controller (``saturate=False``) must score each start as ``evaluate_design`` does
from the same start angles (the reference: the compiled evaluator, written independently of
the env): the same outcome and S02 where ``evaluate_design`` ends in success, minor hit or
crash, and no completion (the episode runs out its time limit, the arm stopped) where it ends
"singular". The saturated controller goes on where the paper's stops.
"""

from __future__ import annotations

from collections import Counter

import gymnasium as gym
import numpy as np
import pytest

import armbox_gym
from agents.rl.vector import GymnasiumVecEnv
from armbox_gym.core.types import Outcome
from armbox_gym.envs.policies import CONTROLLER_LABELS, NullSpacePolicy


def _run(env: gym.Env, policy: NullSpacePolicy, obs: np.ndarray) -> tuple[dict, bool, int, list]:
    """Run an episode out: its last info, terminated, its length and the actions taken."""
    actions, t = [], 0
    while True:
        action, _ = policy.predict(obs)
        actions.append(action)
        obs, _, terminated, truncated, info = env.step(action)
        t += 1
        if terminated or truncated:
            return info, terminated, t, actions


@pytest.mark.parametrize(("scene", "starts"), [("example1", 50), ("figure7", 20)])
def test_paper_controller_scores_as_evaluate_design(scene: str, starts: int) -> None:
    sc = armbox_gym.load_scene(scene)
    env = gym.make("ArmBox-v0", scene=scene)
    policy = NullSpacePolicy(env, saturate=False)
    seen: Counter[str] = Counter()
    for seed in range(starts):
        obs, _ = env.reset(seed=seed, options={"nominal": True} if seed == 0 else None)
        start = env.unwrapped.task.angles.copy()
        ev = armbox_gym.evaluate_design(sc, sc.initial_design, angles=start)
        info, terminated, length, actions = _run(env, policy, obs)
        seen[ev.outcome.value] += 1
        if ev.outcome in (Outcome.SUCCESS, Outcome.MINOR_HIT, Outcome.CRASH):
            assert terminated, (seed, ev.outcome)
            assert info["outcome"] == ev.outcome.value, seed
            assert info["is_success"] == (ev.outcome is Outcome.SUCCESS)
            if ev.completed:
                assert info["s02"] == ev.steps, seed
        elif ev.outcome is Outcome.SINGULAR:
            # stopped: zeros from the singular step on, until the time limit
            assert not terminated, seed
            assert length == sc.max_steps
            assert not info["completed"]
            assert not np.any(actions[-1])
    if scene == "example1":  # the starts cover the cases compared
        assert seen["success"] > 0
        assert seen["singular"] > 0
        assert seen["crash"] > 0


def test_saturated_controller_goes_on_where_the_paper_stops() -> None:
    env = gym.make("ArmBox-v0", scene="example1")
    paper, saturated = NullSpacePolicy(env, saturate=False), NullSpacePolicy(env)
    assert saturated.saturate
    assert (paper.label, saturated.label) == (CONTROLLER_LABELS[False], CONTROLLER_LABELS[True])
    differ = 0
    for seed in range(10):
        env.reset(seed=seed)
        for _ in range(60):
            a, b = paper.action(), saturated.action()
            if np.abs(b).max() >= 1.0 and not np.any(a):  # singular: stop vs clip
                differ += 1
                assert np.abs(b).max() == 1.0
                break
            np.testing.assert_array_equal(a, b)
            *_, terminated, truncated, _ = env.step(b)
            if terminated or truncated:
                break
    assert differ > 0


@pytest.mark.parametrize("saturate", [False, True])
def test_drives_the_native_vector_env_as_sync(saturate: bool) -> None:
    # the batched controller (from the lanes) gives the actions the per-env one gives on
    # SyncVectorEnv, so both run the same episodes; also behind a Gymnasium vector wrapper
    # and the SB3 adapter (which only look through to the native env)
    n = 4
    kwargs = {"scene": "example1", "max_steps": 120}
    native = gym.make_vec("ArmBox-v0", n, **kwargs)
    wrapped = gym.wrappers.vector.RecordEpisodeStatistics(native)
    sync = gym.make_vec("ArmBox-v0", n, vectorization_mode="sync", **kwargs)
    policy = NullSpacePolicy(wrapped, saturate=saturate)
    ref = NullSpacePolicy(sync, saturate=saturate)
    assert NullSpacePolicy(GymnasiumVecEnv(native), saturate=saturate)._native is native
    obs, _ = wrapped.reset(seed=2)
    want_obs, _ = sync.reset(seed=2)
    ended = 0
    for t in range(150):
        got, want = policy.predict(obs)[0], ref.predict(want_obs)[0]
        assert got.shape == (n, 5)
        np.testing.assert_array_equal(got, want, err_msg=f"step {t}")
        obs, reward, terminated, truncated, _ = wrapped.step(got)
        want_obs, want_reward, *_ = sync.step(want)
        np.testing.assert_array_equal(obs, want_obs)
        np.testing.assert_array_equal(reward, want_reward)
        ended += int((terminated | truncated).sum())
    assert ended > 0  # autoresets were crossed


def test_refusals() -> None:
    with pytest.raises(TypeError, match="saturate"):
        NullSpacePolicy(gym.make("ArmBox-v0", scene="figure7"), saturate="yes")  # type: ignore[arg-type]
    native = gym.make_vec("ArmBox-v0", 2, scene="figure7")
    with pytest.raises(RuntimeError, match="reset"):
        NullSpacePolicy(native).predict(np.zeros((2, 35)))
    sync = gym.make_vec("ArmBox-v0", num_envs=3, vectorization_mode="sync", scene="figure7")
    obs, _ = sync.reset(seed=0)
    assert NullSpacePolicy(sync).predict(obs)[0].shape == (3, 5)


def test_evaluate_policy_through_the_sb3_adapter_equals_dummy_vec_env() -> None:
    # the symptom: evaluate_policy on the native env through the adapter scored 0.00
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.vec_env import DummyVecEnv

    kwargs = {"scene": "figure7", "angle_noise": 0.0}
    native = GymnasiumVecEnv(gym.make_vec("ArmBox-v0", 2, **kwargs))
    dummy = DummyVecEnv([lambda: gym.make("ArmBox-v0", **kwargs) for _ in range(2)])
    # neither is Monitor-wrapped (SB3 warns): both sum the step rewards
    with pytest.warns(UserWarning, match="Monitor"):
        got = evaluate_policy(NullSpacePolicy(native), native, 4, return_episode_rewards=True)
    with pytest.warns(UserWarning, match="Monitor"):
        want = evaluate_policy(NullSpacePolicy(dummy), dummy, 4, return_episode_rewards=True)
    np.testing.assert_array_equal(got[0], want[0])
    assert got[1] == want[1]
    assert min(got[0]) > 10.0  # completed: w_complete alone pays 10
