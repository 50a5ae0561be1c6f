"""Joint limits (beyond the paper): a joint passing ``joint_limits_deg`` ends a run as joint_limit.

Checked against a plain reference written here: the joint angles accumulated step by step in
NumPy (a step adds its joint velocity; the env's velocity is the clipped action times
``max_joint_speed``) and the first step after which a joint is outside ``[low, high]`` (the
file's degrees in radians). Then every path that steps an arm: the compiled evaluator and the
pymunk reference on random start poses, the pymunk task and the native vector env under random
joint velocities, ArmBox-v0 against SyncVectorEnv, the scene key's parsing, the start-pose
checks (file, reset, set-up), a search, the URDF export and the planner's bounds.
"""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
import tomllib

import armbox_gym  # noqa: F401  (registers the envs)
from agents.cli import main
from agents.heuristic_search import SearchSettings, heuristic_search, load_result
from agents.plan import plan
from agents.setup.objective import pose_violations
from armbox_gym.core.types import Outcome
from armbox_gym.envs.vector import ArmBoxVectorEnv
from armbox_gym.scene.extend import extend_scene
from armbox_gym.scene.hardware import joint_limits_rad
from armbox_gym.scene.library import load_scene
from armbox_gym.scene.toml_io import parse_scene, scene_to_toml
from armbox_gym.scene.urdf import scene_urdf
from armbox_gym.scene.validation import SceneError
from armbox_gym.sim.evaluation import evaluate_design, evaluate_designs
from armbox_gym.sim.task import TestTrajectory

SCENE = """
name = "free"
base = [0.0, 0.0]
initial_angles_deg = [60.0, -20.0, -20.0, -20.0]
initial_design = [40.0, 40.0, 40.0, 40.0]
d_abort = 1.0
ee_speed = 2.0
goal_radius = 2.0
max_steps = 1000
link_radius = 2.0
self_collision = "ignore"
{extra}
[fields]
thickness = 10.0
strength = 0.5
angle_deg = 90.0
exponent = 1.0

[[primitive]]
kind = "ceiling"
name = "roof"
from = [-400.0, 400.0]
to = [400.0, 400.0]

[target]
path = [[-150.0, 20.0]]
"""
"""A 4-link arm far from its only wall (reach 160 cm, the roof at 400 cm): nothing but a joint
limit (or the far target) can end a random run."""


def _free(extra: str = "") -> object:
    return parse_scene(tomllib.loads(SCENE.format(extra=extra)), source="free.toml")


def _with_limits(scene: object, pairs: object) -> object:
    hw = dataclasses.replace(scene.hardware, joint_limits_deg=pairs)  # type: ignore[attr-defined]
    return scene.replace(hardware=hw)  # type: ignore[attr-defined]


def _first_past(angles: np.ndarray, low: np.ndarray, high: np.ndarray) -> tuple[int, int] | None:
    """The reference: the first step t >= 1 of an angle log (T+1, n) with a joint outside, and
    that joint (the lowest index), or None."""
    for t in range(1, len(angles)):
        for k in range(angles.shape[1]):
            if angles[t, k] < low[k] or angles[t, k] > high[k]:
                return t, k
    return None


# ------------------------------------------------------------------ the evaluator's verdict


def test_evaluator_and_reference_match_the_plain_reference_on_random_start_poses() -> None:
    base = load_scene("example1")  # self_collision = "ignore": walls and limits only
    rng = np.random.default_rng(7)
    design = base.initial_design
    seen = set()
    for case in range(5):
        start = base.initial_angles + rng.normal(0.0, 0.03, len(design))
        free = evaluate_design(base, design, angles=start, engine="pymunk", record=True)
        log = free.trajectory.angles
        steps = len(log) - 1
        lo, hi = np.degrees(log.min(axis=0)) - 1.0, np.degrees(log.max(axis=0)) + 1.0
        if case:  # one joint's limit moved inside its range: the run must pass it
            k = int(rng.integers(len(design)))
            side = int(rng.integers(2))
            inner = np.degrees(log[:, k])
            cut = float(rng.uniform(inner.min(), inner.max()))
            if side:
                hi[k] = max(cut, np.degrees(log[0, k]) + 0.5)
            else:
                lo[k] = min(cut, np.degrees(log[0, k]) - 0.5)
        pairs = tuple((float(a), float(b)) for a, b in zip(lo, hi, strict=True))
        scene = _with_limits(base, pairs)
        past = _first_past(log, np.radians(lo), np.radians(hi))
        if past is not None and not (past[0] == steps and free.outcome is Outcome.CRASH):
            want = (Outcome.JOINT_LIMIT, past[0], f"joint {past[1] + 1} passed")
        else:
            want = (free.outcome, free.steps, "")
        for engine in ("compiled", "pymunk"):
            got = evaluate_design(scene, design, angles=start, engine=engine)
            assert (got.outcome, got.steps) == want[:2], (case, engine)
            assert got.message.startswith(want[2]), (case, engine, got.message)
        seen.add(want[0])
    assert Outcome.JOINT_LIMIT in seen
    assert len(seen) >= 2


