"""A scene as the named arrays and scalars the compiled kernels read (no pymunk here).

:func:`compile_scene` turns a :class:`~armbox_gym.scene.model.Scene` into a
:class:`CompiledScene`: its :class:`SceneArrays` (walls, fields, targets, gate, base) and its
:class:`SceneParams` (d_abort, speeds, radii, limits), both NamedTuples that numba takes as
they are, so that a kernel reads ``params.d_abort`` rather than a position in a list. The
helpers that build the arrays (:func:`wall_ends`, :func:`scene_field_tables`,
:func:`clearance_range`) are the ones the pymunk world
(:class:`~armbox_gym.sim.world.World`) builds its own with, so the compiled evaluator and its
pymunk reference start from the same numbers without a pymunk space in the compiled path.

Units: cm, rad, control steps.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from armbox_gym.core.avoid_kernels import avoid_mode
from armbox_gym.core.controller import FieldTables, SelfAvoidance, field_tables
from armbox_gym.core.kinematics import MAX_LINKS
from armbox_gym.core.types import FloatArray
from armbox_gym.core.wall_kernels import wall_boxes, wall_normals
from armbox_gym.scene.hardware import joint_limits_rad
from armbox_gym.scene.model import Field, Scene

__all__ = [
    "CompiledScene",
    "SceneArrays",
    "SceneParams",
    "SceneVariants",
    "clear_compiled",
    "VariantRow",
    "clearance_range",
    "compile_scene",
    "controller_row",
    "field_block",
    "fields_clearance_range",
    "scene_field_tables",
    "variant_rows",
    "wall_ends",
    "wall_field_tables",
]


def clearance_range(scene: Scene) -> float:
    """A world's default clearance query range: the largest field thickness + d_abort + 1, cm."""
    return fields_clearance_range([w.field for w in scene.walls], scene.d_abort)


def fields_clearance_range(fields: Sequence[Field], d_abort: float) -> float:
    """:func:`clearance_range` of walls with these fields (cm) in a scene with ``d_abort`` (cm)."""
    thick = max((f.thickness for f in fields), default=0.0)
    return float(thick + d_abort + 1.0)


def scene_field_tables(scene: Scene) -> FieldTables:
    """The walls' repelling fields in ``scene.walls`` order, as every world builds them."""
    return wall_field_tables([w.field for w in scene.walls])


def wall_field_tables(fields: Sequence[Field]) -> FieldTables:
    """:func:`scene_field_tables` of walls with these fields, in wall order."""
    return field_tables(
        thickness=[f.thickness for f in fields],
        strength=[f.strength for f in fields],
        angle=[math.radians(f.angle_deg) for f in fields],
        exponent=[f.exponent for f in fields],
    )


def field_block(tables: FieldTables) -> FloatArray:
    """(5, W+1) the tables as :attr:`SceneArrays.fields` stacks them."""
    f = tables
    return np.ascontiguousarray(
        np.vstack([f.thickness, f.strength, f.exponent, f.w_tangent, f.w_normal])
    )


def wall_ends(scene: Scene) -> tuple[FloatArray, FloatArray]:
    """(W, 2) first and second ends of the scene's walls, cm, C-contiguous and read-only.

    The world's own arrays; the compiled evaluator takes them from here without building a
    pymunk space.
    """
    ends = []
    for k in ("a", "b"):
        arr = np.ascontiguousarray(
            np.array([getattr(w, k) for w in scene.walls], dtype=np.float64).reshape(-1, 2)
        )
        arr.setflags(write=False)
        ends.append(arr)
    return ends[0], ends[1]


class SceneArrays(NamedTuple):
    """A scene's arrays, as the kernels read them.

    Attributes:
        wall_a: (W, 2) first ends of the walls, cm (``scene.walls`` order).
        wall_b: (W, 2) second ends, cm.
        wall_n: (W, 2) Chipmunk's segment normals
            (:func:`~armbox_gym.core.wall_kernels.wall_normals`).
        wall_t: (W, 2) unit tangents of the walls.
        boxes: (W, 4) the walls' bounding boxes (:func:`~armbox_gym.core.wall_kernels.wall_boxes`),
            for the culled kernels.
        fields: (5, W+1) the field tables (thickness, strength, exponent, w_tangent, w_normal)
            with the sentinel column, as :func:`~armbox_gym.core.controller.field_tables`.
        targets: (T, 2) the route's poles, then the target's subgoals, cm.
        gate: (5,) has-gate flag (1 or 0), then the gate frame ax, ay, nx, ny of
            :meth:`Scene.beyond_gate` (:attr:`Scene.gate_frame`).
        base: (2,) the arm's base, cm.
        joint_limits: (MAX_LINKS, 2) lower and upper limits of the reduced arm's joints by
            index from the base, rad (:func:`~armbox_gym.scene.hardware.joint_limits_rad`;
            -inf and inf past a per-joint list's pairs and without limits).
    """

    wall_a: FloatArray
    wall_b: FloatArray
    wall_n: FloatArray
    wall_t: FloatArray
    boxes: FloatArray
    fields: FloatArray
    targets: FloatArray
    gate: FloatArray
    base: FloatArray
    joint_limits: FloatArray


