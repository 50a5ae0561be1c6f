"""experiments.setup_benchmark end to end with --quick (a subprocess, as the other scripts)."""

from __future__ import annotations

import json

from tests.support.quick_runs import run_quick


def test_setup_benchmark_quick(tmp_path):
    config = run_quick("setup_benchmark", tmp_path)
    assert config["settings"]["scenes"] == ["duct_30", "cabinet", "figure7"]
    rows = json.loads((tmp_path / "results.json").read_text())
    assert [r["scene"] for r in rows] == ["duct_30", "cabinet", "figure7"]
    for r in rows:
        assert r["solved"] == (r["first_trial"] is not None)
        assert {"calibrate", "trials", "evaluations", "seconds", "outcomes"} <= set(r)
        picture = "setup" if r["solved"] else "furthest"
        assert (tmp_path / f"{r['scene']}-{picture}.png").is_file()
        if r["solved"]:
            assert r["search"]["tested"] >= 1
            assert (tmp_path / f"{r['scene']}-setup.toml").is_file()
    assert "Set-up and calibrate" in (tmp_path / "results.md").read_text()


def _row(scene: str, solved: bool, fallback: dict | None = None) -> dict:
    row = {
        "scene": scene, "dof": 6, "solved": solved, "first_trial": 3 if solved else None,
        "first_evaluations": None, "first_seconds": 1.0 if solved else None, "trials": 10,
        "seconds": 2.0, "coar": None, "robust": None, "generation": None,
        "calibrate": {"solved": False, "failure": "crash at step 9"},
    }  # fmt: skip
    if not solved:
        row["diagnosis"] = "crashes"
    if fallback is not None:
        row["fallback"] = fallback
    return row


def test_the_report_counts_the_scenes_armbox_setup_solves_with_a_change():
    from experiments.setup_benchmark import QUICK, report_sections

    changed = {
        "solved": True, "kind": "shorter link 1", "change": "a shorter link 1 [36, 55]",
        "design": [36.0, 55.0], "base": [0.0, 0.0], "seconds": 50.0,
        "tried": ["the initial design: not solved", "a shorter link 1 [36, 55]: solved"],
    }  # fmt: skip
    unchanged = dict(changed, solved=False, kind="initial", change="the initial design")
    rows = [
        _row("duct_30", True),
        _row("shaft", False, changed),
        _row("engine_bay", False, unchanged),
    ]
    changed["search"] = {
        "tested": 40, "successes": 7, "stop": "budget", "best_design": [30.0, 61.0],
        "best_dof": 2, "best_p": 2.5,
    }  # fmt: skip
    head, _, fallback, search, *_ = report_sections(QUICK, rows)
    assert "| `shaft` (shorter link 1) | 40 | 7 | budget | 30, 61 | 2 | 2.500 |" in search
    assert "**1 of 3 benchmark scenes solved**" in head
    assert "1 more by `armbox setup` with a changed design or base" in head
    assert "**1 of 2 solved with a changed design or base.**" in fallback
    assert "| `shaft` | **solved with a change** | a shorter link 1 [36, 55] |" in fallback
    assert "| `engine_bay` | not solved |" in fallback
    assert "a shorter link 1 [36, 55]: solved" in fallback


def test_generated_runs_the_generated_benchmark_with_the_same_flags(monkeypatch):
    import experiments.generated_benchmark as generated
    from experiments.setup_benchmark import main

    calls: list[list[str]] = []
    monkeypatch.setattr(generated, "main", lambda argv: calls.append(argv) or [{"ok": 1}])
    words = ["--generated", "100", "--seed", "7", "--planner", "--workers", "2"]
    assert main(words) == [{"ok": 1}]
    assert calls == [words]
