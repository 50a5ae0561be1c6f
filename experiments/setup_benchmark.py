"""The set-up on enclosures nobody tuned: ``armbox setup`` beside ``calibrate``, then a search.

Each benchmark scene of ``experiments/scenes/`` (written by hand from a use, with a naive set-up:
a straight start pose, one default field, only the opening's pole; none tuned to succeed) and
each shipped scene is set up by :func:`agents.setup.setup_scene` with a fixed budget, on one
core (the compiled evaluator, one thread). The set-up searches the start pose, so the file's
pose is never used: the shipped scenes are solved again from scratch, not from their hand-found
poses. Beside it, today's :func:`agents.setup.calibrate.calibrate` on the same scene as
written (its default grid of 10 field settings, the file's start pose).

Per scene: solved or not; trials, test trajectories (evaluations) and wall time to the first
solved trial; the final COAR02 (eq. 26) and robustness (perturbed starts that succeed, the
first generation of two-link permutations that succeed); and from each solved set-up a full
heuristic design search (designs tested, successes, the best design by eq. 25 with all k = 1
and its P, with a picture). An unsolved scene gets the diagnosis and a picture of its furthest
attempt, and then what ``armbox setup`` does with it (:func:`agents.setup.setup_with_fallback`
with the same budget: the initial design with its share, then the checked changes — a shorter
link 1, longer links, one link more, moved bases): the change that works, if one does, or
the planner's verdict on each.

Run ``python -m experiments.setup_benchmark [--quick] [--out DIR] [--scenes A B ...]``; outputs
go to ``experiments/results/setup_benchmark/``. ``--generated N [--seed S ...]`` runs the
generated enclosures instead (:mod:`experiments.generated_benchmark`, with the same flags).
Units: cm, rad, s.
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time
from dataclasses import dataclass
from typing import Any

from agents.heuristic_search import SearchSettings, heuristic_search
from agents.setup import SetupSettings, setup_scene
from agents.setup.calibrate import calibrate
from agents.setup.diagnosis import diagnose, draw_best, recorded_best
from agents.setup.fallback import setup_with_fallback
from agents.setup.run import SetupResult
from armbox_gym.core.metrics import format_measure
from armbox_gym.scene.library import list_scenes, load_scene
from armbox_gym.scene.model import Scene
from armbox_gym.scene.toml_io import write_scene
from armbox_gym.sim.evaluation import evaluate_design
from experiments.benchmark_scenes import BENCHMARK_SCENES, benchmark_scene_path
from experiments.common import Output, compact_png, experiment_parser, markdown_table

NAME = "setup_benchmark"


@dataclass(frozen=True)
class BenchmarkConfig:
    """The benchmark's settings.

    Attributes:
        scenes: the scenes: benchmark scene names, then shipped scene names.
        time_limit: the set-up's wall-time budget per scene, s (None: the trial budget only,
            and the planner's a sample budget: the same results on any machine).
        budget: its trial budget per scene: a cap so high that the time limit ends every run
            (the batched set-up reached the old 20,000 in about 30 s).
        patience: once solved, trials without a better score before it stops.
        seed: the set-up's seed.
        search_budget: evaluations of the heuristic search from each solved set-up.
        step: that search's permutation step, cm.
        fallback: run ``armbox setup``'s fallback on each scene the set-up left unsolved.
    """

    scenes: tuple[str, ...] = (*BENCHMARK_SCENES, *list_scenes())
    time_limit: float | None = 60.0
    budget: int = 200000
    patience: int = 300
    seed: int = 0
    search_budget: int = 3000
    step: float = 10.0
    fallback: bool = True


QUICK = BenchmarkConfig(
    scenes=("duct_30", "cabinet", "figure7"), time_limit=None, budget=60, patience=10,
    search_budget=60,
)  # fmt: skip


def _budget_text(cfg: BenchmarkConfig) -> str:
    """``"60 s or 200000 trials"``, or the trials alone without a time limit."""
    trials = f"{cfg.budget} trials"
    return trials if cfg.time_limit is None else f"{cfg.time_limit:g} s or {trials}"


def load(name: str) -> Scene:
    """A benchmark scene by name, or a shipped one (start pose unchecked: it is searched)."""
    if name in BENCHMARK_SCENES:
        return load_scene(benchmark_scene_path(name), check_start=False)
    return load_scene(name, check_start=False)


def run_calibrate(name: str) -> dict[str, Any]:
    """Today's ``armbox calibrate`` (default grid) on the scene as written."""
    scene = load_scene(benchmark_scene_path(name)) if name in BENCHMARK_SCENES else load_scene(name)
    t = time.perf_counter()
    res = calibrate(scene)
    row = res.best_row
    common = res.common_failure()
    return {
        "solved": res.succeeded,
        "settings": len(res.rows),
        "seconds": time.perf_counter() - t,
        "coar": None if row is None else row.coar,
        "failure": None if common is None else f"{common[0].value} at step {common[3][0]}",
    }


