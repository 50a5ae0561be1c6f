"""Enclosures as data: the scene model, its TOML files and the shipped scenes.

- :mod:`~armbox_gym.scene.model`: :class:`Scene` and :func:`~.model.build_scene`.
- :mod:`~armbox_gym.scene.parts`: its parts: primitives (walls, openings, corners, ledges,
  attractors), each with repelling fields and an attractive pole, and the target workspace.
- :mod:`~armbox_gym.scene.recheck`: re-checking a changed scene's parts for
  :meth:`Scene.replace`.
- :mod:`~armbox_gym.scene.validation`: the checks every scene passes, from a file or from
  :meth:`Scene.replace`, on plain values.
- :mod:`~armbox_gym.scene.clearance`: the checks that the initial pose and the target path
  are clear of the walls (a start or a task that would crash).
- :mod:`~armbox_gym.scene.toml_io`: reading, validating and writing scene files.
- :mod:`~armbox_gym.scene.library`: the shipped scenes (``shipped/*.toml``) and
  :func:`load_scene`.
- :mod:`~armbox_gym.scene.drawing`: :func:`import_drawing`, a scene from a DXF or SVG
  drawing (the ``drawing`` extra).

Units: centimetres; angles in the files in degrees where a key ends in ``_deg``, radians in the
model.
"""

from __future__ import annotations

from armbox_gym.scene.drawing import import_drawing
from armbox_gym.scene.library import SCENE_DIR, list_scenes, load_scene
from armbox_gym.scene.model import (
    Field,
    Primitive,
    Scene,
    SceneError,
    SceneWarning,
    Target,
    Wall,
)
from armbox_gym.scene.toml_io import read_scene, scene_to_toml, write_scene

__all__ = [
    "SCENE_DIR",
    "Field",
    "Primitive",
    "Scene",
    "SceneError",
    "SceneWarning",
    "Target",
    "Wall",
    "import_drawing",
    "list_scenes",
    "load_scene",
    "read_scene",
    "scene_to_toml",
    "write_scene",
]
