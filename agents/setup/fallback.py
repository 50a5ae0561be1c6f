"""Never a dead end (issue 24): when the design cannot be set up, try what would help, checked.

:func:`setup_with_fallback` runs :func:`~agents.setup.run.setup_scene` on the scene's design
and base. When that finds no solved setting (or the design cannot reach the task, or the
planner proves it cannot pass), it tries, in this order, the changes a diagnosis would
suggest, each *checked* rather than printed as advice:

0. **its own routes** (:data:`OWN_ROUTES`), when the initial set-up followed the motion plan's
   poles (``route="auto"`` with a followable path): the same design and base on the set-up's
   own routes, the planner off;
1. **a shorter link 1** (:func:`shorter_first_link`), first of the changes, when link 1
   cannot swing into the opening from outside (:func:`~agents.setup.space.base_link_entry`:
   it is longer than the base's distance from the gate and its turn in is blocked): link 1
   cut to :data:`FIRST_LINK_SHARE` of that distance, the length it loses shared by the other
   links in proportion, so the total length (which the design search keeps constant) and the
   taper are kept (given to link 2 alone, ``shaft``'s planner found no path in 30 s);
2. **longer links**: every link scaled by :data:`SCALE` (or, if more, by enough for
   :func:`length_needed` with 5% to spare: the farthest pole or target point, or the
   shortest way from the base through the gate to the farthest target point);
3. **one link more**: the last link split in two (:func:`agents.permutations.add_link`; the
   same reach, one joint more near the end effector), or, for a design shorter than
   :func:`length_needed`, a link of the mean length appended and every link scaled to that
   length with 5% to spare;
4. **the base moved** within the scene's ``base_region`` (a rectangle, cm; see
   :mod:`armbox_gym.scene.setup_keys`), at most :data:`MAX_BASES` positions of a 5 x 5 grid
   over it and of the grid's points moved onto the opening's axis (the line through the gate's
   midpoint along its normal), those nearest the axis first (then nearest the gate's midpoint).

The bases go first when the initial set-up's trials point at the base (:func:`base_first`: a
quarter of them end with link 1 or 2 across a wall, links the fields cannot steer).

Each change is first proven by the motion planner (:mod:`agents.setup.from_plan`): a proof
that it cannot pass, or no path in its budget, rules it out without spending the controller's
time (without the ``plan`` extra, or with ``plan=False``, every change goes to the
controller). A change with a path then gets the controller's set-up. The first that is solved
is the answer; when none is, the best attempt (lowest score of its best trial, the set-up's one
scale) is, and the caller writes it marked unsolved.

The budget: with a time limit ``T`` the initial design gets :data:`INITIAL_SHARE` of ``T``
(:data:`NO_PATH_SHARE` when the planner, asked first, found no path for it;
:data:`DEAD_END_SHARE` when its link 1 cannot swing in: :data:`SHORTER`) and each change an
equal share of what is left when it starts (its planner's seconds included; :data:`OWN_ROUTES`
and :data:`SHORTER` more);
with a trial budget ``B`` (no time limit) the initial design gets ``B`` trials and each change
``max(MIN_TRIALS, B // 2)``. Same seed, same inputs, same attempts.

Units: cm, s.
"""

from __future__ import annotations

import dataclasses
import re
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from agents.permutations import add_link
from agents.setup.from_plan import PlanStep, plan_budget, run_plan
from agents.setup.run import (
    ProgressCallback,
    SetupError,
    SetupResult,
    SetupSettings,
    follow_plan,
    setup_scene,
)
from agents.setup.space import base_link_entry, scene_for
from armbox_gym.core.kinematics import MAX_LINKS
from armbox_gym.core.types import Design, FloatArray
from armbox_gym.scene.model import Scene, SceneError
from armbox_gym.scene.setup_keys import region_contains

__all__ = [
    "INITIAL_SHARE",
    "MAX_BASES",
    "SCALE",
    "Attempt",
    "Change",
    "FallbackResult",
    "base_first",
    "changes_to_try",
    "length_needed",
    "setup_with_fallback",
    "shorter_first_link",
]

