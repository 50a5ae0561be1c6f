"""The compiled evaluator: a whole test trajectory in one numba kernel, many designs at once.

:class:`~armbox_gym.sim.task.TestTrajectory` driven by its
:meth:`~armbox_gym.sim.task.TestTrajectory.baseline_velocity` (the paper's controller, eq. 20
with eqs. 23-24) is the reference semantics of a design evaluation; :func:`run_trajectories`
runs the same steps without Python or pymunk in the loop. It calls the kernels the task calls
(:func:`~armbox_gym.core.kernels.fk_kernel`, :func:`~armbox_gym.core.kernels.repel_kernel`) or
their allocation-free and culled twins, pinned to them bit for bit by the tests
(:func:`~armbox_gym.core.kernels.step_into_kernel` for ``step_kernel``,
:func:`~armbox_gym.core.kernels.coar_of_jacobian_kernel` for ``coar_kernel``,
:func:`~armbox_gym.core.sweep.step_contact_kernel` for ``step_sweep_kernel``: walls skipped by
their bounding boxes only where they provably cannot change an answer), and replaces pymunk's
nearest-wall query by its closed form (:func:`~armbox_gym.core.wall_kernels.nearest_wall_kernel`,
equal to the last bit; run as its culled twin
:func:`~armbox_gym.core.wall_kernels.nearest_wall_culled_kernel`) and Python's ``math.hypot``
by its transcription
(:func:`~armbox_gym.core.kernels.hypot_kernel`), so a trajectory is the reference's, step for
step and bit for bit. The one known difference: among walls at *exactly* equal distance from a
point (a corner two walls share) the closed form picks the lower index and Chipmunk its tree
order; the fields of the two walls may then differ.

A scene compiles once into flat arrays (:class:`CompiledScene`, cached per scene by
:func:`compile_scene`). The kernel writes, per design, integer results (:data:`INT_FIELDS`) and
float results (:data:`FLOAT_FIELDS`): the outcome, step counts, event times, contact counts, the
code from which :func:`evaluation_from_row` writes the reference's message, and the measures of
eqs. 26-30 accumulated in the loop by the formulas of
:func:`~armbox_gym.core.metrics.trajectory_measures` (S02 = t2 - t0; R02 the summed absolute
joint changes of steps t0..t2-1; mean COAR over those steps; mean w over steps t1..t2-1, or w
of step t1 - 1 when t2 = t1) over per-lane step logs, summed as NumPy sums
(:func:`~armbox_gym.core.kernels.pairwise_sum_kernel`), so the measures are the reference's
to the last bit.

Designs run one per lane of a ``numba.prange`` loop (:func:`run_trajectories`); a lane shares
nothing with another, so results do not depend on the thread count (nor on the order in which
lanes visit the designs: a coprime stride, so that each thread's block of lanes mixes designs
from all over the batch).

Units: cm, rad, control steps.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba as nb
import numpy as np

from armbox_gym.core.kernels import (
    coar_of_jacobian_kernel,
    fk_kernel,
    pairwise_sum_kernel,
    repel_kernel,
    step_into_kernel,
)
from armbox_gym.core.sweep import step_contact_kernel
from armbox_gym.core.types import FloatArray, Outcome
from armbox_gym.core.wall_kernels import (
    cull_slack,
    nearest_wall_culled_kernel,
    wall_boxes,
    wall_normals,
)
from armbox_gym.scene.model import Scene
from armbox_gym.sim.task_kernels import (
    beyond_gate,
    contact_penetration,
    skip_reached,
    target_distance,
)
from armbox_gym.sim.world import clearance_range, scene_field_tables, wall_ends

__all__ = [
    "FLOAT_FIELDS",
    "INT_FIELDS",
    "OUTCOME_CODES",
    "CompiledScene",
    "compile_scene",
    "format_message",
    "run_trajectories",
    "run_trajectories_serial",
]

STUCK_WINDOW = 40
"""As :data:`armbox_gym.sim.task.STUCK_WINDOW` (checked equal in the tests)."""
STUCK_PROGRESS = 1.0
"""As :data:`armbox_gym.sim.task.STUCK_PROGRESS`."""

OUTCOME_CODES = (Outcome.SUCCESS, Outcome.MINOR_HIT, Outcome.CRASH, Outcome.STUCK, Outcome.SINGULAR)
"""The kernel's outcome codes: index into this tuple."""

