"""ArmBox-v0 on the compiled step equals ArmBox-v0 on the pymunk task, value for value.

``engine="compiled"`` (the default: one lane of the native vector env's kernel) and
``engine="pymunk"`` (the reference: the task's own step on the pymunk world, the reward and
observation written in Python) are driven by the same actions from the same seeds: random
actions (crashes), the null-space controller's (completions, minor hits), noisy and zero
ones, resets with other designs. Observations, rewards, ``terminated``, ``info`` and the
errors must be equal, and the compiled env's task, brought in step when read, must be the
reference's (pose, counters, outcome, message, measures).
"""

from __future__ import annotations

import pickle
from typing import Any

import numpy as np
import pytest

from armbox_gym import NullSpacePolicy, load_scene
from armbox_gym.envs.arm_box import ArmBoxEnv

SCENES = ("figure7", "example1", "hyperredundant", "unibody")


def assert_equal(got: Any, want: Any, where: str) -> None:
    if isinstance(want, dict):
        assert isinstance(got, dict), where
        assert list(got) == list(want), (where, list(got), list(want))
        for key in want:
            assert_equal(got[key], want[key], f"{where}[{key!r}]")
        return
    if isinstance(want, tuple):
        assert isinstance(got, tuple), where
        assert len(got) == len(want), where
        for k, (g, w) in enumerate(zip(got, want, strict=True)):
            assert_equal(g, w, f"{where}[{k}]")
        return
    assert type(got) is type(want), (where, type(got), type(want))
    if isinstance(want, np.ndarray):
        assert got.dtype == want.dtype, where
        assert got.shape == want.shape, where
        np.testing.assert_array_equal(got, want, err_msg=where)
    else:
        assert got == want or (got != got and want != want), (where, got, want)


def assert_same_task(env: ArmBoxEnv, ref: ArmBoxEnv, where: str) -> None:
    got, want = env.task, ref.task
    np.testing.assert_array_equal(got.angles, want.angles, err_msg=where)
    np.testing.assert_array_equal(got.points, want.points, err_msg=where)
    np.testing.assert_array_equal(got.clearance.distance, want.clearance.distance, err_msg=where)
    for name in ("steps", "target_index", "phase", "t0", "t1", "t2", "outcome", "message"):
        assert getattr(got, name) == getattr(want, name), (where, name)
    for name in ("minor_hits", "contact_steps", "max_penetration"):
        assert getattr(got, name) == getattr(want, name), (where, name)
    assert got.result() == want.result(), where
    if not want.done:
        np.testing.assert_array_equal(
            got.baseline_velocity(), want.baseline_velocity(), err_msg=where
        )


def drive(scene: str, steps: int, seed: int, **kwargs: Any) -> dict[str, int]:
    """Step both engines with one stream of actions; count how episodes ended."""
    env = ArmBoxEnv(scene=scene, engine="compiled", **kwargs)
    ref = ArmBoxEnv(scene=scene, engine="pymunk", **kwargs)
    policy = NullSpacePolicy(ref)
    rng = np.random.default_rng(seed)
    counts = {"crash": 0, "completed": 0, "minor": 0, "resets": 0}
    limit = load_scene(scene).max_steps
    t_episode = 0
    for t in range(steps):
        if t == 0 or t_episode >= limit:
            assert_equal(env.reset(seed=seed + t), ref.reset(seed=seed + t), f"reset {t}")
            counts["resets"] += 1
            t_episode = 0
            mode = int(rng.integers(4))  # random / controller / controller + noise / still
        if mode == 0:
            action = rng.uniform(-1.0, 1.0, env.n_slots).astype(np.float32)
        elif mode == 3:
            action = np.zeros(env.n_slots)
        else:
            action = policy.action()
            if mode == 2:
                action = action + rng.normal(0.0, 0.3, action.shape)
        got, want = env.step(action), ref.step(action)
        assert_equal(got, want, f"step {t} (mode {mode})")
        t_episode += 1
        terminated, info = want[2], want[4]
        counts["minor"] += int(info["reward_minor_hit"] != 0.0)
        if t % 97 == 0 or terminated:
            assert_same_task(env, ref, f"step {t}")
        if terminated:
            counts["crash"] += int(info["reward_crash"] != 0.0)
            counts["completed"] += int(info["completed"])
            t_episode = limit  # reset next
    return counts


@pytest.mark.parametrize(("scene", "seed"), [(s, k) for k, s in enumerate(SCENES)])
def test_compiled_env_equals_the_pymunk_env(scene: str, seed: int) -> None:
    counts = drive(scene, 1000, seed)
    assert counts["crash"] > 0, counts  # crashes and resets covered
    assert counts["resets"] > 2, counts
    if scene == "figure7":
        assert counts["completed"] > 0, counts


