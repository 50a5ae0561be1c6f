"""Link-length permutations for the heuristic design search (paper section 4).

A design is a tuple of link lengths in cm, base to end effector
(:data:`armbox_gym.core.types.Design`).
A zero entry is a removed link: one degree of freedom (DOF) less. The search changes only two
links at a time and keeps the total length constant, so a new design never differs much from
its parent. **Once removed, a DOF stays removed**: no length is ever moved into a zero link, so
permutations are over the non-zero links only.
"""

from __future__ import annotations

from armbox_gym.core.design_space import (
    apply_move,
    dof,
    move_pairs,
    normalize,
    obeys_min_link_length,
)
from armbox_gym.core.types import Design

__all__ = [
    "add_link",
    "dof",
    "normalize",
    "obeys_min_link_length",
    "skipped_permutations",
    "two_link_permutations",
]


def two_link_permutations(
    design: Design,
    step: float = 10.0,
    *,
    min_length: float = 0.0,
    reduce_link: int | None = None,
    min_link_length: float = 0.0,
) -> list[Design]:
    """The designs one two-link move away, total length constant (paper section 4).

    For every ordered pair of links ``(i, j)``, ``i != j``, in lexicographic order, ``step`` cm
    is moved from link ``j`` to link ``i``. A candidate is dropped if link ``j`` would become
    shorter than ``min_length`` (and it is never allowed to become negative). With
    ``min_length=0`` a link may reach exactly 0: the link is removed, and the design has one DOF
    less. Zero links take part in no move (once removed, a DOF stays removed), so an ``n``-link
    design with ``m`` non-zero links yields at most ``m * (m - 1)`` candidates: 20 for 5 DOF.

    Args:
        design: link lengths in cm.
        step: length moved per permutation, cm (> 0).
        min_length: shortest allowed link after a move, cm (>= 0). Zero allows a link to be
            removed; a positive value keeps the DOF.
        reduce_link: the paper's *reduced heuristic search*: if given (0-based index), only
            moves that take length *from* this link are made, which quickly reaches designs
            with this link removed.
        min_link_length: real link lengths (beyond the paper): a move whose changed links are
            neither removed (0) nor at least this long, cm, is dropped
            (:func:`~armbox_gym.core.design_space.obeys_min_link_length`); 0 is no rule.
            Unlike ``min_length``, removal stays allowed.

    Returns:
        The candidate designs, normalised (see :func:`normalize`), in deterministic order
        (receiving link ``i`` outer, giving link ``j`` inner). Duplicates are not removed here;
        the search eliminates designs it has already generated.

    Raises:
        ValueError: if ``step <= 0``, ``min_length < 0``, ``min_link_length < 0`` or
            ``reduce_link`` is out of range.

    >>> len(two_link_permutations((100, 110, 75, 60, 50)))
    20
    >>> two_link_permutations((20, 10), reduce_link=1)
    [(30.0, 0.0)]
    >>> two_link_permutations((30, 15), min_link_length=10)
    [(20.0, 25.0)]
    """
    return _permutations(design, step, min_length, reduce_link, min_link_length)[0]


def skipped_permutations(
    design: Design,
    step: float = 10.0,
    *,
    min_length: float = 0.0,
    reduce_link: int | None = None,
    min_link_length: float = 0.0,
) -> list[Design]:
    """The moves :func:`two_link_permutations` drops for the ``min_link_length`` rule alone.

    What the search skips (counted, never evaluated): the designs a move reaches with every
    other rule kept but a changed link neither 0 nor at least ``min_link_length`` cm. Same
    arguments, order and errors as :func:`two_link_permutations`.

    >>> skipped_permutations((30, 15), min_link_length=10)
    [(40.0, 5.0)]
    """
    return _permutations(design, step, min_length, reduce_link, min_link_length)[1]


def _permutations(
    design: Design,
    step: float,
    min_length: float,
    reduce_link: int | None,
    min_link_length: float,
) -> tuple[list[Design], list[Design]]:
    """(kept, skipped for ``min_link_length``) of :func:`two_link_permutations`."""
    if not step > 0.0:
        raise ValueError(f"step must be > 0 cm, got {step}")
    if not min_length >= 0.0:
        raise ValueError(f"min_length must be >= 0 cm, got {min_length}")
    if not min_link_length >= 0.0:
        raise ValueError(f"min_link_length must be >= 0 cm, got {min_link_length}")
    base = normalize(design)
    n = len(base)
    if reduce_link is not None and not 0 <= reduce_link < n:
        raise ValueError(f"reduce_link={reduce_link} is out of range for a {n}-link design")
    if any(x < 0.0 for x in base):
        raise ValueError(f"link lengths must be >= 0 cm, got {base}")
    out: list[Design] = []
    skipped: list[Design] = []
    for i, j in move_pairs(n):
        if reduce_link is not None and j != reduce_link:
            continue
        moved = apply_move(base, i, j, step, min_length=min_length, min_link_length=min_link_length)
        if moved is not None:
            out.append(moved)
        elif min_link_length > 0.0:  # allowed but for the rule? then it is skipped
            raw = apply_move(base, i, j, step, min_length=min_length)
            if raw is not None:
                skipped.append(raw)
    return out, skipped


def add_link(design: Design, length: float | None = None) -> Design:
    """A design with one link more, for when no initial design works (paper section 4).

    The documented choice: with ``length=None`` the last non-zero link is split into two equal
    halves, so the total length (the reach) is unchanged and the arm gains one DOF near the end
    effector, where it needs dexterity most. With a ``length`` the new link is appended at the
    end effector and the total length grows by ``length``.

    Args:
        design: link lengths in cm.
        length: length of a link to append, cm (> 0), or None to split the last link.

    Returns:
        The new design, normalised, with ``len(design) + 1`` links.

    Raises:
        ValueError: if the design has no non-zero link (nothing to split) or ``length <= 0``.

    >>> add_link((100, 110, 75, 60, 50))
    (100.0, 110.0, 75.0, 60.0, 25.0, 25.0)
    >>> add_link((100, 50), length=30)
    (100.0, 50.0, 30.0)
    """
    base = normalize(design)
    if length is not None:
        if not length > 0.0:
            raise ValueError(f"an added link must be longer than 0 cm, got {length}")
        return normalize((*base, length))
    last = max((k for k, x in enumerate(base) if x > 0.0), default=None)
    if last is None:
        raise ValueError(f"design {base} has no non-zero link to split")
    half = base[last] / 2.0
    return normalize((*base[:last], half, half, *base[last + 1 :]))
