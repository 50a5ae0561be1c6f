"""Scenes: an enclosure built from simulation primitives, an arm's start, and a target workspace.

A scene is data (a TOML file in ``armbox_gym/scene/shipped/``); this module holds it in memory
and knows neither files, pymunk nor gymnasium: :mod:`armbox_gym.scene.toml_io` reads and
writes the files, and :mod:`armbox_gym.sim.world` builds the physics world from a
:class:`Scene`. Every scene is built by :func:`build_scene`, which runs the geometry checks of
:mod:`armbox_gym.scene.validation` and :mod:`armbox_gym.scene.clearance`, whether it comes
from a file or from :meth:`Scene.replace` (which does not check the initial pose).

Units: centimetres (cm) for every length and position, radians for angles held in memory.
Angles in files are in degrees where the key ends in ``_deg`` (``initial_angles_deg``,
``angle_deg``); ``initial_angles`` (radians) is accepted instead of ``initial_angles_deg``.

The parts (fields, walls, the primitives and their file format, the target) are in
:mod:`armbox_gym.scene.parts`. Reading, validating and writing files is
:mod:`armbox_gym.scene.toml_io`; it raises :class:`SceneError` naming the file, the key and the
problem (and :meth:`Scene.replace` the same errors, naming the modified scene).

Optional top-level keys, left out of :meth:`Scene.content_hash` at their defaults:
``link_crossing``, ``self_collision``, the controller's ``self_avoidance`` and ``avoid_points``
(beyond the paper, off by default), ``base_region`` and ``setup_status`` (the :class:`Scene`
attributes of those names; the last two :mod:`~armbox_gym.scene.setup_keys`'s), and the arm as
built (beyond the paper): ``min_link_length`` (cm), ``gravity`` (cm/s²), ``link_mass_per_cm``
(kg/cm), ``payload_kg`` (kg), ``dt_s`` (s) in :attr:`Scene.hardware`.
"""

from __future__ import annotations

import dataclasses
import hashlib
from collections.abc import Mapping, Sequence
from collections.abc import Set as AbstractSet
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from armbox_gym.core.controller import SelfAvoidance
from armbox_gym.core.types import Design, FloatArray
from armbox_gym.scene import clearance
from armbox_gym.scene.hardware import Hardware, check_design_built, check_hardware
from armbox_gym.scene.parts import (
    ArrayEq,
    Field,
    Primitive,
    PrimitiveSpec,
    Target,
    Wall,
    build_primitive,
    canonical,
)
from armbox_gym.scene.recheck import (
    checked_target,
    field_values,
    plain,
    refielded,
    respec,
    same_geometry,
)
from armbox_gym.scene.setup_keys import with_setup_keys
from armbox_gym.scene.validation import (
    KINDS,
    LINK_CROSSING_MODES,
    REPELLING_ANGLES_DEG,
    SCALAR_KEYS,
    SELF_COLLISION_MODES,
    Checker,
    SceneError,
    SceneWarning,
    check_angles,
    check_avoid_points,
    check_base_outside_target,
    check_field,
    check_lengths,
    check_link_crossing,
    check_reach,
    check_scalar,
    check_self_avoidance,
    check_self_collision,
    check_walls,
    gate_inward,
    primitive_segments,
    readonly,
)

__all__ = [
    "DEFAULT_MAX_JOINT_SPEED",
    "KINDS",
    "REPELLING_ANGLES_DEG",
    "Field",
    "Hardware",
    "Primitive",
    "PrimitiveSpec",
    "Scene",
    "SceneError",
    "SceneWarning",
    "Target",
    "Wall",
    "build_scene",
]


DEFAULT_MAX_JOINT_SPEED = 0.25
"""Default ``max_joint_speed``, rad per step: above it a joint velocity is "singular"; also the
``ArmBox-v0`` action scale, a power of two so that scaling an action by it and back is exact (the
baseline policy reproduces ``evaluate_design`` bit for bit)."""


