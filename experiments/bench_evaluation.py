"""Design evaluations per second on example1, and where a controller step's time goes.

Designs: example1's initial design, its 20 two-link permutations, then theirs, up to
``--designs`` (default 100) distinct designs, each simulated once without the cache. Measured:

* evaluations per second serially on one core (``evaluate_design``), and with
  ``agents.executors.ProcessPoolBackend`` on all cores (pool started and warmed up on other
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
the raw kernels (``run_trajectories_serial`` and ``run_trajectories`` called directly on
prepared arrays, without evaluate_designs' Python around them); a compiled step (kernel time /
steps) against the bare controller step; numba's compile (or
cache load) time of the compiled kernels in this process, first call vs second; and the peak
memory of a batch of ``--memory-batch`` designs (tracemalloc: NumPy's buffers included).
The timed runs are repeated ``--repeats`` times (interleaved; the best of each kept).

Where a compiled step's time goes (numba has no profiler): the designs' recorded trajectories
are replayed through each sub-kernel of the compiled step separately, each in its own compiled
loop over all recorded steps (:func:`subkernel_times`): forward kinematics, the nearest-wall
query, the fields (eqs. 23-24), the controller (eq. 20 and COAR), the step's sweep and contact
tests, and, for comparison, the unculled reference kernels the pymunk path runs
(``nearest_wall_kernel``, ``step_sweep_kernel``). The rest of the kernel's time per step
(bookkeeping: logs, targets, outcome tests) is the compiled step less their sum.

Usage: PYTHONPATH=. python -m experiments.bench_evaluation [--designs 100] [--workers N]
"""

from __future__ import annotations

import argparse
import os
import time
from collections import defaultdict

import numba as nb
import numpy as np

from agents.executors import ProcessPoolBackend, SceneEvaluator
from armbox_gym.core.controller import NullSpaceController
from armbox_gym.core.design_space import apply_move, move_pairs
from armbox_gym.core.kernels import (
    coar_of_jacobian_kernel,
    fk_kernel,
    repel_kernel,
    step_into_kernel,
)
from armbox_gym.core.kinematics import reduce_design
from armbox_gym.core.sweep import step_contact_kernel, step_sweep_kernel
from armbox_gym.core.types import Design
from armbox_gym.core.wall_kernels import (
    cull_slack,
    nearest_wall_culled_kernel,
    nearest_wall_kernel,
    wall_boxes,
)
from armbox_gym.scene.library import load_scene
from armbox_gym.sim.codes import DOF, FLOAT_FIELDS, INT_FIELDS
from armbox_gym.sim.compiled import compile_scene, run_trajectories, run_trajectories_serial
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


def kernel_arrays(scene, designs: list[Design]) -> tuple:
    """The arguments of :func:`run_trajectories` for ``designs`` (as evaluate_designs builds)."""
    cs = compile_scene(scene)
    reduced = [
        reduce_design(np.asarray(d, dtype=np.float64), scene.initial_angles) for d in designs
    ]
    m = max(r[0].size for r in reduced)
    lengths = np.zeros((len(reduced), m))
    angles = np.zeros((len(reduced), m))
    out_i = np.zeros((len(reduced), len(INT_FIELDS)), dtype=np.int64)
    out_f = np.zeros((len(reduced), len(FLOAT_FIELDS)))
    for row, (lens, ang) in enumerate(reduced):
        lengths[row, : lens.size] = lens
        angles[row, : ang.size] = ang
        out_i[row, DOF] = lens.size
    return (lengths, angles, cs.arrays, cs.params, out_i, out_f)


def time_kernel(kernel, args: tuple) -> float:
    """Seconds of one call of a trajectories kernel (the angles copied first: it writes them)."""
    call = (args[0], args[1].copy(), *args[2:])
    t = time.perf_counter()
    kernel(*call)
    return time.perf_counter() - t


# --------------------------------------------------------------- sub-kernels of a compiled step


