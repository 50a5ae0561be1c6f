"""The set-up starts from the plan (issue 24): the motion planner's verdict before the search.

Before its Optuna loop, :func:`~agents.setup.run.setup_scene` asks the OMPL planner
(:func:`agents.plan.plan`, the ``plan`` extra) once for a collision-free path of the design
from outside the opening through the gate to t1 and along the target path. Three answers:

* **a path**: the diagnosis says the controller, not the geometry, is the blocker. With
  ``route="plan"`` (``--route plan``) attractive poles along its end effector's way in
  (:func:`agents.plan.route.planned_poles`, at a searched spacing) are the route and its start
  pose a choice of the searched pose (``start = "plan"``); the first trial is both, with the
  scene's fields. The poles are task-space points, so the written scene stays usable by the
  search's other designs. ``route="auto"`` takes the same route when the path is
  *followable*: planned with a clearance margin beyond the evaluator's rules from a clear coil
  the controller can leave (``margin``, ``start``). A path that hugs the walls (the plain
  plan, clearance about 0 cm) draws the controller into them: measured on eight enclosures
  (README, "Your own enclosure") its poles lost to the others everywhere, so ``auto`` keeps
  its own routes then; with the margin they won on the generated scenes (README).
* **a proof that no path exists** (a subgoal out of reach, the base on a wall): the set-up
  stops with the proof, since no setting of the controller can help.
* **no path in the budget**: the set-up runs as without a plan, and its report and diagnosis
  quote the planner's "no path found in N s / M samples" (the geometry may be the blocker,
  not proven).

Without ``ompl`` installed the set-up runs as before and says so once. Units: cm, rad, s.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from agents.plan.planner import PlanResult
from armbox_gym.core.types import Design, FloatArray
from armbox_gym.scene.model import Scene

__all__ = ["PLAN_HINT", "PLAN_SAMPLES", "PLAN_TIME", "PlanStep", "plan_budget", "run_plan"]

PLAN_TIME = 10.0
"""Most seconds the planner gets by default (and at most a third of a set-up's time limit)."""

PLAN_SAMPLES = 20_000
"""The planner's sample budget for a set-up with a trial budget and no time limit (so that the
same seed gives the same set-up on any machine); it stops at :data:`PLAN_CAP` s regardless."""

PLAN_CAP = 120.0
"""Most seconds the planner runs under a sample budget, s."""

PLAN_HINT = "pip install 'armbox[plan]'"
"""How to install the planner."""


@dataclass(frozen=True)
class PlanStep:
    """What the planner said before the search.

    Attributes:
        result: the planner's :class:`~agents.plan.PlanResult`, or None if it did not run.
        line: one line for the report: the verdict, or why the planner did not run.
        followable: the path was planned with the margin (or the start) asked for: one the
            controller can follow, whose poles ``route="auto"`` takes.
    """

    result: PlanResult | None
    line: str
    followable: bool = False


def plan_budget(
    time_limit: float | None, given: float | None, samples: int | None
) -> tuple[float, int | None]:
    """The planner's (seconds, samples) budget.

    ``given`` seconds if given; else under a set-up time limit min(10 s, a third of it); else
    (a trial budget) :data:`PLAN_SAMPLES` samples within :data:`PLAN_CAP` s, deterministic.
    ``samples`` (if given) replaces the sample budget.
    """
    if given is not None:
        return float(given), samples
    if samples is not None:
        return PLAN_CAP, samples
    if time_limit is None:
        return PLAN_CAP, PLAN_SAMPLES
    return min(PLAN_TIME, time_limit / 3.0), None


def run_plan(
    scene: Scene,
    design: Design,
    *,
    seed: int,
    time_limit: float,
    max_samples: int | None,
    margin: float = 0.0,
    start: Sequence[float] | FloatArray | None = None,
    plain: bool = True,
) -> PlanStep:
    """Plan ``design`` in ``scene`` (module docstring); None result without ``ompl``.

    With a margin or a start (a path to follow), when no such path is found in the budget the
    plain plan (the scene's start, no margin) is asked for once more, with the same budget:
    its verdict is the geometry's, and a path found so is not ``followable``.

    Args:
        scene: the scene, its design already ``design``.
        design: link lengths, cm.
        seed: the planner's seed (the set-up's).
        time_limit: the planner's budget, s.
        max_samples: a deterministic budget of checked poses, or None (time only).
        margin: clearance the path keeps beyond the evaluator's rules, cm (a path the
            controller can follow keeps away from the walls).
        start: the path's start pose, rad (a pose the controller can leave), or None (the
            scene's, else sampled).
        plain: ask the plain plan when no followable one is found (False: a path to follow
            is all that is wanted; then no verdict, the result None and the line saying so).
    """
    try:
        from agents.plan import plan

        try:
            result = plan(
                scene, design, time_limit=time_limit, seed=seed, max_samples=max_samples,
                margin=margin, start=None if start is None else [float(v) for v in start],
            )  # fmt: skip
        except ValueError:
            if start is None:
                raise
            # the start is not valid under the planner's margin: its own start instead
            result = plan(
                scene, design, time_limit=time_limit, seed=seed, max_samples=max_samples,
                margin=margin,
            )  # fmt: skip
        follow = margin > 0.0 or start is not None
        if follow and not result.found and not plain:
            return PlanStep(None, f"no path to follow ({result.verdict}); no plain plan asked")
        if follow and not result.found:
            # no followable plan (a proof under the margin may be the margin's): the plain one
            geometry = plan(
                scene, design, time_limit=time_limit, seed=seed, max_samples=max_samples
            )  # fmt: skip
            return PlanStep(geometry, geometry.verdict, followable=False)
    except ImportError:
        return PlanStep(None, f"not installed, so the set-up runs without a plan ({PLAN_HINT})")
    return PlanStep(result, result.verdict, followable=follow and result.found)
