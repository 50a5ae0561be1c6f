"""One control step of many ``ArmBox-v0`` arms in one numba call (the native vector env's step).

:func:`step_lanes` advances N *lanes*, one arm each, by one env step: the action's joint
velocity (``clip(action, -1, 1) * max_joint_speed``), then
:meth:`~armbox_gym.sim.task.TestTrajectory.step` with the task's stuck verdicts off (the env's
setting), then the env's rewards and observation
(:meth:`~armbox_gym.envs.arm_box.ArmBoxEnv.step`). It reproduces them step for step and bit for
bit through the kernels the compiled evaluator (:mod:`armbox_gym.sim.compiled`) calls: the
forward kinematics, the closed-form nearest wall (pymunk's clearance to the last bit, up to
exact ties between walls; its bounding-box culled twin
:func:`~armbox_gym.core.wall_kernels.nearest_wall_culled_kernel`), eqs. (23)-(24) for the field
depth, the sweep tests (:func:`~armbox_gym.core.sweep.step_contact_kernel`, the culled twin of
``step_sweep_kernel`` that answers exactly what the env reads: chord crash, crossing, swept wall
end, the nearest link's distance below the contact threshold), COAR and w (eq. 22, eq. 28),
Python's ``math.hypot`` for target distances; sums of reward terms are formed in the order
CPython's ``sum`` forms them (Neumaier's compensated sum from Python 3.12).

A lane's state lives in arrays owned by the caller (:class:`LaneState`): the Python side resets a
lane (through the single env's own reset, so starts and their random draws are the single
env's) and loads the task's state into the lane; the kernel only steps. All lanes share one
scene (:class:`~armbox_gym.sim.compiled.CompiledScene`); lanes may run designs of different
degrees of freedom within the ``n_slots`` of the action layout.

Units: cm, rad, control steps.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass

import numba as nb
import numpy as np

from armbox_gym.core.kernels import coar_kernel, fk_kernel
from armbox_gym.core.sweep import step_contact_kernel
from armbox_gym.core.types import FloatArray
from armbox_gym.core.wall_kernels import cull_slack, nearest_wall_culled_kernel
from armbox_gym.sim.task_kernels import (
    beyond_gate,
    contact_penetration,
    skip_reached,
    target_distance,
)

__all__ = [
    "LANE_FLOATS",
    "LANE_INTS",
    "NEUMAIER_SUM",
    "REWARD_TERMS",
    "LaneState",
    "field_depth_kernel",
    "step_lanes",
    "step_lanes_parallel",
]

LANE_INTS = (
    "target_index",
    "phase",
    "t0",
    "t1",
    "t2",
    "steps",
    "minor_hits",
    "contact_steps",
    "outcome",
    "dof",
)
"""Columns of :attr:`LaneState.ints`: the task's counters (event times -1 for None, outcome an
index into :data:`armbox_gym.sim.compiled.OUTCOME_CODES` or -1 while running) and the lane's DOF."""

LANE_FLOATS = ("gain", "still_reward", "max_penetration", "inv_total")
"""Columns of :attr:`LaneState.floats`: the env's crash bookkeeping (G so far and r_still),
the task's largest penetration (cm) and 1 / total length (1/cm)."""

REWARD_TERMS = (
    "reward_progress",
    "reward_subgoal",
    "reward_complete",
    "reward_depth",
    "reward_minor_hit",
    "reward_crash",
)
"""The env's reward terms, in the order its ``info`` (and its sums) take them."""

NEUMAIER_SUM = sys.version_info >= (3, 12)
"""Whether CPython's ``sum`` of floats is Neumaier's compensated sum (from 3.12), which the
kernel then reproduces (on 3.10-3.11 it is a plain left-to-right sum)."""

# Columns of LaneState.ints and .floats as the kernel reads them.
_TIDX, _PHASE, _T0, _T1, _T2, _STEPS, _MINOR, _CONTACT, _OUTCOME, _DOF = range(10)
_GAIN, _STILL, _MAXPEN, _INV = range(4)


