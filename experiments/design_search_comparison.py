"""Heuristic search vs MaskablePPO vs uniform random moves on ``ArmBoxDesign-v0``.

For each scene (default ``example1`` and ``unibody``) every searcher gets the same budget of
**distinct designs evaluated** (a test trajectory is the cost; a revisit is free):

* ``heuristic``: the paper's search (section 4) with the env's step, deterministic, run once;
* ``random``: uniformly random allowed moves not yet seen in the episode
  (:func:`agents.rl.random_design_search`), one run per seed;
* ``maskable_ppo``: sb3-contrib's MaskablePPO, trained on the design env with
  ``train_fraction`` of the budget (:func:`agents.rl.train_design_agent`), then rolled out for
  the rest (:func:`agents.rl.run_design_agent`); its training evaluations count.

Designs are scored with eq. (25), all k = 1, normalised by **fixed** values, the initial
design's own measures (:meth:`armbox_gym.envs.design.ArmBoxDesignEnv.score`, the design env's
reward), so every searcher's P is on one scale; lower is better and the initial design has
P = 3. For each step (default 20 cm and the paper's 10 cm) every design the moves can reach
(all link lengths on the initial design's lattice with the same total) is evaluated once: the
true optimum, and each searcher's gap to it.

Writes to ``experiments/results/design_search_comparison/``: ``results.md``, ``runs.csv`` (one
row per run), ``best_p_vs_evaluations.png`` (median and range across seeds), ``config.json``,
and the exhaustive evaluations: ``exhaustive_<scene>_<step>cm.sqlite`` (an
:class:`agents.store.ResultStore`, committed as they go, so an interrupted run resumes where it
stopped) and ``exhaustive_<scene>_<step>cm.csv`` (every design's P; both git-ignored).

Run ``python -m experiments.design_search_comparison [--budget 500] [--seeds 0 1 2 3 4]``.
"""

from __future__ import annotations

import csv
import itertools
import math
import statistics
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

from armbox_gym.core.design_space import format_design, normalize
from armbox_gym.core.metrics import format_measure
from armbox_gym.core.types import Design, Evaluation, Outcome
from experiments.common import Output, compact_png, experiment_parser, markdown_table

NAME = "design_search_comparison"
METHODS = ("heuristic", "random", "maskable_ppo")


@dataclass(frozen=True)
class ComparisonConfig:
    """Settings of the comparison (lengths in cm)."""

    scenes: tuple[str, ...] = ("example1", "unibody")
    """Shipped scene names or scene files."""
    steps: tuple[float, ...] = (20.0, 10.0)
    """cm moved per action, for every searcher; one comparison per step."""
    budget: int = 1000
    """Distinct designs each run may evaluate (RL: training + rollout)."""
    seeds: tuple[int, ...] = (0, 1, 2, 3, 4)
    """Seeds of the random and RL runs (the heuristic search is deterministic)."""
    train_fraction: float = 0.6
    """Share of the RL budget spent training."""
    episode_budget: int = 50
    """Moves per design-env episode (random and RL)."""
    max_train_timesteps: int = 50_000
    """Cap on RL training moves (training normally stops at its evaluation share first)."""
    ppo: dict[str, Any] = field(
        default_factory=lambda: {
            "n_steps": 32,
            "batch_size": 32,
            "n_epochs": 10,
            "learning_rate": 1e-3,
        }
    )
    """MaskablePPO keyword arguments: small rollouts, so it updates often within its budget."""
    exhaustive: bool = True
    """Evaluate every reachable design for the true optimum."""
    max_exhaustive: int = 150_000
    """Refuse an exhaustive evaluation larger than this many designs."""

    def __post_init__(self) -> None:
        if self.budget < 2:
            raise ValueError(f"budget must be >= 2 evaluations, got {self.budget}")
        for step in self.steps:
            if not (math.isfinite(step) and step > 0):
                raise ValueError(f"steps must be > 0 cm, got {step}")
        if not self.steps:
            raise ValueError("need at least one step")
        if not 0 < self.train_fraction < 1:
            raise ValueError(f"train_fraction must be in (0, 1), got {self.train_fraction}")
        if not self.seeds:
            raise ValueError("need at least one seed")


