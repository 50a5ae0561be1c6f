"""Reading a DXF drawing's model space into a :class:`~.sketch.Sketch` (with ezdxf).

Read: LINE, LWPOLYLINE and POLYLINE (bulges are arcs), ARC, CIRCLE, ELLIPSE and SPLINE, each
flattened by the entities' own ``flattening`` (polylines through their LINE and ARC pieces)
into chords whose vertices lie on the curve and whose sagitta is within the tolerance, and
POINT. Block references (INSERT)
are resolved through ``virtual_entities()``, nested ones too; an entity on layer ``0`` inside
a block takes the INSERT's layer, as in CAD. Everything else (TEXT, HATCH, DIMENSION, ...) is
counted as ignored. Coordinates are the WCS x and y (z dropped).

Units: ``$INSUNITS`` converted to cm (``ezdxf.units.conversion_factor``); 0 (unitless) or a
missing header needs ``units``.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path
from typing import Any

import ezdxf
import numpy as np
from ezdxf import units as dxf_units

from armbox_gym.scene.drawing.sketch import UNITS_CM, DrawingError, Frame, Shape, Sketch

__all__ = ["read_dxf"]

_CURVES = ("LINE", "LWPOLYLINE", "POLYLINE", "ARC", "CIRCLE", "ELLIPSE", "SPLINE")
"""Entity types read as linework."""

_INSUNITS = {1: "in", 2: "ft", 4: "mm", 5: "cm", 6: "m"}
"""``$INSUNITS`` codes of the units :data:`~.sketch.UNITS_CM` names (exact factors: ezdxf's
inch is 2.5400000000101604 cm)."""

_MAX_DEPTH = 16
"""Nesting depth of block references followed (a block that inserts itself stops here)."""


def read_dxf(path: Path, units: str | None, tolerance: float) -> Sketch:
    """The model space of DXF file ``path`` as a sketch in cm.

    Args:
        path: the DXF file.
        units: the drawing's unit (one of :data:`~.sketch.UNITS_CM`), overriding
            ``$INSUNITS``; None to read ``$INSUNITS``.
        tolerance: the largest distance of a chord from its curve, cm (> 0).

    Raises:
        DrawingError: for an unreadable file or one without unit information.
    """
    try:
        doc = ezdxf.readfile(str(path))
    except OSError as exc:  # ezdxf says IOError for a file that is not DXF
        raise DrawingError(f"{path}: not a readable DXF file ({exc})") from None
    except Exception as exc:  # ezdxf.DXFStructureError and friends
        raise DrawingError(f"{path}: not a readable DXF file ({exc})") from None
    if units is not None:
        scale, how = UNITS_CM[units], f"--units {units}"
        name = units
    else:
        code = int(doc.header.get("$INSUNITS", 0) or 0)
        name = _INSUNITS.get(code, "")
        scale = UNITS_CM.get(name, 0.0)
        if not scale and code:
            try:  # the rarer units (km, yards, microns, ...): ezdxf's factors
                scale = float(dxf_units.conversion_factor(code, dxf_units.CM))  # type: ignore[arg-type]
                name = str(dxf_units.unit_name(code)).lower()
            except Exception:  # an unknown code, or ezdxf's unsupported ones
                scale = 0.0
        if not scale > 0.0:
            raise DrawingError(
                f"{path}: the drawing has no unit ($INSUNITS = {code}"
                f"{', unitless' if code == 0 else ', not a length unit'}): "
                "give its unit with --units mm|cm|m|in|ft"
            )
        how = f"$INSUNITS = {code} ({name})"
    sketch = Sketch(str(path), Frame((0.0, 0.0), (scale, scale), name), how)
    for entity, layer, source in _entities(doc.modelspace(), None, "", 0):
        _read_entity(sketch, entity, layer, source, scale, tolerance / scale)
    return sketch


def _entities(
    entities: Iterable[Any], insert_layer: str | None, within: str, depth: int
) -> Iterable[tuple[Any, str, str]]:
    """(entity, its layer, how to name it), block references resolved recursively."""
    for e in entities:
        layer = str(e.dxf.get("layer", "0"))
        if insert_layer is not None and layer == "0":
            layer = insert_layer  # CAD's rule: layer-0 entities in a block take the INSERT's
        handle = e.dxf.get("handle")
        source = f"{e.dxftype()}" + (f" #{handle}" if handle else "") + within
        if e.dxftype() == "INSERT":
            if depth >= _MAX_DEPTH:
                continue
            try:
                virtual = list(e.virtual_entities())
            except Exception:  # a broken block reference: ignored like anything unreadable
                continue
            name = e.dxf.get("name", "?")
            yield from _entities(virtual, layer, f" in block {name!r} ({source})", depth + 1)
        else:
            yield e, layer, source


def _read_entity(
    sketch: Sketch, e: Any, layer: str, source: str, scale: float, flat: float
) -> None:
    """Add one entity to the sketch (``flat``: the flattening sagitta, drawing units)."""
    kind = e.dxftype()
    if kind == "POINT":
        loc = e.dxf.location
        p = np.array([[loc[0], loc[1]]], dtype=float) * scale
        sketch.shapes.append(Shape(layer, "point", p, False, p[0].copy(), source))
        return
    if kind not in _CURVES:
        sketch.ignore(kind, layer)
        return
    try:
        pts = _vertices(e, flat)
    except Exception:  # e.g. a POLYLINE mesh, a degenerate spline
        sketch.ignore(f"{kind} (unsupported form)", layer)
        return
    if len(pts) == 0:
        return
    pts = pts * scale
    centre = None
    if kind == "CIRCLE":
        c = e.ocs().to_wcs(e.dxf.center)
        centre = np.array([c[0], c[1]], dtype=float) * scale
    closed = len(pts) > 2 and bool(np.array_equal(pts[0], pts[-1]))
    shape_kind = "circle" if centre is not None else "poly"
    sketch.shapes.append(Shape(layer, shape_kind, pts, closed, centre, source))


def _vertices(e: Any, flat: float) -> np.ndarray:
    """(k, 2) an entity's WCS vertices: exact points on its curves, chords within ``flat``.

    ARC, CIRCLE, ELLIPSE and SPLINE by their own ``flattening``; a polyline with bulges by its
    LINE and ARC pieces (``virtual_entities``), closed ones closed; LINE by its ends, and a
    lightweight polyline without bulges by its vertices (OCS: x and y are WCS for the usual
    extrusion (0, 0, 1)).
    """
    kind = e.dxftype()
    if kind == "LINE":
        a, b = e.dxf.start, e.dxf.end
        return np.array([[a[0], a[1]], [b[0], b[1]]], dtype=float)
    if kind in ("ARC", "CIRCLE"):
        return _xy(e.flattening(flat))
    if kind in ("ELLIPSE", "SPLINE"):
        return _xy(e.flattening(flat, segments=8))
    if kind == "POLYLINE" and (e.is_polygon_mesh or e.is_poly_face_mesh):
        raise TypeError("a mesh")
    upright = tuple(e.dxf.extrusion) == (0.0, 0.0, 1.0)  # OCS x, y are WCS x, y
    if kind == "LWPOLYLINE" and not e.has_arc and upright:  # the vertices as they are
        pts = np.array(e.get_points("xy"), dtype=float).reshape(-1, 2)
        return np.vstack([pts, pts[:1]]) if e.closed and len(pts) > 2 else pts
    pieces: list[np.ndarray] = []
    for v in e.virtual_entities():  # LWPOLYLINE and POLYLINE: LINE and ARC pieces, WCS
        piece = _vertices(v, flat)
        if pieces:  # an ARC always runs counter-clockwise: turn pieces to join end to start
            if len(pieces) == 1 and not _meets(pieces[0][-1], piece):
                pieces[0] = pieces[0][::-1]
            if not _meets(pieces[-1][-1], piece[:1]):
                piece = piece[::-1]
        pieces.append(piece)
    if not pieces:
        return np.zeros((0, 2))
    return np.vstack([pieces[0]] + [p[1:] for p in pieces[1:]])


def _meets(end: np.ndarray, piece: np.ndarray) -> bool:
    """Whether ``end`` is where ``piece`` starts (or, for a multi-point piece, either end)."""
    return any(max(abs(end[0] - q[0]), abs(end[1] - q[1])) <= 1e-9 for q in (piece[0], piece[-1]))


def _xy(vertices: Iterable[Any]) -> np.ndarray:
    return np.array([(v[0], v[1]) for v in vertices], dtype=float).reshape(-1, 2)
