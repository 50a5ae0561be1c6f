"""The installed versions of armbox and the packages its numbers depend on, collected once.

A search report (:mod:`agents.report.payload`), a trained agent's ``config.json``
(:mod:`agents.rl.training`) and an experiment's ``config.json`` (:mod:`experiments.common`)
each record the versions a result was made with; they all ask :func:`package_versions`.
"""

from __future__ import annotations

import platform
from collections.abc import Iterable
from importlib.metadata import PackageNotFoundError, version

__all__ = ["NUMERIC", "RL", "package_versions"]

NUMERIC = ("numpy", "numba", "pymunk", "gymnasium")
"""The packages an evaluation's numbers depend on."""

RL = ("stable-baselines3", "sb3-contrib", "torch")
"""The packages a trained agent's numbers depend on, beyond :data:`NUMERIC`."""


def package_versions(packages: Iterable[str], *, missing: str | None = None) -> dict[str, str]:
    """``{"python": ..., package: version, ...}`` as installed now.

    Args:
        packages: distribution names (``"armbox"`` included when wanted).
        missing: the value of a package that is not installed; ``None`` leaves it out.

    Returns:
        Python's version, then each package's in the order given.
    """
    out = {"python": platform.python_version()}
    for name in packages:
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            if missing is not None:
                out[name] = missing
    return out
