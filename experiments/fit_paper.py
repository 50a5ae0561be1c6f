"""Fit the free parameters of example1 and unibody to the paper's Example 1 and 2 counts.

The paper does not publish its enclosures' exact geometry, field settings or start poses
(sections 3-4, 6.1-6.2), only what its searches gave. This script makes those free parameters
variables (:data:`EXAMPLE1_SPACE`, :data:`UNIBODY_SPACE`) and fits them with Optuna's TPE
sampler so that the full heuristic search (section 4: 10 cm moves, two links at a time, links
may reach 0 cm) reproduces the paper's counts. Each trial is one or two whole searches on the
compiled evaluator.

Objective (:func:`objective_value`): the sum over the paper's counts of the squared log-ratio
``log((ours + 1) / (paper + 1))**2`` (zero exactly at the paper's counts), plus
:data:`KIND_PENALTY` when the chosen design (eq. 25, all k = 1) is not of the paper's kind.
A scene the parameters cannot build scores :data:`FAILED`.

Example 1's winner kind (Table 1, designs 22, 25, 28): a 4-DOF design whose remaining links
are each within 40 cm of the initial design's (the removed link, 60 cm at the start, is the
only one further away: Table 1's largest change in any kept link is 30-50 cm; the issue's "40
cm per link" holds for every kept link of the 4-DOF designs).

Writes ``experiments/results/fit_paper/``: ``results.md`` (every figure beside the paper's with
the relative error), ``config.json``, ``best_params.json``, a picture of each fitted scene, and
the resumable Optuna store ``fit.sqlite`` (git-ignored). ``--ship`` also writes the best scenes
to ``armbox_gym/scene/shipped/{example1,unibody}_fitted.toml``.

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
KIND_PENALTY = 2.0
"""Added to the objective when the chosen design is not of the paper's kind."""
FAILED = 1.0e3
"""The objective of a trial whose scene cannot be built."""
BUDGET_FACTOR = 3
"""Each search is guarded by a budget of this many times the paper's designs tested."""

PAPER_EXAMPLE1 = dict(SEARCHES["example1"].paper)
PAPER_UNIBODY = {
    "tested": 3123,
    "new_successes": 2189,
    "dof_reduced": 104,
    "reduced_dof_reduced": 15,
}
"""The paper's counts, section 6.2 ("reduced_dof_reduced": the reduced search on link 4)."""


# --------------------------------------------------------------------------- the objective


def log_error(ours: float, paper: float) -> float:
    """The squared log-ratio ``log((ours + 1) / (paper + 1))**2``; 0 exactly at the paper's."""
    return math.log((ours + 1.0) / (paper + 1.0)) ** 2


def objective_value(
    ours: Mapping[str, float], paper: Mapping[str, float], kind_ok: bool = True
) -> float:
    """Sum of squared log-ratios over the paper's counts, plus the winner-kind penalty.

    >>> objective_value({"tested": 3326}, {"tested": 3326})
    0.0
    """
    total = sum(log_error(float(ours[k]), float(v)) for k, v in paper.items())
    return total + (0.0 if kind_ok else KIND_PENALTY)


def relative_error(ours: float, paper: float) -> float:
    """(ours - paper) / paper."""
    return (ours - paper) / paper


