"""Fit the free parameters of example1 and unibody to the paper's Example 1 and 2 counts.

The command line and the run: ``python -m experiments.fit_paper`` (see the package).
"""

from __future__ import annotations

import json
from typing import Any

from armbox_gym.scene.library import SCENE_DIR
from experiments.common import Output, experiment_parser, markdown_table
from experiments.fit_paper.fig14 import contracted_setup, contracted_start, fig14_section
from experiments.fit_paper.objective import (
    BAND,
    BAND_WEIGHT,
    KIND_PENALTY,
    PAPER_EXAMPLE1,
    PAPER_UNIBODY,
    PLAIN_WEIGHT,
    TARGET,
)
from experiments.fit_paper.report import coupling_note, draw_fitted, format_count, report_rows
from experiments.fit_paper.study import TRIALS, best_loadable, fit, within_target
from experiments.fit_paper.trial import BUDGET_FACTOR, PROBLEMS, UNGUARDED, UNIBODY_BUDGET_FACTOR

NAME = "fit_paper"


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = experiment_parser(NAME, __doc__)  # its first line is the package's
    parser.add_argument(
        "--trials", type=int, default=None, help=f"trials per fit, in total (default {TRIALS})"
    )
    parser.add_argument("--which", choices=("example1", "unibody", "both"), default="both")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--ship",
        action="store_true",
        help="also copy the best scenes into armbox_gym/scene/shipped/ (*_fitted.toml)",
    )
    args = parser.parse_args(argv)
    out = Output.from_args(NAME, args)
    budget = 60 if args.quick else None
    names = ("example1", "unibody") if args.which == "both" else (args.which,)
    trials = {n: 3 if args.quick else (args.trials or TRIALS[n]) for n in names}
    out.save_config(
        {
            "trials": trials,
            "which": list(names),
            "budget": budget,
            "kind_penalty": KIND_PENALTY,
            "budget_factor": BUDGET_FACTOR,
        },
        seeds=[args.seed],
        argv=argv,
        paper={"example1": PAPER_EXAMPLE1, "unibody": PAPER_UNIBODY},
    )
    storage = f"sqlite:///{out.path('fit.sqlite')}"
    summary: dict[str, Any] = {}
    sections = [
        "The free parameters of `example1` and `unibody` (geometry the paper does not give, "
        "field settings, poles, start pose) fitted with Optuna TPE so that the full heuristic "
        "search reproduces the paper's counts (Examples 1 and 2). Objective: over the paper's "
        f"counts, {BAND_WEIGHT:g} x the squared amount by which |log((ours+1)/(paper+1))| "
        f"exceeds log({BAND:g}), plus {PLAIN_WEIGHT:g} x the plain squared log-ratios, plus "
        f"{KIND_PENALTY} if Example 1's chosen design is not 4-DOF with every kept link within "
        "40 cm of the initial design (half as much if it is 4-DOF but moves a link further), "
        f"and {KIND_PENALTY} if the initial design does not succeed. Each "
        f"search is guarded by a budget of {BUDGET_FACTOR} x the paper's designs tested "
        f"({UNIBODY_BUDGET_FACTOR} x in unibody). "
        "Target: every count within a factor of 1.5."
    ]
    for name in names:
        problem = PROBLEMS[name]
        study = fit(problem, trials[name], storage, args.seed, budget)
        best = best_loadable(problem, study)
        counts = best.user_attrs["counts"]
        original = study.trials[0].user_attrs["counts"]
        summary[name] = {
            "value": best.value,
            "trial": best.number,
            "params": best.params,
            "counts": counts,
            "original": original,
            "trials": len(study.trials),
        }
        scene = problem.build(best.params)
        if not args.quick:
            from armbox_gym.scene.toml_io import write_scene

            header = (
                f"# {name} fitted to the paper's counts by experiments/fit_paper.py "
                f"(trial {best.number}, objective {best.value:.3f}).\n"
                f"# Parameters: {json.dumps(best.params)}\n\n"
            )
            write_scene(scene, out.path(f"{name}_fitted.toml"), header=header)
            if args.ship:
                write_scene(scene, SCENE_DIR / f"{name}_fitted.toml", header=header)
        picture = draw_fitted(scene, out, name)
        rows = report_rows(counts, problem.paper, original)
        part = [
            f"## {name}_fitted\n\nBest of {len(study.trials)} trials: trial "
            f"{best.number}, {within_target(counts, problem.paper)} of {len(problem.paper)} "
            f"counts within {TARGET:g}x (the most of any trial), objective {best.value:.3f} "
            f"among those (the original scene: {study.trials[0].value:.3f}).\n\n"
            + markdown_table(
                ["count", "fitted", "paper", "relative error", "within 1.5x", f"{name} (original)"],
                rows,
            )
        ]
        if "winner" in counts:
            w = counts["winner"]
            part.append(
                f"Chosen design (eq. 25, all k = 1): {w['design']} cm, {w['dof']} DOF, "
                f"COAR02 {w['coar']:.2f}, S02 {w['steps']}; of the paper's kind: "
                f"{'yes' if w['ok'] else 'no'} (the paper: design 22, "
                "(100, 130, 105, 0, 60) cm, 4 DOF, COAR02 0.17, S02 116)."
            )
        part.append(
            "Parameters:\n\n"
            + markdown_table(
                ["parameter", "fitted", "meaning"],
                [[q.name, best.params[q.name], q.doc] for q in problem.space],
            )
        )
        if counts["stop_reason"] == "budget" and not args.quick:
            free = problem.measure(scene, UNGUARDED)
            summary[name]["unguarded"] = free
            part.append(
                "The fit's searches stopped at the budget guard; run to its own stop, the same "
                "scene gives: "
                + ", ".join(f"{k} {format_count(free[k])}" for k in problem.paper)
                + f" ({free['stop_reason']}). The fit matched the counts of a search cut off at "
                "the guard, not those of a whole search."
            )
        if picture:
            part.append(f"![{name}_fitted]({picture})")
        part.append(coupling_note(name, study))
        sections += part
    if not args.quick:
        fig14 = contracted_start()
        setup = contracted_setup()
        summary["fig14"] = fig14
        summary["fig14_setup"] = setup
        sections.append(fig14_section(fig14, setup))
    out.write_json("best_params.json", summary)
    out.write_report("Scenes fitted to the paper's Examples 1 and 2", sections)
    return summary
