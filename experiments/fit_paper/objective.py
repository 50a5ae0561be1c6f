"""The fit's objective: the paper's counts, how far ours are from them, the winner's kind."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from agents.heuristic_search import SearchResult
from experiments.search_report import SEARCHES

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
PAPER_EXAMPLE1 = dict(SEARCHES["example1"].paper)
PAPER_UNIBODY = {
    "tested": 3123,
    "new_successes": 2189,
    "dof_reduced": 104,
    "reduced_dof_reduced": 15,
}
"""The paper's counts, section 6.2 ("reduced_dof_reduced": the reduced search on link 4)."""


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
