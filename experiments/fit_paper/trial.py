"""One trial of the fit: a scene's whole heuristic searches, measured against the paper."""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from agents.heuristic_search import SearchResult, SearchSettings, heuristic_search
from armbox_gym.scene.model import Scene, SceneError
from experiments.fit_paper.objective import (
    FAILED,
    KIND_PENALTY,
    PAPER_EXAMPLE1,
    PAPER_UNIBODY,
    objective_value,
    winner_kind,
)
from experiments.fit_paper.spaces import (
    EXAMPLE1_SPACE,
    UNIBODY_SPACE,
    Param,
    build_example1,
    build_unibody,
)
from experiments.search_report import summarize

UNGUARDED = 200_000
"""The budget of the report's check of a fitted scene whose fit ran into the guard."""
BUDGET_FACTOR = 3
"""Each search is guarded by a budget of this many times the paper's designs tested."""
UNIBODY_BUDGET_FACTOR = 6
"""unibody's guard: at 3 x 3,123 nearly every trial was cut off, and the fit matched the counts
of a truncated search; whole searches of our unibody run to 10,000-14,000 designs."""


def _search(scene: Scene, budget: int, reduce_link: int | None = None) -> SearchResult:
    from armbox_gym.sim.evaluation import clear_caches

    settings = SearchSettings(step=10.0, min_length=0.0, budget=budget, reduce_link=reduce_link)
    try:
        return heuristic_search(scene, settings, progress=False)
    finally:
        clear_caches()  # each trial's scene is new: keep the process's memory flat


def measure_example1(scene: Scene, budget: int | None = None) -> dict[str, Any]:
    """The paper's Example 1 counts for ``scene``, with the winner and the search's time."""
    t = time.perf_counter()
    budget = budget or BUDGET_FACTOR * PAPER_EXAMPLE1["tested"]
    result = _search(scene, budget)
    summary = summarize(result)
    counts = {k: summary[k] for k in (*PAPER_EXAMPLE1, "stop_reason")}
    counts["initial_ok"] = summary["successes"] > summary["new_successes"]
    counts["winner"] = winner_kind(result, tuple(scene.initial_design))
    counts["seconds"] = time.perf_counter() - t
    return counts


def measure_unibody(scene: Scene, budget: int | None = None) -> dict[str, Any]:
    """The paper's Example 2 counts for ``scene``: the full search and the reduced one."""
    t = time.perf_counter()
    budget = budget or UNIBODY_BUDGET_FACTOR * PAPER_UNIBODY["tested"]
    full = summarize(_search(scene, budget))
    full["initial_ok"] = full["successes"] > full["new_successes"]
    reduced = summarize(_search(scene, budget, reduce_link=3))
    keys = ("tested", "new_successes", "dof_reduced", "stop_reason", "initial_ok")
    counts = {k: full[k] for k in keys}
    counts["minor_hits"] = full["minor_hits"]
    counts["reduced_dof_reduced"] = reduced["dof_reduced"]
    counts["reduced_tested"] = reduced["tested"]
    counts["seconds"] = time.perf_counter() - t
    return counts


@dataclass(frozen=True)
class Problem:
    """What is fitted: a parameter space, how to build the scene, measure it and score it."""

    name: str
    space: tuple[Param, ...]
    build: Callable[[Mapping[str, Any]], Scene]
    measure: Callable[[Scene, int | None], dict[str, Any]]
    paper: dict[str, int]
    scene: str
    """The shipped scene whose free parameters are fitted."""

    def score(self, params: Mapping[str, Any], budget: int | None = None) -> tuple[float, Any]:
        """(objective, counts) of one parameter set; :data:`FAILED` if no scene can be built."""
        try:
            scene = self.build(params)
        except SceneError as e:
            return FAILED, {"error": str(e)}
        if not loads(scene):  # it must load from its own file as it is, start pose checked
            return FAILED, {"error": "the scene does not load from its file"}
        from armbox_gym.core.kinematics import forward_kinematics

        pts = forward_kinematics(scene.initial_design, scene.initial_angles, scene.base)
        if np.any(pts[:, 0] >= 0.0):  # the start pose must stay outside the enclosure
            return FAILED, {"error": "start pose reaches into the enclosure"}
        counts = self.measure(scene, budget)
        miss = counts["winner"]["miss"] if "winner" in counts else 0.0
        value = objective_value(counts, self.paper, miss)
        if not counts["initial_ok"]:  # the paper's initial designs succeed (Table 1, row 1)
            value += KIND_PENALTY
        if counts["new_successes"] == 0:
            # Rank the failures: the further the initial design got, the better (at most 1).
            from armbox_gym.sim.evaluation import evaluate_design

            ev = evaluate_design(scene, scene.initial_design)
            counts["initial"] = {"outcome": ev.outcome.value, "steps": int(ev.steps)}
            value -= min(ev.steps, scene.max_steps) / scene.max_steps
        return value, counts


PROBLEMS = {
    "example1": Problem(
        "example1", EXAMPLE1_SPACE, build_example1, measure_example1, PAPER_EXAMPLE1, "example1"
    ),
    "unibody": Problem(
        "unibody", UNIBODY_SPACE, build_unibody, measure_unibody, PAPER_UNIBODY, "unibody"
    ),
}


def loads(scene: Scene) -> bool:
    """Whether ``scene`` loads from its own file with no error and no warning."""
    import warnings

    from armbox_gym.scene.toml_io import load_scene_bytes, scene_to_toml

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            load_scene_bytes(scene_to_toml(scene).encode(), source=scene.name)
    except (SceneError, Warning):
        return False
    return True