@dataclass(eq=False)
class LaneState:
    """The state of N lanes of ``m`` link slots, as arrays the kernel reads and writes.

    Attributes:
        lengths: (N, m) the reduced design of each lane, cm (first ``dof`` entries used).
        angles: (N, m) its relative joint angles, rad.
        points: (N, m+1, 2) base, joints and end effector, cm.
        live: (N, m) int64, the action / observation slot of each joint of the reduced arm.
        template: (N, obs) float32, the observation's constant part (fills, lengths, mask).
        ints: (N, len(LANE_INTS)) int64.
        floats: (N, len(LANE_FLOATS)) float64.
        angles_log: (N, cap+1, m) angles after each step (row 0 the start), rad.
        coar_log: (N, cap) COAR of each step.
        w_log: (N, cap) w at the pose each step started from, cm^2.
    """

    lengths: FloatArray
    angles: FloatArray
    points: FloatArray
    live: np.ndarray
    template: np.ndarray
    ints: np.ndarray
    floats: FloatArray
    angles_log: FloatArray
    coar_log: FloatArray
    w_log: FloatArray

    @classmethod
    def empty(cls, n_lanes: int, m: int, obs_size: int, capacity: int) -> LaneState:
        """Zeroed state of ``n_lanes`` lanes of ``m`` slots, logs for ``capacity`` steps."""
        return cls(
            lengths=np.zeros((n_lanes, m)),
            angles=np.zeros((n_lanes, m)),
            points=np.zeros((n_lanes, m + 1, 2)),
            live=np.zeros((n_lanes, m), dtype=np.int64),
            template=np.zeros((n_lanes, obs_size), dtype=np.float32),
            ints=np.zeros((n_lanes, len(LANE_INTS)), dtype=np.int64),
            floats=np.zeros((n_lanes, len(LANE_FLOATS))),
            angles_log=np.zeros((n_lanes, capacity + 1, m)),
            coar_log=np.zeros((n_lanes, capacity)),
            w_log=np.zeros((n_lanes, capacity)),
        )

    @property
    def capacity(self) -> int:
        """Steps the logs hold."""
        return int(self.coar_log.shape[1])


# --------------------------------------------------------------------------- the kernel


@nb.njit(cache=True, fastmath=False)
def _py_min(a, b):  # pragma: no cover - compiled
    """Python's ``min(a, b)``: ``a`` unless ``b < a``."""
    return b if b < a else a


@nb.njit(cache=True, fastmath=False)
def _py_max(a, b):  # pragma: no cover - compiled
    """Python's ``max(a, b)``: ``a`` unless ``b > a``."""
    return b if b > a else a


@nb.njit(cache=True, fastmath=False)
def _py_sum(terms, count, neumaier):  # pragma: no cover - compiled
    """CPython's ``sum`` of the first ``count`` floats of ``terms`` (start 0)."""
    if count == 0:
        return 0.0
    total = 0.0 + terms[0]  # int 0 + float, as sum's integer fast path hands over
    if not neumaier:
        for k in range(1, count):
            total += terms[k]
        return total
    c = 0.0
    for k in range(1, count):
        x = terms[k]
        t = total + x
        if abs(total) >= abs(x):
            c += (total - t) + x
        else:
            c += (x - t) + total
        total = t
    if c != 0.0 and math.isfinite(c):
        total += c
    return total


