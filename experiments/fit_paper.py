"""Fit the free parameters of example1 and unibody to the paper's Example 1 and 2 counts.

The paper does not publish its enclosures' exact geometry, field settings or start poses
(sections 3-4, 6.1-6.2), only what its searches gave. This script makes those free parameters
variables (:data:`EXAMPLE1_SPACE`, :data:`UNIBODY_SPACE`) and fits them with Optuna's TPE
sampler so that the full heuristic search (section 4: 10 cm moves, two links at a time, links
may reach 0 cm) reproduces the paper's counts. Each trial is one or two whole searches on the
compiled evaluator.

Objective (:func:`objective_value`): for every count of the paper's, how far its log-ratio
``log((ours + 1) / (paper + 1))`` lies outside ``log(BAND)`` (squared, weighted), plus a small
share of the plain squared log-ratios, plus :data:`KIND_PENALTY` when the chosen design
(eq. 25, all k = 1) is not of the paper's kind. The same penalty when the initial design does
not succeed (in the paper it does, Table 1's row 1). (A first fit minimised the plain squared
log-ratios alone: it traded counts against each other and left two outside the target.) A
scene the parameters cannot build, or whose file would not load, scores :data:`FAILED`; a
search whose initial design fails is ranked by how far that design got.

Example 1's winner kind (Table 1, designs 22, 25, 28): a 4-DOF design whose kept links are
each within 40 cm of the initial design's. (The issue's "all 31 designs within 40 cm per link"
does not hold as stated: designs 21 and 23 take link 4 from 60 to 10 cm, and the 4-DOF ones
remove it; their kept links move at most 30 cm.)

Writes ``experiments/results/fit_paper/``: ``results.md`` (every figure beside the paper's with
the relative error), ``config.json``, ``best_params.json``, a picture of each fitted scene, and
the resumable Optuna store ``fit.sqlite`` (git-ignored), and the best scenes as
``{example1,unibody}_fitted.toml`` beside them. ``--ship`` also copies them into
``armbox_gym/scene/shipped/`` (as the committed ones were shipped; the report says which counts
they meet).

Run ``python -m experiments.fit_paper [--trials N] [--which example1|unibody|both] [--ship]``.
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from agents.heuristic_search import SearchResult, SearchSettings, heuristic_search
from armbox_gym.scene.library import SCENE_DIR, load_scene
from armbox_gym.scene.model import Scene, SceneError
from experiments.common import Output, experiment_parser, markdown_table
from experiments.search_report import SEARCHES, summarize

NAME = "fit_paper"
TRIALS = {"example1": 2000, "unibody": 150}
"""Trials per fit of the committed results (each seeded, so a rerun gives the same fit)."""
KIND_PENALTY = 2.0
"""Added to the objective when the initial design does not succeed, and when the chosen design
is not of the paper's kind (half of it when that design is 4-DOF but moves a link too far)."""
TARGET = 1.5
"""Every count within this factor of the paper's: the target."""
BAND = 1.4
"""The fit aims every count within this factor of the paper's (the target is 1.5: a margin)."""
BAND_WEIGHT = 10.0
"""Weight of the counts outside :data:`BAND` in the objective."""
PLAIN_WEIGHT = 0.1
"""Weight of the plain squared log-ratios: ranks the trials within the band."""
FAILED = 1.0e3
"""The objective of a trial whose scene cannot be built."""
UNGUARDED = 200_000
"""The budget of the report's check of a fitted scene whose fit ran into the guard."""
BUDGET_FACTOR = 3
"""Each search is guarded by a budget of this many times the paper's designs tested."""
UNIBODY_BUDGET_FACTOR = 6
"""unibody's guard: at 3 x 3,123 nearly every trial was cut off, and the fit matched the counts
of a truncated search; whole searches of our unibody run to 10,000-14,000 designs."""

PAPER_EXAMPLE1 = dict(SEARCHES["example1"].paper)
PAPER_UNIBODY = {
    "tested": 3123,
    "new_successes": 2189,
    "dof_reduced": 104,
    "reduced_dof_reduced": 15,
}
"""The paper's counts, section 6.2 ("reduced_dof_reduced": the reduced search on link 4)."""


# --------------------------------------------------------------------------- the objective


def _log_ratio(ours: float, paper: float) -> float:
    """``log((ours + 1) / (paper + 1))``: counts compared as ratios (shifted so 0 is finite)."""
    return math.log((ours + 1.0) / (paper + 1.0))


def log_error(ours: float, paper: float) -> float:
    """The squared log-ratio ``log((ours + 1) / (paper + 1))**2``; 0 exactly at the paper's."""
    return _log_ratio(ours, paper) ** 2


def band_error(ours: float, paper: float, band: float = BAND) -> float:
    """How far ``ours`` lies outside the factor ``band`` around ``paper``, squared in log.

    0 anywhere within ``paper / band .. paper * band`` (in the +1 shifted counts).
    """
    return max(0.0, abs(_log_ratio(ours, paper)) - math.log(band)) ** 2


