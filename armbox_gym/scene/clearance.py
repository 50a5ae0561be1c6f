"""Checks that a scene's task can start and its target is clear of the enclosure.

A scene whose arm starts with a link through a wall, or whose target path runs through a wall or
a ledge's shelf, loads but then crashes part way through every test trajectory. These checks
reject such a scene at load, with the same threshold the crash test of
:mod:`armbox_gym.sim.evaluation` uses: a point closer than ``d_abort`` to a wall's centre line.
They take plain values (points, segments, names), like the rest of
:mod:`armbox_gym.scene.validation`, and raise :class:`~.validation.SceneError` through a
:class:`~.validation.Checker`.

Units: centimetres, radians.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple, Protocol

import numpy as np

from armbox_gym.core.geometry import (
    point_in_polygon,
    point_segment_distance,
    segment_distance,
    segments_conflict,
    self_colliding_pair,
)
from armbox_gym.core.kinematics import forward_kinematics, reduce_design
from armbox_gym.core.types import FloatArray
from armbox_gym.scene.hardware import Hardware, check_start_within_limits
from armbox_gym.scene.validation import EPS, Checker, Segment

__all__ = [
    "MAX_SUBGOALS",
    "Obstacles",
    "TargetLike",
    "check_initial_pose",
    "check_initial_self_collision",
    "check_subgoal_count",
    "check_target_clear",
    "obstacles",
]

MAX_SUBGOALS = 100_000
"""The most subgoals a target path may be resampled into (``target.spacing`` too small)."""


class TargetLike(Protocol):
    """What the target checks read of a :class:`~armbox_gym.scene.parts.Target`."""

    @property
    def path(self) -> FloatArray:
        """(k, 2) the target path, cm."""

    @property
    def spacing(self) -> float:
        """The subgoal spacing along the path, cm."""

    def subgoals(self) -> FloatArray:
        """(s, 2) the subgoals, every ``spacing`` cm along the path, cm."""


class Obstacles(NamedTuple):
    """A scene's enclosure as the checks see it.

    Attributes:
        walls: (a, b, primitive index) of every wall segment, cm, in file order.
        solids: (primitive index, (4, 2) polygon) of every solid footprint (a ledge's shelf),
            cm.
        names: each primitive's name, by index.
        boxes: (W, 4) each wall's bounding box (x lo, y lo, x hi, y hi), cm, so a segment is
            tested only against the walls its own box meets (:meth:`near`).
    """

    walls: list[tuple[FloatArray, FloatArray, int]]
    solids: list[tuple[int, FloatArray]]
    names: list[str]
    boxes: FloatArray

    def near(self, p: FloatArray, q: FloatArray, pad: float = 10.0 * EPS) -> list[int]:
        """Indices (in order) of the walls whose box meets segment p-q's within ``pad`` cm.

        A wall farther than that cannot touch or cross p-q, so the first hit among these is
        the first hit among all walls.
        """
        lo = np.minimum(p, q) - pad
        hi = np.maximum(p, q) + pad
        b = self.boxes
        meet = (b[:, 0] <= hi[0]) & (b[:, 2] >= lo[0]) & (b[:, 1] <= hi[1]) & (b[:, 3] >= lo[1])
        return np.flatnonzero(meet).tolist()

    def wall_label(self, i: int) -> str:
        """How a message names primitive ``i``: ``wall 'floor' (primitive[1])``."""
        return f"wall {self.names[i]!r} (primitive[{i}])"

    def nearest(self, p: FloatArray) -> tuple[float, int]:
        """(distance in cm, primitive index) of the wall nearest to ``p`` (inf, -1 if none)."""
        best, who = math.inf, -1
        for a, b, i in self.walls:
            d = float(point_segment_distance(float(p[0]), float(p[1]), a, b))
            if d < best:
                best, who = d, i
        return best, who

    def nearest_all(self, pts: FloatArray) -> tuple[FloatArray, np.ndarray]:
        """((m,) distances in cm, (m,) primitive indices) of the nearest wall to each point."""
        best, who = np.full(len(pts), np.inf), np.full(len(pts), -1)
        for a, b, i in self.walls:  # one (m,) row at a time: memory O(walls + points)
            d = point_segment_distance(pts[:, 0], pts[:, 1], a, b)
            closer = d < best  # strict: the first nearest wall wins ties, as argmin did
            best[closer], who[closer] = d[closer], i
        return best, who

    def solid_hits(self, pts: FloatArray) -> list[int]:
        """Indices of the points (m, 2) inside a solid footprint, in order."""
        inside = np.zeros(len(pts), dtype=bool)
        for _, poly in self.solids:
            inside |= np.asarray(point_in_polygon(pts[:, 0], pts[:, 1], poly), dtype=bool)
        return [int(k) for k in np.flatnonzero(inside)]

    def crossing(self, p: FloatArray, q: FloatArray) -> int:
        """The primitive of the first wall the segment p-q crosses, or -1.

        Crossing as two walls may not (:func:`~armbox_gym.core.geometry.segments_conflict`):
        in both interiors, or overlapping; touching at an end (a joint on a wall) is not.
        """
        for k in self.near(p, q):
            a, b, i = self.walls[k]
            if segments_conflict(p, q, a, b, eps=EPS):
                return i
        return -1

    def touching(self, p: FloatArray, q: FloatArray) -> int:
        """The primitive of the first wall the segment p-q crosses or touches at all, or -1."""
        for k in self.near(p, q):
            a, b, i = self.walls[k]
            if segment_distance(p, q, a, b) == 0.0:
                return i
        return -1

    def solid_at(self, p: FloatArray) -> int:
        """The primitive whose solid footprint holds point ``p``, or -1."""
        for i, poly in self.solids:
            if point_in_polygon(float(p[0]), float(p[1]), poly):
                return i
        return -1


def obstacles(
    kinds: Sequence[str], segments: Sequence[Sequence[Segment]], names: Sequence[str]
) -> Obstacles:
    """The walls and solid footprints of a scene's primitives.

    A ledge's three walls ``p0 -> p1 -> p2 -> p3`` (see
    :func:`~armbox_gym.scene.validation.primitive_segments`) bound its shelf, a solid rectangle
    whose fourth side lies on the host wall.

    Args:
        kinds: each primitive's kind.
        segments: each primitive's wall segments, cm.
        names: each primitive's name.
    """
    walls = [(a, b, i) for i, ss in enumerate(segments) for a, b in ss]
    solids = [
        (i, np.array([ss[0][0], ss[0][1], ss[1][1], ss[2][1]]))
        for i, (kind, ss) in enumerate(zip(kinds, segments, strict=True))
        if kind == "ledge"
    ]
    boxes = np.array(
        [[min(a[0], b[0]), min(a[1], b[1]), max(a[0], b[0]), max(a[1], b[1])] for a, b, _ in walls],
        dtype=np.float64,
    ).reshape(-1, 4)
    return Obstacles(walls, solids, list(names), boxes)


def _fmt(p: FloatArray) -> str:
    """A point for a message, to 4 significant digits (and -0.0 or 1e-15 as 0)."""
    x, y = (round(float(v), 6) + 0.0 for v in p)
    return f"[{x:.4g}, {y:.4g}]"


def check_initial_pose(
    c: Checker,
    key: str,
    base: FloatArray,
    design: Sequence[float],
    angles: FloatArray,
    obs: Obstacles,
    d_abort: float,
    hardware: Hardware | None = None,
    radius: float | None = None,
) -> None:
    """The initial pose: no link across a wall, no checked point within ``d_abort``.

    And, with ``hardware``, its joints within ``joint_limits_deg``
    (:func:`~armbox_gym.scene.hardware.check_start_within_limits`).

    A link through a wall crashes after a few steps; an obstacle-avoidance point (the joints
    from the third on) or the end effector closer than ``d_abort`` to a wall crashes at the
    first step (the crash test of the test trajectory). Zero-length links are removed first
    (:func:`~armbox_gym.core.kinematics.reduce_design`); links are named 1-based as in the
    file.

    Args:
        c: the checker.
        key: the angles' key (``initial_angles_deg`` or ``initial_angles``), for the message.
        base: (2,) the arm base, cm.
        design: (n,) link lengths, cm.
        angles: (n,) relative joint angles, rad.
        obs: the enclosure (:func:`obstacles`).
        d_abort: the crash distance, cm.
        hardware: the arm as built (its joint limits), or None.
        radius: the links' radius (cm) when self-collision is checked
            (:func:`check_initial_self_collision`), else None.
    """
    if hardware is not None:
        check_start_within_limits(c, key, design, angles, hardware)
    if radius is not None:
        check_initial_self_collision(c, key, base, design, angles, radius)
    kept = [j for j, length in enumerate(design) if length > 0.0]
    lengths, reduced = reduce_design(design, angles)
    pts = forward_kinematics(lengths, reduced, base)
    fix = f"change {key} or the base"
    for k in range(len(kept)):
        i = obs.crossing(pts[k], pts[k + 1])
        if i >= 0:
            raise c.fail(
                key, f"initial pose: link {kept[k] + 1} crosses {obs.wall_label(i)}; {fix}"
            )
    n = len(kept)
    for k in range(min(2, n), n + 1):  # the crash test's points: joints 3.. and the end effector
        dist, i = obs.nearest(pts[k])
        if dist < d_abort:
            what = "the end effector" if k == n else f"joint {kept[k - 1] + 2}"
            raise c.fail(
                key,
                f"initial pose: {what} at {_fmt(pts[k])} is {dist:.3g} cm from "
                f"{obs.wall_label(i)}, closer than d_abort = {d_abort:g} cm (a crash at the "
                f"first step); {fix}",
            )


def check_initial_self_collision(
    c: Checker,
    key: str,
    base: FloatArray,
    design: Sequence[float],
    angles: FloatArray,
    radius: float,
) -> None:
    """The initial pose has no two non-neighbour links touching or crossing (beyond the paper).

    The self-collision rule (:func:`~armbox_gym.core.geometry.self_colliding_pair`) of the
    reduced arm at the start pose; links are named 1-based as in the file.

    Args:
        c: the checker.
        key: the angles' key (``initial_angles_deg`` or ``initial_angles``), for the message.
        base: (2,) the arm base, cm.
        design: (n,) link lengths, cm.
        angles: (n,) relative joint angles, rad.
        radius: the links' radius, cm.
    """
    kept = [j for j, length in enumerate(design) if length > 0.0]
    lengths, reduced = reduce_design(design, angles)
    pair = self_colliding_pair(forward_kinematics(lengths, reduced, base), radius)
    if pair is not None:
        a, b = (kept[k] + 1 for k in pair)
        raise c.fail(
            key,
            f"initial pose: links {a} and {b} collide (closer than 2 x link_radius = "
            f'{2.0 * radius:g} cm); change {key}, or set self_collision = "ignore"',
        )


def check_subgoal_count(c: Checker, path: FloatArray, spacing: float) -> None:
    """At most :data:`MAX_SUBGOALS` subgoals along the path at ``spacing`` cm."""
    total = float(np.sum(np.hypot(*np.diff(path, axis=0).T))) if len(path) > 1 else 0.0
    if total / spacing > MAX_SUBGOALS:
        raise c.fail(
            "target.spacing",
            f"{spacing:g} cm along a {total:.4g} cm path gives more than {MAX_SUBGOALS} "
            "subgoals; use a larger spacing",
        )


def check_target_clear(c: Checker, target: TargetLike, obs: Obstacles, d_abort: float) -> None:
    """The target path is clear of the enclosure, so following it crashes nowhere.

    No segment of the path (through its points, and between its subgoals, which the end
    effector follows) touches or crosses a wall's centre line; no path point or subgoal lies
    inside a solid footprint (a ledge's shelf) or closer than ``d_abort`` to a wall. The path
    may follow the walls at any distance beyond ``d_abort`` (the target workspace is designed
    to). First,
    :func:`check_subgoal_count`.

    Args:
        c: the checker.
        target: the target workspace (its path, spacing and subgoals), cm.
        obs: the enclosure (:func:`obstacles`).
        d_abort: the crash distance, cm.
    """
    path, spacing = target.path, target.spacing
    check_subgoal_count(c, path, spacing)
    subgoals = target.subgoals()
    for j in range(len(path) - 1):
        i = obs.touching(path[j], path[j + 1])
        if i >= 0:
            raise c.fail(
                f"target.path[{j}]",
                f"the path from {_fmt(path[j])} to {_fmt(path[j + 1])} crosses {obs.wall_label(i)}",
            )
    # The path segment each subgoal lies on, by its arc length (subgoal s at s * spacing).
    cum = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(path, axis=0).T))])
    station = np.minimum(np.arange(len(subgoals)) * spacing, cum[-1])
    seg = np.clip(np.searchsorted(cum, station, side="right") - 1, 0, max(len(path) - 2, 0))
    labels = [(f"target.path[{j}]", f"point {_fmt(p)}") for j, p in enumerate(path)]
    labels += [
        (f"target.path[{seg[s]}]", f"subgoal {s} at {_fmt(g)}") for s, g in enumerate(subgoals)
    ]
    pts = np.vstack([path, subgoals])
    for k in obs.solid_hits(pts)[:1]:
        where, what = labels[k]
        i = obs.solid_at(pts[k])
        raise c.fail(
            where, f"{what} lies inside the shelf of ledge {obs.names[i]!r} (primitive[{i}])"
        )
    dist, prim = obs.nearest_all(pts)
    for k in np.flatnonzero(dist < d_abort)[:1]:
        where, what = labels[k]
        raise c.fail(
            where,
            f"{what} is {dist[k]:.3g} cm from {obs.wall_label(int(prim[k]))}, closer than "
            f"d_abort = {d_abort:g} cm (a crash)",
        )
    # Between two subgoals on one path segment the end effector stays on the path (checked
    # above); a chord cutting a corner of the path is checked here.
    for s in np.flatnonzero(seg[1:] != seg[:-1]):
        i = obs.touching(subgoals[s], subgoals[s + 1])
        if i >= 0:
            raise c.fail(
                f"target.path[{seg[s + 1]}]",
                f"the end effector's way from subgoal {s} at {_fmt(subgoals[s])} to subgoal "
                f"{s + 1} at {_fmt(subgoals[s + 1])} crosses {obs.wall_label(i)}",
            )
