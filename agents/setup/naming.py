"""How the set-up's report names things: trial parameters by primitive, outcomes in words.

The search's per-primitive parameters are stored under the primitive's index in the scene's
file order (``angle_3``, ``factor_3``: Optuna's names, stable for a resume). A user reads
them by the primitive's name instead: ``door.angle``, ``baffle.factor``. A name shared by two
primitives gets the kind and the kind's running number (``wall_2``, counted from 1 over the
primitives of that kind in file order) so no two parameters read alike.

Units: cm, degrees in the parameters.
"""

from __future__ import annotations

import re
from collections import Counter
from typing import Any

from armbox_gym.scene.model import Scene

__all__ = ["param_label", "primitive_labels", "readable_params"]

_PER_PRIMITIVE = re.compile(r"^(angle|factor)_(\d+)$")


def primitive_labels(scene: Scene) -> list[str]:
    """A label per primitive, in file order: its name, or ``kind_k`` where names repeat.

    >>> from armbox_gym.scene.library import load_scene
    >>> primitive_labels(load_scene("example1"))[:2]
    ['left wall opening', 'floor']
    """
    names = Counter(p.name for p in scene.primitives)
    seen: Counter[str] = Counter()
    out = []
    for p in scene.primitives:
        seen[p.kind] += 1
        out.append(p.name if names[p.name] == 1 else f"{p.kind}_{seen[p.kind]}")
    return out


def param_label(scene: Scene, key: str) -> str:
    """A trial parameter's name as the report prints it (``angle_3`` -> ``door.angle``)."""
    m = _PER_PRIMITIVE.match(key)
    if m is None:
        return key
    k = int(m.group(2))
    labels = primitive_labels(scene)
    if k >= len(labels):
        return key
    return f"{labels[k]}.{m.group(1)}"


def readable_params(scene: Scene, params: dict[str, Any]) -> list[tuple[str, Any]]:
    """``params`` as (label, value) pairs, the global ones first, then by primitive order."""
    rows = []
    for key, value in params.items():
        m = _PER_PRIMITIVE.match(key)
        order = (1, int(m.group(2)), m.group(1)) if m else (0, 0, key)
        rows.append((order, param_label(scene, key), value))
    return [(label, value) for _, label, value in sorted(rows, key=lambda r: r[0])]
