"""Experiment 6: the (saturated) null-space controller vs PPO on ArmBox-v0, from noisy starts.

On each scene (example1, unibody, hyperredundant) three controllers drive the scene's initial
design through its test trajectory: the saturated null-space controller (eq. 20 clipped at
the action bound, :class:`armbox_gym.envs.policies.NullSpacePolicy` with ``saturate=True``;
the paper's own stops as singular instead), PPO trained from scratch, and a *residual* PPO
whose action corrects the controller's (:class:`agents.rl.ResidualWrapper`: applied action =
controller's + ``residual_scale`` x agent's, clipped), so it starts from the baseline. Every
episode starts from the scene's initial angles plus Gaussian noise of ``angle_noise`` rad per
joint (env kwarg ``angle_noise``); the controllers face the same seeded starts.

Measured per controller: success rate (``info["is_success"]``: a clean success, no minor
hit; ``info["completed"]`` would include minor hits), crashes, time-outs, and over the
completed episodes S02 (steps), R02 (rad, eq. 27) and COAR02 (eq. 26); for PPO also the
training curves (Monitor CSVs) and speed.
Training goes through :func:`agents.rl.train` with the shipped ``agents/hyperparams/ppo.toml``.

Run ``python -m experiments.control_comparison [--quick] [--workers 2]``.
"""

from __future__ import annotations

import dataclasses
import math
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from armbox_gym.core.metrics import format_measure
from experiments.common import Output, compact_png, experiment_parser, markdown_table

NAME = "control_comparison"

METHODS = ("null_space", "ppo", "residual_ppo")
"""The controllers compared; ``null_space`` is the saturated null-space controller
(``NullSpacePolicy(env)``, clipped at the action bound, not the paper's, which stops as
singular), the others learn."""

LABELS = {"null_space": "null-space, saturated", "ppo": "PPO", "residual_ppo": "residual PPO"}

PAPER_EXAMPLE1 = {"s02": 102, "r02": 12.71, "coar02": 0.40}
"""The paper's Table 1, row 1: the example1 initial design (100, 110, 75, 60, 50) cm."""


@dataclass(frozen=True)
class ControlComparisonConfig:
    """Settings of experiment 6."""

    scenes: tuple[str, ...] = ("example1", "unibody", "hyperredundant")
    """Shipped scenes; each runs its own initial design."""
    angle_noise: float = 0.05
    """Std of the Gaussian noise on each initial joint angle, rad, in training and evaluation."""
    reward: str = "paper"
    """``ArmBox-v0``'s reward variant: the committed results predate the ``"progress"`` default
    (issue 26; that one's figures: ``experiments.benchmark_rl``)."""
    ppo_timesteps: int = 200_000
    """Training steps of PPO from scratch (control steps, summed over its envs)."""
    ppo_vectorization: str = "native"
    """How PPO from scratch steps its envs: ``native``, the compiled vector env (the same
    trained parameters as ``sync``, SB3's DummyVecEnv, in less time; the residual PPO needs the
    single envs' controller and runs ``sync``). See ``experiments/bench_training.py``."""
    residual_timesteps: int = 200_000
    """Training steps of the residual PPO."""
    residual_scale: float = 0.1
    """The residual's scale: at most 0.1 x max_joint_speed rad/step of correction (0.3 made
    the initial exploration crash nearly every hyperredundant episode, so PPO never learned)."""
    residual_log_std_init: float = -1.0
    """Initial log std of the residual policy's Gaussian (explores near the baseline)."""
    train_seeds: tuple[int, ...] = (0, 1)
    """One training run per seed and learning method."""
    n_eval_episodes: int = 100
    """Seeded evaluation episodes per controller (episode i: reset(seed=eval_seed + i))."""
    eval_seed: int = 10_000
    """First evaluation seed (training envs use seeds train_seed + 0..n_envs-1)."""
    hyper: dict[str, Any] = dataclasses.field(default_factory=dict)
    """Overrides of agents/hyperparams/ppo.toml's ArmBox-v0 section (both learners)."""

    def __post_init__(self) -> None:
        if not self.scenes:
            raise ValueError("scenes must not be empty")
        if not (math.isfinite(self.angle_noise) and self.angle_noise >= 0):
            raise ValueError(f"angle_noise must be >= 0 rad, got {self.angle_noise}")
        if self.n_eval_episodes < 1:
            raise ValueError(f"n_eval_episodes must be >= 1, got {self.n_eval_episodes}")
        if not self.train_seeds:
            raise ValueError("train_seeds must not be empty")


