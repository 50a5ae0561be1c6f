"""Independent drawing writers for the import tests: a scene as DXF (ezdxf) and as plain SVG.

Neither uses the importer: the DXF is written with ezdxf's own entity API, the SVG as text by
hand. The SVG flips y (``y_svg = -y``) and its viewBox starts at the scene's lower-left corner
(xmin, ymin), so the importer (origin at the page's lower-left, y up) gives back the scene
shifted by ``-(xmin, ymin)``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from armbox_gym.scene.model import Scene


def scene_points(scene: Scene) -> np.ndarray:
    """Every point the drawing holds (walls, gate, base, target), cm."""
    pts = [scene.base[None], scene.target.path, scene.target.region]
    pts += [np.array([w.a, w.b]) for w in scene.walls]
    if scene.gate is not None:
        pts.append(scene.gate)
    return np.vstack(pts)


def has_area(polygon: np.ndarray) -> bool:
    """Whether a polygon encloses any area (shoelace formula)."""
    x, y = polygon[:, 0], polygon[:, 1]
    return abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))) > 1e-9


def attractor_poles(scene: Scene) -> list[np.ndarray]:
    """The enabled poles of every primitive but the opening, in file order."""
    return [p.pole for p in scene.primitives if p.pole is not None and p.kind != "opening"]


def write_dxf(scene: Scene, path: Path, *, units: int = 5, scale: float = 1.0) -> Path:
    """The scene as a DXF in unit code ``units`` (coordinates = cm * ``scale``)."""
    import ezdxf

    doc = ezdxf.new(units=units)
    msp = doc.modelspace()

    def xy(p: np.ndarray) -> tuple[float, float]:
        return (float(p[0]) * scale, float(p[1]) * scale)

    for prim in scene.primitives:  # walls of one primitive as one polyline when they join
        ws = prim.walls
        if not ws:
            continue
        chained = all(np.array_equal(ws[k].b, ws[k + 1].a) for k in range(len(ws) - 1))
        if chained and len(ws) > 1:
            pts = [xy(ws[0].a)] + [xy(w.b) for w in ws]
            msp.add_lwpolyline(pts, dxfattribs={"layer": "WALLS"})
        else:
            for w in ws:
                msp.add_line(xy(w.a), xy(w.b), dxfattribs={"layer": "WALLS"})
    if scene.gate is not None:
        msp.add_line(xy(scene.gate[0]), xy(scene.gate[1]), dxfattribs={"layer": "OPENING"})
    msp.add_point(xy(scene.base), dxfattribs={"layer": "BASE"})
    msp.add_lwpolyline([xy(p) for p in scene.target.path], dxfattribs={"layer": "TARGET"})
    if has_area(scene.target.region):  # else the default (the path's bounding box) again
        msp.add_lwpolyline(
            [xy(p) for p in scene.target.region], close=True, dxfattribs={"layer": "TARGET_REGION"}
        )
    for pole in attractor_poles(scene):
        msp.add_point(xy(pole), dxfattribs={"layer": "POLES"})
    doc.saveas(path)
    return path


def write_svg(scene: Scene, path: Path) -> tuple[Path, np.ndarray]:
    """The scene as plain SVG in cm; returns (path, the scene point at the page's origin)."""
    pts = scene_points(scene)
    lo, hi = pts.min(axis=0) - 10.0, pts.max(axis=0) + 10.0
    w, h = (float(x) for x in hi - lo)
    lo = [float(lo[0]), float(lo[1])]

    def xy(p: np.ndarray) -> str:
        return f"{float(p[0])!r},{-float(p[1])!r}"

    out = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        '<svg xmlns="http://www.w3.org/2000/svg" '
        'xmlns:inkscape="http://www.inkscape.org/namespaces/inkscape" '
        f'width="{w!r}cm" height="{h!r}cm" viewBox="{lo[0]!r} {-float(hi[1])!r} {w!r} {h!r}">',
        '<g inkscape:groupmode="layer" inkscape:label="WALLS">',
    ]
    # A nested group shifted by (5, -7) user units, its walls drawn back by as much.
    out.append('<g transform="translate(5,-7)">')
    for wall in scene.walls:  # user (x, -y) drawn as (x - 5, -y + 7) inside the group
        out.append(
            f'<line x1="{float(wall.a[0]) - 5.0!r}" y1="{-float(wall.a[1]) + 7.0!r}" '
            f'x2="{float(wall.b[0]) - 5.0!r}" y2="{-float(wall.b[1]) + 7.0!r}"/>'
        )
    out += ["</g>", "</g>"]
    if scene.gate is not None:
        g0, g1 = scene.gate
        out.append(f'<path id="OPENING" d="M {xy(g0)} L {xy(g1)}"/>')
    out.append(
        f'<circle class="marker BASE" cx="{float(scene.base[0])!r}" '
        f'cy="{-float(scene.base[1])!r}" r="1"/>'
    )
    out.append(
        '<polyline id="TARGET" points="' + " ".join(xy(p) for p in scene.target.path) + '"/>'
    )
    if has_area(scene.target.region):
        out.append(
            '<polygon inkscape:label="TARGET_REGION" points="'
            + " ".join(xy(p) for p in scene.target.region)
            + '"/>'
        )
    out.append('<g id="POLES">')
    for pole in attractor_poles(scene):
        out.append(f'<circle cx="{float(pole[0])!r}" cy="{-float(pole[1])!r}" r="0.5"/>')
    out += ["</g>", '<text x="0" y="0">notes</text>', "</svg>"]
    path.write_text("\n".join(out) + "\n")
    return path, np.array(lo)
