"""Gymnasium envs of armbox, registered on ``import armbox_gym``.

``ArmBox-v0`` (:class:`~armbox_gym.envs.arm_box.ArmBoxEnv`): control a redundant planar arm into
an enclosure and along its target workspace. Its entry point
(:func:`~armbox_gym.envs.arm_box.make_arm_box`) adds ``TimeLimit(scene.max_steps)``, since the
step limit belongs to the scene chosen by a keyword argument; the spec itself therefore
registers no ``max_episode_steps``, and ``env.spec.max_episode_steps`` reports the scene's.

>>> import gymnasium as gym
>>> import armbox_gym
>>> env = gym.make("ArmBox-v0", scene="figure7")
>>> env.spec.max_episode_steps == armbox_gym.load_scene("figure7").max_steps
True
"""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

from armbox_gym.envs.arm_box import ArmBoxEnv, make_arm_box

__all__ = ["ArmBoxEnv", "make_arm_box"]

if "ArmBox-v0" not in registry:  # re-importing must not warn about overriding
    register(id="ArmBox-v0", entry_point="armbox_gym.envs.arm_box:make_arm_box")

if "ArmBoxDesign-v0" not in registry:
    register(
        id="ArmBoxDesign-v0",
        entry_point="armbox_gym.envs.design:ArmBoxDesignEnv",
        max_episode_steps=50,
    )
