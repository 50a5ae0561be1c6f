"""Test-wide settings and fixtures: hypothesis runs derandomized, so the suite is the same on
every run; ``example1``, the paper's example 1 as shipped, is shared by every folder."""

import pytest
from hypothesis import settings

from armbox_gym.scene.library import load_scene
from armbox_gym.scene.model import Scene

settings.register_profile("armbox", derandomize=True, deadline=None)
settings.load_profile("armbox")


@pytest.fixture(scope="module")
def example1() -> Scene:
    """The shipped example1 scene (the paper's example search 1), loaded once per module."""
    return load_scene("example1")