def test_no_limits_change_nothing_and_a_wide_pair_changes_nothing() -> None:
    scene = load_scene("example1")
    assert scene.hardware.joint_limits_deg is None
    wide = _with_limits(scene, ((-360.0, 360.0),))
    designs = [scene.initial_design, (100.0, 110.0, 75.0, 0.0, 110.0)]
    assert evaluate_designs(wide, designs) == evaluate_designs(scene, designs)
    assert wide.content_hash() != scene.content_hash()


# ------------------------------------------------------------------ random joint velocities


def test_pymunk_task_under_random_velocities_matches_the_reference() -> None:
    rng = np.random.default_rng(3)
    base = _free()
    hits = 0
    for _ in range(6):
        lo = np.radians(rng.uniform(-200.0, -20.0, 4))
        hi = np.radians(rng.uniform(70.0, 200.0, 4))
        scene = _with_limits(base, tuple(zip(np.degrees(lo), np.degrees(hi), strict=True)))
        lo_r = joint_limits_rad(scene.hardware, 4)[:, 0]  # the file's degrees in radians
        hi_r = joint_limits_rad(scene.hardware, 4)[:, 1]
        task = TestTrajectory.from_scene(scene, scene.initial_design, stop_when_stuck=False)
        log = [task.angles.copy()]
        for _ in range(200):
            v = rng.uniform(-1.0, 1.0, 4) * scene.max_joint_speed
            log.append(log[-1] + v)
            task.step(v)
            if task.done:
                break
        past = _first_past(np.array(log), lo_r, hi_r)
        if task.outcome is Outcome.JOINT_LIMIT:
            hits += 1
            assert past is not None
            assert past[0] == task.steps
            assert task.message.startswith(f"joint {past[1] + 1} passed")
        else:
            assert past is None or past[0] > task.steps
    assert hits >= 3


def test_native_vector_env_under_random_actions_matches_the_reference_and_sync() -> None:
    n = 3
    scene = _with_limits(_free(), ((-30.0, 100.0), (-60.0, 40.0), (-90.0, 90.0), (-80.0, 20.0)))
    lo_r, hi_r = joint_limits_rad(scene.hardware, 4).T
    kwargs = {"scene": scene, "angle_noise": 0.0}
    native = ArmBoxVectorEnv(n, **kwargs)
    ref = gym.vector.SyncVectorEnv([lambda: gym.make("ArmBox-v0", **kwargs) for _ in range(n)])
    got, want = native.reset(seed=1), ref.reset(seed=1)
    np.testing.assert_array_equal(got[0], want[0])
    rng = np.random.default_rng(5)
    logs = [[scene.initial_angles.copy()] for _ in range(n)]
    ended = 0
    for t in range(80):
        actions = rng.uniform(-1.5, 1.5, (n, 4)).astype(np.float32)
        restart = [bool(d) for d in native._autoreset]  # this step resets those lanes
        got, want = native.step(actions), ref.step(actions)
        for g, w in zip(got[:4], want[:4], strict=True):
            np.testing.assert_array_equal(g, w, err_msg=f"step {t}")
        assert got[4]["outcome"].tolist() == want[4]["outcome"].tolist(), t
        for i in range(n):
            if restart[i]:
                logs[i] = [scene.initial_angles.copy()]
                continue
            v = np.clip(actions[i].astype(np.float64), -1.0, 1.0) * scene.max_joint_speed
            logs[i].append(logs[i][-1] + v)
            past = _first_past(np.array(logs[i]), lo_r, hi_r)
            passed_now = past is not None and past[0] == len(logs[i]) - 1
            assert bool(got[2][i]) == passed_now, (t, i)
            if passed_now:
                assert got[4]["outcome"][i] == "joint_limit"
                ended += 1
    assert ended >= 3


