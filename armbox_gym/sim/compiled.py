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

One step is :func:`armbox_gym.sim.step.advance`, the step the native vector env takes too;
:func:`_trajectory` is a loop of {the controller's velocity (eq. 20), ``advance``, the stuck
verdict, the measures' logs}. A scene compiles once into named arrays and scalars
(:class:`~armbox_gym.sim.scene_arrays.CompiledScene`, cached per scene by
:func:`~armbox_gym.sim.scene_arrays.compile_scene`). The kernel writes, per design, an
integer row (:data:`~armbox_gym.sim.codes.INT_FIELDS`: the arm's final state) and a float row
(:data:`~armbox_gym.sim.codes.FLOAT_FIELDS`): the outcome, step counts, event times, contact
counts, the code from which :func:`format_message` writes the reference's message, and the
measures of eqs. 26-30 accumulated in the loop by the formulas of
:func:`~armbox_gym.core.metrics.trajectory_measures` (S02 = t2 - t0; R02 the summed absolute
joint changes of steps t0..t2-1; mean COAR over those steps; mean w over steps t1..t2-1, or w
of step t1 - 1 when t2 = t1) over per-lane step logs, summed as NumPy sums
(:func:`~armbox_gym.core.kernels.pairwise_sum_kernel`), so the measures are the reference's
to the last bit.

What the pymunk reference checks independently, and what it shares: the task
(:class:`~armbox_gym.sim.task.TestTrajectory` on :class:`~armbox_gym.sim.world.World`) writes
the step's bookkeeping again in Python (targets reached, t0/t1/t2 and the phases, the contact
rule, the crash, minor-hit, completion and stuck verdicts, the messages), asks Chipmunk for
the nearest wall of every point (the compiled path: a closed form, culled by bounding boxes),
runs the unculled sweep (``step_sweep_kernel``), the controller's ``step_kernel`` and
``coar_kernel`` (the compiled path: their allocation-free twins) and the NumPy measures
(``trajectory_measures``); so a rule mistyped in
:func:`~armbox_gym.sim.step.advance`, a culling error or a wrong nearest wall shows as a
difference in ``python -m experiments.compare_backends`` and the bit-for-bit tests. Both paths
share the scene's arrays (:mod:`armbox_gym.sim.scene_arrays`: wall ends, field tables,
clearance range, targets), forward kinematics (``fk_kernel``), eqs. (23)-(24)
(``repel_kernel``) and the controller's pseudo-inverse, which ``tests/core/test_kernels.py``
checks against closed forms and NumPy instead.

Designs run one per lane of a ``numba.prange`` loop (:func:`run_trajectories`); a lane shares
nothing with another, so results do not depend on the thread count (nor on the order in which
lanes visit the designs: a coprime stride, so that each thread's block of lanes mixes designs
from all over the batch).

Units: cm, rad, control steps.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from armbox_gym.core.kernels import (
    coar_of_jacobian_kernel,
    pairwise_sum_kernel,
)
from armbox_gym.scene.hardware import limit_deg
from armbox_gym.sim.codes import (
    COAR02,
    DISTANCE,
    DOF,
    FLOAT_FIELDS,
    INT_FIELDS,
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
    MSG_NONFINITE,
    MSG_SELF,
    MSG_STEP_LIMIT,
    MSG_THROUGH,
    MSG_WITHIN,
    OUTCOME,
    OUTCOME_CODES,
    R02,
    SINGULAR,
    STEPS,
    STUCK_WINDOW,
    SUCCESS,
    T0,
    T1,
    T2,
    TARGET,
    W12,
)
from armbox_gym.sim.control import control_buffers, controller_velocity, self_field_of
from armbox_gym.sim.scene_arrays import (
    CompiledScene,
    SceneArrays,
    SceneParams,
    clear_compiled,
    compile_scene,
)
from armbox_gym.sim.step import ArmState, Scratch, _advance, begin, scratch_slack, stuck_verdict

