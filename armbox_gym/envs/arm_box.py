"""``ArmBox-v0``: control a redundant planar arm through an enclosure's opening to its task.

The env only adapts: it builds a world (:class:`armbox_gym.sim.world.World`) and hands it to
the task (:class:`armbox_gym.sim.task.TestTrajectory`), which owns the targets and the scoring;
the env maps actions to joint velocities, task state to observations and step reports to
rewards. A policy that commands the null-space controller's
velocity (:class:`armbox_gym.envs.policies.NullSpacePolicy`) therefore scores exactly as
:func:`armbox_gym.sim.evaluation.evaluate_design`.

How a step runs (:meth:`ArmBoxEnv.step`): with ``engine="compiled"`` (the default) one call of
:func:`armbox_gym.sim.compiled_step.step_lanes` on the env's own lane ({clip the action,
:func:`armbox_gym.sim.step.advance`, ``reward_kernel``, ``observe_kernel``}, the step of the
native vector env and of the evaluator), then the ``info`` dict from its output rows
(``_step_compiled``); the task and its world are brought in step with the lane when read
(:attr:`ArmBoxEnv.task`, :attr:`ArmBoxEnv.world`, ``render``). With ``engine="pymunk"`` the
task's own :meth:`~armbox_gym.sim.task.TestTrajectory.step` and the reward and observation
in Python (``_step_pymunk``): the reference. Resets run in Python for both, on the task, and
then load the lane (:meth:`ArmBoxEnv.write_lane`).

Units: cm, rad, control steps.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Literal, NamedTuple

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from armbox_gym.core.geometry import self_colliding_pair
from armbox_gym.core.kinematics import (
    MAX_LINKS,
    forward_kinematics,
    reduce_design,
    validate_lengths,
)
from armbox_gym.core.types import FloatArray, Outcome
from armbox_gym.envs.lane import (
    NEVER_TRUNCATE,
    call_compiled,
    lane_measures,
    sync_task,
    with_capacity,
)
from armbox_gym.envs.specs import JsonableSpec, load_env_scene
from armbox_gym.scene.hardware import first_past_limit, joint_limits_rad
from armbox_gym.scene.model import Scene
from armbox_gym.sim import codes as col
from armbox_gym.sim.codes import (
    NEUMAIER_SUM,
    OUTCOME_CODES,
    PAPER_REWARD,
    REWARD_MODES,
    SPARSE_REWARD,
    STEP_INFO_FLOATS,
)
from armbox_gym.sim.compiled_step import (
    EnvParams,
    LaneState,
    StepOutputs,
    route_potential,
    route_remaining,
    step_lanes,
)
from armbox_gym.sim.evaluation import design_max_manipulability
from armbox_gym.sim.scene_arrays import SceneParams, compile_scene
from armbox_gym.sim.task import APPROACH, DONE, TestTrajectory
from armbox_gym.sim.world import World

__all__ = [
    "CLEARANCE_CLIP",
    "EE_CLIP",
    "ENV_ENGINES",
    "OBSERVATION_LAYOUT",
    "OBSERVATION_MODES",
    "REWARD_WEIGHTS",
    "ArmBoxEnv",
    "ObservationSlot",
    "observation_slices",
    "observation_table",
]

CLEARANCE_CLIP = 2.0
"""Upper clip of the normalised clearance (distance / field thickness); also "no wall near"."""

EE_CLIP = 2.0
"""Clip of the end effector's offset to its target in total arm lengths (|offset| <= 2 L)."""

RESET_OPTIONS = frozenset({"lengths", "angles", "nominal"})
"""The keys ``reset(options=...)`` accepts."""

DEFAULT_ANGLE_NOISE = 0.05
"""Default std of the Gaussian noise on each live joint's initial angle, rad."""

START_TRIES = 100
"""Noisy starts drawn before :meth:`ArmBoxEnv.reset` gives up on finding a clear one."""

EnvEngine = Literal["compiled", "pymunk"]
"""How :meth:`ArmBoxEnv.step` advances the arm (see its ``engine`` argument)."""

ENV_ENGINES: tuple[str, ...] = ("compiled", "pymunk")
"""The names ``ArmBoxEnv(engine=...)`` accepts; the first is the default."""

OBSERVATION_MODES: tuple[str, ...] = ("v0", "ee_clearance")
"""The names ``ArmBoxEnv(observation=...)`` accepts; the first is the default. ``"v0"``: the
layout ``ArmBox-v0`` was published with; ``"ee_clearance"``: the same blocks plus the end
effector's clearance and its wall's normal (issue 26: every crash of PPO on ``example1`` is
the end effector hitting a wall, the one point the policy was not shown the walls of)."""


class ObservationSlot(NamedTuple):
    """One block of the ``ArmBox-v0`` observation vector (a row of :data:`OBSERVATION_LAYOUT`).

    The block has ``per_link * n + fixed`` entries for ``n`` link slots (the design's links, or
    ``pad_to``); a per-link block holds link i's entries at ``per_link * i ..``.

    Attributes:
        name: key of the block in :func:`observation_slices`.
        per_link: entries per link slot.
        fixed: entries independent of the number of links.
        low: lower bound of every entry (the Box's ``low``).
        high: upper bound of every entry (the Box's ``high``).
        unit: unit of the entries, as printed in the docstring's table.
        description: what an entry holds, as printed in the docstring's table.
        fill: value of the entries of removed links and of padding.
        padded_only: the block exists only with ``pad_to``.
        observation: the block exists only with this ``observation`` (one of
            :data:`OBSERVATION_MODES`; None: in every one).
    """

    name: str
    per_link: int
    fixed: int
    low: float
    high: float
    unit: str
    description: str
    fill: float = 0.0
    padded_only: bool = False
    observation: str | None = None


OBSERVATION_LAYOUT: tuple[ObservationSlot, ...] = (
    ObservationSlot("sin", 1, 0, -1.0, 1.0, "unitless", "sin of relative joint angle i"),
    ObservationSlot("cos", 1, 0, -1.0, 1.0, "unitless", "cos of relative joint angle i"),
    ObservationSlot(
        "ee_offset",
        0,
        2,
        -EE_CLIP,
        EE_CLIP,
        "cm / cm",
        "(end effector - current target) / total length, x, y",
    ),
    ObservationSlot(
        "clearance",
        1,
        0,
        0.0,
        CLEARANCE_CLIP,
        "cm / cm",
        "clearance of joint i to nearest wall / its field's t",
        fill=CLEARANCE_CLIP,
    ),
    ObservationSlot(
        "normal", 2, 0, -1.0, 1.0, "unitless", "that wall's unit normal into free space (x_i, y_i)"
    ),
    ObservationSlot(
        "phase", 0, 3, 0.0, 1.0, "unitless", "phase one-hot: approach, target workspace, done"
    ),
    ObservationSlot("lengths", 1, 0, 0.0, 1.0, "cm / cm", "link length i / total length"),
    ObservationSlot(
        "ee_clearance",
        0,
        1,
        0.0,
        CLEARANCE_CLIP,
        "cm / cm",
        "end effector's clearance / its wall's t (ee_clearance)",
        fill=CLEARANCE_CLIP,
        observation="ee_clearance",
    ),
    ObservationSlot(
        "ee_normal",
        0,
        2,
        -1.0,
        1.0,
        "unitless",
        "that wall's unit normal, x, y (ee_clearance)",
        observation="ee_clearance",
    ),
    ObservationSlot(
        "mask",
        1,
        0,
        0.0,
        1.0,
        "unitless",
        "joint mask, 1 for a live joint (``pad_to`` only)",
        padded_only=True,
    ),
)
"""The observation vector of ``ArmBox-v0``, block by block: the one source of the Box's bounds,
of the indices the env writes and of the table in :class:`ArmBoxEnv`'s docstring."""


