"""One env step of ``ArmBox-v0`` arms in one numba call: the single and the native vector env's.

:func:`step_lanes` advances N *lanes*, one arm each, by one env step, a loop of {the action's
joint velocity (``clip(action, -1, 1) * max_joint_speed``), the step
(:func:`armbox_gym.sim.step.advance`, the one the compiled evaluator takes too; the task's
stuck verdicts off, the env's setting), the env's reward (:func:`reward_kernel`) and its
observation (:func:`observe_kernel`)}. ``ArmBox-v0`` steps one lane of it
(:class:`~armbox_gym.envs.arm_box.ArmBoxEnv`, ``engine="compiled"``, the default), its native
vector env N. The reward and the observation are written here once;
``ArmBoxEnv(engine="pymunk")``'s step (Python, on the pymunk task) is their oracle, and
``tests/envs/test_env_engines.py`` and ``test_env_native_vector.py`` pin the two equal, step
for step and bit for bit: sums of reward terms are formed in the order CPython's ``sum`` forms
them (Neumaier's compensated sum from Python 3.12), and the observation's offsets and clips
come from the env's one layout (:data:`~armbox_gym.envs.arm_box.OBSERVATION_LAYOUT`, handed in
as :class:`EnvParams`).

A lane's state lives in arrays owned by the caller (:class:`LaneState`): the Python side resets a
lane (through the single env's own reset, so starts and their random draws are the single
env's) and loads the task's state into the lane; the kernel only steps. All lanes share one
scene (:class:`~armbox_gym.sim.scene_arrays.CompiledScene`); lanes may run designs of different
degrees of freedom within the ``n_slots`` of the action layout.

Units: cm, rad, control steps.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba as nb
import numpy as np

from armbox_gym.core.kernels import coar_kernel, hypot_kernel
from armbox_gym.core.sweep import link_depth_kernel, self_collision_kernel
from armbox_gym.core.types import FloatArray
from armbox_gym.sim.codes import (
    ARM_FLOATS,
    ARM_INTS,
    DOF,
    DONE,
    GAIN,
    INFO_COAR_STEP,
    INFO_COMPLETED,
    INFO_FIELD_DEPTH,
    INFO_IS_SUCCESS,
    INFO_MANIPULABILITY,
    INFO_PHASE,
    INFO_TARGET_INDEX,
    INV_TOTAL,
    LANE_FLOATS,
    MINOR_HIT,
    OUTCOME,
    PAPER_REWARD,
    PHASE,
    POTENTIAL,
    REWARD_TERMS,
    SPARSE_REWARD,
    STEP_INFO_FLAGS,
    STEP_INFO_FLOATS,
    STEP_INFO_INTS,
    STEPS,
    STILL,
    SUCCESS,
    TARGET,
)
from armbox_gym.sim.step import ArmState, Scratch, _advance, begin, scratch_slack

__all__ = [
    "EnvParams",
    "LaneStart",
    "LaneState",
    "StepOutputs",
    "observe_kernel",
    "reward_kernel",
    "route_potential",
    "route_remaining",
    "start_lanes",
    "step_lanes",
    "step_lanes_chunk",
]


class EnvParams(NamedTuple):
    """The env's settings a lane step reads (the same for every lane).

    Attributes:
        max_episode_steps: the TimeLimit, steps.
        n_slots: link slots of the action and observation layout.
        max_speed: the env's ``max_joint_speed``, rad/step.
        weights: (6,) w_progress, w_subgoal, w_complete, w_depth, w_minor_hit, w_crash.
        reward_mode: the reward variant, an index into
            :data:`~armbox_gym.sim.codes.REWARD_MODES`.
        remaining: (T,) :func:`route_remaining` of the scene's targets, cm.
        potential_scale: ``w_progress / V_e``, the route potential's scale, 1/cm.
        neumaier: reproduce Python >= 3.12's compensated ``sum``
            (:data:`~armbox_gym.sim.codes.NEUMAIER_SUM`).
        sin: first index of the observation's ``sin`` block.
        cos: first index of its ``cos`` block.
        ee_offset: first index of its ``ee_offset`` block.
        clearance: first index of its ``clearance`` block.
        normal: first index of its ``normal`` block.
        phase: first index of its ``phase`` block.
        ee_clearance: first index of its ``ee_clearance`` block, -1 without it (the
            observation ``"v0"``).
        ee_normal: first index of its ``ee_normal`` block, -1 without it.
        ee_clip: the end-effector offset's clip (``EE_CLIP``), total lengths.
        clearance_clip: the normalised clearance's clip (``CLEARANCE_CLIP``).
        clearance_range: the cap of ``info["clearances"]``, cm: the world's query range
            (``World.max_distance``), which a point with no wall in range reads.
    """

    max_episode_steps: int
    n_slots: int
    max_speed: float
    weights: FloatArray
    reward_mode: int
    remaining: FloatArray
    potential_scale: float
    neumaier: bool
    sin: int
    cos: int
    ee_offset: int
    clearance: int
    normal: int
    phase: int
    ee_clearance: int
    ee_normal: int
    ee_clip: float
    clearance_clip: float
    clearance_range: float


class LaneState(NamedTuple):
    """The state of N lanes of ``m`` link slots, as arrays the kernel reads and writes.

    Attributes:
        lengths: (N, m) the reduced design of each lane, cm (first ``dof`` entries used).
        angles: (N, m) its relative joint angles, rad.
        points: (N, m+1, 2) base, joints and end effector, cm.
        live: (N, m) int64, the action / observation slot of each joint of the reduced arm.
        template: (N, obs) float32, the observation's constant part (fills, lengths, mask).
        ints: (N, len(ARM_INTS)) int64, each lane's arm state
            (:data:`~armbox_gym.sim.codes.ARM_INTS`).
        floats: (N, len(ARM_FLOATS)) float64 (:data:`~armbox_gym.sim.codes.ARM_FLOATS`).
        rewards: (N, len(LANE_FLOATS)) float64, the reward's bookkeeping
            (:data:`~armbox_gym.sim.codes.LANE_FLOATS`).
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
    rewards: FloatArray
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
            ints=np.zeros((n_lanes, len(ARM_INTS)), dtype=np.int64),
            floats=np.zeros((n_lanes, len(ARM_FLOATS))),
            rewards=np.zeros((n_lanes, len(LANE_FLOATS))),
            angles_log=np.zeros((n_lanes, capacity + 1, m)),
            coar_log=np.zeros((n_lanes, capacity)),
            w_log=np.zeros((n_lanes, capacity)),
        )

    @property
    def capacity(self) -> int:
        """Steps the logs hold."""
        return int(self.coar_log.shape[1])


