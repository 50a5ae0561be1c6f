"""Test-wide settings: hypothesis runs derandomized, so the suite is the same on every run."""

from hypothesis import settings

settings.register_profile("armbox", derandomize=True, deadline=None)
settings.load_profile("armbox")
