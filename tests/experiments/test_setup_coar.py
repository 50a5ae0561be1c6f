"""experiments.setup_coar end to end with --quick (a subprocess, as the other scripts)."""

from __future__ import annotations

import json

import pytest

from tests.support.quick_runs import run_quick


@pytest.mark.slow
def test_setup_coar_quick(tmp_path):
    config = run_quick("setup_coar", tmp_path)
    assert config["settings"]["scenes"] == ["cabinet"]
    rows = json.loads((tmp_path / "results.json").read_text())
    assert [(r["scene"], r["objective"]) for r in rows] == [
        ("cabinet", "coar"),
        ("cabinet", "generation"),
    ]
    for r in rows:
        if r["solved"]:
            assert 0 <= r["above"] <= r["successes"] <= r["tested"]
    assert "COAR02 > 0.01" in (tmp_path / "results.md").read_text()
