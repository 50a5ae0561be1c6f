"""The set-up's compiled kernels, compiled (or loaded from numba's cache) before its clock starts.

The first set-up after an install (or after a change to the kernels) compiles the numba
kernels it calls: the start poses' check (:func:`~agents.setup.objective.pose_violations`),
the evaluator's (:func:`~armbox_gym.sim.compiled.run_trajectories_serial`, the batched
set-up's :func:`~armbox_gym.sim.compiled.run_trajectories_variants_serial`, their parallel
twins with more than one thread), the route planner's and w_max's (eqs. 31-32), and the
motion planner's (:func:`agents.plan.validity.warm_up`, its inverse kinematics). That takes
minutes on a loaded machine, which a time limit of a set-up must not count:
:func:`~agents.setup.run.setup_scene` calls :func:`warm_up` before it starts its clock (later
calls in the same process cost little), and ``armbox setup`` calls :func:`announce_warm_up`
first, which says so when numba has to compile (:func:`needs_compiling`: the kernels'
on-disk cache holds no entry for this source). Kernels only a picture or a report calls
(after the trials) are not warmed.

Units: s.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from agents.setup.objective import pose_violations
from armbox_gym.core.kernels import gradient_ascent_kernel
from armbox_gym.core.kinematics import forward_kinematics_many, max_manipulability
from armbox_gym.core.pose_kernels import fk_rows_kernel, pose_violations_kernel
from armbox_gym.core.sweep import pairwise_segment_distance_kernel, segments_clear_kernel
from armbox_gym.scene.model import Scene, SceneError
from armbox_gym.scene.route import segment_clearance, segments_clear
from armbox_gym.sim import compiled
from armbox_gym.sim.evaluation import evaluate_designs, evaluate_variants_lazily
from armbox_gym.sim.scene_arrays import SceneVariants, compile_scene, variant_rows

__all__ = ["announce_warm_up", "needs_compiling", "warm_up"]

WARM_STEPS = 2
"""Control steps of the warm-up's trajectories (the kernels' types are the scene's)."""


def _kernels(threads: int | None) -> list[Any]:
    """The dispatchers the set-up calls with ``threads`` numba threads."""
    out = [
        compiled.run_trajectories_serial,
        compiled.run_trajectories_variants_serial,
        pose_violations_kernel,
        fk_rows_kernel,  # the batches' start points (forward_kinematics_many)
        segments_clear_kernel,  # the planned routes (armbox_gym.scene.route)
        pairwise_segment_distance_kernel,
        gradient_ascent_kernel,  # w_max of a completed trajectory's design (eqs. 31-32)
    ]
    if threads != 1:
        out += [compiled.run_trajectories, compiled.run_trajectories_variants]
    return out


def needs_compiling(threads: int | None = 1, *, plan: bool = True) -> bool:
    """Whether a warm-up will compile kernels (their on-disk cache has none for this source).

    A kernel already compiled in this process, or with an entry in numba's cache index (which
    numba drops when the kernel's source file changes), loads instead.
    """
    kernels = _kernels(threads)
    if plan:
        from agents.plan.validity import pose_valid_kernel

        kernels.append(pose_valid_kernel)
    for k in kernels:
        if k.signatures:
            continue
        try:
            if not k._cache._cache_file._load_index():
                return True
        except Exception:  # numba's private cache layout changed: say it may compile
            return True
    return False


def warm_up(scene: Scene, threads: int | None = 1, *, plan: bool = True) -> float:
    """Compile or load every kernel a set-up of ``scene`` calls; the seconds it took.

    Runs :data:`WARM_STEPS` steps of the scene's initial design through each evaluator kernel
    (the scene's types, so the kernels the set-up then calls are these), and the planner's
    kernels with ``plan``. Best effort: a scene the evaluator refuses is left to the set-up,
    which says why.
    """
    t = time.perf_counter()
    try:
        short = scene.replace(max_steps=WARM_STEPS)
        design = tuple(scene.initial_design)
        evaluate_designs(short, [design], threads=1)
        pose_violations(short, np.array([short.initial_angles]))
        variants = SceneVariants.stack([variant_rows(compile_scene(short))] * 2)
        reach = np.zeros(2)
        angles = np.array([scene.initial_angles] * 2, dtype=np.float64)
        evaluate_variants_lazily(short, variants, reach, [design] * 2, angles, [0, 1], threads=1)
        if threads != 1:
            evaluate_designs(short, [design, design], threads=threads)
            evaluate_variants_lazily(
                short, variants, reach, [design] * 2, angles, [0, 1], threads=threads
            )
    except (SceneError, ValueError):  # a scene the set-up itself refuses, with its own error
        pass
    # the route planner's kernels, on writable and read-only walls (a scene's own arrays)
    p = np.array([[0.0, 0.0], [1.0, 0.0]])
    q = np.array([[1.0, 1.0], [2.0, 1.0]])
    a, b = p.copy(), q.copy()
    a.setflags(write=False)
    b.setflags(write=False)
    for wa, wb in ((p, q), (a, b)):
        segment_clearance(p, q, wa, wb)
        segments_clear(p, q, wa, wb, 1.0)
        segments_clear(p, q, wa, wb, np.ones(2))
    max_manipulability(np.array([1.0, 1.0]))  # w_max (eqs. 31-32), for a completed trajectory
    forward_kinematics_many(np.ones(2), np.zeros((1, 2)))  # the batches' start points
    if plan:
        from agents.plan.ik import IK_ITERATIONS, IK_MAX_STEP, IK_TOLERANCE, ik_kernel
        from agents.plan.validity import warm_up as plan_warm_up

        plan_warm_up()
        ik_kernel(np.ones(2), np.zeros(2), np.zeros(2), np.ones(2), IK_ITERATIONS, IK_TOLERANCE,
                  IK_MAX_STEP)  # fmt: skip
    return time.perf_counter() - t


def announce_warm_up(
    scene: Scene,
    threads: int | None = 1,
    *,
    plan: bool = True,
    say: Callable[[str], None] | None = None,
) -> float:
    """:func:`warm_up`, saying so (to stderr by default) when numba has to compile.

    Prints ``compiling the kernels (first run only)...`` before and its seconds after, noting
    that a ``--time`` limit does not count them; prints nothing when the kernels load from the
    cache. Returns the seconds.
    """
    if say is None:

        def say(text: str) -> None:
            print(text, file=sys.stderr, flush=True)

    first = needs_compiling(threads, plan=plan)
    if first:
        say("armbox setup: compiling the kernels (first run only)...")
    seconds = warm_up(scene, threads, plan=plan)
    if first:
        say(f"armbox setup: kernels compiled in {seconds:.1f} s (not counted in --time)")
    return seconds
