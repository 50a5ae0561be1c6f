"""fig14's set-up paragraph claims only what its set-ups show (every trial singular, or not)."""

from __future__ import annotations

from experiments.fit_paper.fig14 import setup_paragraph


def _direction(theta: float, outcomes: dict[str, int], steps: list[int]) -> dict:
    return {
        "theta1_deg": theta, "outcomes": outcomes, "steps": steps, "solved": False,
        "best_message": "excessive joint velocity",
    }  # fmt: skip


def test_the_paragraph_says_every_trial_is_singular_only_when_it_is() -> None:
    stuck = [_direction(0.0, {"singular": 300}, [7]), _direction(60.0, {"singular": 300}, [1])]
    text = setup_paragraph(stuck)
    assert "No field setting helps: every trial of a direction" in text
    assert "None is solved" in text
    mixed = [_direction(-60.0, {"crash": 294, "singular": 6}, [24, 25]), *stuck]
    text = setup_paragraph(mixed)
    assert "No field setting helps" not in text
    assert "In 2 of 3 directions every trial" in text
    assert "θ1 = -60 deg: 294 crash, 6 singular (at step 24, 25)" in text
    assert setup_paragraph([]) == ""
