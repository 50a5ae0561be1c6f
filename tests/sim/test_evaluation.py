"""The test trajectory's per-step pieces against the scene's own definitions."""

from __future__ import annotations

import numpy as np

from armbox_gym.core.controller import repelling_speed
from armbox_gym.scene.library import load_scene
from armbox_gym.sim.evaluation import evaluate_design
from armbox_gym.sim.task import TestTrajectory


def test_repelling_velocities_are_eqs_23_24_of_each_points_wall() -> None:
    """Along example1's trajectory, Lambda_dot of every obstacle-avoidance point is
    K_j(d) * u_j of the wall pymunk says is nearest, from the scene's Field of that wall."""
    scene = load_scene("example1")
    task = TestTrajectory.from_scene(scene, scene.initial_design)
    checked = 0
    while not task.done:
        lam, active = task.repelling_velocities()
        c = task.clearance
        for p in range(len(c.distance)):
            if (
                c.wall[p] < 0
                or c.distance[p] > scene.d_abort + scene.walls[c.wall[p]].field.thickness
            ):
                assert not active[p]
                np.testing.assert_array_equal(lam[p], 0.0)
                continue
            f = scene.walls[c.wall[p]].field
            k = repelling_speed(
                c.distance[p], f.thickness, f.strength, f.exponent, scene.d_abort, scene.ee_speed
            )
            np.testing.assert_allclose(
                lam[p], k * f.direction(c.tangent[p], c.normal[p]), atol=1e-12
            )
            assert active[p]
            checked += 1
        task.step(task.baseline_velocity())
    assert checked > 20  # the trajectory really goes through repelling fields


def test_recorded_trajectory_is_consistent_with_the_measures() -> None:
    """R02 and S02 recomputed from the recorded angles and event steps (eq. 27)."""
    scene = load_scene("unibody")
    ev = evaluate_design(scene, scene.initial_design, record=True)
    tr = ev.trajectory
    assert tr is not None
    assert ev.completed
    assert ev.steps == ev.t2 - ev.t0
    r02 = np.abs(np.diff(tr.angles[ev.t0 : ev.t2 + 1], axis=0)).sum()
    assert np.isclose(ev.joint_displacement, r02)
    assert np.isclose(ev.coar, tr.coar[ev.t0 : ev.t2].mean())
    kinds = [e[1] for e in tr.events]
    assert kinds.index("t0") < kinds.index("t1") < kinds.index("t2")
    # the end effector ends on the last subgoal
    assert np.linalg.norm(tr.points[-1, -1] - scene.target.subgoals()[-1]) <= scene.goal_radius


def test_evaluations_compare_nan_measures_as_equal_and_hash_alike():
    """An evaluation sent to another process (or computed twice) equals itself: its NaN
    measures are new float objects there, and NaN != NaN."""
    import dataclasses
    import pickle

    from armbox_gym.core.types import Evaluation, Outcome

    crash = Evaluation((100.0, 50.0), Outcome.CRASH, 12, message="crash at joint 3")
    copy = pickle.loads(pickle.dumps(crash))
    assert copy.coar is not crash.coar  # two different NaN objects
    assert copy == crash
    assert hash(copy) == hash(crash)
    assert len({crash, copy}) == 1
    for f in dataclasses.fields(Evaluation):
        if not f.compare:
            continue
        value = getattr(crash, f.name)
        other = {int: 1, float: 1.5, str: "x", type(None): 3}.get(type(value))
        if f.name == "outcome":
            other = Outcome.SUCCESS
        elif f.name == "lengths":
            other = (1.0,)
        assert dataclasses.replace(crash, **{f.name: other}) != crash, f.name


def test_public_evaluation_functions_share_one_path() -> None:
    """The four public functions call the private _evaluate (or its cache) and never each other."""
    import ast
    import inspect

    from armbox_gym.sim import evaluation

    public = (
        "evaluate_design",
        "evaluate_designs",
        "evaluate_design_cached",
        "evaluate_designs_cached",
    )
    for name in public:
        tree = ast.parse(inspect.getsource(getattr(evaluation, name)))
        called = {
            node.func.id
            for node in ast.walk(tree)
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
        }
        assert not called & set(public), name
        assert called & {"_evaluate", "_evaluate_cached"}, name


def test_one_design_object_in_every_lane_evaluates_as_distinct_equal_designs() -> None:
    """evaluate_variants' check of one design object given for every lane (checked once, the
    set-up's batches) against the same design given as a distinct object per lane."""
    import dataclasses

    from armbox_gym.sim.evaluation import evaluate_variants, scene_variants

    scene = load_scene("example1")
    weak = scene.replace(fields=dataclasses.replace(scene.fields, strength=0.05))
    variants, reach = scene_variants(scene, [scene, scene, weak])
    reach[1] = 1e4  # variant 1 needs more reach than the design has: unreachable
    design = tuple(scene.initial_design)
    rng = np.random.default_rng(1)
    angles = np.asarray(scene.initial_angles) + rng.normal(0.0, 0.05, (6, len(design)))
    index = [0, 1, 2, 2, 1, 0]
    one = evaluate_variants(scene, variants, reach, [design] * 6, angles, index, threads=1)
    each = [tuple(list(design)) for _ in range(6)]
    assert len({id(d) for d in each}) == 6
    distinct = evaluate_variants(scene, variants, reach, each, angles, index, threads=1)
    assert one == distinct
    assert [e.outcome.value for e in one].count("unreachable") == 2
    assert {e.outcome.value for e in one} - {"unreachable"}  # the others simulated
