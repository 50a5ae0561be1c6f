"""Consumption of available redundancy per step (eq. 22) as a plot (paper Fig. 10b).

Units: steps on the time axis, COAR (dimensionless) on the other.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from armbox_gym.core.metrics import format_measure
from armbox_gym.core.types import Evaluation, Outcome
from armbox_gym.render.canvas import new_figure, save_figure
from armbox_gym.render.captions import milestones, outcome_label
from armbox_gym.render.style import ARM, MEAN_LINE, MUTED_TEXT, OUTCOME_COLORS, PATH, SPAN, TARGET

if TYPE_CHECKING:
    from matplotlib.axes import Axes

__all__ = ["plot_coar"]


def plot_coar(
    evaluation: Evaluation, path: str | Path | None = None, ax: Axes | None = None
) -> Path | Axes:
    """Plot COAR per step (eq. 22) with t0, t1 and t2 marked (paper Fig. 10b).

    The span t0..t1 (in the enclosure, approaching) is shaded grey and t1..t2 (in the target
    workspace) green; the mean COAR02 (eq. 26) is a dotted line.

    Args:
        evaluation: the evaluation (with a recorded trajectory, else the plot says so).
        path: save a PNG here and return the path; else return the axes.
        ax: axes to draw on (default: a new figure's).

    Returns:
        The PNG's path if ``path`` was given, else the axes.
    """
    if ax is None:
        ax = new_figure((7.0, 3.6)).add_subplot()
    tr = evaluation.trajectory
    ax.set_xlabel("step")
    ax.set_ylabel("COAR")
    ax.set_title("consumption of available redundancy per step", fontsize=9, loc="left")
    ax.tick_params(labelsize=8)
    if tr is None or len(tr.coar) == 0:
        ax.text(
            0.5,
            0.5,
            f"no trajectory recorded\n({outcome_label(evaluation.outcome)}"
            + (f": {evaluation.message})" if evaluation.message else ")"),
            transform=ax.transAxes,
            ha="center",
            va="center",
            fontsize=9,
            color=MUTED_TEXT,
        )
        ax.set_xlim(0, 1)
        ax.set_ylim(0, 1)
        ax.set_xticks([])
        ax.set_yticks([])
    else:
        coar = np.asarray(tr.coar, dtype=np.float64)
        steps = np.arange(1, len(coar) + 1)
        t0, t1, t2 = evaluation.t0, evaluation.t1, evaluation.t2
        end = len(coar)
        if t0 is not None:
            ax.axvspan(t0, t1 if t1 is not None else end, color=SPAN, alpha=0.15, lw=0)
        if t1 is not None:
            ax.axvspan(t1, t2 if t2 is not None else end, color=TARGET, alpha=0.12, lw=0)
        ax.plot(steps, coar, color=ARM, lw=1.2)
        finite = coar[np.isfinite(coar)]
        top = max(1.0, 1.08 * float(finite.max())) if finite.size else 1.0
        ax.set_ylim(0.0, top)
        ax.set_xlim(0, max(end, 1))
        for t, names in milestones(t0, t1, t2):
            ax.axvline(t, color=PATH, ls="--", lw=1.0)
            right = t > 0.9 * end
            label = f"{names} " if right else f" {names}"
            ha = "right" if right else "left"
            ax.text(t, top, label, va="top", ha=ha, fontsize=9, color=PATH)
        crash = OUTCOME_COLORS[Outcome.CRASH]
        for step, kind, _ in tr.events:
            if kind == "crash":
                ax.axvline(step, color=crash, lw=1.4)
                ax.text(
                    step,
                    0.5 * top,
                    "crash ",
                    color=crash,
                    fontsize=8,
                    rotation=90,
                    ha="right",
                    va="center",
                )
        if math.isfinite(evaluation.coar):
            ax.axhline(evaluation.coar, color=MEAN_LINE, ls=":", lw=1.0)
            ax.text(
                0.995,
                evaluation.coar,
                rf"$\overline{{COAR}}_{{02}}$ = {format_measure(evaluation.coar)}",
                transform=ax.get_yaxis_transform(),
                ha="right",
                va="bottom",
                fontsize=8,
                color=MEAN_LINE,
            )
        ax.grid(alpha=0.25)
    if path is None:
        return ax
    return save_figure(ax.figure, path)  # type: ignore[arg-type]
