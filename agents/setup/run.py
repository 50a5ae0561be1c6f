"""Setting up a new enclosure: :func:`setup_scene` searches the start pose, fields and route.

The paper finds the repelling-field strengths "using repeated trial trajectories" and notes that
they go with the initial orientation (section 3). :func:`setup_scene` automates that, with the
route: trials propose :class:`~agents.setup.space.Setting` s, each is evaluated by the compiled
evaluator (the nominal start and its neighbour poses, then the perturbed starts and the first
generation of two-link permutations for a nominal success) and scored by the shaped objective
of :mod:`agents.setup.objective`, which ranks failures by how far along the test trajectory
they got, so the search climbs toward success, and successes by COAR02 (eq. 26).

Two strategies (:attr:`SetupSettings.strategy`):

* ``"batch"`` (the default): batches of ``batch_size`` trials, proposed by CMA-ES over the mixed
  space with a share of uniform draws (:mod:`agents.setup.propose`), each batch evaluated in one
  compiled call with every trial's fields and poles as per-lane parameters
  (:mod:`agents.setup.batch`; a trial's result equals its one-at-a-time evaluation, bit for
  bit). About 11-19 times the trials per second of the one-at-a-time set-up
  (``python -m experiments.bench_setup``).
* ``"tpe"``: the one-at-a-time set-up, an Optuna study (ask and tell, one trial at a time,
  TPE on even trials and uniform draws on odd ones, a fresh seeded sampler per trial), each
  trial's scene rebuilt and its start poses run in a call of their own.

Determinism and resumption: the proposals depend only on the seed and the scores before them
(``"tpe"``: trial ``k``'s sampler is seeded with ``seed`` and ``k``; ``"batch"``: each trial's
uniform draws with the seed and its number, each CMA-ES run's with the seed and its index).
With ``storage=PATH`` (SQLite) every finished trial is durable before the next is proposed
(``"tpe"``: one trial at a time, as an Optuna trial; ``"batch"``: one batch at a time, the
batch's trials in one user attribute of the study, :data:`BATCH_KEY`). A resumed set-up
proposes again: ``"tpe"`` asks the trial cut short again, with the same seed and history;
``"batch"`` replays the batches from the seed, takes the stored trials (checked to have the
same parameters) and evaluates the rest, so the batch under way when it was interrupted is
evaluated again (resumption at batch granularity). Either way a resumed set-up ends as the
uninterrupted one does.

Units: cm, rad (degrees in the trial parameters).
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import math
import re
import sqlite3
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from importlib import import_module
from pathlib import Path
from typing import Any, Literal

import numpy as np

from agents.permutations import two_link_permutations
from agents.setup.batch import (
    ROBUSTNESS_CHECKS,
    BatchEvaluator,
    no_full_collections,
    trial_attrs,
)
from agents.setup.from_plan import PlanStep, plan_budget, run_plan
from agents.setup.objective import (
    INFEASIBLE,
    SOLVED_BELOW,
    Robustness,
    pose_violations,
    progress,
    target_names,
    trial_score,
)
from agents.setup.propose import AnswerTrial, BatchProposer, trial_rng
from agents.setup.space import (
    FieldMode,
    PoseMode,
    RouteMode,
    SearchSpace,
    SelfAvoidMode,
    Setting,
    coil_angles,
    scene_for,
)
from agents.setup.warmup import warm_up
from agents.store import APPLICATION_ID
from armbox_gym.core.kinematics import forward_kinematics, reduce_design
from armbox_gym.core.types import Design, Evaluation, FloatArray, Outcome
from armbox_gym.scene.model import Scene, SceneError
from armbox_gym.sim.evaluation import evaluate_designs

__all__ = [
    "SetupError",
    "SetupResult",
    "SetupSettings",
    "TrialRecord",
    "link_grazes",
    "setup_scene",
    "switch_points_on",
]


Strategy = Literal["batch", "tpe"]
"""How a set-up proposes settings (:attr:`SetupSettings.strategy`)."""


class SetupError(ValueError):
    """A set-up that cannot start: bad settings, a missing extra, nothing to resume."""


AUTO_POINTS = "midpoints"
"""The obstacle-avoidance points (beyond the paper, the scene key ``avoid_points``) that
``avoid_points="auto"`` switches on: joint 2 and every link's midpoint."""
AUTO_SHARE = 0.25
"""Share of the trial budget or time limit after which ``avoid_points="auto"`` decides."""
AUTO_MIN_TRIALS = 4096
"""Trials before ``"auto"`` decides under a time limit (a budget's share needs no floor)."""
AUTO_GRAZES = 1.0 / 3.0
"""Share of the trials' wall contacts made by a link at which ``"auto"`` switches the points on."""
GRAZE = re.compile(r"link \d+ crosses|mid-link hit")
"""A trial's message when a link (not a joint) crossed or touched a wall."""
AUTO_KEY = "setup avoid_points from"
"""The durable study's user attribute: the trial from which ``"auto"`` switched the points
on (-1: it decided not to), so that a resumed set-up replays the same switch."""


def switch_points_on(trials: Sequence[TrialRecord]) -> bool:
    """``avoid_points="auto"``'s decision: no trial succeeded and links graze the walls.

    A trial that succeeded from its nominal start (robustly or not) shows the scene's points
    already pass (``duct_60``: its first at trial 2,587, solved at 14,347; switched on at
    3,776, none solved in 15,000), so the search keeps them; else :func:`link_grazes`.
    """
    if any(t.outcome == "success" for t in trials):
        return False
    return link_grazes(trials)


def link_grazes(trials: Sequence[TrialRecord]) -> bool:
    """Whether the trials' wall contacts are mostly a link's (not a joint's): the points' cue.

    Of the evaluated, unsolved trials that ended at a wall (a crash, or a completion with
    mid-link hits), at least :data:`AUTO_GRAZES` end with a message :data:`GRAZE` matches (a
    link across a wall, a link touching one): eq. (20) repels only the joints from the third
    on, so those links pass an edge by geometry alone. Self-collisions and singular or stuck
    runs are not wall contacts and do not count.
    """
    walls = [
        t
        for t in trials
        if t.state == "evaluated" and not t.solved and t.outcome in ("crash", "minor_hit")
    ]
    grazes = sum(1 for t in walls if GRAZE.search(t.message or ""))
    return bool(walls) and grazes >= AUTO_GRAZES * len(walls)


