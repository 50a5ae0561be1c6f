"""The space of arm designs the search moves through (paper section 4).

A design is a tuple of link lengths in cm, base to end effector. A *move* takes ``step`` cm from
link j and gives it to link i (i != j): two links change, the total length stays constant. A
link that reaches zero is removed (one DOF less); **once removed, a DOF stays removed**: no move
gives length to, or takes it from, a zero link. Both the heuristic search
(:func:`agents.permutations.two_link_permutations`) and the ``ArmBoxDesign-v0`` env's actions
are built on :func:`apply_move`, in the order of :func:`move_pairs`.

**Real link lengths** (beyond the paper): with a ``min_link_length`` rule a link is either
removed (0) or at least that long, a length an arm can be built with
(:func:`obeys_min_link_length`, the one statement of the rule). ``min_length`` keeps the
paper-era meaning: the shortest any link may become, so a positive one forbids removal.
"""

from __future__ import annotations

from collections.abc import Iterable

from armbox_gym.core.types import Design

DECIMALS = 9
"""Lengths are rounded to 1e-9 cm so repeated +/- step moves never drift (75 + 10 - 10 == 75)."""

_TOLERANCE = 0.5 * 10.0**-DECIMALS


def normalize(lengths: Iterable[float]) -> Design:
    """The canonical form of a design: floats rounded to 1e-9 cm, never ``-0.0``.

    Two designs are the same design exactly when their normalised tuples are equal, which is
    what duplicate elimination, caches and the result store rely on.

    >>> normalize([100, 110.0000000000001, -0.0])
    (100.0, 110.0, 0.0)
    """
    # Adding 0.0 turns -0.0 into 0.0 (IEEE 754, round to nearest).
    return tuple(round(float(x), DECIMALS) + 0.0 for x in lengths)


def dof(design: Iterable[float]) -> int:
    """Degrees of freedom of a design: the number of non-zero links.

    The one count of DOF. It validates nothing, so the search can count raw candidate tuples;
    :func:`armbox_gym.core.kinematics.dof` validates the lengths first.

    >>> dof((100.0, 0.0, 60.0))
    2
    """
    return sum(1 for x in design if x > 0.0)


def format_design(lengths: Iterable[float]) -> str:
    """A design as text for tables and titles, lengths in cm without the unit.

    >>> format_design((100.0, 110.0, 75.5, 0.0))
    '(100, 110, 75.5, 0)'
    """
    return "(" + ", ".join(f"{x:g}" for x in lengths) + ")"


def obeys_min_link_length(lengths: Iterable[float], min_link_length: float) -> bool:
    """Whether every link is either removed (0 cm) or at least ``min_link_length`` cm long.

    The rule of real link lengths, written once: the heuristic search, the design env and the
    initial-design check all ask it. ``min_link_length = 0`` is no rule (always True).

    Args:
        lengths: link lengths, cm.
        min_link_length: the shortest built link, cm (>= 0).

    >>> obeys_min_link_length((100.0, 0.0, 10.0), 10.0), obeys_min_link_length((100.0, 5.0), 10.0)
    (True, False)
    """
    return all(x == 0.0 or x >= min_link_length - _TOLERANCE for x in lengths)


def move_pairs(n: int) -> list[tuple[int, int]]:
    """Every ordered pair (i, j), i != j, of an n-link design: receiving i outer, giving j inner.

    >>> move_pairs(3)
    [(0, 1), (0, 2), (1, 0), (1, 2), (2, 0), (2, 1)]
    """
    return [(i, j) for i in range(n) for j in range(n) if i != j]


def apply_move(
    design: Design,
    i: int,
    j: int,
    step: float,
    *,
    min_length: float = 0.0,
    min_link_length: float = 0.0,
) -> Design | None:
    """Move ``step`` cm from link j to link i, or None if the move is not allowed.

    Not allowed: a zero link taking part (a removed DOF stays removed), link j becoming
    shorter than ``min_length`` (never negative; with ``min_length=0`` it may reach exactly 0,
    which removes it), or a changed link breaking the ``min_link_length`` rule (neither 0 nor
    at least ``min_link_length``: :func:`obeys_min_link_length`).

    Args:
        design: a normalised design (:func:`normalize`), cm; the result is normalised too.
        i: the link that receives ``step``.
        j: the link that gives it.
        step: the length moved, cm.
        min_length: the shortest link ``j`` may become, cm.
        min_link_length: a link is either removed or at least this long, cm (0: no rule).

    >>> apply_move((100.0, 10.0), 0, 1, 10.0)
    (110.0, 0.0)
    >>> apply_move((100.0, 10.0), 0, 1, 10.0, min_length=5.0) is None
    True
    >>> apply_move((100.0, 15.0), 0, 1, 10.0, min_link_length=10.0) is None
    True
    """
    if design[i] == 0.0 or design[j] == 0.0:
        return None
    shorter = design[j] - step
    if shorter < min_length - _TOLERANCE or shorter < -_TOLERANCE:
        return None
    new = list(design)
    # only links i and j change: rounding them alone is normalize(new) for a normalised design
    # (rounding to DECIMALS is idempotent), at a fraction of its cost in the search's hot loop
    new[i] = round(design[i] + step, DECIMALS) + 0.0
    new[j] = round(shorter, DECIMALS) + 0.0
    if min_link_length > 0.0 and not obeys_min_link_length((new[i], new[j]), min_link_length):
        return None
    return tuple(new)