def objective_value(
    ours: Mapping[str, float], paper: Mapping[str, float], kind_miss: float = 0.0
) -> float:
    """The fit's objective: counts outside the band, then closeness, then the winner's kind.

    The band error of every count weighted by :data:`BAND_WEIGHT`, plus :data:`PLAIN_WEIGHT`
    times the plain squared log-ratios (closer is better within the band), plus ``kind_miss``
    times :data:`KIND_PENALTY`.

    >>> objective_value({"tested": 3326}, {"tested": 3326})
    0.0
    >>> objective_value({"tested": 3000}, {"tested": 3326}) < 0.01
    True
    """
    band = sum(band_error(float(ours[k]), float(v)) for k, v in paper.items())
    plain = sum(log_error(float(ours[k]), float(v)) for k, v in paper.items())
    return BAND_WEIGHT * band + PLAIN_WEIGHT * plain + KIND_PENALTY * kind_miss


def max_tested(expanded: int, moves: int = 20, new_after_first: int = 13) -> int:
    """The most designs a search that expands ``expanded`` designs can test (section 4).

    The first expanded design adds its ``moves`` two-link moves; every later one at most
    ``new_after_first`` (its parent and the 6 moves it shares with its parent are known).

    >>> max_tested(206)
    2686
    """
    return 1 + moves + new_after_first * (expanded - 1)


def factor(ours: float, paper: float) -> float:
    """How many times the larger of the two counts is the smaller (inf if one is 0).

    >>> factor(14, 9) > 1.5 >= factor(2, 3)
    True
    """
    if ours == paper:
        return 1.0
    if min(ours, paper) <= 0:
        return math.inf
    return max(ours / paper, paper / ours)


def relative_error(ours: float, paper: float) -> float:
    """(ours - paper) / paper."""
    return (ours - paper) / paper


def winner_kind(result: SearchResult, initial: tuple[float, ...]) -> dict[str, Any]:
    """The chosen design (eq. 25, all k = 1) and whether it is of the paper's Example 1 kind.

    The kind: 4 DOF, every kept link within 40 cm of the initial design's.
    """
    ranked = result.ranked(top=1)
    if not ranked:
        return {"design": None, "dof": None, "ok": False, "miss": 1.0, "coar": None, "steps": None}
    rec = ranked[0].record
    design = tuple(float(x) for x in rec.design)
    kept = [abs(a - b) for a, b in zip(design, initial, strict=False) if a > 0]
    fewer = rec.evaluation.dof == len(initial) - 1
    ok = fewer and max(kept, default=0.0) <= 40.0
    return {
        "miss": 0.0 if ok else (0.5 if fewer else 1.0),
        "design": design,
        "dof": int(rec.evaluation.dof),
        "ok": bool(ok),
        "coar": float(rec.evaluation.coar),
        "steps": int(rec.evaluation.steps),
        "score": float(ranked[0].score),
    }


# --------------------------------------------------------------------------- parameter spaces


@dataclass(frozen=True)
class Param:
    """One fitted parameter: a float range, or a choice."""

    name: str
    low: float = 0.0
    high: float = 1.0
    choices: tuple[Any, ...] = ()
    doc: str = ""

    def suggest(self, trial: Any) -> Any:
        """Ask an Optuna trial for this parameter."""
        if self.choices:
            return trial.suggest_categorical(self.name, list(self.choices))
        return trial.suggest_float(self.name, self.low, self.high)


ANGLES = (-90.0, -45.0, 0.0, 45.0, 90.0)
SPEEDS = (0.0625, 0.125, 0.25, 0.5)
"""unibody's joint-speed limits, rad per step: powers of two, so that ``ArmBox-v0``'s action
scaling stays exact and its baseline policy reproduces ``evaluate_design`` bit for bit.
example1's limit is continuous (0.09-0.25): there it is a knife edge (at 0.125 the fitted
start is singular, at 0.25 the search tests 9,882 designs), so example1_fitted gives that up.
"""

EXAMPLE1_SPACE: tuple[Param, ...] = (
    Param("width", 225.0, 275.0, doc="box width, cm (250 in example1)"),
    Param("height", 180.0, 220.0, doc="box height, cm (200)"),
    Param("gap", 75.0, 125.0, doc="opening height, cm (110)"),
    Param("pole_depth", 10.0, 40.0, doc="opening pole inside the gap, cm (25)"),
    Param("ledge_y", 95.0, 125.0, doc="ledge height, cm (110)"),
    Param("ledge_depth", 35.0, 65.0, doc="ledge depth, cm (50)"),
    Param("shelf", 3.0, 12.0, doc="ledge thickness, cm (6)"),
    Param("pole_x", 80.0, 140.0, doc="floor pole x, cm (110)"),
    Param("pole_y", 80.0, 140.0, doc="floor pole y, cm (110)"),
    Param("thickness", 18.0, 40.0, doc="field thickness t_j, cm (30)"),
    Param("strength", 0.2, 0.9, doc="field strength V_j (0.5)"),
    Param("exponent", 1.0, 3.0, doc="field exponent E (2)"),
    Param("angle_opening", choices=ANGLES, doc="opening's repelling angle, deg (90)"),
    Param("angle_floor", choices=ANGLES, doc="floor's repelling angle, deg (90)"),
    Param("angle_right", choices=ANGLES, doc="right wall's repelling angle, deg (90)"),
    Param("d_abort", 2.5, 6.0, doc="crash distance d_ABORT, cm (4)"),
    Param("max_joint_speed", 0.09, 0.25, doc="singular above this, rad/step (0.125)"),
    Param("link_crossing", choices=("crash", "minor_hit"), doc="a link across a wall (crash)"),
    *(Param(f"dtheta{i}", -12.0, 12.0, doc=f"start angle {i + 1} offset, deg") for i in range(5)),
)
"""example1's free parameters (defaults of the shipped scene in the docs)."""

