"""Cleaning a drawing's walls into a scene's straight, non-crossing wall segments (shapely).

CAD linework is rarely what a scene needs: ends that almost meet, a line drawn twice, a wall
in a hundred collinear pieces, arcs as many short chords. :func:`clean_walls` turns the wall
pieces into the fewest straight walls that stay within the tolerance ``tol`` (cm) of them:

1. **Zero-length pieces** (shorter than 1e-9 cm) are dropped.
2. **Snapping**: every end within ``tol`` of an earlier one (in drawing order; the opening's
   ends first) moves onto it. Greedy, not transitive, so a chain of pieces shorter than
   ``tol`` becomes pieces about ``tol`` long, not one point. Pieces whose ends meet are
   dropped. A loose end within ``tol`` of another wall's interior moves onto it (a T-junction),
   and that wall is split there.
3. **Duplicates** (the same two ends, either way round) are dropped.
4. **Merging**: the walls are joined into chains through the points where exactly two meet,
   and each chain is simplified within ``tol`` (Douglas-Peucker, ``shapely.simplify``): its
   collinear pieces merge into one, and a curve keeps only the chords it needs.
5. **Checks**: no two walls may cross or overlap (the scene's rule): any pair that does is an
   error naming the place in the drawing's own coordinates and unit and both shapes.

Every query runs on a ``shapely.STRtree``, so the work grows with the number of pieces and
their near neighbours, not with its square.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import shapely

from armbox_gym.core.types import FloatArray
from armbox_gym.scene.drawing.sketch import DrawingError, Frame

__all__ = ["MAX_WALLS", "CleanWalls", "clean_walls"]

ZERO = 1e-9
"""A piece shorter than this (cm) has zero length."""

TOUCH = 1e-6
"""Two walls meeting within this distance of an end touch (the scene's EPS, cm)."""

MAX_WALLS = 2000
"""The most walls a drawing may leave after clean-up (the scene's checks grow fast with it)."""


@dataclass
class CleanWalls:
    """The cleaned walls and what the clean-up did.

    Attributes:
        a: (w, 2) first ends, cm.
        b: (w, 2) second ends, cm.
        sources: each wall's source (the first piece it was made from).
        counts: what was done, by name (``zero-length``, ``snapped``, ``duplicates``,
            ``merged``, ``pieces``).
    """

    a: FloatArray
    b: FloatArray
    sources: list[str]
    counts: dict[str, int] = field(default_factory=dict)


def clean_walls(
    p: FloatArray,
    q: FloatArray,
    sources: list[str],
    tol: float,
    frame: Frame,
    where: str,
    anchors: FloatArray | None = None,
) -> CleanWalls:
    """The wall pieces ``p[i] -> q[i]`` (cm) cleaned (module docstring).

    Args:
        p: (n, 2) first ends of the drawn pieces, cm, in drawing order.
        q: (n, 2) second ends, cm.
        sources: each piece's source, for messages.
        tol: the tolerance, cm (> 0).
        frame: the drawing's frame (messages in its coordinates).
        where: the file and layer, for messages (``door.dxf: layer WALLS``).
        anchors: (k, 2) points that must stay (the opening's ends): ends near them snap to
            them, and a chain is never merged through them.

    Raises:
        DrawingError: for no walls, walls that cross or overlap, or too many walls.
    """
    anchors = np.zeros((0, 2)) if anchors is None else np.asarray(anchors, float).reshape(-1, 2)
    p, q = np.asarray(p, float).reshape(-1, 2), np.asarray(q, float).reshape(-1, 2)
    counts = {"pieces": len(p)}
    keep = np.hypot(*(q - p).T) > ZERO
    counts["zero-length"] = int(np.count_nonzero(~keep))
    p, q = p[keep], q[keep]
    src = [s for s, k in zip(sources, keep, strict=True) if k]
    if len(p) == 0:
        raise DrawingError(f"{where}: no walls (no linework of non-zero length)")
    pq = np.empty((2 * len(p), 2))
    pq[0::2], pq[1::2] = p, q  # drawing order: each piece's ends in turn
    xy, u, v = _snap(np.vstack([anchors, pq]), len(anchors), tol)
    same = u == v
    counts["snapped"] = int(np.count_nonzero(same))
    lo, hi = np.minimum(u, v), np.maximum(u, v)
    _, first = np.unique(np.column_stack([lo, hi])[~same], axis=0, return_index=True)
    idx = np.flatnonzero(~same)[np.sort(first)]
    counts["duplicates"] = int(np.count_nonzero(~same)) - len(idx)
    u, v = u[idx], v[idx]
    src = [src[i] for i in idx]
    xy, u, v, src = _t_snap(xy, u, v, src, tol)
    fixed = np.zeros(len(xy), bool)
    fixed[_anchor_nodes(xy, anchors)] = True
    a, b, wsrc = _merge(xy, u, v, src, tol, fixed)
    counts["merged"] = len(u) - len(a)
    _check_crossings(a, b, wsrc, frame, where)
    if len(a) > MAX_WALLS:
        raise DrawingError(
            f"{where}: {len(a)} walls after clean-up, more than {MAX_WALLS}: simplify the "
            f"drawing or raise --tolerance (now {frame.length(tol)})"
        )
    return CleanWalls(a, b, wsrc, counts)


def _snap(pts: FloatArray, n_anchor: int, tol: float) -> tuple[FloatArray, np.ndarray, np.ndarray]:
    """Greedy snapping: (node points, first-end node ids, second-end node ids)."""
    uniq, inv = np.unique(pts, axis=0, return_inverse=True)
    inv = inv.reshape(-1)
    first = np.full(len(uniq), len(pts))
    np.minimum.at(first, inv, np.arange(len(pts)))
    geoms = shapely.points(uniq)
    i, j = shapely.STRtree(geoms).query(geoms, predicate="dwithin", distance=tol)
    order = np.lexsort((first[j], i))
    i, j = i[order], j[order]
    starts = np.searchsorted(i, np.arange(len(uniq) + 1))
    rep = np.full(len(uniq), -1)
    for k in np.argsort(first, kind="stable"):
        if rep[k] >= 0:
            continue
        rep[k] = k
        nb = j[starts[k] : starts[k + 1]]
        nb = nb[rep[nb] < 0]
        rep[nb] = k
    reps, node = np.unique(rep, return_inverse=True)
    node = node.reshape(-1)[inv]
    xy = uniq[reps].copy()
    return xy, node[n_anchor::2], node[n_anchor + 1 :: 2]


def _anchor_nodes(xy: FloatArray, anchors: FloatArray) -> np.ndarray:
    """The nodes at the anchors (exactly; anchors snap first, so they are nodes)."""
    if len(anchors) == 0:
        return np.zeros(0, int)
    d = np.hypot(xy[:, None, 0] - anchors[None, :, 0], xy[:, None, 1] - anchors[None, :, 1])
    return np.flatnonzero(d.min(axis=1) <= ZERO)


def _t_snap(
    xy: FloatArray, u: np.ndarray, v: np.ndarray, src: list[str], tol: float
) -> tuple[FloatArray, np.ndarray, np.ndarray, list[str]]:
    """Loose ends (one wall) within ``tol`` of another wall's interior moved onto it.

    The wall it lands on is split there, so that the junction is a point where three walls
    meet: merging never moves it (a simplified chord could leave the end hanging, or cross).
    """
    deg = np.bincount(np.concatenate([u, v]), minlength=len(xy))
    loose = np.flatnonzero(deg == 1)
    if len(loose) == 0 or len(u) < 2:
        return xy, u, v, src
    lines = shapely.linestrings(np.stack([xy[u], xy[v]], axis=1))
    tree = shapely.STRtree(lines)
    k, e = tree.query(shapely.points(xy[loose]), predicate="dwithin", distance=tol)
    out = xy.copy()
    best: dict[int, tuple[float, int, float]] = {}
    for kk, ee in zip(k.tolist(), e.tolist(), strict=True):
        node = int(loose[kk])
        if node in (u[ee], v[ee]):
            continue
        a, b = xy[u[ee]], xy[v[ee]]
        d = b - a
        t = float(np.dot(xy[node] - a, d) / np.dot(d, d))
        if not 0.0 < t < 1.0:
            continue  # nearest to that wall's end: an end it did not snap to, left alone
        dist = float(np.hypot(*(xy[node] - (a + t * d))))
        if dist <= tol and dist < best.get(node, (np.inf, -1, 0.0))[0]:
            best[node] = (dist, ee, t)
    if not best:
        return xy, u, v, src
    splits: dict[int, list[tuple[float, int]]] = {}
    for node, (_, ee, t) in best.items():
        a, b = xy[u[ee]], xy[v[ee]]
        out[node] = a + t * (b - a)
        splits.setdefault(ee, []).append((t, node))
    nu, nv, ns = [], [], []
    for ee in range(len(u)):
        chain = [int(u[ee])] + [n for _, n in sorted(splits.get(ee, []))] + [int(v[ee])]
        nu += chain[:-1]
        nv += chain[1:]
        ns += [src[ee]] * (len(chain) - 1)
    return out, np.array(nu), np.array(nv), ns


def _merge(
    xy: FloatArray, u: np.ndarray, v: np.ndarray, src: list[str], tol: float, fixed: np.ndarray
) -> tuple[FloatArray, FloatArray, list[str]]:
    """Chains through the nodes where two walls meet, each simplified within ``tol``."""
    m = len(xy)
    deg = np.bincount(np.concatenate([u, v]), minlength=m)
    inc: list[list[int]] = [[] for _ in range(m)]
    for e, (a, b) in enumerate(zip(u.tolist(), v.tolist(), strict=True)):
        inc[a].append(e)
        inc[b].append(e)
    ends = (deg != 2) | fixed
    seen = np.zeros(len(u), bool)
    chains: list[tuple[list[int], list[int]]] = []

    def walk(start: int, e: int) -> tuple[list[int], list[int]]:
        nodes, edges = [start], []
        node = start
        while True:
            seen[e] = True
            edges.append(e)
            node = int(v[e]) if u[e] == node else int(u[e])
            nodes.append(node)
            if ends[node] or node == start:
                return nodes, edges
            e = next(x for x in inc[node] if not seen[x])

    for node in np.flatnonzero(ends).tolist():
        for e in inc[node]:
            if not seen[e]:
                chains.append(walk(node, e))
    for e in range(len(u)):  # what is left are closed loops of degree-2 nodes
        if not seen[e]:
            nodes, edges = walk(int(u[e]), e)
            k = _sharpest(xy[nodes[:-1]])  # start there: Douglas-Peucker keeps a chain's ends
            chains.append((nodes[k:-1] + nodes[: k + 1], edges[k:] + edges[:k]))
    a_out, b_out, s_out = [], [], []
    for nodes, edges in chains:
        kept = _simplified(xy, nodes, tol)
        for k0, k1 in zip(kept[:-1], kept[1:], strict=True):
            a_out.append(xy[nodes[k0]])
            b_out.append(xy[nodes[k1]])
            s_out.append(src[edges[k0]])
    return np.array(a_out).reshape(-1, 2), np.array(b_out).reshape(-1, 2), s_out


def _sharpest(ring: FloatArray) -> int:
    """The vertex of a closed ring (no repeated last point) where it turns the most."""
    d_in = ring - np.roll(ring, 1, axis=0)
    d_out = np.roll(ring, -1, axis=0) - ring
    cross = d_in[:, 0] * d_out[:, 1] - d_in[:, 1] * d_out[:, 0]
    dot = (d_in * d_out).sum(axis=1)
    return int(np.argmax(np.abs(np.arctan2(cross, dot))))


def _simplified(xy: FloatArray, nodes: list[int], tol: float) -> list[int]:
    """The positions in ``nodes`` a Douglas-Peucker simplification within ``tol`` keeps."""
    if len(nodes) <= 2:
        return list(range(len(nodes)))
    coords = xy[nodes]
    line = shapely.simplify(shapely.linestrings(coords), tol, preserve_topology=False)
    kept_xy = shapely.get_coordinates(line)
    closed = nodes[0] == nodes[-1]
    if len(kept_xy) < (4 if closed else 2):
        return list(range(len(nodes)))  # a loop smaller than the tolerance keeps its shape
    pos: dict[tuple[float, float], int] = {}
    for k, c in enumerate(coords.tolist()):
        pos.setdefault((c[0], c[1]), k)
    kept = [pos[(c[0], c[1])] for c in kept_xy.tolist()]
    if closed:
        kept[-1] = len(nodes) - 1
    return kept


def _check_crossings(
    a: FloatArray, b: FloatArray, src: list[str], frame: Frame, where: str
) -> None:
    """Raise for the first two walls that cross in their interiors or overlap."""
    if len(a) < 2:
        return
    lines = shapely.linestrings(np.stack([a, b], axis=1))
    i, j = shapely.STRtree(lines).query(lines, predicate="intersects")
    pick = i < j
    i, j = i[pick], j[pick]
    if len(i) == 0:
        return
    inter = shapely.intersection(lines[i], lines[j])
    length = shapely.length(inter)
    for k in np.flatnonzero(length > TOUCH).tolist():
        ci = shapely.get_coordinates(inter[k])
        raise DrawingError(
            f"{where}: walls overlap from {frame.where(ci[0])} to {frame.where(ci[-1])}: "
            f"{src[i[k]]} and {src[j[k]]}; draw each wall once"
        )
    pts = shapely.get_coordinates(inter, return_index=True)
    coords, which = pts
    for c, k in zip(coords, which.tolist(), strict=True):
        ii, jj = i[k], j[k]
        near = min(float(np.hypot(*(c - e))) for e in (a[ii], b[ii], a[jj], b[jj]))
        if near > TOUCH:
            raise DrawingError(
                f"{where}: walls cross at {frame.where(c)}: {src[ii]} and {src[jj]}; "
                "walls may meet at their ends, not cross"
            )
