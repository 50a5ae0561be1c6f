"""Initial orientations (paper section 4, Figs. 13-14): same fields, very different start poses.

Paper, section 4: "Figure 13a,b shows two very different initial orientations with identical
repelling-field settings. Both succeeded at performing within the environment. In general,
almost any initial orientation other than one fully contracted (such as in Fig. 14) can succeed
with the proper repelling-field settings, and even the configuration in Figure 14 managed to
reach the goal (but not with a desirable trajectory)."

The paper does not name the enclosure of Figs. 13-14; they sit beside Fig. 12's search
initialisation, so we use the closest shipped scene, ``example1`` (the enclosure of Figs. 9-10
and 12, design (100, 110, 75, 60, 50) cm). Only the initial joint angles change, through
``Scene.replace(initial_angles=...)``; the repelling fields, the poles and the task are the
scene file's. Angles are relative (eq. 1), in degrees in the settings and radians in the scene.

Cases (:data:`ORIENTATIONS`):

* (a) the scene's own pose: folded outside, below the opening (elbow down);
* (b) folded above the opening (elbow up): within 20 degrees per joint of the mirror image of
  (a) about the gap's centre line y = 100 cm, picked from a seeded perturbation search around
  it as one whose neighbours within +-3 degrees also succeed; the exact mirror image, which
  fails, is tabulated too;
* (c) fully contracted (Fig. 14): every link folded back onto the previous one (relative angles
  of +-180 degrees), pointing at the opening; the arm is collinear, so J_e has rank 1;
* (d) nearly contracted: the same zigzag with 170-degree folds.

Beside them: a sweep of the fold angle of the contracted zigzag, and the share of random start
poses (uniform relative angles, the whole arm at least ``clearance`` cm outside the opening's
wall) that succeed with the same fields, which tests "almost any initial orientation".

Run ``python -m experiments.initial_orientations [--quick] [--out DIR]``; outputs go to
``experiments/results/initial_orientations/``. Units: cm, rad (degrees where named), steps.
"""

from __future__ import annotations

import dataclasses
import math
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from armbox_gym.core.kinematics import forward_kinematics
from armbox_gym.core.types import Evaluation
from armbox_gym.scene.model import Scene
from armbox_gym.sim.evaluation import evaluate_design
from experiments.common import Output, compact_png, experiment_parser, markdown_table

NAME = "initial_orientations"

PNG_DPI = 100
"""Resolution of the PNG written here."""

ORIENTATIONS: dict[str, tuple[float, ...] | None] = {
    "(a) folded below (scene's)": None,
    "(b) folded above": (40.0, 118.0, 39.0, 34.0, 75.0),
    "exact mirror of (a)": (30.0, 116.0, 32.0, 54.0, 67.0),
    "(c) fully contracted": (0.0, 180.0, -180.0, 180.0, -180.0),
    "(d) nearly contracted": (0.0, 170.0, -170.0, 170.0, -170.0),
}
"""Initial relative joint angles in degrees by case (None: the scene's own)."""

DRAWN = (
    "(a) folded below (scene's)",
    "(b) folded above",
    "(c) fully contracted",
    "(d) nearly contracted",
)
"""The cases drawn side by side (Figs. 13a, 13b, 14 and the 170-degree zigzag)."""