UNIBODY_SPACE: tuple[Param, ...] = (
    Param("sill", 20.0, 40.0, doc="door sill height, cm (30)"),
    Param("rail", 120.0, 140.0, doc="door top (roof rail) height, cm (130)"),
    Param("pole_depth", 10.0, 40.0, doc="door pole inside the gap, cm (25)"),
    Param("attr_x", 10.0, 50.0, doc="unfolding attractor x, cm (25)"),
    Param("attr_y", 30.0, 70.0, doc="unfolding attractor y, cm (40)"),
    Param("pole_x", 110.0, 190.0, doc="floor pole x, cm (150)"),
    Param("pole_y", 60.0, 110.0, doc="floor pole y, cm (80)"),
    Param("thickness", 20.0, 30.0, doc="field thickness t_j, cm (25)"),
    Param("strength", 0.2, 0.45, doc="field strength V_j (0.3)"),
    Param("exponent", 1.5, 2.5, doc="field exponent E (2)"),
    Param("angle_door", choices=ANGLES, doc="door's repelling angle, deg (90)"),
    Param("angle_floor", choices=ANGLES, doc="floor and firewall's angle, deg (90)"),
    Param("d_abort", 2.5, 4.0, doc="crash distance d_ABORT, cm (3)"),
    Param("max_joint_speed", choices=SPEEDS, doc="singular above this, rad/step (0.25)"),
    Param("link_crossing", choices=("crash", "minor_hit"), doc="a link across a wall (crash)"),
    *(Param(f"dtheta{i}", -4.0, 4.0, doc=f"start angle {i + 1} offset, deg") for i in range(5)),
)
"""unibody's free parameters (its folded start fails beyond a few degrees' change)."""


def _prim(scene: Scene, name: str, field: dict[str, float] | None = None, **spec: Any) -> Any:
    """The primitive called ``name`` with its spec (and field) entries replaced."""
    p = next(q for q in scene.primitives if q.name == name)
    new = dict(p.spec)
    new.update(
        {k: (np.asarray(v, float) if isinstance(v, list | tuple) else v) for k, v in spec.items()}
    )
    f = dataclasses.replace(p.field, **(field or {}))
    return dataclasses.replace(p, spec=tuple(new.items()), field=f)


def _angles(base: Scene, p: Mapping[str, Any]) -> np.ndarray:
    return base.initial_angles + np.radians([p.get(f"dtheta{i}", 0.0) for i in range(5)])


def _field_values(p: Mapping[str, Any]) -> dict[str, float]:
    """The fitted field settings every primitive starts from (cm, dimensionless)."""
    return {k: float(p[k]) for k in ("thickness", "strength", "exponent")}


def _shared_changes(s: Scene, p: Mapping[str, Any]) -> dict[str, Any]:
    """The :meth:`Scene.replace` changes both fits make (start pose, limits, default fields)."""
    return {
        "initial_angles": _angles(s, p),
        "d_abort": float(p["d_abort"]),
        "max_joint_speed": float(p["max_joint_speed"]),
        "link_crossing": str(p["link_crossing"]),
        "fields": dataclasses.replace(s.fields, **_field_values(p)),
    }


