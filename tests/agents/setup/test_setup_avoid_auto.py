"""``avoid_points="auto"``: the links' avoidance points switched on where links graze walls."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import pytest

from agents.setup import SetupSettings, setup_scene
from agents.setup import run as run_module
from agents.setup.run import AUTO_MIN_TRIALS, AUTO_POINTS, TrialRecord, link_grazes
from armbox_gym.scene.model import Scene

TINY = SetupSettings(
    budget=32, batch_size=8, poses_per_trial=2, perturbations=2, step=0.0, plan=False
)
"""A set-up of four batches: ``"auto"`` decides after the first (a quarter of 32 trials)."""


def record(
    number: int, message: str, outcome: str = "crash", state: str = "evaluated"
) -> TrialRecord:
    """A trial's record with only what :func:`link_grazes` reads."""
    return TrialRecord(
        number=number, score=2.0 + number, state=state, outcome=outcome, message=message,
        steps=10, progress=0.5, heading_for="t1", coar=float("nan"), robust=-1, generation=-1,
        generation_size=0, elapsed=0.0,
    )  # fmt: skip


LINK = "link 3 crosses wall 1 (window slot)"
JOINT = "joint 4 within d_ABORT"


def test_link_grazes_counts_the_links_share_of_the_wall_contacts() -> None:
    # a third of the crashes with a link across a wall: on; just under a third: off
    assert link_grazes([record(k, LINK if k % 3 == 0 else JOINT) for k in range(30)])
    assert not link_grazes([record(k, LINK if k < 9 else JOINT) for k in range(30)])
    # a completion with mid-link hits is a link's contact
    hits = [record(k, "completed with 3 mid-link hits", "minor_hit") for k in range(10)]
    assert link_grazes(hits + [record(10 + k, JOINT) for k in range(20)])
    # self-collisions, singular runs and unevaluated trials are no wall contacts: not counted
    others = [record(100 + k, "links 1 and 3 collide", "self_collision") for k in range(50)]
    others += [
        record(200 + k, "excessive joint velocity 0.5 rad/step", "singular") for k in range(50)
    ]
    others += [record(300 + k, "2 part(s) not clear", None, "pose not clear") for k in range(50)]  # type: ignore[arg-type]
    assert link_grazes([record(k, LINK if k < 4 else JOINT) for k in range(12)] + others)
    assert not link_grazes([record(k, LINK if k < 3 else JOINT) for k in range(12)] + others)
    assert not link_grazes(others)
    assert not link_grazes([])


def test_the_decision_waits_for_a_quarter_of_the_budget() -> None:
    s = SetupSettings(budget=400, time_limit=None)
    assert not s.auto_switch_due(99, 1e6)  # trials: the time does not count without a limit
    assert s.auto_switch_due(100, 0.0)
    t = SetupSettings(budget=None, time_limit=60.0)
    assert not t.auto_switch_due(10**6, 14.9)
    assert t.auto_switch_due(AUTO_MIN_TRIALS, 15.0)
    assert not t.auto_switch_due(AUTO_MIN_TRIALS - 1, 59.0)  # too few trials in the time
    both = SetupSettings(budget=200_000, time_limit=60.0)  # the benchmarks' cap and limit
    assert both.auto_switch_due(AUTO_MIN_TRIALS, 15.0)
    assert both.auto_switch_due(50_000, 1.0)
    assert SetupSettings().avoid_points == "auto"
    assert SetupSettings(avoid_points="auto").space_avoid_points() == "off"
    assert SetupSettings(avoid_points="search").space_avoid_points() == "search"


@pytest.fixture(scope="module")
def short(baffle: Scene) -> Scene:
    """The baffle box with self-collision a crash: 32 trials find no working setting here."""
    return baffle.replace(self_collision="crash")


