"""From a read drawing (:class:`~.sketch.Sketch`) to a scene: roles, clean-up, defaults.

The roles (:class:`~.sketch.Layers`): the walls (cleaned by :func:`~.cleanup.clean_walls`),
the opening (one line across the gap), the base (a point or a circle's centre), the target
path (its polylines' points in drawing order), optional poles and a target region. The scene:

- an ``opening`` primitive from the OPENING line with ``stub = 0``: the drawing's walls
  already close round the gap, so the opening adds no walls of its own (stubs would lie on the
  drawn walls, which the scene forbids). A wall drawn straight across the gap (the opening
  drawn on top of it) is cut at the opening's ends first. Its default pole, a quarter of the
  gap inside its middle, is the route's first pole;
- one ``wall`` primitive per cleaned wall, then one ``attractor`` per pole, in drawing order;
- the target path, the region (or the path's bounding box), subgoals every ``ee_speed``;
- defaults scaled to the gap width g (cm): ``[fields]`` thickness g/4, strength 0.3, angle
  90 degrees, exponent 2 (the benchmark scenes' naive set-up); ``d_abort`` and
  ``link_radius`` g/10 (within 0.5..4 and 0.5..2 cm), ``ee_speed`` = ``goal_radius`` g/5
  (within 1..6 cm), ``max_steps`` four times the steps the free path takes (at least 600);
- the initial design, unless given: 1.5 times the free path measured straight (base to
  just inside the gate, to the target's first point, then to the target point farthest
  from it), in 5 to 10 equal links no longer than 0.8 g where 10 allow. A first guess, for
  ``armbox setup`` to start from (``design`` for your own). 1.5, not the benchmark scenes'
  1.2-1.5: the straight path is shorter than the way in, and on both drawings of
  ``experiments/drawings`` set-up's diagnosis of a 1.3 guess asked for a 1.2x longer design;
- no start pose: ``armbox setup`` searches it.

Units: cm.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import shapely

from armbox_gym.core.types import FloatArray
from armbox_gym.scene.drawing.cleanup import TOUCH, CleanWalls, clean_walls
from armbox_gym.scene.drawing.sketch import DrawingError, Frame, Layers, Shape, Sketch
from armbox_gym.scene.model import Scene, SceneError
from armbox_gym.scene.toml_io import parse_scene

__all__ = ["ImportedDrawing", "build_drawing_scene"]


@dataclass(frozen=True)
class ImportedDrawing:
    """A drawing imported as a scene, with what the import did.

    Attributes:
        scene: the scene (no start pose: its ``initial_angles`` are zeros, unchecked).
        source: the drawing's file.
        layers: the role names used.
        units: how the drawing's unit was found.
        tolerance: the clean-up tolerance, cm.
        summary: one line per thing done (walls merged, gap cut, defaults).
        warnings: what was ignored or looks mistaken.
    """

    scene: Scene
    source: Path
    layers: Layers
    units: str
    tolerance: float
    summary: tuple[str, ...]
    warnings: tuple[str, ...]


def build_drawing_scene(
    sketch: Sketch, path: Path, layers: Layers, tolerance: float, design: Sequence[float] | None
) -> ImportedDrawing:
    """The scene a sketch describes (module docstring).

    Raises:
        DrawingError: naming the file, the layer and the problem.
    """
    name = path.name
    roles = layers.roles()
    by_role: dict[str, list[Shape]] = {r: [] for r in roles.values()}
    unmapped: dict[str, int] = {}
    for s in sketch.shapes:
        role = roles.get(s.layer.upper())
        if role is None:
            unmapped[s.layer] = unmapped.get(s.layer, 0) + 1
        else:
            by_role[role].append(s)
    unsupported: dict[str, int] = {}
    for (what, layer), n in sketch.ignored.items():
        if layer.upper() in roles:
            key = f"{what} on layer {layer}"
            unsupported[key] = unsupported.get(key, 0) + n
        else:  # on a layer that means nothing here: listed with that layer
            unmapped[layer] = unmapped.get(layer, 0) + n
    warns = []
    if unmapped:
        listed = ", ".join(f"{k} ({n})" for k, n in sorted(unmapped.items()))
        known = ", ".join(getattr(layers, r) for r in ("walls", "opening", "base", "target"))
        warns.append(
            f"{name}: ignored the shapes on layers that are not {known} (or poles, region): "
            f"{listed}"
        )
    if unsupported:
        listed = ", ".join(f"{k} ({n})" for k, n in sorted(unsupported.items()))
        warns.append(f"{name}: ignored unsupported shapes: {listed}")
    frame = sketch.frame
    gate = _opening(by_role["opening"], name, layers.opening)
    p, q, src, cut = _wall_pieces(by_role["walls"], gate, tolerance)
    where = f"{name}: layer {layers.walls}"
    if len(p) == 0:
        raise DrawingError(
            f"{where}: no walls: draw the enclosure's walls as lines, polylines, arcs or "
            f"circles on layer {layers.walls}"
        )
    walls = clean_walls(p, q, src, tolerance, frame, where, anchors=gate)
    _check_gate_on_walls(gate, walls, tolerance, frame, name, layers)
    base = _one_point(by_role["base"], name, layers.base, "the arm's base")
    target = _target_path(by_role["target"], name, layers.target)
    region = _region(by_role["region"], name, layers.region)
    poles = [_centre(s, name, layers.poles) for s in by_role["poles"]]
    gap = float(np.hypot(*(gate[1] - gate[0])))
    data = _scene_data(path.stem, name, sketch, gate, walls, base, target, region, poles, gap)
    source = f"{name} (imported)"
    auto = design is None
    if design is None:
        design = _first_design(gate, base, target, poles, gap)
    data["initial_design"] = [float(x) for x in design]
    scene = _parse(data, source, walls, frame, layers)
    c = walls.counts
    summary = [
        f"units: {sketch.units}; tolerance {tolerance:g} cm",
        f"walls: {c['pieces']} drawn pieces -> {len(walls.a)} walls "
        f"({c['zero-length']} zero-length dropped, {c['snapped']} shorter than the tolerance "
        f"snapped away, {c['duplicates']} duplicates dropped, {c['merged']} merged into "
        "collinear neighbours)",
        f"opening: {frame.where(gate[0])} to {frame.where(gate[1])}, gap {gap:.4g} cm"
        + (f"; {cut} wall piece(s) drawn across the gap cut at its ends" if cut else ""),
        f"base: {frame.where(base)}; target path: {len(target)} point(s); poles: {len(poles)}",
        f"initial design ({'a first guess' if auto else 'given'}): "
        + ", ".join(f"{x:g}" for x in scene.initial_design)
        + f" cm ({len(scene.initial_design)} links)",
    ]
    return ImportedDrawing(
        scene, path, layers, sketch.units, tolerance, tuple(summary), tuple(warns)
    )


def _parse(
    data: dict[str, Any], source: str, walls: CleanWalls, frame: Frame, layers: Layers
) -> Scene:
    """The scene, or its validation's error said in the drawing's terms too.

    The scene's message names primitives and cm; the walls it names are given again as the
    shapes they came from, at their place in the drawing's coordinates and unit.
    """
    try:
        return parse_scene(data, source=source, check_start=False)
    except SceneError as exc:
        msg = str(exc)
        named = sorted({int(k) for k in re.findall(r"'wall (\d+)'", msg)})
        where = [
            f"wall {k} is {walls.sources[k - 1]} on layer {layers.walls} from "
            f"{frame.where(walls.a[k - 1])} to {frame.where(walls.b[k - 1])}"
            for k in named
            if 0 < k <= len(walls.sources)
        ]
        hint = f" ({'; '.join(where)})" if where else ""
        raise DrawingError(
            f"the imported scene is invalid (scene coordinates in cm): {msg}{hint}"
        ) from None


def _opening(shapes: list[Shape], name: str, layer: str) -> FloatArray:
    """(2, 2) the gap's ends: the one line on the opening layer."""
    if not shapes:
        raise DrawingError(
            f"{name}: no opening: draw one line across the gap the arm enters through, "
            f"from wall end to wall end, on layer {layer}"
        )
    if len(shapes) > 1:
        listed = ", ".join(s.source for s in shapes[:4])
        raise DrawingError(
            f"{name}: {len(shapes)} shapes on layer {layer} ({listed}); a scene has one opening"
        )
    s = shapes[0]
    if s.kind != "poly" or len(s.points) < 2 or s.closed:
        raise DrawingError(f"{name}: layer {layer}: {s.source} is not a line across the gap")
    gate = np.array([s.points[0], s.points[-1]], dtype=float)
    if float(np.hypot(*(gate[1] - gate[0]))) <= TOUCH:
        raise DrawingError(f"{name}: layer {layer}: the opening line {s.source} has no length")
    return gate


