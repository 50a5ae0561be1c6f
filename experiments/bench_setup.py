"""Set-up trials per second: the one-at-a-time TPE set-up against the batched one, same run.

Each scene (benchmark scenes by name, generated ones as ``FAMILY:SEED[:LEVEL]``) is set up
twice with the same seed and wall-time budget, without the motion planner (so the seconds are
the trial loop's): ``strategy="tpe"`` (the one-at-a-time set-up: Optuna's TPE, every other
trial uniform, each trial's scene rebuilt and its start poses run in a call of their own) and
``strategy="batch"`` (batches proposed by CMA-ES with uniform draws, each evaluated in one
compiled call, :mod:`agents.setup.batch`). Both on one numba thread unless ``--threads``.

Per run: trials, trials per second, test trajectories (evaluations) per second, the seconds
inside the compiled kernels (timed around every kernel call) and the set-up's own overhead:
the share of the trial loop's time outside them. Printed: the table and, per scene, the
ratios batch / tpe of trials per second and of evaluations per second. The numbers depend on
the machine's load: only the ratios of one run mean something (``uptime`` is printed with
them).

``--quality``: instead, whether each strategy solves each scene within ``--time`` seconds
(the default set-up, planner included, stopping at the first solved trial) and the seconds to
that first solution, the same seed for both; ``--scenes all`` is the 9 benchmark scenes.

``--strategies``: which set-ups, ``tpe``, ``batch`` or ``batch:N`` (N trials per batch; default
``tpe batch``); the ratios are each one's against ``tpe``. Every set-up compiles (or loads) its
kernels before its clock starts, so no run pays numba's compile.

Run ``python -m experiments.bench_setup [--time S] [--scenes A B ...] [--threads N]
[--strategies ...] [--quality]`` (``--quick``: 2 s per run). Units: s.
"""

from __future__ import annotations

import os
import time
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

import armbox_gym.sim.evaluation as evaluation
from agents.setup import SetupSettings, setup_scene
from armbox_gym.scene.generate import generate
from armbox_gym.scene.model import Scene
from experiments.benchmark_scenes import BENCHMARK_SCENES
from experiments.common import experiment_parser, markdown_table
from experiments.setup_benchmark import load

NAME = "bench_setup"

KERNELS = (
    "run_trajectories",
    "run_trajectories_serial",
    "run_trajectories_variants",
    "run_trajectories_variants_serial",
)
"""The compiled kernels :mod:`armbox_gym.sim.evaluation` calls (timed)."""


@dataclass
class Timing:
    """What one set-up run cost.

    Attributes:
        trials: trials run.
        seconds: the set-up's wall time, s.
        kernel: seconds inside the compiled kernels, s.
        evaluations: test trajectories simulated.
        solved: whether it was solved.
    """

    trials: int
    seconds: float
    kernel: float
    evaluations: int
    solved: bool

    @property
    def overhead(self) -> float:
        """The set-up's own share of its time (outside the compiled kernels)."""
        return 1.0 - self.kernel / self.seconds


@contextmanager
def kernel_clock(total: list[float]) -> Any:
    """Time every compiled-kernel call of the evaluation module into ``total[0]`` (s)."""
    real = {k: getattr(evaluation, k) for k in KERNELS}

    def timed(fn: Any) -> Any:
        def call(*args: Any) -> Any:
            t = time.perf_counter()
            try:
                return fn(*args)
            finally:
                total[0] += time.perf_counter() - t

        return call

    for k, fn in real.items():
        setattr(evaluation, k, timed(fn))
    try:
        yield
    finally:
        for k, fn in real.items():
            setattr(evaluation, k, fn)


def scene_of(spec: str) -> Scene:
    """A benchmark or shipped scene by name, or ``FAMILY:SEED[:LEVEL]`` generated."""
    if ":" in spec:
        family, seed, *level = spec.split(":")
        return generate(family, int(seed), level[0] if level else "medium")
    return load(spec)


def parse_strategy(spec: str) -> dict[str, Any]:
    """A strategy's settings: ``tpe``, ``batch`` or ``batch:N`` (N trials per batch)."""
    name, _, size = spec.partition(":")
    if name not in ("tpe", "batch") or (size and (name != "batch" or not size.isdigit())):
        raise SystemExit(f"bench_setup: a strategy is tpe, batch or batch:N, got {spec!r}")
    return {"strategy": name, **({"batch_size": int(size)} if size else {})}


