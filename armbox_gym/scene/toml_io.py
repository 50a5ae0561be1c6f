"""Reading, validating and writing scene files (TOML); the format is in :mod:`.parts`.

Validation raises :class:`~armbox_gym.scene.model.SceneError` naming the file, the key
(``primitive[3].from``) and the problem: unknown key (with the nearest known one), wrong type,
missing field, NaN/inf/negative values, a repelling angle outside {0, +-45, +-90}, garbage bytes
or invalid TOML, and the geometry checks (:func:`~armbox_gym.scene.model.build_scene`): no
zero-length wall; no two walls crossing in their interiors or overlapping collinearly (touching
at endpoints and T-junctions are allowed); at most one opening; the base outside (strictly on
the far side of the opening's gate line from the other walls, and not inside the target
region); the initial design long enough to reach every route pole and target-path point (a
position singularity, paper section 3.1); the initial pose clear (no link across a wall, no
obstacle-avoidance point or end effector within ``d_abort``) and the target path clear (through
no wall, no point or subgoal inside a ledge's shelf or within ``d_abort`` of a wall; see
:mod:`~armbox_gym.scene.clearance`); every number within +-1e6 (cm). Degrees that look like
radians (every ``initial_angles_deg`` within +-pi) warn with
:class:`~armbox_gym.scene.validation.SceneWarning`.

Writing: :func:`scene_to_toml` gives text that reads back to an equal scene (with an equal
``source_hash``); :func:`write_scene` writes it to a file.
"""

from __future__ import annotations

import dataclasses
import os
import stat
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from armbox_gym.core.files import atomic_write_text
from armbox_gym.scene.hardware import HARDWARE_KEYS, HARDWARE_UNITS, Hardware, read_hardware
from armbox_gym.scene.model import (
    DEFAULT_MAX_JOINT_SPEED,
    Field,
    PrimitiveSpec,
    Scene,
    SceneError,
    Target,
    build_scene,
)
from armbox_gym.scene.names import check_name
from armbox_gym.scene.setup_keys import check_base_region, check_setup_status
from armbox_gym.scene.validation import (
    FIELD_KEYS,
    GEOMETRY_KEYS,
    LINK_CROSSING_MODES,
    MAX_PRIMITIVES,
    SCALAR_KEYS,
    SELF_COLLISION_MODES,
    Checker,
    check_angles,
    check_avoid_points,
    check_field,
    check_geometry,
    check_kind,
    check_lengths,
    check_link_crossing,
    check_scalar,
    check_self_avoidance,
    check_self_collision,
    join,
    readonly,
    warn_if_radians,
)

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = [
    "MAX_SCENE_BYTES",
    "load_scene_bytes",
    "parse_scene",
    "read_scene",
    "scene_to_toml",
    "toml_value",
    "write_scene",
]

MAX_SCENE_BYTES = 1 << 20
"""The largest scene file read, bytes (1 MiB): 5,000 walls take about 400 KB."""

_BOM = b"\xef\xbb\xbf"
"""The UTF-8 byte order mark some editors put at the start of a file (accepted, skipped)."""

_COMMON_KEYS = ("kind", "name", "pole", "holds_target")
_TOP_KEYS = (
    "name",
    "description",
    "base",
    "initial_angles_deg",
    "initial_angles",
    "initial_design",
    *SCALAR_KEYS,
    "fields",
    "primitive",
    "target",
    "link_crossing",
    "self_collision",
    "self_avoidance",
    "avoid_points",
    *HARDWARE_KEYS,
    "base_region",
    "setup_status",
)
_TARGET_KEYS = ("path", "region", "spacing")


# ------------------------------------------------------------------------------ reading


