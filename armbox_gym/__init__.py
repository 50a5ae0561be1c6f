"""armbox: redundant planar arms in enclosures, and Gymnasium envs for control and design search.

One folder per layer, each importing only the folders below it (an import-linter contract in
``pyproject.toml``, checked by the test suite):

- ``core``: the math, no simulator: types, kinematics (eqs. 1-5, 28, 31-32), the compiled
  kernels, the null-space controller (eqs. 19-24, COAR 21-22), metrics (eqs. 25-30), geometry
  and the design space.
- ``scene``: enclosures as data: the model, its validation, TOML reading and writing, the
  shipped scenes.
- ``sim``: the pymunk world, the test-trajectory task, design evaluation, calibration.
- ``render``: matplotlib figures and the pygame arena, sharing one palette and field shading.
- ``envs``: ``ArmBox-v0`` and ``ArmBoxDesign-v0``, and the null-space baseline policy.

Above the library: ``agents`` (the ``armbox`` command, heuristic search, store, backends, RL),
then ``experiments``.

Units throughout: centimetres, radians, control steps.

>>> import armbox_gym
>>> armbox_gym.list_scenes()[:3]
['example1', 'example1_fitted', 'figure7']
"""

from __future__ import annotations

from armbox_gym import envs  # noqa: F401  (registers ArmBox-v0)
from armbox_gym.core.types import Evaluation, Outcome, Trajectory
from armbox_gym.envs.policies import NullSpacePolicy
from armbox_gym.scene import list_scenes, load_scene
from armbox_gym.sim.evaluation import evaluate_design, evaluate_designs
from armbox_gym.sim.task import TestTrajectory

__version__ = "0.1.0"

__all__ = [
    "Evaluation",
    "NullSpacePolicy",
    "Outcome",
    "TestTrajectory",
    "Trajectory",
    "__version__",
    "evaluate_design",
    "evaluate_designs",
    "list_scenes",
    "load_scene",
]
