"""What the set-up searches: a start pose, the repelling fields and the route (paper section 3).

A :class:`Setting` is one point of the search: the initial joint angles, each primitive's
repelling field (eqs. 23-24: thickness t_j, strength V_j, angle u_j, exponent E) and the
attractive poles of the route. :class:`SearchSpace` draws settings from an Optuna trial and
:meth:`SearchSpace.apply` builds the scene a setting describes.

The start pose is a *coil*: link 1 points ``heading`` degrees from the direction from the base
to the gate's midpoint (to the first pole or the target without an opening), joint 2 bends by
``bend`` (up to a hairpin), the next joints by ``curl_a`` degrees each and the joints of the
second half by ``curl_b``; so the pose reaches toward the gate and folds the rest of the arm in
front of it, the family the shipped scenes' hand-found poses belong to (``hyperredundant``:
-86 degrees then about -30 per joint; ``example1``: -30, -116, then about -50).

The fields: one thickness, strength and exponent for every primitive (``fields="global"``) or
a strength factor per primitive as well (``"per_primitive"``), and a repelling angle per
primitive from the paper's set {0, +-45, +-90} degrees (a primitive holding the target keeps 90,
the paper's note to Fig. 8).

The route (``route="auto"``): the scene's own poles, or poles along a planned collision-free
path from the gate to the target (:func:`~armbox_gym.scene.route.plan_route`) at a searched
clearance, which moves them between the walls. With ``route="plan"`` (given a motion
planner's path, :mod:`agents.setup.from_plan`): poles along the planned end effector's way in
(:func:`agents.plan.route.planned_poles`) at a searched spacing of 2-8 goal radii. With such a
path the start pose may also be the path's first pose (``start = "plan"``; the trial also
tries ``poses_per_trial - 1`` later poses of the path before it passes the gate, evenly
spaced: valid poses outside the opening the planner checked, and often less singular for the
controller than the first, which is the scene's straight pose when it has one).

Self-avoidance (beyond the paper; the scene key ``self_avoidance``,
:class:`~armbox_gym.core.controller.SelfAvoidance`): with ``self_avoidance="search"`` the trial
chooses it on or off (``self_avoid``) and, on, its thickness and strength
(``self_thickness``, ``self_strength``); with ``"on"`` it is always on, its thickness and
strength searched; ``"off"`` keeps the scene's. Its field holds no joint angle, so the search's
other designs use the same scene. Likewise the extra obstacle-avoidance points (the scene key
``avoid_points``, :mod:`armbox_gym.core.avoid_kernels`): with ``avoid_points="search"`` the
trial chooses among ``paper``, ``all_joints`` and ``midpoints`` (``avoid_points``).

Units: cm, degrees in the trial parameters, radians in the scene.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from agents.plan.planner import PlanResult
from agents.plan.route import planned_poles
from agents.setup.propose import AnswerTrial, Dim, answer_all, categorical_dim, float_dim
from armbox_gym.core.avoid_kernels import AVOID_POINTS
from armbox_gym.core.controller import SelfAvoidance
from armbox_gym.core.types import Design, FloatArray
from armbox_gym.scene.model import REPELLING_ANGLES_DEG, Field, Primitive, Scene
from armbox_gym.scene.route import Route, RouteError, plan_route, route_poles, segments_clear

if TYPE_CHECKING:  # pragma: no cover
    import optuna

__all__ = [
    "FieldMode",
    "PoseMode",
    "RouteMode",
    "SelfAvoidMode",
    "SearchSpace",
    "Setting",
    "BaseLinkEntry",
    "base_link_entry",
    "coil_angles",
    "scene_for",
]

FieldMode = Literal["global", "per_primitive", "scene"]
"""How fields are searched: one t, V, E for all (angles per primitive), a strength factor per
primitive as well, or not at all (the scene's)."""
PoseMode = Literal["search", "scene", "plan"]
"""Whether the start pose is searched (a coil, or the motion plan's first pose when there is
one), the scene's is kept, or the motion plan's is taken."""
RouteMode = Literal["auto", "scene", "planned", "plan"]
"""The route: searched between the scene's and a planned one, the scene's, planned
(:func:`~armbox_gym.scene.route.plan_route`), or the motion plan's poles (then its start pose
is a choice of a searched pose too)."""

SelfAvoidMode = Literal["off", "search", "on"]
"""Self-avoidance (beyond the paper): the scene's kept, searched on or off, or always on."""

STRENGTH_RANGE = (0.02, 2.0)
"""V_j searched on a log scale (fraction of V_e at the wall)."""
THICKNESS_RANGE = (3.0, 40.0)
"""t_j searched on a log scale, cm (the low end at least d_abort + 1)."""
EXPONENT_RANGE = (0.5, 4.0)
"""E searched on a log scale."""
FACTOR_RANGE = (0.25, 4.0)
"""A primitive's strength factor (``per_primitive``), log scale."""
HEADING_RANGE = (-150.0, 150.0)
"""Link 1's direction from the base-to-gate direction, degrees."""
BEND_RANGE = (-175.0, 175.0)
"""Joint 2's bend, degrees (up to a hairpin: link 2 back along link 1)."""
CURL_RANGE = (-90.0, 90.0)
"""Bend per joint of the rest of the coil, degrees."""
SPACING_RANGE = (2.0, 8.0)
"""Spacing of the motion plan's poles, goal radii (searched in steps of 0.5)."""
PLAN_SPACING = 4.0
"""The first trial's spacing of the motion plan's poles, goal radii."""
SELF_THICKNESS_RANGE = (1.0, 20.0)
"""The self-avoidance field's thickness searched on a log scale, cm (capsule gap)."""
SELF_STRENGTH_RANGE = (0.05, 2.0)
"""Its strength searched on a log scale (fraction of V_e at contact)."""


def coil_angles(n: int, heading: float, bend: float, curl_a: float, curl_b: float) -> FloatArray:
    """(n,) relative joint angles of a coil, rad (angles given in rad).

    Link 1 at ``heading``, joint 2 bent by ``bend``; joints 3..k bend by ``curl_a`` and
    joints k+1..n by ``curl_b``, k = max(3, n // 2 + 1).

    >>> np.degrees(coil_angles(5, 0.1, 3.0, 0.2, 0.3)).round(1).tolist()
    [5.7, 171.9, 11.5, 17.2, 17.2]
    """
    k = max(3, n // 2 + 1)
    out = np.empty(n)
    out[0] = heading
    if n > 1:
        out[1] = bend
    out[2:k] = curl_a
    out[k:] = curl_b
    return out


ENTRY_STEP_DEG = 0.25
"""The angle step of :func:`base_link_entry`'s sweep of link 1, degrees."""


@dataclass(frozen=True)
class BaseLinkEntry:
    """Link 1 cannot swing into the opening from outside (:func:`base_link_entry`).

    Attributes:
        length: link 1's length, cm.
        distance: the base's distance from the gate line, cm.
        arcs: the free arcs of link 1 through the gap, (low, high) absolute angles, rad
            (low <= high, possibly beyond pi): link 1 can be there, but only from a start
            already there.
    """

    length: float
    distance: float
    arcs: tuple[tuple[float, float], ...]

    def text(self, gate_name: str) -> str:
        """One line for the diagnosis."""
        return (
            f"link 1 ({self.length:g} cm, the base {self.distance:.1f} cm from the gate line) "
            f"cannot swing into {gate_name} from outside: every turn of it from outside to "
            f"through the gap takes it across a wall or closer than the link radius (link 1 "
            f"swept in {ENTRY_STEP_DEG:g} degree steps); so no start pose with link 1 outside "
            "the opening can lead to a success, nor a planned path from one; "
            f"a link 1 of at most {self.distance:.1f} cm, or the base at least "
            f"{self.length:g} cm from the gate line, removes this obstacle"
        )


def base_link_entry(scene: Scene, length: float) -> BaseLinkEntry | None:
    """Whether link 1 of ``length`` cm, turning about the fixed base, can enter the opening.

    Link 1 is swept through every angle (:data:`ENTRY_STEP_DEG` steps); an angle is *free*
    when the link keeps the link radius from every wall (closer is a contact, a link across a
    wall a crash) and *through* when the link crosses the gate segment (the gap) with joint 2
    beyond the gate line. Link 1 moves only within the free arc it starts in. If some free arc
    holds both through and other angles, link 1 can enter from outside: None. None too without
    an opening, with the base not outside it, or with no through angle (link 1 never enters,
    the later links do). Else the through arcs are returned: link 1 can be through the gap
    only if the start pose already has it there (a pure fact of geometry, whatever the
    controller; ``engine_bay`` and ``shaft`` of ``experiments/scenes`` are such scenes).
    """
    frame = scene.gate_frame
    gate = scene.gate
    if frame is None or gate is None or not scene.walls or not length > 0:
        return None
    ax, ay, nx, ny = frame
    base = np.asarray(scene.base, float)
    d0 = (base[0] - ax) * nx + (base[1] - ay) * ny
    if not d0 < 0.0 or length <= -d0:
        return None
    phi = np.radians(np.arange(0.0, 360.0, ENTRY_STEP_DEG))
    tip = base + length * np.column_stack([np.cos(phi), np.sin(phi)])
    wa = np.array([w.a for w in scene.walls], float)
    wb = np.array([w.b for w in scene.walls], float)
    free = segments_clear(np.broadcast_to(base, tip.shape), tip, wa, wb, scene.link_radius)
    d1 = (tip[:, 0] - ax) * nx + (tip[:, 1] - ay) * ny
    t = np.clip(-d0 / np.where(d1 > d0, d1 - d0, 1.0), 0.0, 1.0)
    cross = base + t[:, None] * (tip - base)
    along = gate[1] - gate[0]
    u = ((cross - gate[0]) @ along) / float(along @ along)
    through = (d1 > 0.0) & (u >= 0.0) & (u <= 1.0)
    if not np.any(free & through):
        return None
    m = len(phi)
    if np.all(free):
        return None  # one free circle holding through angles and, as the base is outside, others
    start = int(np.flatnonzero(~free)[0])  # walk the circle from a blocked angle
    arcs: list[tuple[float, float]] = []
    k = 0
    while k < m:
        i = (start + k) % m
        if not free[i]:
            k += 1
            continue
        run = []
        while k < m and free[(start + k) % m]:
            run.append((start + k) % m)
            k += 1
        kinds = through[run]
        if kinds.any() and not kinds.all():
            return None
        if kinds.all():
            lo = float(phi[run[0]])
            hi = lo + math.radians(ENTRY_STEP_DEG) * (len(run) - 1)
            arcs.append((lo, hi))
    return BaseLinkEntry(float(length), float(-d0), tuple(arcs))


@dataclass(frozen=True)
class Setting:
    """One point of the search.

    Attributes:
        angles: (n,) initial relative joint angles, rad.
        fields: the ``[fields]`` defaults (attractors get these).
        primitive_fields: each primitive's field, in file order.
        poles: (p, 2) the planned route's poles, cm, or None for the scene's own route.
        route_clearance: the clearance the route was planned at, cm (None: the scene's).
        coil: (heading, bend, curl_a, curl_b) of the start pose, rad (heading absolute), or
            None when the scene's pose is kept.
        from_plan: the start pose is the motion plan's first pose.
        self_avoidance: the controller's self-avoidance field (beyond the paper), None: off.
        keep_self_avoidance: the scene's self-avoidance is kept (not searched), whatever
            ``self_avoidance`` says.
        avoid_points: the scene's ``avoid_points`` (beyond the paper), None: the scene's kept.
    """

    angles: FloatArray
    fields: Field
    primitive_fields: tuple[Field, ...]
    poles: FloatArray | None = None
    route_clearance: float | None = None
    coil: tuple[float, float, float, float] | None = None
    from_plan: bool = False
    self_avoidance: SelfAvoidance | None = None
    keep_self_avoidance: bool = True
    avoid_points: str | None = None


class SearchSpace:
    """The parameters of a set-up search and the scenes they describe.

    Args:
        scene: the scene to set up (its design already the one searched for).
        fields: :data:`FieldMode`.
        pose: :data:`PoseMode`.
        route: :data:`RouteMode`; a scene without an opening always keeps its route.
        primitives: the names of the primitives whose fields are searched (None: all with
            walls that do not hold the target); the others keep the scene's angle.
        plan: the motion planner's result for the scene's design (its start pose and route
            become choices when it found a path), or None.
        self_avoidance: :data:`SelfAvoidMode` (default ``"off"``: the scene's kept).
        avoid_points: ``"search"`` (chosen per trial) or ``"off"`` (default: the scene's).

    Raises:
        ValueError: for a primitive name the scene does not have (naming the ones it has),
            or a pose or route mode ``"plan"`` without a found plan.
    """

    def __init__(
        self,
        scene: Scene,
        *,
        fields: FieldMode,
        pose: PoseMode,
        route: RouteMode,
        primitives: tuple[str, ...] | None = None,
        plan: PlanResult | None = None,
        self_avoidance: SelfAvoidMode = "off",
        avoid_points: str = "off",
    ) -> None:
        if avoid_points not in ("off", "search"):
            raise ValueError(f"avoid_points must be 'off' or 'search', got {avoid_points!r}")
        self.avoid_points = avoid_points
        if self_avoidance not in ("off", "search", "on"):
            raise ValueError(
                f"self_avoidance must be 'off', 'search' or 'on', got {self_avoidance!r}"
            )
        self.self_avoidance: SelfAvoidMode = self_avoidance
        self.scene = scene
        self.fields = fields
        self.pose = pose
        found = plan if plan is not None and plan.found else None
        if found is None and "plan" in (pose, route):
            why = "no plan was given" if plan is None else plan.verdict
            raise ValueError(f"the motion plan's start pose or route was asked for, but {why}")
        # the plan's start and poles are searched only when asked for (route or pose "plan"):
        # as choices of "auto" they lost to the others on every scene measured (README)
        self.plan = found if "plan" in (pose, route) else None
        self.route: RouteMode = route
        if scene.gate is None and route in ("auto", "planned"):
            self.route = "auto" if self.plan is not None else "scene"
        self.route_choices: tuple[str, ...] = ("scene",)
        if scene.gate is not None:
            self.route_choices += ("planned",)
        if self.plan is not None:
            self.route_choices += ("plan",)
        self._plan_poles: dict[float, FloatArray] = {}
        self.n = len(scene.initial_design)
        ref = scene.target.path[0] if scene.gate is None else 0.5 * (scene.gate[0] + scene.gate[1])
        if scene.gate is None and len(scene.route):
            ref = scene.route[0]
        d = np.asarray(ref, float) - scene.base
        self.reference = math.atan2(float(d[1]), float(d[0]))
        self.tunable = [k for k, p in enumerate(scene.primitives) if p.walls and not p.holds_target]
        if primitives is not None:
            names = [p.name for p in scene.primitives]
            unknown = [n for n in primitives if n not in names]
            if unknown:
                raise ValueError(
                    f"scene {scene.name!r} has no primitive named {', '.join(map(repr, unknown))}"
                    f"; its primitives: {', '.join(map(repr, names))}"
                )
            self.tunable = [k for k in self.tunable if scene.primitives[k].name in primitives]
        lo = max(THICKNESS_RANGE[0], scene.d_abort + 1.0)
        self.thickness_range = (lo, max(THICKNESS_RANGE[1], lo + 1.0))
        if scene.gate is not None:
            width = float(np.hypot(*(scene.gate[1] - scene.gate[0])))
            lo = math.ceil(scene.d_abort + 2.0)
            self.clearance_range = (float(lo), float(max(lo + 1, math.floor(0.45 * width))))
        self._routes: dict[float, Route | None] = {}

    # ------------------------------------------------------------------ sampling

    def suggest(self, trial: optuna.trial.BaseTrial) -> Setting | str:
        """A setting drawn from the trial, or why the route it asks for does not exist."""
        scene = self.scene
        start = "plan" if self.pose == "plan" else "coil"
        if self.pose == "search" and self.plan is not None:
            start = str(trial.suggest_categorical("start", ("coil", "plan")))
        if self.pose != "scene" and start == "plan":
            assert self.plan is not None
            coil = None
            angles = np.array(self.plan.start, dtype=float)
        elif self.pose == "search":
            heading = trial.suggest_float("heading_deg", *HEADING_RANGE)
            bend = trial.suggest_float("bend_deg", *BEND_RANGE)
            curl_a = trial.suggest_float("curl_a_deg", *CURL_RANGE)
            curl_b = trial.suggest_float("curl_b_deg", *CURL_RANGE)
            coil = (
                self.reference + math.radians(heading),
                math.radians(bend),
                math.radians(curl_a),
                math.radians(curl_b),
            )
            angles = coil_angles(self.n, *coil)
        else:
            coil = None
            angles = np.array(scene.initial_angles, dtype=float)
        if self.fields == "scene":
            defaults = scene.fields
            per = tuple(p.field for p in scene.primitives)
        else:
            t = trial.suggest_float("thickness", *self.thickness_range, log=True)
            v = trial.suggest_float("strength", *STRENGTH_RANGE, log=True)
            e = trial.suggest_float("exponent", *EXPONENT_RANGE, log=True)
            defaults = Field(t, v, scene.fields.angle_deg, e)
            fields = []
            for k, p in enumerate(scene.primitives):
                if k not in self.tunable:
                    fields.append(dataclasses.replace(defaults, angle_deg=p.field.angle_deg))
                    continue
                angle = trial.suggest_categorical(f"angle_{k}", REPELLING_ANGLES_DEG)
                factor = 1.0
                if self.fields == "per_primitive":
                    factor = trial.suggest_float(f"factor_{k}", *FACTOR_RANGE, log=True)
                fields.append(Field(t, v * factor, float(angle), e))
            per = tuple(fields)
        poles = None
        clearance = None
        if self.route != "scene":
            choice: str = self.route
            if self.route == "auto":
                choice = str(trial.suggest_categorical("route", self.route_choices))
            if choice == "plan":
                spacing = trial.suggest_float("pole_spacing", *SPACING_RANGE, step=0.5)
                poles = self.plan_poles(spacing)
            elif choice == "planned":
                clearance = trial.suggest_float("route_clearance", *self.clearance_range, step=1.0)
                planned = self.planned(clearance)
                if planned is None:
                    return f"no collision-free route keeps {clearance:g} cm from the walls"
                poles = route_poles(planned)
        avoid = self.suggest_self_avoidance(trial)
        return Setting(
            angles, defaults, per, poles, clearance, coil, start == "plan",
            self_avoidance=avoid, keep_self_avoidance=self.self_avoidance == "off",
            avoid_points=(
                str(trial.suggest_categorical("avoid_points", AVOID_POINTS))
                if self.avoid_points == "search" else None
            ),
        )  # fmt: skip

    def suggest_many(self, trials: Sequence[AnswerTrial]) -> list[Setting | str]:
        """``[self.suggest(t) for t in trials]`` for a batch's trials, parameter by parameter.

        The same parameters are asked of each trial in the same order as :meth:`suggest`
        asks them (so each trial answers them alike, its uniform numbers in the same order),
        but one parameter at a time for the whole batch, without :meth:`suggest`'s per-call
        layers; the settings are the same (a test holds the two together on every mode).
        """
        scene = self.scene
        count = len(trials)
        everyone = list(range(count))

        def ask(dim: Dim, who: list[int]) -> list[Any]:  # suggest_categorical's answers
            return answer_all(trials if len(who) == count else [trials[i] for i in who], dim)

        def ask_float(dim: Dim, who: list[int]) -> list[float]:  # suggest_float's
            return [float(v) for v in ask(dim, who)]

        if self.pose == "search" and self.plan is not None:
            starts = ask(categorical_dim("start", ("coil", "plan")), everyone)
            start = [str(v) for v in starts]
        else:
            start = ["plan" if self.pose == "plan" else "coil"] * count
        angles: list[FloatArray] = [np.empty(0)] * count
        coil: list[tuple[float, float, float, float] | None] = [None] * count
        planned = {i for i in everyone if self.pose != "scene" and start[i] == "plan"}
        for i in planned:
            assert self.plan is not None
            angles[i] = np.array(self.plan.start, dtype=float)
        if self.pose == "search":
            who = [i for i in everyone if start[i] != "plan"]
            if who:
                cols = [ask_float(float_dim(name, *r, None, False), who) for name, r in (
                    ("heading_deg", HEADING_RANGE), ("bend_deg", BEND_RANGE),
                    ("curl_a_deg", CURL_RANGE), ("curl_b_deg", CURL_RANGE),
                )]  # fmt: skip
                ref = self.reference
                for j, i in enumerate(who):
                    c = (ref + math.radians(cols[0][j]), math.radians(cols[1][j]),
                         math.radians(cols[2][j]), math.radians(cols[3][j]))  # fmt: skip
                    coil[i] = c
                    angles[i] = coil_angles(self.n, *c)
        else:
            for i in everyone:
                if i not in planned or self.pose == "scene":
                    angles[i] = np.array(scene.initial_angles, dtype=float)
        if self.fields == "scene":
            defaults = [scene.fields] * count
            per = [tuple(p.field for p in scene.primitives)] * count
        else:
            t = ask_float(float_dim("thickness", *self.thickness_range, None, True), everyone)
            v = ask_float(float_dim("strength", *STRENGTH_RANGE, None, True), everyone)
            e = ask_float(float_dim("exponent", *EXPONENT_RANGE, None, True), everyone)
            fixed_angle = scene.fields.angle_deg
            defaults = [Field(t[i], v[i], fixed_angle, e[i]) for i in everyone]
            columns: list[list[Field]] = []
            for k, p in enumerate(scene.primitives):
                if k not in self.tunable:
                    a = p.field.angle_deg
                    columns.append([Field(t[i], v[i], a, e[i]) for i in everyone])
                    continue
                angle = ask(categorical_dim(f"angle_{k}", REPELLING_ANGLES_DEG), everyone)
                factor = [1.0] * count
                if self.fields == "per_primitive":
                    dim = float_dim(f"factor_{k}", *FACTOR_RANGE, None, True)
                    factor = ask_float(dim, everyone)
                columns.append(
                    [Field(t[i], v[i] * factor[i], float(angle[i]), e[i]) for i in everyone]
                )
            per = [tuple(col[i] for col in columns) for i in everyone]
        poles: list[FloatArray | None] = [None] * count
        clearance: list[float | None] = [None] * count
        failed: dict[int, str] = {}
        if self.route != "scene":
            choice = [str(self.route)] * count
            if self.route == "auto":
                picks = ask(categorical_dim("route", self.route_choices), everyone)
                choice = [str(c) for c in picks]
            who = [i for i in everyone if choice[i] == "plan"]
            if who:
                spacing = ask_float(float_dim("pole_spacing", *SPACING_RANGE, 0.5, False), who)
                for j, i in enumerate(who):
                    poles[i] = self.plan_poles(spacing[j])
            who = [i for i in everyone if choice[i] == "planned"]
            if who:
                dim = float_dim("route_clearance", *self.clearance_range, 1.0, False)
                for i, gap in zip(who, ask_float(dim, who), strict=True):
                    route = self.planned(gap)
                    if route is None:
                        failed[i] = f"no collision-free route keeps {gap:g} cm from the walls"
                        continue
                    clearance[i] = gap
                    poles[i] = route_poles(route)
        rest = [i for i in everyone if i not in failed]
        avoid = self._self_avoidance_many(rest, ask, ask_float)
        points: list[str | None] = [None] * count
        if self.avoid_points == "search":
            for i, a in zip(rest, ask(categorical_dim("avoid_points", AVOID_POINTS), rest),
                            strict=True):  # fmt: skip
                points[i] = str(a)
        keep = self.self_avoidance == "off"
        out: list[Setting | str] = []
        for i in everyone:
            if i in failed:
                out.append(failed[i])
                continue
            out.append(Setting(
                angles[i], defaults[i], per[i], poles[i], clearance[i], coil[i],
                start[i] == "plan", self_avoidance=avoid[i], keep_self_avoidance=keep,
                avoid_points=points[i],
            ))  # fmt: skip
        return out

    def _self_avoidance_many(
        self, who: list[int], ask: Any, ask_float: Any
    ) -> dict[int, SelfAvoidance | None]:
        """:meth:`suggest_self_avoidance` of the trials ``who``, parameter by parameter."""
        if self.self_avoidance == "off":
            return dict.fromkeys(who, self.scene.self_avoidance)
        on = who
        out: dict[int, SelfAvoidance | None] = {}
        if self.self_avoidance == "search":
            flags = ask(categorical_dim("self_avoid", (False, True)), who)
            on = [i for i, f in zip(who, flags, strict=True) if f]
            out = {i: None for i, f in zip(who, flags, strict=True) if not f}
        if on:
            t = ask_float(float_dim("self_thickness", *SELF_THICKNESS_RANGE, None, True), on)
            v = ask_float(float_dim("self_strength", *SELF_STRENGTH_RANGE, None, True), on)
            for i, a, b in zip(on, t, v, strict=True):
                out[i] = SelfAvoidance(thickness=a, strength=b)
        return out

    def suggest_self_avoidance(self, trial: optuna.trial.BaseTrial) -> SelfAvoidance | None:
        """The trial's self-avoidance field (None: off; the scene's when not searched)."""
        if self.self_avoidance == "off":
            return self.scene.self_avoidance
        if self.self_avoidance == "search":
            if not trial.suggest_categorical("self_avoid", (False, True)):
                return None
        t = trial.suggest_float("self_thickness", *SELF_THICKNESS_RANGE, log=True)
        v = trial.suggest_float("self_strength", *SELF_STRENGTH_RANGE, log=True)
        return SelfAvoidance(thickness=t, strength=v)

    def plan_starts(self, count: int) -> list[FloatArray]:
        """``count`` start poses along the plan before the gate (t0), evenly spaced, rad.

        The first is the plan's start; all are poses the planner checked valid, and every
        one before the end effector passes the gate, so outside the opening.
        """
        assert self.plan is not None
        last = max(int(self.plan.phases[0]) - 1, 0)
        rows = np.unique(np.linspace(0, last, max(count, 1)).round().astype(int))
        return [np.array(self.plan.path[k], dtype=float) for k in rows]

    def plan_poles(self, spacing: float) -> FloatArray:
        """The motion plan's poles at a spacing in goal radii, (p, 2) cm; cached."""
        assert self.plan is not None
        key = round(float(spacing), 6)
        if key not in self._plan_poles:
            self._plan_poles[key] = planned_poles(
                self.scene, self.scene.initial_design, self.plan, key * self.scene.goal_radius
            )
        return self._plan_poles[key]

    def planned(self, clearance: float) -> Route | None:
        """The planned route at a clearance (cm), None if none exists; cached."""
        key = round(float(clearance), 6)
        if key not in self._routes:
            try:
                self._routes[key] = plan_route(self.scene, key)
            except RouteError:
                self._routes[key] = None
        return self._routes[key]

    def scene_params(self) -> dict[str, Any]:
        """The trial parameters of the scene's own fields and route (a first trial to enqueue).

        Only the parameters the scene's values fit: a field setting per primitive is not
        expressible in ``global`` mode, so the defaults' values are used.
        """
        if self.fields == "scene":
            out: dict[str, Any] = {}
        else:
            f = self.scene.fields
            lo, hi = self.thickness_range
            out = {
                "thickness": min(max(f.thickness, lo), hi),
                "strength": min(max(f.strength, STRENGTH_RANGE[0]), STRENGTH_RANGE[1]),
                "exponent": min(max(f.exponent, EXPONENT_RANGE[0]), EXPONENT_RANGE[1]),
            }
            for k in self.tunable:
                out[f"angle_{k}"] = self.scene.primitives[k].field.angle_deg
        if self.route == "auto":
            out["route"] = "scene"
        if self.pose == "search" and self.plan is not None:
            out["start"] = "coil"
        if self.avoid_points == "search":
            out["avoid_points"] = self.scene.avoid_points
        if self.self_avoidance == "search":
            out["self_avoid"] = self.scene.self_avoidance is not None
        if self.self_avoidance != "off" and self.scene.self_avoidance is not None:
            sa = self.scene.self_avoidance
            out["self_thickness"] = min(
                max(sa.thickness, SELF_THICKNESS_RANGE[0]), SELF_THICKNESS_RANGE[1]
            )
            out["self_strength"] = min(
                max(sa.strength, SELF_STRENGTH_RANGE[0]), SELF_STRENGTH_RANGE[1]
            )
        return out

    def plan_params(self) -> dict[str, Any] | None:
        """The first trial's parameters: the plan's start and poles, the scene's fields.

        None without a found plan.
        """
        if self.plan is None:
            return None
        out = self.scene_params()
        if self.pose == "search":
            out["start"] = "plan"
        if self.route in ("auto", "plan"):
            out.pop("route", None)
            if self.route == "auto":
                out["route"] = "plan"
            out["pole_spacing"] = PLAN_SPACING
        return out

    # ------------------------------------------------------------------ the scene

    def apply(self, setting: Setting) -> Scene:
        """The scene of a setting: its start pose, fields and route.

        A planned route disables every pole of the scene (an attractor is dropped) and adds one
        ``attractor`` primitive per planned pole, after the others, in route order.

        Raises:
            SceneError: if the scene is invalid (a pole out of the design's reach).
        """
        scene = self.scene
        prims: list[Primitive] = []
        for p, f in zip(scene.primitives, setting.primitive_fields, strict=True):
            if setting.poles is not None and p.kind == "attractor":
                continue
            q = dataclasses.replace(p, field=f)
            if setting.poles is not None and not p.holds_target and p.kind != "attractor":
                spec = tuple((k, v) for k, v in p.spec if k != "pole") + (("pole", False),)
                q = dataclasses.replace(q, spec=spec, pole=None)
            prims.append(q)
        if setting.poles is not None:
            for j, pole in enumerate(setting.poles):
                prims.append(
                    Primitive(
                        kind="attractor",
                        name=f"route pole {j + 1}",
                        walls=(),
                        pole=np.asarray(pole, float),
                        gate=None,
                        field=setting.fields,
                        spec=(("pole", np.asarray(pole, float)),),
                    )
                )
        extra: dict[str, Any] = {}
        if not setting.keep_self_avoidance:
            extra["self_avoidance"] = setting.self_avoidance
        if setting.avoid_points is not None:
            extra["avoid_points"] = setting.avoid_points
        return scene.replace(
            primitives=tuple(prims),
            fields=setting.fields,
            initial_angles=np.asarray(setting.angles, float),
            **extra,
        )


def scene_for(scene: Scene, design: Design) -> Scene:
    """``scene`` with ``design`` as its initial design (start angles resized if needed).

    Raises:
        SceneError: if the design cannot reach the task, naming the key.
    """
    design = tuple(float(v) for v in design)
    if design == tuple(scene.initial_design):
        return scene
    angles = np.array(scene.initial_angles, float)
    if len(design) != len(angles):
        angles = np.resize(angles, len(design))
    return scene.replace(initial_design=design, initial_angles=angles)
