"""Your enclosure from its drawing: DXF and SVG cross-sections imported as scenes.

:func:`import_drawing` reads a ``.dxf`` (ezdxf) or ``.svg`` (svgelements) file, gives each
shape its meaning by layer (DXF) or by id, class, ``inkscape:label`` or group (SVG), cleans the
walls (shapely) and returns a scene with no start pose, ready for ``armbox setup``;
:func:`read_drawing` also says what it did, and :func:`drawing_toml` writes it as a scene file
whose comments name the drawing and its layers. Needs the ``drawing`` extra
(``pip install armbox[drawing]``); the readers are imported only when a drawing is read.

The layers (:class:`Layers`; rename any with its keyword):

======================= ===================================================================
``WALLS``               the walls: lines, polylines (bulges too), arcs, circles, ellipses,
                        splines (SVG: paths, lines, polylines, polygons, rects, circles,
                        ellipses); curves become chords within the tolerance
``OPENING``             one line across the gap the arm enters through, wall end to wall end
``BASE``                the arm's base: a point or a small circle (its centre)
``TARGET``              the target path: a polyline, followed in drawing order
``POLES``               optional: attractive poles (points or circles), in drawing order
``TARGET_REGION``       optional: a closed polyline, the target region
======================= ===================================================================

Shapes on any other layer, and unsupported ones (text, hatches, dimensions, images), are
listed in a warning and ignored. Block references (DXF INSERTs) are resolved.

Units: ``$INSUNITS`` (DXF) or the root's ``width``/``height`` with its ``viewBox`` (SVG)
converted to cm; ``units`` overrides them, and a drawing without either is an error asking
for it. SVG's y axis points down: it is flipped, the scene's origin at the page's lower-left
corner. The clean-up (:mod:`.cleanup`) snaps ends within ``tolerance`` cm, merges collinear
pieces, drops duplicates and zero-length pieces, and reports walls that cross or overlap in
the drawing's own coordinates and unit. The scene's walls are the drawing's within the
tolerance. How the scene is made (stub-less opening, defaults scaled to the gap, a first
design) is in :mod:`.build`.

>>> Layers(walls="Body").walls
'Body'
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from armbox_gym.scene.drawing.sketch import UNITS_CM, DrawingError, DrawingWarning, Layers

if TYPE_CHECKING:
    from armbox_gym.scene.drawing.build import ImportedDrawing
    from armbox_gym.scene.model import Scene

__all__ = [
    "DEFAULT_TOLERANCE",
    "UNITS_CM",
    "DrawingError",
    "DrawingWarning",
    "Layers",
    "drawing_toml",
    "import_drawing",
    "read_drawing",
]

DEFAULT_TOLERANCE = 0.1
"""The clean-up and flattening tolerance, cm (1 mm)."""


def read_drawing(
    path: str | Path,
    *,
    units: str | None = None,
    layers: Layers | None = None,
    tolerance: float = DEFAULT_TOLERANCE,
    design: Sequence[float] | None = None,
) -> ImportedDrawing:
    """Import a drawing as a scene, and say what was done (:class:`~.build.ImportedDrawing`).

    Args:
        path: a ``.dxf`` or ``.svg`` file.
        units: the drawing's unit, one of ``mm``, ``cm``, ``m``, ``in``, ``ft`` (for an SVG,
            the size of one user unit); None to read it from the file.
        layers: the role names (default :class:`Layers`'s).
        tolerance: snapping, merging and chord tolerance, cm (> 0).
        design: the initial design's link lengths, cm; None for a first guess.

    Raises:
        DrawingError: for any problem, naming the file, the layer and the place.
        ImportError: without the ``drawing`` extra.
    """
    p = Path(path)
    layers = layers or Layers()
    if not (isinstance(tolerance, int | float) and math.isfinite(tolerance) and tolerance > 0):
        raise DrawingError(f"tolerance must be a number of cm > 0, got {tolerance!r}")
    if units is not None and units not in UNITS_CM:
        raise DrawingError(f"unknown unit {units!r}; units: {', '.join(UNITS_CM)}")
    suffix = p.suffix.lower()
    if suffix not in (".dxf", ".svg"):
        what = suffix or "a file without a suffix"
        raise DrawingError(f"{p}: cannot import {what}: give a .dxf or .svg drawing")
    if not p.is_file():
        raise DrawingError(f"{p}: no such file")
    try:
        from armbox_gym.scene.drawing.build import build_drawing_scene

        if suffix == ".dxf":
            from armbox_gym.scene.drawing.dxf import read_dxf

            sketch = read_dxf(p, units, float(tolerance))
        else:
            from armbox_gym.scene.drawing.svg import read_svg

            sketch = read_svg(p, units, float(tolerance), layers)
    except ImportError as exc:
        raise ImportError(
            f"importing drawings needs the drawing extra ({exc.name} is missing): "
            "pip install 'armbox[drawing]'"
        ) from None
    return build_drawing_scene(sketch, p, layers, float(tolerance), design)


def import_drawing(
    path: str | Path,
    *,
    units: str | None = None,
    layers: Layers | None = None,
    tolerance: float = DEFAULT_TOLERANCE,
    design: Sequence[float] | None = None,
) -> Scene:
    """The scene a drawing describes; what was ignored is warned (:class:`DrawingWarning`).

    The arguments are :func:`read_drawing`'s. The scene has no start pose (``armbox setup``
    searches it; its ``initial_angles`` are zeros and unchecked).

    Raises:
        DrawingError: for any problem, naming the file, the layer and the place.
    """
    imported = read_drawing(path, units=units, layers=layers, tolerance=tolerance, design=design)
    for w in imported.warnings:
        warnings.warn(w, DrawingWarning, stacklevel=2)
    return imported.scene


def drawing_toml(imported: ImportedDrawing) -> str:
    """The imported scene as a scene file with no start pose, comments naming its source.

    The scene's own text (:func:`~armbox_gym.scene.toml_io.scene_to_toml`) without its
    ``initial_angles`` line, after comments naming the drawing, its unit, the layers and what
    the import did. It reads back (with ``check_start=False``, as ``armbox setup`` reads) to
    an equal scene.
    """
    from armbox_gym.scene.toml_io import scene_to_toml

    lay = imported.layers
    head = [
        f"# Imported by `armbox import` from the drawing {imported.source.name}",
        f"# ({imported.source}).",
        f"# Layers: walls {lay.walls}, opening {lay.opening}, base {lay.base}, target "
        f"{lay.target}, poles {lay.poles}, target region {lay.region}.",
        *(f"# {line}" for line in imported.summary),
        *(f"# warning: {w}" for w in imported.warnings),
        "# No start pose: run `armbox setup` on this file, which searches it (and the fields",
        "# and the route); `armbox search` runs on the file setup writes.",
        "",
    ]
    body = [
        line
        for line in scene_to_toml(imported.scene).splitlines()
        if not line.startswith("initial_angles = ")
    ]
    return "\n".join(head + body) + "\n"
