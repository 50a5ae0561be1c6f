"""The fitted parameters of example1 and unibody, and the scenes they build."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from armbox_gym.scene.library import load_scene
from armbox_gym.scene.model import Scene


@dataclass(frozen=True)
class Param:
    """One fitted parameter: a float range, or a choice."""

    name: str
    low: float = 0.0
    high: float = 1.0
    choices: tuple[Any, ...] = ()
    doc: str = ""

    def suggest(self, trial: Any) -> Any:
        """Ask an Optuna trial for this parameter."""
        if self.choices:
            return trial.suggest_categorical(self.name, list(self.choices))
        return trial.suggest_float(self.name, self.low, self.high)


ANGLES = (-90.0, -45.0, 0.0, 45.0, 90.0)
SPEEDS = (0.0625, 0.125, 0.25, 0.5)
"""unibody's joint-speed limits, rad per step: powers of two, so that ``ArmBox-v0``'s action
scaling stays exact and its baseline policy reproduces ``evaluate_design`` bit for bit.
example1's limit is continuous (0.09-0.25): there it is a knife edge (at 0.125 the fitted
start is singular, at 0.25 the search tests 9,882 designs), so example1_fitted gives that up.
"""

EXAMPLE1_SPACE: tuple[Param, ...] = (
    Param("width", 225.0, 275.0, doc="box width, cm (250 in example1)"),
    Param("height", 180.0, 220.0, doc="box height, cm (200)"),
    Param("gap", 75.0, 125.0, doc="opening height, cm (110)"),
    Param("pole_depth", 10.0, 40.0, doc="opening pole inside the gap, cm (25)"),
    Param("ledge_y", 95.0, 125.0, doc="ledge height, cm (110)"),
    Param("ledge_depth", 35.0, 65.0, doc="ledge depth, cm (50)"),
    Param("shelf", 3.0, 12.0, doc="ledge thickness, cm (6)"),
    Param("pole_x", 80.0, 140.0, doc="floor pole x, cm (110)"),
    Param("pole_y", 80.0, 140.0, doc="floor pole y, cm (110)"),
    Param("thickness", 18.0, 40.0, doc="field thickness t_j, cm (30)"),
    Param("strength", 0.2, 0.9, doc="field strength V_j (0.5)"),
    Param("exponent", 1.0, 3.0, doc="field exponent E (2)"),
    Param("angle_opening", choices=ANGLES, doc="opening's repelling angle, deg (90)"),
    Param("angle_floor", choices=ANGLES, doc="floor's repelling angle, deg (90)"),
    Param("angle_right", choices=ANGLES, doc="right wall's repelling angle, deg (90)"),
    Param("d_abort", 2.5, 6.0, doc="crash distance d_ABORT, cm (4)"),
    Param("max_joint_speed", 0.09, 0.25, doc="singular above this, rad/step (0.125)"),
    Param("link_crossing", choices=("crash", "minor_hit"), doc="a link across a wall (crash)"),
    *(Param(f"dtheta{i}", -12.0, 12.0, doc=f"start angle {i + 1} offset, deg") for i in range(5)),
)
"""example1's free parameters (defaults of the shipped scene in the docs)."""

UNIBODY_SPACE: tuple[Param, ...] = (
    Param("sill", 20.0, 40.0, doc="door sill height, cm (30)"),
    Param("rail", 120.0, 140.0, doc="door top (roof rail) height, cm (130)"),
    Param("pole_depth", 10.0, 40.0, doc="door pole inside the gap, cm (25)"),
    Param("attr_x", 10.0, 50.0, doc="unfolding attractor x, cm (25)"),
    Param("attr_y", 30.0, 70.0, doc="unfolding attractor y, cm (40)"),
    Param("pole_x", 110.0, 190.0, doc="floor pole x, cm (150)"),
    Param("pole_y", 60.0, 110.0, doc="floor pole y, cm (80)"),
    Param("thickness", 20.0, 30.0, doc="field thickness t_j, cm (25)"),
    Param("strength", 0.2, 0.45, doc="field strength V_j (0.3)"),
    Param("exponent", 1.5, 2.5, doc="field exponent E (2)"),
    Param("angle_door", choices=ANGLES, doc="door's repelling angle, deg (90)"),
    Param("angle_floor", choices=ANGLES, doc="floor and firewall's angle, deg (90)"),
    Param("d_abort", 2.5, 4.0, doc="crash distance d_ABORT, cm (3)"),
    Param("max_joint_speed", choices=SPEEDS, doc="singular above this, rad/step (0.25)"),
    Param("link_crossing", choices=("crash", "minor_hit"), doc="a link across a wall (crash)"),
    *(Param(f"dtheta{i}", -4.0, 4.0, doc=f"start angle {i + 1} offset, deg") for i in range(5)),
)
"""unibody's free parameters (its folded start fails beyond a few degrees' change)."""


