"""Start poses checked in bulk: one compiled pass over many poses of one arm.

:func:`pose_violations_kernel` counts, for each of k start poses of a reduced arm (no
zero-length links), the parts that are not clear: each link whose centre line comes closer
than ``link_limit`` to a wall (0 where it crosses one), each obstacle-avoidance point (the
joints from the third on) and the end effector closer than ``point_limit``, an end effector
already beyond the gate, and each pair of non-neighbour links in contact (centre lines closer
than ``self_limit`` or touching; the self-collision rule of
:func:`~armbox_gym.core.geometry.links_in_contact`). Distances are
:func:`~armbox_gym.core.sweep.segment_distance_nb` (the one formula of the crash and contact
tests) and the poses :func:`~armbox_gym.core.kernels.fk_kernel` (eq. 1), so the counts are
those of the same tests written with NumPy over all pairs, without the (k, parts, walls)
arrays: a part is counted at its first wall within the limit, and a wall whose bounding box
lies beyond the limit from the part's is not measured (it cannot be within it).

Units: cm, rad.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from armbox_gym.core.kernels import fk_kernel
from armbox_gym.core.sweep import segment_distance_nb

__all__ = ["fk_rows_kernel", "pose_violations_kernel"]


@nb.njit(cache=True, fastmath=False)
def fk_rows_kernel(lengths, angles, base_x, base_y, out):  # pragma: no cover - compiled
    """:func:`~armbox_gym.core.kernels.fk_kernel` (eq. 1) of k poses of one arm, in place.

    Args:
        lengths: (n,) link lengths, cm.
        angles: (k, n) the poses' relative joint angles, rad.
        base_x: x of the base, cm.
        base_y: y of the base, cm.
        out: (k, n+1, 2) written: row i is pose i's points, cm.
    """
    for i in range(angles.shape[0]):
        fk_kernel(lengths, angles[i], base_x, base_y, out[i])


@nb.njit(cache=True, fastmath=False)
def pose_violations_kernel(
    lengths, angles, base, wall_a, wall_b, link_limit, point_limit, self_limit, gate, out
):  # pragma: no cover - compiled
    """Count each pose's parts that are not clear (see the module docstring), in place.

    Args:
        lengths: (n,) link lengths of the reduced arm, cm (no zeros).
        angles: (k, n) the poses' relative joint angles, rad.
        base: (2,) the base, cm.
        wall_a: (W, 2) first ends of the walls, cm.
        wall_b: (W, 2) second ends, cm.
        link_limit: a link closer than this to a wall counts, cm.
        point_limit: an obstacle-avoidance point or the end effector closer than this counts,
            cm.
        self_limit: two non-neighbour links closer than this (or touching) count, cm; < 0:
            self-collision not checked.
        gate: (5,) has-gate flag, then the gate frame ax, ay, nx, ny (beyond it: > 0).
        out: (k,) int64, written: each pose's count.
    """
    n = lengths.shape[0]
    n_walls = wall_a.shape[0]
    first = min(2, n)
    pts = np.empty((n + 1, 2))
    lo = np.empty((n_walls, 2))  # the walls' bounding boxes
    hi = np.empty((n_walls, 2))
    for w in range(n_walls):
        for c in range(2):
            lo[w, c] = min(wall_a[w, c], wall_b[w, c])
            hi[w, c] = max(wall_a[w, c], wall_b[w, c])
    # a wall whose box lies farther than the limit (plus far more than rounding) from the
    # part's box cannot be within the limit: skipped, so a count is the unculled one
    link_pad = link_limit * (1.0 + 1e-9) + 1e-9
    point_pad = point_limit * (1.0 + 1e-9) + 1e-9
    for p in range(angles.shape[0]):
        fk_kernel(lengths, angles[p], base[0], base[1], pts)
        bad = 0
        for i in range(n):
            ax, ay, bx, by = pts[i, 0], pts[i, 1], pts[i + 1, 0], pts[i + 1, 1]
            xlo, xhi = min(ax, bx) - link_pad, max(ax, bx) + link_pad
            ylo, yhi = min(ay, by) - link_pad, max(ay, by) + link_pad
            for w in range(n_walls):
                if lo[w, 0] > xhi or hi[w, 0] < xlo or lo[w, 1] > yhi or hi[w, 1] < ylo:
                    continue
                d = segment_distance_nb(
                    ax, ay, bx, by, wall_a[w, 0], wall_a[w, 1], wall_b[w, 0], wall_b[w, 1]
                )
                if d < link_limit:
                    bad += 1
                    break
        for i in range(first, n + 1):
            x, y = pts[i, 0], pts[i, 1]
            for w in range(n_walls):
                if (lo[w, 0] > x + point_pad or hi[w, 0] < x - point_pad
                        or lo[w, 1] > y + point_pad or hi[w, 1] < y - point_pad):  # fmt: skip
                    continue
                d = segment_distance_nb(
                    x, y, x, y, wall_a[w, 0], wall_a[w, 1], wall_b[w, 0], wall_b[w, 1]
                )
                if d < point_limit:
                    bad += 1
                    break
        if gate[0] != 0.0:
            if (pts[n, 0] - gate[1]) * gate[3] + (pts[n, 1] - gate[2]) * gate[4] > 0.0:
                bad += 1
        if self_limit >= 0.0 and n >= 3:
            for i in range(n):
                for j in range(i + 2, n):
                    d = segment_distance_nb(
                        pts[i, 0], pts[i, 1], pts[i + 1, 0], pts[i + 1, 1],
                        pts[j, 0], pts[j, 1], pts[j + 1, 0], pts[j + 1, 1],
                    )  # fmt: skip
                    if d < self_limit or d <= 0.0:
                        bad += 1
        out[p] = bad
