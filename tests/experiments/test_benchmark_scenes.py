"""The untuned benchmark scenes (experiments/scenes): each loads and is solvable in principle.

Not that any succeeds (they are meant to fail until an automatic set-up finds their start
pose, fields and route), but that each is a sensible enclosure: it loads with no warning, its
base stands outside, clear of every wall, its start pose is clear, its initial design is long
enough for the way in, and it is not a shipped scene.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from armbox_gym.core.geometry import point_segment_distance, segment_distance
from armbox_gym.core.kinematics import forward_kinematics
from armbox_gym.scene import clearance
from armbox_gym.scene.library import SCENE_DIR, list_scenes, load_scene
from armbox_gym.scene.toml_io import read_scene
from armbox_gym.scene.validation import Checker
from experiments.benchmark_scenes import (
    BENCHMARK_DIR,
    BENCHMARK_SCENES,
    benchmark_scene_path,
    curled,
    free_path_length,
    gate_lower_bound,
    load_benchmark_scene,
    main,
    target_points,
)

MARGIN = 1.1
"""How much longer than the way in (base -> gate -> target) an initial design must be."""


@pytest.fixture(scope="module", params=BENCHMARK_SCENES)
def benchmark(request):
    """Each benchmark scene of experiments/scenes, loaded with warnings as errors."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a SceneWarning (or any other) fails the load
        return load_benchmark_scene(request.param)


def test_the_benchmark_is_every_file_in_the_folder():
    assert len(BENCHMARK_SCENES) >= 8
    assert sorted(BENCHMARK_SCENES) == sorted(p.stem for p in BENCHMARK_DIR.glob("*.toml"))


def test_unknown_name_is_refused():
    with pytest.raises(KeyError, match="no benchmark scene"):
        benchmark_scene_path("example1")


def test_loads_with_no_warning(benchmark):
    assert benchmark.name == benchmark.path.stem
    assert benchmark.path == benchmark_scene_path(benchmark.name)
    assert load_scene(str(benchmark.path)) == benchmark  # the path works wherever a scene name goes


def test_not_a_shipped_scene(benchmark):
    assert benchmark.name not in list_scenes()
    assert SCENE_DIR not in benchmark.path.resolve().parents
    shipped = {read_scene(p).source_hash for p in SCENE_DIR.glob("*.toml")}
    assert benchmark.source_hash not in shipped


def test_naive_set_up(benchmark):
    """An opening whose default pole is the whole route; 5-10 DOF; a straight start pose."""
    assert benchmark.gate is not None
    assert [p.kind for p in benchmark.primitives].count("attractor") == 0
    assert len(benchmark.route) == 1
    opening = next(p for p in benchmark.primitives if p.kind == "opening")
    assert "pole" not in dict(opening.spec)
    assert 5 <= len(benchmark.initial_design) <= 10
    assert np.all(benchmark.initial_angles[1:] == 0.0)


def test_base_outside_and_clear_of_the_walls(benchmark):
    assert not benchmark.beyond_gate(benchmark.base)
    assert all(benchmark.beyond_gate(p) for p in target_points(benchmark))
    nearest = min(point_segment_distance(*benchmark.base, w.a, w.b) for w in benchmark.walls)
    assert nearest > benchmark.link_radius + benchmark.d_abort


def test_start_pose_has_every_link_clear_of_every_wall(benchmark):
    segments = [[(w.a, w.b) for w in p.walls] for p in benchmark.primitives]
    obs = clearance.obstacles(
        [p.kind for p in benchmark.primitives], segments, [p.name for p in benchmark.primitives]
    )
    # The loader's own check (links across walls, joints within d_abort), run again.
    clearance.check_initial_pose(
        Checker(benchmark.name),
        "initial_angles",
        benchmark.base,
        benchmark.initial_design,
        benchmark.initial_angles,
        obs,
        benchmark.d_abort,
    )
    # And stricter: every link's surface clear of every wall by d_abort.
    pts = forward_kinematics(
        np.asarray(benchmark.initial_design), benchmark.initial_angles, benchmark.base
    )
    for k in range(len(pts) - 1):
        for w in benchmark.walls:
            d = segment_distance(pts[k], pts[k + 1], w.a, w.b)
            assert d > benchmark.link_radius + benchmark.d_abort, (k + 1, w.primitive)


def test_design_long_enough_for_the_way_in(benchmark):
    bound = gate_lower_bound(benchmark)
    assert bound >= benchmark.reach_required() - 1e-9  # a path through the gate is no shorter
    assert benchmark.total_length > MARGIN * bound
    free = free_path_length(benchmark)
    assert bound - 1e-6 <= free < math.inf
    assert benchmark.total_length > MARGIN * free


def test_gate_lower_bound_against_closed_forms():
    # The shaft: the lines from the base (25, -40) to both ends of the target, (8, 150) and
    # (42, 150), pass through the hatch (x 10..40), so the bound is the straight distance.
    assert gate_lower_bound(load_benchmark_scene("shaft")) == pytest.approx(math.hypot(17, 190))
    # The wing box: the line from the base (30, -40) to the far end (108, 8) meets the skin at
    # x = 95, beyond the access hole (x 15..45), so the string bends at the hole's end (45, 0).
    expected = math.hypot(15, 40) + math.hypot(63, 8)
    assert gate_lower_bound(load_benchmark_scene("wing_box")) == pytest.approx(expected)


def test_free_path_against_a_taut_string():
    """The engine bay: round the hatch's rear edge (70, 100) and the block's corner (150, 60)."""
    s = load_benchmark_scene("engine_bay")
    string = math.hypot(25, 50) + math.hypot(80, 40) + math.hypot(38, 48)  # to (188, 12)
    assert free_path_length(s, clearance=1e-3) == pytest.approx(string, abs=0.1)
    assert free_path_length(s) > string > gate_lower_bound(s) + 1.0
    with pytest.raises(ValueError, match="clearance"):
        free_path_length(s, clearance=0.0)


def test_curled_bends_every_joint_but_the_first():
    s = load_benchmark_scene("duct_90")
    c = curled(s, -10.0)
    assert c.initial_angles[0] == s.initial_angles[0]
    assert np.allclose(c.initial_angles[1:], math.radians(-10.0))
    assert c.initial_design == s.initial_design


def test_main_prints_one_row_per_scene(capsys):
    assert main(["--no-eval"]) == 0
    rows = capsys.readouterr().out.splitlines()
    assert len(rows) == 2 + len(BENCHMARK_SCENES)
    assert all(f"`{name}`" in row for name, row in zip(BENCHMARK_SCENES, rows[2:], strict=True))
