"""The compiled kernels' public module, the field tables, and the layering rules around them."""

from __future__ import annotations

import math
import pickle
from pathlib import Path

import numpy as np
import pytest

import armbox_gym
from armbox_gym.core import kernels
from armbox_gym.core.controller import (
    NullSpaceController,
    ObstacleState,
    field_tables,
    repelling_weights,
)
from armbox_gym.scene.library import load_scene
from armbox_gym.sim import evaluation
from armbox_gym.sim.task import TestTrajectory
from armbox_gym.sim.world import World

PACKAGE = Path(armbox_gym.__file__).parent


def test_every_kernel_is_public_and_documented() -> None:
    for name in kernels.__all__:
        obj = getattr(kernels, name)
        if callable(obj):
            assert not name.startswith("_")
            doc = obj.__doc__ or ""
            assert "eq" in doc.lower() or "Args" in doc, name
            assert "(" in doc, name  # shapes


# The layering (no private name across folders, core without pymunk, gymnasium or the scene)
# is tests/house/test_layers.py's, through the import-linter contracts.


def test_field_tables_have_the_sentinel_row_and_the_scene_weights() -> None:
    scene = load_scene("example1")
    walls = scene.walls
    t = field_tables(
        [w.field.thickness for w in walls],
        [w.field.strength for w in walls],
        [math.radians(w.field.angle_deg) for w in walls],
        [w.field.exponent for w in walls],
    )
    assert all(a.shape == (len(walls) + 1,) for a in t)
    assert (t.thickness[-1], t.strength[-1], t.exponent[-1]) == (1.0, 0.0, 1.0)
    assert (t.w_tangent[-1], t.w_normal[-1]) == (0.0, 0.0)
    for j, w in enumerate(walls):  # bit for bit the scene's own Field.weights
        assert (t.w_tangent[j], t.w_normal[j]) == w.field.weights
        assert t.thickness[j] == w.field.thickness
    world = World(scene, scene.initial_design)
    for a, b in zip(world.fields, t, strict=True):
        np.testing.assert_array_equal(a, b)
    with pytest.raises(ValueError, match="one entry per wall"):
        field_tables([1.0, 2.0], [0.5], [0.0], [1.0])


def test_repel_walls_equals_repel_with_each_points_own_field() -> None:
    """The per-wall fast path and the per-point API give the same Lambda, bit for bit."""
    rng = np.random.default_rng(0)
    n_walls, N = 4, 7
    angles = np.array([0.0, math.pi / 4, -math.pi / 4, math.pi / 2])
    tables = field_tables(
        rng.uniform(10, 40, n_walls), rng.uniform(0.2, 1, n_walls), angles, [1.0, 2.0, 0.5, 1.0]
    )
    wall = rng.integers(-1, n_walls, N)
    distance = np.where(wall < 0, np.inf, rng.uniform(0.0, 45.0, N))
    normal = rng.normal(size=(N, 2))
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    tangent = np.stack([-normal[:, 1], normal[:, 0]], axis=1)
    ctrl = NullSpaceController(np.full(N + 2, 30.0), 2.0, 5.0)
    lam = np.empty((N, 2))
    active = np.empty(N, dtype=bool)
    depth = ctrl.repel_walls(distance, wall, normal, tangent, tables, lam, active)
    state = ObstacleState(
        distance=distance,
        normal=normal,
        tangent=tangent,
        thickness=tables.thickness[wall],
        strength=tables.strength[wall],
        angle=np.append(angles, 0.0)[wall],
        exponent=tables.exponent[wall],
    )
    lam2, active2 = ctrl.repel(state)
    np.testing.assert_array_equal(active, active2)
    np.testing.assert_array_equal(lam, lam2)
    assert active.any()
    assert not active[wall < 0].any()
    inside = active
    expected = np.sum(
        1.0 - np.clip((distance[inside] - 2.0) / tables.thickness[wall][inside], 0, 1)
    )
    assert math.isclose(depth, expected, rel_tol=1e-12)
    w_t, w_n = repelling_weights(angles)
    np.testing.assert_array_equal(tables.w_tangent[:-1], w_t)
    np.testing.assert_array_equal(tables.w_normal[:-1], w_n)


def test_world_pickles_with_its_pose() -> None:
    scene = load_scene("example1")
    world = World(scene, (100.0, 0.0, 110.0, 75.0, 110.0))
    pts = np.array([[-60.0, 100.0], [40, 100], [40, 100], [150, 110], [225, 110], [300, 100]])
    world.set_pose(pts)
    copy = pickle.loads(pickle.dumps(world))
    assert copy.scene == scene
    np.testing.assert_array_equal(copy.lengths, world.lengths)
    np.testing.assert_array_equal(copy.link_contacts(), world.link_contacts())
    q = np.array([[250.0, 100.0], [10.0, 10.0]])
    np.testing.assert_array_equal(copy.clearance(q).distance, world.clearance(q).distance)
    for a, b in zip(copy.fields, world.fields, strict=True):
        np.testing.assert_array_equal(a, b)


def test_task_is_handed_its_world() -> None:
    scene = load_scene("figure7")
    design = tuple(scene.initial_design)
    world = World(scene, np.ones(len(design)))
    task = TestTrajectory(world, design)
    assert task.world is world
    assert task.scene is scene
    with pytest.raises(ValueError, match="4 non-zero"):
        TestTrajectory(world, (50.0, 0.0, 40.0, 40.0, 40.0))
    with pytest.raises(TypeError, match="from_scene"):
        TestTrajectory(scene, design)  # type: ignore[arg-type]
    built = TestTrajectory.from_scene(scene, (50.0, 0.0, 40.0, 40.0, 40.0))
    assert built.world.n_links == 4
    built = TestTrajectory.from_scene(scene, design)
    while not task.done:
        task.step(task.baseline_velocity())
    while not built.done:
        built.step(built.baseline_velocity())
    assert task.result() == built.result()
    assert task.result() == evaluation.evaluate_design(scene, design)


def test_clear_caches_empties_every_cache() -> None:
    scene = load_scene("figure7")
    first = evaluation.evaluate_design_cached(scene, scene.initial_design)
    assert evaluation.design_max_manipulability.cache_info().currsize > 0
    evaluation.clear_caches()
    assert evaluation.design_max_manipulability.cache_info().currsize == 0
    assert evaluation._CACHE == {}
    assert evaluation._WORLDS == {}
    assert evaluation.evaluate_design_cached(scene, scene.initial_design) == first
