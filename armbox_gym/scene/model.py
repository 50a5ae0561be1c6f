"""Scenes: an enclosure built from simulation primitives, an arm's start, and a target workspace.

A scene is data (a TOML file in ``armbox_gym/scene/shipped/``); this module holds it in memory
and knows neither files, pymunk nor gymnasium: :mod:`armbox_gym.scene.toml_io` reads and
writes the files, and :mod:`armbox_gym.sim.world` builds the physics world from a
:class:`Scene`. Every scene is built by :func:`build_scene`, which runs the geometry checks of
:mod:`armbox_gym.scene.validation`, whether it comes from a file or from :meth:`Scene.replace`.

Units: centimetres (cm) for every length and position, radians for angles held in memory.
Angles in files are in degrees where the key ends in ``_deg`` (``initial_angles_deg``,
``angle_deg``); ``initial_angles`` (radians) is accepted instead of ``initial_angles_deg``.

Primitives (paper section 3, Fig. 8), each a piece of enclosure made of wall segments:

``wall`` / ``ceiling``
    One straight wall ``from`` -> ``to``.
``opening``
    The gap the arm enters through: ``from`` and ``to`` are the ends of the gap, ``stub``
    (cm, >= 0) the length of the wall stub on each side, on the same line. The gap segment
    ``from`` -> ``to`` is the *gate*: the end effector's first pose beyond its line is t0.
    Its default pole lies ``pole_depth`` cm (default a quarter of the gap width) inside the
    gap's midpoint.
``corner``
    Two walls ``from`` -> ``vertex`` -> ``to``.
``ledge``
    A shelf sticking out of a wall: ``at`` (a point on the host wall, the middle of the
    shelf's root), ``direction`` (the way it sticks out, any non-zero vector), ``depth`` (cm)
    and ``shelf_thickness`` (cm, the shelf material; not called ``thickness``, which is the
    repelling-field override). It is a thin rectangle of three walls; the fourth side lies on
    the host wall.
``attractor``
    No walls, just a ``pole`` (a local attractor, paper Example 2).

Each primitive may override the ``[fields]`` defaults with ``thickness``, ``strength``,
``angle_deg`` and ``exponent``, and may set ``pole = [x, y]`` or ``pole = false``. The route of
attractive poles is the enabled poles in file order. A primitive with ``holds_target = true``
holds the goal or fixed trajectory: its pole is disabled and its repelling angle is 90 degrees
(paper, note to Fig. 8). There is no automatic detection; the flag is explicit.

Repelling direction (eq. 23): each wall is oriented from its first point to its second, with
unit tangent ``t``; ``n`` is the unit normal at the nearest point pointing into free space (from
the wall toward the obstacle-avoidance point). For a repelling angle ``a`` (degrees),
``u = cos|a| * sign(a) * t + sin|a| * n`` with ``sign(0) = +1``: 90 (and -90) pushes straight
away from the wall, 0 along the wall's direction, 45 half away and half along it, and -45 half
away and half against the wall's direction.

Link crossing: the optional top-level key ``link_crossing`` says what a link whose centre line
crosses a wall's (at the end of a step) counts as: ``"crash"`` (the default: the link went to
the far side of the wall) or ``"minor_hit"`` (a mid-link touch, as the paper counted it; to
compare with its counts). See :class:`armbox_gym.sim.task.TestTrajectory` for every outcome.

Reading, validating and writing files is :mod:`armbox_gym.scene.toml_io`; it raises
:class:`SceneError` naming the file, the key and the problem (and :meth:`Scene.replace` the same
errors, naming the modified scene).
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
from collections.abc import Mapping, Sequence
from collections.abc import Set as AbstractSet
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from armbox_gym.core.controller import repelling_weights
from armbox_gym.core.types import Design, FloatArray
from armbox_gym.scene.validation import (
    FIELD_KEYS,
    KINDS,
    LINK_CROSSING_MODES,
    REPELLING_ANGLES_DEG,
    SCALAR_KEYS,
    Checker,
    SceneError,
    check_angles,
    check_base_outside_target,
    check_field,
    check_geometry,
    check_kind,
    check_lengths,
    check_link_crossing,
    check_reach,
    check_scalar,
    check_walls,
    gate_inward,
    primitive_segments,
    readonly,
)

__all__ = [
    "DEFAULT_MAX_JOINT_SPEED",
    "KINDS",
    "REPELLING_ANGLES_DEG",
    "Field",
    "Primitive",
    "PrimitiveSpec",
    "Scene",
    "SceneError",
    "Target",
    "Wall",
    "build_scene",
]


DEFAULT_MAX_JOINT_SPEED = 0.25
"""Default ``max_joint_speed`` of a scene, rad per step.