SCALE = 1.25
"""How much longer every link gets in the "longer links" change (at least)."""
FIRST_LINK_SHARE = 0.9
"""Link 1's length in the "shorter link 1" change, as a share of the base's distance from the
gate line (a little room, so that joint 2 is not at the gate when link 1 points at it;
``engine_bay`` of ``experiments/scenes``, 60 cm against 50 cm, is set up with 45 cm)."""
OWN_ROUTES = "own routes"
"""The initial design and base again, on the set-up's own routes instead of the plan's poles.

``route="auto"`` follows the motion plan's poles when the planner finds a followable path;
that solves most generated enclosures the set-up's own routes do not, but not all (the 30°
duct of the benchmark, a generated hatch): when the initial set-up followed the plan and
failed, this is the first change tried, with the planner off (its verdict is the initial
design's) and :data:`OWN_ROUTES_SHARE` of what is left.
"""

OWN_ROUTES_PLAN = "not asked again (the initial design's verdict; the set-up's own routes)"
"""The planner line of the :data:`OWN_ROUTES` attempt's report."""
OWN_ROUTES_SHARE = 0.5
"""The share of the time left (or of the trial budget) that :data:`OWN_ROUTES` gets."""
SHORTER = "shorter link 1"
"""The change for a link 1 that cannot swing into the opening (:func:`shorter_first_link`).

Its scene's initial design is a dead end from every start with link 1 outside the opening, a
fact of geometry (:func:`~agents.setup.space.base_link_entry`): so the initial design gets
:data:`DEAD_END_SHARE` without asking the planner (whose start has link 1 outside), and this
change, tried first, gets :data:`SHORTER_SHARE` of what is left. The planner is asked only for
a path to follow (its poles), not for a verdict: it is the remedy the geometry names, and a
path can take longer to find than its share gives (``shaft``: 5 to 15 s), so no path in the
budget does not rule it out.
"""
DEAD_END_SHARE = 0.1
"""The initial design's share of the time limit when its link 1 cannot swing in (a start
with link 1 already through the gap is all it has)."""
SHORTER_SHARE = 0.75
"""The share of the time left that :data:`SHORTER` gets."""

MAX_BASES = 3
"""Most base positions tried within ``base_region``."""
INITIAL_SHARE = 0.5
"""The initial design's share of a set-up's time limit when changes may follow."""
NO_PATH_SHARE = 0.25
"""Its share when the planner found no path for it (the geometry is the likelier blocker)."""
MIN_TRIALS = 20
"""Fewest trials a change gets under a trial budget."""
MIN_SECONDS = 1.0
"""A change left fewer seconds than this for its controller's set-up is not started, s."""
DEAD_END = (
    "link 1 cannot swing into the opening from outside, so there is no path from a start "
    "with link 1 outside (a shorter link 1 is tried next)"
)
"""The initial design's planner line when its link 1 cannot swing in (:data:`SHORTER`)."""


@dataclass(frozen=True)
class Change:
    """A design and base to try.

    Attributes:
        kind: ``"initial"``, :data:`OWN_ROUTES`, ``"shorter link 1"``, ``"longer links"``,
            ``"one link more"`` or ``"base moved"``.
        design: link lengths, cm.
        base: (2,) the base, cm.
        label: how the report names it (the design and base, in words).
    """

    kind: str
    design: Design
    base: FloatArray
    label: str

    @property
    def changed(self) -> bool:
        """Whether this is a change of the scene's design or base."""
        return self.kind not in ("initial", OWN_ROUTES)


@dataclass(frozen=True)
class Attempt:
    """One change, as tried.

    Attributes:
        change: what was tried.
        plan: the planner's verdict (one line), or why it did not run.
        result: the controller's set-up, or None when it did not run.
        why: one line: "solved", or why not (the planner's verdict, the set-up's best trial).
    """

    change: Change
    plan: str
    result: SetupResult | None
    why: str

    @property
    def solved(self) -> bool:
        """Whether the controller's set-up of this change was solved."""
        return self.result is not None and self.result.solved

    def line(self) -> str:
        """One line for the report: what was tried and how it ended."""
        return f"{self.change.label}: {self.why}"


