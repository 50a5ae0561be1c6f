"""``ArmBox-v0``'s ``observation="ee_clearance"``: the end effector's clearance and wall normal.

Checked against a plain nearest-segment search written here (not the world's query), against
the ``"v0"`` observation of the same steps, and between the engines and the native vector env.
Units: cm.
"""

from __future__ import annotations

import json

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from armbox_gym.envs.arm_box import CLEARANCE_CLIP, ArmBoxEnv
from armbox_gym.envs.policies import NullSpacePolicy
from armbox_gym.envs.vector import ArmBoxVectorEnv


def nearest_wall(scene, p: np.ndarray) -> tuple[float, np.ndarray, float]:
    """Distance from ``p`` to the nearest wall segment, the unit normal toward ``p``, its t."""
    best, normal, thickness = np.inf, np.zeros(2), 1.0
    for wall in scene.walls:
        a, b = np.asarray(wall.a, float), np.asarray(wall.b, float)
        ab = b - a
        s = np.clip(np.dot(p - a, ab) / np.dot(ab, ab), 0.0, 1.0)
        q = a + s * ab
        d = float(np.hypot(*(p - q)))
        if d < best:
            best, normal, thickness = d, (p - q) / d, wall.field.thickness
    return best, normal, thickness


def noisy_episode(env: ArmBoxEnv, seed: int, noise: float = 0.5, steps: int = 400):
    """Observations, end-effector positions and ``terminated`` of an episode of the
    controller's actions plus Gaussian noise, until it ends; and the last ``info``."""
    policy = NullSpacePolicy(env)
    rng = np.random.default_rng(seed)
    obs, info = env.reset(seed=seed)
    out = [(obs, env.task.end_effector.copy(), False)]
    for _ in range(steps):
        action = policy.predict(obs)[0] + rng.normal(0.0, noise, env.n_slots)
        obs, _, terminated, truncated, info = env.step(action)
        out.append((obs, env.task.end_effector.copy(), terminated))
        if terminated or truncated:
            break
    return out, info


def test_ee_block_is_the_distance_to_the_nearest_wall() -> None:
    env = ArmBoxEnv(scene="example1", observation="ee_clearance")
    sl = env.obs_slices
    scene = env.scene
    near = 0
    for seed in (0, 1, 3):
        episode, info = noisy_episode(env, seed)
        for obs, ee, _ in episode:
            d, normal, t = nearest_wall(scene, ee)
            if d > env.task.world.max_distance:  # out of the query range: "no wall near"
                assert obs[sl["ee_clearance"]][0] == CLEARANCE_CLIP
                assert np.all(obs[sl["ee_normal"]] == 0.0)
                continue
            near += 1
            np.testing.assert_allclose(
                obs[sl["ee_clearance"]][0], min(d / t, CLEARANCE_CLIP), rtol=1e-5
            )
            np.testing.assert_allclose(obs[sl["ee_normal"]], normal, atol=1e-5)
        assert info["outcome"] == "crash"  # pushed into a wall
    assert near > 10


def test_a_crash_of_the_end_effector_reads_below_d_abort() -> None:
    env = ArmBoxEnv(scene="example1", observation="ee_clearance")
    episode, info = noisy_episode(env, 1)  # this one ends with the end effector at the ceiling
    obs, ee, terminated = episode[-1]
    assert terminated
    assert info["outcome"] == "crash"
    d, _, t = nearest_wall(env.scene, ee)
    assert d < env.scene.d_abort
    assert obs[env.obs_slices["ee_clearance"]][0] < env.scene.d_abort / t
    np.testing.assert_allclose(obs[env.obs_slices["ee_normal"]], [0.0, -1.0], atol=1e-6)
    # before the last step the pose was clear
    assert episode[-2][0][env.obs_slices["ee_clearance"]][0] * t >= env.scene.d_abort - 1e-4


def test_ee_clearance_is_v0_plus_three_entries() -> None:
    plain = ArmBoxEnv(scene="example1")
    ext = ArmBoxEnv(scene="example1", observation="ee_clearance", pad_to=6)
    plain6 = ArmBoxEnv(scene="example1", pad_to=6)
    assert ext.observation_space.shape == (plain6.observation_space.shape[0] + 3,)
    assert plain.observation_space.shape == (35,)
    keep = np.ones(ext.observation_space.shape[0], dtype=bool)
    keep[ext.obs_slices["ee_clearance"]] = False
    keep[ext.obs_slices["ee_normal"]] = False
    a, _ = ext.reset(seed=4)
    b, _ = plain6.reset(seed=4)
    np.testing.assert_array_equal(a[keep], b)
    rng = np.random.default_rng(4)
    for _ in range(50):
        action = rng.uniform(-1, 1, 6)
        a, ra, ta, *_ = ext.step(action)
        b, rb, tb, *_ = plain6.step(action)
        np.testing.assert_array_equal(a[keep], b)
        assert (ra, ta) == (rb, tb)
        if ta:
            break


def test_engines_and_native_vector_env_agree() -> None:
    # the controller plus noise, so the end effectors come near the walls and crash
    kwargs = {"scene": "example1", "observation": "ee_clearance", "max_steps": 120}
    native = ArmBoxVectorEnv(3, **kwargs)
    ref = gym.vector.SyncVectorEnv(
        [lambda: gym.make("ArmBox-v0", engine="pymunk", **kwargs) for _ in range(3)]
    )
    policy = NullSpacePolicy(ref)
    rng = np.random.default_rng(9)
    o1, _ = native.reset(seed=9)
    o2, _ = ref.reset(seed=9)
    np.testing.assert_array_equal(o1, o2)
    ends, near = 0, 0
    ee = native.envs[0].obs_slices["ee_clearance"].start
    for _ in range(200):
        action = policy.predict(o2)[0] + rng.normal(0.0, 0.4, (3, native.n_slots))
        got, want = native.step(action), ref.step(action)
        for g, w in zip(got[:4], want[:4], strict=True):
            np.testing.assert_array_equal(g, w)
        o2 = want[0]
        ends += int(np.sum(got[2] | got[3]))
        near += int(np.sum(o2[:, ee] < 1.0))
    assert ends > 0  # autoresets covered
    assert near > 10  # and end effectors within 30 cm of a wall


def test_checker_spec_and_bad_value() -> None:
    env = gym.make("ArmBoxExample1-v0", observation="ee_clearance")
    check_env(env.unwrapped, skip_render_check=True)
    assert json.loads(env.spec.to_json())["kwargs"]["observation"] == "ee_clearance"
    assert gym.make_vec(
        "ArmBoxExample1-v0", 2, observation="ee_clearance"
    ).observation_space.shape == (2, 38)
    with pytest.raises(ValueError, match="observation must be one of"):
        ArmBoxEnv(scene="figure7", observation="ee")
