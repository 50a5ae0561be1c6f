"""A heuristic search (example1 unless --scene): serial, process pool and Ray, in one run.

Runs: serially with the pymunk evaluator (the reference path), serially with the compiled
evaluator (the default, batches of designs on numba's threads), the process pool with one and
with ``--workers`` workers (compiled, chunks of designs per task, one numba thread per worker),
and Ray (if installed and not ``--no-ray``). Each runs the same search (default ``--budget 300``
evaluations; ``--full`` for the whole search) into a fresh temporary results database on disk
(every chunk committed as the search does it), in a fresh cache state (workers are new
processes; this process's evaluation cache is cleared before each run).

Two times per run: *total* includes starting the pool or Ray (spawning the workers, importing
numba and loading its compiled kernels in each); *search* is the search alone, timed in a
second run with a pool whose workers are already started and warmed. Reports count, times,
evaluations per second, the ratios to serial pymunk and to serial compiled, the scaling of the
``--workers`` pool against one worker, and whether every run stored identical records (design,
parent, generation, outcome and measures, in test order: ``seq`` included).

``--scaling R`` measures the pool's scaling alone: a warm pool of one worker and a warm pool of
``--workers`` run the same search R times each, interleaved (1, W, 1, W, ...), and the best of
each is compared (on a shared machine the best run is the one least disturbed by other jobs); it
also says where the parent's time goes (its CPU time against the workers').

Usage: PYTHONPATH=. python -m experiments.bench_search [--budget 300 | --full] [--workers 2]
       [--no-ray] [--no-pymunk] [--scene NAME] [--scaling R]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from agents.executors import (
    Backend,
    ProcessPoolBackend,
    RayBackend,
    SceneEvaluator,
    SerialBackend,
)
from agents.heuristic_search import SearchSettings, heuristic_search, load_result
from agents.store import DesignRecord
from armbox_gym.scene.library import load_scene
from armbox_gym.sim import evaluation


@dataclass
class Row:
    """One backend's results."""

    label: str
    count: int
    total: float
    search: float
    stop: str | None
    same: bool


def _search(backend: Backend, evaluator: SceneEvaluator, settings: SearchSettings, db: Path):
    scene = evaluator.scene
    return heuristic_search(
        scene, settings, evaluator=evaluator, backend=backend, store=db, progress=False
    )


def run(
    name: str,
    make: Callable[[], Backend],
    settings: SearchSettings,
    tmp: Path,
    eval_backend: str,
    scene_name: str = "example1",
) -> tuple[float, float, list[DesignRecord], str | None]:
    """Total time (backend started inside the clock), search time (warm backend), records."""
    scene = load_scene(scene_name)
    split = max((k for k, x in enumerate(scene.initial_design) if x > 0), default=None)
    times = []
    keys: list[list[DesignRecord]] = []
    # the pymunk reference starts nothing and loads no kernels: one run serves as both
    for warm in (False,) if eval_backend == "pymunk" else (False, True):
        evaluation.clear_caches()  # the serial runs must simulate every design
        evaluator = SceneEvaluator(scene, split_link=split, engine=eval_backend)  # type: ignore[arg-type]
        db = tmp / f"{name}-{'warm' if warm else 'cold'}.sqlite"
        with make() as backend:
            if warm:
                if isinstance(backend, ProcessPoolBackend):
                    backend.start(evaluator)
                else:
                    backend.capacity(evaluator)  # starts Ray
                    evaluator.warm_up()
            t = time.perf_counter()
            result = _search(backend, evaluator, settings, db)
            times.append(time.perf_counter() - t)
        stored = load_result(db)
        assert len(stored.records) == len(result.records)
        keys.append(list(stored.records))  # records compare NaN measures as equal
    assert keys[0] == keys[-1], f"{name}: the cold and warm runs stored different records"
    return times[0], times[-1], keys[0], result.stop_reason


