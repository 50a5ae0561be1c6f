"""The RL benchmark: every ladder task, the baselines and the learners, in one table.

Per task of the ladder (:data:`armbox_gym.envs.ladder.LADDER`, ``ArmBoxOpenBox-v0`` ..) and
per method, over several seeds:

* ``random``: uniform random actions;
* ``paper``: the paper's null-space controller, ``NullSpacePolicy(env, saturate=False)``;
* ``saturated``: the same command clipped at the action bound, ``saturate=True``;
* ``ppo``: SB3 PPO with RL-Zoo-style settings (``VecNormalize`` of observations and rewards,
  ``n_envs`` native sub-envs through :class:`agents.rl.vector.GymnasiumVecEnv`), trained for
  ``ppo_steps`` environment steps per seed, then evaluated deterministically;
* ``sac``: SB3 SAC on the same vector env (``sac_steps``), when asked for (``--methods``);
* ``residual_ppo``: PPO whose action corrects the saturated controller's by at most
  ``residual_scale`` (:class:`agents.rl.VectorResidualWrapper` on the native vector env; the
  evaluation applies :class:`agents.rl.ResidualWrapper`, the same per env), when asked for.

Every method of a seed is evaluated from the same starts (``reset(seed=10000 (s + 1) + i)``,
``episodes`` of them): success rate (``info["is_success"]``: clean successes), mean return,
S02 and COAR02 over the completed episodes, environment steps of training, wall time. Rates
are given as mean +- std over seeds (sample std). The learners' training curves are the
success rate of the training episodes that ended in each window of ``curve_every`` steps
(the stochastic policy).

The design env (``ArmBoxDesign-v0``): best P (eq. 25, normalised by the initial design's
measures; lower is better, the initial design has 3) after so many evaluations, for random
masked moves and the paper's heuristic search (and MaskablePPO with ``--design-ppo``), the
searchers of :mod:`experiments.design_search_comparison`.

Writes ``results.md``, ``results.json`` and ``config.json`` to
``experiments/results/benchmark_rl/`` and, unless ``--quick``, the tables to
``docs/benchmark_rl.md``. Run ``python -m experiments.benchmark_rl [--quick] [--tasks ID ...]
[--methods random paper saturated ppo] [--seeds 0 1 2] [--ppo-steps 1000000]``.
"""

from __future__ import annotations

import json
import math
import statistics
import sys
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from armbox_gym.envs.arm_box import OBSERVATION_MODES
from armbox_gym.envs.ladder import LADDER
from experiments.common import Output, experiment_parser, markdown_table

NAME = "benchmark_rl"
METHODS = ("random", "paper", "saturated", "ppo", "sac", "residual_ppo")
CRASH_OUTCOMES = ("crash", "self_collision", "joint_limit")
"""The outcomes that end an episode as a crash (the env's crash reward)."""
DOCS = Path(__file__).resolve().parent.parent / "docs" / "benchmark_rl.md"


def _ppo_defaults() -> dict[str, Any]:
    # RL Zoo's PPO settings for continuous control (normalised, small batches, GAE 0.95),
    # with n_steps per sub-env so a rollout is n_envs * 64 = 2,048 steps at 32 sub-envs.
    return {
        "n_steps": 64,
        "batch_size": 256,
        "n_epochs": 10,
        "learning_rate": 3e-4,
        "gamma": 0.99,
        "gae_lambda": 0.95,
        "clip_range": 0.2,
        "ent_coef": 0.0,
        "policy_kwargs": {"log_std_init": -1.0},
    }


def _sac_defaults() -> dict[str, Any]:
    # one update of 8 gradient steps per vector step: 1 gradient step per 4 env steps at 32
    # sub-envs (SB3's 1 per vector step would be 1 per 32)
    return {
        "learning_starts": 5_000,
        "batch_size": 256,
        "gamma": 0.99,
        "train_freq": 1,
        "gradient_steps": 8,
    }