def build_example1(p: Mapping[str, Any], base: Scene | None = None) -> Scene:
    """example1 with the parameters ``p`` (:data:`EXAMPLE1_SPACE`) applied.

    The gap stays centred on the left wall and the base level with it; the target path keeps
    its offsets from the walls it follows (12 cm below the ceiling, 15 cm from the right wall,
    13 cm from the ledge's faces, 10-12 cm beyond its tip).
    """
    s = base or load_scene("example1")
    w, h = float(p["width"]), float(p["height"])
    yc, g = h / 2.0, float(p["gap"])
    stub = yc - g / 2.0  # the stubs close the left wall to the floor and the ceiling
    ly, ld, th = float(p["ledge_y"]), float(p["ledge_depth"]), float(p["shelf"])
    fld = _field_values(p)
    prims = (
        _prim(
            s,
            "left wall opening",
            {**fld, "angle_deg": float(p["angle_opening"])},
            **{"from": [0.0, yc - g / 2], "to": [0.0, yc + g / 2]},
            stub=stub,
            pole_depth=float(p["pole_depth"]),
        ),
        _prim(
            s,
            "floor",
            {**fld, "angle_deg": float(p["angle_floor"])},
            to=[w, 0.0],
            pole=[float(p["pole_x"]), float(p["pole_y"])],
        ),
        _prim(
            s,
            "right wall",
            {**fld, "angle_deg": float(p["angle_right"])},
            **{"from": [w, 0.0], "to": [w, h]},
        ),
        _prim(s, "ceiling", fld, **{"from": [w, h], "to": [0.0, h]}),
        _prim(s, "ledge", fld, at=[w, ly], depth=ld, shelf_thickness=th),
    )
    up, down, tip = ly + th / 2 + 13.0, ly - th / 2 - 13.0, w - ld
    path = np.array(
        [
            [60.0 * w / 250, h - 12],
            [w - 15, h - 12],
            [w - 15, up],
            [tip - 10, up],
            [tip - 12, ly],
            [tip - 10, down],
            [w - 15, down],
        ]
    )
    x0, y0 = tip - 50.0, min(down - 14.0, ly - 30.0)
    region = np.array(
        [[x0, y0], [w, y0], [w, h], [40.0 * w / 250, h], [40.0 * w / 250, h - 30], [x0, h - 30]]
    )
    target = dataclasses.replace(s.target, path=path, region=region)
    return s.replace(
        name="example1_fitted",
        description="example1 with its free parameters fitted to the paper's Example 1 counts "
        "(experiments/fit_paper.py).",
        primitives=prims,
        target=target,
        base=np.array([-110.0, yc]),
        **_shared_changes(s, p),
    )


def build_unibody(p: Mapping[str, Any], base: Scene | None = None) -> Scene:
    """Unibody with the parameters ``p`` (:data:`UNIBODY_SPACE`) applied (the body unchanged).

    The door's stubs reach the floor and the roof: the lower stub is the sill's height; a
    single stub length serves both, so the upper wall is as long as the sill is high (the
    shipped scene has both 30 cm).
    """
    s = base or load_scene("unibody")
    sill, rail = float(p["sill"]), float(p["rail"])
    stub = min(sill, 160.0 - rail)
    fld = _field_values(p)
    prims = (
        _prim(
            s,
            "door opening",
            {**fld, "angle_deg": float(p["angle_door"])},
            **{"from": [0.0, sill], "to": [0.0, rail]},
            stub=stub,
            pole_depth=float(p["pole_depth"]),
        ),
        _prim(s, "unfold", fld, pole=[float(p["attr_x"]), float(p["attr_y"])]),
        _prim(
            s,
            "floor and firewall",
            {**fld, "angle_deg": float(p["angle_floor"])},
            pole=[float(p["pole_x"]), float(p["pole_y"])],
        ),
        _prim(s, "windshield and roof", fld),
    )
    return s.replace(
        name="unibody_fitted",
        description="unibody with its free parameters fitted to the paper's Example 2 counts "
        "(experiments/fit_paper.py).",
        primitives=prims,
        base=np.array([-100.0, (sill + rail) / 2.0 - 10.0]),
        **_shared_changes(s, p),
    )


WARM_STARTS: dict[str, tuple[dict[str, Any], ...]] = {
    "example1": (
        {  # the first fit's best (trial 424 of 650, plain objective), rounded; stubs closed
            "width": 272.85, "height": 204.22, "gap": 109.71, "pole_depth": 10.33,
            "ledge_y": 111.99, "ledge_depth": 47.61, "shelf": 4.28, "pole_x": 109.9,
            "pole_y": 107.53, "thickness": 21.39, "strength": 0.769, "exponent": 1.797,
            "angle_opening": 0.0, "angle_floor": -90.0, "angle_right": 90.0,
            "d_abort": 4.089, "max_joint_speed": 0.13, "link_crossing": "minor_hit",
            "dtheta0": -6.51, "dtheta1": 1.05, "dtheta2": 3.18, "dtheta3": 6.59,
            "dtheta4": -2.02,
        },
    ),
}  # fmt: skip
"""Trials asked after the shipped scene's values, before the sampler's own."""


def defaults(space: tuple[Param, ...], scene: str) -> dict[str, Any]:
    """The shipped scene's values of a space's parameters (the fit's first trial)."""
    if scene == "example1":
        d: dict[str, Any] = {
            "width": 250.0,
            "height": 200.0,
            "gap": 110.0,
            "pole_depth": 25.0,
            "ledge_y": 110.0,
            "ledge_depth": 50.0,
            "shelf": 6.0,
            "pole_x": 110.0,
            "pole_y": 110.0,
            "thickness": 30.0,
            "strength": 0.5,
            "exponent": 2.0,
            "angle_opening": 90.0,
            "angle_floor": 90.0,
            "angle_right": 90.0,
            "d_abort": 4.0,
            "max_joint_speed": 0.125,
            "link_crossing": "crash",
        }
    else:
        d = {
            "sill": 30.0,
            "rail": 130.0,
            "pole_depth": 25.0,
            "attr_x": 25.0,
            "attr_y": 40.0,
            "pole_x": 150.0,
            "pole_y": 80.0,
            "thickness": 25.0,
            "strength": 0.3,
            "exponent": 2.0,
            "angle_door": 90.0,
            "angle_floor": 90.0,
            "d_abort": 3.0,
            "max_joint_speed": 0.25,
            "link_crossing": "crash",
        }
    d.update({f"dtheta{i}": 0.0 for i in range(5)})
    assert set(d) == {q.name for q in space}
    return d


