"""The compiled kernels (numba) of the kinematics and the null-space controller, in one place.

Every equation that runs inside a control step lives here once, as a small ``@nb.njit`` function
on preallocated float64 arrays; :mod:`armbox_gym.core.kinematics` and
:mod:`armbox_gym.core.controller` are their NumPy front ends (argument checks, allocation), and
the task (:mod:`armbox_gym.sim.task`) calls them through those front ends. The kernels do not
check their arguments: shapes and dtypes must be as documented (C-contiguous float64, integer
wall indices, boolean masks).

Conventions as in :mod:`armbox_gym.core.kinematics` (units: cm, rad, control steps): an arm of n
links has points 0..n (base, joints, end effector); the obstacle-avoidance points of eq. (20)
are points 2..n-1 (N = n - 2 of them).

Self-avoidance (beyond the paper, off unless a scene's ``self_avoidance`` key turns it on):
:func:`self_repel_kernel` adds, for every pair of non-neighbour links nearer than a field
thickness, a null-space term that pushes the pair's closest points apart, as eq. (20) pushes an
obstacle-avoidance point away from a wall; :func:`step_into_kernel` takes its field as
``self_field`` (strength 0: off, the paper's controller to the last bit).
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

__all__ = [
    "DLS_DAMPING",
    "RANK_RCOND",
    "SINGULAR_RATIO",
    "coar_kernel",
    "coar_of_jacobian_kernel",
    "fk_kernel",
    "gradient_ascent_kernel",
    "gram",
    "hypot_kernel",
    "jacobian_kernel",
    "manipulability_gradient_kernel",
    "pairwise_sum_kernel",
    "pinv_kernel",
    "repel_kernel",
    "repel_points_kernel",
    "segment_closest_kernel",
    "self_repel_kernel",
    "step_into_kernel",
    "step_kernel",
    "truncated_pinv_kernel",
]

SINGULAR_RATIO = 1e-6
"""Near-singularity threshold of :func:`pinv_kernel` (dimensionless).