def test_auto_switches_the_points_on_exactly_where_links_graze_the_walls(
    short: Scene, monkeypatch: pytest.MonkeyPatch
) -> None:
    seen: list[int] = []

    def says(answer: bool):  # noqa: ANN202 - a fake of link_grazes that records its input
        def fake(trials):  # noqa: ANN001, ANN202
            seen.append(len(trials))
            return answer

        return fake

    monkeypatch.setattr(run_module, "link_grazes", says(False))
    off = setup_scene(short, settings=TINY)
    assert seen == [TINY.batch_size]  # decided once, after the first batch, on its trials
    assert off.points_from is None
    assert not off.solved
    monkeypatch.setattr(run_module, "link_grazes", says(True))
    on = setup_scene(short, settings=TINY)
    assert on.points_from == TINY.batch_size
    # the same trials until the switch; the others ran with the links' points
    head = [(t.params, t.score) for t in on.trials[: TINY.batch_size]]
    assert head == [(t.params, t.score) for t in off.trials[: TINY.batch_size]]
    assert [t.score for t in on.trials] != [t.score for t in off.trials]
    if on.best_trial.number >= TINY.batch_size:
        assert on.scene.avoid_points == AUTO_POINTS
    else:
        assert on.scene.avoid_points == "paper"
    # "off" and a scene that already has the points never switch
    monkeypatch.setattr(run_module, "link_grazes", says(True))
    kept = setup_scene(short, settings=dataclasses.replace(TINY, avoid_points="off"))
    assert kept.points_from is None
    assert [t.score for t in kept.trials] == [t.score for t in off.trials]
    already = setup_scene(short.replace(avoid_points=AUTO_POINTS), settings=TINY)
    assert already.points_from is None


def test_the_real_decision_reads_the_first_batch(short: Scene) -> None:
    result = setup_scene(short, settings=TINY)
    first = result.trials[: TINY.batch_size]
    assert (result.points_from is not None) == link_grazes(first)


def test_a_resumed_auto_set_up_replays_the_switch(
    short: Scene, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(run_module, "link_grazes", lambda trials: True)
    whole = setup_scene(short, settings=TINY)
    db = tmp_path / "auto.db"
    half = dataclasses.replace(TINY, budget=16)
    part = setup_scene(short, settings=half, storage=db)
    assert part.points_from == TINY.batch_size
    # the resume must not decide again (a different answer now): the stored switch holds
    monkeypatch.setattr(run_module, "link_grazes", lambda trials: False)
    rest = setup_scene(short, settings=TINY, storage=db, resume=True)
    assert rest.points_from == whole.points_from
    assert [(t.params, t.score) for t in rest.trials] == [(t.params, t.score) for t in whole.trials]


def test_the_planner_margin_leaves_half_the_gates_free_width() -> None:
    from types import SimpleNamespace

    import numpy as np

    from agents.setup.run import follow_plan, gate_margin
    from experiments.setup_benchmark import load

    def gate(gap: float):  # noqa: ANN202 - what gate_margin reads of a scene
        ends = np.array([[0.0, 0.0], [0.6 * gap, 0.8 * gap]])  # a slanted gate, |gap| cm
        return SimpleNamespace(gate=ends, link_radius=1.5, d_abort=1.5)

    # free width: gap - 2 (1.5 + 1.5) cm; 2 cm kept below half of it, else a quarter of it
    assert gate_margin(gate(30.0), 2.0) == 2.0  # 24 cm free
    assert gate_margin(gate(10.01), 2.0) == 2.0  # 4.01 free: 2 cm still passes
    assert gate_margin(gate(10.0), 2.0) == pytest.approx(1.0)  # 4 free: 2 cm leaves none
    assert gate_margin(gate(8.0), 2.0) == pytest.approx(0.5)
    assert gate_margin(gate(5.0), 2.0) == 0.0  # narrower than the arm: no margin
    assert gate_margin(gate(10.0), 0.0) == 0.0
    assert gate_margin(SimpleNamespace(gate=None), 2.0) == 2.0
    # car_door's 10 cm window slot: its plan keeps 1 cm, the other benchmark scenes' 2 cm
    settings = SetupSettings()
    assert follow_plan(load("car_door"), settings)["margin"] == pytest.approx(1.0)
    assert follow_plan(load("duct_30"), settings)["margin"] == 2.0


def test_the_report_names_the_switch(short: Scene, monkeypatch: pytest.MonkeyPatch) -> None:
    from agents.setup.diagnosis import report

    monkeypatch.setattr(run_module, "link_grazes", lambda trials: True)
    on = setup_scene(short, settings=TINY)
    assert f"from trial {TINY.batch_size} on" in report(on, top=3)
    monkeypatch.setattr(run_module, "link_grazes", lambda trials: False)
    assert "avoidance points" not in report(setup_scene(short, settings=TINY), top=3)


def test_a_success_keeps_the_scenes_points() -> None:
    from agents.setup.run import switch_points_on

    grazing = [record(k, LINK) for k in range(20)]
    assert switch_points_on(grazing)
    # one nominal success (not robust: unsolved) shows the paper's points already pass
    won = record(50, "completed", "success")
    assert not switch_points_on([*grazing, won])
    # a completion with mid-link hits is no success: a graze
    hit = record(51, "completed with 2 mid-link hits", "minor_hit")
    assert switch_points_on([*grazing, hit])
    assert not switch_points_on([record(k, JOINT) for k in range(20)])