__all__ = [
    "FLOAT_FIELDS",
    "INT_FIELDS",
    "OUTCOME_CODES",
    "CompiledScene",
    "clear_compiled",
    "compile_scene",
    "format_message",
    "run_trajectories",
    "run_trajectories_serial",
    "run_trajectories_variants",
    "run_trajectories_variants_serial",
]


# --------------------------------------------------------------------------- the kernel


@nb.njit(cache=True, fastmath=False)
def _trajectory(lengths, angles, scene, params, out_i, out_f):  # pragma: no cover - compiled
    """One design's test trajectory: {controller velocity, advance, stuck test, measures}.

    Args:
        lengths: (n,) link lengths of the reduced design, cm (no zeros).
        angles: (n,) its initial angles, rad (written: the final pose).
        scene: the scene's arrays (:class:`~armbox_gym.sim.scene_arrays.SceneArrays`).
        params: its scalars (:class:`~armbox_gym.sim.scene_arrays.SceneParams`).
        out_i: (len(INT_FIELDS),) int64, written: the arm's final state.
        out_f: (len(FLOAT_FIELDS),) float64, written: its floats, then the measures.
    """
    n = lengths.shape[0]
    max_steps = params.max_steps
    targets = scene.targets
    n_targets = targets.shape[0]
    first = min(2, n)
    k_q = n + 1 - first
    n_obs = k_q - 1
    pts = np.empty((n + 1, 2))
    # the arm's buffers, named for begin() and unpacked once for the loop (see _advance)
    slack = scratch_slack(lengths, scene, params)
    old = np.empty((n + 1, 2))
    qd = np.empty(k_q)
    qn = np.empty((k_q, 2))
    qt = np.empty((k_q, 2))
    qw = np.empty(k_q, dtype=np.int64)
    lam = np.zeros((n_obs, 2))
    active = np.zeros(n_obs, dtype=np.bool_)
    chord_d = np.empty(k_q)
    chord_w = np.empty(k_q, dtype=np.int64)
    scratch = Scratch(slack, old, qd, qn, qt, qw, lam, active, chord_d, chord_w, True)
    arm = ArmState(lengths, angles, pts, out_i, out_f)
    spts, jp, jinv, g, ginv, td, null, jo, xd = control_buffers(n)
    prev = np.empty(n)
    self_field = self_field_of(params)  # the controller's self-avoidance (strength 0: off)
    dlog = np.empty(max(max_steps, 1) * n)
    coar_log = np.empty(max(max_steps, 1))
    w_log = np.empty(max(max_steps, 1))

    begin(arm, scene, params, scratch)
    wall_a, wall_b, wall_n, wall_t, boxes, fields, targets, gate, base, joint_limits = scene
    while True:
        # baseline_velocity (sim/control.py); the target distance at this pose is the state's
        # (a hypot of the same differences)
        k = min(out_i[TARGET], n_targets - 1)
        controller_velocity(
            lengths, angles, targets[k, 0] - pts[n, 0], targets[k, 1] - pts[n, 1], out_f[DISTANCE],
            lam, active, wall_a, wall_b, wall_n, wall_t, fields, base, params, self_field, spts,
            jp, jinv, g, ginv, td, null, jo, xd,
        )  # fmt: skip
        # the step's measures at these angles, from the J_e and J_e^# just computed
        coar, w, _ = coar_of_jacobian_kernel(td, jp, jinv)
        for i in range(n):
            prev[i] = angles[i]
        steps = out_i[STEPS]
        _advance(
            lengths, angles, pts, out_i, out_f, td, wall_a, wall_b, wall_n, wall_t, boxes, fields,
            targets, gate, base, joint_limits, params, slack, old, qd, qn, qt, qw,
            lam, active, chord_d, chord_w, True,
        )  # fmt: skip  # advance(arm, td, scene, params, scratch), its tuples unpacked
        if out_i[OUTCOME] == SINGULAR:  # no move, nothing logged
            break
        # the logs of the measures (the task's _angles_log differences, _coar_log, _w_log)
        for i in range(n):
            dlog[steps * n + i] = abs(angles[i] - prev[i])
        coar_log[steps] = coar
        w_log[steps] = w
        if out_i[OUTCOME] >= 0 or stuck_verdict(arm, params):
            break

    # trajectory_measures (eqs. 26-30) over the logs, with NumPy's summation
    outcome = out_i[OUTCOME]
    steps = out_i[STEPS]
    t0 = out_i[T0]
    t1 = out_i[T1]
    t2 = out_i[T2]
    out_f[R02] = math.nan
    out_f[COAR02] = math.nan
    out_f[W12] = math.nan
    if (outcome == SUCCESS or outcome == MINOR_HIT) and t0 >= 0 and t1 >= 0 and t2 >= 0:
        if not (t0 <= t1 <= t2 <= steps):
            out_i[OUTCOME] = -1  # the reference raises: trajectory_measures' ValueError
        span = t2 - t0
        out_f[R02] = pairwise_sum_kernel(dlog, t0 * n, span * n)
        out_f[COAR02] = pairwise_sum_kernel(coar_log, t0, span) / span if span else 0.0
        if t2 > t1:
            out_f[W12] = pairwise_sum_kernel(w_log, t1, t2 - t1) / (t2 - t1)
        else:
            out_f[W12] = w_log[max(t1 - 1, 0)] if steps else 0.0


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
def _run_design(d, lengths, angles, scene, params, out_i, out_f):  # pragma: no cover - compiled
    """Design ``d`` of a batch: its reduced lengths and angles copied out, its row written."""
    n = out_i[d, DOF]
    lens = np.empty(n)
    ang = np.empty(n)
    for i in range(n):
        lens[i] = lengths[d, i]
        ang[i] = angles[d, i]
    _trajectory(lens, ang, scene, params, out_i[d], out_f[d])


