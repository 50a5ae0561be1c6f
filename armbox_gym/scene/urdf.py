"""The arm as a file: a design as URDF text, for ROS, MoveIt, PyBullet or Robotics Toolbox.

A planar revolute chain in the x-y plane (every joint turns about z), base at the scene's
base: one joint per kept link, removed (0-length) links merged (their joint coincides with
the next one, eq. 1, as :func:`armbox_gym.core.kinematics.reduce_design` merges their
angles), so the URDF's joint values are the reduced arm's relative angles, the angles a
recorded trajectory holds. Link k is a capsule of the link radius from its joint to the next:
a cylinder along the link's x axis plus a sphere at each end (URDF has no capsule). A fixed
joint carries the ``end_effector`` frame at the tip.

URDF's units are SI: lengths here are converted from armbox's cm to m, angles stay rad, joint
velocities are rad/s, efforts N·m, masses kg. Joint limits come from the caller (a scene's,
when scenes have them) or from a trajectory's range widened by a stated margin
(:func:`limits_from_trajectory`); velocity limits from the trajectory's peak joint speed.
Inertials (uniform rods of ``link_mass_per_cm``) only where a mass is given.

No pymunk here: plain values in, text out. :func:`scene_urdf` reads a scene and a design's
:class:`~armbox_gym.core.takeaways.Takeaways`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from xml.sax.saxutils import quoteattr

import numpy as np

from armbox_gym.core.kinematics import validate_lengths
from armbox_gym.core.takeaways import Takeaways
from armbox_gym.core.types import FloatArray
from armbox_gym.scene.hardware import joint_limits_rad
from armbox_gym.scene.model import Scene

__all__ = ["DEFAULT_LIMIT_MARGIN_DEG", "arm_urdf", "limits_from_trajectory", "scene_urdf"]

DEFAULT_LIMIT_MARGIN_DEG = 5.0
"""Margin added on each side of a trajectory's joint range to make joint limits, deg."""

_M_PER_CM = 0.01


def _f(x: float) -> str:
    """A float as URDF text: exact (``repr``), so FK round-trips to the last bit."""
    return repr(float(x) + 0.0)


def limits_from_trajectory(
    angles: FloatArray, margin_deg: float = DEFAULT_LIMIT_MARGIN_DEG
) -> FloatArray:
    """Joint limits from the range each joint uses, widened by ``margin_deg`` on each side.

    Args:
        angles: (T+1, dof) relative joint angles per step, rad.
        margin_deg: the margin, deg (>= 0).

    Returns:
        (dof, 2) [lower, upper] per joint, rad.

    >>> limits_from_trajectory(np.radians([[0.0, 10.0], [30.0, -20.0]]), 5.0).round(4).tolist()
    [[-0.0873, 0.6109], [-0.4363, 0.2618]]
    """
    q = np.atleast_2d(np.asarray(angles, dtype=np.float64))
    if not margin_deg >= 0:
        raise ValueError(f"margin_deg must be >= 0, got {margin_deg}")
    m = math.radians(margin_deg)
    return np.stack([q.min(axis=0) - m, q.max(axis=0) + m], axis=1)


def _inertial(mass: float, length_m: float, radius_m: float) -> list[str]:
    """A uniform solid cylinder along x: I_xx = m r^2 / 2, I_yy = I_zz = m (3 r^2 + L^2) / 12."""
    ixx = mass * radius_m**2 / 2.0
    iyy = mass * (3.0 * radius_m**2 + length_m**2) / 12.0
    return [
        "    <inertial>",
        f'      <origin xyz="{_f(length_m / 2)} 0 0" rpy="0 0 0"/>',
        f'      <mass value="{_f(mass)}"/>',
        f'      <inertia ixx="{_f(ixx)}" ixy="0" ixz="0" iyy="{_f(iyy)}" iyz="0" izz="{_f(iyy)}"/>',
        "    </inertial>",
    ]