def winner_kind(result: SearchResult, initial: tuple[float, ...]) -> dict[str, Any]:
    """The chosen design (eq. 25, all k = 1) and whether it is of the paper's Example 1 kind.

    The kind: 4 DOF, every kept link within 40 cm of the initial design's.
    """
    ranked = result.ranked(top=1)
    if not ranked:
        return {"design": None, "dof": None, "ok": False, "coar": None, "steps": None}
    rec = ranked[0].record
    design = tuple(float(x) for x in rec.design)
    kept = [abs(a - b) for a, b in zip(design, initial, strict=False) if a > 0]
    ok = rec.evaluation.dof == len(initial) - 1 and max(kept, default=0.0) <= 40.0
    return {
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

EXAMPLE1_SPACE: tuple[Param, ...] = (
    Param("width", 225.0, 275.0, doc="box width, cm (250 in example1)"),
    Param("height", 180.0, 220.0, doc="box height, cm (200)"),
    Param("gap", 75.0, 125.0, doc="opening height, cm (110)"),
    Param("stub_frac", 0.6, 1.0, doc="stub length / distance from gap to floor or ceiling"),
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
    Param("max_joint_speed", 0.09, 0.25, doc="singular above this, rad/step (0.25)"),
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


def build_example1(p: Mapping[str, Any], base: Scene | None = None) -> Scene:
    """example1 with the parameters ``p`` (:data:`EXAMPLE1_SPACE`) applied.

    The gap stays centred on the left wall and the base level with it; the target path keeps
    its offsets from the walls it follows (12 cm below the ceiling, 15 cm from the right wall,
    13 cm from the ledge's faces, 10-12 cm beyond its tip).
    """
    s = base or load_scene("example1")
    w, h = float(p["width"]), float(p["height"])
    yc, g = h / 2.0, float(p["gap"])
    stub = float(p["stub_frac"]) * (yc - g / 2.0)
    ly, ld, th = float(p["ledge_y"]), float(p["ledge_depth"]), float(p["shelf"])
    fld = {
        "thickness": float(p["thickness"]),
        "strength": float(p["strength"]),
        "exponent": float(p["exponent"]),
    }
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
        primitives=prims,
        target=target,
        base=np.array([-110.0, yc]),
        initial_angles=_angles(s, p),
        d_abort=float(p["d_abort"]),
        max_joint_speed=float(p["max_joint_speed"]),
        link_crossing=str(p["link_crossing"]),
        fields=dataclasses.replace(s.fields, **fld),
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
    fld = {
        "thickness": float(p["thickness"]),
        "strength": float(p["strength"]),
        "exponent": float(p["exponent"]),
    }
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
        primitives=prims,
        base=np.array([-100.0, (sill + rail) / 2.0 - 10.0]),
        initial_angles=_angles(s, p),
        d_abort=float(p["d_abort"]),
        max_joint_speed=float(p["max_joint_speed"]),
        link_crossing=str(p["link_crossing"]),
        fields=dataclasses.replace(s.fields, **fld),
    )


def defaults(space: tuple[Param, ...], scene: str) -> dict[str, Any]:
    """The shipped scene's values of a space's parameters (the fit's first trial)."""
    if scene == "example1":
        d: dict[str, Any] = {
            "width": 250.0,
            "height": 200.0,
            "gap": 110.0,
            "stub_frac": 1.0,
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
    counts = {k: summarize(result)[k] for k in (*PAPER_EXAMPLE1, "stop_reason")}
    counts["winner"] = winner_kind(result, tuple(scene.initial_design))
    counts["seconds"] = time.perf_counter() - t
    return counts


def measure_unibody(scene: Scene, budget: int | None = None) -> dict[str, Any]:
    """The paper's Example 2 counts for ``scene``: the full search and the reduced one."""
    t = time.perf_counter()
    budget = budget or BUDGET_FACTOR * PAPER_UNIBODY["tested"]
    full = summarize(_search(scene, budget))
    reduced = summarize(_search(scene, budget, reduce_link=3))
    counts = {k: full[k] for k in ("tested", "new_successes", "dof_reduced", "stop_reason")}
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
        kind_ok = counts["winner"]["ok"] if "winner" in counts else True
        value = objective_value(counts, self.paper, kind_ok)
        if counts["new_successes"] == 0:
            # Rank the failures: the further the initial design got, the better (at most 1).
            from armbox_gym.sim.evaluation import evaluate_design

            ev = evaluate_design(scene, scene.initial_design)
            counts["initial"] = {"outcome": ev.outcome.value, "steps": int(ev.steps)}
            value -= min(ev.steps, scene.max_steps) / scene.max_steps
        return value, counts


PROBLEMS = {
    "example1": Problem(
        "example1", EXAMPLE1_SPACE, build_example1, measure_example1, PAPER_EXAMPLE1
    ),
    "unibody": Problem("unibody", UNIBODY_SPACE, build_unibody, measure_unibody, PAPER_UNIBODY),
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
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(
        study_name=problem.name,
        storage=optuna.storages.RDBStorage(storage),
        direction="minimize",
        load_if_exists=True,
    )
    done = len(study.trials)
    if done == 0:
        study.enqueue_trial(defaults(problem.space, problem.name))
    bar = None
    if progress and trials > done:
        from tqdm.auto import tqdm

        bar = tqdm(total=trials, initial=done, desc=f"fit {problem.name}", unit="trial")
    for k in range(done, trials):
        study.sampler = optuna.samplers.TPESampler(seed=seed + k, n_startup_trials=10)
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


def best_loadable(problem: Problem, study: Any) -> Any:
    """The best finished trial whose scene loads from its file (the one that can ship)."""
    done = sorted((t for t in study.trials if t.value is not None), key=lambda t: t.value)
    return next(t for t in done if t.value < FAILED and loads(problem.build(t.params)))


def _fmt(v: Any) -> str:
    return f"{v:,}" if isinstance(v, int) else str(v)


def report_rows(
    counts: Mapping[str, Any], paper: Mapping[str, int], original: Mapping[str, Any]
) -> list[list[Any]]:
    """Rows: count, fitted, paper, relative error, within 1.5x, original scene."""
    rows = []
    for k, v in paper.items():
        ratio = max((counts[k] + 1) / (v + 1), (v + 1) / (counts[k] + 1))
        rows.append(
            [
                k,
                _fmt(counts[k]),
                _fmt(v),
                f"{relative_error(counts[k], v):+.0%}",
                "yes" if ratio <= 1.5 else "no",
                _fmt(original.get(k, "-")),
            ]
        )
    return rows


def main(argv: list[str] | None = None) -> dict[str, Any]:
    parser = experiment_parser(NAME, __doc__)
    parser.add_argument("--trials", type=int, default=150, help="trials per fit (total)")
    parser.add_argument("--which", choices=("example1", "unibody", "both"), default="both")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--ship",
        action="store_true",
        help="write the best scenes to armbox_gym/scene/shipped/*_fitted.toml",
    )
    args = parser.parse_args(argv)
    out = Output(NAME, args.out, args.quick)
    trials = 3 if args.quick else args.trials
    budget = 60 if args.quick else None
    names = ("example1", "unibody") if args.which == "both" else (args.which,)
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
        "search reproduces the paper's counts (Examples 1 and 2). Objective: sum of "
        "log((ours+1)/(paper+1))^2 over the paper's counts, plus "
        f"{KIND_PENALTY} if Example 1's chosen design is not 4-DOF with every kept link within "
        "40 cm of the initial design. Target: every count within a factor of 1.5."
    ]
    for name in names:
        problem = PROBLEMS[name]
        study = fit(problem, trials, storage, args.seed, budget)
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
        if args.ship and not args.quick:
            from armbox_gym.scene.toml_io import write_scene

            header = (
                f"# {name} fitted to the paper's counts by experiments/fit_paper.py "
                f"(trial {best.number}, objective {best.value:.3f}).\n"
                f"# Parameters: {json.dumps(best.params)}\n\n"
            )
            write_scene(scene, SCENE_DIR / f"{name}_fitted.toml", header=header)
        picture = _draw(scene, out, name)
        rows = report_rows(counts, problem.paper, original)
        part = [
            f"## {name}_fitted\n\nBest of {len(study.trials)} trials: trial "
            f"{best.number}, objective {best.value:.3f} (the original scene: "
            f"{study.trials[0].value:.3f}).\n\n"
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
        if picture:
            part.append(f"![{name}_fitted]({picture})")
        sections += part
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
