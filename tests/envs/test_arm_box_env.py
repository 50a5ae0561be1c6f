"""ArmBox-v0 specifics: docstring vs signature, action/option checks, layout, the baseline."""

from __future__ import annotations

import importlib.util
import inspect
import math
import re

import gymnasium as gym
import numpy as np
import pytest

import armbox_gym
from armbox_gym import NullSpacePolicy, evaluate_design, list_scenes, load_scene
from armbox_gym.envs.arm_box import (
    CLEARANCE_CLIP,
    OBSERVATION_LAYOUT,
    ArmBoxEnv,
    observation_slices,
    observation_table,
)
from tests.support.references import scales_exactly

FAST = "figure7"  # the quickest shipped scene


def run_policy(env: gym.Env, seed: int = 0) -> tuple[dict, int, bool, bool]:
    obs, info = env.reset(seed=seed)
    policy = NullSpacePolicy(env)
    steps, terminated, truncated = 0, False, False
    while not (terminated or truncated):
        action, _ = policy.predict(obs)
        obs, _, terminated, truncated, info = env.step(action)
        steps += 1
    return info, steps, terminated, truncated


# ------------------------------------------------------------------ docstring


def docstring_arguments() -> dict[str, str]:
    doc = inspect.getdoc(ArmBoxEnv) or ""
    section = doc.split("## Arguments", 1)[1].split("## ", 1)[0]
    rows = re.findall(r"^\|\s*`(\w+)`\s*\|[^|]*\|\s*`([^`]*)`\s*\|", section, re.M)
    return dict(rows)


def test_docstring_has_gymnasium_sections() -> None:
    doc = inspect.getdoc(ArmBoxEnv) or ""
    sections = re.findall(r"^## (.+)$", doc, re.M)
    assert sections == [
        "Description",
        "Action Space",
        "Observation Space",
        "Rewards",
        "Starting State",
        "Episode End",
        "Arguments",
        "Version History",
    ]


def test_docstring_argument_table_matches_the_signature() -> None:
    table = docstring_arguments()
    params = {
        name: p.default
        for name, p in inspect.signature(ArmBoxEnv.__init__).parameters.items()
        if name != "self"
    }
    assert list(table) == list(params)
    for name, default in params.items():
        assert table[name] == repr(default), name


def test_reward_info_keys_are_documented() -> None:
    env = gym.make("ArmBox-v0", scene=FAST)
    env.reset(seed=0)
    info = env.step(env.action_space.sample())[4]
    doc = inspect.getdoc(ArmBoxEnv) or ""
    for key in info:
        assert f"``{key}``" in doc, key


# ------------------------------------------------------------------ registration, time limit


@pytest.mark.parametrize("scene", list_scenes())
def test_step_limit_is_the_scenes(scene: str) -> None:
    env = gym.make("ArmBox-v0", scene=scene)
    assert env.unwrapped.max_steps == load_scene(scene).max_steps


def test_truncates_at_the_scene_step_limit_and_never_stuck() -> None:
    # Zero actions never make progress: the task's own stuck verdict (40 steps) is off, so
    # only the env's step limit ends the episode.
    limit = load_scene(FAST).max_steps
    first = gym.make("ArmBox-v0", scene=FAST, angle_noise=0.0)
    remade = gym.make(first.spec)  # the same env, no TimeLimit
    for env in (first, remade):
        assert env.unwrapped.max_steps == limit
        env.reset(seed=0)
        zero = np.zeros(env.action_space.shape, dtype=np.float32)
        for t in range(1, limit + 1):
            _, _, terminated, truncated, info = env.step(zero)
            assert not terminated
            assert truncated == (t == limit)
        assert info["outcome"] is None


def test_make_max_episode_steps_shortens() -> None:
    env = gym.make("ArmBox-v0", scene=FAST, max_episode_steps=5, angle_noise=0.0)
    env.reset(seed=0)
    zero = np.zeros(env.action_space.shape, dtype=np.float32)
    assert [env.step(zero)[3] for _ in range(5)] == [False] * 4 + [True]