@dataclass(frozen=True)
class OrientationsConfig:
    """Settings of the initial-orientation experiment (cm, degrees, control steps)."""

    scene: str = "example1"
    """The shipped scene (Figs. 9-10, 12)."""
    orientations: tuple[str, ...] = tuple(ORIENTATIONS)
    """Cases of :data:`ORIENTATIONS` to evaluate, in table order."""
    drawn: tuple[str, ...] = DRAWN
    """Cases drawn side by side in ``orientations.png``."""
    fold_sweep_deg: tuple[float, ...] = (180.0, 178.0, 175.0, 170.0, 165.0, 160.0, 150.0)
    """Fold angles of the contracted zigzag (0, f, -f, f, -f), degrees."""
    contracted_directions_deg: tuple[float, ...] = tuple(float(a) for a in range(-150, 181, 30))
    """First-link directions of the fully contracted pose (a, 180, -180, 180, -180), degrees."""
    random_poses: int = 1000
    """Random start poses evaluated (accepted ones: the arm outside the opening's wall)."""
    clearance: float = 10.0
    """Least distance of every joint to the left of the opening's wall (x = 0), cm."""
    perturbations: int = 12
    """Perturbed copies of each named case evaluated (how robust its outcome is)."""
    perturb_deg: float = 3.0
    """Largest perturbation of each joint angle, degrees (uniform in +-perturb_deg)."""
    seed: int = 0
    """Seed of the random start poses and perturbations (``numpy.random.default_rng``)."""


QUICK = OrientationsConfig(
    fold_sweep_deg=(180.0, 170.0),
    contracted_directions_deg=(0.0, 90.0),
    random_poses=10,
    perturbations=3,
)
"""``--quick``: every named case, two-point sweeps, ten random poses, three perturbations."""


def scene_with_angles(scene: Scene, angles_deg: Sequence[float] | None) -> Scene:
    """The scene with other initial relative joint angles (degrees); fields unchanged."""
    if angles_deg is None:
        return scene
    return scene.replace(initial_angles=np.radians(np.asarray(angles_deg, dtype=float)))


def row(label: str, scene: Scene, ev: Evaluation) -> dict[str, Any]:
    """One case: its start angles (deg) and the measures of its test trajectory."""

    def num(x: float) -> float | None:
        return None if not math.isfinite(x) else round(float(x), 4)

    return {
        "case": label,
        "angles_deg": [round(float(a), 2) for a in np.degrees(scene.initial_angles)],
        "outcome": ev.outcome.value,
        "S02": ev.steps if ev.completed else None,
        "steps": ev.t2 if ev.completed else ev.steps,
        "t0": ev.t0,
        "R02": num(ev.joint_displacement),
        "COAR02": num(ev.coar),
        "w12": num(ev.manipulability),
        "message": ev.message,
    }


def random_poses(scene: Scene, count: int, clearance: float, seed: int) -> list[np.ndarray]:
    """``count`` random start poses (rad) with every joint ``clearance`` cm left of x = 0.

    Relative angles are uniform in [-pi, pi); poses reaching nearer the opening's wall are
    rejected and redrawn, so the list depends on the seed only.
    """
    rng = np.random.default_rng(seed)
    lengths = np.asarray(scene.initial_design, dtype=float)
    out: list[np.ndarray] = []
    while len(out) < count:
        angles = rng.uniform(-math.pi, math.pi, lengths.size)
        points = forward_kinematics(lengths, angles, scene.base)
        if float(points[:, 0].max()) <= -clearance:
            out.append(angles)
    return out


def perturbed_successes(
    scene: Scene, angles: np.ndarray, count: int, spread_deg: float, rng: np.random.Generator
) -> int:
    """Successes among ``count`` perturbed copies of a start pose, in ``scene`` with its fields.

    Args:
        scene: the scene (its fields and design are used).
        angles: (n,) the start pose's relative joint angles, rad.
        count: perturbed copies to evaluate.
        spread_deg: each joint moves by a uniform amount in +-spread_deg degrees.
        rng: the random generator (its state advances).

    Returns:
        How many copies succeed.
    """
    ok = 0
    for _ in range(count):
        moved = angles + np.radians(rng.uniform(-spread_deg, spread_deg, len(angles)))
        ev = evaluate_design(scene.replace(initial_angles=moved), scene.initial_design)
        ok += ev.outcome.value == "success"
    return ok


