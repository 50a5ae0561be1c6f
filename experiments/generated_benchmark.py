"""The set-up on generated enclosures: a benchmark nobody tuned, labelled by a planner.

N scenes from :func:`armbox_gym.scene.generate.generate`, cycling through every family and
level (``duct``/easy, ``bay``/easy, ..., ``drum``/hard, then again), each with its own seed
drawn from ``np.random.default_rng(seed)``. Each scene is one task on the process pool
(:class:`agents.pool.WorkerPool`): the planner's verdict when a planner is given
(``--planner``: ``agents.plan.plan``, imported only then, on a budget of
:data:`PLAN_LABEL_SAMPLES` checked poses, so that a label is the same on any machine, capped at
``--plan-time`` s), then the set-up as
``armbox setup SCENE --time T`` runs it (:func:`agents.setup.setup_scene` with the command's
defaults: per-primitive fields, a searched start pose, the automatic route, patience 300
trials once solved), on one core. The table: family, level, seed, the planner's verdict
(``n/a`` without a planner), solved or not, trials, seconds. A scene's result depends only on
its spec, so 1 and 2 workers give the same table under a trial budget (``--budget``); under a
time limit the trials a scene gets depend on the machine's speed.

``--figure`` draws one scene per family and level (the first seed of each) to
``generated_scenes.png``.

Run ``python -m experiments.generated_benchmark [--quick] [--generated N] [--seed S]
[--time T] [--budget B] [--planner] [--plan-samples N] [--plan-time P] [--figure]
[--workers K]``; outputs go to
``experiments/results/generated_benchmark/``. Units: cm, s.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from agents.pool import WorkerPool
from agents.setup import SetupSettings, setup_scene
from armbox_gym.scene.generate import FAMILIES, LEVELS, generate
from experiments.common import Output, compact_png, experiment_parser, markdown_table

NAME = "generated_benchmark"

Planner = Callable[[Any], Any]
"""A planner: ``(scene) -> PlanResult``-like (``found``, ``verdict``, ``seconds`` attributes)."""


PLAN_LABEL_SAMPLES = 100_000
"""The planner's sample budget for a scene's label: about what 10 s gave on an unloaded
machine (the benchmark scenes' plans take 3,000-60,000 samples), without its load dependence
(under load, 10 s once gave a duct 122 samples and no path)."""


@dataclass(frozen=True)
class GeneratedConfig:
    """The benchmark's settings.

    Attributes:
        generated: how many scenes.
        seed: the seed the scenes' seeds are drawn from.
        time_limit: the set-up's wall-time budget per scene, s (``armbox setup --time``).
        budget: its trial budget per scene (None: only the time limit).
        setup_seed: the set-up's own seed (``armbox setup --seed``).
        patience: once solved, trials without a better score before it stops.
        planner: whether the planner labels each scene.
        plan_time: the planner's time per scene, s: a cap on the sample budget (the label
            then the same on any machine, unless the cap ends it first, which the row says),
            or its whole budget when ``plan_samples`` is None (a label that moves with the
            machine's load).
        plan_samples: the planner's budget of checked poses per scene (deterministic), or
            None (time only).
        workers: pool processes (one task per scene).
    """

    generated: int = 100
    seed: int = 0
    time_limit: float = 60.0
    budget: int | None = None
    setup_seed: int = 0
    patience: int = 300
    planner: bool = False
    plan_time: float = 120.0
    plan_samples: int | None = PLAN_LABEL_SAMPLES
    workers: int = 2


QUICK = GeneratedConfig(generated=3, time_limit=120.0, budget=4, patience=2, workers=2)

COMBOS: tuple[tuple[str, str], ...] = tuple((f, lv) for lv in LEVELS for f in FAMILIES)
"""Every (family, level), in the order the scenes cycle through them (every family at a level)."""


def scene_specs(n: int, seed: int) -> list[tuple[str, str, int]]:
    """The first ``n`` scenes' (family, level, scene seed): the combos in turn, seeds drawn.

    >>> scene_specs(2, 0)[0][:2], scene_specs(2, 0) == scene_specs(2, 0)
    (('duct', 'easy'), True)
    """
    seeds = np.random.default_rng(seed).integers(0, 2**31 - 1, size=n)
    return [(*COMBOS[i % len(COMBOS)], int(s)) for i, s in enumerate(seeds)]


def load_planner() -> Planner:
    """The motion planner, ``agents.plan.plan``, imported now.

    Raises:
        SystemExit: with a clear message when the planner (its branch) is not installed.
    """
    try:
        from agents.plan import plan  # type: ignore[attr-defined]  # merged from wt-plan
    except ImportError as exc:
        raise SystemExit(
            f"--planner needs agents.plan.plan (the OMPL motion planner), which is not here "
            f"({exc}); run without --planner for 'n/a' verdicts"
        ) from None
    return plan  # type: ignore[no-any-return]


def _init() -> None:
    """A worker's start: nothing to share (each task generates its own scene)."""


def run_one(
    spec: tuple[str, str, int], cfg: GeneratedConfig, planner: Planner | None
) -> dict[str, Any]:
    """One scene: generate it, label it with the planner, set it up; its table row."""
    family, level, seed = spec
    scene = generate(family, seed, level)
    row: dict[str, Any] = {
        "family": family,
        "level": level,
        "seed": seed,
        "scene": scene.name,
        "dof": len(scene.initial_design),
        "total_cm": scene.total_length,
        "verdict": "n/a",
        "feasible": None,
    }
    if planner is not None:
        t = time.perf_counter()
        verdict = planner(
            scene, time_limit=cfg.plan_time, seed=cfg.setup_seed, max_samples=cfg.plan_samples
        )
        row["feasible"] = bool(verdict.found)
        row["verdict"] = str(verdict.verdict)
        row["plan_seconds"] = time.perf_counter() - t
        row["plan_samples"] = int(verdict.samples)
        # the label is the sample budget's (deterministic) unless the time cap ended the plan
        row["plan_timed_out"] = bool(
            not verdict.found
            and (cfg.plan_samples is None or verdict.samples < cfg.plan_samples)
            and verdict.seconds >= cfg.plan_time
        )
    settings = SetupSettings(
        budget=cfg.budget,
        time_limit=cfg.time_limit,
        seed=cfg.setup_seed,
        patience=cfg.patience,
    )
    result = setup_scene(scene, settings=settings)
    first = None if result.first_solved is None else result.trials[result.first_solved]
    row.update(
        solved=result.solved,
        trials=len(result.trials),
        seconds=result.seconds,
        first_seconds=None if first is None else first.elapsed,
        outcome=result.evaluation.outcome.value,
    )
    return row


def run_all(
    cfg: GeneratedConfig, planner: Planner | None = None, workers: int | None = None
) -> list[dict[str, Any]]:
    """Every scene's row, in spec order, one pool task per scene."""
    specs = scene_specs(cfg.generated, cfg.seed)
    pool = WorkerPool(workers or cfg.workers, _init)
    try:
        ids = [pool.submit(run_one, spec, cfg, planner) for spec in specs]
        rows = []
        for task in ids:
            row = pool.result(task)
            print(
                f"{row['scene']}: {'solved' if row['solved'] else 'not solved'} in "
                f"{row['trials']} trials ({row['seconds']:.1f} s); planner {row['verdict']}",
                flush=True,
            )
            rows.append(row)
    finally:
        pool.close()
    return rows


def rates(rows: Sequence[dict[str, Any]]) -> list[list[Any]]:
    """Per family and level: scenes, planner-feasible, solved, solved among the feasible."""
    out = []
    for family, level in ((f, lv) for f in FAMILIES for lv in LEVELS):
        mine = [r for r in rows if r["family"] == family and r["level"] == level]
        if not mine:
            continue
        feasible = [r for r in mine if r["feasible"]]
        labelled = any(r["feasible"] is not None for r in mine)
        solved = sum(r["solved"] for r in mine)
        among = f"{sum(r['solved'] for r in feasible)}/{len(feasible)}" if labelled else "n/a"
        out.append([family, level, len(mine), len(feasible) if labelled else "n/a",
                    f"{solved}/{len(mine)}", among])  # fmt: skip
    return out


def totals(rows: Sequence[dict[str, Any]], key: str) -> list[list[Any]]:
    """Per family (``key="family"``) or per level: scenes, feasible, solved, solved of feasible."""
    out = []
    for value in FAMILIES if key == "family" else LEVELS:
        mine = [r for r in rows if r[key] == value]
        if not mine:
            continue
        labelled = any(r["feasible"] is not None for r in mine)
        feasible = [r for r in mine if r["feasible"]]
        solved = sum(r["solved"] for r in mine)
        among = f"{sum(r['solved'] for r in feasible)}/{len(feasible)}" if labelled else "n/a"
        out.append([value, len(mine), len(feasible) if labelled else "n/a",
                    f"{solved}/{len(mine)} ({100 * solved / len(mine):.0f}%)", among])  # fmt: skip
    return out


def _planner_text(cfg: GeneratedConfig) -> str:
    """How the scenes were labelled: the planner and its budget."""
    if cfg.plan_samples is None:
        return (
            f"`agents.plan.plan`, {cfg.plan_time:g} s each (a time budget: labels move with load)"
        )
    return (
        f"`agents.plan.plan`, {cfg.plan_samples:,} samples each (deterministic), within "
        f"{cfg.plan_time:g} s"
    )


def report_sections(cfg: GeneratedConfig, rows: Sequence[dict[str, Any]]) -> list[str]:
    """The report: the settings, the rates per family and level, every scene's row."""
    solved = sum(r["solved"] for r in rows)
    budget = f" or {cfg.budget} trials" if cfg.budget is not None else ""
    head = (
        f"{len(rows)} generated scenes (seed {cfg.seed}), set up as `armbox setup --time "
        f"{cfg.time_limit:g}`{budget} each on one core (set-up seed {cfg.setup_seed}, patience "
        f"{cfg.patience}); planner: "
        + (_planner_text(cfg) if cfg.planner else "none (n/a)")
        + f". **{solved} of {len(rows)} solved.**"
    )
    if cfg.planner:
        feasible = [r for r in rows if r["feasible"]]
        missed = [r["scene"] for r in rows if r["solved"] and r["feasible"] is False]
        head += (
            f" The planner found a path in {len(feasible)}; the set-up solved "
            f"{sum(r['solved'] for r in feasible)} of those. A solved set-up is a path too: "
            f"the planner found none in {len(missed)} solved scene(s)"
            + (f" ({', '.join(missed)})." if missed else ".")
        )
        capped = [r["scene"] for r in rows if r.get("plan_timed_out")]
        if capped:
            head += (
                f" {len(capped)} label(s) ended by the {cfg.plan_time:g} s cap before the "
                f"sample budget (these depend on the machine's load): {', '.join(capped)}."
            )
    summary = markdown_table(
        ["family", "level", "scenes", "planner-feasible", "set-up solved", "solved of feasible"],
        rates(rows),
    )
    table = markdown_table(
        ["scene", "family", "level", "seed", "DOF", "total (cm)", "planner", "set-up",
         "trials", "s", "s to first"],
        [
            [f"`{r['scene']}`", r["family"], r["level"], r["seed"], r["dof"], r["total_cm"],
             r["verdict"], "**solved**" if r["solved"] else f"no ({r['outcome']})",
             r["trials"], r["seconds"], r["first_seconds"]]
            for r in rows
        ],
        digits=1,
    )  # fmt: skip
    header = ["scenes", "planner-feasible", "set-up solved", "solved of feasible"]
    return [
        head,
        "## Per level\n\n" + markdown_table(["level", *header], totals(rows, "level")),
        "## Per family\n\n" + markdown_table(["family", *header], totals(rows, "family")),
        "## Per family and level\n\n" + summary,
        "## Every scene\n\n" + table,
        "![one generated scene per family and level](generated_scenes.png)",
    ]


def draw_grid(path: Any, seed: int = 0) -> Any:
    """One scene per family (rows) and level (columns), seed ``seed``, as a PNG."""
    from armbox_gym.render import draw_scene
    from armbox_gym.render.canvas import new_figure, save_figure

    fig = new_figure((3.0 * len(LEVELS), 2.6 * len(FAMILIES)))
    axes = fig.subplots(len(FAMILIES), len(LEVELS))
    for i, family in enumerate(FAMILIES):
        for j, level in enumerate(LEVELS):
            scene = generate(family, seed, level)
            ax = axes[i][j]
            draw_scene(scene, ax, fields=False)
            design = f"{len(scene.initial_design)} x {scene.initial_design[0]:g} cm"
            ax.set_title(f"{scene.name}\n{design}", fontsize=7)
            ax.tick_params(labelsize=5)
            ax.set_xlabel("")
            ax.set_ylabel("")
    saved = save_figure(fig, path)
    compact_png(saved)
    return saved


def main(argv: list[str] | None = None) -> list[dict[str, Any]]:
    """Parse the command line, run, and print where the outputs went."""
    parser = experiment_parser(NAME, __doc__)
    parser.add_argument("--generated", type=int, help="how many scenes (default 100)")
    parser.add_argument("--seed", type=int, help="the scenes' seed (default 0)")
    parser.add_argument("--time", type=float, help="set-up seconds per scene (default 60)")
    parser.add_argument("--budget", type=int, help="set-up trials per scene (default: none)")
    parser.add_argument("--planner", action="store_true", help="label with agents.plan.plan")
    parser.add_argument(
        "--plan-time",
        type=float,
        help="planner seconds per scene: the cap on --plan-samples (default 120), or with "
        "--plan-samples 0 the whole budget",
    )
    parser.add_argument(
        "--plan-samples",
        type=int,
        help=f"planner samples per scene, deterministic (default {PLAN_LABEL_SAMPLES:,}; "
        "0: time only)",
    )
    parser.add_argument("--figure", action="store_true", help="draw the grid of scenes too")
    parser.add_argument("--figure-only", action="store_true", help="draw the grid, nothing else")
    args = parser.parse_args(argv)
    cfg = QUICK if args.quick else GeneratedConfig()
    changes = {
        "generated": args.generated,
        "seed": args.seed,
        "time_limit": args.time,
        "budget": args.budget,
        "plan_time": args.plan_time,
        "plan_samples": args.plan_samples,
        "workers": args.workers if args.workers != parser.get_default("workers") else None,
    }
    cfg = dataclasses.replace(
        cfg, planner=args.planner, **{k: v for k, v in changes.items() if v is not None}
    )
    if args.plan_samples is not None and args.plan_samples < 0:
        parser.error(f"--plan-samples must be >= 0, got {args.plan_samples}")
    if cfg.plan_samples == 0:
        cfg = dataclasses.replace(cfg, plan_samples=None)
    planner = load_planner() if cfg.planner and not args.figure_only else None
    out = Output.from_args(NAME, args)
    if args.figure or args.figure_only or args.quick:
        print(f"figure: {draw_grid(out.path('generated_scenes.png'), cfg.seed)}")
    if args.figure_only:
        return []
    out.save_config(cfg, seeds=[cfg.seed, cfg.setup_seed], argv=argv)
    rows = run_all(cfg, planner)
    out.write_json("results.json", rows)
    out.write_report("Set-up on generated enclosures", report_sections(cfg, rows))
    print(f"outputs in {out.dir} ({out.elapsed():.0f} s)")
    return rows


if __name__ == "__main__":
    main()
