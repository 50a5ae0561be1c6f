"""Extra obstacle-avoidance points (beyond the paper): joint 2 and the links' midpoints.

The paper's controller repels the joints from the third on (points 2..n-1, eq. 20), so links
1 and 2 (and the middle of a long link) may cross a wall's corner with nothing pushing them
back. A scene's ``avoid_points`` key (:data:`AVOID_POINTS`) adds points to eq. (20)'s sum:

* ``"paper"`` (the default): none, the paper's controller to the last bit;
* ``"all_joints"``: joint 2 too (point 1, the end of link 1);
* ``"midpoints"``: joint 2 and the midpoint of every link.

Each extra point i gets the repelling velocity of eqs. (23)-(24) from its nearest wall's field
(the closed-form nearest wall, :func:`~armbox_gym.core.wall_kernels.nearest_wall_kernel`) and
enters the sum of eq. (20) as the paper's points do: theta_dot += [J_oi (I - J_e^# J_e)]^#
Lambda_dot_i, J_oi the Jacobian of the point (eq. 2 for a point on a link). They only steer:
the crash and contact rules are the paper's (a midpoint near a wall is no crash; the link's
contact test sees it). :func:`extra_avoid_kernel` is called after
:func:`~armbox_gym.core.kernels.step_into_kernel` by the compiled evaluator and by the pymunk
task's baseline velocity alike, with the same arrays, so the two agree bit for bit.

Units: cm, rad, control steps.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from armbox_gym.core.kernels import _repel_one, truncated_pinv_kernel
from armbox_gym.core.wall_kernels import nearest_wall_kernel

__all__ = ["AVOID_POINTS", "avoid_mode", "extra_avoid_kernel", "extra_point_count"]

AVOID_POINTS = ("paper", "all_joints", "midpoints")
"""Values of a scene's ``avoid_points`` key; the first is the default (mode 0, 1, 2)."""


def avoid_mode(name: str) -> int:
    """The kernel's integer mode of an ``avoid_points`` value (0: the paper's points)."""
    return AVOID_POINTS.index(name)


@nb.njit(cache=True, fastmath=False)
def extra_point_count(mode, n):  # pragma: no cover - compiled
    """How many extra points ``mode`` adds to an arm of n links (joint 2 needs n >= 2).

    Args:
        mode: 0 (paper), 1 (joint 2) or 2 (joint 2 and every link's midpoint).
        n: the reduced arm's links.
    """
    if mode == 0:
        return 0
    joint = 1 if n >= 2 else 0
    if mode == 1:
        return joint
    return joint + n


@nb.njit(cache=True, fastmath=False)
def extra_avoid_kernel(
    mode, pts, base, wall_a, wall_b, wall_n, wall_t, fields, d_abort, ee_speed, max_distance,
    Jp, Jinv, theta_dot, null,
):  # fmt: skip  # pragma: no cover - compiled
    """Eq. (20)'s terms of the extra obstacle-avoidance points, added in place (module doc).

    Args:
        mode: 1 (joint 2) or 2 (joint 2 and the midpoints); 0 adds nothing.
        pts: (n+1, 2) the arm's points with the base at the origin, cm (as
            :func:`~armbox_gym.core.kernels.step_into_kernel` leaves them).
        base: (2,) the base, cm (the points in the world are ``pts + base``).
        wall_a: (W, 2) first ends of the walls, cm.
        wall_b: (W, 2) second ends, cm.
        wall_n: (W, 2) their segment normals.
        wall_t: (W, 2) their unit tangents.
        fields: (5, W+1) the field tables (thickness, strength, exponent, w_tangent, w_normal)
            with the sentinel column.
        d_abort: d_ABORT, cm.
        ee_speed: V_e, cm per step.
        max_distance: the clearance query range, cm.
        Jp: (2, n) J_e at the pose, cm/rad.
        Jinv: (n, 2) J_e^#, rad/cm.
        theta_dot: (n,) the joint velocity, rad per step, added to.
        null: (n,) its null-space part, rad per step, added to.

    Returns:
        The number of extra points inside a field.
    """
    n = pts.shape[0] - 1
    k = extra_point_count(mode, n)
    if k == 0:
        return 0
    q = np.empty((k, 2))
    link = np.empty(k, dtype=np.int64)  # the link the point is on
    frac = np.empty(k)  # where on it, 0..1
    r = 0
    if n >= 2:
        link[0] = 0
        frac[0] = 1.0
        r = 1
    if mode == 2:
        for i in range(n):
            link[r] = i
            frac[r] = 0.5
            r += 1
    for p in range(k):
        i = link[p]
        f = frac[p]
        q[p, 0] = pts[i, 0] + f * (pts[i + 1, 0] - pts[i, 0]) + base[0]
        q[p, 1] = pts[i, 1] + f * (pts[i + 1, 1] - pts[i, 1]) + base[1]
    qd = np.empty(k)
    qn = np.empty((k, 2))
    qt = np.empty((k, 2))
    qw = np.empty(k, dtype=np.int64)
    nearest_wall_kernel(q, wall_a, wall_b, wall_n, wall_t, 0.0, max_distance, qd, qn, qt, qw)
    lam = np.zeros((k, 2))
    active = np.zeros(k, dtype=np.bool_)
    Jo = np.zeros((2, n))
    G = np.empty((2, n))
    Ginv = np.empty((n, 2))
    pushed = 0
    for p in range(k):
        _repel_one(
            p, qw[p], qd, fields[0], fields[1], fields[2], fields[3], fields[4], qn, qt,
            d_abort, ee_speed, lam, active,
        )  # fmt: skip
        if not active[p]:
            continue
        pushed += 1
        i = link[p]
        cx = q[p, 0] - base[0]
        cy = q[p, 1] - base[1]
        for m in range(n):  # eq. (2) for a point on link i: joints 0..i move it
            if m <= i:
                Jo[0, m] = -(cy - pts[m, 1])
                Jo[1, m] = cx - pts[m, 0]
            else:
                Jo[0, m] = 0.0
                Jo[1, m] = 0.0
        m00 = 0.0
        m01 = 0.0
        m10 = 0.0
        m11 = 0.0
        for m in range(i + 1):
            m00 += Jo[0, m] * Jinv[m, 0]
            m01 += Jo[0, m] * Jinv[m, 1]
            m10 += Jo[1, m] * Jinv[m, 0]
            m11 += Jo[1, m] * Jinv[m, 1]
        for m in range(n):
            G[0, m] = Jo[0, m] - (m00 * Jp[0, m] + m01 * Jp[1, m])
            G[1, m] = Jo[1, m] - (m10 * Jp[0, m] + m11 * Jp[1, m])
        truncated_pinv_kernel(G, Ginv)
        for m in range(n):
            v = Ginv[m, 0] * lam[p, 0] + Ginv[m, 1] * lam[p, 1]
            null[m] += v
            theta_dot[m] += v
    return pushed
