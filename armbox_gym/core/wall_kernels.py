"""Compiled nearest-wall queries: what the pymunk world answers, as closed forms in numba.

The world (:class:`armbox_gym.sim.world.World`) asks Chipmunk for the nearest wall of each
obstacle-avoidance point (``cpSpacePointQueryNearest``). :func:`nearest_wall_kernel` computes the
same answer without pymunk, for the compiled evaluator: the closest point on each wall segment
(Chipmunk's ``cpClosetPointOnSegment``, written in its order of operations, so the results agree
to the last bit), the distance to the wall's surface ``|p - closest| - r``, and the unit normal
into free space (the segment's own normal below Chipmunk's ``MAGIC_EPSILON``). Walls are visited
in ``scene.walls`` order and a wall replaces the best only when strictly nearer, so among walls
at exactly equal distance (a point whose nearest point is a corner two walls share) the first
wins; Chipmunk visits its bounding-box tree in its own order and may pick the other one.

:func:`nearest_wall_culled_kernel` gives the same answer faster: before the exact closest-point
arithmetic it skips every wall whose axis-aligned bounding box (:func:`wall_boxes`) is provably
farther than the best wall found so far (the culling argument is in its docstring).

Units: cm.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

__all__ = [
    "CULL_SLACK",
    "MAGIC_EPSILON",
    "cull_slack",
    "nearest_wall_culled_kernel",
    "nearest_wall_kernel",
    "lowest_tied_wall_kernel",
    "wall_boxes",
    "wall_normals",
]

MAGIC_EPSILON = 1e-5
"""Chipmunk's threshold: below this distance (cm) a point query reports the segment normal."""

CULL_SLACK = 1e-9
"""Relative margin of the bounding-box culls (here and in :mod:`armbox_gym.core.sweep`).

A distance computed in float64 from coordinates of magnitude at most M differs from the exact
one by a few units in the last place of M (about 1e-16 M per operation, a dozen operations);
a cull skips a wall only when its box is farther than the threshold by ``CULL_SLACK * M``,
some 10^5 times that error, so a skipped wall's computed distance is surely above it."""


@nb.njit(cache=True, fastmath=False)
def cull_slack(scale: float) -> float:  # pragma: no cover - compiled
    """The culls' absolute margin, cm, for coordinates of magnitude at most ``scale`` cm."""
    return CULL_SLACK * (1.0 + abs(scale))


def wall_normals(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Chipmunk's segment normals ``rperp(normalize(b - a))`` of (W, 2) wall ends, (W, 2)."""
    d = b - a
    length = np.sqrt(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1])
    inv = 1.0 / (length + np.finfo(np.float64).tiny)
    return np.column_stack((d[:, 1] * inv, -d[:, 0] * inv))


@nb.njit(cache=True, fastmath=False)
def nearest_wall_kernel(
    points, wall_a, wall_b, wall_n, wall_t, radius, max_distance, distance, normal, tangent, wall
):  # pragma: no cover - compiled
    """Nearest wall surface of each point within ``max_distance``, as Chipmunk reports it.

    Args:
        points: (k, 2) query points, cm.
        wall_a: (W, 2) first ends of the wall segments, cm.
        wall_b: (W, 2) second ends, cm.
        wall_n: (W, 2) segment normals (:func:`wall_normals`).
        wall_t: (W, 2) unit tangents along a -> b.
        radius: wall thickness radius r, cm.
        max_distance: query range, cm; points with no wall nearer get ``inf`` and wall -1.
        distance: (k,) written: distance to the nearest wall surface, cm.
        normal: (k, 2) written: unit normal into free space (zero when no wall is near).
        tangent: (k, 2) written: that wall's unit tangent (zero when none).
        wall: (k,) integer, written: index of that wall, -1 when none.
    """
    for p in range(points.shape[0]):
        px = points[p, 0]
        py = points[p, 1]
        best = max_distance
        found = -1
        gx = 0.0
        gy = 0.0
        for w in range(wall_a.shape[0]):
            d, ex, ey = _closest(px, py, wall_a[w, 0], wall_a[w, 1], wall_b[w, 0], wall_b[w, 1])
            dist = d - radius
            if dist < best:
                best = dist
                found = w
                gx, gy = _normal(d, ex, ey, wall_n[w, 0], wall_n[w, 1])
        _write(p, found, best, gx, gy, wall_t, distance, normal, tangent, wall)