def _capsule(tag: str, length_m: float, radius_m: float) -> list[str]:
    """A capsule along x from 0 to ``length_m`` as three URDF geometries of one kind."""
    out = []
    out += [
        f"    <{tag}>",
        f'      <origin xyz="{_f(length_m / 2)} 0 0" rpy="0 {_f(math.pi / 2)} 0"/>',
        f'      <geometry><cylinder radius="{_f(radius_m)}" length="{_f(length_m)}"/></geometry>',
        f"    </{tag}>",
    ]
    for x in (0.0, length_m):
        out += [
            f"    <{tag}>",
            f'      <origin xyz="{_f(x)} 0 0" rpy="0 0 0"/>',
            f'      <geometry><sphere radius="{_f(radius_m)}"/></geometry>',
            f"    </{tag}>",
        ]
    return out


def arm_urdf(
    lengths: Sequence[float] | FloatArray,
    *,
    link_radius: float,
    base: Sequence[float] | FloatArray = (0.0, 0.0),
    limits: FloatArray | None = None,
    velocity: Sequence[float] | FloatArray | None = None,
    effort: Sequence[float] | FloatArray | None = None,
    link_mass_per_cm: float = 0.0,
    payload_kg: float = 0.0,
    name: str = "armbox_arm",
    comment: str = "",
) -> str:
    """A design as URDF text: a planar revolute chain about z, base at ``base``.

    Args:
        lengths: (n,) link lengths, cm; zero links are merged (one joint per kept link).
        link_radius: the links' radius, cm (the capsules'); 0 writes no geometry.
        base: (2,) the base position in the plane, cm.
        limits: (dof, 2) [lower, upper] relative angle of each kept joint, rad; None writes
            ``-pi..pi``.
        velocity: (dof,) joint speed limits, rad/s; None writes 0 (unknown).
        effort: (dof,) joint torque limits, N·m; None writes 0 (unknown).
        link_mass_per_cm: kg/cm; > 0 writes each link's inertial (a uniform solid cylinder).
        payload_kg: kg; > 0 writes the ``end_effector`` frame's inertial (a point mass).
        name: the robot's name.
        comment: text for an XML comment at the top (how the limits were made, say).

    Returns:
        The URDF document, ending in a newline. Frames: ``base``, ``link_1``..``link_dof``
        (each at its joint, x along the link), ``end_effector``; joints ``joint_1``..

    Raises:
        ValueError: for malformed lengths, no kept link, or limits of the wrong shape.
    """
    L = validate_lengths(lengths)
    kept = [float(x) for x in L if x > 0.0]
    dof = len(kept)
    if dof == 0:
        raise ValueError("a design needs at least one non-zero link")

    def per_joint(v: Sequence[float] | FloatArray | None, what: str, default: float) -> FloatArray:
        if v is None:
            return np.full(dof, default)
        a = np.asarray(v, dtype=np.float64).reshape(-1)
        if a.shape != (dof,):
            raise ValueError(f"{what} needs {dof} values (one per kept joint), got {a.size}")
        return a

    lim = np.tile([-math.pi, math.pi], (dof, 1)) if limits is None else np.asarray(limits, float)
    if lim.shape != (dof, 2) or np.any(lim[:, 0] > lim[:, 1]):
        raise ValueError(
            f"limits must be (lower, upper) pairs for {dof} joints, got {lim.tolist()}"
        )
    vel = per_joint(velocity, "velocity", 0.0)
    eff = per_joint(effort, "effort", 0.0)
    r = float(link_radius) * _M_PER_CM
    bx, by = (float(v) * _M_PER_CM for v in base)
    out = ['<?xml version="1.0"?>']
    if comment:
        out.append("<!-- " + comment.replace("--", "- -") + " -->")
    out += [f"<robot name={quoteattr(name)}>", '  <link name="base"/>']
    parent, origin = "base", (bx, by)
    for k, length in enumerate(kept, start=1):
        lm = length * _M_PER_CM
        out += [
            f'  <joint name="joint_{k}" type="revolute">',
            f'    <parent link="{parent}"/>',
            f'    <child link="link_{k}"/>',
            f'    <origin xyz="{_f(origin[0])} {_f(origin[1])} 0" rpy="0 0 0"/>',
            '    <axis xyz="0 0 1"/>',
            f'    <limit lower="{_f(lim[k - 1, 0])}" upper="{_f(lim[k - 1, 1])}" '
            f'effort="{_f(eff[k - 1])}" velocity="{_f(vel[k - 1])}"/>',
            "  </joint>",
            f'  <link name="link_{k}">',
        ]
        if link_mass_per_cm > 0.0:
            out += _inertial(link_mass_per_cm * length, lm, r)
        if r > 0.0:
            out += _capsule("visual", lm, r) + _capsule("collision", lm, r)
        out.append("  </link>")
        parent, origin = f"link_{k}", (lm, 0.0)
    out += [
        '  <joint name="end_effector_joint" type="fixed">',
        f'    <parent link="{parent}"/>',
        '    <child link="end_effector"/>',
        f'    <origin xyz="{_f(origin[0])} 0 0" rpy="0 0 0"/>',
        "  </joint>",
    ]
    if payload_kg > 0.0:
        out += [
            '  <link name="end_effector">',
            "    <inertial>",
            '      <origin xyz="0 0 0" rpy="0 0 0"/>',
            f'      <mass value="{_f(payload_kg)}"/>',
            '      <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/>',
            "    </inertial>",
            "  </link>",
        ]
    else:
        out.append('  <link name="end_effector"/>')
    out.append("</robot>")
    return "\n".join(out) + "\n"


