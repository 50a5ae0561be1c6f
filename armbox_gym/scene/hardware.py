"""What a scene says about the arm as it would be built (beyond the paper): optional keys.

The paper's arms are kinematic: links of any length, no mass, no clock. An engineer taking a
design to a prototype needs a few more facts, each an optional top-level key of a scene file,
each left out (and out of the scene's content hash) at its default, so scenes without them
keep their identity and their results:

| key | unit | default | meaning |
|---|---|---|---|
| ``min_link_length`` | cm | ``0`` (no rule) | a link is either removed (0) or at least this long |
| ``gravity`` | cm/s² | none | gravity in the arm's plane, ``[0, -981]`` for a vertical plane |
| ``link_mass_per_cm`` | kg/cm | ``0`` | mass of a link per cm of its length (uniform links) |
| ``payload_kg`` | kg | ``0`` | a point mass held at the end effector |
| ``dt_s`` | s | none | the control period: one control step lasts ``dt_s`` seconds |

The search obeys ``min_link_length`` (:func:`~armbox_gym.core.design_space.apply_move`);
the others feed what a designer takes away (:mod:`armbox_gym.core.takeaways`: speeds in deg/s,
static joint torques) and the URDF export (:mod:`armbox_gym.scene.urdf`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from armbox_gym.core.design_space import obeys_min_link_length
from armbox_gym.scene.validation import Checker

__all__ = [
    "HARDWARE_KEYS",
    "HARDWARE_UNITS",
    "Hardware",
    "check_design_built",
    "check_hardware",
    "read_hardware",
]

HARDWARE_KEYS = ("min_link_length", "gravity", "link_mass_per_cm", "payload_kg", "dt_s")
"""The optional top-level keys of :class:`Hardware`, in file order."""

HARDWARE_UNITS = {
    "min_link_length": "cm",
    "gravity": "cm/s^2",
    "link_mass_per_cm": "kg/cm",
    "payload_kg": "kg",
    "dt_s": "s",
}
"""The unit of each key (written beside it in a scene file)."""


@dataclass(frozen=True)
class Hardware:
    """The arm as built: the optional scene keys of this module (see its table).

    Attributes:
        min_link_length: every link either removed (0) or at least this long, cm (0: no rule).
        gravity: (gx, gy) gravity in the arm's plane, cm/s², or None (no gravity: no torques).
        link_mass_per_cm: mass per cm of link, kg/cm (uniform links).
        payload_kg: point mass at the end effector, kg.
        dt_s: the control period, s, or None (speeds then in deg per step only).
    """

    min_link_length: float = 0.0
    gravity: tuple[float, float] | None = None
    link_mass_per_cm: float = 0.0
    payload_kg: float = 0.0
    dt_s: float | None = None

    @property
    def has_loads(self) -> bool:
        """Whether static joint torques are defined: gravity given and some mass."""
        return self.gravity is not None and (self.link_mass_per_cm > 0 or self.payload_kg > 0)


def read_hardware(c: Checker, d: Mapping[str, Any]) -> Hardware:
    """The :class:`Hardware` of a scene document's top-level table ``d`` (keys optional).

    Raises:
        SceneError: naming the key, for a value of the wrong type or out of range.
    """
    return check_hardware(c, Hardware(**{k: d[k] for k in HARDWARE_KEYS if k in d}))


def check_hardware(c: Checker, h: Any) -> Hardware:
    """``h`` checked: every number finite, lengths and masses >= 0, the period > 0.

    Raises:
        SceneError: naming the key and the problem.
    """
    if not isinstance(h, Hardware):
        raise c.fail("hardware", f"expected a Hardware, got {type(h).__name__}")
    min_link = float(c.number(h.min_link_length, "min_link_length", minimum=0.0, strict=False))
    gravity = None
    if h.gravity is not None:
        g = c.point(h.gravity, "gravity")
        gravity = (float(g[0]), float(g[1]))
    mass = float(c.number(h.link_mass_per_cm, "link_mass_per_cm", minimum=0.0, strict=False))
    payload = float(c.number(h.payload_kg, "payload_kg", minimum=0.0, strict=False))
    dt = None if h.dt_s is None else float(c.number(h.dt_s, "dt_s", minimum=0.0, strict=True))
    return Hardware(min_link, gravity, mass, payload, dt)


def check_design_built(c: Checker, design: Sequence[float], hardware: Hardware) -> None:
    """The initial design obeys ``min_link_length``: each link removed (0) or that long.

    Raises:
        SceneError: naming ``initial_design``, the short links and the rule.
    """
    rule = hardware.min_link_length
    if not obeys_min_link_length(design, rule):
        short = ", ".join(f"{x:g}" for x in design if 0.0 < x < rule)
        raise c.fail(
            "initial_design",
            f"links of {short} cm are shorter than min_link_length = {rule:g} cm (a link is "
            "either removed, 0, or at least that long)",
        )