@dataclass(frozen=True)
class SetupSettings:
    """The settings of a set-up search.

    Attributes:
        budget: trials (the study's total, a resumed one included); None with a time limit.
        time_limit: stop after this many seconds of this call (s), or None.
        seed: the sampler's and the perturbations' seed.
        fields: how fields are searched (:data:`~agents.setup.space.FieldMode`).
        pose: whether the start pose is searched (:data:`~agents.setup.space.PoseMode`).
        route: the route (:data:`~agents.setup.space.RouteMode`).
        perturbations: perturbed start poses run beside each trial's nominal one.
        perturbation: their Gaussian noise per joint, rad.
        robust_fraction: fraction of the perturbed starts that must succeed for "robust".
        step: the two-link permutations' step for the discrimination check, cm (0: no check).
        stop_when_solved: stop at the first solved trial instead of spending the budget on a
            lower COAR02.
        patience: once solved, stop after this many trials without a lower score (None: spend
            the budget).
        startup_trials: TPE's random trials before it models the results (``"tpe"``).
        poses_per_trial: start poses each trial runs in one batch (its coil and neighbours);
            the trial is scored by the best of them.
        primitives: names of the primitives whose fields are searched (None: all).
        plan: ask the motion planner first (:mod:`agents.setup.from_plan`; the ``plan``
            extra, skipped with a note when it is not installed).
        plan_time: the planner's seconds (None: min(10 s, a third of ``time_limit``), or with
            no time limit 20,000 samples, deterministic); part of ``time_limit``.
        plan_samples: the planner's budget of checked poses (deterministic), or None.
        strategy: how settings are proposed: ``"batch"`` (batches of ``batch_size`` trials,
            CMA-ES with uniform draws, :mod:`agents.setup.propose`, each batch evaluated in
            one compiled call, :mod:`agents.setup.batch`) or ``"tpe"`` (the one-at-a-time
            set-up: Optuna's TPE, every other trial uniform, one trial per call).
        batch_size: trials per batch (``"batch"``; 64: against 32, less of the set-up's own
            overhead, the same scenes solved, trials per second within the runs' noise,
            ``python -m experiments.bench_setup --strategies tpe batch:32 batch:64``).
        explore: share of each batch drawn uniformly (``"batch"``).
        threads: numba threads of the compiled calls (1: one core, as the benchmarks run;
            None: numba's setting); results do not depend on it.
        plan_margin: with ``route`` ``"auto"`` or ``"plan"`` or ``pose`` ``"plan"``
            (:func:`follow_plan`), the clearance the planned path keeps beyond the evaluator's
            rules, cm (``agents.plan.plan(margin=...)``; at most a quarter of the gate's free
            width where it would leave the path only the gate's centre line,
            :func:`gate_margin`), and its start is a coil (:func:`coil_start`) the controller
            can leave, not the scene's (often straight) pose; when that finds no path in the
            budget, the plain plan (the scene's start, no margin) is asked for once more.
            Default 2 cm (1 cm left two generated scenes unsolved that 2 cm solves: README,
            "Your own enclosure").
        self_avoidance: the controller's self-avoidance (beyond the paper, the scene key
            ``self_avoidance``): ``"auto"`` (default) searches it on or off where the scene
            ends a run on self-collision and the arm has non-neighbour links (3 or more), else
            keeps the scene's; ``"search"``, ``"on"`` (always on, its field searched) or
            ``"off"`` (the scene's kept) as :data:`~agents.setup.space.SelfAvoidMode`.
        avoid_points: the controller's extra obstacle-avoidance points (beyond the paper, the
            scene key ``avoid_points``): ``"auto"`` (default; the ``"batch"`` strategy, else
            as ``"off"``) starts with the scene's and, if no trial has succeeded once
            :data:`AUTO_SHARE` of the budget (trials or time) is spent and a third of the
            trials' wall contacts are a link's, not a joint's (:func:`switch_points_on`), runs the
            rest with :data:`AUTO_POINTS` (joint 2 and the links' midpoints: eq. 20 repels
            only joints 3 on), the same proposer going on; ``"search"`` (each trial chooses
            the paper's, joint 2 too, or joint 2 and the links' midpoints) or ``"off"`` (the
            scene's).
    """

    budget: int | None = 300
    time_limit: float | None = None
    seed: int = 0
    fields: FieldMode = "per_primitive"
    pose: PoseMode = "search"
    route: RouteMode = "auto"
    perturbations: int = 8
    perturbation: float = 0.03
    robust_fraction: float = 0.75
    step: float = 10.0
    stop_when_solved: bool = False
    patience: int | None = None
    startup_trials: int = 16
    poses_per_trial: int = 16
    primitives: tuple[str, ...] | None = None
    plan: bool = True
    plan_time: float | None = None
    plan_samples: int | None = None
    strategy: Strategy = "batch"
    batch_size: int = 64
    explore: float = 0.5
    threads: int | None = 1
    self_avoidance: str = "auto"
    avoid_points: str = "auto"
    plan_margin: float = 2.0

    def check(self) -> None:
        """Raise :class:`SetupError` for settings that cannot run."""
        if self.budget is None and self.time_limit is None:
            raise SetupError("give a budget of trials or a time limit")
        if self.budget is not None and (isinstance(self.budget, bool) or self.budget < 1):
            raise SetupError(f"the budget must be at least 1 trial, got {self.budget}")
        if self.time_limit is not None and not self.time_limit > 0:
            raise SetupError(f"the time limit must be > 0 s, got {self.time_limit}")
        for name, allowed in (
            ("fields", ("global", "per_primitive", "scene")),
            ("pose", ("search", "scene", "plan")),
            ("route", ("auto", "scene", "planned", "plan")),
            ("self_avoidance", ("auto", "off", "search", "on")),
            ("avoid_points", ("auto", "search", "off")),
        ):
            if getattr(self, name) not in allowed:
                raise SetupError(f"{name} must be one of {allowed}, got {getattr(self, name)!r}")
        if self.patience is not None and self.patience < 1:
            raise SetupError(f"patience must be >= 1 trial, got {self.patience}")
        if self.poses_per_trial < 1:
            raise SetupError(f"poses_per_trial must be >= 1, got {self.poses_per_trial}")
        if self.perturbations < 0 or not self.perturbation >= 0:
            raise SetupError("perturbations and perturbation must be >= 0")
        if not 0.0 <= self.robust_fraction <= 1.0:
            raise SetupError(f"robust_fraction must be in [0, 1], got {self.robust_fraction}")
        if not self.step >= 0:
            raise SetupError(f"step must be >= 0 cm, got {self.step}")
        if self.plan_time is not None and not self.plan_time > 0:
            raise SetupError(f"the planner's time must be > 0 s, got {self.plan_time}")
        if not self.plan_margin >= 0:
            raise SetupError(f"the planner's margin must be >= 0 cm, got {self.plan_margin}")
        if self.plan_samples is not None and self.plan_samples < 1:
            raise SetupError(f"the planner's samples must be >= 1, got {self.plan_samples}")
        if not self.plan and "plan" in (self.pose, self.route):
            raise SetupError("pose or route 'plan' needs the planner (plan=True)")
        if self.strategy not in ("batch", "tpe"):
            raise SetupError(f"strategy must be 'batch' or 'tpe', got {self.strategy!r}")
        if isinstance(self.batch_size, bool) or self.batch_size < 4:
            raise SetupError(f"batch_size must be >= 4 trials, got {self.batch_size}")
        if not 0.0 <= self.explore < 1.0:
            raise SetupError(f"explore must be in [0, 1), got {self.explore}")
        if self.threads is not None and (isinstance(self.threads, bool) or self.threads < 1):
            raise SetupError(f"threads must be None or >= 1, got {self.threads}")

    def self_avoid_mode(self, scene: Scene, n_links: int) -> SelfAvoidMode:
        """The search space's self-avoidance mode for ``scene`` and a design of ``n_links``."""
        if self.self_avoidance != "auto":
            return self.self_avoidance  # type: ignore[return-value]
        needed = scene.self_collision == "crash" and n_links >= 3
        return "search" if needed else "off"

    def space_avoid_points(self) -> str:
        """The search space's ``avoid_points`` mode (``"auto"`` starts with the scene's)."""
        return "off" if self.avoid_points == "auto" else self.avoid_points

    def auto_switch_due(self, trials: int, seconds: float) -> bool:
        """Whether ``avoid_points="auto"`` decides now: :data:`AUTO_SHARE` of the budget spent.

        Of the trial budget; or of the time limit, once :data:`AUTO_MIN_TRIALS` trials ran (a
        loaded machine's quarter minute holds fewer trials than the scene's points need to
        show a success: ``duct_60``'s first at trial 2,587).

        Args:
            trials: trials done (this study's).
            seconds: this call's seconds so far, s.
        """
        by_trials = self.budget is not None and trials >= AUTO_SHARE * self.budget
        by_time = (
            self.time_limit is not None
            and seconds >= AUTO_SHARE * self.time_limit
            and trials >= AUTO_MIN_TRIALS
        )
        return by_trials or by_time

    def identity(self) -> dict[str, Any]:
        """What makes two set-ups the same study (the budget and time limit do not)."""
        d = asdict(self)
        for key in ("budget", "time_limit", "stop_when_solved", "patience", "plan_time", "threads"):
            d.pop(key)
        if self.strategy == "tpe":  # the one-at-a-time set-up's studies keep their names
            for key in ("strategy", "batch_size", "explore"):
                d.pop(key)
        return d


