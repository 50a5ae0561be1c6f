"""The baseline controller's joint velocity at a pose, written once for the compiled paths.

:func:`controller_velocity` is :meth:`~armbox_gym.sim.task.TestTrajectory.baseline_velocity`
in compiled form: the end effector's desired velocity toward the current target (at the
scene's ``ee_speed``, zero within ``goal_radius``), then the multi-point null-space law,
eq. (20) (:func:`~armbox_gym.core.kernels.step_into_kernel`), with the controller's
self-avoidance and the extra obstacle-avoidance points when the scene switches them on (both
beyond the paper). The repelling velocities of eqs. (23)-(24) are the caller's, from the pose
update (:func:`~armbox_gym.sim.step.pose_update`). Two loops call it: the compiled evaluator's
test trajectory (:func:`armbox_gym.sim.compiled._trajectory`) and the native vector env's
batched baseline (:func:`armbox_gym.sim.lane_controller.baseline_lanes`); the pymunk task is
the oracle they are compared with (``python -m experiments.compare_backends``).

Units: cm, rad, control steps.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from armbox_gym.core.avoid_kernels import extra_avoid_kernel
from armbox_gym.core.kernels import step_into_kernel

__all__ = ["control_buffers", "controller_velocity", "self_field_of"]


@nb.njit(cache=True, fastmath=False)
def self_field_of(params):  # pragma: no cover - compiled
    """The (5,) ``self_field`` of the scene's scalars (strength 0: off, the paper's law).

    Args:
        params: the scene's scalars (:class:`~armbox_gym.sim.scene_arrays.SceneParams`).

    Returns:
        link radius (cm), thickness (cm), strength, exponent and ``ee_speed`` (cm per step), as
        :func:`~armbox_gym.core.controller.self_field` builds it for the Python controller.
    """
    field = np.empty(5)
    field[0] = params.link_radius
    field[1] = params.self_thickness
    field[2] = params.self_strength
    field[3] = params.self_exponent
    field[4] = params.ee_speed
    return field


@nb.njit(cache=True, fastmath=False)
def control_buffers(n):  # pragma: no cover - compiled
    """The work arrays of :func:`controller_velocity` for an ``n``-link arm, in its order.

    Returns:
        ``(spts, jp, jinv, g, ginv, td, null, jo, xd)``: (n+1, 2), (2, n), (n, 2), (2, n),
        (n, 2), (n,), (n,), (2, n), (2,) float64.
    """
    return (
        np.empty((n + 1, 2)), np.empty((2, n)), np.empty((n, 2)), np.empty((2, n)),
        np.empty((n, 2)), np.empty(n), np.empty(n), np.empty((2, n)), np.empty(2),
    )  # fmt: skip


@nb.njit(cache=True, fastmath=False, inline="always")
def controller_velocity(
    lengths, angles, dx, dy, dist, lam, active, wall_a, wall_b, wall_n, wall_t, fields, base,
    params, self_field, spts, jp, jinv, g, ginv, td, null, jo, xd,
):  # fmt: skip  # pragma: no cover - compiled
    """The controller's joint velocity at the pose, eq. (20), written into ``td``.

    Positional arrays and scalars, inlined, for the reason :func:`~armbox_gym.sim.step._advance`
    gives (a NamedTuple read every step costs the loops a reference count per array; so does
    a row view such as ``pts[n]``, hence the target's offset as two numbers).

    Args:
        lengths: (n,) link lengths, cm.
        angles: (n,) relative joint angles, rad.
        dx: the current target's x minus the end effector's, cm.
        dy: the same in y, cm.
        dist: the end effector's distance to the target, cm (the state's).
        lam: (n-2, 2) the repelling velocities Lambda_dot_i of eqs. (23)-(24), cm per step.
        active: (n-2,) bool, the points inside a field.
        wall_a: (W, 2) the walls' first ends, cm (the scene's
            :class:`~armbox_gym.sim.scene_arrays.SceneArrays`, as the next five).
        wall_b: (W, 2) their second ends, cm.
        wall_n: (W, 2) their normals.
        wall_t: (W, 2) their unit tangents.
        fields: (5, W+1) the field tables.
        base: (2,) the base, cm.
        params: the scene's scalars (:class:`~armbox_gym.sim.scene_arrays.SceneParams`).
        self_field: (5,) :func:`self_field_of` ``params``.
        spts: (n+1, 2) written: the arm's points with the base at the origin, cm.
        jp: (2, n) written: J_e at ``angles``.
        jinv: (n, 2) written: J_e^#.
        g: (2, n) scratch.
        ginv: (n, 2) scratch.
        td: (n,) written: theta_dot, rad per step.
        null: (n,) written: its null-space part, rad per step.
        jo: (2, n) scratch.
        xd: (2,) written: the desired end-effector velocity, cm per step.
    """
    ee_speed = params.ee_speed
    # end_effector_velocity: toward the target at ee_speed, 0 within goal_radius
    if dist <= params.goal_radius:
        xd[0] = 0.0
        xd[1] = 0.0
    else:
        f = min(ee_speed, dist) / dist
        xd[0] = dx * f
        xd[1] = dy * f
    step_into_kernel(
        lengths, angles, xd, lam, active, False, spts, jp, jinv, g, ginv, td, null, jo,
        self_field,
    )  # fmt: skip
    if params.avoid_mode:  # the extra obstacle-avoidance points (beyond the paper)
        extra_avoid_kernel(
            params.avoid_mode, spts, base, wall_a, wall_b, wall_n, wall_t, fields,
            params.d_abort, ee_speed, params.max_distance, jp, jinv, td, null,
        )  # fmt: skip
