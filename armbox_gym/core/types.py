"""Type aliases and the value types shared by every layer of armbox.

Units throughout: centimetres (cm) for lengths and positions, radians (rad) for joint angles,
control steps for time (one step is one controller update, so velocities are "per step").
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields
from enum import Enum
from typing import Any

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]
"""A float64 array; shapes are given where it is used."""

Design = tuple[float, ...]
"""Link lengths in cm, base to end effector. A zero entry is a removed link (one DOF less)."""


class Outcome(str, Enum):
    """How a design's test trajectory ended (paper sections 3.1 and 4)."""

    SUCCESS = "success"
    """Completed the test trajectory with no contact."""
    MINOR_HIT = "minor_hit"
    """Completed without a crash, but a link touched a wall mid-link (or swept across a wall's
    end) on some step; with a scene's ``link_crossing = "minor_hit"`` also a link crossing a
    wall."""
    CRASH = "crash"
    """An obstacle-avoidance point (or the end effector) came within d_ABORT of the enclosure,
    at the end of a step or along its chord during it; or, by default, a link crossed a wall."""
    STUCK = "stuck"
    """A local minimum (no progress toward the target) or the step limit."""
    SINGULAR = "singular"
    """Excessive joint velocity or a numerical failure (a reduced-rank Jacobian)."""
    SELF_COLLISION = "self_collision"
    """Two non-neighbour links touched (their capsules of the link radius met) or crossed, at
    the end of a step or during it (beyond the paper, which did not model it; a crash class;
    a scene's ``self_collision = "ignore"`` turns it off)."""
    JOINT_LIMIT = "joint_limit"
    """A joint passed its limit during a step (its relative angle left the scene's
    ``joint_limits_deg`` range; beyond the paper, which had no limits; a crash class; no
    ``joint_limits_deg``, no limits)."""
    UNREACHABLE = "unreachable"
    """Rejected before simulating: the design cannot reach the task (a position singularity)."""

    @property
    def completed(self) -> bool:
        """Whether the test trajectory was completed (success or minor hit)."""
        # identity, not a tuple's ==: members are singletons, and this runs once per lane
        return self is Outcome.SUCCESS or self is Outcome.MINOR_HIT

    @property
    def crashed(self) -> bool:
        """Whether the trajectory ended in a crash (the enclosure, itself or a joint's stop)."""
        return (
            self is Outcome.CRASH or self is Outcome.SELF_COLLISION or self is Outcome.JOINT_LIMIT
        )

    def __str__(self) -> str:
        return self.value


@dataclass(frozen=True)
class Trajectory:
    """A recorded test trajectory (``evaluate_design(..., record=True)``).

    Attributes:
        angles: (T+1, n) joint angles in rad, from the initial pose on (of the reduced arm,
            zero-length links removed).
        points: (T+1, n+1, 2) base, joints and end effector in cm at every step.
        coar: (T,) consumption of available redundancy per step (eq. 22).
        manipulability: (T,) manipulability per step (eq. 28), cm^2.
        phase: (T,) phase after each step: 0 approaching, 1 in the target workspace, 2 done.
        targets: (T, 2) the end-effector target (pole, goal or subgoal) used at each step, cm.
        events: (step, kind, detail) tuples: "t0", "t1", "t2", "minor_hit", "crash", ...
    """

    angles: FloatArray
    points: FloatArray
    coar: FloatArray
    manipulability: FloatArray
    phase: npt.NDArray[np.int8]
    targets: FloatArray
    events: tuple[tuple[int, str, str], ...] = ()


def _nan_free(x: Any) -> Any:
    """``x``, or None for a NaN float (NaN != NaN, and NaNs hash by identity)."""
    return None if type(x) is float and x != x else x


@dataclass(frozen=True, eq=False)
class Evaluation:
    """The result of running a design's test trajectory, with the paper's measures.

    Measures not defined for an incomplete trajectory are NaN. Two evaluations are equal when
    every field but ``trajectory`` is, a NaN equal to a NaN (so an evaluation sent between
    processes, or computed twice, equals itself), and hash alike then.

    Attributes:
        lengths: the design as given (cm), zero-length links included.
        outcome: how the trajectory ended.
        steps: S02, control steps from t0 (entering the enclosure) to t2 (task done); for an
            incomplete trajectory, the steps simulated.
        joint_displacement: R02 (eq. 27), rad: sum over steps t0..t2 of sum_i |delta theta_i|.
        coar: mean COAR from t0 to t2 (eq. 26), dimensionless.
        manipulability: normalised mean manipulability from t1 to t2 (eqs. 29-30), in [0, 1].
        dof: degrees of freedom (non-zero links).
        t0: step at which the end effector entered the enclosure, or None.
        t1: step at which it reached the target workspace, or None.
        t2: step at which it completed the target-workspace task, or None.
        minor_hits: steps on which a link touched the enclosure mid-link (the paper's minor
            hits; crash steps are not counted).
        max_penetration: largest penetration of a link into a wall over the trajectory, cm:
            ``link_radius + wall_radius`` minus the link-to-wall centre-line distance (that
            full sum for a link that crossed a wall or swept across its end); 0 without
            contact.
        contact_steps: steps on which a link was in contact with a wall, a final crash step
            included: ``minor_hits`` plus 1 when the trajectory ended in a crash with a link
            in contact, so equal to ``minor_hits`` for a completed trajectory.
        message: a short human-readable reason for the outcome.
        targets_reached: how many targets of the route (poles, then the target path's subgoals,
            in order) the end effector reached: how far along the test trajectory it got.
            0 for a design not simulated.
        target_distance: the end effector's least distance to the target it was heading for
            when the trajectory ended (the next one after ``targets_reached``), cm, since it
            became the current target; 0 for a design not simulated (kept a number, not NaN,
            so that evaluations built without it still compare equal). With
            ``targets_reached`` the progress signal of :mod:`agents.setup`'s shaped objective.
        trajectory: the recorded trajectory when ``record=True``, else None.
    """

    lengths: Design
    outcome: Outcome
    steps: int
    joint_displacement: float = math.nan
    coar: float = math.nan
    manipulability: float = math.nan
    dof: int = 0
    t0: int | None = None
    t1: int | None = None
    t2: int | None = None
    minor_hits: int = 0
    message: str = ""
    max_penetration: float = 0.0
    contact_steps: int = 0
    targets_reached: int = 0
    target_distance: float = 0.0
    trajectory: Trajectory | None = field(default=None, compare=False, repr=False)

    def _key(self) -> tuple[Any, ...]:
        """Every compared field (all but ``trajectory``), in order, NaN as None."""
        return tuple(_nan_free(getattr(self, name)) for name in _COMPARED)

    def __eq__(self, other: object) -> bool:
        if other.__class__ is not self.__class__:
            return NotImplemented
        return self._key() == other._key()

    def __hash__(self) -> int:
        return hash(self._key())

    @property
    def completed(self) -> bool:
        """Whether the test trajectory was completed (success or minor hit)."""
        return self.outcome.completed

    def measures(self) -> dict[str, Any]:
        """The scalar fields as a flat dict (for tables and databases); outcome as its string."""
        d = asdict(self)
        d.pop("trajectory")
        d["outcome"] = self.outcome.value
        d["lengths"] = list(self.lengths)
        return d


_COMPARED = tuple(f.name for f in fields(Evaluation) if f.compare)
"""The fields two evaluations are compared (and hashed) by, in declaration order."""