def _prim(scene: Scene, name: str, field: dict[str, float] | None = None, **spec: Any) -> Any:
    """The primitive called ``name`` with its spec (and field) entries replaced."""
    p = next(q for q in scene.primitives if q.name == name)
    new = dict(p.spec)
    new.update(
        {k: (np.asarray(v, float) if isinstance(v, list | tuple) else v) for k, v in spec.items()}
    )
    f = dataclasses.replace(p.field, **(field or {}))
    return dataclasses.replace(p, spec=tuple(new.items()), field=f)


def _angles(base: Scene, p: Mapping[str, Any]) -> np.ndarray:
    return base.initial_angles + np.radians([p.get(f"dtheta{i}", 0.0) for i in range(5)])


def _field_values(p: Mapping[str, Any]) -> dict[str, float]:
    """The fitted field settings every primitive starts from (cm, dimensionless)."""
    return {k: float(p[k]) for k in ("thickness", "strength", "exponent")}


def _shared_changes(s: Scene, p: Mapping[str, Any]) -> dict[str, Any]:
    """The :meth:`Scene.replace` changes both fits make (start pose, limits, default fields)."""
    return {
        "initial_angles": _angles(s, p),
        "d_abort": float(p["d_abort"]),
        "max_joint_speed": float(p["max_joint_speed"]),
        "link_crossing": str(p["link_crossing"]),
        "fields": dataclasses.replace(s.fields, **_field_values(p)),
    }


def build_example1(p: Mapping[str, Any], base: Scene | None = None) -> Scene:
    """example1 with the parameters ``p`` (:data:`EXAMPLE1_SPACE`) applied.

    The gap stays centred on the left wall and the base level with it; the target path keeps
    its offsets from the walls it follows (12 cm below the ceiling, 15 cm from the right wall,
    13 cm from the ledge's faces, 10-12 cm beyond its tip).
    """
    s = base or load_scene("example1")
    w, h = float(p["width"]), float(p["height"])
    yc, g = h / 2.0, float(p["gap"])
    stub = yc - g / 2.0  # the stubs close the left wall to the floor and the ceiling
    ly, ld, th = float(p["ledge_y"]), float(p["ledge_depth"]), float(p["shelf"])
    fld = _field_values(p)
    prims = (
        _prim(
            s,
            "left wall opening",
            {**fld, "angle_deg": float(p["angle_opening"])},
            **{"from": [0.0, yc - g / 2], "to": [0.0, yc + g / 2]},
            stub=stub,
            pole_depth=float(p["pole_depth"]),
        ),
        _prim(
            s,
            "floor",
            {**fld, "angle_deg": float(p["angle_floor"])},
            to=[w, 0.0],
            pole=[float(p["pole_x"]), float(p["pole_y"])],
        ),
        _prim(
            s,
            "right wall",
            {**fld, "angle_deg": float(p["angle_right"])},
            **{"from": [w, 0.0], "to": [w, h]},
        ),
        _prim(s, "ceiling", fld, **{"from": [w, h], "to": [0.0, h]}),
        _prim(s, "ledge", fld, at=[w, ly], depth=ld, shelf_thickness=th),
    )
    up, down, tip = ly + th / 2 + 13.0, ly - th / 2 - 13.0, w - ld
    path = np.array(
        [
            [60.0 * w / 250, h - 12],
            [w - 15, h - 12],
            [w - 15, up],
            [tip - 10, up],
            [tip - 12, ly],
            [tip - 10, down],
            [w - 15, down],
        ]
    )
    x0, y0 = tip - 50.0, min(down - 14.0, ly - 30.0)
    region = np.array(
        [[x0, y0], [w, y0], [w, h], [40.0 * w / 250, h], [40.0 * w / 250, h - 30], [x0, h - 30]]
    )
    target = dataclasses.replace(s.target, path=path, region=region)
    return s.replace(
        name="example1_fitted",
        description="example1 with its free parameters fitted to the paper's Example 1 counts "
        "(experiments/fit_paper.py).",
        primitives=prims,
        target=target,
        base=np.array([-110.0, yc]),
        **_shared_changes(s, p),
    )