def parse_scene(
    data: Any,
    *,
    source: str = "<scene>",
    path: Path | None = None,
    source_hash: str = "",
    check_start: bool = True,
) -> Scene:
    """Validate a scene dict (as parsed from TOML) and build a :class:`Scene`.

    Args:
        data: the parsed TOML document.
        source: how to name the file in error messages.
        path: the file it came from, if any.
        source_hash: the identity to record; empty (the default) for the scene's content hash
            (:meth:`Scene.content_hash`).
        check_start: check the initial pose (default). ``armbox setup`` reads a new
            enclosure's file with False: it searches the start pose, so the file's may be
            anything, or left out (then a straight arm, all angles 0).

    Raises:
        SceneError: for any invalid content, naming ``source``, the key and the problem.
    """
    try:
        return _parse(data, Checker(source), path, source_hash, check_start)
    except SceneError:
        raise
    except Exception as exc:  # a safety net: never leak a traceback from deep inside
        raise SceneError(f"{source}: unexpected invalid content ({exc!r})") from exc


def _default_name(path: Path | None) -> str:
    """The name of a scene whose file gives none: the file's stem (display text only)."""
    return path.stem if path is not None else "scene"


def _parse(
    data: Any, c: Checker, path: Path | None, source_hash: str, check_start: bool = True
) -> Scene:
    d = _read_top(c, data)
    name = check_name(c, d["name"], "name") if "name" in d else _default_name(path)
    description = c.string(d.get("description", ""), "description")
    base = c.point(c.get(d, "base", ""), "base")
    design = check_lengths(c, c.get(d, "initial_design", ""), "initial_design")
    if not check_start and "initial_angles_deg" not in d and "initial_angles" not in d:
        angles = readonly(np.zeros(len(design)))
    else:
        angles = _read_angles(c, d, len(design))
    scalars = _read_scalars(c, d)
    defaults = _read_defaults(c, d)
    primitives = _read_primitives(c, d, defaults)
    target = _read_target(c, d, float(scalars["ee_speed"]))
    scene = build_scene(
        c,
        name=name,
        description=description,
        base=base,
        initial_angles=angles,
        initial_design=design,
        scalars=scalars,
        fields=defaults,
        primitives=primitives,
        target=target,
        path=path,
        source_hash=source_hash,
        angles_key="initial_angles_deg" if "initial_angles_deg" in d else "initial_angles",
        check_start=check_start,
        link_crossing=check_link_crossing(c, d.get("link_crossing", LINK_CROSSING_MODES[0])),
        hardware=read_hardware(c, d),
        self_collision=check_self_collision(c, d.get("self_collision", SELF_COLLISION_MODES[0])),
        self_avoidance=check_self_avoidance(c, d.get("self_avoidance")),
        avoid_points=check_avoid_points(c, d.get("avoid_points", "paper")),
    )
    region = check_base_region(c, d.get("base_region"), base)
    status = check_setup_status(c, d.get("setup_status", ""))
    if region is None and not status:
        return scene
    # the hash covers the new keys: recompute it unless the caller gave one
    return dataclasses.replace(
        scene, base_region=region, setup_status=status, source_hash=source_hash
    )


def _read_top(c: Checker, data: Any) -> Mapping[str, Any]:
    """The document: a non-empty table of known top-level keys."""
    d = c.table(data, "scene")
    if not d:
        raise c.fail("scene", "empty file (no keys)")
    c.keys(d, _TOP_KEYS, "")
    return d


def _read_angles(c: Checker, d: Mapping[str, Any], n: int) -> np.ndarray:
    """The initial joint angles in rad, from ``initial_angles_deg`` or ``initial_angles``."""
    if ("initial_angles_deg" in d) == ("initial_angles" in d):
        raise c.fail("initial_angles_deg", "give exactly one of initial_angles_deg, initial_angles")
    key = "initial_angles_deg" if "initial_angles_deg" in d else "initial_angles"
    values = check_angles(c, d[key], key, n)
    if key == "initial_angles_deg":
        warn_if_radians(c, key, values)
    angles = np.array(values, dtype=np.float64)
    return readonly(np.radians(angles) if key == "initial_angles_deg" else angles)