# ------------------------------------------------------------------ actions and options


@pytest.mark.parametrize(
    "action",
    [
        np.full(5, np.nan),
        np.array([0.0, 0, 0, np.inf, 0]),
        np.zeros(4),
        np.zeros(6),
        np.zeros((1, 5)),
        np.zeros(()),
    ],
)
def test_bad_actions_raise(action: np.ndarray) -> None:
    env = ArmBoxEnv(scene=FAST)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="action"):
        env.step(action)


def test_actions_are_clipped_and_scaled_in_float64() -> None:
    env = ArmBoxEnv(scene=FAST)
    env.reset(seed=0)
    before = env.task.angles.copy()
    action = np.array([3.0, -7.0, 0.1, 1 / 3, -0.5])
    env.step(action)
    np.testing.assert_array_equal(
        env.task.angles, before + np.clip(action, -1, 1) * env.max_joint_speed
    )


@pytest.mark.parametrize(
    ("options", "match"),
    [
        ({"seed": 1}, "unknown reset option"),
        ({"lengths": [40.0, 40.0]}, "must have 5 links"),
        ({"lengths": [40.0, -1.0, 40.0, 40.0, 40.0]}, "negative"),
        ({"lengths": [0.0] * 5}, "all zero"),
        ({"lengths": "long"}, "lengths"),
        ({"angles": [0.1, 0.2]}, "shape"),
        ({"angles": [0.0, np.nan, 0.0, 0.0, 0.0]}, "finite"),
        ({"angles": ["a"] * 5}, "numbers"),
    ],
)
def test_bad_reset_options_raise(options: dict, match: str) -> None:
    env = ArmBoxEnv(scene=FAST)
    with pytest.raises(ValueError, match=match):
        env.reset(seed=0, options=options)


def test_bad_constructor_arguments_raise() -> None:
    with pytest.raises(ValueError, match="pad_to"):
        ArmBoxEnv(scene=FAST, pad_to=3)
    with pytest.raises(ValueError, match="pad_to"):
        ArmBoxEnv(scene=FAST, pad_to=11)
    with pytest.raises(ValueError, match="render_mode"):
        ArmBoxEnv(scene=FAST, render_mode="ascii")
    with pytest.raises(ValueError, match="angle_noise"):
        ArmBoxEnv(scene=FAST, angle_noise=-1.0)
    with pytest.raises(ValueError, match="crash_weight"):
        ArmBoxEnv(scene=FAST, crash_weight=math.inf)


def test_reset_options_set_design_and_pose_for_one_episode() -> None:
    env = ArmBoxEnv(scene=FAST, angle_noise=0.0)
    default = env.design
    design = (50.0, 0.0, 40.0, 40.0, 50.0)
    angles = np.array([0.3, 0.2, -0.1, 0.4, 0.5])
    env.reset(seed=0, options={"lengths": design, "angles": angles})
    assert env.design == design
    np.testing.assert_array_equal(env.task.angles, [0.3, 0.1, 0.4, 0.5])  # 0.2 + -0.1
    env.reset(seed=0)
    assert env.design == default
    np.testing.assert_array_equal(env.task.angles, load_scene(FAST).initial_angles)


def test_angle_noise_comes_from_the_seed() -> None:
    env = ArmBoxEnv(scene=FAST, angle_noise=0.05)
    starts = []
    for seed in (1, 1, 2):
        env.reset(seed=seed)
        starts.append(env.task.angles.copy())
    np.testing.assert_array_equal(starts[0], starts[1])
    assert not np.array_equal(starts[0], starts[2])
    assert not np.array_equal(starts[0], load_scene(FAST).initial_angles)


# ------------------------------------------------------------------ layout


