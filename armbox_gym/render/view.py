"""What a picture of a scene shows and where: bounds, the initial pose, world-to-pixel maps.

Both backends frame a scene the same way: every point of the scene (walls, gate, base, target
workspace, poles) plus the arm's initial pose, with a relative margin. The figures hand those
limits to matplotlib; the arena maps them onto its pixels with :class:`PixelView`.

Units: cm (scene, y up), pixels (image, y down).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from armbox_gym.core.kinematics import forward_kinematics, reduce_design
from armbox_gym.core.types import FloatArray
from armbox_gym.scene.model import Scene

__all__ = [
    "MARGIN",
    "PixelView",
    "initial_points",
    "scene_aspect",
    "scene_points",
    "view_limits",
]

MARGIN = 0.06
"""Blank border around a scene, as a fraction of its larger extent (plus 1 cm)."""


def scene_points(scene: Scene) -> FloatArray:
    """Every point a picture of the scene must show: walls, gate, base, target, poles, (k, 2) cm."""
    parts = [np.reshape(scene.base, (1, 2)), scene.target.region, scene.target.path, scene.route]
    parts += [np.vstack([w.a, w.b]) for w in scene.walls]
    if scene.gate is not None:
        parts.append(scene.gate)
    return np.vstack(parts)


def initial_points(scene: Scene, lengths: Sequence[float] | None = None) -> FloatArray:
    """The initial pose of a design in the scene, zero-length links removed, (n+1, 2) cm.

    Args:
        scene: the scene (its base and initial angles).
        lengths: the design's link lengths, cm (default, or if they do not fit the initial
            angles: the scene's initial design).

    Returns:
        Base, joints and end effector by :func:`~armbox_gym.core.kinematics.forward_kinematics`.
    """
    if lengths is not None:
        try:
            lens, angles = reduce_design(lengths, scene.initial_angles)
            return forward_kinematics(lens, angles, scene.base)
        except ValueError:
            pass  # e.g. an unreachable design with other than DOF links: show the scene's own
    lens, angles = reduce_design(scene.initial_design, scene.initial_angles)
    return forward_kinematics(lens, angles, scene.base)


def view_limits(points: FloatArray, margin: float = MARGIN) -> tuple[FloatArray, FloatArray]:
    """The box around ``points`` with a border of ``margin`` times its larger side plus 1 cm.

    Args:
        points: (k, 2) points to show, cm.
        margin: the relative border.

    Returns:
        ((2,) lower-left corner, (2,) upper-right corner), cm.
    """
    pts = np.reshape(np.asarray(points, dtype=np.float64), (-1, 2))
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    pad = margin * float(max(hi - lo)) + 1.0
    return lo - pad, hi + pad


def scene_aspect(scene: Scene) -> float:
    """Height over width of the scene's picture (with its initial pose), clamped to [0.4, 2]."""
    pts = np.vstack([scene_points(scene), initial_points(scene)])
    span = pts.max(axis=0) - pts.min(axis=0) + 1.0
    return float(np.clip(span[1] / span[0], 0.4, 2.0))


@dataclass(frozen=True)
class PixelView:
    """A uniform map from scene cm (y up) to image pixels (y down), the scene centred.

    Attributes:
        width: image width, pixels.
        height: image height, pixels.
        scale: pixels per cm.
        origin: (2,) pixel position of the scene's (0, 0).
    """

    width: int
    height: int
    scale: float
    origin: FloatArray

    @classmethod
    def fit(cls, points: FloatArray, width: int, height: int, margin: float = MARGIN) -> PixelView:
        """The largest view that shows ``points`` (with :func:`view_limits`) in the image."""
        lo, hi = view_limits(points, margin)
        span = hi - lo
        scale = float(min(width / span[0], height / span[1]))
        origin = np.array(
            [
                (width - scale * span[0]) / 2 - scale * lo[0],
                (height - scale * span[1]) / 2 + scale * hi[1],
            ]
        )
        return cls(int(width), int(height), scale, origin)

    @classmethod
    def of_scene(cls, scene: Scene, width: int, height: int) -> PixelView:
        """The view of a scene and its initial pose, as both backends frame it."""
        return cls.fit(np.vstack([scene_points(scene), initial_points(scene)]), width, height)

    def to_pixels(self, points: FloatArray) -> FloatArray:
        """Scene coordinates (cm, y up) to pixel coordinates (y down), shape kept (..., 2)."""
        p = np.asarray(points, dtype=np.float64)
        return np.stack(
            [self.origin[0] + self.scale * p[..., 0], self.origin[1] - self.scale * p[..., 1]],
            axis=-1,
        )

    def to_scene(self, pixels: FloatArray) -> FloatArray:
        """Pixel coordinates (y down) to scene coordinates (cm, y up), shape kept (..., 2)."""
        q = np.asarray(pixels, dtype=np.float64)
        return np.stack(
            [(q[..., 0] - self.origin[0]) / self.scale, (self.origin[1] - q[..., 1]) / self.scale],
            axis=-1,
        )

    def pixel_centres(self) -> tuple[FloatArray, FloatArray]:
        """Scene coordinates of the pixel centres: ((width,) x, (height,) y, top row first), cm."""
        xs = (np.arange(self.width) + 0.5 - self.origin[0]) / self.scale
        ys = (self.origin[1] - (np.arange(self.height) + 0.5)) / self.scale
        return xs, ys
