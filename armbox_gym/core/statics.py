"""Static joint torques of a planar arm working in a vertical plane (beyond the paper).

The paper's arms are kinematic; a designer sizing motors needs the torque each joint must
hold against gravity. Here the links are uniform rods of ``link_mass_per_cm`` kg per cm of
length, each with its mass at its midpoint, and a payload of ``payload_kg`` sits at the end
effector. With ``g`` the gravity vector in the arm's plane and bodies ``b`` (masses ``m_b`` at
points ``r_b``), the potential energy is ``V(q) = -sum_b m_b g . r_b`` and the torque joint i
(at point ``p_i``) must supply to hold the pose still is

    tau_i = dV/dq_i = sum_{b beyond joint i} m_b (g_x (y_b - y_i) - g_y (x_b - x_i)),

i.e. the moment of the weights beyond the joint about it, negated (a positive torque turns
the joint counter-clockwise, as positive angles do). Units: lengths in cm and gravity in
cm/s² as everywhere in armbox, converted here to metres so torques come out in N·m.

Removed (0-length) links merge: their joint coincides with the next one (eq. 1), so the arm's
joints are the kept links' (:func:`armbox_gym.core.kinematics.reduce_design`), and a torque is
given per kept link.

>>> tau = static_joint_torques([100.0], [0.0], gravity=(0.0, -981.0), link_mass_per_cm=0.01)
>>> round(float(tau[0]), 6)  # a 1 kg, 1 m rod held level: m g L / 2
4.905
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from armbox_gym.core.kinematics import forward_kinematics, validate_lengths
from armbox_gym.core.types import FloatArray

__all__ = ["CM_PER_M", "peak_static_torques", "static_joint_torques"]

CM_PER_M = 100.0
"""Centimetres per metre: armbox's lengths (cm) and gravity (cm/s²) to SI."""


def static_joint_torques(
    lengths: Sequence[float] | FloatArray,
    angles: Sequence[float] | FloatArray,
    *,
    gravity: Sequence[float] | FloatArray,
    link_mass_per_cm: float,
    payload_kg: float = 0.0,
) -> FloatArray:
    """The static torque at each kept joint, N·m, for one pose or a batch of poses.

    Args:
        lengths: (n,) link lengths, cm; zero links are removed (merged into the next joint).
        angles: (..., n) relative joint angles, rad (one pose, or a trajectory's poses).
        gravity: (2,) gravity in the arm's plane, cm/s² (``(0, -981)``: a vertical plane).
        link_mass_per_cm: mass per cm of link, kg/cm (uniform links).
        payload_kg: point mass at the end effector, kg.

    Returns:
        (..., dof) torque each kept joint must supply to hold the pose, N·m
        (``tau = dV/dq``, positive counter-clockwise).

    Raises:
        ValueError: for malformed lengths, a shape mismatch, or a negative mass.
    """
    L = validate_lengths(lengths)
    q = np.asarray(angles, dtype=np.float64)
    if q.shape[-1:] != L.shape:
        raise ValueError(f"angles must end in {L.size} joints, got shape {q.shape}")
    if not (link_mass_per_cm >= 0 and payload_kg >= 0):
        raise ValueError(
            f"masses must be >= 0, got link_mass_per_cm={link_mass_per_cm}, payload_kg={payload_kg}"
        )
    g = np.asarray(gravity, dtype=np.float64) / CM_PER_M  # m/s^2
    # the base, joints and end effector of every pose by eq. (1) (one source: forward_kinematics)
    poses = q.reshape(-1, L.size)
    joints = np.stack([forward_kinematics(L, pose) for pose in poses]) / CM_PER_M  # m
    joints = joints.reshape(*q.shape[:-1], L.size + 1, 2)
    steps = np.diff(joints, axis=-2)  # (..., n, 2) each link's vector, m
    # bodies: link k's mass at its midpoint, the payload at the end effector
    centres = joints[..., :-1, :] + 0.5 * steps
    masses = link_mass_per_cm * L  # kg
    # moment about joint i of every body beyond it: sum over k >= i of m_k (c_k - p_i), plus
    # the payload's; computed as suffix sums of m_k c_k and of m_k
    weighted = masses[:, None] * centres  # (..., n, 2)
    suffix_mc = np.flip(np.cumsum(np.flip(weighted, -2), -2), -2)
    suffix_m = np.flip(np.cumsum(np.flip(masses)))
    end = joints[..., -1:, :]
    moment = suffix_mc - suffix_m[:, None] * joints[..., :-1, :]
    moment = moment + payload_kg * (end - joints[..., :-1, :])
    tau = g[0] * moment[..., 1] - g[1] * moment[..., 0]
    return tau[..., L > 0.0]


def peak_static_torques(
    lengths: Sequence[float] | FloatArray,
    angles: Sequence[float] | FloatArray,
    *,
    gravity: Sequence[float] | FloatArray,
    link_mass_per_cm: float,
    payload_kg: float = 0.0,
) -> FloatArray:
    """The peak absolute static torque at each kept joint over a trajectory, N·m.

    Args:
        lengths: (n,) link lengths, cm.
        angles: (T, n) relative joint angles per step, rad (a recorded trajectory's).
        gravity: (2,) gravity, cm/s².
        link_mass_per_cm: kg/cm.
        payload_kg: kg at the end effector.

    Returns:
        (dof,) ``max_t |tau_i(q_t)|`` of :func:`static_joint_torques`, N·m.
    """
    tau = static_joint_torques(
        lengths,
        np.atleast_2d(np.asarray(angles, dtype=np.float64)),
        gravity=gravity,
        link_mass_per_cm=link_mass_per_cm,
        payload_kg=payload_kg,
    )
    return np.max(np.abs(tau), axis=0)
