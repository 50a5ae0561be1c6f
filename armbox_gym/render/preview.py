"""A scene's preview before its set-up: the enclosure, with no arm and no test trajectory.

``armbox show`` draws this for a scene file that gives no start pose yet (a new enclosure, or
one from ``armbox generate``): the walls, the repelling fields, the gate, the target path and
its subgoals, the base and the attractive poles, each primitive named, under a caption that
says there is no start pose and what the design must reach. Units: cm on both axes.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from armbox_gym.render.canvas import new_figure, save_figure, set_frame
from armbox_gym.render.captions import design_text, plain_text
from armbox_gym.render.scene_figure import draw_scene
from armbox_gym.render.style import ARM
from armbox_gym.render.trajectory import draw_arm
from armbox_gym.render.view import initial_points, scene_points
from armbox_gym.scene.model import Scene

__all__ = ["draw_preview", "preview_caption"]


def preview_caption(
    scene: Scene, design: Sequence[float] | None = None, *, start_pose: bool = False
) -> str:
    """The preview's caption: the scene, its start pose (or none yet), the design and its reach.

    Args:
        scene: the scene.
        design: the design to name, cm (default the scene's initial design).
        start_pose: whether the scene's file gives a start pose (drawn) or not.

    >>> from armbox_gym.scene.library import load_scene
    >>> preview_caption(load_scene("figure7")).splitlines()[0]
    'figure7: preview, no start pose yet (armbox setup searches one)'
    """
    lengths = tuple(scene.initial_design if design is None else design)
    gate = scene.gate
    width = "no gate" if gate is None else f"gate {float(np.hypot(*(gate[1] - gate[0]))):.1f} cm"
    pose = "the file's start pose drawn" if start_pose else "no start pose yet"
    return (
        f"{plain_text(scene.name)}: preview, {pose}"
        + ("" if start_pose else " (armbox setup searches one)")
        + f"\ndesign {design_text(lengths)}, {sum(lengths):g} cm in all\n"
        f"farthest pole or target point {scene.reach_required():.1f} cm from the base; {width}; "
        f"{len(scene.route)} pole(s), {len(scene.target.subgoals())} subgoals"
    )


def draw_preview(
    scene: Scene,
    path: str | Path,
    design: Sequence[float] | None = None,
    *,
    start_pose: bool = False,
) -> Path:
    """Save a PNG of the scene: walls, fields, gate, target, base, poles, names; no trajectory.

    Args:
        scene: the scene.
        path: where to write the PNG.
        design: the design the caption names, cm (default the scene's initial design).
        start_pose: draw the scene's start pose of the design too (when its file gives one).

    Returns:
        The PNG's path.
    """
    pts = scene_points(scene)
    if start_pose:
        arm = initial_points(scene, design)
        pts = np.vstack([pts, arm])
    span = pts.max(axis=0) - pts.min(axis=0) + 1.0
    aspect = float(np.clip(span[1] / span[0], 0.4, 2.0))
    fig = new_figure((7.5, float(np.clip(6.5 * aspect + 1.4, 4.0, 10.0))))
    ax = fig.add_subplot()
    draw_scene(scene, ax, labels=True)
    if start_pose:
        draw_arm(ax, arm, color=ARM, lw=2.2, zorder=6)
        set_frame(ax, pts)
    fig.suptitle(
        preview_caption(scene, design, start_pose=start_pose),
        fontsize=9,
        x=0.01,
        ha="left",
        parse_math=False,
    )  # fmt: skip  (a scene's name is plain text)
    return save_figure(fig, path)
