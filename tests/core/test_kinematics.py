"""Kinematics (eqs. 1-5, 28, 31-32) against closed forms, finite differences and numpy."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from armbox_gym.core.kinematics import (
    dof,
    end_effector_jacobian,
    forward_kinematics,
    manipulability,
    manipulability_gradient,
    max_manipulability,
    null_space_projector,
    point_jacobians,
    pseudo_inverse,
    reduce_design,
    truncated_pseudo_inverse,
    validate_lengths,
)

# Lengths 0..150 cm (zeros included on purpose: a removed link), angles in [-pi, pi].
length = st.one_of(st.just(0.0), st.floats(0.0, 150.0, allow_nan=False))
angle = st.floats(-math.pi, math.pi, allow_nan=False)


@st.composite
def arms(draw, n_min=2, n_max=10):
    n = draw(st.integers(n_min, n_max))
    lengths = np.array(draw(st.lists(length, min_size=n, max_size=n)))
    if not np.any(lengths > 0):
        lengths[0] = 1.0
    angles = np.array(draw(st.lists(angle, min_size=n, max_size=n)))
    return lengths, angles


def random_arm(rng, n, low=20.0, high=150.0):
    """A random arm with no zero links and a pose kept away from singularities."""
    while True:
        lengths = rng.uniform(low, high, n)
        angles = rng.uniform(-np.pi, np.pi, n)
        J = end_effector_jacobian(lengths, angles)
        s = np.linalg.svd(J, compute_uv=False)
        if s[1] > 0.05 * s[0]:
            return lengths, angles


def fd_point_jacobians(lengths, angles, h=1e-6):
    """Central finite differences of forward_kinematics: (n+1, 2, n)."""
    n = len(angles)
    out = np.empty((n + 1, 2, n))
    for i in range(n):
        e = np.zeros(n)
        e[i] = h
        plus = forward_kinematics(lengths, angles + e)
        minus = forward_kinematics(lengths, angles - e)
        out[:, :, i] = (plus - minus) / (2 * h)
    return out


# --------------------------------------------------------------------------- forward kinematics


def test_forward_kinematics_two_link_closed_form():
    L1, L2, t1, t2 = 100.0, 75.0, 0.4, -1.1
    pts = forward_kinematics([L1, L2], [t1, t2])
    x = L1 * math.cos(t1) + L2 * math.cos(t1 + t2)
    y = L1 * math.sin(t1) + L2 * math.sin(t1 + t2)
    np.testing.assert_allclose(pts[0], [0.0, 0.0])
    np.testing.assert_allclose(pts[1], [L1 * math.cos(t1), L1 * math.sin(t1)], atol=1e-12)
    np.testing.assert_allclose(pts[2], [x, y], atol=1e-12)


def test_forward_kinematics_three_link_closed_form_and_shape():
    lengths = [3.0, 2.0, 1.0]
    angles = [math.pi / 2, -math.pi / 2, -math.pi / 2]
    pts = forward_kinematics(lengths, angles)
    assert pts.shape == (4, 2)
    # Up 3, right 2, down 1.
    np.testing.assert_allclose(pts, [[0, 0], [0, 3], [2, 3], [2, 2]], atol=1e-12)


def test_forward_kinematics_base_offset_translates_every_point():
    lengths, angles = [50.0, 40.0, 30.0], [0.3, 0.2, -0.9]
    base = np.array([12.5, -7.0])
    np.testing.assert_allclose(
        forward_kinematics(lengths, angles, base=base),
        forward_kinematics(lengths, angles) + base,
        atol=1e-12,
    )


def test_forward_kinematics_link_lengths_are_preserved():
    rng = np.random.default_rng(3)
    lengths, angles = rng.uniform(0, 150, 7), rng.uniform(-np.pi, np.pi, 7)
    pts = forward_kinematics(lengths, angles)
    np.testing.assert_allclose(np.linalg.norm(np.diff(pts, axis=0), axis=1), lengths, atol=1e-9)


# --------------------------------------------------------------------------- Jacobians


@settings(max_examples=150, deadline=None)
@given(arms())
def test_point_jacobians_match_finite_differences(arm):
    lengths, angles = arm
    J = point_jacobians(lengths, angles)
    fd = fd_point_jacobians(lengths, angles)
    assert J.shape == (len(lengths) + 1, 2, len(lengths))
    np.testing.assert_allclose(J, fd, atol=1e-5 * (1.0 + lengths.sum()))
    np.testing.assert_array_equal(J[0], 0.0)
    np.testing.assert_allclose(
        end_effector_jacobian(lengths, angles), fd[-1], atol=1e-5 * (1.0 + lengths.sum())
    )


# --------------------------------------------------------------------------- pseudo-inverse


@pytest.mark.parametrize("n", [2, 3, 5, 10])
def test_pseudo_inverse_is_right_inverse_and_matches_numpy(n):
    rng = np.random.default_rng(n)
    for _ in range(20):
        lengths, angles = random_arm(rng, n)
        J = end_effector_jacobian(lengths, angles)
        res = pseudo_inverse(J)
        assert not res.damped
        assert res.matrix.shape == (n, 2)
        np.testing.assert_allclose(J @ res.matrix, np.eye(2), atol=1e-10)
        np.testing.assert_allclose(res.matrix, np.linalg.pinv(J), rtol=1e-8, atol=1e-12)
        np.testing.assert_allclose(res.det, np.linalg.det(J @ J.T), rtol=1e-8)


def test_pseudo_inverse_gives_the_minimum_norm_solution():
    rng = np.random.default_rng(11)
    for n in (3, 5, 8):
        lengths, angles = random_arm(rng, n)
        J = end_effector_jacobian(lengths, angles)
        x_dot = rng.normal(size=2)
        theta_dot = pseudo_inverse(J).matrix @ x_dot
        np.testing.assert_allclose(J @ theta_dot, x_dot, atol=1e-10)
        P = null_space_projector(J)
        for _ in range(20):
            other = theta_dot + P @ rng.normal(size=n)
            np.testing.assert_allclose(J @ other, x_dot, atol=1e-9)  # also a solution
            assert np.linalg.norm(other) > np.linalg.norm(theta_dot)


@pytest.mark.parametrize("n", [3, 6, 10])
def test_null_space_projector_properties(n):
    rng = np.random.default_rng(100 + n)
    lengths, angles = random_arm(rng, n)
    J = end_effector_jacobian(lengths, angles)
    P = null_space_projector(J)
    np.testing.assert_allclose(P, P.T, atol=1e-12)
    np.testing.assert_allclose(P @ P, P, atol=1e-12)
    np.testing.assert_allclose(J @ P, 0.0, atol=1e-9)
    # Rank n - 2 (its trace, as an orthogonal projector).
    assert math.isclose(np.trace(P), n - 2, abs_tol=1e-9)


@pytest.mark.parametrize(
    "angles",
    [
        [0.3, 0.0, 0.0, 0.0],  # fully stretched
        [0.3, math.pi, 0.0, 0.0],  # folded back on itself
        [0.3, 1e-5, -1e-5, 1e-5],  # nearly stretched
    ],
)
def test_pseudo_inverse_damps_near_singularity(angles):
    J = end_effector_jacobian([100.0, 80.0, 60.0, 40.0], angles)
    res = pseudo_inverse(J)
    assert res.damped
    assert np.all(np.isfinite(res.matrix))
    # Damping bounds the joint speed: no larger than 1/lambda for a unit command.
    lam2 = 1e-3 * np.trace(J @ J.T) / 2
    assert np.linalg.norm(res.matrix, 2) <= 0.5 / math.sqrt(lam2) + 1e-12


def test_pseudo_inverse_of_zero_matrix_is_finite():
    res = pseudo_inverse(np.zeros((2, 4)))
    assert res.damped
    np.testing.assert_array_equal(res.matrix, 0.0)


# --------------------------------------------------------------------------- truncated pinv


def _truncated_cases():
    rng = np.random.default_rng(7)
    u = rng.normal(size=2)
    v = rng.normal(size=6)
    return [
        (rng.normal(size=(2, 6)), 2),
        (np.outer(u, v), 1),
        (np.outer([1.0, 0.0], v), 1),
        (np.outer([0.0, 3.0], v), 1),
        (np.outer([1.0, -1.0], v), 1),
        (np.outer(u, v) + 1e-7 * rng.normal(size=(2, 6)), 1),  # below rcond: dropped
        (np.zeros((2, 6)), 0),
    ]


@pytest.mark.parametrize(("G", "rank"), _truncated_cases())
def test_truncated_pseudo_inverse_matches_numpy(G, rank):
    M, r = truncated_pseudo_inverse(G)
    assert r == rank
    np.testing.assert_allclose(M, np.linalg.pinv(G, rcond=1e-3), atol=1e-10)


# --------------------------------------------------------------------------- manipulability


@pytest.mark.parametrize("t2", [0.0, 0.3, 1.0, math.pi / 2, 2.5, -1.2, math.pi])
def test_manipulability_of_two_link_closed_form(t2):
    L1, L2 = 90.0, 60.0
    w = manipulability(end_effector_jacobian([L1, L2], [0.7, t2]))
    assert math.isclose(w, L1 * L2 * abs(math.sin(t2)), rel_tol=1e-9, abs_tol=1e-8)


@settings(max_examples=100, deadline=None)
@given(arms())
def test_manipulability_gradient_matches_finite_differences(arm):
    # Compare d(w^2) = 2 w grad(w) against finite differences of det(J J^T): w^2 is smooth
    # everywhere, w is not at w = 0.
    lengths, angles = arm
    w, grad = manipulability_gradient(lengths, angles)
    J = end_effector_jacobian(lengths, angles)
    scale = (1.0 + lengths.sum()) ** 4
    # w^2 against det(J J^T): both carry cancellation error of order eps * scale at a singular
    # pose (w itself then differs by its square root, about 1e-3 cm^2 for a 1.5 m arm).
    assert math.isclose(
        w * w, max(np.linalg.det(J @ J.T), 0.0), rel_tol=1e-6, abs_tol=1e-12 * scale
    )
    h = 1e-6
    fd = np.empty(len(angles))
    for i in range(len(angles)):
        e = np.zeros(len(angles))
        e[i] = h
        Jp = end_effector_jacobian(lengths, angles + e)
        Jm = end_effector_jacobian(lengths, angles - e)
        fd[i] = (np.linalg.det(Jp @ Jp.T) - np.linalg.det(Jm @ Jm.T)) / (2 * h)
    np.testing.assert_allclose(2 * w * grad, fd, atol=1e-7 * scale)


def test_manipulability_gradient_two_link_closed_form():
    L1, L2, t2 = 90.0, 60.0, 0.8
    w, grad = manipulability_gradient([L1, L2], [0.3, t2])
    np.testing.assert_allclose(grad, [0.0, L1 * L2 * math.cos(t2)], atol=1e-9)


@pytest.mark.parametrize(("L1", "L2"), [(2.0, 3.0), (100.0, 50.0), (75.0, 75.0)])
def test_max_manipulability_two_link(L1, L2):
    w, th = max_manipulability([L1, L2])
    assert math.isclose(w, L1 * L2, rel_tol=1e-9)
    assert math.isclose(abs(th[1]), math.pi / 2, abs_tol=1e-5)


@pytest.mark.parametrize(
    "lengths", [(100.0, 110.0, 75.0, 60.0, 50.0), (50.0, 40.0, 30.0), (30.0,) * 8]
)
def test_max_manipulability_beats_random_poses_and_is_stationary(lengths):
    w_max, th = max_manipulability(lengths)
    rng = np.random.default_rng(5)
    samples = rng.uniform(-np.pi, np.pi, (2000, len(lengths)))
    best = max(manipulability(end_effector_jacobian(lengths, s)) for s in samples)
    assert w_max >= best * (1 - 1e-9)
    assert math.isclose(manipulability(end_effector_jacobian(lengths, th)), w_max, rel_tol=1e-9)
    _, grad = manipulability_gradient(lengths, th)
    assert np.max(np.abs(grad)) <= 1e-4 * sum(lengths)


def test_max_manipulability_drops_zero_links():
    w_full, _ = max_manipulability([100.0, 130.0, 105.0, 60.0])
    w_zero, th = max_manipulability([100.0, 130.0, 105.0, 0.0, 60.0])
    assert th.shape == (4,)
    assert math.isclose(w_full, w_zero, rel_tol=1e-6)


# --------------------------------------------------------------------------- designs


def test_dof_counts_nonzero_links():
    assert dof([100.0, 130.0, 105.0, 0.0, 60.0]) == 4
    assert dof([0.0, 10.0]) == 1
    assert dof([1.0] * 10) == 10


@settings(max_examples=150, deadline=None)
@given(arms(n_min=1))
def test_reduce_design_preserves_the_arm_shape(arm):
    lengths, angles = arm
    red_l, red_a = reduce_design(lengths, angles)
    assert red_l.size == red_a.size == dof(lengths)
    assert np.all(red_l > 0)
    np.testing.assert_array_equal(red_l, lengths[lengths > 0])
    full = forward_kinematics(lengths, angles)
    reduced = forward_kinematics(red_l, red_a)
    atol = 1e-9 * (1 + lengths.sum())
    np.testing.assert_allclose(reduced[-1], full[-1], atol=atol)
    # The distinct points of the full arm (drop a point equal to the one before it).
    keep = np.r_[True, lengths > 0]
    np.testing.assert_allclose(reduced, full[keep], atol=atol)


def test_reduce_design_doctest_values():
    red_l, red_a = reduce_design([100.0, 0.0, 50.0], [0.1, 0.2, 0.3])
    np.testing.assert_allclose(red_l, [100.0, 50.0])
    np.testing.assert_allclose(red_a, [0.1, 0.5])


@pytest.mark.parametrize(
    ("lengths", "match"),
    [
        ([10.0, 20.0, -1.0], r"lengths\[2\]"),
        ([10.0, float("nan"), 5.0], r"lengths\[1\]"),
        ([float("inf"), 20.0], r"lengths\[0\]"),
        ([10.0, 20.0, 30.0, float("-inf")], r"lengths\[3\]"),
        ([], "1 to 10 links"),
        ([1.0] * 11, "1 to 10 links"),
        ([0.0, 0.0], "all zero"),
        ([[1.0, 2.0]], "one-dimensional"),
        (["a", "b"], "sequence of numbers"),
    ],
)
def test_validate_lengths_rejects_bad_input(lengths, match):
    with pytest.raises(ValueError, match=match):
        validate_lengths(lengths)


def test_validate_lengths_names_the_argument():
    with pytest.raises(ValueError, match=r"design\[1\]"):
        validate_lengths([1.0, -2.0], name="design")


def test_angles_shape_is_checked():
    with pytest.raises(ValueError, match="angles"):
        forward_kinematics([1.0, 2.0], [0.1, 0.2, 0.3])
    with pytest.raises(ValueError, match="finite"):
        forward_kinematics([1.0, 2.0], [0.1, float("nan")])