@dataclass(frozen=True, eq=False)
class Scene(ArrayEq):
    """A validated scene; build one with ``armbox_gym.scene.library.load_scene``.

    Equality ignores ``path`` and ``source_hash``; equal scenes have equal ``source_hash``.

    Attributes:
        name: the scene's name.
        path: the file it was read from, or None.
        source_hash: sha256 hex digest of the scene's content (:meth:`content_hash`: every
            compared field, so independent of the file's comments and layout); the identity
            results are stored and cached under. Built with ``""``, it is computed.
        description: free text.
        base: (2,) arm base, cm (outside the enclosure).
        initial_angles: (n,) relative joint angles, rad.
        initial_design: n link lengths, cm.
        d_abort: d_ABORT, distance to the enclosure that counts as a crash, cm.
        ee_speed: V_e, end-effector speed, cm per step.
        goal_radius: a goal or subgoal is reached within this distance, cm.
        max_steps: step limit of a test trajectory.
        link_radius: half thickness of the links, cm.
        max_joint_speed: above it a commanded joint speed is "singular"; the ``ArmBox-v0``
            action scale, rad per step (:data:`DEFAULT_MAX_JOINT_SPEED`; optional in a file).
        primitives: the enclosure's primitives in file order.
        target: the target workspace.
        fields: the ``[fields]`` defaults.
        link_crossing: a link across a wall counts as ``"crash"`` (default) or ``"minor_hit"``.
        self_collision: ``"crash"`` (default: non-neighbour links touching end a trajectory,
            outcome ``self_collision``, beyond the paper) or ``"ignore"`` (the paper's model).
        hardware: the arm as built (:class:`~armbox_gym.scene.hardware.Hardware`).
        self_avoidance: links pushed apart (beyond the paper,
            :class:`~armbox_gym.core.controller.SelfAvoidance`), or None (default, the paper's).
        avoid_points: ``"paper"`` (default), ``"all_joints"`` or ``"midpoints"`` (beyond the
            paper, :mod:`armbox_gym.core.avoid_kernels`).
        base_region, setup_status: ``armbox setup``'s keys (:mod:`.setup_keys`), cm; or None, "".
            These seven are optional in a file and left out of :meth:`content_hash` at their
            defaults (``self_collision`` when ``"ignore"``: the model before the key existed).
    """

    name: str
    path: Path | None = field(compare=False)
    source_hash: str = field(compare=False)
    description: str
    base: FloatArray
    initial_angles: FloatArray
    initial_design: Design
    d_abort: float
    ee_speed: float
    goal_radius: float
    max_steps: int
    link_radius: float
    primitives: tuple[Primitive, ...]
    target: Target
    fields: Field
    max_joint_speed: float = DEFAULT_MAX_JOINT_SPEED
    link_crossing: str = LINK_CROSSING_MODES[0]
    hardware: Hardware = Hardware()
    self_collision: str = SELF_COLLISION_MODES[0]
    base_region: FloatArray | None = None
    setup_status: str = ""
    self_avoidance: SelfAvoidance | None = None
    avoid_points: str = "paper"

    @cached_property
    def walls(self) -> tuple[Wall, ...]:
        """All walls of all primitives, flat, in file order (the wall index used everywhere)."""
        return tuple(w for p in self.primitives for w in p.walls)

    @cached_property
    def route(self) -> FloatArray:
        """(p, 2) the enabled attractive poles in file order, cm."""
        poles = [p.pole for p in self.primitives if p.pole is not None]
        return readonly(np.reshape(poles, (-1, 2)))

    @cached_property
    def gate(self) -> FloatArray | None:
        """(2, 2) the opening's gate segment (t0 detection), or None without an opening."""
        for p in self.primitives:
            if p.gate is not None:
                return p.gate
        return None

    @property
    def total_length(self) -> float:
        """Total length of the initial design, cm."""
        return float(sum(self.initial_design))

    def reach_required(self) -> float:
        """The furthest distance from the base to a route pole or target-path point, cm.

        A design shorter than this cannot reach the task (a position singularity, sec. 3.1).
        """
        pts = np.vstack([self.route, self.target.path])
        return float(np.max(np.hypot(*(pts - self.base).T)))

    def beyond_gate(self, p: FloatArray | tuple[float, float]) -> bool:
        """Whether point p is strictly on the enclosure's side of the gate line (not the base's).

        The test trajectory's t0 is the first pose whose end effector is beyond the gate: it
        entered through the opening, or (for a design whose initial pose already reaches in)
        started inside. Always False without an opening.
        """
        frame = self.gate_frame
        if frame is None:
            return False
        ax, ay, nx, ny = frame
        return (float(p[0]) - ax) * nx + (float(p[1]) - ay) * ny > 0.0

    @cached_property
    def gate_frame(self) -> tuple[float, float, float, float] | None:
        """(ax, ay, nx, ny): a gate-line point (cm), its unit normal away from the base.

        The frame of :meth:`beyond_gate` (and of the compiled evaluator's); None without an
        opening.
        """
        gate = self.gate
        if gate is None:
            return None
        a, b = gate[0], gate[1]
        d = b - a
        normal = np.array([-d[1], d[0]]) / float(np.hypot(d[0], d[1]))
        if float(np.dot(self.base - a, normal)) > 0.0:
            normal = -normal
        return float(a[0]), float(a[1]), float(normal[0]), float(normal[1])

    def __post_init__(self) -> None:
        if not self.source_hash:
            object.__setattr__(self, "source_hash", self.content_hash())

    def content_hash(self) -> str:
        """sha256 hex digest of the scene's content: equal scenes, equal digests.

        Every compared field, a primitive by what it is given (its walls and pole follow), so
        a scene, the same scene after :meth:`replace` and the same scene read back from its
        written file share it. Deterministic across processes (floats as float64 bytes).
        """
        return hashlib.sha256(repr(canonical(self)).encode()).hexdigest()

    def replace(self, **changes: Any) -> Scene:
        """A modified, re-validated copy (``path=None``; ``source_hash`` of its content).

        The changed scene passes the loader's checks (value types and ranges, walls, gate,
        base, reach, a clear target) except the initial pose's (experiments try poses), its
        walls, poles and gate are rebuilt from the primitives' ``spec`` and ``field``, and a
        holds-target primitive keeps 90 degrees. No file is written or read.

        Raises:
            SceneError: if the changed scene is invalid, naming ``"<name> (modified)"`` and the
                key.
            TypeError: for a name that is not a field of :class:`Scene`.
        """
        changed = dataclasses.replace(self, **changes)
        c = Checker(f"{self.name} (modified)")
        if "base" in changes or not same_geometry(self.primitives, changed.primitives):
            return with_setup_keys(c, rechecked(changed, c), changed)
        return with_setup_keys(c, _rechecked_values(changed, c, changes.keys()), changed)

    def with_field(self, primitive: int, **changes: float) -> Scene:
        """A copy with one primitive's field changed (e.g. a tuned ``strength``)."""
        prims = list(self.primitives)
        prims[primitive] = dataclasses.replace(
            prims[primitive], field=dataclasses.replace(prims[primitive].field, **changes)
        )
        return self.replace(primitives=tuple(prims))