QUICK = {"steps": (40.0,), "budget": 24, "seeds": (0, 1), "max_train_timesteps": 200}
"""What ``--quick`` changes: a 330-design lattice, tiny budgets."""


@dataclass
class Run:
    """One searcher's distinct evaluations on one scene, in the order it made them."""

    scene: str
    step: float
    method: str
    seed: int | None
    pairs: list[tuple[Design, Evaluation]]
    seconds: float
    train_evaluations: int = 0
    best_curve: list[float] = field(default_factory=list)
    """Best P after each evaluation (NaN until the first success)."""


# ----------------------------------------------------------------------------- the searchers


def run_heuristic(
    scene: str,
    step: float,
    budget: int | None,
    workers: int = 1,
) -> Run:
    """The paper's heuristic search with the given step and budget.

    Args:
        scene: the scene.
        step: cm per move.
        budget: evaluations at most; None runs it to its own stop rule.
        workers: evaluation processes (the result does not depend on them).
    """
    from agents.heuristic_search import SearchSettings, heuristic_search
    from experiments.search_report import make_backend

    t = time.perf_counter()
    settings = SearchSettings(step=step, budget=budget)
    with make_backend(workers) as backend:
        result = heuristic_search(scene, settings, backend=backend, progress=False)
    pairs = [(normalize(r.design), r.evaluation) for r in result.records]
    return Run(scene, step, "heuristic", None, pairs, time.perf_counter() - t)


def run_random(cfg: ComparisonConfig, scene: str, step: float, seed: int) -> Run:
    """Uniformly random allowed, unseen-in-episode moves."""
    from agents.rl import random_design_search

    t = time.perf_counter()
    pairs = random_design_search(
        scene,
        cfg.budget,
        seed,
        episode_budget=cfg.episode_budget,
        env_kwargs={"step": step},
    )
    return Run(scene, step, "random", seed, pairs, time.perf_counter() - t)


def run_maskable_ppo(cfg: ComparisonConfig, scene: str, step: float, seed: int) -> Run:
    """MaskablePPO: train on a share of the budget, then roll the policy out for the rest."""
    from agents.rl import DesignLog, run_design_agent, train_design_agent

    t = time.perf_counter()
    log = DesignLog()
    env_kwargs = {"step": step}
    model = train_design_agent(
        scene,
        "maskable_ppo",
        total_timesteps=cfg.max_train_timesteps,
        seed=seed,
        episode_budget=cfg.episode_budget,
        log=log,
        max_evaluations=max(1, round(cfg.budget * cfg.train_fraction)),
        env_kwargs=env_kwargs,
        **cfg.ppo,
    )
    n_train = len(log)
    rollout = run_design_agent(
        model,
        scene,
        max(1, cfg.budget - n_train),
        seed,
        episode_budget=cfg.episode_budget,
        env_kwargs=env_kwargs,
    )
    log.limit = None
    for design, ev in rollout:
        log.add(design, ev)
    return Run(
        scene,
        step,
        "maskable_ppo",
        seed,
        log.pairs(),
        time.perf_counter() - t,
        train_evaluations=n_train,
    )


# ----------------------------------------------------------------------------- exhaustive


def lattice(initial: Sequence[float], step: float) -> Iterator[Design]:
    """Every design the two-link moves can reach from ``initial`` (min length 0).

    A move keeps each length's remainder modulo ``step`` and the total; a link can reach
    zero only if its remainder is zero. So the reachable designs are all lengths
    ``r_i + k_i step`` (``k_i >= 0``) with ``sum k_i = (total - sum r_i) / step``: stars and
    bars over the links.
    """
    rest = [math.fmod(x, step) for x in initial]
    units = round((sum(initial) - sum(rest)) / step)
    n = len(initial)
    for bars in itertools.combinations(range(units + n - 1), n - 1):
        ks = [b - a - 1 for a, b in zip((-1, *bars), (*bars, units + n - 1), strict=True)]
        design = normalize(r + k * step for r, k in zip(rest, ks, strict=True))
        if sum(1 for x in design if x > 0) >= 1:
            yield design