def _read_scalars(c: Checker, d: Mapping[str, Any]) -> dict[str, float | int]:
    """The scalar settings; ``max_joint_speed`` may be omitted (default 0.25 rad per step)."""
    out: dict[str, float | int] = {}
    for key in SCALAR_KEYS:
        if key == "max_joint_speed":
            value = d.get(key, DEFAULT_MAX_JOINT_SPEED)
        else:
            value = c.get(d, key, "")
        out[key] = check_scalar(c, key, value)
    return out


def _read_defaults(c: Checker, d: Mapping[str, Any]) -> Field:
    """The ``[fields]`` table: every field key required."""
    fd = c.table(c.get(d, "fields", ""), "fields")
    c.keys(fd, FIELD_KEYS, "fields")
    return Field(**check_field(c, fd, "fields", None))


def _read_primitives(c: Checker, d: Mapping[str, Any], defaults: Field) -> list[PrimitiveSpec]:
    """The ``[[primitive]]`` tables in file order."""
    raw = c.get(d, "primitive", "")
    if not isinstance(raw, list) or not raw:
        raise c.fail("primitive", "expected a non-empty array of [[primitive]] tables")
    if len(raw) > MAX_PRIMITIVES:
        raise c.fail("primitive", f"at most {MAX_PRIMITIVES:,} primitives, got {len(raw):,}")
    return [_read_primitive(c, p, i, defaults) for i, p in enumerate(raw)]


def _read_primitive(c: Checker, d: Any, i: int, defaults: Field) -> PrimitiveSpec:
    """One ``[[primitive]]`` table: kind, name, field, holds_target, geometry and pole."""
    where = f"primitive[{i}]"
    d = c.table(d, where)
    kind = check_kind(c, c.get(d, "kind", where), where)
    allowed = _COMMON_KEYS + GEOMETRY_KEYS[kind] + (FIELD_KEYS if kind != "attractor" else ())
    c.keys(d, allowed, where)
    name = check_name(c, d.get("name", f"{kind}{i}"), join(where, "name"))
    holds = c.boolean(d.get("holds_target", False), join(where, "holds_target"))
    if holds and "angle_deg" in d and d["angle_deg"] != 90:
        raise c.fail(join(where, "angle_deg"), "holds_target forces a repelling angle of 90")
    fld = Field(**check_field(c, d, where, defaults))
    if holds:
        fld = dataclasses.replace(fld, angle_deg=90.0)
    geo = check_geometry(c, kind, d, where)
    pole: Any = None  # None: omitted; False: disabled; array: given
    if "pole" in d:
        pole = False if d["pole"] is False else c.point(d["pole"], join(where, "pole"))
    if kind == "attractor" and not isinstance(pole, np.ndarray):
        raise c.fail(join(where, "pole"), "an attractor needs a pole [x, y]")
    return PrimitiveSpec(kind, name, geo, fld, holds, pole)


def _read_target(c: Checker, d: Mapping[str, Any], ee_speed: float) -> Target:
    """The ``[target]`` table; ``region`` defaults to the path's bounding box, spacing to V_e."""
    td = c.table(c.get(d, "target", ""), "target")
    c.keys(td, _TARGET_KEYS, "target")
    tpath = c.points(c.get(td, "path", "target"), "target.path", min_count=1)
    if "region" in td:
        region = c.points(td["region"], "target.region", min_count=3)
    else:
        lo, hi = tpath.min(axis=0), tpath.max(axis=0)
        region = readonly([[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]])
    spacing = ee_speed
    if "spacing" in td:
        spacing = c.number(td["spacing"], "target.spacing", minimum=0.0, strict=True)
    return Target(tpath, region, spacing)


def load_scene_bytes(
    raw: bytes, *, source: str = "<bytes>", path: Path | None = None, check_start: bool = True
) -> Scene:
    """Parse and validate TOML bytes (``check_start``: as :func:`parse_scene`'s).

    A UTF-8 byte order mark at the start is skipped.

    Raises:
        SceneError: for empty or undecodable bytes, invalid TOML, or invalid content.
    """
    raw = raw.removeprefix(_BOM)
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
    return parse_scene(data, source=source, path=path, check_start=check_start)


