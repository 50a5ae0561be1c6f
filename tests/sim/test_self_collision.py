"""Self-collision (beyond the paper): two non-neighbour links touching or crossing end a run.

Checked against a plain reference written here: the distance between two segments in closed
form (the intersection of their lines solved for both parameters; otherwise the least of the
four end-to-segment projections), a pose's colliding pairs from it, and a step's sweep sampled
densely along the chords. Then every path that steps an arm: the compiled evaluator against the
pymunk reference, ArmBox-v0, the native vector env against SyncVectorEnv, scene and reset
start-pose checks, and the set-up's start-pose filter.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
import tomllib

import armbox_gym  # noqa: F401  (registers the envs)
from agents.setup.objective import pose_violations
from armbox_gym import NullSpacePolicy
from armbox_gym.core.geometry import self_colliding_pair
from armbox_gym.core.kinematics import forward_kinematics
from armbox_gym.core.sweep import self_collision_kernel
from armbox_gym.core.types import Outcome
from armbox_gym.envs.vector import ArmBoxVectorEnv
from armbox_gym.scene.library import load_scene
from armbox_gym.scene.toml_io import parse_scene
from armbox_gym.scene.validation import SceneError
from armbox_gym.sim.evaluation import evaluate_design
from armbox_gym.sim.task import TestTrajectory


def _point_seg(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    ab = b - a
    den = float(ab @ ab)
    t = 0.0 if den == 0.0 else min(max(float((p - a) @ ab) / den, 0.0), 1.0)
    return float(np.linalg.norm(p - (a + t * ab)))


def _seg_seg(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray) -> float:
    """Closed form: 0 if a + s (b - a) = c + t (d - c) for s, t in [0, 1], else the ends' least."""
    r, q = b - a, d - c
    den = r[0] * q[1] - r[1] * q[0]
    if den != 0.0:
        w = c - a
        s = (w[0] * q[1] - w[1] * q[0]) / den
        t = (w[0] * r[1] - w[1] * r[0]) / den
        if 0.0 <= s <= 1.0 and 0.0 <= t <= 1.0:
            return 0.0
    return min(_point_seg(a, c, d), _point_seg(b, c, d), _point_seg(c, a, b), _point_seg(d, a, b))


def _pairs(pts: np.ndarray) -> list[tuple[int, int, float]]:
    n = len(pts) - 1
    return [
        (i, j, _seg_seg(pts[i], pts[i + 1], pts[j], pts[j + 1]))
        for i in range(n)
        for j in range(i + 2, n)
    ]


def _first_colliding(pts: np.ndarray, radius: float) -> tuple[int, int] | None:
    for i, j, d in _pairs(pts):
        if d < 2.0 * radius or d == 0.0:
            return i, j
    return None