INT_FIELDS = (
    "outcome",
    "steps",
    "t0",
    "t1",
    "t2",
    "minor_hits",
    "contact_steps",
    "message",
    "message_a",
    "message_b",
    "targets_reached",
)
"""Columns of the kernel's integer output (event times -1 for None; message codes below;
``targets_reached`` the poles and subgoals reached, :attr:`Evaluation.targets_reached`)."""

FLOAT_FIELDS = (
    "max_penetration",
    "joint_displacement",
    "coar",
    "manipulability",
    "fastest",
    "target_distance",
)
"""Columns of the float output: cm, R02 in rad, mean COAR02, mean w12 in cm^2 (not normalised;
the three NaN unless completed), the fastest joint speed of a singular step, rad/step, and the
end effector's least distance to the target it was last heading for, cm
(:attr:`Evaluation.target_distance`).
Outcome -1 marks event times out of order (t0 <= t1 <= t2 fails), where the reference's
:func:`~armbox_gym.core.metrics.trajectory_measures` raises."""

# Message codes (column "message"); message_a and message_b are its integer arguments.
MSG_FAST, MSG_NONFINITE = 1, 2  # singular
MSG_JOINT, MSG_EE = 3, 4  # crash at the new pose (a: the joint's number)
MSG_THROUGH, MSG_WITHIN = 5, 6  # chord crash (a: the point, b: the wall)
MSG_CROSS = 7  # a link crosses a wall (a: link index, b: the wall)
MSG_COMPLETED = 8
MSG_LOCAL_MIN = 9  # a: the target index
MSG_STEP_LIMIT = 10


@dataclass(frozen=True, eq=False)
class CompiledScene:
    """A scene as the flat arrays and scalars the compiled evaluator reads.

    Attributes:
        scene: the scene compiled.
        wall_a: (W, 2) first ends of the walls, cm (``scene.walls`` order).
        wall_b: (W, 2) second ends, cm.
        wall_n: (W, 2) Chipmunk's segment normals
            (:func:`~armbox_gym.core.wall_kernels.wall_normals`).
        wall_t: (W, 2) unit tangents of the walls.
        fields: (5, W+1) the field tables (thickness, strength, exponent, w_tangent, w_normal)
            with the sentinel row, as :func:`~armbox_gym.core.controller.field_tables`.
        targets: (T, 2) the route's poles, then the target's subgoals, cm.
        first_subgoal: index of the first subgoal in ``targets``.
        gate: (5,) has-gate flag (1 or 0), then the gate frame ax, ay, nx, ny of
            :meth:`Scene.beyond_gate` (:attr:`Scene.gate_frame`).
        base: (2,) the arm's base, cm.
        params: (9,) d_abort, ee_speed, goal_radius, max_steps, link_radius, wall_radius,
            max_joint_speed, max_distance (the world's clearance range), crossing crashes (1/0).
        wall_names: how messages name each wall (as the task does).
    """

    scene: Scene
    wall_a: FloatArray
    wall_b: FloatArray
    wall_n: FloatArray
    wall_t: FloatArray
    fields: FloatArray
    targets: FloatArray
    first_subgoal: int
    gate: FloatArray
    base: FloatArray
    params: FloatArray
    wall_names: tuple[str, ...]


_COMPILED: dict[tuple[int, str], CompiledScene] = {}


def compile_scene(scene: Scene) -> CompiledScene:
    """The scene's :class:`CompiledScene`, built once per scene object (cached).

    The arrays are the ones the pymunk world and the task build: the world's clearance range
    (largest field thickness + d_abort + 1 cm, thin walls) and field tables, the task's targets.
    """
    key = (id(scene), scene.source_hash)
    hit = _COMPILED.get(key)
    if hit is not None and hit.scene is scene:
        return hit
    # The world's own arrays, built by the functions the world builds them with (no pymunk
    # space here: a throwaway space freed by the garbage collector during another space's
    # query aborts Chipmunk).
    walls = scene.walls
    wall_a, wall_b = wall_ends(scene)
    f = scene_field_tables(scene)
    fields = np.ascontiguousarray(
        np.vstack([f.thickness, f.strength, f.exponent, f.w_tangent, f.w_normal])
    )
    targets = np.ascontiguousarray(np.vstack([scene.route, scene.target.subgoals()]), float)
    gate = np.zeros(5)
    frame = scene.gate_frame
    if frame is not None:
        gate[0] = 1.0
        gate[1:] = frame
    params = np.array(
        [
            scene.d_abort,
            scene.ee_speed,
            scene.goal_radius,
            float(scene.max_steps),
            scene.link_radius,
            0.0,  # the world's default wall radius: thin walls
            scene.max_joint_speed,
            clearance_range(scene),
            1.0 if scene.link_crossing == "crash" else 0.0,
        ]
    )
    compiled = CompiledScene(
        scene=scene,
        wall_a=wall_a,
        wall_b=wall_b,
        wall_n=np.ascontiguousarray(wall_normals(wall_a, wall_b)),
        wall_t=np.ascontiguousarray(np.array([w.tangent for w in walls], float).reshape(-1, 2)),
        fields=fields,
        targets=targets,
        first_subgoal=len(scene.route),
        gate=gate,
        base=np.array(scene.base, dtype=np.float64).reshape(2),
        params=params,
        wall_names=tuple(
            f"wall {i} ({scene.primitives[w.primitive].name})" for i, w in enumerate(walls)
        ),
    )
    if len(_COMPILED) >= 64:
        _COMPILED.clear()
    _COMPILED[key] = compiled
    return compiled