def _layout(padded: bool, observation: str | None = "v0") -> tuple[ObservationSlot, ...]:
    """The layout's blocks with or without ``pad_to``, for one observation (None: all)."""
    return tuple(
        slot
        for slot in OBSERVATION_LAYOUT
        if (padded or not slot.padded_only)
        and (observation is None or slot.observation in (None, observation))
    )


def observation_slices(n_slots: int, padded: bool, observation: str = "v0") -> dict[str, slice]:
    """Where each block of :data:`OBSERVATION_LAYOUT` sits in an observation.

    Args:
        n_slots: link slots (the design's links, or ``pad_to``).
        padded: whether the env pads (``pad_to`` given), which adds the mask block.
        observation: the env's ``observation`` (:data:`OBSERVATION_MODES`), which may add
            blocks.

    Returns:
        Block name -> slice of the observation vector, in layout order; the last slice's stop
        is the observation's size.

    >>> observation_slices(5, False)["phase"]
    slice(27, 30, None)
    >>> observation_slices(5, False, "ee_clearance")["ee_normal"]
    slice(36, 38, None)
    """
    if observation not in OBSERVATION_MODES:
        raise ValueError(f"observation must be one of {OBSERVATION_MODES}, got {observation!r}")
    out: dict[str, slice] = {}
    start = 0
    for slot in _layout(padded, observation):
        stop = start + slot.per_link * n_slots + slot.fixed
        out[slot.name] = slice(start, stop)
        start = stop
    return out


def _linear(a: int, b: int) -> str:
    """``a n + b`` as written in the docstring's table: ``0``, ``n-1``, ``2n+2``."""
    if a == 0:
        return str(b)
    term = "n" if a == 1 else f"{a}n"
    return term if b == 0 else f"{term}{b:+d}"


def observation_table(padded: bool = True, observation: str | None = None) -> str:
    """The Markdown table of the observation layout, as in :class:`ArmBoxEnv`'s docstring.

    Args:
        padded: include the blocks that exist only with ``pad_to``.
        observation: the blocks of this ``observation`` only (None: every block, in order).

    Returns:
        The table, one line per block after the header and rule, without indentation.
    """
    rows = [("Index", "Observation", "Min", "Max", "Unit")]
    a = b = 0  # the block's first index, a n + b
    for slot in _layout(padded, observation):
        a_end, b_end = a + slot.per_link, b + slot.fixed - 1
        first, last = _linear(a, b), _linear(a_end, b_end)
        if (slot.per_link, slot.fixed) == (0, 1):
            index = first
        elif (slot.per_link, slot.fixed) == (0, 2):
            index = f"{first}, {last}"
        else:
            index = f"{first} .. {last}"
        rows.append((index, slot.description, f"{slot.low:g}", f"{slot.high:g}", slot.unit))
        a, b = a + slot.per_link, b + slot.fixed
    widths = [max(len(r[i]) for r in rows) for i in range(5)]
    lines = [
        "| " + " | ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)) + " |" for r in rows
    ]
    lines.insert(1, "|" + "|".join("-" * (w + 2) for w in widths) + "|")
    return "\n".join(lines)


REWARD_WEIGHTS: tuple[str, ...] = (
    "progress_weight",
    "subgoal_weight",
    "complete_weight",
    "depth_weight",
    "minor_hit_weight",
    "crash_weight",
)
"""The reward weights of :class:`ArmBoxEnv`, in the order of ``EnvParams.weights``."""


class _RewardWeight:
    """A reward weight of :class:`ArmBoxEnv`: a float attribute kept in the env's weight array.

    Reading gives ``env._weights[i]``; setting checks the value (finite; ``crash_weight`` >= 0)
    and writes it there, where the compiled step reads it, so it acts at the next step on
    either engine.
    """

    def __set_name__(self, owner: type, name: str) -> None:
        self.name = name
        self.index = REWARD_WEIGHTS.index(name)

    def __get__(self, env: Any, owner: type | None = None) -> float:
        return float(env._weights[self.index])

    def __set__(self, env: Any, value: float) -> None:
        value = float(value)
        if not math.isfinite(value):
            raise ValueError(f"{self.name} must be finite, got {value}")
        if self.name == "crash_weight" and value < 0:
            raise ValueError(f"crash_weight must be >= 0 (a crash is never paid), got {value}")
        env._weights[self.index] = value
        if self.name == "progress_weight":  # the "progress" reward's scale follows it
            env._rescale_potential()