def scaling(scene_name: str, settings: SearchSettings, workers: int, repeat: int) -> None:
    """Best-of-``repeat`` interleaved searches on warm pools of 1 and ``workers`` workers.

    Each search gets a new pool, started and warmed before the clock starts (a pool that ran
    the search before would answer from its workers' evaluation caches).
    """
    scene = load_scene(scene_name)
    evaluator = SceneEvaluator(scene)
    sizes = (1, workers)
    walls: dict[int, list[float]] = {w: [] for w in sizes}
    parent: dict[int, list[float]] = {w: [] for w in sizes}
    count = 0
    load_before = os.getloadavg()
    with tempfile.TemporaryDirectory(prefix="bench_search-") as tmp:
        for k in range(repeat):
            for w in sizes:
                with ProcessPoolBackend(workers=w) as pool:
                    pool.start(evaluator)
                    db = Path(tmp) / f"s{w}-{k}.sqlite"
                    cpu, t = time.process_time(), time.perf_counter()
                    result = _search(pool, evaluator, settings, db)
                    walls[w].append(time.perf_counter() - t)
                    parent[w].append(time.process_time() - cpu)
                    count = len(result.records)
    load_after = os.getloadavg()
    print(
        f"{scene_name}: {count} designs per search, {repeat} interleaved runs per pool size; "
        f"{os.cpu_count()} cores, load {load_before[0]:.2f} before, {load_after[0]:.2f} after"
    )
    print("| workers | best wall (s) | all runs (s) | designs/s (best) | parent CPU (s, least) |")
    print("|---:|---:|---|---:|---:|")
    for w in sizes:
        runs = ", ".join(f"{x:.2f}" for x in walls[w])
        print(
            f"| {w} | {min(walls[w]):.2f} | {runs} | {count / min(walls[w]):,.0f} | "
            f"{min(parent[w]):.2f} |"
        )
    ratio = min(walls[1]) / min(walls[workers])
    print(f"\n{workers} workers vs 1 (best of {repeat}): {ratio:.2f}x")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="example1", help="a shipped scene or a TOML file")
    parser.add_argument("--budget", type=int, default=300)
    parser.add_argument("--full", action="store_true", help="the whole search (no budget)")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--no-ray", action="store_true", help="skip the Ray backend")
    parser.add_argument("--no-pymunk", action="store_true", help="skip the pymunk serial run")
    parser.add_argument(
        "--scaling", type=int, metavar="R", help="only the pool's scaling, best of R runs each"
    )
    args = parser.parse_args()
    settings = SearchSettings(budget=None if args.full else args.budget)
    if args.scaling:
        scaling(args.scene, settings, args.workers, args.scaling)
        return

    backends: list[tuple[str, Callable[[], Backend], str]] = [
        ("serial, pymunk evaluator", SerialBackend, "pymunk"),
        ("serial, compiled", SerialBackend, "compiled"),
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
        try:
            import ray  # noqa: F401
        except ImportError:
            print("(ray is not installed: no Ray row)")
        else:
            backends.append(
                (
                    f"ray (local, {args.workers} CPUs)",
                    lambda: RayBackend(num_cpus=args.workers),
                    "compiled",
                )
            )

    load_before = os.getloadavg()
    rows: list[Row] = []
    reference = None
    with tempfile.TemporaryDirectory(prefix="bench_search-") as tmp:
        for k, (label, make, how) in enumerate(backends):
            total, search, records, stop = run(f"b{k}", make, settings, Path(tmp), how, args.scene)
            same = reference is None or records == reference
            reference = reference or records
            rows.append(Row(label, len(records), total, search, stop, same))
    load_after = os.getloadavg()

    scope = "full search" if args.full else f"budget {args.budget}"
    print(
        f"{args.scene} heuristic search, {scope}; {os.cpu_count()} cores, load average "
        f"{', '.join(f'{x:.2f}' for x in load_before)} before, "
        f"{', '.join(f'{x:.2f}' for x in load_after)} after"
    )
    print("(total: backend start-up included; search: the search alone, workers warm)\n")
    by_label = {r.label: r for r in rows}
    pymunk = by_label.get("serial, pymunk evaluator")
    compiled = by_label["serial, compiled"]
    print(
        "| backend | evaluations | stop | total (s) | search (s) | evaluations/s (search) "
        "| vs pymunk (total) | vs serial compiled (total / search) | same records |"
    )
    print("|---|---:|---|---:|---:|---:|---:|---:|---|")
    for r in rows:
        vs_pymunk = f"{pymunk.total / r.total:.2f}x" if pymunk else "-"
        print(
            f"| {r.label} | {r.count} | {r.stop} | {r.total:.2f} | {r.search:.2f} | "
            f"{r.count / r.search:.1f} | {vs_pymunk} | {compiled.total / r.total:.2f}x / "
            f"{compiled.search / r.search:.2f}x | {'yes' if r.same else 'NO'} |"
        )
    one = by_label["process (1 worker)"]
    many = by_label[f"process ({args.workers} workers)"]
    print(
        f"\n{args.workers} workers vs 1: {one.search / many.search:.2f}x on the search alone, "
        f"{one.total / many.total:.2f}x with pool start-up"
    )
    if pymunk:
        best = min(rows[1:], key=lambda r: r.total)
        print(
            f"serial compiled vs serial pymunk: {pymunk.total / compiled.total:.2f}x; "
            f"fastest ({best.label}) vs serial pymunk: {pymunk.total / best.total:.2f}x end to end"
        )
    print(
        f"stored records identical across all runs: {'yes' if all(r.same for r in rows) else 'NO'}"
    )
    if not all(r.same for r in rows):
        raise SystemExit("the backends stored different records")


if __name__ == "__main__":
    main()
