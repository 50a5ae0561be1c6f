"""Several designs side by side as small stroboscopes (paper Figs. 15-16).

Units: cm on both axes of every panel.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from armbox_gym.core.metrics import format_measure
from armbox_gym.core.types import Evaluation, Outcome
from armbox_gym.render.canvas import new_figure, save_figure
from armbox_gym.render.captions import design_text, outcome_label, plain_text
from armbox_gym.render.style import (
    ARM_CMAP,
    BASE,
    FIELD,
    FRAME,
    GATE,
    OUTCOME_COLORS,
    PATH,
    TARGET,
    TARGET_ALPHA,
    TEXT,
    WALL,
)
from armbox_gym.render.trajectory import draw_stroboscope
from armbox_gym.render.view import scene_aspect
from armbox_gym.scene.model import Scene

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["GALLERY_POSES", "draw_gallery"]

GALLERY_POSES = 9
"""About how many poses each gallery panel shows."""


def draw_gallery(
    scene: Scene,
    evaluations: Sequence[Evaluation],
    path: str | Path,
    *,
    columns: int = 4,
    titles: Sequence[str] | None = None,
    scores: Sequence[float] | None = None,
) -> Path:
    """Save a grid of small stroboscopes of several designs (paper Figs. 15-16).

    Args:
        scene: the scene all designs ran in.
        evaluations: the designs' evaluations (recorded trajectories, ideally).
        path: where to write the PNG.
        columns: panels per row.
        titles: one title per panel (default: the number, the lengths and, if ``scores`` is
            given, P).
        scores: performance score P per design (eq. 25), shown in the default titles.

    Returns:
        The PNG's path.

    Raises:
        ValueError: if ``titles`` or ``scores`` do not match ``evaluations`` in length, or
            ``columns`` < 1.
    """
    n = len(evaluations)
    if columns < 1:
        raise ValueError(f"columns must be >= 1, got {columns}")
    for what, seq in (("titles", titles), ("scores", scores)):
        if seq is not None and len(seq) != n:
            raise ValueError(f"{what} has {len(seq)} entries for {n} evaluations")
    cols = max(1, min(columns, n))
    rows = max(1, math.ceil(n / cols))
    fig = new_figure((3.3 * cols, (3.3 * scene_aspect(scene) + 0.6) * rows + 0.4))
    for k in range(rows * cols):
        ax = fig.add_subplot(rows, cols, k + 1)
        if k >= n:
            ax.set_axis_off()
            continue
        ev = evaluations[k]
        draw_stroboscope(ax, scene, ev, poses=GALLERY_POSES, compact=True)
        if titles is not None:
            title = titles[k]
        else:
            title = f"{k + 1}. {design_text(ev.lengths)}"
            if scores is not None:
                title += f"\nP = {format_measure(float(scores[k]))}"
            if not ev.completed:
                title += ("\n" if scores is None else "  ") + outcome_label(ev.outcome)
        ax.set_title(
            title, fontsize=8, color=OUTCOME_COLORS[ev.outcome] if not ev.completed else TEXT
        )
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_xlabel("")
        ax.set_ylabel("")
        for side in ax.spines.values():
            side.set_color(FRAME)
    head = f"{plain_text(scene.name)}: {n} designs"
    if scores is not None:
        head += "; P is the selection score of eq. (25): lower P is better"
    fig.suptitle(head, fontsize=11, x=0.01, ha="left", parse_math=False)
    _legend(fig)
    return save_figure(fig, path)


def _legend(fig: Figure) -> None:
    """What the marks of every panel mean, once, below the panels."""
    from matplotlib.colors import to_rgba
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    mid = _arm_color(0.65)
    handles = [
        Line2D(
            [], [], color=mid, lw=1.6, marker="o", ms=3, label="arm, light (start) to dark (end)"
        ),
        Line2D([], [], color=PATH, lw=1.0, label="end-effector path"),
        Line2D([], [], color=WALL, lw=3.0, label="walls"),
        Patch(fc=to_rgba(FIELD, 0.35), ec="none", label="repelling field (darker: stronger)"),
        Patch(fc=to_rgba(TARGET, TARGET_ALPHA), ec=TARGET, label="target workspace"),
        Line2D([], [], color=TARGET, ls=":", marker="o", ms=2, label="target path, subgoals"),
        Line2D([], [], ls=(0, (5, 3)), color=GATE, lw=1.3, label="opening (gate)"),
        Line2D([], [], ls="", marker="s", ms=6, mfc=BASE, mec=WALL, label="base"),
        Line2D(
            [],
            [],
            ls="",
            marker="X",
            ms=6,
            mfc=OUTCOME_COLORS[Outcome.CRASH],
            mec="white",
            label="crash",
        ),
    ]
    fig.legend(handles=handles, loc="outside lower center", ncols=4, fontsize=7, frameon=False)


def _arm_color(u: float) -> tuple[float, float, float, float]:
    """The arm's colour at ``u`` in [0, 1] of its fade (as :func:`draw_stroboscope` draws it)."""
    from matplotlib import colormaps

    return tuple(colormaps[ARM_CMAP](0.35 + 0.6 * u))  # type: ignore[return-value]
