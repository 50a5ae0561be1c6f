"""The native vector ArmBox-v0 (:class:`ArmBoxVectorEnv`) equals SyncVectorEnv of ArmBox-v0.

Same seeds and actions give the same observations, rewards, terminated, truncated and info
(keys, masks, dtypes and values, exactly), across autoresets, with random actions and with the
null-space controller's actions (computed on the reference's sub-envs, so both get the same).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import armbox_gym  # noqa: F401  (registers the envs)
from armbox_gym import NullSpacePolicy
from armbox_gym.envs.vector import ArmBoxVectorEnv

FOUR = {"lengths": [50.0, 50.0, 50.0, 50.0], "angles": [1.0, -0.3, -0.3, -0.3]}  # 4 DOF


def reference(n: int, **kwargs: Any) -> Any:
    """SyncVectorEnv of ArmBox-v0 on the pymunk engine (the reference, stepped in Python)."""
    kwargs.setdefault("engine", "pymunk")
    return gym.vector.SyncVectorEnv([lambda: gym.make("ArmBox-v0", **kwargs) for _ in range(n)])


def assert_same(got: Any, want: Any, where: str) -> None:
    if isinstance(want, dict):
        assert isinstance(got, dict), where
        assert set(got) == set(want), (where, sorted(set(got) ^ set(want)))
        for key in want:
            assert_same(got[key], want[key], f"{where}[{key!r}]")
        return
    if isinstance(want, tuple):
        assert isinstance(got, tuple), where
        assert len(got) == len(want), where
        for k, (g, w) in enumerate(zip(got, want, strict=True)):
            assert_same(g, w, f"{where}[{k}]")
        return
    got, want = np.asarray(got), np.asarray(want)
    assert got.dtype == want.dtype, (where, got.dtype, want.dtype)
    assert got.shape == want.shape, (where, got.shape, want.shape)
    if want.dtype == object:
        assert got.tolist() == want.tolist(), (where, got, want)
    else:
        np.testing.assert_array_equal(got, want, err_msg=where)


def run_both(
    native: ArmBoxVectorEnv,
    ref: Any,
    steps: int,
    choose: Callable[[int], np.ndarray],
    seed: int = 0,
    options: dict[str, Any] | None = None,
) -> dict[str, int]:
    """Step both with the same actions; count terminations, truncations and completions."""
    got = native.reset(seed=seed, options=options)
    want = ref.reset(seed=seed, options=options)
    assert_same(got, want, "reset")
    counts = {"terminated": 0, "truncated": 0, "completed": 0, "autoresets": 0}
    pending = np.zeros(native.num_envs, dtype=bool)
    for t in range(steps):
        actions = choose(t)
        got = native.step(actions)
        want = ref.step(actions)
        assert_same(got, want, f"step {t}")
        _, _, terminated, truncated, info = want
        counts["autoresets"] += int(pending.sum())
        counts["terminated"] += int(terminated.sum())
        counts["truncated"] += int(truncated.sum())
        counts["completed"] += int((info["completed"] & terminated).sum())
        pending = terminated | truncated
    return counts


@pytest.mark.parametrize(
    ("scene", "kwargs", "steps"),
    [
        ("figure7", {}, 300),
        ("example1", {"angle_noise": 0.1}, 300),
        ("example1", {"angle_noise": 0.1, "observation": "ee_clearance", "pad_to": 6}, 200),
        ("figure7", {"pad_to": 7, "depth_weight": 0.3, "max_joint_speed": 0.0625}, 200),
        # faster than the scene's max_joint_speed: no singular step (the env's own limit)
        ("figure7", {"max_joint_speed": 0.4}, 100),
    ],
)
def test_random_actions_equal_sync_vector_env(scene: str, kwargs: dict, steps: int) -> None:
    n = 4
    native = ArmBoxVectorEnv(n, scene=scene, **kwargs)
    ref = reference(n, scene=scene, **kwargs)
    if steps == 100:  # and SyncVectorEnv of the default (compiled) ArmBox-v0 alike
        run_both(native, reference(n, scene=scene, engine="compiled", **kwargs), 60,
                 lambda _t: native.action_space.sample())  # fmt: skip
    native.action_space.seed(1)
    counts = run_both(native, ref, steps, lambda _t: native.action_space.sample())
    assert counts["terminated"] > 0 or counts["truncated"] > 0
    assert counts["autoresets"] > 0


@pytest.mark.parametrize(
    ("scene", "limit"),
    [("figure7", None), ("figure7", 400), ("example1", 400)],
)
def test_null_space_actions_equal_sync_vector_env(scene: str, limit: int | None) -> None:
    n = 3
    kwargs = {"scene": scene, "angle_noise": 0.03, "max_steps": limit}
    native = ArmBoxVectorEnv(n, **kwargs)
    ref = reference(n, **kwargs)
    policy = NullSpacePolicy(ref)
    counts = run_both(native, ref, 300, lambda _t: policy.predict(np.zeros((n, 1)))[0], seed=7)
    if scene == "figure7":  # the controller completes figure7 in its 40 steps
        assert counts["completed"] > 0
    assert counts["autoresets"] > 0 or scene == "example1"


@pytest.mark.parametrize("threads", [1, 2])
def test_mixed_actions_and_float32_and_float64(threads: int) -> None:
    # half the sub-envs under the controller, half random (float32 rows), one autoreset mix;
    # the parallel kernel (threads=2) gives the same
    n = 5
    kwargs = {"scene": "figure7", "angle_noise": 0.05}
    native = ArmBoxVectorEnv(n, threads=threads, **kwargs)
    ref = reference(n, **kwargs)
    policy = NullSpacePolicy(ref)
    rng = np.random.default_rng(3)

    def choose(_t: int) -> np.ndarray:
        a = policy.predict(np.zeros((n, 1)))[0]
        a[::2] = rng.uniform(-1.5, 1.5, size=a[::2].shape).astype(np.float32)
        return a

    counts = run_both(native, ref, 250, choose, seed=11)
    assert counts["completed"] > 0
    assert counts["terminated"] > counts["completed"]


def test_reset_options_and_reset_mask_with_pad_to() -> None:
    # a 4-link option for all, then a 5-link design with a zero link for sub-env 1 only
    n = 3
    kwargs = {"scene": "figure7", "pad_to": 6}
    native = ArmBoxVectorEnv(n, **kwargs)
    ref = reference(n, **kwargs)
    native.action_space.seed(5)
    run_both(native, ref, 30, lambda _t: native.action_space.sample(), seed=2, options=FOUR)
    mask = np.array([False, True, False])
    opts = {"lengths": [50.0, 0.0, 50.0, 50.0, 50.0], "angles": [1.0, 0, -0.3, -0.3, -0.3]}
    got = native.reset(options={**opts, "reset_mask": mask.copy()})
    want = ref.reset(options={**opts, "reset_mask": mask.copy()})
    assert_same(got, want, "masked reset")
    for t in range(60):
        actions = native.action_space.sample()
        assert_same(native.step(actions), ref.step(actions), f"step {t}")


def test_vector_env_attributes() -> None:
    native = ArmBoxVectorEnv(5, scene="figure7", pad_to=8)
    single = gym.make("ArmBox-v0", scene="figure7", pad_to=8)
    assert native.num_envs == 5
    assert native.single_observation_space == single.observation_space
    assert native.single_action_space == single.action_space
    assert native.observation_space.shape == (5, *single.observation_space.shape)
    assert native.action_space.shape == (5, 8)
    assert native.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
    assert native.max_episode_steps == native.max_steps == single.unwrapped.max_steps == 40
    obs, _ = native.reset(seed=0)
    assert native.observation_space.contains(obs)


def test_bad_arguments() -> None:
    with pytest.raises(ValueError, match="render"):
        ArmBoxVectorEnv(2, scene="figure7", render_mode="human")
    with pytest.raises(ValueError, match="num_envs"):
        ArmBoxVectorEnv(0, scene="figure7")
    native = ArmBoxVectorEnv(2, scene="figure7")
    with pytest.raises(RuntimeError, match="reset"):
        native.step(np.zeros((2, 5)))
    native.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        native.step(np.zeros((2, 4)))
    bad = np.zeros((2, 5))
    bad[1, 2] = np.nan
    with pytest.raises(ValueError, match="finite"):
        native.step(bad)


@pytest.mark.parametrize("env_id", ["ArmBox-v0", "armbox/ArmBox-v0"])
def test_make_vec_of_the_registered_id_equals_sync_make_vec(env_id: str) -> None:
    # make_vec's default mode takes the registered vector_entry_point: the native env
    kwargs = {"scene": "figure7", "pad_to": 6, "max_episode_steps": 25}
    native = gym.make_vec(env_id, num_envs=3, **kwargs)
    assert isinstance(native, ArmBoxVectorEnv)
    assert native.spec is not None
    assert native.spec.id == env_id
    assert native.max_episode_steps == 25
    explicit = gym.make_vec(env_id, 3, vectorization_mode="vector_entry_point", scene="figure7")
    assert isinstance(explicit, ArmBoxVectorEnv)
    assert explicit.max_episode_steps == 40  # the scene's
    ref = gym.make_vec("ArmBox-v0", num_envs=3, vectorization_mode="sync", **kwargs)
    assert isinstance(ref, gym.vector.SyncVectorEnv)
    native.action_space.seed(4)
    counts = run_both(native, ref, 80, lambda _t: native.action_space.sample(), seed=9)
    assert counts["autoresets"] > 0


def test_max_steps_and_max_episode_steps_through_make_vec() -> None:
    # max_steps lengthens or shortens (the env's own limit); max_episode_steps only shortens,
    # in both forms (TimeLimit around each sync sub-env, min() in the native env)
    for kwargs, limit in (
        ({"max_steps": 60}, 60),
        ({"max_steps": 60, "max_episode_steps": 80}, 60),
        ({"max_episode_steps": 80}, 40),
        ({"max_steps": 30, "max_episode_steps": 12}, 12),
    ):
        native = gym.make_vec("ArmBox-v0", 2, scene="figure7", angle_noise=0.0, **kwargs)
        ref = gym.make_vec(
            "ArmBox-v0", 2, vectorization_mode="sync", scene="figure7", angle_noise=0.0, **kwargs
        )
        assert native.max_episode_steps == limit, kwargs
        counts = run_both(native, ref, limit + 1, lambda _t: np.zeros((2, 5)))
        assert counts["truncated"] == 2, kwargs  # zero actions: only the limit ends them


def test_arm_box_v0_has_no_additional_wrapper() -> None:
    # why one id can carry the vector entry point: make_vec refuses it with additional wrappers
    spec = gym.spec("ArmBox-v0")
    assert spec.additional_wrappers == ()
    assert spec.max_episode_steps is None
    assert spec.vector_entry_point == "armbox_gym.envs.vector:ArmBoxVectorEnv"
    assert gym.spec("armbox/ArmBox-v0").vector_entry_point == spec.vector_entry_point


def test_bench_vector_table_runs() -> None:
    from experiments import bench_env

    cfg = bench_env.BenchConfig(
        steps=20, warmup=5, vector_sizes=(2,), vector_scene="figure7", vector_steps=40
    )
    ref_id, ref_sps, rows = bench_env.bench_vector(cfg)
    assert ref_id in cfg.references
    assert ref_sps > 0
    table = bench_env.format_vector_rows(ref_id, ref_sps, rows)
    assert "native (figure7)" in table
    assert "native (figure7, 2 threads)" in table
    assert "native (figure7, ee_clearance)" in table
    assert "SyncVectorEnv (figure7)" in table
    assert [n for _, n, _ in rows] == [2, 2, 2, 2]


def test_field_depth_is_repel_kernels_return() -> None:
    # step_lanes forms the field depth alone (field_depth_kernel); it must be repel_kernel's return
    # to the last bit, inside and outside the fields, at d_ABORT and at the field's edge.
    from armbox_gym.core.kernels import repel_kernel
    from armbox_gym.sim.step import field_depth_kernel

    rng = np.random.default_rng(3)
    thickness = np.array([2.0, 3.5, 0.7, 5.0, 1.0])
    strength = np.array([1.0, 0.5, 2.0, 1.5, 0.0])
    exponent = np.array([2.0, 1.0, 3.0, 0.5, 2.0])
    w_t = np.array([0.3, 0.0, 1.0, 0.2, 0.0])
    w_n = np.array([1.0, 1.0, 0.0, 0.9, 0.0])
    d_abort, ee_speed = 1.0, 2.0
    for trial in range(300):
        k = int(rng.integers(0, 9))
        wall = rng.integers(-1, 4, size=k)
        distance = rng.uniform(-1.0, 8.0, size=k)
        if trial % 3 == 0 and k:
            distance[0] = d_abort
            if wall[0] >= 0:
                distance[-1] = d_abort + thickness[wall[-1]] if wall[-1] >= 0 else np.inf
        normal = rng.normal(size=(k, 2))
        tangent = rng.normal(size=(k, 2))
        want = repel_kernel(
            distance, wall, thickness, strength, exponent, w_t, w_n, normal, tangent, d_abort,
            ee_speed, np.empty((k, 2)), np.empty(k, dtype=np.bool_),
        )  # fmt: skip
        got = field_depth_kernel(distance, wall, thickness, d_abort, k)
        assert np.float64(got).tobytes() == np.float64(want).tobytes(), (trial, got, want)


@pytest.mark.parametrize("threads", [1, 2])
def test_non_finite_action_steps_nothing(threads: int) -> None:
    # The kernel checks the actions first: a rejected step leaves every lane as it was, and
    # the next step equals the reference's (which never saw the rejected actions).
    native = ArmBoxVectorEnv(3, scene="figure7", threads=threads)
    ref = reference(3, scene="figure7")
    native.reset(seed=5)
    ref.reset(seed=5)
    good = np.full((3, 5), 0.01)
    assert_same(native.step(good), ref.step(good), "step 1")
    assert not native._autoreset.any()
    state = {k: v.copy() for k, v in native._lanes._asdict().items()}
    bad = good.copy()
    bad[2, 4] = np.inf
    with pytest.raises(ValueError, match="sub-env 2"):
        native.step(bad)
    for key, value in native._lanes._asdict().items():
        np.testing.assert_array_equal(value, state[key], err_msg=key)
    assert_same(native.step(-good), ref.step(-good), "step 2")


def test_bench_vector_parts_runs() -> None:
    from experiments import bench_env

    cfg = bench_env.BenchConfig(warmup=5, vector_scene="figure7", vector_steps=40)
    parts = bench_env.vector_parts(cfg, n=2)
    assert set(parts) == {"kernel", "reset", "info", "sample", "other", "total"}
    assert parts["kernel"] > 0
    assert parts["total"] >= parts["kernel"]
    import armbox_gym.envs.vector as vector_module
    from armbox_gym.sim.compiled_step import step_lanes

    assert vector_module.step_lanes is step_lanes  # the timer is gone