class LaneStart(NamedTuple):
    """The design a lane starts an autoreset episode with (the env's default design).

    What :meth:`~armbox_gym.envs.arm_box.ArmBoxEnv.write_lane` writes of the design after a
    plain reset (no options): the same for every lane of a vector env.

    Attributes:
        lengths: (m,) the reduced design's link lengths, zero-padded, cm.
        live: (m,) int64, the action / observation slot of each of its joints, zero-padded.
        template: (obs,) float32, the observation's constant part.
        inv_total: 1 / the arm's total length, 1/cm (the env's ``_inv_total``).
        dof: the reduced design's degrees of freedom.
    """

    lengths: FloatArray
    live: np.ndarray
    template: np.ndarray
    inv_total: float
    dof: int


class StepOutputs(NamedTuple):
    """What a lane step writes for the caller (N lanes).

    Attributes:
        obs: (N, obs) float32, the new observations.
        reward: (N,) float64.
        terminated: (N,) bool.
        truncated: (N,) bool, the TimeLimit's verdict.
        ended: (N,) bool, terminated or truncated (the lanes to reset next).
        info_f: (len(STEP_INFO_FLOATS), N): the reward terms, then ``coar_step``,
            ``manipulability``, ``field_depth`` (one row an ``info`` key,
            :data:`~armbox_gym.sim.codes.STEP_INFO_FLOATS`).
        info_i: (len(STEP_INFO_INTS), N) int64: ``info["phase"]``, ``info["target_index"]``.
        info_b: (len(STEP_INFO_FLAGS), N) bool: ``info["is_success"]``, ``info["completed"]``.
        clear: (N, n_slots): ``info["clearances"]``, cm (each obstacle-avoidance point's
            clearance capped at :attr:`EnvParams.clearance_range`, 0 in the other slots).
    """

    obs: np.ndarray
    reward: FloatArray
    terminated: np.ndarray
    truncated: np.ndarray
    ended: np.ndarray
    info_f: FloatArray
    info_i: np.ndarray
    info_b: np.ndarray
    clear: FloatArray

    @classmethod
    def empty(cls, n_lanes: int, n_slots: int, obs_size: int) -> StepOutputs:
        """Zeroed outputs of ``n_lanes`` lanes."""
        return cls(
            obs=np.zeros((n_lanes, obs_size), dtype=np.float32),
            reward=np.zeros(n_lanes),
            terminated=np.zeros(n_lanes, dtype=np.bool_),
            truncated=np.zeros(n_lanes, dtype=np.bool_),
            ended=np.zeros(n_lanes, dtype=np.bool_),
            info_f=np.zeros((len(STEP_INFO_FLOATS), n_lanes)),
            info_i=np.zeros((len(STEP_INFO_INTS), n_lanes), dtype=np.int64),
            info_b=np.zeros((len(STEP_INFO_FLAGS), n_lanes), dtype=np.bool_),
            clear=np.zeros((n_lanes, n_slots)),
        )


