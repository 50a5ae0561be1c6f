"""Reading, validating and writing scene files (TOML); the format is in :mod:`.model`.

Validation raises :class:`~armbox_gym.scene.model.SceneError` naming the file, the key
(``primitive[3].from``) and the problem: unknown key (with the nearest known one), wrong type,
missing field, NaN/inf/negative values, a repelling angle outside {0, +-45, +-90}, garbage bytes
or invalid TOML, and the geometry checks: no zero-length wall; no two walls crossing in their
interiors or overlapping collinearly (touching at endpoints and T-junctions are allowed); at
most one opening; the base outside (strictly on the far side of the opening's gate line from
the other walls, and not inside the target region); and the initial design long enough to reach
every route pole and target-path point (a position singularity, paper section 3.1).
"""

from __future__ import annotations

import dataclasses
import difflib
import hashlib
import math
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from armbox_gym.core.geometry import point_in_polygon, segments_conflict, side_of_line
from armbox_gym.core.kinematics import MAX_LINKS
from armbox_gym.core.types import FloatArray
from armbox_gym.scene.model import (
    _EPS,
    _SCALAR_KEYS,
    DEFAULT_MAX_JOINT_SPEED,
    KINDS,
    REPELLING_ANGLES_DEG,
    Field,
    Primitive,
    Scene,
    SceneError,
    Target,
    Wall,
    _readonly,
)

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = ["load_scene_bytes", "parse_scene", "read_scene"]


# --------------------------------------------------------------------------------- validation


_FIELD_KEYS = ("thickness", "strength", "angle_deg", "exponent")
_COMMON_KEYS = ("kind", "name", "pole", "holds_target")
_GEOMETRY: dict[str, tuple[str, ...]] = {
    "wall": ("from", "to"),
    "ceiling": ("from", "to"),
    "opening": ("from", "to", "stub", "pole_depth"),
    "corner": ("from", "vertex", "to"),
    "ledge": ("at", "direction", "depth", "shelf_thickness"),
    "attractor": (),
}
_TOP_KEYS = (
    "name",
    "description",
    "base",
    "initial_angles_deg",
    "initial_angles",
    "initial_design",
    *_SCALAR_KEYS,
    "fields",
    "primitive",
    "target",
)
_TARGET_KEYS = ("path", "region", "spacing")


class _Checker:
    """Typed access to a scene dict that raises SceneError with file and key names."""

    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, where: str, problem: str) -> SceneError:
        return SceneError(f"{self.source}: {where}: {problem}")

    def table(self, value: Any, where: str) -> Mapping[str, Any]:
        if not isinstance(value, Mapping):
            raise self.fail(where, f"expected a table, got {type(value).__name__}")
        return value

    def keys(self, d: Mapping[str, Any], allowed: tuple[str, ...], where: str) -> None:
        for k in d:
            if k not in allowed:
                near = difflib.get_close_matches(str(k), allowed, n=1)
                hint = f" (did you mean {near[0]!r}?)" if near else ""
                known = ", ".join(allowed)
                raise self.fail(_join(where, str(k)), f"unknown key{hint}; known keys: {known}")

    def get(self, d: Mapping[str, Any], key: str, where: str) -> Any:
        if key not in d:
            raise self.fail(_join(where, key), "missing required field")
        return d[key]

    def number(
        self, value: Any, where: str, *, minimum: float | None = None, strict: bool = False
    ) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.fail(where, f"expected a number, got {type(value).__name__} {value!r:.40}")
        try:
            x = float(value)
        except OverflowError:
            raise self.fail(where, "number too large") from None
        if not math.isfinite(x):
            raise self.fail(where, f"must be finite, got {x}")
        if minimum is not None and (x <= minimum if strict else x < minimum):
            raise self.fail(where, f"must be {'>' if strict else '>='} {minimum}, got {x}")
        return x

    def integer(self, value: Any, where: str, *, minimum: int) -> int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.fail(where, f"expected an integer, got {type(value).__name__}")
        if value < minimum:
            raise self.fail(where, f"must be >= {minimum}, got {value}")
        return int(value)

    def string(self, value: Any, where: str) -> str:
        if not isinstance(value, str):
            raise self.fail(where, f"expected a string, got {type(value).__name__}")
        return value

    def boolean(self, value: Any, where: str) -> bool:
        if not isinstance(value, bool):
            raise self.fail(where, f"expected true or false, got {type(value).__name__}")
        return value

    def numbers(self, value: Any, where: str, *, minimum: float | None = None) -> list[float]:
        if not isinstance(value, list | tuple):
            raise self.fail(where, f"expected an array of numbers, got {type(value).__name__}")
        return [self.number(v, f"{where}[{i}]", minimum=minimum) for i, v in enumerate(value)]

    def point(self, value: Any, where: str) -> FloatArray:
        xs = self.numbers(value, where)
        if len(xs) != 2:
            raise self.fail(where, f"expected a point [x, y], got {len(xs)} numbers")
        return _readonly(xs)

    def points(self, value: Any, where: str, *, min_count: int) -> FloatArray:
        if not isinstance(value, list | tuple):
            raise self.fail(where, f"expected an array of points, got {type(value).__name__}")
        if len(value) < min_count:
            raise self.fail(where, f"expected at least {min_count} point(s), got {len(value)}")
        return _readonly([self.point(v, f"{where}[{i}]") for i, v in enumerate(value)])