def draw(cases: Sequence[tuple[str, Scene, Evaluation]], path: Any) -> Any:
    """The drawn cases' stroboscopes side by side, one panel each, as one PNG."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from armbox_gym.render import draw_trajectory

    fig = Figure(figsize=(3.3 * len(cases), 3.3), dpi=PNG_DPI, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, len(cases), squeeze=False)[0]
    for ax, (label, scene, ev) in zip(axes, cases, strict=True):
        draw_trajectory(scene, ev, ax=ax)
        detail = (
            f"S02 = {ev.steps}, COAR02 = {ev.coar:.2f}"
            if ev.completed
            else f"{ev.message} (step {ev.steps})"
        )
        ax.set_title(f"{label}: {ev.outcome}\n{detail}", fontsize=8, loc="left")
        ax.tick_params(labelsize=7)
        ax.xaxis.label.set_size(8)
        ax.yaxis.label.set_size(8)
    fig.savefig(path, dpi=PNG_DPI, facecolor="white")
    compact_png(path)
    return path


def wilson_interval(successes: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion (95% for z = 1.96).

    >>> [round(x, 3) for x in wilson_interval(40, 300)]
    [0.099, 0.176]
    """
    if n == 0:
        return 0.0, 1.0
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)


def _angles_text(a: Sequence[float]) -> str:
    return "(" + ", ".join(f"{x:g}" for x in a) + ")"


