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
    "link_pair_distances",
    "link_pairs",
    "links_in_contact",
    "point_in_polygon",
    "point_segment_distance",
    "segment_distance",
    "segment_distances",
    "segments_conflict",
    "self_colliding_pair",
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


def _points_to_segments(p: FloatArray, a: FloatArray, b: FloatArray) -> FloatArray:
    """Distances from points ``p`` to segments a-b, broadcast over leading axes (last axis 2)."""
    d = b - a
    den = np.sum(d * d, axis=-1)
    num = np.sum((p - a) * d, axis=-1)
    t = np.clip(np.divide(num, den, out=np.zeros_like(num), where=den > 0.0), 0.0, 1.0)
    return np.hypot(*np.moveaxis(p - a - t[..., None] * d, -1, 0))


def segment_distances(p1: FloatArray, q1: FloatArray, p2: FloatArray, q2: FloatArray) -> FloatArray:
    """Shortest distances between segments p1-q1 and p2-q2, vectorised (0 where they cross), cm.

    The closed form of :func:`segment_distance` for arrays: two segments that cross in both
    interiors are 0 apart; otherwise the distance is the least of the four end-to-segment
    distances (which also covers touching and collinear overlap, where one of them is 0).

    Args:
        p1: (..., 2) first ends of the first segments, cm.
        q1: (..., 2) their second ends.
        p2: (..., 2) first ends of the second segments (broadcast against ``p1``).
        q2: (..., 2) their second ends.

    Returns:
        (...) distances, cm.

    >>> segment_distances(np.array([[0.0, 0], [0, 2]]), np.array([[2.0, 2], [2, 2]]),
    ...                   np.array([0.0, 2]), np.array([2.0, 0])).tolist()
    [0.0, 0.0]
    """
    p1, q1, p2, q2 = (np.asarray(x, dtype=np.float64) for x in (p1, q1, p2, q2))

    def cross(o: FloatArray, u: FloatArray, v: FloatArray) -> FloatArray:
        return (u[..., 0] - o[..., 0]) * (v[..., 1] - o[..., 1]) - (u[..., 1] - o[..., 1]) * (
            v[..., 0] - o[..., 0]
        )

    crossing = (cross(p1, q1, p2) * cross(p1, q1, q2) < 0.0) & (
        cross(p2, q2, p1) * cross(p2, q2, q1) < 0.0
    )
    ends = np.minimum(
        np.minimum(_points_to_segments(p1, p2, q2), _points_to_segments(q1, p2, q2)),
        np.minimum(_points_to_segments(p2, p1, q1), _points_to_segments(q2, p1, q1)),
    )
    return np.where(crossing, 0.0, ends)


def link_pairs(n_links: int) -> np.ndarray:
    """(P, 2) the index pairs (i, j), i + 2 <= j, of an arm's non-neighbour links, in order.

    Neighbour links share a joint, so only non-neighbours can collide with each other.

    >>> link_pairs(4).tolist()
    [[0, 2], [0, 3], [1, 3]]
    """
    pairs = [(i, j) for i in range(n_links) for j in range(i + 2, n_links)]
    return np.array(pairs, dtype=np.intp).reshape(-1, 2)


def link_pair_distances(points: FloatArray, radius: float = 0.0) -> FloatArray:
    """Clearance between every pair of non-neighbour links of an arm, cm, for one or many poses.

    The self-collision test's distance (beyond the paper): link k is the segment from point k
    to point k+1 of ``points`` (base, joints, end effector, as
    :func:`~armbox_gym.core.kinematics.forward_kinematics` returns them), and the pairs are
    :func:`link_pairs`. With ``radius`` the links are capsules of that radius and the result is
    the gap between their surfaces: the centre-line distance minus ``2 * radius``, negative
    where the capsules overlap.

    Pass the points of the reduced arm (zero-length links removed, as a recorded trajectory
    holds them): a zero-length link would make the two links around it non-neighbours, 0 cm
    apart at their shared joint.

    Args:
        points: (..., n+1, 2) points of an n-link arm, cm (e.g. a trajectory's (T+1, n+1, 2)).
        radius: the links' radius, cm (>= 0).

    Returns:
        (..., P) clearances in the order of :func:`link_pairs` (P = (n-1)(n-2)/2), cm.

    >>> pts = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 5.0], [0.0, 5.0]])  # a U, 5 cm wide
    >>> link_pair_distances(pts).tolist(), link_pair_distances(pts, radius=1.0).tolist()
    ([5.0], [3.0])
    """
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim < 2 or pts.shape[-1] != 2 or pts.shape[-2] < 2:
        raise ValueError(f"points must have shape (..., n+1, 2) with n >= 1, got {pts.shape}")
    if not radius >= 0.0:
        raise ValueError(f"radius must be >= 0 cm, got {radius}")
    pairs = link_pairs(pts.shape[-2] - 1)
    i, j = pairs[:, 0], pairs[:, 1]
    d = segment_distances(pts[..., i, :], pts[..., i + 1, :], pts[..., j, :], pts[..., j + 1, :])
    return d - 2.0 * radius


def links_in_contact(points: FloatArray, radius: float) -> np.ndarray:
    """Which pairs of non-neighbour links are in contact, for one or many poses (beyond the paper).

    The self-collision rule, written once: links i and j (i + 2 <= j, :func:`link_pairs`
    order) are in contact when their centre lines are closer than ``2 * radius`` (their
    capsules touch) or 0 apart (they cross or touch, which also covers ``radius = 0``).

    Args:
        points: (..., n+1, 2) points of the reduced arm (no zero-length links), cm.
        radius: the links' radius, cm.

    Returns:
        (..., P) bool, in :func:`link_pairs` order.
    """
    d = link_pair_distances(points)
    return (d < 2.0 * radius) | (d <= 0.0)


def self_colliding_pair(points: FloatArray, radius: float) -> tuple[int, int] | None:
    """The first pair of non-neighbour links of a pose that collide, or None (beyond the paper).

    The self-collision rule (:func:`links_in_contact`) at one pose.

    Args:
        points: (n+1, 2) points of the reduced arm (no zero-length links), cm.
        radius: the links' radius, cm.

    Returns:
        (i, j) 0-based link indices, or None.

    >>> self_colliding_pair(np.array([[0.0, 0], [10, 0], [10, 3], [0, 3]]), 2.0)
    (0, 2)
    """
    pts = np.asarray(points, dtype=np.float64)
    if pts.shape[0] < 4:
        return None
    hit = links_in_contact(pts, radius)
    if not hit.any():
        return None
    i, j = link_pairs(pts.shape[0] - 1)[int(np.argmax(hit))]
    return int(i), int(j)