def _join(where: str, key: str) -> str:
    return f"{where}.{key}" if where else key


def _read_field(c: _Checker, d: Mapping[str, Any], where: str, default: Field | None) -> Field:
    vals: dict[str, float] = {}
    for key in _FIELD_KEYS:
        w = _join(where, key)
        if key not in d:
            if default is None:
                raise c.fail(w, "missing required field")
            vals[key] = getattr(default, key)
            continue
        v = d[key]
        if key == "thickness":
            vals[key] = c.number(v, w, minimum=0.0, strict=True)
        elif key == "exponent":
            vals[key] = c.number(v, w, minimum=0.0, strict=True)
        elif key == "strength":
            vals[key] = c.number(v, w, minimum=0.0)
        else:
            a = c.number(v, w)
            if a not in REPELLING_ANGLES_DEG:
                raise c.fail(w, f"repelling angle must be one of -90, -45, 0, 45, 90; got {a}")
            vals[key] = a
    return Field(**vals)


def _read_primitive(
    c: _Checker, d: Any, i: int, defaults: Field
) -> tuple[str, str, dict[str, Any], Field, bool, Any]:
    """Parse one [[primitive]] table into (kind, name, geometry, field, holds_target, pole)."""
    where = f"primitive[{i}]"
    d = c.table(d, where)
    kind = c.string(c.get(d, "kind", where), _join(where, "kind"))
    if kind not in KINDS:
        near = difflib.get_close_matches(kind, KINDS, n=1)
        hint = f" (did you mean {near[0]!r}?)" if near else ""
        raise c.fail(_join(where, "kind"), f"unknown kind {kind!r}{hint}; kinds: {KINDS}")
    allowed = _COMMON_KEYS + _GEOMETRY[kind] + (_FIELD_KEYS if kind != "attractor" else ())
    c.keys(d, allowed, where)
    name = c.string(d.get("name", f"{kind}{i}"), _join(where, "name"))
    holds = c.boolean(d.get("holds_target", False), _join(where, "holds_target"))
    if holds and "angle_deg" in d and d["angle_deg"] != 90:
        raise c.fail(_join(where, "angle_deg"), "holds_target forces a repelling angle of 90")
    fld = _read_field(c, d, where, defaults)
    if holds:
        fld = dataclasses.replace(fld, angle_deg=90.0)
    geo: dict[str, Any] = {}
    for key in _GEOMETRY[kind]:
        w = _join(where, key)
        if key in ("stub", "pole_depth", "depth", "shelf_thickness"):
            if key == "pole_depth" and key not in d:
                continue
            if key == "stub" and key not in d:
                geo[key] = 0.0
                continue
            strict = key != "stub"
            geo[key] = c.number(c.get(d, key, where), w, minimum=0.0, strict=strict)
        else:
            geo[key] = c.point(c.get(d, key, where), w)
    pole: Any = None  # None: omitted; False: disabled; array: given
    if "pole" in d:
        w = _join(where, "pole")
        pole = False if d["pole"] is False else c.point(d["pole"], w)
    if kind == "attractor" and not isinstance(pole, np.ndarray):
        raise c.fail(_join(where, "pole"), "an attractor needs a pole [x, y]")
    return kind, name, geo, fld, holds, pole


