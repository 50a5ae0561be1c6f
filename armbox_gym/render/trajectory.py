"""A design performing its test trajectory: poses, stroboscopes and the two-panel summary.

What the paper draws in Figs. 10a, 12c and 16: the arm drawn at regular steps over the scene,
fading from light (start) to dark (end), the end-effector path with t0, t1 and t2, crashes
marked; and Fig. 10 as a whole (:func:`draw_evaluation`: the stroboscope beside the COAR plot).

Units: cm on both axes.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from armbox_gym.core.types import Evaluation, FloatArray, Outcome
from armbox_gym.render.canvas import new_figure, save_figure, set_frame
from armbox_gym.render.captions import math_safe, milestones, outcome_label, trajectory_title
from armbox_gym.render.coar import plot_coar
from armbox_gym.render.scene_figure import draw_scene
from armbox_gym.render.style import ARM, ARM_CMAP, OA_POINT, OUTCOME_COLORS, PATH, WHITE
from armbox_gym.render.view import initial_points, scene_aspect, scene_points
from armbox_gym.scene.model import Scene

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

__all__ = [
    "DEFAULT_POSES",
    "draw_arm",
    "draw_badge",
    "draw_evaluation",
    "draw_stroboscope",
    "draw_trajectory",
]

DEFAULT_POSES = 15
"""About how many poses a stroboscope shows."""


def draw_arm(ax: Axes, points: FloatArray, **style: Any) -> list[Any]:
    """Draw one pose of an arm: links, joints, obstacle-avoidance points, end effector.

    The obstacle-avoidance points are the joints from the third on (``points[2:-1]``, paper
    section 2); they are drawn as filled orange dots, the other joints as white ones.

    Args:
        ax: the axes.
        points: (n+1, 2) base, joints and end effector, cm.
        **style: ``color`` (links), ``lw``, ``alpha``, ``zorder``, ``joint_size`` (marker size,
            points; 0 hides joints), ``oa_color``, ``ls`` (link line style).

    Returns:
        The artists drawn.
    """
    pts = np.asarray(points, dtype=np.float64)
    color = style.get("color", ARM)
    lw = style.get("lw", 2.4)
    alpha = style.get("alpha", 1.0)
    z = style.get("zorder", 6)
    ms = style.get("joint_size", 5.0)
    oa = style.get("oa_color", OA_POINT)
    out: list[Any] = ax.plot(
        pts[:, 0],
        pts[:, 1],
        color=color,
        lw=lw,
        alpha=alpha,
        ls=style.get("ls", "-"),
        solid_capstyle="round",
        solid_joinstyle="round",
        zorder=z,
    )
    if ms > 0:
        out += ax.plot(
            pts[1:2, 0], pts[1:2, 1], "o", ms=ms, mfc=WHITE, mec=color, alpha=alpha, zorder=z
        )
        if len(pts) > 3:
            out += ax.plot(
                pts[2:-1, 0],
                pts[2:-1, 1],
                "o",
                ms=ms,
                mfc=oa,
                mec=color,
                mew=0.8,
                alpha=alpha,
                zorder=z,
            )
        out += ax.plot(
            pts[-1:, 0], pts[-1:, 1], "o", ms=0.7 * ms, mfc=color, mec=color, alpha=alpha, zorder=z
        )
    return out


def _pose_indices(n_points: int, every: int | None, poses: int) -> np.ndarray:
    """Steps to draw: every ``every``-th (default: about ``poses`` in all), and the last."""
    every = max(1, round((n_points - 1) / (poses - 1))) if every is None else max(1, int(every))
    idx = np.arange(0, n_points, every)
    if idx[-1] != n_points - 1:
        idx = np.append(idx, n_points - 1)
    return idx


def _event_point(points: FloatArray, step: int, detail: str) -> FloatArray:
    """Where an event happened: the crashing joint ("joint k" is points[k-1]) or the EE."""
    pose = points[min(step, len(points) - 1)]
    m = re.match(r"joint (\d+)", detail)
    if m is not None and 1 <= int(m.group(1)) <= len(pose):
        return pose[int(m.group(1)) - 1]
    return pose[-1]


def draw_stroboscope(
    ax: Axes,
    scene: Scene,
    ev: Evaluation,
    *,
    every: int | None = None,
    poses: int = DEFAULT_POSES,
    compact: bool = False,
) -> None:
    """The scene and the arm drawn at regular steps, fading from light (start) to dark (end).

    Args:
        ax: the axes.
        scene: the scene the evaluation ran in.
        ev: the evaluation; without a recorded trajectory its initial pose is drawn.
        every: steps between drawn poses (default: about ``poses`` poses in all).
        poses: about how many poses to draw when ``every`` is not given.
        compact: thinner lines, no poles and no milestone labels (for small gallery panels).
    """
    from matplotlib import colormaps

    draw_scene(scene, ax, subgoals=True, poles=not compact)
    tr = ev.trajectory
    frame = [scene_points(scene)]
    if tr is None or len(tr.points) == 0:
        pts = initial_points(scene, ev.lengths)
        draw_arm(ax, pts, color=ARM, lw=1.8 if compact else 2.4)
        frame.append(pts)
        set_frame(ax, np.vstack(frame))
        return
    cmap = colormaps[ARM_CMAP]
    idx = _pose_indices(len(tr.points), every, poses)
    last = len(idx) - 1
    for j, i in enumerate(idx):
        u = j / last if last else 1.0
        final = j == last
        draw_arm(
            ax,
            tr.points[i],
            color=cmap(0.35 + 0.6 * u),
            lw=(1.6 if compact else 2.6) if final else (0.9 if compact else 1.5),
            alpha=1.0 if final else 0.45 + 0.45 * u,
            joint_size=(3.0 if compact else 4.5) if final else (0.0 if compact else 2.6),
            zorder=6 + u,
        )
    ee = tr.points[:, -1]
    ax.plot(ee[:, 0], ee[:, 1], color=PATH, lw=0.9 if compact else 1.2, zorder=7.5)
    crash = OUTCOME_COLORS[Outcome.CRASH]
    for step, kind, detail in tr.events:
        if kind == "crash":
            p = _event_point(tr.points, step, detail)
            ms = 6 if compact else 9
            ax.plot(p[0], p[1], "X", ms=ms, mfc=crash, mec=WHITE, zorder=9)
    if not compact:
        for step, names in milestones(ev.t0, ev.t1, ev.t2):
            p = tr.points[min(step, len(tr.points) - 1), -1]
            ax.plot(p[0], p[1], "D", ms=4.5, mfc=WHITE, mec=PATH, mew=1.2, zorder=8)
            ax.annotate(
                names,
                xy=(p[0], p[1]),
                xytext=(5, 5),
                textcoords="offset points",
                fontsize=8,
                color=PATH,
                zorder=10,
            )
    frame.append(tr.points.reshape(-1, 2))
    set_frame(ax, np.vstack(frame))


def draw_badge(ax: Axes, ev: Evaluation, fontsize: float = 8) -> None:
    """The outcome in a badge of its colour, in the axes' top-left corner."""
    ax.text(
        0.015,
        0.985,
        outcome_label(ev.outcome),
        transform=ax.transAxes,
        ha="left",
        va="top",
        fontsize=fontsize,
        color=WHITE,
        fontweight="bold",
        bbox={"boxstyle": "round,pad=0.3", "fc": OUTCOME_COLORS[ev.outcome], "ec": "none"},
        zorder=20,
    )


