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

from agents.permutations import add_link
from agents.setup.run import SetupResult, TrialRecord
from agents.setup.space import SearchSpace
from armbox_gym.core.metrics import format_measure
from armbox_gym.core.types import Evaluation
from armbox_gym.scene.route import segment_clearance
from armbox_gym.sim.evaluation import evaluate_design

__all__ = ["Diagnosis", "diagnose", "draw_best", "recorded_best", "report"]

_WALL = re.compile(r"wall \d+ \((.+?)\)")


@dataclass(frozen=True)
class Diagnosis:
    """Why a set-up found no working setting, and what to try.

    Attributes:
        counts: how the trials ended (``crash``, ``stuck``, ``singular``, ``minor_hit``,
            ``success`` (not robust), ``pose not clear``, ``no route``), most first.
        where: (how it ended, the target it was heading for, trials), most first.
        walls: (primitive named by the crash messages, trials), most first.
        furthest: the furthest attempt's trial.
        furthest_end: what the furthest attempt ended near: the primitive nearest the arm at
            its last pose, and the point of the arm nearest it (cm).
        suggestions: what to change, most likely first.
        planner: the motion planner's verdict and what it says about the failure.
    """

    counts: dict[str, int]
    where: tuple[tuple[str, str, int], ...]
    walls: tuple[tuple[str, int], ...]
    furthest: TrialRecord
    furthest_end: str
    suggestions: tuple[str, ...]
    planner: str = ""

    def text(self) -> str:
        """The diagnosis as lines a user reads."""
        lines = ["how the attempts ended: " + ", ".join(f"{n} {k}" for k, n in self.counts.items())]
        if self.where:
            lines.append("where they ended (outcome, heading for):")
            lines += [f"  {n:6d}  {o:<10} {h}" for o, h, n in self.where]
        if self.walls:
            lines.append(
                "walls the crashes name: " + ", ".join(f"{w!r} ({n})" for w, n in self.walls)
            )
        f = self.furthest
        lines.append(
            f"furthest attempt: trial {f.number}, {f.outcome or f.state} after {f.steps} steps "
            f"({f.progress:.0%} of the test trajectory), heading for {f.heading_for}: "
            f"{f.message}; {self.furthest_end}"
        )
        if self.planner:
            lines.append(f"planner: {self.planner}")
        lines.append("suggestions:")
        lines += [f"  - {s}" for s in self.suggestions]
        return "\n".join(lines)


def recorded_best(result: SetupResult) -> Evaluation:
    """The best trial's test trajectory, recorded (the pymunk reference, equal to the kernel)."""
    return evaluate_design(result.scene, result.design, record=True)


def _end_near(result: SetupResult, ev: Evaluation) -> str:
    """The primitive nearest the arm at the recorded trajectory's last pose."""
    if ev.trajectory is None or not len(ev.trajectory.points) or not result.scene.walls:
        return "not simulated"
    pts = ev.trajectory.points[-1]
    walls = result.scene.walls
    wa = np.array([w.a for w in walls], float)
    wb = np.array([w.b for w in walls], float)
    d = segment_clearance(pts, pts, wa, wb)
    k, w = np.unravel_index(int(np.argmin(d)), d.shape)
    prim = result.scene.primitives[walls[int(w)].primitive].name
    what = "the end effector" if k == len(pts) - 1 else ("the base" if k == 0 else f"joint {k}")
    at = f"[{pts[k][0]:.0f}, {pts[k][1]:.0f}]"
    return f"it stopped with {what} at {at} cm, {d[k, w]:.1f} cm from primitive {prim!r}"


def diagnose(result: SetupResult, space: SearchSpace | None = None) -> Diagnosis:
    """Where the set-up's attempts end and what to change (see the module docstring).

    Args:
        result: a set-up's result (solved or not; for a solved one the suggestions are empty
            but the counts still say what was tried).
        space: the search space it ran in (to ask the route planner); built if None.
    """
    trials = result.trials
    counts: Counter[str] = Counter()
    for t in trials:
        key = "solved" if t.solved else (t.outcome or t.state)
        if key == "success":
            key = "success, not robust"
        counts[key] += 1
    failed = [t for t in trials if t.outcome is not None and not t.outcome.startswith("success")]
    where = Counter((t.outcome or "", t.heading_for) for t in failed)
    walls: Counter[str] = Counter()
    for t in failed:
        m = _WALL.search(t.message)
        if m:
            walls[m.group(1)] += 1
    furthest = result.best_trial
    ev = recorded_best(result)
    end = _end_near(result, ev) if furthest.state == "evaluated" else "no trajectory was run"
    if space is None:
        space = result.space
    if space is None:
        s = result.settings
        pose = "search" if s.pose == "plan" else s.pose
        route = "auto" if s.route == "plan" else s.route
        space = SearchSpace(result.scene, fields=s.fields, pose=pose, route=route)
    suggestions: list[str] = []
    if not result.solved:
        suggestions = _suggest(result, space, counts, walls, furthest)
    return Diagnosis(
        counts=dict(counts.most_common()),
        where=tuple((o, h, n) for (o, h), n in where.most_common(5)),
        walls=tuple(walls.most_common(5)),
        furthest=furthest,
        furthest_end=end,
        suggestions=tuple(suggestions),
        planner=_planner_says(result),
    )