@nb.njit(cache=True, fastmath=False)
def field_depth_kernel(distance, wall, thickness, d_abort, count):  # pragma: no cover - compiled
    """:func:`~armbox_gym.core.kernels.repel_kernel`'s return of the first ``count`` points.

    The field depth alone, by the same operations in the same order (the env reads neither
    the repelling velocities nor the active flags, so the power of eq. 24 is not formed).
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
def _observe(
    n_slots, live, n, angles, pts, targets, tidx, phase, qd, qn, qw, thickness, inv, template,
    obs, clear,
):  # fmt: skip  # pragma: no cover - compiled
    """The env's ``_observation`` and ``info["clearances"]`` of one lane, in place."""
    for j in range(obs.shape[0]):
        obs[j] = template[j]
    for j in range(clear.shape[0]):
        clear[j] = math.inf
    for i in range(n):
        obs[live[i]] = math.sin(angles[i])
        obs[n_slots + live[i]] = math.cos(angles[i])
    k = min(tidx, targets.shape[0] - 1)
    ee = 2 * n_slots
    obs[ee] = _py_min(_py_max((pts[n, 0] - targets[k, 0]) * inv, -2.0), 2.0)
    obs[ee + 1] = _py_min(_py_max((pts[n, 1] - targets[k, 1]) * inv, -2.0), 2.0)
    c0 = 2 * n_slots + 2
    n0 = 3 * n_slots + 2
    sentinel = thickness.shape[0] - 1
    for p in range(max(n - 2, 0)):
        slot = live[p + 2]
        w = qw[p]
        ratio = qd[p] / thickness[w if w >= 0 else sentinel]
        obs[c0 + slot] = min(max(ratio, 0.0), 2.0)
        obs[n0 + 2 * slot] = qn[p, 0]
        obs[n0 + 2 * slot + 1] = qn[p, 1]
        clear[slot] = qd[p]
    obs[5 * n_slots + 2 + min(max(phase, 0), 2)] = 1.0


@nb.njit(cache=True, fastmath=False, inline="always")
def _scratch_views(
    size, old_full, qd_full, qn_full, qt_full, qw_full, spts_full, jp_flat, jinv_full, td_full,
    chord_d_full, chord_w_full,
):  # fmt: skip  # pragma: no cover - compiled
    """The scratch of the largest arm seen at a ``size``-link arm's shapes (views, no copies).

    Returns ``(first, k_q, n_obs)`` (the first obstacle-avoidance point, the clearance queries,
    the repelled points) and the views, in :func:`_step_chunk`'s order.
    """
    first = min(2, size)
    k_q = size + 1 - first
    return (
        first, k_q, k_q - 1, old_full[: size + 1], qd_full[:k_q], qn_full[:k_q], qt_full[:k_q],
        qw_full[:k_q], spts_full[: size + 1], jp_flat[: 2 * size].reshape((2, size)),
        jinv_full[:size], td_full[:size], chord_d_full[:k_q], chord_w_full[:k_q],
    )  # fmt: skip


