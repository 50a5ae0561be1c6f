"""Which poses and motions of an arm the planner may use: the evaluator's rules, compiled.

A pose is valid when the test trajectory would neither crash nor touch in it (paper section 4,
the rules of :class:`armbox_gym.sim.task.TestTrajectory`), and a motion between two poses when
every step of it, swept, is: the same kernel the compiled evaluator calls for a control step
(:func:`armbox_gym.core.sweep.step_contact_kernel`) decides, with nothing counted as a mere
"minor hit". So a pose or step is invalid when

* an obstacle-avoidance point (the joints from the third on) or the end effector is within
  ``d_abort`` (+ ``margin``) of a wall's surface, at the pose or along its straight chord
  during the step;
* a link's centre line crosses a wall's (the link went to the far side);
* a link's centre line is closer than ``link_radius + wall_radius`` (+ ``margin``) to a wall's
  (a touch), or the link swept across a wall's end or corner during the step;
* optionally (``self_collision``), two links that are not neighbours come closer than twice
  the link radius (their capsules overlap) or cross, swept: the evaluator's own rule
  (:func:`armbox_gym.core.sweep.self_collision_kernel`, the scene key ``self_collision``).

A motion from ``q1`` to ``q2`` is the straight line in joint space, cut into sub-steps in which
no point of the arm moves more than ``step`` cm (the bound of :func:`substeps`); each sub-step
is checked as one control step is. Units: cm, rad.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from armbox_gym.core.kernels import fk_kernel
from armbox_gym.core.sweep import link_depth_kernel, self_collision_kernel, step_contact_kernel
from armbox_gym.core.wall_kernels import cull_slack

__all__ = [
    "Checker",
    "link_clearance_kernel",
    "motion_valid_kernel",
    "pose_valid_kernel",
    "substeps",
    "warm_up",
]


@nb.njit(cache=True, fastmath=False)
def _step_valid(
    old, new, first, wall_a, wall_b, boxes, params, chord_d, chord_w
):  # pragma: no cover
    """One swept step old -> new under the evaluator's rules (see the module docstring)."""
    d_abort, reach, slack, link_radius, self_check = (
        params[0], params[1], params[2], params[3], params[4],
    )  # fmt: skip
    crash, crossing, _, sweeping, least = step_contact_kernel(
        old, new, first, wall_a, wall_b, boxes, 0.0, d_abort, reach, slack, chord_d, chord_w
    )
    if crash >= 0 or crossing >= 0 or sweeping >= 0 or least < reach:
        return False
    # Self-collision: the evaluator's own swept rule (core.sweep, one source for both).
    if self_check != 0.0 and self_collision_kernel(old, new, link_radius)[0] >= 0:
        return False
    return True


@nb.njit(cache=True, fastmath=False)
def pose_valid_kernel(
    lengths, q, base, wall_a, wall_b, boxes, params, low, high
):  # pragma: no cover
    """Whether the pose q (relative angles, rad) is valid and within the joint bounds.

    Args:
        lengths: (n,) link lengths, cm (no zeros).
        q: (n,) relative joint angles, rad.
        base: (2,) the base, cm.
        wall_a: (W, 2) first ends of the walls, cm.
        wall_b: (W, 2) second ends, cm.
        boxes: (W, 4) their bounding boxes.
        params: (5,) d_abort (+ margin), reach (link radius + wall radius + margin), the culls'
            slack, link radius, self-collision flag (1.0 or 0.0).
        low: (n,) lower joint bounds, rad.
        high: (n,) upper joint bounds, rad.
    """
    n = lengths.shape[0]
    for i in range(n):
        if not (low[i] <= q[i] <= high[i]):
            return False
    pts = np.empty((n + 1, 2))
    fk_kernel(lengths, q, base[0], base[1], pts)
    first = min(2, n)
    chord_d = np.empty(n + 1 - first)
    chord_w = np.empty(n + 1 - first, dtype=np.int64)
    return _step_valid(pts, pts, first, wall_a, wall_b, boxes, params, chord_d, chord_w)


@nb.njit(cache=True, fastmath=False)
def _reach_weights(lengths):  # pragma: no cover - compiled
    """R_i: the length of the arm from joint i to the end effector, cm (a joint's lever)."""
    n = lengths.shape[0]
    r = np.empty(n)
    acc = 0.0
    for i in range(n - 1, -1, -1):
        acc += lengths[i]
        r[i] = acc
    return r


