"""The enclosure as a matplotlib figure (paper Figs. 8-9): walls, fields, poles, target, base.

Units: cm on both axes.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from armbox_gym.render.canvas import new_figure, set_frame
from armbox_gym.render.captions import plain_text
from armbox_gym.render.shading import field_grid, field_intensity, field_rgba
from armbox_gym.render.style import (
    BASE,
    FIELD,
    GATE,
    POLE,
    TARGET,
    TARGET_ALPHA,
    WALL,
    WHITE,
    rgb01,
)
from armbox_gym.render.view import scene_points
from armbox_gym.scene.model import Scene

if TYPE_CHECKING:
    from matplotlib.axes import Axes

__all__ = ["draw_scene"]


def draw_scene(
    scene: Scene,
    ax: Axes | None = None,
    *,
    fields: bool = True,
    poles: bool = True,
    subgoals: bool = True,
    labels: bool = False,
) -> Axes:
    """Draw an enclosure (paper Figs. 8-9): walls, repelling fields, poles, gate, target, base.

    Args:
        scene: the scene.
        ax: axes to draw on (default: a new figure's).
        fields: shade the repelling fields, darker where the repelling speed is higher (eq. 24).
        poles: mark the attractive poles, numbered in route order.
        subgoals: mark the target workspace's subgoals.
        labels: name the primitives, the base and the target workspace.

    Returns:
        The axes (equal aspect, cm).
    """
    if ax is None:
        ax = new_figure((6.4, 5.6)).add_subplot()
    from matplotlib.patches import Polygon

    if fields:
        _draw_fields(ax, scene)
    region = scene.target.region
    ax.add_patch(
        Polygon(region, closed=True, fc=(*rgb01(TARGET), TARGET_ALPHA), ec=TARGET, lw=0.9, zorder=2)
    )
    ax.add_patch(
        Polygon(region, closed=True, fill=False, hatch="////", ec=(*rgb01(TARGET), 0.45), lw=0.0)
    )
    path = scene.target.path
    ax.plot(path[:, 0], path[:, 1], color=TARGET, lw=0.9, ls=":", zorder=3)
    if subgoals:
        sg = scene.target.subgoals()
        ax.plot(sg[:, 0], sg[:, 1], "o", ms=1.8, color=TARGET, zorder=3)
    if scene.gate is not None:
        g = scene.gate
        ax.plot(g[:, 0], g[:, 1], ls=(0, (5, 3)), color=GATE, lw=1.3, zorder=3)
    for w in scene.walls:
        ax.plot(
            [w.a[0], w.b[0]],
            [w.a[1], w.b[1]],
            color=WALL,
            lw=3.2,
            solid_capstyle="round",
            zorder=4,
        )
    if poles:
        for i, p in enumerate(scene.route):
            ax.annotate(
                str(i + 1),
                xy=(p[0], p[1]),
                ha="center",
                va="center",
                fontsize=7,
                fontweight="bold",
                color=WHITE,
                bbox={"boxstyle": "circle,pad=0.25", "fc": POLE, "ec": WHITE, "lw": 0.6},
                zorder=9,
            )
    ax.plot(scene.base[0], scene.base[1], "s", ms=10, mfc=BASE, mec=WALL, mew=1.2, zorder=8)
    if labels:
        _draw_labels(ax, scene)
    set_frame(ax, scene_points(scene))
    ax.set_xlabel("x (cm)")
    ax.set_ylabel("y (cm)")
    ax.tick_params(labelsize=8)
    return ax


def _draw_fields(ax: Axes, scene: Scene) -> None:
    """The repelling fields as an image under everything, with their outer edges outlined."""
    xs, ys = field_grid(scene)
    if xs.size == 0:
        return
    step = float(xs[1] - xs[0])
    k, edge = field_intensity(scene, xs, ys)
    ax.imshow(
        field_rgba(k, edge),
        origin="lower",
        extent=(xs[0] - step / 2, xs[-1] + step / 2, ys[0] - step / 2, ys[-1] + step / 2),
        interpolation="bilinear",
        zorder=0,
    )
    ax.contour(xs, ys, edge, levels=[1.0], colors=[FIELD], linewidths=0.6, alpha=0.7, zorder=1)


def _draw_labels(ax: Axes, scene: Scene) -> None:
    """Name the primitives (below their pole, or off their walls), the base and the target."""
    box = {"boxstyle": "round,pad=0.15", "fc": WHITE, "ec": "none", "alpha": 0.75}
    style: dict[str, Any] = {
        "fontsize": 7,
        "ha": "center",
        "va": "center",
        "zorder": 8.5,  # under the poles
        "bbox": box,
        "textcoords": "offset points",
    }
    centre = np.mean(scene_points(scene), axis=0)
    for prim in scene.primitives:
        if prim.pole is not None:
            # A primitive with a pole is named just below its pole.
            xy, offset = prim.pole, (0.0, -11.0)
        elif prim.walls:
            ends = np.vstack([np.vstack([w.a, w.b]) for w in prim.walls])
            xy = ends.mean(axis=0)
            # Nudge toward the scene's middle, so the label sits off the wall.
            d = centre - xy
            offset = tuple(9.0 * d / (float(np.hypot(*d)) or 1.0))
        else:
            continue
        name = plain_text(prim.name)
        ax.annotate(name, xy=tuple(xy), xytext=offset, color=WALL, parse_math=False, **style)
    ax.annotate("base", xy=tuple(scene.base), xytext=(0.0, -12.0), color=WALL, **style)
    c = scene.target.region.mean(axis=0)
    ax.annotate("target", xy=tuple(c), xytext=(0.0, 0.0), color=TARGET, **style)