def lattice_size(initial: Sequence[float], step: float) -> int:
    """How many designs :func:`lattice` yields."""
    rest = sum(math.fmod(x, step) for x in initial)
    units = round((sum(initial) - rest) / step)
    return math.comb(units + len(initial) - 1, len(initial) - 1)


def _step_name(step: float) -> str:
    return f"{step:g}cm"


def exhaustive(
    scene: str, step: float, scorer: Any, out: Output, workers: int, limit: int
) -> dict[Design, float]:
    """P (fixed normalisers; NaN for a failure) of every design reachable with ``step``.

    Evaluations are committed as they arrive to ``exhaustive_<scene>_<step>cm.sqlite``
    (:class:`agents.store.ResultStore`, a run of kind ``"exhaustive"`` keyed by the scene
    file's hash and the step): a rerun reads them back and evaluates only what is missing, so
    an interrupted enumeration loses nothing. At the end ``exhaustive_<scene>_<step>cm.csv``
    lists every design's P and outcome (a ``key`` line, a header, one row per design).

    Raises:
        ValueError: if the space has more than ``limit`` designs.
    """
    from tqdm import tqdm

    from agents.executors import SceneEvaluator
    from agents.store import ResultStore, canonical_json
    from experiments.search_report import make_backend

    loaded = scorer.scene
    size = lattice_size(loaded.initial_design, step)
    if size > limit:
        raise ValueError(
            f"scene {scene!r} at step {step:g} cm has {size} reachable designs, more than "
            f"max_exhaustive={limit}: use a coarser step or --no-exhaustive"
        )
    stem = f"exhaustive_{loaded.name}_{_step_name(step)}"
    settings = canonical_json({"kind": "exhaustive", "step": step})
    designs = list(lattice(loaded.initial_design, step))
    with ResultStore(out.path(f"{stem}.sqlite")) as db:
        run = db.latest_run(loaded.name, loaded.source_hash, settings)
        run_id = db.create_run(loaded.name, loaded.source_hash, settings) if run is None else run.id
        evaluations = {r.design: r.evaluation for r in db.results(run_id)}
        todo = [(k, d) for k, d in enumerate(designs) if d not in evaluations]
        if todo:
            with make_backend(workers) as backend:
                results = backend.map(SceneEvaluator(loaded), [d for _, d in todo])
                bar = tqdm(
                    results,
                    total=len(todo),
                    desc=f"exhaustive {loaded.name} {step:g} cm",
                    leave=False,
                    mininterval=1.0,
                )
                for (k, design), ev in zip(todo, bar, strict=False):
                    evaluations[design] = db.add_result(run_id, k, design, None, 0, ev).evaluation
            db.mark_finished(run_id)
    scores = {d: float(scorer.score(evaluations[d])) for d in designs}
    n = len(loaded.initial_design)
    with out.path(f"{stem}.csv").open("w", newline="", encoding="utf-8") as f:
        writer = csv.writer(f)
        writer.writerow(["key", f"{loaded.source_hash}:{step!r}"])
        writer.writerow([*(f"L{i + 1}" for i in range(n)), "P", "outcome"])
        for d in designs:
            writer.writerow([*d, repr(scores[d]), str(evaluations[d].outcome)])
    return scores


# ----------------------------------------------------------------------------- scoring


def design_scorer(scene: str, step: float) -> Any:
    """The design env whose ``score`` is eq. (25) with the initial design's measures."""
    from armbox_gym.envs.design import ArmBoxDesignEnv

    return ArmBoxDesignEnv(scene, step=step)


def best_curve(run: Run, scorer: Any) -> list[float]:
    """Best (lowest) P after each of the run's evaluations; NaN before its first success."""
    best, curve = math.inf, []
    for _, ev in run.pairs:
        if ev.outcome is Outcome.SUCCESS:
            best = min(best, float(scorer.score(ev)))
        curve.append(best if best < math.inf else math.nan)
    return curve


