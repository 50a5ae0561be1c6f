"""NullSpacePolicy's two variants are what they say, and it refuses the native vector env.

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


def test_refuses_the_native_vector_env() -> None:
    venv = gym.make_vec("armbox/ArmBox-v0", num_envs=3, scene="figure7")
    with pytest.raises(TypeError, match="native ArmBox-v0 vector env"):
        NullSpacePolicy(venv)
    with pytest.raises(TypeError, match="native ArmBox-v0 vector env"):
        NullSpacePolicy(GymnasiumVecEnv(venv))
    with pytest.raises(TypeError, match="saturate"):
        NullSpacePolicy(gym.make("ArmBox-v0", scene="figure7"), saturate="yes")  # type: ignore[arg-type]
    sync = gym.make_vec("ArmBox-v0", num_envs=3, vectorization_mode="sync", scene="figure7")
    obs, _ = sync.reset(seed=0)
    assert NullSpacePolicy(sync).predict(obs)[0].shape == (3, 5)