@nb.njit(cache=True, fastmath=False)
def substeps(lengths, q1, q2, step):  # pragma: no cover - compiled
    """Sub-steps of the joint-space segment q1 -> q2 so that no point moves more than ``step`` cm.

    A change dq of the relative angles moves any point of the arm by at most
    ``sum_i |dq_i| R_i`` (joint i turns everything beyond it, at most R_i cm away), so
    ``ceil(sum_i |dq_i| R_i / step)`` equal sub-steps suffice (at least 1).
    """
    r = _reach_weights(lengths)
    bound = 0.0
    for i in range(lengths.shape[0]):
        bound += abs(q2[i] - q1[i]) * r[i]
    m = int(math.ceil(bound / step))
    return max(m, 1)


@nb.njit(cache=True, fastmath=False)
def motion_valid_kernel(
    lengths, q1, q2, base, wall_a, wall_b, boxes, params, low, high, step
):  # pragma: no cover - compiled
    """Whether the straight joint-space motion q1 -> q2 is valid, every sub-step swept.

    Args as :func:`pose_valid_kernel`; ``step``: the largest motion of any point per checked
    sub-step, cm (:func:`substeps`). q1 is assumed valid (the planner only extends from valid
    states); q2 and every intermediate pose are checked, each sub-step as a control step.
    """
    n = lengths.shape[0]
    for i in range(n):
        if not (low[i] <= q2[i] <= high[i]):
            return False
    m = substeps(lengths, q1, q2, step)
    first = min(2, n)
    chord_d = np.empty(n + 1 - first)
    chord_w = np.empty(n + 1 - first, dtype=np.int64)
    old = np.empty((n + 1, 2))
    new = np.empty((n + 1, 2))
    q = np.empty(n)
    fk_kernel(lengths, q1, base[0], base[1], old)
    for k in range(1, m + 1):
        t = k / m
        for i in range(n):
            q[i] = q1[i] + t * (q2[i] - q1[i])
        fk_kernel(lengths, q, base[0], base[1], new)
        if not _step_valid(old, new, first, wall_a, wall_b, boxes, params, chord_d, chord_w):
            return False
        old[:, :] = new
    return True


@nb.njit(cache=True, fastmath=False)
def link_clearance_kernel(lengths, path, base, wall_a, wall_b, link_radius):  # pragma: no cover
    """Least distance from a link's surface to a wall over the poses of a path, cm.

    ``path`` (k, n) relative angles, rad; inf without walls.
    """
    n = lengths.shape[0]
    pts = np.empty((n + 1, 2))
    dist = np.empty(n)
    wall = np.empty(n, dtype=np.int64)
    best = math.inf
    for r in range(path.shape[0]):
        fk_kernel(lengths, path[r], base[0], base[1], pts)
        link_depth_kernel(pts, wall_a, wall_b, dist, wall)
        for i in range(n):
            if dist[i] - link_radius < best:
                best = dist[i] - link_radius
    return best


def warm_up() -> None:
    """Compile (or load from numba's cache) every kernel here, so no plan's budget pays for it."""
    lengths = np.array([1.0, 1.0, 1.0])
    q = np.zeros(3)
    base = np.zeros(2)
    a = np.array([[5.0, -1.0]])
    b = np.array([[5.0, 1.0]])
    boxes = np.array([[5.0, -1.0, 5.0, 1.0]])
    params = np.array([0.1, 0.1, 1e-9, 0.1, 1.0])
    low, high = np.full(3, -4.0), np.full(3, 4.0)
    pose_valid_kernel(lengths, q, base, a, b, boxes, params, low, high)
    motion_valid_kernel(lengths, q, q + 0.1, base, a, b, boxes, params, low, high, 0.5)
    link_clearance_kernel(lengths, q[None, :], base, a, b, 0.1)


