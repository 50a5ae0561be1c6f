"""The experiment scripts: each run end to end with ``--quick`` in a subprocess (CleanRL habit),
plus the pieces whose correctness the reports rest on, checked against independent references.
"""

from __future__ import annotations

import csv
import json
import math

import pytest

from agents.permutations import two_link_permutations
from agents.store import DesignRecord
from armbox_gym.core.types import Evaluation, Outcome
from tests.support.quick_runs import run_quick


def _csv(path):
    with path.open(encoding="utf-8") as f:
        return list(csv.DictReader(f))


# ----------------------------------------------------------------------------- example searches


def test_example_search_1_quick(tmp_path):
    config = run_quick("example_search_1", tmp_path)
    assert config["settings"]["budget"] == 40
    assert config["settings"]["search"]["step"] == 10.0
    summary = json.loads((tmp_path / "summary.json").read_text())
    ours, paper = summary["ours"], summary["paper"]
    assert paper["tested"] == 3326
    assert paper["new_successes"] == 31
    assert ours["tested"] == 40
    assert ours["stop_reason"] == "budget"
    assert ours["new_successes"] == ours["successes"] - 1  # the initial design succeeds
    assert ours["minor_hits_to_success"] <= ours["minor_hits"]
    assert sum(ours["successes_by_dof"].values()) == ours["successes"]
    rows = _csv(tmp_path / "table.csv")
    assert len(rows) == ours["successes"]
    scores = [float(r["P"]) for r in rows]
    assert scores == sorted(scores)
    for r in rows:  # every design keeps the initial total length
        assert sum(float(r[f"L{i} (cm)"]) for i in range(1, 6)) == pytest.approx(395.0)
    report = (tmp_path / "results.md").read_text()
    assert "| designs tested | 40 (3326) |" in report
    assert "![gallery](example1_gallery.png)" in report
    for png in ("example1_gallery.png", "example1_chosen.png"):
        assert (tmp_path / png).stat().st_size > 1000


def test_example_search_2_quick(tmp_path):
    run_quick("example_search_2", tmp_path)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert set(summary) == {"unibody", "unibody_reduced"}
    assert summary["unibody"]["paper"]["tested"] == 3123
    initial = (90.0, 120.0, 95.0, 50.0, 40.0)
    reduced = _csv(tmp_path / "unibody_reduced_table.csv")
    assert len(reduced) == summary["unibody_reduced"]["ours"]["successes"] >= 1
    for r in reduced:  # the reduced search only ever takes length from link 4
        lengths = [float(r[f"L{i} (cm)"]) for i in range(1, 6)]
        assert lengths[3] <= initial[3]
        assert all(
            x >= x0 for k, (x, x0) in enumerate(zip(lengths, initial, strict=False)) if k != 3
        )
    report = (tmp_path / "results.md").read_text()
    assert "reduced (link 4)" in report
    assert "(2189)" in report


def _record(seq, parent, outcome):
    ev = Evaluation(lengths=(1.0, 1.0), outcome=outcome, steps=1, dof=2)
    return DesignRecord(seq, (1.0, float(seq)), parent, 0 if parent is None else 1, ev)


def test_minor_hits_that_led_to_success_counts_parents_only():
    from experiments.search_report import lead_to_success

    s, m, c = Outcome.SUCCESS, Outcome.MINOR_HIT, Outcome.CRASH
    records = [
        _record(0, None, s),
        _record(1, 0, m),  # parent of 3 (success): counts
        _record(2, 0, m),  # parent of 4 (crash) only: does not
        _record(3, 1, s),
        _record(4, 2, c),
        _record(5, 1, s),  # a second success of 1: still one minor hit
    ]
    assert lead_to_success(records) == 1


# ------------------------------------------------------------------- design search comparison


def _closure(initial, step):
    """Every design reachable by two-link moves: breadth-first over the search's own moves."""
    seen, frontier = {initial}, [initial]
    while frontier:
        nxt = []
        for d in frontier:
            for child in two_link_permutations(d, step):
                if child not in seen:
                    seen.add(child)
                    nxt.append(child)
        frontier = nxt
    return seen


