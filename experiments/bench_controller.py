"""Controller steps per second: the compiled eq. (20) against the numpy.linalg.pinv reference.

For n = 3, 5 and 10 links, every obstacle-avoidance point (N = n - 2) is inside a repelling
field. Three ways of taking one step are timed in the same run:

* ``step``: :meth:`NullSpaceController.step` with an :class:`ObstacleState` (eqs. 23-24 in
  NumPy, then the compiled eq. 20);
* ``step_with_repel``: the compiled eq. (20) with Lambda_dot already computed;
* ``reference``: ``experiments.references.controller_step_reference``, eq. (20) written with
  ``numpy.linalg.pinv`` (the test oracle; run from the repository root).

Each is timed with ``timeit`` (several repeats, the best reported) in microseconds per step,
with the speed-up of each fast path over the reference.
Run ``python -m experiments.bench_controller``.
"""

from __future__ import annotations

import argparse
import timeit

import numpy as np

from armbox_gym.core.controller import NullSpaceController, ObstacleState
from experiments.references import controller_step_reference

D_ABORT = 2.0
"""Crash distance, cm."""
EE_SPEED = 5.0
"""End-effector speed, cm per step."""


def make_case(n: int, seed: int = 0):
    """A random n-link arm, pose, command and an ObstacleState with every point in a field."""
    rng = np.random.default_rng(seed)
    lengths = rng.uniform(30.0, 120.0, n)
    angles = rng.uniform(-1.0, 1.0, n)
    N = n - 2
    normal = rng.normal(size=(N, 2))
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    tangent = np.stack([-normal[:, 1], normal[:, 0]], axis=1)
    obstacles = ObstacleState(
        distance=rng.uniform(D_ABORT, D_ABORT + 30.0, N),
        normal=normal,
        tangent=tangent,
        thickness=np.full(N, 30.0),
        strength=np.full(N, 0.5),
        angle=np.full(N, np.pi / 2),
        exponent=np.ones(N),
    )
    x_dot = np.array([EE_SPEED, 0.0])
    return lengths, angles, x_dot, obstacles


def best_us(fn, number: int, repeat: int) -> float:
    """Best of ``repeat`` timings of ``number`` calls, microseconds per call."""
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number * 1e6


def time_case(n: int, number: int, repeat: int) -> dict[str, float]:
    """Time the three step variants for an n-link arm; µs per step."""
    lengths, angles, x_dot, obstacles = make_case(n)
    ctrl = NullSpaceController(lengths, D_ABORT, EE_SPEED)
    lam, active = ctrl.repel(obstacles)
    assert active.all()
    ctrl.step(angles, x_dot, obstacles)  # compile / warm up
    fast = ctrl.step_with_repel(angles, x_dot, lam, active)
    ref_td, _ = controller_step_reference(lengths, angles, x_dot, lam, active)
    assert np.allclose(fast.theta_dot, ref_td, atol=1e-8 * (1 + np.abs(ref_td).max()))
    t_step = best_us(lambda: ctrl.step(angles, x_dot, obstacles), number, repeat)
    t_repel = best_us(lambda: ctrl.step_with_repel(angles, x_dot, lam, active), number, repeat)
    t_ref = best_us(
        lambda: controller_step_reference(lengths, angles, x_dot, lam, active),
        max(number // 10, 1),
        repeat,
    )
    return {"n": n, "N": n - 2, "step": t_step, "step_with_repel": t_repel, "reference": t_ref}


def bench(sizes=(3, 5, 10), number: int = 2000, repeat: int = 7) -> list[dict[str, float]]:
    """Time the three step variants; returns one row per n."""
    return [time_case(n, number, repeat) for n in sizes]


def format_table(rows: list[dict[str, float]]) -> str:
    """The rows as a text table (µs per step, steps per second, speed-up)."""
    head = (
        f"{'n':>3} {'N':>3} | {'step us':>9} {'steps/s':>9} {'x ref':>6} | "
        f"{'w/ repel us':>11} {'steps/s':>9} {'x ref':>6} | {'reference us':>12} {'steps/s':>9}"
    )
    lines = [head, "-" * len(head)]
    for r in rows:
        lines.append(
            f"{r['n']:>3} {r['N']:>3} | {r['step']:>9.2f} {1e6 / r['step']:>9.0f} "
            f"{r['reference'] / r['step']:>6.1f} | {r['step_with_repel']:>11.2f} "
            f"{1e6 / r['step_with_repel']:>9.0f} {r['reference'] / r['step_with_repel']:>6.1f} | "
            f"{r['reference']:>12.2f} {1e6 / r['reference']:>9.0f}"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> list[dict[str, float]]:
    """Run the benchmark and print the table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--number", type=int, default=2000, help="calls per timing")
    parser.add_argument("--repeat", type=int, default=7, help="timings; the best is reported")
    args = parser.parse_args(argv)
    rows = bench(number=args.number, repeat=args.repeat)
    print(format_table(rows))
    return rows


if __name__ == "__main__":
    main()
