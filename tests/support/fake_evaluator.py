"""Test helpers: a closed-form fake evaluator, a fake scene, and a search entry point.

The fake's outcome is a deterministic function of the link lengths, so the heuristic search's
result can be checked against an independent reference BFS. Worker processes import it as
``tests.support.fake_evaluator`` from the repository root (spawned pool workers inherit
``sys.path``; Ray workers and subprocesses get :data:`REPO_ROOT` on ``PYTHONPATH``).
"""

from __future__ import annotations

import hashlib
import math
import time
from dataclasses import dataclass
from pathlib import Path

from armbox_gym.core.types import Design, Evaluation, Outcome

REPO_ROOT = Path(__file__).resolve().parents[2]
"""The repository root: with it on ``PYTHONPATH``, any process imports this module."""

INITIAL = (100.0, 110.0, 75.0, 30.0, 80.0)
"""The fake scene's initial design, cm (total length 395 cm, as the paper's example 1)."""
CENTER = (100.0, 110.0, 75.0, 10.0, 100.0)
"""The centre of the fake's success region (same total length); 4-DOF designs are near it."""


@dataclass(frozen=True)
class FakeScene:
    """Stands in for ``armbox_gym.scene.library.Scene``: what the search needs of a scene."""

    name: str = "fake-box"
    source_hash: str = hashlib.sha256(b"fake-box v1").hexdigest()
    initial_design: tuple[float, ...] = INITIAL
    path: str = "fake-box.toml"


@dataclass(frozen=True)
class FakeEvaluator:
    """A closed-form evaluator.

    With ``d`` the L1 distance (cm) of the design from ``center``:

    * ``d <= radius`` and not in the hole: success;
    * ``radius < d <= radius + band`` and the first two links' step counts have an even sum:
      minor hit;
    * the hole (link 3 exactly ``center[2] + 10`` and link 1 exactly ``center[0] - 10``): crash;
    * everything else: crash (odd ``d // 10``) or stuck (even).

    Measures of completed designs are smooth functions of the lengths; ``delay`` seconds are
    slept per call (to test interruption).
    """

    center: tuple[float, ...] = CENTER
    radius: float = 40.0
    band: float = 20.0
    delay: float = 0.0
    calls_file: str | None = None

    def classify(self, lengths: Design) -> Outcome:
        d = sum(abs(a - b) for a, b in zip(lengths, self.center, strict=False))
        d += sum(lengths[len(self.center) :])
        if math.isclose(lengths[2], self.center[2] + 10) and math.isclose(
            lengths[0], self.center[0] - 10
        ):
            return Outcome.CRASH
        if d <= self.radius + 1e-9:
            return Outcome.SUCCESS
        if (
            d <= self.radius + self.band + 1e-9
            and (round(lengths[0] / 10) + round(lengths[1] / 10)) % 2 == 0
        ):
            return Outcome.MINOR_HIT
        return Outcome.CRASH if int(d // 10) % 2 else Outcome.STUCK

    def __call__(self, lengths: Design) -> Evaluation:
        if self.delay:
            time.sleep(self.delay)
        if self.calls_file is not None:
            with open(self.calls_file, "a") as f:
                f.write(repr(tuple(lengths)) + "\n")
        lengths = tuple(float(x) for x in lengths)
        outcome = self.classify(lengths)
        n_dof = sum(1 for x in lengths if x > 0)
        if not outcome.completed:
            return Evaluation(lengths, outcome, steps=37, dof=n_dof, t0=5, message="fake fail")
        d = sum(abs(a - b) for a, b in zip(lengths, self.center, strict=False))
        steps = 100 + int(d // 10) + (7 if n_dof < len(lengths) else 0)
        return Evaluation(
            lengths=lengths,
            outcome=outcome,
            steps=steps,
            joint_displacement=10.0 + sum((i + 1) * x for i, x in enumerate(lengths)) / 300.0,
            coar=0.1 + d / 200.0 + 0.01 * lengths[4] / 10.0,
            manipulability=0.6 + 0.1 * math.sin(lengths[0] / 17.0 + lengths[3] / 29.0),
            dof=n_dof,
            t0=5,
            t1=40,
            t2=5 + steps,
            minor_hits=0 if outcome is Outcome.SUCCESS else 3,
            message=f"fake {outcome.value} d={d:g}",
        )


class UnpickleCounting:
    """The default :class:`FakeEvaluator`, appending a line to ``log`` each time it is unpickled."""

    def __init__(self, log: str) -> None:
        self.log = log
        self.inner = FakeEvaluator()

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        with open(self.log, "a") as f:
            f.write("unpickled\n")

    def __call__(self, lengths: Design) -> Evaluation:
        return self.inner(lengths)


def run_search(db: str, delay: float = 0.0, budget: int | None = None) -> None:
    """Run a resumable search on the fake (the entry point of the subprocess tests)."""
    from agents.heuristic_search import SearchSettings, heuristic_search

    heuristic_search(
        FakeScene(),
        SearchSettings(budget=budget),
        evaluator=FakeEvaluator(delay=delay),
        store=db,
        resume=True,
        progress=False,
    )