def build_scene(
    c: Checker,
    *,
    name: str,
    description: str,
    base: FloatArray,
    initial_angles: FloatArray,
    initial_design: Design,
    scalars: Mapping[str, float | int],
    fields: Field,
    primitives: Sequence[PrimitiveSpec],
    target: Target,
    path: Path | None = None,
    source_hash: str = "",
    check_start: bool = True,
    angles_key: str = "initial_angles",
    link_crossing: str = LINK_CROSSING_MODES[0],
    hardware: Hardware = Hardware(),  # noqa: B008 (frozen, so safe to share)
    self_collision: str = SELF_COLLISION_MODES[0],
    self_avoidance: SelfAvoidance | None = None,
    avoid_points: str = "paper",
) -> Scene:
    """Build a :class:`Scene` from checked values, running the scene's geometry checks.

    The checks: at most one opening; no zero-length wall, no two walls crossing or
    overlapping; the base outside (beyond the opening's gate line, not in the target region);
    every pole and target-path point within the initial design's reach; the target path clear
    of the walls and of a ledge's shelf, no path point or subgoal within ``d_abort`` of a wall
    (:func:`~armbox_gym.scene.clearance.check_target_clear`); and, if ``check_start``, the
    initial pose clear (:func:`~armbox_gym.scene.clearance.check_initial_pose`: no link on a
    wall, no point within ``d_abort``, joints within their limits). An opening's omitted
    pole lies ``pole_depth`` cm (default a quarter of the gap) inside the gap's midpoint.

    Args:
        c: the checker naming the source in errors.
        name: the scene's name.
        description: free text.
        base: (2,) arm base, cm.
        initial_angles: (n,) relative joint angles, rad.
        initial_design: n link lengths, cm (checked).
        scalars: the :data:`SCALAR_KEYS` values (checked).
        fields: the ``[fields]`` defaults.
        primitives: the primitives in file order.
        target: the target workspace.
        path: the file the scene came from, if any.
        source_hash: the identity to record; ``""`` for :meth:`Scene.content_hash`.
        check_start: whether to check the initial pose. A file's is; :meth:`Scene.replace`
            does not (experiments try poses, and the test trajectory reports their crash).
        angles_key: the initial angles' key in the file, for the pose's message.
        link_crossing: what a link crossing a wall counts as (checked by the caller).
        hardware: the arm as built (checked by the caller); the initial design must obey its
            ``min_link_length``.
        self_collision: ``"crash"`` (a checked start pose has no links touching) or ``"ignore"``.
        self_avoidance: the controller's self-avoidance or None (checked by the caller).
        avoid_points: its obstacle-avoidance points (checked by the caller).

    Raises:
        SceneError: naming the key and the problem.
    """
    openings = [i for i, p in enumerate(primitives) if p.kind == "opening"]
    if len(openings) > 1:
        raise c.fail(f"primitive[{openings[1]}]", "a scene has at most one opening")
    segs = [primitive_segments(c, p.kind, p.geometry, i) for i, p in enumerate(primitives)]
    check_walls(c, segs, [p.name for p in primitives])
    gate: FloatArray | None = None
    inward: FloatArray | None = None
    if openings:
        k = openings[0]
        gate, inward = gate_inward(c, k, primitives[k].geometry, segs, base)
    built = tuple(build_primitive(p, i, segs[i], gate, inward) for i, p in enumerate(primitives))
    check_base_outside_target(c, base, target.region)
    poles = [(i, p.pole) for i, p in enumerate(built) if p.pole is not None]
    check_reach(c, poles, target.path, base, initial_design)
    check_design_built(c, initial_design, hardware)
    obs = clearance.obstacles([p.kind for p in primitives], segs, [p.name for p in primitives])
    d_abort = float(scalars["d_abort"])
    if check_start:
        clearance.check_initial_pose(
            c, angles_key, base, initial_design, initial_angles, obs, d_abort, hardware,
            float(scalars["link_radius"]) if self_collision == SELF_COLLISION_MODES[0] else None,
        )  # fmt: skip
    clearance.check_target_clear(c, target, obs, d_abort)
    return Scene(
        name=name,
        path=path,
        source_hash=source_hash,
        description=description,
        base=base,
        initial_angles=initial_angles,
        initial_design=tuple(initial_design),
        d_abort=float(scalars["d_abort"]),
        ee_speed=float(scalars["ee_speed"]),
        goal_radius=float(scalars["goal_radius"]),
        max_steps=int(scalars["max_steps"]),
        link_radius=float(scalars["link_radius"]),
        max_joint_speed=float(scalars["max_joint_speed"]),
        primitives=built,
        target=target,
        fields=fields,
        link_crossing=link_crossing,
        hardware=hardware,
        self_collision=self_collision,
        self_avoidance=self_avoidance,
        avoid_points=avoid_points,
    )