def read_scene(path: str | Path, *, check_start: bool = True) -> Scene:
    """Read and validate a scene file (``check_start``: as :func:`parse_scene`'s).

    Only a regular file of at most :data:`MAX_SCENE_BYTES` is read (:func:`_read_limited`).

    Raises:
        SceneError: if the file cannot be read, is not a regular file, is too large, or is
            invalid.
    """
    p = Path(path)
    raw = _read_limited(p)
    return load_scene_bytes(raw, source=str(p), path=p, check_start=check_start)


def _read_limited(p: Path) -> bytes:
    """The bytes of ``p``, refused before reading unless a regular file of <= 1 MiB.

    A FIFO would block the read for ever and a device such as ``/dev/zero`` never ends, so
    the file's type and size are checked with ``os.stat`` first, and at most one byte more
    than the limit is read (a file growing meanwhile is refused too).
    """
    try:
        info = os.stat(p)
        if not stat.S_ISREG(info.st_mode):
            kind = "a folder" if stat.S_ISDIR(info.st_mode) else "a FIFO, device or socket"
            raise SceneError(f"{p}: scene: not a regular file ({kind})")
        if info.st_size > MAX_SCENE_BYTES:
            raise SceneError(
                f"{p}: scene: file too large ({info.st_size:,} bytes; at most "
                f"{MAX_SCENE_BYTES:,} bytes, 1 MiB)"
            )
        with open(p, "rb") as f:
            raw = f.read(MAX_SCENE_BYTES + 1)
    except OSError as exc:
        raise SceneError(f"{p}: cannot read: {exc.strerror or exc}") from None
    if len(raw) > MAX_SCENE_BYTES:
        raise SceneError(f"{p}: scene: file too large (more than {MAX_SCENE_BYTES:,} bytes)")
    return raw


# ------------------------------------------------------------------------------ writing


def scene_to_toml(scene: Scene, *, start_pose: bool = True) -> str:
    """The scene as TOML text that reads back to an equal :class:`Scene` (equal hash too).

    Angles are written in radians (``initial_angles``, with degrees in a comment); a
    primitive's field keys only where they differ from ``[fields]``. ``start_pose=False``
    leaves the initial angles out (a scene for ``armbox setup``, which searches them; read
    back with ``check_start=False`` it is equal again if its angles were all 0).
    """
    out = [
        f"# Scene {scene.name!r}, written by armbox_gym.scene.toml_io.scene_to_toml.",
        "# Units: cm; angles in radians unless the key ends in _deg.",
        f"name = {toml_value(scene.name)}",
        f"description = {toml_value(scene.description)}",
        f"base = {toml_value(scene.base)}",
    ]
    if start_pose:
        out.append(
            f"initial_angles = {toml_value(scene.initial_angles)}"
            f"  # deg: {toml_value(np.round(np.degrees(scene.initial_angles), 6))}"
        )
    out.append(f"initial_design = {toml_value(scene.initial_design)}")
    for key in SCALAR_KEYS:
        out.append(f"{key} = {toml_value(getattr(scene, key))}")
    if scene.link_crossing != LINK_CROSSING_MODES[0]:
        out.append(f"link_crossing = {toml_value(scene.link_crossing)}")
    if scene.self_collision != SELF_COLLISION_MODES[0]:
        out.append(f"self_collision = {toml_value(scene.self_collision)}")
    if scene.base_region is not None:
        out.append(f"base_region = {toml_value(scene.base_region)}  # cm")
    if scene.setup_status:
        out.append(f"setup_status = {toml_value(scene.setup_status)}")
    if scene.self_avoidance is not None:  # beyond the paper: the controller pushes links apart
        sa = scene.self_avoidance
        out.append(
            f"self_avoidance = {{ thickness = {toml_value(sa.thickness)}, strength = "
            f"{toml_value(sa.strength)}, exponent = {toml_value(sa.exponent)} }}"
            "  # cm, fraction of ee_speed, shape"
        )
    if scene.avoid_points != "paper":  # beyond the paper: more obstacle-avoidance points
        out.append(f"avoid_points = {toml_value(scene.avoid_points)}")
    default = Hardware()
    for key in HARDWARE_KEYS:  # the arm as built: only the keys given, with their units
        v = getattr(scene.hardware, key)
        if key == "joint_limits_deg" and v is not None and len(v) == 1:
            v = v[0]  # one pair for every joint: [low, high]
        if v != getattr(default, key):
            out.append(f"{key} = {toml_value(v)}  # {HARDWARE_UNITS[key]}")
    out += ["", "[fields]"]
    for key in FIELD_KEYS:
        out.append(f"{key} = {toml_value(getattr(scene.fields, key))}")
    for prim in scene.primitives:
        out += ["", "[[primitive]]", f"kind = {toml_value(prim.kind)}"]
        out.append(f"name = {toml_value(prim.name)}")
        for k, v in prim.spec:
            out.append(f"{k} = {toml_value(v)}")
        if prim.holds_target:
            out.append("holds_target = true")
        if prim.kind != "attractor":  # an attractor has no walls, so no field keys
            for key in FIELD_KEYS:
                v = getattr(prim.field, key)
                if key == "angle_deg" and prim.holds_target:
                    continue
                if v != getattr(scene.fields, key):
                    out.append(f"{key} = {toml_value(v)}")
    out += ["", "[target]", f"path = {toml_value(scene.target.path)}"]
    out.append(f"region = {toml_value(scene.target.region)}")
    out.append(f"spacing = {toml_value(scene.target.spacing)}")
    return "\n".join(out) + "\n"