def test_arm_box_env_ends_with_joint_limit_as_a_crash() -> None:
    scene = _with_limits(_free(), ((-90.0, 90.0),))
    env = gym.make("ArmBox-v0", scene=scene, angle_noise=0.0)
    env.reset(seed=0)
    for _ in range(20):
        _, reward, terminated, _, info = env.step(np.array([0.0, -1.0, 0.0, 0.0], np.float32))
        if terminated:
            break
    # joint 2 starts at -20 deg and turns 0.25 rad (14.3 deg) a step: past -90 deg at step 5
    assert terminated
    assert info["outcome"] == "joint_limit"
    assert env.unwrapped.task.steps == math.ceil(math.radians(70.0) / 0.25)
    assert info["reward_crash"] == -10.0  # the crash term: -w_crash (the default reward's constant)
    assert Outcome.JOINT_LIMIT.crashed
    assert not Outcome.JOINT_LIMIT.completed


# ------------------------------------------------------------------ the scene key


def test_scene_key_single_pair_and_per_joint_list_round_trip() -> None:
    one = _free("joint_limits_deg = [-150, 150]")
    assert one.hardware.joint_limits_deg == ((-150.0, 150.0),)
    np.testing.assert_allclose(
        joint_limits_rad(one.hardware, 3), [[-5 * math.pi / 6, 5 * math.pi / 6]] * 3
    )
    per = _free("joint_limits_deg = [[0, 90], [-90, 0], [-45, 45], [-30, 0]]")
    assert per.hardware.joint_limits_deg[1] == (-90.0, 0.0)
    for s in (one, per):
        back = parse_scene(tomllib.loads(scene_to_toml(s)), source="back.toml")
        assert back == s
        assert back.content_hash() == s.content_hash()
    assert "joint_limits_deg" not in scene_to_toml(_free())
    # a design that removed a link: its joints take the first pairs, by index from the base
    np.testing.assert_allclose(np.degrees(joint_limits_rad(per.hardware, 2)), [[0, 90], [-90, 0]])
    with pytest.raises(ValueError, match="5 joints but joint_limits_deg gives 4 pairs"):
        joint_limits_rad(per.hardware, 5)


@pytest.mark.parametrize(
    ("value", "match"),
    [
        ("[150, -150]", r"joint_limits_deg: need low < high, got \[150, -150\]"),
        ("[-150, 150, 3]", "expected a pair"),
        ("[-400, 150]", "within ±360 deg"),
        ("[-inf, 150]", "must be finite"),
        ("[nan, 150]", "must be finite"),
        ('"wide"', "expected \\[low, high\\]"),
        ("[]", "expected \\[low, high\\]"),
        ("[[0, 90], [-90, 0]]", "2 pairs for the initial design's 4 links"),
        ("[[0, 90], [-90, 0], [0, 0], [-30, 0]]", r"joint_limits_deg\[2\]: need low < high"),
        ("[[0, 90], 5, [0, 1], [0, 1]]", r"joint_limits_deg\[1\]: expected a pair"),
        ("[[70, 90], [-90, 0], [-45, 45], [-30, 0]]", "joint 1 is at 60 deg"),
        ("[-10, 10]", "initial pose: joint 1 is at 60 deg, outside joint_limits_deg"),
    ],
)
def test_scene_key_errors_name_the_key_and_the_problem(value: str, match: str) -> None:
    with pytest.raises(SceneError, match=match):
        _free(f"joint_limits_deg = {value}")


def test_extended_scene_copies_the_last_pair_for_the_added_joint() -> None:
    per = _free("joint_limits_deg = [[0, 90], [-90, 0], [-45, 45], [-30, 0]]")
    ext = extend_scene(per)
    assert ext.hardware.joint_limits_deg == (*per.hardware.joint_limits_deg, (-30.0, 0.0))
    one = _free("joint_limits_deg = [-150, 150]")
    assert extend_scene(one).hardware == one.hardware


# ------------------------------------------------------------------ start poses


def test_reset_angles_and_noisy_starts_respect_the_limits() -> None:
    scene = _with_limits(_free(), ((-25.0, 65.0),))
    env = gym.make("ArmBox-v0", scene=scene, angle_noise=0.0)
    with pytest.raises(ValueError, match="joint 2 .* at -30 deg, outside .* \\[-25, 65\\]"):
        env.reset(options={"angles": np.radians([60.0, -30.0, 0.0, 0.0])})
    env.reset(options={"angles": np.radians([60.0, -20.0, 0.0, 0.0])})
    noisy = gym.make("ArmBox-v0", scene=scene, angle_noise=0.1)
    lo, hi = joint_limits_rad(scene.hardware, 4).T
    for seed in range(5):
        noisy.reset(seed=seed)
        a = noisy.unwrapped.task.angles
        assert np.all((lo <= a) & (a <= hi)), seed