def _planner_says(result: SetupResult) -> str:
    """The planner's verdict and what it means for this failure: geometry or controller."""
    if result.plan_found:
        return (
            f"{result.plan}; so a collision-free way exists for this design and the "
            "controller's settings are the blocker (its start pose and poles were searched)"
        )
    if result.plan.startswith("no path found"):
        return (
            f"{result.plan}; so the geometry may be the blocker (not proven: a longer "
            "--plan-time may find a path)"
        )
    return ""  # not run or not installed: the report's planner line says so once


def _suggest(
    result: SetupResult,
    space: SearchSpace,
    counts: Counter[str],
    walls: Counter[str],
    furthest: TrialRecord,
) -> list[str]:
    scene = space.scene
    design = ",".join(f"{v:g}" for v in add_link(result.design))
    longer = ",".join(f"{v * 1.2:g}" for v in result.design)
    out: list[str] = []
    evaluated = [t for t in result.trials if t.state == "evaluated"]
    if not evaluated:
        out.append(
            "no start pose with every link clear of the walls was found: move the base "
            f"(now {list(np.round(scene.base, 1))} cm) further from the walls, or shorten the "
            "first links"
        )
    if scene.gate is not None:
        lo = space.clearance_range[0]
        if space.planned(lo) is None:
            out.append(
                f"no collision-free path from the gate to the target keeps {lo:g} cm from the "
                "walls: the target is walled off, or the way in is too narrow for the arm; "
                "widen the gap or open a way to the target"
            )
    if counts.get("success, not robust"):
        out.append(
            f"{counts['success, not robust']} trials succeeded from their nominal start but "
            "not robustly (perturbed starts, or the first generation all or none): a bigger "
            "budget, or a lower robust_fraction"
        )
    base_links = sum(1 for t in result.trials if re.match(r"link [12] crosses", t.message or ""))
    if base_links >= max(1, len(evaluated) // 4):
        out.append(
            f"{base_links} attempts end with link 1 or 2 across a wall: those links carry no "
            "obstacle-avoidance point (eq. 20 repels the joints from the third on), so the "
            "base and the first link must let them pass the gate by geometry alone: move the "
            "base in line with the gate, or shorten the first link"
        )
    failing = {
        k: n
        for k, n in counts.items()
        if k in ("crash", "self_collision", "joint_limit", "stuck", "singular")
    }
    top = max(failing, key=lambda k: failing[k]) if failing else None
    gate_prim = next((p.name for p in scene.primitives if p.kind == "opening"), None)
    if gate_prim is not None and walls and walls.most_common(1)[0][0] == gate_prim:
        out.append(
            f"most crashes are on the opening {gate_prim!r} ({walls[gate_prim]} of them): a "
            "wider gap, or the base in line with it"
        )
    if "subgoal" in furthest.heading_for:
        out.append(
            "the furthest attempts reach the target workspace but fail along its path: a longer "
            f"design (--design {longer}), one link more (--design {design}), or a base nearer "
            "the target"
        )
    else:
        if top in ("stuck", "singular"):
            out.append(
                f"most attempts end {top} before the target workspace: a longer design "
                f"(--design {longer}) or one link more (--design {design})"
            )
        if furthest.progress >= 0.5:
            out.append(
                "the furthest attempts pass every pole but do not reach the target workspace: a "
                f"longer design (--design {longer}), one link more (--design {design}), or a "
                "base nearer the target"
            )
        out.append(
            "another base position, nearer the gate and in line with the way in "
            f"(now ({scene.base[0]:g}, {scene.base[1]:g}) cm)"
        )
    if len(result.trials) < 1000:
        out.append(f"a bigger budget (--budget {max(1000, 4 * len(result.trials))})")
    return out


def report(result: SetupResult, *, top: int | None = None) -> str:
    """The set-up's report: the summary, the best setting, and the trials (all, or ``top``)."""
    best = result.best_trial
    s = result.settings
    lines = [
        f"set-up of scene {result.source!r}, design {list(result.design)} "
        f"(seed {s.seed}, fields {s.fields}, pose {s.pose}, route {s.route})",
        _summary(result),
        f"planner: {result.plan}",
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
    for k, v in sorted(best.params.items()):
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
            f"{format_measure(t.coar, 3):>6} {rob:>6} {gen:>7}  {t.heading_for}: {t.message}"
        )
    return "\n".join(lines) + "\n"


def _summary(result: SetupResult) -> str:
    n = len(result.trials)
    if result.solved:
        k = result.first_solved
        assert k is not None
        first = result.trials[k]
        return (
            f"solved: {n} trials in {result.seconds:.1f} s; first solved at trial "
            f"{first.number} ({first.elapsed:.1f} s); best COAR02 "
            f"{format_measure(result.best_trial.coar, 3)}"
        )
    return f"NOT solved: no setting of {n} trials ({result.seconds:.1f} s) succeeded robustly"


def draw_best(result: SetupResult, path: str | Path, ev: Evaluation | None = None) -> Path:
    """The picture of the best (or furthest) attempt: its test trajectory (``render`` extra)."""
    from armbox_gym.render import draw_evaluation

    return draw_evaluation(result.scene, ev if ev is not None else recorded_best(result), path)
