"""What every ``armbox`` command shares: the error type, the parser class, argument types.

Every error a user can cause prints one clear ``armbox: error:`` line on stderr and exits with
status 2 (:class:`CliError`). Argument types check through the library's own checks:
:func:`armbox_gym.core.kinematics.validate_lengths` for designs and
:func:`armbox_gym.core.metrics.score_weights` for eq. (25) weights.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import re
import sys
from collections.abc import Callable
from typing import NoReturn

from armbox_gym.core.kinematics import validate_lengths
from armbox_gym.core.metrics import SCORE_COLUMNS, score_weights
from armbox_gym.scene.hardware import check_start_within_limits
from armbox_gym.scene.library import list_scenes, load_scene
from armbox_gym.scene.model import Scene, SceneError
from armbox_gym.scene.setup_keys import is_unsolved
from armbox_gym.scene.validation import Checker

__all__ = [
    "DESIGN_FORMAT",
    "CliError",
    "Parser",
    "cap_workers",
    "check_design",
    "design_arg",
    "int_at_least",
    "load_scene_arg",
    "with_joint_limits",
    "nonnegative_int",
    "one_line",
    "positive_int",
    "weights_arg",
]


class CliError(Exception):
    """A user error: printed as one line, exit status 2."""


class Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one ``armbox: error:`` line, like the rest.

    argparse's default prints the usage block and ``PROG: error: ...`` and exits; here the error
    becomes a :class:`CliError`, so ``main`` prints it as one line and returns 2.
    """

    def error(self, message: str) -> NoReturn:
        """Raise the usage error as a :class:`CliError` naming the command's ``--help``."""
        sub = self.prog.removeprefix("armbox").strip()
        where = f" (see armbox {sub + ' ' if sub else ''}--help)"
        raise CliError(" ".join(message.split()) + where)


def one_line(exc: BaseException) -> str:
    """An exception's message on one line."""
    return " ".join(str(exc).split())


DESIGN_FORMAT = "link lengths in cm separated by commas or spaces, like 100,110,75,60,50"
"""What ``--design`` takes (its help and its error message say the same)."""


def design_arg(text: str) -> tuple[float, ...]:
    """Parse a design, checked by ``validate_lengths``: lengths in cm, commas and/or spaces.

    ``"100,110,75"``, ``"100 110 75"`` and ``"100, 110, 75"`` are the same design; anything
    that is not numbers between commas or spaces is refused with the expected format.

    >>> design_arg("100, 110 75")
    (100.0, 110.0, 75.0)
    """
    values: list[float] = []
    for token in re.split(r"[\s,]+", text.strip()):
        if token == "":
            continue  # leading/trailing separators
        try:
            values.append(float(token))
        except ValueError:
            values = []
            break
    if not values:
        raise argparse.ArgumentTypeError(f"expected {DESIGN_FORMAT}; got {text!r}")
    design = tuple(values)
    try:
        validate_lengths(design, name="design")
    except ValueError as exc:
        raise argparse.ArgumentTypeError(
            f"{exc}; a design's lengths must be finite and >= 0 cm, at least one non-zero"
        ) from None
    return design


def weights_arg(text: str) -> dict[str, float]:
    """Parse ``"dof=2,coar=1"`` into eq. (25) weights, checked by ``score_weights``."""
    given: dict[str, float] = {}
    for item in filter(None, text.split(",")):
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep:
            raise argparse.ArgumentTypeError(
                f"weights are name=value pairs with names from {', '.join(SCORE_COLUMNS)}; "
                f"got {item!r}"
            )
        try:
            given[key] = float(value)
        except ValueError:
            raise argparse.ArgumentTypeError(f"weight {key!r} must be a number") from None
    try:
        return score_weights(given)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"{text!r}: {exc}") from None


def int_at_least(minimum: int) -> Callable[[str], int]:
    """An argparse type: a whole number >= ``minimum``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"expected a number >= {minimum}, got {value}")
        return value

    return parse


positive_int = int_at_least(1)
"""An argparse type: a whole number >= 1."""
nonnegative_int = int_at_least(0)
"""An argparse type: a whole number >= 0."""


def load_scene_arg(
    scene_arg: str, *, check_start: bool = True, warn_unsolved: bool = True
) -> Scene:
    """The scene a command names (a shipped name or a file), or a one-line :class:`CliError`.

    ``check_start=False``: the initial pose is not checked (``armbox setup`` searches it). A
    scene ``armbox setup`` wrote as unsolved (its ``setup_status``) gets a one-line warning on
    stderr unless ``warn_unsolved=False``.
    """
    try:
        scene = load_scene(scene_arg, check_start=check_start)
        if warn_unsolved and is_unsolved(scene.setup_status):
            print(
                f"armbox: warning: {scene_arg} is a set-up that found no working setting "
                f"({scene.setup_status}); its start pose, fields and route are the best "
                "attempt's, so few designs may succeed in it",
                file=sys.stderr,
            )
        return scene
    except SceneError as exc:
        raise CliError(str(exc)) from None
    except (FileNotFoundError, KeyError, ValueError) as exc:
        raise CliError(
            f"unknown scene {scene_arg!r} ({exc}); shipped scenes: {', '.join(list_scenes())}"
        ) from None


def with_joint_limits(scene: Scene, pair: list[float] | None) -> Scene:
    """``scene`` with ``--joint-limits-deg LOW HIGH`` (one pair for every joint), if given.

    The scene's ``joint_limits_deg`` replaced (a new content hash: the run's identity), its
    start pose checked against the limits.

    Raises:
        CliError: for bad limits or a start pose outside them, in one line.
    """
    if pair is None:
        return scene
    try:
        hardware = dataclasses.replace(
            scene.hardware, joint_limits_deg=((float(pair[0]), float(pair[1])),)
        )
        out = scene.replace(hardware=hardware)
        check_start_within_limits(
            Checker(f"{scene.name} with --joint-limits-deg"), "initial_angles",
            out.initial_design, out.initial_angles, out.hardware,
        )  # fmt: skip
    except SceneError as exc:
        raise CliError(str(exc).replace("joint_limits_deg", "--joint-limits-deg")) from None
    return out


def check_design(scene: Scene, design: tuple[float, ...] | None) -> tuple[float, ...]:
    """The design a command runs: ``design`` if it fits the scene, else the scene's initial one.

    Raises:
        CliError: if the design's number of links is not the scene's.
    """
    if design is None:
        return tuple(scene.initial_design)
    if len(design) != len(scene.initial_design):
        raise CliError(
            f"scene {scene.name!r} has {len(scene.initial_design)} links; "
            f"the design has {len(design)}"
        )
    return design


def cap_workers(workers: int, *, cpus: int | None = None) -> int:
    """``--workers`` at most the CPU count (``os.cpu_count()``), saying so on stderr when capped.

    More worker processes than CPUs only add memory (about 150 MB each) and switching: 30
    workers on 2 cores ran 7 times slower than 2.
    """
    cpus = cpus if cpus is not None else (os.cpu_count() or 1)
    if workers <= cpus:
        return workers
    print(f"armbox: --workers {workers} capped at {cpus}, the number of CPUs", file=sys.stderr)
    return cpus
