"""The checks a scene passes, on plain values: one place for the loader and ``Scene.replace``.

:mod:`~armbox_gym.scene.toml_io` reads a file's values with these checks and
:meth:`~armbox_gym.scene.model.Scene.replace` re-checks a changed scene's values with the same
ones, so a scene built either way passes the same rules with the same messages. This module
knows neither files nor the scene's classes: it takes numbers, points and tables and returns
validated numbers and read-only arrays, raising :class:`SceneError` naming the source, the key
(``primitive[3].from``) and the problem.

Every number is finite and within +-:data:`LIMIT` (coordinates and lengths within +-1e6 cm).
The checks that the initial pose and the target path are clear of the walls are in
:mod:`~armbox_gym.scene.clearance`.

Units: centimetres for lengths and positions, degrees for repelling angles.
"""

from __future__ import annotations

import difflib
import math
import warnings
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from armbox_gym.core.avoid_kernels import AVOID_POINTS
from armbox_gym.core.controller import SelfAvoidance
from armbox_gym.core.geometry import point_in_polygon, segments_conflict, side_of_line
from armbox_gym.core.kinematics import MAX_LENGTH, MAX_LINKS, validate_lengths
from armbox_gym.core.types import FloatArray

__all__ = [
    "SELF_AVOIDANCE_KEYS",
    "EPS",
    "FIELD_KEYS",
    "GEOMETRY_KEYS",
    "KINDS",
    "REPELLING_ANGLES_DEG",
    "LINK_CROSSING_MODES",
    "SELF_COLLISION_MODES",
    "JOINT_LIMIT_BOUND_DEG",
    "SCALAR_KEYS",
    "Checker",
    "SceneError",
    "LIMIT",
    "MAX_POINTS",
    "MAX_PRIMITIVES",
    "MAX_STEPS",
    "MAX_WALLS",
    "SCALAR_BOUNDS",
    "SceneWarning",
    "Segment",
    "check_angles",
    "check_base_outside_target",
    "check_field",
    "check_geometry",
    "check_kind",
    "check_lengths",
    "check_link_crossing",
    "check_avoid_points",
    "check_self_avoidance",
    "check_self_collision",
    "check_reach",
    "check_scalar",
    "check_walls",
    "wall_pairs",
    "gate_inward",
    "join",
    "primitive_segments",
    "readonly",
    "warn_if_radians",
]

LIMIT = MAX_LENGTH
"""The largest magnitude of any number in a scene: coordinates and lengths within +-1e6 cm.

The same number as :data:`armbox_gym.core.kinematics.MAX_LENGTH`, the longest link a design
may have anywhere (a scene file or the API).

Ten kilometres is far beyond any enclosure, and keeps every product of two coordinates (the
crossing tests, squared distances) far from float64 overflow.
"""

EPS = 1e-6
"""Geometric tolerance in cm (touching, collinearity, zero length)."""

REPELLING_ANGLES_DEG = (-90.0, -45.0, 0.0, 45.0, 90.0)
"""The only repelling angles used (paper section 3: 0, +-45, +-90 degrees)."""

KINDS = ("wall", "ceiling", "opening", "corner", "ledge", "attractor")
"""Primitive kinds."""

FIELD_KEYS = ("thickness", "strength", "angle_deg", "exponent")
"""A repelling field's keys, in file order."""

GEOMETRY_KEYS: dict[str, tuple[str, ...]] = {
    "wall": ("from", "to"),
    "ceiling": ("from", "to"),
    "opening": ("from", "to", "stub", "pole_depth"),
    "corner": ("from", "vertex", "to"),
    "ledge": ("at", "direction", "depth", "shelf_thickness"),
    "attractor": (),
}
"""Each primitive kind's geometry keys, in file order."""

SCALAR_KEYS = (
    "d_abort",
    "ee_speed",
    "goal_radius",
    "max_steps",
    "link_radius",
    "max_joint_speed",
)
"""The scene's scalar settings, in file order (read and written by the same list)."""

