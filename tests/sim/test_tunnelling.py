"""A step is checked as a sweep: no tunnelling through walls, and links across walls are crashes.

Constructed steps in example1 (a fast crossing, a grazing pass just inside and just outside
d_ABORT, a sweep past a wall's end), checked against closed forms of ``core.geometry``; the
ArmBox-v0 repro of the issue and a soak of random full-range actions over the shipped scenes; and a
link lying across a wall: a crash by default, a minor hit with ``link_crossing = "minor_hit"``.
"""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
import tomllib

import armbox_gym  # noqa: F401  (registers the envs)
from armbox_gym.core.geometry import point_in_polygon, segment_distance
from armbox_gym.core.types import Outcome
from armbox_gym.envs.policies import NullSpacePolicy
from armbox_gym.scene.library import list_scenes, load_scene
from armbox_gym.scene.toml_io import parse_scene, scene_to_toml
from armbox_gym.sim.evaluation import evaluate_design
from armbox_gym.sim.task import TestTrajectory
from tests.support.scenes import post_scene

# ------------------------------------------------------------------ constructed steps

BASE = np.array([-110.0, 100.0])
"""example1's arm base; its ledge is the rectangle x 200..250, y 107..113 (tip at x = 200)."""


def _task(lengths: tuple[float, ...], angles: tuple[float, ...]) -> TestTrajectory:
    """A task in example1 posed at ``angles`` (relative, rad), any joint speed allowed."""
    scene = load_scene("example1")
    return TestTrajectory.from_scene(scene, lengths, angles, max_joint_speed=10.0)


def _distance_to_walls(task: TestTrajectory, a: np.ndarray, b: np.ndarray) -> float:
    """Closed-form least distance of segment a-b to the scene's walls (centre lines), cm."""
    return min(segment_distance(a, b, w.a, w.b) for w in task.scene.walls)


def test_fast_crossing_is_a_crash() -> None:
    """One step carries the end effector through the ledge (bottom wall y=107, top y=113)."""
    length = 335.0
    start, end = 0.0, math.asin(20.0 / length)  # end effector (225, 100) -> (224.4, 120)
    task = _task((length,), (start,))
    old = task.end_effector.copy()
    report = task.step(np.array([end - start]))
    new = task.end_effector.copy()
    # the construction: both ends clear of d_ABORT, the chord through the ledge
    assert _distance_to_walls(task, old, old) > task.scene.d_abort + 2.0
    assert _distance_to_walls(task, new, new) > task.scene.d_abort + 2.0
    assert _distance_to_walls(task, old, new) == 0.0
    assert report.outcome is Outcome.CRASH
    assert report.crashed
    assert "end effector passed through wall" in task.message
    assert "ledge" in task.message


def _grazing_step(gap: float) -> tuple[TestTrajectory, np.ndarray, np.ndarray, object]:
    """A single link whose end effector's chord passes ``gap`` cm short of the ledge's tip.

    The chord is perpendicular to the ray from the base through the tip corner (200, 107), its
    middle ``gap`` cm short of the corner; its ends are 15 cm to either side, so farther away.
    """
    corner = np.array([200.0, 107.0])
    ray = corner - BASE
    heading = math.atan2(ray[1], ray[0])
    half = math.atan2(15.0, float(np.hypot(*ray)) - gap)
    length = (float(np.hypot(*ray)) - gap) / math.cos(half)
    task = _task((length,), (heading - half,))
    old = task.end_effector.copy()
    report = task.step(np.array([2.0 * half]))
    return task, old, task.end_effector.copy(), report


def test_grazing_pass_within_d_abort_is_a_crash() -> None:
    task, old, new, report = _grazing_step(3.0)
    d_abort = task.scene.d_abort
    assert _distance_to_walls(task, old, old) > d_abort + 5.0
    assert _distance_to_walls(task, new, new) > d_abort + 5.0
    assert _distance_to_walls(task, old, new) == pytest.approx(3.0, abs=0.05)  # < d_abort = 4
    assert report.outcome is Outcome.CRASH
    assert "end effector passed within d_ABORT of wall" in task.message


