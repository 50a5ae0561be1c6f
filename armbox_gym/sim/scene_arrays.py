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
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from armbox_gym.core.avoid_kernels import avoid_mode
from armbox_gym.core.controller import FieldTables, field_tables
from armbox_gym.core.types import FloatArray
from armbox_gym.core.wall_kernels import wall_boxes, wall_normals
from armbox_gym.scene.model import Scene

__all__ = [
    "CompiledScene",
    "SceneArrays",
    "SceneParams",
    "clear_compiled",
    "clearance_range",
    "compile_scene",
    "scene_field_tables",
    "wall_ends",
]


def clearance_range(scene: Scene) -> float:
    """A world's default clearance query range: the largest field thickness + d_abort + 1, cm."""
    thick = max((w.field.thickness for w in scene.walls), default=0.0)
    return float(thick + scene.d_abort + 1.0)


def scene_field_tables(scene: Scene) -> FieldTables:
    """The walls' repelling fields in ``scene.walls`` order, as every world builds them."""
    walls = scene.walls
    return field_tables(
        thickness=[w.field.thickness for w in walls],
        strength=[w.field.strength for w in walls],
        angle=[math.radians(w.field.angle_deg) for w in walls],
        exponent=[w.field.exponent for w in walls],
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
    first_subgoal: int
    wall_scale: float
    self_thickness: float = 1.0
    self_strength: float = 0.0
    self_exponent: float = 1.0
    avoid_mode: int = 0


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
    f = scene_field_tables(scene)
    fields = np.ascontiguousarray(
        np.vstack([f.thickness, f.strength, f.exponent, f.w_tangent, f.w_normal])
    )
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
    )
    wall_scale = 0.0
    if wall_a.size:
        wall_scale = float(max(np.abs(wall_a).max(), np.abs(wall_b).max()))
    sa = scene.self_avoidance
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
        first_subgoal=len(scene.route),
        wall_scale=wall_scale,
        self_thickness=1.0 if sa is None else float(sa.thickness),
        self_strength=0.0 if sa is None else float(sa.strength),
        self_exponent=1.0 if sa is None else float(sa.exponent),
        avoid_mode=avoid_mode(scene.avoid_points),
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


def clear_compiled() -> None:
    """Forget the compiled scenes."""
    _COMPILED.clear()
