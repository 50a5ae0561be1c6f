"""Fields that serve the search: the COAR02 of the search after a set-up, two objectives.

For each scene the set-up runs twice with the same seed and budget, once ranking solved
settings as before issue 24 (COAR02 alone, eq. 26: ``c / (1 + c)``, lowest first: the
``"coar"`` objective, kept here only as the reference) and once as now
(:func:`agents.setup.objective.solved_score`: more of the first generation of two-link
permutations succeeding, then COAR02, then robustness: ``"generation"``). From each solved
set-up a heuristic design search (:func:`agents.heuristic_search.heuristic_search`) runs with
the same budget, and the table gives its successes and their COAR02 distribution (how many
above 0.01, the median, the 90th percentile): a COAR term of eq. (25) that is 0 for every
design tells no designs apart.

Run ``python -m experiments.setup_coar [--quick] [--scenes A B ...] [--out DIR]``; outputs go to
``experiments/results/setup_coar/``. Units: cm, s.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

import agents.setup.objective as objective
from agents.heuristic_search import SearchSettings, heuristic_search
from agents.setup import SetupSettings, setup_scene
from agents.setup.objective import Robustness
from experiments.common import Output, experiment_parser, markdown_table
from experiments.setup_benchmark import load

NAME = "setup_coar"

OBJECTIVES = ("coar", "generation")
"""The two rankings of solved settings compared: before issue 24, and now."""


@dataclass(frozen=True)
class CoarConfig:
    """The comparison's settings.

    Attributes:
        scenes: benchmark or shipped scene names.
        time_limit: the set-up's seconds per scene and objective, s, or None (the default: a
            trial budget and the planner's sample budget, so the run is the same on any
            machine, however loaded).
        budget: its trial budget.
        patience: once solved, trials without a better score before it stops.
        seed: the set-up's seed.
        search_budget: evaluations of the search from each solved set-up.
        step: the search's permutation step, cm.
        threshold: the COAR02 a design's must exceed to count.
        plan_samples: the planner's sample budget (None: the set-up's default).
    """

    scenes: tuple[str, ...] = ("cabinet", "oven", "figure7")
    time_limit: float | None = None
    budget: int = 400
    patience: int = 200
    seed: int = 0
    search_budget: int = 1000
    step: float = 10.0
    threshold: float = 0.01
    plan_samples: int | None = None


QUICK = CoarConfig(scenes=("cabinet",), budget=30, patience=10, search_budget=30, plan_samples=2000)


def coar_only(coar: float, robustness: Robustness) -> float:
    """The ranking of solved settings before issue 24: COAR02 alone, ``c / (1 + c)``."""
    c = coar if math.isfinite(coar) else 1e9
    return c / (1.0 + c)


def run_one(cfg: CoarConfig, name: str, which: str) -> dict[str, Any]:
    """Set up ``name`` with one objective, then search from it."""
    settings = SetupSettings(
        budget=cfg.budget,
        time_limit=cfg.time_limit,
        seed=cfg.seed,
        patience=cfg.patience,
        plan_samples=cfg.plan_samples,
    )
    kept = objective.solved_score
    if which == "coar":  # trial_score reads the module's solved_score when it scores a trial
        objective.solved_score = coar_only  # type: ignore[assignment]
    try:
        result = setup_scene(load(name), settings=settings)
    finally:
        objective.solved_score = kept  # type: ignore[assignment]
    rob = result.robustness
    row: dict[str, Any] = {
        "scene": name,
        "objective": which,
        "solved": result.solved,
        "trials": len(result.trials),
        "coar": result.best_trial.coar if result.solved else None,
        "generation": None if rob is None else f"{rob.generation}/{rob.generation_size}",
        "robust": None if rob is None else f"{rob.perturbed}/{rob.perturbations}",
    }
    if not result.solved:
        return row
    search = heuristic_search(
        result.scene,
        SearchSettings(step=cfg.step, budget=cfg.search_budget),
        store=":memory:",
        progress=False,
    )
    coars = np.array([r.evaluation.coar for r in search.successes()], float)
    row |= {
        "tested": len(search.records),
        "successes": len(coars),
        "above": int(np.sum(coars > cfg.threshold)),
        "median": float(np.median(coars)) if len(coars) else None,
        "p90": float(np.percentile(coars, 90)) if len(coars) else None,
    }
    return row


def _f(v: Any, digits: int = 3) -> str:
    return "-" if v is None else f"{v:.{digits}f}"


def run(cfg: CoarConfig, out: Output, argv: list[str] | None = None) -> list[dict[str, Any]]:
    """Run the comparison and write ``results.md`` and ``results.json``."""
    out.save_config(cfg, seeds=[cfg.seed], argv=argv)
    rows = []
    for name in cfg.scenes:
        for which in OBJECTIVES:
            row = run_one(cfg, name, which)
            rows.append(row)
            print(row, flush=True)
    out.write_json("results.json", rows)
    table = markdown_table(
        ["scene", "objective", "set-up", "COAR02", "generation", "robust", "search: tested",
         "successes", f"COAR02 > {cfg.threshold:g}", "median COAR02", "90th pct"],
        [[f"`{r['scene']}`", r["objective"], "solved" if r["solved"] else "not solved",
          _f(r["coar"]), r["generation"] or "-", r["robust"] or "-", r.get("tested", "-"),
          r.get("successes", "-"), r.get("above", "-"), _f(r.get("median")),
          _f(r.get("p90"))] for r in rows],
    )  # fmt: skip
    limit = "" if cfg.time_limit is None else f"{cfg.time_limit:g} s or "
    head = (
        f"Set-up: {limit}{cfg.budget} trials, patience {cfg.patience}, seed "
        f"{cfg.seed}, one core; then a heuristic search of {cfg.search_budget} evaluations "
        f"({cfg.step:g} cm moves). `coar`: solved settings ranked by COAR02 alone (before "
        "issue 24); `generation`: by the first generation's successes, then COAR02, then "
        "robustness (now)."
    )
    out.write_report("COAR02 of the search after a set-up, two objectives", [head, table])
    return rows


def main(argv: list[str] | None = None) -> list[dict[str, Any]]:
    """Parse the command line, run, and print where the outputs went."""
    parser = experiment_parser(NAME, __doc__)
    parser.add_argument("--scenes", nargs="+", help="scene names (default: cabinet oven figure7)")
    args = parser.parse_args(argv)
    cfg = QUICK if args.quick else CoarConfig()
    if args.scenes:
        cfg = dataclasses.replace(cfg, scenes=tuple(args.scenes))
    out = Output(NAME, args.out, quick=args.quick)
    rows = run(cfg, out, argv)
    print(f"outputs in {out.dir} ({out.elapsed():.0f} s)")
    return rows


if __name__ == "__main__":
    main()
