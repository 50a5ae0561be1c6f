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

The package, one module per job: :mod:`~experiments.fit_paper.objective` (the paper's counts
and the objective), :mod:`~experiments.fit_paper.spaces` (the fitted parameters and the scenes
they build), :mod:`~experiments.fit_paper.trial` (one trial: the searches of a scene, scored),
:mod:`~experiments.fit_paper.study` (the Optuna study and the trial to ship),
:mod:`~experiments.fit_paper.fig14` (the contracted start of Fig. 14),
:mod:`~experiments.fit_paper.report` (the report's tables and notes) and
:mod:`~experiments.fit_paper.run` (the command line).
"""

from experiments.fit_paper.objective import (
    BAND,
    FAILED,
    KIND_PENALTY,
    PAPER_EXAMPLE1,
    PAPER_UNIBODY,
    TARGET,
    band_error,
    factor,
    log_error,
    max_tested,
    objective_value,
    relative_error,
    winner_kind,
)
from experiments.fit_paper.run import NAME, main
from experiments.fit_paper.spaces import (
    EXAMPLE1_SPACE,
    UNIBODY_SPACE,
    Param,
    build_example1,
    build_unibody,
    defaults,
)
from experiments.fit_paper.study import TRIALS, best_loadable, fit, within_target
from experiments.fit_paper.trial import PROBLEMS, Problem, loads, measure_example1, measure_unibody

__all__ = [
    "BAND",
    "EXAMPLE1_SPACE",
    "FAILED",
    "KIND_PENALTY",
    "NAME",
    "PAPER_EXAMPLE1",
    "PAPER_UNIBODY",
    "PROBLEMS",
    "TARGET",
    "TRIALS",
    "UNIBODY_SPACE",
    "Param",
    "Problem",
    "band_error",
    "best_loadable",
    "build_example1",
    "build_unibody",
    "defaults",
    "factor",
    "fit",
    "loads",
    "log_error",
    "main",
    "max_tested",
    "measure_example1",
    "measure_unibody",
    "objective_value",
    "relative_error",
    "winner_kind",
    "within_target",
]
