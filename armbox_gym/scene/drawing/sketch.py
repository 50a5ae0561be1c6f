"""What a drawing reader hands on: shapes in the scene's frame (cm, y up), named by layer.

The DXF and SVG readers (:mod:`.dxf`, :mod:`.svg`) turn a file into a :class:`Sketch`: every
supported shape as a polyline (curves flattened into chords within the tolerance), a circle
(its centre kept too, for a base or a pole drawn as a small circle) or a point, each named by
the layer (DXF) or the id, class, label or group (SVG) it was drawn on, already converted to
centimetres with y pointing up. A :class:`Frame` maps scene points back to the drawing's own
coordinates, so that every message can say where in the drawing the problem is.

Units: centimetres (cm) in the sketch; the drawing's own unit in messages.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from armbox_gym.core.types import FloatArray

__all__ = [
    "UNITS_CM",
    "DrawingError",
    "DrawingWarning",
    "Frame",
    "Layers",
    "Shape",
    "Sketch",
    "chord_count",
]

UNITS_CM: dict[str, float] = {"mm": 0.1, "cm": 1.0, "m": 100.0, "in": 2.54, "ft": 30.48}
"""The units ``--units`` accepts, in cm each."""


class DrawingError(ValueError):
    """A drawing cannot be imported; the message names the file, the layer and the place."""


class DrawingWarning(UserWarning):
    """Something in a drawing was ignored or changed on import (unmapped layers, duplicates)."""


@dataclass(frozen=True)
class Layers:
    """Which layer (DXF) or id/class/label/group (SVG) means what; matched case-insensitively.

    Attributes:
        walls: the enclosure's walls (any linework).
        opening: one line across the gap the arm enters through.
        base: one point or small circle: the arm's base (its centre), outside the opening.
        target: a polyline: the target path, in drawing order.
        poles: optional points or circles: attractive poles, in drawing order.
        region: an optional closed polyline: the target region (drawing only).
    """

    walls: str = "WALLS"
    opening: str = "OPENING"
    base: str = "BASE"
    target: str = "TARGET"
    poles: str = "POLES"
    region: str = "TARGET_REGION"

    def roles(self) -> dict[str, str]:
        """Upper-cased layer name -> role (the attribute's name)."""
        return {
            getattr(self, r).upper(): r
            for r in ("walls", "opening", "base", "target", "poles", "region")
        }


@dataclass(frozen=True)
class Frame:
    """The map from the drawing's coordinates d to the scene's (cm): ``cm = (d - o) * k``.

    For y, ``k`` is negative in an SVG (its y axis points down). Used backwards only, for
    messages.

    Attributes:
        origin: (2,) the drawing point that becomes the scene's (0, 0), drawing units.
        scale: (2,) cm per drawing unit along x and y (y's negative when flipped).
        unit: how to name the drawing's unit in messages (``mm``, ``user units``).
    """

    origin: tuple[float, float]
    scale: tuple[float, float]
    unit: str

    def to_drawing(self, p: FloatArray) -> tuple[float, float]:
        """The drawing coordinates of scene point ``p`` (cm)."""
        return (
            float(p[0]) / self.scale[0] + self.origin[0],
            float(p[1]) / self.scale[1] + self.origin[1],
        )

    def where(self, p: FloatArray) -> str:
        """``(x, y) mm``: scene point ``p`` (cm) in the drawing's coordinates and unit."""
        x, y = self.to_drawing(p)
        return f"({x:.6g}, {y:.6g}) {self.unit}"

    def length(self, d_cm: float) -> str:
        """A length in cm said in the drawing's unit (``2.5 mm``)."""
        return f"{d_cm / abs(self.scale[0]):.6g} {self.unit}"


@dataclass(frozen=True)
class Shape:
    """One drawn shape in the scene's frame.

    Attributes:
        layer: the layer (or SVG id/class/label/group) it was drawn on, as written.
        kind: ``"poly"`` (a polyline), ``"circle"`` or ``"point"``.
        points: (k, 2) its vertices, cm (a circle's chords; a point's one point).
        closed: whether the polyline closes on itself (its last point joins its first).
        centre: (2,) a circle's or a point's centre, cm; None for a polyline.
        source: how to name it in messages (``LWPOLYLINE #2F``, ``<path id="p3">``).
    """

    layer: str
    kind: str
    points: FloatArray
    closed: bool
    centre: FloatArray | None
    source: str


@dataclass
class Sketch:
    """A drawing read into the scene's frame.

    Attributes:
        path: the drawing's file name (for messages).
        frame: the drawing-to-scene map.
        units: how the units were found (``$INSUNITS = 4 (mm)``, ``--units mm``).
        shapes: the supported shapes in drawing order.
        ignored: what was not read (unsupported entity types), counted by (what, layer).
    """

    path: str
    frame: Frame
    units: str
    shapes: list[Shape] = field(default_factory=list)
    ignored: dict[tuple[str, str], int] = field(default_factory=dict)

    def ignore(self, what: str, layer: str) -> None:
        """Count one shape that is not read (``TEXT``, on layer ``NOTES``)."""
        self.ignored[what, layer] = self.ignored.get((what, layer), 0) + 1


def chord_count(angle: float, radius: float, tolerance: float) -> int:
    """How many chords approximate an arc of ``angle`` rad within sagitta ``tolerance``.

    A chord of an arc of radius r spanning angle a leaves a sagitta r (1 - cos(a/2)); the
    result is the fewest equal chords whose sagitta is <= tolerance (same units as radius).

    >>> chord_count(np.pi, 10.0, 10.0), chord_count(2 * np.pi, 1.0, 1e-3) > 60
    (1, True)
    """
    if radius <= tolerance or angle <= 0.0:
        return 1
    max_angle = 2.0 * float(np.arccos(1.0 - tolerance / radius))
    return max(1, int(np.ceil(abs(angle) / max_angle - 1e-12)))
