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

__all__ = [
    "design_text",
    "math_safe",
    "measures_text",
    "milestones",
    "outcome_label",
    "plain_text",
    "trajectory_title",
]


def plain_text(text: str) -> str:
    """User text (a scene's or a primitive's name) as one printable line for a picture.

    Characters that cannot be drawn on a line (NUL, newline, other controls) become U+FFFD.
    Draw the result with ``parse_math=False`` so a ``$`` in it is just a dollar sign;
    :func:`math_safe` is for text drawn together with mathtext.
    """
    return "".join(ch if ch.isprintable() else "\ufffd" for ch in text)


def math_safe(text: str) -> str:
    r"""User text to put in a string that also holds mathtext (``$S_{02}$``): shown literally.

    Every ``$`` is escaped (``\$``, matplotlib's literal dollar), so ``$\frac{1}{$`` in a name is
    drawn as typed instead of being parsed (and failing) as mathtext.

    >>> math_safe("a$b")
    'a\\$b'
    """
    return plain_text(text).replace("$", r"\$")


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
    name = math_safe(scene.name)
    head = f"{name}: design {design_text(ev.lengths)} — {outcome_label(ev.outcome)}"
    if ev.minor_hits and ev.outcome is Outcome.MINOR_HIT:
        head += f" ({ev.minor_hits} mid-link hits)"
    lines = [head, measures_text(ev)]
    if not ev.completed:
        lines.append(f"{math_safe(ev.message or 'not finished')} (after {ev.steps} steps)")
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