@nb.njit(cache=True, fastmath=False, inline="always")
def _closest(px, py, ax, ay, bx, by):  # pragma: no cover - compiled
    """(|p - c|, p - c) for c Chipmunk's closest point of segment a-b to p, in its order."""
    # cpClosetPointOnSegment(p, a, b): b + (a - b) * clamp01(((a-b).(p-b)) / |a-b|^2)
    dx = ax - bx
    dy = ay - by
    t = (dx * (px - bx) + dy * (py - by)) / (dx * dx + dy * dy)
    t = min(max(t, 0.0), 1.0)
    cx = bx + dx * t
    cy = by + dy * t
    ex = px - cx
    ey = py - cy
    return math.sqrt(ex * ex + ey * ey), ex, ey


@nb.njit(cache=True, fastmath=False, inline="always")
def _normal(d, ex, ey, nx, ny):  # pragma: no cover - compiled
    """The query's unit normal: (ex, ey) / d, or the segment normal (nx, ny) below epsilon."""
    if d > MAGIC_EPSILON:
        return ex * (1.0 / d), ey * (1.0 / d)
    return nx, ny


@nb.njit(cache=True, fastmath=False, inline="always")
def _write(p, found, best, gx, gy, wall_t, distance, normal, tangent, wall):  # pragma: no cover
    """Write point p's answer (no wall within range when ``found`` < 0)."""
    if found < 0:
        distance[p] = np.inf
        normal[p, 0] = 0.0
        normal[p, 1] = 0.0
        tangent[p, 0] = 0.0
        tangent[p, 1] = 0.0
    else:
        distance[p] = best
        normal[p, 0] = gx
        normal[p, 1] = gy
        tangent[p, 0] = wall_t[found, 0]
        tangent[p, 1] = wall_t[found, 1]
    wall[p] = found


@nb.njit(cache=True, fastmath=False)
def wall_boxes(wall_a, wall_b, out):  # pragma: no cover - compiled
    """Axis-aligned bounding boxes of the walls' centre lines, in place.

    Args:
        wall_a: (W, 2) first ends, cm.
        wall_b: (W, 2) second ends, cm.
        out: (W, 4) written: x_min, y_min, x_max, y_max of each wall, cm.
    """
    for w in range(wall_a.shape[0]):
        out[w, 0] = min(wall_a[w, 0], wall_b[w, 0])
        out[w, 1] = min(wall_a[w, 1], wall_b[w, 1])
        out[w, 2] = max(wall_a[w, 0], wall_b[w, 0])
        out[w, 3] = max(wall_a[w, 1], wall_b[w, 1])


@nb.njit(cache=True, fastmath=False, inline="always")
def box_gap(px, py, boxes, w):  # pragma: no cover - compiled
    """A lower bound of the distance from (px, py) to box w: its larger axis gap, cm (0 inside)."""
    g = boxes[w, 0] - px
    h = px - boxes[w, 2]
    if h > g:
        g = h
    h = boxes[w, 1] - py
    if h > g:
        g = h
    h = py - boxes[w, 3]
    if h > g:
        g = h
    return g