class SceneParams(NamedTuple):
    """A scene's scalars, as the kernels read them.

    Attributes:
        d_abort: crash distance of an obstacle-avoidance point or the end effector, cm.
        ee_speed: the end effector's commanded speed, cm per step.
        goal_radius: distance at which a target counts as reached, cm.
        max_steps: the scene's step limit, steps.
        link_radius: the links' radius, cm.
        wall_radius: the walls' radius, cm (0: thin walls, the world's default).
        max_joint_speed: joint speed above which a step is singular, rad per step.
        max_distance: the clearance query range (:func:`clearance_range`), cm.
        crossing_crashes: a link crossing a wall is a crash (``link_crossing = "crash"``).
        self_collision: two non-neighbour links touching or crossing end the trajectory
            (``self_collision = "crash"``, the default).
        joint_limits: a joint outside ``SceneArrays.joint_limits`` ends the trajectory (the
            scene gives ``joint_limits_deg``; off by default, so the check costs nothing).
        first_subgoal: index of the target path's first point in ``SceneArrays.targets``.
        wall_scale: the walls' largest absolute coordinate, cm (0 without walls), for the box
            culls' margin.
        self_thickness: the controller's self-avoidance thickness, cm (beyond the paper;
            ``self_avoidance``; 1 when off).
        self_strength: its strength, fraction of ``ee_speed`` (0: off, the paper's controller).
        self_exponent: its exponent (1 when off).
        avoid_mode: the extra obstacle-avoidance points (``avoid_points``, beyond the paper):
            0 none (the paper's), 1 joint 2, 2 joint 2 and the links' midpoints
            (:mod:`armbox_gym.core.avoid_kernels`).
    """

    d_abort: float
    ee_speed: float
    goal_radius: float
    max_steps: int
    link_radius: float
    wall_radius: float
    max_joint_speed: float
    max_distance: float
    crossing_crashes: bool
    self_collision: bool
    joint_limits: bool
    first_subgoal: int
    wall_scale: float
    self_thickness: float = 1.0
    self_strength: float = 0.0
    self_exponent: float = 1.0
    avoid_mode: int = 0


VariantRow = tuple[FloatArray, FloatArray, int, float, FloatArray]
"""One variant's row of :meth:`SceneVariants.stack`: fields (5, W+1), targets (T, 2, cm),
first_subgoal, max_distance (cm) and its controller switches (4,) (:func:`controller_row`)."""


def controller_row(self_avoidance: SelfAvoidance | None, avoid_points: str) -> FloatArray:
    """(4,) a scene's controller switches as :attr:`SceneVariants.controller` holds them.

    The self-avoidance field's thickness (cm), strength and exponent (1, 0, 1 when off) and
    the ``avoid_points`` mode, as :func:`compile_scene` writes them into
    :class:`SceneParams` (beyond the paper).
    """
    sa = self_avoidance
    if sa is None:
        return np.array([1.0, 0.0, 1.0, float(avoid_mode(avoid_points))])
    return np.array(
        [float(sa.thickness), float(sa.strength), float(sa.exponent), avoid_mode(avoid_points)],
        dtype=np.float64,
    )


class SceneVariants(NamedTuple):
    """S variants of one scene that differ only in their fields, route and controller switches.

    The walls, gate, base and every other scalar are the scene's (its :class:`SceneArrays`
    and :class:`SceneParams`); a variant replaces the field tables, the targets (its route's
    poles, then the target's subgoals), the two scalars that follow from them and the
    controller's switches (self-avoidance and extra avoidance points, beyond the paper), so
    that a batch of set-up trials runs in one compiled call
    (:func:`armbox_gym.sim.compiled.run_trajectories_variants`). Variant ``v`` of a scene is
    exactly the compiled scene of the scene with those fields, poles and switches
    (:func:`variant_rows` gives its rows).

    Attributes:
        fields: (S, 5, W+1) each variant's field tables (as :attr:`SceneArrays.fields`).
        targets: (S, T, 2) each variant's poles then subgoals, cm, zero-padded to the longest.
        n_targets: (S,) int64, the targets of each variant (rows of ``targets`` used).
        first_subgoal: (S,) int64, each variant's :attr:`SceneParams.first_subgoal`.
        max_distance: (S,) each variant's clearance query range (:func:`clearance_range`), cm.
        controller: (S, 4) each variant's :attr:`SceneParams.self_thickness` (cm),
            ``self_strength``, ``self_exponent`` and ``avoid_mode`` (a float holding the int),
            as :func:`controller_row` gives them.
    """

    fields: FloatArray
    targets: FloatArray
    n_targets: np.ndarray
    first_subgoal: np.ndarray
    max_distance: FloatArray
    controller: FloatArray

    @classmethod
    def stack(cls, rows: Sequence[VariantRow]) -> SceneVariants:
        """Variants from rows of (fields, targets, first_subgoal, max_distance, controller)."""
        if not rows:
            raise ValueError("scene variants need at least one variant")
        t_max = max(max(r[1].shape[0] for r in rows), 1)
        targets = np.zeros((len(rows), t_max, 2))
        for k, r in enumerate(rows):
            targets[k, : r[1].shape[0]] = r[1]
        return cls(
            fields=np.ascontiguousarray(np.stack([r[0] for r in rows]), dtype=np.float64),
            targets=targets,
            n_targets=np.array([r[1].shape[0] for r in rows], dtype=np.int64),
            first_subgoal=np.array([r[2] for r in rows], dtype=np.int64),
            max_distance=np.array([r[3] for r in rows], dtype=np.float64),
            controller=np.ascontiguousarray(np.stack([r[4] for r in rows]), dtype=np.float64),
        )


