"""The null-space controller (eqs. 19-24) against numpy.linalg.pinv and closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest

from armbox_gym.core.controller import (
    NullSpaceController,
    ObstacleState,
    controller_step,
    end_effector_velocity,
    repelling_direction,
    repelling_speed,
)
from armbox_gym.core.kinematics import forward_kinematics, point_jacobians
from experiments.references import controller_step_reference

D_ABORT = 2.0
V_E = 5.0


def well_conditioned_arm(rng, n, low=30.0, high=120.0, ratio=0.2):
    """Random lengths and a pose whose J_e has condition number below 1/ratio."""
    while True:
        lengths = rng.uniform(low, high, n)
        angles = rng.uniform(-2.5, 2.5, n)
        s = np.linalg.svd(point_jacobians(lengths, angles)[n], compute_uv=False)
        if s[1] > ratio * s[0]:
            return lengths, angles


def obstacles(
    n_points,
    distance,
    *,
    thickness=30.0,
    strength=0.5,
    angle=math.pi / 2,
    exponent=1.0,
    normal=(0.0, -1.0),
    tangent=(1.0, 0.0),
):
    """An ObstacleState with the same field for every point; distance (N,) in cm."""
    d = np.broadcast_to(np.asarray(distance, dtype=float), (n_points,)).copy()
    return ObstacleState(
        distance=d,
        normal=np.tile(np.asarray(normal, dtype=float), (n_points, 1)),
        tangent=np.tile(np.asarray(tangent, dtype=float), (n_points, 1)),
        thickness=np.full(n_points, thickness),
        strength=np.full(n_points, strength),
        angle=np.full(n_points, angle),
        exponent=np.full(n_points, exponent),
    )


def random_obstacles(rng, n_points, thickness=30.0):
    """Every point inside its field with a random direction; returns (state, lam by hand)."""
    normal = rng.normal(size=(n_points, 2))
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    tangent = np.stack([-normal[:, 1], normal[:, 0]], axis=1)
    d = rng.uniform(D_ABORT, D_ABORT + thickness, n_points)
    angle = rng.choice(np.radians([-90, -45, 0, 45, 90]), n_points)
    state = ObstacleState(
        distance=d,
        normal=normal,
        tangent=tangent,
        thickness=np.full(n_points, thickness),
        strength=np.full(n_points, 0.5),
        angle=angle,
        exponent=np.ones(n_points),
    )
    # Eqs. (23)-(24) by hand, E = 1.
    k = 0.5 * V_E * (1 - (d - D_ABORT) / thickness)
    s = np.where(angle < 0, -1.0, 1.0)[:, None]
    u = np.cos(np.abs(angle))[:, None] * s * tangent + np.sin(np.abs(angle))[:, None] * normal
    return state, k[:, None] * u


# --------------------------------------------------------------------------- no repelling


@pytest.mark.parametrize("n", [2, 3, 5, 10])
def test_no_point_in_a_field_is_the_minimum_norm_solution(n):
    rng = np.random.default_rng(n)
    lengths, angles = well_conditioned_arm(rng, n)
    ctrl = NullSpaceController(lengths, D_ABORT, V_E)
    x_dot = rng.normal(size=2) * V_E
    far = obstacles(max(n - 2, 0), np.inf)
    for obs in (None, far):
        out = ctrl.step(angles, x_dot, obs)
        Je = point_jacobians(lengths, angles)[n]
        np.testing.assert_allclose(Je @ out.theta_dot, x_dot, atol=1e-9)
        np.testing.assert_allclose(out.theta_dot, np.linalg.pinv(Je) @ x_dot, atol=1e-10)
        assert out.coar == 0.0
        assert not out.active.any()
        assert out.min_rank == 2
        assert not out.damped


def test_zero_command_outside_fields_gives_zero_motion():
    out = controller_step(
        np.array([50.0, 40.0, 30.0]),
        np.array([0.2, 0.4, -0.3]),
        np.zeros(2),
        None,
        d_abort=D_ABORT,
        ee_speed=V_E,
    )
    np.testing.assert_array_equal(out.theta_dot, 0.0)
    assert out.coar == 0.0


# --------------------------------------------------------------------------- with repelling


@pytest.mark.parametrize("n", [3, 5, 8, 10])
def test_null_space_terms_leave_the_end_effector_alone(n):
    rng = np.random.default_rng(10 + n)
    for _ in range(10):
        lengths, angles = well_conditioned_arm(rng, n)
        state, _ = random_obstacles(rng, n - 2)
        x_dot = rng.normal(size=2) * V_E
        out = NullSpaceController(lengths, D_ABORT, V_E).step(angles, x_dot, state)
        assert out.active.all()
        Je = point_jacobians(lengths, angles)[n]
        np.testing.assert_allclose(Je @ out.theta_dot, x_dot, atol=1e-8 * (1 + out.coar))
        assert out.coar > 0


@pytest.mark.parametrize("n", [4, 5, 7, 10])
def test_single_active_point_moves_along_its_repelling_direction(n):
    rng = np.random.default_rng(20 + n)
    checked = 0
    for _ in range(20):
        lengths, angles = well_conditioned_arm(rng, n)
        J = point_jacobians(lengths, angles)
        # Only the rank-2 points: the last one (rank 1) may have u outside its range.
        for p in range(n - 3):
            state, lam = random_obstacles(rng, n - 2)
            d = np.full(n - 2, np.inf)
            d[p] = state.distance[p]
            state = ObstacleState(
                d,
                state.normal,
                state.tangent,
                state.thickness,
                state.strength,
                state.angle,
                state.exponent,
            )
            out = NullSpaceController(lengths, D_ABORT, V_E).step(angles, np.zeros(2), state)
            assert out.active.tolist() == [i == p for i in range(n - 2)]
            np.testing.assert_allclose(out.repel[p], lam[p], atol=1e-12)
            v = J[p + 2] @ out.theta_dot
            # With x_dot_e = 0 the point's velocity is exactly G G^# Lambda = Lambda (rank 2).
            np.testing.assert_allclose(v, lam[p], atol=1e-8 * (1 + np.abs(lam[p]).max()))
            # And with the end effector moving, the repelling still adds a positive component.
            x_dot = rng.normal(size=2) * V_E
            moving = NullSpaceController(lengths, D_ABORT, V_E).step(angles, x_dot, state)
            base = np.linalg.pinv(J[n]) @ x_dot
            assert (J[p + 2] @ (moving.theta_dot - base)) @ lam[p] > 0
            checked += 1
    assert checked > 0


@pytest.mark.parametrize("n", [3, 4, 5, 6, 8, 10])
def test_fast_kernel_matches_numpy_reference(n):
    rng = np.random.default_rng(30 + n)
    ctrl_cache = {}
    for _ in range(25):
        lengths, angles = well_conditioned_arm(rng, n, ratio=0.05)
        state, lam = random_obstacles(rng, n - 2)
        x_dot = rng.normal(size=2) * V_E
        ctrl = ctrl_cache.setdefault(tuple(lengths), NullSpaceController(lengths, D_ABORT, V_E))
        out = ctrl.step(angles, x_dot, state)
        ref_td, ref_coar = controller_step_reference(lengths, angles, x_dot, lam, out.active)
        scale = 1 + np.abs(ref_td).max()
        np.testing.assert_allclose(out.theta_dot, ref_td, atol=1e-8 * scale)
        assert math.isclose(out.coar, ref_coar, rel_tol=1e-7, abs_tol=1e-10)
        np.testing.assert_allclose(out.repel, lam, atol=1e-12)
        # step_with_repel with the same Lambda gives the same result, bit for bit. (The
        # controller's Lambda is exact at +-90 degrees, where cos(pi/2) above is 6e-17.)
        again = ctrl.step_with_repel(angles, x_dot, out.repel, np.ones(n - 2, dtype=bool))
        np.testing.assert_array_equal(again.theta_dot, out.theta_dot)


def test_coar_by_hand_and_coar_of():
    rng = np.random.default_rng(40)
    n = 6
    lengths, angles = well_conditioned_arm(rng, n)
    state, lam = random_obstacles(rng, n - 2)
    x_dot = np.array([3.0, -4.0])
    ctrl = NullSpaceController(lengths, D_ABORT, V_E)
    out = ctrl.step(angles, x_dot, state)
    # Eq. (22) by hand with numpy.
    J = point_jacobians(lengths, angles)
    Je_pinv = np.linalg.pinv(J[n])
    P = np.eye(n) - Je_pinv @ J[n]
    null = sum(np.linalg.pinv(J[p + 2] @ P, rcond=1e-3) @ lam[p] for p in range(n - 2))
    coar = np.linalg.norm(null) / np.linalg.norm(Je_pinv @ x_dot)
    assert math.isclose(out.coar, coar, rel_tol=1e-8)
    c, w = ctrl.coar_of(angles, out.theta_dot)
    assert math.isclose(c, out.coar, rel_tol=1e-7)
    assert math.isclose(w, math.sqrt(np.linalg.det(J[n] @ J[n].T)), rel_tol=1e-9)
    # coar_of of the minimum-norm solution is zero.
    c0, _ = ctrl.coar_of(angles, Je_pinv @ x_dot)
    assert c0 < 1e-7


def test_last_point_has_rank_one_and_stays_finite():
    rng = np.random.default_rng(50)
    for n in (3, 5, 10):
        lengths, angles = well_conditioned_arm(rng, n)
        N = n - 2
        d = np.full(N, np.inf)
        d[-1] = D_ABORT + 5.0
        out = NullSpaceController(lengths, D_ABORT, V_E).step(
            angles, np.array([1.0, 2.0]), obstacles(N, d)
        )
        assert out.min_rank == 1
        assert np.all(np.isfinite(out.theta_dot))
        J = point_jacobians(lengths, angles)
        P = np.eye(n) - np.linalg.pinv(J[n]) @ J[n]
        assert np.linalg.matrix_rank(J[n - 1] @ P, tol=1e-6 * np.abs(J[n]).max()) == 1
        # The null motion of that point is perpendicular to the last link (a circle about p_e).
        pts = forward_kinematics(lengths, angles)
        v = J[n - 1] @ (out.theta_dot - np.linalg.pinv(J[n]) @ np.array([1.0, 2.0]))
        assert abs(v @ (pts[n] - pts[n - 1])) < 1e-8 * (1 + np.linalg.norm(v)) * lengths[-1]


@pytest.mark.parametrize(
    "angles",
    [
        [0.4, 0.0, 0.0, 0.0, 0.0],  # fully stretched
        [0.4, math.pi, 0.0, 0.0, 0.0],  # folded back on itself
        [0.4, math.pi, math.pi, 0.0, math.pi],
        [0.0, 0.0, math.pi, 0.0, 0.0],
    ],
)
def test_singular_poses_give_finite_joint_velocities(angles):
    lengths = np.array([100.0, 110.0, 75.0, 60.0, 50.0])
    ctrl = NullSpaceController(lengths, D_ABORT, V_E)
    out = ctrl.step(np.array(angles), np.array([V_E, 0.0]), obstacles(3, D_ABORT + 1.0))
    assert out.damped
    assert np.all(np.isfinite(out.theta_dot))
    assert math.isfinite(out.coar)


# --------------------------------------------------------------------------- eqs. (23)-(24)


def test_repelling_speed_eq24_closed_forms():
    V, t, da = 0.5, 30.0, 2.0
    # Zero at the outer edge of the field, V V_e at d_abort (and below it, a crash).
    assert repelling_speed(da + t, t, V, 1.0, da, V_E) == pytest.approx(0.0)
    assert repelling_speed(da, t, V, 1.0, da, V_E) == pytest.approx(V * V_E)
    assert repelling_speed(da - 1.0, t, V, 1.0, da, V_E) == pytest.approx(V * V_E)
    # Outside the field: zero.
    assert repelling_speed(da + t + 1e-9, t, V, 1.0, da, V_E) == 0.0
    assert repelling_speed(np.inf, t, V, 1.0, da, V_E) == 0.0
    # E = 1: linear in d.
    d = np.linspace(da, da + t, 13)
    np.testing.assert_allclose(
        repelling_speed(d, t, V, 1.0, da, V_E), V * V_E * (da + t - d) / t, atol=1e-12
    )
    # E = 2 at mid-field: 1 - 1/4.
    assert repelling_speed(da + t / 2, t, V, 2.0, da, V_E) == pytest.approx(0.75 * V * V_E)


def test_repelling_direction_angles():
    t = np.array([1.0, 0.0])
    n = np.array([0.0, 1.0])
    s2 = math.sqrt(2)
    np.testing.assert_allclose(repelling_direction(math.pi / 2, t, n), n, atol=1e-12)
    np.testing.assert_allclose(repelling_direction(0.0, t, n), t, atol=1e-12)
    np.testing.assert_allclose(repelling_direction(-math.pi / 4, t, n), (-t + n) / s2, atol=1e-12)
    np.testing.assert_allclose(repelling_direction(math.pi / 4, t, n), (t + n) / s2, atol=1e-12)
    np.testing.assert_allclose(repelling_direction(-math.pi / 2, t, n), n, atol=1e-12)
    # Broadcast over points, rotated frame.
    tt = np.array([[0.6, 0.8], [0.0, -1.0]])
    nn = np.array([[-0.8, 0.6], [1.0, 0.0]])
    u = repelling_direction(np.array([math.pi / 2, 0.0]), tt, nn)
    np.testing.assert_allclose(u, [nn[0], tt[1]], atol=1e-12)


def test_controller_repel_matches_eqs_23_24():
    rng = np.random.default_rng(60)
    state, lam = random_obstacles(rng, 5)
    ctrl = NullSpaceController(np.full(7, 50.0), D_ABORT, V_E)
    got, active = ctrl.repel(state)
    assert active.all()
    np.testing.assert_allclose(got, lam, atol=1e-12)


# --------------------------------------------------------------------------- end effector


def test_end_effector_velocity_speed_goal_radius_and_no_overshoot():
    target = np.array([30.0, 40.0])
    v = end_effector_velocity(np.zeros(2), target, 5.0, 1.0)
    np.testing.assert_allclose(v, [3.0, 4.0])
    # Within the goal radius: zero.
    np.testing.assert_array_equal(end_effector_velocity(target + [0.5, 0.5], target, 5.0, 1.0), 0)
    # Closer than one step: lands exactly on the target.
    pos = target - np.array([1.5, 2.0])
    np.testing.assert_allclose(pos + end_effector_velocity(pos, target, 5.0, 1.0), target)
    # Integrating never passes the target and arrives.
    pos = np.zeros(2)
    for _ in range(30):
        step = end_effector_velocity(pos, target, 5.0, 1.0)
        assert np.linalg.norm(step) <= 5.0 + 1e-12
        new = pos + step
        assert np.linalg.norm(target - new) <= np.linalg.norm(target - pos) + 1e-12
        assert (target - new) @ (target - pos) >= -1e-12
        pos = new
    assert np.linalg.norm(target - pos) <= 1.0


# --------------------------------------------------------------------------- eq. (19)


def test_single_law_realises_the_desired_point_velocity():
    lengths = np.array([100.0, 110.0, 75.0, 60.0, 50.0])
    angles = np.radians([60.0, -40.0, -50.0, -45.0, -30.0])
    J = point_jacobians(lengths, angles)
    s = np.linalg.svd(J[5], compute_uv=False)
    assert s[1] > 0.2 * s[0]  # well conditioned
    x_dot = np.array([4.0, -3.0])
    for p in (0, 1):  # points 2 and 3 (rank-2 G_i)
        d = np.full(3, np.inf)
        d[p] = D_ABORT + 10.0
        state = obstacles(3, d, angle=math.pi / 4, normal=(0.0, -1.0), tangent=(1.0, 0.0))
        out = NullSpaceController(lengths, D_ABORT, V_E, law="single").step(angles, x_dot, state)
        k = 0.5 * V_E * (1 - 10.0 / 30.0)
        x_dot_o = k * np.array([1.0, -1.0]) / math.sqrt(2)
        np.testing.assert_allclose(J[p + 2] @ out.theta_dot, x_dot_o, atol=1e-9)
        np.testing.assert_allclose(J[5] @ out.theta_dot, x_dot, atol=1e-9)
        # Eq. (19) by hand.
        Je_pinv = np.linalg.pinv(J[5])
        G = J[p + 2] @ (np.eye(5) - Je_pinv @ J[5])
        ref = Je_pinv @ x_dot + np.linalg.pinv(G) @ (x_dot_o - J[p + 2] @ Je_pinv @ x_dot)
        np.testing.assert_allclose(out.theta_dot, ref, atol=1e-9)


def test_single_law_uses_only_the_nearest_point():
    lengths = np.array([100.0, 110.0, 75.0, 60.0, 50.0])
    angles = np.radians([60.0, -40.0, -50.0, -45.0, -30.0])
    ctrl = NullSpaceController(lengths, D_ABORT, V_E, law="single")
    out = ctrl.step(angles, np.array([1.0, 0.0]), obstacles(3, [20.0, 8.0, 15.0]))
    assert out.active.tolist() == [False, True, False]
    np.testing.assert_array_equal(out.repel[[0, 2]], 0.0)


# --------------------------------------------------------------------------- bad input


def test_bad_input_raises():
    with pytest.raises(ValueError, match="zero-length"):
        NullSpaceController(np.array([100.0, 0.0, 50.0]), D_ABORT, V_E)
    with pytest.raises(ValueError, match="law"):
        NullSpaceController(np.array([100.0, 50.0, 50.0]), D_ABORT, V_E, law="bogus")
    with pytest.raises(ValueError, match=r"lengths\[1\]"):
        NullSpaceController(np.array([100.0, -5.0, 50.0]), D_ABORT, V_E)