def clear_compiled() -> None:
    """Forget the compiled scenes."""
    _COMPILED.clear()


# --------------------------------------------------------------------------- the kernel


@nb.njit(cache=True, fastmath=False)
def _update_pose(
    lengths, angles, base, pts, first, wall_a, wall_b, wall_n, wall_t, boxes, slack, fields,
    params, qd, qn, qt, qw, lam, active,
):  # fmt: skip  # pragma: no cover - compiled
    """Forward kinematics, clearances and eqs. (23)-(24) at the pose: the task's _update_pose."""
    fk_kernel(lengths, angles, base[0], base[1], pts)
    nearest_wall_culled_kernel(
        pts[first:], wall_a, wall_b, wall_n, wall_t, boxes, params[5], params[7], slack, qd, qn,
        qt, qw,
    )  # fmt: skip
    m = qd.shape[0] - 1
    return repel_kernel(
        qd[:m], qw[:m], fields[0], fields[1], fields[2], fields[3], fields[4], qn[:m], qt[:m],
        params[0], params[1], lam, active,
    )  # fmt: skip


@nb.njit(cache=True, fastmath=False)
def _trajectory(
    lengths, angles, wall_a, wall_b, wall_n, wall_t, boxes, fields, targets, first_subgoal, gate,
    base, params, out_i, out_f,
):  # fmt: skip  # pragma: no cover - compiled
    """One design's test trajectory, the semantics of TestTrajectory.step in a loop, in place.

    Args:
        lengths: (n,) link lengths of the reduced design, cm (no zeros).
        angles: (n,) its initial angles, rad (written: the final pose).
        wall_a: (W, 2) first ends of the walls, cm (:class:`CompiledScene`).
        wall_b: (W, 2) second ends, cm.
        wall_n: (W, 2) the walls' Chipmunk normals.
        wall_t: (W, 2) the walls' unit tangents.
        boxes: (W, 4) the walls' bounding boxes (:func:`wall_boxes`).
        fields: (5, W+1) the field tables.
        targets: (T, 2) poles and subgoals, cm.
        first_subgoal: index of the first subgoal in ``targets``.
        gate: (5,) the gate flag and frame.
        base: (2,) the base, cm.
        params: (9,) the scene's scalars (:attr:`CompiledScene.params`).
        out_i: (len(INT_FIELDS),) int64, written.
        out_f: (len(FLOAT_FIELDS),) float64, written.
    """
    n = lengths.shape[0]
    d_abort = params[0]
    goal_radius = params[2]
    max_steps = int(params[3])
    reach = params[4] + params[5]
    wall_radius = params[5]
    max_speed = params[6]
    crossing_crashes = params[8] > 0.0
    ee_speed = params[1]
    n_targets = targets.shape[0]
    first = min(2, n)
    k_q = n + 1 - first
    n_obs = k_q - 1
    pts = np.empty((n + 1, 2))
    old = np.empty((n + 1, 2))
    qd = np.empty(k_q)
    qn = np.empty((k_q, 2))
    qt = np.empty((k_q, 2))
    qw = np.empty(k_q, dtype=np.int64)
    lam = np.zeros((n_obs, 2))
    active = np.zeros(n_obs, dtype=np.bool_)
    spts = np.empty((n + 1, 2))
    jp = np.empty((2, n))
    jo = np.empty((2, n))
    jinv = np.empty((n, 2))
    g = np.empty((2, n))
    ginv = np.empty((n, 2))
    td = np.empty(n)
    null = np.empty(n)
    xd = np.empty(2)
    prev = np.empty(n)
    chord_d = np.empty(n + 1 - first)
    chord_w = np.empty(n + 1 - first, dtype=np.int64)
    dlog = np.empty(max(max_steps, 1) * n)
    coar_log = np.empty(max(max_steps, 1))
    w_log = np.empty(max(max_steps, 1))
    # the box culls' margin: every point stays within |base| + the arm's length of the origin
    scale = abs(base[0]) + abs(base[1])
    for i in range(n):
        scale += abs(lengths[i])
    for w in range(wall_a.shape[0]):
        for c in range(2):
            scale = max(scale, abs(wall_a[w, c]), abs(wall_b[w, c]))
    slack = cull_slack(2.0 * scale)

    _update_pose(
        lengths, angles, base, pts, first, wall_a, wall_b, wall_n, wall_t, boxes, slack, fields,
        params, qd, qn, qt, qw, lam, active,
    )  # fmt: skip
    steps = 0
    tidx = 0
    phase = 0  # APPROACH, WORKSPACE, DONE = 0, 1, 2
    t0 = -1
    t1 = -1
    t2 = -1
    minor = 0
    contact_steps = 0
    max_pen = 0.0
    fastest = 0.0
    outcome = -1
    msg = 0
    msg_a = 0
    msg_b = 0
    best_dist = target_distance(targets, tidx, pts[n, 0], pts[n, 1])
    best_step = 0
    if gate[0] == 0.0 or beyond_gate(gate, pts[n, 0], pts[n, 1]):
        t0 = 0
    # _skip_reached at the start pose
    tidx, phase, t1, t2, reached, dist = skip_reached(
        targets, tidx, phase, t1, t2, steps, first_subgoal, goal_radius, pts[n, 0], pts[n, 1],
        target_distance(targets, tidx, pts[n, 0], pts[n, 1]),
    )  # fmt: skip
    if reached:
        best_dist = dist
        best_step = steps
    closest = dist  # the least distance to the current target (the progress signal)

    while True:
        # baseline_velocity: end_effector_velocity toward the target, then eq. (20); ``dist``
        # is the target distance at this pose (hypot of the same differences, kept from the
        # previous step's stuck test)
        k = min(tidx, n_targets - 1)
        dx = targets[k, 0] - pts[n, 0]
        dy = targets[k, 1] - pts[n, 1]
        if dist <= goal_radius:
            xd[0] = 0.0
            xd[1] = 0.0
        else:
            f = min(ee_speed, dist) / dist
            xd[0] = dx * f
            xd[1] = dy * f
        step_into_kernel(
            lengths, angles, xd, lam, active, False, spts, jp, jinv, g, ginv, td, null, jo
        )
        # step(theta_dot): coar_kernel at these angles, from the J_e and J_e^# just computed
        coar, w, fast = coar_of_jacobian_kernel(td, jp, jinv)
        if not fast <= max_speed:
            outcome = 4
            fastest = fast
            msg = MSG_FAST if fast < math.inf else MSG_NONFINITE
            break
        for i in range(n + 1):
            old[i, 0] = pts[i, 0]
            old[i, 1] = pts[i, 1]
        for i in range(n):
            prev[i] = angles[i]
            angles[i] = angles[i] + td[i]
        _update_pose(
            lengths, angles, base, pts, first, wall_a, wall_b, wall_n, wall_t, boxes, slack,
            fields, params, qd, qn, qt, qw, lam, active,
        )  # fmt: skip
        # step_sweep_kernel's answers (least: the nearest link's distance where below reach)
        crashed_chord, crossing, cross_wall, sweeping, least = step_contact_kernel(
            old, pts, first, wall_a, wall_b, boxes, wall_radius, d_abort, reach, slack, chord_d,
            chord_w,
        )  # fmt: skip
        contact, pen = contact_penetration(least, reach, sweeping, crossing)
        if contact:
            contact_steps += 1
            if pen > max_pen:
                max_pen = pen
        # the logs of the measures (the task's _angles_log differences, _coar_log, _w_log)
        for i in range(n):
            dlog[steps * n + i] = abs(angles[i] - prev[i])
        coar_log[steps] = coar
        w_log[steps] = w
        steps += 1
        if t0 < 0 and gate[0] != 0.0 and beyond_gate(gate, pts[n, 0], pts[n, 1]):
            t0 = steps
        tidx, phase, t1, t2, reached, dist = skip_reached(
            targets, tidx, phase, t1, t2, steps, first_subgoal, goal_radius, pts[n, 0],
            pts[n, 1], target_distance(targets, tidx, pts[n, 0], pts[n, 1]),
        )  # fmt: skip
        if reached:
            best_dist = dist
            best_step = steps
            closest = dist
        elif dist < closest:
            closest = dist
        # crash tests: at the new pose, then along the chords, then a crossing link
        nearest = math.inf
        arg = -1
        for i in range(n_obs):
            if qd[i] < nearest:
                nearest = qd[i]
                arg = i
        if n_obs > 0 and arg < 0:
            arg = 0
        if nearest < d_abort or qd[k_q - 1] < d_abort:
            outcome = 2
            if nearest < d_abort:
                msg = MSG_JOINT
                msg_a = arg + 3
            else:
                msg = MSG_EE
            break
        if crashed_chord >= 0:
            outcome = 2
            msg = MSG_THROUGH if chord_d[crashed_chord] + wall_radius <= 0.0 else MSG_WITHIN
            msg_a = first + crashed_chord
            msg_b = chord_w[crashed_chord]
            break
        if crossing >= 0 and crossing_crashes:
            outcome = 2
            msg = MSG_CROSS
            msg_a = crossing
            msg_b = cross_wall
            break
        if contact:
            minor += 1
        if phase == 2:
            outcome = 1 if minor else 0
            msg = MSG_COMPLETED
            break
        if dist < best_dist - STUCK_PROGRESS:
            best_dist = dist
            best_step = steps
        elif steps - best_step >= STUCK_WINDOW:
            outcome = 3
            msg = MSG_LOCAL_MIN
            msg_a = tidx
            break
        if steps >= max_steps:
            outcome = 3
            msg = MSG_STEP_LIMIT
            break

    out_i[0] = outcome
    out_i[1] = steps
    out_i[2] = t0
    out_i[3] = t1
    out_i[4] = t2
    out_i[5] = minor
    out_i[6] = contact_steps
    out_i[7] = msg
    out_i[8] = msg_a
    out_i[9] = msg_b
    out_i[10] = tidx
    out_f[0] = max_pen
    # trajectory_measures (eqs. 26-30) over the logs, with NumPy's summation
    out_f[1] = math.nan
    out_f[2] = math.nan
    out_f[3] = math.nan
    if (outcome == 0 or outcome == 1) and t0 >= 0 and t1 >= 0 and t2 >= 0:
        if not (t0 <= t1 <= t2 <= steps):
            out_i[0] = -1  # the reference raises: trajectory_measures' ValueError
        span = t2 - t0
        out_f[1] = pairwise_sum_kernel(dlog, t0 * n, span * n)
        out_f[2] = pairwise_sum_kernel(coar_log, t0, span) / span if span else 0.0
        if t2 > t1:
            out_f[3] = pairwise_sum_kernel(w_log, t1, t2 - t1) / (t2 - t1)
        else:
            out_f[3] = w_log[max(t1 - 1, 0)] if steps else 0.0
    out_f[4] = fastest
    out_f[5] = closest


