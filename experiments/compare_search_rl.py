"""Heuristic search vs RL (MaskablePPO on ``ArmBoxDesign-v0``) vs random masked moves.

Every method gets the same budget of **distinct designs evaluated** (a test trajectory is the
cost; the per-process cache makes revisits free). The RL agent pays for its training: it spends
``train_fraction`` of the budget learning (``agents.rl.train_design_agent(max_evaluations=...)``)
and the rest rolling its policy out (``run_design_agent``); its row reports both, and its curve
runs through training into test. Metrics, per method and seed:

* successes: distinct successful designs found (the initial design, a success, included);
* best P: eq. (25) via ``performance_scores`` over the **union** of all successes of all
  methods, so every method is scored against the same maxima;
* best DOF: fewest degrees of freedom among its successes;
* first new success: distinct evaluations until the first success other than the initial design.

Writes ``table.md``, ``runs.csv``, ``successes_vs_evaluations.png`` and ``config.json`` to
``out_dir``. Run ``python -m experiments.compare_search_rl --budget 200``.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from armbox_gym.design_space import normalize
from armbox_gym.metrics import performance_scores
from armbox_gym.types import Design, Evaluation, Outcome


@dataclass(frozen=True)
class CompareConfig:
    """Settings of the search-vs-RL comparison."""

    scene: str = "example1"
    """Shipped scene name or scene file."""
    budget: int = 200
    """Distinct designs each method may evaluate (RL: training + test)."""
    train_fraction: float = 0.6
    """Share of the RL budget spent in training; the rest is the test rollout."""
    seeds: tuple[int, ...] = (0, 1, 2)
    """Seeds of the RL and random runs (the heuristic search is deterministic: run once)."""
    rl_algos: tuple[str, ...] = ("maskable_ppo",)
    """RL algorithms to compare (``agents.rl.ALGOS``)."""
    max_train_timesteps: int = 20_000
    """Cap on RL training moves (training usually stops earlier, at its evaluation share)."""
    episode_budget: int = 50
    """Moves per design-env episode (RL and random)."""
    n_steps: int = 32
    """PPO rollout length: small, so the agent updates several times within its budget."""
    batch_size: int = 32
    """PPO minibatch size."""
    n_epochs: int = 10
    """PPO epochs per update."""
    learning_rate: float = 1e-3
    """PPO learning rate."""
    out_dir: str = "results/compare"
    """Where the table, CSV, plot and config go."""

    def __post_init__(self) -> None:
        if self.budget < 2:
            raise ValueError(f"budget must be >= 2 evaluations, got {self.budget}")
        if not 0 < self.train_fraction < 1:
            raise ValueError(f"train_fraction must be in (0, 1), got {self.train_fraction}")
        if not self.seeds:
            raise ValueError("need at least one seed")


@dataclass
class MethodRun:
    """One method's distinct evaluations, in the order it made them."""

    method: str
    seed: int | None
    pairs: list[tuple[Design, Evaluation]]
    train_evaluations: int = 0
    """How many of ``pairs`` (the first ones) were spent in training."""
    test_evaluations: int = 0
    """Distinct designs of the test rollout (some may repeat training's: free, not re-counted)."""
    test_successes: int = 0
    """Distinct successes of the test rollout."""
    seconds: float = 0.0
    metrics: dict[str, Any] = field(default_factory=dict)


def _is_success(ev: Evaluation) -> bool:
    return ev.outcome is Outcome.SUCCESS


def run_heuristic(cfg: CompareConfig) -> MethodRun:
    from agents.heuristic_search import SearchSettings, heuristic_search

    t = time.perf_counter()
    result = heuristic_search(cfg.scene, SearchSettings(budget=cfg.budget), progress=False)
    pairs = [(normalize(r.design), r.evaluation) for r in result.records]
    return MethodRun("heuristic", None, pairs, seconds=time.perf_counter() - t)


def run_random(cfg: CompareConfig, seed: int) -> MethodRun:
    from agents.rl import random_design_search

    t = time.perf_counter()
    pairs = random_design_search(cfg.scene, cfg.budget, seed, episode_budget=cfg.episode_budget)
    return MethodRun("random", seed, pairs, seconds=time.perf_counter() - t)


def run_rl(cfg: CompareConfig, algo: str, seed: int) -> MethodRun:
    from agents.rl import DesignLog, run_design_agent, train_design_agent

    t = time.perf_counter()
    log = DesignLog()
    train_budget = max(1, round(cfg.budget * cfg.train_fraction))
    model = train_design_agent(
        cfg.scene,
        algo,
        total_timesteps=cfg.max_train_timesteps,
        seed=seed,
        episode_budget=cfg.episode_budget,
        log=log,
        max_evaluations=train_budget,
        n_steps=cfg.n_steps,
        batch_size=cfg.batch_size,
        n_epochs=cfg.n_epochs,
        learning_rate=cfg.learning_rate,
    )
    n_train = len(log)
    test = run_design_agent(
        model, cfg.scene, max(1, cfg.budget - n_train), seed, episode_budget=cfg.episode_budget
    )
    log.limit = None
    for design, ev in test:
        log.add(design, ev)
    return MethodRun(
        algo,
        seed,
        log.pairs(),
        train_evaluations=n_train,
        test_evaluations=len(test),
        test_successes=sum(_is_success(ev) for _, ev in test),
        seconds=time.perf_counter() - t,
    )


