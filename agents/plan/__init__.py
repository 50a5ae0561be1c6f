"""A motion planner's verdict: can this design enter the enclosure and do the task at all?

:func:`plan` (in :mod:`agents.plan.planner`) looks for a collision-free joint-space path with
OMPL from a start outside the opening through the gate (t0) to the target path (t1) and along
it (t2), under the evaluator's rules (:mod:`agents.plan.validity`). It answers "path found",
"no path found in N s / M samples", or "impossible" with a proof. Units: cm, rad.
"""

from agents.plan.planner import CHECK_STEP, PLANNERS, PlanResult, plan

__all__ = ["CHECK_STEP", "PLANNERS", "PlanResult", "plan"]
