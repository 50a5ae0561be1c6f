"""Settings of a heuristic design search (paper section 4), and how a run stores them."""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, fields
from typing import Any

from agents.store import canonical_json
from armbox_gym.sim.task import RULES_VERSION

__all__ = [
    "MIN_STEP",
    "MIN_STEP_FRACTION",
    "SearchSettings",
    "check_for_design",
    "identity_keys",
    "run_settings_json",
]

MIN_STEP = 0.1
"""The smallest permutation step, cm: below it neighbouring designs are the same arm."""

MIN_STEP_FRACTION = 1e-3
"""The smallest step as a fraction of the initial design's total length.

A search moves ``step`` cm between two links per permutation; with steps a thousandth of the
arm or less the generations grow without converging (``--step 1e-9`` tested 107,648
near-identical designs in 120 s).
"""


@dataclass(frozen=True)
class SearchSettings:
    """Settings of a heuristic design search (paper section 4)."""

    step: float = 10.0
    """Length moved between two links per permutation, cm (the paper uses 10 cm)."""
    min_length: float = 0.0
    """Shortest allowed link, cm. Zero lets the search remove links (minimising the DOF)."""
    reduce_link: int | None = None
    """The *reduced heuristic search*: only take length from this link (0-based), or None."""
    add_link_if_initial_fails: bool = True
    """If the initial design fails, also test it with one link more (split last link)."""
    budget: int | None = None
    """Maximum number of evaluations, or None. May change when resuming (it only truncates)."""
    expand_minor_hits: bool = True
    """Permute minor-hit designs too (the paper does: they often lead to successes)."""
    min_link_length: float | None = None
    """Real link lengths (beyond the paper): every link either removed (0) or at least this
    long, cm; moves that break it are skipped, counted and never evaluated. 0 is no rule; None
    takes the scene's ``min_link_length`` (0 without one). Left out of the stored settings when
    there is no rule, so such runs store what they stored before the rule existed."""

    RESUMABLE = ("budget",)
    """Settings that may differ when a run is resumed; every other one must match."""
    OPTIONAL = ("min_link_length",)
    """Settings stored only when they set a rule (not 0 or None)."""

    def __post_init__(self) -> None:
        if not math.isfinite(self.step) or self.step < MIN_STEP:
            raise ValueError(f"step must be finite and >= {MIN_STEP} cm, got {self.step}")
        if not math.isfinite(self.min_length) or not self.min_length >= 0:
            raise ValueError(f"min_length must be finite and >= 0 cm, got {self.min_length}")
        if self.reduce_link is not None and self.reduce_link < 0:
            raise ValueError(f"reduce_link must be a 0-based link index, got {self.reduce_link}")
        if self.budget is not None and self.budget < 1:
            raise ValueError(f"budget must be >= 1 evaluation or None, got {self.budget}")
        if self.min_link_length is not None and not self.min_link_length >= 0:
            raise ValueError(f"min_link_length must be >= 0 cm, got {self.min_link_length}")

    @property
    def link_rule(self) -> float:
        """The ``min_link_length`` in force, cm (0: no rule)."""
        return 0.0 if self.min_link_length is None else float(self.min_link_length)

    def to_dict(self) -> dict[str, Any]:
        """The settings as a plain dict (without the :data:`OPTIONAL` ones that set no rule)."""
        d = asdict(self)
        for key in self.OPTIONAL:
            if not d[key]:
                del d[key]
        return d

    def to_json(self) -> str:
        """The settings as canonical JSON (sorted keys, compact)."""
        return canonical_json(self.to_dict())

    @classmethod
    def from_json(cls, text: str) -> SearchSettings:
        """Settings from :meth:`to_json` output (unknown keys are ignored).

        A missing :data:`OPTIONAL` key is its "no rule" value, 0: stored settings are resolved.
        """
        data = json.loads(text)
        names = {f.name for f in fields(cls)}
        given = {k: v for k, v in data.items() if k in names}
        return cls(**{**dict.fromkeys(cls.OPTIONAL, 0.0), **given})


def check_for_design(settings: SearchSettings, initial: Sequence[float]) -> None:
    """The bounds of ``step`` and ``min_length`` that depend on the initial design (cm).

    ``step`` must be at least :data:`MIN_STEP_FRACTION` of the design's total length;
    ``min_length`` below the total length (so a design with a link that long exists).

    Raises:
        ValueError: naming the setting, its bound and the total length.
    """
    total = float(sum(initial))
    smallest = MIN_STEP_FRACTION * total
    if settings.step < smallest:
        raise ValueError(
            f"step must be >= {smallest:.3g} cm ({MIN_STEP_FRACTION:g} of the initial design's "
            f"total length {total:g} cm) for the search to converge, got {settings.step:g}"
        )
    if settings.min_length >= total:
        raise ValueError(
            f"min_length must be < the initial design's total length {total:g} cm, "
            f"got {settings.min_length:g}"
        )


def run_settings_json(settings: SearchSettings, initial: Sequence[float]) -> str:
    """What a run stores as its settings: search settings, initial design (cm), rules version.

    The rules version (:data:`~armbox_gym.sim.task.RULES_VERSION`) keeps a run scored by other
    classification rules from being resumed.
    """
    return canonical_json(
        {**settings.to_dict(), "initial_design": list(initial), "rules": RULES_VERSION}
    )


def identity_keys(settings: SearchSettings) -> list[str]:
    """The stored settings keys a resumed run must match: all but ``RESUMABLE`` ones."""
    keys = [f.name for f in fields(settings) if f.name not in SearchSettings.RESUMABLE]
    return [*keys, "initial_design", "rules"]
