"""``armbox export`` of one design: the arm as URDF, its joint trajectory, its takeaways.

Formats (``--format``), each for ``--design`` or, by default, the chosen design (best P of
eq. 25 with ``--weights``):

* ``urdf``: the arm as a URDF file (:func:`armbox_gym.scene.urdf.scene_urdf`): joint limits
  from the test trajectory's range widened by ``--limit-margin`` deg, velocity limits from its
  peak joint speed, efforts from its peak static torque where the scene gives gravity.
* ``trajectory``: the test trajectory's joint angles as CSV: ``step, joint_1, ...`` in rad
  (the kept joints, named as in the URDF).
* ``takeaways``: what an engineer takes away (:class:`armbox_gym.core.takeaways.Takeaways`) as
  Markdown: joint ranges (deg), peak speeds (deg/step, deg/s with the scene's ``dt_s``), the
  least wall and link-to-link clearance (cm) and peak static torques (N·m); for the best
  ``--top`` designs without ``--design``.

The design's scene is the run's (a shipped scene by name) or ``--scene``; it must be the scene
the run searched (same content hash).
"""

from __future__ import annotations

import argparse
import math

from agents.cli.args import (
    DESIGN_FORMAT,
    CliError,
    check_design,
    design_arg,
    load_scene_arg,
    with_joint_limits,
)
from agents.heuristic_search import SearchResult
from agents.store import ResultStore
from armbox_gym.core.design_space import format_design, normalize
from armbox_gym.core.metrics import format_measure
from armbox_gym.core.takeaways import Takeaways
from armbox_gym.core.types import Design, Evaluation
from armbox_gym.scene.model import Scene
from armbox_gym.scene.urdf import DEFAULT_LIMIT_MARGIN_DEG, scene_urdf
from armbox_gym.sim.takeaways import design_takeaways

__all__ = [
    "ARM_FORMATS",
    "add_arm_arguments",
    "arm_export_text",
    "takeaways_markdown",
    "trajectory_csv",
]

ARM_FORMATS = ("urdf", "trajectory", "takeaways")
"""The ``--format`` values exported per design (the others export the search's table)."""


def _scene(args: argparse.Namespace, result: SearchResult) -> Scene:
    """The run's scene: ``--scene`` or the run's scene name; it must be the one searched."""
    given = getattr(args, "scene", None)
    try:
        scene = load_scene_arg(given or result.scene)
    except CliError as exc:
        if given:
            raise
        raise CliError(
            f"run {result.run_id}'s scene {result.scene!r} is not a shipped scene; give its "
            f"file with --scene ({exc})"
        ) from None
    scene = with_joint_limits(scene, getattr(args, "joint_limits_deg", None))
    with ResultStore(result.store_path or ":memory:") as db:
        stored = db.get_run(result.run_id).scene_hash
    if stored != scene.source_hash:
        raise CliError(
            f"scene {given or result.scene!r} is not the scene run {result.run_id} searched "
            f"(content sha256 {scene.source_hash[:12]}..., the run's {stored[:12]}...); give "
            "the searched scene's file with --scene"
        )
    return scene


def _designs(args: argparse.Namespace, result: SearchResult, scene: Scene) -> list[Design]:
    """The designs to export: ``--design``, else the best (``--top`` for takeaways, else 1)."""
    if args.design is not None:
        n = len(args.design)
        if n == len(scene.initial_design) + 1:  # a design with the search's added link
            return [normalize(args.design)]
        return [normalize(check_design(scene, args.design))]
    top = (args.top or 1) if args.format == "takeaways" else 1
    ranked = result.ranked(weights=args.weights, top=top)
    if not ranked:
        raise CliError(
            f"run {result.run_id} ({result.scene}) has no successful design to export; "
            "give one with --design"
        )
    return [r.record.design for r in ranked]


def trajectory_csv(evaluation: Evaluation) -> str:
    """A recorded trajectory's joint angles as CSV: ``step, joint_1, ...``, rad (repr floats)."""
    traj = evaluation.trajectory
    if traj is None:
        raise ValueError("the evaluation has no recorded trajectory")
    dof = traj.angles.shape[1]
    lines = ["step," + ",".join(f"joint_{k}" for k in range(1, dof + 1))]
    for t, q in enumerate(traj.angles):
        lines.append(f"{t}," + ",".join(repr(float(x)) for x in q))
    return "\n".join(lines) + "\n"


