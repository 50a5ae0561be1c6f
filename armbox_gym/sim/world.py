"""The pymunk world: a scene's enclosure as static segments and the arm as kinematic links.

The world answers geometric questions (how far is each obstacle-avoidance point from the
enclosure, does a link touch a wall, which repelling field is that wall's); the task
(:class:`armbox_gym.sim.task.TestTrajectory`), which is handed a world, scores them.

Collision filtering: walls are in category ``WALL_CATEGORY`` and only match links; links are
in category ``LINK_CATEGORY``, match only walls, and share ``ShapeFilter(group=1)`` so that an
arm's links never collide with each other (the pymunk idiom for composite bodies).

Poses: each link is a KINEMATIC body (fixed order, base to end effector) whose segment shape is
moved with ``Segment.unsafe_set_endpoints`` in world coordinates followed by
``Space.reindex_shape``; measured faster (about 0.7 us per link) than setting the body's
position and angle and reindexing its shapes (about 1.2 us). The bodies therefore stay at the
origin with angle 0; read link poses from the points, not from the bodies. Nothing here is
dynamic: the space is never stepped.

Distances: with ``wall_radius = 0`` (the default) walls are infinitely thin, so distances are
>= 0; with a positive radius a point inside a wall's thickness has a negative distance.

Pickling: a world pickles as its scene, settings and pose, and rebuilds its pymunk space (whose
cffi pointers do not pickle) when loaded.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pymunk

from armbox_gym.core.controller import FieldTables
from armbox_gym.core.sweep import step_sweep_kernel
from armbox_gym.core.types import FloatArray
from armbox_gym.core.wall_kernels import lowest_tied_wall_kernel, wall_normals
from armbox_gym.scene.model import Scene
from armbox_gym.sim.scene_arrays import clearance_range, scene_field_tables, wall_ends

try:  # The raw Chipmunk binding: avoids per-call allocations in point_query_nearest.
    from pymunk._chipmunk_cffi import ffi as _ffi
    from pymunk._chipmunk_cffi import lib as _lib
except ImportError:  # pragma: no cover
    _ffi = _lib = None

__all__ = [
    "LINK_CATEGORY",
    "LINK_GROUP",
    "WALL_CATEGORY",
    "Clearance",
    "Sweep",
    "World",
    "clearance_range",
    "scene_field_tables",
    "wall_ends",
]

WALL_CATEGORY = 0b01
"""Collision category bit of enclosure walls."""
LINK_CATEGORY = 0b10
"""Collision category bit of arm links."""
LINK_GROUP = 1
"""Shape group of all links: shapes of one non-zero group never collide."""


@dataclass(frozen=True)
class Clearance:
    """Nearest-wall information for k query points.

    Points farther than the world's ``max_distance`` from every wall have ``distance = inf``,
    ``wall = -1``, ``nearest = nan`` and zero ``normal`` and ``tangent``.

    Attributes:
        distance: (k,) distance to the nearest enclosure surface, cm.
        nearest: (k, 2) nearest point on that surface, cm.
        normal: (k, 2) unit normal at the nearest point, pointing into free space (toward the
            query point).
        tangent: (k, 2) unit tangent of the nearest wall, along its orientation a -> b.
        wall: (k,) index of the nearest wall in ``scene.walls`` (its field is
            ``scene.walls[i].field``).
    """

    distance: FloatArray
    nearest: FloatArray
    normal: FloatArray
    tangent: FloatArray
    wall: np.ndarray


@dataclass(frozen=True)
class Sweep:
    """What an arm passed through in one step from an old pose to a new one (:meth:`World.sweep`).

    Points move along straight chords and links sweep the quadrilateral of their old and new
    ends (:mod:`armbox_gym.core.sweep`); distances are to a wall's surface as in
    :class:`Clearance`.

    Attributes:
        chord_distance: (k,) least distance of each tested point's chord (points
            ``first_point..n``) to a wall's surface, cm.
        chord_wall: (k,) index of that wall, -1 without walls.
        crashed_point: index into the chord arrays of the first point whose chord comes within
            d_ABORT, or -1.
        link_distance: (n,) centre-line distance of each link to the nearest wall at the new
            pose, cm (0 when crossing).
        link_wall: (n,) index of that wall.
        link_cross: (n,) a wall the link's centre line crosses at the new pose, -1 for none.
        link_swept: (n,) a wall whose end lies in the region the link swept, -1 for none.
        reach: ``link_radius + wall_radius``, cm: a link closer than this touches.
    """

    chord_distance: FloatArray
    chord_wall: np.ndarray
    crashed_point: int
    link_distance: FloatArray
    link_wall: np.ndarray
    link_cross: np.ndarray
    link_swept: np.ndarray
    reach: float

    @property
    def link_contact(self) -> np.ndarray:
        """(n,) bool: the link touches a wall at the new pose or swept across a wall's end."""
        return (self.link_distance < self.reach) | (self.link_swept >= 0)

    @property
    def penetration(self) -> FloatArray:
        """(n,) ``reach - link_distance`` where positive, ``reach`` for a swept wall end, cm."""
        pen = np.maximum(self.reach - self.link_distance, 0.0)
        return np.where(self.link_swept >= 0, np.maximum(pen, self.reach), pen)