# --------------------------------------------------------------------------- the kernels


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


def route_remaining(targets: FloatArray) -> FloatArray:
    """The route's length left after each target: ``rem[k] = sum_{j>=k} |t_{j+1} - t_j|``, cm.

    Args:
        targets: (T, 2) the task's targets in order (route poles, then subgoals), cm.

    Returns:
        (T,) float64; ``rem[T-1] = 0``. The one array both envs' route potential reads.
    """
    t = np.asarray(targets, dtype=np.float64)
    rem = np.zeros(t.shape[0])
    for k in range(t.shape[0] - 2, -1, -1):
        rem[k] = rem[k + 1] + hypot_kernel(t[k + 1, 0] - t[k, 0], t[k + 1, 1] - t[k, 1])
    return rem


@nb.njit(cache=True, fastmath=False)
def route_potential(targets, remaining, index, x, y, scale):  # pragma: no cover - compiled
    """Phi(s), the potential of the ``"progress"`` reward's shaping (Ng et al. 1999).

    ``Phi = -scale * (|ee - t_k| + rem[k])``: minus the route still to travel, the end
    effector's distance to its current target ``t_k`` plus the route beyond it (the phase is in
    ``k``: route poles, then the target workspace's subgoals), in units of ``1 / scale``; 0 once
    every target is reached (``k >= T``). Reaching ``t_k`` changes Phi by at most
    ``2 * goal_radius * scale`` (the triangle inequality), so Phi is continuous along a
    trajectory up to that. The single env calls this function too (one source).

    Args:
        targets: (T, 2) the targets, cm.
        remaining: (T,) :func:`route_remaining` of ``targets``, cm.
        index: the current target's index (``targets_reached``).
        x: the end effector's x, cm.
        y: its y, cm.
        scale: ``w_progress / V_e``, 1/cm.

    Returns:
        Phi, <= 0.
    """
    if index >= targets.shape[0]:
        return 0.0
    d = hypot_kernel(targets[index, 0] - x, targets[index, 1] - y)
    return -scale * (d + remaining[index])


