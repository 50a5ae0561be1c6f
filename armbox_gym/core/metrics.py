"""The paper's measures of a test trajectory (eqs. 26-30) and the selection score P (eq. 25).

Units: steps for S02, rad for R02, dimensionless COAR and normalised manipulability.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from armbox_gym.core.types import Evaluation, FloatArray

SCORE_COLUMNS = ("dof", "coar", "joint_displacement", "manipulability", "steps")
"""The columns of eq. (25): DOF, mean COAR02, R02, normalised mean manipulability, S02."""


@dataclass(frozen=True)
class TrajectoryMeasures:
    """The measures of one completed test trajectory (paper section 5).

    Attributes:
        steps: S02, control steps from t0 to t2.
        joint_displacement: R02 (eq. 27), rad.
        coar: mean COAR from t0 to t2 (eq. 26).
        manipulability: mean manipulability from t1 to t2 (eq. 29), cm^2.
        normalized_manipulability: eq. (30), the mean divided by the design's w_max, in [0, 1].
        dof: degrees of freedom.
    """

    steps: int
    joint_displacement: float
    coar: float
    manipulability: float
    normalized_manipulability: float
    dof: int


def trajectory_measures(
    angles: FloatArray,
    coar: FloatArray,
    manipulability: FloatArray,
    t0: int,
    t1: int,
    t2: int,
    w_max: float,
) -> TrajectoryMeasures:
    """S02, R02, mean COAR02 and normalised mean manipulability over a recorded trajectory.

    Step s (0-based) takes the arm from ``angles[s]`` to ``angles[s + 1]``; ``coar[s]`` and
    ``manipulability[s]`` belong to step s. Event times are step counts: t0 steps had been taken
    when the end effector entered the enclosure, and so on; the interval t0..t2 covers steps
    t0, ..., t2 - 1. Integrals are sums over steps (dt = 1 step).

    Args:
        angles: (T+1, n) joint angles, rad.
        coar: (T,) COAR per step (eq. 22).
        manipulability: (T,) manipulability w per step (eq. 28), cm^2.
        t0: steps taken when the end effector entered the enclosure.
        t1: steps taken when it reached the target workspace.
        t2: steps taken when it completed the target-workspace task.
        w_max: the design's maximum manipulability (eqs. 31-32), cm^2.

    Returns:
        The measures.
    """
    if not 0 <= t0 <= t1 <= t2 <= len(coar):
        raise ValueError(f"need 0 <= t0 <= t1 <= t2 <= {len(coar)}, got {t0}, {t1}, {t2}")
    steps = t2 - t0
    r02 = float(np.sum(np.abs(np.diff(angles[t0 : t2 + 1], axis=0))))  # eq. (27)
    coar02 = float(np.mean(coar[t0:t2])) if steps else 0.0  # eq. (26)
    if t2 > t1:
        w12 = float(np.mean(manipulability[t1:t2]))
    else:  # the task was done on reaching the workspace: the pose of that moment
        w12 = float(manipulability[max(t1 - 1, 0)]) if len(manipulability) else 0.0
    return TrajectoryMeasures(
        steps=steps,
        joint_displacement=r02,
        coar=coar02,
        manipulability=w12,  # eq. (29)
        normalized_manipulability=w12 / w_max if w_max > 0 else 0.0,  # eq. (30)
        dof=int(angles.shape[1]),
    )


def score_weights(weights: Mapping[str, float] | None = None) -> dict[str, float]:
    """The k's of eq. (25) by column name, checked; missing ones are 1.

    The one check of eq. (25) weights, used by the score, the design env and the command line.
    Weights are finite and >= 0 (eq. 25 adds ``k * measure`` for the measures to minimise and
    subtracts it for manipulability; a negative k would turn a cost into a reward), and at least
    one is > 0 (with all k = 0 every design scores P = 0 and the ranking means nothing).

    Raises:
        ValueError: for an unknown name or a non-finite or negative value, naming it, or for
            weights that are all 0.

    >>> score_weights({"dof": 2})["dof"], score_weights()["coar"]
    (2.0, 1.0)
    """
    w = {c: 1.0 for c in SCORE_COLUMNS}
    for key, value in (weights or {}).items():
        if key not in w:
            raise ValueError(f"unknown weight {key!r}; weights are named {list(SCORE_COLUMNS)}")
        try:
            w[key] = float(value)
        except (TypeError, ValueError):
            raise ValueError(f"weight {key!r} is {value!r}: weights are numbers") from None
        if not np.isfinite(w[key]):
            raise ValueError(f"weight {key!r} is {value}: weights must be finite")
        if w[key] < 0:
            raise ValueError(f"weight {key!r} is {value}: weights must be >= 0")
    if not any(w.values()):
        raise ValueError(
            f"all weights are 0: at least one of {list(SCORE_COLUMNS)} must be > 0 "
            "(with all 0 every design scores P = 0)"
        )
    return w


def format_measure(value: float | int | None, digits: int = 2, unit: str = "") -> str:
    """A measure as table or picture text: ``digits`` decimals, ``-`` for None or NaN.

    The one formatter of measures for tables, reports and figures.

    >>> format_measure(0.3612), format_measure(float("nan")), format_measure(11.3, 1, " rad")
    ('0.36', '-', '11.3 rad')
    >>> format_measure(90)
    '90'
    """
    if value is None or (isinstance(value, float) and np.isnan(value)):
        return "-"
    if isinstance(value, (int, np.integer)) and not isinstance(value, bool):
        return f"{value}{unit}"
    return f"{float(value):.{digits}f}{unit}"


def performance_scores(
    table: Mapping[str, Sequence[float] | FloatArray],
    weights: Mapping[str, float] | None = None,
) -> FloatArray:
    """The selection score P of eq. (25) for a set of designs; lower is better.

    P = k_DOF DOF/DOF_max + k_COAR COAR02/COAR02_max + k_R R02/R02_max
        - k_w w12/w12_max + k_S S02/S02_max

    Each column is divided by its maximum over the table (the paper's "maximum measured values
    for successful designs during a search").

    Args:
        table: maps "dof", "coar", "joint_displacement", "manipulability" (the normalised mean
            manipulability of eq. 30) and "steps" to equal-length sequences.
        weights: the k's by the same names; missing ones default to 1.

    Returns:
        (m,) scores P.

    Raises:
        ValueError: for a missing or unknown column, unequal lengths, a non-finite or negative
            value, or an unknown or non-finite weight.

    >>> performance_scores({"dof": [4, 5], "coar": [0.2, 0.4], "joint_displacement": [10, 10],
    ...                     "manipulability": [0.5, 1.0], "steps": [100, 100]}).round(3)
    array([2.8, 3. ])
    """
    missing = [c for c in SCORE_COLUMNS if c not in table]
    unknown = [c for c in table if c not in SCORE_COLUMNS]
    if missing or unknown:
        raise ValueError(
            f"performance_scores needs columns {list(SCORE_COLUMNS)}; "
            f"missing {missing}, unknown {unknown}"
        )
    w = score_weights(weights)
    cols = {c: np.asarray(table[c], dtype=np.float64) for c in SCORE_COLUMNS}
    sizes = {c: v.shape for c, v in cols.items()}
    if len(set(sizes.values())) != 1 or cols["dof"].ndim != 1:
        raise ValueError(f"columns must be equal-length 1-D sequences, got shapes {sizes}")
    for c, v in cols.items():
        if not np.all(np.isfinite(v)) or np.any(v < 0):
            raise ValueError(f"column {c!r} must hold finite non-negative values")
    if cols["dof"].size == 0:
        return np.zeros(0)

    def normalised(c: str) -> FloatArray:
        top = cols[c].max()
        return cols[c] / top if top > 0 else np.zeros_like(cols[c])

    return (
        w["dof"] * normalised("dof")
        + w["coar"] * normalised("coar")
        + w["joint_displacement"] * normalised("joint_displacement")
        - w["manipulability"] * normalised("manipulability")
        + w["steps"] * normalised("steps")
    )


def score_measures(evaluation: Evaluation) -> dict[str, float]:
    """An evaluation's columns of eq. (25), by the names of :data:`SCORE_COLUMNS`.

    >>> from armbox_gym.core.types import Outcome
    >>> score_measures(Evaluation((1.0, 2.0), Outcome.SUCCESS, 90, 11.3, 0.36, 0.46, 2))
    {'dof': 2.0, 'coar': 0.36, 'joint_displacement': 11.3, 'manipulability': 0.46, 'steps': 90.0}
    """
    return {
        "dof": float(evaluation.dof),
        "coar": evaluation.coar,
        "joint_displacement": evaluation.joint_displacement,
        "manipulability": evaluation.manipulability,
        "steps": float(evaluation.steps),
    }


def evaluation_scores(
    evaluations: Sequence[Evaluation], weights: Mapping[str, float] | None = None
) -> FloatArray:
    """P of eq. (25) of successful evaluations, each column normalised over them.

    A success whose measures are not all defined (finite and >= 0: e.g. the mean COAR of a
    trajectory that succeeded before a step was taken is NaN) cannot be compared with the
    others: its P is NaN, and the columns are normalised over the defined ones only, so one
    such design changes no other's P.

    >>> from armbox_gym.core.types import Outcome
    >>> evs = [Evaluation((1.0,), Outcome.SUCCESS, 90, 11.3, 0.36, 0.46, 1),
    ...        Evaluation((2.0,), Outcome.SUCCESS, 1, 0.0, float("nan"), 0.5, 1)]
    >>> evaluation_scores(evs).round(2).tolist()
    [3.0, nan]
    """
    rows = [score_measures(ev) for ev in evaluations]
    defined = [all(math.isfinite(r[c]) and r[c] >= 0 for c in SCORE_COLUMNS) for r in rows]
    out = np.full(len(rows), np.nan)
    keep = [r for r, ok in zip(rows, defined, strict=True) if ok]
    if keep:
        out[np.flatnonzero(defined)] = performance_scores(
            {c: [r[c] for r in keep] for c in SCORE_COLUMNS}, weights
        )
    else:
        score_weights(weights)  # the weights are checked even when no P is defined
    return out