def test_unpadded_layout() -> None:
    env = ArmBoxEnv(scene=FAST)
    obs, _ = env.reset(seed=0)
    n = 5
    assert obs.shape == (6 * n + 5,)
    task = env.task
    np.testing.assert_allclose(obs[:n], np.sin(task.angles), atol=1e-7)
    np.testing.assert_allclose(obs[n : 2 * n], np.cos(task.angles), atol=1e-7)
    total = sum(task.lengths)
    np.testing.assert_allclose(obs[2 * n : 2 * n + 2], (task.end_effector - task.target) / total)
    clear = obs[2 * n + 2 : 3 * n + 2]
    assert np.all(clear[:2] == CLEARANCE_CLIP)  # the first two joints are not OA points
    np.testing.assert_array_equal(obs[5 * n + 2 : 5 * n + 5], [1, 0, 0])  # approach
    np.testing.assert_allclose(obs[5 * n + 5 :], np.asarray(task.lengths) / total, rtol=1e-6)


def test_padded_layout_mask_and_ignored_entries() -> None:
    design = (50.0, 0.0, 40.0, 40.0, 50.0)
    kwargs = {"scene": FAST, "lengths": design, "pad_to": 10}
    a, b = ArmBoxEnv(**kwargs, angle_noise=0.0), ArmBoxEnv(**kwargs, angle_noise=0.0)
    assert a.action_space.shape == (10,)
    obs_a, _ = a.reset(seed=0)
    b.reset(seed=0)
    n = 10
    assert obs_a.shape == (7 * n + 5,)
    np.testing.assert_array_equal(obs_a[6 * n + 5 :], [1, 0, 1, 1, 1, 0, 0, 0, 0, 0])
    lengths = obs_a[5 * n + 5 : 6 * n + 5]
    assert lengths[1] == 0
    assert np.all(lengths[5:] == 0)
    np.testing.assert_allclose(lengths.sum(), 1.0, rtol=1e-6)
    for block in (obs_a[:n], obs_a[n : 2 * n]):  # sin, cos of removed links and padding
        assert np.all(block[[1, 5, 6, 7, 8, 9]] == 0)
    clear = obs_a[2 * n + 2 : 3 * n + 2]
    assert np.all(clear[[0, 1, 2, 5, 6, 7, 8, 9]] == CLEARANCE_CLIP)  # OA points: slots 3, 4
    action = np.array([0.5, 0, -0.3, 0.2, 0.1, 0, 0, 0, 0, 0], dtype=np.float32)
    junk = action.copy()
    junk[[1, 5, 6, 7, 8, 9]] = [1, -1, 1, -1, 1, -1]  # entries of the removed link and padding
    np.testing.assert_array_equal(a.step(action)[0], b.step(junk)[0])


def test_padded_env_runs_designs_of_other_sizes() -> None:
    env = ArmBoxEnv(scene=FAST, pad_to=10)
    with pytest.raises(ValueError, match="needs options\\['angles'\\]"):
        env.reset(seed=0, options={"lengths": [60.0] * 4})
    obs, _ = env.reset(seed=0, options={"lengths": [60.0] * 4, "angles": [0.5, 0.5, -0.5, 0.0]})
    assert env.observation_space.contains(obs)
    assert obs[6 * 10 + 5 :].sum() == 4
    small = ArmBoxEnv(scene=FAST, pad_to=6)
    with pytest.raises(ValueError, match="more than pad_to=6"):
        small.reset(seed=0, options={"lengths": [30.0] * 7, "angles": [0.0] * 7})


# ------------------------------------------------------------------ the baseline


def completing_scenes() -> list[str]:
    return [s for s in list_scenes() if evaluate_design(s, load_scene(s).initial_design).completed]


def _exact_actions(scene: str) -> bool:
    """Whether the policy's actions scale back exactly in ``scene`` (else to 1e-9 relative)."""
    return scales_exactly(load_scene(scene).max_joint_speed)