def _point_seg_many(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ab = b - a
    den = np.sum(ab * ab, axis=-1)
    t = np.clip(np.sum((p - a) * ab, axis=-1) / np.where(den == 0.0, 1.0, den), 0.0, 1.0)
    return np.hypot(*np.moveaxis(p - (a + t[..., None] * ab), -1, 0))


def _min_over_sweep(old: np.ndarray, new: np.ndarray, samples: int = 2000) -> float:
    """The least pair distance over ``samples + 1`` poses along the chords (the same closed
    form as :func:`_seg_seg`, over arrays)."""
    t = np.linspace(0.0, 1.0, samples + 1)[:, None, None]
    pts = old + t * (new - old)
    n = len(old) - 1
    i, j = np.array([(i, j) for i in range(n) for j in range(i + 2, n)]).T
    a, b, c, d = pts[:, i], pts[:, i + 1], pts[:, j], pts[:, j + 1]
    r, q, w = b - a, d - c, c - a
    den = r[..., 0] * q[..., 1] - r[..., 1] * q[..., 0]
    safe = np.where(den == 0.0, 1.0, den)
    s_ = (w[..., 0] * q[..., 1] - w[..., 1] * q[..., 0]) / safe
    t_ = (w[..., 0] * r[..., 1] - w[..., 1] * r[..., 0]) / safe
    cross = (den != 0.0) & (s_ >= 0) & (s_ <= 1) & (t_ >= 0) & (t_ <= 1)
    ends = np.minimum(
        np.minimum(_point_seg_many(a, c, d), _point_seg_many(b, c, d)),
        np.minimum(_point_seg_many(c, a, b), _point_seg_many(d, a, b)),
    )
    return float(np.where(cross, 0.0, ends).min())


def test_reference_segment_distance_on_hand_cases() -> None:
    z = np.array
    assert _seg_seg(z([0.0, 0]), z([2.0, 2]), z([0.0, 2]), z([2.0, 0])) == 0.0  # an X
    assert _seg_seg(z([0.0, 0]), z([4.0, 0]), z([1.0, 3]), z([3.0, 3])) == 3.0  # parallel
    assert math.isclose(_seg_seg(z([0.0, 0]), z([1.0, 0]), z([4.0, 4]), z([5.0, 9])), 5.0)


def test_pose_rule_matches_the_plain_reference_on_random_poses() -> None:
    rng = np.random.default_rng(0)
    seen = 0
    for _ in range(400):
        n = int(rng.integers(3, 8))
        lengths = rng.uniform(5.0, 40.0, n)
        angles = rng.uniform(-math.pi, math.pi, n)
        pts = forward_kinematics(lengths, angles, (0.0, 0.0))
        radius = float(rng.uniform(0.0, 4.0))
        want = _first_colliding(pts, radius)
        assert self_colliding_pair(pts, radius) == want
        seen += want is not None
    assert 40 < seen < 360  # both answers are exercised


def test_swept_kernel_catches_every_crossing_and_reports_only_real_contact() -> None:
    rng = np.random.default_rng(1)
    caught = 0
    for _ in range(300):
        n = int(rng.integers(3, 7))
        lengths = rng.uniform(10.0, 40.0, n)
        angles = rng.uniform(-math.pi, math.pi, n)
        step = rng.normal(0.0, 0.25, n)
        old = forward_kinematics(lengths, angles, (0.0, 0.0))
        new = forward_kinematics(lengths, angles + step, (0.0, 0.0))
        radius = float(rng.uniform(0.5, 3.0))
        if _first_colliding(old, radius) is not None:
            continue  # a step starts from a clear pose
        i, j = self_collision_kernel(old, new, radius)
        chord = float(np.max(np.hypot(*(new - old).T)))
        slack = 2.0 * chord / 2000  # how far a pair's distance moves between dense samples
        least = _min_over_sweep(old, new)
        if least + slack < radius:  # a crossing, or a touch deeper than one radius
            assert i >= 0, (least, radius)
        if _first_colliding(new, radius) is not None:  # the end pose is always checked
            assert i >= 0
        if i >= 0:
            caught += 1
            assert i + 2 <= j
            assert least < 2.0 * radius + slack  # what it reports did happen
        else:
            assert least + slack >= radius
    assert caught > 20


def test_a_fast_pass_through_between_two_clear_poses_is_caught() -> None:
    # link 3 swings through link 1 in one step: both end poses are clear, the sweep is not
    old = np.array([[0.0, 0.0], [30.0, 0.0], [30.0, 10.0], [10.0, 5.0]])  # 5 cm above link 1
    new = np.array([[0.0, 0.0], [30.0, 0.0], [30.0, 10.0], [50.0, -5.0]])  # 8 cm from its end
    assert _first_colliding(old, 1.0) is None
    assert _first_colliding(new, 1.0) is None
    assert self_collision_kernel(old, new, 1.0) == (0, 2)


def _coiling_scene(mode: str) -> object:
    return load_scene("example1").replace(self_collision=mode)


def test_compiled_and_reference_agree_and_the_reference_pose_shows_the_contact() -> None:
    scene = _coiling_scene("crash")
    design = scene.initial_design
    fast = evaluate_design(scene, design)
    slow = evaluate_design(scene, design, engine="pymunk")
    assert fast.outcome is Outcome.SELF_COLLISION
    assert (slow.outcome, slow.steps, slow.message) == (fast.outcome, fast.steps, fast.message)
    assert fast.outcome.crashed
    assert not fast.outcome.completed
    # the same arm with the rule off, recorded: the reported step does bring the pair together
    task = TestTrajectory.from_scene(_coiling_scene("ignore"), design)
    old = task.points.copy()
    for _ in range(fast.steps):
        old = task.points.copy()
        task.step(task.baseline_velocity())
    i, j = (int(k) - 1 for k in fast.message.split()[1:4:2])
    dense = min(
        _seg_seg(*(old + (k / 500) * (task.points - old))[[i, i + 1, j, j + 1]]) for k in range(501)
    )
    assert dense < 2.0 * scene.link_radius + 1e-6
    assert evaluate_design(_coiling_scene("ignore"), design).outcome.completed


def test_arm_box_env_ends_with_self_collision_and_checks_reset_angles() -> None:
    env = gym.make("ArmBox-v0", scene=_coiling_scene("crash"), angle_noise=0.0)
    policy = NullSpacePolicy(env)
    obs, _ = env.reset(seed=0)
    for _ in range(400):
        obs, reward, terminated, _, info = env.step(policy.predict(obs)[0])
        if terminated:
            break
    assert info["outcome"] == "self_collision"
    assert reward < 0.0  # the crash term
    coil = [0.0, 3.0, 3.0, 0.0, 0.0]  # links 1 and 3 folded onto each other
    with pytest.raises(ValueError, match="links 1 and 3"):
        env.reset(options={"angles": coil})
    free = gym.make("ArmBox-v0", scene=_coiling_scene("ignore"), angle_noise=0.0)
    free.reset(options={"angles": coil})  # the paper's model allows it


def test_native_vector_env_equals_sync_vector_env_through_a_self_collision() -> None:
    n = 2
    kwargs = {"scene": _coiling_scene("crash"), "angle_noise": 0.02}
    native = ArmBoxVectorEnv(n, **kwargs)
    ref = gym.vector.SyncVectorEnv([lambda: gym.make("ArmBox-v0", **kwargs) for _ in range(n)])
    policy = NullSpacePolicy(ref)
    got, want = native.reset(seed=3), ref.reset(seed=3)
    np.testing.assert_array_equal(got[0], want[0])
    ended = []
    for t in range(60):
        actions = policy.predict(np.zeros((n, 1)))[0]
        got, want = native.step(actions), ref.step(actions)
        for g, w in zip(got[:4], want[:4], strict=True):
            np.testing.assert_array_equal(g, w, err_msg=f"step {t}")
        assert got[4]["outcome"].tolist() == want[4]["outcome"].tolist(), t
        ended += [o for o, d in zip(want[4]["outcome"], want[2], strict=True) if d]
    assert "self_collision" in ended


SCENE = """
name = "coil"
base = [0.0, 0.0]
initial_angles = {angles}
initial_design = [40.0, 40.0, 40.0, 40.0]
d_abort = 1.0
ee_speed = 2.0
goal_radius = 2.0
max_steps = 10
link_radius = 2.0
{extra}
[fields]
thickness = 10.0
strength = 0.5
angle_deg = 90.0
exponent = 1.0

[[primitive]]
kind = "ceiling"
name = "roof"
from = [-300.0, 300.0]
to = [300.0, 300.0]

[target]
path = [[-20.0, 150.0]]
"""


def _scene(angles: str, extra: str) -> object:
    return parse_scene(tomllib.loads(SCENE.format(angles=angles, extra=extra)), source="coil.toml")


def test_scene_start_pose_is_checked_unless_ignored() -> None:
    coil = "[0.0, 3.0, 3.0, 0.0]"
    with pytest.raises(SceneError, match="initial_angles: initial pose: links 1 and 3 collide"):
        _scene(coil, "")
    s = _scene(coil, 'self_collision = "ignore"')
    assert s.self_collision == "ignore"
    ok = _scene("[1.0, 0.2, 0.2, 0.2]", "")
    assert ok.self_collision == "crash"
    # the rule on or off are different scenes (different results: the stored runs say which)
    assert ok.content_hash() != ok.replace(self_collision="ignore").content_hash()
    with pytest.raises(SceneError, match="self_collision"):
        _scene("[1.0, 0.2, 0.2, 0.2]", 'self_collision = "x"')


def test_setup_rejects_self_colliding_start_poses() -> None:
    scene = _scene("[1.0, 0.2, 0.2, 0.2]", "")
    clear, coil = [1.0, 0.2, 0.2, 0.2], [1.0, 3.0, 3.0, 0.0]
    assert pose_violations(scene, np.array([clear, coil])).tolist()[0] == 0
    assert pose_violations(scene, np.array([coil]))[0] >= 1
    assert pose_violations(scene.replace(self_collision="ignore"), np.array([coil]))[0] == 0
