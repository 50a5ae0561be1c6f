"""Kinematics of an n-DOF planar arm: eqs. (1)-(5), (28) and (31)-(32) of the paper.

Conventions (units: cm and rad):

* ``lengths`` has shape (n,), 1 <= n <= 10, link lengths in cm, base to end effector. A zero
  length is allowed: it removes a degree of freedom (paper section 4), see :func:`reduce_design`.
* ``angles`` has shape (n,), *relative* joint angles in rad; joint i sits at the start of link i
  and the absolute orientation of link i is ``sum(angles[:i+1])``.
* Points are numbered 0..n: point 0 is the base (joint 1), point k (1 <= k < n) is joint k+1,
  point n is the end effector. The obstacle-avoidance points of eq. (20) are the joints from the
  third on, i.e. points 2..n-1 (N = n - 2 of them).

The functions here are plain NumPy front ends over the compiled kernels of
:mod:`armbox_gym.core.kernels`, shared with the controller, so that every caller uses the same
arithmetic. The thresholds :data:`SINGULAR_RATIO`, :data:`DLS_DAMPING` and :data:`RANK_RCOND`
are defined there and re-exported here.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np

from armbox_gym.core import design_space
from armbox_gym.core.kernels import (
    DLS_DAMPING,
    RANK_RCOND,
    SINGULAR_RATIO,
    fk_kernel,
    gradient_ascent_kernel,
    gram,
    jacobian_kernel,
    manipulability_gradient_kernel,
    pinv_kernel,
    truncated_pinv_kernel,
)
from armbox_gym.core.pose_kernels import fk_rows_kernel
from armbox_gym.core.types import FloatArray

__all__ = [
    "DLS_DAMPING",
    "MAX_LENGTH",
    "MAX_LINKS",
    "RANK_RCOND",
    "SINGULAR_RATIO",
    "PseudoInverse",
    "dof",
    "end_effector_jacobian",
    "forward_kinematics",
    "forward_kinematics_many",
    "manipulability",
    "manipulability_gradient",
    "max_manipulability",
    "null_space_projector",
    "point_jacobians",
    "pseudo_inverse",
    "reduce_angles",
    "reduce_design",
    "truncated_pseudo_inverse",
    "validate_lengths",
]

MAX_LINKS = 10
"""The largest arm armbox simulates (the paper's hyperredundant design has 10 DOF)."""

MAX_LENGTH = 1e6
"""The longest link, cm (ten kilometres): the one bound of a design's lengths.

The same number bounds every coordinate of a scene file
(:data:`armbox_gym.scene.validation.LIMIT`), so a design given to the API
(``evaluate_design``, the envs) meets the bound a scene file's ``initial_design`` does.
"""


def validate_lengths(lengths: Sequence[float] | FloatArray, *, name: str = "lengths") -> FloatArray:
    """Check link lengths and return them as a float64 array of shape (n,).

    Raises:
        ValueError: naming the bad entry, if a length is negative, NaN, infinite or over
            :data:`MAX_LENGTH` (1e6 cm), if there are not 1..10 links, if all are zero, or if
            the input is not a flat sequence of numbers.
    """
    try:
        arr = np.asarray(lengths, dtype=np.float64)
    except (TypeError, ValueError, OverflowError) as exc:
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
        if v > MAX_LENGTH:
            raise ValueError(f"{name}[{i}] is {v}: link lengths must be <= {MAX_LENGTH:,.0f} cm")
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
    """Degrees of freedom of a design: the number of non-zero links, lengths validated first."""
    return design_space.dof(validate_lengths(lengths).tolist())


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


def reduce_angles(lengths: Sequence[float] | FloatArray, angles: FloatArray) -> FloatArray:
    """(k, dof) the reduced angles of :func:`reduce_design` for k start poses of one design.

    The same sums in the same order as :func:`reduce_design` (a zero link's angle carried to
    the next kept joint), so row i equals ``reduce_design(lengths, angles[i])[1]`` to the bit.

    Args:
        lengths: (n,) link lengths, cm (validated).
        angles: (k, n) relative joint angles, rad.

    >>> reduce_angles([100.0, 0.0, 50.0], np.array([[0.1, 0.2, 0.3]]))
    array([[0.1, 0.5]])
    """
    arr = validate_lengths(lengths)
    rows = np.asarray(angles, dtype=np.float64)
    if rows.ndim != 2 or rows.shape[1] != arr.size:
        raise ValueError(f"angles must have shape (k, {arr.size}) to match the links")
    carry = np.zeros(rows.shape[0])
    cols = []
    for i, length in enumerate(arr):
        if length == 0.0:
            carry = carry + rows[:, i]
            continue
        cols.append(rows[:, i] + carry)
        carry = np.zeros(rows.shape[0])
    return np.stack(cols, axis=1)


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
    fk_kernel(lengths_a, angles_a, float(base[0]), float(base[1]), out)
    return out


def forward_kinematics_many(
    lengths: Sequence[float] | FloatArray,
    angles: FloatArray,
    base: Sequence[float] | FloatArray = (0.0, 0.0),
) -> FloatArray:
    """:func:`forward_kinematics` of one arm at k poses: (k, n+1, 2), cm.

    Row i equals ``forward_kinematics(lengths, angles[i], base)`` to the bit (the same kernel).

    Args:
        lengths: (n,) link lengths, cm.
        angles: (k, n) relative joint angles, rad.
        base: (2,) base position, cm.
    """
    lengths_a = validate_lengths(lengths)
    rows = np.asarray(angles, dtype=np.float64)
    if rows.ndim != 2 or rows.shape[1] != lengths_a.size or not np.all(np.isfinite(rows)):
        raise ValueError(f"angles must be (k, {lengths_a.size}) finite angles (rad)")
    out = np.empty((rows.shape[0], lengths_a.size + 1, 2))
    fk_rows_kernel(lengths_a, np.ascontiguousarray(rows), float(base[0]), float(base[1]), out)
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
        jacobian_kernel(points, k, out[k])
    return out


def end_effector_jacobian(
    lengths: Sequence[float] | FloatArray, angles: Sequence[float] | FloatArray
) -> FloatArray:
    """J_e of eq. (3): (2, n), cm/rad."""
    points = forward_kinematics(lengths, angles)
    out = np.empty((2, points.shape[0] - 1))
    jacobian_kernel(points, points.shape[0] - 1, out)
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
    damped, det = pinv_kernel(arr, out)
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
    rank = truncated_pinv_kernel(arr, out)
    return out, int(rank)


def null_space_projector(J: FloatArray) -> FloatArray:
    """I - J^# J, the projector onto the null space of J (eq. 4); (n, n)."""
    arr = _as_2xn(J)
    pinv = pseudo_inverse(arr).matrix
    return np.eye(arr.shape[1]) - pinv @ arr


def manipulability(J: FloatArray) -> float:
    """Yoshikawa's measure of manipulability sqrt(det(J J^T)), eq. (28); cm^2 for J_e."""
    arr = _as_2xn(J)
    a, b, c = gram(arr)
    return math.sqrt(max(a * c - b * b, 0.0))


def manipulability_gradient(
    lengths: Sequence[float] | FloatArray, angles: Sequence[float] | FloatArray
) -> tuple[float, FloatArray]:
    """The end-effector manipulability w(theta) (eq. 28) and its gradient, cm^2 and cm^2/rad."""
    lengths_a = validate_lengths(lengths)
    angles_a = _as_angles(angles, lengths_a.size)
    n = lengths_a.size
    grad = np.empty(n)
    w = manipulability_gradient_kernel(
        lengths_a, angles_a, np.empty((n + 1, 2)), np.empty((2, n)), grad
    )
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
    w = manipulability_gradient_kernel(red_l, theta, pts, Je, grad)
    if w < 1e-9 * float(np.sum(red_l)) ** 2:
        # Start at a singularity: the gradient vanishes there, nudge off it.
        theta = theta + 0.3
        w = manipulability_gradient_kernel(red_l, theta, pts, Je, grad)
    w = gradient_ascent_kernel(red_l, theta, grad, w, eta, xtol, max_iter, pts, Je)
    return float(w), theta