Above it a commanded joint velocity is "excessive" (the singular outcome). It is also the
``ArmBox-v0`` action scale: a power of two, so that scaling an action by it and back is exact in
floating point (the baseline policy reproduces ``evaluate_design`` bit for bit).
"""


def _key(value: Any) -> Any:
    """A hashable, comparable stand-in for a value that may hold numpy arrays."""
    if isinstance(value, np.ndarray):
        return ("nd", value.shape, tuple(value.ravel().tolist()))
    if isinstance(value, tuple | list):
        return tuple(_key(v) for v in value)
    return value


class _ArrayEq:
    """Value equality and hashing for frozen dataclasses that hold numpy arrays."""

    def _cmp_key(self) -> tuple[Any, ...]:
        return tuple(
            _key(getattr(self, f.name))
            for f in dataclasses.fields(self)  # type: ignore[arg-type]
            if f.compare
        )

    def __eq__(self, other: object) -> bool:
        if type(other) is not type(self):
            return NotImplemented
        return self._cmp_key() == other._cmp_key()

    def __hash__(self) -> int:
        return hash(self._cmp_key())


@dataclass(frozen=True)
class Field:
    """A repelling field's parameters (eqs. 23-24).

    Attributes:
        thickness: t_j, how far the field extends from the wall, cm (> 0).
        strength: V_j, scale of the repelling speed relative to V_e, dimensionless (>= 0).
        angle_deg: repelling angle in degrees, one of -90, -45, 0, 45, 90.
        exponent: E, shape of the fall-off over the field (> 0).

    >>> Field(30.0, 0.6, 90.0, 1.0).direction(np.array([1.0, 0.0]), np.array([0.0, 1.0]))
    array([0., 1.])
    """

    thickness: float
    strength: float
    angle_deg: float
    exponent: float

    @property
    def weights(self) -> tuple[float, float]:
        """(tangent weight, normal weight): u = w_t * t + w_n * n (see module docstring)."""
        w_t, w_n = repelling_weights(math.radians(self.angle_deg))
        return float(w_t), float(w_n)

    def direction(self, tangent: FloatArray, normal: FloatArray) -> FloatArray:
        """Unit repelling direction u (eq. 23) from a wall's tangent and free-space normal.

        Args:
            tangent: (2,) or (k, 2) unit tangents along the wall's orientation.
            normal: (2,) or (k, 2) unit normals pointing into free space.

        Returns:
            (2,) or (k, 2) unit directions.
        """
        w_t, w_n = self.weights
        return w_t * np.asarray(tangent) + w_n * np.asarray(normal)


@dataclass(frozen=True, eq=False)
class Wall(_ArrayEq):
    """One straight wall segment of the enclosure.

    Attributes:
        a: (2,) first point, cm.
        b: (2,) second point, cm (the wall's orientation is a -> b).
        field: the wall's repelling field.
        primitive: index of the primitive the wall belongs to.
    """

    a: FloatArray
    b: FloatArray
    field: Field
    primitive: int

    @property
    def tangent(self) -> FloatArray:
        """(2,) unit direction a -> b."""
        d = self.b - self.a
        return d / float(np.hypot(d[0], d[1]))

    @property
    def length(self) -> float:
        """Length in cm."""
        return float(np.hypot(*(self.b - self.a)))


@dataclass(frozen=True, eq=False)
class Primitive(_ArrayEq):
    """A simulation primitive (paper Fig. 8): walls, an optional pole, an optional gate.

    Attributes:
        kind: one of :data:`KINDS`.
        name: a label (from the file, default ``"<kind><index>"``).
        walls: the primitive's wall segments.
        pole: (2,) attractive pole in cm, or None if disabled.
        gate: (2, 2) gate segment (``opening`` only), else None.
        field: the repelling field of all its walls.
        holds_target: whether the target workspace lies in this primitive.
        spec: the primitive's own keys from the file (geometry, ``pole``), normalised; what
            :func:`~armbox_gym.scene.toml_io.scene_to_toml` writes and :meth:`Scene.replace`
            rebuilds the walls and the pole from.
    """

    kind: str
    name: str
    walls: tuple[Wall, ...]
    pole: FloatArray | None
    gate: FloatArray | None
    field: Field
    holds_target: bool = False
    spec: tuple[tuple[str, Any], ...] = ()


@dataclass(frozen=True, eq=False)
class Target(_ArrayEq):
    """The target workspace: a path along its walls that the end effector follows.

    Attributes:
        path: (k, 2) polyline, cm; reaching ``path[0]`` is t1.
        region: (m, 2) polygon for drawing (default: the path's bounding box), cm.
        spacing: subgoal spacing along the path, cm.
    """

    path: FloatArray
    region: FloatArray
    spacing: float

    def subgoals(self) -> FloatArray:
        """Closely spaced subgoals: the path resampled every ``spacing`` cm (section 3).

        Returns:
            (s, 2) points in cm, starting at ``path[0]`` and ending at ``path[-1]``.

        >>> Target(np.array([[0.0, 0], [10, 0]]), np.zeros((4, 2)), 4.0).subgoals()[:, 0]
        array([ 0.,  4.,  8., 10.])
        """
        p = self.path
        if len(p) == 1:
            return p.copy()
        seg = np.hypot(*np.diff(p, axis=0).T)
        s = np.concatenate([[0.0], np.cumsum(seg)])
        total = float(s[-1])
        if total <= 0.0:
            return p[:1].copy()
        n = int(math.floor(total / self.spacing + 1e-9))
        stations = np.arange(n + 1) * self.spacing
        if total - stations[-1] > 1e-9:
            stations = np.append(stations, total)
        return np.column_stack([np.interp(stations, s, p[:, 0]), np.interp(stations, s, p[:, 1])])


@dataclass(frozen=True, eq=False)
class Scene(_ArrayEq):
    """A validated scene; build one with ``armbox_gym.scene.library.load_scene``.

    Equality ignores ``path`` and ``source_hash``; equal scenes have equal ``source_hash``.

    Attributes:
        name: the scene's name.
        path: the file it was read from, or None.
        source_hash: sha256 hex digest of the scene's content (:meth:`content_hash`: every
            compared field, so independent of the file's comments and layout); the identity
            results are stored and cached under. Built with ``""``, it is computed.
        description: free text.
        base: (2,) arm base, cm (outside the enclosure).
        initial_angles: (n,) relative joint angles, rad.
        initial_design: n link lengths, cm.
        d_abort: d_ABORT, distance to the enclosure that counts as a crash, cm.
        ee_speed: V_e, end-effector speed, cm per step.
        goal_radius: a goal or subgoal is reached within this distance, cm.
        max_steps: step limit of a test trajectory.
        link_radius: half thickness of the links, cm.
        max_joint_speed: joint speed above which a commanded velocity is excessive (the
            "singular" outcome) and the ``ArmBox-v0`` action scale, rad per step. Optional in a
            file (default 0.25); a power of two keeps action scaling exact.
        primitives: the enclosure's primitives in file order.
        target: the target workspace.
        fields: the ``[fields]`` defaults.
        link_crossing: what a link crossing a wall at the end of a step counts as:
            ``"crash"`` (default) or ``"minor_hit"`` (the paper's count). Optional in a file;
            left out of :meth:`content_hash` at its default, so scenes without the key keep
            their identity.
    """

    name: str
    path: Path | None = field(compare=False)
    source_hash: str = field(compare=False)
    description: str
    base: FloatArray
    initial_angles: FloatArray
    initial_design: Design
    d_abort: float
    ee_speed: float
    goal_radius: float
    max_steps: int
    link_radius: float
    primitives: tuple[Primitive, ...]
    target: Target
    fields: Field
    max_joint_speed: float = DEFAULT_MAX_JOINT_SPEED
    link_crossing: str = LINK_CROSSING_MODES[0]

    @cached_property
    def walls(self) -> tuple[Wall, ...]:
        """All walls of all primitives, flat, in file order (the wall index used everywhere)."""
        return tuple(w for p in self.primitives for w in p.walls)

    @cached_property
    def route(self) -> FloatArray:
        """(p, 2) the enabled attractive poles in file order, cm."""
        poles = [p.pole for p in self.primitives if p.pole is not None]
        return readonly(np.reshape(poles, (-1, 2)))

    @cached_property
    def gate(self) -> FloatArray | None:
        """(2, 2) the opening's gate segment (t0 detection), or None without an opening."""
        for p in self.primitives:
            if p.gate is not None:
                return p.gate
        return None

    @property
    def total_length(self) -> float:
        """Total length of the initial design, cm."""
        return float(sum(self.initial_design))

    def reach_required(self) -> float:
        """The furthest distance from the base to a route pole or target-path point, cm.

        A design shorter than this cannot reach the task (a position singularity, sec. 3.1).
        """
        pts = np.vstack([self.route, self.target.path])
        return float(np.max(np.hypot(*(pts - self.base).T)))

    def beyond_gate(self, p: FloatArray | tuple[float, float]) -> bool:
        """Whether point p is strictly on the enclosure's side of the gate line (not the base's).

        The test trajectory's t0 is the first pose whose end effector is beyond the gate: it
        entered through the opening, or (for a design whose initial pose already reaches in)
        started inside. Always False without an opening.
        """
        frame = self._gate_frame
        if frame is None:
            return False
        ax, ay, nx, ny = frame
        return (float(p[0]) - ax) * nx + (float(p[1]) - ay) * ny > 0.0

    @cached_property
    def _gate_frame(self) -> tuple[float, float, float, float] | None:
        """(ax, ay, nx, ny): a point on the gate line and its normal pointing away from the base."""
        gate = self.gate
        if gate is None:
            return None
        a, b = gate[0], gate[1]
        d = b - a
        normal = np.array([-d[1], d[0]]) / float(np.hypot(d[0], d[1]))
        if float(np.dot(self.base - a, normal)) > 0.0:
            normal = -normal
        return float(a[0]), float(a[1]), float(normal[0]), float(normal[1])

    def __post_init__(self) -> None:
        if not self.source_hash:
            object.__setattr__(self, "source_hash", self.content_hash())

    def content_hash(self) -> str:
        """sha256 hex digest of the scene's content: equal scenes, equal digests.

        Every compared field, a primitive by what it is given (its walls and pole follow), so
        a scene, the same scene after :meth:`replace` and the same scene read back from its
        written file share it. Deterministic across processes (floats as float64 bytes).
        """
        return hashlib.sha256(repr(_canonical(self)).encode()).hexdigest()

    def replace(self, **changes: Any) -> Scene:
        """A modified, re-validated copy (``path=None``; ``source_hash`` of its content).

        The changed scene passes the loader's checks (value types and ranges, walls, gate,
        base, reach; see :mod:`armbox_gym.scene.validation`), its walls, poles and gate are
        rebuilt from the primitives' ``spec`` and ``field``, and a holds-target primitive keeps
        a repelling angle of 90 degrees. No file is written or read.

        Raises:
            SceneError: if the changed scene is invalid, naming ``"<name> (modified)"`` and the
                key.
            TypeError: for a name that is not a field of :class:`Scene`.
        """
        changed = dataclasses.replace(self, **changes)
        c = Checker(f"{self.name} (modified)")
        if "base" in changes or not _same_geometry(self.primitives, changed.primitives):
            return _rechecked(changed, c)
        return _rechecked_values(changed, c, changes.keys())

    def with_field(self, primitive: int, **changes: float) -> Scene:
        """A copy with one primitive's field changed (e.g. a tuned ``strength``)."""
        prims = list(self.primitives)
        prims[primitive] = dataclasses.replace(
            prims[primitive], field=dataclasses.replace(prims[primitive].field, **changes)
        )
        return self.replace(primitives=tuple(prims))


class PrimitiveSpec(NamedTuple):
    """A primitive as given (in a file or a :class:`Primitive`), before its walls are built.

    Attributes:
        kind: one of :data:`KINDS`.
        name: its label.
        geometry: its checked geometry keys (points and lengths in cm).
        field: its repelling field.
        holds_target: whether the target workspace lies in it.
        pole: (2,) pole in cm if given, False if disabled, None if omitted (an opening's
            default pole is then computed).
    """

    kind: str
    name: str
    geometry: Mapping[str, Any]
    field: Field
    holds_target: bool
    pole: FloatArray | bool | None


def build_scene(
    c: Checker,
    *,
    name: str,
    description: str,
    base: FloatArray,
    initial_angles: FloatArray,
    initial_design: Design,
    scalars: Mapping[str, float | int],
    fields: Field,
    primitives: Sequence[PrimitiveSpec],
    target: Target,
    path: Path | None = None,
    source_hash: str = "",
    link_crossing: str = LINK_CROSSING_MODES[0],
) -> Scene:
    """Build a :class:`Scene` from checked values, running the scene's geometry checks.

    The checks: at most one opening; no zero-length wall, no two walls crossing or
    overlapping; the base outside (beyond the opening's gate line, not in the target region);
    every pole and target-path point within the initial design's reach. An opening's omitted
    pole lies ``pole_depth`` cm (default a quarter of the gap) inside the gap's midpoint.

    Args:
        c: the checker naming the source in errors.
        name: the scene's name.
        description: free text.
        base: (2,) arm base, cm.
        initial_angles: (n,) relative joint angles, rad.
        initial_design: n link lengths, cm (checked).
        scalars: the :data:`SCALAR_KEYS` values (checked).
        fields: the ``[fields]`` defaults.
        primitives: the primitives in file order.
        target: the target workspace.
        path: the file the scene came from, if any.
        source_hash: the identity to record; ``""`` for :meth:`Scene.content_hash`.
        link_crossing: what a link crossing a wall counts as (checked by the caller).

    Raises:
        SceneError: naming the key and the problem.
    """
    openings = [i for i, p in enumerate(primitives) if p.kind == "opening"]
    if len(openings) > 1:
        raise c.fail(f"primitive[{openings[1]}]", "a scene has at most one opening")
    segs = [primitive_segments(c, p.kind, p.geometry, i) for i, p in enumerate(primitives)]
    check_walls(c, segs, [p.name for p in primitives])
    gate: FloatArray | None = None
    inward: FloatArray | None = None
    if openings:
        k = openings[0]
        gate, inward = gate_inward(c, k, primitives[k].geometry, segs, base)
    built = tuple(_primitive(p, i, segs[i], gate, inward) for i, p in enumerate(primitives))
    check_base_outside_target(c, base, target.region)
    poles = [(i, p.pole) for i, p in enumerate(built) if p.pole is not None]
    check_reach(c, poles, target.path, base, initial_design)
    return Scene(
        name=name,
        path=path,
        source_hash=source_hash,
        description=description,
        base=base,
        initial_angles=initial_angles,
        initial_design=tuple(initial_design),
        d_abort=float(scalars["d_abort"]),
        ee_speed=float(scalars["ee_speed"]),
        goal_radius=float(scalars["goal_radius"]),
        max_steps=int(scalars["max_steps"]),
        link_radius=float(scalars["link_radius"]),
        max_joint_speed=float(scalars["max_joint_speed"]),
        primitives=built,
        target=target,
        fields=fields,
        link_crossing=link_crossing,
    )


def _primitive(
    p: PrimitiveSpec,
    i: int,
    segments: Sequence[tuple[FloatArray, FloatArray]],
    gate: FloatArray | None,
    inward: FloatArray | None,
) -> Primitive:
    """Primitive ``i`` with its walls and its pole (None if it holds the target)."""
    pole: FloatArray | None = None
    if isinstance(p.pole, np.ndarray):
        pole = p.pole
    elif p.pole is None and p.kind == "opening":
        ga, gb = p.geometry["from"], p.geometry["to"]
        depth = p.geometry.get("pole_depth", 0.25 * float(np.hypot(*(gb - ga))))
        assert inward is not None
        pole = readonly(0.5 * (ga + gb) + depth * inward)
    if p.holds_target:
        pole = None
    spec: list[tuple[str, Any]] = list(p.geometry.items())
    if p.pole is not None:
        spec.append(("pole", p.pole))
    return Primitive(
        kind=p.kind,
        name=p.name,
        walls=tuple(Wall(readonly(a), readonly(b), p.field, i) for a, b in segments),
        pole=pole,
        gate=gate if p.kind == "opening" else None,
        field=p.field,
        holds_target=p.holds_target,
        spec=tuple(spec),
    )


def _plain(value: Any) -> Any:
    """Arrays and NumPy scalars as the Python lists and numbers a file would hold."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    return value


def _rechecked(s: Scene, c: Checker) -> Scene:
    """``s`` checked like a file's content and rebuilt (the body of :meth:`Scene.replace`)."""
    name = c.string(s.name, "name")
    description = c.string(s.description, "description")
    base = c.point(_plain(s.base), "base")
    design = check_lengths(c, _plain(s.initial_design), "initial_design")
    angles = check_angles(c, _plain(s.initial_angles), "initial_angles", len(design))
    scalars = {k: check_scalar(c, k, _plain(getattr(s, k))) for k in SCALAR_KEYS}
    if not isinstance(s.fields, Field):
        raise c.fail("fields", f"expected a Field, got {type(s.fields).__name__}")
    defaults = Field(**check_field(c, _field_values(s.fields), "fields", None))
    if not isinstance(s.primitives, tuple | list) or not s.primitives:
        raise c.fail("primitive", "expected a non-empty array of [[primitive]] tables")
    prims = [_respec(c, p, i, defaults) for i, p in enumerate(s.primitives)]
    target = _checked_target(c, s.target)
    return build_scene(
        c,
        name=name,
        description=description,
        base=base,
        initial_angles=readonly(angles),
        initial_design=design,
        scalars=scalars,
        fields=defaults,
        primitives=prims,
        target=target,
        link_crossing=check_link_crossing(c, s.link_crossing),
    )


def _same_geometry(old: Sequence[Primitive], new: Any) -> bool:
    """Whether ``new`` are primitives of the same kinds, names and specs as ``old``.

    Then their walls, poles and gate are the old ones (only their fields may differ).
    """
    return (
        isinstance(new, tuple | list)
        and len(new) == len(old)
        and all(
            isinstance(q, Primitive)
            and (q.kind, q.name, q.holds_target) == (p.kind, p.name, p.holds_target)
            and _key(q.spec) == _key(p.spec)
            for p, q in zip(old, new, strict=True)
        )
    )


def _rechecked_values(s: Scene, c: Checker, changed: AbstractSet[str]) -> Scene:
    """``s`` with only its ``changed`` values re-checked (the base and geometry unchanged).

    The same checks :func:`_rechecked` runs for those values, so the same scene; the wall
    segments, poles and gate are kept, the walls given their primitive's (checked) field.
    """
    new: dict[str, Any] = {"path": None, "source_hash": ""}
    if changed & {"fields", "primitives"}:
        if not isinstance(s.fields, Field):
            raise c.fail("fields", f"expected a Field, got {type(s.fields).__name__}")
        defaults = new["fields"] = Field(**check_field(c, _field_values(s.fields), "fields", None))
        new["primitives"] = tuple(_refielded(c, p, i, defaults) for i, p in enumerate(s.primitives))
    for key in changed:
        if key == "name":
            new[key] = c.string(s.name, "name")
        elif key == "description":
            new[key] = c.string(s.description, "description")
        elif key in SCALAR_KEYS:
            new[key] = check_scalar(c, key, _plain(getattr(s, key)))
        elif key == "target":
            new[key] = _checked_target(c, s.target)
        elif key == "link_crossing":
            new[key] = check_link_crossing(c, s.link_crossing)
    design = s.initial_design
    if "initial_design" in changed:
        design = new["initial_design"] = check_lengths(c, _plain(design), "initial_design")
    if changed & {"initial_design", "initial_angles"}:
        angles = check_angles(c, _plain(s.initial_angles), "initial_angles", len(design))
        new["initial_angles"] = readonly(angles)
    target = new.get("target", s.target)
    if "target" in changed:
        check_base_outside_target(c, s.base, target.region)
    if changed & {"initial_design", "target"}:
        poles = [(i, p.pole) for i, p in enumerate(s.primitives) if p.pole is not None]
        check_reach(c, poles, target.path, s.base, design)
    return dataclasses.replace(s, **new)


def _checked_target(c: Checker, target: Any) -> Target:
    if not isinstance(target, Target):
        raise c.fail("target", f"expected a Target, got {type(target).__name__}")
    return Target(
        c.points(_plain(target.path), "target.path", min_count=1),
        c.points(_plain(target.region), "target.region", min_count=3),
        c.number(_plain(target.spacing), "target.spacing", minimum=0.0, strict=True),
    )


def _field_values(f: Field) -> dict[str, Any]:
    return {k: _plain(getattr(f, k)) for k in FIELD_KEYS}


def _refielded(c: Checker, p: Primitive, i: int, defaults: Field) -> Primitive:
    """Primitive ``p`` with its field re-checked (as :func:`_respec`) and given to its walls."""
    fld = _checked_field(c, p, f"primitive[{i}]", defaults)
    walls = tuple(dataclasses.replace(w, field=fld) for w in p.walls)
    return dataclasses.replace(p, field=fld, walls=walls)


def _checked_field(c: Checker, p: Primitive, where: str, defaults: Field) -> Field:
    """A primitive's field checked as in a file.

    An attractor's is the defaults, a holds-target primitive's angle is 90 degrees.
    """
    own = _field_values(p.field) if p.kind != "attractor" else {}
    if p.holds_target:
        own.pop("angle_deg", None)
    fld = Field(**check_field(c, own, where, defaults))
    if p.holds_target:
        fld = dataclasses.replace(fld, angle_deg=90.0)
    return fld


def _respec(c: Checker, p: Any, i: int, defaults: Field) -> PrimitiveSpec:
    """A :class:`Primitive`'s spec re-checked like a ``[[primitive]]`` table.

    As in a file, an attractor has no field of its own (it gets the defaults) and a primitive
    holding the target has a repelling angle of 90 degrees.
    """
    where = f"primitive[{i}]"
    if not isinstance(p, Primitive):
        raise c.fail(where, f"expected a Primitive, got {type(p).__name__}")
    kind = check_kind(c, p.kind, where)
    name = c.string(p.name, f"{where}.name")
    holds = c.boolean(p.holds_target, f"{where}.holds_target")
    fld = _checked_field(c, p, where, defaults)
    spec = {k: _plain(v) for k, v in p.spec}
    geo = check_geometry(c, kind, spec, where)
    pole: FloatArray | bool | None = None
    if "pole" in spec:
        pole = False if spec["pole"] is False else c.point(spec["pole"], f"{where}.pole")
    if kind == "attractor" and not isinstance(pole, np.ndarray):
        raise c.fail(f"{where}.pole", "an attractor needs a pole [x, y]")
    return PrimitiveSpec(kind, name, geo, fld, holds, pole)


def _default_crossing(value: Any, name: str) -> bool:
    """Whether ``name`` is a scene's ``link_crossing`` at its default (left out of the hash)."""
    return name == "link_crossing" and value.link_crossing == LINK_CROSSING_MODES[0]


def _canonical(value: Any) -> Any:
    """A value as nested tuples of Python scalars and bytes, for :meth:`Scene.content_hash`.

    A primitive by what it is given (kind, name, spec, field, holds_target): its walls, pole
    and gate follow from those and the base. Arrays by shape and little-endian float64 bytes,
    -0.0 as 0.0 (they compare equal), NumPy scalars as Python ones.
    """
    if isinstance(value, np.ndarray):
        arr = np.asarray(value, dtype="<f8") + 0.0
        return ("nd", arr.shape, arr.tobytes())
    if isinstance(value, Primitive):
        return (
            "Primitive",
            value.kind,
            value.name,
            _canonical(value.spec),
            _canonical(value.field),
            value.holds_target,
        )
    if isinstance(value, Field | Target | Scene):
        return (
            type(value).__name__,
            tuple(
                (f.name, _canonical(getattr(value, f.name)))
                for f in dataclasses.fields(value)
                if f.compare and not _default_crossing(value, f.name)
            ),
        )
    if isinstance(value, bool | np.bool_):
        return bool(value)
    if isinstance(value, int | np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        return float(value) + 0.0
    if isinstance(value, list | tuple):
        return tuple(_canonical(v) for v in value)
    return value