@nb.njit(cache=True, fastmath=False, inline="always")
def reward_kernel(
    codes, outcome, steps, ee_speed, weights, neumaier, bookkeeping, terms, mode, potential
):  # pragma: no cover
    """``ArmBox-v0``'s reward of a step (the env docstring's Rewards), for every variant.

    The oracle is :meth:`~armbox_gym.envs.arm_box.ArmBoxEnv.step`.

    Args:
        codes: the step's :class:`~armbox_gym.sim.step.StepCodes`.
        outcome: the arm's outcome after the step (-1 running).
        steps: steps taken, the step included.
        ee_speed: the scene's end-effector speed, cm per step (the progress term's scale).
        weights: (6,) :attr:`EnvParams.weights`.
        neumaier: :attr:`EnvParams.neumaier`.
        bookkeeping: (len(LANE_FLOATS),) the lane's G, r_still and Phi (G and Phi updated).
        terms: (6,) written: the reward terms (:data:`~armbox_gym.sim.codes.REWARD_TERMS`).
        mode: the variant (:data:`~armbox_gym.sim.codes.REWARD_MODES`).
        potential: :func:`route_potential` of the state after the step (read unless "paper").

    Returns:
        The reward, the terms' sum.
    """
    completed = outcome == SUCCESS or outcome == MINOR_HIT
    if mode == PAPER_REWARD:
        pace = codes.progress / ee_speed
        terms[0] = weights[0] * _py_min(_py_max(pace, -1.0), 1.0)
        terms[1] = weights[1] * float(codes.targets_reached)
    else:
        # "progress": F = Phi(s') - Phi(s), potential-based (its sum telescopes); "sparse": none
        terms[0] = 0.0 if mode == SPARSE_REWARD else potential - bookkeeping[POTENTIAL]
        terms[1] = 0.0
        bookkeeping[POTENTIAL] = potential
    terms[2] = weights[2] * (1.0 if completed else 0.0)
    terms[3] = -weights[3] * codes.field_depth
    terms[4] = -weights[4] * (1.0 if codes.minor_hit else 0.0)
    bookkeeping[GAIN] += _py_sum(terms, 5, neumaier)
    terms[5] = 0.0
    if codes.crashed:
        if mode == PAPER_REWARD:  # take back all the episode gained over standing still
            terms[5] = -weights[5] - _py_max(0.0, bookkeeping[GAIN] - steps * bookkeeping[STILL])
        else:  # a constant: no hidden history
            terms[5] = -weights[5]
    return _py_sum(terms, 6, neumaier)