@dataclass(frozen=True)
class FallbackResult:
    """What :func:`setup_with_fallback` tried and what it chose.

    Attributes:
        attempts: every change tried, the initial design first.
        chosen: index in ``attempts`` of the result to write: the first solved, else the best
            attempt that ran the controller; None if none did (nothing to write).
        seconds: wall time of the whole call, s.
    """

    attempts: tuple[Attempt, ...]
    chosen: int | None
    seconds: float

    @property
    def solved(self) -> bool:
        """Whether a solved setting was found (for the initial design or a change)."""
        return self.chosen is not None and self.attempts[self.chosen].solved

    @property
    def result(self) -> SetupResult | None:
        """The chosen attempt's set-up, or None."""
        return None if self.chosen is None else self.attempts[self.chosen].result

    @property
    def change(self) -> Change | None:
        """The chosen attempt's change (its ``changed`` says whether it is the initial one)."""
        return None if self.chosen is None else self.attempts[self.chosen].change

    def tried(self) -> list[str]:
        """One line per attempt (what the diagnosis lists as "what was tried")."""
        return [a.line() for a in self.attempts]


def _design_text(design: Sequence[float]) -> str:
    return "[" + ", ".join(f"{v:g}" for v in design) + "]"


def _base_text(base: FloatArray) -> str:
    return f"({base[0]:g}, {base[1]:g}) cm"


def length_needed(scene: Scene) -> float:
    """The design length the task needs at least, cm, as far as the geometry alone says.

    The farthest pole or target point from the base (:meth:`Scene.reach_required`); with an
    opening, also the way through it: for the farthest target-path point ``p``, the shortest
    ``|base - g| + |g - p|`` over points ``g`` of the gate (sampled every 1/200 of its width,
    less that spacing, so never above the true minimum). When the opening is the only way in,
    the arm's chain passes through the gate, so this is a lower bound on its length.
    """
    need = scene.reach_required()
    if scene.gate is not None:
        a, b = scene.gate[0], scene.gate[1]
        u = np.linspace(0.0, 1.0, 201)[:, None]
        g = a + u * (b - a)
        spacing = float(np.hypot(*(b - a))) / 200.0
        to_gate = np.hypot(*(g - scene.base).T)
        way = [float(np.min(to_gate + np.hypot(*(g - p).T))) for p in scene.target.path]
        need = max(need, max(way) - spacing)
    return need


def _longer(scene: Scene, design: Design) -> Design:
    """Every link scaled by SCALE, or by enough for :func:`length_needed` with 5% to spare."""
    k = max(SCALE, 1.05 * length_needed(scene) / max(sum(design), 1e-9))
    return tuple(round(v * k, 3) for v in design)


def shorter_first_link(scene: Scene, design: Design) -> Design | None:
    """``design`` with link 1 short enough to swing into the opening, or None if it can.

    When :func:`~agents.setup.space.base_link_entry` finds that link 1 cannot turn from
    outside the opening into it (so no start with link 1 outside can succeed, and the
    planner finds no path from one), link 1 becomes :data:`FIRST_LINK_SHARE` of the base's
    distance from the gate line and links 2..n are scaled up by one factor to keep the total
    length. None when link 1 can swing in, or the design has one link. Lengths in cm.
    """
    if len(design) < 2:
        return None
    entry = base_link_entry(scene, float(design[0]))
    if entry is None:
        return None
    first = FIRST_LINK_SHARE * entry.distance
    k = (sum(design) - first) / sum(design[1:])
    return (round(first, 3), *(round(v * k, 3) for v in design[1:]))


