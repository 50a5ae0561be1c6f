"""Kinematics of an n-DOF planar arm: eqs. (1)-(5), (28) and (31)-(32) of the paper.

Conventions (units: cm and rad):

* ``lengths`` has shape (n,), 1 <= n <= 10, link lengths in cm, base to end effector. A zero
  length is allowed: it removes a degree of freedom (paper section 4), see :func:`reduce_design`.
* ``angles`` has shape (n,), *relative* joint angles in rad; joint i sits at the start of link i
  and the absolute orientation of link i is ``sum(angles[:i+1])``.
* Points are numbered 0..n: point 0 is the base (joint 1), point k (1 <= k < n) is joint k+1,
  point n is the end effector. The obstacle-avoidance points of eq. (20) are the joints from the
  third on, i.e. points 2..n-1 (N = n - 2 of them).

The functions here are plain NumPy front ends over small compiled kernels (numba) shared with
the controller, so that every caller uses the same arithmetic.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numba as nb
import numpy as np

from armbox_gym.core.types import FloatArray

MAX_LINKS = 10
"""The largest arm armbox simulates (the paper's hyperredundant design has 10 DOF)."""

SINGULAR_RATIO = 1e-6
"""Near-singularity threshold of :func:`pseudo_inverse` (dimensionless).

The closed form (5) is used while ``det(J J^T) >= SINGULAR_RATIO * (trace(J J^T) / 2)**2``.
For the 2x2 matrix ``J J^T`` with eigenvalues l1 >= l2 that ratio is ``4 l1 l2 / (l1 + l2)^2``,
about ``4 (s2 / s1)^2`` in singular values of J, so the switch happens when J's condition number
exceeds about 2,000. Being relative, it does not depend on the arm's size.
"""

DLS_DAMPING = 1e-3
"""Damping of the damped-least-squares fallback: ``lambda^2 = DLS_DAMPING * trace(J J^T) / 2``."""

RANK_RCOND = 1e-3
"""Relative cut-off on singular values for :func:`truncated_pseudo_inverse` (like numpy's rcond)."""


def validate_lengths(lengths: Sequence[float] | FloatArray, *, name: str = "lengths") -> FloatArray:
    """Check link lengths and return them as a float64 array of shape (n,).

    Raises:
        ValueError: naming the bad entry, if a length is negative, NaN or infinite, if there are
            not 1..10 links, if all are zero, or if the input is not a flat sequence of numbers.
    """
    try:
        arr = np.asarray(lengths, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a sequence of numbers (cm), got {lengths!r}") from exc
    if arr.ndim != 1:
        raise ValueError(f"{name} must be one-dimensional, got shape {arr.shape}")
    if not 1 <= arr.size <= MAX_LINKS:
        raise ValueError(f"{name} must have 1 to {MAX_LINKS} links, got {arr.size}")
    for i, v in enumerate(arr):
        if not math.isfinite(v):
            raise ValueError(f"{name}[{i}] is {v}: link lengths must be finite (cm)")
        if v < 0:
            raise ValueError(f"{name}[{i}] is {v}: link lengths must not be negative (cm)")
    if not np.any(arr > 0):
        raise ValueError(f"{name} are all zero: an arm needs at least one link")
    return arr


def _as_angles(angles: Sequence[float] | FloatArray, n: int) -> FloatArray:
    arr = np.asarray(angles, dtype=np.float64)
    if arr.shape != (n,):
        raise ValueError(f"angles must have shape ({n},) to match the links, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"angles must be finite (rad), got {arr}")
    return arr


def dof(lengths: Sequence[float] | FloatArray) -> int:
    """Degrees of freedom of a design: the number of non-zero links."""
    return int(np.count_nonzero(validate_lengths(lengths)))


def reduce_design(
    lengths: Sequence[float] | FloatArray, angles: Sequence[float] | FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Remove zero-length links, keeping the shape of the rest of the arm.

    A zero-length link makes its joint coincide with the next one, so the two relative angles
    act as one: the removed link's angle is added to the next remaining joint (a trailing zero
    link is simply dropped). This is how a search "eliminates links" (paper section 4).

    Returns:
        (lengths, angles) of the reduced arm, each of shape (dof,).

    >>> reduce_design([100.0, 0.0, 50.0], [0.1, 0.2, 0.3])
    (array([100.,  50.]), array([0.1, 0.5]))
    """
    lengths_a = validate_lengths(lengths)
    angles_a = _as_angles(angles, lengths_a.size)
    keep_l: list[float] = []
    keep_a: list[float] = []
    carry = 0.0
    for length, angle in zip(lengths_a, angles_a, strict=True):
        if length == 0.0:
            carry += angle
            continue
        keep_l.append(float(length))
        keep_a.append(float(angle + carry))
        carry = 0.0
    return np.array(keep_l), np.array(keep_a)


# --------------------------------------------------------------------------- compiled kernels


@nb.njit(cache=True, fastmath=False)
def _fk_kernel(lengths, angles, base_x, base_y, out):  # pragma: no cover - compiled
    """Eq. (1) for every point: out[k] = position of point k, shape (n+1, 2)."""
    n = lengths.shape[0]
    out[0, 0] = base_x
    out[0, 1] = base_y
    phi = 0.0
    for i in range(n):
        phi += angles[i]
        out[i + 1, 0] = out[i, 0] + lengths[i] * math.cos(phi)
        out[i + 1, 1] = out[i, 1] + lengths[i] * math.sin(phi)


@nb.njit(cache=True, fastmath=False)
def _jacobian_kernel(points, k, out):  # pragma: no cover - compiled
    """Eq. (2) for point k: column i is z x (p_k - p_i) for joints i < k, else 0; out (2, n)."""
    n = points.shape[0] - 1
    for i in range(n):
        if i < k:
            out[0, i] = -(points[k, 1] - points[i, 1])
            out[1, i] = points[k, 0] - points[i, 0]
        else:
            out[0, i] = 0.0
            out[1, i] = 0.0


@nb.njit(cache=True, fastmath=False)
def _gram(J):  # pragma: no cover - compiled
    """The symmetric 2x2 matrix J J^T as (a, b, c) = ([0,0], [0,1], [1,1])."""
    a = 0.0
    b = 0.0
    c = 0.0
    for i in range(J.shape[1]):
        a += J[0, i] * J[0, i]
        b += J[0, i] * J[1, i]
        c += J[1, i] * J[1, i]
    return a, b, c


@nb.njit(cache=True, fastmath=False)
def _pinv_kernel(J, out):  # pragma: no cover - compiled
    """Eq. (5), J^T (J J^T)^-1, with a damped-least-squares fallback; out (n, 2).

    Returns (damped, det) where det = det(J J^T).
    """
    a, b, c = _gram(J)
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
def _truncated_pinv_kernel(G, out):  # pragma: no cover - compiled
    """Moore-Penrose pseudo-inverse of a 2xn matrix of rank 0, 1 or 2; out (n, 2).

    Closed-form eigen-decomposition of G G^T = V diag(l1, l2) V^T; G^# = G^T V diag(1/l) V^T over
    the eigenvalues whose singular value exceeds RANK_RCOND times the largest (numpy.linalg.pinv
    with that rcond gives the same). Returns the numerical rank.
    """
    a, b, c = _gram(G)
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


# --------------------------------------------------------------------------- public functions


def forward_kinematics(
    lengths: Sequence[float] | FloatArray,
    angles: Sequence[float] | FloatArray,
    base: Sequence[float] | FloatArray = (0.0, 0.0),
) -> FloatArray:
    """Positions of the base, every joint and the end effector, eq. (1).

    Args:
        lengths: (n,) link lengths, cm.
        angles: (n,) relative joint angles, rad.
        base: (2,) base position, cm.

    Returns:
        (n+1, 2) positions in cm; row 0 is the base, row n the end effector.

    >>> forward_kinematics([1.0, 1.0], [0.0, np.pi / 2]).round(12)
    array([[0., 0.],
           [1., 0.],
           [1., 1.]])
    """
    lengths_a = validate_lengths(lengths)
    angles_a = _as_angles(angles, lengths_a.size)
    out = np.empty((lengths_a.size + 1, 2))
    _fk_kernel(lengths_a, angles_a, float(base[0]), float(base[1]), out)
    return out


def point_jacobians(
    lengths: Sequence[float] | FloatArray, angles: Sequence[float] | FloatArray
) -> FloatArray:
    """Jacobians of every point (base, joints, end effector) with respect to the angles, eq. (2).

    Returns:
        (n+1, 2, n): ``J[k] = d points[k] / d angles``, cm/rad. ``J[n]`` is J_e of eq. (3);
        ``J[0]`` is zero (the base does not move).
    """
    points = forward_kinematics(lengths, angles)
    n = points.shape[0] - 1
    out = np.empty((n + 1, 2, n))
    for k in range(n + 1):
        _jacobian_kernel(points, k, out[k])
    return out


def end_effector_jacobian(
    lengths: Sequence[float] | FloatArray, angles: Sequence[float] | FloatArray
) -> FloatArray:
    """J_e of eq. (3): (2, n), cm/rad."""
    points = forward_kinematics(lengths, angles)
    out = np.empty((2, points.shape[0] - 1))
    _jacobian_kernel(points, points.shape[0] - 1, out)
    return out


class PseudoInverse(NamedTuple):
    """Result of :func:`pseudo_inverse`."""

    matrix: FloatArray
    """(n, 2) the pseudo-inverse J^#."""
    damped: bool
    """True when J was near-singular and damped least squares was used instead of eq. (5)."""
    det: float
    """det(J J^T) (cm^4 for an end-effector Jacobian)."""


def _as_2xn(J: FloatArray) -> FloatArray:
    arr = np.ascontiguousarray(J, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[0] != 2:
        raise ValueError(f"expected a 2xn matrix, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError("matrix has NaN or infinite entries")
    return arr


def pseudo_inverse(J: FloatArray) -> PseudoInverse:
    """J^# = J^T (J J^T)^-1 (eq. 5) for a 2xn Jacobian, damped near a singularity.

    Below the relative threshold :data:`SINGULAR_RATIO` on det(J J^T), the damped least-squares
    inverse J^T (J J^T + lambda^2 I)^-1 with lambda^2 = :data:`DLS_DAMPING` * trace(J J^T) / 2 is
    returned instead and ``damped`` is True. The result is always finite.
    """
    arr = _as_2xn(J)
    out = np.empty((arr.shape[1], 2))
    damped, det = _pinv_kernel(arr, out)
    return PseudoInverse(out, bool(damped), float(det))


def truncated_pseudo_inverse(G: FloatArray) -> tuple[FloatArray, int]:
    """Moore-Penrose pseudo-inverse of a 2xn matrix that may have rank 0, 1 or 2.

    Used for G_i = J_oi (I - J_e^# J_e) in eq. (20), which is rank-deficient by construction for
    the last obstacle-avoidance point. Singular values below :data:`RANK_RCOND` times the largest
    are dropped (as ``numpy.linalg.pinv(G, rcond=RANK_RCOND)`` would).

    Returns:
        ((n, 2) pseudo-inverse, numerical rank).
    """
    arr = _as_2xn(G)
    out = np.empty((arr.shape[1], 2))
    rank = _truncated_pinv_kernel(arr, out)
    return out, int(rank)


def null_space_projector(J: FloatArray) -> FloatArray:
    """I - J^# J, the projector onto the null space of J (eq. 4); (n, n)."""
    arr = _as_2xn(J)
    pinv = pseudo_inverse(arr).matrix
    return np.eye(arr.shape[1]) - pinv @ arr


def manipulability(J: FloatArray) -> float:
    """Yoshikawa's measure of manipulability sqrt(det(J J^T)), eq. (28); cm^2 for J_e."""
    arr = _as_2xn(J)
    a, b, c = _gram(arr)
    return math.sqrt(max(a * c - b * b, 0.0))


@nb.njit(cache=True, fastmath=False)
def _manipulability_gradient(lengths, angles, pts, Je, grad):  # pragma: no cover - compiled
    """w(theta) and its gradient, analytic; grad (n,).

    With w^2 = a c - b^2 (a, b, c the entries of J J^T), d(w^2)/d theta_k follows from the
    derivative of J's columns: d col_i / d theta_k = -(p_e - p_max(i,k)) for the column of
    joint i (the rotation of z x r by 90 degrees).
    """
    n = lengths.shape[0]
    _fk_kernel(lengths, angles, 0.0, 0.0, pts)
    _jacobian_kernel(pts, n, Je)
    a, b, c = _gram(Je)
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
def _gradient_ascent(lengths, theta, grad, w, eta, xtol, max_iter, pts, Je):  # pragma: no cover
    """Eq. (32) in place on theta: theta += eta * grad w, eta halved while a step would lose w.

    Stops when a step moves no joint by more than xtol rad; returns the final w.
    """
    n = theta.shape[0]
    candidate = np.empty(n)
    new_grad = np.empty(n)
    for _ in range(max_iter):
        step = eta
        while True:
            for k in range(n):
                candidate[k] = theta[k] + step * grad[k]
            w_new = _manipulability_gradient(lengths, candidate, pts, Je, new_grad)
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


def manipulability_gradient(
    lengths: Sequence[float] | FloatArray, angles: Sequence[float] | FloatArray
) -> tuple[float, FloatArray]:
    """The end-effector manipulability w(theta) (eq. 28) and its gradient, cm^2 and cm^2/rad."""
    lengths_a = validate_lengths(lengths)
    angles_a = _as_angles(angles, lengths_a.size)
    n = lengths_a.size
    grad = np.empty(n)
    w = _manipulability_gradient(lengths_a, angles_a, np.empty((n + 1, 2)), np.empty((2, n)), grad)
    return float(w), grad


def max_manipulability(
    lengths: Sequence[float] | FloatArray,
    start_angles: Sequence[float] | FloatArray | None = None,
    *,
    step_size: float | None = None,
    xtol: float = 1e-10,
    max_iter: int = 20000,
) -> tuple[float, FloatArray]:
    """Maximum manipulability of a design by gradient ascent, eqs. (31)-(32).

    theta_t = theta_{t-1} + eta * grad w(theta_{t-1}), stopped when a step moves no joint by more
    than ``xtol`` rad (eta is halved for a step that would decrease w). Zero-length links are
    removed first (they add nothing to w). The first joint does not change w, so only the shape
    matters.

    Args:
        lengths: (n,) link lengths, cm.
        start_angles: (n,) initial guess theta_0, rad; default a gentle curl of 60 degrees per
            joint, which sits in the basin of the global maximum for the arms armbox simulates.
        step_size: eta (rad per cm^2); default ``0.5 / sum(lengths)**2``, which converges without
            oscillation for the arms simulated here.
        xtol: largest joint change of a step at which to stop, rad.
        max_iter: iteration cap.

    Returns:
        (w_max in cm^2, the angles (of the reduced arm) at which it is reached).

    >>> w, th = max_manipulability([2.0, 3.0])
    >>> round(w, 9), round(float(abs(th[1])), 6)  # L1*L2 at theta2 = 90 degrees
    (6.0, 1.570796)
    """
    lengths_a = validate_lengths(lengths)
    n_full = lengths_a.size
    if start_angles is None:
        start = np.full(n_full, np.pi / 3)
        start[0] = 0.0
    else:
        start = _as_angles(start_angles, n_full)
    red_l, theta = reduce_design(lengths_a, start)
    n = red_l.size
    if n < 2:
        return 0.0, theta
    eta = step_size if step_size is not None else 0.5 / float(np.sum(red_l)) ** 2
    pts = np.empty((n + 1, 2))
    Je = np.empty((2, n))
    grad = np.empty(n)
    w = _manipulability_gradient(red_l, theta, pts, Je, grad)
    if w < 1e-9 * float(np.sum(red_l)) ** 2:
        # Start at a singularity: the gradient vanishes there, nudge off it.
        theta = theta + 0.3
        w = _manipulability_gradient(red_l, theta, pts, Je, grad)
    w = _gradient_ascent(red_l, theta, grad, w, eta, xtol, max_iter, pts, Je)
    return float(w), theta
