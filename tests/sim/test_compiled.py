"""The compiled evaluator (armbox_gym.sim.compiled) against the pymunk reference.

The reference semantics of a test trajectory is :class:`armbox_gym.sim.task.TestTrajectory` on
the pymunk world; ``evaluate_designs(..., engine="compiled")`` must give the same
:class:`Evaluation` (outcome, steps, event times, contacts, message and measures, compared with
``==``: to the last bit) on every shipped scene's first generation, on the designs of an
``example1`` search (a budget here; the whole search in the slow test), and on random designs
and start poses. Any design where the two differ must be in :data:`ALLOWED` with its reason,
and :func:`experiments.compare_backends.explain` must confirm the reason (a tie between two
walls at exactly equal distance, which Chipmunk and the closed form break differently).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import armbox_gym
from agents.executors import ProcessPoolBackend, SceneEvaluator, SerialBackend
from armbox_gym.core.kernels import hypot_kernel, pairwise_sum_kernel
from armbox_gym.core.types import Design, Outcome
from armbox_gym.scene.library import list_scenes, load_scene
from armbox_gym.sim import codes, compiled, task
from armbox_gym.sim.evaluation import evaluate_design, evaluate_designs, evaluate_designs_cached
from experiments.compare_backends import differences, explain, first_generation, search_designs

ALLOWED: dict[tuple[str, Design], str] = {}
"""(scene, design) -> the reason the backends may differ there ("tie": see :func:`explain`).

Empty: on every design tested the two backends agree to the last bit.
"""


def _check(scene_name: str, designs: list[Design]) -> None:
    scene = load_scene(scene_name)
    diff = differences(scene, designs)
    unexplained = []
    for design, fields in diff:
        reason = ALLOWED.get((scene_name, design))
        if reason is None:
            unexplained.append((design, fields, explain(scene, design)))
            continue
        assert explain(scene, design).startswith(reason), (design, fields)
    assert not unexplained, unexplained


def test_hypot_kernel_is_pythons_hypot() -> None:
    rng = np.random.default_rng(0)
    for scale in (1e-3, 1.0, 100.0, 1e300, 1e-310):
        xs = rng.normal(size=20_000) * scale
        ys = rng.normal(size=20_000) * scale
        for x, y in zip(xs.tolist(), ys.tolist(), strict=True):
            assert hypot_kernel(x, y) == math.hypot(x, y)
    assert hypot_kernel(0.0, 0.0) == 0.0
    assert hypot_kernel(math.inf, math.nan) == math.inf
    assert math.isnan(hypot_kernel(1.0, math.nan))


def test_pairwise_sum_kernel_is_numpys_sum() -> None:
    rng = np.random.default_rng(1)
    for n in [*range(0, 300), 1000, 1023, 1024, 1025, 5000]:
        a = rng.random(n + 7) * rng.choice([1e-3, 1.0, 1e3], n + 7)
        assert pairwise_sum_kernel(a, 3, n) == np.sum(a[3 : 3 + n])


def test_constants_are_defined_once() -> None:
    """The step's rules and codes are assigned in armbox_gym.sim.codes and nowhere else."""
    root = Path(armbox_gym.__file__).parent
    names = ("STUCK_WINDOW", "STUCK_PROGRESS", "OUTCOME_CODES", "MSG_", "LANE_", "ARM_INTS")
    where = {
        str(path.relative_to(root))
        for path in root.rglob("*.py")
        for line in path.read_text().splitlines()
        if line.startswith(names) and "=" in line.split("#")[0]
    }
    assert where == {"sim/codes.py"}
    assert task.STUCK_WINDOW is codes.STUCK_WINDOW


@pytest.mark.parametrize("name", list_scenes())
def test_first_generation_identical(name: str) -> None:
    _check(name, first_generation(load_scene(name)))


def test_example1_search_designs_identical() -> None:
    _check("example1", search_designs(budget=150))


@pytest.mark.slow
def test_full_example1_search_identical() -> None:
    _check("example1", search_designs())