def _base_candidates(scene: Scene) -> list[FloatArray]:
    """Up to MAX_BASES bases of a 5 x 5 grid over ``base_region`` (not the scene's), cm.

    Ordered by distance from the opening's axis (the line through the gate's midpoint along
    its normal), then by distance to the gate's midpoint; without an opening, by distance to
    the target path's first point.
    """
    region = scene.base_region
    if region is None:
        return []
    xs = np.linspace(region[0][0], region[1][0], 5)
    ys = np.linspace(region[0][1], region[1][1], 5)
    grid = np.array([(x, y) for x in xs for y in ys], float)
    if scene.gate is not None:  # and the grid's points moved onto the opening's axis
        mid = 0.5 * (scene.gate[0] + scene.gate[1])
        t = (scene.gate[1] - scene.gate[0]) / float(np.hypot(*(scene.gate[1] - scene.gate[0])))
        on_axis = grid - np.outer((grid - mid) @ t, t)
        inside = [p for p in on_axis if region_contains(region, p)]
        grid = np.vstack([grid, *inside]) if inside else grid
    grid = np.unique(grid.round(6), axis=0)
    grid = grid[np.hypot(*(grid - scene.base).T) > 1e-6]
    if scene.gate is not None:
        mid = 0.5 * (scene.gate[0] + scene.gate[1])
        t = scene.gate[1] - scene.gate[0]
        t = t / float(np.hypot(*t))
        off = np.abs((grid - mid) @ t)
        dist = np.hypot(*(grid - mid).T)
    else:
        off = np.zeros(len(grid))
        dist = np.hypot(*(grid - scene.target.path[0]).T)
    order = np.lexsort((dist.round(6), off.round(6)))
    return [grid[k] for k in order if region_contains(region, grid[k])]


def base_first(result: SetupResult | None) -> bool:
    """Whether the initial set-up points at the base.

    It does when a quarter or more of its evaluated trials end with link 1 or 2 across a wall
    (eq. 20 repels only the joints from the third on, so those links pass the opening by the
    base's placement alone).
    """
    if result is None:
        return False
    evaluated = [t for t in result.trials if t.state == "evaluated"]
    crossing = sum(1 for t in evaluated if re.match(r"link [12] crosses", t.message or ""))
    return bool(evaluated) and crossing >= len(evaluated) / 4


def changes_to_try(scene: Scene, design: Design, *, bases_first: bool = False) -> list[Change]:
    """The changes :func:`setup_with_fallback` tries after the initial design, in order.

    A shorter link 1 first when link 1 cannot swing in (:func:`shorter_first_link`), then the
    design changes, then the bases; the bases first with ``bases_first`` (:func:`base_first`),
    after the shorter link 1 (a base that cannot help is only moved by the grid's luck).
    """
    out: list[Change] = []
    short = shorter_first_link(scene, design)
    if short is not None:
        out.append(Change(SHORTER, short, scene.base, f"a shorter link 1 {_design_text(short)}"))
    out += [
        Change(
            "longer links",
            (longer := _longer(scene, design)),
            scene.base,
            f"longer links {_design_text(longer)}",
        )
    ]
    need = 1.05 * length_needed(scene)
    try:  # split the last link; if too short, append one and scale all to the length needed
        if len(design) >= MAX_LINKS:
            raise ValueError(f"a design has at most {MAX_LINKS} links")
        more = add_link(design)
        if sum(design) < need:
            grown = add_link(design, sum(design) / len(design))
            more = tuple(round(v * need / sum(grown), 3) for v in grown)
        out.append(Change("one link more", more, scene.base, f"one link more {_design_text(more)}"))
    except ValueError:  # the most links already (or no non-zero link to split)
        pass
    for base in _base_candidates(scene):
        out.append(
            Change(
                "base moved",
                design,
                np.asarray(base, float),
                f"the base moved to {_base_text(base)} (base_region)",
            )
        )
        if sum(1 for c in out if c.kind == "base moved") >= MAX_BASES:
            break
    if bases_first:  # stable: the bases' order is kept
        out.sort(key=lambda c: (c.kind != SHORTER, c.kind != "base moved"))
    return out


