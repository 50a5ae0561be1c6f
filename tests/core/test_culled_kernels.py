"""The bounding-box-culled kernels of the compiled evaluator against the kernels they replace.

:func:`~armbox_gym.core.wall_kernels.nearest_wall_culled_kernel` must give
:func:`~armbox_gym.core.wall_kernels.nearest_wall_kernel`'s outputs to the last bit, the same
wall among exact ties included; :func:`~armbox_gym.core.sweep.step_contact_kernel` must give
:func:`~armbox_gym.core.sweep.step_sweep_kernel`'s answers as the compiled evaluator reads
them. Checked on every shipped scene's walls with random points and poses, and on the cases a
cull could get wrong: points on walls and at shared corners (ties), chords and links touching,
crossing or collinear with walls, poses far outside the enclosure.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from armbox_gym.core.kernels import (
    coar_kernel,
    coar_of_jacobian_kernel,
    step_into_kernel,
    step_kernel,
)
from armbox_gym.core.sweep import step_contact_kernel, step_sweep_kernel
from armbox_gym.core.wall_kernels import (
    cull_slack,
    nearest_wall_culled_kernel,
    nearest_wall_kernel,
    wall_boxes,
    wall_normals,
)
from armbox_gym.scene import list_scenes, load_scene


def _walls(name: str) -> tuple[np.ndarray, ...]:
    scene = load_scene(name)
    a = np.array([w.a for w in scene.walls], dtype=np.float64).reshape(-1, 2)
    b = np.array([w.b for w in scene.walls], dtype=np.float64).reshape(-1, 2)
    t = np.array([w.tangent for w in scene.walls], dtype=np.float64).reshape(-1, 2)
    boxes = np.empty((len(a), 4))
    wall_boxes(a, b, boxes)
    return a, b, wall_normals(a, b), t, boxes


def _hard_points(a: np.ndarray, b: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Wall ends (corners shared by two walls: exact ties), midpoints, points on and near walls."""
    u = rng.random((400, 1))
    k = rng.integers(0, len(a), 400)
    on = a[k] + u * (b[k] - a[k])
    near = on + rng.normal(size=on.shape) * rng.choice([1e-12, 1e-6, 0.5, 5.0], (400, 1))
    return np.vstack([a, b, (a + b) / 2, on, near])


@pytest.mark.parametrize("name", list_scenes())
@pytest.mark.parametrize("radius", [0.0, 0.75])
def test_nearest_wall_culled_is_the_kernel(name: str, radius: float) -> None:
    a, b, n, t, boxes = _walls(name)
    rng = np.random.default_rng(3)
    ends = np.vstack([a, b])
    pts = np.vstack(
        [rng.uniform(ends.min(0) - 60, ends.max(0) + 60, (5000, 2)), _hard_points(a, b, rng)]
    )
    k = len(pts)
    slack = cull_slack(float(np.abs(pts).max()) + float(np.abs(ends).max()))
    for reach in (5.0, 35.0, math.inf):
        ref = (np.empty(k), np.empty((k, 2)), np.empty((k, 2)), np.empty(k, np.int64))
        got = (np.empty(k), np.empty((k, 2)), np.empty((k, 2)), np.empty(k, np.int64))
        nearest_wall_kernel(pts, a, b, n, t, radius, reach, *ref)
        nearest_wall_culled_kernel(pts, a, b, n, t, boxes, radius, reach, slack, *got)
        for r, g in zip(ref, got, strict=True):
            assert np.array_equal(r, g)


