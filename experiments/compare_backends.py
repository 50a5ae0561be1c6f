"""The compiled evaluator against the pymunk reference, design by design.

For each scene, designs are evaluated with ``evaluate_designs(..., engine="compiled")`` and with
``engine="pymunk"`` (the reference, :class:`armbox_gym.sim.task.TestTrajectory` on the pymunk
world); every design whose two :class:`~armbox_gym.core.types.Evaluation` differ is listed with
the reason found by :func:`explain`: it re-runs the reference and reports the first pose where
the closed-form nearest-wall query (:func:`~armbox_gym.core.wall_kernels.nearest_wall_kernel`)
names another wall than the pymunk world, and whether the two walls were at exactly the same
distance. Such exact ties (at a vertex two walls share, or midway between parallel walls) once
made the backends diverge where the two walls' fields differ; the world now gives a tie to the
lowest wall index, as the kernels do
(:func:`~armbox_gym.core.wall_kernels.lowest_tied_wall_kernel`).

Designs: every shipped scene's initial design and its first generation of two-link
permutations, the same for every scene ``armbox setup`` wrote in
``experiments/results/setup_benchmark/`` (the optimizer seeks out such corners: it found the
tie); with ``--search``, every design a full ``example1`` heuristic search tests.

Usage: PYTHONPATH=. python -m experiments.compare_backends [--search] [--budget N]
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from agents.permutations import two_link_permutations
from armbox_gym.core.types import Design, Evaluation
from armbox_gym.core.wall_kernels import nearest_wall_kernel
from armbox_gym.scene.library import list_scenes, load_scene
from armbox_gym.scene.model import Scene
from armbox_gym.sim.compiled import compile_scene
from armbox_gym.sim.evaluation import evaluate_designs
from armbox_gym.sim.task import TestTrajectory

SETUP_RESULTS = Path(__file__).parent / "results" / "setup_benchmark"
"""Where ``python -m experiments.setup_benchmark`` writes the scenes it set up."""


def first_generation(scene: Scene, step: float = 10.0) -> list[Design]:
    """The scene's initial design and its two-link permutations (the search's generation 1)."""
    initial = tuple(float(x) for x in scene.initial_design)
    return [initial, *two_link_permutations(initial, step)]


def search_designs(budget: int | None = None) -> list[Design]:
    """Every design an ``example1`` heuristic search tests (pymunk backend), in test order."""
    from agents.executors import SceneEvaluator
    from agents.heuristic_search import SearchSettings, heuristic_search

    scene = load_scene("example1")
    initial = tuple(scene.initial_design)
    split = max((k for k, x in enumerate(initial) if x > 0), default=None)
    evaluator = SceneEvaluator(scene, split_link=split, engine="pymunk")
    result = heuristic_search(
        scene, SearchSettings(budget=budget), evaluator=evaluator, progress=False
    )
    return [r.design for r in result.records]


def differences(scene: Scene, designs: Sequence[Design]) -> list[tuple[Design, str]]:
    """The designs whose compiled and pymunk evaluations differ, with the differing fields."""
    got = evaluate_designs(scene, designs)
    ref = evaluate_designs(scene, designs, engine="pymunk")
    out = []
    for d, a, b in zip(designs, got, ref, strict=True):
        if a != b:
            out.append((d, _fields(a, b)))
    return out


def _fields(a: Evaluation, b: Evaluation) -> str:
    names = ("outcome", "steps", "t0", "t1", "t2", "minor_hits", "contact_steps", "message")
    names += ("joint_displacement", "coar", "manipulability", "max_penetration")
    names += ("targets_reached", "target_distance")
    return ", ".join(
        f"{n}: {getattr(a, n)!r} vs {getattr(b, n)!r}"
        for n in names
        if getattr(a, n) != getattr(b, n) and getattr(a, n) == getattr(a, n)
    )


def explain(scene: Scene, design: Design) -> str:
    """Why the two backends may differ on a design: the first nearest-wall disagreement.

    Re-runs the reference trajectory and, at every pose, asks the closed form for the nearest
    wall of the same query points. Returns ``"tie: ..."`` when at the first pose where the two
    name different walls those walls are at exactly equal distance, ``"unexplained: ..."`` when
    they are not, and ``"no wall disagreement"`` when the whole trajectory agrees.
    """
    cs = compile_scene(scene)
    task = TestTrajectory.from_scene(scene, np.array(design))
    max_distance = float(cs.params.max_distance)
    radius = float(cs.params.wall_radius)
    while True:
        first = min(2, task.n)
        query = np.ascontiguousarray(task.points[first:])
        k = len(query)
        dist, normal, tangent = np.empty(k), np.empty((k, 2)), np.empty((k, 2))
        wall = np.empty(k, dtype=np.int64)
        nearest_wall_kernel(
            query, cs.arrays.wall_a, cs.arrays.wall_b, cs.arrays.wall_n, cs.arrays.wall_t, radius,
            max_distance, dist, normal, tangent, wall,
        )  # fmt: skip
        c = task.world.clearance(query)
        for p in range(k):
            if int(c.wall[p]) != int(wall[p]) or not np.array_equal(c.normal[p], normal[p]):
                i, j = int(wall[p]), int(c.wall[p])
                same = dist[p] == c.distance[p]
                what = "tie" if same and i != j else "unexplained"
                return (
                    f"{what}: step {task.steps}, point {first + p}: closed form wall {i} at "
                    f"{dist[p]!r}, Chipmunk wall {j} at {float(c.distance[p])!r}"
                )
        if task.done:
            return "no wall disagreement"
        task.step(task.baseline_velocity())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--search", action="store_true", help="also a full example1 search")
    parser.add_argument("--budget", type=int, default=None, help="budget of that search")
    args = parser.parse_args()
    cases: list[tuple[Scene, list[Design]]] = []
    for name in list_scenes():
        scene = load_scene(name)
        cases.append((scene, first_generation(scene)))
    for path in sorted(SETUP_RESULTS.glob("*-setup.toml")):
        scene = load_scene(path)
        cases.append((scene, first_generation(scene)))
    if args.search:
        t = time.perf_counter()
        designs = search_designs(args.budget)
        print(f"example1 search: {len(designs)} designs ({time.perf_counter() - t:.0f} s)")
        cases.append((load_scene("example1"), designs))
    total = 0
    listed = 0
    for scene, designs in cases:
        diff = differences(scene, designs)
        total += len(designs)
        listed += len(diff)
        print(f"{scene.name}: {len(designs)} designs, {len(diff)} differ")
        for d, fields in diff:
            print(f"  {d}: {fields}\n    reason: {explain(scene, d)}")
    print(f"{total} designs compared, {listed} differ")


if __name__ == "__main__":
    main()
