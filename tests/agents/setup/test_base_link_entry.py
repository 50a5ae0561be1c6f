"""base_link_entry: can link 1, turning about the base, swing into the opening from outside?

Checked against the closed form of a hatch (a gap of width w in a line, stubs of length s, the
base at distance d below its middle): link 1 of length L reaches the gate line when L > d, its
tip crossing it at x = +-sqrt(L^2 - d^2); it can swing in from outside only if that crossing is
in the gap (clear of the stub ends by the link radius r); else it is through the gap only
within alpha of the gate's normal, where the link's line passes the stub end at distance r:
alpha = atan2(w/2, d) - asin(r / hypot(w/2, d)).
"""

from __future__ import annotations

import math

import pytest

from agents.setup.space import ENTRY_STEP_DEG, base_link_entry
from armbox_gym.scene.library import load_scene
from armbox_gym.scene.toml_io import parse_scene
from experiments.benchmark_scenes import benchmark_scene_path

W, STUB, D, R = 30.0, 10.0, 40.0, 2.0


def _hatch(length: float):
    data = {
        "name": "hatch",
        "base": [0.0, -D],
        "initial_design": [length, 60.0, 60.0, 60.0],
        "d_abort": 3.0,
        "ee_speed": 3.0,
        "goal_radius": 3.0,
        "max_steps": 300,
        "fields": {"thickness": 5.0, "strength": 0.3, "angle_deg": 90.0, "exponent": 2.0},
        "link_radius": R,
        "primitive": [
            {
                "kind": "opening",
                "name": "hatch",
                "from": [-W / 2, 0.0],
                "to": [W / 2, 0.0],
                "stub": STUB,
            },
        ],  # fmt: skip
        "target": {"path": [[0.0, 100.0], [10.0, 100.0]], "spacing": 5.0},
    }
    return parse_scene(data, check_start=False)


def test_a_link_shorter_than_the_base_distance_never_enters():
    assert base_link_entry(_hatch(D - 1.0), D - 1.0) is None


def test_a_link_whose_tip_crosses_in_the_gap_can_swing_in():
    length = 41.0  # the tip crosses the gate line at 9 cm < w/2 - r from the middle
    assert math.sqrt(length**2 - D**2) < W / 2 - R
    assert base_link_entry(_hatch(length), length) is None


def test_a_link_whose_tip_crosses_on_the_stubs_is_blocked_with_the_closed_form_arc():
    length = 55.0  # crosses at 37.7 cm, beyond the stubs' ends (25 cm): swinging in hits them
    assert math.sqrt(length**2 - D**2) > W / 2 + STUB + R
    entry = base_link_entry(_hatch(length), length)
    assert entry is not None
    assert entry.length == length
    assert entry.distance == pytest.approx(D)
    ((lo, hi),) = entry.arcs
    half = math.atan2(W / 2, D) - math.asin(R / math.hypot(W / 2, D))
    step = math.radians(ENTRY_STEP_DEG)
    assert lo == pytest.approx(math.pi / 2 - half, abs=step)
    assert hi == pytest.approx(math.pi / 2 + half, abs=step)
    assert "cannot swing into 'hatch' from outside" in entry.text("'hatch'")


def test_no_opening_no_answer():
    scene = load_scene("figure7")
    assert base_link_entry(scene, scene.initial_design[0]) is None


@pytest.mark.parametrize(("name", "blocked"), [("engine_bay", True), ("shaft", True),
                                               ("duct_90", False), ("oven", False)])  # fmt: skip
def test_the_benchmark_scenes_never_solved_are_the_blocked_ones(name, blocked):
    scene = load_scene(benchmark_scene_path(name), check_start=False)
    assert (base_link_entry(scene, scene.initial_design[0]) is not None) is blocked


def test_the_diagnosis_names_the_blocked_entry_and_counts_the_dead_end_trials():
    from agents.setup import SetupSettings, setup_scene
    from agents.setup.diagnosis import diagnose

    scene = load_scene(benchmark_scene_path("shaft"), check_start=False)
    result = setup_scene(scene, settings=SetupSettings(budget=32, plan=False, step=0.0))
    lines = diagnose(result).findings
    assert any("link 1 (55 cm" in line and "'floor hatch'" in line for line in lines)
    started = [t for t in result.trials if t.state == "evaluated" and t.angles]
    entry = base_link_entry(scene, 55.0)
    assert entry is not None
    ((lo, hi),) = entry.arcs
    outside = sum(not lo <= lo + (t.angles[0] - lo) % (2 * math.pi) <= hi for t in started)
    assert f"{outside} of the {len(started)} evaluated trials started with link 1 outside" in (
        "\n".join(lines)
    )