@nb.njit(cache=True)
def _time_fk(lengths, angles, base, pts, reps):  # pragma: no cover - compiled
    for _ in range(reps):
        for s in range(angles.shape[0]):
            fk_kernel(lengths, angles[s], base[0], base[1], pts[s])


@nb.njit(cache=True)
def _time_nearest(pts, first, a, b, nrm, tan, boxes, params, slack, qd, qn, qt, qw, culled, reps):
    for _ in range(reps):  # pragma: no cover - compiled
        for s in range(pts.shape[0]):
            if culled:
                nearest_wall_culled_kernel(
                    pts[s, first:], a, b, nrm, tan, boxes, params[5], params[7], slack, qd[s],
                    qn[s], qt[s], qw[s],
                )  # fmt: skip
            else:
                nearest_wall_kernel(
                    pts[s, first:], a, b, nrm, tan, params[5], params[7], qd[s], qn[s], qt[s],
                    qw[s],
                )  # fmt: skip


@nb.njit(cache=True)
def _time_fields(qd, qn, qt, qw, fields, params, lam, active, reps):  # pragma: no cover
    m = qd.shape[1] - 1
    for _ in range(reps):
        for s in range(qd.shape[0]):
            repel_kernel(
                qd[s, :m], qw[s, :m], fields[0], fields[1], fields[2], fields[3], fields[4],
                qn[s, :m], qt[s, :m], params[0], params[1], lam[s], active[s],
            )  # fmt: skip


@nb.njit(cache=True)
def _time_controller(lengths, angles, xd, lam, active, reps):  # pragma: no cover - compiled
    n = lengths.shape[0]
    spts = np.empty((n + 1, 2))
    jp = np.empty((2, n))
    jinv = np.empty((n, 2))
    g = np.empty((2, n))
    ginv = np.empty((n, 2))
    jo = np.empty((2, n))
    td = np.empty(n)
    null = np.empty(n)
    off = np.zeros(5)  # no self-avoidance (the paper's controller)
    for _ in range(reps):
        for s in range(angles.shape[0]):
            step_into_kernel(
                lengths, angles[s], xd[s], lam[s], active[s], False, spts, jp, jinv, g, ginv,
                td, null, jo, off,
            )  # fmt: skip
            coar_of_jacobian_kernel(td, jp, jinv)


@nb.njit(cache=True)
def _time_sweep(pts, first, a, b, boxes, params, slack, culled, reps):  # pragma: no cover
    n = pts.shape[1] - 1
    cd = np.empty(n + 1 - first)
    cw = np.empty(n + 1 - first, dtype=np.int64)
    ld = np.empty(n)
    lw = np.empty(n, dtype=np.int64)
    lc = np.empty(n, dtype=np.int64)
    ls = np.empty(n, dtype=np.int64)
    reach = params[4] + params[5]
    for _ in range(reps):
        for s in range(pts.shape[0] - 1):
            if culled:
                step_contact_kernel(
                    pts[s], pts[s + 1], first, a, b, boxes, params[5], params[0], reach, slack,
                    cd, cw,
                )  # fmt: skip
            else:
                step_sweep_kernel(
                    pts[s], pts[s + 1], first, a, b, params[5], params[0], cd, cw, ld, lw, lc, ls
                )


SUBKERNELS = (
    "forward kinematics",
    "nearest wall (culled)",
    "fields (eqs. 23-24)",
    "controller (eq. 20 + COAR)",
    "sweep + contacts (culled)",
)
"""The phases of a compiled step timed by :func:`subkernel_times` (they sum to a step)."""
REFERENCE_KERNELS = ("nearest wall, all walls (reference)", "step_sweep_kernel (reference)")
"""The unculled kernels the pymunk path runs, timed the same way for comparison."""


