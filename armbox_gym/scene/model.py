"""Scenes: an enclosure built from simulation primitives, an arm's start, and a target workspace.

A scene is data (a TOML file in ``armbox_gym/scenes/``); this module reads, validates and
writes it back. It knows neither pymunk nor gymnasium: :mod:`armbox_gym.sim.world` builds the
physics world from a :class:`Scene`.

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

Reading, validating and writing files is :mod:`armbox_gym.scene.toml_io`; it raises
:class:`SceneError` naming the file, the key and the problem.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from armbox_gym.core.controller import repelling_weights
from armbox_gym.core.types import Design, FloatArray

__all__ = [
    "KINDS",
    "REPELLING_ANGLES_DEG",
    "Field",
    "Primitive",
    "Scene",
    "SceneError",
    "Target",
    "Wall",
]

REPELLING_ANGLES_DEG = (-90.0, -45.0, 0.0, 45.0, 90.0)
"""The only repelling angles used (paper section 3: 0, +-45, +-90 degrees)."""


DEFAULT_MAX_JOINT_SPEED = 0.25
"""Default ``max_joint_speed`` of a scene, rad per step.

Above it a commanded joint velocity is "excessive" (the singular outcome). It is also the
``ArmBox-v0`` action scale: a power of two, so that scaling an action by it and back is exact in
floating point (the baseline policy reproduces ``evaluate_design`` bit for bit).
"""

_EPS = 1e-6
"""Geometric tolerance in cm (touching, collinearity, zero length)."""


KINDS = ("wall", "ceiling", "opening", "corner", "ledge", "attractor")
"""Primitive kinds."""

_SCALAR_KEYS = (
    "d_abort",
    "ee_speed",
    "goal_radius",
    "max_steps",
    "link_radius",
    "max_joint_speed",
)
"""The scene's scalar settings, in file order (read and written by the same list)."""


class SceneError(ValueError):
    """A scene file (or dict) is invalid; the message names the file, the key and the problem."""


def _readonly(a: Any) -> FloatArray:
    arr = np.array(a, dtype=np.float64)
    arr.setflags(write=False)
    return arr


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
        spec: the primitive's own keys from the file (geometry, ``pole``), normalised; used by
            :meth:`Scene.to_toml`.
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

    Equality ignores ``path`` and ``source_hash``.

    Attributes:
        name: the scene's name.
        path: the file it was read from, or None.
        source_hash: sha256 hex digest of the source bytes.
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

    @cached_property
    def walls(self) -> tuple[Wall, ...]:
        """All walls of all primitives, flat, in file order (the wall index used everywhere)."""
        return tuple(w for p in self.primitives for w in p.walls)

    @cached_property
    def route(self) -> FloatArray:
        """(p, 2) the enabled attractive poles in file order, cm."""
        poles = [p.pole for p in self.primitives if p.pole is not None]
        return _readonly(np.reshape(poles, (-1, 2)))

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

    def replace(self, **changes: Any) -> Scene:
        """A modified, re-validated copy (``path=None``; ``source_hash`` of its TOML text).

        Raises:
            SceneError: if the changed scene is invalid.
        """
        from armbox_gym.scene.toml_io import load_scene_bytes

        changed = dataclasses.replace(self, **changes)
        return load_scene_bytes(changed.to_toml().encode(), source=f"{self.name} (modified)")

    def with_field(self, primitive: int, **changes: float) -> Scene:
        """A copy with one primitive's field changed (e.g. a tuned ``strength``)."""
        prims = list(self.primitives)
        prims[primitive] = dataclasses.replace(
            prims[primitive], field=dataclasses.replace(prims[primitive].field, **changes)
        )
        return self.replace(primitives=tuple(prims))

    def to_toml(self) -> str:
        """The scene as TOML text that loads back to an equal :class:`Scene`."""
        out = [
            f"# Scene {self.name!r}, written by armbox_gym.scene.model.Scene.to_toml.",
            "# Units: cm; angles in radians unless the key ends in _deg.",
            f"name = {_toml_value(self.name)}",
            f"description = {_toml_value(self.description)}",
            f"base = {_toml_value(self.base)}",
            f"initial_angles = {_toml_value(self.initial_angles)}"
            f"  # deg: {_toml_value(np.round(np.degrees(self.initial_angles), 6))}",
            f"initial_design = {_toml_value(self.initial_design)}",
        ]
        for key in _SCALAR_KEYS:
            out.append(f"{key} = {_toml_value(getattr(self, key))}")
        out += ["", "[fields]"]
        for f in dataclasses.fields(Field):
            out.append(f"{f.name} = {_toml_value(getattr(self.fields, f.name))}")
        for prim in self.primitives:
            out += ["", "[[primitive]]", f"kind = {_toml_value(prim.kind)}"]
            out.append(f"name = {_toml_value(prim.name)}")
            for k, v in prim.spec:
                out.append(f"{k} = {_toml_value(v)}")
            if prim.holds_target:
                out.append("holds_target = true")
            if prim.walls:
                for f in dataclasses.fields(Field):
                    v = getattr(prim.field, f.name)
                    if f.name == "angle_deg" and prim.holds_target:
                        continue
                    if v != getattr(self.fields, f.name):
                        out.append(f"{f.name} = {_toml_value(v)}")
        out += ["", "[target]", f"path = {_toml_value(self.target.path)}"]
        out.append(f"region = {_toml_value(self.target.region)}")
        out.append(f"spacing = {_toml_value(self.target.spacing)}")
        return "\n".join(out) + "\n"


def _toml_value(v: Any) -> str:
    if isinstance(v, np.ndarray):
        v = v.tolist()
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")


# --------------------------------------------------------------------------- geometry helpers