def test_grazing_pass_just_outside_d_abort_is_no_crash() -> None:
    task, old, new, report = _grazing_step(4.2)
    assert _distance_to_walls(task, old, new) > task.scene.d_abort
    assert report.outcome is None
    assert not report.crashed
    assert not report.minor_hit  # the link stays short of the tip, on either pose and between


def test_sweep_past_a_wall_end_is_a_minor_hit() -> None:
    """Two links swing from under the ledge to above it, past its tip, touching neither pose.

    Joint 1 (not an obstacle-avoidance point) goes (225, 100) -> (224.4, 120); link 2 points
    back left, so the end effector passes 15 cm clear of the tip (200, 107..113). Both links
    sweep across the tip's corners: a contact, counted as a minor hit, not a crash.
    """
    long, back = 335.0, 40.0
    start, end = 0.0, math.asin(20.0 / long)
    task = _task((long, back), (start, math.pi))
    old = task.points.copy()
    report = task.step(np.array([end - start, 0.0]))
    new = task.points.copy()
    reach = task.scene.link_radius
    for i in range(2):  # neither pose touches: the contact is in between
        assert _distance_to_walls(task, old[i], old[i + 1]) > reach + 2.0
        assert _distance_to_walls(task, new[i], new[i + 1]) > reach + 2.0
    assert _distance_to_walls(task, old[2], new[2]) > task.scene.d_abort + 5.0
    tip = np.array([[200.0, 107.0], [250.0, 107.0], [250.0, 113.0], [200.0, 113.0]])
    quad = np.array([old[1], old[2], new[2], new[1]])
    assert point_in_polygon(tip[0, 0], tip[0, 1], quad)
    assert report.outcome is None
    assert report.minor_hit
    assert report.penetration == pytest.approx(reach)
    assert task.minor_hits == task.contact_steps == 1
    assert task.events[-1][1] == "minor_hit"
    assert "swept across an end of wall" in task.events[-1][2]


# ------------------------------------------------------------------ ArmBox-v0


def test_issue_repro_full_range_step_through_the_ceiling_is_a_crash() -> None:
    env = gym.make("ArmBox-v0", angle_noise=0.0)  # the issue's repro: the nominal start
    obs, _ = env.reset(seed=0)
    policy = NullSpacePolicy(env)
    for _ in range(60):
        obs, _, terminated, truncated, _ = env.step(policy.predict(obs)[0])
        assert not terminated
        assert not truncated
    task = env.unwrapped.task  # type: ignore[attr-defined]
    before = task.end_effector.copy()
    _, _, terminated, _, _ = env.step(np.ones(5))
    task = env.unwrapped.task  # type: ignore[attr-defined]  # read after the step: in step
    after = task.end_effector.copy()
    assert before[1] < 200.0 < after[1]  # through the ceiling at y = 200
    assert terminated
    assert task.outcome is Outcome.CRASH
    assert "end effector passed through wall" in task.message
    env.close()


def _boxes_meet(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray) -> bool:
    """Whether the bounding boxes of segments a-b and c-d overlap (else they cannot cross)."""
    return bool(
        min(a[0], b[0]) <= max(c[0], d[0])
        and min(c[0], d[0]) <= max(a[0], b[0])
        and min(a[1], b[1]) <= max(c[1], d[1])
        and min(c[1], d[1]) <= max(a[1], b[1])
    )