@dataclass(frozen=True)
class TrialRecord:
    """One trial of the set-up, as the report lists it.

    Attributes:
        number: the trial's number (0-based).
        score: its shaped objective (lower is better).
        state: ``"evaluated"``, ``"pose not clear"``, ``"no route"`` or ``"invalid scene"``.
        outcome: the nominal trajectory's outcome (None unless evaluated).
        message: its message (or why it was not evaluated).
        steps: its steps (S02 when completed).
        progress: how far along the test trajectory it got, in [0, 1].
        heading_for: the target it was heading for when it ended.
        coar: its COAR02 (NaN unless completed).
        robust: successes among the perturbed starts, or -1 if not run.
        generation: successes among the first generation of permutations, or -1 if not run.
        generation_size: that generation's size.
        elapsed: seconds from the set-up's start to this trial's end (this call's clock).
        params: the trial's parameters.
        angles: the start pose it chose among its candidates, rad (None if none was clear).
        evaluations: the test trajectories it simulated (its start poses, then the perturbed
            starts and first generation of the successes checked).
    """

    number: int
    score: float
    state: str
    outcome: str | None
    message: str
    steps: int
    progress: float
    heading_for: str
    coar: float
    robust: int
    generation: int
    generation_size: int
    elapsed: float
    params: dict[str, Any] = field(default_factory=dict)
    angles: tuple[float, ...] | None = None
    evaluations: int = 0

    @property
    def solved(self) -> bool:
        """Whether this trial is a solved setting (success, robust, discriminated)."""
        return self.score < SOLVED_BELOW


@dataclass(frozen=True)
class SetupResult:
    """What :func:`setup_scene` found.

    Attributes:
        source: the scene set up (its name).
        design: the design, cm.
        settings: the settings.
        trials: every trial, in order.
        best: index of the best trial in ``trials``.
        scene: the best trial's scene (start pose, fields, route).
        evaluation: the design's evaluation there.
        robustness: its robustness (None unless it succeeded).
        first_solved: index of the first solved trial, or None.
        seconds: this call's wall time, s.
        study_name: the Optuna study's name.
        space: the search space it ran in (for the diagnosis's route planner).
        plan: the motion planner's verdict before the search (one line: its verdict, or why
            it did not run).
        plan_found: whether the planner found a path (its start and poles were searched).
        resumed: trials read back from the stored study (a resume), before this call's;
            ``seconds`` counts this call only, so over ``trials[resumed:]``.
        points_from: with ``avoid_points="auto"``, the first trial run with the
            obstacle-avoidance points :data:`AUTO_POINTS` switched on (the scene's points
            before it), or None (not switched on).
    """

    source: str
    design: Design
    settings: SetupSettings
    trials: tuple[TrialRecord, ...]
    best: int
    scene: Scene
    evaluation: Evaluation
    robustness: Robustness | None
    first_solved: int | None
    seconds: float
    study_name: str
    space: SearchSpace | None = field(default=None, compare=False, repr=False)
    plan: str = "not run"
    plan_found: bool = False
    resumed: int = 0
    points_from: int | None = None

    @property
    def solved(self) -> bool:
        """Whether a solved setting was found."""
        return self.trials[self.best].solved

    @property
    def evaluations(self) -> int:
        """Test trajectories simulated over all trials."""
        return sum(t.evaluations for t in self.trials)

    def evaluations_to_first_solved(self) -> int | None:
        """Test trajectories simulated up to and including the first solved trial, or None."""
        if self.first_solved is None:
            return None
        return sum(t.evaluations for t in self.trials[: self.first_solved + 1])

    @property
    def best_trial(self) -> TrialRecord:
        """The best trial's record."""
        return self.trials[self.best]

    def outcome_counts(self) -> dict[str, int]:
        """How the trials ended: outcomes of the evaluated ones, else their state."""
        counts: dict[str, int] = {}
        for t in self.trials:
            key = t.outcome if t.outcome is not None else t.state
            if t.solved:
                key = "solved"
            counts[key] = counts.get(key, 0) + 1
        return dict(sorted(counts.items(), key=lambda kv: -kv[1]))


