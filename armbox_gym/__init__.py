"""armbox: redundant planar arms in enclosures, and Gymnasium envs for control and design search.

The layers, each importing only those before it:
kinematics -> controller -> metrics -> scene / world -> task -> evaluation -> envs.

Units throughout: centimetres, radians, control steps.

>>> import armbox_gym
>>> armbox_gym.list_scenes()[:2]
['example1', 'figure7']
"""

from __future__ import annotations

from armbox_gym import envs  # noqa: F401  (registers ArmBox-v0)
from armbox_gym.core.types import Evaluation, Outcome, Trajectory
from armbox_gym.envs.policies import NullSpacePolicy
from armbox_gym.scene import list_scenes, load_scene
from armbox_gym.sim.evaluation import evaluate_design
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
    "list_scenes",
    "load_scene",
]