def shared_scores(runs: list[MethodRun]) -> dict[Design, float]:
    """P (eq. 25) of every successful design found by any run, normalised over their union."""
    union: dict[Design, Evaluation] = {}
    for run in runs:
        for design, ev in run.pairs:
            if _is_success(ev):
                union.setdefault(design, ev)
    if not union:
        return {}
    evs = list(union.values())
    table = {
        "dof": [float(e.dof) for e in evs],
        "coar": [e.coar for e in evs],
        "joint_displacement": [e.joint_displacement for e in evs],
        "manipulability": [e.manipulability for e in evs],
        "steps": [float(e.steps) for e in evs],
    }
    scores = performance_scores(table)
    return {d: float(p) for d, p in zip(union, scores, strict=True)}


def compute_metrics(run: MethodRun, scores: dict[Design, float], initial: Design) -> None:
    """Fill ``run.metrics`` (see the module docstring)."""
    ok = [(d, e) for d, e in run.pairs if _is_success(e)]
    first_new = next(
        (k for k, (d, e) in enumerate(run.pairs, 1) if _is_success(e) and d != initial), None
    )
    run.metrics = {
        "evaluations": len(run.pairs),
        "successes": len(ok),
        "best_P": min((scores[d] for d, _ in ok), default=math.nan),
        "best_dof": min((e.dof for _, e in ok), default=None),
        "first_new_success": first_new,
    }


def markdown_table(runs: list[MethodRun]) -> str:
    header = [
        "method",
        "seed",
        "evaluations (train + test)",
        "successes (test)",
        "best P",
        "best DOF",
        "evals to first new success",
        "wall s",
    ]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for r in runs:
        m = r.metrics
        if r.train_evaluations:
            evals = f"{m['evaluations']} ({r.train_evaluations} + {r.test_evaluations})"
            succ = f"{m['successes']} ({r.test_successes})"
        else:
            evals, succ = str(m["evaluations"]), str(m["successes"])
        row = [
            r.method,
            "-" if r.seed is None else str(r.seed),
            evals,
            succ,
            "-" if math.isnan(m["best_P"]) else f"{m['best_P']:.3f}",
            str(m["best_dof"]),
            "-" if m["first_new_success"] is None else str(m["first_new_success"]),
            f"{r.seconds:.1f}",
        ]
        lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines) + "\n"


def plot_curves(runs: list[MethodRun], path: Path, budget: int) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    colors = {
        "heuristic": "tab:blue",
        "random": "tab:gray",
        "maskable_ppo": "tab:red",
        "ppo": "tab:orange",
    }
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    labelled: set[str] = set()
    for r in runs:
        ys, count = [], 0
        for _, ev in r.pairs:
            count += _is_success(ev)
            ys.append(count)
        xs = list(range(1, len(ys) + 1))
        label = None if r.method in labelled else r.method
        labelled.add(r.method)
        color = colors.get(r.method, None)
        ax.plot(xs, ys, color=color, label=label, lw=1.6 if r.seed in (None, 0) else 0.9)
        if r.train_evaluations:
            k = r.train_evaluations
            ax.plot([k], [ys[k - 1]], "o", color=color, ms=4)
    ax.set_xlabel("distinct designs evaluated")
    ax.set_ylabel("distinct successful designs found")
    ax.set_xlim(0, budget)
    ax.set_title("Successes vs evaluations (RL: dot = end of training)", fontsize=10)
    ax.legend()
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def run_compare(cfg: CompareConfig) -> list[MethodRun]:
    """Run every method, score them on shared maxima, and write the outputs."""
    import torch

    from armbox_gym.scenes import load_scene

    torch.set_num_threads(1)
    out = Path(cfg.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    (out / "config.json").write_text(json.dumps(asdict(cfg), indent=2) + "\n", encoding="utf-8")
    runs = [run_heuristic(cfg)]
    for seed in cfg.seeds:
        runs.append(run_random(cfg, seed))
    for algo in cfg.rl_algos:
        for seed in cfg.seeds:
            runs.append(run_rl(cfg, algo, seed))
    scores = shared_scores(runs)
    initial = normalize(load_scene(cfg.scene).initial_design)
    for r in runs:
        compute_metrics(r, scores, initial)
    (out / "table.md").write_text(markdown_table(runs), encoding="utf-8")
    with (out / "runs.csv").open("w", newline="", encoding="utf-8") as f:
        writer = csv.writer(f)
        writer.writerow(
            [
                "method",
                "seed",
                "train_evaluations",
                "test_evaluations",
                "test_successes",
                "seconds",
                *runs[0].metrics,
            ]
        )
        for r in runs:
            writer.writerow(
                [
                    r.method,
                    r.seed,
                    r.train_evaluations,
                    r.test_evaluations,
                    r.test_successes,
                    f"{r.seconds:.2f}",
                    *r.metrics.values(),
                ]
            )
    plot_curves(runs, out / "successes_vs_evaluations.png", cfg.budget)
    return runs


def main(argv: list[str] | None = None) -> list[MethodRun]:
    defaults = CompareConfig()
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default=defaults.scene)
    parser.add_argument("--budget", type=int, default=defaults.budget)
    parser.add_argument("--train-fraction", type=float, default=defaults.train_fraction)
    parser.add_argument("--seeds", type=int, nargs="+", default=list(defaults.seeds))
    parser.add_argument("--algos", nargs="+", default=list(defaults.rl_algos))
    parser.add_argument("--max-train-timesteps", type=int, default=defaults.max_train_timesteps)
    parser.add_argument("--out", default=defaults.out_dir)
    args = parser.parse_args(argv)
    cfg = CompareConfig(
        scene=args.scene,
        budget=args.budget,
        train_fraction=args.train_fraction,
        seeds=tuple(args.seeds),
        rl_algos=tuple(args.algos),
        max_train_timesteps=args.max_train_timesteps,
        out_dir=args.out,
    )
    runs = run_compare(cfg)
    print(markdown_table(runs), end="")
    print(f"outputs in {cfg.out_dir}/")
    return runs


if __name__ == "__main__":
    main()
