"""What a set-up tried, and why nothing worked: the report, the diagnosis and the picture.

:func:`diagnose` reads a :class:`~agents.setup.run.SetupResult` the way a user would want it
read when no setting succeeded: how the attempts ended (crash, stuck, singular, start pose or
route impossible, as counts), where (the pole or target point they were heading for, and the
primitive a crash message names), the furthest attempt (simulated again, recorded, to name the
primitive nearest the arm where it stopped), and what to change (a longer design, another
base position, a wider gap, more budget). :func:`report` is the text of everything tried and
:func:`draw_best` the picture of the best (or furthest) attempt.

Units: cm, rad.
"""

from __future__ import annotations

import math
import re
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from agents.setup.naming import readable_params
from agents.setup.run import AUTO_POINTS, SetupResult, TrialRecord
from agents.setup.space import SearchSpace, base_link_entry
from armbox_gym.core.metrics import format_measure
from armbox_gym.core.types import Evaluation
from armbox_gym.scene.model import Scene
from armbox_gym.scene.route import segment_clearance
from armbox_gym.sim.evaluation import evaluate_design

__all__ = ["Diagnosis", "diagnose", "draw_best", "outcome_title", "recorded_best", "report"]

_WALL = re.compile(r"wall \d+ \((.+?)\)")


@dataclass(frozen=True)
class Diagnosis:
    """Why a set-up found no working setting: facts it checked, and what it tried.

    Nothing here is a guess: every line is a count, a measured position, the planner's verdict
    or the outcome of a change that was tried (:mod:`agents.setup.fallback`).

    Attributes:
        counts: how the trials ended (``crash``, ``stuck``, ``singular``, ``minor_hit``,
            ``success, not robust``, ``pose not clear``, ``no route``, ``solved``), most first.
        where: (how it ended, the target it was heading for, trials), most first.
        walls: (primitive as ``'name' (kind)``, crashes naming it), most first, over every
            trial that ended in a crash (or self-collision) whose message names a wall.
        crashes: how many trials ended in a crash or self-collision.
        furthest: the furthest attempt's trial.
        furthest_end: the furthest attempt's real stop, simulated again: its outcome, and
            where (the point of the arm nearest a wall at its last pose, and that primitive).
        findings: facts about the failure, each one checked (a route planned, a count).
        planner: the motion planner's verdict and what it says about the failure.
        tried: one line per design and base tried, and how each ended (empty if none).
    """

    counts: dict[str, int]
    where: tuple[tuple[str, str, int], ...]
    walls: tuple[tuple[str, int], ...]
    crashes: int
    furthest: TrialRecord
    furthest_end: str
    findings: tuple[str, ...]
    planner: str = ""
    tried: tuple[str, ...] = ()

    def text(self) -> str:
        """The diagnosis as lines a user reads."""
        lines = ["how the attempts ended: " + ", ".join(f"{n} {k}" for k, n in self.counts.items())]
        if self.where:
            lines.append("where they ended (trials, outcome, heading for):")
            lines += [f"  {n:6d}  {o:<15} {h}" for o, h, n in self.where]
        if self.walls:
            named = sum(n for _, n in self.walls)
            lines.append(
                f"the {self.crashes:,} crashes by the primitive they name: "
                + ", ".join(f"{w} {n:,}" for w, n in self.walls)
                + (
                    f"; {self.crashes - named:,} name no wall (a joint or the end effector "
                    "within d_abort at the new pose: the step does not record which wall)"
                    if named < self.crashes
                    else ""
                )
            )
        f = self.furthest
        lines.append(
            f"furthest attempt: trial {f.number} ({f.progress:.0%} of the test trajectory): "
            f"{self.furthest_end}"
        )
        if self.planner:
            lines.append(f"planner: {self.planner}")
        if self.findings:
            lines.append("found:")
            lines += [f"  - {s}" for s in self.findings]
        if self.tried:
            lines.append("tried:")
            lines += [f"  - {s}" for s in self.tried]
        return "\n".join(lines)


def recorded_best(result: SetupResult) -> Evaluation:
    """The best trial's test trajectory, recorded (the pymunk reference, equal to the kernel)."""
    return evaluate_design(result.scene, result.design, record=True)


