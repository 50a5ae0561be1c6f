"""One control step of one arm, written once: the compiled core every compiled loop calls.

:func:`advance` is the meaning of one control step of the test trajectory
(:meth:`~armbox_gym.sim.task.TestTrajectory.step`, the pymunk reference it is pinned to bit for
bit): the singular verdict, the pose update (forward kinematics, the closed-form nearest wall,
eqs. 23-24 at the new pose), the swept contact and crash tests
(:func:`~armbox_gym.core.sweep.step_contact_kernel`), t0, the targets reached and the phase
(t1, t2), and the verdicts (crash, minor hit, completion). Its callers are loops around it:

* :func:`armbox_gym.sim.compiled._trajectory` (the evaluator): {the controller's velocity
  (eq. 20), :func:`advance`, :func:`stuck_verdict`, the measures' logs};
* :func:`armbox_gym.sim.compiled_step.step_lanes` (``ArmBox-v0`` on one lane, its native
  vector env on N): {the clipped action, :func:`advance`, the reward, the observation}.

A new rule of the step (self-collision, joint limits) is one edit here: a crash rule is one
more test in the block marked *crash verdicts* of :func:`advance` (with a message code in
:mod:`armbox_gym.sim.codes` and its text in :func:`armbox_gym.sim.compiled.format_message`),
a contact rule one more term of ``contact``; both loops then obey it (the pymunk task, the
reference, gets its own copy to be tested against).

Data are named: an arm is an :class:`ArmState` (its lengths, angles, points and two rows of
named columns, :data:`~armbox_gym.sim.codes.ARM_INTS` and
:data:`~armbox_gym.sim.codes.ARM_FLOATS`), the scene a
:class:`~armbox_gym.sim.scene_arrays.SceneArrays` and a
:class:`~armbox_gym.sim.scene_arrays.SceneParams`, the work buffers a :class:`Scratch`, and a
step's answer a :class:`StepCodes`.

Units: cm, rad, control steps.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba as nb
import numpy as np

from armbox_gym.core.kernels import fk_kernel, repel_kernel
from armbox_gym.core.sweep import self_collision_kernel, step_contact_kernel
from armbox_gym.core.types import FloatArray
from armbox_gym.core.wall_kernels import cull_slack, nearest_wall_culled_kernel
from armbox_gym.sim.codes import (
    APPROACH,
    BEST_DISTANCE,
    BEST_STEP,
    CLOSEST,
    CONTACT,
    CRASH,
    DISTANCE,
    DOF,
    DONE,
    FASTEST,
    JOINT_LIMIT,
    MAX_PENETRATION,
    MESSAGE,
    MESSAGE_A,
    MESSAGE_B,
    MINOR,
    MINOR_HIT,
    MSG_COMPLETED,
    MSG_CROSS,
    MSG_EE,
    MSG_FAST,
    MSG_JOINT,
    MSG_LIMIT,
    MSG_LOCAL_MIN,
    MSG_NONE,
    MSG_NONFINITE,
    MSG_SELF,
    MSG_STEP_LIMIT,
    MSG_THROUGH,
    MSG_WITHIN,
    OUTCOME,
    PHASE,
    RUNNING,
    SELF_COLLISION,
    SINGULAR,
    STEPS,
    STUCK,
    STUCK_PROGRESS,
    STUCK_WINDOW,
    SUCCESS,
    T0,
    T1,
    T2,
    TARGET,
)
from armbox_gym.sim.task_kernels import (
    beyond_gate,
    contact_penetration,
    skip_reached,
    target_distance,
)

__all__ = [
    "ArmState",
    "Scratch",
    "StepCodes",
    "advance",
    "begin",
    "field_depth_kernel",
    "pose_update",
    "scratch_slack",
    "stuck_verdict",
]


class ArmState(NamedTuple):
    """One arm's state, views the kernels read and write in place.

    Attributes:
        lengths: (n,) the reduced design's link lengths, cm (no zeros).
        angles: (n,) its relative joint angles, rad.
        points: (n+1, 2) base, joints and end effector, cm.
        ints: (len(ARM_INTS),) int64 row, columns :data:`~armbox_gym.sim.codes.ARM_INTS`.
        floats: (>= len(ARM_FLOATS),) float64 row, columns
            :data:`~armbox_gym.sim.codes.ARM_FLOATS` first.
    """

    lengths: FloatArray
    angles: FloatArray
    points: FloatArray
    ints: np.ndarray
    floats: FloatArray


class Scratch(NamedTuple):
    """An arm's work buffers and its box-cull margin (:func:`scratch_slack`).

    Attributes:
        slack: the box culls' margin, cm.
        old: (n+1, 2) the pose a step starts from, cm.
        qd: (k,) clearances of the obstacle-avoidance points then the end effector, cm.
        qn: (k, 2) their walls' normals.
        qt: (k, 2) their walls' tangents.
        qw: (k,) int64 their walls (-1: none in range).
        lam: (k-1, 2) the repelling velocities of eqs. (23)-(24), cm per step (written when
            ``repel``).
        active: (k-1,) bool, the points inside a field (written when ``repel``).
        chord_d: (k,) the chords' least distances to a wall, cm.
        chord_w: (k,) int64 their walls.
        repel: form eqs. (23)-(24) in full at each pose (the controller needs them); else
            only the field depth (:func:`field_depth_kernel`, the same number).
    """

    slack: float
    old: FloatArray
    qd: FloatArray
    qn: FloatArray
    qt: FloatArray
    qw: np.ndarray
    lam: FloatArray
    active: np.ndarray
    chord_d: FloatArray
    chord_w: np.ndarray
    repel: bool


class StepCodes(NamedTuple):
    """What one :func:`advance` did, as the task's ``StepReport`` says it.

    The env's reward reads it; the outcome and the rest are in the arm's state.

    Attributes:
        crashed: the step ended as a crash.
        minor_hit: a link touched the enclosure this step (no crash).
        targets_reached: poles or subgoals reached (0 on a crash or a singular step).
        progress: decrease of the distance to the current target, cm (0 on a crash).
        field_depth: eq. (24)'s depth of the obstacle-avoidance points at the new pose.
    """

    crashed: bool
    minor_hit: bool
    targets_reached: int
    progress: float
    field_depth: float


@nb.njit(cache=True, fastmath=False)
def field_depth_kernel(distance, wall, thickness, d_abort, count):  # pragma: no cover - compiled
    """:func:`~armbox_gym.core.kernels.repel_kernel`'s return of the first ``count`` points.

    The field depth alone, by the same operations in the same order (for a loop that reads
    neither the repelling velocities nor the active flags, so the power of eq. 24 is not formed).
    """
    depth = 0.0
    for p in range(count):
        j = wall[p]
        term = 0.0
        if j >= 0:
            t = thickness[j]
            d = distance[p]
            if not d > d_abort + t:
                ratio = (d - d_abort) / t
                if ratio < 0.0:
                    ratio = 0.0
                term = 1.0 - ratio
        depth += term
    return depth


@nb.njit(cache=True, fastmath=False)
def scratch_slack(lengths, scene, params):  # pragma: no cover - compiled
    """The box culls' margin of an arm: every coordinate within |base| + its length, or a wall's."""
    scale = abs(scene.base[0]) + abs(scene.base[1])
    for i in range(lengths.shape[0]):
        scale += abs(lengths[i])
    return cull_slack(2.0 * max(scale, params.wall_scale))


@nb.njit(cache=True, fastmath=False)
def pose_update(arm, scene, params, scratch):  # pragma: no cover - compiled
    """The task's ``_update_pose``: forward kinematics, clearances and eqs. (23)-(24).

    Returns:
        The field depth of the obstacle-avoidance points at the pose (eq. 24, each point's
        depth a fraction of its field's thickness).
    """
    return _pose_update(
        arm.lengths, arm.angles, arm.points, scene.wall_a, scene.wall_b, scene.wall_n,
        scene.wall_t, scene.boxes, scene.fields, scene.base, params, scratch.slack, scratch.qd,
        scratch.qn, scratch.qt, scratch.qw, scratch.lam, scratch.active, scratch.repel,
    )  # fmt: skip


@nb.njit(cache=True, fastmath=False, inline="always")
def _pose_update(
    lengths,
    angles,
    points,
    wall_a,
    wall_b,
    wall_n,
    wall_t,
    boxes,
    fields,
    base,
    params,
    slack,
    qd,
    qn,
    qt,
    qw,
    lam,
    active,
    repel,
):  # pragma: no cover - compiled
    """:func:`pose_update` on the arrays of the arm and its scratch, unpacked once by a loop."""
    n = lengths.shape[0]
    first = min(2, n)
    fk_kernel(lengths, angles, base[0], base[1], points)
    nearest_wall_culled_kernel(
        points[first:], wall_a, wall_b, wall_n, wall_t, boxes,
        params.wall_radius, params.max_distance, slack, qd, qn, qt, qw,
    )  # fmt: skip
    m = qd.shape[0] - 1
    f = fields
    if repel:
        return repel_kernel(
            qd[:m], qw[:m], f[0], f[1], f[2], f[3], f[4], qn[:m], qt[:m], params.d_abort,
            params.ee_speed, lam, active,
        )  # fmt: skip
    return field_depth_kernel(qd, qw, f[0], params.d_abort, m)


@nb.njit(cache=True, fastmath=False)
def begin(arm, scene, params, scratch):  # pragma: no cover - compiled
    """The task's ``reset`` at the arm's angles: the pose, t0 at step 0 and the targets reached.

    Returns:
        The field depth at the start pose.
    """
    li = arm.ints
    lf = arm.floats
    n = arm.lengths.shape[0]
    depth = pose_update(arm, scene, params, scratch)
    ex = arm.points[n, 0]
    ey = arm.points[n, 1]
    li[OUTCOME] = RUNNING
    li[STEPS] = 0
    li[T0] = -1
    li[T1] = -1
    li[T2] = -1
    li[MINOR] = 0
    li[CONTACT] = 0
    li[MESSAGE] = MSG_NONE
    li[MESSAGE_A] = 0
    li[MESSAGE_B] = 0
    li[TARGET] = 0
    li[PHASE] = APPROACH
    li[BEST_STEP] = 0
    li[DOF] = n
    lf[MAX_PENETRATION] = 0.0
    lf[FASTEST] = 0.0
    lf[BEST_DISTANCE] = target_distance(scene.targets, 0, ex, ey)
    gate = scene.gate
    if gate[0] == 0.0 or beyond_gate(gate, ex, ey):
        li[T0] = 0
    # _skip_reached at the start pose
    tidx, phase, t1, t2, reached, dist = skip_reached(
        scene.targets, 0, APPROACH, -1, -1, 0, params.first_subgoal, params.goal_radius, ex, ey,
        target_distance(scene.targets, 0, ex, ey),
    )  # fmt: skip
    li[TARGET] = tidx
    li[PHASE] = phase
    li[T1] = t1
    li[T2] = t2
    if reached:
        lf[BEST_DISTANCE] = dist
        li[BEST_STEP] = 0
    lf[CLOSEST] = dist
    lf[DISTANCE] = dist
    return depth


@nb.njit(cache=True, fastmath=False)
def advance(arm, theta_dot, scene, params, scratch):  # pragma: no cover - compiled
    """One control step of the test trajectory by the joint velocity ``theta_dot``, in place.

    The semantics of :meth:`~armbox_gym.sim.task.TestTrajectory.step` (whose stuck verdicts
    are :func:`stuck_verdict`): the arm's state (:class:`ArmState`) is advanced and its
    outcome, message and counters written; the logs of the measures are the caller's.

    Args:
        arm: the arm (running: outcome -1).
        theta_dot: (n,) joint velocity, rad per step.
        scene: the scene's arrays (:class:`~armbox_gym.sim.scene_arrays.SceneArrays`).
        params: its scalars (:class:`~armbox_gym.sim.scene_arrays.SceneParams`).
        scratch: the arm's buffers (:class:`Scratch`); ``qd`` .. ``active`` hold the new pose's
            clearances and repelling on return.

    Returns:
        The step's :class:`StepCodes`.
    """
    return _advance(
        arm.lengths, arm.angles, arm.points, arm.ints, arm.floats, theta_dot, *scene, params,
        scratch.slack, scratch.old, scratch.qd, scratch.qn, scratch.qt, scratch.qw, scratch.lam,
        scratch.active, scratch.chord_d, scratch.chord_w, scratch.repel,
    )  # fmt: skip


@nb.njit(cache=True, fastmath=False, inline="always")
def _advance(
    lengths, angles, points, ints, floats, theta_dot, wall_a, wall_b, wall_n, wall_t, boxes,
    fields, targets, gate, base, joint_limits, params, slack, old, qd, qn, qt, qw, lam, active,
    chord_d, chord_w, repel,
):  # fmt: skip  # pragma: no cover - compiled
    """:func:`advance` on the arrays of :class:`ArmState` and :class:`Scratch`, in that order.

    The body of the step, written once; its arguments are the fields of :class:`ArmState`,
    the step's velocity, the fields of :class:`~armbox_gym.sim.scene_arrays.SceneArrays`, the
    scene's scalars and the fields of :class:`Scratch`, in their orders. The loops over many
    steps (:func:`armbox_gym.sim.compiled._trajectory`,
    :func:`armbox_gym.sim.compiled_step.step_lanes`) read their NamedTuples once and call this,
    inlined: numba counts a reference for every array read out of a tuple, and reading them
    every step cost the evaluator's kernel 1.27x and the vector env's 1.15x its time (best of
    30 CPU times, interleaved with the positional kernels of f0ee19c).
    """
    li = ints
    lf = floats
    ang = angles
    pts = points
    n = ang.shape[0]
    # The singular verdict: a joint speed above the limit, or a non-finite one.
    fastest = 0.0
    for i in range(n):
        v = abs(theta_dot[i])
        if not v < math.inf:  # NaN or inf
            fastest = math.inf
            break
        if v > fastest:
            fastest = v
    if not fastest <= params.max_joint_speed:
        li[OUTCOME] = SINGULAR
        li[MESSAGE] = MSG_FAST if fastest < math.inf else MSG_NONFINITE
        lf[FASTEST] = fastest
        return StepCodes(False, False, 0, 0.0, 0.0)
    tidx = li[TARGET]
    before = target_distance(targets, tidx, pts[n, 0], pts[n, 1])
    for i in range(n + 1):
        old[i, 0] = pts[i, 0]
        old[i, 1] = pts[i, 1]
    for i in range(n):
        ang[i] = ang[i] + theta_dot[i]
    depth = _pose_update(
        lengths,
        ang,
        pts,
        wall_a,
        wall_b,
        wall_n,
        wall_t,
        boxes,
        fields,
        base,
        params,
        slack,
        qd,
        qn,
        qt,
        qw,
        lam,
        active,
        repel,
    )
    # The sweep from the old pose to the new (least: the nearest link's distance where below
    # reach; the contact rule and the penetration need no more).
    d_abort = params.d_abort
    reach = params.link_radius + params.wall_radius
    first = min(2, n)
    crashed_chord, crossing, cross_wall, sweeping, least = step_contact_kernel(
        old, pts, first, wall_a, wall_b, boxes, params.wall_radius, d_abort,
        reach, slack, chord_d, chord_w,
    )  # fmt: skip
    contact, pen = contact_penetration(least, reach, sweeping, crossing)
    if contact:
        li[CONTACT] += 1
        if pen > lf[MAX_PENETRATION]:
            lf[MAX_PENETRATION] = pen
    steps = li[STEPS] + 1
    li[STEPS] = steps
    ex = pts[n, 0]
    ey = pts[n, 1]
    if li[T0] < 0 and gate[0] != 0.0 and beyond_gate(gate, ex, ey):
        li[T0] = steps
    # The targets reached and the phase (t1, t2); each target distance computed once.
    dist = target_distance(targets, tidx, ex, ey)
    progress = before - dist
    tidx, phase, t1, t2, reached, dist = skip_reached(
        targets, tidx, li[PHASE], li[T1], li[T2], steps, params.first_subgoal,
        params.goal_radius, ex, ey, dist,
    )  # fmt: skip
    li[TARGET] = tidx
    li[PHASE] = phase
    li[T1] = t1
    li[T2] = t2
    lf[DISTANCE] = dist
    if reached:
        lf[BEST_DISTANCE] = dist
        li[BEST_STEP] = steps
        lf[CLOSEST] = dist
    elif dist < lf[CLOSEST]:
        lf[CLOSEST] = dist
    # --- crash verdicts: at the new pose, then along the chords, then a crossing link, then a
    # joint past its limit (the angles move linearly, so outside [low, high] after the step is
    # passing it during the step), then self-collision. A new crash rule is one more test here,
    # with its code.
    k_q = qd.shape[0]
    n_obs = k_q - 1
    nearest = math.inf
    arg = -1
    for i in range(n_obs):
        if qd[i] < nearest:
            nearest = qd[i]
            arg = i
    if n_obs > 0 and arg < 0:
        arg = 0
    msg = MSG_NONE
    msg_a = 0
    msg_b = 0
    if nearest < d_abort:
        msg = MSG_JOINT
        msg_a = arg + 3
    elif qd[k_q - 1] < d_abort:
        msg = MSG_EE
    elif crashed_chord >= 0:
        msg = MSG_THROUGH if chord_d[crashed_chord] + params.wall_radius <= 0.0 else MSG_WITHIN
        msg_a = first + crashed_chord
        msg_b = chord_w[crashed_chord]
    elif crossing >= 0 and params.crossing_crashes:
        msg = MSG_CROSS
        msg_a = crossing
        msg_b = cross_wall
    outcome = CRASH
    if msg == MSG_NONE and params.joint_limits:  # a joint passed its limit during the step
        for i in range(n):
            side = 0 if ang[i] < joint_limits[i, 0] else 1 if ang[i] > joint_limits[i, 1] else -1
            if side >= 0:
                outcome = JOINT_LIMIT
                msg = MSG_LIMIT
                msg_a = i
                msg_b = side
                break
    if msg == MSG_NONE and params.self_collision:  # two non-neighbour links touch or cross
        pair_a, pair_b = self_collision_kernel(old, pts, params.link_radius)
        if pair_a >= 0:
            outcome = SELF_COLLISION
            msg = MSG_SELF
            msg_a = pair_a
            msg_b = pair_b
    if msg != MSG_NONE:
        li[OUTCOME] = outcome
        li[MESSAGE] = msg
        li[MESSAGE_A] = msg_a
        li[MESSAGE_B] = msg_b
        return StepCodes(True, False, 0, 0.0, depth)  # the task's _finish on a crash
    # --- the minor hit and completion
    if contact:
        li[MINOR] += 1
    if phase == DONE:
        li[OUTCOME] = MINOR_HIT if li[MINOR] else SUCCESS
        li[MESSAGE] = MSG_COMPLETED
    return StepCodes(False, contact, reached, progress, depth)


@nb.njit(cache=True, fastmath=False)
def stuck_verdict(arm, params):  # pragma: no cover - compiled
    """The task's stuck verdicts after a step that did not end it (``stop_when_stuck``).

    STUCK when the end effector got no closer than :data:`~armbox_gym.sim.codes.STUCK_PROGRESS`
    to its target over :data:`~armbox_gym.sim.codes.STUCK_WINDOW` steps (a local minimum), or
    at the scene's step limit. Returns whether the arm is stuck.
    """
    li = arm.ints
    lf = arm.floats
    steps = li[STEPS]
    dist = lf[DISTANCE]
    if dist < lf[BEST_DISTANCE] - STUCK_PROGRESS:
        lf[BEST_DISTANCE] = dist
        li[BEST_STEP] = steps
    elif steps - li[BEST_STEP] >= STUCK_WINDOW:
        li[OUTCOME] = STUCK
        li[MESSAGE] = MSG_LOCAL_MIN
        li[MESSAGE_A] = li[TARGET]
        return True
    if steps >= params.max_steps:
        li[OUTCOME] = STUCK
        li[MESSAGE] = MSG_STEP_LIMIT
        return True
    return False
