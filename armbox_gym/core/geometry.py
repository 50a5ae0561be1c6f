"""Plane geometry shared by every layer: distances to wall segments, polygons, crossings.

One source for each formula, used by scene validation, the world's clearance checks, the
matplotlib figures and the pygame arena. The point functions broadcast: pass scalars for one
point, or arrays (a grid, a pose's points) for many. Units: centimetres.

>>> float(point_segment_distance(0.0, 1.0, np.array([-1.0, 0.0]), np.array([1.0, 0.0])))
1.0
>>> bool(point_in_polygon(0.5, 0.5, np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])))
True
"""

from __future__ import annotations

import numpy as np

from armbox_gym.core.types import FloatArray

__all__ = [
    "point_in_polygon",
    "point_segment_distance",
    "segment_distance",
    "segments_conflict",
    "side_of_line",
]


def point_segment_distance(
    px: float | FloatArray, py: float | FloatArray, a: FloatArray, b: FloatArray
) -> FloatArray:
    """Distance from points (px, py) to the segment a-b, cm (closed form, clamped projection).

    Args:
        px: x of the points, cm: a scalar or an array of any shape.
        py: y of the points, same shape as ``px``.
        a: (2,) one end of the segment, cm.
        b: (2,) the other end, cm (may equal ``a``: the distance to a point).

    Returns:
        Distances of ``px``'s shape, cm.
    """
    d = b - a
    den = float(d[0] * d[0] + d[1] * d[1])
    if den == 0.0:
        return np.hypot(np.subtract(px, a[0]), np.subtract(py, a[1]))
    t = np.clip(((np.subtract(px, a[0])) * d[0] + (np.subtract(py, a[1])) * d[1]) / den, 0.0, 1.0)
    return np.hypot(np.subtract(px, a[0] + t * d[0]), np.subtract(py, a[1] + t * d[1]))


def segment_distance(a1: FloatArray, b1: FloatArray, a2: FloatArray, b2: FloatArray) -> float:
    """Shortest distance between segments a1-b1 and a2-b2 (0 if they cross), cm."""
    d1, d2, r = b1 - a1, b2 - a2, a2 - a1
    den = float(d1[0] * d2[1] - d1[1] * d2[0])
    if den != 0.0:
        t = float(r[0] * d2[1] - r[1] * d2[0]) / den
        u = float(r[0] * d1[1] - r[1] * d1[0]) / den
        if 0.0 <= t <= 1.0 and 0.0 <= u <= 1.0:
            return 0.0
    return float(
        min(
            point_segment_distance(a1[0], a1[1], a2, b2),
            point_segment_distance(b1[0], b1[1], a2, b2),
            point_segment_distance(a2[0], a2[1], a1, b1),
            point_segment_distance(b2[0], b2[1], a1, b1),
        )
    )


def _cross(u: FloatArray, v: FloatArray) -> float:
    return float(u[0] * v[1] - u[1] * v[0])


def side_of_line(a: FloatArray, b: FloatArray, p: FloatArray) -> float:
    """Signed distance of p from the line a -> b, cm (positive to the left)."""
    d = b - a
    return _cross(d, p - a) / float(np.hypot(d[0], d[1]))


def segments_conflict(
    a1: FloatArray, b1: FloatArray, a2: FloatArray, b2: FloatArray, *, eps: float = 1e-6
) -> bool:
    """Whether two segments cross in their interiors or overlap collinearly.

    Touching at endpoints and T-junctions (an endpoint on the other segment) are allowed, with
    ``eps`` cm of tolerance. A segment of zero length (a link of 1e-300 cm ends where it
    starts) is a point: it neither crosses nor overlaps anything.
    """
    d1, d2 = b1 - a1, b2 - a2
    l1, l2 = float(np.hypot(*d1)), float(np.hypot(*d2))
    if l1 == 0.0 or l2 == 0.0:
        return False
    denom = _cross(d1, d2)
    if abs(denom) > 1e-12 * l1 * l2:
        t = _cross(a2 - a1, d2) / denom
        u = _cross(a2 - a1, d1) / denom
        e1, e2 = eps / l1, eps / l2
        return e1 < t < 1 - e1 and e2 < u < 1 - e2
    if abs(_cross(d1, a2 - a1)) / l1 > eps:
        return False  # parallel, not collinear
    s0 = float(np.dot(a2 - a1, d1)) / l1
    s1 = float(np.dot(b2 - a1, d1)) / l1
    return min(l1, max(s0, s1)) - max(0.0, min(s0, s1)) > eps


def point_in_polygon(
    px: float | FloatArray, py: float | FloatArray, poly: FloatArray
) -> bool | np.ndarray:
    """Even-odd point-in-polygon test.

    Args:
        px: x of the points, cm: a scalar or an array of any shape.
        py: y of the points, same shape.
        poly: (m, 2) polygon vertices, cm, in order (closed implicitly).

    Returns:
        A bool for scalar input, else a boolean array of ``px``'s shape.
    """
    x, y = np.asarray(px, dtype=np.float64), np.asarray(py, dtype=np.float64)
    inside = np.zeros(np.broadcast(x, y).shape, dtype=bool)
    for (x1, y1), (x2, y2) in zip(poly, np.roll(poly, -1, axis=0), strict=True):
        if y1 == y2:
            continue
        crosses = (y1 > y) != (y2 > y)
        x_at = x1 + (y - y1) * (x2 - x1) / (y2 - y1)
        inside ^= crosses & (x < x_at)
    return bool(inside) if inside.ndim == 0 else inside