def run_search(cfg: BenchmarkConfig, result: SetupResult) -> dict[str, Any]:
    """The heuristic design search from a solved set-up's scene and design."""
    t = time.perf_counter()
    search = heuristic_search(
        result.scene,
        SearchSettings(step=cfg.step, budget=cfg.search_budget),
        store=":memory:",
        progress=False,
    )
    ranked = search.ranked()
    best = ranked[0] if ranked else None
    return {
        "tested": len(search.records),
        "successes": len(search.successes()),
        "stop": search.stop_reason,
        "best_design": None if best is None else list(best.record.design),
        "best_p": None if best is None else best.score,
        "best_dof": None if best is None else best.record.evaluation.dof,
        "seconds": time.perf_counter() - t,
    }


def run_fallback(cfg: BenchmarkConfig, scene: Scene, settings: SetupSettings) -> dict[str, Any]:
    """``armbox setup``'s fallback on a scene the set-up left unsolved: what it tried and chose.

    ``solved`` is True when a change of the design or base was solved (``change``, its label,
    ``design`` and ``base``; ``search``, the heuristic search from it); ``tried`` has one line
    per attempt, the initial design's first.
    """
    found = setup_with_fallback(scene, settings=settings)
    change = found.change
    search = None if not found.solved or found.result is None else run_search(cfg, found.result)
    return {
        "search": search,
        "solved": found.solved,
        "kind": None if change is None else change.kind,
        "change": None if change is None else change.label,
        "design": None if change is None else [float(v) for v in change.design],
        "base": None if change is None else [float(v) for v in change.base],
        "tried": found.tried(),
        "seconds": found.seconds,
    }


def run_scene(cfg: BenchmarkConfig, out: Output, name: str) -> dict[str, Any]:
    """Set up one scene, calibrate it, search from it; pictures and the tuned scene written."""
    scene = load(name)
    settings = SetupSettings(
        budget=cfg.budget, time_limit=cfg.time_limit, seed=cfg.seed, patience=cfg.patience
    )
    result = setup_scene(scene, settings=settings)
    best = result.best_trial
    first = None if result.first_solved is None else result.trials[result.first_solved]
    rob = result.robustness
    row: dict[str, Any] = {
        "scene": name,
        "dof": len(result.design),
        "design": list(result.design),
        "solved": result.solved,
        "trials": len(result.trials),
        "evaluations": result.evaluations,
        "seconds": result.seconds,
        "first_trial": None if first is None else first.number,
        "first_evaluations": result.evaluations_to_first_solved(),
        "first_seconds": None if first is None else first.elapsed,
        "coar": best.coar if result.solved else None,
        "robust": None if rob is None else f"{rob.perturbed}/{rob.perturbations}",
        "generation": None if rob is None else f"{rob.generation}/{rob.generation_size}",
        "outcomes": result.outcome_counts(),
        "calibrate": run_calibrate(name),
    }
    ev = recorded_best(result)
    if result.solved:
        write_scene(result.scene, out.path(f"{name}-setup.toml"), header="# armbox setup\n")
        picture = out.path(f"{name}-setup.png")
        draw_best(result, picture, ev)
        row["search"] = search = run_search(cfg, result)
        if search["best_design"] is not None:
            best_ev = evaluate_design(result.scene, search["best_design"], record=True)
            from armbox_gym.render import draw_evaluation

            compact_png(draw_evaluation(result.scene, best_ev, out.path(f"{name}-best.png")))
    else:
        picture = out.path(f"{name}-furthest.png")
        draw_best(result, picture, ev)
        row["diagnosis"] = diagnose(result).text()
        if cfg.fallback and name in BENCHMARK_SCENES:
            row["fallback"] = run_fallback(cfg, scene, settings)
    compact_png(picture)
    print(
        f"{name}: {'solved' if result.solved else 'NOT solved'} in {len(result.trials)} trials "
        f"({result.seconds:.1f} s); first at {row['first_trial']} "
        f"({format_measure(row['first_seconds'], 1)} s); calibrate "
        f"{'solved' if row['calibrate']['solved'] else 'failed'}",
        flush=True,
    )
    return row


def _fmt_s(v: float | None) -> str:
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.1f}"


