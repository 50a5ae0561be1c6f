"""Gymnasium envs of armbox, registered on ``import armbox_gym``.

``ArmBox-v0``: control a redundant planar arm into an enclosure and along its target workspace.
One id for both forms: ``gymnasium.make`` builds the single env
(:class:`~armbox_gym.envs.arm_box.ArmBoxEnv`), and ``gymnasium.make_vec`` the native vector env
(:class:`~armbox_gym.envs.vector.ArmBoxVectorEnv`, N arms stepped in one compiled call, equal
to ``SyncVectorEnv`` of ``ArmBox-v0`` for the same seeds and actions). ``make_vec``'s default
mode picks a registered ``vector_entry_point``, so ``make_vec("ArmBox-v0", N)`` is the native
env; ``vectorization_mode="sync"`` (or ``"async"``) gives Gymnasium's vectorisers over the
single env. The env truncates itself after ``max_steps`` steps (a keyword argument, default:
the scene's ``max_steps``), so the spec has no additional wrapper, which ``make_vec`` would
refuse with the ``vector_entry_point``; ``max_episode_steps=k`` still adds Gymnasium's
``TimeLimit(k)``, which can only shorten episodes.

``ArmBoxDesign-v0`` (:class:`~armbox_gym.envs.design.ArmBoxDesignEnv`): the design search,
50 moves per episode.

``armbox/ArmBox-v0``: an alias of ``ArmBox-v0`` (the same entry points), kept for code written
when the native vector env had an id of its own.

The ladder (:mod:`armbox_gym.envs.ladder`): ``ArmBoxOpenBox-v0`` (easy),
``ArmBoxExample1-v0``, ``ArmBoxUnibody-v0``, ``ArmBoxHyperredundant-v0``, each ``ArmBox-v0``
on one scene, with both entry points (``make_vec`` gives the native vector env).

A fresh interpreter that never imported armbox (SB3's ``SubprocVecEnv`` with forkserver,
CleanRL's ``--env-id``, RL Zoo) finds the envs as ``"armbox_gym:ArmBox-v0"`` (also
``"armbox_gym:ArmBoxDesign-v0"``): Gymnasium imports the module named before the colon first.
Gymnasium 1.x reads no plugin entry point (0.26-0.29's ``load_plugin_envs`` and its
``gymnasium.envs`` entry-point group were removed for 1.0; Gymnasium-Robotics and ale-py moved
to the ``module:id`` form and ``gymnasium.register_envs``), so no installed package can register
a plain id without being imported. (Only a start-up hook could, a ``.pth`` file run by every
interpreter of the environment; armbox ships none.) ``gymnasium.register_envs(armbox_gym)`` is
Gymnasium's idiom for the import. ``env.spec.to_json()`` works for every keyword argument
(:mod:`armbox_gym.envs.specs`).

>>> import gymnasium as gym
>>> import armbox_gym
>>> env = gym.make("ArmBox-v0", scene="figure7")
>>> env.unwrapped.max_steps == armbox_gym.load_scene("figure7").max_steps
True
>>> gym.make("ArmBox-v0", scene="figure7", max_steps=100).unwrapped.max_steps
100
>>> venv = gym.make_vec("ArmBox-v0", num_envs=8, scene="figure7")
>>> type(venv).__name__, venv.num_envs, venv.observation_space.shape
('ArmBoxVectorEnv', 8, (8, 35))
"""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

from armbox_gym.envs.arm_box import ArmBoxEnv
from armbox_gym.envs.ladder import LADDER, register_ladder
from armbox_gym.envs.vector import ArmBoxVectorEnv

__all__ = ["ARM_BOX_ENTRY_POINTS", "LADDER", "ArmBoxEnv", "ArmBoxVectorEnv"]

ARM_BOX_ENTRY_POINTS = {
    "entry_point": "armbox_gym.envs.arm_box:ArmBoxEnv",
    "vector_entry_point": "armbox_gym.envs.vector:ArmBoxVectorEnv",
}
"""The entry points of an ``ArmBox-v0``-like id: ``register(id, **ARM_BOX_ENTRY_POINTS,
kwargs=...)`` gives it both forms (no ``max_episode_steps``, no additional wrappers)."""

for _id in ("ArmBox-v0", "armbox/ArmBox-v0"):
    if _id not in registry:  # re-importing must not warn about overriding
        register(id=_id, **ARM_BOX_ENTRY_POINTS)  # type: ignore[arg-type]

if "ArmBoxDesign-v0" not in registry:
    register(
        id="ArmBoxDesign-v0",
        entry_point="armbox_gym.envs.design:ArmBoxDesignEnv",
        max_episode_steps=50,
    )

register_ladder()  # the ladder's ids, ArmBoxOpenBox-v0 .. (armbox_gym.envs.ladder)
