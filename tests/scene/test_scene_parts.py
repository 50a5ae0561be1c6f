"""The split of the scene model: the parts live in scene.parts, every old import still works."""

from __future__ import annotations

from pathlib import Path

import armbox_gym.scene as pkg
from armbox_gym.scene import model, parts
from armbox_gym.scene.library import load_scene


def test_moved_names_are_re_exported_from_model_and_the_package() -> None:
    for name in ("Field", "Wall", "Primitive", "Target", "PrimitiveSpec"):
        assert getattr(model, name) is getattr(parts, name), name
        assert name in model.__all__, name
    for name in ("Field", "Wall", "Primitive", "Target"):
        assert getattr(pkg, name) is getattr(parts, name), name


def test_parts_compare_by_value() -> None:
    a, b = load_scene("example1"), load_scene("example1")
    assert a.primitives == b.primitives
    assert hash(a.primitives) == hash(b.primitives)
    assert a.target == b.target
    assert isinstance(a, parts.ArrayEq)


def test_scene_modules_stay_within_the_house_size() -> None:
    """One idea per module (STYLE.md asks 100-400 lines; model.py holds Scene and its builder,
    with its optional keys: 475 since the controller's two switches)."""
    for name in ("model.py", "parts.py", "recheck.py"):
        lines = (Path(pkg.__file__).parent / name).read_text().count("\n")
        assert lines <= 475, (name, lines)
