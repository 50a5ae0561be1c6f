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
| ``joint_limits_deg`` | deg | none | ``[low, high]`` for every joint, or one pair per link |

**Joint limits** (:func:`joint_limits_rad`): the limits bound each joint's *relative* angle
θ_i as the kinematics define it (eq. 1: θ_1 from the x-axis at the base, θ_i from link i-1's
direction), unwrapped (a joint that turned 370° is at 370°, as a built joint with its cables
would be). One pair applies to every joint of every design. A list of pairs gives one pair per
link of the scene (``len(initial_design)`` of them) and applies **to the design's joints by
index from the base**: the k-th non-zero link's joint takes the k-th pair, so a design that
removed a link uses the first ``dof`` pairs (its base joint is still the first; a removed
link's joint merges into the next, :func:`~armbox_gym.core.kinematics.reduce_design`). A
design with more joints than pairs is refused (:func:`joint_limits_rad`); the search's added
link (:func:`~armbox_gym.scene.extend.extend_scene`) copies the last pair for its new joint.
A step after which a joint is outside ``[low, high]`` ends the test trajectory as
``joint_limit`` (a crash; the angle moves linearly during a step, so that is exactly "passed
its limit during the step"); a start pose outside them is refused.

The search obeys ``min_link_length`` (:func:`~armbox_gym.core.design_space.apply_move`);
the others feed what a designer takes away (:mod:`armbox_gym.core.takeaways`: speeds in deg/s,
static joint torques) and the URDF export (:mod:`armbox_gym.scene.urdf`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from armbox_gym.core.design_space import obeys_min_link_length
from armbox_gym.core.kinematics import MAX_LINKS, reduce_design
from armbox_gym.core.types import FloatArray
from armbox_gym.scene.validation import JOINT_LIMIT_BOUND_DEG, Checker

__all__ = [
    "HARDWARE_KEYS",
    "HARDWARE_UNITS",
    "Hardware",
    "check_design_built",
    "check_hardware",
    "check_joint_limits",
    "check_start_within_limits",
    "first_past_limit",
    "limit_deg",
    "joint_limits_rad",
    "read_hardware",
]

HARDWARE_KEYS = (
    "min_link_length",
    "gravity",
    "link_mass_per_cm",
    "payload_kg",
    "dt_s",
    "joint_limits_deg",
)
"""The optional top-level keys of :class:`Hardware`, in file order."""

HARDWARE_UNITS = {
    "min_link_length": "cm",
    "gravity": "cm/s^2",
    "link_mass_per_cm": "kg/cm",
    "payload_kg": "kg",
    "dt_s": "s",
    "joint_limits_deg": "deg",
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
        joint_limits_deg: ``(low, high)`` pairs of relative joint angles, deg: one pair for
            every joint, or one per link of the scene; None: no limits (the paper's arms).
    """

    min_link_length: float = 0.0
    gravity: tuple[float, float] | None = None
    link_mass_per_cm: float = 0.0
    payload_kg: float = 0.0
    dt_s: float | None = None
    joint_limits_deg: tuple[tuple[float, float], ...] | None = None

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
    limits = check_joint_limits(c, h.joint_limits_deg)
    return Hardware(min_link, gravity, mass, payload, dt, limits)


def check_joint_limits(c: Checker, value: Any) -> tuple[tuple[float, float], ...] | None:
    """The ``joint_limits_deg`` key: one ``[low, high]`` pair, or an array of pairs, deg.

    Each bound finite and within ±:data:`~armbox_gym.scene.validation.JOINT_LIMIT_BOUND_DEG`,
    ``low < high``; at most :data:`~armbox_gym.core.kinematics.MAX_LINKS` pairs (their count
    against the design: :func:`check_design_built`). A single pair ``[low, high]`` is stored as
    one pair (every joint).

    Raises:
        SceneError: naming ``joint_limits_deg`` (and the pair) and the problem.
    """
    key = "joint_limits_deg"
    if value is None:
        return None
    if not isinstance(value, list | tuple) or not value:
        raise c.fail(
            key, f"expected [low, high] or an array of [low, high] pairs (deg), got {value!r:.60}"
        )
    nested = isinstance(value[0], list | tuple)
    pairs = list(value) if nested else [value]
    if len(pairs) > MAX_LINKS:
        raise c.fail(key, f"at most {MAX_LINKS} pairs (one per link), got {len(pairs)}")
    out = []
    for i, pair in enumerate(pairs):
        where = f"{key}[{i}]" if nested else key
        if not isinstance(pair, list | tuple):
            raise c.fail(where, f"expected a pair [low, high] (deg), got {pair!r:.40}")
        xs = c.numbers(pair, where)
        if len(xs) != 2:
            raise c.fail(where, f"expected a pair [low, high] (deg), got {len(xs)} numbers")
        low, high = xs
        bound = JOINT_LIMIT_BOUND_DEG
        if not (-bound <= low and high <= bound):
            raise c.fail(where, f"limits must be within ±{bound:g} deg, got [{low:g}, {high:g}]")
        if not low < high:
            raise c.fail(where, f"need low < high, got [{low:g}, {high:g}] deg")
        out.append((float(low), float(high)))
    return tuple(out)


def joint_limits_rad(hardware: Hardware, dof: int) -> FloatArray | None:
    """(dof, 2) the lower and upper limits of a design's ``dof`` joints, rad, or None.

    The rule of the module's docstring: one pair for every joint, or pair k for the k-th joint
    from the base. The one conversion from the file's degrees, which the compiled evaluator
    and the pymunk reference both read.

    Raises:
        ValueError: for a design with more joints than the per-joint list has pairs.

    >>> joint_limits_rad(Hardware(joint_limits_deg=((-90.0, 180.0),)), 2).round(4).tolist()
    [[-1.5708, 3.1416], [-1.5708, 3.1416]]
    """
    pairs = hardware.joint_limits_deg
    if pairs is None:
        return None
    if len(pairs) == 1:
        pairs = pairs * dof
    elif dof > len(pairs):
        raise ValueError(
            f"the design has {dof} joints but joint_limits_deg gives {len(pairs)} pairs: give "
            "one pair per link of the scene, or a single [low, high] for every joint"
        )
    return np.array([[math.radians(lo), math.radians(hi)] for lo, hi in pairs[:dof]])


def check_design_built(c: Checker, design: Sequence[float], hardware: Hardware) -> None:
    """The initial design obeys ``min_link_length``, and per-joint limits count its links.

    Each link removed (0) or that long; a per-joint ``joint_limits_deg`` gives one pair per
    link of the design (a single pair applies to every joint).

    Raises:
        SceneError: naming ``initial_design`` (the short links and the rule) or
            ``joint_limits_deg`` (the counts).
    """
    limits = hardware.joint_limits_deg
    if limits is not None and len(limits) not in (1, len(design)):
        raise c.fail(
            "joint_limits_deg",
            f"{len(limits)} pairs for the initial design's {len(design)} links: give one "
            "[low, high] for every joint, or one pair per link",
        )
    rule = hardware.min_link_length
    if not obeys_min_link_length(design, rule):
        short = ", ".join(f"{x:g}" for x in design if 0.0 < x < rule)
        raise c.fail(
            "initial_design",
            f"links of {short} cm are shorter than min_link_length = {rule:g} cm (a link is "
            "either removed, 0, or at least that long)",
        )


def limit_deg(hardware: Hardware, joint: int, side: int) -> float:
    """The lower (``side`` 0) or upper (1) limit of the reduced arm's ``joint`` (0-based), deg.

    As the file gives it (for messages); raises ValueError without limits.
    """
    pairs = hardware.joint_limits_deg
    if pairs is None:
        raise ValueError("the scene has no joint_limits_deg")
    return pairs[0 if len(pairs) == 1 else joint][side]


def first_past_limit(limits: FloatArray, angles: FloatArray) -> tuple[int, int] | None:
    """The first joint outside its limits, as (0-based joint, 0 below / 1 above), or None.

    Args:
        limits: (n, 2) lower and upper limits, rad (:func:`joint_limits_rad`).
        angles: (n,) relative joint angles of the reduced arm, rad.
    """
    for k in range(len(angles)):
        if angles[k] < limits[k, 0]:
            return k, 0
        if angles[k] > limits[k, 1]:
            return k, 1
    return None


def check_start_within_limits(
    c: Checker, key: str, design: Sequence[float], angles: FloatArray, hardware: Hardware
) -> None:
    """The initial pose's joints within ``joint_limits_deg`` (the reduced arm's, by index).

    Raises:
        SceneError: naming ``key`` (the angles' key), the joint (1-based, of the reduced arm)
            and its angle and limits in degrees.
    """
    _, reduced = reduce_design(design, angles)
    limits = joint_limits_rad(hardware, reduced.size)
    if limits is None:
        return
    past = first_past_limit(limits, reduced)
    if past is not None:
        k, _ = past
        lo, hi = np.degrees(limits[k])
        raise c.fail(
            key,
            f"initial pose: joint {k + 1} is at {math.degrees(reduced[k]):.6g} deg, outside "
            f"joint_limits_deg [{lo:g}, {hi:g}]; change {key} or the limits",
        )
