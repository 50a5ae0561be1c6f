"""Design evaluations per second on example1, and where a controller step's time goes.

Designs: example1's initial design, its 20 two-link permutations, then theirs, up to
``--designs`` (default 100) distinct designs, each simulated once without the cache. Measured:

* evaluations per second serially on one core (``evaluate_design``), and with
  ``agents.backends.ProcessPoolBackend`` on all cores (pool started and warmed up on other
  designs first, so numba compilation in the workers is not counted);
* cost per controller step (total time / total steps of the test trajectories) as a ratio to a
  bare ``NullSpaceController.step_with_repel``, replayed on inputs recorded in the same run;
* a per-step breakdown by manual timing of the phases of ``TestTrajectory``: controller
  (``step_with_repel`` + ``coar_of``), fields (repelling and end-effector velocities), pose and
  clearance (forward kinematics, ``world.set_pose``, ``world.clearance``), ``link_contacts``,
  and the rest (bookkeeping: outcome tests, logs, target switching).

The compiled evaluator (:mod:`armbox_gym.sim.compiled`) is measured beside it in the same run:
compiled evaluations per second on one core (one design per call, one numba thread) and batched
(``evaluate_designs`` of all designs, all numba threads), each as a ratio to the pymunk path;
a compiled step (kernel time / steps) against the bare controller step; numba's compile (or
cache load) time of the compiled kernels in this process, first call vs second; and the peak
memory of a batch of ``--memory-batch`` designs (tracemalloc: NumPy's buffers included).

Usage: PYTHONPATH=. python -m experiments.bench_evaluation [--designs 100] [--workers N]
"""

from __future__ import annotations

import argparse
import os
import time
from collections import defaultdict

import numba as nb
import numpy as np

from agents.backends import ProcessPoolBackend, SceneEvaluator
from armbox_gym.core.controller import NullSpaceController
from armbox_gym.core.design_space import apply_move, move_pairs
from armbox_gym.core.types import Design
from armbox_gym.scene.library import load_scene
from armbox_gym.sim.evaluation import clear_caches, evaluate_design, evaluate_designs
from armbox_gym.sim.task import TestTrajectory
from armbox_gym.sim.world import World

TARGET_PER_CORE = 100.0
"""Evaluations per second per core the issue asks for."""


def designs_around(initial: Design, count: int, step: float = 10.0) -> list[Design]:
    """The initial design, its permutations, theirs, ... (breadth first), ``count`` in all."""
    out, seen, frontier = [], {initial}, [initial]
    out.append(initial)
    pairs = move_pairs(len(initial))
    while frontier and len(out) < count:
        nxt = []
        for d in frontier:
            for i, j in pairs:
                m = apply_move(d, i, j, step)
                if m is not None and m not in seen:
                    seen.add(m)
                    out.append(m)
                    nxt.append(m)
                    if len(out) == count:
                        return out
        frontier = nxt
    return out


def run_trajectory(scene, design: Design) -> int:
    """evaluate_design's loop; returns the number of controller steps taken."""
    task = TestTrajectory.from_scene(scene, np.array(design))
    steps = 0
    while not task.done:
        task.step(task.baseline_velocity())
        steps += 1
    return steps


class Timers:
    """Wrap methods with accumulating perf_counter timers (restored by :meth:`restore`)."""

    def __init__(self) -> None:
        self.total: dict[str, float] = defaultdict(float)
        self._undo: list[tuple[type, str, object]] = []

    def wrap(self, cls: type, name: str, label: str) -> None:
        """Time every call of ``cls.name`` into ``self.total[label]``."""
        original = getattr(cls, name)
        total = self.total
        clock = time.perf_counter

        def timed(*args, **kwargs):
            t = clock()
            try:
                return original(*args, **kwargs)
            finally:
                total[label] += clock() - t

        self._undo.append((cls, name, original))
        setattr(cls, name, timed)

    def restore(self) -> None:
        """Put the original methods back."""
        for cls, name, original in reversed(self._undo):
            setattr(cls, name, original)
        self._undo.clear()