def _wall_pieces(
    shapes: list[Shape], gate: FloatArray, tol: float
) -> tuple[FloatArray, FloatArray, list[str], int]:
    """Every wall shape's pieces, with the pieces drawn across the gap cut at its ends."""
    ps, qs, src = [], [], []
    for s in shapes:
        pts = s.points
        if len(pts) == 1:
            continue  # a point on the walls layer draws no wall
        ps.append(pts[:-1])
        qs.append(pts[1:])
        src += [s.source] * (len(pts) - 1)
    if not ps:
        return np.zeros((0, 2)), np.zeros((0, 2)), [], 0
    p, q = np.vstack(ps), np.vstack(qs)
    a, b = gate
    width = float(np.hypot(*(b - a)))
    t_dir = (b - a) / width
    n_dir = np.array([-t_dir[1], t_dir[0]])
    on_line = (np.abs((p - a) @ n_dir) <= tol) & (np.abs((q - a) @ n_dir) <= tol)
    tp, tq = (p - a) @ t_dir, (q - a) @ t_dir
    lo, hi = np.minimum(tp, tq), np.maximum(tp, tq)
    across = on_line & (lo < width - tol) & (hi > tol)
    if not across.any():
        return p, q, src, 0
    keep_p, keep_q, keep_s = (
        [p[~across]],
        [q[~across]],
        [s for s, x in zip(src, across, strict=True) if not x],
    )
    for k in np.flatnonzero(across).tolist():
        first, last = (p[k], q[k]) if tp[k] <= tq[k] else (q[k], p[k])
        if lo[k] < -tol:
            keep_p.append(first[None])
            keep_q.append(a[None])
            keep_s.append(src[k])
        if hi[k] > width + tol:
            keep_p.append(b[None])
            keep_q.append(last[None])
            keep_s.append(src[k])
    return np.vstack(keep_p), np.vstack(keep_q), keep_s, int(np.count_nonzero(across))