@nb.njit(cache=True, fastmath=False)
def _coprime_stride(count):  # pragma: no cover - compiled
    """The integer nearest ``count / 1.618...`` that is coprime with ``count`` (1 for count < 3).

    ``j -> (j * stride) % count`` is then a permutation of 0..count-1 that spreads neighbours.
    """
    if count < 3:
        return 1
    start = int(count / 1.618033988749895)
    for delta in range(count):
        for s in (start + delta, start - delta):
            if 1 <= s < count:
                a, b = s, count
                while b:
                    a, b = b, a % b
                if a == 1:
                    return s
    return 1


@nb.njit(cache=True, fastmath=False)
def _run_design(
    d, lengths, dof, angles, wall_a, wall_b, wall_n, wall_t, boxes, fields, targets,
    first_subgoal, gate, base, params, out_i, out_f,
):  # fmt: skip  # pragma: no cover - compiled
    """Design ``d`` of a batch: its reduced lengths and angles copied out, its row written."""
    n = dof[d]
    lens = np.empty(n)
    ang = np.empty(n)
    for i in range(n):
        lens[i] = lengths[d, i]
        ang[i] = angles[d, i]
    _trajectory(
        lens, ang, wall_a, wall_b, wall_n, wall_t, boxes, fields, targets, first_subgoal, gate,
        base, params, out_i[d], out_f[d],
    )  # fmt: skip


