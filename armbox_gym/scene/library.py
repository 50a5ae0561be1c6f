"""The shipped scenes (``*.toml`` in this folder) and the scene loader.

>>> "example1" in list_scenes()
True
>>> load_scene("figure7").initial_design
(40.0, 40.0, 40.0, 40.0, 40.0)
"""

from __future__ import annotations

import sys
from pathlib import Path

from armbox_gym.scene.model import Scene, SceneError
from armbox_gym.scene.toml_io import read_scene

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = ["SCENE_DIR", "Scene", "SceneError", "has_start_pose", "list_scenes", "load_scene"]

SCENE_DIR = Path(__file__).resolve().parent / "shipped"
"""Where the shipped scene files live."""


def list_scenes() -> list[str]:
    """Names of the shipped scenes (file stems), sorted."""
    return sorted(p.stem for p in SCENE_DIR.glob("*.toml"))


def load_scene(name_or_path: str | Path | Scene, *, check_start: bool = True) -> Scene:
    """Load a shipped scene by name, a scene file by path, or pass a Scene through.

    A string without a path separator or ``.toml`` suffix is a shipped scene's name.
    ``check_start=False`` skips the initial pose's checks (and lets a file leave the pose out;
    see :func:`~armbox_gym.scene.toml_io.parse_scene`): for ``armbox setup``, which searches it.

    Raises:
        SceneError: if there is no such scene or the file is invalid.
    """
    if isinstance(name_or_path, Scene):
        return name_or_path
    if isinstance(name_or_path, str) and not (
        name_or_path.endswith(".toml") or "/" in name_or_path or "\\" in name_or_path
    ):
        path = SCENE_DIR / f"{name_or_path}.toml"
        if not path.is_file():
            raise SceneError(
                f"{name_or_path}: no shipped scene of that name; known: {', '.join(list_scenes())}"
            )
        return read_scene(path, check_start=check_start)
    return read_scene(Path(name_or_path), check_start=check_start)


def has_start_pose(scene: Scene) -> bool:
    """Whether the scene's file gives a start pose (``initial_angles_deg`` or ``initial_angles``).

    A scene loaded with ``check_start=False`` from a file without one has all angles 0 (a
    placeholder, not a pose); a scene built in memory (no file) counts as having one.
    """
    if scene.path is None:
        return True
    try:
        data = tomllib.loads(Path(scene.path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        return True  # it loaded a moment ago; let the full load name any problem
    return "initial_angles_deg" in data or "initial_angles" in data