def _end_near(result: SetupResult, ev: Evaluation) -> str:
    """Where the recorded trajectory stopped: its outcome, and the arm's point nearest a wall."""
    how = f"{ev.outcome.value} after {ev.steps} steps"
    if ev.outcome.completed:
        how = f"{ev.outcome.value}: completed the test trajectory in {ev.steps} steps"
        return how + _robust_text(result)
    if ev.message:
        how += f" ({ev.message})"
    if ev.trajectory is None or not len(ev.trajectory.points) or not result.scene.walls:
        return how
    pts = ev.trajectory.points[-1]
    walls = result.scene.walls
    wa = np.array([w.a for w in walls], float)
    wb = np.array([w.b for w in walls], float)
    d = segment_clearance(pts, pts, wa, wb)
    k, w = np.unravel_index(int(np.argmin(d)), d.shape)
    prim = result.scene.primitives[walls[int(w)].primitive]
    what = "the end effector" if k == len(pts) - 1 else ("the base" if k == 0 else f"joint {k}")
    at = f"[{pts[k][0]:.0f}, {pts[k][1]:.0f}]"
    return f"{how}, {what} at {at} cm, {d[k, w]:.1f} cm from {prim.name!r} ({prim.kind})"


def _robust_text(result: SetupResult) -> str:
    """How the completed best attempt held up (why it is not solved)."""
    r = result.robustness
    if r is None:
        return ""
    need = math.ceil(result.settings.robust_fraction * r.perturbations - 1e-9)
    gen = "discriminated" if r.discriminated else "not discriminated: all or none succeed"
    return (
        f"; but {r.perturbed} of {r.perturbations} perturbed starts succeed ({need} needed) "
        f"and {r.generation} of {r.generation_size} of the first generation ({gen})"
    )


CRASHES = ("crash", "self_collision", "joint_limit")
"""The outcomes counted as crashes by the primitive they name."""


def diagnose(
    result: SetupResult, space: SearchSpace | None = None, tried: tuple[str, ...] = ()
) -> Diagnosis:
    """Where the set-up's attempts end, what it checked, what it tried (module docstring).

    Args:
        result: a set-up's result (solved or not; for a solved one the findings are empty
            but the counts still say what was tried).
        space: the search space it ran in (to ask the route planner); built if None.
        tried: one line per design and base tried
            (:meth:`agents.setup.fallback.FallbackResult.tried`).
    """
    trials = result.trials
    counts: Counter[str] = Counter()
    for t in trials:
        key = "solved" if t.solved else (t.outcome or t.state)
        if key == "success":
            key = "success, not robust"
        counts[key] += 1
    failed = [t for t in trials if t.outcome is not None and not t.outcome.startswith("success")]
    where = Counter((t.outcome or "", t.heading_for) for t in failed if not t.solved)
    kinds = {p.name: p.kind for p in result.scene.primitives}
    crashed = [t for t in trials if t.outcome in CRASHES]
    walls: Counter[str] = Counter()
    for t in crashed:
        m = _WALL.search(t.message)
        if m:
            name = m.group(1)
            walls[f"{name!r} ({kinds.get(name, 'wall')})"] += 1
    furthest = result.best_trial
    ev = recorded_best(result)
    end = _end_near(result, ev) if furthest.state == "evaluated" else "no trajectory was run"
    if furthest.state != "evaluated":
        end = f"{furthest.state}: {furthest.message}"
    if space is None:
        space = result.space
    if space is None:
        s = result.settings
        pose = "search" if s.pose == "plan" else s.pose
        route = "auto" if s.route == "plan" else s.route
        space = SearchSpace(result.scene, fields=s.fields, pose=pose, route=route)
    findings: list[str] = []
    if not result.solved:
        findings = _findings(result, space, counts)
    return Diagnosis(
        counts=dict(counts.most_common()),
        where=tuple((o, h, n) for (o, h), n in where.most_common(5)),
        walls=tuple(walls.most_common(5)),
        crashes=len(crashed),
        furthest=furthest,
        furthest_end=end,
        findings=tuple(findings),
        planner=_planner_says(result),
        tried=tuple(tried),
    )