def _median_band(curves: list[list[float]], length: int) -> tuple[list[float], ...]:
    """Median, min and max across runs at each evaluation count.

    A run that stopped early (its budget's end not reached) carries its last value. The median
    is NaN until every run has a success.
    """
    med, lo, hi = [], [], []
    for k in range(length):
        vals = [c[min(k, len(c) - 1)] for c in curves if c]
        finite = [v for v in vals if not math.isnan(v)]
        lo.append(min(finite) if finite else math.nan)
        hi.append(max(finite) if len(finite) == len(vals) else math.nan)
        med.append(statistics.median(finite) if len(finite) == len(vals) else math.nan)
    return med, lo, hi


COLORS = {"heuristic": "tab:blue", "random": "tab:gray", "maskable_ppo": "tab:red"}

Case = tuple[str, float]
"""(scene, step): one comparison."""


def plot(runs: list[Run], optima: dict[Case, float], cfg: ComparisonConfig, path: Any) -> Any:
    """Best P against evaluations per (step, scene): median and min-max band across seeds.

    The heuristic search is deterministic (one line); it ends where the search stopped.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows, cols = len(cfg.steps), len(cfg.scenes)
    fig, axes = plt.subplots(rows, cols, figsize=(5.0 * cols, 3.5 * rows), squeeze=False)
    for (r, step), (c, scene) in itertools.product(enumerate(cfg.steps), enumerate(cfg.scenes)):
        ax = axes[r][c]
        for method in METHODS:
            group = [x for x in runs if (x.scene, x.step, x.method) == (scene, step, method)]
            if not group:
                continue
            if len(group) == 1:
                curve = group[0].best_curve
                ax.plot(range(1, len(curve) + 1), curve, color=COLORS[method], lw=1.6, label=method)
                if len(curve) < cfg.budget:
                    ax.plot([len(curve)], [curve[-1]], "x", color=COLORS[method], ms=6)
                continue
            med, lo, hi = _median_band([x.best_curve for x in group], cfg.budget)
            xs = range(1, cfg.budget + 1)
            ax.plot(
                xs,
                med,
                color=COLORS[method],
                lw=1.6,
                label=f"{method} (median, range of {len(group)})",
            )
            ax.fill_between(xs, lo, hi, color=COLORS[method], alpha=0.18, lw=0)
        optimum = optima.get((scene, step), math.nan)
        if math.isfinite(optimum):
            ax.axhline(optimum, color="k", ls="--", lw=1, label="optimum (exhaustive)")
        ax.set_title(f"{scene}, {step:g} cm moves", fontsize=10)
        ax.set_xlabel("distinct designs evaluated")
        ax.set_ylabel("best P so far (initial = 3)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
    compact_png(path)
    return path


# ----------------------------------------------------------------------------- report


def _metrics(run: Run, optimum: float) -> dict[str, Any]:
    """Evaluations, successes, best P, gap to the optimum and evaluations to reach it."""
    best = run.best_curve[-1] if run.best_curve else math.nan
    reach = None
    if math.isfinite(optimum):
        reach = next((k for k, v in enumerate(run.best_curve, 1) if v <= optimum + 1e-9), None)
    return {
        "evaluations": len(run.pairs),
        "train_evaluations": run.train_evaluations,
        "successes": sum(ev.outcome is Outcome.SUCCESS for _, ev in run.pairs),
        "best_P": best,
        "gap": best - optimum if math.isfinite(optimum) else math.nan,
        "evals_to_optimum": reach,
        "seconds": round(run.seconds, 2),
    }


def _runs_csv(runs: list[Run], optima: dict[Case, float], path: Any) -> None:
    with open(path, "w", newline="", encoding="utf-8") as f:
        writer = csv.writer(f)
        writer.writerow(["scene", "step", "method", "seed", *_metrics(runs[0], math.nan)])
        for r in runs:
            m = _metrics(r, optima.get((r.scene, r.step), math.nan))
            writer.writerow([r.scene, r.step, r.method, r.seed, *m.values()])


def _spread(values: list[float], digits: int = 2) -> str:
    vals = [v for v in values if v is not None and not math.isnan(v)]
    if not vals:
        return "-"
    if len(values) == 1:
        return format_measure(float(vals[0]), digits)
    return f"{statistics.median(vals):.{digits}f} [{min(vals):.{digits}f}, {max(vals):.{digits}f}]"


def summary_table(runs: list[Run], optima: dict[Case, float], cfg: ComparisonConfig) -> str:
    """One row per (step, scene, method); over seeds: median [min, max]."""
    header = [
        "step",
        "scene",
        "method",
        "runs",
        "evaluations",
        "successes",
        "best P",
        "gap to optimum",
        "found optimum",
        "evals to optimum",
        "wall s per run",
    ]
    rows = []
    for step, scene, method in itertools.product(cfg.steps, cfg.scenes, METHODS):
        group = [r for r in runs if (r.scene, r.step, r.method) == (scene, step, method)]
        if not group:
            continue
        ms = [_metrics(r, optima.get((scene, step), math.nan)) for r in group]
        found = [m["evals_to_optimum"] for m in ms if m["evals_to_optimum"] is not None]
        rows.append(
            [
                f"{step:g} cm",
                scene,
                method,
                len(group),
                _spread([float(m["evaluations"]) for m in ms], 0),
                _spread([float(m["successes"]) for m in ms], 0),
                _spread([m["best_P"] for m in ms], 3),
                _spread([m["gap"] for m in ms], 3),
                f"{len(found)}/{len(group)}",
                _spread([float(k) for k in found], 0) if found else "-",
                f"{statistics.mean(r.seconds for r in group):.1f}",
            ]
        )
    return markdown_table(header, rows)


def optimum_table(space: dict[Case, dict[Design, float]], converged: dict[Case, Run]) -> str:
    """Per (step, scene): the space, its optimum, and the unbudgeted heuristic search's gap."""
    rows = []
    for (scene, step), scores in space.items():
        full = converged.get((scene, step))
        full_best = full.best_curve[-1] if full is not None else math.nan
        ok = {d: p for d, p in scores.items() if not math.isnan(p)}
        best = min(ok, key=lambda d: (ok[d], d)) if ok else None
        rows.append(
            [
                f"{step:g} cm",
                scene,
                len(scores),
                len(ok),
                "-" if best is None else format_design(best),
                math.nan if best is None else ok[best],
                "-" if best is None else sum(1 for x in best if x > 0),
                "-" if full is None else len(full.pairs),
                full_best,
                full_best - ok[best] if best is not None else math.nan,
            ]
        )
    header = ["step", "scene", "reachable designs", "successes", "optimum design (cm)", "P*"]
    header += ["DOF", "heuristic to convergence: tested", "its best P", "its gap"]
    return markdown_table(header, rows, digits=3)