def _build_walls(
    c: _Checker, kind: str, geo: dict[str, Any], i: int, fld: Field
) -> list[tuple[FloatArray, FloatArray]]:
    where = f"primitive[{i}]"
    if kind in ("wall", "ceiling"):
        return [(geo["from"], geo["to"])]
    if kind == "corner":
        return [(geo["from"], geo["vertex"]), (geo["vertex"], geo["to"])]
    if kind == "opening":
        a, b = geo["from"], geo["to"]
        gap = float(np.hypot(*(b - a)))
        if gap <= _EPS:
            raise c.fail(_join(where, "to"), "the gap has zero width")
        t = (b - a) / gap
        stub = geo["stub"]
        return [] if stub == 0.0 else [(a - stub * t, a), (b, b + stub * t)]
    if kind == "ledge":
        d = geo["direction"]
        norm = float(np.hypot(*d))
        if norm <= _EPS:
            raise c.fail(_join(where, "direction"), "must be a non-zero vector")
        d = d / norm
        w = np.array([-d[1], d[0]])
        h = geo["shelf_thickness"]
        p0 = geo["at"] - 0.5 * h * w
        p1 = p0 + geo["depth"] * d
        p2 = p1 + h * w
        p3 = p0 + h * w
        return [(p0, p1), (p1, p2), (p2, p3)]
    return []


def parse_scene(
    data: Any, *, source: str = "<scene>", path: Path | None = None, source_hash: str = ""
) -> Scene:
    """Validate a scene dict (as parsed from TOML) and build a :class:`Scene`.

    Args:
        data: the parsed TOML document.
        source: how to name the file in error messages.
        path: the file it came from, if any.
        source_hash: sha256 of the source bytes.

    Raises:
        SceneError: for any invalid content, naming ``source``, the key and the problem.
    """
    try:
        return _parse(data, _Checker(source), path, source_hash, source)
    except SceneError:
        raise
    except Exception as exc:  # a safety net: never leak a traceback from deep inside
        raise SceneError(f"{source}: unexpected invalid content ({exc!r})") from exc


