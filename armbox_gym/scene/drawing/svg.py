"""Reading an SVG drawing into a :class:`~.sketch.Sketch` (with svgelements).

Read: ``path``, ``line``, ``polyline``, ``polygon``, ``rect``, ``circle`` and ``ellipse``, with
every transform applied (svgelements' ``reify``) and ``use`` references followed. Lines are
kept; arcs, quadratic and cubic Béziers are flattened into equal-parameter chords no farther
than the tolerance from the curve. Everything else (text, images) is counted as ignored.

Meaning: an element's role is the first of its ``id``, its ``class`` names and its
``inkscape:label`` that names a role (:class:`~.sketch.Layers`, case-insensitively); an
element without one takes its group's (an Inkscape layer is a group with a label).

Units and axes: the root's ``width``/``height`` in an absolute unit (mm, cm, in, pt, pc, Q)
with its ``viewBox`` give the user unit's size; ``px`` or a bare number is not unit
information (an SVG's "px" is whatever the program that wrote it meant), so such a drawing
needs ``units`` (then one user unit is one such unit). SVG's y axis points down; the scene's
points up, so y is flipped: the scene's origin is the page's (the viewBox's) lower-left
corner, x to the right, y up.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any

import numpy as np
import svgelements as se

from armbox_gym.scene.drawing.sketch import (
    UNITS_CM,
    DrawingError,
    Frame,
    Layers,
    Shape,
    Sketch,
    chord_count,
)

__all__ = ["read_svg"]

_ABSOLUTE_CM = {"mm": 0.1, "cm": 1.0, "in": 2.54, "pt": 2.54 / 72, "pc": 2.54 / 6, "q": 0.025}
"""The absolute CSS units, in cm each (what counts as unit information)."""

_LENGTH = re.compile(r"^\s*([-+]?[0-9.]+(?:[eE][-+]?[0-9]+)?)\s*([a-zA-Z]*)\s*$")
"""A length attribute: a number and its unit."""

_LABEL = "{http://www.inkscape.org/namespaces/inkscape}label"


def read_svg(path: Path, units: str | None, tolerance: float, layers: Layers) -> Sketch:
    """SVG file ``path`` as a sketch in cm, y up.

    Args:
        path: the SVG file.
        units: the size of one user unit (one of :data:`~.sketch.UNITS_CM`), overriding the
            root's width/height; None to read them.
        tolerance: the largest distance of a chord from its curve, cm (> 0).
        layers: the role names (an element's role decides nothing here but which of its
            names it is listed under).

    Raises:
        DrawingError: for an unreadable file or one without unit information.
    """
    try:
        svg = se.SVG.parse(str(path), reify=True, ppi=96.0)
    except OSError as exc:
        raise DrawingError(f"{path}: cannot read: {exc.strerror or exc}") from None
    except Exception as exc:  # XML and svgelements parse errors
        raise DrawingError(f"{path}: not a readable SVG file ({exc})") from None
    vb = svg.viewbox
    width_px, height_px = float(svg.width or 0.0), float(svg.height or 0.0)
    if vb is not None and vb.width and vb.height:
        vx, vy, vw, vh = float(vb.x), float(vb.y), float(vb.width), float(vb.height)
        sx = width_px / vw if width_px else 1.0
        sy = height_px / vh if height_px else 1.0
    else:
        vx, vy, vw, vh = 0.0, 0.0, width_px, height_px
        sx = sy = 1.0
    if units is not None:
        kx, ky, how, unit = UNITS_CM[units], UNITS_CM[units], f"--units {units}", units
    else:
        w, h = str(svg.values.get("width", "")), str(svg.values.get("height", ""))
        w_cm, h_cm = _length_cm(w), _length_cm(h)
        if w_cm is None or h_cm is None or not (vw and vh):
            raise DrawingError(
                f"{path}: the drawing has no unit (width={w or 'none'!r}, "
                f"height={h or 'none'!r}: not in mm, cm, in, pt, pc or Q): give the size of "
                "one user unit with --units mm|cm|m|in|ft"
            )
        # From the attributes, not svgelements' pixels (its cm is 37.795296 px, not 96/2.54).
        kx, ky = w_cm / vw, h_cm / vh
        how, unit = f"width={w}, height={h}, viewBox {vx:g} {vy:g} {vw:g} {vh:g}", "user units"
    # cm = (d - origin) * k, d the user coordinates; origin the viewBox's lower-left corner.
    frame = Frame((vx, vy + vh), (kx, -ky), unit + ", y down" if unit == "user units" else unit)
    sketch = Sketch(str(path), frame, how)
    roles = layers.roles()

    def to_cm(px: np.ndarray) -> np.ndarray:
        d = np.column_stack([px[:, 0] / sx + vx, px[:, 1] / sy + vy])
        return np.column_stack([(d[:, 0] - vx) * kx, (vy + vh - d[:, 1]) * ky])

    flat_px = tolerance / max(kx / sx, ky / sy)  # cm per px is k / s
    _walk(svg, None, "(no layer)", roles, sketch, to_cm, flat_px, 0)
    return sketch


def _length_cm(text: str) -> float | None:
    """A length attribute in cm, or None without an absolute unit."""
    m = _LENGTH.match(text)
    if m is None or m.group(2).lower() not in _ABSOLUTE_CM:
        return None
    return float(m.group(1)) * _ABSOLUTE_CM[m.group(2).lower()]


def _names(e: Any) -> list[str]:
    """An element's own names: id, class names, inkscape:label (in that order)."""
    out = []
    if getattr(e, "id", None):
        out.append(str(e.id))
    cls = e.values.get("class") if hasattr(e, "values") else None
    if cls:
        out += str(cls).split()
    label = e.values.get(_LABEL) if hasattr(e, "values") else None
    if label:
        out.append(str(label))
    return out