@nb.njit(cache=True, fastmath=False)
def lowest_tied_wall_kernel(
    points, wall_a, wall_b, wall_n, wall_t, radius, distance, nearest, normal, tangent, wall
):  # fmt: skip  # pragma: no cover - compiled
    """Among walls exactly as near as the one found, take the first in index order, in place.

    The rule of :func:`nearest_wall_kernel` (walls in index order, the strictly nearer one
    replaces the best): a point can be exactly as far from two walls -- at the vertex two walls
    share, or midway between two parallel walls -- and which one it reads its field from
    matters when their fields differ. Chipmunk's nearest-point query walks its bounding-box
    tree instead and keeps the first it meets, so the pymunk world passes its answers through
    here: for each point, every wall of lower index than the one found whose distance (the same
    arithmetic, :func:`_closest`) equals it exactly takes its place, with its normal, tangent
    and closest point.

    Args:
        points: (k, 2) query points, cm.
        wall_a: (W, 2) first ends of the walls, cm.
        wall_b: (W, 2) second ends, cm.
        wall_n: (W, 2) segment normals (:func:`wall_normals`).
        wall_t: (W, 2) unit tangents along a -> b.
        radius: wall thickness radius r, cm.
        distance: (k,) the distances found, cm (unchanged: a tie is the same distance).
        nearest: (k, 2) closest points, cm, updated.
        normal: (k, 2) unit normals, updated.
        tangent: (k, 2) unit tangents, updated.
        wall: (k,) integer wall indices (-1: none within range), updated.
    """
    for p in range(points.shape[0]):
        found = wall[p]
        if found <= 0:
            continue
        px = points[p, 0]
        py = points[p, 1]
        for w in range(found):
            d, ex, ey = _closest(px, py, wall_a[w, 0], wall_a[w, 1], wall_b[w, 0], wall_b[w, 1])
            if d - radius == distance[p]:
                gx, gy = _normal(d, ex, ey, wall_n[w, 0], wall_n[w, 1])
                normal[p, 0] = gx
                normal[p, 1] = gy
                tangent[p, 0] = wall_t[w, 0]
                tangent[p, 1] = wall_t[w, 1]
                nearest[p, 0] = px - ex
                nearest[p, 1] = py - ey
                wall[p] = w
                break


@nb.njit(cache=True, fastmath=False)
def nearest_wall_culled_kernel(
    points, wall_a, wall_b, wall_n, wall_t, boxes, radius, max_distance, slack, distance,
    normal, tangent, wall,
):  # fmt: skip  # pragma: no cover - compiled
    """:func:`nearest_wall_kernel`'s answer, to the last bit, skipping walls that cannot win.

    Why a skipped wall cannot change the answer: the walls are still visited in index order and
    a wall still replaces the best only when strictly nearer. Wall w is skipped when
    ``gap - radius > best + slack``, with ``gap`` the point's distance to the wall's bounding
    box along one axis (:func:`box_gap`) and ``best`` the best so far. Every point of the
    segment lies in its box, so the exact distance to the wall's closest point is at least
    ``gap``; the computed ``d`` (closest point ``b + (a - b) t`` with ``t`` in [0, 1], then a
    square root) is within a few ulps of the coordinates' magnitude M of it, far below
    ``slack`` (:func:`cull_slack` of M). Hence the wall's computed ``d - radius`` is strictly
    greater than ``best``, the strict ``<`` would have rejected it, and ``best`` only
    decreases later: the skipped wall is neither the nearest nor tied with it, so the wall
    chosen (the first in index order among exact ties) and every output are unchanged.

    Args:
        points: (k, 2) query points, cm.
        wall_a: (W, 2) first ends of the wall segments, cm.
        wall_b: (W, 2) second ends, cm.
        wall_n: (W, 2) segment normals (:func:`wall_normals`).
        wall_t: (W, 2) unit tangents along a -> b.
        boxes: (W, 4) the walls' bounding boxes (:func:`wall_boxes`).
        radius: wall thickness radius r, cm.
        max_distance: query range, cm.
        slack: the cull's margin, cm: ``cull_slack(M)`` for M bounding ``|points|`` and the
            walls' ``|coordinates|``.
        distance: (k,) written, as :func:`nearest_wall_kernel`.
        normal: (k, 2) written.
        tangent: (k, 2) written.
        wall: (k,) integer, written.
    """
    for p in range(points.shape[0]):
        px = points[p, 0]
        py = points[p, 1]
        best = max_distance
        found = -1
        gx = 0.0
        gy = 0.0
        for w in range(wall_a.shape[0]):
            if box_gap(px, py, boxes, w) - radius > best + slack:
                continue
            d, ex, ey = _closest(px, py, wall_a[w, 0], wall_a[w, 1], wall_b[w, 0], wall_b[w, 1])
            dist = d - radius
            if dist < best:
                best = dist
                found = w
                gx, gy = _normal(d, ex, ey, wall_n[w, 0], wall_n[w, 1])
        _write(p, found, best, gx, gy, wall_t, distance, normal, tangent, wall)