def test_designs_padding_and_a_faster_arm_than_the_scenes() -> None:
    """Other DOF through pad_to and reset options, and max_joint_speed above the scene's.

    A joint speed above the scene's ``max_joint_speed`` is no singular step in the env (its
    own speed bounds the action); the compiled lane must use the env's limit too.
    """
    scene = load_scene("figure7")
    kwargs = {"pad_to": 7, "max_joint_speed": 3.0 * scene.max_joint_speed}
    env = ArmBoxEnv(scene="figure7", engine="compiled", **kwargs)
    ref = ArmBoxEnv(scene="figure7", engine="pymunk", **kwargs)
    rng = np.random.default_rng(5)
    options = [None, {"lengths": [50.0, 40.0, 0.0, 40.0, 40.0, 40.0, 30.0],
                      "angles": [0.8, -0.2, 0.0, -0.3, -0.3, -0.2, -0.2]}]  # fmt: skip
    for episode in range(6):
        opts = options[episode % 2]
        assert_equal(env.reset(seed=episode, options=opts), ref.reset(seed=episode, options=opts),
                     f"reset {episode}")  # fmt: skip
        for t in range(60):
            action = np.ones(7) if t < 2 else rng.uniform(-1.0, 1.0, 7)
            got, want = env.step(action), ref.step(action)
            assert_equal(got, want, f"episode {episode} step {t}")
            assert want[4]["outcome"] != "singular"
            if want[2]:
                break
        assert_same_task(env, ref, f"episode {episode}")


def test_an_episode_longer_than_the_logs() -> None:
    """Without a TimeLimit an episode may outlast the scene's step limit: the logs grow."""
    env = ArmBoxEnv(scene="figure7", angle_noise=0.0)
    ref = ArmBoxEnv(scene="figure7", angle_noise=0.0, engine="pymunk")
    env.reset(seed=0)
    ref.reset(seed=0)
    steps = 2 * load_scene("figure7").max_steps + 5
    for t in range(steps):
        action = np.full(5, 0.02 * (-1) ** t)  # back and forth
        assert_equal(env.step(action), ref.step(action), f"step {t}")
    assert env.task.steps == steps
    assert_same_task(env, ref, "end")


def test_errors_are_the_references() -> None:
    env = ArmBoxEnv(scene="figure7")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(4))
    with pytest.raises(ValueError, match="finite"):
        env.step([0.0, np.nan, 0.0, 0.0, 0.0])
    assert env.task.steps == 0  # nothing was stepped
    while not env.step(np.ones(5))[2]:  # into a wall
        pass
    with pytest.raises(RuntimeError, match="has ended"):
        env.step(np.zeros(5))
    with pytest.raises(ValueError, match="finite"):
        env.step(np.full(5, np.inf))
    with pytest.raises(ValueError, match="unknown engine"):
        ArmBoxEnv(scene="figure7", engine="numba")  # type: ignore[arg-type]


def test_pickled_mid_episode_continues_alike() -> None:
    env = ArmBoxEnv(scene="figure7")
    env.reset(seed=3)
    for _ in range(5):
        env.step(np.full(5, 0.02))
    twin = pickle.loads(pickle.dumps(env))
    for _ in range(5):
        assert_equal(twin.step(np.full(5, -0.01)), env.step(np.full(5, -0.01)), "after pickling")
    np.testing.assert_array_equal(twin.task.angles, env.task.angles)


def test_progress_weight_set_mid_episode_rescales_the_potential_on_either_engine() -> None:
    # potential_scale follows progress_weight: after the step that mixes the two scales, the
    # shaping term is exactly twice that of an env left at w_progress = 1 (the scale doubles,
    # exactly, and Phi with it), on both engines alike; an env at 1 is the baseline.
    envs = {e: ArmBoxEnv(scene="figure7", engine=e) for e in ("compiled", "pymunk")}
    base = ArmBoxEnv(scene="figure7")
    for env in (*envs.values(), base):
        env.reset(seed=3)
    rng = np.random.default_rng(0)
    doubled = 0
    for t in range(25):
        if t == 4:
            for env in envs.values():
                env.progress_weight = 2.0
            assert envs["compiled"].potential_scale == 2.0 * base.potential_scale
        action = rng.uniform(-0.3, 0.3, size=5)
        got, want, ref = (e.step(action) for e in (envs["compiled"], envs["pymunk"], base))
        assert_equal(got, want, f"step {t}")
        progress, ref_progress = got[4]["reward_progress"], ref[4]["reward_progress"]
        if t > 4:
            assert progress == 2.0 * ref_progress, t
            doubled += progress != 0.0
        elif t < 4:
            assert progress == ref_progress, t
        if got[2]:
            break
    assert doubled > 0