@nb.njit(cache=True, fastmath=False)
def _step_chunk(
    lo, hi, run, action, max_episode_steps, n_slots, wall_a, wall_b, wall_n, wall_t, boxes,
    fields, targets, first_subgoal, gate, base, params, max_speed, weights, neumaier, lengths,
    angles, points, live, template, ints, floats, angles_log, coar_log, w_log, obs, reward,
    terminated, truncated, ended, info_f, info_i, info_b, clear,
):  # fmt: skip  # pragma: no cover - compiled
    """:func:`step_lanes` for lanes ``lo..hi-1``, with its own scratch; how many ended."""
    m = lengths.shape[1]
    d_abort = params[0]
    ee_speed = params[1]
    goal_radius = params[2]
    reach = params[4] + params[5]
    wall_radius = params[5]
    max_distance = params[7]
    crossing_crashes = params[8] > 0.0
    thickness = fields[0]
    # the box culls' margin (as the compiled evaluator's): every coordinate is within
    # |base| + the arm's length, or a wall's largest coordinate
    wall_scale = 0.0
    for w in range(wall_a.shape[0]):
        for c in range(2):
            wall_scale = max(wall_scale, abs(wall_a[w, c]), abs(wall_b[w, c]))
    base_scale = abs(base[0]) + abs(base[1])
    # Scratch of the largest arm, and its views at the size of the lane's arm
    old_full = np.empty((m + 1, 2))
    qd_full = np.empty(m + 1)
    qn_full = np.empty((m + 1, 2))
    qt_full = np.empty((m + 1, 2))
    qw_full = np.empty(m + 1, dtype=np.int64)
    spts_full = np.empty((m + 1, 2))
    jp_flat = np.empty(2 * m)
    jinv_full = np.empty((m, 2))
    td_full = np.empty(m)
    chord_d_full = np.empty(m + 1)
    chord_w_full = np.empty(m + 1, dtype=np.int64)
    t = np.empty(6)
    size = m
    (first, k_q, n_obs, old, qd, qn, qt, qw, spts, jp, jinv, theta_dot, chord_d, chord_w) = (
        _scratch_views(
            size, old_full, qd_full, qn_full, qt_full, qw_full, spts_full, jp_flat, jinv_full,
            td_full, chord_d_full, chord_w_full,
        )
    )  # fmt: skip  # the views at the largest arm; rebuilt when a lane's DOF differs
    count = 0
    for lane in range(lo, hi):
        if not run[lane]:
            continue
        n = ints[lane, _DOF]
        if n != size:
            size = n
            (first, k_q, n_obs, old, qd, qn, qt, qw, spts, jp, jinv, theta_dot, chord_d,
             chord_w) = _scratch_views(
                size, old_full, qd_full, qn_full, qt_full, qw_full, spts_full, jp_flat,
                jinv_full, td_full, chord_d_full, chord_w_full,
            )  # fmt: skip
        li = ints[lane]
        lf = floats[lane]
        lens = lengths[lane, :n]
        ang = angles[lane, :n]
        pts = points[lane, : n + 1]
        lv = live[lane]
        scale = base_scale
        for i in range(n):
            scale += abs(lens[i])
        slack = cull_slack(2.0 * max(scale, wall_scale))
        for i in range(n):  # ArmBoxEnv.joint_velocity
            a = action[lane, lv[i]]
            theta_dot[i] = min(max(a, -1.0), 1.0) * max_speed
        # The clip bounds every joint speed by max_speed, so TestTrajectory.step's singular
        # test (fastest > max_joint_speed) never fires here; the caller rejects non-finite
        # actions, as the env does.
        coar, w, _ = coar_kernel(lens, ang, theta_dot, spts, jp, jinv)
        steps = li[_STEPS]
        tidx = li[_TIDX]
        before = target_distance(targets, tidx, pts[n, 0], pts[n, 1])
        for i in range(n + 1):
            old[i, 0] = pts[i, 0]
            old[i, 1] = pts[i, 1]
        for i in range(n):
            ang[i] = ang[i] + theta_dot[i]
        # TestTrajectory._update_pose
        fk_kernel(lens, ang, base[0], base[1], pts)
        nearest_wall_culled_kernel(
            pts[first:], wall_a, wall_b, wall_n, wall_t, boxes, wall_radius, max_distance, slack,
            qd, qn, qt, qw,
        )  # fmt: skip
        depth = field_depth_kernel(qd, qw, thickness, d_abort, n_obs)
        # step_sweep_kernel's answers (least: the nearest link's distance where below reach,
        # else reach; the contact test and the penetration need no more)
        crashed_chord, crossing, _, sweeping, least = step_contact_kernel(
            old, pts, first, wall_a, wall_b, boxes, wall_radius, d_abort, reach, slack, chord_d,
            chord_w,
        )  # fmt: skip
        # TestTrajectory._record_contact
        contact, pen = contact_penetration(least, reach, sweeping, crossing)
        if contact:
            li[_CONTACT] += 1
            if pen > lf[_MAXPEN]:
                lf[_MAXPEN] = pen
        for i in range(n):
            angles_log[lane, steps + 1, i] = ang[i]
        coar_log[lane, steps] = coar
        w_log[lane, steps] = w
        steps += 1
        li[_STEPS] = steps
        if li[_T0] < 0 and gate[0] != 0.0 and beyond_gate(gate, pts[n, 0], pts[n, 1]):
            li[_T0] = steps
        # (each target distance computed once: a hypot of the same differences gives the same)
        dist = target_distance(targets, tidx, pts[n, 0], pts[n, 1])
        progress = before - dist
        tidx, phase, t1, t2, reached, dist = skip_reached(
            targets, tidx, li[_PHASE], li[_T1], li[_T2], steps, first_subgoal, goal_radius,
            pts[n, 0], pts[n, 1], dist,
        )  # fmt: skip
        li[_TIDX] = tidx
        li[_PHASE] = phase
        li[_T1] = t1
        li[_T2] = t2
        # the crash tests: at the new pose, along the chords, a crossing link
        nearest = math.inf
        for i in range(n_obs):
            if qd[i] < nearest:
                nearest = qd[i]
        crashed = (
            nearest < d_abort
            or qd[k_q - 1] < d_abort
            or crashed_chord >= 0
            or (crossing >= 0 and crossing_crashes)
        )
        hit = False
        if crashed:
            li[_OUTCOME] = 2
            progress = 0.0  # TestTrajectory._finish's defaults on a crash
            reached = 0
        else:
            hit = contact
            if hit:
                li[_MINOR] += 1
            if phase == 2:
                li[_OUTCOME] = 1 if li[_MINOR] else 0
        # ArmBoxEnv.step: the reward terms and their sums
        outcome = li[_OUTCOME]
        completed = outcome == 0 or outcome == 1
        pace = progress / ee_speed
        t[0] = weights[0] * _py_min(_py_max(pace, -1.0), 1.0)
        t[1] = weights[1] * float(reached)
        t[2] = weights[2] * (1.0 if completed else 0.0)
        t[3] = -weights[3] * depth
        t[4] = -weights[4] * (1.0 if hit else 0.0)
        lf[_GAIN] += _py_sum(t, 5, neumaier)
        t[5] = 0.0
        if crashed:
            t[5] = -weights[5] - _py_max(0.0, lf[_GAIN] - steps * lf[_STILL])
        for k in range(6):
            info_f[k, lane] = t[k]
        reward[lane] = _py_sum(t, 6, neumaier)
        terminated[lane] = outcome >= 0
        truncated[lane] = steps >= max_episode_steps
        ended[lane] = outcome >= 0 or steps >= max_episode_steps
        if ended[lane]:
            count += 1
        info_f[6, lane] = coar
        info_f[7, lane] = w
        info_f[8, lane] = depth
        info_i[0, lane] = li[_PHASE]
        info_i[1, lane] = li[_TIDX]
        info_b[0, lane] = outcome == 0
        info_b[1, lane] = completed
        _observe(
            n_slots, lv, n, ang, pts, targets, li[_TIDX], li[_PHASE], qd, qn, qw, thickness,
            lf[_INV], template[lane], obs[lane], clear[lane],
        )  # fmt: skip
    return count