def _walk(
    group: Any,
    role_name: str | None,
    listed: str,
    roles: dict[str, str],
    sketch: Sketch,
    to_cm: Any,
    flat_px: float,
    depth: int,
) -> None:
    """Add a group's shapes, each under its own role name or its group's."""
    for e in group:
        names = _names(e)
        own = next((n for n in names if n.upper() in roles), None)
        name = own or role_name
        where = name or (names[0] if names else listed)
        if isinstance(e, se.Shape):
            _add_shape(sketch, e, where, to_cm, flat_px)
        elif isinstance(e, se.Group | se.Use):
            if depth < 32:
                _walk(e, name, where, roles, sketch, to_cm, flat_px, depth + 1)
        elif isinstance(e, se.SVGElement) and not isinstance(e, se.Title | se.Desc):
            tag = type(e).__name__.lower()
            sketch.ignore(f"<{tag}>", where)


def _tag(e: Any) -> str:
    """``<path id="p3">`` or ``<rect>``: an element named in messages."""
    tag = type(e).__name__.lower().replace("simpleline", "line")
    return f'<{tag} id="{e.id}">' if getattr(e, "id", None) else f"<{tag}>"


def _add_shape(sketch: Sketch, e: Any, layer: str, to_cm: Any, flat_px: float) -> None:
    """One shape's subpaths as polylines in cm (a circle's or an ellipse's centre kept)."""
    centre = None
    if isinstance(e, se.Circle | se.Ellipse):
        c = e.implicit_center
        centre = to_cm(np.array([[float(c.x), float(c.y)]]))[0]
    try:
        segments = list(se.Path(e).segments())
    except Exception:  # a degenerate shape svgelements cannot convert
        sketch.ignore(f"{_tag(e)} (unreadable)", layer)
        return
    subpaths: list[tuple[list[np.ndarray], bool]] = []
    for seg in segments:
        if isinstance(seg, se.Move):
            subpaths.append(([_xy(seg.end)], False))
        elif not subpaths or seg.start is None:
            continue
        elif isinstance(seg, se.Close):
            pts, _ = subpaths[-1]
            if not np.array_equal(pts[-1], pts[0]):
                pts.append(pts[0])
            subpaths[-1] = (pts, True)
        elif isinstance(seg, se.Line):
            subpaths[-1][0].append(_xy(seg.end))
        else:
            n = _pieces(seg, flat_px)
            ts = np.linspace(0.0, 1.0, n + 1)[1:]
            pts_t = np.asarray(seg.npoint(ts), dtype=float).reshape(-1, 2)
            subpaths[-1][0].extend(list(pts_t))
    kind = "circle" if centre is not None else "poly"
    for pts, closed in subpaths:
        arr = to_cm(np.array(pts, dtype=float).reshape(-1, 2))
        closed = closed or (len(arr) > 2 and bool(np.array_equal(arr[0], arr[-1])))
        sketch.shapes.append(Shape(layer, kind, arr, closed, centre, _tag(e)))


def _xy(p: Any) -> np.ndarray:
    return np.array([float(p.x), float(p.y)], dtype=float)


def _pieces(seg: Any, tol: float) -> int:
    """Equal-parameter chords of a curved segment within distance ``tol`` (px) of it.

    An arc by its sagitta (:func:`~.sketch.chord_count`); a Bézier by the chord error bound
    max|B''| / (8 n^2), with |B''| bounded by its control points' second differences.
    """
    if isinstance(seg, se.Arc):
        r = max(float(seg.rx), float(seg.ry))
        return min(10_000, chord_count(abs(float(seg.sweep)), r, tol))
    if isinstance(seg, se.CubicBezier):
        p = [_xy(q) for q in (seg.start, seg.control1, seg.control2, seg.end)]
        m = 6.0 * max(np.hypot(*(p[0] - 2 * p[1] + p[2])), np.hypot(*(p[1] - 2 * p[2] + p[3])))
    elif isinstance(seg, se.QuadraticBezier):
        p = [_xy(q) for q in (seg.start, seg.control, seg.end)]
        m = 2.0 * float(np.hypot(*(p[0] - 2 * p[1] + p[2])))
    else:
        return 16
    return min(10_000, max(1, math.ceil(math.sqrt(m / (8.0 * tol)))))