# --------------------------------------------------------------------------- one trial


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


# --------------------------------------------------------------------------- the fit


def fit(
    problem: Problem,
    trials: int,
    storage: str,
    seed: int = 0,
    budget: int | None = None,
    progress: bool = True,
) -> Any:
    """Run (or resume) the Optuna study of ``problem`` until it holds ``trials`` trials.

    Trial k is sampled by a TPE sampler seeded ``seed + k`` from the stored history, so a
    resumed fit asks exactly what an uninterrupted one would. The first trial is the shipped
    scene's values.

    Returns:
        The study.
    """
    import warnings

    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)
    study = optuna.create_study(
        study_name=problem.name,
        storage=optuna.storages.RDBStorage(storage),
        direction="minimize",
        load_if_exists=True,
    )
    done = len(study.trials)
    if done == 0:
        study.enqueue_trial(defaults(problem.space, problem.scene))
        for start in WARM_STARTS.get(problem.name, ()):
            study.enqueue_trial(start)
    bar = None
    if progress and trials > done:
        from tqdm.auto import tqdm

        bar = tqdm(total=trials, initial=done, desc=f"fit {problem.name}", unit="trial")
    for k in range(done, trials):
        study.sampler = optuna.samplers.TPESampler(
            seed=seed + k, n_startup_trials=20, multivariate=True
        )
        trial = study.ask()
        params = {q.name: q.suggest(trial) for q in problem.space}
        value, counts = problem.score(params, budget)
        trial.set_user_attr("counts", counts)
        study.tell(trial, value)
        if bar is not None:
            bar.set_postfix(best=f"{study.best_value:.3f}", last=f"{value:.3f}")
            bar.update(1)
    if bar is not None:
        bar.close()
    return study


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


def within_target(counts: Mapping[str, Any], paper: Mapping[str, int]) -> int:
    """How many of the paper's counts ``counts`` matches within :data:`TARGET`."""
    return sum(factor(counts[k], v) <= TARGET for k, v in paper.items())


def best_loadable(problem: Problem, study: Any) -> Any:
    """The trial to ship: the most counts within :data:`TARGET`, then the lowest objective.

    Among the finished trials whose initial design succeeds and whose scene loads from its file.
    """
    done = [
        t
        for t in study.trials
        if t.value is not None and t.value < FAILED and t.user_attrs["counts"].get("initial_ok")
    ]
    done.sort(key=lambda t: (-within_target(t.user_attrs["counts"], problem.paper), t.value))
    return next(t for t in done if loads(problem.build(t.params)))


CONTRACTED_DEG = (180.0, -180.0, 180.0, -180.0)
"""Fig. 14's fully contracted start: every link folded back onto the previous one (deg)."""


def contracted_start(
    speeds: tuple[float, ...] = (0.125, 0.25, 0.5, 1.0),
    directions: tuple[float, ...] = tuple(float(a) for a in range(-180, 180, 30)),
) -> list[dict[str, Any]]:
    """Fig. 14: the fully contracted start in example1 (fields unchanged) per joint-speed limit.

    The first joint points in each of ``directions`` (deg); the other joints fold by 180 deg.
    ``max_joint_speed`` (rad per step) is the one setting changed: above it a commanded joint
    speed is "singular", and a straight-folded arm's Jacobian has rank 1.
    """
    from armbox_gym.sim.evaluation import evaluate_design

    base = load_scene("example1")
    rows = []
    for speed in speeds:
        for th1 in directions:
            angles = np.radians([th1, *CONTRACTED_DEG])
            scene = base.replace(initial_angles=angles, max_joint_speed=speed)
            ev = evaluate_design(scene, scene.initial_design)
            rows.append(
                {
                    "max_joint_speed": speed,
                    "theta1_deg": th1,
                    "outcome": ev.outcome.value,
                    "steps": int(ev.steps),
                    "coar": None if not math.isfinite(ev.coar) else float(ev.coar),
                }
            )
    return rows


