"""What every module of :mod:`agents.rl` shares: the lazy import of the ``rl`` extra, errors."""

from __future__ import annotations

import importlib
from typing import Any

RL_MISSING = (
    "RL agents need the `rl` extra (stable-baselines3, sb3-contrib, torch): "
    "pip install 'armbox[rl]'"
)
"""The one-line install hint for a missing ``rl`` extra."""


class ConfigError(ValueError):
    """A bad agent configuration: unknown env id or algo, malformed file, unaccepted key."""


def require(module: str) -> Any:
    """Import a module of the ``rl`` extra, or raise ImportError with the install hint.

    Args:
        module: a dotted module name, e.g. ``"stable_baselines3.common.vec_env"``.

    Returns:
        The imported module.

    Raises:
        ImportError: naming the module and how to install the ``rl`` extra.
    """
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise ImportError(f"{RL_MISSING} (could not import {module!r}: {exc})") from exc