MAX_STEPS = 100_000
"""The largest ``max_steps`` (control steps): the paper's trajectories take a few hundred.

Beyond it a test trajectory's arrays (one row per step) no longer fit in memory.
"""

SCALAR_BOUNDS: dict[str, tuple[float, bool, float]] = {
    "d_abort": (0.0, True, 1000.0),
    "ee_speed": (0.0, True, LIMIT),
    "goal_radius": (0.0, True, 1000.0),
    "link_radius": (0.0, False, 100.0),
    "max_joint_speed": (0.0, True, LIMIT),
}
"""(minimum, strict, maximum) of each scalar setting except the integer ``max_steps``.

Lengths in cm (``max_joint_speed`` in rad per step): ``d_abort`` and ``goal_radius`` in
(0, 1000] cm, ``link_radius`` in [0, 100] cm, ``ee_speed`` and ``max_joint_speed`` > 0; every
number within +-:data:`LIMIT`. ``max_steps`` is an integer in 1..:data:`MAX_STEPS`.
"""

MAX_PRIMITIVES = 5_000
"""The most ``[[primitive]]`` tables a scene may have."""

MAX_WALLS = 5_000
"""The most wall segments a scene may have (a ledge is three, a corner two)."""

MAX_POINTS = 10_000
"""The most points of ``target.path`` and of ``target.region``."""

LINK_CROSSING_MODES = ("crash", "minor_hit")
"""Values of a scene's optional ``link_crossing`` key; the first is the default."""

SELF_COLLISION_MODES = ("crash", "ignore")
"""Values of a scene's optional ``self_collision`` key; the first is the default."""

JOINT_LIMIT_BOUND_DEG = 360.0
"""The largest magnitude of a ``joint_limits_deg`` bound, deg: a joint may be limited to at most
two turns (-360..360); a wider range is no limit (and likely radians or a typo)."""

Segment = tuple[FloatArray, FloatArray]
"""A wall segment (first point, second point), cm."""


class SceneError(ValueError):
    """A scene file (or dict) is invalid; the message names the file, the key and the problem."""


class SceneWarning(UserWarning):
    """A scene loads but looks mistaken (e.g. radians under a ``_deg`` key); names file and key."""


def readonly(a: Any) -> FloatArray:
    """A float64 copy of ``a`` that cannot be written to (scene geometry is immutable)."""
    arr = np.array(a, dtype=np.float64)
    arr.setflags(write=False)
    return arr


def join(where: str, key: str) -> str:
    """The key ``key`` inside the table ``where`` (``primitive[1]`` + ``to``)."""
    return f"{where}.{key}" if where else key