def rechecked(s: Scene, c: Checker) -> Scene:
    """``s`` checked like a file's content and rebuilt (the body of :meth:`Scene.replace`)."""
    name = c.string(s.name, "name")
    description = c.string(s.description, "description")
    base = c.point(plain(s.base), "base")
    design = check_lengths(c, plain(s.initial_design), "initial_design")
    angles = check_angles(c, plain(s.initial_angles), "initial_angles", len(design))
    scalars = {k: check_scalar(c, k, plain(getattr(s, k))) for k in SCALAR_KEYS}
    if not isinstance(s.fields, Field):
        raise c.fail("fields", f"expected a Field, got {type(s.fields).__name__}")
    defaults = Field(**check_field(c, field_values(s.fields), "fields", None))
    if not isinstance(s.primitives, tuple | list) or not s.primitives:
        raise c.fail("primitive", "expected a non-empty array of [[primitive]] tables")
    prims = [respec(c, p, i, defaults) for i, p in enumerate(s.primitives)]
    target = checked_target(c, s.target)
    return build_scene(
        c,
        name=name,
        description=description,
        base=base,
        initial_angles=readonly(angles),
        initial_design=design,
        scalars=scalars,
        fields=defaults,
        primitives=prims,
        target=target,
        check_start=False,
        link_crossing=check_link_crossing(c, s.link_crossing),
        hardware=check_hardware(c, s.hardware),
        self_collision=check_self_collision(c, s.self_collision),
        self_avoidance=check_self_avoidance(c, s.self_avoidance),
        avoid_points=check_avoid_points(c, s.avoid_points),
    )


