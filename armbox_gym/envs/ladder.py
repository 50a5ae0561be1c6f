"""The RL ladder: one registered id per task, from an open box to a 10-DOF arm (issue 26).

Each id is ``ArmBox-v0`` on one scene (its ``scene`` keyword argument fixed in the spec),
registered with both entry points, so ``gymnasium.make(id)`` gives the single env (truncated
by ``TimeLimit`` at the scene's ``max_steps``) and ``gymnasium.make_vec(id, num_envs=N)`` the
native vector env (:class:`~armbox_gym.envs.vector.ArmBoxVectorEnv`, the same limit), which
Gymnasium chooses by default for a spec with a vector entry point. Other keyword arguments
(``reward``, ``angle_noise``, ...) pass through as for ``ArmBox-v0``; CleanRL's and RL Zoo's
``--env-id`` take the id as ``armbox_gym:ArmBoxOpenBox-v0``.

>>> import gymnasium as gym
>>> import armbox_gym
>>> [task.env_id for task in LADDER][:2]
['ArmBoxOpenBox-v0', 'ArmBoxExample1-v0']
>>> gym.make("ArmBoxOpenBox-v0").spec.max_episode_steps
200
>>> gym.make_vec("ArmBoxOpenBox-v0", num_envs=4).observation_space.shape
(4, 23)
"""

from __future__ import annotations

import sys
from typing import NamedTuple

from gymnasium.envs.registration import register, registry

from armbox_gym.scene.library import SCENE_DIR

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - Python 3.10
    import tomli as tomllib

__all__ = ["LADDER", "LadderTask", "register_ladder"]


class LadderTask(NamedTuple):
    """One rung of the ladder.

    Attributes:
        env_id: the registered id.
        scene: the shipped scene it runs.
        level: ``"easy"``, ``"medium"`` or ``"hard"``.
        description: what makes it that hard, one line.
    """

    env_id: str
    scene: str
    level: str
    description: str


LADDER: tuple[LadderTask, ...] = (
    LadderTask(
        "ArmBoxOpenBox-v0",
        "open_box",
        "easy",
        "3 links, a box open on one side (90 cm gap), a short line inside, 200 steps",
    ),
    LadderTask(
        "ArmBoxExample1-v0",
        "example1",
        "medium",
        "the paper's Figs 9-10: 5 links, a 90 cm opening, a ledge to go round, 400 steps",
    ),
    LadderTask(
        "ArmBoxUnibody-v0",
        "unibody",
        "hard",
        "the paper's car body (Figs 11-12): 5 links through a door opening to the floor",
    ),
    LadderTask(
        "ArmBoxHyperredundant-v0",
        "hyperredundant",
        "hard",
        "10 links through a narrow opening and around obstacles",
    ),
)
"""The ladder, easiest first."""


def _max_steps(scene: str) -> int:
    """The scene file's ``max_steps`` (read from the TOML, without building the scene)."""
    with (SCENE_DIR / f"{scene}.toml").open("rb") as f:
        return int(tomllib.load(f)["max_steps"])


def register_ladder() -> None:
    """Register every :data:`LADDER` id (idempotent: re-importing does not warn)."""
    for task in LADDER:
        if task.env_id in registry:
            continue
        register(
            id=task.env_id,
            entry_point="armbox_gym.envs.arm_box:ArmBoxEnv",
            vector_entry_point="armbox_gym.envs.vector:ArmBoxVectorEnv",
            kwargs={"scene": task.scene},
            max_episode_steps=_max_steps(task.scene),
        )
