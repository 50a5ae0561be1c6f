"""What an engineer takes away from a design's test trajectory (beyond the paper).

The search hands over link lengths; building the arm needs more: the range each joint turns
through, how fast, how close the arm comes to the enclosure and to itself, and (in a vertical
plane) the torque each joint must hold. :func:`trajectory_takeaways` computes them from a
recorded trajectory (``evaluate_design(..., record=True).trajectory``: joint angles and
points of the reduced arm, zero-length links removed, at every step), in plain NumPy.

Units: cm, degrees for the reported angles (rad in the inputs), control steps and seconds,
N·m. Clearances are gaps to the links' surfaces: a link is a capsule of ``link_radius``
around its centre line, so a negative gap is contact (a wall) or overlap (two links).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from armbox_gym.core.geometry import link_pair_distances, segment_distances
from armbox_gym.core.statics import peak_static_torques
from armbox_gym.core.types import FloatArray

__all__ = ["Takeaways", "trajectory_takeaways"]


@dataclass(frozen=True)
class Takeaways:
    """Per-design numbers for building the arm, per kept joint where a tuple.

    Attributes:
        steps: control steps in the trajectory (T).
        joint_min_deg: (dof,) least relative angle each joint takes, deg.
        joint_max_deg: (dof,) greatest, deg.
        peak_speed_deg_per_step: (dof,) largest ``|q_{t+1} - q_t|`` of each joint, deg/step.
        peak_speed_deg_per_s: the same divided by the control period ``dt_s``, deg/s, or None
            without a period.
        wall_clearance_cm: least gap between a link's surface and a wall over the trajectory,
            cm (centre-line distance minus ``link_radius``; inf without walls).
        link_clearance_cm: least gap between two non-neighbour links' surfaces, cm (centre-line
            distance minus ``2 link_radius``), or None for an arm of fewer than 3 links.
        peak_torque_nm: (dof,) peak absolute static torque of each joint, N·m
            (:func:`~armbox_gym.core.statics.peak_static_torques`), or None without gravity
            and mass.
    """

    steps: int
    joint_min_deg: tuple[float, ...]
    joint_max_deg: tuple[float, ...]
    peak_speed_deg_per_step: tuple[float, ...]
    peak_speed_deg_per_s: tuple[float, ...] | None
    wall_clearance_cm: float
    link_clearance_cm: float | None
    peak_torque_nm: tuple[float, ...] | None

    @property
    def joint_range_deg(self) -> tuple[float, ...]:
        """(dof,) ``max - min`` of each joint, deg."""
        return tuple(b - a for a, b in zip(self.joint_min_deg, self.joint_max_deg, strict=True))

    def to_dict(self) -> dict[str, Any]:
        """The fields and ``joint_range_deg`` as plain Python values (tuples as lists)."""
        d = {**asdict(self), "joint_range_deg": self.joint_range_deg}
        return {k: list(v) if isinstance(v, tuple) else v for k, v in d.items()}


def _floats(x: FloatArray) -> tuple[float, ...]:
    return tuple(float(v) for v in x)


def trajectory_takeaways(
    lengths: Sequence[float] | FloatArray,
    angles: FloatArray,
    points: FloatArray,
    wall_a: FloatArray,
    wall_b: FloatArray,
    *,
    link_radius: float,
    dt_s: float | None = None,
    gravity: Sequence[float] | None = None,
    link_mass_per_cm: float = 0.0,
    payload_kg: float = 0.0,
) -> Takeaways:
    """The :class:`Takeaways` of one recorded trajectory.

    Args:
        lengths: (dof,) the kept links' lengths, cm (the reduced arm of ``angles``).
        angles: (T+1, dof) relative joint angles per step, rad, from the initial pose on.
        points: (T+1, dof+1, 2) base, joints and end effector per step, cm.
        wall_a: (W, 2) first ends of the enclosure's walls, cm.
        wall_b: (W, 2) second ends, cm.
        link_radius: the links' radius, cm.
        dt_s: the control period, s, or None.
        gravity: (2,) gravity in the arm's plane, cm/s², or None (no torques).
        link_mass_per_cm: kg/cm.
        payload_kg: kg at the end effector.

    Returns:
        The takeaways; torques only with gravity and some mass.

    Raises:
        ValueError: for inconsistent shapes or a non-positive ``dt_s``.
    """
    L = np.asarray(lengths, dtype=np.float64)
    q = np.asarray(angles, dtype=np.float64)
    pts = np.asarray(points, dtype=np.float64)
    if q.ndim != 2 or q.shape[1] != L.size or pts.shape != (q.shape[0], L.size + 1, 2):
        raise ValueError(
            f"expected angles (T+1, {L.size}) and points (T+1, {L.size + 1}, 2), got "
            f"{q.shape} and {pts.shape}"
        )
    if dt_s is not None and not (math.isfinite(dt_s) and dt_s > 0):
        raise ValueError(f"dt_s must be > 0 s, got {dt_s}")
    deg = np.degrees(q)
    speed = np.abs(np.diff(deg, axis=0)).max(axis=0) if len(q) > 1 else np.zeros(L.size)
    wa = np.asarray(wall_a, dtype=np.float64).reshape(-1, 2)
    wb = np.asarray(wall_b, dtype=np.float64).reshape(-1, 2)
    if len(wa):
        # (T+1, dof, 1, 2) links against (W, 2) walls -> (T+1, dof, W)
        d = segment_distances(pts[:, :-1, None, :], pts[:, 1:, None, :], wa, wb)
        wall_gap = float(d.min()) - link_radius
    else:
        wall_gap = math.inf
    link_gap = None
    if L.size >= 3:
        link_gap = float(link_pair_distances(pts, link_radius).min())
    torque = None
    if gravity is not None and (link_mass_per_cm > 0 or payload_kg > 0):
        torque = _floats(
            peak_static_torques(
                L, q, gravity=gravity, link_mass_per_cm=link_mass_per_cm, payload_kg=payload_kg
            )
        )
    return Takeaways(
        steps=len(q) - 1,
        joint_min_deg=_floats(deg.min(axis=0)),
        joint_max_deg=_floats(deg.max(axis=0)),
        peak_speed_deg_per_step=_floats(speed),
        peak_speed_deg_per_s=None if dt_s is None else _floats(speed / dt_s),
        wall_clearance_cm=wall_gap,
        link_clearance_cm=link_gap,
        peak_torque_nm=torque,
    )