def contracted_setup(
    directions: tuple[float, ...] = (-60.0, 0.0, 60.0), budget: int = 300
) -> list[dict[str, Any]]:
    """Fig. 14 by ``armbox setup``: the contracted start kept, fields and route searched.

    example1's joint-speed limit (0.125 rad per step) stays; :func:`agents.setup.setup_scene`
    searches the fields (per primitive) and the route (the scene's poles or a planned one) for
    ``budget`` trials with the pose kept (``--keep-pose``).
    """
    from agents.setup import SetupSettings, setup_scene

    base = load_scene("example1")
    rows = []
    for th1 in directions:
        scene = base.replace(initial_angles=np.radians([th1, *CONTRACTED_DEG]))
        result = setup_scene(scene, settings=SetupSettings(budget=budget, pose="scene"))
        steps = sorted({t.steps for t in result.trials if t.outcome is not None})
        rows.append(
            {
                "theta1_deg": th1,
                "solved": result.solved,
                "outcomes": result.outcome_counts(),
                "steps": steps,
                "best_message": result.best_trial.message,
            }
        )
    return rows


def fig14_section(rows: list[dict[str, Any]], setup: list[dict[str, Any]] | None = None) -> str:
    """Markdown: the contracted start's outcomes by joint-speed limit, and the set-up's."""
    table = []
    for speed in sorted({r["max_joint_speed"] for r in rows}):
        these = [r for r in rows if r["max_joint_speed"] == speed]
        ok = [r for r in these if r["outcome"] == "success"]
        where = ", ".join(f"{r['theta1_deg']:g} (COAR02 {r['coar']:.2f})" for r in ok) or "-"
        worst = {r["outcome"] for r in these if r["outcome"] != "success"}
        table.append([f"{speed:g}", f"{len(ok)} of {len(these)}", where, ", ".join(sorted(worst))])
    return (
        "## Fig. 14: the fully contracted start\n\n"
        "`example1`'s design (100, 110, 75, 60, 50) cm with every link folded back onto the "
        "previous one (relative angles θ1, 180, -180, 180, -180 deg), its fields, poles and "
        "task unchanged; only the joint-speed limit `max_joint_speed` (rad per step, above "
        'which a commanded joint speed is "singular") varies. A probe of 150 Optuna TPE '
        "trials over the fields (strength, thickness, exponent), the limit and θ1 found the "
        "limit the setting that matters; this sweep shows it:\n\n"
        + markdown_table(
            ["max_joint_speed", "successes", "θ1 (deg) that succeed", "other outcomes"], table
        )
        + "\nAt example1's 0.125 rad per step every direction is singular (at step 7 or "
        "earlier). At the library's default 0.25 the contracted arm pointing 60 deg up or "
        "down reaches the goal and completes the task, at COAR02 0.53-0.60 against the "
        "calibrated start's 0.36: the paper's \"managed to reach the goal (but not with a "
        'desirable trajectory)".' + _setup_paragraph(setup or [])
    )


def _setup_paragraph(setup: list[dict[str, Any]]) -> str:
    if not setup:
        return ""
    parts = []
    for r in setup:
        outcomes = ", ".join(f"{n} {o}" for o, n in sorted(r["outcomes"].items()))
        at = ", ".join(str(k) for k in r["steps"])
        parts.append(f"θ1 = {r['theta1_deg']:g} deg: {outcomes} (at step {at})")
    trials = sum(sum(r["outcomes"].values()) for r in setup)
    solved = sum(r["solved"] for r in setup)
    return (
        "\n\n`armbox setup` with the contracted pose kept (`--keep-pose`) at example1's 0.125 "
        f"rad per step, searching fields per primitive and the route, {trials} trials in all, "
        f"solved {solved} of {len(setup)} directions: "
        + "; ".join(parts)
        + f". Best trial's message: {setup[0]['best_message']}. No field setting helps: "
        "every trial of a direction, whatever its fields and route, ends singular at the same "
        "step, in the first steps of the approach, because the straight-folded arm's Jacobian "
        "has rank 1 and its pseudo-inverse (eq. 5) commands joint speeds above the limit. "
        "Only the limit decides, as the sweep above shows."
    )