def _check_gate_on_walls(
    gate: FloatArray, walls: CleanWalls, tol: float, frame: Any, name: str, layers: Layers
) -> None:
    """Each end of the opening on a wall, and no wall across the gap."""
    lines = shapely.multilinestrings(np.stack([walls.a, walls.b], axis=1))
    for end in gate:
        d = float(shapely.distance(shapely.points(end), lines))
        if d > tol:
            raise DrawingError(
                f"{name}: layer {layers.opening}: the opening's end {frame.where(end)} is not on "
                f"a wall (the nearest is {frame.length(d)} away, the tolerance "
                f"{frame.length(tol)}); draw the opening from wall end to wall end across the gap"
            )
    gap = shapely.linestrings(gate)
    for a, b, s in zip(walls.a, walls.b, walls.sources, strict=True):
        seg = shapely.linestrings(np.array([a, b]))
        if not shapely.intersects(seg, gap):
            continue
        for c in shapely.get_coordinates(shapely.intersection(seg, gap)):
            if min(float(np.hypot(*(c - e))) for e in gate) > TOUCH:
                raise DrawingError(
                    f"{name}: layer {layers.walls}: {s} runs through the opening at "
                    f"{frame.where(c)}; the gap must be free"
                )


def _centre(s: Shape, name: str, layer: str) -> FloatArray:
    if s.centre is None:
        if s.kind == "poly" and len(s.points) == 1:
            return s.points[0]
        raise DrawingError(f"{name}: layer {layer}: {s.source} is not a point or a circle")
    return s.centre


def _one_point(shapes: list[Shape], name: str, layer: str, what: str) -> FloatArray:
    """The one point (or circle's centre) on a layer."""
    if not shapes:
        raise DrawingError(
            f"{name}: no base: draw {what} as a point or a small circle on layer {layer}, "
            "outside the enclosure, beyond the opening"
        )
    # A circle's subpaths (an SVG circle is one) share its centre: one shape, counted once.
    distinct = {(s.source, tuple(np.round(_centre(s, name, layer), 12))) for s in shapes}
    if len(distinct) > 1:
        listed = ", ".join(sorted(x[0] for x in distinct)[:4])
        raise DrawingError(f"{name}: {len(distinct)} shapes on layer {layer} ({listed}); one base")
    return _centre(shapes[0], name, layer)


