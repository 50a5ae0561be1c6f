"""Design evaluation: a design's test trajectory under the null-space controller, measured.

:func:`evaluate_design` is one thin wiring of the task
(:class:`~armbox_gym.sim.task.TestTrajectory`, re-exported here): a world shared per scene and
arm size, the task on it, and the paper's controller (eq. 20) choosing every joint velocity; the
``ArmBox-v0`` env is the other wiring.
:func:`evaluate_design_cached` memoises evaluations per process, and :func:`clear_caches` empties
every cache of this module (the evaluations, the shared worlds and the w_max cache).

Units: cm, rad, control steps.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import lru_cache

import numpy as np

from armbox_gym.core.design_space import normalize
from armbox_gym.core.kinematics import dof, max_manipulability, validate_lengths
from armbox_gym.core.types import Design, Evaluation, FloatArray, Outcome
from armbox_gym.scene.model import Scene
from armbox_gym.sim.task import TestTrajectory
from armbox_gym.sim.world import World

__all__ = [
    "TestTrajectory",
    "check_reachable",
    "clear_caches",
    "design_max_manipulability",
    "evaluate_design",
    "evaluate_design_cached",
]


_WORLDS: dict[tuple[int, str, int], World] = {}


def _shared_world(scene: Scene, n: int) -> World:
    """One pymunk world per scene and arm size, reused by successive evaluations.

    Building a space costs about as much as 30 control steps; a world depends on the design
    only through its number of (non-zero) links, since every step sets the links' endpoints.
    Evaluations in a process run one at a time, so sharing is safe.
    """
    key = (id(scene), scene.source_hash, n)
    world = _WORLDS.get(key)
    if world is None or world.scene is not scene:
        if len(_WORLDS) >= 32:
            _WORLDS.clear()
        world = _WORLDS[key] = World(scene, np.ones(n))
    return world


@lru_cache(maxsize=4096)
def design_max_manipulability(lengths: tuple[float, ...]) -> float:
    """w_max of a (reduced) design by eqs. (31)-(32), cached per design (cm^2)."""
    return max_manipulability(np.array(lengths))[0]


def check_reachable(scene: Scene, lengths: Sequence[float] | FloatArray) -> str | None:
    """Why a design cannot reach the scene's task (a position singularity), or None."""
    total = float(np.sum(lengths))
    need = scene.reach_required()
    if total < need:
        return f"total length {total:g} cm is shorter than the {need:.1f} cm the task needs"
    return None


def evaluate_design(
    scene: Scene | str,
    lengths: Sequence[float] | FloatArray,
    *,
    record: bool = False,
) -> Evaluation:
    """Run a design's test trajectory under the null-space controller and measure it.

    Args:
        scene: a :class:`Scene`, a shipped scene's name or a path to a scene file.
        lengths: (n,) link lengths, cm, with the scene's number of links; zeros remove DOF.
        record: keep the whole trajectory in ``Evaluation.trajectory``.

    Returns:
        The evaluation: outcome, S02, R02, COAR02, normalised manipulability, DOF. A design
        that merely fails is an outcome, never an exception.

    Raises:
        ValueError: for malformed lengths (negative, NaN, wrong count), or an unknown scene.
    """
    if not isinstance(scene, Scene):
        from armbox_gym.scene.library import load_scene

        scene = load_scene(scene)
    arr = validate_lengths(lengths)
    if arr.size != len(scene.initial_angles):
        raise ValueError(
            f"scene {scene.name!r} has {len(scene.initial_angles)} links; the design has {arr.size}"
        )
    why = check_reachable(scene, arr)
    n = dof(arr)
    if why is not None:
        design = tuple(float(v) for v in arr)
        return Evaluation(design, Outcome.UNREACHABLE, 0, dof=n, message=why)
    task = TestTrajectory(_shared_world(scene, n), arr, record=record)
    while not task.done:
        task.step(task.baseline_velocity())
    return task.result(design_max_manipulability)


_CACHE: dict[tuple[str, Design], Evaluation] = {}
_CACHE_LIMIT = 200_000


def evaluate_design_cached(scene: Scene, lengths: Sequence[float]) -> Evaluation:
    """:func:`evaluate_design`, memoised per process: a design is never simulated twice.

    The key is the scene's content hash and the normalised design, so two scenes that differ in
    any setting never share an entry. The design env and the heuristic search both evaluate
    through here.
    """
    key = (scene.source_hash, normalize(lengths))
    hit = _CACHE.get(key)
    if hit is None:
        hit = evaluate_design(scene, key[1])
        if len(_CACHE) >= _CACHE_LIMIT:
            _CACHE.clear()
        _CACHE[key] = hit
    return hit


def clear_caches() -> None:
    """Empty this process's caches: evaluations, shared worlds and w_max per design.

    For a benchmark or a test that must simulate every design afresh; results do not change
    (every cache holds only what it would recompute).
    """
    _CACHE.clear()
    _WORLDS.clear()
    design_max_manipulability.cache_clear()
