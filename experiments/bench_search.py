"""The example1 heuristic search serially, with the process pool and with Ray, in one run.

Runs: serially with the pymunk evaluator (the reference path), serially with the compiled
evaluator (the default, batches of designs on numba's threads), the process pool with one and
with ``--workers`` workers (compiled, chunks of designs per task, one numba thread per worker),
and Ray. Each backend runs the same search (default ``--budget 300`` evaluations; ``--full`` for the
whole search) into a fresh temporary results database, in a fresh cache state (workers are new
processes; the serial run clears this process's evaluation cache first). Reports count, time,
evaluations per second and the ratio to serial, and checks that the three runs stored
identical records (design, parent, generation, outcome and measures, in test order).

Usage: PYTHONPATH=. python experiments/bench_search.py [--budget 300 | --full] [--workers 2]
"""

from __future__ import annotations

import argparse
import math
import os
import tempfile
import time
from pathlib import Path

from agents.backends import ProcessPoolBackend, RayBackend, SceneEvaluator, SerialBackend
from agents.heuristic_search import SearchSettings, heuristic_search, load_result
from armbox_gym.scene.library import load_scene
from armbox_gym.sim import evaluation


def record_key(rec) -> tuple:
    """Everything a stored record says, NaN made comparable."""
    ev = rec.evaluation
    measures = tuple(
        None if isinstance(x, float) and math.isnan(x) else x
        for x in (ev.steps, ev.joint_displacement, ev.coar, ev.manipulability, ev.dof)
    )
    return (rec.seq, rec.design, rec.parent, rec.generation, ev.outcome, measures)


def run(
    name: str, backend, settings: SearchSettings, tmp: Path, eval_backend: str = "compiled"
) -> tuple[float, list[tuple], str | None]:
    db = tmp / f"{name}.sqlite"
    with backend:
        t = time.perf_counter()
        scene = load_scene("example1")
        split = max((k for k, x in enumerate(scene.initial_design) if x > 0), default=None)
        evaluator = SceneEvaluator(scene, split_link=split, backend=eval_backend)
        result = heuristic_search(
            scene, settings, evaluator=evaluator, backend=backend, store=db, progress=False
        )
        seconds = time.perf_counter() - t
    stored = load_result(db)
    assert len(stored.records) == len(result.records)
    return seconds, [record_key(r) for r in stored.records], result.stop_reason


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--budget", type=int, default=300)
    parser.add_argument("--full", action="store_true", help="the whole search (no budget)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--no-ray", action="store_true", help="skip the Ray backend")
    parser.add_argument("--no-pymunk", action="store_true", help="skip the pymunk serial run")
    args = parser.parse_args()
    settings = SearchSettings(budget=None if args.full else args.budget)

    backends = [
        ("serial, pymunk evaluator", lambda: SerialBackend(), "pymunk"),
        ("serial, compiled", lambda: SerialBackend(), "compiled"),
        ("serial, compiled, 1 thread", lambda: SerialBackend(threads=1), "compiled"),
        ("process (1 worker)", lambda: ProcessPoolBackend(workers=1), "compiled"),
        (
            f"process ({args.workers} workers)",
            lambda: ProcessPoolBackend(workers=args.workers),
            "compiled",
        ),
    ]
    if args.no_pymunk:
        backends = backends[1:]
    if not args.no_ray:
        backends.append(
            (
                f"ray (local, {args.workers} CPUs)",
                lambda: RayBackend(num_cpus=args.workers),
                "compiled",
            )
        )

    rows = []
    reference = None
    with tempfile.TemporaryDirectory(prefix="bench_search-") as tmp:
        for k, (label, make, how) in enumerate(backends):
            evaluation.clear_caches()  # the serial run must simulate every design
            seconds, records, stop = run(f"b{k}", make(), settings, Path(tmp), how)
            same = reference is None or records == reference
            reference = reference or records
            rows.append((label, len(records), seconds, stop, same))

    serial_rate = rows[0][1] / rows[0][2]
    scope = "full search" if args.full else f"budget {args.budget}"
    load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
    print(f"example1 heuristic search, {scope}; {os.cpu_count()} cores, load average {load}")
    print("(times include starting the pool / Ray and numba compilation in the workers)\n")
    print("| backend | evaluations | stop | time (s) | evaluations/s | vs serial | same records |")
    print("|---|---:|---|---:|---:|---:|---|")
    for label, count, seconds, stop, same in rows:
        rate = count / seconds
        print(
            f"| {label} | {count} | {stop} | {seconds:.2f} | {rate:.1f} | "
            f"{rate / serial_rate:.2f}x | {'yes' if same else 'NO'} |"
        )
    if not all(r[4] for r in rows):
        raise SystemExit("the backends stored different records")


if __name__ == "__main__":
    main()