@dataclass(frozen=True)
class BenchmarkConfig:
    """Settings of the benchmark (steps are environment steps)."""

    tasks: tuple[str, ...] = tuple(task.env_id for task in LADDER)
    """Ladder ids to run, easiest first."""
    methods: tuple[str, ...] = ("random", "paper", "saturated", "ppo")
    """Methods to run, a subset of :data:`METHODS`."""
    seeds: tuple[int, ...] = (0, 1, 2)
    """Seeds: of the learners' training and of each seed's evaluation starts."""
    episodes: int = 100
    """Evaluation episodes per seed and method."""
    reward: str = "progress"
    """The env's reward variant (``ArmBox-v0``'s ``reward``)."""
    observation: str = "v0"
    """The env's observation variant (``ArmBox-v0``'s ``observation``: ``"v0"``, or
    ``"ee_clearance"`` with the end effector's clearance and wall normal)."""
    n_envs: int = 32
    """Native sub-envs the learners train on."""
    ppo_steps: int = 1_000_000
    """PPO's (and residual PPO's) training steps per seed."""
    task_steps: dict[str, int] = field(default_factory=dict)
    """Override of the learners' training steps: by task (``"ArmBoxOpenBox-v0"``: every learner
    there) or by task and method (``"ArmBoxOpenBox-v0:sac"``, which wins); 0 skips."""
    ppo: dict[str, Any] = field(default_factory=_ppo_defaults)
    """PPO keyword arguments."""
    sac_steps: int = 100_000
    """SAC's training steps per seed."""
    sac: dict[str, Any] = field(default_factory=_sac_defaults)
    """SAC keyword arguments."""
    residual_scale: float = 0.1
    """Residual PPO's scale (action units)."""
    curve_every: int = 50_000
    """Steps per point of a training curve."""
    design: bool = True
    """Also benchmark the design env."""
    design_scene: str = "example1"
    """The design env's scene."""
    design_budget: int = 300
    """Distinct designs each design searcher may evaluate."""
    design_seeds: tuple[int, ...] = (0, 1, 2)
    """Seeds of the random and MaskablePPO design searches."""
    design_ppo: bool = False
    """Also run MaskablePPO on the design env."""

    def __post_init__(self) -> None:
        unknown = set(self.methods) - set(METHODS)
        if unknown:
            raise ValueError(f"unknown methods {sorted(unknown)}; known: {list(METHODS)}")
        ids = {task.env_id for task in LADDER}
        bad = [t for t in self.tasks if t not in ids]
        if bad:
            raise ValueError(f"unknown tasks {bad}; the ladder: {sorted(ids)}")
        if not self.seeds:
            raise ValueError("need at least one seed")
        if self.observation not in OBSERVATION_MODES:
            raise ValueError(
                f"unknown observation {self.observation!r}; known: {list(OBSERVATION_MODES)}"
            )
        for name in ("episodes", "n_envs", "ppo_steps", "sac_steps", "curve_every"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)}")


QUICK = {
    "tasks": ("ArmBoxOpenBox-v0",),
    "seeds": (0, 1, 2),
    "episodes": 2,
    "n_envs": 4,
    "ppo_steps": 512,
    "ppo": {**_ppo_defaults(), "n_steps": 32, "batch_size": 64, "n_epochs": 2},
    "sac_steps": 256,
    "sac": {**_sac_defaults(), "learning_starts": 64, "batch_size": 64, "gradient_steps": 1},
    "curve_every": 256,
    "design_budget": 8,
    "design_seeds": (0,),
}
"""What ``--quick`` changes: one task, tiny budgets (seconds)."""


# ----------------------------------------------------------------------------- evaluation


def _eval_seed(seed: int, episode: int) -> int:
    """The reset seed of evaluation episode ``episode`` of seed ``seed`` (every method's)."""
    return 10_000 * (seed + 1) + episode