class Checker:
    """Typed access to a scene's values that raises :class:`SceneError` with file and key names.

    Args:
        source: how to name the file (or the modified scene) in error messages.
    """

    def __init__(self, source: str) -> None:
        self.source = source

    def fail(self, where: str, problem: str) -> SceneError:
        """The error for ``problem`` at key ``where`` (to raise)."""
        return SceneError(f"{self.source}: {where}: {problem}")

    def table(self, value: Any, where: str) -> Mapping[str, Any]:
        """``value`` if it is a table."""
        if not isinstance(value, Mapping):
            raise self.fail(where, f"expected a table, got {type(value).__name__}")
        return value

    def keys(self, d: Mapping[str, Any], allowed: tuple[str, ...], where: str) -> None:
        """Refuse a key of ``d`` not in ``allowed``, suggesting the nearest known one."""
        for k in d:
            if k not in allowed:
                near = difflib.get_close_matches(str(k), allowed, n=1)
                hint = f" (did you mean {near[0]!r}?)" if near else ""
                known = ", ".join(allowed)
                raise self.fail(join(where, str(k)), f"unknown key{hint}; known keys: {known}")

    def get(self, d: Mapping[str, Any], key: str, where: str) -> Any:
        """``d[key]``, which is required."""
        if key not in d:
            raise self.fail(join(where, key), "missing required field")
        return d[key]

    def number(
        self,
        value: Any,
        where: str,
        *,
        minimum: float | None = None,
        strict: bool = False,
        what: str = "numbers",
    ) -> float:
        """A finite number (not a boolean) within +-:data:`LIMIT`, ``>= minimum`` (``>`` if strict).

        ``what`` names the kind of value in the out-of-bounds message (``coordinates``).
        """
        unit = " cm" if what == "coordinates" else " (cm for a length)"
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise self.fail(where, f"expected a number, got {type(value).__name__} {value!r:.40}")
        try:
            x = float(value)
        except OverflowError:
            raise self.fail(where, "number too large") from None
        if not math.isfinite(x):
            raise self.fail(where, f"must be finite, got {x}")
        if abs(x) > LIMIT:
            raise self.fail(where, f"{what} must be within ±1e6{unit}, got {x:g}")
        if minimum is not None and (x <= minimum if strict else x < minimum):
            raise self.fail(where, f"must be {'>' if strict else '>='} {minimum}, got {x}")
        return x

    def integer(self, value: Any, where: str, *, minimum: int, maximum: int | None = None) -> int:
        """An integer (not a boolean) ``>= minimum`` (and ``<= maximum`` if given)."""
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.fail(where, f"expected an integer, got {type(value).__name__}")
        if value < minimum:
            raise self.fail(where, f"must be >= {minimum}, got {value}")
        if maximum is not None and value > maximum:
            raise self.fail(where, f"must be <= {maximum:,}, got {value:.3g}")
        return int(value)

    def string(self, value: Any, where: str) -> str:
        """A string."""
        if not isinstance(value, str):
            raise self.fail(where, f"expected a string, got {type(value).__name__}")
        return value

    def boolean(self, value: Any, where: str) -> bool:
        """``True`` or ``False``."""
        if not isinstance(value, bool):
            raise self.fail(where, f"expected true or false, got {type(value).__name__}")
        return value

    def numbers(
        self, value: Any, where: str, *, minimum: float | None = None, what: str = "numbers"
    ) -> list[float]:
        """An array of finite numbers within +-:data:`LIMIT`, each ``>= minimum``."""
        if not isinstance(value, list | tuple):
            raise self.fail(where, f"expected an array of numbers, got {type(value).__name__}")
        return [
            self.number(v, f"{where}[{i}]", minimum=minimum, what=what) for i, v in enumerate(value)
        ]

    def point(self, value: Any, where: str) -> FloatArray:
        """A point ``[x, y]`` (cm) as a read-only (2,) array."""
        xs = self.numbers(value, where, what="coordinates")
        if len(xs) != 2:
            raise self.fail(where, f"expected a point [x, y], got {len(xs)} numbers")
        return readonly(xs)

    def points(self, value: Any, where: str, *, min_count: int) -> FloatArray:
        """``min_count`` to :data:`MAX_POINTS` points as a read-only (k, 2) array."""
        if not isinstance(value, list | tuple):
            raise self.fail(where, f"expected an array of points, got {type(value).__name__}")
        if len(value) < min_count:
            raise self.fail(where, f"expected at least {min_count} point(s), got {len(value)}")
        if len(value) > MAX_POINTS:
            raise self.fail(where, f"at most {MAX_POINTS:,} points, got {len(value):,}")
        return readonly([self.point(v, f"{where}[{i}]") for i, v in enumerate(value)])


# ------------------------------------------------------------------------------ values


