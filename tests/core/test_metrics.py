"""Measures (eqs. 26-30) and the score P (eq. 25), against hand computation and Table 1."""

from __future__ import annotations

import math

import numpy as np
import pytest

from armbox_gym.core.metrics import SCORE_COLUMNS, performance_scores, trajectory_measures
from tests.support.paper_table1 import TABLE1, table1_columns


def test_trajectory_measures_by_hand():
    # 6 steps of a 3-joint arm; t0 = 1, t1 = 3, t2 = 5.
    angles = np.array(
        [
            [0.0, 0.0, 0.0],
            [0.1, 0.0, 0.0],
            [0.1, -0.2, 0.05],
            [0.3, -0.2, 0.05],
            [0.3, -0.5, 0.0],
            [0.2, -0.5, 0.1],
            [0.2, -0.5, 0.1],
        ]
    )
    coar = np.array([9.0, 0.2, 0.4, 0.6, 0.8, 9.0])
    w = np.array([1.0, 2.0, 3.0, 5.0, 7.0, 100.0])
    m = trajectory_measures(angles, coar, w, t0=1, t1=3, t2=5, w_max=10.0)
    assert m.steps == 4
    # Steps 1..4: |d theta| sums 0.25, 0.2, 0.35, 0.2.
    assert math.isclose(m.joint_displacement, 0.25 + 0.2 + 0.35 + 0.2)
    assert math.isclose(m.coar, (0.2 + 0.4 + 0.6 + 0.8) / 4)
    assert math.isclose(m.manipulability, (5.0 + 7.0) / 2)
    assert math.isclose(m.normalized_manipulability, 0.6)
    assert m.dof == 3


def test_trajectory_measures_rejects_bad_event_times():
    angles = np.zeros((4, 2))
    with pytest.raises(ValueError, match="t0 <= t1 <= t2"):
        trajectory_measures(angles, np.zeros(3), np.ones(3), 2, 1, 3, 1.0)
    with pytest.raises(ValueError, match="t0 <= t1 <= t2"):
        trajectory_measures(angles, np.zeros(3), np.ones(3), 0, 1, 4, 1.0)


def _paper_p(rows, weights=None):
    """Eq. (25) by hand: each column over its maximum; manipulability subtracted."""
    k = {"dof": 1.0, "coar": 1.0, "joint_displacement": 1.0, "manipulability": 1.0, "steps": 1.0}
    k.update(weights or {})
    s = [r[5] for r in rows]
    rr = [r[6] for r in rows]
    w = [r[7] for r in rows]
    d = [r[8] for r in rows]
    c = [r[9] for r in rows]
    return [
        k["dof"] * d[i] / max(d)
        + k["coar"] * c[i] / max(c)
        + k["joint_displacement"] * rr[i] / max(rr)
        - k["manipulability"] * w[i] / max(w)
        + k["steps"] * s[i] / max(s)
        for i in range(len(rows))
    ]


def test_table1_design_22_is_chosen_with_p_197():
    p = performance_scores(table1_columns())
    assert p.shape == (31,)
    assert int(np.argmin(p)) + 1 == 22
    # The paper prints P = 1.97 (truncated); the table gives 1.9756.
    assert abs(p[21] - 1.97) < 0.01
    assert math.isclose(p[21], 1.9756, abs_tol=1e-4)
    np.testing.assert_allclose(p, _paper_p(TABLE1), rtol=1e-12)


def test_three_row_table_with_weights_by_hand():
    rows = [TABLE1[0], TABLE1[21], TABLE1[27]]  # designs 1, 22 and 28
    cols = {
        "steps": [r[5] for r in rows],
        "joint_displacement": [r[6] for r in rows],
        "manipulability": [r[7] for r in rows],
        "dof": [r[8] for r in rows],
        "coar": [r[9] for r in rows],
    }
    weights = {"dof": 2.0, "coar": 0.5, "steps": 0.0}
    got = performance_scores(cols, weights)
    # Written out: maxima are DOF 5, COAR 0.40, R 13.39, w 0.72, S 116.
    d1 = 2 * 5 / 5 + 0.5 * 0.40 / 0.40 + 12.71 / 13.39 - 0.72 / 0.72
    d22 = 2 * 4 / 5 + 0.5 * 0.17 / 0.40 + 12.46 / 13.39 - 0.71 / 0.72
    d28 = 2 * 4 / 5 + 0.5 * 0.16 / 0.40 + 13.39 / 13.39 - 0.69 / 0.72
    np.testing.assert_allclose(got, [d1, d22, d28], rtol=1e-12)
    np.testing.assert_allclose(got, _paper_p(rows, weights), rtol=1e-12)


def test_docstring_example():
    p = performance_scores(
        {
            "dof": [4, 5],
            "coar": [0.2, 0.4],
            "joint_displacement": [10, 10],
            "manipulability": [0.5, 1.0],
            "steps": [100, 100],
        }
    )
    np.testing.assert_allclose(p, [0.8 + 0.5 + 1 - 0.5 + 1, 1 + 1 + 1 - 1 + 1])


def test_empty_table_gives_no_scores():
    assert performance_scores({c: [] for c in SCORE_COLUMNS}).shape == (0,)


def _cols():
    return {c: [1.0, 2.0] for c in SCORE_COLUMNS}


@pytest.mark.parametrize(
    ("mutate", "match"),
    [
        (lambda t: t.pop("coar"), r"missing \['coar'\]"),
        (lambda t: t.update(speed=[1.0, 2.0]), r"unknown \['speed'\]"),
        (lambda t: t.update(steps=[1.0, float("nan")]), "'steps' must hold finite"),
        (lambda t: t.update(dof=[1.0, float("inf")]), "'dof' must hold finite"),
        (lambda t: t.update(coar=[-0.1, 0.2]), "'coar' must hold finite non-negative"),
        (lambda t: t.update(steps=[1.0, 2.0, 3.0]), "equal-length"),
    ],
)
def test_bad_tables_raise(mutate, match):
    table = _cols()
    mutate(table)
    with pytest.raises(ValueError, match=match):
        performance_scores(table)


@pytest.mark.parametrize(
    ("weights", "match"),
    [
        ({"speed": 1.0}, "unknown weight 'speed'"),
        ({"coar": float("nan")}, "weight 'coar' is nan"),
        ({"steps": float("inf")}, "weight 'steps' is inf"),
        ({"dof": -1.0}, "weight 'dof' is -1.0: weights must be >= 0"),
        (dict.fromkeys(SCORE_COLUMNS, 0.0), "all weights are 0"),
    ],
)
def test_bad_weights_raise(weights, match):
    with pytest.raises(ValueError, match=match):
        performance_scores(_cols(), weights)
