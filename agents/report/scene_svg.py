"""The enclosure as SVG for the report: walls, repelling fields, poles, gate, target, base.

The same picture :func:`armbox_gym.render.scene_figure.draw_scene` draws with matplotlib, from
the same sources: the palette of :mod:`armbox_gym.render.style`, the field shading of
:mod:`armbox_gym.render.shading` (eq. 24, embedded as a PNG under the vector layers) and the
framing of :mod:`armbox_gym.render.view`. Nothing here needs matplotlib.

Coordinates: the SVG user unit is 1 cm with y pointing down, so a scene point (x, y) is drawn
at (x, -y); the report's script draws the animated arm in the same frame (layer ``#arm``).
"""

from __future__ import annotations

import base64
import struct
import zlib
from collections.abc import Iterable, Sequence
from html import escape

import numpy as np

from armbox_gym.core.types import FloatArray
from armbox_gym.render.shading import field_grid, field_intensity, field_rgba
from armbox_gym.render.style import BASE, GATE, POLE, TARGET, TARGET_ALPHA, WALL, WHITE
from armbox_gym.render.view import initial_points, scene_points, view_limits
from armbox_gym.scene.model import Scene

__all__ = ["png_bytes", "scene_svg", "svg_box"]

FIELD_CELLS = 200
"""Grid cells along the larger side of the fields' box (the PNG under the walls)."""


def png_bytes(rgba: np.ndarray) -> bytes:
    """An (h, w, 4) uint8 RGBA image, top row first, as PNG bytes (zlib, no filter).

    >>> png_bytes(np.zeros((1, 1, 4), dtype=np.uint8))[1:4]
    b'PNG'
    """
    img = np.ascontiguousarray(rgba, dtype=np.uint8)
    h, w, _ = img.shape
    raw = b"".join(b"\x00" + img[row].tobytes() for row in range(h))

    def chunk(kind: bytes, data: bytes) -> bytes:
        body = kind + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body))

    header = struct.pack(">IIBBBBB", w, h, 8, 6, 0, 0, 0)  # 8-bit RGBA
    return (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", header)
        + chunk(b"IDAT", zlib.compress(raw, 9))
        + chunk(b"IEND", b"")
    )


def svg_box(scene: Scene, extra: Iterable[FloatArray] = ()) -> tuple[FloatArray, FloatArray]:
    """The scene's picture frame: its points, its initial pose and ``extra`` points, cm.

    Args:
        scene: the scene.
        extra: further (k, 2) point sets to keep in view (the recorded trajectories).

    Returns:
        ((2,) lower-left corner, (2,) upper-right corner), cm (:func:`view_limits`).
    """
    parts = [scene_points(scene), initial_points(scene)]
    parts += [np.reshape(np.asarray(p, dtype=np.float64), (-1, 2)) for p in extra]
    return view_limits(np.vstack(parts))


def _xy(p: Sequence[float] | FloatArray) -> str:
    return f"{float(p[0]):.2f},{-float(p[1]):.2f}"


def _points(pts: FloatArray) -> str:
    return " ".join(_xy(p) for p in np.reshape(pts, (-1, 2)))


def _field_image(scene: Scene) -> str:
    """The repelling fields (eq. 24) as an ``<image>`` of their shading, or ``""``."""
    xs, ys = field_grid(scene, FIELD_CELLS)
    if xs.size == 0:
        return ""
    step = float(xs[1] - xs[0])
    rgba = np.round(255.0 * field_rgba(*field_intensity(scene, xs, ys))).astype(np.uint8)
    data = base64.b64encode(png_bytes(rgba[::-1])).decode("ascii")  # top row = largest y
    x0, y1 = xs[0] - step / 2, ys[-1] + step / 2
    width, height = xs.size * step, ys.size * step
    return (
        f'<image class="fields" x="{x0:.2f}" y="{-y1:.2f}" width="{width:.2f}" '
        f'height="{height:.2f}" preserveAspectRatio="none" '
        f'href="data:image/png;base64,{data}"/>'
    )


def scene_svg(scene: Scene, extra: Iterable[FloatArray] = ()) -> str:
    """The scene as an ``<svg>`` element with an empty ``<g id="arm">`` layer for the script.

    Args:
        scene: the scene.
        extra: further (k, 2) point sets the frame must show (e.g. recorded arm poses), cm.

    Returns:
        The SVG markup; strokes are in screen pixels (``non-scaling-stroke``), so walls look
        the same at any zoom.
    """
    lo, hi = svg_box(scene, extra)
    span = hi - lo
    r_pole = 0.022 * float(max(span))
    parts = [
        f'<svg id="scene" xmlns="http://www.w3.org/2000/svg" role="img" '
        f'aria-label="scene {escape(scene.name)}" '
        f'viewBox="{lo[0]:.2f} {-hi[1]:.2f} {span[0]:.2f} {span[1]:.2f}" '
        f'data-unit="{r_pole:.3f}">',
        f"<title>scene {escape(scene.name)}: walls, repelling fields, poles, target</title>",
        _field_image(scene),
        f'<polygon class="target-region" points="{_points(scene.target.region)}" '
        f'fill="{TARGET}" fill-opacity="{TARGET_ALPHA}" stroke="{TARGET}" stroke-width="1" '
        'vector-effect="non-scaling-stroke"/>',
        f'<polyline class="target-path" points="{_points(scene.target.path)}" fill="none" '
        f'stroke="{TARGET}" stroke-width="1.2" stroke-dasharray="2 3" '
        'vector-effect="non-scaling-stroke"/>',
    ]
    r_sub = 0.18 * r_pole
    parts += [
        f'<circle class="subgoal" cx="{x:.2f}" cy="{-y:.2f}" r="{r_sub:.2f}" fill="{TARGET}"/>'
        for x, y in scene.target.subgoals()
    ]
    if scene.gate is not None:
        parts.append(
            f'<polyline class="gate" points="{_points(scene.gate)}" stroke="{GATE}" '
            'stroke-width="1.6" stroke-dasharray="6 4" vector-effect="non-scaling-stroke"/>'
        )
    parts += [
        f'<line class="wall" x1="{w.a[0]:.2f}" y1="{-w.a[1]:.2f}" x2="{w.b[0]:.2f}" '
        f'y2="{-w.b[1]:.2f}" stroke="{WALL}" stroke-width="4" stroke-linecap="round" '
        'vector-effect="non-scaling-stroke"/>'
        for w in scene.walls
    ]
    for i, (x, y) in enumerate(scene.route):
        parts.append(
            f'<g class="pole"><circle cx="{x:.2f}" cy="{-y:.2f}" r="{r_pole:.2f}" '
            f'fill="{POLE}" stroke="{WHITE}" stroke-width="1" '
            f'vector-effect="non-scaling-stroke"/><text x="{x:.2f}" y="{-y:.2f}" '
            f'font-size="{1.2 * r_pole:.2f}" fill="{WHITE}" text-anchor="middle" '
            f'dominant-baseline="central" font-weight="bold">{i + 1}</text></g>'
        )
    parts.append('<g id="arm"></g>')  # above the poles (the moving arm must stay visible)
    b = 0.9 * r_pole
    parts.append(
        f'<rect class="base" x="{scene.base[0] - b:.2f}" y="{-scene.base[1] - b:.2f}" '
        f'width="{2 * b:.2f}" height="{2 * b:.2f}" fill="{BASE}" stroke="{WALL}" '
        'stroke-width="1.5" vector-effect="non-scaling-stroke"/>'
    )
    parts.append("</svg>")
    return "\n".join(p for p in parts if p)
