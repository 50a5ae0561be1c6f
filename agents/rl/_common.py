"""What both halves of :mod:`agents.rl` share: the lazy import of the ``rl`` extra."""

from __future__ import annotations

from typing import Any

RL_MISSING = (
    "RL agents need the `rl` extra (stable-baselines3, sb3-contrib, torch): "
    "pip install 'armbox[rl]'"
)


def _require(module: str) -> Any:
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise ImportError(f"{RL_MISSING} (could not import {module!r}: {exc})") from exc
