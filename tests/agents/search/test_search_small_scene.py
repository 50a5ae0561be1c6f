"""The heuristic search on a real (small) scene against an exhaustive enumeration.

A 3-link arm of 150 cm in 10 cm steps has only 136 designs (zeros included), so every one can be
evaluated up front; the set the search must reach then follows from that table alone: breadth
first from the initial design, expanding successes and minor hits, a generation at a time, until
a generation brings no success (paper section 4).
"""

from __future__ import annotations

import itertools
from pathlib import Path

import pytest

from agents.heuristic_search import SearchSettings, heuristic_search
from armbox_gym.core.types import Outcome
from armbox_gym.scene.library import load_scene
from armbox_gym.sim.evaluation import evaluate_design

SCENE = """
name = "small"
description = "A 3-link arm under a ceiling, reaching down to one goal (test scene)."
base = [0.0, 0.0]
initial_angles_deg = [60.0, -50.0, -50.0]
initial_design = [50.0, 50.0, 50.0]
d_abort = 2.0
ee_speed = 4.0
goal_radius = 3.0
max_steps = 80
link_radius = 1.0

[fields]
thickness = 30.0
strength = 0.5
angle_deg = 90.0
exponent = 1.0

[[primitive]]
kind = "ceiling"
from = [-40.0, 110.0]
to = [200.0, 110.0]

[target]
path = [[100.0, 20.0]]
"""


@pytest.fixture(scope="module")
def small(tmp_path_factory: pytest.TempPathFactory):
    """The small 3-link scene of :data:`SCENE`, loaded from a file."""
    path = Path(tmp_path_factory.mktemp("small")) / "small.toml"
    path.write_text(SCENE)
    return load_scene(path)


def all_designs(total_units: int = 15, n: int = 3, step: float = 10.0):
    for cut in itertools.product(range(total_units + 1), repeat=n - 1):
        if sum(cut) <= total_units:
            yield tuple(float(c * step) for c in (*cut, total_units - sum(cut)))


def neighbours(design):
    """Independent two-link moves: 10 cm from j to i, both non-zero, j may reach 0."""
    out = []
    for i in range(len(design)):
        for j in range(len(design)):
            if i != j and design[i] > 0 and design[j] >= 10.0:
                d = list(design)
                d[i] += 10.0
                d[j] -= 10.0
                out.append(tuple(d))
    return out


def test_search_reaches_what_enumeration_says(small) -> None:
    table = {d: evaluate_design(small, d).outcome for d in all_designs()}
    assert len(table) == 136
    assert Outcome.SUCCESS in table.values()  # the space is not trivially empty...
    assert any(not o.completed for o in table.values())  # ...nor trivially full
    expand = {Outcome.SUCCESS, Outcome.MINOR_HIT}

    initial = tuple(small.initial_design)
    seen, generation, expected = {initial}, [initial], [initial]
    g = 0
    while True:
        if g > 0 and not any(table[d] is Outcome.SUCCESS for d in generation):
            break
        nxt = []
        for d in generation:
            if table[d] in expand:
                for e in neighbours(d):
                    if e not in seen:
                        seen.add(e)
                        nxt.append(e)
        if not nxt:
            break
        generation, g = nxt, g + 1
        expected += nxt

    result = heuristic_search(small, SearchSettings(step=10.0), progress=False)
    tested = [r.design for r in result.records]
    assert set(tested) == set(expected)
    assert len(tested) == len(expected)  # nothing tested twice
    found = {r.design for r in result.successes()}
    assert found == {d for d in expected if table[d] is Outcome.SUCCESS}
    for r in result.records:  # the search's verdicts are the enumeration's
        assert r.evaluation.outcome is table[r.design]
