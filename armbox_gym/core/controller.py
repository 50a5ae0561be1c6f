"""The baseline policy's math: multi-point null-space obstacle avoidance, eqs. (19)-(24).

Independent of any simulator: a step takes the arm state, the desired end-effector velocity and,
for each obstacle-avoidance point, its clearance to the nearest surface with that surface's
normal, tangent and repelling field; it returns joint velocities and diagnostics.

Units: cm, rad, control steps (velocities are per step; one step integrates theta += theta_dot).

Repelling direction (eq. 23). The paper repels "in a direction related to the end-effector TCP
trajectory" with angles of 0, +-45 or +-90 degrees. Our reading: the angle a is measured from the
surface tangent t (the wall's direction as written in the scene file) toward the surface normal n
pointing into free space; a negative angle leans toward the reverse tangent:

    u = cos|a| * sign(a) * t + sin|a| * n        (sign(0) = +1)

so 90 degrees pushes straight away from the wall and 0 degrees pushes along it. With a goal in a
primitive the paper sets the angles to 90 degrees (note to its Fig. 8).

Self-avoidance (beyond the paper, :class:`SelfAvoidance`, off by default): the paper repels the
arm from the walls only, so nothing keeps its links apart; with a self-avoidance field every
pair of non-neighbour links nearer than its thickness is pushed apart through the null space
(:func:`~armbox_gym.core.kernels.self_repel_kernel`), the end effector's motion unchanged.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal, NamedTuple

import numpy as np

from armbox_gym.core.kernels import coar_kernel, repel_kernel, repel_points_kernel, step_kernel
from armbox_gym.core.kinematics import validate_lengths
from armbox_gym.core.types import FloatArray

Law = Literal["multipoint", "single"]
"""``"multipoint"``: eq. (20), the paper's law. ``"single"``: eq. (19) (Maciejewski and Klein)
applied to the one obstacle-avoidance point nearest the enclosure."""


def repelling_weights(angle: float | FloatArray) -> tuple[FloatArray, FloatArray]:
    """(w_t, w_n) with u_j = w_t t + w_n n for repelling angle ``angle`` (rad), eq. (23).

    ``w_t = sign(a) cos|a|`` and ``w_n = sin|a|`` (see the module docstring), exact at the
    paper's angles: 0 at +-90 degrees for w_t and at 0 degrees for w_n (cos(pi/2) is not 0 in
    floating point).
    """
    a = np.abs(np.asarray(angle, dtype=np.float64))
    w_t = (
        np.where(np.asarray(angle) < 0, -1.0, 1.0) * np.where(a == np.pi / 2, 0.0, np.cos(a)) + 0.0
    )
    w_n = np.where(a == 0.0, 0.0, np.sin(a))
    return w_t, w_n


def repelling_direction(
    angle: float | FloatArray, tangent: FloatArray, normal: FloatArray
) -> FloatArray:
    """Unit repelling direction u_j for repelling angle ``angle`` (rad); see the module docstring.

    Shapes broadcast: angle (...,), tangent and normal (..., 2).
    """
    w_t, w_n = repelling_weights(angle)
    return w_t[..., None] * tangent + w_n[..., None] * normal


def repelling_speed(
    distance: float | FloatArray,
    thickness: float | FloatArray,
    strength: float | FloatArray,
    exponent: float | FloatArray,
    d_abort: float,
    ee_speed: float,
) -> FloatArray:
    """Repelling-velocity magnitude K_j of eq. (24), cm per step.

    K_j = V_j V_e [1 - ((d_j - d_ABORT) / t_j)^E] inside the field
    (d_ABORT <= d_j <= d_ABORT + t_j), zero outside it; at or below d_ABORT (a crash) it is
    V_j V_e, the value at the surface of the field.
    """
    d = np.asarray(distance, dtype=np.float64)
    t = np.asarray(thickness, dtype=np.float64)
    ratio = np.clip((d - d_abort) / t, 0.0, 1.0)
    k = np.asarray(strength) * ee_speed * (1.0 - ratio ** np.asarray(exponent))
    return np.where(d <= d_abort + t, k, 0.0)


def end_effector_velocity(
    position: FloatArray, target: FloatArray, speed: float, goal_radius: float
) -> FloatArray:
    """Desired end-effector velocity toward an attractive pole, goal or subgoal, cm per step.

    Speed V_e toward the target; within ``goal_radius`` the target counts as reached and the
    command is zero. Near it the step is shortened so as never to overshoot the target.
    """
    delta = np.asarray(target, dtype=np.float64) - np.asarray(position, dtype=np.float64)
    dist = math.hypot(delta[0], delta[1])
    if dist <= goal_radius:
        return np.zeros(2)
    return delta * (min(speed, dist) / dist)


# --------------------------------------------------------------------------- public API


class FieldTables(NamedTuple):
    """The repelling fields of a scene's walls as arrays indexed by wall (eqs. 23-24).

    Each array has shape (W+1,) for W walls: row j is wall j's field and the last row is a
    sentinel read by the wall index -1 ("no wall within the query range"), so that
    ``tables.thickness[clearance.wall]`` is defined for every point. The sentinel's field has
    zero strength and zero direction: a point near no wall is never repelled.

    Attributes:
        thickness: t_j, cm (sentinel 1, so that distance / thickness is defined).
        strength: V_j, dimensionless (sentinel 0).
        exponent: E (sentinel 1).
        w_tangent: tangent weight of u_j = w_t t + w_n n, eq. (23) (sentinel 0).
        w_normal: normal weight of u_j (sentinel 0).
    """

    thickness: FloatArray
    strength: FloatArray
    exponent: FloatArray
    w_tangent: FloatArray
    w_normal: FloatArray


def field_tables(
    thickness: Sequence[float] | FloatArray,
    strength: Sequence[float] | FloatArray,
    angle: Sequence[float] | FloatArray,
    exponent: Sequence[float] | FloatArray,
) -> FieldTables:
    """Per-wall field tables, with the sentinel row for "no wall near" (see :class:`FieldTables`).

    The one place the tables of eqs. (23)-(24) are built: the world
    (:attr:`armbox_gym.sim.world.World.fields`) calls it with its scene's walls, and the task and
    the ``ArmBox-v0`` env read them from there.

    Args:
        thickness: (W,) t_j of each wall's field, cm.
        strength: (W,) V_j, dimensionless.
        angle: (W,) repelling angle of each field, rad (see :func:`repelling_weights`).
        exponent: (W,) E.

    Returns:
        The tables, each of shape (W+1,), float64.

    >>> t = field_tables([30.0], [0.6], [math.pi / 2], [1.0])
    >>> t.thickness.tolist(), t.w_tangent.tolist(), t.w_normal.tolist()
    ([30.0, 1.0], [0.0, 0.0], [1.0, 0.0])
    """
    columns = [np.asarray(c, dtype=np.float64).reshape(-1) for c in (thickness, strength, angle)]
    columns.append(np.asarray(exponent, dtype=np.float64).reshape(-1))
    if len({c.size for c in columns}) != 1:
        raise ValueError(
            f"field tables need one entry per wall, got sizes {[c.size for c in columns]}"
        )
    t, v, a, e = columns
    # One wall at a time, as a scene's Field.weights computes them (the same scalar cos and sin).
    # (once per distinct angle: a scene has a few repelling angles over many walls)
    once = {x: repelling_weights(x) for x in dict.fromkeys(float(x) for x in a)}
    weights = [once[float(x)] for x in a]
    w_t = np.array([float(w[0]) for w in weights] + [0.0])
    w_n = np.array([float(w[1]) for w in weights] + [0.0])
    return FieldTables(
        thickness=np.append(t, 1.0),
        strength=np.append(v, 0.0),
        exponent=np.append(e, 1.0),
        w_tangent=w_t,
        w_normal=w_n,
    )


@dataclass(frozen=True)
class ObstacleState:
    """Clearances of the obstacle-avoidance points and their fields (arrays of length N).

    Attributes:
        distance: (N,) distance of each point to the nearest surface, cm (inf if none near).
        normal: (N, 2) unit outward normal of that surface at the nearest point (into free space).
        tangent: (N, 2) unit tangent of that surface (the wall's direction).
        thickness: (N,) t_j of the field the point is in, cm.
        strength: (N,) V_j, dimensionless.
        angle: (N,) repelling angle u_j, rad.
        exponent: (N,) E.
    """

    distance: FloatArray
    normal: FloatArray
    tangent: FloatArray
    thickness: FloatArray
    strength: FloatArray
    angle: FloatArray
    exponent: FloatArray


@dataclass(frozen=True)
class ControlStep:
    """The result of :func:`controller_step`.

    Attributes:
        theta_dot: (n,) joint velocities, rad per step.
        coar: consumption of available redundancy, eq. (22) (eq. (21) for one point).
        repel: (N, 2) commanded repelling velocities Lambda_dot_i of eq. (23), cm per step.
        active: (N,) which obstacle-avoidance points are inside a repelling field.
        damped: J_e was near-singular and the damped inverse was used.
        min_rank: the lowest numerical rank among the active G_i (2 when none is active).
    """

    theta_dot: FloatArray
    coar: float
    repel: FloatArray
    active: np.ndarray
    damped: bool
    min_rank: int


@dataclass(frozen=True)
class SelfAvoidance:
    """A self-avoidance field (beyond the paper): non-neighbour links pushed apart.

    A scene's optional ``self_avoidance = {thickness = ..., strength = ..., exponent = ...}``.
    For a pair of non-neighbour links whose capsules are ``gap`` cm apart (centre-line distance
    minus twice the link radius), the pair's closest points are commanded apart at
    K = strength * V_e * [1 - (max(gap, 0) / thickness)^exponent] while gap < thickness,
    through the null space of the end effector (:func:`~armbox_gym.core.kernels.self_repel_kernel`).

    Attributes:
        thickness: t, the gap below which a pair is pushed, cm (> 0).
        strength: V, the push at contact as a fraction of V_e (>= 0; 0: no push).
        exponent: E of the field's shape (> 0; default 1, linear).
    """

    thickness: float
    strength: float
    exponent: float = 1.0


OFF_FIELD = np.zeros(5)
"""The ``self_field`` of a controller without self-avoidance (strength 0)."""
OFF_FIELD.setflags(write=False)


def self_field(avoidance: SelfAvoidance | None, link_radius: float, ee_speed: float) -> FloatArray:
    """The (5,) ``self_field`` array the kernels read: r (cm), t (cm), V, E, V_e (cm per step).

    All zeros (off) for ``None``.
    """
    if avoidance is None:
        return OFF_FIELD
    out = np.array(
        [link_radius, avoidance.thickness, avoidance.strength, avoidance.exponent, ee_speed],
        dtype=np.float64,
    )
    out.setflags(write=False)
    return out


def _f64(a: FloatArray) -> FloatArray:
    """``a`` as a contiguous float64 array, without a copy when it already is one."""
    if type(a) is np.ndarray and a.dtype == np.float64 and a.flags.c_contiguous:
        return a
    return np.ascontiguousarray(a, dtype=np.float64)


class NullSpaceController:
    """The multi-point null-space law, eq. (20), for one arm, with preallocated buffers.

    theta_dot = J_e^# x_dot_e + sum_i [J_oi (I - J_e^# J_e)]^# Lambda_dot_i

    Obstacle-avoidance points are the joints from the third on (points 2..n-1, N = n - 2).
    Lambda_dot_i = K_j u_j (eqs. 23-24) for a point inside repelling field j, else zero.

    Args:
        lengths: (n,) link lengths, cm (no zero-length links: reduce the design first).
        d_abort: crash distance d_ABORT, cm.
        ee_speed: end-effector speed V_e, cm per step (scales K_j, eq. 24).
        law: ``"multipoint"`` (eq. 20) or ``"single"`` (eq. 19 on the nearest point).
        self_avoidance: a self-avoidance field (beyond the paper), or None (the paper's law).
        link_radius: the links' radius, cm (read by self-avoidance only).
    """

    def __init__(
        self,
        lengths: FloatArray,
        d_abort: float,
        ee_speed: float,
        law: Law = "multipoint",
        *,
        self_avoidance: SelfAvoidance | None = None,
        link_radius: float = 0.0,
    ) -> None:
        self.lengths = validate_lengths(lengths)
        if np.any(self.lengths == 0):
            raise ValueError("the controller needs the reduced arm: remove zero-length links")
        if law not in ("multipoint", "single"):
            raise ValueError(f"law must be 'multipoint' or 'single', got {law!r}")
        self.d_abort = float(d_abort)
        self.ee_speed = float(ee_speed)
        self.law: Law = law
        self.self_field = self_field(self_avoidance, float(link_radius), self.ee_speed)
        n = self.lengths.size
        self.n = n
        self.n_obstacle_points = max(n - 2, 0)
        self._pts = np.empty((n + 1, 2))
        self._Jp = np.empty((2, n))
        self._Jinv = np.empty((n, 2))
        self._G = np.empty((2, n))
        self._Ginv = np.empty((n, 2))
        self._null = np.empty(n)

    def repel(self, obstacles: ObstacleState) -> tuple[FloatArray, np.ndarray]:
        """Lambda_dot_i of eqs. (23)-(24) and the in-field mask, (N, 2) and (N,).

        Each point's field is given point by point in ``obstacles``; for clearances that name
        their wall, see :meth:`repel_walls`.
        """
        N = obstacles.distance.shape[0]
        w_t, w_n = repelling_weights(obstacles.angle)
        lam = np.empty((N, 2))
        active = np.empty(N, dtype=np.bool_)
        repel_points_kernel(
            np.ascontiguousarray(obstacles.distance, dtype=np.float64),
            np.ascontiguousarray(obstacles.thickness, dtype=np.float64),
            np.ascontiguousarray(obstacles.strength, dtype=np.float64),
            np.ascontiguousarray(obstacles.exponent, dtype=np.float64),
            np.ascontiguousarray(w_t),
            np.ascontiguousarray(w_n),
            np.ascontiguousarray(obstacles.normal, dtype=np.float64),
            np.ascontiguousarray(obstacles.tangent, dtype=np.float64),
            self.d_abort,
            self.ee_speed,
            lam,
            active,
        )
        if self.law == "single" and np.count_nonzero(active) > 1:
            nearest = int(np.argmin(np.where(active, obstacles.distance, np.inf)))
            keep = np.zeros_like(active)
            keep[nearest] = True
            active = keep
            lam = np.where(active[:, None], lam, 0.0)
        return lam, active

    def repel_walls(
        self,
        distance: FloatArray,
        wall: np.ndarray,
        normal: FloatArray,
        tangent: FloatArray,
        fields: FieldTables,
        lam: FloatArray,
        active: np.ndarray,
    ) -> float:
        """Eqs. (23)-(24) for N points from the index of each point's nearest wall, in place.

        The fast path of a simulation step: no allocation, the fields looked up per wall.
        Multi-point law only (eq. 20); the ``"single"`` law's choice of the nearest point is
        :meth:`repel`'s.

        Args:
            distance: (N,) clearance of each obstacle-avoidance point, cm (inf: no wall near).
            wall: (N,) integer index of the nearest wall into ``fields``, -1 for none.
            normal: (N, 2) unit normal of that wall into free space.
            tangent: (N, 2) unit tangent of that wall.
            fields: the per-wall tables (:func:`field_tables`).
            lam: (N, 2) float64, written: Lambda_dot_i, cm per step (0 outside every field).
            active: (N,) bool, written: which points are inside a field.

        Returns:
            The summed depth of the points into their fields, each as a fraction of the
            field's thickness (0 outside, 1 at d_ABORT).
        """
        return float(
            repel_kernel(
                distance,
                wall,
                fields.thickness,
                fields.strength,
                fields.exponent,
                fields.w_tangent,
                fields.w_normal,
                normal,
                tangent,
                self.d_abort,
                self.ee_speed,
                lam,
                active,
            )
        )

    def step(
        self, angles: FloatArray, x_dot_e: FloatArray, obstacles: ObstacleState | None
    ) -> ControlStep:
        """One control step (eq. 20, or eq. 19 for ``law="single"``).

        Args:
            angles: (n,) relative joint angles, rad.
            x_dot_e: (2,) desired end-effector velocity, cm per step.
            obstacles: clearances of the N obstacle-avoidance points, or None for none.

        Returns:
            The joint velocities and diagnostics.
        """
        N = self.n_obstacle_points
        if obstacles is None or N == 0:
            lam = np.zeros((N, 2))
            active = np.zeros(N, dtype=np.bool_)
        else:
            lam, active = self.repel(obstacles)
        return self.step_with_repel(angles, x_dot_e, lam, active)

    def step_with_repel(
        self, angles: FloatArray, x_dot_e: FloatArray, lam: FloatArray, active: np.ndarray
    ) -> ControlStep:
        """Eq. (20) with the repelling velocities already computed; see :meth:`step`."""
        theta_dot = np.empty(self.n)
        coar, damped, min_rank = step_kernel(
            self.lengths,
            _f64(angles),
            _f64(x_dot_e),
            _f64(lam),
            active if active.dtype == np.bool_ else active.astype(np.bool_),
            self.law == "single",
            self._pts,
            self._Jp,
            self._Jinv,
            self._G,
            self._Ginv,
            theta_dot,
            self._null,
            self.self_field,
        )
        return ControlStep(theta_dot, float(coar), lam, active, bool(damped), int(min_rank))

    def coar_of(self, angles: FloatArray, theta_dot: FloatArray) -> tuple[float, float]:
        """COAR of any applied joint velocity, and the manipulability w at ``angles``.

        COAR = ||(I - J_e^# J_e) theta_dot|| / ||J_e^# J_e theta_dot||: the null-space part of
        the motion over its end-effector part. For the output of eq. (20) the null-space part is
        exactly the sum of eq. (22), so this equals the controller's own COAR; it also scores a
        learned policy's actions on the same scale.
        """
        coar, w, _ = self.measure(angles, theta_dot)
        return coar, w

    def measure(self, angles: FloatArray, theta_dot: FloatArray) -> tuple[float, float, float]:
        """(COAR, w, max_i |theta_dot_i|) of a joint velocity in one compiled pass.

        The last is inf when an entry is not finite (then COAR and w are NaN).
        """
        coar, w, fastest = coar_kernel(
            self.lengths, _f64(angles), _f64(theta_dot), self._pts, self._Jp, self._Jinv
        )
        return float(coar), float(w), float(fastest)


def controller_step(
    lengths: FloatArray,
    angles: FloatArray,
    x_dot_e: FloatArray,
    obstacles: ObstacleState | None,
    *,
    d_abort: float,
    ee_speed: float,
    law: Law = "multipoint",
    self_avoidance: SelfAvoidance | None = None,
    link_radius: float = 0.0,
) -> ControlStep:
    """One step of eq. (20) as a function (builds a :class:`NullSpaceController` each call)."""
    ctrl = NullSpaceController(
        lengths, d_abort, ee_speed, law, self_avoidance=self_avoidance, link_radius=link_radius
    )
    return ctrl.step(angles, x_dot_e, obstacles)
