"""Real link lengths: each link either removed (0) or at least ``min_link_length`` cm.

Checked against a plain enumeration of the two-link moves written here (integer cm, so no
rounding questions), and a search on the closed-form fake against a reference BFS with the
rule.
"""

import itertools

import numpy as np
import pytest

from agents.cli import main
from agents.heuristic_search import SearchSettings, heuristic_search, load_result
from agents.permutations import skipped_permutations, two_link_permutations
from armbox_gym.core.design_space import apply_move, obeys_min_link_length
from armbox_gym.core.types import Outcome
from armbox_gym.scene.hardware import Hardware
from armbox_gym.scene.library import load_scene
from armbox_gym.scene.model import SceneError
from tests.support import fake_evaluator as fake

COMPLETED = (Outcome.SUCCESS, Outcome.MINOR_HIT)


def _reference_moves(design, step, rule, min_length=0):
    """(kept, skipped) of every two-link move: ``step`` cm from j to i, i != j, both non-zero."""
    kept, skipped = [], []
    for i, j in itertools.product(range(len(design)), repeat=2):
        if i == j or design[i] == 0 or design[j] == 0 or design[j] - step < max(min_length, 0):
            continue
        new = list(design)
        new[i] += step
        new[j] -= step
        built = all(x == 0 or x >= rule for x in (new[i], new[j]))
        (kept if built else skipped).append(tuple(new))
    return kept, skipped


def _ints(designs):
    return [tuple(int(round(x)) for x in d) for d in designs]


@pytest.mark.parametrize("seed", range(4))
def test_moves_match_a_plain_enumeration(seed):
    rng = np.random.default_rng(seed)
    for _ in range(60):
        n = int(rng.integers(2, 8))
        design = tuple(int(x) * 5 for x in rng.integers(0, 20, n))
        if not any(design):
            continue
        step = int(rng.choice([5, 10, 15]))
        rule = int(rng.choice([0, 5, 10, 20, 25]))
        min_length = int(rng.choice([0, 0, 5]))
        kept, skipped = _reference_moves(design, step, rule, min_length)
        args = dict(min_length=min_length, min_link_length=rule)
        assert _ints(two_link_permutations(design, step, **args)) == kept
        assert _ints(skipped_permutations(design, step, **args)) == (skipped if rule else [])


def test_removal_stays_allowed_and_short_links_do_not():
    assert apply_move((100.0, 10.0), 0, 1, 10.0, min_link_length=10.0) == (110.0, 0.0)
    assert apply_move((100.0, 15.0), 0, 1, 10.0, min_link_length=10.0) is None
    # min_length keeps its meaning: a positive one forbids removal
    assert apply_move((100.0, 10.0), 0, 1, 10.0, min_length=10.0) is None
    assert obeys_min_link_length((0.0, 10.0, 30.0), 10.0)
    assert not obeys_min_link_length((0.0, 9.5, 30.0), 10.0)
    with pytest.raises(ValueError, match="min_link_length"):
        two_link_permutations((10, 20), min_link_length=-1)


def _reference_search(initial, rule, step=10):
    """Generations and distinct skipped designs of the search with the rule (section 4 BFS)."""

    def outcome(d):
        return fake.FakeEvaluator().classify(tuple(float(x) for x in d))

    generations, seen, skipped = [[initial]], {initial}, {}
    while True:
        last = generations[-1]
        if len(generations) > 1 and not any(outcome(d) is Outcome.SUCCESS for d in last):
            break
        new = []
        for d in last:
            if outcome(d) in COMPLETED:
                kept, dropped = _reference_moves(d, step, rule)
                for s in dropped:
                    skipped.setdefault(s)
                for c in kept:
                    if c not in seen:
                        seen.add(c)
                        new.append(c)
        if not new:
            break
        generations.append(new)
    return generations, list(skipped)


@pytest.mark.parametrize(
    ("initial", "skips", "removes"),
    [(fake.INITIAL, False, True), ((100.0, 110.0, 75.0, 25.0, 85.0), True, False)],
)
def test_search_skips_short_links_counts_them_and_still_removes_links(
    tmp_path, initial, skips, removes
):
    """Link 4 of the fake's region goes 30, 20, 10, 0 (removed, allowed); from 25 it goes
    15, then 5: skipped, counted, never evaluated."""
    db = tmp_path / "r.sqlite"
    settings = SearchSettings(min_link_length=10.0)
    result = heuristic_search(
        fake.FakeScene(),
        settings,
        evaluator=fake.FakeEvaluator(),
        store=db,
        progress=False,
        initial_design=initial,
    )
    generations, skipped = _reference_search(tuple(int(x) for x in initial), 10)
    got = [[] for _ in generations]
    for r in result.records:
        got[r.generation].append(tuple(int(round(x)) for x in r.design))
    assert got == generations
    assert _ints(result.skipped()) == skipped
    assert bool(skipped) == skips
    tested = {r.design for r in result.records}
    assert not tested & set(result.skipped())
    assert all(obeys_min_link_length(d, 10.0) for d in tested)
    assert any(r.evaluation.dof == 4 for r in result.successes()) == removes
    # the stored settings carry the rule; a reloaded run counts the same skipped designs
    again = load_result(db)
    assert again.settings.link_rule == 10.0
    assert again.skipped() == result.skipped()


def test_no_rule_stores_the_settings_of_before():
    assert "min_link_length" not in SearchSettings().to_dict()
    assert "min_link_length" not in SearchSettings(min_link_length=0.0).to_dict()
    assert SearchSettings(min_link_length=10).to_dict()["min_link_length"] == 10


def test_initial_design_must_obey_the_rule():
    with pytest.raises(ValueError, match=r"links of 30 cm.*min_link_length = 40 cm"):
        heuristic_search(
            fake.FakeScene(),
            SearchSettings(min_link_length=40.0),
            evaluator=fake.FakeEvaluator(),
            progress=False,
        )


def test_scene_key_is_checked_and_read(tmp_path):
    scene = load_scene("example1")
    with pytest.raises(SceneError, match="min_link_length = 55"):
        scene.replace(hardware=Hardware(min_link_length=55.0))
    with pytest.raises(SceneError, match="min_link_length"):
        scene.replace(hardware=Hardware(min_link_length=-1.0))
    ruled = scene.replace(hardware=Hardware(min_link_length=50.0))
    assert ruled.source_hash != scene.source_hash
    assert scene.replace(hardware=Hardware()).source_hash == scene.source_hash


def test_cli_refuses_an_initial_design_that_breaks_the_rule(tmp_path, capsys):
    code = main(
        ["search", "example1", "--min-link-length", "55", "--db", str(tmp_path / "x.sqlite")]
    )
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert err[0].startswith("armbox: error: the initial design (100, 110, 75, 60, 50)")
    assert "--min-link-length = 55 cm" in err[0]


def test_design_env_masks_moves_that_break_the_rule():
    from armbox_gym.envs.design import ArmBoxDesignEnv

    env = ArmBoxDesignEnv("example1", min_link_length=55.0)
    with pytest.raises(ValueError, match="min_link_length = 55"):
        env.reset(seed=0)
    env.reset(seed=0, options={"design": (100, 110, 75, 60, 0)})
    base = env.design
    for a, allowed in enumerate(env.action_masks()):
        i, j = env.pairs[a]
        new = list(base)
        possible = base[i] > 0 and base[j] > 0 and base[j] >= 10
        if possible:
            new[i] += 10
            new[j] -= 10
        expected = possible and all(x == 0 or x >= 55 for x in new)
        assert allowed == expected, (i, j)