def _summary(result: SetupResult) -> str:
    """One line for a set-up that ran: solved, or its best trial's end."""
    best = result.best_trial
    if result.solved:
        return f"solved ({len(result.trials)} trials, {result.seconds:.1f} s)"
    return (
        f"not solved in {len(result.trials)} trials ({result.seconds:.1f} s): best trial "
        f"{best.number} {best.outcome or best.state} at {best.progress:.0%} of the test "
        f"trajectory"
    )


def _refusal(exc: Exception) -> bool:
    """Whether an error means "this design or base cannot be set up" (not a usage error)."""
    if isinstance(exc, SceneError):
        return True
    return isinstance(exc, SetupError) and str(exc).startswith("the planner proves")


def setup_with_fallback(
    scene: Scene | str,
    design: Sequence[float] | None = None,
    settings: SetupSettings | None = None,
    *,
    storage: str | Path | None = None,
    resume: bool = False,
    callback: ProgressCallback | None = None,
    fallback: bool = True,
) -> FallbackResult:
    """Set up ``design`` in ``scene``; if that fails, the checked changes (module docstring).

    Args:
        scene: the scene (a :class:`Scene`, a shipped scene's name or a path).
        design: link lengths, cm (default the scene's initial design).
        settings: the set-up's settings; its budget is shared as the module docstring says.
        storage: the initial design's Optuna study file (the changes run in memory).
        resume: continue the initial design's stored study.
        callback: the progress callback, for every set-up run.
        fallback: try the changes (False: the initial design only, with the whole budget).

    Raises:
        SetupError, SceneError: for bad settings or inputs, as :func:`setup_scene`; a design
            that cannot reach the task or that the planner proves cannot pass is an attempt,
            not an error, when ``fallback``.
    """
    settings = settings or SetupSettings()
    settings.check()
    if not isinstance(scene, Scene):
        from armbox_gym.scene.library import load_scene

        scene = load_scene(scene, check_start=settings.pose == "scene")
    lengths = tuple(float(v) for v in (scene.initial_design if design is None else design))
    t_start = time.perf_counter()
    first, step = settings, None
    dead_end = fallback and shorter_first_link(scene, lengths) is not None
    if dead_end and settings.plan:
        step = PlanStep(None, f"not run: {DEAD_END}")
    if fallback and settings.time_limit is not None:
        step = step or _initial_plan(scene, lengths, settings)
        share = DEAD_END_SHARE if dead_end else INITIAL_SHARE
        if not dead_end and step is not None and step.result is not None and not step.result.found:
            share = NO_PATH_SHARE
        limit = max(settings.time_limit * share - (time.perf_counter() - t_start), MIN_SECONDS)
        first = dataclasses.replace(settings, time_limit=limit)
    initial = Change(
        "initial",
        lengths,
        scene.base,
        f"the initial design {_design_text(lengths)} at the base {_base_text(scene.base)}",
    )
    attempts: list[Attempt] = []
    try:
        result = setup_scene(
            scene, lengths, first, storage=storage, resume=resume, callback=callback,
            plan_step=step,
        )  # fmt: skip
        attempts.append(Attempt(initial, result.plan, result, _summary(result)))
    except (SceneError, SetupError) as exc:
        if not fallback or not _refusal(exc):
            raise
        attempts.append(Attempt(initial, "", None, f"cannot be set up: {exc}"))
    if fallback and not attempts[0].solved:
        todo = changes_to_try(scene, lengths, bases_first=base_first(attempts[0].result))
        if _followed_plan(attempts[0], settings):
            own = Change(
                OWN_ROUTES,
                lengths,
                scene.base,
                f"the initial design {_design_text(lengths)} on the set-up's own routes",
            )
            todo.insert(0, own)
        for k, change in enumerate(todo):
            attempt = _try(scene, change, settings, t_start, len(todo) - k, callback)
            attempts.append(attempt)
            if attempt.solved:
                break
    return FallbackResult(tuple(attempts), _choose(attempts), time.perf_counter() - t_start)


