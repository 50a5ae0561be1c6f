"""The shipped scenes: they load, their initial designs succeed, and they discriminate designs."""

from __future__ import annotations

import numpy as np
import pytest

from agents.permutations import two_link_permutations
from armbox_gym.core.types import Outcome
from armbox_gym.scene.library import list_scenes, load_scene
from armbox_gym.sim.evaluation import evaluate_design

SHIPPED = list_scenes()


def test_the_expected_scenes_are_shipped():
    assert {"example1", "figure7", "unibody", "hyperredundant"} <= set(SHIPPED)


@pytest.fixture(scope="module", params=SHIPPED)
def shipped(request):
    """Each shipped scene."""
    return load_scene(request.param)


def test_initial_design_succeeds(shipped):
    ev = evaluate_design(shipped, shipped.initial_design)
    assert ev.outcome is Outcome.SUCCESS, ev.message
    assert ev.t0 is not None
    assert ev.t1 is not None
    assert ev.t2 is not None
    assert np.isfinite(ev.coar)


def test_initial_pose_is_outside(shipped):
    from armbox_gym.core.kinematics import forward_kinematics

    if shipped.name == "figure7":
        pytest.skip("figure7 has no enclosure to be outside of")
    pts = forward_kinematics(shipped.initial_design, shipped.initial_angles, shipped.base)
    assert np.all(pts[:, 0] < 0.0)


def test_evaluation_is_deterministic(shipped):
    a = evaluate_design(shipped, shipped.initial_design)
    b = evaluate_design(shipped, shipped.initial_design)
    assert a == b


def test_a_design_too_short_is_unreachable(shipped):
    n = len(shipped.initial_design)
    short = (shipped.reach_required() * 0.9 / n,) * n
    ev = evaluate_design(shipped, short)
    assert ev.outcome is Outcome.UNREACHABLE
    assert ev.steps == 0


@pytest.mark.parametrize("name", ["example1", "unibody"])
def test_some_first_permutations_succeed_and_some_fail(name):
    scene = load_scene(name)
    perms = two_link_permutations(scene.initial_design, 10.0)
    assert len(perms) == 20
    outcomes = [evaluate_design(scene, p).outcome for p in perms]
    n_success = sum(o is Outcome.SUCCESS for o in outcomes)
    n_failed = sum(not o.completed for o in outcomes)
    assert n_success >= 3, outcomes
    assert n_failed >= 3, outcomes


def test_hyperredundant_needs_its_ten_dof():
    scene = load_scene("hyperredundant")
    assert len(scene.initial_design) == 10
    assert evaluate_design(scene, scene.initial_design).outcome is Outcome.SUCCESS
    for reduced in [(80.0, 0.0) * 5, (0.0, 80.0) * 5, (100.0,) * 4 + (0.0,) * 6]:
        assert sum(reduced) == scene.total_length
        ev = evaluate_design(scene, reduced)
        assert ev.dof < 10
        assert ev.outcome is not Outcome.SUCCESS, (reduced, ev.outcome)
        assert not ev.completed, (reduced, ev.outcome)


def test_links_through_a_wall_never_succeed():
    scene = load_scene("example1")
    # Link 2 runs from outside (-23, 50) through the opening's lower stub (x = 0, y < 45) and
    # under the floor: the arm starts passing through a wall.
    angles = np.radians([-30.0, 0.0, 150.0, 60.0, 60.0])
    bad = scene.replace(initial_angles=angles)
    from armbox_gym.core.kinematics import forward_kinematics

    pts = forward_kinematics(bad.initial_design, bad.initial_angles, bad.base)
    (x0, y0), (x1, y1) = pts[1], pts[2]
    assert x0 < 0.0 < x1
    assert 0.0 < y0 + (y1 - y0) * (0.0 - x0) / (x1 - x0) < 45.0  # crosses the lower stub
    ev = evaluate_design(bad, bad.initial_design)
    assert ev.outcome is not Outcome.SUCCESS, ev
    assert not ev.completed, ev


def test_a_design_that_starts_inside_is_measured_from_step_zero() -> None:
    """A design whose initial pose already puts the end effector inside has t0 = 0 and finite
    measures when it completes (found by the Example 2 search: a 230 cm first link)."""
    scene = load_scene("unibody")
    design = (230.0, 80.0, 15.0, 30.0, 40.0)
    ev = evaluate_design(scene, design)
    assert ev.t0 == 0
    if ev.completed:
        assert np.isfinite([ev.coar, ev.joint_displacement, ev.manipulability]).all()
        assert ev.steps == ev.t2


def test_completed_designs_always_have_finite_measures() -> None:
    scene = load_scene("unibody")
    for design in [
        (230.0, 80.0, 15.0, 30.0, 40.0),
        (210.0, 70.0, 45.0, 50.0, 20.0),
        scene.initial_design,
    ]:
        ev = evaluate_design(scene, design)
        if ev.completed:
            assert None not in (ev.t0, ev.t1, ev.t2)
            assert np.isfinite([ev.coar, ev.joint_displacement, ev.manipulability]).all()


@pytest.mark.parametrize("name", ["example1", "unibody", "hyperredundant"])
def test_random_designs_never_raise_and_completed_ones_are_measured(name: str) -> None:
    """Any non-negative design (zeros remove DOF) ends in an outcome, never an exception."""
    from hypothesis import HealthCheck, given, settings
    from hypothesis import strategies as st

    scene = load_scene(name)
    n = len(scene.initial_design)
    total = sum(scene.initial_design)

    @settings(
        max_examples=25,
        deadline=None,
        derandomize=True,
        suppress_health_check=[HealthCheck.too_slow],
    )
    @given(st.lists(st.integers(0, 20), min_size=n, max_size=n).filter(any))
    def check(weights: list[int]) -> None:
        design = tuple(total * w / sum(weights) for w in weights)
        ev = evaluate_design(scene, design)
        assert isinstance(ev.outcome, Outcome)
        if ev.completed:
            assert None not in (ev.t0, ev.t1, ev.t2)
            assert np.isfinite([ev.coar, ev.joint_displacement, ev.manipulability]).all()
            assert 0.0 <= ev.manipulability <= 1.0 + 1e-9

    check()