def coupling_note(name: str, study: Any) -> str:
    """Markdown: what the trials measured about the counts the fit could not move apart."""
    done = [t.user_attrs["counts"] for t in study.trials if "tested" in t.user_attrs["counts"]]
    if name == "example1":
        conv = [c for c in done if c["stop_reason"] == "converged" and c["tested"] >= 1000]
        ratios = [c["tested"] / (c["new_successes"] + 1 + c["minor_hits"]) for c in conv]
        top = max(ratios, default=float("nan"))
        kind = sum(1 for c in done if c.get("winner", {}).get("ok"))
        paper_expanded = 1 + PAPER_EXAMPLE1["new_successes"] + PAPER_EXAMPLE1["minor_hits"]
        bound = max_tested(paper_expanded)
        return (
            "### What the fit could not move apart\n\n"
            "Every success and minor hit is expanded into its 20 two-link moves, and the "
            "search stops at the first generation without a success, so the designs tested "
            "are tied to the designs expanded. Of a design's 20 moves, one gives back its "
            "parent and 6 give designs its parent's moves gave already (+10 cm on link i and "
            "-10 cm on link j through a third link), so a design expanded after the first adds "
            "at most 13 new designs (`tests/test_search.py` checks the bound, and that it is "
            f"reached). The paper expanded {paper_expanded} designs (31 successes, 174 minor "
            "hits and the initial design), so the search as the paper describes it can test at "
            f"most 1 + 20 + 13 x {paper_expanded - 1} = {bound:,} designs, not 3,326: no scene "
            f"matches all five counts. Over the {len(conv)} trials that converged after at "
            f"least 1,000 designs, at most {top:.1f} designs were tested per expanded design "
            "(13 would be a chain of designs, each in open space): our successes and minor hits "
            "lie in compact clusters whose moves overlap. So designs tested within 1.5x of "
            "3,326 needs far more expanded designs than the paper's 206, and the fit trades too "
            "few designs tested against too many successes. "
            f"{kind} of {len(done)} trials chose a design of the paper's kind (4 DOF, every "
            "kept link within 40 cm of the initial design); in the others the chosen 4-DOF "
            "or 5-DOF design has a link moved further, or no 4-DOF design succeeds."
        )
    reduced = sum(1 for c in done if c["reduced_dof_reduced"] > 0)
    whole = [c for c in done if c.get("initial_ok") and c["stop_reason"] != "budget"]
    per_success = min(
        (c["tested"] / c["new_successes"] for c in whole if c["new_successes"] > 100),
        default=float("nan"),
    )
    paper = PAPER_UNIBODY["tested"] / PAPER_UNIBODY["new_successes"]
    inside, outside = ball_sizes(5, 5)
    return (
        "### What the fit could not move apart\n\n"
        f"The reduced search on link 4 found a four-DOF design in {reduced} of {len(done)} "
        "trials: it moves 10 cm out of link 4 per generation and stops at the first "
        "generation without a success, and with link 4 at 10-20 cm joints 4 and 5 (both "
        "obstacle-avoidance points, both repelled) sit close together and crash; with none of "
        "those succeeding the search never reaches link 4 = 0 cm, although the full search "
        "finds such designs. The paper's search tested "
        f"{paper:.2f} designs per new success; over the {len(whole)} trials whose whole "
        "search succeeded from the initial design (more than 100 new successes), the fewest "
        f"was {per_success:.2f}. A search tests every move of every success, so that ratio is "
        "1 plus the untested neighbours of the success region per success: even a ball of "
        f"{inside:,} designs (all within 5 two-link moves of one design) has {outside:,} "
        f"neighbours outside it, {(inside + outside) / inside:.2f} designs tested per "
        "success. The paper's ratio needs a success region more compact than a ball of its "
        "size, cut off by the zero-length bound (links 4 and 5 are 4-5 moves from 0 cm), or "
        "a search that counted its designs otherwise."
    )


def ball_sizes(links: int, radius: int) -> tuple[int, int]:
    """The designs within ``radius`` two-link moves of one design, and those one move further.

    In the lattice of ``links`` link lengths with their sum fixed, a move adds a step to one
    link and takes it from another, so the distance between two designs is the sum of the
    positive differences (in steps). Counted in open space (no zero-length bound).

    >>> ball_sizes(5, 1)  # a design and its 20 moves; 110 designs two moves away
    (21, 110)
    """
    import itertools

    def within(r: int) -> int:
        return sum(
            1
            for x in itertools.product(range(-r, r + 1), repeat=links - 1)
            if sum(v for v in (*x, -sum(x)) if v > 0) <= r
        )

    inside = within(radius)
    return inside, within(radius + 1) - inside


def _fmt(v: Any, capped: bool = False) -> str:
    text = f"{v:,}" if isinstance(v, int) else str(v)
    return f">= {text} (guard)" if capped else text


