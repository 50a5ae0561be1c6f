"""Example 2 of the paper: the heuristic search in a unibody interior, and its reduced variant.

The (90, 120, 95, 50, 40) cm 5-DOF initial design in the unibody automobile interior of Fig. 4,
with a local attractor at the bottom of the opening to help the arm unfold; 10 cm moves, two
links at a time (section 6.2). The paper: 3,123 trajectories tested, 2,189 new designs, 104 of
them 4-DOF. The *reduced heuristic search* takes length only from link 4; the paper: it "quickly
yielded 15 four-DOF designs" (Fig. 17).

Writes to ``experiments/results/example_search_2/``: ``results.md`` (both searches' counts beside
the paper's, the best designs in each measure, the top of the ranking), ``unibody_table.csv`` and
``unibody_reduced_table.csv``, the galleries and chosen designs (``*_gallery.png``,
``*_chosen.png``), ``config.json``, and the resumable stores ``*.sqlite`` (git-ignored).

Run ``python -m experiments.example_search_2 [--workers 2] [--budget N] [--resume]``.
"""

from __future__ import annotations

from typing import Any

from experiments import search_report as sr
from experiments.common import Output, experiment_parser, markdown_table

NAME = "example_search_2"
SEARCH_NAMES = ("unibody", "unibody_reduced")
QUICK_BUDGET = 30
"""Evaluations per search of a ``--quick`` run."""
LINK = 3
"""The reduced search's link (0-based): link 4."""


def _link_removed(result: Any, link: int) -> int:
    """Successful designs whose given link (0-based) is 0 cm: that link's DOF removed."""
    return sum(1 for r in result.successes() if len(r.design) > link and r.design[link] == 0)


def outcomes_by_length(result: Any, link: int) -> str:
    """Markdown: how the designs tested fared, by the length of one link (0-based), cm."""
    from armbox_gym.core.types import Outcome

    counts: dict[float, dict[str, int]] = {}
    for r in result.records:
        row = counts.setdefault(r.design[link], {})
        row[r.evaluation.outcome.value] = row.get(r.evaluation.outcome.value, 0) + 1
    names = [o.value for o in Outcome if any(o.value in c for c in counts.values())]
    rows = [
        [f"{length:g}", *(c.get(n, 0) for n in names)]
        for length, c in sorted(counts.items(), reverse=True)
    ]
    return markdown_table([f"L{link + 1} (cm)", *names], rows)


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = experiment_parser(NAME, __doc__)
    parser.add_argument(
        "--budget", type=int, default=None, help="evaluations per search (default: converge)"
    )
    parser.add_argument("--top", type=int, default=10, help="ranked rows shown per search")
    parser.add_argument("--resume", action="store_true", help="continue the stored searches")
    args = parser.parse_args(argv)
    budget = QUICK_BUDGET if args.quick and args.budget is None else args.budget
    out = Output.from_args(NAME, args)
    specs = {name: sr.SEARCHES[name] for name in SEARCH_NAMES}
    out.save_config(
        {
            "searches": {n: {"scene": s.scene, "search": s.settings} for n, s in specs.items()},
            "budget": budget,
            "workers": args.workers,
        },
        argv=argv,
        paper={n: s.paper for n, s in specs.items()},
    )
    results, summaries = {}, {}
    with sr.make_backend(args.workers) as backend:
        for name in SEARCH_NAMES:
            result = sr.run_search(name, out, backend, budget, args.resume, not args.quick)
            summary = sr.summarize(result)
            summary["link4_removed"] = _link_removed(result, LINK)
            results[name], summaries[name] = result, summary
            result.to_csv(out.path(f"{name}_table.csv"))
    out.write_json(
        "summary.json", {n: {"ours": summaries[n], "paper": specs[n].paper} for n in SEARCH_NAMES}
    )
    columns = {
        "unibody": (summaries["unibody"], specs["unibody"].paper),
        "reduced (link 4)": (summaries["unibody_reduced"], specs["unibody_reduced"].paper),
    }
    full, reduced = summaries["unibody"], summaries["unibody_reduced"]
    sections = [
        "The paper's Example 2: the heuristic search (section 4) from the "
        "(90, 120, 95, 50, 40) cm design in the unibody interior with a local attractor at the "
        "bottom of the opening; 10 cm moves. The reduced search only takes length from link 4. "
        "Budget: "
        + ("none, both run to convergence as in the paper." if budget is None else f"{budget}."),
        "## Counts\n\n" + sr.counts_table(columns),
        f"Successes by DOF: full search {full['successes_by_dof']}, reduced search "
        f"{reduced['successes_by_dof']}. Successful 4-DOF designs with link 4 removed: "
        f"{full['link4_removed']} in the full search, {reduced['link4_removed']} in the "
        "reduced one (the paper: 15 from the reduced search).",
    ]
    for name in SEARCH_NAMES:
        result = results[name]
        gallery, chosen = sr.draw_best(result, out, name, top=4 if args.quick else 8)
        part = [
            f"## {name}: best in each measure\n\n" + sr.best_by_measure(result),
            f"## {name}: ranking (Table 1 format, eq. 25, all k = 1)\n\n"
            + result.to_markdown(top=args.top)
            + f"\nEvery success is in `{name}_table.csv` (written by each run; not committed "
            "for the full search, 2,500 rows).",
        ]
        if gallery:
            part.append(f"![{name} gallery]({gallery})\n\n![{name} chosen]({chosen})")
        sections += part
    sections.append(
        "## Reading the reduced search\n\nThe reduced search moves 10 cm out of link 4 per "
        "generation and, like the full search, stops when no new permutation succeeds (section "
        "4). The designs it tested, by the length of link 4:\n\n"
        + outcomes_by_length(results["unibody_reduced"], LINK)
        + f"\nThe full search found {full['link4_removed']} successful designs with link 4 "
        "removed, so they exist; the reduced search can only reach them through designs with "
        "a short link 4, where joints 4 and 5 (both obstacle-avoidance points, both repelled) "
        "sit close together, and those crash or only hit."
    )
    out.write_report("Example 2: heuristic design search in the unibody interior", sections)
    print(sr.counts_table(columns), end="")
    print(f"outputs in {out.dir}/")
    return summaries


if __name__ == "__main__":
    main()
