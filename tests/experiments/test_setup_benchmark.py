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