def check_scalar(c: Checker, key: str, value: Any) -> float | int:
    """One of :data:`SCALAR_KEYS` within its bounds (:data:`SCALAR_BOUNDS`, :data:`MAX_STEPS`).

    ``max_steps`` an integer in 1..100,000; ``link_radius`` in [0, 100] cm; ``d_abort`` and
    ``goal_radius`` in (0, 1000] cm; ``ee_speed`` (cm per step) and ``max_joint_speed`` (rad
    per step) > 0.
    """
    if key == "max_steps":
        return c.integer(value, key, minimum=1, maximum=MAX_STEPS)
    minimum, strict, maximum = SCALAR_BOUNDS[key]
    x = c.number(value, key, minimum=minimum, strict=strict)
    if x > maximum:
        raise c.fail(key, f"must be <= {maximum:g} cm, got {x:g}")
    return x


def check_link_crossing(c: Checker, value: Any) -> str:
    """The ``link_crossing`` key: what a link crossing a wall counts as.

    One of :data:`LINK_CROSSING_MODES`: ``"crash"`` (the default) or ``"minor_hit"`` (as the
    paper counted it).
    """
    mode = c.string(value, "link_crossing")
    if mode not in LINK_CROSSING_MODES:
        raise c.fail("link_crossing", f"expected one of {list(LINK_CROSSING_MODES)}, got {mode!r}")
    return mode


def check_self_collision(c: Checker, value: Any) -> str:
    """The ``self_collision`` key: whether two non-neighbour links touching end a trajectory.

    One of :data:`SELF_COLLISION_MODES`: ``"crash"`` (the default: the outcome
    ``self_collision``) or ``"ignore"`` (as the paper, which did not model it).
    """
    mode = c.string(value, "self_collision")
    if mode not in SELF_COLLISION_MODES:
        raise c.fail(
            "self_collision", f"expected one of {list(SELF_COLLISION_MODES)}, got {mode!r}"
        )
    return mode


SELF_AVOIDANCE_KEYS = ("thickness", "strength", "exponent")
"""Keys of a scene's optional ``self_avoidance`` table (``exponent`` optional, default 1)."""


def check_avoid_points(c: Checker, value: Any) -> str:
    """The ``avoid_points`` key (beyond the paper): the controller's obstacle-avoidance points.

    One of :data:`~armbox_gym.core.avoid_kernels.AVOID_POINTS`: ``"paper"`` (the default: the
    joints from the third on), ``"all_joints"`` (joint 2 too) or ``"midpoints"`` (joint 2 and
    every link's midpoint).
    """
    mode = c.string(value, "avoid_points")
    if mode not in AVOID_POINTS:
        raise c.fail("avoid_points", f"expected one of {list(AVOID_POINTS)}, got {mode!r}")
    return mode


def check_self_avoidance(c: Checker, value: Any) -> SelfAvoidance | None:
    """The ``self_avoidance`` key (beyond the paper): a field that pushes links apart, or None.

    A table ``{thickness = t, strength = V, exponent = E}``: t > 0 cm (the capsules' gap below
    which a pair of non-neighbour links is pushed apart), V >= 0 (the push at contact as a
    fraction of the end-effector speed), E > 0 (optional, default 1); see
    :class:`~armbox_gym.core.controller.SelfAvoidance`. ``None`` (the key left out) is off, the
    paper's controller. A :class:`SelfAvoidance` is checked the same way.
    """
    if value is None:
        return None
    where = "self_avoidance"
    if isinstance(value, SelfAvoidance):
        value = {k: getattr(value, k) for k in SELF_AVOIDANCE_KEYS}
    d = c.table(value, where)
    c.keys(d, SELF_AVOIDANCE_KEYS, where)
    t = c.number(c.get(d, "thickness", where), join(where, "thickness"), minimum=0.0, strict=True)
    v = c.number(c.get(d, "strength", where), join(where, "strength"), minimum=0.0)
    e = c.number(d.get("exponent", 1.0), join(where, "exponent"), minimum=0.0, strict=True)
    return SelfAvoidance(thickness=t, strength=v, exponent=e)