# --------------------------------------------------------------------------- optuna


def _optuna() -> Any:
    try:
        import optuna
    except ImportError:  # pragma: no cover - the extra is installed in the tests
        raise SetupError(
            "armbox setup needs Optuna: pip install 'armbox[setup]' (or pip install optuna)"
        ) from None
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)
    return optuna


def _check_cmaes() -> None:
    """The batched strategy's CMA-ES (the ``setup`` extra), or a :class:`SetupError`."""
    try:
        import_module("cmaes")
    except ImportError:  # pragma: no cover - the extra is installed in the tests
        raise SetupError(
            "the batched set-up needs cmaes: pip install 'armbox[setup]' (or pip install "
            "cmaes), or use strategy='tpe'"
        ) from None


def _sampler(optuna: Any, settings: SetupSettings, number: int) -> Any:
    """Trial ``number``'s sampler, seeded with the seed and the number (see the module doc).

    Even trials are TPE's (multivariate, grouped for the route's conditional parameters), odd
    ones uniform draws (Optuna's random sampler): TPE alone settles into the first basin it
    finds (often settings that complete with mid-link hits), and the uniform half keeps the
    search exploring at half the rate of a random search.
    """
    seed = (settings.seed * 1_000_003 + number) % 2**32
    if number % 2 == 1:
        return optuna.samplers.RandomSampler(seed=seed)
    return optuna.samplers.TPESampler(
        seed=seed,
        n_startup_trials=settings.startup_trials,
        multivariate=True,
        group=True,
    )


def study_name(scene: Scene, design: Design, settings: SetupSettings) -> str:
    """The study's name: the scene's content, the design and the settings that shape it."""
    key = json.dumps(
        [scene.source_hash, list(design), settings.identity()], sort_keys=True, default=str
    )
    return f"armbox-setup-{scene.name}-{hashlib.sha256(key.encode()).hexdigest()[:16]}"


def _check_storage_file(path: Path, resume: bool) -> None:
    """Refuse a set-up database that is missing on resume, or not an Optuna study database.

    Nothing is created or written: a failed ``--resume`` leaves no file behind, and an armbox
    results database or a text file is refused before Optuna would add its tables to it.

    Raises:
        SetupError: naming the file and what it is.
    """
    empty = not path.exists() or (path.is_file() and path.stat().st_size == 0)
    if resume and empty:
        raise SetupError(f"nothing to resume: no set-up database at {path}")
    if empty:
        return
    if not path.is_file():
        raise SetupError(f"{path} is not a file, so not a set-up database")
    with path.open("rb") as f:
        header = f.read(16)
    if header != b"SQLite format 3\x00":
        raise SetupError(f"{path} is not a SQLite database, so not a set-up database; not modified")
    conn = sqlite3.connect(f"{path.resolve().as_uri()}?mode=ro", uri=True)
    try:
        app_id = conn.execute("PRAGMA application_id").fetchone()[0]
        tables = {r[0] for r in conn.execute("SELECT name FROM sqlite_master WHERE type='table'")}
    except sqlite3.Error as exc:
        raise SetupError(f"{path} cannot be read as SQLite ({exc}); not modified") from None
    finally:
        conn.close()
    if app_id == APPLICATION_ID:
        raise SetupError(
            f"{path} is an armbox results database (of `armbox search`), not a set-up "
            "database; give armbox setup a --db file of its own. It was not modified."
        )
    if tables and "studies" not in tables:
        raise SetupError(
            f"{path} is a SQLite database of another application (tables {sorted(tables)}), "
            "not an Optuna set-up database; it was not modified"
        )


def _storage(optuna: Any, storage: str | Path | None, resume: bool = False) -> Any:
    if storage is None:
        return optuna.storages.InMemoryStorage()
    path = Path(storage)
    if not path.parent.is_dir():
        raise SetupError(f"folder {path.parent} does not exist (for {path})")
    _check_storage_file(path, resume)
    from sqlalchemy import event

    def wal(connection: Any, _record: Any) -> None:
        # Write-ahead logging, synced at checkpoints: a commit survives the process being
        # killed (what --resume is for), without an fsync per trial.
        cursor = connection.cursor()
        cursor.execute("PRAGMA journal_mode=WAL")
        cursor.execute("PRAGMA synchronous=NORMAL")
        cursor.close()

    engine_kwargs = {"connect_args": {"timeout": 30}}
    storage_ = optuna.storages.RDBStorage(f"sqlite:///{path}", engine_kwargs=engine_kwargs)
    event.listen(storage_.engine, "connect", wal)
    storage_.engine.dispose()  # reconnect with the pragmas
    return storage_


# --------------------------------------------------------------------------- trials


@dataclass
class _Candidate:
    """One start pose of a trial, as scored: its score, index, progress, robustness."""

    score: float
    index: int
    progress: float
    robust: Robustness | None = None


