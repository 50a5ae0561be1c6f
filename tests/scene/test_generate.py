"""The enclosure generator: every draw a valid scene with no start pose, seeded, as documented.

References independent of the generator: the loader reading back the written file, the
hand-written benchmark's free path (``experiments.benchmark_scenes.free_path_length``, a
16-gon visibility graph) for the design rule, headings of the duct's walls for its bends, and
the gate's width over ``link_radius + d_abort`` for the level.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from armbox_gym.scene.generate import FAMILIES, LEVEL_SETTINGS, LEVELS, generate
from armbox_gym.scene.model import SceneError
from armbox_gym.scene.toml_io import load_scene_bytes, scene_to_toml
from experiments.benchmark_scenes import free_path_length, gate_lower_bound

SEEDS = range(8)
CASES = [(f, lv) for f in FAMILIES for lv in LEVELS]


@pytest.fixture(scope="module")
def scenes():
    return {(f, lv, s): generate(f, s, lv) for f, lv in CASES for s in SEEDS}


@pytest.mark.parametrize(("family", "level"), CASES)
def test_every_draw_is_a_valid_scene_without_a_start_pose(scenes, family, level):
    for seed in SEEDS:
        scene = scenes[family, level, seed]
        text = scene_to_toml(scene, start_pose=False)
        assert "initial_angles" not in text
        back = load_scene_bytes(text.encode(), source="generated", check_start=False)
        assert back == scene
        assert back.source_hash == scene.source_hash
        with pytest.raises(SceneError, match="initial_angles"):
            load_scene_bytes(text.encode(), source="generated")  # no pose: setup's to find
        assert scene.name == f"{family}_{level}_s{seed}"
        assert np.all(scene.initial_angles == 0.0)
        assert [p.kind for p in scene.primitives].count("opening") == 1
        assert any(p.holds_target for p in scene.primitives)
        assert not scene.beyond_gate(scene.base)
        assert all(scene.beyond_gate(p) for p in scene.target.subgoals())
        # The naive default set-up: one [fields] table, only the opening's pole.
        assert (scene.fields.strength, scene.fields.angle_deg, scene.fields.exponent) == (
            0.3, 90.0, 2.0,
        )  # fmt: skip
        assert all(p.field == scene.fields for p in scene.primitives if not p.holds_target)
        assert len(scene.route) == 1
        assert scene.target.spacing == scene.ee_speed == scene.goal_radius
        assert len(scene.target.subgoals()) >= 3


@pytest.mark.parametrize(("family", "level"), CASES)
def test_the_design_is_reach_times_the_free_path_in_equal_links(scenes, family, level):
    reach = LEVEL_SETTINGS[level].reach
    for seed in SEEDS:
        scene = scenes[family, level, seed]
        design = scene.initial_design
        assert 5 <= len(design) <= 10
        assert len(set(design)) == 1
        free = free_path_length(scene)  # the benchmark's own measure, a finer graph
        assert reach * free * 0.99 <= scene.total_length <= reach * free * 1.12
        assert scene.total_length > 1.1 * gate_lower_bound(scene)


@pytest.mark.parametrize(("family", "level"), CASES)
def test_the_gate_is_as_wide_as_the_level_says(scenes, family, level):
    low = LEVEL_SETTINGS[level].gap[0]
    for seed in SEEDS:
        scene = scenes[family, level, seed]
        gate = scene.gate
        width = float(np.hypot(*(gate[1] - gate[0])))
        # Every family's gate is at least its narrowest passage (rounded to 0.5 cm).
        assert width >= low * (scene.link_radius + scene.d_abort) - 0.5


def _turns(points):
    """The turning angles (deg, signed) along a polyline."""
    d = np.diff(np.asarray(points), axis=0)
    h = np.arctan2(d[:, 1], d[:, 0])
    return [
        math.degrees((b - a + math.pi) % (2 * math.pi) - math.pi)
        for a, b in zip(h[:-1], h[1:], strict=True)
    ]


def _side(scene, name):
    pts = []
    for p in scene.primitives:
        if p.name.startswith(name):
            for w in p.walls:
                if not pts:
                    pts.append(w.a)
                pts.append(w.b)
    return pts


@pytest.mark.parametrize("level", LEVELS)
def test_a_duct_has_the_level_s_bends_of_30_to_90_degrees(level):
    s_ducts = 0
    for seed in range(12):
        scene = generate("duct", seed, level)
        for side in ("left wall", "right wall"):
            turns = _turns(_side(scene, side))
            assert len(turns) == LEVEL_SETTINGS[level].turns
            # Rounding the walls' ends to 0.1 cm moves a heading by well under a degree.
            assert all(29.0 <= abs(t) <= 91.0 for t in turns), turns
        signs = np.sign(_turns(_side(scene, "left wall")))
        s_ducts += bool(np.any(signs != signs[0]))
    assert (s_ducts > 0) == (level != "easy")  # S-ducts among the ducts of 2 and 3 bends


def test_the_same_seed_gives_the_same_scene_and_others_differ():
    for family in FAMILIES:
        a, b = generate(family, 11, "hard"), generate(family, 11, "hard")
        assert a == b
        assert a.source_hash == b.source_hash
        hashes = {generate(family, s, "hard").source_hash for s in range(6)}
        assert len(hashes) == 6
        assert generate(family, 11, "easy").source_hash != a.source_hash


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (("pipe", 1, "easy"), "unknown family 'pipe'"),
        (("duct", 1, "extreme"), "unknown level 'extreme'"),
        (("duct", -1, "easy"), "seed must be a whole number >= 0"),
        (("duct", True, "easy"), "seed must be a whole number >= 0"),
        (("duct", 1.5, "easy"), "seed must be a whole number >= 0"),
    ],
)
def test_bad_arguments_are_refused_by_name(args, message):
    with pytest.raises(ValueError, match=message):
        generate(*args)
