"""The null-space controller (eq. 20) on the native vector env's lanes, in one numba call.

:func:`baseline_lanes` is :meth:`~armbox_gym.sim.task.TestTrajectory.baseline_velocity` as
the env's action (:meth:`~armbox_gym.envs.arm_box.ArmBoxEnv.action_for`) for every lane of a
:class:`~armbox_gym.sim.compiled_step.LaneState`, so that
:class:`~armbox_gym.envs.policies.NullSpacePolicy` drives
:class:`~armbox_gym.envs.vector.ArmBoxVectorEnv` from the state its compiled step advances.
Per lane it takes the compiled evaluator's path (:func:`armbox_gym.sim.compiled._trajectory`):
eqs. (23)-(24) at the lane's pose (:func:`~armbox_gym.sim.step._pose_update` with ``repel``),
then the controller's velocity, eq. (20), by the evaluator's own function
(:func:`~armbox_gym.sim.control.controller_velocity`); the evaluator and the task agree on these
to the last bit (``python -m experiments.compare_backends``), so the actions are those the
policy computes on ``SyncVectorEnv`` of ``ArmBox-v0`` from the same states
(``tests/envs/test_lane_controller.py``).

Units: cm, rad, control steps.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from armbox_gym.sim.codes import DISTANCE, DOF, OUTCOME, TARGET
from armbox_gym.sim.control import control_buffers, controller_velocity, self_field_of
from armbox_gym.sim.step import _pose_update, scratch_slack

__all__ = ["baseline_lanes"]


@nb.njit(cache=True, fastmath=False)
def _buffers(n):  # pragma: no cover - compiled
    """The work arrays of an ``n``-link arm: its pose's and eqs. (23)-(24)'s."""
    k_q = n + 1 - min(2, n)
    return (
        np.empty((n + 1, 2)), np.empty(k_q), np.empty((k_q, 2)), np.empty((k_q, 2)),
        np.empty(k_q, dtype=np.int64), np.zeros((k_q - 1, 2)), np.zeros(k_q - 1, dtype=np.bool_),
    )  # fmt: skip


@nb.njit(cache=True, fastmath=False)
def baseline_lanes(saturate, scene, params, env, lanes, actions):  # pragma: no cover - compiled
    """The null-space controller's action of every lane, written into ``actions``.

    A lane whose episode ended (an outcome) gets zeros, as the single env's policy gives an
    ended task. Otherwise the action is ``theta_dot / max_speed`` on the lane's live slots (0
    elsewhere), ``theta_dot`` the controller's joint velocity (eq. 20, rad per step); if an
    entry exceeds 1 in magnitude (a step ``evaluate_design`` ends "singular") it is clipped to
    [-1, 1] when ``saturate`` (the saturated controller), else the whole action is zeros (the
    paper's controller stops). Non-finite entries pass through (the env then raises).

    Args:
        saturate: the variant (see above).
        scene: the scene's arrays (:class:`~armbox_gym.sim.scene_arrays.SceneArrays`).
        params: its scalars (:class:`~armbox_gym.sim.scene_arrays.SceneParams`).
        env: the env's settings (:class:`~armbox_gym.sim.compiled_step.EnvParams`).
        lanes: the lanes' state (:class:`~armbox_gym.sim.compiled_step.LaneState`), read only.
        actions: (N, n_slots) float64, written.
    """
    # by name: the controller reads these fields only (a new field of SceneArrays is no edit)
    wall_a, wall_b, wall_n, wall_t = scene.wall_a, scene.wall_b, scene.wall_n, scene.wall_t
    boxes, fields, targets, base = scene.boxes, scene.fields, scene.targets, scene.base
    n_targets = targets.shape[0]
    max_speed = env.max_speed
    self_field = self_field_of(params)  # the controller's self-avoidance, as the evaluator's
    # the buffers of an arm of `size` links, made again only when a lane's DOF differs from
    # the last one's (lanes mostly share one design)
    size = lanes.lengths.shape[1]
    pts, qd, qn, qt, qw, lam, active = _buffers(size)
    spts, jp, jinv, g, ginv, td, null, jo, xd = control_buffers(size)
    for lane in range(actions.shape[0]):
        for j in range(actions.shape[1]):
            actions[lane, j] = 0.0
        li = lanes.ints[lane]
        if li[OUTCOME] >= 0:
            continue
        n = li[DOF]
        lengths = lanes.lengths[lane, :n]
        angles = lanes.angles[lane, :n]
        live = lanes.live[lane]
        if n != size:
            size = n
            pts, qd, qn, qt, qw, lam, active = _buffers(n)
            spts, jp, jinv, g, ginv, td, null, jo, xd = control_buffers(n)
        for p in range(lam.shape[0]):
            lam[p, 0] = 0.0
            lam[p, 1] = 0.0
            active[p] = False
        # eqs. (23)-(24) at the lane's pose, as the task's _update_pose formed them
        _pose_update(
            lengths, angles, pts, wall_a, wall_b, wall_n, wall_t, boxes, fields, base, params,
            scratch_slack(lengths, scene, params), qd, qn, qt, qw, lam, active, True,
        )  # fmt: skip
        # baseline_velocity, as the evaluator's loop computes it (sim/control.py)
        k = min(li[TARGET], n_targets - 1)
        controller_velocity(
            lengths, angles, targets[k, 0] - pts[n, 0], targets[k, 1] - pts[n, 1],
            lanes.floats[lane, DISTANCE], lam, active, wall_a, wall_b, wall_n, wall_t, fields,
            base, params, self_field, spts, jp, jinv, g, ginv, td, null, jo, xd,
        )  # fmt: skip
        # ArmBoxEnv.action_for, then NullSpacePolicy.action's test: np.max(|a|) > 1, where a
        # NaN makes the max NaN and the test False
        row = actions[lane]
        big = False
        nan = False
        for i in range(n):
            a = td[i] / max_speed
            row[live[i]] = a
            if abs(a) > 1.0:
                big = True
            elif a != a:
                nan = True
        if big and not nan:
            for j in range(row.shape[0]):
                row[j] = min(max(row[j], -1.0), 1.0) if saturate else 0.0
