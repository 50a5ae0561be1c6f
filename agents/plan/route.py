"""From a planned path to what a set-up starts from: the start pose and poles along the way in.

The set-up (issue 24, "the set-up starts from the plan") takes the planned path's first pose
as the test trajectory's start and attractive poles along its end effector's way from the
opening to the target path's first point (t1), so that the controller is drawn along a route
a collision-free motion is known to follow. The poles are the end effector's positions from
where it last entered through the gate segment (not where it first crossed the gate's line:
the evaluator's t0, which a path swinging round outside can pass far from the opening) up to
t1, resampled every ``spacing`` cm; t1 itself is not a pole (the trajectory heads for the
target after the last pole). Every pole is an end-effector position of a valid pose, so it is
at least ``d_abort`` from every wall and within the design's reach. Units: cm, rad.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from agents.plan.output import path_points
from agents.plan.planner import PlanResult
from armbox_gym.scene.model import Scene

__all__ = ["entry_row", "planned_poles"]


def _crosses(p: np.ndarray, q: np.ndarray, a: np.ndarray, b: np.ndarray) -> bool:
    """Whether segments p-q and a-b intersect (touching counts)."""

    def orient(u: np.ndarray, v: np.ndarray, w: np.ndarray) -> float:
        return float((v[0] - u[0]) * (w[1] - u[1]) - (v[1] - u[1]) * (w[0] - u[0]))

    d1, d2 = orient(a, b, p), orient(a, b, q)
    d3, d4 = orient(p, q, a), orient(p, q, b)
    return d1 * d2 <= 0.0 and d3 * d4 <= 0.0


def entry_row(scene: Scene, ee: np.ndarray, t1: int) -> int:
    """The row after which the end effector last passed through the gate segment before t1.

    Args:
        scene: the scene (with an opening; without one, 0).
        ee: (k, 2) the end effector along the path, cm.
        t1: the row of t1.
    """
    if scene.gate is None:
        return 0
    a, b = scene.gate[0], scene.gate[1]
    last = 0
    for r in range(min(t1, len(ee) - 1)):
        if _crosses(ee[r], ee[r + 1], a, b) and scene.beyond_gate(ee[r + 1]):
            last = r + 1
    return last


def planned_poles(
    scene: Scene, design: Sequence[float], result: PlanResult, spacing: float | None = None
) -> np.ndarray:
    """(p, 2) attractive poles along the planned way in (module docstring), cm.

    Args:
        scene: the scene planned in.
        design: the design planned, cm.
        result: a found plan.
        spacing: cm between poles along the end effector's path (default 4 goal radii).

    Raises:
        ValueError: if the plan found no path, or for a spacing that is not > 0.
    """
    if not result.found:
        raise ValueError(f"no planned path to take poles from: {result.verdict}")
    step = 4.0 * scene.goal_radius if spacing is None else float(spacing)
    if not step > 0.0:
        raise ValueError(f"spacing must be > 0 cm, got {spacing}")
    ee = path_points(scene, design, result.path)[:, -1]
    t1 = result.phases[1]
    start = entry_row(scene, ee, t1)
    way = ee[start : t1 + 1]
    if len(way) < 2:
        return np.zeros((0, 2))
    arc = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(way, axis=0).T))])
    stations = np.arange(0.0, float(arc[-1]), step)
    rows = np.searchsorted(arc, stations, side="left")
    rows = np.unique(np.minimum(rows, len(way) - 2))  # never t1 itself
    return np.ascontiguousarray(way[rows])