def _target_path(shapes: list[Shape], name: str, layer: str) -> FloatArray:
    """The target path: every shape's points in drawing order, repeated points dropped."""
    if not shapes:
        raise DrawingError(
            f"{name}: no target: draw the target path as a polyline (or a point) on layer {layer}"
        )
    pts = np.vstack([s.points if s.centre is None else s.centre[None] for s in shapes])
    keep = np.ones(len(pts), bool)
    keep[1:] = np.hypot(*np.diff(pts, axis=0).T) > TOUCH
    return pts[keep]


def _region(shapes: list[Shape], name: str, layer: str) -> FloatArray | None:
    """The target region's polygon (no repeated last point), or None."""
    if not shapes:
        return None
    s = shapes[0]
    if len(shapes) > 1 or not s.closed or len(s.points) < 4:
        raise DrawingError(f"{name}: layer {layer}: the target region is one closed polyline")
    return s.points[:-1]


def _scene_data(
    stem: str,
    name: str,
    sketch: Sketch,
    gate: FloatArray,
    walls: CleanWalls,
    base: FloatArray,
    target: FloatArray,
    region: FloatArray | None,
    poles: list[FloatArray],
    gap: float,
) -> dict[str, Any]:
    """The scene as a TOML-shaped dict (every default scaled to the gap width)."""
    ee_speed = _clip(gap / 5.0, 1.0, 6.0)
    prims: list[dict[str, Any]] = [
        {
            "kind": "opening",
            "name": "opening",
            "from": gate[0].tolist(),
            "to": gate[1].tolist(),
            "stub": 0.0,
        }
    ]
    prims += [
        {"kind": "wall", "name": f"wall {k + 1}", "from": a.tolist(), "to": b.tolist()}
        for k, (a, b) in enumerate(zip(walls.a, walls.b, strict=True))
    ]
    prims += [
        {"kind": "attractor", "name": f"pole {k + 1}", "pole": p.tolist()}
        for k, p in enumerate(poles)
    ]
    tgt: dict[str, Any] = {"path": target.tolist(), "spacing": ee_speed}
    if region is not None:
        tgt["region"] = region.tolist()
    free = float(np.hypot(*(target[0] - base))) + float(np.hypot(*np.diff(target, axis=0).T).sum())
    return {
        "name": stem,
        "description": f"Imported from the drawing {name} ({sketch.units}).",
        "base": base.tolist(),
        "initial_design": [1.0],
        "d_abort": _clip(gap / 10.0, 0.5, 4.0),
        "ee_speed": ee_speed,
        "goal_radius": ee_speed,
        "max_steps": max(600, int(math.ceil(4.0 * free / ee_speed))),
        "link_radius": _clip(gap / 10.0, 0.5, 2.0),
        "fields": {"thickness": gap / 4.0, "strength": 0.3, "angle_deg": 90.0, "exponent": 2.0},
        "primitive": prims,
        "target": tgt,
    }


def _clip(x: float, lo: float, hi: float) -> float:
    return round(min(max(x, lo), hi), 3)


def _first_design(
    gate: FloatArray, base: FloatArray, target: FloatArray, poles: list[FloatArray], gap: float
) -> tuple[float, ...]:
    """A first-guess design (module docstring), cm.

    The free path is measured straight: base to the route's start (a quarter of the gap
    inside its middle, as the opening's default pole), to the target's first point, to the
    target point farthest from it. No route is planned and no scene built, so that importing
    stays quick (the planner's compiled kernels take seconds to load; ``armbox setup`` plans
    the route); the design also reaches every pole.
    """
    mid = 0.5 * (gate[0] + gate[1])
    d = (gate[1] - gate[0]) / gap
    inward = np.array([-d[1], d[0]])
    if float(np.dot(base - mid, inward)) > 0.0:  # inward points away from the base
        inward = -inward
    entry = mid + 0.25 * gap * inward
    farthest = float(np.max(np.hypot(*(target - target[0]).T)))
    free = float(np.hypot(*(entry - base)) + np.hypot(*(target[0] - entry))) + farthest
    points = np.vstack([entry[None], target, *(p[None] for p in poles)])
    total = 1.5 * max(float(np.max(np.hypot(*(points - base).T))), free)
    n = int(min(10, max(5, math.ceil(total / (0.8 * gap)))))
    return tuple([round(total / n + 0.05, 1)] * n)
