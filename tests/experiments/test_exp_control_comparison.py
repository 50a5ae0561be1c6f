"""Experiment 6 (experiments/control_comparison.py) end to end with ``--quick``."""

from __future__ import annotations

import json

import pytest

from tests.support.quick_runs import run_quick

pytest.importorskip("stable_baselines3")
pytest.importorskip("matplotlib")

SCENES = ("example1", "unibody", "hyperredundant")


@pytest.fixture(scope="module")
def quick(tmp_path_factory: pytest.TempPathFactory):
    out = tmp_path_factory.mktemp("control_comparison")
    config = run_quick("control_comparison", out)
    return out, config


def test_quick_settings_are_recorded(quick):
    _, config = quick
    settings = config["settings"]
    assert settings["n_eval_episodes"] == 2
    assert settings["ppo_timesteps"] == settings["residual_timesteps"] == 512
    assert tuple(settings["scenes"]) == SCENES
    assert config["seeds"] == [0, 10_000]
    assert "torch" in config["versions"]


def test_baseline_numbers_are_the_library_s(quick):
    """The report's null-space rows are evaluate_baseline's on the same seeded noisy starts."""
    from agents.rl import evaluate_baseline

    out, config = quick
    settings = config["settings"]
    rows = json.loads((out / "results.json").read_text())["aggregate"]
    for scene in SCENES:
        (row,) = [r for r in rows if r["scene"] == scene and r["method"] == "null_space"]
        expected = evaluate_baseline(
            {"scene": scene, "angle_noise": settings["angle_noise"]},
            settings["n_eval_episodes"],
            settings["eval_seed"],
        )
        assert row["success_rate"] == expected["success_rate"]
        assert row["crash_rate"] == expected["crash_rate"]
        assert row["s02"] == pytest.approx(expected["s02"], nan_ok=True)
    # example1's controller copes with this little noise on these two starts.
    (ex1,) = [r for r in rows if r["scene"] == "example1" and r["method"] == "null_space"]
    assert ex1["success_rate"] == 1.0


def test_nominal_rows_are_evaluate_design_s(quick):
    """From the nominal start the null-space controller gives evaluate_design's numbers."""
    from armbox_gym import evaluate_design, load_scene

    out, _ = quick
    runs = json.loads((out / "results.json").read_text())["runs"]
    for scene in SCENES:
        (run,) = [r for r in runs if r["scene"] == scene and r["method"] == "null_space"]
        s = load_scene(scene)
        ev = evaluate_design(s, s.initial_design)
        assert run["nominal"]["s02"] == ev.steps
        assert run["nominal"]["coar02"] == pytest.approx(ev.coar)


def test_learners_were_trained_and_evaluated(quick):
    out, _ = quick
    data = json.loads((out / "results.json").read_text())
    learned = [r for r in data["runs"] if r["method"] != "null_space"]
    assert {(r["scene"], r["method"]) for r in learned} == {
        (s, m) for s in SCENES for m in ("ppo", "residual_ppo")
    }
    for run in learned:
        assert run["timesteps"] >= 512
        assert run["noisy"]["episodes"] == 2
        noisy = run["noisy"]
        # Every episode ends a clean success, a minor hit, a crash or a time-out.
        ends = ("success_rate", "minor_hit_rate", "crash_rate", "timeout_rate")
        total = sum(noisy[k] for k in ends)
        assert total == pytest.approx(1.0)
        assert (out / "models" / f"{run['scene']}-{run['method']}-seed0" / "model.zip").is_file()


def test_report_has_a_row_per_scene_and_controller_and_a_small_png(quick):
    out, _ = quick
    report = (out / "results.md").read_text()
    for scene in SCENES:
        for label in ("null-space, saturated", "| PPO |", "residual PPO"):
            assert any(
                line.startswith(f"| {scene} |") and label in line for line in report.splitlines()
            ), (scene, label)
    assert "the paper reports no RL controller" in report
    assert "| example1 | paper, Table 1 row 1 | success | 102 | 12.71 | 0.40 |" in report
    png = out / "training_curves.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert png.stat().st_size < 150_000
    assert "](training_curves.png)" in report