class Checker:
    """The validity of poses and motions of one reduced arm in one scene (counted).

    Args:
        lengths: (n,) non-zero link lengths, cm.
        base: (2,) the base, cm.
        wall_a: (W, 2) first ends of the walls, cm.
        wall_b: (W, 2) second ends, cm.
        d_abort: d_ABORT, cm.
        link_radius: half the links' thickness, cm.
        low: (n,) lower joint bounds, rad.
        high: (n,) upper joint bounds, rad.
        step: largest motion of any point between checked poses, cm.
        self_collision: also reject poses where non-neighbour links overlap.
        margin: extra clearance demanded beyond the evaluator's (added to d_abort and to the
            links' contact distance), cm.
    """

    def __init__(
        self,
        lengths: np.ndarray,
        base: np.ndarray,
        wall_a: np.ndarray,
        wall_b: np.ndarray,
        *,
        d_abort: float,
        link_radius: float,
        low: np.ndarray,
        high: np.ndarray,
        step: float,
        self_collision: bool,
        margin: float = 0.0,
    ) -> None:
        self.lengths = np.ascontiguousarray(lengths, dtype=np.float64)
        self.base = np.ascontiguousarray(base, dtype=np.float64)
        self.wall_a = np.ascontiguousarray(wall_a, dtype=np.float64).reshape(-1, 2)
        self.wall_b = np.ascontiguousarray(wall_b, dtype=np.float64).reshape(-1, 2)
        self.boxes = np.empty((self.wall_a.shape[0], 4))
        if self.wall_a.size:
            self.boxes[:, 0] = np.minimum(self.wall_a[:, 0], self.wall_b[:, 0])
            self.boxes[:, 1] = np.minimum(self.wall_a[:, 1], self.wall_b[:, 1])
            self.boxes[:, 2] = np.maximum(self.wall_a[:, 0], self.wall_b[:, 0])
            self.boxes[:, 3] = np.maximum(self.wall_a[:, 1], self.wall_b[:, 1])
        scale = float(np.sum(self.lengths)) + float(np.max(np.abs(self.base)))
        if self.wall_a.size:
            scale = max(
                scale, float(np.max(np.abs(self.wall_a))), float(np.max(np.abs(self.wall_b)))
            )
        self.link_radius = float(link_radius)
        self.params = np.array(
            [
                float(d_abort) + margin,
                float(link_radius) + margin,  # thin walls: wall_radius 0, as the evaluator's
                cull_slack(scale + float(np.sum(self.lengths))),
                float(link_radius),
                1.0 if self_collision else 0.0,
            ]
        )
        self.low = np.ascontiguousarray(low, dtype=np.float64)
        self.high = np.ascontiguousarray(high, dtype=np.float64)
        self.step = float(step)
        self.poses = 0
        """Poses checked so far (the planner's 'samples')."""
        self.motions = 0
        """Motions checked so far."""

    def pose(self, q: np.ndarray) -> bool:
        """Whether pose q (rad) is valid; counted in :attr:`poses`."""
        self.poses += 1
        return bool(
            pose_valid_kernel(
                self.lengths, q, self.base, self.wall_a, self.wall_b, self.boxes, self.params,
                self.low, self.high,
            )
        )  # fmt: skip

    def motion(self, q1: np.ndarray, q2: np.ndarray) -> bool:
        """Whether the straight motion q1 -> q2 (rad) is valid, swept; counted in ``motions``."""
        self.motions += 1
        return bool(
            motion_valid_kernel(
                self.lengths, q1, q2, self.base, self.wall_a, self.wall_b, self.boxes,
                self.params, self.low, self.high, self.step,
            )
        )  # fmt: skip

    def points(self, q: np.ndarray) -> np.ndarray:
        """(n+1, 2) base, joints and end effector of pose q, cm."""
        out = np.empty((self.lengths.size + 1, 2))
        fk_kernel(
            self.lengths, np.ascontiguousarray(q, dtype=np.float64), self.base[0], self.base[1], out
        )
        return out

    def densify(self, path: np.ndarray) -> np.ndarray:
        """The path (k, n) cut into the checked sub-steps (:func:`substeps`), rows in rad."""
        rows = [path[:1]]
        for a, b in zip(path[:-1], path[1:], strict=True):
            m = substeps(self.lengths, a, b, self.step)
            t = (np.arange(1, m + 1) / m)[:, None]
            rows.append(a + t * (b - a))
        return np.vstack(rows)

    def clearance(self, path: np.ndarray) -> float:
        """Least link-surface-to-wall distance over the rows of ``path``, cm."""
        return float(
            link_clearance_kernel(
                self.lengths, np.ascontiguousarray(path, dtype=np.float64), self.base,
                self.wall_a, self.wall_b, self.link_radius,
            )
        )  # fmt: skip