def evaluate(
    task: str, cfg: BenchmarkConfig, seed: int, make_chooser: Callable[[Any], Callable]
) -> dict[str, Any]:
    """Run ``cfg.episodes`` episodes of ``task`` from seed ``seed``'s starts.

    Args:
        task: the ladder id.
        cfg: the settings.
        seed: the evaluation seed.
        make_chooser: env -> (obs -> action), the policy on that env.

    Returns:
        success rate, completion rate, mean return, crash rate (crash, self-collision, joint
        limit), the mean share of the route's targets reached (poles and subgoals) when the
        episode ended, mean S02 and COAR02 over the completed
        episodes (None if none), evaluation steps.
    """
    import gymnasium as gym

    env = gym.make(task, reward=cfg.reward, observation=cfg.observation)
    choose = make_chooser(env)
    successes, completed, returns, s02, coar02, steps = 0, 0, [], [], [], 0
    crashes, route = 0, []
    n_targets = len(env.unwrapped.task.targets)
    for i in range(cfg.episodes):
        obs, _ = env.reset(seed=_eval_seed(seed, i))
        env.action_space.seed(_eval_seed(seed, i))
        total, done = 0.0, False
        info: dict[str, Any] = {}
        while not done:
            obs, reward, terminated, truncated, info = env.step(choose(obs))
            total += float(reward)
            steps += 1
            done = terminated or truncated
        returns.append(total)
        crashes += info.get("outcome") in CRASH_OUTCOMES
        route.append(min(int(info["target_index"]), n_targets) / n_targets)
        successes += bool(info.get("is_success", False))
        if info.get("completed", False):
            completed += 1
            if "s02" in info:
                s02.append(float(info["s02"]))
            if "coar02" in info:
                coar02.append(float(info["coar02"]))
    env.close()
    return {
        "success": successes / cfg.episodes,
        "completed": completed / cfg.episodes,
        "return": float(np.mean(returns)),
        "crash": crashes / cfg.episodes,
        "route": float(np.mean(route)),
        "s02": float(np.mean(s02)) if s02 else None,
        "coar02": float(np.mean(coar02)) if coar02 else None,
        "eval_steps": steps,
    }


def _random(env: Any) -> Callable:
    return lambda _obs: env.action_space.sample()


def _controller(saturate: bool) -> Callable[[Any], Callable]:
    def make(env: Any) -> Callable:
        from armbox_gym import NullSpacePolicy

        policy = NullSpacePolicy(env, saturate=saturate)
        return lambda obs: policy.predict(obs)[0]

    return make


# ----------------------------------------------------------------------------- learners