class ArmBoxEnv(JsonableSpec, gym.Env[np.ndarray, np.ndarray]):
    """Drive a redundant planar arm into an enclosure and along its target workspace.

    ## Description
    A planar arm of ``n`` revolute joints stands outside an enclosure (paper: "Simulating a
    Robotic Arm in a Box", Figs. 9-12). Its end effector must enter through the opening, follow
    the scene's attractive poles to the target workspace and then trace the workspace's closely
    spaced subgoals, while the joints from the third on (the obstacle-avoidance points) keep out
    of the walls. A zero-length link removes a degree of freedom: the env runs the reduced arm.
    The null-space controller of the paper (eq. 20) is the baseline
    (:class:`armbox_gym.envs.policies.NullSpacePolicy`).

    ## Action Space
    ``Box(-1, 1, (n,), float32)``, one entry per link of the design (``n = len(lengths)``, or
    ``pad_to`` when padding). The joint velocity is ``clip(action, -1, 1) * max_joint_speed``
    rad per step, computed in float64 (a float64 action is used exactly): a unit action is the
    fastest joint step the controller may command (beyond it ``evaluate_design`` ends
    "singular"), so every action is a feasible step. Entries of zero-length
    (removed) links and of padding are ignored. Non-finite actions or a wrong shape raise
    ``ValueError``. Because of the clip a step is never "singular" here (unlike
    :func:`~armbox_gym.sim.evaluation.evaluate_design`, which ends on a velocity above the limit).

    ## Observation Space
    ``Box(float32)`` of size ``6n + 5`` (``7n + 5`` with ``pad_to``), with ``n`` slots per link
    as above, and 3 more with ``observation="ee_clearance"`` (``6n + 8``, ``7n + 8``); slots of
    removed links and of padding hold 0 (clearance: ``2`` and normal 0). The table is
    :func:`observation_table` of :data:`OBSERVATION_LAYOUT`, from which the bounds and the
    indices also come (:func:`observation_slices`); the rows marked ``ee_clearance`` exist only
    with ``observation="ee_clearance"``, and without them the mask starts at ``6n+5``:

    | Index        | Observation                                            | Min | Max | Unit     |
    |--------------|--------------------------------------------------------|-----|-----|----------|
    | 0 .. n-1     | sin of relative joint angle i                          | -1  | 1   | unitless |
    | n .. 2n-1    | cos of relative joint angle i                          | -1  | 1   | unitless |
    | 2n, 2n+1     | (end effector - current target) / total length, x, y   | -2  | 2   | cm / cm  |
    | 2n+2 .. 3n+1 | clearance of joint i to nearest wall / its field's t   | 0   | 2   | cm / cm  |
    | 3n+2 .. 5n+1 | that wall's unit normal into free space (x_i, y_i)     | -1  | 1   | unitless |
    | 5n+2 .. 5n+4 | phase one-hot: approach, target workspace, done        | 0   | 1   | unitless |
    | 5n+5 .. 6n+4 | link length i / total length                           | 0   | 1   | cm / cm  |
    | 6n+5         | end effector's clearance / its wall's t (ee_clearance) | 0   | 2   | cm / cm  |
    | 6n+6, 6n+7   | that wall's unit normal, x, y (ee_clearance)           | -1  | 1   | unitless |
    | 6n+8 .. 7n+7 | joint mask, 1 for a live joint (``pad_to`` only)       | 0   | 1   | unitless |

    Joint i is the start of link i. Only obstacle-avoidance points (joints from the third on,
    counted on the reduced arm) have a clearance; other slots, and points farther than the
    world's query range, read ``2`` with normal ``(0, 0)``. The end effector's clearance
    (``observation="ee_clearance"``) is the one the crash test reads (within d_ABORT of a wall
    is a crash), normalised and clipped as the joints' (by the field thickness of its nearest
    wall, at ``2``), with that wall's normal; ``2`` and ``(0, 0)`` beyond the query range.

    ## Rewards
    Per step ``r = reward_progress + reward_subgoal + reward_complete + reward_depth
    + reward_minor_hit + reward_crash`` (the six ``info`` keys). Three variants, by the
    ``reward`` argument (:data:`~armbox_gym.sim.codes.REWARD_MODES`), all written once in
    :func:`~armbox_gym.sim.compiled_step.reward_kernel`:

    ``reward="progress"`` (the default): the sparse reward plus potential-based shaping on the
    test trajectory's progress (Ng, Harada & Russell 1999),

    * ``reward_progress`` = ``Phi(s') - Phi(s)``, with ``Phi(s) = -w_progress * (|ee - t_k| +
      rem_k) / V_e`` (:func:`~armbox_gym.sim.compiled_step.route_potential`): minus the route
      still to travel, the end effector's distance to its current target ``t_k`` plus the
      length of the route of poles and subgoals beyond it, in steps at the baseline's speed
      V_e (the scene's ``ee_speed``); 0 once every target is reached. Over an episode the terms
      sum to ``Phi(s_T) - Phi(s_0)``: the return is the sparse reward's plus that, so the
      shaping pays progress but cannot be farmed (moving back and forth earns nothing), and a
      completed episode (``Phi(s_T) = 0``) gains the same ``-Phi(s_0)`` whatever its path;
      the potential is kept on the last state (not zeroed, as Ng et al.'s exact invariance
      would need), so a crash or a time-out keeps the progress made rather than losing it;
    * ``reward_subgoal`` = 0;
    * ``reward_complete``, ``reward_depth``, ``reward_minor_hit`` as below;
    * ``reward_crash`` = ``-w_crash`` on the crash step, else 0: a constant, independent of
      anything before it.

    ``reward="sparse"``: the same without the shaping (``reward_progress`` = 0).

    ``reward="paper"`` (before issue 26 the only one): a crash takes back everything the
    episode gained, which PPO learns to avoid by standing still,

    * ``reward_progress`` = ``w_progress * clip(progress / V_e, -1, 1)``: progress (cm) is the
      end effector's approach to its current target this step and V_e the scene's ``ee_speed``,
      the speed the baseline commands, so the baseline earns about ``w_progress`` per step and
      no action earns more by moving faster (a random action on figure7 moves the end
      effector up to ~50 V_e);
    * ``reward_subgoal`` = ``w_subgoal * reached`` (poles and subgoals reached this step);
    * ``reward_complete`` = ``w_complete * [completed]``, once;
    * ``reward_depth`` = ``-w_depth * field_depth``, the sum over obstacle-avoidance points of
      their depth into repelling fields (0 to 1 each);
    * ``reward_minor_hit`` = ``-w_minor_hit * [a link touches a wall]``;
    * ``reward_crash`` = ``-(w_crash + max(0, G_T - T r_still))`` on the crash step, else 0,
      where ``G_T`` is the sum of the other five terms over the episode's ``T`` steps (the crash
      step included) and ``r_still = -w_depth * field_depth(s_0) - w_minor_hit * [contact at
      s_0]`` the reward of a zero action at the start ``s_0``.

    With ``"paper"`` a crash never pays more than standing still. Zero actions keep the pose,
    so every step of theirs earns exactly ``r_still`` (no progress, no target, the same depth
    and contacts; no crash from a clear start, no completion, and the env has no stuck
    verdict), and ``T`` of them return ``T r_still``. A crashed episode returns
    ``G_T + reward_crash <= G_T - w_crash - (G_T - T r_still) = T r_still - w_crash``, which
    is at most ``T r_still`` for ``w_crash >= 0``. Per-step rewards other than the crash lie in
    ``[-w_progress - w_depth N - w_minor_hit, w_progress + w_subgoal k + w_complete]`` for N
    obstacle-avoidance points and k targets reached in one step (usually 0 or 1).
    The reward is the sum of the ``reward_*`` terms in ``info``, which also has ``coar_step``
    (the COAR of this step's joint velocity,
    eq. 22), ``manipulability`` (w at the pose the step started from, cm^2), ``field_depth``,
    ``clearances`` ((n,) cm, one per joint slot as in the observation: the clearance of
    the obstacle-avoidance point at joint i, capped at the world's query range ``max_distance``
    (a point with no wall in range reads it), 0 in slots without one, the same shape for every
    design so vector envs stack it), ``clearance_mask`` ((n,) bool, True where a slot holds an
    obstacle-avoidance point), ``phase``, ``outcome`` (the outcome's string when the task ended,
    else None), ``target_index``, ``is_success`` (True only for a clean success, outcome
    ``"success"``) and ``completed`` (the target workspace was completed: ``"success"`` or
    ``"minor_hit"``). On the step that ends the task (``terminated``), ``info`` also carries
    the trajectory's measures, the numbers
    :func:`~armbox_gym.sim.evaluation.evaluate_design` reports (:meth:`episode_measures`):
    ``s02`` (S02, control steps from t0 to t2), ``r02`` (R02, eq. 27, rad), ``coar02``
    (COAR02, eq. 26), ``w12`` (normalised mean manipulability from t1 to t2, eqs. 29-30), and
    ``dof``; a measure that does not exist (any of the four unless completed) is absent, as is
    ``coar_step`` on a step whose COAR is not finite, so ``info`` holds no NaN or inf (a vector
    env masks such an entry with ``_key`` False and a placeholder 0).

    ## Starting State
    The scene's initial pose (``initial_angles``), or ``options["angles"]``, plus Gaussian noise
    of std ``angle_noise`` rad (default 0.05) on each live joint, from ``self.np_random``, so
    no two seeds start alike and an open-loop action sequence cannot be memorised (as
    Reacher-v5 randomises its goal). A noisy start is redrawn while an obstacle-avoidance point
    or the end effector is within d_ABORT of a wall or a link touches or crosses one (at most
    100 draws, then ``ValueError``). The nominal start is one option away: ``angle_noise=0.0``,
    or ``reset(options={"nominal": True})`` for one episode (no noise, no redraw).
    ``options["lengths"]`` runs another design for that episode (the same number of links, or at
    most ``pad_to``); a reset without it goes back to the constructor's ``lengths``.

    ## Episode End
    Terminated when an obstacle-avoidance point or the end effector comes within d_ABORT of a
    wall (a crash), when two non-neighbour links touch (``self_collision``, unless the scene
    ignores it), when a joint passes the scene's ``joint_limits_deg`` (``joint_limit``; both
    crashes, with the crash reward) or when the last subgoal is reached (completed). Joint limits
    do not change the spaces: the action is clipped to ``max_joint_speed`` only (a step that
    would pass a limit ends the episode, as in ``evaluate_design``), and the observation holds
    the sines and cosines of the relative angles, in [-1, 1] whatever the limits (the limits
    are at most ±360 deg, so with a range wider than 360 deg two angles may look alike). The
    start (``initial_angles``, ``options["angles"]``, a noisy draw) is within the limits: an
    ``options["angles"]`` outside them is a ``ValueError``. The task's own "stuck" verdicts
    are off. Truncated by the env itself after ``max_steps`` steps (default: the scene's
    ``max_steps``), as MiniGrid's envs truncate at their ``max_steps``: the limit depends on
    the scene, a keyword argument, so the registration cannot carry it, and the spec needs no
    additional wrapper (``gymnasium.make_vec(..., "vector_entry_point")`` accepts it).
    ``gymnasium.make("ArmBox-v0", max_episode_steps=k)`` still adds Gymnasium's
    ``TimeLimit(k)``, which can only shorten an episode: for a longer one pass
    ``max_steps=k``. ``env.spec.max_episode_steps`` is None unless ``max_episode_steps`` was
    given; the env's own limit is ``env.unwrapped.max_steps``.

    ## Arguments
    ```python
    import gymnasium as gym
    import armbox_gym
    env = gym.make("ArmBox-v0", scene="figure7", pad_to=10)
    ```

    | Parameter          | Type            | Default      | Description                            |
    |--------------------|-----------------|--------------|----------------------------------------|
    | `scene`            | **str or Scene**| `'example1'` | Shipped scene name, file path or Scene |
    | `lengths`          | **list[float]** | `None`       | Link lengths, cm (None: the scene's)   |
    | `render_mode`      | **str or None** | `None`       | `"human"` or `"rgb_array"`             |
    | `pad_to`           | **int or None** | `None`       | Pad to this many links (e.g. 10), mask |
    | `max_joint_speed`  | **float**       | `None`       | Action 1 in rad/step (None: scene)   |
    | `progress_weight`  | **float**       | `1.0`        | w_progress, per V_e of approach        |
    | `subgoal_weight`   | **float**       | `1.0`        | w_subgoal, per pole or subgoal reached |
    | `complete_weight`  | **float**       | `10.0`       | w_complete, once on completion         |
    | `depth_weight`     | **float**       | `0.1`        | w_depth, per unit of field depth       |
    | `minor_hit_weight` | **float**       | `1.0`        | w_minor_hit, per step a link touches   |
    | `crash_weight`     | **float**       | `10.0`       | w_crash, once on a crash               |
    | `angle_noise`      | **float**       | `0.05`       | Std of noise on initial angles, rad    |
    | `engine`           | **str**         | `'compiled'` | Step by `"compiled"` or `"pymunk"`     |
    | `max_steps`        | **int or None** | `None`       | Steps, then truncated (None: scene's)  |
    | `reward`           | **str**         | `'progress'` | `"progress"`, `"sparse"` or `"paper"`  |
    | `observation`      | **str**         | `'v0'`       | `"v0"` or `"ee_clearance"` (+3 entries)|

    ``scene`` may also be a ``pathlib.Path`` or a scene's TOML text (a string with a line
    break, the form ``env.spec`` stores a ``Scene`` in). ``lengths`` has the scene's number of
    links (zeros remove a DOF); other sizes go through ``pad_to`` and ``reset(options=...)``.

    ``engine="compiled"`` (the default) steps through the compiled step, the one the native
    vector env and the evaluator take (one lane of
    :func:`~armbox_gym.sim.compiled_step.step_lanes`: the clipped action,
    :func:`~armbox_gym.sim.step.advance`, :func:`~armbox_gym.sim.compiled_step.reward_kernel`,
    :func:`~armbox_gym.sim.compiled_step.observe_kernel`); the env's :attr:`task` and its
    pymunk :attr:`world` are brought in step with the arm when read (the pose, the world's
    clearances, the counters, the outcome and the measures' logs; not ``task.events``).
    ``engine="pymunk"`` advances the task itself (:meth:`~armbox_gym.sim.task.TestTrajectory.step`
    on the pymunk world, the reward and observation written in Python): the reference the
    compiled step is tested against, value for value. Resets run in Python either way.

    ## Version History
    * v0: Initial version; issue 26 added ``reward`` (default ``"progress"``; ``"paper"`` is
      the reward before it) and ``observation`` (default ``"v0"``, the layout as first
      published; ``"ee_clearance"`` adds the end effector's clearance and wall normal). A
      keyword with the old default rather than ``ArmBox-v1``: every published id keeps its
      observation, and a benchmark task asks for the new one by name.
    """

    metadata: dict[str, Any] = {"render_modes": ["human", "rgb_array"], "render_fps": 30}

    progress_weight = _RewardWeight()
    subgoal_weight = _RewardWeight()
    complete_weight = _RewardWeight()
    depth_weight = _RewardWeight()
    minor_hit_weight = _RewardWeight()
    crash_weight = _RewardWeight()

    # the compiled lane (engine="compiled"; _init_lane)
    _entry: Any
    """:func:`step_lanes`'s compiled entry point for the lane's arguments (see call_compiled)."""
    _lane_steps: int
    """Steps the lane has taken this episode."""
    _lane_ended: bool
    """The lane's episode has ended (terminated)."""

    def __init__(
        self,
        scene: str | Path | Scene = "example1",
        lengths: Sequence[float] | FloatArray | None = None,
        render_mode: str | None = None,
        pad_to: int | None = None,
        max_joint_speed: float | None = None,
        progress_weight: float = 1.0,
        subgoal_weight: float = 1.0,
        complete_weight: float = 10.0,
        depth_weight: float = 0.1,
        minor_hit_weight: float = 1.0,
        crash_weight: float = 10.0,
        angle_noise: float = DEFAULT_ANGLE_NOISE,
        engine: EnvEngine = "compiled",
        max_steps: int | None = None,
        reward: str = "progress",
        observation: str = "v0",
    ) -> None:
        if engine not in ENV_ENGINES:
            raise ValueError(f"unknown engine {engine!r}; choose one of {ENV_ENGINES}")
        self.engine = engine
        self.scene = load_env_scene(scene)
        self.max_steps = _step_limit(max_steps, self.scene.max_steps)
        """The env's own step limit: ``step`` truncates after this many steps of an episode."""
        self._elapsed = 0
        """Steps taken in this episode (the truncation counter)."""
        if reward not in REWARD_MODES:
            raise ValueError(f"reward must be one of {REWARD_MODES}, got {reward!r}")
        if observation not in OBSERVATION_MODES:
            raise ValueError(f"observation must be one of {OBSERVATION_MODES}, got {observation!r}")
        design = validate_lengths(self.scene.initial_design if lengths is None else lengths)
        n_links = int(design.size)
        if pad_to is not None:
            if isinstance(pad_to, bool) or not isinstance(pad_to, int | np.integer):
                raise ValueError(f"pad_to must be None or an int, got {pad_to!r}")
            if not n_links <= pad_to <= MAX_LINKS:
                raise ValueError(f"pad_to must be in {n_links}..{MAX_LINKS} (links), got {pad_to}")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"render_mode must be None or one of {self.metadata['render_modes']}, "
                f"got {render_mode!r}"
            )
        if max_joint_speed is None:
            max_joint_speed = self.scene.max_joint_speed
        if not (np.isfinite(max_joint_speed) and max_joint_speed > 0):
            raise ValueError(f"max_joint_speed must be > 0 rad/step, got {max_joint_speed}")
        if not (np.isfinite(angle_noise) and angle_noise >= 0):
            raise ValueError(f"angle_noise must be >= 0 rad, got {angle_noise}")
        weights = {
            "progress_weight": progress_weight,
            "subgoal_weight": subgoal_weight,
            "complete_weight": complete_weight,
            "depth_weight": depth_weight,
            "minor_hit_weight": minor_hit_weight,
            "crash_weight": crash_weight,
        }
        for name, value in weights.items():
            if not np.isfinite(value):
                raise ValueError(f"{name} must be finite, got {value}")
        if crash_weight < 0:
            raise ValueError(
                f"crash_weight must be >= 0 (a crash is never paid), got {crash_weight}"
            )
        self.render_mode = render_mode
        self.pad_to = None if pad_to is None else int(pad_to)
        self.n_slots = n_links if pad_to is None else int(pad_to)
        self.max_joint_speed = float(max_joint_speed)
        self._weights = np.array([float(weights[k]) for k in REWARD_WEIGHTS])
        """The reward weights in :data:`REWARD_WEIGHTS`' order; the compiled lane reads this
        array itself (:meth:`lane_params`), so a weight set later acts at the next step."""
        self.angle_noise = float(angle_noise)
        self.reward = str(reward)
        self.reward_mode = REWARD_MODES.index(self.reward)
        """The reward variant's code (index into :data:`~armbox_gym.sim.codes.REWARD_MODES`)."""

        self.observation = str(observation)
        """The observation variant (:data:`OBSERVATION_MODES`)."""
        n = self.n_slots
        padded = self.pad_to is not None
        self.obs_slices = observation_slices(n, padded, self.observation)
        """Block name of :data:`OBSERVATION_LAYOUT` -> its slice of the observation."""
        self._obs_size = max(sl.stop for sl in self.obs_slices.values())
        low = np.zeros(self._obs_size, dtype=np.float32)
        high = np.zeros(self._obs_size, dtype=np.float32)
        for slot in _layout(padded, self.observation):
            low[self.obs_slices[slot.name]] = slot.low
            high[self.obs_slices[slot.name]] = slot.high
        self.observation_space = spaces.Box(low, high, dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, (n,), dtype=np.float32)

        self._default_task = self._make_task(design, self.scene.initial_angles)
        self.route_remaining = route_remaining(self._default_task.targets)
        """(T,) the route's length beyond each target, cm (every design's: the scene's)."""
        self.potential_scale = self.progress_weight / float(self.scene.ee_speed)
        """``w_progress / V_e``, the route potential's scale, 1/cm: set with ``progress_weight``
        (at the next step, on either engine; that step's shaping term is then the new-scale
        Phi of the new state less the old-scale Phi of the old one)."""
        self._default_start = reduce_design(design, self.scene.initial_angles)[1]
        """The default design's start angles (its reduced arm's), rad: every plain reset's."""
        self._task = self._default_task
        self._stale = False
        """The compiled lane has stepped since the task was last brought in step with it."""
        self.live_slots: np.ndarray = np.empty(0, dtype=np.intp)
        """(dof,) the action/observation slot of each joint of the reduced arm."""
        self._bind()
        self._start_reward_bookkeeping()
        self._renderer: Any = None
        self._init_lane()

    # ------------------------------------------------------------------ design set-up

    def _make_task(self, design: FloatArray, angles: FloatArray) -> TestTrajectory:
        """A TestTrajectory for ``design`` on its own world, the task's stuck verdicts off."""
        world = World(self.scene, design[design > 0.0])
        return TestTrajectory(
            world, design, angles, max_joint_speed=self.max_joint_speed, stop_when_stuck=False
        )

    @property
    def design(self) -> tuple[float, ...]:
        """The current episode's link lengths, cm (zero-length links included)."""
        return self._task.design

    @property
    def point_mask(self) -> np.ndarray:
        """(n_slots,) bool: the slots holding an obstacle-avoidance point (``clearance_mask``)."""
        return self._point_mask.copy()

    @property
    def task(self) -> TestTrajectory:
        """The episode's test trajectory on its pymunk world, in step with the arm.

        With ``engine="compiled"`` the task is brought in step when read after a step
        (:meth:`~armbox_gym.sim.task.TestTrajectory.load_state`: the pose and the world's
        answers at it, the counters, times, outcome, message and measures' logs, but not
        ``events``); :meth:`~armbox_gym.sim.task.TestTrajectory.baseline_velocity` and
        :meth:`~armbox_gym.sim.task.TestTrajectory.result` are then those of the same steps
        taken by the task itself. Read it through the env after a step: a reference kept from
        before the step is the same object, brought in step only by reading ``env.task``.
        """
        if self._stale:
            self._sync_task()
        return self._task

    @property
    def world(self) -> World:
        """The episode's pymunk world (arm and enclosure), at the arm's pose (see :attr:`task`)."""
        return self.task.world

    # ------------------------------------------------------------------ action mapping

    def joint_velocity(self, action: Any) -> FloatArray:
        """The reduced arm's joint velocity for an action (rad per step).

        Raises:
            ValueError: for a wrong shape or non-finite entries.
        """
        a = np.asarray(action, dtype=np.float64)
        if a.shape != self.action_space.shape:
            raise ValueError(f"action must have shape {self.action_space.shape}, got {a.shape}")
        # One scalar test in the common case: a sum of finite entries is finite (or overflows,
        # which the elementwise test then clears).
        if not math.isfinite(sum(a.tolist())) and not np.all(np.isfinite(a)):
            raise ValueError(f"action must be finite, got {a}")
        return np.minimum(np.maximum(a[self.live_slots], -1.0), 1.0) * self.max_joint_speed

    def action_for(self, theta_dot: FloatArray) -> FloatArray:
        """The float64 action that commands the reduced arm's ``theta_dot`` (rad per step).

        Not clipped: entries beyond +-1 exceed ``max_joint_speed``. Removed links and padding
        get 0.
        """
        action = np.zeros(self.n_slots, dtype=np.float64)
        action[self.live_slots] = np.asarray(theta_dot, dtype=np.float64) / self.max_joint_speed
        return action

    # ------------------------------------------------------------------ gymnasium API

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode (see the class docstring's Starting State)."""
        super().reset(seed=seed)
        options = {} if options is None else options
        if not isinstance(options, dict):
            raise ValueError(f"options must be a dict or None, got {type(options).__name__}")
        unknown = set(options) - RESET_OPTIONS
        if unknown:
            raise ValueError(
                f"unknown reset option(s) {sorted(unknown)}; known: {sorted(RESET_OPTIONS)}"
            )
        design = self._default_task.design
        if options.get("lengths") is not None:
            design = self._design_option(options["lengths"])
        n_scene = len(self.scene.initial_angles)
        if options.get("angles") is not None:
            angles = self._angles_option(options["angles"], len(design))
            self._check_limits(design, angles)
            self._check_self_collision(design, angles)
        elif len(design) == n_scene:
            angles = self.scene.initial_angles
        else:
            raise ValueError(
                f"a {len(design)}-link design in a {n_scene}-link scene needs options['angles'] "
                f"(one relative angle per link, rad)"
            )
        if design == self._default_task.design:
            task = self._default_task
        elif design == self._task.design:
            task = self._task
        else:
            task = self._make_task(np.array(design), angles)
        nominal = options.get("nominal", False)
        if not isinstance(nominal, bool | np.bool_):
            raise ValueError(f"options['nominal'] must be True or False, got {nominal!r}")
        if task is self._default_task and angles is self.scene.initial_angles:
            start = self._default_start  # not modified: the resets below copy it
        else:
            start = reduce_design(design, angles)[1]
        touching = None
        if self.angle_noise > 0.0 and not nominal:
            self._noisy_start(task, start)
            touching = False  # a noisy start is drawn clear of the walls
        else:
            task.reset(start)
        self._stale = False
        if task is not self._task:
            self._task = task
            self._bind()
        self._start_reward_bookkeeping(touching)
        self._load_lane()
        self._elapsed = 0
        if self.render_mode == "human":
            self.render()
        return self._observation(), self._reset_info()

    def _start_reward_bookkeeping(self, touching: bool | None = None) -> None:
        """r_still of the task's start, G = 0 and Phi of the start (class docstring, Rewards).

        Args:
            touching: whether a link touches a wall at the start, if known (None asks the world).
        """
        task = self._task
        if touching is None:
            touching = bool(task.world.link_contacts().any())
        # A zero action keeps the pose, so its field depth and contacts: it earns this every step.
        self._still_reward = -self.depth_weight * task._field_depth() - self.minor_hit_weight * (
            float(touching)
        )
        self._gain = 0.0
        self._potential = self.route_potential()

    def route_potential(self) -> float:
        """Phi of the current state, the ``"progress"`` reward's potential (<= 0).

        :func:`~armbox_gym.sim.compiled_step.route_potential` of the end effector and the
        current target, the function the vector env's kernel calls.
        """
        task = self.task
        ee = task.points[-1]
        return float(
            route_potential(
                task.targets,
                self.route_remaining,
                int(task.target_index),
                float(ee[0]),
                float(ee[1]),
                self.potential_scale,
            )
        )

    def _noisy_start(self, task: TestTrajectory, start: FloatArray) -> None:
        """Reset ``task`` to ``start`` plus noise, redrawn until the pose is clear of the walls.

        Clear: every obstacle-avoidance point and the end effector at least d_ABORT from the
        walls, no link touching one, (unless the scene ignores self-collision) no two
        non-neighbour links touching each other, and every joint within the scene's
        ``joint_limits_deg``. Raises ValueError after :data:`START_TRIES` draws.
        """
        d_abort = self.scene.d_abort
        for _ in range(START_TRIES):
            task.reset(start + self.np_random.normal(0.0, self.angle_noise, size=start.shape))
            clear = task.clearance.distance
            if (
                (clear.size == 0 or float(clear.min()) >= d_abort)
                and task.ee_clearance >= d_abort
                and not task.world.link_contacts().any()
                and task.self_colliding_pose() is None
                and task.past_limit_pose() is None
            ):
                return
        raise ValueError(
            f"no start clear of the walls in {START_TRIES} draws of angle_noise="
            f"{self.angle_noise} rad around {np.round(start, 3).tolist()} (scene "
            f"{self.scene.name!r}); lower angle_noise or move the initial pose"
        )

    def _design_option(self, lengths: Any) -> tuple[float, ...]:
        try:
            design = validate_lengths(lengths, name="options['lengths']")
        except ValueError as exc:
            raise ValueError(f"bad reset option: {exc}") from None
        if self.pad_to is None and design.size != self.n_slots:
            raise ValueError(
                f"options['lengths'] must have {self.n_slots} links (the action space), got "
                f"{design.size}; use pad_to for designs of other sizes"
            )
        if design.size > self.n_slots:
            raise ValueError(
                f"options['lengths'] has {design.size} links, more than pad_to={self.n_slots}"
            )
        return tuple(float(v) for v in design)

    def _check_limits(self, design: Sequence[float], angles: FloatArray) -> None:
        """Raise ValueError if ``options['angles']`` put a joint outside ``joint_limits_deg``."""
        _, reduced = reduce_design(design, angles)
        limits = joint_limits_rad(self.scene.hardware, reduced.size)
        if limits is None:
            return
        past = first_past_limit(limits, reduced)
        if past is not None:
            k = past[0]
            lo, hi = np.degrees(limits[k])
            raise ValueError(
                f"options['angles'] put joint {k + 1} (of the reduced arm) at "
                f"{math.degrees(reduced[k]):.6g} deg, outside the scene's joint_limits_deg "
                f"[{lo:g}, {hi:g}]; choose other angles"
            )

    def _check_self_collision(self, design: Sequence[float], angles: FloatArray) -> None:
        """Raise ValueError if ``options['angles']`` put two non-neighbour links in contact."""
        if self.scene.self_collision != "crash":
            return
        kept = [j for j, length in enumerate(design) if length > 0.0]
        lengths, reduced = reduce_design(design, angles)
        pts = forward_kinematics(lengths, reduced, self.scene.base)
        pair = self_colliding_pair(pts, self.scene.link_radius)
        if pair is not None:
            a, b = (kept[k] + 1 for k in pair)
            raise ValueError(
                f"options['angles'] put links {a} and {b} in contact (closer than "
                f"2 x link_radius = {2.0 * self.scene.link_radius:g} cm): a self-collision "
                f"at the start; choose other angles"
            )

    @staticmethod
    def _angles_option(angles: Any, n_links: int) -> FloatArray:
        try:
            arr = np.asarray(angles, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(f"options['angles'] must be numbers (rad), got {angles!r}") from None
        if arr.shape != (n_links,):
            raise ValueError(
                f"options['angles'] must have shape ({n_links},), one relative angle per link "
                f"of the design (rad), got {arr.shape}"
            )
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"options['angles'] must be finite (rad), got {arr}")
        return arr

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Apply one action (see the class docstring); truncates after ``max_steps`` steps."""
        if self._compiled:
            obs, reward, terminated, info = self._step_compiled(action)
        else:
            obs, reward, terminated, info = self._step_pymunk(action)
        if self.render_mode == "human":
            self.render()
        self._elapsed += 1
        return obs, reward, terminated, self._elapsed >= self.max_steps, info

    def _step_compiled(self, action: Any) -> tuple[np.ndarray, float, bool, dict[str, Any]]:
        """The step on the env's lane: one :func:`step_lanes` call, then its ``info``.

        The kernel clips the action, advances the arm (:func:`~armbox_gym.sim.step.advance`)
        and writes the reward terms (:func:`~armbox_gym.sim.compiled_step.reward_kernel`), the
        observation (:func:`~armbox_gym.sim.compiled_step.observe_kernel`) and the step's
        ``info`` rows; here they become the single env's values, as :meth:`_step_pymunk`
        forms them.
        """
        a = action if type(action) is np.ndarray else np.asarray(action, dtype=np.float64)
        if a.shape != self._action_shape:
            raise ValueError(f"action must have shape {self._action_shape}, got {a.shape}")
        self._action[0] = a  # float64, exactly (a float32 action widens without rounding)
        if self._lane_ended:
            if not np.all(np.isfinite(self._action)):  # the action's error first, as the task
                raise ValueError(f"action must be finite, got {self._action[0]}")
            raise RuntimeError(f"the test trajectory has ended ({self._outcome()}); reset it")
        if self._lane_steps >= self._lanes.capacity:
            self._grow_lane()
        entry = self._entry
        if entry is None:
            ended, self._entry = call_compiled(step_lanes, self._lane_args)
        else:
            ended = entry(*self._lane_args)
        if ended < 0:
            raise ValueError(f"action must be finite, got {self._action[0]}")
        self._lane_steps += 1
        self._stale = True
        out = self._out
        values = out.info_f[:, 0].tolist()
        info: dict[str, Any] = dict(zip(STEP_INFO_FLOATS, values, strict=True))
        if not math.isfinite(values[col.INFO_COAR_STEP]):  # COAR (eq. 22) does not exist
            del info["coar_step"]
        phase, target = out.info_i[:, 0].tolist()
        is_success, completed = out.info_b[:, 0].tolist()
        terminated = ended > 0  # the lane never truncates: ended is terminated
        info["clearances"] = out.clear[0].copy()  # as _reset_info's (observe_kernel)
        info["clearance_mask"] = self._point_mask.copy()
        info["phase"] = phase
        info["outcome"] = self._outcome().value if terminated else None
        info["target_index"] = target
        info["is_success"] = is_success
        info["completed"] = completed
        if terminated:  # the measures that exist (finite): none but dof unless completed
            self._lane_ended = True
            info.update(
                (k, v) for k, v in lane_measures(self._lanes, 0).items() if math.isfinite(v)
            )
        return out.obs[0].copy(), float(out.reward[0]), terminated, info

    def _step_pymunk(self, action: Any) -> tuple[np.ndarray, float, bool, dict[str, Any]]:
        """The step on the pymunk task (``engine="pymunk"``), the compiled step's reference."""
        report = self._task.step(self.joint_velocity(action))
        completed = report.outcome is not None and report.outcome.completed
        paper = self.reward_mode == PAPER_REWARD
        if paper:
            pace = report.progress / self.scene.ee_speed
            progress = self.progress_weight * min(max(pace, -1.0), 1.0)
            subgoal = self.subgoal_weight * report.targets_reached
        else:  # "progress": F = Phi(s') - Phi(s) (reward_kernel); "sparse": no shaping
            potential = self.route_potential()
            progress = 0.0 if self.reward_mode == SPARSE_REWARD else potential - self._potential
            subgoal = 0.0
            self._potential = potential
        terms = {
            "reward_progress": progress,
            "reward_subgoal": subgoal,
            "reward_complete": self.complete_weight * float(completed),
            "reward_depth": -self.depth_weight * report.field_depth,
            "reward_minor_hit": -self.minor_hit_weight * float(report.minor_hit),
        }
        self._gain += sum(terms.values())
        crash = 0.0
        if report.crashed and paper:  # take back all gained over standing still, then w_crash
            crash = -self.crash_weight - max(
                0.0, self._gain - self._task.steps * self._still_reward
            )
        elif report.crashed:  # a constant: independent of the episode's history
            crash = -self.crash_weight
        terms["reward_crash"] = crash
        reward = float(sum(terms.values()))
        info: dict[str, Any] = {
            **terms,
            "coar_step": report.coar,
            "manipulability": report.manipulability,
            "field_depth": report.field_depth,
            **self._reset_info(),
        }
        if not math.isfinite(report.coar):  # COAR (eq. 22) does not exist for this step
            del info["coar_step"]
        terminated = report.outcome is not None
        if terminated:  # the measures that exist (finite): none but dof unless completed
            info.update((k, v) for k, v in self.episode_measures().items() if math.isfinite(v))
        return self._observation(), reward, terminated, info

    # ------------------------------------------------------------------ the compiled lane

    def lane_params(self, max_episode_steps: int) -> tuple[SceneParams, EnvParams]:
        """The settings of a lane of this env in :func:`~armbox_gym.sim.compiled_step.step_lanes`.

        Args:
            max_episode_steps: the lane's TimeLimit, steps (the single env's lane never
                truncates: :data:`~armbox_gym.envs.lane.NEVER_TRUNCATE`).

        Returns:
            The scene's scalars, with this env's ``max_joint_speed`` as the singular limit (as
            the env's task has it), and the env's weights and observation layout.
        """
        slices = self.obs_slices
        scene_params = compile_scene(self.scene).params._replace(
            max_joint_speed=self.max_joint_speed
        )
        env_params = EnvParams(
            max_episode_steps=int(max_episode_steps),
            n_slots=int(self.n_slots),
            max_speed=float(self.max_joint_speed),
            weights=self._weights,  # the env's own array: a weight set later acts at once
            reward_mode=int(self.reward_mode),
            remaining=self.route_remaining,
            potential_scale=float(self.potential_scale),
            neumaier=NEUMAIER_SUM,
            sin=slices["sin"].start,
            cos=slices["cos"].start,
            ee_offset=slices["ee_offset"].start,
            clearance=slices["clearance"].start,
            normal=slices["normal"].start,
            phase=slices["phase"].start,
            ee_clearance=slices["ee_clearance"].start if "ee_clearance" in slices else -1,
            ee_normal=slices["ee_normal"].start if "ee_normal" in slices else -1,
            ee_clip=float(EE_CLIP),
            clearance_clip=float(CLEARANCE_CLIP),
            clearance_range=float(self._clear_range),
        )
        return scene_params, env_params

    def write_lane(self, lanes: LaneState, i: int) -> None:
        """Write this env's episode, as :meth:`reset` left it, into lane ``i`` of ``lanes``.

        The task's start (pose, counters, event times, phase, targets reached), the design's
        observation template and slots, and the reward's bookkeeping (G = 0, r_still, 1 / the
        total length); row 0 of the lane's angle log is the start.
        """
        task = self._task
        n = task.n
        lanes.lengths[i] = 0.0
        lanes.lengths[i, :n] = task.lengths
        lanes.angles[i] = 0.0
        lanes.angles[i, :n] = task.angles
        lanes.points[i] = 0.0
        lanes.points[i, : n + 1] = task.points
        lanes.live[i] = 0
        lanes.live[i, :n] = self.live_slots
        lanes.template[i] = self._template
        state = {
            "outcome": -1,
            "steps": task.steps,
            "t0": task.t0,
            "t1": task.t1,
            "t2": task.t2,
            "minor_hits": task.minor_hits,
            "contact_steps": task.contact_steps,
            "message": 0,
            "message_a": 0,
            "message_b": 0,
            "targets_reached": task.target_index,
            "phase": task.phase,
            "best_step": task._best_step,
            "dof": n,
        }
        lanes.ints[i] = [-1 if state[k] is None else state[k] for k in col.ARM_INTS]
        floats = {
            "max_penetration": task.max_penetration,
            "fastest": 0.0,
            "target_distance": task._closest,
            "best_distance": task._best_distance,
            "distance": task.target_distance(),
        }
        lanes.floats[i] = [floats[k] for k in col.ARM_FLOATS]
        rewards = {
            "gain": self._gain,
            "still_reward": self._still_reward,
            "inv_total": self._inv_total,
            "potential": self._potential,
        }
        lanes.rewards[i] = [rewards[k] for k in col.LANE_FLOATS]
        lanes.angles_log[i, 0, :n] = task.angles

    def _init_lane(self) -> None:
        """The env's own lane (``engine="compiled"``): its state, outputs and kernel arguments."""
        self._compiled = self.engine == "compiled"
        if not self._compiled:
            return
        cs = compile_scene(self.scene)
        self._cs = cs
        n, size = self.n_slots, self._obs_size
        self._lanes = LaneState.empty(1, n, size, int(self.scene.max_steps))
        self._out = StepOutputs.empty(1, n, size)
        self._action = np.zeros((1, n))
        self._action_shape = (n,)
        scene_params, env_params = self.lane_params(NEVER_TRUNCATE)
        run = np.ones(1, dtype=np.bool_)
        self._lane_args = (run, self._action, cs.arrays, scene_params, env_params, self._lanes,
                           self._out)  # fmt: skip
        self._entry = None
        self._load_lane()

    def _rescale_potential(self) -> None:
        """``potential_scale`` from ``progress_weight``, in the compiled lane's settings too."""
        self.potential_scale = self.progress_weight / float(self.scene.ee_speed)
        args = getattr(self, "_lane_args", None)
        if args is not None:  # the settings keep their types: the compiled entry point serves
            env_params = args[4]._replace(potential_scale=float(self.potential_scale))
            self._lane_args = (*args[:4], env_params, *args[5:])

    def _load_lane(self) -> None:
        """Load the episode's start into the env's lane (after a reset)."""
        if self._compiled:
            self.write_lane(self._lanes, 0)
            self._lane_steps = 0
            self._lane_ended = False

    def _grow_lane(self) -> None:
        """Twice the room in the lane's logs (an episode longer than the scene's step limit)."""
        self._lanes = with_capacity(self._lanes, 2 * self._lanes.capacity)
        self._lane_args = (*self._lane_args[:5], self._lanes, self._out)

    def _sync_task(self) -> None:
        """Bring the task (and its world) in step with the lane."""
        sync_task(self._task, self._cs, self._lanes, 0)
        self._stale = False

    def _outcome(self) -> Outcome:
        """The lane's outcome (it has one)."""
        return OUTCOME_CODES[int(self._lanes.ints[0, col.OUTCOME])]

    def _reset_info(self) -> dict[str, Any]:
        task = self.task
        outcome: Outcome | None = task.outcome
        clearances = np.zeros(self.n_slots)  # placeholder 0 where clearance_mask is False
        # a point with no wall within the query range reads the range (a lower bound)
        clearances[self._point_slots] = np.minimum(task.clearance.distance, self._clear_range)
        return {
            "clearances": clearances,
            "clearance_mask": self._point_mask.copy(),
            "phase": int(task.phase),
            "outcome": None if outcome is None else outcome.value,
            "target_index": int(task.target_index),
            "is_success": outcome is Outcome.SUCCESS,
            "completed": bool(outcome is not None and outcome.completed),
        }

    def episode_measures(self) -> dict[str, Any]:
        """The trajectory's measures so far, as ``info`` carries them when the task ends.

        From :meth:`~armbox_gym.sim.task.TestTrajectory.result`, the numbers
        :func:`~armbox_gym.sim.evaluation.evaluate_design` reports: ``s02`` (S02, control steps
        from t0 to t2), ``r02`` (R02, eq. 27, rad), ``coar02`` (COAR02, eq. 26), ``w12``
        (normalised mean manipulability from t1 to t2, eqs. 29-30, in [0, 1]), each NaN unless
        the trajectory was completed, and ``dof`` (the design's degrees of freedom).
        """
        ev = self.task.result(design_max_manipulability)
        done = ev.completed
        return {
            "s02": float(ev.steps) if done else math.nan,
            "r02": float(ev.joint_displacement),
            "coar02": float(ev.coar),
            "w12": float(ev.manipulability),
            "dof": int(ev.dof),
        }

    def _bind(self) -> None:
        """Per-design index maps and the observation's constant part (lengths, mask)."""
        design = np.asarray(self.task.design)
        live = np.flatnonzero(design > 0.0)
        self.live_slots = live
        pts = live[2:]  # obstacle-avoidance points: joints 2..dof-1 of the reduced arm
        self._point_slots = pts
        self._point_mask = np.zeros(self.n_slots, dtype=np.bool_)
        self._point_mask[pts] = True
        # Field thickness per wall, with the sentinel row that wall index -1 reads.
        self._thickness = self.task.world.fields.thickness
        self._clear_range = float(self.task.world.max_distance)
        self._inv_total = 1.0 / float(np.sum(self.task.lengths))
        start = {name: sl.start for name, sl in self.obs_slices.items()}
        self._sin_idx, self._cos_idx = _index(start["sin"] + live), _index(start["cos"] + live)
        self._ee_idx = start["ee_offset"]
        self._clear_idx = _index(start["clearance"] + pts)
        self._normal_x_idx = _index(start["normal"] + 2 * pts)
        self._normal_y_idx = _index(start["normal"] + 1 + 2 * pts)
        self._phase_idx = start["phase"]
        self._ee_clear_idx = start.get("ee_clearance", -1)
        self._ee_normal_idx = start.get("ee_normal", -1)
        self._has_clearance = pts.size > 0
        template = np.zeros(self._obs_size, dtype=np.float32)
        for slot in _layout(self.pad_to is not None, self.observation):
            if slot.fill != 0.0:
                template[self.obs_slices[slot.name]] = slot.fill
        template[start["lengths"] + live] = self.task.lengths * self._inv_total
        if "mask" in start:
            template[start["mask"] + live] = 1.0
        self._template = template

    def _observation(self) -> np.ndarray:
        task = self.task
        obs = self._template.copy()
        obs[self._sin_idx] = np.sin(task.angles)
        obs[self._cos_idx] = np.cos(task.angles)
        ee, target, inv = task.points[-1], task.target, self._inv_total
        obs[self._ee_idx] = min(max((ee[0] - target[0]) * inv, -EE_CLIP), EE_CLIP)
        obs[self._ee_idx + 1] = min(max((ee[1] - target[1]) * inv, -EE_CLIP), EE_CLIP)
        if self._has_clearance:
            c = task.clearance
            # A point with no wall in range has wall -1 (sentinel thickness 1), distance inf
            # and a zero normal (World.clearance), so it reads CLEARANCE_CLIP and (0, 0).
            ratio = c.distance / self._thickness[c.wall]
            obs[self._clear_idx] = np.minimum(np.maximum(ratio, 0.0), CLEARANCE_CLIP)
            obs[self._normal_x_idx] = c.normal[:, 0]
            obs[self._normal_y_idx] = c.normal[:, 1]
        if self._ee_clear_idx >= 0:  # the same reading for the end effector (no wall: 2, (0, 0))
            ratio = task.ee_clearance / float(self._thickness[task.ee_wall])
            obs[self._ee_clear_idx] = min(max(ratio, 0.0), CLEARANCE_CLIP)
            obs[self._ee_normal_idx] = task.ee_normal[0]
            obs[self._ee_normal_idx + 1] = task.ee_normal[1]
        obs[self._phase_idx + min(max(task.phase, APPROACH), DONE)] = 1.0
        return obs

    # ------------------------------------------------------------------ rendering

    def render(self) -> np.ndarray | None:
        """Draw the arena: an HxWx3 uint8 frame for "rgb_array", a window for "human"."""
        if self.render_mode is None:
            gym.logger.warn(
                "render() called without a render_mode; "
                'pass render_mode="rgb_array" or "human" to the env'
            )
            return None
        if self._renderer is None:
            from armbox_gym.render.arena import ArenaRenderer

            self._renderer = ArenaRenderer(self.scene)
        task = self.task
        text = f"step {task.steps}  phase {task.phase}  target {task.target_index}"
        if task.outcome is not None:
            text += f"  {task.outcome.value}"
        return self._renderer.render(
            task.points, task.target, mode=self.render_mode, info_text=text
        )

    def close(self) -> None:
        """Close the renderer's window, if any."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __getstate__(self) -> dict[str, Any]:
        # The pygame renderer does not pickle; a copy makes its own on the first render().
        state = self.__dict__.copy()
        state["_renderer"] = None
        state["_entry"] = None  # a compiled entry point does not pickle; found again on a step
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        if self._compiled:  # the scene's arrays as compile_scene makes them (read-only walls),
            # so the kernel's compiled specialisation serves the copy too
            self._cs = compile_scene(self.scene)
            args = self._lane_args
            self._lane_args = (*args[:2], self._cs.arrays, *args[3:])


def _index(positions: np.ndarray) -> slice | np.ndarray:
    """An arithmetic progression of indices as a slice (cheaper to assign through), else as is."""
    if positions.size >= 2:
        step = int(positions[1] - positions[0])
        if step > 0 and np.array_equal(np.diff(positions), np.full(positions.size - 1, step)):
            return slice(int(positions[0]), int(positions[-1]) + 1, step)
    return positions


def _step_limit(max_steps: Any, default: int) -> int:
    """``max_steps`` checked (an int >= 1), or ``default`` for None."""
    if max_steps is None:
        return int(default)
    if isinstance(max_steps, bool) or not isinstance(max_steps, int | np.integer):
        raise ValueError(f"max_steps must be None or an int >= 1 (steps), got {max_steps!r}")
    if max_steps < 1:
        raise ValueError(f"max_steps must be >= 1 (steps), got {max_steps}")
    return int(max_steps)
