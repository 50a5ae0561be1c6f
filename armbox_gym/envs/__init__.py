"""Gymnasium envs of armbox, registered on ``import armbox_gym``.

``ArmBox-v0`` (:class:`~armbox_gym.envs.arm_box.ArmBoxEnv`): control a redundant planar arm into
an enclosure and along its target workspace. Its step limit belongs to the scene, chosen by a
keyword argument, so the spec registers no ``max_episode_steps``; its one additional wrapper,
:func:`~armbox_gym.envs.arm_box.scene_time_limit`, adds ``TimeLimit(scene.max_steps)`` when
``gymnasium.make`` has not added a ``TimeLimit`` of its own (``max_episode_steps=k``). There is
always exactly one ``TimeLimit``, and ``env.spec.max_episode_steps`` is the limit that truncates.

``ArmBoxDesign-v0`` (:class:`~armbox_gym.envs.design.ArmBoxDesignEnv`): the design search,
50 moves per episode.

The ladder (:mod:`armbox_gym.envs.ladder`): ``ArmBoxOpenBox-v0`` (easy),
``ArmBoxExample1-v0``, ``ArmBoxUnibody-v0``, ``ArmBoxHyperredundant-v0``, each ``ArmBox-v0``
on one scene, with both entry points (``make_vec`` gives the native vector env).

``armbox/ArmBox-v0`` (:class:`~armbox_gym.envs.vector.ArmBoxVectorEnv`): ``ArmBox-v0`` as a
native vector env, N arms stepped in one compiled call, equal to ``SyncVectorEnv`` of
``ArmBox-v0`` for the same seeds and actions; vector only (``gymnasium.make_vec``). It is an id of
its own because Gymnasium's ``make_vec(..., vectorization_mode="vector_entry_point")`` refuses a
spec with additional wrappers, and ``ArmBox-v0`` needs its one (the scene's step limit).

A fresh interpreter that never imported armbox (SB3's ``SubprocVecEnv`` with forkserver,
CleanRL's ``--env-id``, RL Zoo) finds them as ``"armbox_gym:ArmBox-v0"`` (also
``"armbox_gym:ArmBoxDesign-v0"``, ``"armbox_gym:armbox/ArmBox-v0"``): Gymnasium imports the
module before the id. Gymnasium 1.x has no plugin entry point (0.26-0.29's
``load_plugin_envs`` and its ``gymnasium.envs`` group are gone), so there is no import-free
plain id. ``env.spec.to_json()`` works for every keyword argument
(:mod:`armbox_gym.envs.specs`).

>>> import gymnasium as gym
>>> import armbox_gym
>>> env = gym.make("ArmBox-v0", scene="figure7")
>>> env.spec.max_episode_steps == armbox_gym.load_scene("figure7").max_steps
True
>>> gym.make("ArmBox-v0", scene="figure7", max_episode_steps=100).spec.max_episode_steps
100
>>> venv = gym.make_vec("armbox/ArmBox-v0", num_envs=8, scene="figure7")
>>> venv.num_envs, venv.observation_space.shape
(8, (8, 35))
"""

from __future__ import annotations

from gymnasium.envs.registration import WrapperSpec, register, registry

from armbox_gym.envs.arm_box import ArmBoxEnv, scene_time_limit
from armbox_gym.envs.ladder import LADDER, register_ladder
from armbox_gym.envs.vector import ArmBoxVectorEnv

__all__ = ["LADDER", "ArmBoxEnv", "ArmBoxVectorEnv", "scene_time_limit"]

SCENE_TIME_LIMIT = WrapperSpec(
    name="SceneTimeLimit",
    entry_point="armbox_gym.envs.arm_box:scene_time_limit",
    kwargs={},
)
"""The additional wrapper of ``ArmBox-v0``: the scene's step limit unless make added one."""

if "ArmBox-v0" not in registry:  # re-importing must not warn about overriding
    register(
        id="ArmBox-v0",
        entry_point="armbox_gym.envs.arm_box:ArmBoxEnv",
        additional_wrappers=(SCENE_TIME_LIMIT,),
    )

if "ArmBoxDesign-v0" not in registry:
    register(
        id="ArmBoxDesign-v0",
        entry_point="armbox_gym.envs.design:ArmBoxDesignEnv",
        max_episode_steps=50,
    )

if "armbox/ArmBox-v0" not in registry:
    register(
        id="armbox/ArmBox-v0",
        vector_entry_point="armbox_gym.envs.vector:ArmBoxVectorEnv",
    )

register_ladder()  # the ladder's ids, ArmBoxOpenBox-v0 .. (armbox_gym.envs.ladder)
