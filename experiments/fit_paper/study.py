"""The fit itself: the seeded, resumable Optuna study of a problem, and the trial to ship."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from experiments.fit_paper.objective import FAILED, TARGET, factor
from experiments.fit_paper.spaces import WARM_STARTS, defaults
from experiments.fit_paper.trial import Problem, loads

TRIALS = {"example1": 2000, "unibody": 150}
"""Trials per fit of the committed results (each seeded, so a rerun gives the same fit)."""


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
