"""agents.setup.catcma: a population at once equals the library's solutions, bit for bit."""

from __future__ import annotations

import copy

import numpy as np
import pytest

cmaes = pytest.importorskip("cmaes")

from agents.setup.catcma import ask_population, fast_integer_centering, supported  # noqa: E402

SPACES = [
    # (continuous dims, grids, categorical sizes)
    (5, [[k / 30 for k in range(31)]], [5, 5, 2, 3]),
    (3, [[0.0, 0.5, 1.0], [k / 7 for k in range(8)], [0.0, 1.0]], [2]),
    (4, [], [5, 5]),
    (6, [], []),
    (2, [[k / 5 for k in range(6)]], []),
]


def make(space: tuple, seed: int) -> object:
    cont, grids, cats = space
    return cmaes.CatCMAwM(
        x_space=[[0.0, 1.0]] * cont if cont else None,
        z_space=grids or None,
        c_space=cats or None,
        population_size=12,
        sigma=0.3,
        seed=seed,
    )


def same(a: object, b: object) -> bool:
    return all(
        (x is None and y is None) or np.array_equal(x, y)
        for x, y in ((a.x, b.x), (a.z, b.z), (a.c, b.c), (a._v_raw, b._v_raw))  # type: ignore[attr-defined]
    )


@pytest.mark.parametrize("space", SPACES)
def test_a_population_and_its_updates_equal_the_librarys(space: tuple) -> None:
    ours = make(space, 7)
    assert supported(ours), "the installed cmaes is not one catcma reproduces: check it again"
    fast_integer_centering(ours)
    ref = copy.deepcopy(make(space, 7))
    scores = np.random.default_rng(3)
    for _ in range(25):
        mine = ask_population(ours, ours.population_size)  # type: ignore[attr-defined]
        theirs = [ref.ask() for _ in range(ref.population_size)]  # type: ignore[attr-defined]
        assert all(same(a, b) for a, b in zip(mine, theirs, strict=True))
        # scores that favour low first coordinates, with ties, so the grid moves
        f = [float(np.round(scores.random() + (s.x[0] if s.x is not None else 0.0), 1))
             for s in theirs]  # fmt: skip
        ours.tell(list(zip(mine, f, strict=True)))  # type: ignore[attr-defined]
        ref.tell(list(zip(theirs, f, strict=True)))  # type: ignore[attr-defined]
        for name in ("_mean", "_C", "_sigma", "_p_sigma", "_pc", "_q", "_A", "_int_succ"):
            if hasattr(ref, name):
                assert np.array_equal(getattr(ours, name), getattr(ref, name)), name


def test_a_discretisation_of_a_nan_is_the_librarys() -> None:
    from agents.setup.catcma import discretize

    cma = make(SPACES[1], 1)
    v = np.array([[np.nan, 0.3, -1.0], [0.25, np.nan, 2.0], [0.75, 1 / 14, 0.5]])
    want = np.array([cma._discretization(row) for row in v])  # type: ignore[attr-defined]
    assert np.array_equal(discretize(cma, v), want)