class _Evaluator:
    """Evaluates settings: the nominal start, its perturbations and the first generation."""

    def __init__(self, space: SearchSpace, design: Design, settings: SetupSettings) -> None:
        self.space = space
        self.design = design
        self.settings = settings
        rng = np.random.default_rng(settings.seed)
        self.noise = rng.normal(0.0, settings.perturbation, (settings.perturbations, len(design)))
        # the first generation the search would test (under the scene's min_link_length too)
        rule = space.scene.hardware.min_link_length
        self.generation = (
            two_link_permutations(design, settings.step, min_link_length=rule)
            if settings.step
            else []
        )
        self.start = time.perf_counter()

    def candidates(self, setting: Setting, number: int) -> list[FloatArray]:
        """The start poses a trial tries: its own coil, then ``poses_per_trial - 1`` around it.

        Each neighbour's coil parameters are jittered (heading and bend by up to 20 degrees,
        the curls by up to 12) and each joint by 4 degrees (Gaussian), from a generator seeded
        by the seed and the trial's number. The motion plan's start pose is tried with the
        plan's later poses before the gate (:meth:`SearchSpace.plan_starts`).
        """
        if self.settings.poses_per_trial <= 1 or (setting.coil is None and not setting.from_plan):
            return [setting.angles]
        if setting.coil is None:  # the motion plan's start and its later poles before t0
            return self.space.plan_starts(self.settings.poses_per_trial)
        rng = np.random.default_rng([self.settings.seed, number])
        out = [setting.angles]
        h, bend, a, b = setting.coil
        for _ in range(self.settings.poses_per_trial - 1):
            dh, dbend, da, db = rng.uniform(-1.0, 1.0, 4) * np.radians([20.0, 20.0, 12.0, 12.0])
            joint = rng.normal(0.0, math.radians(4.0), len(self.design))
            out.append(coil_angles(len(self.design), h + dh, bend + dbend, a + da, b + db) + joint)
        return out

    def robustness(self, scene: Scene, angles: FloatArray) -> Robustness:
        """A nominal success's perturbed starts and first generation, from ``angles``."""
        starts = [angles + d for d in self.noise]
        evs = evaluate_designs(scene, [self.design] * len(starts), angles=starts, threads=1)
        gen: list[Evaluation] = []
        if self.generation:
            gen = evaluate_designs(
                scene, self.generation, angles=[angles] * len(self.generation), threads=1
            )
        return Robustness(
            sum(e.outcome is Outcome.SUCCESS for e in evs),
            len(evs),
            sum(e.outcome is Outcome.SUCCESS for e in gen),
            len(gen),
        )

    def run(self, trial: Any) -> tuple[TrialRecord, dict[str, Any]]:
        """Evaluate one trial: its record and the user attributes to store.

        The trial's start poses (:meth:`candidates`) run in one batch; the best of them by the
        shaped objective is the trial's (a nominal success's robustness is run for the
        :data:`ROBUSTNESS_CHECKS` successes of lowest COAR02).
        """
        space = self.space
        setting = space.suggest(trial)
        number = int(trial.number)
        if isinstance(setting, str):
            return self._record(number, INFEASIBLE + 0.5, "no route", setting, trial.params)
        poses = self.candidates(setting, number)
        bad = [int(k) for k in pose_violations(space.scene, np.array(poses))]
        poses = [a for a, k in zip(poses, bad, strict=True) if k == 0]
        if not poses:
            score = INFEASIBLE + min(min(bad) / (len(self.design) + 3), 0.99)
            why = f"{min(bad)} part(s) of the start pose not clear of the walls"
            return self._record(number, score, "pose not clear", why, trial.params)
        try:
            scene = space.apply(setting)
        except SceneError as exc:
            return self._record(number, INFEASIBLE + 0.99, "invalid scene", str(exc), trial.params)
        evs = evaluate_designs(scene, [self.design] * len(poses), angles=poses, threads=1)
        simulated = len(poses)
        scored: list[_Candidate] = []
        for k, (a, ev) in enumerate(zip(poses, evs, strict=True)):
            lengths, reduced = reduce_design(self.design, a)
            ee = forward_kinematics(lengths, reduced, scene.base)[-1]
            prog = progress(scene, ev, ee)
            scored.append(_Candidate(trial_score(ev, prog, None, 0.0), k, prog))
        wins = sorted(
            (c for c in scored if evs[c.index].outcome is Outcome.SUCCESS),
            key=lambda c: (evs[c.index].coar, c.index),
        )
        for c in wins[:ROBUSTNESS_CHECKS]:
            c.robust = self.robustness(scene, poses[c.index])
            simulated += c.robust.perturbations + c.robust.generation_size
            c.score = trial_score(evs[c.index], c.progress, c.robust, self.settings.robust_fraction)
        best = min(scored, key=lambda c: (c.score, c.index))
        score, k, prog, robust = best.score, best.index, best.progress, best.robust
        nominal = evs[k]
        names = target_names(scene)
        heading = names[min(nominal.targets_reached, len(names) - 1)]
        if nominal.outcome.completed:
            heading = "done"
        return self._record(
            number, score, "evaluated", nominal.message, trial.params, nominal, prog, heading,
            robust, poses[k], simulated,
        )  # fmt: skip

    def _record(
        self,
        number: int,
        score: float,
        state: str,
        message: str,
        params: dict[str, Any],
        ev: Evaluation | None = None,
        prog: float = 0.0,
        heading: str = "",
        robust: Robustness | None = None,
        angles: FloatArray | None = None,
        simulated: int = 0,
    ) -> tuple[TrialRecord, dict[str, Any]]:
        attrs = trial_attrs(
            state=state, message=message, start=self.start,
            generation_size=len(self.generation), ev=ev, prog=prog, heading=heading,
            robust=robust, angles=angles, simulated=simulated,
        )  # fmt: skip
        return _record_from(number, score, attrs, dict(params)), attrs


def _record_from(
    number: int, score: float, attrs: dict[str, Any], params: dict[str, Any]
) -> TrialRecord:
    coar = attrs.get("coar")
    return TrialRecord(
        number=number,
        score=float(score),
        state=str(attrs["state"]),
        outcome=attrs.get("outcome"),
        message=str(attrs.get("message", "")),
        steps=int(attrs.get("steps", 0)),
        progress=float(attrs.get("progress", 0.0)),
        heading_for=str(attrs.get("heading_for", "")),
        coar=math.nan if coar is None else float(coar),
        robust=int(attrs.get("robust", -1)),
        generation=int(attrs.get("generation", -1)),
        generation_size=int(attrs.get("generation_size", 0)),
        elapsed=float(attrs.get("elapsed", 0.0)),
        params=params,
        angles=None if attrs.get("angles") is None else tuple(attrs["angles"]),
        evaluations=int(attrs.get("evaluations", 0)),
    )


# --------------------------------------------------------------------------- the search