@nb.njit(cache=True, fastmath=False, parallel=True)
def run_trajectories(lengths, angles, scene, params, out_i, out_f):  # pragma: no cover - compiled
    """The test trajectories of D designs, one per ``prange`` lane, in place.

    Args:
        lengths: (D, m) reduced link lengths, cm, design d's first ``out_i[d, DOF]`` used.
        angles: (D, m) the reduced designs' initial angles, rad.
        scene: the scene's arrays (:class:`~armbox_gym.sim.scene_arrays.SceneArrays`).
        params: its scalars (:class:`~armbox_gym.sim.scene_arrays.SceneParams`).
        out_i: (D, len(INT_FIELDS)) int64, column ``dof`` given (each design's number of
            non-zero links), the rest written.
        out_f: (D, len(FLOAT_FIELDS)) float64, written.
    """
    # Designs differ in length by orders of magnitude (a singular step ends one at once) and a
    # batch is often ordered by kind (a search generation), while prange gives each thread one
    # fixed block of lanes: lane j runs design (j * stride) mod D, a stride coprime with D near
    # D / golden ratio, so every block holds designs from all over the batch.
    n_designs = lengths.shape[0]
    stride = _coprime_stride(n_designs)
    for j in nb.prange(n_designs):
        _run_design((j * stride) % n_designs, lengths, angles, scene, params, out_i, out_f)


@nb.njit(cache=True, fastmath=False)
def run_trajectories_serial(
    lengths, angles, scene, params, out_i, out_f
):  # pragma: no cover - compiled
    """:func:`run_trajectories` in one thread (no thread pool: for one design, or workers)."""
    for d in range(lengths.shape[0]):
        _run_design(d, lengths, angles, scene, params, out_i, out_f)