@nb.njit(cache=True, fastmath=False, inline="always")
def observe_kernel(
    arm, live, template, inv, targets, thickness, qd, qn, qw, env, obs, clear
):  # pragma: no cover - compiled
    """``ArmBox-v0``'s observation and ``info["clearances"]`` of one arm, in place.

    The oracle is :meth:`~armbox_gym.envs.arm_box.ArmBoxEnv._observation` (and
    ``_reset_info`` for the clearances) of ``engine="pymunk"``; the blocks' offsets
    and clips are the env's layout's (:class:`EnvParams`). The lane's arrays come unpacked
    (a loop over lanes reads its NamedTuples once, see :func:`armbox_gym.sim.step._advance`).

    Args:
        arm: the arm (:class:`~armbox_gym.sim.step.ArmState`).
        live: (n,) the observation slot of each joint of the reduced arm.
        template: (obs,) the observation's constant part.
        inv: 1 / the arm's total length, 1/cm.
        targets: (T, 2) poles and subgoals, cm.
        thickness: (W+1,) field thickness per wall with the sentinel, cm.
        qd: (k,) the clearances at the pose (:class:`~armbox_gym.sim.step.Scratch`), cm.
        qn: (k, 2) their walls' normals.
        qw: (k,) their walls.
        env: the :class:`EnvParams` (the layout).
        obs: (obs,) float32, written.
        clear: (n_slots,) written: ``info["clearances"]`` (:attr:`StepOutputs.clear`), cm.
    """
    ang = arm.angles
    pts = arm.points
    n = ang.shape[0]
    for j in range(obs.shape[0]):
        obs[j] = template[j]
    for j in range(clear.shape[0]):
        clear[j] = 0.0  # no obstacle-avoidance point in the slot
    for i in range(n):
        obs[env.sin + live[i]] = math.sin(ang[i])
        obs[env.cos + live[i]] = math.cos(ang[i])
    k = min(arm.ints[TARGET], targets.shape[0] - 1)
    ee = env.ee_offset
    clip = env.ee_clip
    obs[ee] = _py_min(_py_max((pts[n, 0] - targets[k, 0]) * inv, -clip), clip)
    obs[ee + 1] = _py_min(_py_max((pts[n, 1] - targets[k, 1]) * inv, -clip), clip)
    sentinel = thickness.shape[0] - 1
    for p in range(max(n - 2, 0)):
        slot = live[p + 2]
        w = qw[p]
        ratio = qd[p] / thickness[w if w >= 0 else sentinel]
        obs[env.clearance + slot] = min(max(ratio, 0.0), env.clearance_clip)
        obs[env.normal + 2 * slot] = qn[p, 0]
        obs[env.normal + 2 * slot + 1] = qn[p, 1]
        clear[slot] = _py_min(qd[p], env.clearance_range)  # inf (no wall in range): the range
    if env.ee_clearance >= 0:  # the end effector, the last query point, read the same way
        e = qd.shape[0] - 1
        w = qw[e]
        ratio = qd[e] / thickness[w if w >= 0 else sentinel]
        obs[env.ee_clearance] = min(max(ratio, 0.0), env.clearance_clip)
        obs[env.ee_normal] = qn[e, 0]
        obs[env.ee_normal + 1] = qn[e, 1]
    obs[env.phase + min(max(arm.ints[PHASE], 0), DONE)] = 1.0


@nb.njit(cache=True, fastmath=False)
def _full_scratch(m):  # pragma: no cover - compiled
    """The scratch of an ``m``-slot lane at its full size; :func:`_views` cuts it to a DOF."""
    return (
        np.empty((m + 1, 2)), np.empty(m + 1), np.empty((m + 1, 2)), np.empty((m + 1, 2)),
        np.empty(m + 1, dtype=np.int64), np.zeros((m + 1, 2)), np.zeros(m + 1, dtype=np.bool_),
        np.empty(m + 1), np.empty(m + 1, dtype=np.int64), np.empty((m + 1, 2)), np.empty(2 * m),
        np.empty((m, 2)), np.empty(m),
    )  # fmt: skip


@nb.njit(cache=True, fastmath=False, inline="always")
def _views(size, full):  # pragma: no cover - compiled
    """The :class:`~armbox_gym.sim.step.Scratch` buffers of a ``size``-link arm, in its order.

    Views of the largest arm's buffers ``full`` (no copies).
    """
    old, qd, qn, qt, qw, lam, active, chord_d, chord_w, spts, jp, jinv, td = full
    k_q = size + 1 - min(2, size)
    return (
        old[: size + 1], qd[:k_q], qn[:k_q], qt[:k_q], qw[:k_q], lam[: k_q - 1],
        active[: k_q - 1], chord_d[:k_q], chord_w[:k_q], spts[: size + 1],
        jp[: 2 * size].reshape((2, size)), jinv[:size], td[:size],
    )  # fmt: skip