def write_scene(scene: Scene, path: str | Path, *, header: str = "") -> Path:
    """Write :func:`scene_to_toml` text to ``path`` (UTF-8, atomically) after ``header``.

    ``header`` is comment lines (``# ...``), each ending in a newline.

    Returns:
        The path written.
    """
    return atomic_write_text(path, header + scene_to_toml(scene))


_TOML_ESCAPES = {'"': '\\"', "\\": "\\\\", "\b": "\\b", "\t": "\\t", "\n": "\\n"}
_TOML_ESCAPES |= {"\f": "\\f", "\r": "\\r"}


def toml_string(text: str) -> str:
    r"""A TOML basic string of ``text``: every Unicode character round-trips through tomllib.

    TOML (1.0, "Basic strings") forbids only the quotation mark, the backslash and the control
    characters U+0000-U+001F and U+007F unescaped; those are escaped (``\n``, ``\u0000``),
    everything else, an emoji included, is written as itself (the file is UTF-8). ``json.dumps``
    is not TOML: it writes an emoji as a surrogate pair (``\ud83d\ude00``), which TOML
    refuses. A lone surrogate (not a Unicode scalar value, so not storable in any TOML file) is
    refused with ``ValueError``.

    >>> toml_string('say "hi"\n')
    '"say \\"hi\\"\\n"'
    """
    out = []
    for ch in text:
        code = ord(ch)
        if ch in _TOML_ESCAPES:
            out.append(_TOML_ESCAPES[ch])
        elif code < 0x20 or code == 0x7F:
            out.append(f"\\u{code:04X}")
        elif 0xD800 <= code <= 0xDFFF:
            raise ValueError(f"cannot write a lone surrogate (U+{code:04X}) to TOML")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def toml_value(v: Any) -> str:
    """One value as TOML: booleans, integers, floats (exact ``repr``), strings and arrays.

    Raises:
        TypeError: for anything else.

    >>> toml_value([1, 0.5, "a", True])
    '[1, 0.5, "a", true]'
    """
    if isinstance(v, np.ndarray):
        v = v.tolist()
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, str):
        return toml_string(v)
    if isinstance(v, list | tuple):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")