def check_lengths(c: Checker, value: Any, key: str = "initial_design") -> tuple[float, ...]:
    """An arm's link lengths in cm: ``validate_lengths`` with the key named, and each > 0.

    A scene's initial design has no zero link (a zero link would be a removed DOF).
    """
    xs = c.numbers(value, key)
    if not 1 <= len(xs) <= MAX_LINKS:
        raise c.fail(key, f"need 1..{MAX_LINKS} links, got {len(xs)}")
    try:
        arr = validate_lengths(xs, name=key)
    except ValueError as exc:  # names the entry, e.g. "initial_design[1] is -5.0: ..."
        raise SceneError(f"{c.source}: {exc}") from None
    for j, x in enumerate(arr.tolist()):
        if x <= 0.0:
            raise c.fail(f"{key}[{j}]", f"link length must be > 0, got {x}")
    return tuple(arr.tolist())


def check_angles(c: Checker, value: Any, key: str, n: int) -> list[float]:
    """The initial joint angles under ``key`` (in the file's unit): finite, one per link."""
    angles = c.numbers(value, key)
    if len(angles) != n:
        raise c.fail(
            key, f"need one angle per link ({n}), got {len(angles)} (initial_design has {n} links)"
        )
    return angles


def warn_if_radians(c: Checker, key: str, angles: Sequence[float]) -> None:
    """Warn (:class:`SceneWarning`) if angles under a ``_deg`` key look like radians.

    They do when every one is within +-pi and at least one is non-zero: a pose of joints all
    bent by less than 3.2 degrees is implausible, and radians read as degrees leave the arm
    almost straight (its first step singular).
    """
    if any(angles) and all(abs(a) <= math.pi for a in angles):
        deg = [round(math.degrees(a), 1) for a in angles]
        warnings.warn(
            f"{c.source}: {key}: every angle is within ±pi ({list(angles)}): these look like "
            f"radians, but {key} is in degrees; write degrees (e.g. {deg}) or use "
            f"{key.removesuffix('_deg')} for radians",
            SceneWarning,
            stacklevel=2,
        )


def check_field(c: Checker, d: Mapping[str, Any], where: str, default: Any) -> dict[str, float]:
    """A repelling field's values (eqs. 23-24) from a table, missing keys from ``default``.

    Args:
        c: the checker.
        d: maps some of :data:`FIELD_KEYS` to values (other keys are ignored).
        where: the table's key, e.g. ``fields`` or ``primitive[2]``.
        default: an object with the :data:`FIELD_KEYS` as attributes, or None if every key is
            required.

    Returns:
        thickness (cm, > 0), strength (>= 0), angle_deg (one of
        :data:`REPELLING_ANGLES_DEG`) and exponent (> 0) by name.
    """
    vals: dict[str, float] = {}
    for key in FIELD_KEYS:
        w = join(where, key)
        if key not in d:
            if default is None:
                raise c.fail(w, "missing required field")
            vals[key] = getattr(default, key)
            continue
        v = d[key]
        if key in ("thickness", "exponent"):
            vals[key] = c.number(v, w, minimum=0.0, strict=True)
        elif key == "strength":
            vals[key] = c.number(v, w, minimum=0.0)
        else:
            a = c.number(v, w)
            if a not in REPELLING_ANGLES_DEG:
                raise c.fail(w, f"repelling angle must be one of -90, -45, 0, 45, 90; got {a}")
            vals[key] = a
    return vals


def check_kind(c: Checker, value: Any, where: str) -> str:
    """A primitive's ``kind``, one of :data:`KINDS`."""
    kind = c.string(value, join(where, "kind"))
    if kind not in KINDS:
        near = difflib.get_close_matches(kind, KINDS, n=1)
        hint = f" (did you mean {near[0]!r}?)" if near else ""
        raise c.fail(join(where, "kind"), f"unknown kind {kind!r}{hint}; kinds: {KINDS}")
    return kind