def breakdown(scene, designs: list[Design]) -> tuple[dict[str, float], int, float]:
    """Seconds per phase over all designs' trajectories, total steps, total seconds.

    The timed phases do not nest: "pose + clearance" is ``TestTrajectory._update_pose``
    (forward kinematics, ``world.set_pose``, ``world.clearance``), the rest are leaf calls.
    """
    timers = Timers()
    timers.wrap(NullSpaceController, "step_with_repel", "controller")
    timers.wrap(NullSpaceController, "coar_of", "controller")
    timers.wrap(TestTrajectory, "repelling_velocities", "fields")
    timers.wrap(TestTrajectory, "desired_ee_velocity", "fields")
    timers.wrap(TestTrajectory, "_update_pose", "pose + clearance")
    timers.wrap(World, "link_contacts", "link_contacts")
    try:
        steps = 0
        t = time.perf_counter()
        for d in designs:
            steps += run_trajectory(scene, d)
        total = time.perf_counter() - t
    finally:
        timers.restore()
    return dict(timers.total), steps, total


def bare_controller_step(scene, design: Design, repeats: int) -> float:
    """Seconds per NullSpaceController.step_with_repel on inputs recorded along a trajectory."""
    task = TestTrajectory.from_scene(scene, np.array(design))
    inputs = []
    while not task.done:
        lam, active = task.repelling_velocities()
        inputs.append((task.angles.copy(), task.desired_ee_velocity().copy(), lam, active))
        task.step(task.baseline_velocity())
    ctrl = task.controller
    for args in inputs[:5]:  # warm
        ctrl.step_with_repel(*args)
    t = time.perf_counter()
    for _ in range(repeats):
        for args in inputs:
            ctrl.step_with_repel(*args)
    return (time.perf_counter() - t) / (repeats * len(inputs))


def memory_of_batch(scene, designs: list[Design], count: int) -> int:
    """Peak bytes (tracemalloc) of ``evaluate_designs`` of ``count`` designs (repeats)."""
    import tracemalloc

    batch = [designs[k % len(designs)] for k in range(count)]
    tracemalloc.start()
    evaluate_designs(scene, batch)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return peak


