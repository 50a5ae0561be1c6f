"""The compiled variant of a setting's scene, without building the scene.

A set-up trial's scene (:meth:`agents.setup.space.SearchSpace.apply`) differs from the scene
set up only in its fields, its route's poles and the controller's switches (self-avoidance,
extra avoidance points; beyond the paper); the batched set-up
(:mod:`agents.setup.batch`) runs a whole batch of trials in one compiled call, each in its
variant of the scene (:class:`~armbox_gym.sim.scene_arrays.SceneVariants`). :class:`VariantRows`
gives a setting's variant directly: the route's part (targets, the reach it needs, how a report
names its targets) is built once per route through ``apply`` itself and cached, the fields'
part per setting as :func:`~armbox_gym.sim.scene_arrays.wall_field_tables` builds the
compiled scene's, after the re-check's one rule that changes a searched field (a primitive
holding the target repels at 90 degrees). A test pins a row to
:func:`~armbox_gym.sim.scene_arrays.compile_scene` of ``apply(setting)``, array for array.

Units: cm, rad.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from agents.setup.objective import target_names
from agents.setup.space import SearchSpace, Setting
from armbox_gym.core.controller import field_tables
from armbox_gym.core.types import FloatArray
from armbox_gym.scene.model import SceneError
from armbox_gym.sim.scene_arrays import VariantRow, compile_scene, controller_row, field_block

__all__ = ["Route", "VariantRows"]


@dataclass(frozen=True)
class Route:
    """The route's part of a trial's scene, shared by every setting with the same poles.

    Attributes:
        targets: (T, 2) the poles, then the target's subgoals, cm.
        poles: how many of the targets are poles.
        reach: the reach the task needs (:meth:`~armbox_gym.scene.model.Scene.reach_required`),
            cm.
        names: how a report names each target (:func:`~agents.setup.objective.target_names`).
    """

    targets: FloatArray
    poles: int
    reach: float
    names: tuple[str, ...]


class VariantRows:
    """Settings' rows of :meth:`~armbox_gym.sim.scene_arrays.SceneVariants.stack`.

    Args:
        space: the search space whose settings are turned into rows.
    """

    def __init__(self, space: SearchSpace) -> None:
        self.space = space
        self.scene = space.scene
        self.compiled = compile_scene(self.scene)
        self._routes: dict[bytes | None, Route | SceneError] = {}
        # each wall's primitive, in wall order (an attractor has no walls, so dropping the
        # scene's attractors for a planned route keeps the wall order)
        self.wall_primitive = [k for k, p in enumerate(self.scene.primitives) for _ in p.walls]
        walls = np.array(self.wall_primitive, dtype=np.int64)
        self._columns = [
            (k, np.flatnonzero(walls == k)) for k in dict.fromkeys(self.wall_primitive)
        ]
        self._wall_columns = np.concatenate(
            [cols for _, cols in self._columns] or [np.zeros(0, np.int64)]
        )
        self._wall_group = np.concatenate(
            [np.full(len(cols), g) for g, (_, cols) in enumerate(self._columns)]
            or [np.zeros(0, np.int64)]
        )
        # the sentinel column of field_tables (no wall near), the rest filled per setting
        self._template = field_block(field_tables([], [], [], []))
        self._template = np.repeat(self._template, len(walls) + 1, axis=1)
        self._weights: dict[float, tuple[float, float]] = {}
        self._controllers: dict[tuple[Any, str], FloatArray] = {}

    def route(self, setting: Setting) -> Route:
        """The route part of ``setting``'s scene (built once per route through ``apply``).

        Raises:
            SceneError: as :meth:`SearchSpace.apply` raises it for these poles.
        """
        key = None if setting.poles is None else np.asarray(setting.poles, float).tobytes()
        hit = self._routes.get(key)
        if hit is None:
            try:
                scene = self.space.apply(setting)
            except SceneError as exc:
                hit = exc
            else:
                cs = compile_scene(scene)
                if cs.arrays.wall_a.shape != self.compiled.arrays.wall_a.shape:
                    raise AssertionError("a setting's scene changed the walls")  # pragma: no cover
                hit = Route(
                    targets=cs.arrays.targets,
                    poles=int(cs.params.first_subgoal),
                    reach=float(scene.reach_required()),
                    names=tuple(target_names(scene)),
                )
            self._routes[key] = hit
        if isinstance(hit, SceneError):
            raise hit
        return hit

    def fields(self, setting: Setting) -> tuple[FloatArray, float]:
        """(5, W+1) the field tables of ``setting``'s scene and its clearance range, cm.

        Each wall gets its primitive's field as the scene's re-check
        (:func:`~armbox_gym.scene.recheck.checked_field`) gives it: the setting's, at 90
        degrees for a primitive holding the target (an attractor, which gets the defaults,
        has no walls); the search's values are in range, so the check changes nothing else.
        The tables are :func:`~armbox_gym.core.controller.field_tables`' (its sentinel
        column, its repelling weights, computed once per angle), every wall's column taken
        from its primitive's in one assignment.
        """
        prims = self.scene.primitives
        block = self._template.copy()
        thick = 0.0
        values = []
        for k, _ in self._columns:
            f = setting.primitive_fields[k]
            angle = 90.0 if prims[k].holds_target else float(f.angle_deg)
            w = self._weights.get(angle)
            if w is None:
                t = field_tables([1.0], [0.0], [math.radians(angle)], [1.0])
                w = self._weights[angle] = (float(t.w_tangent[0]), float(t.w_normal[0]))
            values.append((f.thickness, f.strength, f.exponent, w[0], w[1]))
            thick = max(thick, f.thickness)
        if values:  # every wall's column from its primitive's, in one assignment
            block[:, self._wall_columns] = np.array(values, dtype=np.float64).T[:, self._wall_group]
        return block, float(thick + self.scene.d_abort + 1.0)

    def controller(self, setting: Setting) -> FloatArray:
        """(4,) the controller switches of ``setting``'s scene (beyond the paper).

        Its self-avoidance and ``avoid_points`` as :meth:`SearchSpace.apply` sets them (the
        scene's where the setting keeps them), as
        :func:`~armbox_gym.sim.scene_arrays.controller_row` writes them.
        """
        sa = self.scene.self_avoidance if setting.keep_self_avoidance else setting.self_avoidance
        avoid = self.scene.avoid_points if setting.avoid_points is None else setting.avoid_points
        key = (sa, avoid)
        hit = self._controllers.get(key)
        if hit is None:
            hit = self._controllers[key] = controller_row(sa, avoid)
        return hit

    def row(self, setting: Setting) -> tuple[VariantRow, Route]:
        """``setting``'s row of :meth:`SceneVariants.stack` and its route.

        Raises:
            SceneError: as :meth:`SearchSpace.apply` raises it.
        """
        route = self.route(setting)
        block, distance = self.fields(setting)
        return (block, route.targets, route.poles, distance, self.controller(setting)), route
