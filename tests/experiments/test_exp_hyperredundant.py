"""experiments.hyperredundant end to end (--quick): the 10-DOF design of Fig. 18 and its search."""

from __future__ import annotations

import json
from collections import Counter

import pytest

from tests.support.quick_runs import run_quick

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    out = tmp_path_factory.mktemp("hyperredundant")
    config = run_quick("hyperredundant", out, "--workers", "2")
    summary = json.loads((out / "summary.json").read_text())
    return out, config, summary


def test_config_records_the_quick_budgets(run):
    _, config, _ = run
    settings = config["settings"]
    assert settings["scene"] == "hyperredundant"
    assert settings["budget"] == 100
    assert settings["workers"] == 2
    assert config["search_settings"]["min_length"] == 0.0
    assert config["search_settings"]["budget"] == 100
    assert len(config["scene_sha256"]) == 64


def test_initial_10_dof_design_succeeds_with_eight_points(run):
    _, _, summary = run
    initial = summary["initial"]
    m = initial["measures"]
    assert m["design"] == [40.0] * 10
    assert m["outcome"] == "success"
    assert m["DOF"] == 10
    assert m["S02"] == m["t2"] - m["t0"] > 0
    assert m["COAR02"] > 0.0
    assert 0.0 < m["w12"] <= 1.0
    assert m["R02"] > 0.0
    assert initial["n_points"] == 8  # N = n - 2 obstacle-avoidance points
    assert 1 <= initial["max_active"] <= initial["ever_active"] <= 8
    # The fewer-DOF designs of the same length named in the scene file do not complete.
    assert [c["DOF"] for c in summary["comparisons"]] == [5, 4]
    assert all(c["outcome"] not in ("success", "minor_hit") for c in summary["comparisons"])


def test_replay_is_evaluate_design():
    from armbox_gym.scene.library import load_scene
    from armbox_gym.sim.evaluation import evaluate_design
    from experiments.hyperredundant import replay

    scene = load_scene("hyperredundant")
    rep = replay(scene, scene.initial_design)
    ref = evaluate_design(scene, scene.initial_design)
    assert rep.evaluation == ref
    assert rep.active.shape == (ref.t2, 8)


def test_search_counts_are_consistent(run):
    _, _, summary = run
    s = summary["search"]
    assert s["tested"] == 100
    assert s["stop_reason"] == "budget"
    assert sum(s["outcomes"].values()) == s["tested"]
    assert s["outcomes"].get("success", 0) == s["successes"]
    assert s["outcomes"].get("minor_hit", 0) == s["minor_hits"]
    assert sum(s["successes_by_dof"].values()) == s["successes"]
    assert sum(s["tested_by_generation"].values()) == s["tested"]
    assert s["tested_by_generation"]["0"] == 1
    assert s["tested_by_generation"]["1"] == 90  # n(n-1) two-link moves of a 10-link design
    assert s["successes_by_dof"] == {"10": s["successes"]}  # no link can reach 0 by gen 2
    assert s["fewest_dof"] == 10


def test_process_backend_search_equals_a_serial_one(run):
    from agents.heuristic_search import SearchSettings, heuristic_search

    _, _, summary = run
    serial = heuristic_search(
        "hyperredundant", SearchSettings(step=10.0, min_length=0.0, budget=100), progress=False
    )
    counts = Counter(r.evaluation.outcome.value for r in serial.records)
    assert dict(sorted(counts.items())) == summary["search"]["outcomes"]


def test_reduced_chain_removes_a_link(run):
    _, _, summary = run
    chain = summary["chain"]
    assert chain["final_dof"] == 9
    assert sum(chain["final"]) == pytest.approx(400.0)  # total length is constant
    assert chain["final"][9] == 0.0  # the quick run targets the last link only
    (round1,) = chain["rounds"]
    assert [x["link"] for x in round1["links"]] == [9]
    assert round1["links"][0]["fewer_dof_successes"] >= 1
    assert chain["tested"] == round1["links"][0]["tested"] <= 40
    assert summary["fewest_dof_drawn"]["outcome"] == "success"
    assert summary["fewest_dof_drawn"]["DOF"] == 9


def test_report_and_pngs(run):
    out, _, summary = run
    text = (out / "results.md").read_text()
    assert text.startswith("# Hyper-redundant design")
    assert "| initial (Fig. 18) | (40, 40, 40, 40, 40, 40, 40, 40, 40, 40) | success | " in text
    assert "as many as eight" in text  # the paper's statement beside ours
    assert f"{summary['search']['tested']} designs tested" in text
    for name in ("fig18.png", "coar.png", "fewest_dof.png"):
        assert f"]({name})" in text
        data = (out / name).read_bytes()
        assert data[:8] == PNG
        assert len(data) < 200_000