def _rechecked_values(s: Scene, c: Checker, changed: AbstractSet[str]) -> Scene:
    """``s`` with only its ``changed`` values re-checked (the base and geometry unchanged).

    The same checks :func:`rechecked` runs for those values, so the same scene; the wall
    segments, poles and gate are kept, the walls given their primitive's (checked) field.
    """
    new: dict[str, Any] = {"path": None, "source_hash": ""}
    if changed & {"fields", "primitives"}:
        if not isinstance(s.fields, Field):
            raise c.fail("fields", f"expected a Field, got {type(s.fields).__name__}")
        defaults = new["fields"] = Field(**check_field(c, field_values(s.fields), "fields", None))
        new["primitives"] = tuple(refielded(c, p, i, defaults) for i, p in enumerate(s.primitives))
    for key in changed:
        if key == "name":
            new[key] = c.string(s.name, "name")
        elif key == "description":
            new[key] = c.string(s.description, "description")
        elif key in SCALAR_KEYS:
            new[key] = check_scalar(c, key, plain(getattr(s, key)))
        elif key == "target":
            new[key] = checked_target(c, s.target)
        elif key == "link_crossing":
            new[key] = check_link_crossing(c, s.link_crossing)
        elif key == "hardware":
            new[key] = check_hardware(c, s.hardware)
        elif key == "self_collision":
            new[key] = check_self_collision(c, s.self_collision)
        elif key == "self_avoidance":
            new[key] = check_self_avoidance(c, s.self_avoidance)
        elif key == "avoid_points":
            new[key] = check_avoid_points(c, s.avoid_points)
    design = s.initial_design
    if "initial_design" in changed:
        design = new["initial_design"] = check_lengths(c, plain(design), "initial_design")
    if changed & {"initial_design", "initial_angles"}:
        angles = check_angles(c, plain(s.initial_angles), "initial_angles", len(design))
        new["initial_angles"] = readonly(angles)
    target = new.get("target", s.target)
    if "target" in changed:
        check_base_outside_target(c, s.base, target.region)
    if changed & {"initial_design", "hardware"}:
        check_design_built(c, design, new.get("hardware", s.hardware))
    if changed & {"initial_design", "target"}:
        poles = [(i, p.pole) for i, p in enumerate(s.primitives) if p.pole is not None]
        check_reach(c, poles, target.path, s.base, design)
    if changed & {"target", "d_abort"}:
        segments = [[(w.a, w.b) for w in p.walls] for p in s.primitives]
        obs = clearance.obstacles(
            [p.kind for p in s.primitives], segments, [p.name for p in s.primitives]
        )
        clearance.check_target_clear(c, target, obs, float(new.get("d_abort", s.d_abort)))
    return dataclasses.replace(s, **new)