def variant_rows(cs: CompiledScene) -> VariantRow:
    """A compiled scene's row of :meth:`SceneVariants.stack`: fields, targets and scalars."""
    p = cs.params
    controller = np.array(
        [p.self_thickness, p.self_strength, p.self_exponent, float(p.avoid_mode)],
        dtype=np.float64,
    )
    return cs.arrays.fields, cs.arrays.targets, p.first_subgoal, p.max_distance, controller


@dataclass(frozen=True, eq=False)
class CompiledScene:
    """A scene as the kernels read it.

    Attributes:
        scene: the scene compiled.
        arrays: its arrays.
        params: its scalars.
        wall_names: how messages name each wall (as the task does).
    """

    scene: Scene
    arrays: SceneArrays
    params: SceneParams
    wall_names: tuple[str, ...]


_COMPILED: dict[tuple[int, str], CompiledScene] = {}


def compile_scene(scene: Scene) -> CompiledScene:
    """The scene's :class:`CompiledScene`, built once per scene object (cached).

    The arrays are the ones the pymunk world and the task build: the world's clearance range
    (largest field thickness + d_abort + 1 cm, thin walls) and field tables, the task's targets.
    """
    key = (id(scene), scene.source_hash)
    hit = _COMPILED.get(key)
    if hit is not None and hit.scene is scene:
        return hit
    # The world's own arrays, built by the functions the world builds them with (no pymunk
    # space here: a throwaway space freed by the garbage collector during another space's
    # query aborts Chipmunk).
    walls = scene.walls
    wall_a, wall_b = wall_ends(scene)
    fields = field_block(scene_field_tables(scene))
    gate = np.zeros(5)
    frame = scene.gate_frame
    if frame is not None:
        gate[0] = 1.0
        gate[1:] = frame
    boxes = np.empty((wall_a.shape[0], 4))
    wall_boxes(wall_a, wall_b, boxes)
    arrays = SceneArrays(
        wall_a=wall_a,
        wall_b=wall_b,
        wall_n=np.ascontiguousarray(wall_normals(wall_a, wall_b)),
        wall_t=np.ascontiguousarray(np.array([w.tangent for w in walls], float).reshape(-1, 2)),
        boxes=boxes,
        fields=fields,
        targets=np.ascontiguousarray(np.vstack([scene.route, scene.target.subgoals()]), float),
        gate=gate,
        base=np.array(scene.base, dtype=np.float64).reshape(2),
        joint_limits=_joint_limit_table(scene),
    )
    wall_scale = 0.0
    if wall_a.size:
        wall_scale = float(max(np.abs(wall_a).max(), np.abs(wall_b).max()))
    controller = controller_row(scene.self_avoidance, scene.avoid_points)
    params = SceneParams(
        d_abort=float(scene.d_abort),
        ee_speed=float(scene.ee_speed),
        goal_radius=float(scene.goal_radius),
        max_steps=int(scene.max_steps),
        link_radius=float(scene.link_radius),
        wall_radius=0.0,  # the world's default wall radius: thin walls
        max_joint_speed=float(scene.max_joint_speed),
        max_distance=clearance_range(scene),
        crossing_crashes=scene.link_crossing == "crash",
        self_collision=scene.self_collision == "crash",
        joint_limits=scene.hardware.joint_limits_deg is not None,
        first_subgoal=len(scene.route),
        wall_scale=wall_scale,
        self_thickness=float(controller[0]),
        self_strength=float(controller[1]),
        self_exponent=float(controller[2]),
        avoid_mode=int(controller[3]),
    )
    compiled = CompiledScene(
        scene=scene,
        arrays=arrays,
        params=params,
        wall_names=tuple(
            f"wall {i} ({scene.primitives[w.primitive].name})" for i, w in enumerate(walls)
        ),
    )
    if len(_COMPILED) >= 64:
        _COMPILED.clear()
    _COMPILED[key] = compiled
    return compiled


def _joint_limit_table(scene: Scene) -> FloatArray:
    """(MAX_LINKS, 2) the joints' limits by index from the base, rad (inf where none)."""
    table = np.empty((MAX_LINKS, 2))
    table[:, 0] = -math.inf
    table[:, 1] = math.inf
    pairs = scene.hardware.joint_limits_deg
    if pairs is not None:
        k = MAX_LINKS if len(pairs) == 1 else len(pairs)
        limits = joint_limits_rad(scene.hardware, k)
        assert limits is not None
        table[:k] = limits
    return table


def clear_compiled() -> None:
    """Forget the compiled scenes."""
    _COMPILED.clear()