def scene_urdf(
    scene: Scene,
    lengths: Sequence[float],
    takeaways: Takeaways | None = None,
    *,
    angles: FloatArray | None = None,
    limits: FloatArray | None = None,
    margin_deg: float = DEFAULT_LIMIT_MARGIN_DEG,
) -> str:
    """A design of ``scene`` as URDF: base, link radius and masses from the scene.

    Joint limits: ``limits`` if given, else the scene's ``joint_limits_deg`` (the kept joints by
    index from the base, :func:`~armbox_gym.scene.hardware.joint_limits_rad`), else the recorded
    ``angles``' range widened by ``margin_deg`` on each side, else ``-pi..pi``. Velocity limits
    are the takeaways' peak joint speeds (rad/s with the scene's ``dt_s``; without one, the
    peak per control step, said in the file's comment); efforts their peak static torques.

    Args:
        scene: the scene (base, link radius, ``hardware``).
        lengths: the design, cm.
        takeaways: the design's takeaways (speeds, torques), or None.
        angles: (T+1, dof) the recorded trajectory's angles, rad, for limits.
        limits: (dof, 2) joint limits, rad, overriding the trajectory's.
        margin_deg: the margin on a trajectory's range, deg.
    """
    notes = [f"armbox design {tuple(float(x) for x in lengths)} cm of scene {scene.name!r}"]
    if limits is None and scene.hardware.joint_limits_deg is not None:
        limits = joint_limits_rad(scene.hardware, sum(1 for x in lengths if x > 0.0))
        notes.append("joint limits: the scene's joint_limits_deg")
    elif limits is None and angles is not None:
        limits = limits_from_trajectory(angles, margin_deg)
        notes.append(f"joint limits: the test trajectory's range +- {margin_deg:g} deg")
    elif limits is not None:
        notes.append("joint limits: given")
    else:
        notes.append("joint limits: none known (-pi..pi)")
    velocity = effort = None
    if takeaways is not None:
        if takeaways.peak_speed_deg_per_s is not None:
            velocity = np.radians(takeaways.peak_speed_deg_per_s)
            notes.append("velocity: the trajectory's peak joint speed, rad/s")
        else:
            velocity = np.radians(takeaways.peak_speed_deg_per_step)
            notes.append("velocity: the peak joint speed in rad per control step (no dt_s)")
        if takeaways.peak_torque_nm is not None:
            effort = np.asarray(takeaways.peak_torque_nm)
            notes.append("effort: the peak static torque, N m")
    hw = scene.hardware
    return arm_urdf(
        lengths,
        link_radius=scene.link_radius,
        base=scene.base,
        limits=limits,
        velocity=velocity,
        effort=effort,
        link_mass_per_cm=hw.link_mass_per_cm,
        payload_kg=hw.payload_kg,
        name=f"armbox_{scene.name}",
        comment="; ".join(notes) + ". Units: m, rad, kg (SI; armbox works in cm).",
    )
