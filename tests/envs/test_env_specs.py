"""Env specs a fresh interpreter can find and a logger can write.

Gymnasium 1.x has no plugin entry point (0.26-0.29's ``gymnasium.envs`` group and
``load_plugin_envs`` are gone), so a process that never imported armbox finds the envs through
the ``module:id`` form, ``"armbox_gym:ArmBox-v0"``, which makes Gymnasium import the module
first. ``env.spec.to_json()`` must work for every kind of ``scene`` (name, ``Path``, ``Scene``)
and ``lengths`` (list, array), and ``EnvSpec.from_json`` must rebuild the same env.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.envs.registration import EnvSpec

import armbox_gym
from armbox_gym.scene.library import SCENE_DIR

ROOT = Path(__file__).resolve().parents[2]


def test_gymnasium_has_no_plugin_entry_point() -> None:
    """Why the docs say ``armbox_gym:ArmBox-v0``: Gymnasium 1.x does not load plugins."""
    import gymnasium.envs.registration as reg

    assert not hasattr(reg, "load_plugin_envs")
    assert "importlib.metadata" not in Path(reg.__file__).read_text()


def test_module_id_works_in_a_fresh_interpreter() -> None:
    code = (
        "import gymnasium as gym, sys\n"
        "assert 'armbox_gym' not in sys.modules\n"
        "e = gym.make('armbox_gym:ArmBox-v0', scene='figure7')\n"
        "o, _ = e.reset(seed=0); e.step(e.action_space.sample())\n"
        "d = gym.make('armbox_gym:ArmBoxDesign-v0', scene='figure7'); d.reset(seed=0)\n"
        "v = gym.make_vec('armbox_gym:ArmBox-v0', num_envs=2, scene='figure7')\n"
        "print(o.shape, v.num_envs, type(v).__name__)\n"
    )
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["(35,)", "2", "ArmBoxVectorEnv"]


@pytest.mark.slow  # three fresh interpreters import SB3, torch and numba: ~15-50 s
def test_clients_that_never_import_armbox_find_the_id() -> None:
    # SB3's SubprocVecEnv with forkserver (workers are fresh interpreters that unpickle the
    # factory) and CleanRL's make_env pattern (gym.make(env_id) inside SyncVectorEnv), given
    # the id as a string only
    code = (
        "import sys, gymnasium as gym\n"
        "from stable_baselines3.common.vec_env import SubprocVecEnv\n"
        "from stable_baselines3.common.env_util import make_vec_env\n"
        "env_id = 'armbox_gym:ArmBox-v0'\n"
        "if __name__ == '__main__':\n"
        "    v = make_vec_env(env_id, n_envs=2, vec_env_cls=SubprocVecEnv,\n"
        "                     vec_env_kwargs={'start_method': 'forkserver'},\n"
        "                     env_kwargs={'scene': 'figure7'})\n"
        "    v.reset(); v.step(v.action_space.sample()[None].repeat(2, 0)); v.close()\n"
        "    envs = gym.vector.SyncVectorEnv([lambda: gym.make(env_id, scene='figure7')])\n"
        "    envs.reset(seed=1); envs.step(envs.action_space.sample())\n"
        "    print('ok', v.num_envs, envs.num_envs)\n"
    )
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300
    )
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["ok", "2", "1"]


def _scene_kwargs() -> list[dict]:
    scene = armbox_gym.load_scene("figure7")
    return [
        {"scene": "figure7"},
        {"scene": SCENE_DIR / "figure7.toml"},
        {"scene": str(SCENE_DIR / "figure7.toml")},
        {"scene": scene},
        {"scene": "figure7", "lengths": np.asarray(scene.initial_design)},
        {"scene": "figure7", "pad_to": np.int64(8), "angle_noise": np.float64(0.01)},
        {"scene": "figure7", "max_steps": np.int64(25)},
    ]


@pytest.mark.parametrize("kwargs", _scene_kwargs(), ids=lambda k: type(k["scene"]).__name__)
def test_arm_box_spec_round_trips_through_json(kwargs: dict) -> None:
    env = gym.make("ArmBox-v0", max_episode_steps=9, **kwargs)
    text = env.spec.to_json()
    json.loads(text)  # strict JSON
    remade = gym.make(EnvSpec.from_json(text))
    assert remade.spec == env.spec
    assert remade.unwrapped.scene == env.unwrapped.scene
    assert remade.unwrapped.design == env.unwrapped.design
    assert remade.unwrapped.n_slots == env.unwrapped.n_slots
    a, _ = env.reset(seed=3)
    b, _ = remade.reset(seed=3)
    np.testing.assert_array_equal(a, b)


def test_vector_and_design_specs_are_json() -> None:
    scene = armbox_gym.load_scene("figure7")
    venv = gym.make_vec("ArmBox-v0", num_envs=2, scene=scene, max_steps=30)
    assert isinstance(venv, armbox_gym.envs.ArmBoxVectorEnv)
    spec = EnvSpec.from_json(venv.spec.to_json())
    assert armbox_gym.load_scene("figure7") == scene
    remade = gym.make_vec(spec)
    assert isinstance(remade, armbox_gym.envs.ArmBoxVectorEnv)
    assert remade.max_episode_steps == 30
    assert remade.num_envs == 2
    assert remade.unwrapped.scene == scene
    design = gym.make("ArmBoxDesign-v0", scene=scene)
    assert gym.make(EnvSpec.from_json(design.spec.to_json())).unwrapped.scene == scene
