r"""Scene and primitive names: display text only, checked on load.

A name is shown in pictures, tables, reports and messages; it never becomes part of a file
path (outputs are named after the scene *file*, see ``agents.cli.outputs``). So ``../../x``,
``/abs``, ``$\frac{1}{$`` or an emoji are all valid names, shown as plain text; what is
refused is what cannot be shown on one line: control characters (NUL, newline, tab, escape,
...), other unprintable characters, and names longer than :data:`NAME_LIMIT` characters.
"""

from __future__ import annotations

from typing import Any

from armbox_gym.scene.validation import Checker

__all__ = ["NAME_LIMIT", "check_name"]

NAME_LIMIT = 80
"""The longest name a scene file may give a scene or a primitive, in characters."""


def check_name(c: Checker, value: Any, where: str) -> str:
    """A name: a string of at most :data:`NAME_LIMIT` printable characters (may be empty).

    Args:
        c: the checker naming the file in errors.
        value: the value read from the file.
        where: the key (``name``, ``primitive[2].name``).

    Returns:
        The name, unchanged.

    Raises:
        SceneError: naming the file and the key, for a non-string, a name that is too long,
            or one with an unprintable character (named by its code point).
    """
    name = c.string(value, where)
    if len(name) > NAME_LIMIT:
        raise c.fail(where, f"a name has at most {NAME_LIMIT} characters, got {len(name)}")
    bad = next((ch for ch in name if not ch.isprintable()), None)
    if bad is not None:
        raise c.fail(
            where,
            f"a name must be printable text on one line; it holds U+{ord(bad):04X} "
            f"(a control or unprintable character) at position {name.index(bad)}",
        )
    return name