@settings(
    max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True
)
@given(
    name=st.sampled_from(["figure7", "example1", "unibody"]),
    scale=st.lists(st.floats(0.0, 1.6), min_size=8, max_size=8),
    turn=st.lists(st.floats(-0.4, 0.4), min_size=8, max_size=8),
)
def test_random_designs_and_start_poses(name: str, scale: list[float], turn: list[float]) -> None:
    scene = load_scene(name)
    n = len(scene.initial_design)
    scale[0] = max(scale[0], 0.3)
    design = tuple(round(x * s, 1) for x, s in zip(scene.initial_design, scale, strict=False))
    angles = np.asarray(scene.initial_angles) + np.asarray(turn[:n])
    moved = scene.replace(initial_angles=angles)
    got = evaluate_designs(moved, [design])
    ref = evaluate_designs(moved, [design], engine="pymunk")
    if got != ref:
        reason = explain(moved, design)
        assert reason.startswith("tie"), (design, reason)


def test_batch_order_mixed_and_unreachable() -> None:
    scene = load_scene("example1")
    designs = first_generation(scene)[:8]
    designs.insert(3, tuple(1.0 for _ in scene.initial_design))  # unreachable
    batch = evaluate_designs(scene, designs)
    assert batch[3].outcome is Outcome.UNREACHABLE
    assert batch == [evaluate_design(scene, d, engine="pymunk") for d in designs]
    assert evaluate_designs(scene, []) == []


def test_deterministic_across_thread_counts() -> None:
    scene = load_scene("hyperredundant")
    designs = first_generation(scene)
    one = evaluate_designs(scene, designs, threads=1)
    two = evaluate_designs(scene, designs, threads=2)
    again = evaluate_designs(scene, designs)
    assert one == two == again


def test_record_falls_back_to_pymunk() -> None:
    scene = load_scene("figure7")
    ev = evaluate_design(scene, scene.initial_design, record=True)
    assert ev.trajectory is not None
    assert ev == evaluate_design(scene, scene.initial_design)


def test_the_old_backend_keyword_still_names_the_engine_with_a_warning() -> None:
    scene = load_scene("figure7")
    design = scene.initial_design
    with pytest.warns(DeprecationWarning, match="`backend` is now `engine`"):
        old = evaluate_design(scene, design, backend="pymunk")
    assert old == evaluate_design(scene, design, engine="pymunk")
    with (
        pytest.warns(DeprecationWarning, match="engine"),
        pytest.raises(TypeError, match="give `engine` only"),
    ):
        evaluate_designs(scene, [design], engine="pymunk", backend="compiled")
    with pytest.warns(DeprecationWarning, match="engine"):
        evaluator = SceneEvaluator(scene, backend="pymunk")
    assert evaluator.engine == "pymunk"


def test_bad_engine_and_threads() -> None:
    scene = load_scene("figure7")
    with pytest.raises(ValueError, match="unknown engine 'bullet'"):
        evaluate_designs(scene, [scene.initial_design], engine="bullet")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="threads"):
        evaluate_designs(scene, first_generation(scene)[:2], threads=0)


def test_cached_batch_and_backends_agree() -> None:
    scene = load_scene("figure7")
    designs = first_generation(scene)[:6]
    cached = evaluate_designs_cached(scene, designs)
    assert cached == evaluate_designs(scene, designs, engine="pymunk")
    evaluator = SceneEvaluator(scene)
    with SerialBackend(chunk=4) as serial:
        assert list(serial.map(evaluator, designs)) == cached
    with ProcessPoolBackend(workers=2, chunk=2) as pool:
        assert list(pool.map(evaluator, designs)) == cached


def test_lane_order_is_a_permutation() -> None:
    """run_trajectories visits every design once, whatever the batch size."""
    for count in [*range(0, 40), 97, 100, 1000, 1024]:
        stride = compiled._coprime_stride(count)
        assert sorted((j * stride) % count for j in range(count)) == list(range(count))