def subkernel_times(scene, designs: list[Design], reps: int = 20) -> tuple[dict[str, float], int]:
    """Seconds per step of each sub-kernel of the compiled step, replayed on recorded poses.

    Each design's test trajectory is recorded on the pymunk path (the same poses as the
    compiled one); every phase then runs ``reps`` times over all of its steps in its own
    compiled loop, so the timings are the kernels' own (no Python between calls).

    Returns:
        (seconds per step by phase name, number of steps replayed).
    """
    total: dict[str, float] = defaultdict(float)
    steps = 0
    for design in designs:
        ev = evaluate_design(scene, design, record=True, engine="pymunk")
        if ev.trajectory is None or len(ev.trajectory.angles) < 2:
            continue
        lengths = np.array([x for x in design if x > 0.0], dtype=np.float64)
        for name, sec in _replay(scene, lengths, ev.trajectory, reps).items():
            total[name] += sec
        steps += len(ev.trajectory.angles) - 1
    return {k: v / (steps * reps) for k, v in total.items()}, steps


def _replay(scene, lengths: np.ndarray, trajectory, reps: int) -> dict[str, float]:
    """Seconds of ``reps`` replays of one recorded trajectory, per phase."""
    cs = compile_scene(scene)
    boxes = np.empty((cs.arrays.wall_a.shape[0], 4))
    wall_boxes(cs.arrays.wall_a, cs.arrays.wall_b, boxes)
    angles = np.ascontiguousarray(trajectory.angles)
    s_count, n = angles.shape
    first = min(2, n)
    k_q = n + 1 - first
    pts = np.empty((s_count, n + 1, 2))
    qd = np.empty((s_count, k_q))
    qn = np.empty((s_count, k_q, 2))
    qt = np.empty((s_count, k_q, 2))
    qw = np.empty((s_count, k_q), dtype=np.int64)
    lam = np.zeros((s_count, k_q - 1, 2))
    active = np.zeros((s_count, k_q - 1), dtype=np.bool_)
    scale = float(np.abs(cs.arrays.base).sum() + lengths.sum())
    scale = max(scale, float(np.abs(cs.arrays.wall_a).max()), float(np.abs(cs.arrays.wall_b).max()))
    slack = cull_slack(2.0 * scale)
    a, b, nrm, tan = cs.arrays.wall_a, cs.arrays.wall_b, cs.arrays.wall_n, cs.arrays.wall_t
    fields, params = cs.arrays.fields, cs.params
    walls = (first, a, b, nrm, tan, boxes, params, slack, qd, qn, qt, qw)
    xd = np.zeros((s_count, 2))

    def controller(r: int) -> None:
        # the end-effector velocity toward each step's target, as the task commands it
        ee = pts[:, n]
        targets = np.asarray(trajectory.targets).reshape(-1, 2)
        goal = np.vstack([targets, targets[-1:]])[:s_count] if len(targets) else ee
        diff = goal - ee
        dist = np.hypot(diff[:, 0], diff[:, 1])
        with np.errstate(divide="ignore", invalid="ignore"):
            f = np.where(dist > 0.0, np.minimum(scene.ee_speed, dist) / dist, 0.0)
        xd[:] = diff * f[:, None]
        _time_controller(lengths, angles, xd, lam, active, r)

    phases = {  # in this order: each fills the next one's inputs
        SUBKERNELS[0]: lambda r: _time_fk(lengths, angles, cs.arrays.base, pts, r),
        SUBKERNELS[1]: lambda r: _time_nearest(pts, *walls, True, r),
        SUBKERNELS[2]: lambda r: _time_fields(qd, qn, qt, qw, fields, params, lam, active, r),
        SUBKERNELS[3]: controller,
        SUBKERNELS[4]: lambda r: _time_sweep(pts, first, a, b, boxes, params, slack, True, r),
        REFERENCE_KERNELS[0]: lambda r: _time_nearest(pts, *walls, False, r),
        REFERENCE_KERNELS[1]: lambda r: _time_sweep(
            pts, first, a, b, boxes, params, slack, False, r
        ),
    }
    out = {}
    for name, phase in phases.items():
        phase(1)  # warm, and fill the inputs of the next phases
        t = time.perf_counter()
        phase(reps)
        out[name] = time.perf_counter() - t
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--designs", type=int, default=100)
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--memory-batch", type=int, default=10_000)
    parser.add_argument("--repeats", type=int, default=3, help="rounds; the best is kept")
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
        evaluate_design(scene, d, engine="pymunk")

    # each measurement args.repeats times, interleaved, the best kept: the machine is shared,
    # and a ratio of two best times is less at the mercy of another job than one of two runs
    inf = float("inf")
    serial = compiled_serial = batched = kernel_only = raw_serial = raw_batched = inf
    raw = kernel_arrays(scene, designs)
    for _ in range(args.repeats):
        clear_caches()  # w_max computed afresh on every path
        for d in warm[:2]:
            evaluate_design(scene, d, engine="pymunk")
        t = time.perf_counter()
        evals = [evaluate_design(scene, d, engine="pymunk") for d in designs]
        serial = min(serial, time.perf_counter() - t)
        clear_caches()
        evaluate_designs(scene, warm[:1], threads=1)
        t = time.perf_counter()
        compiled_one = [evaluate_design(scene, d) for d in designs]  # one design per call
        compiled_serial = min(compiled_serial, time.perf_counter() - t)
        clear_caches()
        evaluate_designs(scene, warm[:1], threads=1)
        t = time.perf_counter()
        compiled_batch = evaluate_designs(scene, designs)
        batched = min(batched, time.perf_counter() - t)
        t = time.perf_counter()
        evaluate_designs(scene, designs, threads=1)  # w_max cached now: the kernel alone
        kernel_only = min(kernel_only, time.perf_counter() - t)
        raw_serial = min(raw_serial, time_kernel(run_trajectories_serial, raw))
        raw_batched = min(raw_batched, time_kernel(run_trajectories, raw))
    assert compiled_one == evals, "compiled and pymunk evaluations differ"
    assert compiled_batch == evals, "batched compiled and pymunk evaluations differ"
    outcomes: dict[str, int] = defaultdict(int)
    for ev in evals:
        outcomes[ev.outcome.value] += 1

    evaluator = SceneEvaluator("example1", scene.source_hash, engine="pymunk")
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
    raw_step = raw_serial / steps
    peak = memory_of_batch(scene, designs, args.memory_batch)
    sub, sub_steps = subkernel_times(scene, designs)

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
    print(
        f"| raw kernel (run_trajectories_serial on prepared arrays): evaluations/s | "
        f"{n / raw_serial:.1f} (x{serial / raw_serial:.1f} pymunk) |"
    )
    print(
        f"| raw kernel, batched (run_trajectories, {nb.get_num_threads()} threads): "
        f"evaluations/s | {n / raw_batched:.1f} (x{serial / raw_batched:.1f} pymunk; "
        f"x{raw_serial / raw_batched:.2f} the raw serial kernel) |"
    )
    print(f"| compiled step (kernel alone / steps), us | {compiled_step * 1e6:.2f} |")
    print(f"| raw kernel step (raw kernel / steps), us | {raw_step * 1e6:.2f} |")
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
    print()
    print(f"Compiled step breakdown (sub-kernels replayed on {sub_steps} recorded steps, each in")
    print(f"its own compiled loop; raw kernel step {raw_step * 1e6:.2f} us)\n")
    print("| sub-kernel | us/step | share of the raw kernel step |")
    print("|---|---:|---:|")
    for label in SUBKERNELS:
        print(f"| {label} | {sub[label] * 1e6:.2f} | {sub[label] / raw_step:.0%} |")
    rest = raw_step - sum(sub[label] for label in SUBKERNELS)
    print(f"| bookkeeping (rest) | {rest * 1e6:.2f} | {rest / raw_step:.0%} |")
    for label in REFERENCE_KERNELS:
        print(f"| *for comparison:* {label} | {sub[label] * 1e6:.2f} | - |")


if __name__ == "__main__":
    main()