@nb.njit(cache=True, fastmath=False)
def _step_chunk(lo, hi, run, action, scene, params, env, lanes, out):  # pragma: no cover
    """:func:`step_lanes` for lanes ``lo..hi-1``, with its own scratch; how many ended.

    Each lane: {clip the action, :func:`~armbox_gym.sim.step.advance`, the reward, observe}.
    """
    m = lanes.lengths.shape[1]
    full = _full_scratch(m)
    terms = np.empty(len(REWARD_TERMS))
    count = 0
    # the NamedTuples read once (see armbox_gym.sim.step._advance)
    lengths, angles, points, live, template, ints, floats, rewards, angles_log, coar_log, w_log = (
        lanes
    )
    obs, reward, terminated, truncated, ended, info_f, info_i, info_b, clear = out
    wall_a, wall_b, wall_n, wall_t, boxes, fields, targets, gate, base, joint_limits = scene
    thickness = fields[0]
    weights = env.weights
    max_episode_steps = env.max_episode_steps
    max_speed = env.max_speed
    # the views of the lane's arm size, rebuilt when a lane's DOF differs from the last one's
    size = m
    old, qd, qn, qt, qw, lam, active, chord_d, chord_w, spts, jp, jinv, theta_dot = _views(
        size, full
    )
    for lane in range(lo, hi):
        if not run[lane]:
            continue
        li = ints[lane]
        lf = floats[lane]
        n = li[DOF]
        if n != size:
            size = n
            old, qd, qn, qt, qw, lam, active, chord_d, chord_w, spts, jp, jinv, theta_dot = _views(
                size, full
            )
        lens = lengths[lane, :n]
        ang = angles[lane, :n]
        pts = points[lane, : n + 1]
        lv = live[lane]
        for i in range(n):  # ArmBoxEnv.joint_velocity
            theta_dot[i] = min(max(action[lane, lv[i]], -1.0), 1.0) * max_speed
        # The clip bounds every joint speed by max_speed, so advance's singular verdict never
        # fires here; the caller rejects non-finite actions, as the env does.
        coar, w, _ = coar_kernel(lens, ang, theta_dot, spts, jp, jinv)
        steps = li[STEPS]
        # advance(ArmState(lens, ang, pts, li, lf), theta_dot, scene, params, Scratch(...)),
        # its tuples unpacked (see _advance); eqs. (23)-(24) as the field depth alone
        codes = _advance(
            lens, ang, pts, li, lf, theta_dot, wall_a, wall_b, wall_n, wall_t, boxes, fields,
            targets, gate, base, joint_limits, params, scratch_slack(lens, scene, params),
            old, qd, qn, qt, qw, lam, active, chord_d, chord_w, False,
        )  # fmt: skip
        arm = ArmState(lens, ang, pts, li, lf)
        for i in range(n):
            angles_log[lane, steps + 1, i] = ang[i]
        coar_log[lane, steps] = coar
        w_log[lane, steps] = w
        steps += 1
        outcome = li[OUTCOME]
        bookkeeping = rewards[lane]
        potential = 0.0
        if env.reward_mode != PAPER_REWARD:
            potential = route_potential(
                targets, env.remaining, li[TARGET], pts[n, 0], pts[n, 1], env.potential_scale
            )
        reward[lane] = reward_kernel(
            codes, outcome, steps, params.ee_speed, weights, env.neumaier, bookkeeping, terms,
            env.reward_mode, potential,
        )  # fmt: skip
        terminated[lane] = outcome >= 0
        truncated[lane] = steps >= max_episode_steps
        ended[lane] = outcome >= 0 or steps >= max_episode_steps
        if ended[lane]:
            count += 1
        for k in range(len(REWARD_TERMS)):
            info_f[k, lane] = terms[k]
        info_f[INFO_COAR_STEP, lane] = coar
        info_f[INFO_MANIPULABILITY, lane] = w
        info_f[INFO_FIELD_DEPTH, lane] = codes.field_depth
        info_i[INFO_PHASE, lane] = li[PHASE]
        info_i[INFO_TARGET_INDEX, lane] = li[TARGET]
        info_b[INFO_IS_SUCCESS, lane] = outcome == SUCCESS
        info_b[INFO_COMPLETED, lane] = outcome == SUCCESS or outcome == MINOR_HIT
        observe_kernel(
            arm, lv, template[lane], bookkeeping[INV_TOTAL], targets, thickness, qd, qn, qw, env,
            obs[lane], clear[lane],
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
def step_lanes(run, action, scene, params, env, lanes, out):  # pragma: no cover - compiled
    """One env step of every lane with ``run[i]``, in place (the others are left untouched).

    Args:
        run: (N,) bool, the lanes to step.
        action: (N, n_slots) float64 actions.
        scene: the scene's arrays (:class:`~armbox_gym.sim.scene_arrays.SceneArrays`).
        params: its scalars (:class:`~armbox_gym.sim.scene_arrays.SceneParams`).
        env: the env's settings (:class:`EnvParams`).
        lanes: the lanes' state (:class:`LaneState`), updated (logs hold
            ``>= max_episode_steps`` steps).
        out: the outputs (:class:`StepOutputs`), written for the lanes stepped.

    Returns:
        How many lanes ended (terminated or truncated; ``out.ended`` written: which), or, when
        a lane to run has a non-finite action, ``-1 - lane`` for the first such lane, with
        nothing written (the env raises).
    """
    bad = _first_nonfinite(run, action)
    if bad >= 0:
        return -1 - bad
    return _step_chunk(0, run.shape[0], run, action, scene, params, env, lanes, out)


@nb.njit(cache=True, fastmath=False, nogil=True)
def step_lanes_chunk(lo, hi, run, action, scene, params, env, lanes, out):  # pragma: no cover
    """:func:`step_lanes` of lanes ``lo..hi-1``, without the GIL and without the action check.

    The block a thread of the native vector env's :class:`~armbox_gym.envs.lane.LanePool`
    steps; the caller has checked that the actions of the lanes to run are finite. Lanes share
    nothing, so the blocks' results are those of :func:`step_lanes` whatever the split.

    Returns:
        How many lanes of the block ended.
    """
    return _step_chunk(lo, hi, run, action, scene, params, env, lanes, out)


@nb.njit(cache=True, fastmath=False)
def start_lanes(todo, start, first, scene, params, env, lanes, out, accepted):  # pragma: no cover
    """Start an episode in every lane with ``todo[i]`` from the pose ``start[i]``, if it is clear.

    The compiled part of an autoreset, :meth:`~armbox_gym.envs.arm_box.ArmBoxEnv.reset` with
    no options and a noisy start (``angle_noise > 0``): the caller draws the candidate angles
    from the sub-env's own ``np_random`` (its ``_noisy_start``'s draw, default start plus
    noise); here the candidate is tested as ``_noisy_start`` tests it and, if clear, loaded
    as :meth:`~armbox_gym.envs.arm_box.ArmBoxEnv.write_lane` loads the reset episode, with
    the reset's observation and ``info`` written into ``out`` as :func:`step_lanes` writes a
    step's (reward 0, not ended).

    Clear: every obstacle-avoidance point and the end effector at least d_ABORT from the
    walls (the pose's clearances, :func:`~armbox_gym.sim.step.begin`), no link touching a wall
    (centre lines closer than ``link_radius + wall_radius``, as
    :meth:`~armbox_gym.sim.world.World.link_contacts`), no two non-neighbour links colliding
    when the scene says so, every joint within its limits when the scene has them.

    Args:
        todo: (N,) bool, the lanes to start.
        start: (N, m) the candidate relative angles (first ``first.dof`` used), rad.
        first: the design (:class:`LaneStart`).
        scene: the scene's arrays (:class:`~armbox_gym.sim.scene_arrays.SceneArrays`).
        params: its scalars (:class:`~armbox_gym.sim.scene_arrays.SceneParams`).
        env: the env's settings (:class:`EnvParams`).
        lanes: the lanes' state (:class:`LaneState`), written for the lanes started.
        out: the outputs (:class:`StepOutputs`), written for the lanes started.
        accepted: (N,) bool out: the lanes started (False for a candidate not clear, whose
            lane is left half-written: the caller draws again).

    Returns:
        How many lanes were started.
    """
    m = lanes.lengths.shape[1]
    n = first.dof
    full = _full_scratch(m)
    old, qd, qn, qt, qw, lam, active, chord_d, chord_w, _, _, _, _ = _views(n, full)
    link_d = np.empty(n)
    link_w = np.empty(n, dtype=np.int64)
    lens_row = first.lengths
    obs, reward, terminated, truncated, ended, info_f, info_i, info_b, clear = out
    thickness = scene.fields[0]
    targets = scene.targets
    weights = env.weights
    d_abort = params.d_abort
    reach = params.link_radius + params.wall_radius
    slack = scratch_slack(lens_row[:n], scene, params)
    count = 0
    for lane in range(todo.shape[0]):
        accepted[lane] = False
        if not todo[lane]:
            continue
        for j in range(m):
            lanes.lengths[lane, j] = lens_row[j]
            lanes.angles[lane, j] = start[lane, j] if j < n else 0.0
            lanes.live[lane, j] = first.live[j]
        for j in range(m + 1):
            lanes.points[lane, j, 0] = 0.0
            lanes.points[lane, j, 1] = 0.0
        lens = lanes.lengths[lane, :n]
        ang = lanes.angles[lane, :n]
        pts = lanes.points[lane, : n + 1]
        li = lanes.ints[lane]
        lf = lanes.floats[lane]
        arm = ArmState(lens, ang, pts, li, lf)
        scratch = Scratch(slack, old, qd, qn, qt, qw, lam, active, chord_d, chord_w, False)
        depth = begin(arm, scene, params, scratch)
        # _noisy_start's test of the pose
        k_q = qd.shape[0]
        ok = True
        for p in range(k_q - 1):
            if not qd[p] >= d_abort:
                ok = False
        if not qd[k_q - 1] >= d_abort:
            ok = False
        if ok:
            link_depth_kernel(pts, scene.wall_a, scene.wall_b, link_d, link_w)
            for i in range(n):
                if link_d[i] < reach:
                    ok = False
        if ok and params.self_collision:
            pair_a, _ = self_collision_kernel(pts, pts, params.link_radius)
            if pair_a >= 0:
                ok = False
        if ok and params.joint_limits:
            for i in range(n):
                if ang[i] < scene.joint_limits[i, 0] or ang[i] > scene.joint_limits[i, 1]:
                    ok = False
        if not ok:
            continue
        accepted[lane] = True
        count += 1
        for j in range(lanes.template.shape[1]):
            lanes.template[lane, j] = first.template[j]
        for i in range(n):
            lanes.angles_log[lane, 0, i] = ang[i]
        # the reward's bookkeeping (ArmBoxEnv._start_reward_bookkeeping, touching False)
        bookkeeping = lanes.rewards[lane]
        bookkeeping[GAIN] = 0.0
        bookkeeping[STILL] = -weights[3] * depth - weights[4] * 0.0
        bookkeeping[INV_TOTAL] = first.inv_total
        bookkeeping[POTENTIAL] = route_potential(
            targets, env.remaining, li[TARGET], pts[n, 0], pts[n, 1], env.potential_scale
        )
        reward[lane] = 0.0
        terminated[lane] = False
        truncated[lane] = False
        ended[lane] = False
        for k in range(info_f.shape[0]):
            info_f[k, lane] = 0.0
        info_i[INFO_PHASE, lane] = li[PHASE]
        info_i[INFO_TARGET_INDEX, lane] = li[TARGET]
        info_b[INFO_IS_SUCCESS, lane] = False
        info_b[INFO_COMPLETED, lane] = False
        observe_kernel(
            arm, lanes.live[lane], lanes.template[lane], first.inv_total, targets, thickness, qd,
            qn, qw, env, obs[lane], clear[lane],
        )  # fmt: skip
    return count