def report_sections(
    cfg: OrientationsConfig,
    rows: list[dict[str, Any]],
    sweep: list[dict[str, Any]],
    directions: list[dict[str, Any]],
    rand: dict[str, Any],
) -> list[str]:
    """The sections of ``results.md``."""
    by = {r["case"]: r for r in rows}
    header = [
        "case",
        "initial angles (deg)",
        "outcome",
        "S02",
        "steps (t2)",
        "R02 (rad)",
        "COAR02",
        "ŵ12",
        f"successes within ±{cfg.perturb_deg:g}°",
    ]
    table = markdown_table(
        header,
        [
            [
                r["case"],
                _angles_text(r["angles_deg"]),
                r["outcome"],
                r["S02"],
                r["steps"],
                r["R02"],
                r["COAR02"],
                r["w12"],
                f"{r['perturbed_successes']}/{cfg.perturbations}",
            ]
            for r in rows
        ],
    )

    def said(case: str) -> str:
        r = by.get(case)
        if r is None:
            return "-"
        if r["S02"] is None:
            return f"{r['outcome']} ({r['message']}, step {r['steps']})"
        return f"{r['outcome']}, COAR02 {r['COAR02']:.2f}, R02 {r['R02']:.2f} rad"

    lo, hi = wilson_interval(rand["successes"], rand["count"])
    paper = "## The paper and us\n\n" + markdown_table(
        ["", "paper", "ours (same fields)"],
        [
            ["Fig. 13a", "succeeds", said("(a) folded below (scene's)")],
            ["Fig. 13b, very different pose", "succeeds", said("(b) folded above")],
            [
                "Fig. 14, fully contracted",
                "reaches the goal, not with a desirable trajectory",
                said("(c) fully contracted"),
            ],
            ["nearly contracted (170-degree folds)", "-", said("(d) nearly contracted")],
            [
                "almost any other orientation",
                "can succeed with the proper field settings",
                f"{rand['successes']} of {rand['count']} random poses succeed "
                f"({100 * lo:.0f}-{100 * hi:.0f}% at 95%) with the scene's fields; "
                f"{rand['completed']} complete",
            ],
        ],
    )
    cases = (
        f"## The cases\n\nScene `{cfg.scene}`, design (100, 110, 75, 60, 50) cm; only "
        "`initial_angles` differs between rows (relative angles, eq. 1). S02 counts steps from "
        "t0 (entering the enclosure) to t2; steps (t2) from the start. The last column counts "
        f"successes among {cfg.perturbations} copies of the start pose with every joint moved "
        f"by up to ±{cfg.perturb_deg:g} degrees (seed {cfg.seed}): how robust the outcome is.\n\n"
        + table
        + "\n![initial orientations side by side](orientations.png)\n"
    )
    sweep_rows = [
        [f"{s['fold_deg']:g}", s["outcome"], s["S02"], s["COAR02"], s["R02"], s["message"]]
        for s in sweep
    ]
    fold = (
        "## Contracted zigzag: how tight a fold fails\n\n"
        "Initial angles (0, f, -f, f, -f) degrees: the links fold back onto each other, "
        "pointing at the opening; f = 180 is fully contracted.\n\n"
        + markdown_table(
            ["fold f (deg)", "outcome", "S02", "COAR02", "R02 (rad)", "message"], sweep_rows
        )
        + "\nFully contracted (a, 180, -180, 180, -180) with other first-link directions a "
        f"(those keeping the arm {cfg.clearance:g} cm outside):\n\n"
        + markdown_table(
            ["direction a (deg)", "outcome", "steps", "message"],
            [
                [f"{d['direction_deg']:g}", d["outcome"], d["steps"], d["message"]]
                for d in directions
            ],
        )
    )
    outcome_rows = [[k, v] for k, v in rand["outcomes"].items()]
    ok = rand["success_measures"]
    rnd = (
        "## Random start poses, same fields\n\n"
        f"{rand['count']} poses, relative angles uniform in [-180, 180) degrees, every joint at "
        f"least {cfg.clearance:g} cm left of the opening's wall, seed {cfg.seed + 1}.\n\n"
        + markdown_table(["outcome", "poses"], outcome_rows)
        + (
            f"\nSuccesses: median COAR02 {ok['COAR02_median']:.2f}, median R02 "
            f"{ok['R02_median']:.2f} rad, median S02 {ok['S02_median']:g}.\n"
            if ok
            else ""
        )
    )
    c = by.get("(c) fully contracted")
    reading = ""
    if c is not None:
        if c["S02"] is None:
            verdict = (
                f"does not reach the goal in our model ({c['outcome']}: {c['message']} at step "
                f"{c['steps']}), where the paper's Fig. 14 pose reached it with an undesirable "
                "trajectory; we report this rather than tune it away. With every link folded "
                "back onto the previous one the arm is collinear and J_e has rank 1: its end "
                "effector cannot move along its own line, which is where the first pole lies. "
                "The minimum-norm solution of eq. (20) is then zero; once round-off moves the "
                "pose off the singularity, the pseudo-inverse commands excessive joint speeds"
            )
        else:
            verdict = f"completes in our model too ({c['outcome']}, COAR02 {c['COAR02']:.2f})"
        failed_dirs = sum(1 for d in directions if d["S02"] is None)
        verdict += (
            f". Fully contracted toward other directions: {failed_dirs} of {len(directions)} fail."
        )
        ok_folds = [x["fold_deg"] for x in sweep if x["outcome"] == "success"]
        bad_folds = [x["fold_deg"] for x in sweep if x["S02"] is None]
        if ok_folds and bad_folds:
            open_coar = [r["COAR02"] for r in rows if r["case"] in (DRAWN[0], DRAWN[1])]
            tight = max(ok_folds)
            tight_coar = next(x["COAR02"] for x in sweep if x["fold_deg"] == tight)
            verdict += (
                f" Folds of {tight:g} degrees or looser complete the task (the tighter "
                + ", ".join(f"{b:g}" for b in sorted(bad_folds))
                + f" fail), at COAR02 {tight_coar:.2f} against "
                + " and ".join(f"{v:.2f}" for v in open_coar if v is not None)
                + " for the two open poses: the costlier trajectory we take for the paper's "
                "'not with a desirable trajectory'."
            )
        reading = (
            "## Reading\n\n"
            f"The fully contracted pose {verdict} Outcomes are sensitive to the exact start "
            "pose with fixed fields (the perturbation column, the exact mirror image of (a), "
            "and the random poses), in line with the paper's remark that initial orientation "
            "and the required field strengths are correlated.\n"
        )
    return [paper, cases, fold, rnd, reading]


