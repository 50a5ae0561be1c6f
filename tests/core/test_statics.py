"""Static joint torques: a two-link hand computation and finite differences of V (tau = dV/dq)."""

import math

import numpy as np
import pytest

from armbox_gym.core.statics import peak_static_torques, static_joint_torques

G = 981.0  # cm/s^2


def test_two_link_arm_by_hand():
    """L1 = 80 cm, L2 = 50 cm, 0.02 kg/cm (1.6 kg and 1 kg), 0.5 kg payload, g = 9.81 m/s^2
    straight down: each joint holds the weights beyond it times their horizontal lever arms."""
    L1, L2, mu, mp, g = 0.8, 0.5, 2.0, 0.5, 9.81  # m, m, kg/m, kg, m/s^2
    m1, m2 = mu * L1, mu * L2
    for q1, q2 in [(0.0, 0.0), (0.3, -1.1), (math.pi / 2, 0.4), (-2.0, 2.5)]:
        p1, p2 = q1, q1 + q2
        tau2 = g * (m2 * L2 / 2 * math.cos(p2) + mp * L2 * math.cos(p2))
        tau1 = g * (
            m1 * L1 / 2 * math.cos(p1)
            + m2 * (L1 * math.cos(p1) + L2 / 2 * math.cos(p2))
            + mp * (L1 * math.cos(p1) + L2 * math.cos(p2))
        )
        got = static_joint_torques(
            [80.0, 50.0], [q1, q2], gravity=(0.0, -G), link_mass_per_cm=0.02, payload_kg=0.5
        )
        np.testing.assert_allclose(got, [tau1, tau2], rtol=1e-12, atol=1e-12)
    # level and straight: 1.6*9.81*0.4 + 1*9.81*1.05 + 0.5*9.81*1.3 = 22.9554 N m at joint 1
    level = static_joint_torques(
        [80.0, 50.0], [0.0, 0.0], gravity=(0.0, -G), link_mass_per_cm=0.02, payload_kg=0.5
    )
    assert level[0] == pytest.approx(22.9554, abs=1e-9)


def _potential(lengths_cm, q, gravity_cm, mu, mp):
    """V = -sum m_b g . r_b, J, with points walked out link by link (plain loop)."""
    g = np.asarray(gravity_cm) / 100.0
    x = y = phi = 0.0
    V = 0.0
    for L, a in zip(lengths_cm, q, strict=True):
        phi += a
        Lm = L / 100.0
        cx, cy = x + 0.5 * Lm * math.cos(phi), y + 0.5 * Lm * math.sin(phi)
        V -= mu * L * (g[0] * cx + g[1] * cy)
        x, y = x + Lm * math.cos(phi), y + Lm * math.sin(phi)
    return V - mp * (g[0] * x + g[1] * y)


@pytest.mark.parametrize("seed", range(5))
def test_torque_is_the_gradient_of_the_potential(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 8))
    lengths = rng.uniform(5, 80, n)
    lengths[rng.random(n) < 0.3] = 0.0  # removed links merge
    lengths[0] = max(lengths[0], 5.0)
    gravity = rng.normal(size=2) * 500
    mu, mp = float(rng.uniform(0, 0.05)), float(rng.uniform(0, 2))
    q = rng.uniform(-np.pi, np.pi, n)
    tau = static_joint_torques(lengths, q, gravity=gravity, link_mass_per_cm=mu, payload_kg=mp)
    h = 1e-6
    fd = []
    for i in range(n):
        e = np.zeros(n)
        e[i] = h
        fd.append(
            (
                _potential(lengths, q + e, gravity, mu, mp)
                - _potential(lengths, q - e, gravity, mu, mp)
            )
            / (2 * h)
        )
    kept = np.asarray(fd)[lengths > 0]  # a removed link's joint is the next joint
    np.testing.assert_allclose(tau, kept, rtol=1e-6, atol=1e-8)


def test_batch_and_peak_over_a_trajectory():
    rng = np.random.default_rng(3)
    traj = rng.uniform(-2, 2, (20, 3))
    kw = dict(gravity=(0.0, -G), link_mass_per_cm=0.01, payload_kg=0.2)
    each = np.array([static_joint_torques([60.0, 40.0, 30.0], t, **kw) for t in traj])
    np.testing.assert_array_equal(static_joint_torques([60.0, 40.0, 30.0], traj, **kw), each)
    np.testing.assert_array_equal(
        peak_static_torques([60.0, 40.0, 30.0], traj, **kw), np.abs(each).max(axis=0)
    )


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match="angles must end in 2 joints"):
        static_joint_torques([1.0, 2.0], [0.0], gravity=(0, -G), link_mass_per_cm=0.1)
    with pytest.raises(ValueError, match="masses must be >= 0"):
        static_joint_torques([1.0], [0.0], gravity=(0, -G), link_mass_per_cm=-1)