def check_geometry(c: Checker, kind: str, d: Mapping[str, Any], where: str) -> dict[str, Any]:
    """A primitive's geometry keys (:data:`GEOMETRY_KEYS`): points (cm) and lengths (cm).

    An opening's ``stub`` defaults to 0 and its ``pole_depth`` is left out when not given.
    """
    geo: dict[str, Any] = {}
    for key in GEOMETRY_KEYS[kind]:
        w = join(where, key)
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
    return geo


# ---------------------------------------------------------------------------- geometry


def primitive_segments(c: Checker, kind: str, geo: Mapping[str, Any], i: int) -> list[Segment]:
    """The wall segments of primitive ``i`` (paper Fig. 8; see :mod:`.parts` for each kind)."""
    where = f"primitive[{i}]"
    if kind in ("wall", "ceiling"):
        return [(geo["from"], geo["to"])]
    if kind == "corner":
        return [(geo["from"], geo["vertex"]), (geo["vertex"], geo["to"])]
    if kind == "opening":
        a, b = geo["from"], geo["to"]
        gap = float(np.hypot(*(b - a)))
        if gap <= EPS:
            raise c.fail(join(where, "to"), "the gap has zero width")
        t = (b - a) / gap
        stub = geo["stub"]
        return [] if stub == 0.0 else [(a - stub * t, a), (b, b + stub * t)]
    if kind == "ledge":
        d = geo["direction"]
        norm = float(np.hypot(*d))
        if norm <= EPS:
            raise c.fail(join(where, "direction"), "must be a non-zero vector")
        d = d / norm
        w = np.array([-d[1], d[0]])
        h = geo["shelf_thickness"]
        p0 = geo["at"] - 0.5 * h * w
        p1 = p0 + geo["depth"] * d
        p2 = p1 + h * w
        p3 = p0 + h * w
        return [(p0, p1), (p1, p2), (p2, p3)]
    return []


def check_walls(c: Checker, segments: Sequence[Sequence[Segment]], names: Sequence[str]) -> None:
    """At most :data:`MAX_WALLS` walls, none of zero length, no two crossing or overlapping.

    No two walls cross in their interiors or overlap collinearly; touching at endpoints and
    T-junctions are allowed. Only pairs whose bounding boxes meet (:func:`wall_pairs`, a sort
    and sweep) are tested, in file order, so the first conflict named is the one a test of
    every pair would name.

    Args:
        c: the checker.
        segments: each primitive's wall segments, in file order.
        names: each primitive's name (for the message).
    """
    flat = [(i, j, a, b) for i, ss in enumerate(segments) for j, (a, b) in enumerate(ss)]
    if len(flat) > MAX_WALLS:
        raise c.fail("primitive", f"at most {MAX_WALLS:,} wall segments, got {len(flat):,}")
    for i, j, a, b in flat:
        if float(np.hypot(*(b - a))) <= EPS:
            raise c.fail(f"primitive[{i}]", f"wall {j} has zero length")
    if not flat:
        return
    ends = np.array([[a, b] for _, _, a, b in flat], dtype=np.float64).reshape(-1, 2, 2)
    for m, n in wall_pairs(ends, pad=10.0 * EPS):
        i1, j1, a1, b1 = flat[m]
        i2, j2, a2, b2 = flat[n]
        if segments_conflict(a1, b1, a2, b2, eps=EPS):
            raise c.fail(
                f"primitive[{i2}]",
                f"wall {j2} crosses or overlaps wall {j1} of primitive[{i1}] ({names[i1]!r})",
            )


