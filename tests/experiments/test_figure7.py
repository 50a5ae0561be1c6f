"""Figure 7 (paper section 2.1): the qualitative effect of the repelling angle."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from experiments.figure7 import CASES, Figure7Config, ceiling_clearance, main, run_figure7


@pytest.fixture(scope="module")
def results():
    return run_figure7()


def test_cases_are_the_papers_four_panels(results):
    assert list(results) == list(CASES)
    assert [r.angle_deg for r in results.values()] == [None, 0.0, 45.0, 90.0]


def test_no_repelling_is_the_minimum_norm_run(results):
    r = results["no repelling"]
    assert r.steps_to_goal == 20  # (100 - 2) / 5 cm per step, as in the paper
    np.testing.assert_array_equal(r.coar, 0.0)
    assert r.steps_in_field == 0


def test_zero_and_45_degrees_reach_the_goal_as_fast_as_no_repelling(results):
    steps = results["no repelling"].steps_to_goal
    assert results["0 deg"].steps_to_goal == steps
    assert results["45 deg"].steps_to_goal == steps


def test_90_degrees_delays_the_goal(results):
    steps = results["no repelling"].steps_to_goal
    s90 = results["90 deg"].steps_to_goal
    assert s90 is None or s90 > steps


def test_zero_degrees_consumes_least_and_90_most(results):
    c0, c45, c90 = (results[k].mean_coar for k in ("0 deg", "45 deg", "90 deg"))
    assert 0 < c0 < c45 < c90


def test_repelled_point_is_in_the_field_for_much_of_the_motion(results):
    # The comparison is only meaningful if the point is actually being repelled.
    r = results["0 deg"]
    assert r.steps_in_field >= r.steps_to_goal // 2
    for name in ("0 deg", "45 deg", "90 deg"):
        assert results[name].steps_in_field >= 5
        # No crash: the point stays clear of d_abort.
        assert results[name].distance.min() > Figure7Config().d_abort


def test_end_effector_arrives_at_the_goal(results):
    for r in results.values():
        assert r.steps_to_goal is not None
        assert np.linalg.norm(r.points[-1, -1] - r.goal) <= Figure7Config().goal_radius


def test_ceiling_clearance_is_analytic():
    d, n, t = ceiling_clearance(np.array([3.0, 140.0]), 166.0)
    assert d == 26.0
    np.testing.assert_array_equal(n, [0.0, -1.0])
    np.testing.assert_array_equal(t, [1.0, 0.0])


def test_bad_point_is_rejected():
    with pytest.raises(ValueError, match="obstacle-avoidance point"):
        run_figure7(dataclasses.replace(Figure7Config(), point=4 + 1))


def test_main_writes_png_and_prints_table(tmp_path, capsys):
    out = tmp_path / "fig7.png"
    main([str(out)])
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    text = capsys.readouterr().out
    for name in CASES:
        assert name in text
    assert "mean COAR" in text
