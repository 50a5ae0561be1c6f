"""Compiled sweep tests of one control step: what the arm passed through between two poses.

Collisions were once checked only at the pose a step ends in, so a fast step could carry a point
through a wall (tunnelling). These kernels check the step as a *sweep* from the old pose to the
new one (paper section 4: a crash is an obstacle-avoidance point within d_ABORT of the
enclosure, a minor hit a link touching it mid-link), with two straight-line approximations:

* a point moves along the straight **chord** from its old to its new position (the real path
  under a joint velocity is an arc; for the small steps of the null-space controller the two
  differ by far less than d_ABORT);
* a link sweeps the quadrilateral ``old_a, old_b, new_b, new_a`` (its ends moving along their
  chords); when that quadrilateral is self-intersecting (the link flips over) the region is
  the two triangles of the bow tie, which the even-odd rule gives.

Distances follow :meth:`armbox_gym.sim.world.World.clearance`: to a wall's *surface*, i.e. the
distance to its centre line minus ``wall_radius`` (0 by default: thin walls). A link touches a
wall when their centre lines are closer than ``link_radius + wall_radius`` (as
:meth:`~armbox_gym.sim.world.World.link_contacts`). The plain-NumPy closed forms of
:mod:`armbox_gym.core.geometry` are the reference these kernels are tested against.

The kernels take flat C-contiguous float64 arrays (points ``(k, 2)``, walls as their ends
``wall_a``, ``wall_b`` ``(W, 2)``) and write preallocated outputs; they do not check their
arguments. Units: cm.

:func:`step_contact_kernel` answers what the compiled evaluator asks of a step (is there a
chord crash, a crossing, a swept wall end, and how close is the nearest link) with the same
arithmetic, skipping by bounding boxes every test that cannot change an answer; its docstring
gives the argument and the tests pin it to :func:`step_sweep_kernel`.
"""

from __future__ import annotations

import math

import numba as nb

from armbox_gym.core.wall_kernels import box_gap

__all__ = [
    "chord_clearance_kernel",
    "link_cross_kernel",
    "link_depth_kernel",
    "point_in_quad",
    "pairwise_segment_distance_kernel",
    "segments_clear_kernel",
    "point_segment_distance_nb",
    "segment_distance_nb",
    "self_collision_kernel",
    "self_collision_substeps",
    "step_contact_kernel",
    "step_sweep_kernel",
    "swept_wall_end_kernel",
]


@nb.njit(cache=True, fastmath=False)
def point_segment_distance_nb(px, py, ax, ay, bx, by):  # pragma: no cover - compiled
    """Distance from (px, py) to segment a-b, cm (clamped projection; a == b allowed)."""
    dx, dy = bx - ax, by - ay
    den = dx * dx + dy * dy
    if den == 0.0:
        return math.hypot(px - ax, py - ay)
    t = ((px - ax) * dx + (py - ay) * dy) / den
    if t < 0.0:
        t = 0.0
    elif t > 1.0:
        t = 1.0
    return math.hypot(px - (ax + t * dx), py - (ay + t * dy))


@nb.njit(cache=True, fastmath=False)
def _orient(ax, ay, bx, by, cx, cy):  # pragma: no cover - compiled
    """Twice the signed area of a, b, c (> 0 when c is left of a -> b)."""
    return (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)


@nb.njit(cache=True, fastmath=False)
def _properly_cross(ax, ay, bx, by, cx, cy, dx, dy):  # pragma: no cover - compiled
    """Whether segments a-b and c-d cross at a point interior to both (strict signs)."""
    d1 = _orient(cx, cy, dx, dy, ax, ay)
    d2 = _orient(cx, cy, dx, dy, bx, by)
    d3 = _orient(ax, ay, bx, by, cx, cy)
    d4 = _orient(ax, ay, bx, by, dx, dy)
    return ((d1 > 0.0 and d2 < 0.0) or (d1 < 0.0 and d2 > 0.0)) and (
        (d3 > 0.0 and d4 < 0.0) or (d3 < 0.0 and d4 > 0.0)
    )