def max_rss() -> float:
    """This process's peak resident set size so far, bytes (Linux: ru_maxrss in KiB)."""
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--designs", type=int, default=100)
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--memory-batch", type=int, default=10_000)
    args = parser.parse_args()

    scene = load_scene("example1")
    designs = designs_around(tuple(scene.initial_design), args.designs)
    warm = designs_around(tuple(scene.initial_design), args.designs + 2 * args.workers)
    warm = warm[args.designs :]

    # numba: compile (first run) or load from the cache (later runs) the compiled kernels
    t = time.perf_counter()
    evaluate_designs(scene, warm[:1], threads=1)
    compile_serial = time.perf_counter() - t
    t = time.perf_counter()
    evaluate_designs(scene, warm[:4])
    compile_parallel = time.perf_counter() - t
    t = time.perf_counter()
    evaluate_designs(scene, warm[1:5])
    second_call = time.perf_counter() - t
    # warm-up of the pymunk path: numba compilation, caches of lazily built scene data
    for d in warm[:2]:
        evaluate_design(scene, d, backend="pymunk")

    t = time.perf_counter()
    evals = [evaluate_design(scene, d, backend="pymunk") for d in designs]
    serial = time.perf_counter() - t

    clear_caches()  # w_max computed afresh, as on the pymunk path
    evaluate_designs(scene, warm[:1], threads=1)
    t = time.perf_counter()
    compiled_one = [evaluate_design(scene, d) for d in designs]  # one design per kernel call
    compiled_serial = time.perf_counter() - t
    clear_caches()
    evaluate_designs(scene, warm[:1], threads=1)
    t = time.perf_counter()
    compiled_batch = evaluate_designs(scene, designs)
    batched = time.perf_counter() - t
    t = time.perf_counter()
    evaluate_designs(scene, designs, threads=1)  # w_max cached now: the kernel alone
    kernel_only = time.perf_counter() - t
    assert compiled_one == evals, "compiled and pymunk evaluations differ"
    assert compiled_batch == evals, "batched compiled and pymunk evaluations differ"
    outcomes: dict[str, int] = defaultdict(int)
    for ev in evals:
        outcomes[ev.outcome.value] += 1

    evaluator = SceneEvaluator("example1", scene.source_hash, backend="pymunk")
    with ProcessPoolBackend(workers=args.workers) as pool:
        t = time.perf_counter()
        list(pool.map(evaluator, warm))  # start and compile in the workers
        startup = time.perf_counter() - t
        t = time.perf_counter()
        pooled = list(pool.map(evaluator, designs))
        parallel = time.perf_counter() - t
    assert [e.outcome for e in pooled] == [e.outcome for e in evals]
    assert [e.steps for e in pooled] == [e.steps for e in evals]

    phases, steps, timed_total = breakdown(scene, designs)
    t = time.perf_counter()
    steps_again = sum(run_trajectory(scene, d) for d in designs)
    untimed_total = time.perf_counter() - t
    assert steps_again == steps
    bare = bare_controller_step(scene, tuple(scene.initial_design), repeats=20)
    per_step = untimed_total / steps
    compiled_step = kernel_only / steps
    peak = memory_of_batch(scene, designs, args.memory_batch)

    n = len(designs)
    print(f"example1: {n} designs ({', '.join(f'{k} {v}' for k, v in sorted(outcomes.items()))})")
    print(f"{steps} controller steps in all, {steps / n:.0f} per design")
    load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
    print(f"{os.cpu_count()} cores; load average at the end {load} (other jobs share them)\n")
    print("| measurement | value |")
    print("|---|---:|")
    print(f"| serial, 1 core: evaluations/s | {n / serial:.1f} |")
    print(
        f"| process pool, {args.workers} workers: evaluations/s | {n / parallel:.1f} "
        f"(x{serial / parallel:.2f}) |"
    )
    print(f"| process pool start + numba compile in workers, s | {startup:.2f} |")
    print(f"| target per core: evaluations/s | {TARGET_PER_CORE:.0f} |")
    rate_c = n / compiled_serial
    print(
        f"| compiled, 1 core, one design per call: evaluations/s | {rate_c:.1f} "
        f"(x{serial / compiled_serial:.1f} pymunk) |"
    )
    print(
        f"| compiled, batched ({n} designs, {nb.get_num_threads()} threads): evaluations/s | "
        f"{n / batched:.1f} (x{serial / batched:.1f} pymunk) |"
    )
    print(
        f"| compiled kernel alone, 1 thread (w_max cached): evaluations/s | "
        f"{n / kernel_only:.1f} (x{serial / kernel_only:.1f} pymunk) |"
    )
    print(f"| compiled step (kernel alone / steps), us | {compiled_step * 1e6:.2f} |")
    print(f"| compiled step / bare controller step | {compiled_step / bare:.2f}x |")
    print(
        f"| numba compile or cache load, serial kernel / parallel kernel / second call, s | "
        f"{compile_serial:.2f} / {compile_parallel:.2f} / {second_call:.3f} |"
    )
    print(
        f"| peak memory of a batch of {args.memory_batch} designs (tracemalloc), MB | "
        f"{peak / 1e6:.1f} (process peak RSS {max_rss() / 1e6:.0f} MB) |"
    )
    verdict = "met" if n / serial >= TARGET_PER_CORE else "NOT met"
    print(f"| serial rate vs target | {n / serial / TARGET_PER_CORE:.2f}x ({verdict}) |")
    print(f"| time per controller step (all included), us | {per_step * 1e6:.1f} |")
    print(f"| bare step_with_repel, us | {bare * 1e6:.1f} |")
    print(f"| step cost / bare controller step | {per_step / bare:.1f}x |")
    print()
    print(f"Per-step breakdown (manually timed run: {timed_total / steps * 1e6:.1f} us/step,")
    print(f"timer overhead included; untimed run {per_step * 1e6:.1f} us/step)\n")
    print("| phase | us/step | share |")
    print("|---|---:|---:|")
    rest = timed_total - sum(phases.values())
    for label in ("controller", "fields", "pose + clearance", "link_contacts"):
        sec = phases.get(label, 0.0)
        print(f"| {label} | {sec / steps * 1e6:.1f} | {sec / timed_total:.0%} |")
    print(f"| bookkeeping (rest) | {rest / steps * 1e6:.1f} | {rest / timed_total:.0%} |")
    print(f"| total | {timed_total / steps * 1e6:.1f} | 100% |")


if __name__ == "__main__":
    main()