def _initial_plan(scene: Scene, design: Design, settings: SetupSettings) -> PlanStep | None:
    """The planner's answer for the initial design (before its share is set), or None.

    None when the planner is off or the design cannot reach the task (the set-up says so).
    """
    if not settings.plan or settings.time_limit is None:
        return None
    try:
        planned = scene_for(scene, design)
    except SceneError:
        return None
    seconds, samples = plan_budget(
        settings.time_limit * INITIAL_SHARE, settings.plan_time, settings.plan_samples
    )
    return run_plan(
        planned, design, seed=settings.seed, time_limit=seconds, max_samples=samples,
        **follow_plan(planned, settings),
    )  # fmt: skip


def _followed_plan(attempt: Attempt, settings: SetupSettings) -> bool:
    """Whether ``attempt``'s set-up took the plan's poles for ``route="auto"``."""
    space = attempt.result.space if attempt.result is not None else None
    plan_route = space is not None and space.route == "plan"
    return settings.route == "auto" and settings.pose != "plan" and plan_route


def _choose(attempts: list[Attempt]) -> int | None:
    """The first solved attempt, else the one whose best trial scores lowest (first wins)."""
    ran = [k for k, a in enumerate(attempts) if a.result is not None]
    solved = [k for k in ran if attempts[k].solved]
    if solved:
        return solved[0]
    if not ran:
        return None
    return min(ran, key=lambda k: (attempts[k].result.best_trial.score, k))  # type: ignore[union-attr]


def _try(
    scene: Scene,
    change: Change,
    settings: SetupSettings,
    t_start: float,
    left: int,
    callback: ProgressCallback | None,
) -> Attempt:
    """Prove one change with the planner, then set it up with its share of the budget."""
    share: float | None = None
    own_routes = change.kind == OWN_ROUTES
    if settings.time_limit is not None:
        rest = settings.time_limit - (time.perf_counter() - t_start)
        share = rest / max(left, 1)
        if own_routes or change.kind == SHORTER:
            share = rest * (OWN_ROUTES_SHARE if own_routes else SHORTER_SHARE)
        if share < MIN_SECONDS:
            return Attempt(change, "", None, "not tried: the time limit was spent")
    step: PlanStep | None = None
    if own_routes:  # the planner's verdict is the initial design's: no second plan
        settings = dataclasses.replace(settings, plan=False)
        step = PlanStep(None, OWN_ROUTES_PLAN)
    try:
        moved = scene if change.kind != "base moved" else scene.replace(base=change.base)
        moved = scene_for(moved, change.design)
    except SceneError as exc:
        return Attempt(change, "", None, f"not a valid scene: {exc}")
    t_plan = time.perf_counter()
    if settings.plan:
        seconds, samples = plan_budget(share, settings.plan_time, settings.plan_samples)
        step = run_plan(
            moved, change.design, seed=settings.seed, time_limit=seconds, max_samples=samples,
            **follow_plan(moved, settings), plain=change.kind != SHORTER,
        )  # fmt: skip
        verdict = step.result
        if (
            verdict is not None
            and not verdict.found
            and (change.kind != SHORTER or verdict.proven_impossible)
        ):
            return Attempt(change, step.line, None, f"ruled out by the planner: {step.line}")
    budget = settings.budget
    if settings.time_limit is None and budget is not None:
        budget = max(MIN_TRIALS, budget // 2)
    limit = None
    if share is not None:
        limit = share - (time.perf_counter() - t_plan)
        if limit < MIN_SECONDS:
            return Attempt(change, step.line if step else "", None, "not tried: no time left")
    own = dataclasses.replace(settings, budget=budget, time_limit=limit)
    try:
        result = setup_scene(moved, change.design, own, callback=callback, plan_step=step)
    except (SceneError, SetupError) as exc:
        if not _refusal(exc):
            raise
        return Attempt(change, step.line if step else "", None, f"cannot be set up: {exc}")
    why = f"set-up: {_summary(result)}"
    if step is not None and step.result is not None:
        why = f"planner: {step.line}; {why}"
    return Attempt(change, result.plan, result, why)