@nb.njit(cache=True, fastmath=False)
def segment_distance_nb(ax, ay, bx, by, cx, cy, dx, dy):  # pragma: no cover - compiled
    """Shortest distance between segments a-b and c-d, cm: 0 when they cross.

    Touching (an end on the other segment, collinear overlap) gives the endpoint distance, 0
    up to rounding.
    """
    if _properly_cross(ax, ay, bx, by, cx, cy, dx, dy):
        return 0.0
    return min(
        point_segment_distance_nb(ax, ay, cx, cy, dx, dy),
        point_segment_distance_nb(bx, by, cx, cy, dx, dy),
        point_segment_distance_nb(cx, cy, ax, ay, bx, by),
        point_segment_distance_nb(dx, dy, ax, ay, bx, by),
    )


@nb.njit(cache=True, fastmath=False)
def pairwise_segment_distance_kernel(p, q, a, b, out):  # pragma: no cover - compiled
    """:func:`segment_distance_nb` of every segment p-q against every segment a-b, in place.

    Args:
        p: (E, 2) first ends, cm.
        q: (E, 2) second ends, cm.
        a: (W, 2) first ends of the other segments (walls), cm.
        b: (W, 2) their second ends, cm.
        out: (E, W) distances, cm, written.
    """
    for e in range(p.shape[0]):
        for w in range(a.shape[0]):
            out[e, w] = segment_distance_nb(
                p[e, 0], p[e, 1], q[e, 0], q[e, 1], a[w, 0], a[w, 1], b[w, 0], b[w, 1]
            )


@nb.njit(cache=True, fastmath=False)
def segments_clear_kernel(p, q, a, b, need, out):  # pragma: no cover - compiled
    """Whether each segment p-q keeps ``need`` cm from every segment a-b, in place.

    ``out[e]`` is True when :func:`segment_distance_nb` of p-q against every wall is
    ``>= need[e]`` (the minimum of :func:`pairwise_segment_distance_kernel`'s row compared
    with ``need[e]``, without the (E, W) array: memory O(E + W)). A wall whose bounding box
    lies more than ``need[e]`` (plus a margin far above rounding) from the segment's box cannot
    be nearer and is skipped; the first wall nearer than ``need[e]`` ends the row.

    Args:
        p: (E, 2) first ends, cm.
        q: (E, 2) second ends, cm.
        a: (W, 2) first ends of the walls, cm.
        b: (W, 2) their second ends, cm.
        need: (E,) the clearance each segment must keep, cm.
        out: (E,) booleans, written.
    """
    for e in range(p.shape[0]):
        px, py, qx, qy = p[e, 0], p[e, 1], q[e, 0], q[e, 1]
        r = need[e] * (1.0 + 1e-9) + 1e-9
        xlo, xhi = min(px, qx) - r, max(px, qx) + r
        ylo, yhi = min(py, qy) - r, max(py, qy) + r
        ok = True
        for w in range(a.shape[0]):
            ax, ay, bx, by = a[w, 0], a[w, 1], b[w, 0], b[w, 1]
            if max(ax, bx) < xlo or min(ax, bx) > xhi or max(ay, by) < ylo or min(ay, by) > yhi:
                continue
            if segment_distance_nb(px, py, qx, qy, ax, ay, bx, by) < need[e]:
                ok = False
                break
        out[e] = ok


@nb.njit(cache=True, fastmath=False)
def _crosses_edge(px, py, x1, y1, x2, y2):  # pragma: no cover - compiled
    """One edge's even-odd toggle, the rule of :func:`armbox_gym.core.geometry.point_in_polygon`."""
    if y1 == y2:
        return False
    if (y1 > py) == (y2 > py):
        return False
    return px < x1 + (py - y1) * (x2 - x1) / (y2 - y1)