@nb.njit(cache=True, fastmath=False, parallel=True)
def run_trajectories(
    lengths, dof, angles, wall_a, wall_b, wall_n, wall_t, fields, targets, first_subgoal, gate,
    base, params, out_i, out_f,
):  # fmt: skip  # pragma: no cover - compiled
    """The test trajectories of D designs, one per ``prange`` lane, in place.

    Args:
        lengths: (D, m) reduced link lengths, cm, design d's first ``dof[d]`` entries used.
        dof: (D,) int64 number of (non-zero) links of each design.
        angles: (D, m) the reduced designs' initial angles, rad.
        wall_a: (W, 2) first ends of the walls, cm (:class:`CompiledScene`).
        wall_b: (W, 2) second ends, cm.
        wall_n: (W, 2) the walls' Chipmunk normals.
        wall_t: (W, 2) the walls' unit tangents.
        fields: (5, W+1) the field tables.
        targets: (T, 2) poles and subgoals, cm.
        first_subgoal: index of the first subgoal in ``targets``.
        gate: (5,) the gate flag and frame.
        base: (2,) the base, cm.
        params: (9,) the scene's scalars (:attr:`CompiledScene.params`).
        out_i: (D, len(INT_FIELDS)) int64, written.
        out_f: (D, len(FLOAT_FIELDS)) float64, written.
    """
    boxes = np.empty((wall_a.shape[0], 4))
    wall_boxes(wall_a, wall_b, boxes)
    # Designs differ in length by orders of magnitude (a singular step ends one at once) and a
    # batch is often ordered by kind (a search generation), while prange gives each thread one
    # fixed block of lanes: lane j runs design (j * stride) mod D, a stride coprime with D near
    # D / golden ratio, so every block holds designs from all over the batch.
    n_designs = lengths.shape[0]
    stride = _coprime_stride(n_designs)
    for j in nb.prange(n_designs):
        _run_design(
            (j * stride) % n_designs, lengths, dof, angles, wall_a, wall_b, wall_n, wall_t,
            boxes, fields, targets, first_subgoal, gate, base, params, out_i, out_f,
        )  # fmt: skip