def test_baseline_policy_reproduces_evaluate_design_exactly() -> None:
    scenes = completing_scenes()
    if not scenes:
        pytest.skip("no shipped scene's initial design completes under the baseline yet")
    for scene in scenes:
        expected = evaluate_design(scene, load_scene(scene).initial_design)
        env = gym.make("ArmBox-v0", scene=scene, angle_noise=0.0)
        info, steps, terminated, truncated = run_policy(env)
        got = env.unwrapped.task.result()
        exact = _exact_actions(scene)
        if exact:
            assert got == expected, scene
        assert got.measures().keys() == expected.measures().keys()
        for key, value in expected.measures().items():  # NaN-aware, field by field
            other = got.measures()[key]
            if not exact and isinstance(value, float):
                assert other == pytest.approx(value, rel=1e-9, nan_ok=True), (scene, key)
                continue
            assert other == value or (value != value and other != other), (scene, key)
        assert terminated
        assert not truncated
        assert info["outcome"] == expected.outcome.value
        assert info["is_success"]


@pytest.mark.parametrize("scene", list_scenes())
def test_baseline_policy_follows_the_controller_step_for_step(scene: str) -> None:
    # Holds in every scene whatever its outcome: up to where evaluate_design stopped (stuck,
    # singular, crash or done), the env under the policy visits the same joint angles exactly.
    lengths = load_scene(scene).initial_design
    reference = evaluate_design(scene, lengths, record=True)
    if reference.trajectory is None:  # unreachable: never simulated
        pytest.skip(f"{scene}: {reference.message}")
    expected = reference.trajectory.angles
    env = gym.make("ArmBox-v0", scene=scene, angle_noise=0.0)
    obs, _ = env.reset(seed=0)
    policy = NullSpacePolicy(env)
    angles = [env.unwrapped.task.angles.copy()]
    for _ in range(len(expected) - 1):
        obs, _, terminated, truncated, _ = env.step(policy.predict(obs)[0])
        angles.append(env.unwrapped.task.angles.copy())
        if terminated or truncated:
            break
    k = min(len(angles), len(expected))
    if _exact_actions(scene):
        np.testing.assert_array_equal(np.array(angles[:k]), expected[:k])
    else:  # the action's scaling by the limit (a / s * s) is exact only for powers of two
        np.testing.assert_allclose(np.array(angles[:k]), expected[:k], rtol=1e-9, atol=1e-12)


def test_evaluate_policy_single_env_and_dummy_vec_env() -> None:
    from stable_baselines3.common.evaluation import evaluate_policy
    from stable_baselines3.common.monitor import Monitor
    from stable_baselines3.common.vec_env import DummyVecEnv

    env = Monitor(gym.make("ArmBox-v0", scene=FAST, angle_noise=0.0))
    rewards, lengths = evaluate_policy(
        NullSpacePolicy(env), env, n_eval_episodes=2, return_episode_rewards=True
    )
    assert rewards[0] == rewards[1]  # deterministic, no angle noise
    venv = DummyVecEnv(
        [lambda: Monitor(gym.make("ArmBox-v0", scene=FAST, angle_noise=0.0)) for _ in range(2)]
    )
    vec_rewards, vec_lengths = evaluate_policy(
        NullSpacePolicy(venv), venv, n_eval_episodes=2, return_episode_rewards=True
    )
    assert vec_rewards == rewards
    assert vec_lengths == lengths


def test_policy_refuses_subprocess_vector_envs() -> None:
    venv = gym.make_vec("ArmBox-v0", num_envs=1, vectorization_mode="async", scene=FAST)
    try:
        with pytest.raises(TypeError, match="other processes"):
            NullSpacePolicy(venv)
    finally:
        venv.close()