@nb.njit(cache=True, fastmath=False)
def point_in_quad(px, py, q0x, q0y, q1x, q1y, q2x, q2y, q3x, q3y):  # pragma: no cover
    """Even-odd test of (px, py) in the quadrilateral q0, q1, q2, q3 (closed implicitly).

    A self-intersecting quadrilateral (a bow tie) counts as its two triangles.
    """
    inside = False
    if _crosses_edge(px, py, q0x, q0y, q1x, q1y):
        inside = not inside
    if _crosses_edge(px, py, q1x, q1y, q2x, q2y):
        inside = not inside
    if _crosses_edge(px, py, q2x, q2y, q3x, q3y):
        inside = not inside
    if _crosses_edge(px, py, q3x, q3y, q0x, q0y):
        inside = not inside
    return inside


@nb.njit(cache=True, fastmath=False)
def chord_clearance_kernel(
    old, new, wall_a, wall_b, wall_radius, d_abort, dist_out, wall_out
):  # pragma: no cover - compiled
    """Clearance of each point's straight chord old -> new from the enclosure, in place.

    Args:
        old: (k, 2) positions at the start of the step, cm.
        new: (k, 2) positions at its end, cm.
        wall_a: (W, 2) first ends of the walls, cm.
        wall_b: (W, 2) second ends, cm.
        wall_radius: the walls' thickness radius, cm.
        d_abort: d_ABORT, cm.
        dist_out: (k,) out: least distance of the chord to a wall's surface (centre line
            minus ``wall_radius``), cm; inf without walls. Negative inside a thick wall.
        wall_out: (k,) int out: index of that wall, -1 without walls.

    Returns:
        The first point whose chord comes within ``d_abort`` (``dist_out < d_abort``), or -1.
    """
    first = -1
    for i in range(old.shape[0]):
        best = math.inf
        arg = -1
        ax, ay, bx, by = old[i, 0], old[i, 1], new[i, 0], new[i, 1]
        for w in range(wall_a.shape[0]):
            d = segment_distance_nb(
                ax, ay, bx, by, wall_a[w, 0], wall_a[w, 1], wall_b[w, 0], wall_b[w, 1]
            )
            if d < best:
                best = d
                arg = w
        dist_out[i] = best - wall_radius
        wall_out[i] = arg
        if first < 0 and best - wall_radius < d_abort:
            first = i
    return first


@nb.njit(cache=True, fastmath=False)
def link_depth_kernel(points, wall_a, wall_b, dist_out, wall_out):  # pragma: no cover
    """Least centre-line distance of each link of a pose to a wall, in place.

    Args:
        points: (n+1, 2) base, joints and end effector, cm (link i is points i -> i+1).
        wall_a: (W, 2) first ends of the walls, cm.
        wall_b: (W, 2) second ends, cm.
        dist_out: (n,) out: link-to-wall centre-line distance, cm (0 when crossing; inf
            without walls). Penetration is ``link_radius + wall_radius - dist_out`` where
            positive.
        wall_out: (n,) int out: index of that wall, -1 without walls.
    """
    for i in range(points.shape[0] - 1):
        best = math.inf
        arg = -1
        ax, ay, bx, by = points[i, 0], points[i, 1], points[i + 1, 0], points[i + 1, 1]
        for w in range(wall_a.shape[0]):
            d = segment_distance_nb(
                ax, ay, bx, by, wall_a[w, 0], wall_a[w, 1], wall_b[w, 0], wall_b[w, 1]
            )
            if d < best:
                best = d
                arg = w
        dist_out[i] = best
        wall_out[i] = arg