def run(scene: Scene, strategy: str, seconds: float, seed: int, threads: int | None) -> Timing:
    """One time-limited set-up of ``scene`` with a strategy (:func:`parse_strategy`), timed.

    The set-up compiles (or loads) its kernels before its clock starts
    (:func:`agents.setup.warmup.warm_up`), so ``seconds`` are the trial loop's.
    """
    settings = SetupSettings(
        budget=None, time_limit=seconds, seed=seed, plan=False, threads=threads,
        **parse_strategy(strategy),
    )  # fmt: skip
    total = [0.0]
    with kernel_clock(total):
        t = time.perf_counter()
        result = setup_scene(scene, settings=settings)
        wall = time.perf_counter() - t
    return Timing(len(result.trials), wall, total[0], result.evaluations, result.solved)


def quality(
    specs: list[str],
    seconds: float,
    seed: int,
    threads: int | None,
    strategies: tuple[str, ...] = ("tpe", "batch"),
) -> int:
    """Print, per scene and strategy, solved or not and the seconds to the first solution."""
    rows = []
    for spec in specs:
        scene = scene_of(spec)
        for strategy in strategies:
            settings = SetupSettings(
                budget=None, time_limit=seconds, seed=seed, stop_when_solved=True,
                threads=threads, **parse_strategy(strategy),
            )  # fmt: skip
            r = setup_scene(scene, settings=settings)
            first = r.trials[r.first_solved] if r.first_solved is not None else None
            rows.append([spec, strategy, r.solved, None if first is None else first.elapsed,
                         None if first is None else first.number + 1, len(r.trials),
                         r.best_trial.score])  # fmt: skip
            print(markdown_table(["scene", "strategy", "solved", "s to first", "trials to first",
                                  "trials", "best score"], rows[-1:]), flush=True)  # fmt: skip
    print(f"{seconds:g} s per scene; uptime: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")
    print(markdown_table(["scene", "strategy", "solved", "s to first", "trials to first",
                          "trials", "best score"], rows))  # fmt: skip
    for strategy in strategies:
        solved = [r for r in rows if r[1] == strategy and r[2]]
        print(f"{strategy}: {len(solved)} of {len(specs)} solved")
    return 0


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print its table."""
    parser = experiment_parser(NAME, __doc__)
    parser.add_argument("--time", type=float, default=20.0, help="seconds per run (default 20)")
    parser.add_argument(
        "--scenes", nargs="+", default=["engine_bay", "duct:1:medium"],
        help="benchmark scene names or FAMILY:SEED[:LEVEL] (default engine_bay duct:1:medium)",
    )  # fmt: skip
    parser.add_argument("--seed", type=int, default=0, help="the set-ups' seed")
    parser.add_argument("--threads", type=int, default=1, help="numba threads (default 1)")
    parser.add_argument("--quality", action="store_true", help="solved and time to solution")
    parser.add_argument(
        "--strategies", nargs="+", default=["tpe", "batch"],
        help="tpe, batch or batch:N (N trials per batch); the ratios are each against tpe",
    )  # fmt: skip
    args = parser.parse_args(argv)
    seconds = 2.0 if args.quick else args.time
    if args.scenes == ["all"]:
        args.scenes = list(BENCHMARK_SCENES)
    strategies = tuple(args.strategies)
    for strategy in strategies:
        parse_strategy(strategy)
    if args.quality:
        return quality(args.scenes, seconds, args.seed, args.threads, strategies)
    rows = []
    ratios = []
    for spec in args.scenes:
        scene = scene_of(spec)
        for strategy in strategies:  # a first short run of each (Python's own warm-up)
            run(scene, strategy, 0.5, args.seed, args.threads)
        got = {s: run(scene, s, seconds, args.seed, args.threads) for s in strategies}
        for s, t in got.items():
            rows.append([spec, s, t.trials, t.trials / t.seconds, t.evaluations / t.seconds,
                         t.kernel, t.overhead, t.solved])  # fmt: skip
        a = got.get("tpe")
        for s, b in got.items():
            if a is None or s == "tpe":
                continue
            trial_ratio = (b.trials / b.seconds) / (a.trials / a.seconds)
            eval_ratio = (b.evaluations / b.seconds) / (a.evaluations / a.seconds)
            ratios.append([spec, s, trial_ratio, eval_ratio, a.overhead, b.overhead])
    print(f"{seconds:g} s per run, {args.threads} numba thread(s); uptime: "
          f"{' '.join(f'{v:.2f}' for v in os.getloadavg())}")  # fmt: skip
    print(markdown_table(
        ["scene", "strategy", "trials", "trials/s", "evaluations/s", "kernel s", "overhead",
         "solved"], rows,
    ))  # fmt: skip
    print(markdown_table(
        ["scene", "strategy", "trials/s / tpe", "evaluations/s / tpe", "overhead tpe",
         "overhead"], ratios,
    ))  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