def _search_one_at_a_time(
    optuna: Any,
    space: SearchSpace,
    evaluator: _Evaluator,
    durable: Any,
    more: Callable[[], bool],
    told: Callable[[TrialRecord], None],
) -> None:
    """The ``"tpe"`` strategy: one trial per ask, tell and evaluation (see the module doc)."""
    settings = evaluator.settings
    study = optuna.create_study(storage=optuna.storages.InMemoryStorage(), direction="minimize")
    State = optuna.trial.TrialState
    if durable is not None:
        done = durable.get_trials(deepcopy=True, states=(State.COMPLETE,))
        study.add_trials(sorted(done, key=lambda t: t.number))
    if not study.get_trials(deepcopy=False):
        opening = space.plan_params()  # the plan's start and poles with the scene's fields
        if opening is not None:
            study.enqueue_trial(opening)
        enqueue = space.scene_params()
        if enqueue:
            study.enqueue_trial(enqueue)
    for t in study.get_trials(deepcopy=False, states=(State.COMPLETE,)):
        told(_record_from(t.number, float(t.value), t.user_attrs["setup"], t.params))
    count = len(study.get_trials(deepcopy=False, states=(State.COMPLETE,)))
    while more():
        study.sampler = _sampler(optuna, settings, count)
        trial = study.ask()
        rec, attrs = evaluator.run(trial)
        trial.set_user_attr("setup", attrs)  # one attribute: one row per trial in the file
        study.tell(trial, rec.score)
        if durable is not None:
            durable.add_trial(study.get_trials(deepcopy=False)[-1])
        count += 1
        told(rec)


BATCH_KEY = "setup batch "
"""The durable study's user attribute of a batch of the ``"batch"`` strategy (and its index):
a list of {number, score, params, attrs} per trial, in order."""


def _stored_batches(durable: Any) -> dict[int, tuple[TrialRecord, dict[str, Any]]]:
    """The trials of the batches stored in the durable study (none without one), by number."""
    out: dict[int, tuple[TrialRecord, dict[str, Any]]] = {}
    if durable is None:
        return out
    attrs = durable.user_attrs
    for key in sorted(k for k in attrs if k.startswith(BATCH_KEY)):
        for e in attrs[key]:
            rec = _record_from(int(e["number"]), float(e["score"]), e["attrs"], e["params"])
            out[rec.number] = (rec, e)
    return out


def _search_batches(
    space: SearchSpace,
    evaluator: _Evaluator,
    stored: dict[int, tuple[TrialRecord, dict[str, Any]]],
    durable: Any,
    more: Callable[[], bool],
    told: Callable[[TrialRecord], None],
    switch: Callable[[int], SearchSpace | None] | None = None,
) -> None:
    """The ``"batch"`` strategy: batches proposed by CMA-ES, each evaluated in one call.

    ``switch`` (``avoid_points="auto"``), called after each batch with the trials done, may
    return the space the following batches run in (the same parameters and proposer, the
    scene's obstacle-avoidance points changed).

    Resumption replays the batches: each is proposed again from the seed and the scores told
    before it; its trials already in ``stored`` (the durable study's) are taken from there,
    checked to have the same parameters, and only the others are evaluated. A batch is stored
    once it is evaluated, as one user attribute of the study (:data:`BATCH_KEY` and its
    index: one row and one commit per batch; Optuna's trial rows cost a query per parameter
    over all earlier trials), so an interruption loses at most the batch under way, which a
    resumed set-up evaluates again, with the same result.

    Raises:
        SetupError: if a stored trial's parameters are not those the replay proposes (the
            study was written by another version of the set-up).
    """
    settings = evaluator.settings

    def evaluator_in(space: SearchSpace) -> BatchEvaluator:
        return BatchEvaluator(
            space, evaluator.design, seed=settings.seed, poses_per_trial=settings.poses_per_trial,
            noise=evaluator.noise, generation=evaluator.generation,
            robust_fraction=settings.robust_fraction, threads=settings.threads,
            start=evaluator.start, batch_size=settings.batch_size,
        )  # fmt: skip

    batches = evaluator_in(space)
    enqueued = [p for p in (space.plan_params(), space.scene_params()) if p]
    proposer = BatchProposer(
        settings.seed, settings.batch_size, explore=settings.explore, enqueued=enqueued
    )
    done = 0
    resumed = set(stored)  # the trials read back (the others are evaluated here)
    while more():
        batch = proposer.propose(done)
        room = len(batch)
        if settings.budget is not None:
            room = min(room, settings.budget - done)
        trials = [
            AnswerTrial(p.number, p.values, functools.partial(trial_rng, settings.seed, p.number),
                        p.uniforms)
            for p in batch[:room]
        ]  # fmt: skip
        asked = list(zip(batch[:room], trials, space.suggest_many(trials), strict=True))
        fresh = [a for a in asked if a[0].number not in resumed]
        results = batches.run([(p.number, setting) for p, _, setting in fresh])
        for (p, trial, _), (score, attrs) in zip(fresh, results, strict=True):
            entry = {"number": p.number, "score": score, "params": dict(trial.params),
                     "attrs": attrs}  # fmt: skip
            stored[p.number] = (_record_from(p.number, score, attrs, dict(trial.params)), entry)
        recs = []
        for p, trial, _ in asked:
            rec = stored[p.number][0]
            if p.number in resumed and rec.params != trial.params:
                raise SetupError(
                    f"the stored trial {p.number} has parameters {rec.params}, not the "
                    f"{trial.params} this set-up proposes: not a study this version can resume"
                )
            recs.append(rec)
        if durable is not None and fresh:  # the whole batch in one row, one commit
            key = f"{BATCH_KEY}{proposer.batches:06d}"
            durable.set_user_attr(key, [stored[p.number][1] for p, _, _ in asked])
        for rec in recs:
            told(rec)
        done += len(recs)
        if room < len(batch):
            break
        scores = [r.score for r in recs]
        proposer.tell(batch, scores, [t.params for _, t, _ in asked], [t.dims for _, t, _ in asked])
        moved = None if switch is None else switch(done)
        if moved is not None:
            space = moved
            batches = evaluator_in(space)


COIL_DRAWS = 512
"""Coils drawn by :func:`coil_start`."""