def build_unibody(p: Mapping[str, Any], base: Scene | None = None) -> Scene:
    """Unibody with the parameters ``p`` (:data:`UNIBODY_SPACE`) applied (the body unchanged).

    The door's stubs reach the floor and the roof: the lower stub is the sill's height; a
    single stub length serves both, so the upper wall is as long as the sill is high (the
    shipped scene has both 30 cm).
    """
    s = base or load_scene("unibody")
    sill, rail = float(p["sill"]), float(p["rail"])
    stub = min(sill, 160.0 - rail)
    fld = _field_values(p)
    prims = (
        _prim(
            s,
            "door opening",
            {**fld, "angle_deg": float(p["angle_door"])},
            **{"from": [0.0, sill], "to": [0.0, rail]},
            stub=stub,
            pole_depth=float(p["pole_depth"]),
        ),
        _prim(s, "unfold", fld, pole=[float(p["attr_x"]), float(p["attr_y"])]),
        _prim(
            s,
            "floor and firewall",
            {**fld, "angle_deg": float(p["angle_floor"])},
            pole=[float(p["pole_x"]), float(p["pole_y"])],
        ),
        _prim(s, "windshield and roof", fld),
    )
    return s.replace(
        name="unibody_fitted",
        description="unibody with its free parameters fitted to the paper's Example 2 counts "
        "(experiments/fit_paper.py).",
        primitives=prims,
        base=np.array([-100.0, (sill + rail) / 2.0 - 10.0]),
        **_shared_changes(s, p),
    )


WARM_STARTS: dict[str, tuple[dict[str, Any], ...]] = {
    "example1": (
        {  # the first fit's best (trial 424 of 650, plain objective), rounded; stubs closed
            "width": 272.85, "height": 204.22, "gap": 109.71, "pole_depth": 10.33,
            "ledge_y": 111.99, "ledge_depth": 47.61, "shelf": 4.28, "pole_x": 109.9,
            "pole_y": 107.53, "thickness": 21.39, "strength": 0.769, "exponent": 1.797,
            "angle_opening": 0.0, "angle_floor": -90.0, "angle_right": 90.0,
            "d_abort": 4.089, "max_joint_speed": 0.13, "link_crossing": "minor_hit",
            "dtheta0": -6.51, "dtheta1": 1.05, "dtheta2": 3.18, "dtheta3": 6.59,
            "dtheta4": -2.02,
        },
    ),
}  # fmt: skip
"""Trials asked after the shipped scene's values, before the sampler's own."""


def defaults(space: tuple[Param, ...], scene: str) -> dict[str, Any]:
    """The shipped scene's values of a space's parameters (the fit's first trial)."""
    if scene == "example1":
        d: dict[str, Any] = {
            "width": 250.0,
            "height": 200.0,
            "gap": 110.0,
            "pole_depth": 25.0,
            "ledge_y": 110.0,
            "ledge_depth": 50.0,
            "shelf": 6.0,
            "pole_x": 110.0,
            "pole_y": 110.0,
            "thickness": 30.0,
            "strength": 0.5,
            "exponent": 2.0,
            "angle_opening": 90.0,
            "angle_floor": 90.0,
            "angle_right": 90.0,
            "d_abort": 4.0,
            "max_joint_speed": 0.125,
            "link_crossing": "crash",
        }
    else:
        d = {
            "sill": 30.0,
            "rail": 130.0,
            "pole_depth": 25.0,
            "attr_x": 25.0,
            "attr_y": 40.0,
            "pole_x": 150.0,
            "pole_y": 80.0,
            "thickness": 25.0,
            "strength": 0.3,
            "exponent": 2.0,
            "angle_door": 90.0,
            "angle_floor": 90.0,
            "d_abort": 3.0,
            "max_joint_speed": 0.25,
            "link_crossing": "crash",
        }
    d.update({f"dtheta{i}": 0.0 for i in range(5)})
    assert set(d) == {q.name for q in space}
    return d
