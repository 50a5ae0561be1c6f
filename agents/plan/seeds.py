"""IK seeds laid along a free route: how a snake arm's goal poses are found in a duct.

A goal pose deep in a duct or a bay (end effector at the target, the body snaking back through
the bends and the opening) is a tiny part of joint space: IK from uniform random seeds almost
never lands in it. So the goal sampler also seeds the IK with the arm *laid along a free route*
(follow-the-leader): the collision-free polyline from the base through the gate to the goal
(:func:`armbox_gym.scene.route.plan_route`, keeping the arm's clearance from the walls), the
end effector at the goal and each joint back along the route one link length earlier (by arc
length, jittered), until the route runs out near the base; the first links then join the base
to the first laid joint by IK of that sub-chain, outside the enclosure. The result is polished
by full-arm IK; the planner checks its validity as any sample's. Units: cm, rad.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from agents.plan.ik import IK_ITERATIONS, IK_MAX_STEP, IK_TOLERANCE, ik_kernel
from armbox_gym.scene.model import Scene
from armbox_gym.scene.route import RouteError, plan_route

__all__ = ["JITTER", "free_route", "insertion", "laid_seed"]

JITTER = 1.5
"""Sideways spread of the route's bends per seed, cm (each seed lays the arm differently)."""


def free_route(scene: Scene, base: np.ndarray, clearance: float) -> np.ndarray | None:
    """(k, 2) a polyline from the base through the gate to the target's first point, or None.

    The route inside keeps ``clearance`` cm from every wall (halved until one exists, down to a
    quarter); the base joins its start in a straight line.
    """
    if scene.gate is None:
        return None
    c = clearance
    for _ in range(3):
        try:
            route = plan_route(scene, c)
        except RouteError:
            c *= 0.5
            continue
        return np.vstack([np.asarray(base, float)[None, :], route.path])
    return None


def _at(route: np.ndarray, cum: np.ndarray, s: float) -> np.ndarray:
    """The route's point at arc length s (clamped), cm."""
    s = min(max(s, 0.0), float(cum[-1]))
    k = int(np.searchsorted(cum, s, side="right")) - 1
    k = min(max(k, 0), len(route) - 2)
    seg = cum[k + 1] - cum[k]
    t = 0.0 if seg == 0.0 else (s - cum[k]) / seg
    return route[k] + t * (route[k + 1] - route[k])


def _lay_back(
    route: np.ndarray, cum: np.ndarray, s: float, tip: np.ndarray, lengths: np.ndarray
) -> tuple[int, np.ndarray, np.ndarray]:
    """Lay the links back along the route from ``tip`` (at arc length ``s``), last link first.

    Returns:
        ``k`` (links k..n-1 lie on the route; 0 when all do), point k (cm), and the absolute
        directions (rad) of links k..n-1 (entries below k are unset).
    """
    n = lengths.size
    pts = [tip]
    k = n  # the joint laid last (points k..n lie on the route)
    while k > 0:
        s_next = _back(route, cum, s, pts[-1], float(lengths[k - 1]))
        if s_next is None:
            break
        s = s_next
        pts.append(_at(route, cum, s))
        k -= 1
    pts.reverse()  # points k..n
    direction = np.empty(n)
    for i in range(k, n):
        d = pts[i - k + 1] - pts[i - k]
        direction[i] = math.atan2(d[1], d[0])
    return k, pts[0], direction


def _back(
    route: np.ndarray, cum: np.ndarray, s: float, p: np.ndarray, length: float
) -> float | None:
    """The arc length s' < s nearest s whose route point is ``length`` cm from p, or None.

    Along the route a point is at most its arc distance away, so s' <= s - length; marching
    back from there in 1/8-length steps finds the first point far enough, then bisection.
    """
    lo = s - length
    if lo < 0.0:
        return None
    if float(np.hypot(*(_at(route, cum, lo) - p))) >= length:
        return lo
    step = length / 8.0
    hi = lo
    while True:
        lo = hi - step
        if lo < 0.0:
            return None
        if float(np.hypot(*(_at(route, cum, lo) - p))) >= length:
            break
        hi = lo
    for _ in range(30):  # distance(lo) >= length > distance(hi)
        mid = 0.5 * (lo + hi)
        if float(np.hypot(*(_at(route, cum, mid) - p))) >= length:
            lo = mid
        else:
            hi = mid
    return lo


