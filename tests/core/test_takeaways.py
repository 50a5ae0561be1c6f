"""Segment distances, link-pair clearances and a design's takeaways, against plain references."""

import math

import numpy as np
import pytest

from armbox_gym.core.geometry import link_pair_distances, link_pairs, segment_distances
from armbox_gym.core.kinematics import forward_kinematics
from armbox_gym.core.statics import peak_static_torques
from armbox_gym.core.takeaways import trajectory_takeaways
from armbox_gym.scene.hardware import Hardware
from armbox_gym.scene.library import load_scene
from armbox_gym.sim.takeaways import design_takeaways


def _reference_distance(p1, q1, p2, q2):
    """min over s, t in [0, 1] of |p1 + s d1 - (p2 + t d2)|: the convex quadratic's interior
    stationary point if inside, else the best of its four edges (each a clamped 1-D minimum)."""
    p1, q1, p2, q2 = (np.asarray(x, dtype=float) for x in (p1, q1, p2, q2))
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a, b, c = d1 @ d1, d1 @ d2, d2 @ d2
    e, f = d1 @ r, d2 @ r

    def dist(s, t):
        return float(np.linalg.norm(p1 + s * d1 - p2 - t * d2))

    best = math.inf
    den = a * c - b * b
    if den > 1e-12 * a * c:
        s = (b * f - c * e) / den
        t = (a * f - b * e) / den
        if 0 <= s <= 1 and 0 <= t <= 1:
            best = dist(s, t)
    for s in (0.0, 1.0):
        t = min(max((f + s * b) / c, 0.0), 1.0) if c > 0 else 0.0
        best = min(best, dist(s, t))
    for t in (0.0, 1.0):
        s = min(max((t * b - e) / a, 0.0), 1.0) if a > 0 else 0.0
        best = min(best, dist(s, t))
    return best


def test_segment_distances_match_the_reference():
    rng = np.random.default_rng(0)
    pts = rng.uniform(-10, 10, (4000, 4, 2))
    pts[::7, 1] = pts[::7, 0] + rng.uniform(-1e-3, 1e-3, (len(pts[::7]), 2))  # near points
    pts[::11, 3] = pts[::11, 2]  # a segment of zero length
    got = segment_distances(pts[:, 0], pts[:, 1], pts[:, 2], pts[:, 3])
    want = [_reference_distance(*p) for p in pts]
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=1e-9)
    assert (got == 0.0).sum() > 100  # plenty of crossings among them


def test_link_pair_distances_match_a_loop_over_poses():
    rng = np.random.default_rng(1)
    lengths = [40.0, 30.0, 30.0, 20.0, 25.0]
    poses = rng.uniform(-3, 3, (30, 5))
    points = np.array([forward_kinematics(lengths, q) for q in poses])
    got = link_pair_distances(points, radius=2.0)
    assert got.shape == (30, 6)
    for k, pose in enumerate(points):
        want = [
            _reference_distance(pose[i], pose[i + 1], pose[j], pose[j + 1]) - 4.0
            for i in range(5)
            for j in range(i + 2, 5)
        ]
        np.testing.assert_allclose(got[k], want, rtol=1e-9, atol=1e-9)
    assert link_pairs(2).shape == (0, 2)
    with pytest.raises(ValueError, match="radius"):
        link_pair_distances(points, radius=-1.0)


def test_takeaways_of_a_hand_made_trajectory():
    """Three links of 10 cm: joint 1 sweeps 0 -> 90 deg in 3 steps, the others fold."""
    q = np.radians([[0, 0, 0], [30, 10, 100], [60, 20, 150], [90, 20, 170]])
    lengths = np.array([10.0, 10.0, 10.0])
    points = np.array([forward_kinematics(lengths, row) for row in q])
    floor_a, floor_b = np.array([[-50.0, -7.0]]), np.array([[50.0, -7.0]])
    t = trajectory_takeaways(
        lengths,
        q,
        points,
        floor_a,
        floor_b,
        link_radius=1.0,
        dt_s=0.05,
        gravity=(0.0, -981.0),
        link_mass_per_cm=0.01,
    )
    np.testing.assert_allclose(t.joint_min_deg, [0, 0, 0], atol=1e-12)
    np.testing.assert_allclose(t.joint_max_deg, [90, 20, 170], atol=1e-12)
    np.testing.assert_allclose(t.joint_range_deg, [90, 20, 170], atol=1e-12)
    np.testing.assert_allclose(t.peak_speed_deg_per_step, [30, 10, 100], atol=1e-12)
    np.testing.assert_allclose(t.peak_speed_deg_per_s, [600, 200, 2000], atol=1e-9)
    assert t.steps == 3
    lowest = points[..., 1].min()  # every link point above the floor; the lowest is nearest
    assert t.wall_clearance_cm == pytest.approx(lowest + 7.0 - 1.0, abs=1e-12)
    # links 1 and 3 of the last pose: joint 3 folds back 170 deg towards link 1
    want = min(_reference_distance(p[0], p[1], p[2], p[3]) - 2.0 for p in points)
    assert t.link_clearance_cm == pytest.approx(want, abs=1e-12)
    np.testing.assert_allclose(
        t.peak_torque_nm,
        peak_static_torques(lengths, q, gravity=(0.0, -981.0), link_mass_per_cm=0.01),
    )
    # straight out level at step 0: joint 1 holds 0.3 kg at 0.15 m
    assert t.peak_torque_nm[0] == pytest.approx(0.3 * 9.81 * 0.15)
    plain = trajectory_takeaways(lengths, q, points, floor_a, floor_b, link_radius=1.0)
    assert plain.peak_speed_deg_per_s is None
    assert plain.peak_torque_nm is None


def test_design_takeaways_in_a_scene():
    scene = load_scene("example1").replace(
        hardware=Hardware(gravity=(0.0, -981.0), link_mass_per_cm=0.02, payload_kg=1.0, dt_s=0.1)
    )
    ev, t = design_takeaways(scene, (100.0, 110.0, 75.0, 0.0, 110.0))
    traj = ev.trajectory
    assert len(t.joint_min_deg) == ev.dof == 4
    np.testing.assert_allclose(t.joint_min_deg, np.degrees(traj.angles.min(axis=0)))
    np.testing.assert_allclose(
        t.peak_speed_deg_per_s, np.asarray(t.peak_speed_deg_per_step) / 0.1, rtol=1e-12
    )
    walls = scene.walls
    want = min(
        _reference_distance(p[k], p[k + 1], w.a, w.b)
        for p in traj.points[:: max(1, len(traj.points) // 40)]
        for k in range(len(p) - 1)
        for w in walls
    )
    assert t.wall_clearance_cm <= want - scene.link_radius + 1e-9
    assert len(t.peak_torque_nm) == 4


def test_report_payload_carries_the_takeaways_and_the_skipped_count():
    from agents.heuristic_search import SearchSettings, heuristic_search
    from agents.report.payload import report_payload

    scene = load_scene("example1")
    result = heuristic_search(
        scene,
        SearchSettings(budget=8, min_link_length=45.0),
        progress=False,
        initial_design=(100, 110, 75, 60, 50),
    )
    payload = report_payload(result, scene, top=2)
    assert payload["counts"]["skipped"] == len(result.skipped()) > 0
    for t in payload["trajectories"]:
        design = result.records[t["seq"]].design
        _, want = design_takeaways(scene, design)
        np.testing.assert_allclose(
            t["takeaways"]["joint_range_deg"], want.joint_range_deg, atol=5e-4
        )
        assert t["takeaways"]["wall_clearance_cm"] == pytest.approx(
            want.wall_clearance_cm, abs=5e-4
        )
