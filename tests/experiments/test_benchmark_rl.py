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
    assert "| `ArmBoxOpenBox-v0` | paper | 100 ± 0% |" in report
    assert "best P @" in report
    assert {r["method"] for r in result["design"]} == {"heuristic", "random"}
