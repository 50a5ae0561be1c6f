"""Re-checking a changed scene's parts as if they were read from a file (for ``Scene.replace``).

:meth:`~armbox_gym.scene.model.Scene.replace` takes parts (:class:`~.parts.Primitive`,
:class:`~.parts.Field`, :class:`~.parts.Target`) that may have been changed by hand; these
functions run on them the checks of :mod:`armbox_gym.scene.validation` that a file's tables
pass, with the same messages. Units: centimetres, degrees for repelling angles.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from typing import Any

import numpy as np

from armbox_gym.core.types import FloatArray
from armbox_gym.scene.parts import Field, Primitive, PrimitiveSpec, Target, array_key
from armbox_gym.scene.validation import (
    FIELD_KEYS,
    Checker,
    check_field,
    check_geometry,
    check_kind,
)

__all__ = [
    "checked_field",
    "checked_target",
    "field_values",
    "plain",
    "refielded",
    "respec",
    "same_geometry",
]


def plain(value: Any) -> Any:
    """Arrays and NumPy scalars as the Python lists and numbers a file would hold."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, list | tuple):
        return [plain(v) for v in value]
    return value


def same_geometry(old: Sequence[Primitive], new: Any) -> bool:
    """Whether ``new`` are primitives of the same kinds, names and specs as ``old``.

    Then their walls, poles and gate are the old ones (only their fields may differ).
    """
    return (
        isinstance(new, tuple | list)
        and len(new) == len(old)
        and all(
            isinstance(q, Primitive)
            and (q.kind, q.name, q.holds_target) == (p.kind, p.name, p.holds_target)
            and array_key(q.spec) == array_key(p.spec)
            for p, q in zip(old, new, strict=True)
        )
    )


def checked_target(c: Checker, target: Any) -> Target:
    """A :class:`Target` re-checked like a ``[target]`` table (path, region, spacing)."""
    if not isinstance(target, Target):
        raise c.fail("target", f"expected a Target, got {type(target).__name__}")
    return Target(
        c.points(plain(target.path), "target.path", min_count=1),
        c.points(plain(target.region), "target.region", min_count=3),
        c.number(plain(target.spacing), "target.spacing", minimum=0.0, strict=True),
    )


def field_values(f: Field) -> dict[str, Any]:
    """A field's :data:`~armbox_gym.scene.validation.FIELD_KEYS` values as plain numbers."""
    return {k: plain(getattr(f, k)) for k in FIELD_KEYS}


def refielded(c: Checker, p: Primitive, i: int, defaults: Field) -> Primitive:
    """Primitive ``p`` with its field re-checked (as :func:`respec`) and given to its walls."""
    fld = checked_field(c, p, f"primitive[{i}]", defaults)
    walls = tuple(dataclasses.replace(w, field=fld) for w in p.walls)
    return dataclasses.replace(p, field=fld, walls=walls)


def checked_field(c: Checker, p: Primitive, where: str, defaults: Field) -> Field:
    """A primitive's field checked as in a file.

    An attractor's is the defaults, a holds-target primitive's angle is 90 degrees.
    """
    own = field_values(p.field) if p.kind != "attractor" else {}
    if p.holds_target:
        own.pop("angle_deg", None)
    fld = Field(**check_field(c, own, where, defaults))
    if p.holds_target:
        fld = dataclasses.replace(fld, angle_deg=90.0)
    return fld


def respec(c: Checker, p: Any, i: int, defaults: Field) -> PrimitiveSpec:
    """A :class:`Primitive`'s spec re-checked like a ``[[primitive]]`` table.

    As in a file, an attractor has no field of its own (it gets the defaults) and a primitive
    holding the target has a repelling angle of 90 degrees.
    """
    where = f"primitive[{i}]"
    if not isinstance(p, Primitive):
        raise c.fail(where, f"expected a Primitive, got {type(p).__name__}")
    kind = check_kind(c, p.kind, where)
    name = c.string(p.name, f"{where}.name")
    holds = c.boolean(p.holds_target, f"{where}.holds_target")
    fld = checked_field(c, p, where, defaults)
    spec = {k: plain(v) for k, v in p.spec}
    geo = check_geometry(c, kind, spec, where)
    pole: FloatArray | bool | None = None
    if "pole" in spec:
        pole = False if spec["pole"] is False else c.point(spec["pole"], f"{where}.pole")
    if kind == "attractor" and not isinstance(pole, np.ndarray):
        raise c.fail(f"{where}.pole", "an attractor needs a pole [x, y]")
    return PrimitiveSpec(kind, name, geo, fld, holds, pole)
