"""experiments/benchmark_rl.py end to end with ``--quick`` (seconds), and its table."""

from __future__ import annotations

import json

import pytest

from tests.support.quick_runs import run_quick

pytest.importorskip("stable_baselines3")


def test_benchmark_rl_quick(tmp_path) -> None:
    config = run_quick("benchmark_rl", tmp_path)
    settings = config["settings"]
    assert settings["tasks"] == ["ArmBoxOpenBox-v0"]
    assert len(config["seeds"]) >= 3
    result = json.loads((tmp_path / "results.json").read_text())
    rows = result["rows"]
    methods = {r["method"] for r in rows}
    assert methods == {"random", "paper", "saturated", "ppo"}
    for r in rows:
        assert 0.0 <= r["success"] <= r["completed"] <= 1.0
        assert r["train_steps"] == (settings["ppo_steps"] if r["method"] == "ppo" else 0)
    paper = [r for r in rows if r["method"] == "paper"]
    assert all(r["success"] == 1.0 for r in paper)  # the open box is the baseline's
    assert all(r["curve"] for r in rows if r["method"] == "ppo")
    report = (tmp_path / "results.md").read_text()
    assert "| `ArmBoxOpenBox-v0` | paper | v0 | 100 ± 0% |" in report
    assert "best P @" in report
    assert {r["method"] for r in result["design"]} == {"heuristic", "random"}


def test_rows_of_two_observations_get_a_line_each() -> None:
    from experiments.benchmark_rl import BenchmarkConfig, control_table

    def row(seed: int, observation: str | None, success: float) -> dict:
        r = {"task": "ArmBoxExample1-v0", "method": "ppo", "seed": seed, "success": success,
             "completed": success, "return": 1.0, "crash": 0.0, "route": 0.5, "s02": None,
             "coar02": None, "train_steps": 10, "seconds": 1.0}  # fmt: skip
        if observation is not None:  # rows from before the option carry none: "v0"
            r["observation"] = observation
        return r

    rows = [row(0, None, 0.0), row(1, "v0", 0.0), row(0, "ee_clearance", 0.5),
            row(1, "ee_clearance", 1.0)]  # fmt: skip
    cfg = BenchmarkConfig(tasks=("ArmBoxExample1-v0",), methods=("ppo",))
    table = control_table(rows, cfg)
    assert "| `ArmBoxExample1-v0` | ppo | v0 | 0 ± 0% |" in table
    assert "| `ArmBoxExample1-v0` | ppo | ee_clearance | 75 ± 35% |" in table
    with pytest.raises(ValueError, match="unknown observation"):
        BenchmarkConfig(observation="ee")
