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

Units: cm.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

__all__ = ["MAGIC_EPSILON", "nearest_wall_kernel", "wall_normals"]

MAGIC_EPSILON = 1e-5
"""Chipmunk's threshold: below this distance (cm) a point query reports the segment normal."""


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
            ax = wall_a[w, 0]
            ay = wall_a[w, 1]
            bx = wall_b[w, 0]
            by = wall_b[w, 1]
            # cpClosetPointOnSegment(p, a, b): b + (a - b) * clamp01(((a-b).(p-b)) / |a-b|^2)
            dx = ax - bx
            dy = ay - by
            t = (dx * (px - bx) + dy * (py - by)) / (dx * dx + dy * dy)
            t = min(max(t, 0.0), 1.0)
            cx = bx + dx * t
            cy = by + dy * t
            ex = px - cx
            ey = py - cy
            d = math.sqrt(ex * ex + ey * ey)
            dist = d - radius
            if dist < best:
                best = dist
                found = w
                if d > MAGIC_EPSILON:
                    gx = ex * (1.0 / d)
                    gy = ey * (1.0 / d)
                else:
                    gx = wall_n[w, 0]
                    gy = wall_n[w, 1]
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
