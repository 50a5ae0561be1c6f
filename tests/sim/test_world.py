"""Tests for armbox_gym.sim.world: pymunk queries against closed-form NumPy references."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pymunk
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from armbox_gym.core.geometry import point_segment_distance, segment_distance
from armbox_gym.scene.library import list_scenes, load_scene
from armbox_gym.sim.world import World
from tests.support.references import clearance_reference, link_contacts_reference, wall_ends


@pytest.fixture(scope="module")
def fig7() -> World:
    s = load_scene("figure7")  # one wall y = 95 from x = -20 to 200, oriented +x
    return World(s, s.initial_design)


@pytest.fixture(scope="module")
def ex1() -> World:
    s = load_scene("example1")
    return World(s, s.initial_design)


def test_point_at_known_distance(fig7: World) -> None:
    c = fig7.clearance(np.array([[50.0, 80.0], [50.0, 110.0]]))
    assert np.allclose(c.distance, [15.0, 15.0])
    assert np.allclose(c.nearest, [[50.0, 95.0], [50.0, 95.0]])
    assert np.allclose(c.normal, [[0.0, -1.0], [0.0, 1.0]])  # into free space, toward point
    assert np.allclose(c.tangent, [[1.0, 0.0], [1.0, 0.0]])  # the wall's orientation
    assert c.wall.tolist() == [0, 0]
    assert c.wall.dtype.kind == "i"


def test_near_endpoint(fig7: World) -> None:
    c = fig7.clearance(np.array([[203.0, 99.0]]))  # beyond the wall's end (200, 95)
    assert np.allclose(c.distance, [5.0])
    assert np.allclose(c.nearest, [[200.0, 95.0]])
    assert np.allclose(c.normal, [[0.6, 0.8]])
    assert np.allclose(c.tangent, [[1.0, 0.0]])


def test_out_of_range_is_inf(fig7: World) -> None:
    c = fig7.clearance(np.array([[50.0, -200.0]]))
    assert c.distance[0] == math.inf
    assert c.wall[0] == -1
    assert np.all(c.normal == 0.0)
    assert np.all(c.tangent == 0.0)
    r = clearance_reference(fig7, np.array([[50.0, -200.0]]))
    assert r.distance[0] == math.inf
    assert r.wall[0] == -1


def test_corner_and_ledge(ex1: World) -> None:
    pts = np.array([[245.0, 20.0], [195.0, 110.0], [220.0, 120.0], [230.0, 100.0]])
    c = ex1.clearance(pts)
    r = clearance_reference(ex1, pts)
    assert np.allclose(c.distance, r.distance)
    assert np.allclose(c.distance, [5.0, 5.0, 7.0, 7.0])
    assert np.allclose(c.nearest, r.nearest)
    assert np.allclose(c.normal, r.normal)
    walls = ex1.scene.walls
    # Above the shelf: nearest is the shelf's top side; its field is the ledge's (angle 90).
    assert walls[c.wall[2]].primitive == 4
    assert walls[c.wall[2]].field.angle_deg == 90.0
    assert np.allclose(c.normal[2], [0.0, 1.0])
    assert np.allclose(c.normal[3], [0.0, -1.0])


def test_wall_radius_gives_negative_penetration() -> None:
    s = load_scene("figure7")
    w = World(s, s.initial_design, wall_radius=2.0)
    pts = np.array([[50.0, 96.0], [50.0, 80.0]])
    for c in (w.clearance(pts), clearance_reference(w, pts)):
        assert np.allclose(c.distance, [-1.0, 13.0])
        assert np.allclose(c.nearest, [[50.0, 97.0], [50.0, 93.0]])


def _near_ties(w: World, pts: np.ndarray) -> np.ndarray:
    """Mask of points whose two nearest walls are (almost) equally near, or that lie on one."""
    a, b = wall_ends(w)
    d = np.array(
        [[segment_distance(p, p, aa, bb) for aa, bb in zip(a, b, strict=True)] for p in pts]
    )
    d.sort(axis=1)
    gap = d[:, 1] - d[:, 0] if d.shape[1] > 1 else np.full(len(pts), np.inf)
    return (gap < 1e-6) | (d[:, 0] < 1e-4)


@pytest.mark.parametrize("name", ["example1", "unibody", "hyperredundant", "figure7"])
@pytest.mark.parametrize("use_cffi", [True, False])
def test_random_points_match_reference(name: str, use_cffi: bool) -> None:
    s = load_scene(name)
    w = World(s, s.initial_design, use_cffi=use_cffi)
    rng = np.random.default_rng(0)
    lo, hi = np.min([x.a for x in s.walls], axis=0) - 40, np.max([x.b for x in s.walls], axis=0)
    pts = rng.uniform(lo, hi + 40, size=(400, 2))
    c, r = w.clearance(pts), clearance_reference(w, pts)
    assert np.array_equal(np.isinf(c.distance), np.isinf(r.distance))
    ok = ~np.isinf(c.distance)
    assert np.allclose(c.distance[ok], r.distance[ok], atol=1e-6)
    clear = ok & ~_near_ties(w, pts)
    assert np.allclose(c.nearest[clear], r.nearest[clear], atol=1e-6)
    assert np.allclose(c.normal[clear], r.normal[clear], atol=1e-6)
    assert np.array_equal(c.wall[clear], r.wall[clear])
    assert np.allclose(c.tangent[clear], r.tangent[clear])
    assert np.allclose(np.hypot(*c.normal[ok].T), 1.0)


@settings(max_examples=200, deadline=None)
@given(
    x=st.floats(min_value=-80.0, max_value=330.0),
    y=st.floats(min_value=-60.0, max_value=260.0),
)
def test_hypothesis_points_match_reference(x: float, y: float) -> None:
    w = _EX1
    p = np.array([[x, y]])
    c, r = w.clearance(p), clearance_reference(w, p)
    if math.isinf(r.distance[0]) or math.isinf(c.distance[0]):
        # Only the query-range boundary may disagree.
        assert abs(min(c.distance[0], r.distance[0]) - w.max_distance) < 1e-6 or (
            c.distance[0] == r.distance[0]
        )
        return
    assert abs(c.distance[0] - r.distance[0]) < 1e-6
    if not _near_ties(w, p)[0]:  # on a tie the nearest wall (and point) may differ
        assert np.allclose(c.nearest, r.nearest, atol=1e-6)
        assert np.allclose(c.normal, r.normal, atol=1e-6)
        assert c.wall[0] == r.wall[0]


_EX1 = World(load_scene("example1"), load_scene("example1").initial_design)


def test_link_contacts(ex1: World) -> None:
    n = ex1.n_links
    # A pose whose 4th link crosses the floor (y = 0) and 5th lies in free space.
    pts = np.array(
        [[-60.0, 100.0], [-10.0, 100.0], [40.0, 100.0], [60.0, 40.0], [80.0, -10.0], [120.0, 40]]
    )
    assert pts.shape == (n + 1, 2)
    hits = ex1.link_contacts(pts)
    assert hits.tolist() == [False, False, False, True, True]
    assert np.array_equal(hits, link_contacts_reference(ex1, pts))
    # Clear of everything.
    pts2 = np.array([[-60.0, 100.0], [-10.0, 100.0], [40, 100], [80, 100], [120, 100], [150, 90]])
    assert not ex1.link_contacts(pts2).any()
    # A link within link_radius of a wall (not crossing) touches.
    pts3 = pts2.copy()
    pts3[4:] = [[100.0, 1.5], [150.0, 1.5]]
    assert ex1.link_contacts(pts3)[4]


def test_link_contacts_random_match_reference(ex1: World) -> None:
    rng = np.random.default_rng(1)
    r = ex1.scene.link_radius
    for _ in range(300):
        pts = rng.uniform([-50, -20], [270, 220], size=(ex1.n_links + 1, 2))
        ref = link_contacts_reference(ex1, pts)
        got = ex1.link_contacts(pts)
        # Skip links whose distance sits on the contact threshold.
        for i in range(ex1.n_links):
            d = min(
                segment_distance(pts[i], pts[i + 1], a, b)
                for a, b in zip(*wall_ends(ex1), strict=True)
            )
            if abs(d - r) > 1e-6:
                assert got[i] == ref[i], (i, d)


def test_links_do_not_collide_with_each_other(ex1: World) -> None:
    # All links crossing each other in free space, away from walls.
    pts = np.array([[60.0, 60.0], [140, 140], [60, 140], [140, 60], [60, 100], [140, 100]])
    ex1.set_pose(pts)
    shapes = [s for s in ex1.link_shapes if s is not None]
    for s in shapes:
        assert ex1.space.shape_query(s) == []
        for t in shapes:
            assert s.filter.rejects_collision(t.filter)
    for s, wall in zip(shapes, ex1.wall_shapes, strict=False):
        assert not s.filter.rejects_collision(wall.filter)
    # A point query among the links with the wall filter sees walls only.
    hit = ex1.space.point_query_nearest((100.0, 100.0), 500.0, ex1.wall_filter)
    assert hit is not None
    assert hit.shape in ex1.wall_index
    ex1.space.step(1.0)  # kinematic links with zero velocity stay put
    assert shapes[0].a == (60.0, 60.0)
    assert shapes[0].b == (140.0, 140.0)


def test_link_bodies_kinematic_and_zero_length_skipped() -> None:
    s = load_scene("example1")
    w = World(s, (100.0, 0.0, 110.0, 75.0, 110.0))
    assert all(b.body_type == pymunk.Body.KINEMATIC for b in w.link_bodies)
    assert w.link_shapes[1] is None
    assert len(w.link_bodies) == 5
    pts = np.array([[-60.0, 100.0], [40, 100], [40, 100], [150, 110], [225, 110], [300, 100]])
    hits = w.link_contacts(pts)
    assert hits.tolist() == [False, False, False, True, True]


def test_determinism() -> None:
    s = load_scene("hyperredundant")
    rng = np.random.default_rng(3)
    pts = rng.uniform([-40, -10], [310, 210], size=(50, 2))
    poses = rng.uniform([-40, -10], [310, 210], size=(20, 11, 2))
    out = []
    for _ in range(2):
        w = World(s, s.initial_design)
        res = [w.clearance(pts).distance.tolist()]
        res += [w.link_contacts(p).tolist() for p in poses]
        res += [w.clearance(pts).wall.tolist()]
        out.append(res)
    assert out[0] == out[1]


def test_beyond_gate(ex1: World) -> None:
    scene = ex1.scene
    assert scene.beyond_gate((5.0, 100.0))  # just inside the opening
    assert scene.beyond_gate((100.0, 300.0))  # the far side of the gate line, wherever
    assert not scene.beyond_gate((-5.0, 100.0))
    assert not scene.beyond_gate((0.0, 100.0))  # on the line counts as outside


@pytest.mark.parametrize("name", list_scenes())
def test_every_scene_builds(name: str) -> None:
    s = load_scene(name)
    w = World(s, s.initial_design)
    assert len(w.wall_shapes) == len(s.walls)


def _two_walls_scene(y_top: float = 30.0):
    """Two parallel walls y = 0 and y = y_top (x 0..60) and a corner sharing (60, 0), each
    primitive with its own field: ties between walls of different fields are possible."""
    from armbox_gym.scene.toml_io import load_scene_bytes

    text = f"""