@nb.njit(cache=True, fastmath=False)
def _variant(v, scene, params, variants):  # pragma: no cover - compiled
    """Variant ``v``'s arrays and scalars: the scene's, with the variant's own parts.

    Its fields, targets and controller switches (self-avoidance, extra avoidance points).

    Every other array is the scene's own (the same objects); the targets are copied out of the
    padded block (C-contiguous, as :func:`~armbox_gym.sim.scene_arrays.compile_scene` builds
    them), so :func:`_trajectory` reads exactly the compiled scene of the variant.
    """
    count = variants.n_targets[v]
    targets = variants.targets[v, :count].copy()
    arrays = SceneArrays(
        scene.wall_a, scene.wall_b, scene.wall_n, scene.wall_t, scene.boxes,
        variants.fields[v], targets, scene.gate, scene.base, scene.joint_limits,
    )  # fmt: skip
    scalars = SceneParams(
        params.d_abort, params.ee_speed, params.goal_radius, params.max_steps,
        params.link_radius, params.wall_radius, params.max_joint_speed,
        variants.max_distance[v], params.crossing_crashes, params.self_collision,
        params.joint_limits, variants.first_subgoal[v], params.wall_scale,
        variants.controller[v, 0], variants.controller[v, 1], variants.controller[v, 2],
        int(variants.controller[v, 3]),
    )  # fmt: skip
    return arrays, scalars


@nb.njit(cache=True, fastmath=False)
def _run_variant_design(
    d, lengths, angles, variant, scene, params, variants, out_i, out_f
):  # pragma: no cover - compiled
    """Design ``d`` of a batch in its variant of the scene (:func:`_run_design`)."""
    arrays, scalars = _variant(variant[d], scene, params, variants)
    _run_design(d, lengths, angles, arrays, scalars, out_i, out_f)


@nb.njit(cache=True, fastmath=False, parallel=True)
def run_trajectories_variants(
    lengths, angles, variant, scene, params, variants, out_i, out_f
):  # pragma: no cover - compiled
    """:func:`run_trajectories` with each design in its own variant of the scene.

    Args:
        lengths: (D, m) reduced link lengths, cm (as :func:`run_trajectories`).
        angles: (D, m) initial angles, rad.
        variant: (D,) int64, the variant of ``variants`` each design runs in.
        scene: the scene's arrays (the walls, gate and base every variant shares).
        params: its scalars.
        variants: the variants' fields and targets
            (:class:`~armbox_gym.sim.scene_arrays.SceneVariants`).
        out_i: (D, len(INT_FIELDS)) int64, column ``dof`` given, the rest written.
        out_f: (D, len(FLOAT_FIELDS)) float64, written.
    """
    n_designs = lengths.shape[0]
    stride = _coprime_stride(n_designs)
    for j in nb.prange(n_designs):
        _run_variant_design(
            (j * stride) % n_designs, lengths, angles, variant, scene, params, variants, out_i,
            out_f,
        )  # fmt: skip


@nb.njit(cache=True, fastmath=False)
def run_trajectories_variants_serial(
    lengths, angles, variant, scene, params, variants, out_i, out_f
):  # pragma: no cover - compiled
    """:func:`run_trajectories_variants` in one thread."""
    for d in range(lengths.shape[0]):
        _run_variant_design(d, lengths, angles, variant, scene, params, variants, out_i, out_f)


def format_message(cs: CompiledScene, n: int, row_i: np.ndarray, fastest: float) -> str:
    """The reference's ``Evaluation.message`` from a kernel row (``n``: the reduced DOF)."""
    code, a, b = int(row_i[MESSAGE]), int(row_i[MESSAGE_A]), int(row_i[MESSAGE_B])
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
    if code == MSG_SELF:
        return f"links {a + 1} and {b + 1} collide"
    if code == MSG_LIMIT:
        side = "upper" if b else "lower"
        return f"joint {a + 1} passed its {side} limit ({limit_deg(cs.scene.hardware, a, b):g} deg)"
    if code == MSG_COMPLETED:
        hits = int(row_i[MINOR])
        return "completed" + (f" with {hits} mid-link hits" if hits else "")
    if code == MSG_LOCAL_MIN:
        return f"local minimum: no progress toward target {a} in {STUCK_WINDOW} steps"
    if code == MSG_STEP_LIMIT:
        return f"step limit {cs.scene.max_steps}"
    return "not finished"