def report_sections(cfg: BenchmarkConfig, rows: list[dict[str, Any]]) -> list[str]:
    """The report's sections: the set-up table, the search table, the diagnoses."""
    bench = [r for r in rows if r["scene"] in BENCHMARK_SCENES]
    solved = sum(r["solved"] for r in bench)
    fell = [r for r in bench if "fallback" in r]
    changed = sum(r["fallback"]["solved"] for r in fell)
    quick60 = sum(
        r["solved"] and r["first_seconds"] is not None and r["first_seconds"] <= 60 for r in bench
    )
    head = (
        f"Budget per scene: {_budget_text(cfg)} on one core "
        f"(patience {cfg.patience} trials once solved), seed {cfg.seed}. "
        f"**{solved} of {len(bench)} benchmark scenes solved**, {quick60} with the first solved "
        f"trial within 60 s; {changed} more by `armbox setup` with a changed design or base "
        "(its fallback, below); the shipped scenes are set up from a searched start pose (their "
        "files' hand-found poses are not used; the first trial tries each file's own fields, "
        "as for every scene). `calibrate` is today's grid (10 field settings) on the scene as "
        "written. Robust: successes among 8 starts perturbed by 0.03 rad per joint; generation: "
        "successes among the first generation of two-link permutations (10 cm)."
    )
    table = markdown_table(
        ["scene", "DOF", "calibrate", "set-up", "trials to first", "evaluations to first",
         "s to first", "trials", "s", "COAR02", "robust", "generation"],
        [
            [
                f"`{r['scene']}`", r["dof"],
                "solved" if r["calibrate"]["solved"] else f"no ({r['calibrate']['failure']})",
                "**solved**" if r["solved"] else "not solved",
                r["first_trial"], r["first_evaluations"], _fmt_s(r["first_seconds"]),
                r["trials"], _fmt_s(r["seconds"]), r["coar"], r["robust"], r["generation"],
            ]
            for r in rows
        ],
        digits=3,
    )  # fmt: skip
    fallback = markdown_table(
        ["scene", "armbox setup", "the change it wrote", "s", "tried"],
        [
            [
                f"`{r['scene']}`",
                "**solved with a change**" if r["fallback"]["solved"] else "not solved",
                r["fallback"]["change"] or "-", _fmt_s(r["fallback"]["seconds"]),
                "<br>".join(r["fallback"]["tried"]),
            ]
            for r in fell
        ],
    )  # fmt: skip
    searched = [(f"`{r['scene']}`", r["search"]) for r in rows if "search" in r] + [
        (f"`{r['scene']}` ({r['fallback']['kind']})", r["fallback"]["search"])
        for r in fell
        if r["fallback"].get("search")
    ]
    search = markdown_table(
        ["scene", "designs tested", "successes", "stop", "best design (cm)", "DOF", "P"],
        [
            [
                label, found["tested"], found["successes"], found["stop"],
                "-" if found["best_design"] is None
                else ", ".join(f"{v:g}" for v in found["best_design"]),
                found["best_dof"], found["best_p"],
            ]
            for label, found in searched
        ],
        digits=3,
    )  # fmt: skip
    pictures = "\n".join(
        f"![{r['scene']}]({r['scene']}-{'setup' if r['solved'] else 'furthest'}.png)" for r in rows
    )
    diagnoses = "\n\n".join(
        f"### `{r['scene']}`\n\n```\n{r['diagnosis']}\n```" for r in rows if "diagnosis" in r
    )
    return [
        head,
        "## Set-up and calibrate\n\n" + table,
        f"## `armbox setup` on the unsolved benchmark scenes (its fallback, {_budget_text(cfg)})"
        f"\n\n**{changed} of {len(fell)} solved with a changed design or base.** Each ran "
        "the initial design again with its share of the budget, then the checked changes, each "
        "proven by the motion planner first (a change with no path in its budget is ruled "
        "out without the controller).\n\n" + (fallback if fell else "None unsolved."),
        f"## Heuristic search from each solved set-up ({cfg.search_budget} evaluations at most, "
        f"{cfg.step:g} cm moves; P by eq. 25, all k = 1)\n\n" + search,
        "## Diagnoses of the unsolved scenes\n\n" + (diagnoses or "None."),
        "## Pictures (best attempt of each set-up)\n\n" + pictures,
    ]


def run(cfg: BenchmarkConfig, out: Output, argv: list[str] | None = None) -> list[dict[str, Any]]:
    """Run the benchmark and write its outputs."""
    out.save_config(cfg, seeds=[cfg.seed], argv=argv)
    rows = [run_scene(cfg, out, name) for name in cfg.scenes]
    out.write_json("results.json", rows)
    out.write_report("Set-up on enclosures nobody tuned", report_sections(cfg, rows))
    return rows


def main(argv: list[str] | None = None) -> list[dict[str, Any]]:
    """Parse the command line, run, and print where the outputs went."""
    words = sys.argv[1:] if argv is None else list(argv)
    if any(w == "--generated" or w.startswith("--generated=") for w in words):
        from experiments.generated_benchmark import main as generated_main

        return generated_main(words)  # the generated enclosures: their benchmark, same flags
    parser = experiment_parser(NAME, __doc__)
    parser.add_argument("--scenes", nargs="+", help="scene names (default: all)")
    parser.add_argument(
        "--generated",
        type=int,
        metavar="N",
        help="instead, N generated enclosures: python -m experiments.generated_benchmark "
        "with the same flags (--seed, --time, --planner, --workers...)",
    )
    args = parser.parse_args(argv)
    cfg = QUICK if args.quick else BenchmarkConfig()
    if args.scenes:
        cfg = dataclasses.replace(cfg, scenes=tuple(args.scenes))
    out = Output.from_args(NAME, args)
    rows = run(cfg, out, argv)
    print(f"outputs in {out.dir} ({out.elapsed():.0f} s)")
    return rows


if __name__ == "__main__":
    main()
