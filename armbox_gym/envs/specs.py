"""JSON-able env specs: the keyword arguments of the armbox envs as ``EnvSpec.to_json`` needs them.

``gymnasium.make`` stores the keyword arguments an env was made with in ``env.spec.kwargs``,
and ``EnvSpec.to_json`` writes them with :func:`json.dumps`, which refuses a ``pathlib.Path``,
a :class:`~armbox_gym.scene.model.Scene` or a numpy array. The envs therefore store their
specs through :func:`jsonable_spec`: a ``Path`` becomes its string, a ``Scene`` its TOML text
(:func:`~armbox_gym.scene.toml_io.scene_to_toml`, which reads back to an equal scene), an array
a list and a numpy scalar a Python one. :func:`load_env_scene` reads all of these forms back,
so ``gym.make(EnvSpec.from_json(env.spec.to_json()))`` rebuilds the same env.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium.envs.registration import EnvSpec

from armbox_gym.scene.library import load_scene
from armbox_gym.scene.model import Scene
from armbox_gym.scene.toml_io import load_scene_bytes, scene_to_toml

__all__ = ["JsonableSpec", "jsonable", "jsonable_spec", "load_env_scene"]


def load_env_scene(scene: str | Path | Scene) -> Scene:
    """The scene of an env's ``scene`` argument: a shipped name, a path, a Scene or TOML text.

    A string with a line break is TOML text (the form :func:`jsonable` gives a ``Scene``);
    anything else goes to :func:`~armbox_gym.scene.library.load_scene`.

    Raises:
        SceneError: if there is no such scene or its text is invalid.
    """
    if isinstance(scene, str) and "\n" in scene:
        return load_scene_bytes(scene.encode("utf-8"), source="<scene TOML text>")
    return load_scene(scene)


def jsonable(value: Any) -> Any:
    """``value`` in a form :func:`json.dumps` writes and the envs read back as the same value.

    ``Path`` -> str, ``Scene`` -> its TOML text, numpy arrays -> (nested) lists, numpy scalars
    -> Python scalars, tuples -> lists, dicts and lists element by element; other values as
    they are.
    """
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, Scene):
        return scene_to_toml(value)
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, dict):
        return {k: jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [jsonable(v) for v in value]
    return value


def jsonable_spec(spec: EnvSpec | None) -> EnvSpec | None:
    """``spec`` with :func:`jsonable` keyword arguments (None stays None)."""
    if spec is None:
        return None
    return dataclasses.replace(spec, kwargs=jsonable(dict(spec.kwargs)))


class JsonableSpec:
    """Mixin of the armbox envs: ``spec`` stores its keyword arguments JSON-able.

    ``gymnasium.make`` / ``make_vec`` set ``env.unwrapped.spec``; through this property a
    ``Path`` or ``Scene`` given as ``scene`` (or an array as ``lengths``) is stored in its
    :func:`jsonable` form, so ``spec.to_json()`` works and ``gymnasium.make(spec)`` rebuilds
    the same env.
    """

    _spec: EnvSpec | None = None

    @property
    def spec(self) -> EnvSpec | None:
        """The env's spec, keyword arguments JSON-able."""
        return self._spec

    @spec.setter
    def spec(self, value: EnvSpec | None) -> None:
        self._spec = jsonable_spec(value)