def draw_trajectory(
    scene: Scene,
    evaluation: Evaluation,
    path: str | Path | None = None,
    *,
    every: int | None = None,
    ax: Axes | None = None,
) -> Path | Figure:
    """Draw a test trajectory as the paper's stroboscope (Figs. 10a, 12c, 16).

    The arm is drawn every ``every`` steps, fading from light (start) to dark blue (the last
    pose), over the scene; the end-effector path is magenta with t0, t1 and t2 marked, and a
    crash is marked with a red cross at the offending point. The title gives the design, the
    outcome and the measures S02, R02, COAR02, the normalised manipulability and DOF. Without a
    recorded trajectory (``record=False``, or an unreachable design) the initial pose is drawn.

    Args:
        scene: the scene the evaluation ran in.
        evaluation: the evaluation (``evaluate_design(..., record=True)``).
        path: save a PNG here and return the path; else return the figure.
        every: steps between drawn poses (default: about 15 poses in all).
        ax: draw on these axes instead (then ``path`` saves their figure).

    Returns:
        The PNG's path if ``path`` was given, else the figure.
    """
    fig = new_figure((7.4, 7.4 * scene_aspect(scene) + 1.4)) if ax is None else ax.figure
    if ax is None:
        ax = fig.add_subplot()
    draw_stroboscope(ax, scene, evaluation, every=every)
    draw_badge(ax, evaluation)
    ax.set_title(trajectory_title(scene, evaluation), fontsize=9, loc="left")
    if path is None:
        return fig  # type: ignore[return-value]
    return save_figure(fig, path)  # type: ignore[arg-type]


def draw_evaluation(
    scene: Scene, evaluation: Evaluation, path: str | Path, *, heading: str | None = None
) -> Path:
    """Save a two-panel PNG: (a) the stroboscope, (b) COAR per step (paper Fig. 10).

    This is what ``armbox show`` writes. Works for every outcome, with or without a recorded
    trajectory.

    Args:
        scene: the scene the evaluation ran in.
        evaluation: the evaluation.
        path: where to write the PNG.
        heading: a first title line above the trajectory's own (``armbox setup``: the
            set-up's outcome, which a nominal success may not be), or None.

    Returns:
        The PNG's path.
    """
    fig = new_figure((13.0, float(np.clip(7.0 * scene_aspect(scene) + 1.8, 5.0, 9.0))))
    grid = fig.add_gridspec(1, 2, width_ratios=(1.25, 1.0))
    ax_a = fig.add_subplot(grid[0, 0])
    ax_b = fig.add_subplot(grid[0, 1])
    draw_stroboscope(ax_a, scene, evaluation)
    draw_badge(ax_a, evaluation)
    ax_a.set_title("(a) test trajectory", fontsize=9, loc="left")
    plot_coar(evaluation, ax=ax_b)
    ax_b.set_title("(b) consumption of available redundancy", fontsize=9, loc="left")
    title = trajectory_title(scene, evaluation)
    if heading:
        title = f"{math_safe(heading)}\n{title}"
    fig.suptitle(title, fontsize=10, x=0.01, ha="left")
    return save_figure(fig, path)
