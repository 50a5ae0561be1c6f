"""A collision-free route through an enclosure's free space, from the gate to the target.

The test trajectory's route is its attractive poles (paper section 3): the end effector is
drawn from pole to pole into the enclosure, then to the target workspace. A scene written by
hand places them by eye; :func:`plan_route` finds them: the shortest path from a point just
inside the opening's gate to the target path's first point (t1) that keeps ``clearance`` cm
from every wall, through a *visibility graph*. The graph's nodes are the start, the goal and
points offset around every wall end (the shortest path in a polygonal free space bends only
around obstacle vertices, here around discs of the clearance's size); an edge joins two nodes
when the segment between them keeps the clearance from every wall and does not cross the gate
(so the route cannot leave the enclosure and come back in elsewhere). Dijkstra on it gives the
path; :func:`route_poles` turns it into attractive poles.

Pure geometry on a :class:`~armbox_gym.scene.model.Scene` (NumPy only). Units: cm.

>>> from armbox_gym.scene.library import load_scene
>>> route = plan_route(load_scene("hyperredundant"), clearance=15.0)
>>> len(route.path) >= 3, route.length > 200.0
(True, True)
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass

import numpy as np

from armbox_gym.core.sweep import pairwise_segment_distance_kernel, segments_clear_kernel
from armbox_gym.core.types import FloatArray
from armbox_gym.scene.model import Scene

__all__ = [
    "CORNER_DIRECTIONS",
    "Route",
    "RouteError",
    "gate_entry",
    "plan_route",
    "route_poles",
    "corner_nodes",
    "segment_clearance",
    "segments_clear",
    "shortest_paths",
]

CORNER_DIRECTIONS = 8
"""Offsets placed around each wall end (evenly spaced directions)."""


class RouteError(ValueError):
    """No collision-free route exists at the clearance asked for (or the scene has no gate)."""


@dataclass(frozen=True)
class Route:
    """A collision-free polyline from just inside the gate to the target path's first point.

    Attributes:
        path: (k, 2) the polyline, cm: ``path[0]`` inside the gate, ``path[-1]`` the target
            path's first point.
        clearance: the least distance kept from every wall along the interior edges, cm.
        length: the polyline's length, cm.
    """

    path: FloatArray
    clearance: float
    length: float


def segment_clearance(p: FloatArray, q: FloatArray, a: FloatArray, b: FloatArray) -> FloatArray:
    """Distances between E segments p-q and W segments a-b (0 where they cross), cm.

    :func:`armbox_gym.core.sweep.segment_distance_nb` of every pair (the one source of the
    formula, as in the crash and contact tests).

    Args:
        p: (E, 2) first ends, cm.
        q: (E, 2) second ends, cm.
        a: (W, 2) first ends of the walls, cm.
        b: (W, 2) second ends of the walls, cm.

    Returns:
        (E, W) shortest distances, cm.

    >>> d = segment_clearance(np.array([[0.0, 1]]), np.array([[2.0, 1]]),
    ...                       np.array([[0.0, 0], [1.0, -1]]), np.array([[2.0, 0], [1.0, 3]]))
    >>> d.round(6).tolist()
    [[1.0, 0.0]]
    """
    p, q, a, b = (np.ascontiguousarray(x, dtype=np.float64).reshape(-1, 2) for x in (p, q, a, b))
    out = np.empty((p.shape[0], a.shape[0]))
    pairwise_segment_distance_kernel(p, q, a, b, out)
    return out


def segments_clear(
    p: FloatArray, q: FloatArray, a: FloatArray, b: FloatArray, need: FloatArray | float
) -> np.ndarray:
    """Whether each segment p-q keeps ``need`` cm from every wall a-b, memory O(E + W).

    The same answer as ``segment_clearance(p, q, a, b).min(axis=1) >= need`` (one formula,
    :func:`armbox_gym.core.sweep.segment_distance_nb`), without the (E, W) array: walls whose
    bounding box is farther than ``need`` are skipped, and a row stops at its first near wall.

    Args:
        p: (E, 2) first ends, cm.
        q: (E, 2) second ends, cm.
        a: (W, 2) first ends of the walls, cm (at least one wall).
        b: (W, 2) second ends of the walls, cm.
        need: (E,) or a scalar: the clearance to keep, cm.

    Returns:
        (E,) booleans.

    >>> segments_clear(np.array([[0.0, 1]]), np.array([[2.0, 1]]),
    ...                np.array([[0.0, 0]]), np.array([[2.0, 0]]), 1.0).tolist()
    [True]
    """
    p, q, a, b = (np.ascontiguousarray(x, dtype=np.float64).reshape(-1, 2) for x in (p, q, a, b))
    need_e = np.ascontiguousarray(np.broadcast_to(need, (p.shape[0],)), dtype=np.float64)
    out = np.empty(p.shape[0], dtype=np.bool_)
    segments_clear_kernel(p, q, a, b, need_e, out)
    return out


def corner_nodes(wa: FloatArray, wb: FloatArray, radius: float, k: int) -> FloatArray:
    """Visibility-graph nodes: ``k`` points on a circle of ``radius`` around every wall end.

    A shortest path keeping a clearance from the walls bends only around wall ends; the
    points sit at angles ``2 pi (i + 1/2) / k``. Ends shared by two walls count once.

    Args:
        wa: (W, 2) first ends of the walls, cm.
        wb: (W, 2) second ends, cm.
        radius: the circle's radius, cm.
        k: points per wall end.

    Returns:
        (E k, 2) nodes, cm.
    """
    ends = np.unique(np.round(np.vstack([wa, wb]), 9), axis=0)
    angles = 2.0 * math.pi * (np.arange(k) + 0.5) / k
    ring = radius * np.column_stack([np.cos(angles), np.sin(angles)])
    return (ends[:, None, :] + ring[None, :, :]).reshape(-1, 2)


def shortest_paths(
    nodes: FloatArray, i: np.ndarray, j: np.ndarray, source: int = 0, goal: int | None = None
) -> tuple[list[float], list[int]]:
    """Dijkstra over the visibility graph whose edges are ``nodes[i]``-``nodes[j]``, cm.

    Args:
        nodes: (N, 2) the graph's points, cm.
        i: (E,) one end of each edge (indices into ``nodes``); edges are undirected.
        j: (E,) the other end.
        source: where the paths start.
        goal: stop once this node is settled (None: every node).

    Returns:
        ``(dist, prev)``: each node's path length from ``source`` (``inf`` if unreachable) and
        its predecessor on that path (-1 for none).
    """
    weight = np.hypot(*(nodes[i] - nodes[j]).T)
    adj: list[list[tuple[int, float]]] = [[] for _ in range(len(nodes))]
    ends = zip(np.asarray(i).tolist(), np.asarray(j).tolist(), weight.tolist(), strict=True)
    for u, v, w in ends:
        adj[u].append((v, w))
        adj[v].append((u, w))
    dist = [math.inf] * len(nodes)
    prev = [-1] * len(nodes)
    dist[source] = 0.0
    heap = [(0.0, source)]
    while heap:
        d, u = heapq.heappop(heap)
        if d > dist[u]:
            continue
        if u == goal:
            break
        for v, w in adj[u]:
            if d + w < dist[v]:
                dist[v], prev[v] = d + w, u
                heapq.heappush(heap, (d + w, v))
    return dist, prev


def gate_entry(scene: Scene, depth: float | None = None) -> FloatArray:
    """(2,) the route's start: ``depth`` cm inside the gate's midpoint (default a quarter gap).

    Raises:
        RouteError: for a scene without an opening.
    """
    gate, frame = scene.gate, scene.gate_frame
    if gate is None or frame is None:
        raise RouteError(f"scene {scene.name!r} has no opening: no gate to plan a route from")
    width = float(np.hypot(*(gate[1] - gate[0])))
    d = 0.25 * width if depth is None else float(depth)
    return np.asarray(0.5 * (gate[0] + gate[1]) + d * np.array(frame[2:]), dtype=float)


def plan_route(scene: Scene, clearance: float, *, depth: float | None = None) -> Route:
    """The shortest path from inside the gate to the target keeping ``clearance`` from walls.

    The clearance is kept along every edge except where an edge meets the start or the goal
    (those may lie nearer a wall: there it is the smaller of ``clearance`` and 0.9 times the
    point's own clearance).

    Args:
        scene: the scene (it needs an opening).
        clearance: the distance to keep from every wall, cm (> 0).
        depth: how far inside the gate's midpoint the route starts, cm (default a quarter of
            the gap).

    Returns:
        The route.

    Raises:
        RouteError: without an opening, or when no path keeps the clearance.
        ValueError: for a clearance that is not > 0.
    """
    if not clearance > 0.0:
        raise ValueError(f"clearance must be > 0 cm, got {clearance}")
    start = gate_entry(scene, depth)
    goal = np.asarray(scene.target.path[0], dtype=float)
    gate = scene.gate
    assert gate is not None
    walls = scene.walls
    wa = np.array([w.a for w in walls], dtype=float).reshape(-1, 2)
    wb = np.array([w.b for w in walls], dtype=float).reshape(-1, 2)
    cand = corner_nodes(wa, wb, 1.5 * clearance, CORNER_DIRECTIONS)
    keep = segments_clear(cand, cand, wa, wb, clearance)
    nodes = np.vstack([start, goal, cand[keep]])
    own = segment_clearance(nodes[:2], nodes[:2], wa, wb).min(axis=1)
    need = np.full(len(nodes), clearance)
    need[:2] = np.minimum(clearance, 0.9 * own)
    dist, prev = _route_dijkstra(nodes, need, wa, wb, gate)
    if not math.isfinite(dist[1]):
        raise RouteError(
            f"no collision-free path from the gate to the target keeps {clearance:g} cm from "
            f"every wall in scene {scene.name!r}"
        )
    order = [1]
    while order[-1] != 0:
        order.append(prev[order[-1]])
    path = nodes[order[::-1]]
    return Route(path=path, clearance=float(clearance), length=float(dist[1]))


def _route_dijkstra(
    nodes: FloatArray, need: FloatArray, wa: FloatArray, wb: FloatArray, gate: FloatArray
) -> tuple[list[float], list[int]]:
    """:func:`shortest_paths` from node 0 to node 1 over the visibility graph, built lazily.

    An edge u-v exists when it keeps ``min(need[u], need[v])`` cm from every wall and does not
    cross the gate. Instead of testing all N^2 / 2 node pairs up front, the edges of a node are
    tested when Dijkstra settles it, and only to the nodes not yet settled (an edge back to a
    settled node never shortens a path): memory O(N + W) per node, and nodes beyond the goal's
    distance (walls out of the way) are never expanded. Edges are tested as ``nodes[min]`` to
    ``nodes[max]`` and relaxed in increasing index, as :func:`shortest_paths` relaxes them, so
    the distances and predecessors are the same as that of the full graph.

    Returns:
        ``(dist, prev)`` as :func:`shortest_paths`'s (the search stops once node 1 is settled).
    """
    n = len(nodes)
    dist = [math.inf] * n
    prev = [-1] * n
    done = np.zeros(n, dtype=bool)
    dist[0] = 0.0
    heap = [(0.0, 0)]
    while heap:
        d, u = heapq.heappop(heap)
        if d > dist[u]:
            continue
        done[u] = True
        if u == 1:
            break
        v = np.flatnonzero(~done)
        lo, hi = np.minimum(u, v), np.maximum(u, v)
        ok = segments_clear(nodes[lo], nodes[hi], wa, wb, np.minimum(need[lo], need[hi]))
        ok &= segment_clearance(nodes[lo], nodes[hi], gate[:1], gate[1:])[:, 0] != 0.0
        weight = np.hypot(*(nodes[lo] - nodes[hi]).T)
        for x, w in zip(v[ok].tolist(), weight[ok].tolist(), strict=True):
            if d + w < dist[x]:
                dist[x], prev[x] = d + w, u
                heapq.heappush(heap, (d + w, x))
    return dist, prev


def route_poles(route: Route, spacing: float | None = None) -> FloatArray:
    """Attractive poles along a route: its start and bends, optionally every ``spacing`` cm.

    The goal (the target path's first point) is not a pole: the test trajectory heads for it
    after the last pole.

    Args:
        route: the route.
        spacing: if given, also a pole every ``spacing`` cm along each edge (cm, > 0).

    Returns:
        (p, 2) poles in route order, cm.
    """
    pts = route.path
    out = [pts[0]]
    for k in range(1, len(pts)):
        a, b = pts[k - 1], pts[k]
        if spacing is not None:
            seg = float(np.hypot(*(b - a)))
            m = int(seg // spacing)
            for s in range(1, m):
                out.append(a + (b - a) * (s * spacing / seg))
        if k < len(pts) - 1:
            out.append(b)
    return np.array(out, dtype=float).reshape(-1, 2)
