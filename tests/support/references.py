"""Independent reference implementations, used as test oracles.

Each is the obviously-right, slow version of a fast path of the library (the controller's,
eq. (20) with ``numpy.linalg.pinv``, is :mod:`experiments.references`, shared with the
controller benchmark, since nothing shipped or in ``experiments`` imports ``tests``):

* :func:`clearance_reference`: closed-form point-to-segment clearance over all walls, for
  :meth:`armbox_gym.sim.world.World.clearance` (pymunk's spatial index);
* :func:`link_contacts_reference`: closed-form segment-to-segment contacts, for
  :meth:`armbox_gym.sim.world.World.link_contacts`;
* :func:`scales_exactly`: whether an env action round-trips a joint speed bit for bit.

Units: cm, rad, control steps.
"""

from __future__ import annotations

import math

import numpy as np

from armbox_gym.core.geometry import segment_distance
from armbox_gym.core.types import FloatArray
from armbox_gym.sim.world import Clearance, World

MAGIC_EPSILON = 1e-5
"""Chipmunk uses the segment normal below this distance (cm) of a point to a wall."""


def wall_ends(world: World) -> tuple[FloatArray, FloatArray]:
    """The (W, 2) first and (W, 2) second points of the world's walls, cm."""
    walls = world.scene.walls
    return (
        np.array([w.a for w in walls]).reshape(-1, 2),
        np.array([w.b for w in walls]).reshape(-1, 2),
    )


def clearance_reference(world: World, points: FloatArray) -> Clearance:
    """Closed-form point-to-segment clearance over all walls (plain NumPy).

    The independent check of :meth:`World.clearance` (same conventions, including Chipmunk's
    choice of the segment normal ``(t_y, -t_x)`` for a point on a wall). On an exact tie
    between walls the lowest index wins, which pymunk need not match.

    Args:
        world: the world (its scene's walls, ``wall_radius`` and ``max_distance``).
        points: (k, 2) query points, cm.

    Returns:
        The :class:`Clearance` of the k points.
    """
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    k = len(p)
    out_d = np.full(k, np.inf)
    out_q = np.full((k, 2), np.nan)
    out_n = np.zeros((k, 2))
    out_t = np.zeros((k, 2))
    out_w = np.full(k, -1, dtype=np.intp)
    wall_a, wall_b = wall_ends(world)
    if k == 0 or len(wall_a) == 0:
        return Clearance(out_d, out_q, out_n, out_t, out_w)
    wall_tangent = np.array([w.tangent for w in world.scene.walls]).reshape(-1, 2)
    a, ab = wall_a, wall_b - wall_a  # (W, 2)
    ap = p[:, None, :] - a[None, :, :]  # (k, W, 2)
    t = np.clip(np.einsum("kwi,wi->kw", ap, ab) / np.einsum("wi,wi->w", ab, ab), 0.0, 1.0)
    q = a[None] + t[..., None] * ab[None]  # (k, W, 2)
    delta = p[:, None, :] - q
    dist = np.hypot(delta[..., 0], delta[..., 1])
    w = np.argmin(dist, axis=1)
    rows = np.arange(k)
    d = dist[rows, w]
    hit = d - world.wall_radius < world.max_distance
    tan = wall_tangent[w]
    seg_normal = np.column_stack([tan[:, 1], -tan[:, 0]])
    with np.errstate(invalid="ignore", divide="ignore"):
        g = delta[rows, w] / d[:, None]
    g = np.where((d > MAGIC_EPSILON)[:, None], g, seg_normal)
    out_d[hit] = d[hit] - world.wall_radius
    out_q[hit] = q[rows, w][hit] + world.wall_radius * g[hit]
    out_n[hit] = g[hit]
    out_t[hit] = tan[hit]
    out_w[hit] = w[hit]
    return Clearance(out_d, out_q, out_n, out_t, out_w)


def link_contacts_reference(world: World, points: FloatArray) -> np.ndarray:
    """Closed-form segment-to-segment version of :meth:`World.link_contacts` (plain NumPy).

    A link touches a wall when their centre lines are closer than
    ``link_radius + wall_radius``; zero-length links never touch.

    Args:
        world: the world.
        points: (n+1, 2) base, joint and end-effector positions, cm.

    Returns:
        (n,) bool.
    """
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    out = np.zeros(world.n_links, dtype=bool)
    reach = world.scene.link_radius + world.wall_radius
    wall_a, wall_b = wall_ends(world)
    for i in np.flatnonzero(world.lengths > 0.0):
        for a, b in zip(wall_a, wall_b, strict=True):
            if segment_distance(p[i], p[i + 1], a, b) < reach:
                out[i] = True
                break
    return out


def scales_exactly(max_joint_speed: float) -> bool:
    """Whether ``theta_dot / s * s == theta_dot`` for every float, ``s`` the joint-speed limit.

    True for a power of two: then a policy's action (``theta_dot / s``) and the env's joint
    velocity (``action * s``) reproduce the controller's step bit for bit. False otherwise,
    where the round trip may round (it does for example1_fitted's fitted 0.096 rad per step),
    so a test compares to rounding instead.
    """
    return math.frexp(max_joint_speed)[0] == 0.5