QUICK: dict[str, Any] = {
    "ppo_timesteps": 512,
    "residual_timesteps": 512,
    "train_seeds": (0,),
    "n_eval_episodes": 2,
    "hyper": {"n_steps": 64, "batch_size": 64, "n_epochs": 2},
}
"""What ``--quick`` changes: one seed, 512 training steps, 2 evaluation episodes."""


# --------------------------------------------------------------------------- jobs


def _summary(result: dict[str, Any]) -> dict[str, Any]:
    """An evaluation with its per-episode list cut to outcomes and measures (None: failed)."""
    out = {k: v for k, v in result.items() if k != "per_episode"}
    episodes = result["per_episode"]
    out["outcomes"] = [e["outcome"] for e in episodes]
    for key in ("s02", "r02", "coar02"):
        out[f"{key}_per_episode"] = [e[key] for e in episodes]
    return out


def _curve(folder: Path, points: int = 200) -> dict[str, list[float]]:
    """The training curve, thinned to ``points``: success and return over a rolling window."""
    from agents.rl import training_curve

    curve = training_curve(folder)
    n = len(curve["returns"])
    if n == 0:
        return {"timesteps": [], "success": [], "returns": []}
    window = max(1, min(100, n // 10))
    kernel = np.ones(window) / window
    success = np.convolve(curve["is_success"], kernel, mode="valid")
    returns = np.convolve(curve["returns"], kernel, mode="valid")
    steps = curve["timesteps"][window - 1 :]
    idx = np.unique(np.linspace(0, len(steps) - 1, min(points, len(steps))).astype(int))
    return {
        "timesteps": steps[idx].astype(float).tolist(),
        "success": success[idx].tolist(),
        "returns": returns[idx].tolist(),
    }


def run_job(cfg: ControlComparisonConfig, scene: str, method: str, seed: int, models: str) -> dict:
    """Train one learner on one scene and evaluate it (runs in a worker process)."""
    from agents.rl import evaluate_agent, resolve_config, train

    overrides: dict[str, Any] = {
        **cfg.hyper,
        "env_kwargs": {"scene": scene, "angle_noise": cfg.angle_noise, "reward": cfg.reward},
    }
    timesteps = cfg.ppo_timesteps
    if method == "ppo":
        overrides["vectorization"] = cfg.ppo_vectorization
    if method == "residual_ppo":
        timesteps = cfg.residual_timesteps
        overrides["residual_scale"] = cfg.residual_scale
        overrides["policy_kwargs"] = {"log_std_init": cfg.residual_log_std_init}
    config = resolve_config("ArmBox-v0", "ppo", timesteps=timesteps, seed=seed, overrides=overrides)
    folder = Path(models) / f"{scene}-{method}-seed{seed}"
    agent = train(config, out=folder)
    noisy = evaluate_agent(agent, cfg.n_eval_episodes, cfg.eval_seed)
    nominal = evaluate_agent(agent, 1, cfg.eval_seed, env_kwargs={"angle_noise": 0.0})
    return {
        "scene": scene,
        "method": method,
        "seed": seed,
        "timesteps": int(agent.model.num_timesteps),
        "train_seconds": float(agent.train_seconds or 0.0),
        "noisy": _summary(noisy),
        "nominal": _summary(nominal),
        "curve": _curve(folder),
    }


def run_baseline(cfg: ControlComparisonConfig, scene: str) -> dict[str, Any]:
    """The null-space controller on the same seeded starts (no training)."""
    from agents.rl import evaluate_baseline

    kwargs = {"scene": scene, "angle_noise": cfg.angle_noise, "reward": cfg.reward}
    started = time.perf_counter()
    noisy = evaluate_baseline(kwargs, cfg.n_eval_episodes, cfg.eval_seed)
    nominal = evaluate_baseline({**kwargs, "angle_noise": 0.0}, 1, cfg.eval_seed)
    return {
        "scene": scene,
        "method": "null_space",
        "seed": None,
        "timesteps": 0,
        "train_seconds": 0.0,
        "eval_seconds": time.perf_counter() - started,
        "noisy": _summary(noisy),
        "nominal": _summary(nominal),
        "curve": None,
    }


def run_all(cfg: ControlComparisonConfig, models: Path, workers: int) -> list[dict[str, Any]]:
    """Baselines in this process; the training jobs on ``workers`` processes, longest first."""
    import multiprocessing

    results = [run_baseline(cfg, scene) for scene in cfg.scenes]
    jobs = [
        (scene, method, seed)
        for method in ("ppo", "residual_ppo")
        for scene in reversed(cfg.scenes)  # hyperredundant (10 links) is the slowest
        for seed in cfg.train_seeds
    ]
    if workers <= 1:
        results += [run_job(cfg, *job, str(models)) for job in jobs]
    else:
        ctx = multiprocessing.get_context("spawn")  # torch is not fork-safe
        with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
            futures = [pool.submit(run_job, cfg, *job, str(models)) for job in jobs]
            results += [f.result() for f in futures]
    order = {(s, m): i for i, (s, m) in enumerate((s, m) for s in cfg.scenes for m in METHODS)}
    return sorted(results, key=lambda r: (order[(r["scene"], r["method"])], r["seed"] or 0))


# --------------------------------------------------------------------------- report


def compact(run: dict[str, Any]) -> dict[str, Any]:
    """A run for ``results.json``: its summaries without per-episode lists or curve."""
    out = {k: v for k, v in run.items() if k != "curve"}
    for key in ("noisy", "nominal"):
        out[key] = {k: v for k, v in run[key].items() if not k.endswith("_per_episode")}
        out[key]["outcomes"] = {
            o: run[key]["outcomes"].count(o) for o in sorted(set(run[key]["outcomes"]))
        }
    return out


def aggregate(results: list[dict[str, Any]], scene: str, method: str) -> dict[str, Any]:
    """One controller on one scene over its training seeds: rates and measures.

    Rates are means over the seeds' runs (each over the same evaluation episodes); S02, R02
    and COAR02 are means over every completed episode of every seed (NaN if none).
    """
    runs = [r for r in results if r["scene"] == scene and r["method"] == method]
    noisy = [r["noisy"] for r in runs]

    def mean(key: str) -> float:
        return float(np.mean([n[key] for n in noisy]))

    def measure(key: str) -> float:
        values = [v for n in noisy for v in n[f"{key}_per_episode"] if v is not None]
        return float(np.mean(values)) if values else math.nan

    return {
        "scene": scene,
        "method": method,
        "runs": len(runs),
        "success_rate": mean("success_rate"),
        "success_per_seed": [n["success_rate"] for n in noisy],
        "crash_rate": mean("crash_rate"),
        "timeout_rate": mean("timeout_rate"),
        "mean_reward": mean("mean_reward"),
        "s02": measure("s02"),
        "r02": measure("r02"),
        "coar02": measure("coar02"),
        "timesteps": int(np.mean([r["timesteps"] for r in runs])),
        "train_seconds": float(np.mean([r["train_seconds"] for r in runs])),
    }


def _rate(value: float) -> str:
    return f"{100 * value:.0f}%"


def headline_table(cfg: ControlComparisonConfig, rows: list[dict[str, Any]]) -> str:
    """The results table: one row per scene and controller."""
    body = []
    for a in rows:
        seeds = ""
        if a["method"] != "null_space" and len(a["success_per_seed"]) > 1:
            seeds = " (" + ", ".join(_rate(s) for s in a["success_per_seed"]) + ")"
        speed = a["timesteps"] / a["train_seconds"] if a["train_seconds"] > 0 else None
        body.append(
            [
                a["scene"],
                LABELS[a["method"]],
                _rate(a["success_rate"]) + seeds,
                _rate(a["crash_rate"]),
                _rate(a["timeout_rate"]),
                format_measure(a["s02"], 1),
                format_measure(a["r02"]),
                format_measure(a["coar02"]),
                f"{a['timesteps']:,}" if a["timesteps"] else "-",
                f"{a['train_seconds']:.0f} s ({speed:,.0f}/s)" if speed else "-",
            ]
        )
    header = [
        "scene",
        "controller",
        "success",
        "crash",
        "time-out",
        "S02 (steps)",
        "R02 (rad)",
        "COAR02",
        "training steps",
        "training time (steps/s)",
    ]
    return markdown_table(header, body)


def nominal_table(results: list[dict[str, Any]]) -> str:
    """From the scene's own initial angles (no noise): one episode per controller and seed."""
    body = []
    for r in results:
        n = r["nominal"]
        body.append(
            [
                r["scene"],
                LABELS[r["method"]] + ("" if r["seed"] is None else f" (seed {r['seed']})"),
                n["outcomes"][0],
                format_measure(n["s02"], 0),
                format_measure(n["r02"]),
                format_measure(n["coar02"]),
            ]
        )
        if r["scene"] == "example1" and r["method"] == "null_space":
            p = PAPER_EXAMPLE1
            body.append(
                ["example1", "paper, Table 1 row 1", "success", p["s02"], p["r02"], p["coar02"]]
            )
    return markdown_table(["scene", "controller", "outcome", "S02", "R02 (rad)", "COAR02"], body)


def plot_curves(
    cfg: ControlComparisonConfig, results: list[dict[str, Any]], rows: list[dict[str, Any]], path
):
    """Training success rate vs steps, one panel per scene; the baseline's as a dashed line."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(cfg.scenes), figsize=(4 * len(cfg.scenes), 3.2), squeeze=False)
    colours = {"ppo": "tab:orange", "residual_ppo": "tab:green", "null_space": "tab:blue"}
    for ax, scene in zip(axes[0], cfg.scenes, strict=True):
        for r in results:
            if r["scene"] != scene or r["curve"] is None or not r["curve"]["timesteps"]:
                continue
            first = r["seed"] == cfg.train_seeds[0]
            ax.plot(
                np.array(r["curve"]["timesteps"]) / 1000,
                r["curve"]["success"],
                color=colours[r["method"]],
                alpha=0.9 if first else 0.5,
                lw=1.2,
                label=f"{LABELS[r['method']]} (training)" if first else None,
            )
        base = next(a for a in rows if a["scene"] == scene and a["method"] == "null_space")
        ax.axhline(
            base["success_rate"],
            color=colours["null_space"],
            ls="--",
            lw=1,
            label=LABELS["null_space"],
        )
        ax.set_title(f"{scene}, noise {cfg.angle_noise} rad", fontsize=10)
        ax.set_xlabel("training steps (thousands)")
        ax.set_ylim(-0.03, 1.03)
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("success rate (rolling)")
    axes[0][0].legend(fontsize=8, loc="center right")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    compact_png(path)


def main(argv: list[str] | None = None) -> list[dict[str, Any]]:
    parser = experiment_parser(NAME, __doc__)
    parser.add_argument("--scenes", help="comma-separated scene names (default: three)")
    args = parser.parse_args(argv)
    settings: dict[str, Any] = dict(QUICK) if args.quick else {}
    if args.scenes:
        settings["scenes"] = tuple(s.strip() for s in args.scenes.split(",") if s.strip())
    cfg = ControlComparisonConfig(**settings)
    out = Output.from_args(NAME, args)
    out.save_config(cfg, seeds=[*cfg.train_seeds, cfg.eval_seed], argv=argv)
    workers = 1 if args.quick else max(1, args.workers)
    results = run_all(cfg, out.path("models"), workers)
    rows = [aggregate(results, s, m) for s in cfg.scenes for m in METHODS]
    out.write_json("results.json", {"aggregate": rows, "runs": [compact(r) for r in results]})
    plot_curves(cfg, results, rows, out.path("training_curves.png"))

    noise = cfg.angle_noise
    sections = [
        f"The paper's null-space controller (eq. 20) against PPO on `ArmBox-v0`, each scene's "
        f"initial design, every episode from the scene's initial angles plus N(0, {noise}^2) "
        f"rad of noise per joint. Each controller faces the same {cfg.n_eval_episodes} seeded "
        f"starts (seeds {cfg.eval_seed}..{cfg.eval_seed + cfg.n_eval_episodes - 1}); PPO and "
        f"residual PPO were trained with {len(cfg.train_seeds)} seed(s) each "
        f"({cfg.ppo_timesteps:,} and {cfg.residual_timesteps:,} steps, "
        "`agents/hyperparams/ppo.toml`, noisy starts in training too). "
        "**These are our numbers: the paper reports no RL controller and no noisy starts.**",
        "## Results\n\n" + headline_table(cfg, rows),
        "Success = a clean success (`info['is_success']`: the test trajectory completed with no "
        "mid-link hit); "
        "S02, R02 and COAR02 (eqs. 26-27) are means over the completed episodes. A learner's "
        "success rate is the mean over its training seeds (per seed in parentheses). Training "
        f"time is per run, one core each ({workers} run(s) at a time on a 2-core machine that "
        "other jobs shared).",
        "## Training curves\n\n![training curves](training_curves.png)\n\nSuccess rate of the "
        "training episodes (stochastic policy, rolling mean) against training steps; the dashed "
        "line is the null-space controller's success rate on the evaluation starts.",
        "## From the nominal start\n\nThe scene's own initial angles, no noise (one episode "
        "each). The paper's figures for the example1 initial design (Table 1, row 1) are "
        "given for context; our controller's differ a little because the simulator is a "
        "re-implementation.\n\n" + nominal_table(results),
    ]
    out.write_report("Experiment 6: null-space controller vs PPO on ArmBox-v0", sections)
    for a in rows:
        print(
            f"{a['scene']:>15} {LABELS[a['method']]:>20}: success {_rate(a['success_rate'])}, "
            f"crash {_rate(a['crash_rate'])}, S02 {format_measure(a['s02'], 1)}, "
            f"R02 {format_measure(a['r02'])}, "
            f"COAR02 {format_measure(a['coar02'])}"
        )
    print(f"wrote {out.dir} in {out.elapsed():.0f} s")
    return rows


if __name__ == "__main__":
    main()