def run_comparison(
    cfg: ComparisonConfig, out: Output, workers: int
) -> tuple[list[Run], dict[Case, dict[Design, float]], dict[Case, float]]:
    """Evaluate the spaces, run every searcher, write runs.csv, the plot and summary.json.

    Returns:
        The runs, each case's exhaustive P by design, and each case's optimum P*.
    """
    import torch

    torch.set_num_threads(1)
    space: dict[Case, dict[Design, float]] = {}
    optima: dict[Case, float] = {}
    converged: dict[Case, Run] = {}
    runs: list[Run] = []
    for step, scene in itertools.product(cfg.steps, cfg.scenes):
        scorer = design_scorer(scene, step)
        if cfg.exhaustive:
            space[scene, step] = exhaustive(scene, step, scorer, out, workers, cfg.max_exhaustive)
            ok = [p for p in space[scene, step].values() if not math.isnan(p)]
            optima[scene, step] = min(ok) if ok else math.nan
            full = run_heuristic(scene, step, budget=None, workers=workers)
            full.best_curve = best_curve(full, scorer)
            converged[scene, step] = full
        case_runs = [run_heuristic(scene, step, cfg.budget)]
        case_runs += [run_random(cfg, scene, step, s) for s in cfg.seeds]
        case_runs += [run_maskable_ppo(cfg, scene, step, s) for s in cfg.seeds]
        for r in case_runs:
            r.best_curve = best_curve(r, scorer)
            print(
                f"{scene:>10} {step:g} cm {r.method:>12} seed {format_measure(r.seed)}: "
                f"{len(r.pairs)} evaluations, best P {format_measure(r.best_curve[-1], 3)}, "
                f"{r.seconds:.1f} s",
                flush=True,
            )
        runs += case_runs
    _runs_csv(runs, optima, out.path("runs.csv"))
    plot(runs, optima, cfg, out.path("best_p_vs_evaluations.png"))
    out.write_json(
        "summary.json",
        {
            "optima": [{"scene": k[0], "step": k[1], "P": v} for k, v in optima.items()],
            "runs": [
                {
                    "scene": r.scene,
                    "step": r.step,
                    "method": r.method,
                    "seed": r.seed,
                    **_metrics(r, optima.get((r.scene, r.step), math.nan)),
                }
                for r in runs
            ],
        },
    )
    return runs, space, optima, converged