@nb.njit(cache=True, fastmath=False)
def _first_nonfinite(run, action):  # pragma: no cover - compiled
    """The first lane to run whose action has a non-finite entry, or -1."""
    for lane in range(run.shape[0]):
        if run[lane]:
            for j in range(action.shape[1]):
                if not math.isfinite(action[lane, j]):
                    return lane
    return -1


@nb.njit(cache=True, fastmath=False)
def step_lanes(
    run, action, max_episode_steps, n_slots, wall_a, wall_b, wall_n, wall_t, boxes, fields, targets,
    first_subgoal, gate, base, params, max_speed, weights, neumaier, lengths, angles, points,
    live, template, ints, floats, angles_log, coar_log, w_log, obs, reward, terminated,
    truncated, ended, info_f, info_i, info_b, clear,
):  # fmt: skip  # pragma: no cover - compiled
    """One env step of every lane with ``run[i]``, in place (the others are left untouched).

    Args:
        run: (N,) bool, the lanes to step.
        action: (N, n_slots) float64 actions.
        max_episode_steps: the TimeLimit, steps.
        n_slots: link slots of the action and observation layout.
        wall_a: (W, 2) first ends of the walls, cm (``CompiledScene.wall_a``).
        wall_b: (W, 2) second ends, cm.
        wall_n: (W, 2) the walls' Chipmunk normals.
        wall_t: (W, 2) the walls' unit tangents.
        boxes: (W, 4) the walls' bounding boxes
            (:func:`~armbox_gym.core.wall_kernels.wall_boxes`), for the culled kernels.
        fields: (5, W+1) the field tables.
        targets: (T, 2) poles and subgoals, cm.
        first_subgoal: index of the first subgoal in ``targets``.
        gate: (5,) the gate flag and frame.
        base: (2,) the base, cm.
        params: (9,) the scene's scalars (:attr:`~armbox_gym.sim.compiled.CompiledScene.params`).
        max_speed: the env's ``max_joint_speed``, rad/step.
        weights: (6,) w_progress, w_subgoal, w_complete, w_depth, w_minor_hit, w_crash.
        neumaier: reproduce Python >= 3.12's compensated ``sum`` (:data:`NEUMAIER_SUM`).
        lengths: (N, m) :attr:`LaneState.lengths`.
        angles: (N, m) :attr:`LaneState.angles`, updated.
        points: (N, m+1, 2) :attr:`LaneState.points`, updated.
        live: (N, m) :attr:`LaneState.live`.
        template: (N, obs) :attr:`LaneState.template`.
        ints: (N, 10) :attr:`LaneState.ints`, updated.
        floats: (N, 4) :attr:`LaneState.floats`, updated.
        angles_log: (N, cap+1, m) written at the new step (cap >= ``max_episode_steps``).
        coar_log: (N, cap) written at the step.
        w_log: (N, cap) written at the step.
        obs: (N, obs) float32, written: the new observations.
        reward: (N,) float64, written.
        terminated: (N,) bool, written.
        truncated: (N,) bool, written: the TimeLimit's verdict.
        ended: (N,) bool, written: terminated or truncated (the lanes to reset next).
        info_f: (9, N) written: the reward terms (:data:`REWARD_TERMS`), then ``coar_step``,
            ``manipulability``, ``field_depth`` (the step's float ``info``, one row a key).
        info_i: (2, N) int64 written: ``info["phase"]``, ``info["target_index"]``.
        info_b: (2, N) bool written: ``info["is_success"]``, ``info["completed"]``.
        clear: (N, n_slots) written: ``info["clearances"]``, cm.

    Returns:
        How many lanes ended (terminated or truncated; ``ended`` written: which), or, when a
        lane to run has a non-finite action, ``-1 - lane`` for the first such lane, with
        nothing written (the env raises).
    """
    bad = _first_nonfinite(run, action)
    if bad >= 0:
        return -1 - bad
    return _step_chunk(
        0, run.shape[0], run, action, max_episode_steps, n_slots, wall_a, wall_b, wall_n,
        wall_t, boxes, fields, targets, first_subgoal, gate, base, params, max_speed, weights,
        neumaier, lengths, angles, points, live, template, ints, floats, angles_log, coar_log,
        w_log, obs, reward, terminated, truncated, ended, info_f, info_i, info_b, clear,
    )  # fmt: skip