@nb.njit(cache=True, fastmath=False)
def link_cross_kernel(points, wall_a, wall_b, out):  # pragma: no cover - compiled
    """For each link of a pose, a wall its centre line crosses (to the far side), in place.

    A crossing is a proper intersection of the two centre lines (interior to both); a link
    that merely ends on a wall, or touches it, is a contact, not a crossing.

    Args:
        points: (n+1, 2) base, joints and end effector, cm.
        wall_a: (W, 2) first ends of the walls, cm.
        wall_b: (W, 2) second ends, cm.
        out: (n,) int out: the lowest index of a crossed wall, -1 for none.

    Returns:
        The first crossing link, or -1.
    """
    first = -1
    for i in range(points.shape[0] - 1):
        out[i] = -1
        ax, ay, bx, by = points[i, 0], points[i, 1], points[i + 1, 0], points[i + 1, 1]
        for w in range(wall_a.shape[0]):
            if _properly_cross(
                ax, ay, bx, by, wall_a[w, 0], wall_a[w, 1], wall_b[w, 0], wall_b[w, 1]
            ):
                out[i] = w
                break
        if first < 0 and out[i] >= 0:
            first = i
    return first


@nb.njit(cache=True, fastmath=False)
def swept_wall_end_kernel(old, new, wall_a, wall_b, out):  # pragma: no cover - compiled
    """For each link, a wall end inside the region it swept during the step, in place.

    Link i's region is the quadrilateral ``old[i], old[i+1], new[i+1], new[i]`` (even-odd: a
    bow tie is its two triangles). A wall end inside it means the link swept across the end or
    corner of that wall: a contact, even when neither pose touches.

    Args:
        old: (n+1, 2) the pose at the start of the step, cm.
        new: (n+1, 2) the pose at its end, cm.
        wall_a: (W, 2) first ends of the walls, cm.
        wall_b: (W, 2) second ends, cm.
        out: (n,) int out: the lowest index of such a wall, -1 for none.

    Returns:
        The first such link, or -1.
    """
    first = -1
    for i in range(old.shape[0] - 1):
        out[i] = -1
        q0x, q0y, q1x, q1y = old[i, 0], old[i, 1], old[i + 1, 0], old[i + 1, 1]
        q2x, q2y, q3x, q3y = new[i + 1, 0], new[i + 1, 1], new[i, 0], new[i, 1]
        for w in range(wall_a.shape[0]):
            if point_in_quad(
                wall_a[w, 0], wall_a[w, 1], q0x, q0y, q1x, q1y, q2x, q2y, q3x, q3y
            ) or point_in_quad(wall_b[w, 0], wall_b[w, 1], q0x, q0y, q1x, q1y, q2x, q2y, q3x, q3y):
                out[i] = w
                break
        if first < 0 and out[i] >= 0:
            first = i
    return first


@nb.njit(cache=True, fastmath=False)
def step_sweep_kernel(
    old,
    new,
    first_point,
    wall_a,
    wall_b,
    wall_radius,
    d_abort,
    chord_dist,
    chord_wall,
    link_dist,
    link_wall,
    link_cross,
    link_swept,
):  # pragma: no cover - compiled
    """All the sweep tests of one step in one call (the task's per-step entry point).

    Args:
        old: (n+1, 2) the pose at the start of the step, cm.
        new: (n+1, 2) the pose at its end, cm.
        first_point: index of the first point whose chord is tested (2: the
            obstacle-avoidance points, joints from the third on, and the end effector).
        wall_a: (W, 2) first ends of the walls, cm.
        wall_b: (W, 2) second ends, cm.
        wall_radius: the walls' thickness radius, cm.
        d_abort: d_ABORT, cm.
        chord_dist: (n+1-first_point,) out: the chords' clearances, cm
            (:func:`chord_clearance_kernel`).
        chord_wall: (n+1-first_point,) int out: their nearest walls.
        link_dist: (n,) out: the links' centre-line distances at the new pose, cm
            (:func:`link_depth_kernel`).
        link_wall: (n,) int out: their nearest walls.
        link_cross: (n,) out of :func:`link_cross_kernel` at the new pose.
        link_swept: (n,) out of :func:`swept_wall_end_kernel`.

    Returns:
        (crashed point, crossing link, sweeping link, nearest link): the first point (index
        into the chord arrays) whose chord comes within d_ABORT, the first link crossing a
        wall, the first link that swept across a wall's end (each -1 for none), and the link
        nearest a wall (its ``link_dist`` the least; -1 without links or walls).
    """
    crash = chord_clearance_kernel(
        old[first_point:], new[first_point:], wall_a, wall_b, wall_radius, d_abort, chord_dist,
        chord_wall,
    )  # fmt: skip
    link_depth_kernel(new, wall_a, wall_b, link_dist, link_wall)
    crossing = link_cross_kernel(new, wall_a, wall_b, link_cross)
    sweeping = swept_wall_end_kernel(old, new, wall_a, wall_b, link_swept)
    nearest = -1
    best = math.inf
    for i in range(link_dist.shape[0]):
        if link_dist[i] < best:
            best = link_dist[i]
            nearest = i
    return crash, crossing, sweeping, nearest