@pytest.mark.parametrize("name", list_scenes())
def test_soak_no_point_ends_beyond_a_wall_without_a_crash(name: str) -> None:
    """Random full-range actions: any tested point whose chord crosses a wall is a crash.

    Each episode follows the baseline (``NullSpacePolicy``) for a random number of steps, to
    get the arm into the enclosure, then takes random full-range actions until it ends. The
    crossing is computed here with ``core.geometry`` (zero distance between a point's chord
    and a wall's centre line), independently of the sweep kernels.
    """
    env = gym.make("ArmBox-v0", scene=name)
    policy = NullSpacePolicy(env)
    rng = np.random.default_rng(1234)
    obs, _ = env.reset(seed=7)
    shape = env.action_space.shape
    crossings = random_steps = 0
    lead = int(rng.integers(0, 80))
    while random_steps < 700:
        task = env.unwrapped.task  # type: ignore[attr-defined]
        old = task.points.copy()
        if task.steps < lead:
            action = policy.predict(obs)[0]
        else:
            action = rng.choice([-1.0, 1.0], size=shape) * rng.uniform(0.3, 1.0, size=shape)
            random_steps += 1
        obs, _, terminated, truncated, _ = env.step(action.astype(env.action_space.dtype))
        task = env.unwrapped.task  # type: ignore[attr-defined]  # read after the step: in step
        new = task.points.copy()
        if task.outcome is not Outcome.SINGULAR:
            crossed = any(
                segment_distance(old[k], new[k], w.a, w.b) == 0.0
                for k in range(min(2, len(old) - 1), len(old))
                for w in task.scene.walls
                if _boxes_meet(old[k], new[k], w.a, w.b)  # only a shortcut
            )
            if crossed:
                crossings += 1
                assert task.outcome is Outcome.CRASH, (name, task.steps, task.message)
        if terminated or truncated:
            obs, _ = env.reset()
            lead = int(rng.integers(0, 80))
    env.close()
    # figure7 has no enclosure to cross; open_box (the RL ladder's easy rung) has far walls and
    # slow joints (0.1 rad/step), so its random steps crash at d_abort before a chord crosses
    if name not in ("figure7", "open_box"):
        assert crossings > 0  # the soak does exercise fast crossings


# ------------------------------------------------------------------ a link across a wall


def test_link_across_a_wall_is_a_crash_by_default() -> None:
    scene = post_scene(None)
    assert scene.link_crossing == "crash"
    ev = evaluate_design(scene, scene.initial_design)
    assert ev.outcome is Outcome.CRASH
    assert ev.message == "link 1 crosses wall 8 (post)"
    assert ev.max_penetration == pytest.approx(scene.link_radius)
    assert ev.contact_steps == ev.minor_hits + 1 >= 1


def test_link_across_a_wall_is_a_minor_hit_with_the_option() -> None:
    scene = post_scene("minor_hit")
    ev = evaluate_design(scene, scene.initial_design)
    assert ev.outcome is Outcome.MINOR_HIT
    assert ev.minor_hits == ev.contact_steps > 20
    assert ev.max_penetration == pytest.approx(scene.link_radius)  # centre lines crossed
    # the option survives writing and reading the scene, and changes its identity
    back = parse_scene(tomllib.loads(scene_to_toml(scene)))
    assert back.link_crossing == "minor_hit"
    assert back.source_hash == scene.source_hash
    assert post_scene(None).source_hash != scene.source_hash


def test_shipped_scenes_keep_their_identity_without_the_key() -> None:
    """The default ``link_crossing`` is not part of the hash: no stored run goes stale."""
    for name in list_scenes():
        scene = load_scene(name)
        if scene.link_crossing != "crash":  # example1_fitted sets it (the fit chose it)
            assert f'link_crossing = "{scene.link_crossing}"' in scene_to_toml(scene)
            continue
        assert "link_crossing" not in scene_to_toml(scene)
    assert load_scene("example1").link_crossing == "crash"
    # example1's hash from before the option existed
    expected = "a77ecf211dc872aa16f1b9d68261f3dc2d12b5786b86dc3650a7648ad7d9c050"
    assert load_scene("example1").source_hash == expected
