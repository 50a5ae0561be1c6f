"""The texts of the figures: outcome names, designs, measures, titles and milestone labels.

Numbers go through :func:`armbox_gym.core.metrics.format_measure`, the one NaN-aware formatter
of measures (``-`` for a measure that was not taken).
"""

from __future__ import annotations

from collections.abc import Sequence

from armbox_gym.core.design_space import format_design
from armbox_gym.core.metrics import format_measure
from armbox_gym.core.types import Evaluation, Outcome
from armbox_gym.scene.model import Scene

__all__ = ["design_text", "measures_text", "milestones", "outcome_label", "trajectory_title"]


def outcome_label(outcome: Outcome) -> str:
    """An outcome as words: ``"minor hit"`` for ``Outcome.MINOR_HIT``."""
    return str(outcome).replace("_", " ")


def design_text(lengths: Sequence[float]) -> str:
    """A design's link lengths with their unit, e.g. ``"(100, 110, 75) cm"``."""
    return format_design(lengths) + " cm"


def measures_text(ev: Evaluation) -> str:
    """The measures S02, R02, COAR02, normalised mean manipulability and DOF on one line."""
    steps = format_measure(ev.steps if ev.completed else None)
    return (
        rf"$S_{{02}}$ = {steps}   "
        rf"$R_{{02}}$ = {format_measure(ev.joint_displacement, unit=' rad')}   "
        rf"$\overline{{COAR}}_{{02}}$ = {format_measure(ev.coar)}   "
        rf"$\hat{{\overline{{w}}}}_{{12}}$ = {format_measure(ev.manipulability)}   "
        f"DOF = {ev.dof}"
    )


def trajectory_title(scene: Scene, ev: Evaluation) -> str:
    """Scene, design and outcome; the measures; why it stopped, if it did not finish."""
    head = f"{scene.name}: design {design_text(ev.lengths)} — {outcome_label(ev.outcome)}"
    if ev.minor_hits and ev.outcome is Outcome.MINOR_HIT:
        head += f" ({ev.minor_hits} mid-link hits)"
    lines = [head, measures_text(ev)]
    if not ev.completed:
        lines.append(f"{ev.message or 'not finished'} (after {ev.steps} steps)")
    return "\n".join(lines)


def milestones(t0: int | None, t1: int | None, t2: int | None) -> list[tuple[int, str]]:
    """(step, label) of t0, t1, t2, with milestones on the same step in one label.

    >>> milestones(3, 7, 7)
    [(3, '$t_0$'), (7, '$t_1$, $t_2$')]
    """
    out: dict[int, list[str]] = {}
    for k, t in enumerate((t0, t1, t2)):
        if t is not None:
            out.setdefault(int(t), []).append(f"$t_{k}$")
    return [(t, ", ".join(names)) for t, names in sorted(out.items())]
