"""Example 1 of the paper: the heuristic design search in the example1 enclosure (section 6.1).

The (100, 110, 75, 60, 50) cm 5-DOF initial design in the enclosure built from primitives
(Figs. 8-9), 10 cm moves, two links at a time, links may shrink to zero (a removed DOF). The
paper: 3,326 designs tested, 31 new designs (Table 1, Fig. 15), 9 of 174 minor-hit designs led to
successes, three 4-DOF designs; with eq. (25), all k = 1, design 22 is chosen (P = 1.97,
Fig. 16).

Writes to ``experiments/results/example_search_1/``: ``results.md`` (the counts beside the
paper's, the designs best in each measure, the top of the Table 1 style ranking), ``table.csv``
(every success, ranked), ``example1_gallery.png`` (the best-ranked designs, Fig. 15),
``example1_chosen.png`` (rank 1 with its COAR plot, Fig. 16), ``config.json``, and the
resumable search store ``example1.sqlite`` (git-ignored).

Run ``python -m experiments.example_search_1 [--workers 2] [--budget N] [--resume]``.
"""

from __future__ import annotations

from typing import Any

from armbox_gym.core.design_space import format_design
from experiments import search_report as sr
from experiments.common import Output, experiment_parser

NAME = "example_search_1"
QUICK_BUDGET = 40
"""Evaluations of a ``--quick`` run."""


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = experiment_parser(NAME, __doc__)
    parser.add_argument(
        "--budget", type=int, default=None, help="evaluations at most (default: to convergence)"
    )
    parser.add_argument("--top", type=int, default=12, help="ranked rows shown in results.md")
    parser.add_argument("--resume", action="store_true", help="continue the stored search")
    args = parser.parse_args(argv)
    budget = QUICK_BUDGET if args.quick and args.budget is None else args.budget
    out = Output.from_args(NAME, args)
    spec = sr.SEARCHES["example1"]
    out.save_config(
        {"scene": spec.scene, "search": spec.settings, "budget": budget, "workers": args.workers},
        argv=argv,
        paper=spec.paper,
    )
    with sr.make_backend(args.workers) as backend:
        result = sr.run_search("example1", out, backend, budget, args.resume, not args.quick)
    summary = sr.summarize(result)
    out.write_json("summary.json", {"ours": summary, "paper": spec.paper})
    result.to_csv(out.path("table.csv"))
    gallery, chosen = sr.draw_best(result, out, "example1", top=4 if args.quick else 8)
    ranked = result.ranked(top=1)
    pick = (
        f"With eq. (25), all k = 1, rank 1 is {format_design(ranked[0].record.design)} cm "
        f"(P = {ranked[0].score:.2f}); the paper chose its design 22, a 4-DOF design "
        "(P = 1.97). P is normalised by each search's own maxima, so the two P values are "
        "not on one scale."
        if ranked
        else "No successful design."
    )
    sections = [
        "The paper's Example 1: the heuristic search (section 4) from the "
        "(100, 110, 75, 60, 50) cm design, 10 cm moves, two links at a time, links may reach "
        "0 cm (a removed DOF). Budget: "
        + ("none, run to convergence as in the paper." if budget is None else f"{budget}."),
        "## Counts\n\n" + sr.counts_table({"example1": (summary, spec.paper)}),
        "Minor hits that led to a success: minor-hit designs that are the parent of at least "
        f"one successful design. Successes by DOF: {summary['successes_by_dof']}.",
        "## Best in each measure\n\n" + sr.best_by_measure(result),
        "## Ranking (Table 1 format, eq. 25, all k = 1)\n\n"
        + result.to_markdown(top=args.top)
        + f"\n{pick} Every success is in `table.csv`.",
    ]
    if gallery:
        sections.append(
            f"## The best-ranked designs (Fig. 15) and the chosen one (Fig. 16)\n\n"
            f"![gallery]({gallery})\n\n![chosen]({chosen})"
        )
    sections.append(
        "## Why our counts differ\n\nOur example1 is built from the paper's primitives, but "
        "its exact geometry, field settings and speeds are not given in the paper; our "
        "enclosure lets far more designs through (the paper's 31 successes among 3,326 against "
        "our counts above). The search rules are the paper's: see `agents/search/algorithm.py`."
    )
    out.write_report("Example 1: heuristic design search in example1", sections)
    print(sr.counts_table({"example1": (summary, spec.paper)}), end="")
    print(f"outputs in {out.dir}/")
    return summary


if __name__ == "__main__":
    main()