def run(cfg: OrientationsConfig, out: Output, argv: Sequence[str] | None = None) -> dict[str, Any]:
    """Evaluate every case, draw the chosen ones and write the report; returns the summary."""
    from armbox_gym.scene.library import load_scene

    base = load_scene(cfg.scene)
    out.save_config(
        cfg,
        seeds=[cfg.seed],
        argv=argv,
        scene_sha256=base.source_hash,
        orientations_deg={k: ORIENTATIONS[k] for k in cfg.orientations},
        fields=dataclasses.asdict(base.fields),
    )
    rows, drawn = [], []
    rng = np.random.default_rng(cfg.seed)
    for label in cfg.orientations:
        scene = scene_with_angles(base, ORIENTATIONS[label])
        ev = evaluate_design(scene, scene.initial_design, record=label in cfg.drawn)
        r = row(label, scene, ev)
        r["perturbed_successes"] = perturbed_successes(
            base, scene.initial_angles, cfg.perturbations, cfg.perturb_deg, rng
        )
        rows.append(r)
        if label in cfg.drawn:
            drawn.append((label, scene, ev))
        print(f"{label}: {ev.outcome} ({ev.message})")
    draw(drawn, out.path("orientations.png"))

    sweep = []
    for f in cfg.fold_sweep_deg:
        scene = scene_with_angles(base, (0.0, f, -f, f, -f))
        r = row(f"fold {f:g}", scene, evaluate_design(scene, scene.initial_design))
        sweep.append({"fold_deg": f, **r})
    directions = []
    for a in cfg.contracted_directions_deg:
        scene = scene_with_angles(base, (a, 180.0, -180.0, 180.0, -180.0))
        points = forward_kinematics(
            np.asarray(scene.initial_design), scene.initial_angles, scene.base
        )
        if float(points[:, 0].max()) > -cfg.clearance:
            continue  # the folded bundle would reach into the opening
        r = row(f"direction {a:g}", scene, evaluate_design(scene, scene.initial_design))
        directions.append({"direction_deg": a, **r})

    outcomes: Counter[str] = Counter()
    good: list[dict[str, Any]] = []
    for angles in random_poses(base, cfg.random_poses, cfg.clearance, cfg.seed + 1):
        scene = base.replace(initial_angles=angles)
        ev = evaluate_design(scene, scene.initial_design)
        outcomes[ev.outcome.value] += 1
        if ev.outcome.value == "success":
            good.append(row("random", scene, ev))
    rand = {
        "count": cfg.random_poses,
        "outcomes": dict(sorted(outcomes.items())),
        "successes": outcomes.get("success", 0),
        "completed": outcomes.get("success", 0) + outcomes.get("minor_hit", 0),
        "success_measures": (
            {
                "COAR02_median": float(np.median([g["COAR02"] for g in good])),
                "R02_median": float(np.median([g["R02"] for g in good])),
                "S02_median": float(np.median([g["S02"] for g in good])),
            }
            if good
            else None
        ),
    }
    print(f"random poses: {rand['outcomes']}")
    summary = {
        "cases": rows,
        "fold_sweep": sweep,
        "contracted_directions": directions,
        "random": rand,
    }
    out.write_json("summary.json", summary)
    out.write_report(
        "Initial orientations (paper Figs. 13-14)",
        report_sections(cfg, rows, sweep, directions, rand),
    )
    return summary


def main(argv: list[str] | None = None) -> dict[str, Any]:
    """Parse the command line, run, and print where the outputs went."""
    parser = experiment_parser(NAME, __doc__)
    args = parser.parse_args(argv)
    cfg = QUICK if args.quick else OrientationsConfig()
    out = Output.from_args(NAME, args)
    summary = run(cfg, out, argv)
    print(f"outputs in {out.dir} ({out.elapsed():.0f} s)")
    return summary


if __name__ == "__main__":
    main()
