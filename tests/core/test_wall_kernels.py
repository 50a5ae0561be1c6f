"""The compiled nearest-wall query against pymunk's (the world's clearance), bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from armbox_gym.core.wall_kernels import nearest_wall_kernel, wall_normals
from armbox_gym.scene import list_scenes, load_scene
from armbox_gym.sim.world import World


def _kernel(world: World, pts: np.ndarray, only: int | None = None) -> tuple[np.ndarray, ...]:
    walls = world.scene.walls if only is None else [world.scene.walls[only]]
    a = np.array([w.a for w in walls])
    b = np.array([w.b for w in walls])
    t = np.array([w.tangent for w in walls])
    k = len(pts)
    out = (np.empty(k), np.empty((k, 2)), np.empty((k, 2)), np.empty(k, np.int64))
    radius, reach = world.wall_radius, world.max_distance
    nearest_wall_kernel(pts, a, b, wall_normals(a, b), t, radius, reach, *out)
    return out


@pytest.mark.parametrize("name", list_scenes())
def test_nearest_wall_equals_pymunks_point_query(name: str) -> None:
    scene = load_scene(name)
    world = World(scene, scene.initial_design)
    a = np.array([w.a for w in scene.walls])
    b = np.array([w.b for w in scene.walls])
    ends = np.vstack([a, b])
    rng = np.random.default_rng(7)
    pts = np.vstack(
        [rng.uniform(ends.min(0) - 30, ends.max(0) + 30, size=(5000, 2)), ends, (a + b) / 2]
    )
    ref = world.clearance(pts)
    dist, normal, tangent, wall = _kernel(world, pts)
    # The same distance to the last bit (inf where no wall is in range).
    assert np.array_equal(dist, ref.distance)
    # The wall differs only at exact ties, where both walls are at the same distance: the
    # point's nearest point is a corner they share (Chipmunk's tree order picks one of them).
    differ = np.flatnonzero(wall != ref.wall)
    assert differ.size < 0.1 * len(pts)
    for i in differ:
        mine = _kernel(world, pts[i : i + 1], only=int(wall[i]))[0][0]
        theirs = _kernel(world, pts[i : i + 1], only=int(ref.wall[i]))[0][0]
        assert mine == theirs == dist[i]
        corners_i = {tuple(a[wall[i]]), tuple(b[wall[i]])}
        corners_j = {tuple(a[ref.wall[i]]), tuple(b[ref.wall[i]])}
        assert corners_i & corners_j, f"{pts[i]}: walls {wall[i]}, {ref.wall[i]} share no corner"
    # Where the wall is the same, so are the normal and tangent, to the last bit.
    same = wall == ref.wall
    assert np.array_equal(normal[same], ref.normal[same])
    assert np.array_equal(tangent[same], ref.tangent[same])