def _planner_says(result: SetupResult) -> str:
    """The planner's verdict and what it means for this failure: geometry or controller."""
    if result.plan_found:
        return (
            f"{result.plan}; so a collision-free way exists for this design and the "
            "controller's settings are the blocker"
        )
    if result.plan.startswith("no path found"):
        return (
            f"{result.plan}; so the geometry may be the blocker (not proven: a longer "
            "--plan-time may find a path)"
        )
    return ""  # not run or not installed: the report's planner line says so once


def gate_offset(scene: Scene) -> float | None:
    """The base's distance from the opening's axis, cm; None without an opening.

    The axis is the line through the gate's midpoint along the gate's normal.
    """
    if scene.gate is None:
        return None
    mid = 0.5 * (scene.gate[0] + scene.gate[1])
    t = scene.gate[1] - scene.gate[0]
    return abs(float(np.dot(scene.base - mid, t / float(np.hypot(*t)))))


def _findings(result: SetupResult, space: SearchSpace, counts: Counter[str]) -> list[str]:
    """Facts about the failure, each checked here (module docstring of :class:`Diagnosis`)."""
    scene = space.scene
    out: list[str] = []
    evaluated = [t for t in result.trials if t.state == "evaluated"]
    if not evaluated:
        out.append(
            f"none of the {len(result.trials)} trials' start poses had every link clear of the "
            f"walls (the base at ({scene.base[0]:g}, {scene.base[1]:g}) cm)"
        )
    if scene.gate is not None:
        lo = space.clearance_range[0]
        if space.planned(lo) is None:
            out.append(
                f"no collision-free route from the gate to the target keeps {lo:g} cm from the "
                "walls (the route planner's visibility graph): the target is walled off, or "
                "the way in is narrower than that"
            )
    wins = counts.get("success, not robust", 0)
    if wins:
        out.append(
            f"{wins} trials completed from their nominal start but not robustly (their "
            "perturbed starts, or the first generation all or none)"
        )
    out += _entry_findings(result, scene)
    base_links = sum(1 for t in result.trials if re.match(r"link [12] crosses", t.message or ""))
    if base_links:
        off = gate_offset(scene)
        where = "" if off is None else f"; the base is {off:.1f} cm off the opening's axis"
        out.append(
            f"{base_links} trials end with link 1 or 2 across a wall (eq. 20 repels the joints "
            f"from the third on, so those links pass by geometry alone){where}"
        )
    return out


def _entry_findings(result: SetupResult, scene: Scene) -> list[str]:
    """Whether link 1 cannot swing into the opening, and the trials that started it outside.

    :func:`~agents.setup.space.base_link_entry`; a trial whose start has link 1 outside the
    opening is then a dead end, whatever its fields and route.
    """
    entry = base_link_entry(scene, float(result.design[0]))
    if entry is None:
        return []
    gate = next((p for p in scene.primitives if p.gate is not None), None)
    name = "the opening" if gate is None else f"{gate.name!r}"
    out = [entry.text(name)]
    started = [t.angles[0] for t in result.trials if t.state == "evaluated" and t.angles]
    if started:
        outside = sum(
            not any(lo - 1e-9 <= _unwrap(a, lo) <= hi + 1e-9 for lo, hi in entry.arcs)
            for a in started
        )
        out.append(
            f"{outside} of the {len(started)} evaluated trials started with link 1 outside "
            f"{name}, so none of them could succeed"
        )
    return out


def _unwrap(angle: float, low: float) -> float:
    """``angle`` (rad) shifted by whole turns into [low, low + 2 pi)."""
    return low + (float(angle) - low) % (2.0 * math.pi)