def laid_seed(
    lengths: np.ndarray,
    base: np.ndarray,
    route: np.ndarray,
    goal: np.ndarray,
    rng: np.random.Generator,
) -> np.ndarray | None:
    """A pose with the end effector at ``goal`` and the arm laid back along ``route``, or None.

    Args:
        lengths: (n,) link lengths, cm.
        base: (2,) the base, cm.
        route: (k, 2) the polyline from the base to ``goal`` (:func:`free_route`), cm.
        goal: (2,) the end effector's goal (the route's last point), cm.
        rng: the seeded generator (the jitter, the sub-chain's seed).

    Returns:
        (n,) relative joint angles, rad, the end effector within ``IK_TOLERANCE`` of the goal;
        None when the laying or an IK fails.
    """
    route = np.array(route, dtype=float)
    if len(route) > 2:  # jitter the bends sideways: a different laying per seed
        route[1:-1] += rng.normal(0.0, JITTER, (len(route) - 2, 2))
    cum = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(route, axis=0).T))])
    s = float(cum[-1])
    k, first, direction = _lay_back(route, cum, s, np.asarray(goal, float), lengths)
    if k > 0:  # links 0..k-1 join the base to point k
        sub = lengths[:k]
        q_sub = rng.uniform(-math.pi, math.pi, k)
        if not ik_kernel(sub, base, q_sub, first, IK_ITERATIONS, IK_TOLERANCE, IK_MAX_STEP):
            return None
        direction[:k] = np.cumsum(q_sub)
    q = np.diff(direction, prepend=0.0)
    ok = ik_kernel(
        lengths, np.asarray(base, float), q, np.asarray(goal, float), IK_ITERATIONS,
        IK_TOLERANCE, IK_MAX_STEP,
    )  # fmt: skip
    return q if ok else None


def insertion(
    lengths: np.ndarray,
    base: np.ndarray,
    route: np.ndarray,
    rng: np.random.Generator,
    spacing: float,
    valid: Callable[[np.ndarray], bool],
    tries: int = 8,
) -> list[np.ndarray | None]:
    """Follow-the-leader poses: the end effector advancing along the route, the arm behind it.

    For end-effector positions every ``spacing`` cm along the route from just inside the gate
    (``route[1]``) to its end, the arm is laid back along the route as in :func:`laid_seed`
    (the same jittered route for all), its first links joining the base by IK of that
    sub-chain: first warm-started from the last pose (so that consecutive poses differ
    little), then from up to ``tries`` random seeds until the pose is ``valid``. The
    insertion of a snake arm, which the planner then checks motion by motion and repairs
    where a step is invalid.

    Returns:
        The poses (relative angles, rad), None for a station where no valid one was laid.
    """
    route = np.array(route, dtype=float)
    if len(route) > 2:
        route[1:-1] += rng.normal(0.0, JITTER, (len(route) - 2, 2))
    cum = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(route, axis=0).T))])
    base = np.asarray(base, float)
    stations = np.arange(float(cum[1]), float(cum[-1]), spacing)
    stations = np.append(stations, float(cum[-1]))
    poses: list[np.ndarray | None] = []
    prev: np.ndarray | None = None
    for s_e in stations:
        tip = _at(route, cum, float(s_e))
        k, first, direction = _lay_back(route, cum, float(s_e), tip, lengths)
        found: np.ndarray | None = None
        for t in range(tries + 1 if k > 0 else 1):
            if k > 0:
                if t == 0 and prev is not None:
                    q_sub = np.diff(np.cumsum(prev)[:k], prepend=0.0)
                else:
                    q_sub = rng.uniform(-math.pi, math.pi, k)
                ok = ik_kernel(
                    lengths[:k], base, q_sub, first, IK_ITERATIONS, IK_TOLERANCE, IK_MAX_STEP
                )
                if not ok:
                    continue
                direction[:k] = np.cumsum(q_sub)
            q = np.diff(direction, prepend=0.0)
            if prev is not None:  # the same pose, the angles unwrapped next to the last ones
                q = prev + (q - prev + math.pi) % (2.0 * math.pi) - math.pi
            if not ik_kernel(lengths, base, q, tip, IK_ITERATIONS, IK_TOLERANCE, IK_MAX_STEP):
                continue
            if valid(q):
                found = q
                break
        poses.append(found)
        if found is not None:
            prev = found
    return poses
