"""The set-up's tests share the baffle box (:data:`tests.support.scenes.BAFFLE`)."""

from pathlib import Path

import pytest

from armbox_gym.scene.library import load_scene
from armbox_gym.scene.model import Scene
from tests.support.scenes import write_baffle


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A folder per module for the scene files and the set-up's outputs."""
    return Path(tmp_path_factory.mktemp("setup"))


@pytest.fixture(scope="module")
def baffle(folder: Path) -> Scene:
    """The baffle box, its baffle down to 60 cm, written as ``folder/baffle.toml`` (no start
    pose: the set-up searches it)."""
    return load_scene(write_baffle(folder, 60.0, "baffle"), check_start=False)
