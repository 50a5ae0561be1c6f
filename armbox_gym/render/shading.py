"""Shading of the repelling fields (eq. 24) and the target workspace, for both backends.

The repelling speed of wall j at distance d from it is

    K_j = V_j (1 - ((d - d_ABORT) / t_j)^E)    for d - d_ABORT <= t_j, else 0,

(paper eq. 24). A picture shades each point by the strongest wall's K_j, normalised by the
largest V_j: :func:`field_intensity` on a grid, :func:`field_alpha` turning it into opacity of
:data:`~armbox_gym.render.style.FIELD`. The matplotlib figures lay :func:`field_rgba` over the
axes; the pygame arena bakes :func:`blend_shading` (fields and target region blended over
the background colour) into its pixels. Both call the same functions with the same constants,
so a scene looks the same in a PNG and in an env's frame.

Units: cm. Nothing here imports a drawing library.
"""

from __future__ import annotations

import numpy as np

from armbox_gym.core.geometry import point_in_polygon, point_segment_distance
from armbox_gym.core.types import FloatArray
from armbox_gym.render.style import BACKGROUND, FIELD, TARGET, TARGET_ALPHA, rgb01
from armbox_gym.scene.model import Scene

__all__ = [
    "FIELD_ALPHA_FLOOR",
    "FIELD_ALPHA_GAIN",
    "FIELD_RESOLUTION",
    "blend_shading",
    "field_alpha",
    "field_grid",
    "field_intensity",
    "field_rgba",
    "shaded_background",
    "target_mask",
]

FIELD_ALPHA_FLOOR = 0.06
"""Opacity anywhere inside a field, so that weak fields still show."""
FIELD_ALPHA_GAIN = 0.34
"""Added opacity at full repelling speed (K_j = max_j V_j): at most 0.40 in all."""
FIELD_RESOLUTION = 260
"""Grid cells along the larger side of the fields' box in a figure (the arena shades pixels)."""


def field_intensity(scene: Scene, xs: FloatArray, ys: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Repelling-speed magnitude K_j (eq. 24) of the strongest wall on a grid, for shading.

    The field of a wall depends on the distance to it only, so it surrounds the wall on both
    sides (outside the enclosure it acts on the arm's links that have not entered yet).

    Args:
        scene: the scene.
        xs: (w,) grid x coordinates, cm.
        ys: (h,) grid y coordinates, cm.

    Returns:
        ((h, w) max over walls of V_j (1 - ((d - d_ABORT) / t_j)^E) / max_j V_j, in [0, 1],
        zero outside every field; (h, w) min over walls of (d - d_ABORT) / t_j, which is 1 on
        the fields' outer edges).
    """
    px, py = np.meshgrid(xs, ys)
    k = np.zeros_like(px)
    edge = np.full_like(px, np.inf)
    walls = scene.walls
    v_max = max((w.field.strength for w in walls), default=0.0)
    for w in walls:
        f = w.field
        ratio = (point_segment_distance(px, py, w.a, w.b) - scene.d_abort) / f.thickness
        edge = np.minimum(edge, ratio)
        strength = f.strength / v_max if v_max > 0 else 1.0
        kj = strength * (1.0 - np.clip(ratio, 0.0, 1.0) ** f.exponent)
        k = np.maximum(k, np.where(ratio <= 1.0, kj, 0.0))
    return k, edge


def field_alpha(k: FloatArray, edge: FloatArray) -> FloatArray:
    """Opacity of the field colour from :func:`field_intensity`'s two grids, same shape.

    :data:`FIELD_ALPHA_FLOOR` inside every field plus :data:`FIELD_ALPHA_GAIN` times the
    intensity; zero outside all fields.
    """
    return np.where(edge <= 1.0, FIELD_ALPHA_FLOOR + FIELD_ALPHA_GAIN * k, 0.0)


def field_grid(scene: Scene, resolution: int = FIELD_RESOLUTION) -> tuple[FloatArray, FloatArray]:
    """A square grid covering every wall's field: ((w,) x, (h,) y) cell centres, cm.

    Returns two empty arrays for a scene without walls.
    """
    if not scene.walls:
        return np.empty(0), np.empty(0)
    ends = np.vstack([np.vstack([w.a, w.b]) for w in scene.walls])
    reach = scene.d_abort + max(w.field.thickness for w in scene.walls)
    lo, hi = ends.min(axis=0) - reach, ends.max(axis=0) + reach
    step = float(max(hi - lo)) / resolution
    return np.arange(lo[0], hi[0] + step, step), np.arange(lo[1], hi[1] + step, step)


def field_rgba(k: FloatArray, edge: FloatArray) -> FloatArray:
    """(h, w, 4) RGBA in [0, 1]: the field colour with :func:`field_alpha`'s opacity.

    Args:
        k: (h, w) intensity from :func:`field_intensity`.
        edge: (h, w) field-edge ratio from :func:`field_intensity`.
    """
    rgba = np.zeros((*k.shape, 4))
    rgba[..., :3] = rgb01(FIELD)
    rgba[..., 3] = field_alpha(k, edge)
    return rgba


def target_mask(scene: Scene, xs: FloatArray, ys: FloatArray) -> np.ndarray:
    """(h, w) bool: which grid points lie in the target workspace's region."""
    px, py = np.meshgrid(xs, ys)
    return np.asarray(point_in_polygon(px, py, scene.target.region), dtype=bool)


def blend_shading(k: FloatArray, edge: FloatArray, inside: np.ndarray) -> FloatArray:
    """(h, w, 3) RGB in [0, 1]: the background, the fields over it, the target region on top.

    The same blend a figure shows: :func:`field_rgba` over the background colour, then the
    target region's fill (:data:`~armbox_gym.render.style.TARGET_ALPHA`) over both.

    Args:
        k: (h, w) intensity from :func:`field_intensity`.
        edge: (h, w) field-edge ratio from :func:`field_intensity`.
        inside: (h, w) bool from :func:`target_mask`.
    """
    alpha = field_alpha(k, edge)[..., None]
    rgb = np.asarray(rgb01(BACKGROUND)) * (1.0 - alpha) + np.asarray(rgb01(FIELD)) * alpha
    rgb[inside] += TARGET_ALPHA * (np.asarray(rgb01(TARGET)) - rgb[inside])
    return rgb


def shaded_background(scene: Scene, xs: FloatArray, ys: FloatArray) -> FloatArray:
    """(h, w, 3) RGB in [0, 1] of the grid ``xs`` x ``ys`` (cm): :func:`blend_shading`."""
    return blend_shading(*field_intensity(scene, xs, ys), target_mask(scene, xs, ys))
