"""The fit of example1 and unibody to the paper's counts (experiments/fit_paper/)."""

from __future__ import annotations

import dataclasses
import json
import warnings
from pathlib import Path

import pytest

from armbox_gym.scene.library import list_scenes, load_scene
from experiments import fit_paper as fp

RESULTS = Path(__file__).resolve().parents[2] / "experiments" / "results" / "fit_paper"


def test_objective_is_zero_exactly_at_the_papers_counts():
    paper = fp.PAPER_EXAMPLE1
    assert fp.objective_value(paper, paper) == 0.0
    assert fp.objective_value(paper, paper, kind_miss=1.0) == fp.KIND_PENALTY


def test_band_error_is_zero_inside_the_band_and_grows_outside():
    paper = 100.0
    inside = [fp.band_error(paper * f, paper) for f in (1 / 1.35, 0.9, 1.0, 1.2, 1.35)]
    assert inside == [0.0] * 5
    outside = [fp.band_error(paper * f, paper) for f in (1.5, 2.0, 4.0)]
    assert 0.0 < outside[0] < outside[1] < outside[2]
    # outside the band the weighted term dominates the plain one
    near = fp.objective_value({"n": 130.0}, {"n": paper})
    far = fp.objective_value({"n": 200.0}, {"n": paper})
    assert near < 0.01 < 1.0 < far


def test_objective_grows_with_the_error():
    paper = fp.PAPER_EXAMPLE1
    values = [
        fp.objective_value({**paper, "new_successes": paper["new_successes"] * f}, paper)
        for f in (1, 1.5, 2, 4, 10)
    ]
    assert values == sorted(values)
    assert values[0] == 0.0 < values[1]
    low = fp.objective_value({**paper, "tested": paper["tested"] / 2}, paper)
    high = fp.objective_value({**paper, "tested": paper["tested"] * 2}, paper)
    assert low == pytest.approx(high, rel=1e-3)  # a factor too few ~ a factor too many


def test_default_parameters_rebuild_the_original_scenes():
    for name, problem in fp.PROBLEMS.items():
        scene = problem.build(fp.defaults(problem.space, name))
        original = load_scene(name).replace(name=scene.name, description=scene.description)
        assert scene.source_hash == original.source_hash


def _tiny(tmp_path: Path, name: str, trials: int):
    problem = dataclasses.replace(fp.PROBLEMS["example1"], name="tiny")
    study = fp.fit(
        problem, trials, f"sqlite:///{tmp_path / name}", seed=3, budget=12, progress=False
    )
    return [(t.params, t.value) for t in study.trials]


def test_a_tiny_fit_is_deterministic_and_resumes(tmp_path):
    whole = _tiny(tmp_path, "a.sqlite", 3)
    assert len(whole) == 3
    assert whole == _tiny(tmp_path, "b.sqlite", 3)
    part = _tiny(tmp_path, "c.sqlite", 2)
    assert part == whole[:2]
    assert _tiny(tmp_path, "c.sqlite", 3) == whole  # resumed: only the third trial is new


@pytest.mark.parametrize("name", ["example1", "unibody"])
def test_the_fitted_scenes_ship_and_equal_the_fits_result(name):
    """Shipped beside the originals, loading without warnings, the file the fit wrote."""
    assert f"{name}_fitted" in list_scenes()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        shipped = load_scene(f"{name}_fitted")
    result = load_scene(RESULTS / f"{name}_fitted.toml")
    assert shipped.source_hash == result.source_hash
    params = json.loads((RESULTS / "best_params.json").read_text())[name]["params"]
    rebuilt = fp.PROBLEMS[name].build(params)
    assert rebuilt.replace(name=shipped.name).source_hash == shipped.source_hash


@pytest.mark.parametrize("name", ["example1", "unibody"])
def test_the_fitted_scenes_give_their_reported_counts(name):
    """The report's figures are those of a whole search on the shipped scene, now."""
    problem = fp.PROBLEMS[name]
    stored = json.loads((RESULTS / "best_params.json").read_text())[name]["counts"]
    counts = problem.measure(load_scene(f"{name}_fitted"), None)
    for key in (*problem.paper, "stop_reason"):
        assert counts[key] == stored[key], key
    if "winner" in stored:
        assert list(counts["winner"]["design"]) == stored["winner"]["design"]


def test_fit_paper_quick(tmp_path):
    from tests.support.quick_runs import run_quick

    config = run_quick("fit_paper", tmp_path)
    assert config["settings"]["trials"] == {"example1": 3, "unibody": 3}
    summary = json.loads((tmp_path / "best_params.json").read_text())
    assert set(summary) == {"example1", "unibody"}
    report = (tmp_path / "results.md").read_text()
    assert "| tested |" in report
    assert (tmp_path / "example1_fitted.png").stat().st_size > 1000