@nb.njit(cache=True, fastmath=False, parallel=True)
def step_lanes_parallel(
    chunks, run, action, max_episode_steps, n_slots, wall_a, wall_b, wall_n, wall_t, boxes, fields,
    targets, first_subgoal, gate, base, params, max_speed, weights, neumaier, lengths, angles,
    points, live, template, ints, floats, angles_log, coar_log, w_log, obs, reward,
    terminated, truncated, ended, info_f, info_i, info_b, clear,
):  # fmt: skip  # pragma: no cover - compiled
    """:func:`step_lanes` in ``chunks`` contiguous blocks of lanes, one ``prange`` lane each.

    Lanes share nothing, so the results are those of :func:`step_lanes` whatever the number
    of threads.
    """
    bad = _first_nonfinite(run, action)
    if bad >= 0:
        return -1 - bad
    n = run.shape[0]
    count = 0
    for c in nb.prange(chunks):
        count += _step_chunk(
            c * n // chunks, (c + 1) * n // chunks, run, action, max_episode_steps, n_slots, wall_a,
            wall_b, wall_n, wall_t, boxes, fields, targets, first_subgoal, gate, base, params,
            max_speed, weights, neumaier, lengths, angles, points, live, template, ints, floats,
            angles_log, coar_log, w_log, obs, reward, terminated, truncated, ended, info_f, info_i,
            info_b, clear,
        )  # fmt: skip
    return count