def main(argv: list[str] | None = None) -> list[Run]:
    defaults = ComparisonConfig()
    parser = experiment_parser(NAME, __doc__)
    parser.add_argument("--scenes", nargs="+", default=list(defaults.scenes))
    parser.add_argument(
        "--steps", type=float, nargs="+", default=None, help="cm per move (default: 20 10)"
    )
    parser.add_argument("--budget", type=int, default=None, help="distinct evaluations per run")
    parser.add_argument("--seeds", type=int, nargs="+", default=None)
    parser.add_argument("--train-fraction", type=float, default=defaults.train_fraction)
    parser.add_argument(
        "--no-exhaustive", action="store_true", help="skip the true optimum (large spaces)"
    )
    args = parser.parse_args(argv)
    given = {
        "steps": None if args.steps is None else tuple(args.steps),
        "budget": args.budget,
        "seeds": None if args.seeds is None else tuple(args.seeds),
    }
    settings: dict[str, Any] = {**(QUICK if args.quick else {})}
    settings.update({k: v for k, v in given.items() if v is not None})
    if args.quick:
        settings["ppo"] = {"n_steps": 16, "batch_size": 16, "n_epochs": 2, "learning_rate": 1e-3}
    cfg = ComparisonConfig(
        scenes=tuple(args.scenes),
        train_fraction=args.train_fraction,
        exhaustive=not args.no_exhaustive,
        **settings,
    )
    out = Output.from_args(NAME, args)
    out.save_config(cfg, seeds=cfg.seeds, argv=argv)
    runs, space, optima, converged = run_comparison(cfg, out, args.workers)
    summary = summary_table(runs, optima, cfg)
    sections = [
        f"Every searcher gets {cfg.budget} distinct evaluations on `ArmBoxDesign-v0` "
        f"(random and MaskablePPO: {len(cfg.seeds)} seeds each; MaskablePPO trains on "
        f"{cfg.train_fraction:.0%} of its budget and rolls out the rest, and its training "
        "evaluations count). P is eq. (25), all k = 1, with the initial design's measures as "
        "fixed normalisers (the initial design scores 3; lower is better), so all searchers "
        "are on one scale. Cells over seeds read median [min, max]; the heuristic search is "
        "deterministic and stops by its own rule (a generation without a new success), often "
        "before the budget.",
        "## Results\n\n" + summary,
        "![best P vs evaluations](best_p_vs_evaluations.png)",
    ]
    if space:
        sections.append(
            "## The true optimum (every reachable design evaluated)\n\n"
            + optimum_table(space, converged)
            + "\nThe last three columns run the heuristic search without a budget, to its own "
            "stop, as the paper does: how close its rule gets to the optimum, at what cost."
        )
    sections.append(
        "The paper has no such comparison: it runs the heuristic search only. Per-run figures "
        "are in `runs.csv`, per-design P of every reachable design in the `exhaustive_*.csv` "
        "tables beside their `.sqlite` stores (not committed: rerun to get them)."
    )
    out.write_report("Design search: heuristic vs MaskablePPO vs random", sections)
    print(summary, end="")
    print(f"outputs in {out.dir}/")
    return runs


if __name__ == "__main__":
    main()