class World:
    """A pymunk space holding a scene's enclosure and an arm of the given link lengths.

    Args:
        scene: the scene (walls in ``scene.walls`` order).
        lengths: (n,) link lengths in cm, base to end effector. A zero-length link gets a body
            but no shape (it never touches anything).
        max_distance: clearance query range in cm; default: the largest field thickness plus
            ``d_abort`` plus 1 cm.
        wall_radius: thickness radius of the wall segments, cm.
        use_cffi: use the raw Chipmunk call for point queries (same results, about 2x faster);
            falls back to ``Space.point_query_nearest`` when False or unavailable.
    """

    def __init__(
        self,
        scene: Scene,
        lengths: FloatArray | tuple[float, ...],
        *,
        max_distance: float | None = None,
        wall_radius: float = 0.0,
        use_cffi: bool = True,
    ) -> None:
        self.scene = scene
        self.lengths = np.array(lengths, dtype=np.float64).reshape(-1)
        walls = scene.walls
        if max_distance is None:
            max_distance = clearance_range(scene)
        self.max_distance = float(max_distance)
        self.wall_radius = float(wall_radius)
        self.use_cffi = bool(use_cffi)
        self.fields: FieldTables = scene_field_tables(scene)
        """The walls' repelling fields in ``scene.walls`` order, with the sentinel row that
        ``Clearance.wall == -1`` reads (:class:`~armbox_gym.core.controller.FieldTables`)."""

        self.space = pymunk.Space()
        self.wall_filter = pymunk.ShapeFilter(mask=WALL_CATEGORY)
        """Query filter matching walls only."""
        self.wall_shapes: list[pymunk.Segment] = []
        self.wall_index: dict[pymunk.Shape, int] = {}
        """Wall shape -> index in ``scene.walls``."""
        static = self.space.static_body
        for i, w in enumerate(walls):
            seg = pymunk.Segment(static, tuple(w.a), tuple(w.b), self.wall_radius)
            seg.filter = pymunk.ShapeFilter(categories=WALL_CATEGORY, mask=LINK_CATEGORY)
            self.space.add(seg)
            self.wall_shapes.append(seg)
            self.wall_index[seg] = i
        self.wall_a, self.wall_b = wall_ends(scene)
        """(W, 2) first and second ends of the walls, cm (``scene.walls`` order), read-only,
        for the sweep kernels."""
        tangents = np.array([w.tangent for w in walls], dtype=np.float64).reshape(-1, 2)
        self._tangent_rows = [tuple(t) for t in tangents.tolist()]
        self._wall_t = np.ascontiguousarray(tangents)
        self._wall_n = wall_normals(self.wall_a, self.wall_b)

        link_filter = pymunk.ShapeFilter(
            group=LINK_GROUP, categories=LINK_CATEGORY, mask=WALL_CATEGORY
        )
        self.link_bodies: list[pymunk.Body] = []
        self.link_shapes: list[pymunk.Segment | None] = []
        for length in self.lengths.tolist():
            body = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
            self.space.add(body)
            self.link_bodies.append(body)
            shape = None
            if length > 0.0:
                shape = pymunk.Segment(body, (0.0, 0.0), (length, 0.0), scene.link_radius)
                shape.filter = link_filter
                self.space.add(shape)
            self.link_shapes.append(shape)
        self._live = [(i, s) for i, s in enumerate(self.link_shapes) if s is not None]

        self._fast = bool(self.use_cffi and _lib is not None)
        if self._fast:
            self._cp_space = self.space._space
            self._cp_filter = tuple(self.wall_filter)
            self._info = _ffi.new("cpPointQueryInfo *")
            self._cp_index = {s._shape: i for s, i in self.wall_index.items()}
            self._cp_live = [(i, shape._shape) for i, shape in self._live]
            self._set_ends = _lib.cpSegmentShapeSetEndpoints
            self._reindex = _lib.cpSpaceReindexShape
        self.space.reindex_static()

    def __getstate__(self) -> dict[str, object]:
        # pymunk's space and the cffi handles do not pickle: keep what rebuilds them, and the
        # pose (each live link's endpoints as pymunk holds them).
        return {
            "scene": self.scene,
            "lengths": self.lengths,
            "max_distance": self.max_distance,
            "wall_radius": self.wall_radius,
            "use_cffi": self.use_cffi,
            "pose": [(tuple(shape.a), tuple(shape.b)) for _, shape in self._live],
        }

    def __setstate__(self, state: dict[str, object]) -> None:
        pose = state.pop("pose")
        self.__init__(  # type: ignore[misc]
            state["scene"],
            state["lengths"],
            max_distance=state["max_distance"],
            wall_radius=state["wall_radius"],
            use_cffi=state["use_cffi"],
        )
        for (_, shape), (a, b) in zip(self._live, pose, strict=True):  # type: ignore[call-overload]
            shape.unsafe_set_endpoints(a, b)
            self.space.reindex_shape(shape)

    @property
    def n_links(self) -> int:
        """Number of links n (including zero-length ones)."""
        return int(self.lengths.size)

    def set_pose(self, points: FloatArray) -> None:
        """Place the links for the given base, joints and end effector.

        Args:
            points: (n+1, 2) base, joint and end-effector positions, cm.
        """
        pts = np.asarray(points, dtype=np.float64).tolist()
        if self._fast:  # the same two Chipmunk calls as pymunk's wrappers, without them
            set_ends, reindex_cp, space = self._set_ends, self._reindex, self._cp_space
            for i, cp_shape in self._cp_live:
                set_ends(cp_shape, pts[i], pts[i + 1])
                reindex_cp(space, cp_shape)
            return
        reindex = self.space.reindex_shape
        for i, shape in self._live:
            shape.unsafe_set_endpoints(pts[i], pts[i + 1])
            reindex(shape)

    def clearance(self, points: FloatArray) -> Clearance:
        """Nearest enclosure surface for each point, via pymunk's spatial index.

        Args:
            points: (k, 2) query points, cm.

        Returns:
            The :class:`Clearance` of the k points.
        """
        query_points = np.asarray(points, dtype=np.float64).reshape(-1, 2)
        pts = query_points.tolist()
        rows: list[float] = []
        tangents = self._tangent_rows
        maxd = self.max_distance
        if self._fast:
            info = self._info
            query = _lib.cpSpacePointQueryNearest
            index = self._cp_index
            space, filt = self._cp_space, self._cp_filter
            for p in pts:
                shape = query(space, p, maxd, filt, info)
                if shape == _ffi.NULL:
                    rows += _MISS
                    continue
                i = index[shape]
                pt, g = info.point, info.gradient
                rows += (info.distance, pt.x, pt.y, g.x, g.y, *tangents[i], i)
        else:
            query = self.space.point_query_nearest
            wall_filter = self.wall_filter
            wall_index = self.wall_index
            for p in pts:
                hit = query((p[0], p[1]), maxd, wall_filter)
                if hit is None:
                    rows += _MISS
                    continue
                i = wall_index[hit.shape]
                pt, g = hit.point, hit.gradient
                rows += (hit.distance, pt.x, pt.y, g.x, g.y, *tangents[i], i)
        a = np.array(rows, dtype=np.float64).reshape(-1, 8)
        distance, nearest, normal = a[:, 0], a[:, 1:3], a[:, 3:5]
        tangent, wall = a[:, 5:7], a[:, 7].astype(np.intp)
        # exact ties go to the lowest wall index, as in the compiled evaluator
        lowest_tied_wall_kernel(
            query_points, self.wall_a, self.wall_b,
            self._wall_n, self._wall_t, self.wall_radius, distance, nearest, normal, tangent,
            wall,
        )  # fmt: skip
        return Clearance(distance, nearest, normal, tangent, wall)

    def link_contacts(self, points: FloatArray | None = None) -> np.ndarray:
        """Which links touch a wall (a "minor hit" when mid-link, section 4).

        Asks pymunk for overlaps of each link segment (radius ``scene.link_radius``) with the
        walls, at the pose of the last :meth:`set_pose` or, if given, at ``points``.

        Args:
            points: (n+1, 2) base, joint and end-effector positions, cm; None keeps the pose.

        Returns:
            (n,) bool, True where the link overlaps a wall.
        """
        if points is not None:
            self.set_pose(points)
        out = np.zeros(self.n_links, dtype=bool)
        query = self.space.shape_query
        for i, shape in self._live:
            if query(shape):
                out[i] = True
        return out

    def sweep(
        self, old: FloatArray, new: FloatArray, d_abort: float, first_point: int = 2
    ) -> Sweep:
        """The sweep tests of a step from pose ``old`` to pose ``new`` (closed forms, numba).

        Independent of the pymunk pose (nothing is moved). The task
        (:meth:`armbox_gym.sim.task.TestTrajectory.step`) calls the kernel itself on
        preallocated buffers; this is the allocating front end.

        Args:
            old: (n+1, 2) base, joints and end effector at the start of the step, cm.
            new: (n+1, 2) the same at its end, cm.
            d_abort: d_ABORT, cm.
            first_point: first point whose chord is tested (2: the obstacle-avoidance points
                and the end effector; ``min(2, n)`` for short arms).
        """
        o = np.ascontiguousarray(old, dtype=np.float64).reshape(-1, 2)
        p = np.ascontiguousarray(new, dtype=np.float64).reshape(-1, 2)
        n = len(p) - 1
        k = len(p) - first_point
        chord_d, chord_w = np.empty(k), np.empty(k, dtype=np.int64)
        link_d, link_w = np.empty(n), np.empty(n, dtype=np.int64)
        cross, swept = np.empty(n, dtype=np.int64), np.empty(n, dtype=np.int64)
        first, _, _, _ = step_sweep_kernel(
            o, p, first_point, self.wall_a, self.wall_b, self.wall_radius, float(d_abort),
            chord_d, chord_w, link_d, link_w, cross, swept,
        )  # fmt: skip
        reach = self.scene.link_radius + self.wall_radius
        return Sweep(chord_d, chord_w, int(first), link_d, link_w, cross, swept, reach)


_MISS = (np.inf, np.nan, np.nan, 0.0, 0.0, 0.0, 0.0, -1.0)