The closed form (5) is used while ``det(J J^T) >= SINGULAR_RATIO * (trace(J J^T) / 2)**2``.
For the 2x2 matrix ``J J^T`` with eigenvalues l1 >= l2 that ratio is ``4 l1 l2 / (l1 + l2)^2``,
about ``4 (s2 / s1)^2`` in singular values of J, so the switch happens when J's condition number
exceeds about 2,000. Being relative, it does not depend on the arm's size.
"""

DLS_DAMPING = 1e-3
"""Damping of the damped-least-squares fallback: ``lambda^2 = DLS_DAMPING * trace(J J^T) / 2``."""

RANK_RCOND = 1e-3
"""Relative cut-off on singular values for :func:`truncated_pinv_kernel` (like numpy's rcond)."""


# --------------------------------------------------------------------------- kinematics


@nb.njit(cache=True, fastmath=False)
def fk_kernel(lengths, angles, base_x, base_y, out):  # pragma: no cover - compiled
    """Forward kinematics, eq. (1), for every point of the arm, in place.

    Args:
        lengths: (n,) link lengths, cm.
        angles: (n,) relative joint angles, rad.
        base_x: x of the base, cm.
        base_y: y of the base, cm.
        out: (n+1, 2) written: row k is point k (0 the base, n the end effector), cm.
    """
    n = lengths.shape[0]
    out[0, 0] = base_x
    out[0, 1] = base_y
    phi = 0.0
    for i in range(n):
        phi += angles[i]
        out[i + 1, 0] = out[i, 0] + lengths[i] * math.cos(phi)
        out[i + 1, 1] = out[i, 1] + lengths[i] * math.sin(phi)


@nb.njit(cache=True, fastmath=False)
def jacobian_kernel(points, k, out):  # pragma: no cover - compiled
    """Jacobian of point k, eq. (2), in place.

    Column i is z x (p_k - p_i) for the joints i < k that move point k, else 0.

    Args:
        points: (n+1, 2) positions from :func:`fk_kernel`, cm.
        k: index of the point, 0..n (n: the end effector, whose Jacobian is J_e of eq. (3)).
        out: (2, n) written, cm/rad.
    """
    n = points.shape[0] - 1
    for i in range(n):
        if i < k:
            out[0, i] = -(points[k, 1] - points[i, 1])
            out[1, i] = points[k, 0] - points[i, 0]
        else:
            out[0, i] = 0.0
            out[1, i] = 0.0


@nb.njit(cache=True, fastmath=False)
def gram(J):  # pragma: no cover - compiled
    """The symmetric 2x2 matrix J J^T of a (2, n) matrix J, as (a, b, c) = ([0,0], [0,1], [1,1]).

    For J_e the entries are in cm^2 and ``sqrt(a c - b^2)`` is the manipulability of eq. (28).
    """
    a = 0.0
    b = 0.0
    c = 0.0
    for i in range(J.shape[1]):
        a += J[0, i] * J[0, i]
        b += J[0, i] * J[1, i]
        c += J[1, i] * J[1, i]
    return a, b, c


@nb.njit(cache=True, fastmath=False)
def pinv_kernel(J, out):  # pragma: no cover - compiled
    """Pseudo-inverse J^# = J^T (J J^T)^-1 of eq. (5), damped near a singularity, in place.

    Below :data:`SINGULAR_RATIO` (relative, on det(J J^T)) the damped least-squares inverse
    J^T (J J^T + lambda^2 I)^-1 with lambda^2 = :data:`DLS_DAMPING` * trace(J J^T) / 2 is used.

    Args:
        J: (2, n) Jacobian, cm/rad.
        out: (n, 2) written, rad/cm.

    Returns:
        (damped, det): whether the damped inverse was used, and det(J J^T) (cm^4 for J_e).
    """
    a, b, c = gram(J)
    det = a * c - b * b
    half_trace = 0.5 * (a + c)
    damped = not (det >= SINGULAR_RATIO * half_trace * half_trace and det > 0.0)
    if damped:
        lam2 = DLS_DAMPING * half_trace
        if lam2 <= 0.0:
            lam2 = 1e-12
        a2 = a + lam2
        c2 = c + lam2
        d2 = a2 * c2 - b * b
        ia = c2 / d2
        ib = -b / d2
        ic = a2 / d2
    else:
        ia = c / det
        ib = -b / det
        ic = a / det
    for i in range(J.shape[1]):
        out[i, 0] = J[0, i] * ia + J[1, i] * ib
        out[i, 1] = J[0, i] * ib + J[1, i] * ic
    return damped, det


@nb.njit(cache=True, fastmath=False)
def truncated_pinv_kernel(G, out):  # pragma: no cover - compiled
    """Moore-Penrose pseudo-inverse of a (2, n) matrix of rank 0, 1 or 2, in place.

    For G_i = J_oi (I - J_e^# J_e) of eq. (20). Closed-form eigen-decomposition of
    G G^T = V diag(l1, l2) V^T; G^# = G^T V diag(1/l) V^T over the eigenvalues whose singular
    value exceeds :data:`RANK_RCOND` times the largest (``numpy.linalg.pinv`` with that rcond
    gives the same).

    Args:
        G: (2, n) matrix.
        out: (n, 2) written.

    Returns:
        The numerical rank, 0..2.
    """
    a, b, c = gram(G)
    half_tr = 0.5 * (a + c)
    disc = math.sqrt(0.25 * (a - c) * (a - c) + b * b)
    l1 = half_tr + disc
    l2 = half_tr - disc
    n = G.shape[1]
    if l1 <= 1e-300:
        for i in range(n):
            out[i, 0] = 0.0
            out[i, 1] = 0.0
        return 0
    # Unit eigenvector of l1 (v2 is its perpendicular), picking the better-conditioned form.
    if abs(b) > 1e-300 or abs(a - c) > 0.0:
        if a >= c:
            vx = l1 - c
            vy = b
        else:
            vx = b
            vy = l1 - a
        norm = math.sqrt(vx * vx + vy * vy)
        if norm <= 1e-300:
            vx, vy = 1.0, 0.0
        else:
            vx /= norm
            vy /= norm
    else:
        vx, vy = 1.0, 0.0
    tol = (RANK_RCOND * RANK_RCOND) * l1
    # M = sum over kept eigenpairs v v^T / l.
    m00 = vx * vx / l1
    m01 = vx * vy / l1
    m11 = vy * vy / l1
    rank = 1
    if l2 > tol:
        m00 += vy * vy / l2
        m01 += -vx * vy / l2
        m11 += vx * vx / l2
        rank = 2
    for i in range(n):
        out[i, 0] = G[0, i] * m00 + G[1, i] * m01
        out[i, 1] = G[0, i] * m01 + G[1, i] * m11
    return rank


@nb.njit(cache=True, fastmath=False)
def manipulability_gradient_kernel(lengths, angles, pts, Je, grad):  # pragma: no cover - compiled
    """Manipulability w(theta) of eq. (28) and its analytic gradient, for eq. (32).

    With w^2 = a c - b^2 (a, b, c the entries of J J^T), d(w^2)/d theta_k follows from the
    derivative of J's columns: d col_i / d theta_k = -(p_e - p_max(i,k)) for the column of
    joint i (the rotation of z x r by 90 degrees).

    Args:
        lengths: (n,) link lengths, cm.
        angles: (n,) relative joint angles, rad.
        pts: (n+1, 2) scratch for the points, cm.
        Je: (2, n) scratch for J_e, cm/rad.
        grad: (n,) written: d w / d theta, cm^2/rad (0 at a singularity).

    Returns:
        w in cm^2.
    """
    n = lengths.shape[0]
    fk_kernel(lengths, angles, 0.0, 0.0, pts)
    jacobian_kernel(pts, n, Je)
    a, b, c = gram(Je)
    w2 = a * c - b * b
    w = math.sqrt(max(w2, 0.0))
    for k in range(n):
        da = 0.0
        db = 0.0
        dc = 0.0
        for i in range(n):
            m = i if i > k else k
            # d/dtheta_k of column i = d/dtheta_k [-(ye - yi), xe - xi]; only points beyond
            # joint k move, rotating about point k: d r / d theta_k = z x (r - p_k).
            dx0 = -(pts[n, 0] - pts[m, 0])
            dx1 = -(pts[n, 1] - pts[m, 1])
            # column i is (-ry, rx) with r = p_e - p_i; dr = (dr0, dr1) with dr = z x (p_e - p_m)
            # so d col = (-dr1, dr0) where dr0 = -(ye - ym), dr1 = xe - xm
            dr0 = dx1
            dr1 = -dx0
            dc0 = -dr1
            dc1 = dr0
            da += 2.0 * Je[0, i] * dc0
            db += dc0 * Je[1, i] + Je[0, i] * dc1
            dc += 2.0 * Je[1, i] * dc1
        dw2 = da * c + a * dc - 2.0 * b * db
        grad[k] = dw2 / (2.0 * w) if w > 1e-12 else 0.0
    return w


@nb.njit(cache=True, fastmath=False)
def gradient_ascent_kernel(
    lengths, theta, grad, w, eta, xtol, max_iter, pts, Je
):  # pragma: no cover - compiled
    """Gradient ascent on the manipulability, eq. (32), in place on ``theta``.

    theta += eta * grad w, with the step halved while it would lose w; stops when a step moves
    no joint by more than ``xtol`` rad, or after ``max_iter`` steps.

    Args:
        lengths: (n,) link lengths, cm.
        theta: (n,) start angles, rad; overwritten with the final ones.
        grad: (n,) d w / d theta at ``theta`` (cm^2/rad); overwritten with the final one.
        w: manipulability at ``theta``, cm^2.
        eta: step size, rad per cm^2.
        xtol: stopping tolerance, rad.
        max_iter: iteration cap.
        pts: (n+1, 2) scratch, cm.
        Je: (2, n) scratch, cm/rad.

    Returns:
        The final w, cm^2.
    """
    n = theta.shape[0]
    candidate = np.empty(n)
    new_grad = np.empty(n)
    for _ in range(max_iter):
        step = eta
        while True:
            for k in range(n):
                candidate[k] = theta[k] + step * grad[k]
            w_new = manipulability_gradient_kernel(lengths, candidate, pts, Je, new_grad)
            if w_new >= w or step < 1e-12 * eta:
                break
            step *= 0.5
        moved = 0.0
        for k in range(n):
            moved = max(moved, abs(candidate[k] - theta[k]))
            theta[k] = candidate[k]
            grad[k] = new_grad[k]
        w = w_new
        if moved <= xtol:
            break
    return w


# --------------------------------------------------------------------------- controller


@nb.njit(cache=True, fastmath=False)
def _repel_one(
    p,
    j,
    distance,
    thickness,
    strength,
    exponent,
    w_t,
    w_n,
    normal,
    tangent,
    d_abort,
    ee_speed,
    lam,
    active,
):  # pragma: no cover - compiled
    """Eqs. (23)-(24) for point p with the field parameters in row j of the tables (-1: none).

    Writes lam[p] and active[p]; returns the point's depth into the field as a fraction of its
    thickness (0 outside the field).
    """
    lam[p, 0] = 0.0
    lam[p, 1] = 0.0
    active[p] = False
    if j < 0:
        return 0.0
    t = thickness[j]
    d = distance[p]
    if d > d_abort + t:
        return 0.0
    ratio = (d - d_abort) / t
    if ratio < 0.0:
        ratio = 0.0
    active[p] = True
    k = strength[j] * ee_speed * (1.0 - ratio ** exponent[j])
    lam[p, 0] = k * (w_t[j] * tangent[p, 0] + w_n[j] * normal[p, 0])
    lam[p, 1] = k * (w_t[j] * tangent[p, 1] + w_n[j] * normal[p, 1])
    return 1.0 - ratio


@nb.njit(cache=True, fastmath=False)
def repel_kernel(
    distance,
    wall,
    thickness,
    strength,
    exponent,
    w_t,
    w_n,
    normal,
    tangent,
    d_abort,
    ee_speed,
    lam,
    active,
):  # pragma: no cover - compiled
    """Repelling velocities, eqs. (23)-(24), of N points from per-wall field tables, in place.

    Point p is in the field of wall ``wall[p]`` (-1: no wall near); the tables are indexed by
    wall, with a last sentinel entry that index -1 reads (see
    :class:`~armbox_gym.core.controller.FieldTables`).

    Args:
        distance: (N,) clearance of each point to its nearest wall, cm (inf: none near).
        wall: (N,) integer index of that wall, -1 for none.
        thickness: (W+1,) field thickness t_j per wall, cm.
        strength: (W+1,) V_j per wall, dimensionless.
        exponent: (W+1,) E per wall.
        w_t: (W+1,) tangent weight of u_j = w_t t + w_n n per wall (eq. 23).
        w_n: (W+1,) normal weight per wall.
        normal: (N, 2) unit normal of each point's wall into free space.
        tangent: (N, 2) unit tangent of each point's wall.
        d_abort: crash distance d_ABORT, cm.
        ee_speed: end-effector speed V_e, cm per step.
        lam: (N, 2) written: Lambda_dot_i = K_j u_j, cm per step (0 outside every field).
        active: (N,) bool written: which points are inside a field.

    Returns:
        The field depth: the sum over the points inside a field of 1 - max(d - d_ABORT, 0) / t_j,
        each point's depth as a fraction of its field's thickness (1 at d_ABORT).
    """
    depth = 0.0
    for p in range(distance.shape[0]):
        depth += _repel_one(
            p,
            wall[p],
            distance,
            thickness,
            strength,
            exponent,
            w_t,
            w_n,
            normal,
            tangent,
            d_abort,
            ee_speed,
            lam,
            active,
        )
    return depth


@nb.njit(cache=True, fastmath=False)
def repel_points_kernel(
    distance,
    thickness,
    strength,
    exponent,
    w_t,
    w_n,
    normal,
    tangent,
    d_abort,
    ee_speed,
    lam,
    active,
):  # pragma: no cover - compiled
    """Eqs. (23)-(24) like :func:`repel_kernel`, with each point's own field parameters.

    Args:
        distance: (N,) clearance of each point, cm.
        thickness: (N,) t_j of each point's field, cm.
        strength: (N,) V_j, dimensionless.
        exponent: (N,) E.
        w_t: (N,) tangent weights of u_j (eq. 23).
        w_n: (N,) normal weights of u_j.
        normal: (N, 2) unit normals into free space.
        tangent: (N, 2) unit tangents.
        d_abort: crash distance d_ABORT, cm.
        ee_speed: end-effector speed V_e, cm per step.
        lam: (N, 2) written, cm per step.
        active: (N,) bool written.

    Returns:
        The field depth, as for :func:`repel_kernel`.
    """
    depth = 0.0
    for p in range(distance.shape[0]):
        depth += _repel_one(
            p,
            p,
            distance,
            thickness,
            strength,
            exponent,
            w_t,
            w_n,
            normal,
            tangent,
            d_abort,
            ee_speed,
            lam,
            active,
        )
    return depth


@nb.njit(cache=True, fastmath=False)
def step_kernel(
    lengths,
    angles,
    x_dot,
    lam,
    active,
    single,
    pts,
    Jp,
    Jinv,
    G,
    Ginv,
    theta_dot,
    null,
    self_field,
):  # pragma: no cover - compiled
    """One step of the multi-point null-space law, eq. (20) (eq. (19) when ``single``), in place.

    theta_dot = J_e^# x_dot_e + sum_i [J_oi (I - J_e^# J_e)]^# Lambda_dot_i over the active
    obstacle-avoidance points i (points 2..n-1, N = n - 2).

    Args:
        lengths: (n,) link lengths, cm (no zero-length links).
        angles: (n,) relative joint angles, rad.
        x_dot: (2,) desired end-effector velocity, cm per step.
        lam: (N, 2) commanded obstacle-avoidance velocities Lambda_dot_i, cm per step (with
            ``single``, the desired point velocities x_dot_o of eq. (19) instead).
        active: (N,) bool, which points are in a field (the others contribute nothing).
        single: use eq. (19) instead of eq. (20).
        pts: (n+1, 2) scratch, cm.
        Jp: (2, n) scratch for J_e.
        Jinv: (n, 2) scratch for J_e^#.
        G: (2, n) scratch for G_i.
        Ginv: (n, 2) scratch for G_i^#.
        theta_dot: (n,) written: joint velocities, rad per step.
        null: (n,) written: their null-space part, rad per step.
        self_field: (5,) the self-avoidance field (beyond the paper; :func:`self_repel_kernel`):
            link radius (cm), thickness (cm), strength V (dimensionless), exponent E and the
            end-effector speed V_e (cm per step); a strength of 0 turns it off.

    Returns:
        (coar, damped, min_rank): COAR of eq. (22) (the self-avoidance term counted in the
        null-space part), whether J_e^# was damped, and the lowest numerical rank of the active
        G_i (2 when none is active).
    """
    return step_into_kernel(
        lengths, angles, x_dot, lam, active, single, pts, Jp, Jinv, G, Ginv, theta_dot, null,
        np.empty((2, lengths.shape[0])), self_field,
    )  # fmt: skip


@nb.njit(cache=True, fastmath=False)
def step_into_kernel(
    lengths, angles, x_dot, lam, active, single, pts, Jp, Jinv, G, Ginv, theta_dot, null, Jo,
    self_field,
):  # fmt: skip  # pragma: no cover - compiled
    """Eq. (20) as :func:`step_kernel`, with its scratch array ``Jo`` given: no allocation.

    ``Jo`` is (2, n) scratch for the obstacle-avoidance points' Jacobians; the other arguments
    and the result are :func:`step_kernel`'s. On return ``pts``, ``Jp`` and ``Jinv`` hold the
    arm's points (base at the origin), J_e and J_e^# at ``angles``, which
    :func:`coar_of_jacobian_kernel` reuses.
    """
    n = lengths.shape[0]
    fk_kernel(lengths, angles, 0.0, 0.0, pts)
    jacobian_kernel(pts, n, Jp)
    damped, _ = pinv_kernel(Jp, Jinv)
    # Range-space part J_e^# x_dot_e.
    base_norm2 = 0.0
    for i in range(n):
        v = Jinv[i, 0] * x_dot[0] + Jinv[i, 1] * x_dot[1]
        theta_dot[i] = v
        null[i] = 0.0
        base_norm2 += v * v
    min_rank = 2
    n_obs = lam.shape[0]
    for p in range(n_obs):
        if not active[p]:
            continue
        k = p + 2
        jacobian_kernel(pts, k, Jo)
        # G = J_o (I - J_e^# J_e) = J_o - (J_o J_e^#) J_e, computed without forming the n x n P.
        m00 = 0.0
        m01 = 0.0
        m10 = 0.0
        m11 = 0.0
        for i in range(k):  # J_o is zero beyond column k
            m00 += Jo[0, i] * Jinv[i, 0]
            m01 += Jo[0, i] * Jinv[i, 1]
            m10 += Jo[1, i] * Jinv[i, 0]
            m11 += Jo[1, i] * Jinv[i, 1]
        for i in range(n):
            G[0, i] = Jo[0, i] - (m00 * Jp[0, i] + m01 * Jp[1, i])
            G[1, i] = Jo[1, i] - (m10 * Jp[0, i] + m11 * Jp[1, i])
        rank = truncated_pinv_kernel(G, Ginv)
        if rank < min_rank:
            min_rank = rank
        l0 = lam[p, 0]
        l1 = lam[p, 1]
        if single:
            # Eq. (19): Lambda_dot = x_dot_o - J_o J_e^# x_dot_e, with x_dot_o = K u.
            l0 -= m00 * x_dot[0] + m01 * x_dot[1]
            l1 -= m10 * x_dot[0] + m11 * x_dot[1]
        for i in range(n):
            null[i] += Ginv[i, 0] * l0 + Ginv[i, 1] * l1
    if self_field[2] > 0.0:  # self-avoidance (beyond the paper), G as scratch
        self_repel_kernel(pts, Jp, Jinv, self_field, G, null)
    null_norm2 = 0.0
    for i in range(n):
        theta_dot[i] += null[i]
        null_norm2 += null[i] * null[i]
    if base_norm2 > 0.0:
        coar = math.sqrt(null_norm2 / base_norm2)
    else:
        coar = 0.0
    return coar, damped, min_rank


@nb.njit(cache=True, fastmath=False)
def segment_closest_kernel(ax, ay, bx, by, cx, cy, dx, dy):  # pragma: no cover - compiled
    """The closest points of segments a-b and c-d (Ericson's closed form), non-degenerate.

    Both segments must have non-zero length (links of the reduced arm).

    Args:
        ax: x of the first segment's end a, cm.
        ay: y of a, cm.
        bx: x of its other end b, cm.
        by: y of b, cm.
        cx: x of the second segment's end c, cm.
        cy: y of c, cm.
        dx: x of its other end d, cm.
        dy: y of d, cm.

    Returns:
        (distance, s, u): the least distance, cm (0 where they cross), and the closest points'
        parameters, a + s (b - a) and c + u (d - c), s and u in [0, 1].
    """
    d1x = bx - ax
    d1y = by - ay
    d2x = dx - cx
    d2y = dy - cy
    rx = ax - cx
    ry = ay - cy
    aa = d1x * d1x + d1y * d1y
    ee = d2x * d2x + d2y * d2y
    ff = d2x * rx + d2y * ry
    cc = d1x * rx + d1y * ry
    bb = d1x * d2x + d1y * d2y
    denom = aa * ee - bb * bb
    s = 0.0
    if denom > 0.0:
        s = min(max((bb * ff - cc * ee) / denom, 0.0), 1.0)
    u = (bb * s + ff) / ee
    if u < 0.0:
        u = 0.0
        s = min(max(-cc / aa, 0.0), 1.0)
    elif u > 1.0:
        u = 1.0
        s = min(max((bb - cc) / aa, 0.0), 1.0)
    px = ax + s * d1x - (cx + u * d2x)
    py = ay + s * d1y - (cy + u * d2y)
    return math.sqrt(px * px + py * py), s, u


@nb.njit(cache=True, fastmath=False)
def self_repel_kernel(pts, Jp, Jinv, self_field, scratch, null):  # pragma: no cover - compiled
    """Self-avoidance (beyond the paper): link pairs pushed apart through the null space, in place.

    For every pair of non-neighbour links (i, j), i + 2 <= j, whose surfaces (capsules of
    radius r about the centre lines) are less than the thickness t apart, with closest
    centre-line points c_i, c_j at distance d > 0 and unit direction n = (c_j - c_i) / d:

    * the pair's distance rate is d_dot = J_d theta_dot with J_d = n^T (J_cj - J_ci), the
      closest points' Jacobians (eq. 2 for a point on a link; by the envelope theorem this is
      the gradient of the distance);
    * the commanded rate is K = V V_e [1 - (max(d - 2 r, 0) / t)^E] (eq. 24's shape, the gap
      d - 2 r in place of d - d_ABORT), V_e the end-effector speed;
    * like an obstacle-avoidance point of eq. (20), it enters through the end effector's null
      space: null += g^# K with g = J_d (I - J_e^# J_e), a row, g^# = g^T / (g g^T), skipped
      (rank 0) when |g| <= RANK_RCOND |J_d|. The end effector's velocity is unchanged.

    Only the joints between the two links, i+1..j, move c_j relative to c_i, so J_d is zero in
    columns 0..i. Crossing centre lines (d = 0) have no direction and are skipped.

    Args:
        pts: (n+1, 2) the arm's points, cm (any base: distances do not depend on it).
        Jp: (2, n) J_e at the pose, cm/rad.
        Jinv: (n, 2) J_e^#, rad/cm.
        self_field: (5,) link radius r (cm), thickness t (cm, > 0), strength V, exponent E,
            end-effector speed V_e (cm per step).
        scratch: (2, n) scratch (rows J_d and g).
        null: (n,) the null-space velocity, rad per step, added to.

    Returns:
        The number of pairs pushed.
    """
    n = pts.shape[0] - 1
    radius = self_field[0]
    thick = self_field[1]
    strength = self_field[2]
    expo = self_field[3]
    speed = self_field[4]
    reach = 2.0 * radius + thick
    pushed = 0
    for i in range(n - 2):
        ax, ay, bx, by = pts[i, 0], pts[i, 1], pts[i + 1, 0], pts[i + 1, 1]
        for j in range(i + 2, n):
            cx, cy, dx, dy = pts[j, 0], pts[j, 1], pts[j + 1, 0], pts[j + 1, 1]
            if (
                min(ax, bx) - max(cx, dx) > reach
                or min(cx, dx) - max(ax, bx) > reach
                or min(ay, by) - max(cy, dy) > reach
                or min(cy, dy) - max(ay, by) > reach
            ):
                continue
            dist, s, u = segment_closest_kernel(ax, ay, bx, by, cx, cy, dx, dy)
            gap = dist - 2.0 * radius
            if gap > thick or not dist > 0.0:
                continue
            pix = ax + s * (bx - ax)
            piy = ay + s * (by - ay)
            pjx = cx + u * (dx - cx)
            pjy = cy + u * (dy - cy)
            nx = (pjx - pix) / dist
            ny = (pjy - piy) / dist
            ratio = gap / thick if gap > 0.0 else 0.0
            k = strength * speed * (1.0 - ratio**expo)
            # J_d: column m is n . (z x (c_j - p_m)) for i < m <= j, else 0
            jj = 0.0
            q0 = 0.0
            q1 = 0.0
            for m in range(n):
                v = 0.0
                if i < m <= j:
                    v = ny * (pjx - pts[m, 0]) - nx * (pjy - pts[m, 1])
                scratch[0, m] = v
                jj += v * v
                q0 += v * Jinv[m, 0]
                q1 += v * Jinv[m, 1]
            gg = 0.0
            for m in range(n):
                g = scratch[0, m] - (q0 * Jp[0, m] + q1 * Jp[1, m])
                scratch[1, m] = g
                gg += g * g
            if not gg > (RANK_RCOND * RANK_RCOND) * jj:
                continue
            f = k / gg
            for m in range(n):
                null[m] += scratch[1, m] * f
            pushed += 1
    return pushed


@nb.njit(cache=True, fastmath=False)
def coar_kernel(lengths, angles, theta_dot, pts, Jp, Jinv):  # pragma: no cover - compiled
    """COAR of an applied joint velocity, ||(I - J^# J) theta_dot|| / ||J^# J theta_dot|| (eq. 22).

    Args:
        lengths: (n,) link lengths, cm.
        angles: (n,) relative joint angles, rad.
        theta_dot: (n,) joint velocity, rad per step.
        pts: (n+1, 2) scratch, cm.
        Jp: (2, n) scratch for J_e.
        Jinv: (n, 2) scratch for J_e^#.

    Returns:
        (coar, w, fastest): also the manipulability at ``angles`` (eq. 28, cm^2) and
        max_i |theta_dot_i| in rad per step (inf, with NaN COAR and w, if an entry is not
        finite).
    """
    n = lengths.shape[0]
    for i in range(n):
        if not abs(theta_dot[i]) < math.inf:  # NaN or inf
            return math.nan, math.nan, math.inf
    fk_kernel(lengths, angles, 0.0, 0.0, pts)
    jacobian_kernel(pts, n, Jp)
    pinv_kernel(Jp, Jinv)
    return coar_of_jacobian_kernel(theta_dot, Jp, Jinv)


@nb.njit(cache=True, fastmath=False)
def coar_of_jacobian_kernel(theta_dot, Jp, Jinv):  # pragma: no cover - compiled
    """:func:`coar_kernel` from J_e and J_e^# already at the pose: the same result, bit for bit.

    :func:`step_into_kernel` leaves them at the pose it was given.

    Args:
        theta_dot: (n,) joint velocity, rad per step.
        Jp: (2, n) J_e at the pose, cm/rad.
        Jinv: (n, 2) J_e^# (:func:`pinv_kernel` of ``Jp``).
    """
    n = theta_dot.shape[0]
    fastest = 0.0
    for i in range(n):
        v = abs(theta_dot[i])
        if not v < math.inf:  # NaN or inf
            return math.nan, math.nan, math.inf
        if v > fastest:
            fastest = v
    xd0 = 0.0
    xd1 = 0.0
    for i in range(n):
        xd0 += Jp[0, i] * theta_dot[i]
        xd1 += Jp[1, i] * theta_dot[i]
    r2 = 0.0
    q2 = 0.0
    for i in range(n):
        r = Jinv[i, 0] * xd0 + Jinv[i, 1] * xd1
        q = theta_dot[i] - r
        r2 += r * r
        q2 += q * q
    a, b, c = gram(Jp)
    w = math.sqrt(max(a * c - b * b, 0.0))
    coar = math.sqrt(q2 / r2) if r2 > 0.0 else 0.0
    return coar, w, fastest


# --------------------------------------------------------------------------- scalar helpers

_T27 = 134217729.0
"""2**27 + 1, Veltkamp's splitting constant (CPython's ``vector_norm``)."""


@nb.njit(cache=True, fastmath=False)
def hypot_kernel(x, y):  # pragma: no cover - compiled
    """``math.hypot(x, y)`` as CPython 3.10-3.11 computes it, to the last bit, in numba.

    numba's ``math.hypot`` calls the C library's ``hypot``, which differs from CPython's in the
    last bit for about one pair in 200; the task (:mod:`armbox_gym.sim.task`) measures target
    distances with Python's, so the compiled evaluator uses this transcription of CPython's
    ``vector_norm`` (lossless scaling by a power of two, Veltkamp splitting, compensated sums
    and one differential correction). CPython 3.12 changed the algorithm (to fused
    multiply-adds); ``tests/sim/test_compiled.py`` checks the two agree on the running interpreter.

    Args:
        x: first coordinate (of a 2-vector (x, y)).
        y: second coordinate.

    Returns:
        sqrt(x^2 + y^2), inf if either is infinite, NaN if either is NaN (and none infinite).
    """
    ax = abs(x)
    ay = abs(y)
    if math.isinf(ax) or math.isinf(ay):
        return math.inf
    if math.isnan(ax) or math.isnan(ay):
        return math.nan
    mx = ax if ax > ay else ay
    if mx == 0.0:
        return mx
    _, max_e = math.frexp(mx)
    if max_e >= -1023:
        scale = math.ldexp(1.0, -max_e)
        csum = 1.0
        frac1 = 0.0
        frac2 = 0.0
        frac3 = 0.0
        for k in range(2):
            v = (ax if k == 0 else ay) * scale
            t = v * _T27
            hi = t - (t - v)
            lo = v - hi
            v = hi * hi
            old = csum
            csum += v
            frac1 += (old - csum) + v
            v = 2.0 * hi * lo
            old = csum
            csum += v
            frac2 += (old - csum) + v
            frac3 += lo * lo
        h = math.sqrt(csum - 1.0 + (frac1 + frac2 + frac3))
        t = h * _T27
        hi = t - (t - h)
        lo = h - hi
        v = -hi * hi
        old = csum
        csum += v
        frac1 += (old - csum) + v
        v = -2.0 * hi * lo
        old = csum
        csum += v
        frac2 += (old - csum) + v
        v = -lo * lo
        old = csum
        csum += v
        frac3 += (old - csum) + v
        v = csum - 1.0 + (frac1 + frac2 + frac3)
        return (h + v / (2.0 * h)) / scale
    csum = 1.0
    frac1 = 0.0
    for k in range(2):
        v = (ax if k == 0 else ay) / mx
        v = v * v
        old = csum
        csum += v
        frac1 += (old - csum) + v
    return mx * math.sqrt(csum - 1.0 + frac1)


@nb.njit(cache=True, fastmath=False)
def pairwise_sum_kernel(a, start, count):  # pragma: no cover - compiled
    """``numpy.sum(a[start:start + count])`` of a 1-D float64 array, to the last bit.

    NumPy's pairwise summation (``pairwise_sum_DOUBLE``: eight accumulators in blocks of up to
    128 elements, halves of larger spans in multiples of eight), which is what ``np.sum`` and
    ``np.mean`` of a contiguous float64 array run; the compiled evaluator sums its per-step logs
    with it so its measures (eqs. 26-30) equal :func:`armbox_gym.core.metrics.trajectory_measures`
    exactly.

    Args:
        a: (m,) float64 array.
        start: index of the first element summed.
        count: number of elements summed (0 gives 0.0).
    """
    if count < 8:
        res = 0.0
        for i in range(count):
            res += a[start + i]
        return res
    if count <= 128:
        r0 = a[start]
        r1 = a[start + 1]
        r2 = a[start + 2]
        r3 = a[start + 3]
        r4 = a[start + 4]
        r5 = a[start + 5]
        r6 = a[start + 6]
        r7 = a[start + 7]
        i = 8
        m = count - (count % 8)
        while i < m:
            j = start + i
            r0 += a[j]
            r1 += a[j + 1]
            r2 += a[j + 2]
            r3 += a[j + 3]
            r4 += a[j + 4]
            r5 += a[j + 5]
            r6 += a[j + 6]
            r7 += a[j + 7]
            i += 8
        res = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
        while i < count:
            res += a[start + i]
            i += 1
        return res
    half = count // 2
    half -= half % 8
    return pairwise_sum_kernel(a, start, half) + pairwise_sum_kernel(a, start + half, count - half)