def report_rows(
    counts: Mapping[str, Any], paper: Mapping[str, int], original: Mapping[str, Any]
) -> list[list[Any]]:
    """Rows: count, fitted, paper, relative error, within 1.5x, original scene."""
    rows = []
    for k, v in paper.items():
        ratio = factor(counts[k], v)
        rows.append(
            [
                k,
                _fmt(counts[k], k == "tested" and counts["stop_reason"] == "budget"),
                _fmt(v),
                f"{relative_error(counts[k], v):+.0%}",
                "yes" if ratio <= TARGET else "no",
                _fmt(original.get(k, "-"), k == "tested" and original["stop_reason"] == "budget"),
            ]
        )
    return rows


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = experiment_parser(NAME, __doc__)
    parser.add_argument(
        "--trials", type=int, default=None, help=f"trials per fit, in total (default {TRIALS})"
    )
    parser.add_argument("--which", choices=("example1", "unibody", "both"), default="both")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--ship",
        action="store_true",
        help="also copy the best scenes into armbox_gym/scene/shipped/ (*_fitted.toml)",
    )
    args = parser.parse_args(argv)
    out = Output.from_args(NAME, args)
    budget = 60 if args.quick else None
    names = ("example1", "unibody") if args.which == "both" else (args.which,)
    trials = {n: 3 if args.quick else (args.trials or TRIALS[n]) for n in names}
    out.save_config(
        {
            "trials": trials,
            "which": list(names),
            "budget": budget,
            "kind_penalty": KIND_PENALTY,
            "budget_factor": BUDGET_FACTOR,
        },
        seeds=[args.seed],
        argv=argv,
        paper={"example1": PAPER_EXAMPLE1, "unibody": PAPER_UNIBODY},
    )
    storage = f"sqlite:///{out.path('fit.sqlite')}"
    summary: dict[str, Any] = {}
    sections = [
        "The free parameters of `example1` and `unibody` (geometry the paper does not give, "
        "field settings, poles, start pose) fitted with Optuna TPE so that the full heuristic "
        "search reproduces the paper's counts (Examples 1 and 2). Objective: over the paper's "
        f"counts, {BAND_WEIGHT:g} x the squared amount by which |log((ours+1)/(paper+1))| "
        f"exceeds log({BAND:g}), plus {PLAIN_WEIGHT:g} x the plain squared log-ratios, plus "
        f"{KIND_PENALTY} if Example 1's chosen design is not 4-DOF with every kept link within "
        "40 cm of the initial design (half as much if it is 4-DOF but moves a link further), "
        f"and {KIND_PENALTY} if the initial design does not succeed. Each "
        f"search is guarded by a budget of {BUDGET_FACTOR} x the paper's designs tested "
        f"({UNIBODY_BUDGET_FACTOR} x in unibody). "
        "Target: every count within a factor of 1.5."
    ]
    for name in names:
        problem = PROBLEMS[name]
        study = fit(problem, trials[name], storage, args.seed, budget)
        best = best_loadable(problem, study)
        counts = best.user_attrs["counts"]
        original = study.trials[0].user_attrs["counts"]
        summary[name] = {
            "value": best.value,
            "trial": best.number,
            "params": best.params,
            "counts": counts,
            "original": original,
            "trials": len(study.trials),
        }
        scene = problem.build(best.params)
        if not args.quick:
            from armbox_gym.scene.toml_io import write_scene

            header = (
                f"# {name} fitted to the paper's counts by experiments/fit_paper.py "
                f"(trial {best.number}, objective {best.value:.3f}).\n"
                f"# Parameters: {json.dumps(best.params)}\n\n"
            )
            write_scene(scene, out.path(f"{name}_fitted.toml"), header=header)
            if args.ship:
                write_scene(scene, SCENE_DIR / f"{name}_fitted.toml", header=header)
        picture = _draw(scene, out, name)
        rows = report_rows(counts, problem.paper, original)
        part = [
            f"## {name}_fitted\n\nBest of {len(study.trials)} trials: trial "
            f"{best.number}, {within_target(counts, problem.paper)} of {len(problem.paper)} "
            f"counts within {TARGET:g}x (the most of any trial), objective {best.value:.3f} "
            f"among those (the original scene: {study.trials[0].value:.3f}).\n\n"
            + markdown_table(
                ["count", "fitted", "paper", "relative error", "within 1.5x", f"{name} (original)"],
                rows,
            )
        ]
        if "winner" in counts:
            w = counts["winner"]
            part.append(
                f"Chosen design (eq. 25, all k = 1): {w['design']} cm, {w['dof']} DOF, "
                f"COAR02 {w['coar']:.2f}, S02 {w['steps']}; of the paper's kind: "
                f"{'yes' if w['ok'] else 'no'} (the paper: design 22, "
                "(100, 130, 105, 0, 60) cm, 4 DOF, COAR02 0.17, S02 116)."
            )
        part.append(
            "Parameters:\n\n"
            + markdown_table(
                ["parameter", "fitted", "meaning"],
                [[q.name, best.params[q.name], q.doc] for q in problem.space],
            )
        )
        if counts["stop_reason"] == "budget" and not args.quick:
            free = problem.measure(scene, UNGUARDED)
            summary[name]["unguarded"] = free
            part.append(
                "The fit's searches stopped at the budget guard; run to its own stop, the same "
                "scene gives: "
                + ", ".join(f"{k} {_fmt(free[k])}" for k in problem.paper)
                + f" ({free['stop_reason']}). The fit matched the counts of a search cut off at "
                "the guard, not those of a whole search."
            )
        if picture:
            part.append(f"![{name}_fitted]({picture})")
        part.append(coupling_note(name, study))
        sections += part
    if not args.quick:
        fig14 = contracted_start()
        setup = contracted_setup()
        summary["fig14"] = fig14
        summary["fig14_setup"] = setup
        sections.append(fig14_section(fig14, setup))
    out.write_json("best_params.json", summary)
    out.write_report("Scenes fitted to the paper's Examples 1 and 2", sections)
    return summary


def _draw(scene: Scene, out: Output, name: str) -> str | None:
    try:
        from armbox_gym.render import draw_evaluation
        from armbox_gym.sim.evaluation import evaluate_design
    except ImportError:
        return None
    from experiments.common import compact_png

    ev = evaluate_design(scene, scene.initial_design, record=True)
    path = out.path(f"{name}_fitted.png")
    draw_evaluation(scene, ev, path)
    compact_png(path)
    return path.name


if __name__ == "__main__":
    main()