def _poses(a: np.ndarray, b: np.ndarray, rng: np.random.Generator, count: int) -> np.ndarray:
    """(count, 2, n+1, 2) old and new poses: random arms, some with points on or along walls."""
    n = 5
    ends = np.vstack([a, b])
    lo, hi = ends.min(0), ends.max(0)
    base = rng.uniform(lo - 20, hi + 20, (count, 1, 2))
    steps = rng.normal(size=(count, n, 2)) * rng.choice([5.0, 30.0, 80.0], (count, 1, 1))
    old = np.concatenate([base, base + np.cumsum(steps, axis=1)], axis=1)
    new = old + rng.normal(size=old.shape) * rng.choice([0.01, 1.0, 10.0], (count, 1, 1))
    # put some points exactly on walls, at wall ends and along a wall's line (collinear)
    for c in range(0, count, 3):
        w = rng.integers(0, len(a))
        u = rng.random(3)
        j = rng.integers(0, n + 1, 3)
        line = a[w] + np.outer(np.array([u[0], -0.5 - u[1], 1.5 + u[2]]), b[w] - a[w])
        old[c, j[0]] = line[0]
        new[c, j[1]] = line[1]
        new[c, j[2]] = line[2]
        if c % 2:
            old[c, rng.integers(0, n + 1)] = a[rng.integers(0, len(a))]
            new[c, rng.integers(0, n + 1)] = b[rng.integers(0, len(b))]
    return np.stack([old, new], axis=1)


@pytest.mark.parametrize("name", list_scenes())
@pytest.mark.parametrize(("radius", "d_abort", "reach"), [(0.0, 4.0, 2.0), (0.5, 2.0, 2.5)])
def test_step_contact_is_step_sweep(name: str, radius: float, d_abort: float, reach: float) -> None:
    a, b, _, _, boxes = _walls(name)
    rng = np.random.default_rng(11)
    poses = _poses(a, b, rng, 3000)
    n = poses.shape[2] - 1
    first = 2
    slack = cull_slack(float(np.abs(poses).max()) + float(np.abs(np.vstack([a, b])).max()))
    k = n + 1 - first
    seen = {"crash": 0, "cross": 0, "sweep": 0, "contact": 0}
    for old, new in poses:
        cd, cw = np.empty(k), np.empty(k, np.int64)
        ld, lw, lc, ls = np.empty(n), *(np.empty(n, np.int64) for _ in range(3))
        crash, cross, sweep, nearest = step_sweep_kernel(
            old, new, first, a, b, radius, d_abort, cd, cw, ld, lw, lc, ls
        )
        gd, gw = np.full(k, np.nan), np.full(k, -9, np.int64)
        g_crash, g_cross, g_wall, g_sweep, least = step_contact_kernel(
            old, new, first, a, b, boxes, radius, d_abort, reach, slack, gd, gw
        )
        assert g_crash == crash
        if crash >= 0:
            assert gd[crash] == cd[crash]
            assert gw[crash] == cw[crash]
        assert g_cross == cross
        if cross >= 0:
            assert g_wall == lc[cross]
        assert g_sweep == sweep
        ref_least = ld[nearest] if nearest >= 0 else math.inf
        if ref_least < reach:
            assert least == ref_least
        else:
            assert least == reach
        seen["crash"] += crash >= 0
        seen["cross"] += cross >= 0
        seen["sweep"] += sweep >= 0
        seen["contact"] += ref_least < reach
    assert all(v > 20 for v in seen.values()), seen  # every answer exercised


def test_controller_scratch_kernels_are_the_kernels() -> None:
    rng = np.random.default_rng(5)
    for n in (3, 5, 10):
        lengths = rng.uniform(5, 40, n)
        angles = rng.normal(size=n)
        x_dot = rng.normal(size=2)
        lam = rng.normal(size=(n - 2, 2))
        active = rng.random(n - 2) < 0.6
        bufs = [np.empty((n + 1, 2)), np.empty((2, n)), np.empty((n, 2))]
        more = [np.empty((2, n)), np.empty((n, 2)), np.empty(n), np.empty(n)]
        off = np.zeros(5)
        ref = step_kernel(lengths, angles, x_dot, lam, active, False, *bufs, *more, off)
        td_ref = more[2].copy()
        c_ref = coar_kernel(lengths, angles, td_ref, *(np.empty_like(x) for x in bufs))
        got = step_into_kernel(
            lengths, angles, x_dot, lam, active, False, *bufs, *more, np.empty((2, n)), off
        )
        assert got == ref
        assert np.array_equal(more[2], td_ref)
        assert coar_of_jacobian_kernel(more[2], bufs[1], bufs[2]) == c_ref
    bad = np.array([0.1, math.nan, 0.2])
    assert coar_of_jacobian_kernel(bad, np.ones((2, 3)), np.ones((3, 2)))[2] == math.inf