@nb.njit(cache=True, fastmath=False, inline="always")
def _pair_gap(xmin, ymin, xmax, ymax, boxes, w):  # pragma: no cover - compiled
    """A lower bound of the distance between a box and box w: their larger axis gap, cm."""
    g = boxes[w, 0] - xmax
    h = xmin - boxes[w, 2]
    if h > g:
        g = h
    h = boxes[w, 1] - ymax
    if h > g:
        g = h
    h = ymin - boxes[w, 3]
    if h > g:
        g = h
    return g


@nb.njit(cache=True, fastmath=False, inline="always")
def _point_box_gap(px, py, xmin, ymin, xmax, ymax):  # pragma: no cover - compiled
    """A lower bound of the distance from (px, py) to a box: its larger axis gap, cm."""
    g = xmin - px
    h = px - xmax
    if h > g:
        g = h
    h = ymin - py
    if h > g:
        g = h
    h = py - ymax
    if h > g:
        g = h
    return g


@nb.njit(cache=True, fastmath=False)
def step_contact_kernel(
    old, new, first_point, wall_a, wall_b, boxes, wall_radius, d_abort, reach, slack,
    chord_dist, chord_wall,
):  # fmt: skip  # pragma: no cover - compiled
    """What the compiled evaluator needs of :func:`step_sweep_kernel`, the same to the last bit.

    The answers, and why skipping by bounding boxes cannot change them. Every distance below
    is one of :func:`point_segment_distance_nb`'s (a point to a segment, clamped projection,
    then ``hypot``) or 0.0 for a proper crossing, and :func:`segment_distance_nb` is the
    ``min`` of those. A point-segment distance computed from coordinates of magnitude at most
    M is at least the point's axis gap to the segment's bounding box less a few ulps of M (the
    projection lies in the box to within an ulp, the subtraction and ``hypot`` are correctly
    rounded to within an ulp), far less than ``slack``
    (:func:`~armbox_gym.core.wall_kernels.cull_slack` of M). So a distance whose box gap
    exceeds a threshold by ``slack`` is surely above the threshold, and skipping it changes no
    ``min`` that is compared with that threshold. The crossing tests (:func:`_properly_cross`,
    eight products) always run, exactly as the reference runs them.

    * crashed point: the first chord ``old[p] -> new[p]`` (p >= ``first_point``) whose least
      distance ``best`` to a wall has ``best - wall_radius < d_abort``. Rounding is monotone,
      so ``min(x) - r`` rounds to ``min(x - r)``: the chord crashes iff one of its candidate
      distances (0.0 for a crossed wall, else the four point-segment distances of each wall)
      has ``x - r < d_abort``; candidates with box gap above ``d_abort + r + slack`` are
      skipped, and the chord's scan stops at the first hit. For that chord only,
      :func:`chord_clearance_kernel` then writes its exact ``chord_dist`` and ``chord_wall``
      (the nearest wall, first in index order among ties).
    * crossing link and wall: the first link of ``new`` whose centre line properly crosses a
      wall, and the lowest such wall (:func:`link_cross_kernel`'s first link and its entry).
    * sweeping link: the first link whose swept quadrilateral holds a wall end
      (:func:`swept_wall_end_kernel`). A wall end with ``y >= `` the quad's largest y or
      ``y <`` its least toggles no edge of :func:`point_in_quad` (every edge has both ends on
      one side); one left of the quad's box by more than ``slack`` toggles every edge it
      straddles, an even number around the closed quadrilateral; one right of it toggles
      none (an edge's crossing abscissa lies between the edge's ends to within rounding). In
      all three cases it is outside, and is skipped.
    * least: ``min(reach, the least link-wall distance of new)``, i.e. the nearest link's
      :func:`link_depth_kernel` distance wherever that is below ``reach`` (the contact
      threshold). It is a ``min`` over all links, walls and candidates, so the order of the
      scan does not matter and a candidate whose box gap exceeds the running minimum by
      ``slack`` is skipped.

    Args:
        old: (n+1, 2) the pose at the start of the step, cm.
        new: (n+1, 2) the pose at its end, cm.
        first_point: index of the first point whose chord is tested.
        wall_a: (W, 2) first ends of the walls, cm.
        wall_b: (W, 2) second ends, cm.
        boxes: (W, 4) the walls' bounding boxes
            (:func:`~armbox_gym.core.wall_kernels.wall_boxes`).
        wall_radius: the walls' thickness radius, cm.
        d_abort: d_ABORT, cm.
        reach: the contact threshold (link radius + wall radius), cm.
        slack: the culls' margin, cm, ``cull_slack(M)`` for M bounding every coordinate.
        chord_dist: (n+1-first_point,) out: only the crashed point's entry is written, as
            :func:`chord_clearance_kernel` writes it.
        chord_wall: (n+1-first_point,) int out: likewise.

    Returns:
        (crashed point, crossing link, its wall, sweeping link, least): -1 for none; least as
        above (``reach`` when no link is nearer).
    """
    n_walls = wall_a.shape[0]
    n_links = new.shape[0] - 1
    # chords
    crash = -1
    limit = d_abort + wall_radius + slack
    for p in range(first_point, new.shape[0]):
        ax, ay, bx, by = old[p, 0], old[p, 1], new[p, 0], new[p, 1]
        xmin, xmax = min(ax, bx), max(ax, bx)
        ymin, ymax = min(ay, by), max(ay, by)
        hit = False
        for w in range(n_walls):
            cx, cy, dx, dy = wall_a[w, 0], wall_a[w, 1], wall_b[w, 0], wall_b[w, 1]
            if _properly_cross(ax, ay, bx, by, cx, cy, dx, dy):
                if 0.0 - wall_radius < d_abort:
                    hit = True
                    break
                continue
            if _pair_gap(xmin, ymin, xmax, ymax, boxes, w) > limit:
                continue
            if box_gap(ax, ay, boxes, w) <= limit:
                if point_segment_distance_nb(ax, ay, cx, cy, dx, dy) - wall_radius < d_abort:
                    hit = True
                    break
            if box_gap(bx, by, boxes, w) <= limit:
                if point_segment_distance_nb(bx, by, cx, cy, dx, dy) - wall_radius < d_abort:
                    hit = True
                    break
            if _point_box_gap(cx, cy, xmin, ymin, xmax, ymax) <= limit:
                if point_segment_distance_nb(cx, cy, ax, ay, bx, by) - wall_radius < d_abort:
                    hit = True
                    break
            if _point_box_gap(dx, dy, xmin, ymin, xmax, ymax) <= limit:
                if point_segment_distance_nb(dx, dy, ax, ay, bx, by) - wall_radius < d_abort:
                    hit = True
                    break
        if hit:
            crash = p - first_point
            chord_clearance_kernel(
                old[p : p + 1], new[p : p + 1], wall_a, wall_b, wall_radius, d_abort,
                chord_dist[crash : crash + 1], chord_wall[crash : crash + 1],
            )  # fmt: skip
            break
    # links at the new pose: crossings and the least distance
    crossing = -1
    cross_wall = -1
    least = reach
    for i in range(n_links):
        ax, ay, bx, by = new[i, 0], new[i, 1], new[i + 1, 0], new[i + 1, 1]
        xmin, xmax = min(ax, bx), max(ax, bx)
        ymin, ymax = min(ay, by), max(ay, by)
        for w in range(n_walls):
            cx, cy, dx, dy = wall_a[w, 0], wall_a[w, 1], wall_b[w, 0], wall_b[w, 1]
            if _properly_cross(ax, ay, bx, by, cx, cy, dx, dy):
                if crossing < 0:
                    crossing = i
                    cross_wall = w
                if 0.0 < least:
                    least = 0.0
                continue
            bound = least + slack
            if _pair_gap(xmin, ymin, xmax, ymax, boxes, w) > bound:
                continue
            if box_gap(ax, ay, boxes, w) <= bound:
                d = point_segment_distance_nb(ax, ay, cx, cy, dx, dy)
                if d < least:
                    least = d
                    bound = least + slack
            if box_gap(bx, by, boxes, w) <= bound:
                d = point_segment_distance_nb(bx, by, cx, cy, dx, dy)
                if d < least:
                    least = d
                    bound = least + slack
            if _point_box_gap(cx, cy, xmin, ymin, xmax, ymax) <= bound:
                d = point_segment_distance_nb(cx, cy, ax, ay, bx, by)
                if d < least:
                    least = d
                    bound = least + slack
            if _point_box_gap(dx, dy, xmin, ymin, xmax, ymax) <= bound:
                d = point_segment_distance_nb(dx, dy, ax, ay, bx, by)
                if d < least:
                    least = d
    # swept wall ends
    sweeping = -1
    for i in range(n_links):
        q0x, q0y, q1x, q1y = old[i, 0], old[i, 1], old[i + 1, 0], old[i + 1, 1]
        q2x, q2y, q3x, q3y = new[i + 1, 0], new[i + 1, 1], new[i, 0], new[i, 1]
        xmin = min(min(q0x, q1x), min(q2x, q3x)) - slack
        xmax = max(max(q0x, q1x), max(q2x, q3x)) + slack
        ymin = min(min(q0y, q1y), min(q2y, q3y))
        ymax = max(max(q0y, q1y), max(q2y, q3y))
        for w in range(n_walls):
            for end in range(2):
                if end == 0:
                    px, py = wall_a[w, 0], wall_a[w, 1]
                else:
                    px, py = wall_b[w, 0], wall_b[w, 1]
                if py >= ymax or py < ymin or px < xmin or px > xmax:
                    continue
                if point_in_quad(px, py, q0x, q0y, q1x, q1y, q2x, q2y, q3x, q3y):
                    sweeping = i
                    break
            if sweeping >= 0:
                break
        if sweeping >= 0:
            break
    return crash, crossing, cross_wall, sweeping, least