@pytest.mark.parametrize(
    ("initial", "step"),
    [((100.0, 110.0, 75.0, 60.0, 50.0), 40.0), ((30.0, 25.0, 10.0), 10.0), ((20.0, 20.0), 5.0)],
)
def test_lattice_is_the_move_closure(initial, step):
    from experiments.design_search_comparison import lattice, lattice_size

    designs = list(lattice(initial, step))
    assert len(designs) == len(set(designs)) == lattice_size(initial, step)
    assert set(designs) == _closure(initial, step)


def test_design_search_comparison_quick(tmp_path):
    pytest.importorskip("sb3_contrib")
    from experiments.design_search_comparison import lattice_size

    config = run_quick("design_search_comparison", tmp_path)
    settings = config["settings"]
    assert settings["steps"] == [40.0]
    assert config["seeds"] == [0, 1]
    budget = settings["budget"]
    runs = _csv(tmp_path / "runs.csv")
    assert [(r["scene"], r["method"]) for r in runs[:5]] == [("example1", "heuristic")] + [
        ("example1", "random")
    ] * 2 + [("example1", "maskable_ppo")] * 2
    assert len(runs) == 10
    summary = json.loads((tmp_path / "summary.json").read_text())
    for scene, initial in (
        ("example1", (100.0, 110.0, 75.0, 60.0, 50.0)),
        ("unibody", (90.0, 120.0, 95.0, 50.0, 40.0)),
    ):
        with (tmp_path / f"exhaustive_{scene}_40cm.csv").open(encoding="utf-8") as f:
            space = list(csv.reader(f))[2:]  # after the "key" and header lines
        assert len(space) == lattice_size(initial, 40.0)
        assert {row[-1] for row in space} <= {o.value for o in Outcome}
        (optimum,) = [o["P"] for o in summary["optima"] if o["scene"] == scene]
        assert optimum <= 3.0  # the initial design (P = 3) is in the space
        for r in (r for r in runs if r["scene"] == scene):
            assert 1 <= int(r["evaluations"]) <= budget
            assert 1 <= int(r["successes"]) <= int(r["evaluations"])
            best = float(r["best_P"])
            assert optimum - 1e-9 <= best <= 3.0  # nobody beats the exhaustive optimum
            assert float(r["gap"]) == pytest.approx(best - optimum)
            assert math.isfinite(best)
    report = (tmp_path / "results.md").read_text()
    assert "## The true optimum" in report
    assert (tmp_path / "best_p_vs_evaluations.png").stat().st_size > 1000


def test_exhaustive_resumes_an_interrupted_enumeration(tmp_path, monkeypatch):
    from agents.executors import SceneEvaluator
    from agents.store import ResultStore
    from experiments.common import Output
    from experiments.design_search_comparison import design_scorer, exhaustive

    scorer = design_scorer("example1", 40.0)
    full = exhaustive(
        "example1", 40.0, scorer, Output("x", tmp_path / "full", True), workers=1, limit=1000
    )
    lines = (tmp_path / "full" / "exhaustive_example1_40cm.csv").read_text().splitlines()
    assert len(lines) == 2 + len(full) == 332

    calls = []
    original = SceneEvaluator.__call__

    def killed_after_100(self, d):
        if len(calls) == 100:
            raise KeyboardInterrupt  # interrupted after 100 committed evaluations
        calls.append(d)
        return original(self, d)

    out = Output("design_search_comparison", tmp_path / "cut", quick=True)
    monkeypatch.setattr(SceneEvaluator, "__call__", killed_after_100)
    with pytest.raises(KeyboardInterrupt):
        exhaustive("example1", 40.0, scorer, out, workers=1, limit=1000)
    with ResultStore(tmp_path / "cut" / "exhaustive_example1_40cm.sqlite") as db:
        (run,) = db.runs()
        assert len(db.results(run.id)) == 100
        assert run.finished is None

    calls.clear()
    monkeypatch.setattr(
        SceneEvaluator, "__call__", lambda self, d: calls.append(d) or original(self, d)
    )
    resumed = exhaustive("example1", 40.0, scorer, out, workers=1, limit=1000)
    assert len(calls) == len(full) - 100  # only the missing designs are evaluated again
    assert resumed.keys() == full.keys()
    assert all(
        resumed[d] == full[d] or (math.isnan(resumed[d]) and math.isnan(full[d])) for d in full
    )
    with pytest.raises(ValueError, match="more than max_exhaustive=10"):
        exhaustive("example1", 40.0, scorer, out, workers=1, limit=10)