name = "ties"
base = [-40.0, 15.0]
initial_angles = [0.0, 0.0, 0.0, 0.0, 0.0]
initial_design = [25.0, 25.0, 25.0, 25.0, 25.0]
d_abort = 2.0
ee_speed = 3.0
goal_radius = 3.0
max_steps = 300
link_radius = 2.0
max_joint_speed = 0.25
[fields]
thickness = 20.0
strength = 0.3
angle_deg = 90.0
exponent = 2.0
[[primitive]]
kind = "wall"
name = "top"
from = [0.0, {y_top}]
to = [60.0, {y_top}]
strength = 0.1
holds_target = true
[[primitive]]
kind = "corner"
name = "floor and end"
from = [0.0, 0.0]
vertex = [60.0, 0.0]
to = [60.0, {y_top}]
strength = 0.5
angle_deg = -45.0
[target]
path = [[40.0, 24.0], [20.0, 24.0]]
"""
    return load_scene_bytes(text.encode(), check_start=False)


def test_exact_ties_go_to_the_lowest_wall_index() -> None:
    """Midway between the parallel walls, and at the vertex two walls share, every wall is
    exactly as near: the first in scene order is the one reported (the compiled evaluator's
    rule), whatever order Chipmunk's tree visits them in."""
    scene = _two_walls_scene()
    world = World(scene, scene.initial_design)
    walls = scene.walls
    pts = np.array([[x, 15.0] for x in (5.0, 17.5, 30.0, 41.25)] + [[65.0, -5.0]])
    c = world.clearance(pts)
    for p, d, w in zip(pts, c.distance, c.wall, strict=True):
        exact = [
            i
            for i, wall in enumerate(walls)
            if float(point_segment_distance(p[0], p[1], wall.a, wall.b)) - world.wall_radius == d
        ]
        assert len(exact) >= 2, (p, exact)  # a real tie
        assert w == min(exact), (p, w, exact)
    assert np.allclose(c.tangent[:4], [walls[0].tangent] * 4)


def test_compiled_equals_pymunk_where_walls_tie() -> None:
    """The scene armbox setup found on duct_90: its trajectory passes points tied between two
    walls of different fields; both backends follow the same one (it once diverged at step 50:
    a success against a crash)."""
    from armbox_gym.sim.evaluation import evaluate_design

    scene = load_scene(Path(__file__).resolve().parents[1] / "data" / "tied_walls_duct.toml")
    compiled = evaluate_design(scene, scene.initial_design)
    reference = evaluate_design(scene, scene.initial_design, engine="pymunk")
    assert compiled == reference
    assert compiled.outcome.value == "success"
    scene2 = _two_walls_scene()
    for angles in ([0.0] * 5, [0.3, -0.3, 0.2, 0.1, -0.1]):
        s = scene2.replace(initial_angles=np.array(angles))
        assert evaluate_design(s, s.initial_design) == evaluate_design(
            s, s.initial_design, engine="pymunk"
        )
