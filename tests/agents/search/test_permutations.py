import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from agents.permutations import add_link, dof, normalize, two_link_permutations

PAPER = (100.0, 110.0, 75.0, 60.0, 50.0)


def _changed(a, b):
    return [k for k, (x, y) in enumerate(zip(a, b, strict=True)) if x != y]


def test_five_dof_gives_twenty_two_link_moves():
    perms = two_link_permutations(PAPER, 10.0)
    assert len(perms) == 20
    assert len(set(perms)) == 20
    for p in perms:
        assert math.isclose(sum(p), sum(PAPER))
        i, j = _changed(PAPER, p)
        assert sorted([p[i] - PAPER[i], p[j] - PAPER[j]]) == [-10.0, 10.0]


def test_order_is_receiver_outer_giver_inner():
    perms = two_link_permutations((10.0, 20.0, 30.0), 10.0)
    assert perms == [
        (20.0, 10.0, 30.0),  # 1 <- 2
        (20.0, 20.0, 20.0),  # 1 <- 3
        (0.0, 30.0, 30.0),  # 2 <- 1
        (10.0, 30.0, 20.0),  # 2 <- 3
        (0.0, 20.0, 40.0),  # 3 <- 1
        (10.0, 10.0, 40.0),  # 3 <- 2
    ]


def test_zero_length_removes_a_dof_and_stays_removed():
    perms = two_link_permutations((100.0, 10.0, 50.0), 10.0)
    assert (110.0, 0.0, 50.0) in perms
    assert dof((110.0, 0.0, 50.0)) == 2
    # a removed link neither gives nor receives: 3 non-zero links -> 3 * 2 moves
    removed = (100.0, 0.0, 50.0, 40.0)
    perms = two_link_permutations(removed, 10.0)
    assert len(perms) == 6
    assert all(p[1] == 0.0 for p in perms)


def test_links_never_go_negative_or_below_min_length():
    assert two_link_permutations((5.0, 100.0), 10.0) == [(15.0, 90.0)]
    perms = two_link_permutations((30.0, 20.0, 40.0), 10.0, min_length=20.0)
    assert perms
    assert all(min(p) >= 20.0 for p in perms)
    assert (40.0, 10.0, 40.0) not in perms


def test_reduce_link_only_takes_from_that_link():
    perms = two_link_permutations(PAPER, 10.0, reduce_link=3)
    assert len(perms) == 4
    for p in perms:
        assert p[3] == PAPER[3] - 10.0
    assert two_link_permutations((10.0, 0.0, 5.0), 10.0, reduce_link=1) == []


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [({"step": 0.0}, "step"), ({"min_length": -1.0}, "min_length"), ({"reduce_link": 5}, "range")],
)
def test_bad_arguments_are_refused(kwargs, match):
    with pytest.raises(ValueError, match=match):
        two_link_permutations(PAPER, **kwargs)


def test_no_float_drift_and_no_negative_zero():
    design = (0.3, 0.1, 0.2)
    for _ in range(3):
        design = two_link_permutations(design, 0.1)[0]
    # 0.2 - 0.1 - 0.1 is 2.8e-17 in floats: rounding makes it exactly 0, a removed link
    assert design == (0.6, 0.0, 0.0)
    assert dof(design) == 1
    assert math.copysign(1.0, normalize([-0.0])[0]) == 1.0
    there_and_back = two_link_permutations(two_link_permutations(PAPER, 0.1)[0], 0.1)
    assert PAPER in there_and_back


designs = st.lists(st.integers(0, 40).map(lambda k: 5.0 * k), min_size=2, max_size=7)


@given(designs, st.sampled_from([5.0, 10.0, 0.5]), st.sampled_from([0.0, 5.0, 20.0]))
def test_properties(design, step, min_length):
    perms = two_link_permutations(design, step, min_length=min_length)
    m = dof(tuple(design))
    assert len(perms) <= m * (m - 1)
    for p in perms:
        assert len(p) == len(design)
        assert math.isclose(sum(p), sum(design), abs_tol=1e-6)
        assert min(p) >= 0.0
        assert all(math.copysign(1.0, x) == 1.0 for x in p)
        i, j = _changed(normalize(design), p)
        shorter = j if p[j] < design[j] else i
        assert p[shorter] >= min_length - 1e-9
        assert all(x != 0.0 for k, x in enumerate(design) if k in (i, j))
        assert dof(p) >= m - 1


def test_add_link_splits_the_last_link():
    added = add_link(PAPER)
    assert added == (100.0, 110.0, 75.0, 60.0, 25.0, 25.0)
    assert math.isclose(sum(added), sum(PAPER))
    assert dof(added) == dof(PAPER) + 1
    assert add_link((100.0, 60.0, 0.0)) == (100.0, 30.0, 30.0, 0.0)
    assert add_link((100.0, 50.0), length=30.0) == (100.0, 50.0, 30.0)
    with pytest.raises(ValueError, match="no non-zero"):
        add_link((0.0, 0.0))


def test_dof_counts_non_zero_links():
    assert dof(PAPER) == 5
    assert dof((100.0, 0.0, 60.0, 0.0)) == 2
