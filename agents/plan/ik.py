"""Inverse kinematics for the planner's goal regions: damped least squares, compiled.

The goal region "end effector within goal_radius of a subgoal" is sampled by solving
``FK(q) = goal`` from a seed pose: ``dq = J^T (J J^T + lambda^2 I)^-1 e`` (eq. (5)'s
pseudo-inverse, damped so that it stays bounded near singularities), each step limited to
``max_step`` rad per joint. Units: cm, rad.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from armbox_gym.core.kernels import fk_kernel, jacobian_kernel

__all__ = ["IK_ITERATIONS", "IK_MAX_STEP", "IK_TOLERANCE", "ik_kernel"]

IK_ITERATIONS = 80
"""Damped-least-squares iterations per solve."""

IK_TOLERANCE = 0.05
"""A solution's end effector is within this of its goal, cm (well inside any goal_radius)."""

IK_MAX_STEP = 0.2
"""Largest change of one joint per iteration, rad."""


@nb.njit(cache=True, fastmath=False)
def ik_kernel(lengths, base, q, goal, iterations, tolerance, max_step):  # pragma: no cover
    """Move q (in place) until the end effector is within ``tolerance`` cm of ``goal``.

    Args:
        lengths: (n,) link lengths, cm.
        base: (2,) the base, cm.
        q: (n,) relative joint angles, rad: the seed, overwritten with the result.
        goal: (2,) the end effector's goal, cm.
        iterations: most iterations.
        tolerance: success distance, cm.
        max_step: largest change of a joint per iteration, rad.

    Returns:
        Whether the end effector ended within ``tolerance`` of the goal.
    """
    n = lengths.shape[0]
    pts = np.empty((n + 1, 2))
    jac = np.empty((2, n))
    total = 0.0
    for i in range(n):
        total += lengths[i]
    damping = 1e-4 * total * total
    for _ in range(iterations):
        fk_kernel(lengths, q, base[0], base[1], pts)
        ex = goal[0] - pts[n, 0]
        ey = goal[1] - pts[n, 1]
        if math.hypot(ex, ey) <= tolerance:
            return True
        jacobian_kernel(pts, n, jac)
        a = damping
        b = 0.0
        d = damping
        for i in range(n):
            a += jac[0, i] * jac[0, i]
            b += jac[0, i] * jac[1, i]
            d += jac[1, i] * jac[1, i]
        det = a * d - b * b
        ux = (d * ex - b * ey) / det
        uy = (a * ey - b * ex) / det
        biggest = 0.0
        for i in range(n):
            v = abs(jac[0, i] * ux + jac[1, i] * uy)
            if v > biggest:
                biggest = v
        scale = 1.0 if biggest <= max_step else max_step / biggest
        for i in range(n):
            q[i] += scale * (jac[0, i] * ux + jac[1, i] * uy)
    fk_kernel(lengths, q, base[0], base[1], pts)
    return math.hypot(goal[0] - pts[n, 0], goal[1] - pts[n, 1]) <= tolerance