def follow_plan(scene: Scene, settings: SetupSettings) -> dict[str, Any]:
    """The planner's margin and start for a set-up that may follow its path (``run_plan``).

    A path is followed with ``route`` ``"plan"`` or ``"auto"`` (which takes the plan's poles
    when the followable plan is found) or ``pose`` ``"plan"``: then the path keeps
    ``settings.plan_margin`` cm beyond the evaluator's rules and starts from a clear coil
    (:func:`coil_start`; the scene's pose when it is kept, ``pose="scene"``); otherwise the
    plain plan (no margin, the scene's start).
    """
    if settings.route not in ("auto", "plan") and settings.pose != "plan":
        return {"margin": 0.0, "start": None}
    start = None if settings.pose == "scene" else coil_start(scene, settings.seed)
    return {"margin": gate_margin(scene, settings.plan_margin), "start": start}


def gate_margin(scene: Scene, margin: float) -> float:
    """The planner's margin, cm: ``margin``, or a quarter of the gate's free width if less.

    The gate's free width is the gap less a link's diameter and ``d_abort`` on each side
    (where a link's centre line may pass, under the evaluator's rules). A margin of half of it
    or more leaves the path at most the gate's centre line: rarely found in the planner's
    budget (car_door: within 78,321 samples in one run, not within 20,000 in another, which
    then falls back to the plain plan that hugs the walls), and no route to follow when found.
    The margin then keeps half the free width for the path (car_door's 10 cm slot: 4 cm
    free, the 2 cm margin is 1 cm, found in 12,361 samples). Beyond the paper (the planner
    is). A scene without a gate keeps ``margin``.
    """
    if scene.gate is None or margin <= 0.0:
        return margin
    gap = float(np.hypot(*(scene.gate[1] - scene.gate[0])))
    free = gap - 2.0 * (scene.link_radius + scene.d_abort)
    if margin < free / 2.0:
        return margin
    return max(free / 4.0, 0.0)


def coil_start(scene: Scene, seed: int) -> FloatArray | None:
    """A start pose for the planner that the controller can leave: a clear coil, rad.

    :data:`COIL_DRAWS` coils (:func:`~agents.setup.space.coil_angles`, seeded) are drawn
    around the direction from the base to the gate; of those clear of the walls and outside the
    opening (:func:`~agents.setup.objective.pose_violations` 0) the one whose end effector is
    nearest the gate's midpoint (the target's first point without an opening). The scene's
    own pose is often straight, a singular start for eq. (20). None if no coil is clear.
    """
    n = len(scene.initial_design)
    space = SearchSpace(scene, fields="scene", pose="search", route="scene")
    rng = np.random.default_rng([seed, 24])
    draws = rng.uniform(-1.0, 1.0, (COIL_DRAWS, 4)) * np.radians([150.0, 175.0, 90.0, 90.0])
    poses = np.array(
        [coil_angles(n, space.reference + h, b, a, c) for h, b, a, c in draws], dtype=float
    )
    ok = np.flatnonzero(pose_violations(scene, poses) == 0)
    if not ok.size:
        return None
    aim = scene.target.path[0] if scene.gate is None else 0.5 * (scene.gate[0] + scene.gate[1])
    dist = []
    for k in ok:
        lengths, reduced = reduce_design(scene.initial_design, poses[k])
        ee = forward_kinematics(lengths, reduced, scene.base)[-1]
        dist.append(float(np.hypot(*(ee - aim))))
    return poses[int(ok[int(np.argmin(dist))])]


ProgressCallback = Callable[[TrialRecord, TrialRecord, int], None]
"""Called after each trial with (the trial, the best so far, trials done)."""


