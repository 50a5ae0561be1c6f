"""The test trajectory's bookkeeping in numba: the pieces the compiled step is built from.

The compiled step (:func:`armbox_gym.sim.step.advance`, which the evaluator and the native
vector env both loop over) reproduces :class:`~armbox_gym.sim.task.TestTrajectory` bit for
bit; these pieces of the task are written here once: the gate test (t0), the distance to the
current target, the target bookkeeping (``_skip_reached``: t1, t2, the phases) and the contact
rule of ``_record_contact``. The pymunk task keeps its own Python copy on purpose: it is the
reference the compiled paths are tested against. Units: cm, control steps.
"""

from __future__ import annotations

import numba as nb

from armbox_gym.core.kernels import hypot_kernel

__all__ = ["beyond_gate", "contact_penetration", "skip_reached", "target_distance"]


@nb.njit(cache=True, fastmath=False)
def beyond_gate(gate, x, y):  # pragma: no cover - compiled
    """:meth:`Scene.beyond_gate` of (x, y) from the gate frame ``(flag, ox, oy, nx, ny)``."""
    return (x - gate[1]) * gate[3] + (y - gate[2]) * gate[4] > 0.0


@nb.njit(cache=True, fastmath=False)
def target_distance(targets, index, x, y):  # pragma: no cover - compiled
    """Distance of (x, y) to target ``index`` (the last one past the end), cm."""
    k = min(index, targets.shape[0] - 1)
    return hypot_kernel(targets[k, 0] - x, targets[k, 1] - y)


@nb.njit(cache=True, fastmath=False)
def skip_reached(
    targets, tidx, phase, t1, t2, steps, first_subgoal, goal_radius, x, y, dist
):  # pragma: no cover - compiled
    """TestTrajectory._skip_reached: advance past every target within the goal radius.

    Args:
        targets: (T, 2) route poles then subgoals, cm.
        tidx: the current target index.
        phase: 0 approach, 1 target workspace, 2 done.
        t1: step of t1, -1 until set.
        t2: step of t2, -1 until set.
        steps: the current step.
        first_subgoal: index of the target path's first point in ``targets``.
        goal_radius: distance at which a target counts as reached, cm.
        x: the end effector's x, cm.
        y: its y, cm.
        dist: its distance to target ``tidx`` (already computed by the caller), cm.

    Returns:
        (tidx, phase, t1, t2, reached, dist): the new target index and phase, t1 and t2, how
        many targets were reached, and the distance to the new current target. Each target
        distance is computed once (a hypot of the same differences gives the same).
    """
    n_targets = targets.shape[0]
    reached = 0
    while phase != 2 and dist <= goal_radius:
        reached += 1
        if tidx == first_subgoal and t1 < 0:
            t1 = steps
            phase = 1
        tidx += 1
        if tidx >= n_targets:
            t2 = steps
            phase = 2
        dist = target_distance(targets, tidx, x, y)
    return tidx, phase, t1, t2, reached, dist


@nb.njit(cache=True, fastmath=False)
def contact_penetration(least, reach, sweeping, crossing):  # pragma: no cover - compiled
    """TestTrajectory._record_contact's rule: (in contact, penetration in cm).

    A link is in contact when its centre line is closer than ``reach`` (link radius + wall
    radius) to a wall's, when it swept across a wall's end (``sweeping >= 0``; penetration the
    full ``reach``) or when it crosses one (``crossing >= 0``).
    """
    if not (least < reach or sweeping >= 0 or crossing >= 0):
        return False, 0.0
    pen = max(reach - least, 0.0)
    if sweeping >= 0:
        pen = max(pen, reach)
    return True, pen