def test_setup_counts_a_joint_outside_its_limits_as_not_clear() -> None:
    scene = _with_limits(_free(), ((-25.0, 65.0),))
    inside, outside = np.radians([60.0, -20.0, 0.0, 0.0]), np.radians([60.0, -30.0, 70.0, 0.0])
    assert pose_violations(scene, np.array([inside, outside])).tolist() == [0, 2]
    assert pose_violations(_free(), np.array([outside]))[0] == 0


# ------------------------------------------------------------------ search, export, planner


def test_a_search_with_limits_moves_designs_to_joint_limit() -> None:
    scene = load_scene("example1")
    # the initial design coils joint 3 to -292 deg (and succeeds): per joint, room for it
    pairs = ((-150.0, 150.0), (-150.0, 150.0), (-300.0, 150.0), (-150.0, 150.0), (-150.0, 150.0))
    limited = _with_limits(scene, pairs)
    result = heuristic_search(limited, SearchSettings(budget=40), progress=False)
    records = [r for r in result.records if len(r.design) == 5]  # not the added-link design
    designs = [r.design for r in records]
    outcomes = [r.evaluation.outcome for r in records]
    free = [e.outcome for e in evaluate_designs(scene, designs)]
    moved = [(b, a) for b, a in zip(free, outcomes, strict=True) if a != b]
    assert moved
    assert all(a is Outcome.JOINT_LIMIT for _, a in moved)
    assert outcomes.count(Outcome.JOINT_LIMIT) >= 3
    assert Outcome.SUCCESS in outcomes
    slow = evaluate_designs(limited, designs[:4], engine="pymunk")
    assert [(e.outcome, e.steps) for e in slow] == [
        (r.evaluation.outcome, r.evaluation.steps) for r in records[:4]
    ]


def test_urdf_takes_the_scenes_limits() -> None:
    scene = _with_limits(load_scene("example1"), ((-150.0, 150.0),))
    text = scene_urdf(scene, (100.0, 0.0, 75.0, 60.0, 50.0))
    assert "joint limits: the scene's joint_limits_deg" in text
    lower = [float(x) for x in re.findall(r'<limit lower="([^"]+)"', text)]
    upper = [float(x) for x in re.findall(r'<limit lower="[^"]+" upper="([^"]+)"', text)]
    np.testing.assert_allclose(lower, [-5 * math.pi / 6] * 4)
    np.testing.assert_allclose(upper, [5 * math.pi / 6] * 4)


@pytest.mark.slow
def test_planner_keeps_to_the_scenes_limits() -> None:
    scene = load_scene("example1")
    free = plan(scene, time_limit=60.0, seed=0, max_samples=4000)
    assert free.found
    assert np.degrees(np.abs(free.path)).max() > 150.0  # without limits it turns a joint past
    limited = _with_limits(scene, ((-100.0, 100.0),))
    got = plan(limited, time_limit=60.0, seed=0, max_samples=4000)
    assert got.found
    assert np.degrees(np.abs(got.path)).max() <= 100.0


def test_cli_search_and_export_take_joint_limits(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    db = tmp_path / "runs.sqlite"
    base = ["search", "example1", "--budget", "2", "--workers", "1", "--db", str(db), "--quiet"]
    assert main([*base, "--joint-limits-deg", "-150", "150"]) == 0
    result = load_result(db)
    assert result.records[0].evaluation.outcome is Outcome.JOINT_LIMIT
    capsys.readouterr()
    # the start pose (joint 1 at -30 deg) outside: a one-line error naming the flag
    assert main([*base, "--joint-limits-deg", "-20", "20"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert "joint 1 is at -30 deg, outside --joint-limits-deg [-20, 20]" in err[0]
    urdf = tmp_path / "arm.urdf"
    design = ["--design", "100,110,75,60,50", "--format", "urdf", "--out", str(urdf)]
    assert main(["export", str(db), *design]) == 2  # the run's scene had limits: say so
    assert "not the scene run" in capsys.readouterr().err
    assert main(["export", str(db), *design, "--joint-limits-deg", "-150", "150"]) == 0
    lower = [float(x) for x in re.findall(r'<limit lower="([^"]+)"', urdf.read_text())]
    np.testing.assert_allclose(lower, [-5 * math.pi / 6] * 5)
