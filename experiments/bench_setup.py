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

``--reference DIR``: also run each strategy with the code in DIR (another checkout of the
project, e.g. ``git worktree add DIR COMMIT``), in a process of its own, just before this
code's run of the same scene and strategy (so the two share the machine's load); its rows are
marked ``(ref)`` and its ratios are against its own ``tpe``. The start-pose check
(:func:`~armbox_gym.core.pose_kernels.pose_violations_kernel`, compiled too) is timed as
well (``pose s``) and the overhead given both ways: outside the trajectory kernels
(``overhead``) and outside every compiled kernel of the evaluation (``overhead excl. pose``).

Run ``python -m experiments.bench_setup [--time S] [--scenes A B ...] [--threads N]
[--strategies ...] [--reference DIR] [--quality]`` (``--quick``: 2 s per run). Units: s.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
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
    pose: float = 0.0

    @property
    def overhead(self) -> float:
        """The set-up's own share of its time (outside the compiled trajectory kernels)."""
        return 1.0 - self.kernel / self.seconds

    @property
    def overhead_excl_pose(self) -> float:
        """The share outside every compiled kernel of the evaluation (the pose check too)."""
        return 1.0 - (self.kernel + self.pose) / self.seconds


@contextmanager
def kernel_clock(total: list[float], pose: list[float] | None = None) -> Any:
    """Time the evaluation's compiled kernels: trajectories into ``total[0]`` (s).

    With ``pose``, the start-pose check's kernel too, into ``pose[0]`` (s).
    """
    if pose is not None:
        import agents.setup.objective as objective

        real_pose = objective.pose_violations_kernel

        def checked(*args: Any) -> Any:
            t = time.perf_counter()
            try:
                return real_pose(*args)
            finally:
                pose[0] += time.perf_counter() - t

        objective.pose_violations_kernel = checked  # type: ignore[assignment]
        try:
            with kernel_clock(total):
                yield
        finally:
            objective.pose_violations_kernel = real_pose
        return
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
    total, pose = [0.0], [0.0]
    with kernel_clock(total, pose):
        t = time.perf_counter()
        result = setup_scene(scene, settings=settings)
        wall = time.perf_counter() - t
    return Timing(len(result.trials), wall, total[0], result.evaluations, result.solved, pose[0])


REFERENCE_RUN = """
import json, sys, time
import agents.setup.objective as objective
import experiments.bench_setup as b
scene = b.scene_of(sys.argv[1])
args = (sys.argv[2], float(sys.argv[3]), int(sys.argv[4]), int(sys.argv[5]))
b.run(scene, args[0], 0.5, *args[2:])  # Python's own warm-up, as the main run does
pose, real = [0.0], objective.pose_violations_kernel
def checked(*a):
    t = time.perf_counter()
    try:
        return real(*a)
    finally:
        pose[0] += time.perf_counter() - t
objective.pose_violations_kernel = checked
t = b.run(scene, *args)
print(json.dumps({**{f: getattr(t, f) for f in ("trials", "seconds", "kernel", "evaluations",
                                                "solved")}, "pose": pose[0]}))
"""
"""What :func:`run_reference` runs in the reference checkout: its own :func:`run`, the
start-pose check's kernel timed around it (an older ``run`` does not time it)."""


def run_reference(
    folder: str, spec: str, strategy: str, seconds: float, seed: int, threads: int | None
) -> Timing:
    """:func:`run` with the code of the checkout ``folder``, in a process of its own."""
    env = {**os.environ, "PYTHONPATH": os.path.abspath(folder)}
    out = subprocess.run(
        [sys.executable, "-c", REFERENCE_RUN, spec, strategy, str(seconds), str(seed),
         str(threads or 1)],
        cwd=folder, env=env, capture_output=True, text=True, check=False,
    )  # fmt: skip
    if out.returncode != 0:
        raise SystemExit(f"bench_setup: the reference in {folder} failed: {out.stderr[-2000:]}")
    d = json.loads(out.stdout.strip().splitlines()[-1])
    return Timing(int(d["trials"]), float(d["seconds"]), float(d["kernel"]),
                  int(d["evaluations"]), bool(d["solved"]), float(d.get("pose", 0.0)))  # fmt: skip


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
    parser.add_argument(
        "--reference", metavar="DIR", default=None,
        help="also run each strategy with the code of the checkout DIR, just before this one",
    )  # fmt: skip
    args = parser.parse_args(argv)
    if args.reference is not None and not os.path.isdir(args.reference):
        raise SystemExit(f"bench_setup: --reference {args.reference!r} is not a folder")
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
        runs: dict[str, dict[str, Timing]] = {"": {}, " (ref)": {}}
        for s in strategies:
            if args.reference is not None:
                runs[" (ref)"][s] = run_reference(
                    args.reference, spec, s, seconds, args.seed, args.threads
                )
            runs[""][s] = run(scene, s, seconds, args.seed, args.threads)
        for mark in (" (ref)", ""):
            got = runs[mark]
            for s, t in got.items():
                rows.append([spec, s + mark, t.trials, t.trials / t.seconds,
                             t.evaluations / t.seconds, t.kernel, t.pose, t.overhead,
                             t.overhead_excl_pose, t.solved])  # fmt: skip
            a = got.get("tpe")
            for s, b in got.items():
                if a is None or s == "tpe":
                    continue
                trial_ratio = (b.trials / b.seconds) / (a.trials / a.seconds)
                eval_ratio = (b.evaluations / b.seconds) / (a.evaluations / a.seconds)
                ratios.append([spec, s + mark, trial_ratio, eval_ratio, a.overhead, b.overhead])
    print(f"{seconds:g} s per run, {args.threads} numba thread(s); uptime: "
          f"{' '.join(f'{v:.2f}' for v in os.getloadavg())}")  # fmt: skip
    print(markdown_table(
        ["scene", "strategy", "trials", "trials/s", "evaluations/s", "kernel s", "pose s",
         "overhead", "overhead excl. pose", "solved"], rows,
    ))  # fmt: skip
    print(markdown_table(
        ["scene", "strategy", "trials/s / tpe", "evaluations/s / tpe", "overhead tpe",
         "overhead"], ratios,
    ))  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
