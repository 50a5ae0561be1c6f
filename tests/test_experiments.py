"""Each experiment script run end to end with a tiny budget (CleanRL / RL Zoo habit)."""

from __future__ import annotations

import csv
import json

import pytest

pytest.importorskip("stable_baselines3")
pytest.importorskip("sb3_contrib")


def test_paper_searches_end_to_end(tmp_path):
    from experiments.paper_searches import main

    summaries = main(
        ["--searches", "example1", "--budget", "20", "--out", str(tmp_path), "--gallery-top", "2"]
    )
    (s,) = summaries
    out = tmp_path / "example1"
    for name in ("config.json", "summary.json", "table.md", "table.csv", "gallery.png"):
        assert (out / name).is_file(), name
    assert s["tested"] == 20
    assert s["stop_reason"] == "budget"
    assert 0 <= s["new_successes"] <= s["successes"] <= s["tested"]
    assert s["minor_hits"] + s["successes"] <= s["tested"]
    assert s["dof_reduced"] <= s["successes"]
    config = json.loads((out / "config.json").read_text())
    assert config["settings"]["budget"] == 20
    assert config["settings"]["step"] == 10.0
    with (out / "table.csv").open() as f:
        rows = list(csv.reader(f))
    header = rows[0]
    assert header[0] == "#"
    assert header[-6:] == ["S02", "R02", "ŵ12", "DOF", "COAR02", "P"]
    assert len(rows) - 1 == s["successes"]
    scores = [float(r[-1]) for r in rows[1:]]
    assert scores == sorted(scores)  # ranked by P
    assert (out / "table.md").read_text().count("\n") == s["successes"] + 2


def test_compare_search_rl_end_to_end(tmp_path):
    from experiments.compare_search_rl import main

    budget = 30
    runs = main(
        [
            "--budget",
            str(budget),
            "--seeds",
            "0",
            "--max-train-timesteps",
            "300",
            "--out",
            str(tmp_path),
        ]
    )
    assert [r.method for r in runs] == ["heuristic", "random", "maskable_ppo"]
    for name in ("config.json", "table.md", "runs.csv", "successes_vs_evaluations.png"):
        assert (tmp_path / name).is_file(), name
    for r in runs:
        designs = [d for d, _ in r.pairs]
        assert len(designs) == len(set(designs))  # distinct evaluations only
        assert r.metrics["evaluations"] == len(designs) <= budget
        assert 1 <= r.metrics["successes"] <= r.metrics["evaluations"]  # initial succeeds
        assert r.metrics["best_P"] > 0
    rl = runs[-1]
    assert 1 <= rl.train_evaluations <= round(budget * 0.6)
    assert rl.test_successes <= rl.test_evaluations <= budget - rl.train_evaluations
    table = (tmp_path / "table.md").read_text().splitlines()
    assert table[0].startswith("| method | seed | evaluations (train + test)")
    assert len(table) == 2 + len(runs)
    assert json.loads((tmp_path / "config.json").read_text())["budget"] == budget