def setup_scene(
    scene: Scene | str,
    design: Sequence[float] | None = None,
    settings: SetupSettings | None = None,
    *,
    storage: str | Path | None = None,
    resume: bool = False,
    callback: ProgressCallback | None = None,
    plan_step: PlanStep | None = None,
) -> SetupResult:
    """Find a start pose, fields and route for which ``design`` completes its test trajectory.

    Args:
        scene: the scene (a :class:`Scene`, a shipped scene's name or a path).
        design: link lengths, cm (any number of links); default the scene's initial design.
        settings: the search's settings (default :class:`SetupSettings`).
        storage: an SQLite file for the Optuna study (resumable), or None (in memory).
        resume: continue the study of the same scene, design and settings in ``storage``.
        callback: called after every trial (a progress bar).
        plan_step: the planner's answer for this scene and design, already asked (by
            :mod:`agents.setup.fallback`), used instead of planning again; None to plan.
            With ``settings.plan`` False only its line is reported (why no plan was asked).

    Returns:
        The result; ``solved`` says whether a setting succeeded, robustly, with the first
        generation discriminated; else the best trial is the furthest attempt
        (:func:`~agents.setup.diagnosis.diagnose` says why).

    Raises:
        SetupError: for bad settings, a resume with nothing to resume, a study that exists
            without ``resume``, or a missing Optuna.
        SceneError: for a design that cannot reach the task, or an invalid scene.
    """
    settings = settings or SetupSettings()
    settings.check()
    if not isinstance(scene, Scene):
        from armbox_gym.scene.library import load_scene

        scene = load_scene(scene, check_start=settings.pose == "scene")
    source = scene.name
    lengths = tuple(float(v) for v in (scene.initial_design if design is None else design))
    need = scene.reach_required()
    if sum(lengths) < need:
        raise SceneError(
            f"design {list(lengths)} cannot reach the task: its {sum(lengths):g} cm are shorter "
            f"than the {need:.1f} cm from the base to the farthest pole or target point; give a "
            "longer design"
        )
    base = scene_for(scene, lengths)
    optuna = _optuna()
    if settings.strategy == "batch":
        _check_cmaes()
    try:  # the space's own checks (primitive names) before the planner's seconds
        SearchSpace(
            base,
            fields=settings.fields,
            pose="search" if settings.pose == "plan" else settings.pose,
            route="auto" if settings.route == "plan" else settings.route,
            primitives=settings.primitives,
            self_avoidance=settings.self_avoid_mode(base, len(lengths)),
            avoid_points=settings.space_avoid_points(),
        )
    except ValueError as exc:
        raise SetupError(str(exc)) from None
    warm_up(base, settings.threads, plan=settings.plan)  # numba's compile: not in the time
    t_start = time.perf_counter()  # the plan's time is part of the time limit
    planned = None
    followable = False
    plan_line = "not run (--no-plan)" if plan_step is None else plan_step.line
    if settings.plan:
        step = plan_step
        if step is None:
            seconds, samples = plan_budget(
                settings.time_limit, settings.plan_time, settings.plan_samples
            )
            step = run_plan(
                base, lengths, seed=settings.seed, time_limit=seconds, max_samples=samples,
                **follow_plan(base, settings),
            )  # fmt: skip
        plan_line = step.line
        planned = step.result
        if planned is not None and planned.proven_impossible:
            raise SetupError(
                f"the planner proves design {list(lengths)} cannot do the task: {planned.verdict}"
            )
        # auto with a followable plan: its poles, not a choice among routes (as a choice they
        # diluted the search: README, "Your own enclosure")
        followable = settings.route == "auto" and step.followable and planned is not None
    try:
        space = SearchSpace(
            base,
            fields=settings.fields,
            pose=settings.pose,
            route="plan" if followable else settings.route,
            primitives=settings.primitives,
            plan=planned,
            self_avoidance=settings.self_avoid_mode(base, len(lengths)),
            avoid_points=settings.space_avoid_points(),
        )
    except ValueError as exc:
        raise SetupError(f"{exc} (planner: {plan_line})") from None
    name = study_name(base, lengths, settings)
    store = _storage(optuna, storage, resume)
    existing = {s.study_name for s in optuna.get_all_study_summaries(store)}
    if resume and name not in existing:
        where = storage if storage is not None else "memory"
        raise SetupError(
            f"nothing to resume: {where} holds no set-up of scene {source!r} with this design "
            "and these settings"
        )
    if not resume and name in existing:
        raise SetupError(
            f"{storage} already holds this set-up of scene {source!r}; pass resume=True "
            "(--resume) to continue it, or use another file"
        )
    # The search runs on an in-memory study; every told trial is copied, in one transaction,
    # into the durable one (an SQLite file): Optuna's RDB storage commits each suggested
    # parameter and attribute on its own, twenty times slower than the evaluations.
    durable = None
    if storage is not None:
        durable = optuna.create_study(
            storage=store, study_name=name, direction="minimize", load_if_exists=resume
        )
        if not resume:
            durable.set_user_attr("scene", source)
            durable.set_user_attr("design", list(lengths))
    records: list[TrialRecord] = []

    def best_of(records: list[TrialRecord]) -> TrialRecord:
        return min(records, key=lambda r: (r.score, r.number))

    best_box: list[TrialRecord] = []  # the best so far, kept as trials are told

    def more() -> bool:
        if settings.budget is not None and len(records) >= settings.budget:
            return False
        spent = (
            settings.time_limit is not None and time.perf_counter() - t_start >= settings.time_limit
        )
        if spent and records:  # the plan (two under a margin) may spend it: one batch still runs
            return False
        best = best_box[0] if best_box else None
        if best is None or not best.solved:
            return True
        if settings.stop_when_solved:
            return False
        return settings.patience is None or records[-1].number - best.number < settings.patience

    def told(rec: TrialRecord) -> None:
        records.append(rec)
        if not best_box or (rec.score, rec.number) < (best_box[0].score, best_box[0].number):
            best_box[:] = [rec]
        if callback is not None:
            callback(rec, best_box[0], len(records))

    evaluator = _Evaluator(space, lengths, settings)
    evaluator.start = t_start  # trials' elapsed times count the plan's
    # avoid_points "auto": the trial from which the points were switched on (-1: not)
    auto_from: list[int] = []
    spaces = [space]
    # a resume replays the stored decision (read once: the attributes hold every batch)
    known = None
    if settings.avoid_points == "auto" and durable is not None:
        known = durable.user_attrs.get(AUTO_KEY)

    def switch(done: int) -> SearchSpace | None:
        """At :data:`AUTO_SHARE` of the budget: the space with the points on, if grazes."""
        if auto_from or base.avoid_points == AUTO_POINTS:
            return None
        if known is not None:
            if known < 0:
                auto_from.append(-1)
            if known < 0 or done < known:
                return None
            on = True
        else:
            if not settings.auto_switch_due(len(records), time.perf_counter() - t_start):
                return None
            on = switch_points_on(records)
            if durable is not None:
                durable.set_user_attr(AUTO_KEY, done if on else -1)
        auto_from.append(done if on else -1)
        if not on:
            return None
        spaces.append(
            SearchSpace(
                base.replace(avoid_points=AUTO_POINTS),
                fields=space.fields,
                pose=space.pose,
                route=space.route,
                primitives=settings.primitives,
                plan=planned,
                self_avoidance=space.self_avoidance,
                avoid_points=space.avoid_points,
            )
        )
        return spaces[-1]

    # a resume's earlier trials, read back: this call's seconds do not cover them
    if settings.strategy == "batch":
        stored = _stored_batches(durable)
        resumed = len(stored)
        auto = settings.avoid_points == "auto"
        with no_full_collections():
            _search_batches(space, evaluator, stored, durable, more, told, switch if auto else None)
    else:
        complete = (optuna.trial.TrialState.COMPLETE,)
        resumed = 0 if durable is None else len(durable.get_trials(False, states=complete))
        _search_one_at_a_time(optuna, space, evaluator, durable, more, told)
    resumed = min(resumed, len(records))
    if not records:
        raise SetupError("no trial was run (a time limit too short?)")
    best = best_of(records)
    best_index = records.index(best)
    switched = auto_from[0] if auto_from and auto_from[0] >= 0 else None
    if switched is not None and best.number >= switched:
        space = spaces[-1]  # the best trial ran with the points on
    fixed = optuna.trial.FixedTrial(best.params, number=best.number)
    setting = space.suggest(fixed)
    if not isinstance(setting, str) and best.angles is not None:
        setting = dataclasses.replace(setting, angles=np.array(best.angles))
    if isinstance(setting, str):
        best_scene = base
    else:
        try:
            best_scene = space.apply(setting)
        except SceneError:
            best_scene = base
    if not isinstance(setting, str):
        best_scene = best_scene.replace(name=f"{source}-setup")
    ev = evaluate_designs(best_scene, [lengths], threads=1)[0]
    robustness = None
    if best.robust >= 0:
        robustness = Robustness(
            best.robust, settings.perturbations, best.generation, best.generation_size
        )
    first = next((k for k, r in enumerate(records) if r.solved), None)
    return SetupResult(
        source=source,
        design=lengths,
        settings=settings,
        trials=tuple(records),
        best=best_index,
        scene=best_scene,
        evaluation=ev,
        robustness=robustness,
        first_solved=first,
        seconds=time.perf_counter() - t_start,
        study_name=name,
        space=space,
        plan=plan_line,
        plan_found=planned is not None and planned.found,
        resumed=resumed,
        points_from=switched,
    )