def test_policy_action_layout_is_per_link_of_the_design() -> None:
    env = ArmBoxEnv(scene=FAST, lengths=(50.0, 0.0, 40.0, 40.0, 50.0), pad_to=10)
    obs, _ = env.reset(seed=0)
    action, state = NullSpacePolicy(env).predict(obs)
    assert state is None
    assert action.dtype == np.float64
    assert action.shape == (10,)
    assert np.all(action[[1, 5, 6, 7, 8, 9]] == 0)
    expected = np.clip(env.task.baseline_velocity() / env.max_joint_speed, -1.0, 1.0)
    np.testing.assert_array_equal(action[[0, 2, 3, 4]], expected)
    batched, _ = NullSpacePolicy(env).predict(obs[None])
    assert batched.shape == (1, 10)


# ------------------------------------------------------------------ rendering, training


def test_human_render_mode_runs_headless() -> None:
    env = gym.make("ArmBox-v0", scene=FAST, render_mode="human")
    env.reset(seed=0)
    env.step(env.action_space.sample())
    assert env.render() is None
    env.close()


def test_record_video_writes_an_mp4(tmp_path) -> None:
    if importlib.util.find_spec("moviepy") is None:
        pytest.skip("moviepy is not installed (RecordVideo needs it); pip install moviepy")
    from gymnasium.wrappers import RecordVideo

    env = RecordVideo(
        gym.make("ArmBox-v0", scene=FAST, render_mode="rgb_array"),
        str(tmp_path),
        episode_trigger=lambda _: True,
        disable_logger=True,
    )
    run_policy(env)
    env.close()
    assert list(tmp_path.glob("*.mp4"))


def test_short_ppo_run() -> None:
    from stable_baselines3 import PPO

    env = gym.make("ArmBox-v0", scene=FAST, pad_to=10)
    model = PPO(
        "MlpPolicy",
        env,
        n_steps=64,
        batch_size=32,
        n_epochs=1,
        policy_kwargs={"net_arch": [8]},
        seed=0,
        device="cpu",
    )
    model.learn(total_timesteps=128)
    obs, _ = env.reset(seed=0)
    action, _ = model.predict(obs, deterministic=True)
    assert env.action_space.contains(action)


def test_package_exports() -> None:
    assert armbox_gym.NullSpacePolicy is NullSpacePolicy
    assert "ArmBox-v0" in gym.registry


# ------------------------------------------------------------------ scripts, tiny budgets


def test_baseline_script_runs(capsys: pytest.CaptureFixture[str]) -> None:
    from experiments import baseline

    baseline.main(["--scenes", FAST])
    out = capsys.readouterr().out
    assert FAST in out
    assert "S02" in out


def test_bench_script_runs() -> None:
    from experiments import bench_env

    cfg = bench_env.BenchConfig(steps=20, warmup=5, armbox_scenes=(FAST,))
    table = bench_env.format_rows(bench_env.bench(cfg), cfg.others)
    assert "ArmBox-v0 (figure7)" in table
    assert "NullSpacePolicy" in table


# ------------------------------------------------------------------ the observation layout table


def test_docstring_observation_table_is_the_layout() -> None:
    doc = inspect.getdoc(ArmBoxEnv) or ""
    section = doc.split("## Observation Space", 1)[1].split("## ", 1)[0]
    table = [line for line in section.splitlines() if line.startswith("|")]
    assert "\n".join(table) == observation_table()
    # The sizes quoted above the table are the layout's.
    v0 = [s for s in OBSERVATION_LAYOUT if s.observation is None]
    per_link = sum(s.per_link for s in v0 if not s.padded_only)
    fixed = sum(s.fixed for s in v0)
    per_link_padded = sum(s.per_link for s in v0)
    extra = sum(s.fixed + s.per_link for s in OBSERVATION_LAYOUT if s.observation is not None)
    assert f"``{per_link}n + {fixed}``" in section
    assert f"``{per_link_padded}n + {fixed}`` with ``pad_to``" in section
    assert f"``{per_link}n + {fixed + extra}``, ``{per_link_padded}n + {fixed + extra}``" in section