def wall_pairs(ends: FloatArray, *, pad: float) -> list[tuple[int, int]]:
    """The pairs (m, n), m < n, of segments whose bounding boxes meet within ``pad`` cm.

    A sort by the boxes' left edges and a sweep: each segment meets only those starting before
    its box ends, so the work grows with the segments and the pairs found, not their square.

    Args:
        ends: (W, 2, 2) each segment's two ends, cm.
        pad: how far apart two boxes may be and still count as meeting, cm.

    Returns:
        The pairs in lexicographic order.
    """
    lo, hi = ends.min(axis=1) - pad, ends.max(axis=1) + pad
    order = np.argsort(lo[:, 0], kind="stable")
    starts = lo[order, 0]
    pairs: list[np.ndarray] = []
    for k, m in enumerate(order):
        stop = int(np.searchsorted(starts, hi[m, 0], side="right"))
        others = order[k + 1 : stop]
        if others.size == 0:
            continue
        meet = others[(lo[others, 1] <= hi[m, 1]) & (hi[others, 1] >= lo[m, 1])]
        if meet.size:
            pairs.append(np.column_stack([np.minimum(meet, m), np.maximum(meet, m)]))
    if not pairs:
        return []
    both = np.vstack(pairs)
    both = both[np.lexsort((both[:, 1], both[:, 0]))]
    return [(int(m), int(n)) for m, n in both]


def gate_inward(
    c: Checker,
    k: int,
    geo: Mapping[str, Any],
    segments: Sequence[Sequence[Segment]],
    base: FloatArray,
) -> tuple[FloatArray, FloatArray]:
    """The opening's gate and the unit normal pointing into the enclosure; the base outside.

    The enclosure's side of the gate is where the other walls' endpoints lie (on average); the
    base must lie strictly on the other side.

    Args:
        c: the checker.
        k: the opening's primitive index.
        geo: the opening's geometry (``from``, ``to``).
        segments: every primitive's wall segments.
        base: (2,) the arm base, cm.

    Returns:
        ((2, 2) gate segment, (2,) inward unit normal).
    """
    ga, gb = geo["from"], geo["to"]
    gate = readonly([ga, gb])
    t = (gb - ga) / float(np.hypot(*(gb - ga)))
    left = np.array([-t[1], t[0]])
    others = [p for i, ss in enumerate(segments) if i != k for ab in ss for p in ab]
    side_in = side_of_line(ga, gb, np.mean(others, axis=0)) if others else 0.0
    side_base = side_of_line(ga, gb, base)
    if abs(side_in) > EPS:
        if side_base * side_in >= 0 or abs(side_base) <= EPS:
            raise c.fail(
                "base",
                f"the base {base.tolist()} must be outside the enclosure: strictly on the "
                f"far side of the opening's gate line (primitive[{k}]) from the enclosure",
            )
        return gate, left if side_in > 0 else -left
    if abs(side_base) <= EPS:
        raise c.fail("base", "the base lies on the opening's gate line")
    return gate, -left if side_base > 0 else left


def check_base_outside_target(c: Checker, base: FloatArray, region: FloatArray) -> None:
    """The base must not lie inside the target region."""
    if point_in_polygon(base[0], base[1], region):
        raise c.fail("base", f"the base {base.tolist()} lies inside the target region")


def check_reach(
    c: Checker,
    poles: Sequence[tuple[int, FloatArray]],
    path: FloatArray,
    base: FloatArray,
    design: Sequence[float],
) -> None:
    """Every route pole and target-path point within the design's reach (paper sec. 3.1).

    Args:
        c: the checker.
        poles: (primitive index, (2,) pole) of the enabled poles, cm.
        path: (k, 2) target path, cm.
        base: (2,) arm base, cm.
        design: the initial design's link lengths, cm.
    """
    total = float(sum(design))
    for i, pole in poles:
        dist = float(np.hypot(*(pole - base)))
        if dist > total:
            raise c.fail(
                f"primitive[{i}].pole",
                f"unreachable: {dist:.1f} cm from the base, "
                f"initial design total length {total:.1f} cm",
            )
    for j, p in enumerate(path):
        dist = float(np.hypot(*(p - base)))
        if dist > total:
            raise c.fail(
                f"target.path[{j}]",
                f"target workspace unreachable: {dist:.1f} cm from the base, "
                f"initial design total length {total:.1f} cm",
            )