def _fmt(x: float | None, digits: int = 2) -> str:
    if x is None:
        return "-"
    if math.isinf(x):
        return "inf"
    return f"{x:.{digits}f}"


def takeaways_markdown(design: Design, evaluation: Evaluation, t: Takeaways, scene: Scene) -> str:
    """One design's takeaways as a Markdown section: a table per joint and the clearances."""
    hw = scene.hardware
    lines = [
        f"## {format_design(design)} cm: {evaluation.outcome.value}, {t.steps} steps, "
        f"DOF {evaluation.dof}, R02 {format_measure(evaluation.joint_displacement)} rad",
        "",
        "| joint | min (deg) | max (deg) | range (deg) | peak speed (deg/step) | "
        "peak speed (deg/s) | peak static torque (N·m) |",
        "|---|---|---|---|---|---|---|",
    ]
    for k in range(len(t.joint_min_deg)):
        per_s = None if t.peak_speed_deg_per_s is None else t.peak_speed_deg_per_s[k]
        torque = None if t.peak_torque_nm is None else t.peak_torque_nm[k]
        lines.append(
            f"| {k + 1} | {_fmt(t.joint_min_deg[k])} | {_fmt(t.joint_max_deg[k])} | "
            f"{_fmt(t.joint_range_deg[k])} | {_fmt(t.peak_speed_deg_per_step[k], 3)} | "
            f"{_fmt(per_s)} | {_fmt(torque, 3)} |"
        )
    lines += [
        "",
        f"- least clearance to a wall: {_fmt(t.wall_clearance_cm)} cm (link surface, "
        f"link radius {scene.link_radius:g} cm)",
        f"- least clearance between non-neighbour links: {_fmt(t.link_clearance_cm)} cm "
        "(surface to surface; negative: the links overlap)",
    ]
    if hw.dt_s is None:
        lines.append("- deg/s: the scene gives no control period (`dt_s`, s)")
    if t.peak_torque_nm is None:
        lines.append(
            "- torques: the scene gives no `gravity` (cm/s²) with `link_mass_per_cm` (kg/cm) "
            "or `payload_kg` (kg)"
        )
    return "\n".join(lines) + "\n"


def arm_export_text(args: argparse.Namespace, result: SearchResult) -> str:
    """The text ``armbox export --format urdf|trajectory|takeaways`` writes.

    Raises:
        CliError: for a scene that is not the run's, a design of the wrong size, or a run
            without a success (and no ``--design``).
    """
    scene = _scene(args, result)
    designs = _designs(args, result, scene)
    margin = getattr(args, "limit_margin", DEFAULT_LIMIT_MARGIN_DEG)
    if not margin >= 0:
        raise CliError(f"--limit-margin must be >= 0 deg, got {margin:g}")
    parts = []
    for design in designs:
        ev, t = design_takeaways(scene, design, result.initial_design)
        if args.format == "urdf":
            assert ev.trajectory is not None
            return scene_urdf(scene, design, t, angles=ev.trajectory.angles, margin_deg=margin)
        if args.format == "trajectory":
            return trajectory_csv(ev)
        parts.append(takeaways_markdown(design, ev, t, scene))
    return f"# Takeaways: {scene.name}, run {result.run_id}\n\n" + "\n".join(parts)


def add_arm_arguments(parser: argparse.ArgumentParser) -> None:
    """The ``export`` options of the per-design formats."""
    parser.add_argument(
        "--design",
        type=design_arg,
        help=f"urdf/trajectory/takeaways of this design: {DESIGN_FORMAT} (default: best P)",
    )
    parser.add_argument("--scene", help="the run's scene file, if not a shipped scene")
    parser.add_argument(
        "--joint-limits-deg",
        type=float,
        nargs=2,
        metavar=("LOW", "HIGH"),
        help="the search's --joint-limits-deg, if it had one (the run's scene); urdf: its "
        "joint limits",
    )
    parser.add_argument(
        "--limit-margin",
        type=float,
        default=DEFAULT_LIMIT_MARGIN_DEG,
        help="urdf: joint limits are the trajectory's range widened by this, deg "
        f"(default {DEFAULT_LIMIT_MARGIN_DEG:g})",
    )
