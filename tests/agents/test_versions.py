"""agents.versions: one place that reads the installed versions."""

from __future__ import annotations

import platform
from importlib.metadata import version

from agents.versions import NUMERIC, package_versions


def test_versions_are_the_installed_ones_in_order() -> None:
    found = package_versions(NUMERIC)
    assert list(found) == ["python", *NUMERIC]
    assert found["python"] == platform.python_version()
    assert found["numpy"] == version("numpy")


def test_a_missing_package_is_left_out_or_named() -> None:
    ghost = "no-such-distribution-armbox-test"
    assert ghost not in package_versions([ghost])
    assert package_versions([ghost], missing="not installed")[ghost] == "not installed"