@pytest.mark.parametrize(
    ("pad_to", "observation"),
    [(None, "v0"), (10, "v0"), (None, "ee_clearance"), (10, "ee_clearance")],
)
def test_box_bounds_and_slices_come_from_the_layout(pad_to: int | None, observation: str) -> None:
    env = ArmBoxEnv(scene=FAST, pad_to=pad_to, observation=observation)
    n = env.n_slots
    slices = observation_slices(n, pad_to is not None, observation)
    assert env.obs_slices == slices
    names = [
        s.name
        for s in OBSERVATION_LAYOUT
        if (pad_to is not None or not s.padded_only) and s.observation in (None, observation)
    ]
    assert list(slices) == names
    position = 0
    for slot in OBSERVATION_LAYOUT:
        if slot.name not in slices:
            continue
        sl = slices[slot.name]
        assert sl.start == position
        assert sl.stop - sl.start == slot.per_link * n + slot.fixed
        position = sl.stop
        assert np.all(env.observation_space.low[sl] == np.float32(slot.low)), slot.name
        assert np.all(env.observation_space.high[sl] == np.float32(slot.high)), slot.name
    assert env.observation_space.shape == (position,)


@pytest.mark.parametrize(
    ("design", "pad_to"), [(None, None), ((50.0, 0.0, 40.0, 40.0, 50.0), None), (None, 8)]
)
def test_each_slot_holds_what_it_says(design: tuple[float, ...] | None, pad_to: int | None) -> None:
    env = ArmBoxEnv(scene=FAST, lengths=design, pad_to=pad_to)
    obs, _ = env.reset(seed=0)
    policy = NullSpacePolicy(env)
    sl = env.obs_slices
    steps, done = 0, False
    while True:
        task = env.task
        live = env.live_slots
        dead = np.setdiff1d(np.arange(env.n_slots), live)
        total = float(np.sum(task.lengths))
        # link lengths / total length: the design's normalised lengths, 0 for removed links
        full = np.zeros(env.n_slots)
        full[: len(task.design)] = task.design
        np.testing.assert_allclose(obs[sl["lengths"]], full / total, rtol=1e-6)
        np.testing.assert_allclose(obs[sl["sin"]][live], np.sin(task.angles), atol=1e-7)
        np.testing.assert_allclose(obs[sl["cos"]][live], np.cos(task.angles), atol=1e-7)
        assert np.all(obs[sl["sin"]][dead] == 0)
        assert np.all(obs[sl["cos"]][dead] == 0)
        np.testing.assert_allclose(
            obs[sl["ee_offset"]],
            np.clip((task.end_effector - task.target) / total, -2, 2),
            rtol=1e-6,
            atol=1e-7,
        )
        # clearances and normals of the obstacle-avoidance points (joints 3.. of the reduced arm)
        c = task.clearance
        oa = live[2:]
        field_t = np.array([task.scene.walls[w].field.thickness if w >= 0 else 1.0 for w in c.wall])
        clear = obs[sl["clearance"]]
        np.testing.assert_allclose(
            clear[oa], np.clip(c.distance / field_t, 0.0, CLEARANCE_CLIP), rtol=1e-6
        )
        assert np.all(clear[np.setdiff1d(np.arange(env.n_slots), oa)] == CLEARANCE_CLIP)
        normal = obs[sl["normal"]].reshape(env.n_slots, 2)
        np.testing.assert_allclose(normal[oa], c.normal, atol=1e-7)
        assert np.all(normal[np.setdiff1d(np.arange(env.n_slots), oa)] == 0)
        phase = np.zeros(3)
        phase[task.phase] = 1.0
        np.testing.assert_array_equal(obs[sl["phase"]], phase)
        if pad_to is not None:
            mask = np.zeros(env.n_slots)
            mask[live] = 1.0
            np.testing.assert_array_equal(obs[sl["mask"]], mask)
        else:
            assert "mask" not in sl
        if steps == 40 or done:  # the last observation is checked like the others
            break
        obs, _, terminated, truncated, _ = env.step(policy.predict(obs)[0])
        done = terminated or truncated
        steps += 1
    assert steps >= 10