SELF_SUBSTEPS_MAX = 4096
"""The most sub-steps :func:`self_collision_kernel` takes of one step (a step whose points move
farther than this many link radii is checked at this resolution)."""


@nb.njit(cache=True, fastmath=False)
def self_collision_substeps(old, new, radius):  # pragma: no cover - compiled
    """How many sub-steps the self-collision sweep takes: ceil(longest chord / radius), >= 1.

    Every point of every link moves along a straight line (its ends along their chords), so a
    link point moves at most the longest chord ``D`` in a step and at most ``D / s <= radius``
    between two sub-steps. ``radius <= 0`` (line links) takes :data:`SELF_SUBSTEPS_MAX`.
    """
    longest = 0.0
    for k in range(new.shape[0]):
        d = math.hypot(new[k, 0] - old[k, 0], new[k, 1] - old[k, 1])
        if d > longest:
            longest = d
    if not radius > 0.0:
        return SELF_SUBSTEPS_MAX if longest > 0.0 else 1
    s = math.ceil(longest / radius)
    if s < 1:
        return 1
    return min(s, SELF_SUBSTEPS_MAX)


@nb.njit(cache=True, fastmath=False)
def self_collision_kernel(old, new, radius):  # pragma: no cover - compiled
    """The first pair of non-neighbour links that touch (capsules) or cross during a step.

    The self-collision test (beyond the paper), swept: the arm's points move along their chords
    from ``old`` to ``new`` (the wall sweep's model), sampled at ``t = k / s``, k = 1..s
    (:func:`self_collision_substeps`; ``t = 1`` is ``new`` itself). At each sample every pair
    (i, j), i + 2 <= j (:func:`~armbox_gym.core.geometry.link_pairs` order) is tested: their
    centre lines closer than ``2 * radius``, or 0 apart (crossing or touching), collide.

    Why no crossing is missed: between two samples every link point moves at most
    ``radius``, so two centre lines that cross at some instant are at most ``radius`` apart
    (each moved at most ``radius / 2``) at the nearest sample, < ``2 * radius``; likewise any
    touch deeper than ``radius`` (centre lines closer than ``radius``) is caught. Only a graze
    with the centre lines between ``radius`` and ``2 * radius`` apart for less than a
    sub-step can go unseen. The pose ``old`` (t = 0) is the previous step's, already checked.

    Args:
        old: (n+1, 2) the pose the step starts from, cm.
        new: (n+1, 2) the pose it ends in, cm.
        radius: the links' radius, cm.

    Returns:
        (i, j) the first colliding pair at the first sample with one, else (-1, -1).
    """
    n = new.shape[0] - 1
    if n < 3:
        return -1, -1
    reach = 2.0 * radius
    s = self_collision_substeps(old, new, radius)
    for k in range(1, s + 1):
        last = k == s
        t = k / s
        for i in range(n - 2):
            if last:
                ax, ay, bx, by = new[i, 0], new[i, 1], new[i + 1, 0], new[i + 1, 1]
            else:
                ax = old[i, 0] + t * (new[i, 0] - old[i, 0])
                ay = old[i, 1] + t * (new[i, 1] - old[i, 1])
                bx = old[i + 1, 0] + t * (new[i + 1, 0] - old[i + 1, 0])
                by = old[i + 1, 1] + t * (new[i + 1, 1] - old[i + 1, 1])
            for j in range(i + 2, n):
                if last:
                    cx, cy, dx, dy = new[j, 0], new[j, 1], new[j + 1, 0], new[j + 1, 1]
                else:
                    cx = old[j, 0] + t * (new[j, 0] - old[j, 0])
                    cy = old[j, 1] + t * (new[j, 1] - old[j, 1])
                    dx = old[j + 1, 0] + t * (new[j + 1, 0] - old[j + 1, 0])
                    dy = old[j + 1, 1] + t * (new[j + 1, 1] - old[j + 1, 1])
                # a cheap reject: the boxes of the two centre lines farther apart than reach
                if (
                    min(ax, bx) - max(cx, dx) > reach
                    or min(cx, dx) - max(ax, bx) > reach
                    or min(ay, by) - max(cy, dy) > reach
                    or min(cy, dy) - max(ay, by) > reach
                ):
                    continue
                d = segment_distance_nb(ax, ay, bx, by, cx, cy, dx, dy)
                if d < reach or d <= 0.0:
                    return i, j
    return -1, -1
