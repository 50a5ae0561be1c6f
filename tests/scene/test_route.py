"""The route planner (armbox_gym.scene.route): a collision-free path from the gate to the target."""

from __future__ import annotations

import numpy as np
import pytest

from armbox_gym.core.geometry import segment_distance
from armbox_gym.scene.library import load_scene
from armbox_gym.scene.route import (
    RouteError,
    gate_entry,
    plan_route,
    route_poles,
    segment_clearance,
)


def test_segment_clearance_against_the_scalar_distance() -> None:
    rng = np.random.default_rng(0)
    p, q, a, b = (rng.uniform(-50, 50, (7, 2)) for _ in range(4))
    got = segment_clearance(p, q, a, b)
    for i in range(7):
        for j in range(7):
            assert got[i, j] == pytest.approx(segment_distance(p[i], q[i], a[j], b[j]), abs=1e-9)


@pytest.mark.parametrize(("name", "clearance"), [("hyperredundant", 15.0), ("example1", 15.0),
                                                 ("unibody", 10.0)])  # fmt: skip
def test_route_is_clear_and_joins_gate_and_target(name: str, clearance: float) -> None:
    scene = load_scene(name)
    route = plan_route(scene, clearance)
    path = route.path
    np.testing.assert_allclose(path[0], gate_entry(scene))
    np.testing.assert_allclose(path[-1], scene.target.path[0])
    assert all(scene.beyond_gate(p) for p in path)
    wa = np.array([w.a for w in scene.walls])
    wb = np.array([w.b for w in scene.walls])
    inner = segment_clearance(path[1:-2], path[2:-1], wa, wb) if len(path) > 3 else np.inf
    assert np.all(inner >= clearance - 1e-9)  # the edges between interior nodes keep it
    assert np.all(segment_clearance(path[:-1], path[1:], wa, wb) > scene.d_abort)
    assert route.length == pytest.approx(float(np.sum(np.hypot(*np.diff(path, axis=0).T))))
    poles = route_poles(route)
    np.testing.assert_allclose(poles, path[:-1])
    assert len(route_poles(route, spacing=10.0)) > len(poles)


def test_straight_when_nothing_is_in_the_way() -> None:
    scene = load_scene("example1")
    start, goal = gate_entry(scene), scene.target.path[0]
    wa = np.array([w.a for w in scene.walls])
    wb = np.array([w.b for w in scene.walls])
    clear = float(segment_clearance(start[None], goal[None], wa, wb).min())
    route = plan_route(scene, 0.5 * clear)
    assert len(route.path) == 2
    assert route.length == pytest.approx(float(np.hypot(*(goal - start))))


def test_no_route_too_wide_or_without_a_gate() -> None:
    with pytest.raises(RouteError, match="keeps 40 cm"):
        plan_route(load_scene("hyperredundant"), 40.0)
    with pytest.raises(RouteError, match="no opening"):
        plan_route(load_scene("figure7"), 5.0)
    with pytest.raises(ValueError, match="clearance"):
        plan_route(load_scene("example1"), 0.0)
