"""The parts of a scene: repelling fields, walls, primitives and the target workspace.

:class:`~armbox_gym.scene.model.Scene` (in :mod:`.model`) is assembled from these; this module
holds the value types, builds a primitive's walls and pole from its spec
(:func:`build_primitive`) and gives the canonical form a scene's content hash is taken of
(:func:`canonical`). It knows neither files, pymunk nor gymnasium.

Units: centimetres (cm) for every length and position, radians for angles held in memory,
degrees for a field's repelling angle (``angle_deg``).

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
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from armbox_gym.core.controller import repelling_weights
from armbox_gym.core.types import FloatArray
from armbox_gym.scene.validation import LINK_CROSSING_MODES, SELF_COLLISION_MODES, readonly

__all__ = [
    "ArrayEq",
    "Field",
    "Primitive",
    "PrimitiveSpec",
    "Target",
    "Wall",
    "array_key",
    "build_primitive",
    "canonical",
]


def array_key(value: Any) -> Any:
    """A hashable, comparable stand-in for a value that may hold numpy arrays."""
    if isinstance(value, np.ndarray):
        return ("nd", value.shape, tuple(value.ravel().tolist()))
    if isinstance(value, tuple | list):
        return tuple(array_key(v) for v in value)
    return value


class ArrayEq:
    """Value equality and hashing for frozen dataclasses that hold numpy arrays."""

    def _cmp_key(self) -> tuple[Any, ...]:
        return tuple(
            array_key(getattr(self, f.name))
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
class Wall(ArrayEq):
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
class Primitive(ArrayEq):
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
class Target(ArrayEq):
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


def build_primitive(
    p: PrimitiveSpec,
    i: int,
    segments: Sequence[tuple[FloatArray, FloatArray]],
    gate: FloatArray | None,
    inward: FloatArray | None,
) -> Primitive:
    """Primitive ``i`` built from its spec: its walls and its pole (None if it holds the target).

    Args:
        p: the primitive as given.
        i: its index in the scene (each wall records it).
        segments: its wall segments (:func:`~armbox_gym.scene.validation.primitive_segments`),
            cm.
        gate: (2, 2) the scene's opening gate, or None; kept only by an opening.
        inward: (2,) unit normal from the gate into the enclosure (an opening's default pole
            lies ``pole_depth`` cm along it from the gap's midpoint), or None.
    """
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


def _default_crossing(value: Any, name: str) -> bool:
    """Whether ``name`` is a scene's optional field at its default (left out of the hash).

    The optional fields: ``link_crossing``, ``self_collision``, ``self_avoidance``,
    ``avoid_points``, ``hardware`` (the arm as built), ``base_region`` and ``setup_status``
    (:mod:`.setup_keys`).
    """
    if name == "hardware":
        return value.hardware == type(value.hardware)()
    if name == "base_region":
        return value.base_region is None
    if name == "setup_status":
        return not value.setup_status
    if name == "self_avoidance":  # left out when off: the model before the key existed
        return value.self_avoidance is None
    if name == "avoid_points":
        return bool(value.avoid_points == "paper")
    if name == "self_collision":  # left out when "ignore": the model before the key existed
        return bool(value.self_collision == SELF_COLLISION_MODES[1])
    return name == "link_crossing" and value.link_crossing == LINK_CROSSING_MODES[0]


def canonical(value: Any) -> Any:
    """A value as nested tuples of Python scalars and bytes (for ``Scene.content_hash``).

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
            canonical(value.spec),
            canonical(value.field),
            value.holds_target,
        )
    if dataclasses.is_dataclass(value) and not isinstance(value, type):  # Field, Target, Scene
        return (
            type(value).__name__,
            tuple(
                (f.name, canonical(getattr(value, f.name)))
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
        return tuple(canonical(v) for v in value)
    return value
