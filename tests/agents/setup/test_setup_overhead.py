"""The set-up's batch paths against their trial-by-trial references, on every search mode.

:meth:`SearchSpace.suggest_many` against :meth:`SearchSpace.suggest` trial by trial (the same
answers, their order and the settings), :meth:`BatchEvaluator.candidates_many` against
:meth:`BatchEvaluator.candidates`.
"""

from __future__ import annotations

import functools
import itertools

import numpy as np
import pytest

from agents.plan import plan
from agents.setup.batch import BatchEvaluator
from agents.setup.propose import AnswerTrial, BatchProposer, trial_rng
from agents.setup.space import SearchSpace


@pytest.fixture(scope="module")
def found(baffle):
    result = plan(baffle, baffle.initial_design, seed=0, max_samples=4000, time_limit=120.0)
    assert result.found
    return result


def proposals(space: SearchSpace, batches: int, seed: int) -> list[list]:
    """Batches as the set-up proposes them (enqueued, uniform, CMA-ES), scored at random."""
    enqueued = [p for p in (space.plan_params(), space.scene_params()) if p]
    proposer = BatchProposer(seed, 8, enqueued=enqueued)
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(batches):
        batch = proposer.propose(8 * len(out))
        trials = [AnswerTrial(p.number, p.values, np.random.default_rng([seed, p.number]),
                              p.uniforms) for p in batch]  # fmt: skip
        for t in trials:
            space.suggest(t)
        # a proposal out of range, and one of a wrong type, as a resumed or edited study may
        # hold: both answered from the trial's uniform numbers instead
        batch[-1].values = {**batch[-1].values, "thickness": 1e9, "route": "nowhere"}
        proposer.tell(batch, rng.random(len(batch)).tolist(), [t.params for t in trials],
                      [t.dims for t in trials])  # fmt: skip
        out.append(batch)
    return out


def trials_of(batch: list, seed: int) -> list[AnswerTrial]:
    return [
        AnswerTrial(p.number, p.values, functools.partial(trial_rng, seed, p.number), p.uniforms)
        for p in batch
    ]


def same_setting(a, b) -> bool:
    if isinstance(a, str) or isinstance(b, str):
        return a == b
    return all(
        np.array_equal(x, y) if isinstance(x, np.ndarray) or isinstance(y, np.ndarray) else x == y
        for x, y in ((getattr(a, f), getattr(b, f)) for f in a.__dataclass_fields__)
    )


MODES = list(
    itertools.product(
        ("global", "per_primitive", "scene"),
        ("search", "scene", "plan"),
        ("auto", "scene", "planned", "plan"),
        ("off", "search", "on"),
        ("off", "search"),
    )
)


@pytest.mark.parametrize(
    ("fields", "pose", "route", "self_avoid", "avoid"),
    # every mode of each parameter, every pose with every route, in 34 combinations
    [m for k, m in enumerate(MODES) if k % 7 == 0 or m[1:] == ("plan", "plan", "on", "search")],
)
def test_a_batch_of_suggestions_is_the_trials_one_by_one(
    baffle, found, fields, pose, route, self_avoid, avoid
) -> None:
    space = SearchSpace(
        baffle, fields=fields, pose=pose, route=route, plan=found,
        self_avoidance=self_avoid, avoid_points=avoid,
    )  # fmt: skip
    for batch in proposals(space, 4, seed=3):
        one, many = trials_of(batch, 3), trials_of(batch, 3)
        want = [space.suggest(t) for t in one]  # type: ignore[arg-type]
        got = space.suggest_many(many)
        for a, b, x, y in zip(one, many, want, got, strict=True):
            assert list(a.params.items()) == list(b.params.items())  # values and order
            assert a.dims == b.dims
            assert a._used == b._used  # the same uniform numbers used
            assert same_setting(x, y)


def test_the_batchs_start_poses_are_the_trials_one_by_one(baffle) -> None:
    space = SearchSpace(baffle, fields="per_primitive", pose="search", route="auto")
    noise = np.zeros((0, len(baffle.initial_design)))
    ev = BatchEvaluator(
        space, baffle.initial_design, seed=5, poses_per_trial=6, noise=noise, generation=[],
        robust_fraction=0.75, threads=1, start=0.0, batch_size=8,
    )  # fmt: skip
    batch = proposals(space, 2, seed=1)[1]
    trials = list(zip([p.number for p in batch], space.suggest_many(trials_of(batch, 1)),
                      strict=True))  # fmt: skip
    trials[2] = (trials[2][0], "no route")  # a trial whose route does not exist: no poses
    many = ev.candidates_many(trials)
    for (number, setting), poses in zip(trials, many, strict=True):
        if isinstance(setting, str):
            assert poses.shape == (0, len(baffle.initial_design))
        else:
            assert np.array_equal(poses, ev.candidates(setting, number))
            assert len(poses) == 6


def test_full_collections_are_deferred_during_the_search_only() -> None:
    import gc

    from agents.setup.batch import no_full_collections

    before = gc.get_threshold()
    with no_full_collections():
        inside = gc.get_threshold()
    assert inside[:2] == before[:2]
    assert inside[2] >= 2**31 - 1
    assert gc.get_threshold() == before
    with pytest.raises(RuntimeError), no_full_collections():
        raise RuntimeError("a search cut short")
    assert gc.get_threshold() == before