@nb.njit(cache=True, fastmath=False)
def run_trajectories_serial(
    lengths, dof, angles, wall_a, wall_b, wall_n, wall_t, fields, targets, first_subgoal, gate,
    base, params, out_i, out_f,
):  # fmt: skip  # pragma: no cover - compiled
    """:func:`run_trajectories` in one thread (no thread pool: for one design, or workers)."""
    boxes = np.empty((wall_a.shape[0], 4))
    wall_boxes(wall_a, wall_b, boxes)
    for d in range(lengths.shape[0]):
        _run_design(
            d, lengths, dof, angles, wall_a, wall_b, wall_n, wall_t, boxes, fields, targets,
            first_subgoal, gate, base, params, out_i, out_f,
        )  # fmt: skip


def format_message(cs: CompiledScene, n: int, row_i: np.ndarray, fastest: float) -> str:
    """The reference's ``Evaluation.message`` from a kernel row (``n``: the reduced DOF)."""
    code, a, b = int(row_i[7]), int(row_i[8]), int(row_i[9])
    if code == MSG_FAST:
        return f"excessive joint velocity {fastest:.3f} rad/step"
    if code == MSG_NONFINITE:
        return "non-finite joint velocity"
    if code == MSG_JOINT:
        return f"joint {a} within d_ABORT"
    if code == MSG_EE:
        return "end effector within d_ABORT"
    if code in (MSG_THROUGH, MSG_WITHIN):
        which = "end effector" if a == n else f"joint {a + 1}"
        wall = cs.wall_names[b]
        if code == MSG_THROUGH:
            return f"{which} passed through {wall} during the step"
        return f"{which} passed within d_ABORT of {wall} during the step"
    if code == MSG_CROSS:
        return f"link {a + 1} crosses {cs.wall_names[b]}"
    if code == MSG_COMPLETED:
        hits = int(row_i[5])
        return "completed" + (f" with {hits} mid-link hits" if hits else "")
    if code == MSG_LOCAL_MIN:
        return f"local minimum: no progress toward target {a} in {STUCK_WINDOW} steps"
    if code == MSG_STEP_LIMIT:
        return f"step limit {cs.scene.max_steps}"
    return "not finished"
