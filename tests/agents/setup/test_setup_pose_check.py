"""The set-up's start-pose check, compiled, against a plain NumPy reference of its rules."""

from __future__ import annotations

import numpy as np
import pytest

from agents.setup.objective import POSE_MARGIN, pose_violations
from agents.setup.space import coil_angles
from armbox_gym.core.geometry import link_pair_distances
from armbox_gym.core.kinematics import forward_kinematics, reduce_design
from armbox_gym.scene.generate import generate
from armbox_gym.scene.library import load_scene


def point_segment(p, a, b) -> float:
    """Distance from point p to segment a-b, cm (a plain reference)."""
    d = b - a
    t = 0.0 if not d @ d else min(max((p - a) @ d / (d @ d), 0.0), 1.0)
    return float(np.hypot(*(p - a - t * d)))


def segments(p, q, a, b) -> float:
    """Distance between segments p-q and a-b (0 where they cross), cm."""

    def cross(o, u, v) -> float:
        return float((u[0] - o[0]) * (v[1] - o[1]) - (u[1] - o[1]) * (v[0] - o[0]))

    if cross(p, q, a) * cross(p, q, b) < 0 and cross(a, b, p) * cross(a, b, q) < 0:
        return 0.0
    return min(point_segment(p, a, b), point_segment(q, a, b),
               point_segment(a, p, q), point_segment(b, p, q))  # fmt: skip


def reference(scene, angles) -> int:
    """The rules of pose_violations' docstring, part by part."""
    lengths, reduced = reduce_design(scene.initial_design, angles)
    pts = forward_kinematics(lengths, reduced, scene.base)
    n = len(lengths)
    walls = [(np.asarray(w.a, float), np.asarray(w.b, float)) for w in scene.walls]
    bad = 0
    for i in range(n):
        bad += any(segments(pts[i], pts[i + 1], a, b) < scene.link_radius + POSE_MARGIN
                   for a, b in walls)  # fmt: skip
    for i in range(min(2, n), n + 1):
        bad += any(point_segment(pts[i], a, b) < scene.d_abort + POSE_MARGIN for a, b in walls)
    if scene.gate is not None:
        bad += bool(scene.beyond_gate(pts[-1]))
    if scene.self_collision == "crash" and n >= 3:
        d = link_pair_distances(pts)
        bad += int(np.sum((d < 2 * scene.link_radius) | (d <= 0.0)))
    return bad


@pytest.mark.parametrize("name", ["example1", "duct"])
def test_the_compiled_pose_check_counts_as_the_rules_say(name) -> None:
    scene = generate("duct", 1, "medium") if name == "duct" else load_scene(name)
    if name == "example1":
        scene = scene.replace(self_collision="crash")
    rng = np.random.default_rng(4)
    n = len(scene.initial_design)
    poses = [coil_angles(n, *rng.uniform(-3, 3, 4)) + rng.normal(0, 0.2, n) for _ in range(150)]
    got = pose_violations(scene, np.array(poses))
    want = [reference(scene, a) for a in poses]
    assert got.tolist() == want
    assert len(set(want)) > 3  # clear poses and several kinds of violation
    assert 0 in want
    assert int(pose_violations(scene, poses[0])) == want[0]  # one pose: a 0-d count
