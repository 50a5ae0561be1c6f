"""A success with an undefined measure (NaN COAR) is ranked last and flagged, never a traceback.

With ``goal_radius`` large enough every design succeeds at once, and its mean COAR (eq. 26) is
NaN; the search stored 99,340 such designs and then the ranking raised. Now its P is NaN, it
is listed after every comparable design with ``-`` for P, and the others' P are those of
eq. (25) over the comparable designs alone.
"""

from __future__ import annotations

import math

import numpy as np

from agents.search.result import SearchResult
from agents.search.settings import SearchSettings
from agents.store import DesignRecord
from armbox_gym.core.metrics import SCORE_COLUMNS, evaluation_scores, score_measures
from armbox_gym.core.types import Evaluation, Outcome

NAN = float("nan")


def _success(design, steps, r02, coar, w12):
    return Evaluation(design, Outcome.SUCCESS, steps, r02, coar, w12, len(design))


EVALS = [
    _success((100.0, 100.0), 90, 11.0, 0.4, 0.5),
    _success((90.0, 110.0), 1, 0.0, NAN, 0.7),  # succeeded at once: COAR undefined
    _success((110.0, 90.0), 80, 12.0, 0.2, 0.9),
    _success((80.0, 120.0), 1, 0.0, NAN, NAN),
]


def _p_reference(rows):
    """Eq. (25) with all k = 1, each column divided by its maximum (plain Python)."""
    top = {c: max(r[c] for r in rows) for c in SCORE_COLUMNS}
    out = []
    for r in rows:
        n = {c: (r[c] / top[c] if top[c] > 0 else 0.0) for c in SCORE_COLUMNS}
        out.append(
            n["dof"] + n["coar"] + n["joint_displacement"] - n["manipulability"] + n["steps"]
        )
    return out


def test_undefined_successes_get_nan_and_the_others_are_scored_among_themselves():
    p = evaluation_scores(EVALS)
    assert math.isnan(p[1])
    assert math.isnan(p[3])
    ref = _p_reference([score_measures(EVALS[0]), score_measures(EVALS[2])])
    np.testing.assert_allclose(p[[0, 2]], ref, rtol=1e-12)
    assert np.isnan(evaluation_scores([EVALS[1]])).all()  # none comparable: no error either


def test_ranking_and_tables_list_undefined_successes_last_with_a_dash():
    records = tuple(
        DesignRecord(
            seq=k,
            design=ev.lengths,
            parent=None if k == 0 else 0,
            generation=min(k, 1),
            evaluation=ev,
        )
        for k, ev in enumerate(EVALS)
    )
    result = SearchResult(1, "box", SearchSettings(), EVALS[0].lengths, records)
    ranked = result.ranked()
    p = evaluation_scores(EVALS)
    best_first = [0, 2] if p[0] < p[2] else [2, 0]
    assert [r.record.seq for r in ranked] == [*best_first, 1, 3]  # undefined last, test order
    lines = result.to_markdown().splitlines()
    assert len(lines) == 2 + 4
    assert lines[-1].rstrip(" |").endswith("-")
    assert lines[-2].rstrip(" |").endswith("-")
    assert "nan" not in result.to_markdown().lower()
    assert "nan" not in result.to_csv().lower()
