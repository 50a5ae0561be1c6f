"""ArmBox-v0 in Gymnasium vector envs across designs of different DOF (``pad_to``).

Per-point info arrays (``clearances``) have one entry per joint slot, with ``clearance_mask``,
so the vector env can stack them whatever design each sub-env runs, after autoresets too.
"""

from __future__ import annotations

from functools import partial

import gymnasium as gym
import numpy as np
import pytest

import armbox_gym  # noqa: F401  (registers the envs)

FOUR = {"lengths": [50.0, 50.0, 50.0, 50.0], "angles": [1.0, -0.3, -0.3, -0.3]}  # 4 DOF


def sub_env(lengths: tuple[float, ...], limit: int) -> gym.Env:
    return gym.make(
        "armbox_gym:ArmBox-v0", scene="figure7", lengths=lengths, pad_to=10, max_episode_steps=limit
    )


def test_make_vec_pad_to_with_a_smaller_design() -> None:
    venv = gym.make_vec("ArmBox-v0", 2, vectorization_mode="sync", scene="figure7", pad_to=10)
    try:
        _, info = venv.reset(seed=0, options=FOUR)
        assert info["clearances"].shape == (2, 10)
        np.testing.assert_array_equal(info["clearance_mask"][0], [0, 0, 1, 1] + [0] * 6)
    finally:
        venv.close()


@pytest.mark.parametrize("mode", ["sync", "async"])
def test_designs_of_different_dof_and_autoresets_stack(mode: str) -> None:
    # env 0 runs 5 DOF; env 1 runs 4 DOF (a zero link). Both first run a 4-link design from
    # the reset option, then autoreset (at different steps) back to their own design.
    fns = [
        partial(sub_env, (40.0, 40.0, 40.0, 40.0, 40.0), 4),
        partial(sub_env, (50.0, 0.0, 50.0, 50.0, 50.0), 7),
    ]
    cls = gym.vector.SyncVectorEnv if mode == "sync" else gym.vector.AsyncVectorEnv
    venv = cls(fns)
    try:
        _, info = venv.reset(seed=3, options=FOUR)
        masks = {tuple(info["clearance_mask"][i]) for i in range(2)}
        assert len(masks) == 1  # both run the 4-link option
        seen = set()
        zero = np.zeros((2, 10), dtype=np.float32)
        for _ in range(16):
            _, _, _, _, info = venv.step(zero)
            assert info["clearances"].shape == (2, 10)
            assert info["clearance_mask"].shape == (2, 10)
            seen |= {int(m.sum()) for m in info["clearance_mask"]}
            live = info["clearance_mask"]
            assert np.all(info["clearances"][~live] == 0.0)  # placeholder where no point
            assert np.all(info["clearances"][live] >= 0.0)
        assert seen == {2, 3}  # 4-DOF episodes (2 points) and env 0's 5-DOF one (3 points)
    finally:
        venv.close()
