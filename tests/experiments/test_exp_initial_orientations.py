"""experiments.initial_orientations end to end (--quick): Figs. 13-14, same fields, other poses."""

from __future__ import annotations

import json

import numpy as np
import pytest

from tests.support.quick_runs import run_quick

PNG = b"\x89PNG\r\n\x1a\n"
A, B, C, D = (
    "(a) folded below (scene's)",
    "(b) folded above",
    "(c) fully contracted",
    "(d) nearly contracted",
)


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("initial_orientations")
    config = run_quick("initial_orientations", out)
    summary = json.loads((out / "summary.json").read_text())
    return out, config, summary


@pytest.fixture(scope="module")
def cases(run):
    return {r["case"]: r for r in run[2]["cases"]}


def test_config_records_seed_fields_and_angles(run):
    _, config, _ = run
    assert config["seeds"] == [0]
    assert config["settings"]["scene"] == "example1"
    assert config["settings"]["random_poses"] == 10
    assert config["orientations_deg"][B] == [40.0, 118.0, 39.0, 34.0, 75.0]
    assert config["fields"]["strength"] == 0.5  # the scene file's, unchanged


def test_two_very_different_orientations_both_succeed(cases):
    a, b = cases[A], cases[B]
    assert a["outcome"] == b["outcome"] == "success"
    assert a["angles_deg"] == [-30.0, -116.0, -32.0, -54.0, -67.0]  # the scene file's pose
    # Absolute link directions differ by far more than a tweak: elbow down vs elbow up.
    da, db = np.cumsum(a["angles_deg"]), np.cumsum(b["angles_deg"])
    gap = np.abs((db - da + 180.0) % 360.0 - 180.0)
    assert gap.mean() > 60.0
    for r in (a, b):
        assert r["S02"] == r["steps"] - r["t0"] > 0
        assert r["COAR02"] > 0.0
        assert 0.0 < r["w12"] <= 1.0
        assert r["R02"] > 0.0


def test_fully_contracted_fails_and_nearly_contracted_costs_more(cases):
    c, d = cases[C], cases[D]
    assert c["outcome"] == "singular"
    assert c["S02"] is None
    assert c["COAR02"] is None
    assert d["outcome"] == "success"
    assert d["COAR02"] > max(cases[A]["COAR02"], cases[B]["COAR02"])


def test_only_the_initial_angles_change():
    from armbox_gym.scene.library import load_scene
    from experiments.initial_orientations import ORIENTATIONS, scene_with_angles

    base = load_scene("example1")
    other = scene_with_angles(base, ORIENTATIONS[B])
    assert other.fields == base.fields
    assert other.primitives == base.primitives
    assert other.target == base.target
    assert other.initial_design == base.initial_design
    np.testing.assert_allclose(np.degrees(other.initial_angles), ORIENTATIONS[B])
    assert scene_with_angles(base, None) is base


def test_random_poses_are_seeded_and_outside():
    from armbox_gym.core.kinematics import forward_kinematics
    from armbox_gym.scene.library import load_scene
    from experiments.initial_orientations import random_poses

    scene = load_scene("example1")
    first = random_poses(scene, 5, 10.0, seed=3)
    np.testing.assert_array_equal(first, random_poses(scene, 5, 10.0, seed=3))
    assert not np.array_equal(first, random_poses(scene, 5, 10.0, seed=4))
    for angles in first:
        pts = forward_kinematics(np.array(scene.initial_design), angles, scene.base)
        assert pts[:, 0].max() <= -10.0


def test_sweep_and_random_counts(run):
    _, _, summary = run
    sweep = {s["fold_deg"]: s for s in summary["fold_sweep"]}
    assert list(sweep) == [180.0, 170.0]
    assert sweep[180.0]["outcome"] == "singular"
    assert sweep[170.0]["outcome"] == "success"
    directions = summary["contracted_directions"]
    assert [d["direction_deg"] for d in directions] == [0.0, 90.0]
    assert all(d["outcome"] not in ("success", "minor_hit") for d in directions)
    rand = summary["random"]
    assert sum(rand["outcomes"].values()) == rand["count"] == 10
    assert 0 <= rand["successes"] <= rand["completed"] <= rand["count"]
    for r in summary["cases"]:
        assert 0 <= r["perturbed_successes"] <= 3


def test_report_and_png(run):
    out, _, _ = run
    text = (out / "results.md").read_text()
    assert text.startswith("# Initial orientations (paper Figs. 13-14)")
    assert "| (a) folded below (scene's) | (-30, -116, -32, -54, -67) | success | " in text
    assert "| (b) folded above | (40, 118, 39, 34, 75) | success | " in text
    assert "| (c) fully contracted | (0, 180, -180, 180, -180) | singular | " in text
    assert "not with a desirable trajectory" in text  # the paper's statement beside ours
    assert "](orientations.png)" in text
    assert "Fully contracted toward other directions: 2 of 2 fail." in text
    data = (out / "orientations.png").read_bytes()
    assert data[:8] == PNG
    assert len(data) < 250_000


def test_wilson_interval():
    from experiments.initial_orientations import wilson_interval

    lo, hi = wilson_interval(40, 300)
    assert lo == pytest.approx(0.0995, abs=1e-4)
    assert hi == pytest.approx(0.1765, abs=1e-4)
    assert wilson_interval(0, 10)[0] == 0.0
    assert wilson_interval(10, 10)[1] == pytest.approx(1.0)
    assert wilson_interval(0, 0) == (0.0, 1.0)