def _parse(data: Any, c: _Checker, path: Path | None, source_hash: str, source: str) -> Scene:
    d = c.table(data, "scene")
    if not d:
        raise c.fail("scene", "empty file (no keys)")
    c.keys(d, _TOP_KEYS, "")
    default_name = path.stem if path is not None else "scene"
    name = c.string(d.get("name", default_name), "name")
    description = c.string(d.get("description", ""), "description")
    base = c.point(c.get(d, "base", ""), "base")
    design = c.numbers(c.get(d, "initial_design", ""), "initial_design", minimum=0.0)
    if not 1 <= len(design) <= MAX_LINKS:
        raise c.fail("initial_design", f"need 1..{MAX_LINKS} links, got {len(design)}")
    for j, x in enumerate(design):
        if x <= 0.0:
            raise c.fail(f"initial_design[{j}]", f"link length must be > 0, got {x}")
    if ("initial_angles_deg" in d) == ("initial_angles" in d):
        raise c.fail("initial_angles_deg", "give exactly one of initial_angles_deg, initial_angles")
    akey = "initial_angles_deg" if "initial_angles_deg" in d else "initial_angles"
    angles = np.array(c.numbers(d[akey], akey), dtype=np.float64)
    if akey == "initial_angles_deg":
        angles = np.radians(angles)
    if len(angles) != len(design):
        raise c.fail(akey, f"need one angle per link ({len(design)}), got {len(angles)}")
    d_abort = c.number(c.get(d, "d_abort", ""), "d_abort", minimum=0.0, strict=True)
    ee_speed = c.number(c.get(d, "ee_speed", ""), "ee_speed", minimum=0.0, strict=True)
    goal_radius = c.number(c.get(d, "goal_radius", ""), "goal_radius", minimum=0.0, strict=True)
    max_steps = c.integer(c.get(d, "max_steps", ""), "max_steps", minimum=1)
    link_radius = c.number(c.get(d, "link_radius", ""), "link_radius", minimum=0.0)
    max_joint_speed = c.number(
        d.get("max_joint_speed", DEFAULT_MAX_JOINT_SPEED),
        "max_joint_speed",
        minimum=0.0,
        strict=True,
    )
    fd = c.table(c.get(d, "fields", ""), "fields")
    c.keys(fd, _FIELD_KEYS, "fields")
    defaults = _read_field(c, fd, "fields", None)

    raw_prims = c.get(d, "primitive", "")
    if not isinstance(raw_prims, list) or not raw_prims:
        raise c.fail("primitive", "expected a non-empty array of [[primitive]] tables")
    parsed = [_read_primitive(c, p, i, defaults) for i, p in enumerate(raw_prims)]
    openings = [i for i, p in enumerate(parsed) if p[0] == "opening"]
    if len(openings) > 1:
        raise c.fail(f"primitive[{openings[1]}]", "a scene has at most one opening")

    segs = [_build_walls(c, p[0], p[2], i, p[3]) for i, p in enumerate(parsed)]
    flat = [(i, j, a, b) for i, ss in enumerate(segs) for j, (a, b) in enumerate(ss)]
    for i, j, a, b in flat:
        if float(np.hypot(*(b - a))) <= _EPS:
            raise c.fail(f"primitive[{i}]", f"wall {j} has zero length")
    for m, (i1, j1, a1, b1) in enumerate(flat):
        for i2, j2, a2, b2 in flat[m + 1 :]:
            if segments_conflict(a1, b1, a2, b2, eps=_EPS):
                raise c.fail(
                    f"primitive[{i2}]",
                    f"wall {j2} crosses or overlaps wall {j1} of primitive[{i1}] "
                    f"({parsed[i1][1]!r})",
                )

    # The enclosure's side of the gate: where the other walls' endpoints lie.
    inward: FloatArray | None = None
    gate: FloatArray | None = None
    if openings:
        k = openings[0]
        ga, gb = parsed[k][2]["from"], parsed[k][2]["to"]
        gate = _readonly([ga, gb])
        t = (gb - ga) / float(np.hypot(*(gb - ga)))
        left = np.array([-t[1], t[0]])
        others = [p for i, _, a, b in flat if i != k for p in (a, b)]
        side_in = side_of_line(ga, gb, np.mean(others, axis=0)) if others else 0.0
        side_base = side_of_line(ga, gb, base)
        if abs(side_in) > _EPS:
            if side_base * side_in >= 0 or abs(side_base) <= _EPS:
                raise c.fail(
                    "base",
                    f"the base {base.tolist()} must be outside the enclosure: strictly on the "
                    f"far side of the opening's gate line (primitive[{k}]) from the enclosure",
                )
            inward = left if side_in > 0 else -left
        else:
            if abs(side_base) <= _EPS:
                raise c.fail("base", "the base lies on the opening's gate line")
            inward = -left if side_base > 0 else left

    primitives: list[Primitive] = []
    for i, (kind, pname, geo, fld, holds, pole_in) in enumerate(parsed):
        pole: FloatArray | None = None
        if isinstance(pole_in, np.ndarray):
            pole = pole_in
        elif pole_in is None and kind == "opening":
            ga, gb = geo["from"], geo["to"]
            depth = geo.get("pole_depth", 0.25 * float(np.hypot(*(gb - ga))))
            assert inward is not None
            pole = _readonly(0.5 * (ga + gb) + depth * inward)
        if holds:
            pole = None
        spec: list[tuple[str, Any]] = [(k, v) for k, v in geo.items()]
        if pole_in is not None:
            spec.append(("pole", pole_in))
        walls = tuple(Wall(_readonly(a), _readonly(b), fld, i) for a, b in segs[i])
        primitives.append(
            Primitive(
                kind=kind,
                name=pname,
                walls=walls,
                pole=pole,
                gate=gate if kind == "opening" else None,
                field=fld,
                holds_target=holds,
                spec=tuple(spec),
            )
        )

    td = c.table(c.get(d, "target", ""), "target")
    c.keys(td, _TARGET_KEYS, "target")
    tpath = c.points(c.get(td, "path", "target"), "target.path", min_count=1)
    if "region" in td:
        region = c.points(td["region"], "target.region", min_count=3)
    else:
        lo, hi = tpath.min(axis=0), tpath.max(axis=0)
        region = _readonly([[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]])
    spacing = ee_speed
    if "spacing" in td:
        spacing = c.number(td["spacing"], "target.spacing", minimum=0.0, strict=True)
    target = Target(tpath, region, spacing)
    if point_in_polygon(base[0], base[1], region):
        raise c.fail("base", f"the base {base.tolist()} lies inside the target region")

    total = float(sum(design))
    for i, p in enumerate(primitives):
        if p.pole is not None and float(np.hypot(*(p.pole - base))) > total:
            raise c.fail(
                f"primitive[{i}].pole",
                f"unreachable: {float(np.hypot(*(p.pole - base))):.1f} cm from the base, "
                f"initial design total length {total:.1f} cm",
            )
    for j, p in enumerate(tpath):
        dist = float(np.hypot(*(p - base)))
        if dist > total:
            raise c.fail(
                f"target.path[{j}]",
                f"target workspace unreachable: {dist:.1f} cm from the base, "
                f"initial design total length {total:.1f} cm",
            )

    return Scene(
        name=name,
        path=path,
        source_hash=source_hash,
        description=description,
        base=base,
        initial_angles=_readonly(angles),
        initial_design=tuple(design),
        d_abort=d_abort,
        ee_speed=ee_speed,
        goal_radius=goal_radius,
        max_steps=max_steps,
        link_radius=link_radius,
        max_joint_speed=max_joint_speed,
        primitives=tuple(primitives),
        target=target,
        fields=defaults,
    )


def load_scene_bytes(raw: bytes, *, source: str = "<bytes>", path: Path | None = None) -> Scene:
    """Parse and validate TOML bytes.

    Raises:
        SceneError: for empty or undecodable bytes, invalid TOML, or invalid content.
    """
    digest = hashlib.sha256(raw).hexdigest()
    if not raw.strip():
        raise SceneError(f"{source}: scene: empty file")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise SceneError(f"{source}: scene: not UTF-8 text ({exc})") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise SceneError(f"{source}: scene: invalid TOML: {exc}") from None
    except Exception as exc:  # tomllib can raise others on odd input
        raise SceneError(f"{source}: scene: invalid TOML: {exc!r}") from None
    return parse_scene(data, source=source, path=path, source_hash=digest)


def read_scene(path: str | Path) -> Scene:
    """Read and validate a scene file.

    Raises:
        SceneError: if the file cannot be read or is invalid.
    """
    p = Path(path)
    try:
        raw = p.read_bytes()
    except OSError as exc:
        raise SceneError(f"{p}: cannot read: {exc.strerror or exc}") from None
    return load_scene_bytes(raw, source=str(p), path=p)
