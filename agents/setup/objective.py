"""The set-up's shaped objective: how far a trial got, and how well it did when it got there.

The paper's criterion is the lowest mean COAR02 (eq. 26) of a successful test trajectory; a
search that sees only "success or not" has nothing to climb while every attempt fails. So
:func:`trial_score` ranks every trial on one scale (lower is better), in tiers:

====================  ===========================================================
score                 the trial
====================  ===========================================================
[0, 1)                solved: success, robust, the first generation discriminated;
                      ranked by :func:`solved_score`: more of the first generation
                      succeeding first, then COAR02, then robustness
[1, 2.5]              success, but not robust (1 - fraction of the perturbed starts
                      that succeed) or not discriminating (+0.5)
[3, 4]                completed with mid-link hits (more contact steps, worse)
[4, 9]                crash, stuck or singular: 4 + 5 (1 - progress)
[10, 11)              the start pose or the route does not exist (how badly)
====================  ===========================================================

Among solved settings the search prefers the fields that serve the design search that follows
(issue 24): a setting under which more of the first generation of two-link permutations
succeeds gives the search more designs to compare, and only then the paper's criterion, the
lowest COAR02 (eq. 26), with ties broken by robustness. Ranking solved settings by COAR02
alone turned the fields down until the nominal trajectory needed no repelling (COAR02 about 0),
and with them most of the search's designs (eq. 25's COAR term then tells them apart no more).

*Progress* (:func:`progress`) is how far along the test trajectory the end effector got: the
route's poles are the first half, the target path's subgoals the second, and the distance
still to go to the next target counts as a fraction of the last leg.

Units: cm, rad.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from armbox_gym.core.kinematics import reduce_angles, reduce_design
from armbox_gym.core.pose_kernels import pose_violations_kernel
from armbox_gym.core.types import Evaluation, FloatArray, Outcome
from armbox_gym.scene.hardware import joint_limits_rad
from armbox_gym.scene.model import Scene

__all__ = [
    "INFEASIBLE",
    "SOLVED_BELOW",
    "Robustness",
    "pose_violations",
    "progress",
    "solved_score",
    "progress_along",
    "target_names",
    "trial_score",
]

SOLVED_BELOW = 1.0
"""Scores below this are solved settings."""
INFEASIBLE = 10.0
"""The score of a setting whose start pose or route does not exist (plus how badly)."""
POSE_MARGIN = 1.0
"""A start pose keeps this much more than d_abort (points) and the link radius (links), cm."""


class Scored(Protocol):
    """What the objective reads of an evaluation.

    An :class:`Evaluation`, or a kernel row's :class:`~armbox_gym.sim.evaluation.LaneResult`.
    """

    @property
    def outcome(self) -> Outcome: ...  # noqa: D102
    @property
    def targets_reached(self) -> int: ...  # noqa: D102
    @property
    def target_distance(self) -> float: ...  # noqa: D102
    @property
    def contact_steps(self) -> int: ...  # noqa: D102
    @property
    def coar(self) -> float: ...  # noqa: D102


@dataclass(frozen=True)
class Robustness:
    """How a nominal success holds up.

    Attributes:
        perturbed: successes among the perturbed start poses.
        perturbations: how many perturbed start poses were run.
        generation: successes among the first generation of two-link permutations.
        generation_size: its size.
    """

    perturbed: int
    perturbations: int
    generation: int
    generation_size: int

    @property
    def fraction(self) -> float:
        """Fraction of the perturbed starts that succeed (1 with none run)."""
        return self.perturbed / self.perturbations if self.perturbations else 1.0

    @property
    def discriminated(self) -> bool:
        """Neither all nor none of the first generation succeed (True with none run)."""
        return self.generation_size == 0 or 0 < self.generation < self.generation_size


def pose_violations(scene: Scene, angles: FloatArray | list[FloatArray]) -> np.ndarray:
    """How many parts of each start pose are not clear: 0 for a usable start pose.

    A link closer than ``link_radius + POSE_MARGIN`` to a wall (or through it), an
    obstacle-avoidance point or the end effector closer than ``d_abort + POSE_MARGIN``, and an
    end effector already beyond the gate (the pose must start outside the enclosure) each
    count one; so does each pair of non-neighbour links in contact (centre lines closer than
    ``2 * link_radius``: a self-collision, unless the scene's ``self_collision = "ignore"``),
    and each joint outside the scene's ``joint_limits_deg`` (the test trajectory would end as
    ``joint_limit`` at its first step).

    Args:
        scene: the scene (its ``initial_design`` is the arm).
        angles: (k, n) start poses (relative joint angles, rad), or one (n,) pose.

    Returns:
        (k,) counts (int), or a 0-d array for one pose.
    """
    arr = np.asarray(angles, dtype=float)
    one = arr.ndim == 1
    arr = np.atleast_2d(arr)
    # eq. (1) of the reduced arm (zero-length links removed, as the test trajectory does),
    # every pose in one compiled pass
    design = scene.initial_design
    lengths, _ = reduce_design(design, np.zeros(len(design)))
    m = lengths.size
    reduced = np.ascontiguousarray(reduce_angles(design, arr), dtype=np.float64)
    wa = np.array([w.a for w in scene.walls], float).reshape(-1, 2)
    wb = np.array([w.b for w in scene.walls], float).reshape(-1, 2)
    gate = np.zeros(5)
    frame = scene.gate_frame
    if frame is not None:  # Scene.beyond_gate of every end effector
        gate[0] = 1.0
        gate[1:] = frame
    self_limit = 2.0 * scene.link_radius if scene.self_collision == "crash" else -1.0
    bad = np.empty(len(arr), dtype=np.int64)
    pose_violations_kernel(
        lengths, reduced, np.asarray(scene.base, dtype=np.float64), wa, wb,
        scene.link_radius + POSE_MARGIN, scene.d_abort + POSE_MARGIN, self_limit, gate, bad,
    )  # fmt: skip
    limits = joint_limits_rad(scene.hardware, m)
    if limits is not None:  # each joint outside joint_limits_deg (the reduced arm's, by index)
        bad += np.sum((reduced < limits[:, 0]) | (reduced > limits[:, 1]), axis=1)
    return bad[0] if one else bad


def target_names(scene: Scene) -> list[str]:
    """How a report names each target of the test trajectory, in order (poles, subgoals)."""
    names = [f"pole of {p.name!r}" for p in scene.primitives if p.pole is not None]
    subgoals = len(scene.target.subgoals())
    names += ["the target path's first point (t1)"] + [
        f"target-path subgoal {k} of {subgoals - 1}" for k in range(1, subgoals)
    ]
    return names


def progress(scene: Scene, ev: Evaluation, start: FloatArray) -> float:
    """How far along the test trajectory a trajectory got, in [0, 1].

    Args:
        scene: the scene it ran in.
        ev: its evaluation (``targets_reached``, ``target_distance``).
        start: (2,) the end effector's start position, cm.
    """
    targets = np.vstack([scene.route, scene.target.subgoals()])
    return progress_along(targets, len(scene.route), scene.goal_radius, ev, start)


def progress_along(
    targets: FloatArray, poles: int, goal_radius: float, ev: Scored, start: FloatArray
) -> float:
    """:func:`progress` given the trajectory's targets (poles, then subgoals).

    Args:
        targets: (T, 2) the route's poles, then the target's subgoals, cm.
        poles: how many of ``targets`` are poles.
        goal_radius: the scene's goal radius, cm.
        ev: the evaluation.
        start: (2,) the end effector's start position, cm.
    """
    if ev.outcome is Outcome.UNREACHABLE:
        return 0.0
    n_total = len(targets)
    k = int(ev.targets_reached)
    if k >= n_total or ev.outcome.completed:
        return 1.0
    prev = np.asarray(start, float) if k == 0 else targets[k - 1]
    leg = max(float(np.hypot(*(targets[k] - prev))), goal_radius)
    dist = ev.target_distance
    frac = min(max(1.0 - (dist - goal_radius) / leg, 0.0), 1.0)
    subgoals = n_total - poles
    if k < poles:
        return 0.5 * (k + frac) / poles
    return 0.5 * (poles > 0) + (1.0 - 0.5 * (poles > 0)) * (k - poles + frac) / subgoals


def trial_score(
    ev: Scored, prog: float, robustness: Robustness | None, robust_fraction: float
) -> float:
    """The shaped objective of a trial (lower is better; see the module docstring).

    Args:
        ev: the nominal evaluation.
        prog: its :func:`progress`.
        robustness: for a nominal success, how it holds up; None if not checked (a success
            then scores 2.5, behind every checked one).
        robust_fraction: the fraction of perturbed starts that must succeed.
    """
    if ev.outcome is Outcome.SUCCESS:
        if robustness is None:  # not checked: behind every checked success
            return 2.5
        r = robustness
        if r.fraction >= robust_fraction and r.discriminated:
            return solved_score(ev.coar, r)
        return 1.0 + (1.0 - r.fraction) + 0.5 * (not r.discriminated)
    if ev.outcome is Outcome.MINOR_HIT:
        return 3.0 + min(ev.contact_steps, 50) / 50.0
    return 4.0 + 5.0 * (1.0 - prog)


def solved_score(coar: float, robustness: Robustness) -> float:
    """A solved setting's score in [0, 1): lexicographic, lower is better.

    First the first generation's successes (more is better: ``G - g`` slots of width
    ``1 / (G + 1)``), then COAR02 (eq. 26; lower is better, as ``c / (1 + c)`` rounded to 3
    decimals, the report's precision, so that a difference too small to print does not
    decide), then the perturbed starts' success fraction (higher is better).

    Args:
        coar: the nominal trajectory's COAR02 (non-finite counts as the worst).
        robustness: its robustness (``generation`` of ``generation_size`` succeed).

    >>> a = solved_score(0.5, Robustness(6, 8, 10, 20))
    >>> b = solved_score(0.0, Robustness(8, 8, 9, 20))
    >>> a < b  # one more design of the first generation succeeds: better, whatever COAR02
    True
    """
    g, size = robustness.generation, robustness.generation_size
    c = coar / (1.0 + coar) if math.isfinite(coar) and coar >= 0 else 1.0
    c = min(round(c, 3), 0.999)
    tie = 0.0009 * (1.0 - robustness.fraction)
    return (max(size - g, 0) + 0.99 * (c + tie)) / (size + 1)
