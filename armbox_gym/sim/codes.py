"""Every constant of the compiled step, in one place: rules, codes and the columns of its rows.

The test trajectory's rules (:data:`STUCK_WINDOW`, :data:`STUCK_PROGRESS`), its phases and
outcome codes, the message codes from which the reference's messages are written, and the
named columns of every row the compiled kernels read and write: an arm's state
(:data:`ARM_INTS`, :data:`ARM_FLOATS`; one row per design of the evaluator, one per lane of the
native vector env), the evaluator's measures (:data:`MEASURES`) and the env's reward
bookkeeping (:data:`LANE_FLOATS`, :data:`REWARD_TERMS`). The kernels
(:mod:`armbox_gym.sim.step`, :mod:`armbox_gym.sim.compiled`,
:mod:`armbox_gym.sim.compiled_step`), the pymunk task (:mod:`armbox_gym.sim.task`) and the
vector env read them from here; nothing defines them twice. Units: cm, control steps.
"""

from __future__ import annotations

import sys

from armbox_gym.core.types import Outcome

__all__ = [
    "APPROACH",
    "ARM_FLOATS",
    "ARM_INTS",
    "DONE",
    "FLOAT_FIELDS",
    "INT_FIELDS",
    "LANE_FLOATS",
    "MEASURES",
    "NEUMAIER_SUM",
    "OUTCOME_CODES",
    "REWARD_MODES",
    "REWARD_TERMS",
    "STUCK_PROGRESS",
    "STUCK_WINDOW",
    "WORKSPACE",
]

STUCK_WINDOW = 40
"""Steps over which the end effector must get closer to its target (local-minimum test)."""

STUCK_PROGRESS = 1.0
"""Least approach to the target over :data:`STUCK_WINDOW` steps before "stuck", cm."""

APPROACH, WORKSPACE, DONE = 0, 1, 2
"""Phases of the test trajectory: before t1, between t1 and t2, after t2."""

OUTCOME_CODES = (
    Outcome.SUCCESS,
    Outcome.MINOR_HIT,
    Outcome.CRASH,
    Outcome.STUCK,
    Outcome.SINGULAR,
    Outcome.SELF_COLLISION,
    Outcome.JOINT_LIMIT,
)
"""The kernels' outcome codes: index into this tuple (-1: running)."""
RUNNING = -1
SUCCESS, MINOR_HIT, CRASH, STUCK, SINGULAR, SELF_COLLISION, JOINT_LIMIT = range(7)

# Message codes (column "message"); "message_a" and "message_b" are their integer arguments.
MSG_NONE = 0
MSG_FAST, MSG_NONFINITE = 1, 2  # singular
MSG_JOINT, MSG_EE = 3, 4  # crash at the new pose (a: the joint's number)
MSG_THROUGH, MSG_WITHIN = 5, 6  # chord crash (a: the point, b: the wall)
MSG_CROSS = 7  # a link crosses a wall (a: link index, b: the wall)
MSG_COMPLETED = 8
MSG_LOCAL_MIN = 9  # a: the target index
MSG_STEP_LIMIT = 10
MSG_SELF = 11  # self-collision (a, b: the two links' indices, a < b)
MSG_LIMIT = 12  # a joint passed its limit (a: the joint's index, b: 0 the lower, 1 the upper)

ARM_INTS = (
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
    "phase",
    "best_step",
    "dof",
)
"""Integer columns of an arm's state (:class:`armbox_gym.sim.step.ArmState`): the outcome
(an index into :data:`OUTCOME_CODES`, -1 while running; -1 also marks event times out of
order in a finished row, where the reference's
:func:`~armbox_gym.core.metrics.trajectory_measures` raises), steps so far, the event times
(-1 for None), the contact counters, the message code and its arguments,
``targets_reached`` (the current target's index: poles and subgoals reached), the phase, the
step of the stuck test's best distance and the arm's DOF."""
(
    OUTCOME,
    STEPS,
    T0,
    T1,
    T2,
    MINOR,
    CONTACT,
    MESSAGE,
    MESSAGE_A,
    MESSAGE_B,
    TARGET,
    PHASE,
    BEST_STEP,
    DOF,
) = range(len(ARM_INTS))

ARM_FLOATS = ("max_penetration", "fastest", "target_distance", "best_distance", "distance")
"""Float columns of an arm's state: the largest link penetration (cm), the fastest joint speed
of a singular step (rad/step, else 0), the least distance to the current target so far
(:attr:`~armbox_gym.core.types.Evaluation.target_distance`, cm), the stuck test's best distance
(cm) and the end effector's distance to its current target at this pose (cm)."""
MAX_PENETRATION, FASTEST, CLOSEST, BEST_DISTANCE, DISTANCE = range(len(ARM_FLOATS))

MEASURES = ("joint_displacement", "coar", "manipulability")
"""The evaluator's measures after the state's floats: R02 in rad, mean COAR02, mean w12 in
cm^2 (not normalised), each NaN unless completed."""
R02, COAR02, W12 = range(len(ARM_FLOATS), len(ARM_FLOATS) + len(MEASURES))

INT_FIELDS = ARM_INTS
"""Columns of the evaluator's integer rows: an arm's state at the end of its trajectory."""
FLOAT_FIELDS = ARM_FLOATS + MEASURES
"""Columns of the evaluator's float rows: the state's floats, then the measures."""

LANE_FLOATS = ("gain", "still_reward", "inv_total", "potential")
"""Columns of a vector-env lane's reward bookkeeping: G so far and r_still (the crash term of
``ArmBox-v0``'s ``"paper"`` reward), 1 / the arm's total length (1/cm) and the route potential
Phi of the lane's current state (the ``"progress"`` reward's shaping)."""
GAIN, STILL, INV_TOTAL, POTENTIAL = range(len(LANE_FLOATS))

REWARD_MODES = ("paper", "progress", "sparse")
"""``ArmBox-v0``'s reward variants (its ``reward`` argument), by code: index into this tuple.
``"progress"`` (the default) is ``"sparse"`` plus potential-based shaping on the route."""
PAPER_REWARD, PROGRESS_REWARD, SPARSE_REWARD = range(len(REWARD_MODES))

REWARD_TERMS = (
    "reward_progress",
    "reward_subgoal",
    "reward_complete",
    "reward_depth",
    "reward_minor_hit",
    "reward_crash",
)
"""The env's reward terms, in the order its ``info`` (and its sums) take them."""

STEP_INFO_FLOATS = (*REWARD_TERMS, "coar_step", "manipulability", "field_depth")
"""Rows of the vector env's float ``info`` block: the ``info`` keys of a step only."""
INFO_COAR_STEP, INFO_MANIPULABILITY, INFO_FIELD_DEPTH = range(len(REWARD_TERMS), 9)
STEP_INFO_INTS = ("phase", "target_index")
"""Rows of its integer ``info`` block."""
INFO_PHASE, INFO_TARGET_INDEX = range(2)
STEP_INFO_FLAGS = ("is_success", "completed")
"""Rows of its bool ``info`` block."""
INFO_IS_SUCCESS, INFO_COMPLETED = range(2)

NEUMAIER_SUM = sys.version_info >= (3, 12)
"""Whether CPython's ``sum`` of floats is Neumaier's compensated sum (from 3.12), which the
kernels then reproduce (on 3.10-3.11 it is a plain left-to-right sum)."""