def _curve_callback(every: int) -> Any:
    """An SB3 callback: success rate of the training episodes ending in each window."""
    from stable_baselines3.common.callbacks import BaseCallback

    class Curve(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.points: list[dict[str, Any]] = []
            self._window: list[bool] = []
            self._next = every

        def _on_step(self) -> bool:
            for info, done in zip(self.locals["infos"], self.locals["dones"], strict=True):
                if done:
                    self._window.append(bool(info.get("is_success", False)))
            if self.num_timesteps >= self._next:
                self._next += every
                rate = float(np.mean(self._window)) if self._window else 0.0
                self.points.append(
                    {"steps": self.num_timesteps, "success": rate, "episodes": len(self._window)}
                )
                print(f"  {self.num_timesteps} steps: training success {rate:.2f} of "
                      f"{len(self._window)} episodes", flush=True)  # fmt: skip
                self._window = []
            return True

    return Curve()


def _native_vec(task: str, cfg: BenchmarkConfig, seed: int) -> Any:
    """The normalised native vector env a learner trains on (VecNormalize over the adapter)."""
    import gymnasium as gym
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from agents.rl.vector import GymnasiumVecEnv

    venv = gym.make_vec(task, num_envs=cfg.n_envs, reward=cfg.reward, observation=cfg.observation)
    vec = VecMonitor(GymnasiumVecEnv(venv))
    vec.seed(seed)
    return VecNormalize(vec, gamma=float(cfg.ppo.get("gamma", 0.99)))


def _residual_vec(task: str, cfg: BenchmarkConfig, seed: int) -> Any:
    """The residual learner's env: the native vector env under :class:`VectorResidualWrapper`.

    The saturated controller's actions come from the lanes in one compiled call, so residual
    PPO trains at PPO's speed (each lane applies what ``ResidualWrapper`` on a single env
    would, which the evaluation uses).
    """
    import gymnasium as gym
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from agents.rl import VectorResidualWrapper
    from agents.rl.vector import GymnasiumVecEnv

    venv = gym.make_vec(task, num_envs=cfg.n_envs, reward=cfg.reward, observation=cfg.observation)
    vec = VecMonitor(GymnasiumVecEnv(VectorResidualWrapper(venv, scale=cfg.residual_scale)))
    vec.seed(seed)
    return VecNormalize(vec, gamma=float(cfg.ppo.get("gamma", 0.99)))


def train_steps(task: str, method: str, cfg: BenchmarkConfig) -> int:
    """The training steps of learner ``method`` on ``task`` (0 for the baselines)."""
    if method in ("random", "paper", "saturated"):
        return 0
    for key in (f"{task}:{method}", task):
        if key in cfg.task_steps:
            return int(cfg.task_steps[key])
    return cfg.sac_steps if method == "sac" else cfg.ppo_steps


def train(task: str, method: str, cfg: BenchmarkConfig, seed: int) -> tuple[Any, Any, dict]:
    """Train ``method`` on ``task``; the model, its VecNormalize and the training record."""
    import torch
    from stable_baselines3 import PPO, SAC

    torch.set_num_threads(1)
    t = time.perf_counter()
    steps = train_steps(task, method, cfg)
    if method == "sac":
        vec, cls, kwargs = _native_vec(task, cfg, seed), SAC, cfg.sac
    elif method == "residual_ppo":
        vec, cls, kwargs = _residual_vec(task, cfg, seed), PPO, cfg.ppo
    else:
        vec, cls, kwargs = _native_vec(task, cfg, seed), PPO, cfg.ppo
    model = cls("MlpPolicy", vec, seed=seed, device="cpu", verbose=0, **kwargs)
    curve = _curve_callback(cfg.curve_every)
    model.learn(steps, callback=curve)
    vec.training = False
    vec.norm_reward = False
    return model, vec, {"train_steps": int(model.num_timesteps), "curve": curve.points,
                        "train_seconds": time.perf_counter() - t}  # fmt: skip


def _learned(
    model: Any, vec: Any, residual: float | None, deterministic: bool = True
) -> Callable[[Any], Callable]:
    """The chooser of a trained model: env -> (obs -> action), a residual if scaled.

    ``deterministic``: the policy's mean action (as RL Zoo evaluates), else a sample of the
    stochastic policy that trained.
    """

    def make(env: Any) -> Callable:
        if residual is not None:
            from agents.rl import ResidualWrapper

            wrapped = ResidualWrapper(env, scale=residual)

            def choose(obs: np.ndarray) -> np.ndarray:
                a, _ = model.predict(vec.normalize_obs(obs), deterministic=deterministic)
                return wrapped.action(a)

            return choose
        return lambda obs: model.predict(vec.normalize_obs(obs), deterministic=deterministic)[0]

    return make


# ----------------------------------------------------------------------------- the runs


def run_method(task: str, method: str, cfg: BenchmarkConfig, seed: int) -> dict[str, Any]:
    """One (task, method, seed) row: train if a learner, then evaluate."""
    t = time.perf_counter()
    record: dict[str, Any] = {"task": task, "method": method, "seed": seed, "train_steps": 0,
                              "observation": cfg.observation}  # fmt: skip
    if method == "random":
        chooser = _random
    elif method in ("paper", "saturated"):
        chooser = _controller(saturate=method == "saturated")
    else:
        model, vec, trained = train(task, method, cfg, seed)
        record.update(trained)
        scale = cfg.residual_scale if method == "residual_ppo" else None
        chooser = _learned(model, vec, scale)
        # the stochastic policy too, from the same starts (its samples seeded by the model's)
        model.set_random_seed(seed)
        sampled = evaluate(task, cfg, seed, _learned(model, vec, scale, deterministic=False))
        record.update({f"stochastic_{k}": sampled[k] for k in ("success", "completed", "route")})
    record.update(evaluate(task, cfg, seed, chooser))
    record["seconds"] = time.perf_counter() - t
    print(
        f"{task:>24} {method:>12} seed {seed}: success {record['success']:.2f}, return "
        f"{record['return']:.1f}, {record['train_steps']} train steps, {record['seconds']:.0f} s",
        flush=True,
    )
    return record


def _mean_std(values: Sequence[float], digits: int = 2, percent: bool = False) -> str:
    scale = 100.0 if percent else 1.0
    unit = "%" if percent else ""
    m = statistics.fmean(values) * scale
    if len(values) < 2:
        return f"{m:.{digits}f}{unit}"
    return f"{m:.{digits}f} ± {statistics.stdev(values) * scale:.{digits}f}{unit}"


def _cell(rows: list[dict[str, Any]], key: str) -> str:
    """A rate's mean over seeds in percent, "-" for rows from before it was recorded."""
    vals = [r[key] for r in rows if key in r]
    return f"{100 * statistics.fmean(vals):.0f}%" if vals else "-"


def _mean_of(rows: list[dict[str, Any]], key: str) -> float | None:
    vals = [r[key] for r in rows if r.get(key) is not None]
    return statistics.fmean(vals) if vals else None


def _observation(row: dict[str, Any]) -> str:
    """The observation a row ran with (rows from before the option: ``"v0"``)."""
    return str(row.get("observation", "v0"))


def control_table(rows: list[dict[str, Any]], cfg: BenchmarkConfig) -> str:
    """One line per (task, method, observation): success mean ± std over seeds and the rest."""
    header = ["task", "method", "obs", "success", "completed", "crashed", "route", "return",
              "S02", "COAR02", "train steps", "wall s", "sampled: success / route"]  # fmt: skip
    lines = []
    for task in cfg.tasks:
        for method in cfg.methods:
            for observation in OBSERVATION_MODES:
                sel = [r for r in rows if r["task"] == task and r["method"] == method
                       and _observation(r) == observation]  # fmt: skip
                if sel:
                    lines.append(_control_line(task, method, observation, sel))
    return markdown_table(header, lines, digits=1)


def _control_line(task: str, method: str, observation: str, sel: list[dict[str, Any]]) -> list:
    """One line of :func:`control_table`: the rows ``sel`` of one (task, method, observation)."""
    return [
        f"`{task}`",
        method,
        observation,
        _mean_std([r["success"] for r in sel], 0, percent=True),
        _mean_std([r["completed"] for r in sel], 0, percent=True),
        _cell(sel, "crash"),
        _cell(sel, "route"),
        _mean_std([r["return"] for r in sel], 1),
        _mean_of(sel, "s02"),
        _mean_of(sel, "coar02"),
        int(statistics.fmean([r["train_steps"] for r in sel])),
        statistics.fmean([r["seconds"] for r in sel]),
        _sampled(sel),
    ]


def _sampled(sel: list[dict[str, Any]]) -> str:
    """The stochastic policy's success (mean ± std) and route, for learners evaluated so."""
    if not all("stochastic_success" in r for r in sel):
        return "-"
    success = _mean_std([r["stochastic_success"] for r in sel], 0, percent=True)
    return f"{success} / {_cell(sel, 'stochastic_route')}"


def _steps(n: int) -> str:
    """A step count as 50k, 1.2M or 512."""
    if n >= 1_000_000:
        return f"{n / 1e6:.2g}M"
    return f"{n / 1000:.0f}k" if n >= 1000 else str(n)


def curve_table(rows: list[dict[str, Any]]) -> str:
    """Training success (the stochastic policy's episodes) against steps, per learner run."""
    learned = [r for r in rows if r.get("curve")]
    if not learned:
        return ""
    lines = []
    for r in learned:
        points = ", ".join(f"{_steps(p['steps'])}: {100 * p['success']:.0f}%" for p in r["curve"])
        lines.append([f"`{r['task']}`", r["method"], _observation(r), r["seed"], points])
    return markdown_table(["task", "method", "obs", "seed", "training success by steps"], lines)


# ----------------------------------------------------------------------------- design env


def design_rows(cfg: BenchmarkConfig, workers: int) -> list[dict[str, Any]]:
    """Best P against evaluations on ``ArmBoxDesign-v0`` for each design searcher."""
    from experiments.design_search_comparison import (
        ComparisonConfig,
        best_curve,
        design_scorer,
        run_heuristic,
        run_maskable_ppo,
        run_random,
    )

    step = 20.0
    comp = ComparisonConfig(
        scenes=(cfg.design_scene,), steps=(step,), budget=cfg.design_budget,
        seeds=cfg.design_seeds, exhaustive=False,
        max_train_timesteps=50_000 if cfg.design_budget > 50 else 200,
    )  # fmt: skip
    scorer = design_scorer(cfg.design_scene, step)
    runs = [run_heuristic(cfg.design_scene, step, cfg.design_budget, workers=workers)]
    runs += [run_random(comp, cfg.design_scene, step, s) for s in cfg.design_seeds]
    if cfg.design_ppo:
        runs += [run_maskable_ppo(comp, cfg.design_scene, step, s) for s in cfg.design_seeds]
    out = []
    for r in runs:
        curve = best_curve(r, scorer)
        out.append(
            {
                "method": r.method,
                "seed": r.seed,
                "evaluations": len(r.pairs),
                "best_p": curve,
                "seconds": r.seconds,
            }
        )
    return out


def design_table(rows: list[dict[str, Any]], cfg: BenchmarkConfig) -> str:
    """Best P (mean ± std over seeds) after a quarter, half and all of the budget."""
    marks = sorted({max(1, cfg.design_budget // 4), max(1, cfg.design_budget // 2),
                    cfg.design_budget})  # fmt: skip
    header = ["searcher", "runs", *[f"best P @ {m}" for m in marks], "evaluations", "wall s"]
    lines = []
    for method in ("random", "heuristic", "maskable_ppo"):
        sel = [r for r in rows if r["method"] == method]
        if not sel:
            continue
        cells = []
        for m in marks:
            vals = [r["best_p"][min(m, len(r["best_p"])) - 1] for r in sel if r["best_p"]]
            vals = [v for v in vals if not math.isnan(v)]
            cells.append(_mean_std(vals, 3) if vals else "-")
        lines.append(
            [method, len(sel), *cells,
             int(statistics.fmean([r["evaluations"] for r in sel])),
             statistics.fmean([r["seconds"] for r in sel])]
        )  # fmt: skip
    return markdown_table(header, lines, digits=1)


# ----------------------------------------------------------------------------- main


def run_benchmark(cfg: BenchmarkConfig, workers: int = 1) -> dict[str, Any]:
    """Every (task, method, seed) row, and the design env's rows if ``cfg.design``."""
    rows = [
        run_method(task, method, cfg, seed)
        for task in cfg.tasks
        for method in cfg.methods
        if method in ("random", "paper", "saturated") or train_steps(task, method, cfg) > 0
        for seed in cfg.seeds
    ]
    design = design_rows(cfg, workers) if cfg.design else []
    return {"rows": rows, "design": design}


def report(result: dict[str, Any], cfg: BenchmarkConfig, command: str) -> str:
    """The Markdown tables (what goes to ``docs/benchmark_rl.md``)."""
    parts = [
        f"Command: `{command}`. Reward `{cfg.reward}`; {len(cfg.seeds)} seeds, "
        f"{cfg.episodes} evaluation episodes per seed and method (the same starts for every "
        'method); success = clean success (`info["is_success"]`), mean ± std over seeds; '
        "crashed: episodes ended by a crash (a wall, self-collision or a joint limit; the rest "
        "of the uncompleted ones ran out of time); route: the share of the route's targets "
        "(poles, then the target workspace's subgoals) reached when the episode ended; "
        "S02 and COAR02 are means over the completed episodes; wall time per seed (training "
        "and evaluation) on a shared 2-core machine.",
        control_table(result["rows"], cfg),
    ]
    curves = curve_table(result["rows"])
    if curves:
        parts += ["Training curves: success rate of the training episodes (stochastic policy) "
                  f"ending in each window of {cfg.curve_every} steps.", curves]  # fmt: skip
    if result["design"]:
        parts += [
            f"Design env `ArmBoxDesign-v0` on `{cfg.design_scene}` (20 cm moves): best P "
            "(eq. 25, the initial design's measures as the scale; lower is better, the initial "
            "design scores 3) after so many distinct evaluations.",
            design_table(result["design"], cfg),
        ]
    return "\n\n".join(p.strip() for p in parts) + "\n"


def _task_steps(pairs: Sequence[str]) -> dict[str, int]:
    """``["ID[:METHOD]=STEPS", ...]`` as a dict; a clear error for a malformed pair."""
    out: dict[str, int] = {}
    for pair in pairs:
        key, sep, steps = pair.partition("=")
        task, _, method = key.partition(":")
        if not sep or not steps.replace("e", "").replace(".", "").isdigit():
            raise SystemExit(
                f"--task-steps wants ID[:METHOD]=STEPS (e.g. ArmBoxOpenBox-v0:sac=2e4): {pair!r}"
            )
        if method and method not in METHODS:
            raise SystemExit(f"--task-steps {pair!r}: unknown method {method!r}; known: {METHODS}")
        out[key] = int(float(steps))
    return out


def merge(folders: Sequence[str]) -> tuple[dict[str, Any], BenchmarkConfig, str]:
    """The rows of several runs' ``results.json`` as one result, its config and commands.

    Tasks and methods are the union, in ladder and :data:`METHODS` order; the design rows
    are the last run's that has any. The commands are joined with ``;``.
    """
    rows: list[dict[str, Any]] = []
    design: list[dict[str, Any]] = []
    commands = []
    configs = []
    for folder in folders:
        data = json.loads((Path(folder) / "results.json").read_text(encoding="utf-8"))
        config = json.loads((Path(folder) / "config.json").read_text(encoding="utf-8"))
        rows += data["rows"]
        design = data["design"] or design
        commands.append(data.get("command", config.get("command", "")))
        configs.append(config["settings"])
    tasks = tuple(t.env_id for t in LADDER if any(r["task"] == t.env_id for r in rows))
    methods = tuple(m for m in METHODS if any(r["method"] == m for r in rows))
    first = configs[0]
    cfg = BenchmarkConfig(
        tasks=tasks, methods=methods, seeds=tuple(first["seeds"]), episodes=first["episodes"],
        reward=first["reward"], curve_every=first["curve_every"],
        design_scene=first["design_scene"], design_budget=first["design_budget"],
    )  # fmt: skip
    return {"rows": rows, "design": design}, cfg, "; ".join(commands)


def main(argv: list[str] | None = None) -> dict[str, Any]:
    defaults = BenchmarkConfig()
    parser = experiment_parser(NAME, __doc__)
    parser.add_argument("--tasks", nargs="+", default=None, help="ladder ids (default: all)")
    parser.add_argument("--methods", nargs="+", default=None, choices=METHODS)
    parser.add_argument("--seeds", type=int, nargs="+", default=None)
    parser.add_argument("--episodes", type=int, default=None)
    parser.add_argument("--ppo-steps", type=float, default=None)
    parser.add_argument("--sac-steps", type=float, default=None)
    parser.add_argument("--n-envs", type=int, default=None)
    parser.add_argument("--reward", default=None, help="progress (default), sparse or paper")
    parser.add_argument(
        "--observation",
        default=None,
        choices=OBSERVATION_MODES,
        help="v0 (default) or ee_clearance (adds the end effector's clearance and wall normal)",
    )
    parser.add_argument("--no-design", action="store_true", help="skip the design env")
    parser.add_argument("--design-ppo", action="store_true", help="add MaskablePPO (design)")
    parser.add_argument(
        "--task-steps",
        nargs="+",
        default=None,
        metavar="ID=STEPS",
        help="learner steps per task or task:method, e.g. ArmBoxExample1-v0=500000 "
        "ArmBoxOpenBox-v0:sac=20000 (0: not there)",
    )
    parser.add_argument(
        "--merge",
        nargs="+",
        default=None,
        metavar="DIR",
        help="no runs: merge these runs' results.json into one report (and the docs table)",
    )
    parser.add_argument("--docs", default=None, help=f"tables written here (default {DOCS})")
    args = parser.parse_args(argv)
    cfg = replace(defaults, **QUICK) if args.quick else defaults
    given = {
        "tasks": None if args.tasks is None else tuple(args.tasks),
        "methods": None if args.methods is None else tuple(args.methods),
        "seeds": None if args.seeds is None else tuple(args.seeds),
        "episodes": args.episodes,
        "ppo_steps": None if args.ppo_steps is None else int(args.ppo_steps),
        "sac_steps": None if args.sac_steps is None else int(args.sac_steps),
        "n_envs": args.n_envs,
        "reward": args.reward,
        "observation": args.observation,
        "design_ppo": True if args.design_ppo else None,
        "design": False if args.no_design else None,
    }
    if args.task_steps is not None:
        given["task_steps"] = _task_steps(args.task_steps)
    cfg = replace(cfg, **{k: v for k, v in given.items() if v is not None})
    out = Output(NAME, args.out, quick=args.quick)
    given_argv = sys.argv[1:] if argv is None else list(argv)
    command = " ".join(["python -m experiments.benchmark_rl", *given_argv])
    if args.merge:
        result, cfg, command = merge(args.merge)
    else:
        # --quick: the heuristic search in this process (a pool's start-up costs seconds)
        result = run_benchmark(cfg, workers=1 if args.quick else args.workers)
    tables = report(result, cfg, command)
    out.save_config(cfg, seeds=cfg.seeds, argv=argv)
    out.write_json("results.json", {**result, "command": command})
    out.write_report("RL benchmark", [tables])
    docs = Path(args.docs) if args.docs else (None if args.quick else DOCS)
    if docs is not None:
        docs.write_text("# RL benchmark\n\n" + tables, encoding="utf-8")
    print(json.dumps({"written": str(out.path("results.md"))}))
    return result


if __name__ == "__main__":
    main()
