"""What ``armbox plan`` writes: the path as CSV and its picture (a stroboscope of the arm).

The CSV has one row per pose of the densified path: ``step``, the relative joint angles
``theta_1_rad .. theta_n_rad`` (rad), the end effector ``ee_x_cm``, ``ee_y_cm`` (cm) and
``mark`` (``t0`` where the end effector passes the gate, ``t1`` where it reaches the target
path's first point, ``t2`` at the last subgoal; empty elsewhere). Units: cm, rad.
"""

from __future__ import annotations

import csv
import textwrap
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from agents.plan.planner import PlanResult
from armbox_gym.core.kernels import fk_kernel
from armbox_gym.scene.model import Scene

__all__ = ["MARKS", "draw_plan", "path_points", "write_path_csv"]

MARKS = ("t0", "t1", "t2")
"""The phase marks, in the order of :attr:`PlanResult.phases`."""

STROBE_POSES = 14
"""About how many poses the picture draws along the path."""


def path_points(scene: Scene, design: Sequence[float], path: np.ndarray) -> np.ndarray:
    """(k, n+1, 2) base, joints and end effector of every row of ``path``, cm."""
    lengths = np.asarray(design, dtype=np.float64)
    out = np.empty((path.shape[0], lengths.size + 1, 2))
    bx, by = float(scene.base[0]), float(scene.base[1])
    for r in range(path.shape[0]):
        fk_kernel(lengths, np.ascontiguousarray(path[r], dtype=np.float64), bx, by, out[r])
    return out


def write_path_csv(
    scene: Scene, design: Sequence[float], result: PlanResult, path: str | Path
) -> Path:
    """Write the path's CSV (module docstring); returns its path."""
    p = Path(path)
    n = len(design)
    pts = path_points(scene, design, result.path)
    marks = {row: name for name, row in zip(MARKS, result.phases, strict=False)}
    with p.open("w", newline="", encoding="utf-8") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(
            ["step", *[f"theta_{i + 1}_rad" for i in range(n)], "ee_x_cm", "ee_y_cm", "mark"]
        )
        for r in range(result.path.shape[0]):
            ee = pts[r, -1]
            w.writerow(
                [r, *[repr(float(v)) for v in result.path[r]], f"{ee[0]:.4f}", f"{ee[1]:.4f}"]
                + [marks.get(r, "")]
            )
    return p


def draw_plan(scene: Scene, design: Sequence[float], result: PlanResult, path: str | Path) -> Path:
    """Draw the plan as a PNG: the scene, the arm along the path, the end effector's path.

    About :data:`STROBE_POSES` poses, light (start) to dark (end), the phases marked, the
    verdict as the title; without a path, the start pose.

    Raises:
        ImportError: without the ``render`` extra (matplotlib).
    """
    from armbox_gym.render.canvas import new_figure, save_figure, set_frame
    from armbox_gym.render.scene_figure import draw_scene
    from armbox_gym.render.trajectory import draw_arm
    from armbox_gym.render.view import scene_points

    fig = new_figure((6.4, 5.8))
    ax = fig.add_subplot()
    draw_scene(scene, ax, poles=False, subgoals=True)
    frame = [scene_points(scene)]
    if result.found:
        pts = path_points(scene, design, result.path)
        k = pts.shape[0]
        rows = sorted(
            set(np.linspace(0, k - 1, STROBE_POSES).round().astype(int)) | set(result.phases)
        )
        for i, r in enumerate(rows):
            shade = 0.25 + 0.75 * i / max(len(rows) - 1, 1)
            draw_arm(ax, pts[r], alpha=shade, lw=1.6, joint_size=3, zorder=3 + i / len(rows))
        ee = pts[:, -1]
        ax.plot(ee[:, 0], ee[:, 1], color="#d62728", lw=1.2, zorder=6, label="end effector")
        for name, r in zip(MARKS, result.phases, strict=False):
            ax.plot(*ee[r], "o", color="#d62728", ms=5, zorder=7)
            ax.annotate(name, ee[r], textcoords="offset points", xytext=(4, 4), fontsize=8)
        frame.append(pts.reshape(-1, 2))
    elif result.start.size:
        pts = path_points(scene, design, result.start[None, :])
        draw_arm(ax, pts[0], alpha=0.8, lw=1.6, joint_size=3)
        frame.append(pts[0])
    set_frame(ax, np.vstack(frame))
    ax.set_title("\n".join(textwrap.wrap(result.verdict, 70)), fontsize=8)
    return save_figure(fig, path)