def report(result: SetupResult, *, top: int | None = None) -> str:
    """The set-up's report: the summary, the best setting, and the trials (all, or ``top``)."""
    best = result.best_trial
    s = result.settings
    route: str = s.route
    if route == "auto" and result.space is not None and result.space.route == "plan":
        route = "auto: the plan's poles"  # a followable plan was found
    lines = [
        f"set-up of scene {result.source!r}, design {list(result.design)} "
        f"(seed {s.seed}, fields {s.fields}, pose {s.pose}, route {route})",
        _summary(result),
        f"planner: {result.plan}",
        *_points_line(result),
        "outcomes: " + ", ".join(f"{n} {k}" for k, n in result.outcome_counts().items()),
        "",
        f"best trial {best.number}: score {best.score:.4f}, {best.outcome or best.state}, "
        f"COAR02 {format_measure(best.coar, 3)}",
    ]
    if result.robustness is not None:
        r = result.robustness
        lines.append(
            f"  robustness: {r.perturbed} of {r.perturbations} perturbed starts "
            f"(sigma {s.perturbation:g} rad) succeed; first generation {r.generation} of "
            f"{r.generation_size} succeed ({'discriminated' if r.discriminated else 'NOT'})"
        )
    for k, v in readable_params(_named_scene(result), best.params):
        lines.append(f"  {k} = {v:.4g}" if isinstance(v, float) else f"  {k} = {v}")
    if best.angles is not None:
        degrees = ", ".join(f"{math.degrees(a):.1f}" for a in best.angles)
        lines.append(f"  initial_angles_deg = [{degrees}]")
    rows = sorted(result.trials, key=lambda t: (t.score, t.number))
    shown = rows if top is None else rows[:top]
    lines += [
        "",
        f"trials ({'all' if top is None else f'best {len(shown)} of {len(rows)}'}, best first):",
        f"{'#':>5} {'score':>7} {'ended':<15} {'progress':>8} {'COAR':>6} {'robust':>6} "
        f"{'gen':>7}  heading for / message",
    ]
    for t in shown:
        gen = f"{t.generation}/{t.generation_size}" if t.generation >= 0 else ""
        rob = str(t.robust) if t.robust >= 0 else ""
        lines.append(
            f"{t.number:>5} {t.score:>7.3f} {(t.outcome or t.state):<15} {t.progress:>8.0%} "
            f"{format_measure(t.coar, 3):>6} {rob:>6} {gen:>7}  {_where(t)}"
        )
    return "\n".join(lines) + "\n"


def _points_line(result: SetupResult) -> list[str]:
    """The line saying from which trial ``avoid_points="auto"`` switched the points on."""
    if result.points_from is None:
        return []
    return [
        f"avoidance points: joint 2 and every link's midpoint (avoid_points = "
        f'"{AUTO_POINTS}", beyond the paper) from trial {result.points_from} on: no trial '
        "of the first quarter of the budget succeeded and a third of their wall contacts "
        "were links'"
    ]


def _where(t: TrialRecord) -> str:
    """The trial table's last column: where it ended (a completed trial: its message)."""
    if t.heading_for == "done" or not t.heading_for:
        return t.message
    return f"heading for {t.heading_for}: {t.message}"


def _named_scene(result: SetupResult) -> Scene:
    """The scene whose primitive order the trial parameters' indices follow."""
    return result.space.scene if result.space is not None else result.scene


def _span(result: SetupResult) -> str:
    """The trials and seconds, counted over the same span (a resume's own trials)."""
    n = len(result.trials)
    if not result.resumed:
        return f"{n} trials in {result.seconds:.1f} s"
    return (
        f"{n} trials ({result.resumed} stored before this run, {n - result.resumed} in this "
        f"run's {result.seconds:.1f} s)"
    )


def _summary(result: SetupResult) -> str:
    if result.solved:
        k = result.first_solved
        assert k is not None
        first = result.trials[k]
        when = f"{first.elapsed:.1f} s into its run" if k >= result.resumed else "before"
        return (
            f"solved: {_span(result)}; first solved at trial {first.number} ({when}); best "
            f"COAR02 {format_measure(result.best_trial.coar, 3)}"
        )
    return f"NOT solved: no setting of {_span(result)} succeeded robustly"


def outcome_title(result: SetupResult) -> str:
    """The first line of the best attempt's picture: the set-up's real outcome."""
    best = result.best_trial
    if result.solved:
        return f"set-up solved: trial {best.number}"
    ended = best.outcome or best.state
    if ended == "success":
        ended = "success from its nominal start, not robust"
    return f"set-up NOT solved: best attempt, trial {best.number} ({ended})"


def draw_best(result: SetupResult, path: str | Path, ev: Evaluation | None = None) -> Path:
    """The picture of the best (or furthest) attempt: its test trajectory (``render`` extra)."""
    from armbox_gym.render import draw_evaluation

    return draw_evaluation(
        result.scene,
        ev if ev is not None else recorded_best(result),
        path,
        heading=outcome_title(result),
    )
