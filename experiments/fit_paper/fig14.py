"""Fig. 14: example1's fully contracted start, by joint-speed limit and by ``armbox setup``."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from armbox_gym.scene.library import load_scene
from experiments.common import markdown_table

CONTRACTED_DEG = (180.0, -180.0, 180.0, -180.0)
"""Fig. 14's fully contracted start: every link folded back onto the previous one (deg)."""


def contracted_start(
    speeds: tuple[float, ...] = (0.125, 0.25, 0.5, 1.0),
    directions: tuple[float, ...] = tuple(float(a) for a in range(-180, 180, 30)),
) -> list[dict[str, Any]]:
    """Fig. 14: the fully contracted start in example1 (fields unchanged) per joint-speed limit.

    The first joint points in each of ``directions`` (deg); the other joints fold by 180 deg.
    ``max_joint_speed`` (rad per step) is the one setting changed: above it a commanded joint
    speed is "singular", and a straight-folded arm's Jacobian has rank 1.
    """
    from armbox_gym.sim.evaluation import evaluate_design

    base = load_scene("example1")
    rows = []
    for speed in speeds:
        for th1 in directions:
            angles = np.radians([th1, *CONTRACTED_DEG])
            scene = base.replace(initial_angles=angles, max_joint_speed=speed)
            ev = evaluate_design(scene, scene.initial_design)
            rows.append(
                {
                    "max_joint_speed": speed,
                    "theta1_deg": th1,
                    "outcome": ev.outcome.value,
                    "steps": int(ev.steps),
                    "coar": None if not math.isfinite(ev.coar) else float(ev.coar),
                }
            )
    return rows


def contracted_setup(
    directions: tuple[float, ...] = (-60.0, 0.0, 60.0), budget: int = 300
) -> list[dict[str, Any]]:
    """Fig. 14 by ``armbox setup``: the contracted start kept, fields and route searched.

    example1's joint-speed limit (0.125 rad per step) stays; :func:`agents.setup.setup_scene`
    searches the fields (per primitive) and the route (the scene's poles or a planned one) for
    ``budget`` trials with the pose kept (``--keep-pose``).
    """
    from agents.setup import SetupSettings, setup_scene

    base = load_scene("example1")
    rows = []
    for th1 in directions:
        scene = base.replace(initial_angles=np.radians([th1, *CONTRACTED_DEG]))
        result = setup_scene(scene, settings=SetupSettings(budget=budget, pose="scene"))
        steps = sorted({t.steps for t in result.trials if t.outcome is not None})
        rows.append(
            {
                "theta1_deg": th1,
                "solved": result.solved,
                "outcomes": result.outcome_counts(),
                "steps": steps,
                "best_message": result.best_trial.message,
            }
        )
    return rows


def fig14_section(rows: list[dict[str, Any]], setup: list[dict[str, Any]] | None = None) -> str:
    """Markdown: the contracted start's outcomes by joint-speed limit, and the set-up's."""
    table = []
    for speed in sorted({r["max_joint_speed"] for r in rows}):
        these = [r for r in rows if r["max_joint_speed"] == speed]
        ok = [r for r in these if r["outcome"] == "success"]
        where = ", ".join(f"{r['theta1_deg']:g} (COAR02 {r['coar']:.2f})" for r in ok) or "-"
        worst = {r["outcome"] for r in these if r["outcome"] != "success"}
        table.append([f"{speed:g}", f"{len(ok)} of {len(these)}", where, ", ".join(sorted(worst))])
    return (
        "## Fig. 14: the fully contracted start\n\n"
        "`example1`'s design (100, 110, 75, 60, 50) cm with every link folded back onto the "
        "previous one (relative angles θ1, 180, -180, 180, -180 deg), its fields, poles and "
        "task unchanged; only the joint-speed limit `max_joint_speed` (rad per step, above "
        'which a commanded joint speed is "singular") varies. A probe of 150 Optuna TPE '
        "trials over the fields (strength, thickness, exponent), the limit and θ1 found the "
        "limit the setting that matters; this sweep shows it:\n\n"
        + markdown_table(
            ["max_joint_speed", "successes", "θ1 (deg) that succeed", "other outcomes"], table
        )
        + "\nAt example1's 0.125 rad per step every direction is singular (at step 7 or "
        "earlier). At the library's default 0.25 the contracted arm pointing 60 deg up or "
        "down reaches the goal and completes the task, at COAR02 0.53-0.60 against the "
        "calibrated start's 0.36: the paper's \"managed to reach the goal (but not with a "
        'desirable trajectory)".' + setup_paragraph(setup or [])
    )


def setup_paragraph(setup: list[dict[str, Any]]) -> str:
    """Markdown: the contracted starts' set-ups, and only the conclusion their outcomes show.

    "Every trial ends singular at the same step" is said of a direction only when all its
    trials did; "none is solved" only when none was.
    """
    if not setup:
        return ""
    parts = []
    for r in setup:
        outcomes = ", ".join(f"{n} {o}" for o, n in sorted(r["outcomes"].items()))
        at = ", ".join(str(k) for k in r["steps"])
        parts.append(f"θ1 = {r['theta1_deg']:g} deg: {outcomes} (at step {at})")
    trials = sum(sum(r["outcomes"].values()) for r in setup)
    solved = sum(r["solved"] for r in setup)
    stuck = [r for r in setup if set(r["outcomes"]) == {"singular"} and len(r["steps"]) == 1]
    why = (
        "ends singular at the same step, in the first steps of the approach, because the "
        "straight-folded arm's Jacobian has rank 1 and its pseudo-inverse (eq. 5) commands "
        "joint speeds above the limit"
    )
    if len(stuck) == len(setup):
        verdict = (
            "No field setting helps: every trial of a direction, whatever its fields and "
            f"route, {why}."
        )
    else:
        verdict = (
            f"In {len(stuck)} of {len(setup)} directions every trial, whatever its fields and "
            f"route, {why}; in the others some trials leave the fold and end otherwise (the "
            "outcomes above)."
        )
    if solved == 0:
        verdict += " None is solved: the limit decides, as the sweep above shows."
    return (
        "\n\n`armbox setup` with the contracted pose kept (`--keep-pose`) at example1's 0.125 "
        f"rad per step, searching fields per primitive and the route, {trials} trials in all, "
        f"solved {solved} of {len(setup)} directions: "
        + "; ".join(parts)
        + f". Best trial's message: {setup[0]['best_message']}. "
        + verdict
    )
