"""A design's takeaways in its scene: record its test trajectory, then measure it.

:func:`design_takeaways` runs the design's test trajectory with ``record=True`` (the pymunk
reference path) and hands it to :func:`armbox_gym.core.takeaways.trajectory_takeaways` with the
scene's walls, link radius and the arm-as-built keys of
:class:`~armbox_gym.scene.hardware.Hardware` (``dt_s``, ``gravity``, ``link_mass_per_cm``,
``payload_kg``). A design with one link more than the scene (the search's added link) runs in
:func:`~armbox_gym.scene.extend.scene_for_design`'s scene, as the search ran it.

Units: cm, deg, s, N·m (see :class:`~armbox_gym.core.takeaways.Takeaways`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from armbox_gym.core.takeaways import Takeaways, trajectory_takeaways
from armbox_gym.core.types import Evaluation
from armbox_gym.scene.extend import last_link, scene_for_design
from armbox_gym.scene.model import Scene
from armbox_gym.sim.evaluation import evaluate_design

__all__ = ["design_takeaways", "recorded_evaluation", "takeaways_of"]


def recorded_evaluation(
    scene: Scene, design: Sequence[float], initial_design: Sequence[float] | None = None
) -> Evaluation:
    """The design's evaluation with its trajectory recorded (``record=True``).

    Args:
        scene: the scene searched.
        design: link lengths, cm: the scene's number of links, or one more (an added link).
        initial_design: the search's initial design, whose last link an added link split
            (default the scene's).
    """
    split = last_link(scene.initial_design if initial_design is None else initial_design)
    return evaluate_design(scene_for_design(scene, len(design), split), tuple(design), record=True)


def takeaways_of(scene: Scene, evaluation: Evaluation) -> Takeaways:
    """The :class:`Takeaways` of a recorded evaluation in ``scene``.

    Raises:
        ValueError: if the evaluation has no recorded trajectory.
    """
    traj = evaluation.trajectory
    if traj is None:
        raise ValueError("the evaluation has no trajectory: evaluate it with record=True")
    kept = np.array([x for x in evaluation.lengths if x > 0.0])
    hw = scene.hardware
    walls = scene.walls
    return trajectory_takeaways(
        kept,
        traj.angles,
        traj.points,
        np.array([w.a for w in walls]).reshape(-1, 2),
        np.array([w.b for w in walls]).reshape(-1, 2),
        link_radius=scene.link_radius,
        dt_s=hw.dt_s,
        gravity=hw.gravity,
        link_mass_per_cm=hw.link_mass_per_cm,
        payload_kg=hw.payload_kg,
    )


def design_takeaways(
    scene: Scene, design: Sequence[float], initial_design: Sequence[float] | None = None
) -> tuple[Evaluation, Takeaways]:
    """Record the design's test trajectory and measure it: (evaluation, takeaways)."""
    ev = recorded_evaluation(scene, design, initial_design)
    return ev, takeaways_of(scene, ev)
