"""The two scene keys of ``armbox setup``: where the base may go, and whether it was set up.

``base_region = [[x_min, y_min], [x_max, y_max]]`` (cm, optional)
    An axis-aligned rectangle the arm's base may be moved within, containing ``base``. When
    the scene's design cannot be set up from its base, ``armbox setup`` tries other bases in
    it (:mod:`agents.setup.fallback`); without it the base stays where it is. Beyond the paper,
    which fixes the base.
``setup_status = "unsolved: <reason>"`` (optional)
    Written by ``armbox setup`` into a scene it could not set up (the best attempt's start
    pose, fields and route, so ``armbox search`` can still run on it, and warns). A scene
    without the key is a plain scene (or a solved set-up). The only values: ``"solved"`` or a
    one-line text starting ``"unsolved"``.

Both keys are left out of the scene's content hash when absent, so every existing scene keeps
its identity. Units: cm.
"""

from __future__ import annotations

import dataclasses
from typing import Any, Protocol, TypeVar

import numpy as np

from armbox_gym.core.types import FloatArray
from armbox_gym.scene.validation import Checker, readonly


class _WithSetupKeys(Protocol):
    """What :func:`with_setup_keys` reads of a :class:`~armbox_gym.scene.model.Scene`.

    A protocol, so that this module, which ``model`` imports, does not import it back.
    """

    @property
    def base(self) -> FloatArray: ...  # noqa: D102

    @property
    def base_region(self) -> FloatArray | None: ...  # noqa: D102

    @property
    def setup_status(self) -> str: ...  # noqa: D102


_S = TypeVar("_S", bound=_WithSetupKeys)

__all__ = [
    "MAX_STATUS_CHARS",
    "check_base_region",
    "check_setup_status",
    "is_unsolved",
    "region_contains",
    "with_setup_keys",
]

MAX_STATUS_CHARS = 500
"""The longest ``setup_status``, characters (one line of a report)."""


def check_base_region(c: Checker, value: Any, base: FloatArray) -> FloatArray | None:
    """The ``base_region`` key: a (2, 2) read-only array ``[[x_min, y_min], [x_max, y_max]]``.

    Raises:
        SceneError: for anything but two points with ``x_min <= x_max`` and ``y_min <= y_max``
            (cm) whose rectangle contains ``base``, naming the key.
    """
    if value is None:
        return None
    if isinstance(value, np.ndarray):  # a scene's (from Scene.replace): checked as the file's
        value = value.tolist()
    pts = c.points(value, "base_region", min_count=2)
    if len(pts) != 2:
        raise c.fail("base_region", f"expected [[x_min, y_min], [x_max, y_max]], got {len(pts)}")
    lo, hi = pts
    if not (lo[0] <= hi[0] and lo[1] <= hi[1]):
        raise c.fail(
            "base_region",
            f"expected [[x_min, y_min], [x_max, y_max]] with min <= max, got {pts.tolist()}",
        )
    region = readonly(np.array(pts, dtype=float))
    if not region_contains(region, base):
        raise c.fail(
            "base_region",
            f"the rectangle {region.tolist()} cm does not contain the base "
            f"{np.asarray(base).tolist()} cm",
        )
    return region


def region_contains(region: FloatArray, point: FloatArray) -> bool:
    """Whether ``point`` (cm) lies in the closed rectangle ``region`` (2, 2)."""
    p = np.asarray(point, float)
    return bool(np.all(region[0] <= p) and np.all(p <= region[1]))


def check_setup_status(c: Checker, value: Any) -> str:
    """The ``setup_status`` key: ``""`` (absent), ``"solved"`` or ``"unsolved..."`` (one line).

    Raises:
        SceneError: for another text, a line break, or more than :data:`MAX_STATUS_CHARS`.
    """
    text = c.string(value, "setup_status")
    if "\n" in text or "\r" in text:
        raise c.fail("setup_status", "expected one line")
    if len(text) > MAX_STATUS_CHARS:
        raise c.fail("setup_status", f"at most {MAX_STATUS_CHARS} characters, got {len(text)}")
    if text and text != "solved" and not text.startswith("unsolved"):
        raise c.fail(
            "setup_status", f'expected "solved" or "unsolved: <reason>", got {text[:60]!r}'
        )
    return text


def is_unsolved(status: str) -> bool:
    """Whether a scene's ``setup_status`` marks it as a set-up that found no working setting."""
    return status.startswith("unsolved")


def with_setup_keys(c: Checker, built: _S, given: _WithSetupKeys) -> _S:
    """``built`` (a re-checked scene) with ``given``'s two keys, checked (:meth:`Scene.replace`).

    A rebuilt scene starts without them; ``base_region`` is checked against the built base.
    """
    region = check_base_region(c, given.base_region, built.base)
    status = check_setup_status(c, given.setup_status)
    if region is None and not status and built.base_region is None and not built.setup_status:
        return built
    return dataclasses.replace(  # type: ignore[type-var]  # _S is a Scene (a dataclass)
        built, base_region=region, setup_status=status, path=None, source_hash=""
    )
